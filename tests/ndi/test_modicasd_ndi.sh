#!/usr/bin/env bash
# test_modicasd_ndi.sh BUILD - modicasd with the navigation instance chosen
# apart from the arm (docs/ndi.md): `--hal mujoco --nav ndi --ndi
# 127.0.0.1:P` against ndi-sim; HPL-NAV gets the tracker's frames
# (--stats-json nav_frames); ndi-sim stopped in RUNNING -> FAULT_NAV after
# [loops] hpl_nav_timeout_ms; no tracker -> exit 3; --nav none / the default.
# Everything on 127.0.0.1, --no-dds; about 10 s.
set -u
B=${1:-build}
BIN=$B/bin
T=$(mktemp -d /tmp/ndi_modicasd.XXXXXX)
pass=0
fail=0
SIM=
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }
cleanup() {
    [ -n "$SIM" ] && kill "$SIM" 2>/dev/null && wait "$SIM" 2>/dev/null
    rm -rf "$T"
}
trap cleanup EXIT

start_sim() { # extra args...
    rm -f "$T/ready"
    "$BIN/ndi-sim" --port 0 --ready "$T/ready" --tools robot,patient,pointer -v "$@" 2>"$T/sim.log" &
    SIM=$!
    for _ in $(seq 100); do [ -s "$T/ready" ] && break; sleep 0.05; done
    PORT=$(cat "$T/ready" 2>/dev/null)
    [ -n "$PORT" ] || { bad "ndi-sim did not start"; cat "$T/sim.log"; exit 1; }
}
stop_sim() {
    kill "$SIM" 2>/dev/null
    wait "$SIM" 2>/dev/null
    SIM=
}
json() { # file key
    python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])' "$1" "$2"
}

# HPL-NAV's timeout 1 s instead of 100 ms: on a machine loaded by parallel
# builds the reader thread or ndi-sim may be starved for longer than 100 ms
cat >"$T/nav.ini" <<'EOF'
[loops]
hpl_nav_timeout_ms = 1000
EOF
cat >"$T/run.scn" <<'EOF'
@0 INIT
@1 START
t=1.5 STOP
+0.3 EXIT
EOF

# 1. frames from the tracker reach HPL-NAV; a clean run
start_sim
"$BIN/modicasd" --config "$T/nav.ini" --hal mujoco --nav ndi --ndi "127.0.0.1:$PORT" --clock sim --pace 1 --rate 250 \
    --no-dds --scenario "$T/run.scn" --stats-json "$T/s1.json" >"$T/o1" 2>"$T/e1"
rc=$?
[ $rc -eq 0 ] && ok || { bad "modicasd --nav ndi exit $rc"; cat "$T/e1"; }
n=$(json "$T/s1.json" nav_frames)
[ "$(json "$T/s1.json" nav_instance)" = ndi ] && ok || bad "nav_instance not ndi"
# 1.5 s in RUNNING at 60 Hz: about 90 frames (more when a loaded machine
# runs the simulated time slower than the wall clock)
[ "$n" -ge 50 ] && ok || bad "HPL-NAV got $n frames from ndi-sim"
[ "$(json "$T/s1.json" nav_frame_number)" -gt 50 ] && ok || bad "frame number"
grep -q "> TSTOP:" "$T/sim.log" && ok || bad "no TSTOP at the end"
stop_sim

# 2. the tracker goes away in RUNNING: frames stop, FAULT_NAV after the timeout
cat >"$T/long.scn" <<'EOF'
@0 INIT
@1 START
t=5 STOP
+0.3 EXIT
EOF
start_sim
"$BIN/modicasd" --config "$T/nav.ini" --hal mujoco --nav ndi --ndi "127.0.0.1:$PORT" --clock sim --pace 1 --rate 250 \
    --no-dds --scenario "$T/long.scn" --stats-json "$T/s2.json" --ack-log "$T/a2" >"$T/o2" 2>"$T/e2" &
MD=$!
# the tracker goes once modicasd polls it (BX after its start-up), 0.8 s later
for _ in $(seq 200); do grep -q "> BX:" "$T/sim.log" && break; sleep 0.05; done
sleep 0.8
stop_sim
wait $MD
rc=$?
[ $rc -eq 1 ] && ok || bad "modicasd after losing the tracker: exit $rc (want 1)"
grep -q "ended with fault.*NAV.*no camera frame within the timeout" "$T/e2" && ok ||
    { bad "no FAULT_NAV after the tracker stopped"; cat "$T/e2"; }
[ "$(json "$T/s2.json" nav_frames)" -ge 20 ] && ok || bad "no frames before the loss"

# 3. no tracker at the address: the instance does not open, exit 3
start_sim
P_DEAD=$PORT
stop_sim
"$BIN/modicasd" --hal mujoco --nav ndi --ndi "127.0.0.1:$P_DEAD" --no-dds --scenario "$T/run.scn" \
    >"$T/o3" 2>"$T/e3"
rc=$?
[ $rc -eq 3 ] && ok || bad "no tracker: exit $rc (want 3)"
grep -q "navigation instance 'ndi': open failed" "$T/e3" && ok || { bad "no reason"; cat "$T/e3"; }

# 4. --nav none: HPL-NAV idle, no fault; the default takes the plant's camera
"$BIN/modicasd" --hal mujoco --nav none --no-dds --scenario "$T/run.scn" --stats-json "$T/s4.json" \
    >/dev/null 2>"$T/e4"
rc=$?
[ $rc -eq 0 ] && [ "$(json "$T/s4.json" nav_frames)" -eq 0 ] && ok || bad "--nav none: exit $rc"
"$BIN/modicasd" --hal mujoco --no-dds --scenario "$T/run.scn" --stats-json "$T/s5.json" >/dev/null 2>"$T/e5"
rc=$?
[ $rc -eq 0 ] && [ "$(json "$T/s5.json" nav_frames)" -gt 50 ] && ok || bad "default nav: exit $rc"
"$BIN/modicasd" --hal mujoco --nav ideal --no-dds --scenario "$T/run.scn" >/dev/null 2>"$T/e6"
rc=$?
[ $rc -eq 3 ] && grep -q "has no navigation system" "$T/e6" && ok || bad "--nav ideal: exit $rc"

echo "test_modicasd_ndi: $pass passed, $fail failed"
[ $fail -eq 0 ]
