#!/usr/bin/env bash
# demo.sh - the main job, run by `make demo`: modicasd on the MuJoCo plant
# runs the procedure in scenarios/demo.scn in simulated time, showing each
# acknowledgement as it comes; then a summary table, and a report with
# plots and a rendered picture of the arm in build/demo/.
set -euo pipefail
BUILD=${1:-build}
OUT="$BUILD/demo"
mkdir -p "$OUT"
ROOT=$(cd "$(dirname "$0")/.." && pwd)
export EGL_PLATFORM=${EGL_PLATFORM:-surfaceless}

echo "modicas demo: modicasd on the MuJoCo plant, procedure scenarios/demo.scn"
echo "(simulated clock, 1 kHz; acknowledgements as they come)"
echo
set +e
"$BUILD/bin/modicasd" --hal mujoco --clock sim \
    --scenario "$ROOT/scenarios/demo.scn" \
    --telemetry-out "$OUT/telemetry.csv" \
    --ack-log "$OUT/acks.log" \
    --snapshot "$OUT/arm.png" \
    --stats-json "$OUT/timing.json" &
pid=$!
# follow the acknowledgements while it runs
tail -n +1 -F "$OUT/acks.log" 2>/dev/null --pid=$pid &
tailpid=$!
wait $pid
rc=$?
sleep 0.2
kill $tailpid 2>/dev/null
wait $tailpid 2>/dev/null
set -e
if [ $rc -ne 0 ]; then
  echo "demo: modicasd ended with exit code $rc" >&2
  exit $rc
fi
/usr/bin/python3 "$ROOT/scripts/report_demo.py" "$OUT/telemetry.csv" "$OUT/acks.log" "$OUT" \
    "$ROOT/scenarios/demo.scn"
echo
echo "results in $OUT/: report.md, summary.json, telemetry.csv, acks.log, arm.png, joints.png, tcp.png, tcp_xy.png"
