#!/usr/bin/env bash
# telemetry-golden.sh - the deterministic runs whose telemetry and
# acknowledgements must not change when the code is only restructured
# (issue 12 section 2: the cycle path refactored, behaviour unchanged).
#
#   scripts/telemetry-golden.sh record DIR [BIN]    run everything, keep the files in DIR
#   scripts/telemetry-golden.sh write  FILE [BIN]   run, write the digests to FILE
#   scripts/telemetry-golden.sh check  FILE [BIN]   run, compare with FILE (exit 1 on a difference)
#   scripts/telemetry-golden.sh --help
#
# BIN is the directory of modicasd and modicas-soak (default build/bin).
# Every run is `--clock sim` (bit-identical telemetry, docs/architecture.md):
# the scenario files of scenarios/, tests/vcan/scn/ and tests/golden/ (states.scn:
# the state machine's corners), each on `--hal mujoco` and `--hal ideal`, and a
# 30 s soak (random valid and malformed commands, faults, RESETs: the state
# machine's odd corners). For each run the digest of the telemetry CSV, of
# the ack log and the exit code are kept (tests/golden/telemetry.sha256).
#
# A deliberate change of behaviour (a controller, a new telemetry column,
# a different acknowledgement) changes the digests: regenerate with
# `make telemetry-golden` and say in the commit why they changed.
#
# Exit codes: 0 identical (check) or written; 1 a digest differs (check);
# 2 usage error or a program missing.
set -u

usage() { sed -n '2,22p' "$0" | sed 's/^# \{0,1\}//'; }

case "${1:-}" in
-h | --help) usage; exit 0 ;;
record | write | check) mode=$1 ;;
*) usage >&2; exit 2 ;;
esac
[ $# -ge 2 ] || { usage >&2; exit 2; }
target=$2
bin=${3:-build/bin}
for p in modicasd modicas-soak; do
    [ -x "$bin/$p" ] || { echo "telemetry-golden: $bin/$p missing (make $bin/$p)" >&2; exit 2; }
done

if [ "$mode" = record ]; then
    out=$target
    mkdir -p "$out"
else
    out=$(mktemp -d "${TMPDIR:-/tmp}/modicas-golden.XXXXXX")
    trap 'rm -rf "$out"' EXIT
fi

# The scenario files, sorted, so that the list (and the digest file) is stable.
scns=$(ls scenarios/*.scn tests/vcan/scn/*.scn tests/golden/*.scn | LC_ALL=C sort)

digests=$out/digests.txt
: >"$digests"
digest() { sha256sum "$1" | cut -d' ' -f1; }

for scn in $scns; do
    for hal in mujoco ideal; do
        name="$(echo "${scn%.scn}" | tr / _).$hal"
        "$bin/modicasd" --hal "$hal" --clock sim --scenario "$scn" \
            --telemetry-out "$out/$name.csv" --ack-log "$out/$name.acks" \
            >/dev/null 2>"$out/$name.err"
        rc=$?
        printf '%s  %s.csv\n%s  %s.acks\nexit=%d  %s\n' \
            "$(digest "$out/$name.csv")" "$name" "$(digest "$out/$name.acks")" "$name" \
            "$rc" "$name" >>"$digests"
    done
done

# The soak's JSON holds wall-clock times: only its telemetry and acks count.
name=soak_seed3_30s
"$bin/modicas-soak" --seed 3 --duration 30 --progress 0 --out "$out/$name.json" \
    --telemetry-out "$out/$name.csv" --ack-log "$out/$name.acks" 2>"$out/$name.err"
rc=$?
printf '%s  %s.csv\n%s  %s.acks\nexit=%d  %s\n' \
    "$(digest "$out/$name.csv")" "$name" "$(digest "$out/$name.acks")" "$name" \
    "$rc" "$name" >>"$digests"

case $mode in
record)
    echo "telemetry-golden: $(grep -c '\.csv$' "$digests") runs recorded in $out"
    ;;
write)
    mkdir -p "$(dirname "$target")"
    {
        echo "# sha256 of the telemetry CSV and ack log of each deterministic run, and its exit code"
        echo "# (scripts/telemetry-golden.sh; regenerate with: make telemetry-golden)"
        cat "$digests"
    } >"$target"
    echo "telemetry-golden: wrote $target ($(grep -c '\.csv$' "$digests") runs)"
    ;;
check)
    [ -f "$target" ] || { echo "telemetry-golden: $target missing" >&2; exit 2; }
    if diff -u <(grep -v '^#' "$target") "$digests" >"$out/diff"; then
        echo "telemetry-golden: $(grep -c '\.csv$' "$digests") runs bit-identical to $target"
    else
        echo "telemetry-golden: the deterministic runs differ from $target:" >&2
        cat "$out/diff" >&2
        echo "(a deliberate change of behaviour: make telemetry-golden, and say why in the commit)" >&2
        exit 1
    fi
    ;;
esac
exit 0
