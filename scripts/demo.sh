#!/usr/bin/env bash
# demo.sh - the main job, run by `make demo`: modicasd on the MuJoCo plant
# (simulated clock paced to real time, 1 kHz) and the host tools over Cyclone
# DDS run the procedure in scenarios/demo.run: `modicas run` sends every
# command and the simulated surgeon's hand (SET hand), showing each result as
# it comes; `modicas record` records the telemetry on the host side. Then a
# summary table, and a report with plots and a rendered picture of the arm in
# build/demo/.
#
# Environment: MODICAS_DEMO_DOMAIN (DDS domain, default 42), CYCLONEDDS_URI
# (default: config/cyclonedds-loopback.xml, loopback only).
# Exit code: 0 the procedure ran to EXIT with no fault and nothing refused;
# else non-zero (the step that failed is printed).
set -euo pipefail
BUILD=${1:-build}
OUT="$BUILD/demo"
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BIN="$BUILD/bin"
DOMAIN=${MODICAS_DEMO_DOMAIN:-42}
# a partition of this run's own: another demo or test run on the machine
# (same domain) never sees this one's target
PART=modicas-demo-$$
export EGL_PLATFORM=${EGL_PLATFORM:-surfaceless}
export CYCLONEDDS_URI=${CYCLONEDDS_URI:-file://$ROOT/config/cyclonedds-loopback.xml}
mkdir -p "$OUT"
rm -f "$OUT"/telemetry.csv "$OUT"/host_telemetry.csv "$OUT"/acks.log "$OUT"/arm.png "$OUT"/run.jsonl

echo "modicas demo: modicasd on the MuJoCo plant (simulated clock at real-time pace, 1 kHz),"
echo "the host (modicas run scenarios/demo.run) over DDS domain $DOMAIN, partition $PART"
echo

pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
}
trap cleanup EXIT

"$BIN/modicasd" --hal mujoco --clock sim --pace 1 --domain "$DOMAIN" --partition "$PART" \
    --telemetry-out "$OUT/telemetry.csv" \
    --ack-log "$OUT/acks.log" \
    --snapshot "$OUT/arm.png" \
    --stats-json "$OUT/timing.json" 2> "$OUT/modicasd.log" &
target=$!
pids+=("$target")

# the host's telemetry recorder (reliable), until the target is gone
"$BIN/modicas" --domain "$DOMAIN" --partition "$PART" --connect-timeout 30 record --out "$OUT/host_telemetry.csv" \
    > "$OUT/record.log" 2>&1 &
recorder=$!
pids+=("$recorder")

# the procedure: one line per step as it completes
set +e
"$BIN/modicas" --domain "$DOMAIN" --partition "$PART" --connect-timeout 30 run "$ROOT/scenarios/demo.run"
run_rc=$?
wait "$target"
target_rc=$?
kill -INT "$recorder" 2>/dev/null
wait "$recorder"
set -e
trap - EXIT
if [ $run_rc -ne 0 ]; then
  echo "demo: the host's procedure stopped (modicas run exit code $run_rc); modicasd said:" >&2
  tail -n 20 "$OUT/modicasd.log" >&2
  exit $run_rc
fi
if [ $target_rc -ne 0 ]; then
  echo "demo: modicasd ended with exit code $target_rc:" >&2
  tail -n 20 "$OUT/modicasd.log" >&2
  exit $target_rc
fi
/usr/bin/python3 "$ROOT/scripts/report_demo.py" "$OUT/telemetry.csv" "$OUT/acks.log" "$OUT" \
    "$ROOT/scenarios/demo.run" "$OUT/host_telemetry.csv"
echo
echo "results in $OUT/: report.md, summary.json, telemetry.csv (target), host_telemetry.csv (host, over DDS),"
echo "acks.log, arm.png, joints.png, tcp.png, tcp_xy.png, fixtures.png, timing.json"
