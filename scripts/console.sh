#!/usr/bin/env bash
# console.sh - `make console`: modicasd on the MuJoCo plant (simulated clock
# paced to real time, 1 kHz) and modicas-console on a DDS domain and a
# partition of this run's own, loopback only; prints the page's URL and runs
# until Ctrl-C (both end then).
#
# Environment: MODICAS_CONSOLE_DOMAIN (default 43), MODICAS_CONSOLE_HTTP
# (default 127.0.0.1:8080), CYCLONEDDS_URI (default
# config/cyclonedds-loopback.xml). Logs: BUILD/console-run/.
# Exit codes: 0 after Ctrl-C; else modicasd's or the console's exit code.
set -euo pipefail
BUILD=${1:-build}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BIN="$BUILD/bin"
OUT="$BUILD/console-run"
DOMAIN=${MODICAS_CONSOLE_DOMAIN:-43}
HTTP=${MODICAS_CONSOLE_HTTP:-127.0.0.1:8080}
PART=modicas-console-$$
export EGL_PLATFORM=${EGL_PLATFORM:-surfaceless}
export CYCLONEDDS_URI=${CYCLONEDDS_URI:-file://$ROOT/config/cyclonedds-loopback.xml}
mkdir -p "$OUT"

pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; }
trap cleanup EXIT
trap 'exit 0' INT TERM

"$BIN/modicasd" --hal mujoco --clock sim --pace 1 --domain "$DOMAIN" --partition "$PART" \
    --config "$ROOT/config/modicasd.ini" 2> "$OUT/modicasd.log" &
pids+=($!)
echo "modicasd on the MuJoCo plant: DDS domain $DOMAIN, partition $PART (log $OUT/modicasd.log)"
"$BIN/modicas-console" --domain "$DOMAIN" --partition "$PART" --http "$HTTP" \
    --config "$ROOT/config/modicasd.ini" 2> "$OUT/console.log" | while read -r url; do
  echo "the operator console: open $url   (Ctrl-C ends both)"
done &
pids+=($!)
wait -n "${pids[@]}" || { rc=$?; echo "console.sh: a process ended (exit $rc); see $OUT/" >&2; exit $rc; }
