#!/usr/bin/env bash
# demo.sh - the main job, run by `make demo`.
#
# Until the runtime (modicasd on the MuJoCo plant) exists, this runs the
# strongest end-to-end thing the repository has: the kinematics tool on the
# thesis's poses, the singularity-robust inversions side by side, and the
# MuJoCo model's own kinematics as a cross-check (through the unit tests).
set -euo pipefail
BUILD=${1:-build}
OUT="$BUILD/demo"
mkdir -p "$OUT"
KIN="$BUILD/bin/modicas-kin"

echo "modicas demo (foundation stage): kinematics of the PA10-6C"
echo "  (the full procedure on the MuJoCo plant arrives with modicasd; this stage"
echo "   shows the kinematics core that everything else builds on)"
echo
printf '%-28s %-30s %-14s %s\n' "q [deg]" "p_TCP [mm]" "det J [m^3]" "singular"
for q in "0 0 0 0 0 0" "0 15 100 0 -25 0" "0 10 80 0 0 0" "0 11 81 0 -2 0" "0 30 90 0 60 0" \
         "-90 14.986 100.124 0 -25.110 0"; do
  # shellcheck disable=SC2086
  "$KIN" fk $q > "$OUT/fk.json"
  python3 - "$q" "$OUT/fk.json" <<'PY'
import json, sys
q = sys.argv[1]; d = json.load(open(sys.argv[2]))
p = ", ".join(f"{x:.3f}" for x in d["p_mm"])
s = ",".join(k for k, v in d["singular"].items() if v) or "-"
print(f"{q:<28} ({p:<27}) {d['detJ']:<14.6e} {s}")
PY
done
echo
echo "Commanding +Y at 20 mm/s at the wrist singularity {0,10,80,0,0,0}:"
for m in dls adjoint; do
  "$KIN" ikvel --method $m 0 10 80 0 0 0 0 20 0 0 0 0 > "$OUT/ikvel_$m.json"
  printf '  %-8s %s\n' "$m" "$(cat "$OUT/ikvel_$m.json")"
done
echo
echo "results in $OUT/"
