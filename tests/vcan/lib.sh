# lib.sh - helpers of the in-VM scripts (sourced by in_vm.sh).
#
#   vcase NAME 'PA10-SIM ARGS' 'MODICASD ARGS' SCENARIO 'CHECK ARGS'
#
# One case: candump on vcan0 (error frames too), pa10-sim in the
# background (waits until its nodes are on the bus), modicasd in the
# foreground with --hal pa10_can --can vcan0,lockstep --clock sim --rate 250
# plus MODICASD ARGS (later options win), then tests/vcan/check.py on what
# they left in OUT/cases/NAME/. VCAN_CASES (space-separated names) limits
# the run to those cases.

VCAN_PASS=0
VCAN_FAIL=0
VCAN_FAILED=""
VCAN_RATE=250

vcan_wanted() {
  [ -z "${VCAN_CASES:-}" ] && return 0
  case " $VCAN_CASES " in *" $1 "*) return 0 ;; esac
  return 1
}

vcan_stop() { # PID: end one process we started, by its id
  kill "$1" 2>/dev/null
  wait "$1" 2>/dev/null
}

vcan_start_sim() { # DIR ARGS...: pa10-sim in the background, sets SIM_PID
  local dir=$1; shift
  rm -f "$dir/ready"
  # exec: $! is pa10-sim itself, not a shell around it
  eval "exec $build/bin/pa10-sim --can vcan0 -v --ready $dir/ready $*" 2> "$dir/sim.log" &
  SIM_PID=$!
  for _ in $(seq 1 200); do
    [ -f "$dir/ready" ] && return 0
    kill -0 "$SIM_PID" 2>/dev/null || break
    sleep 0.05
  done
  echo "  pa10-sim did not come up:"; sed 's/^/    /' "$dir/sim.log"
  return 1
}

vcase() {
  local name=$1 simargs=$2 mdargs=$3 scn=$4 checkargs=$5
  vcan_wanted "$name" || return 0
  # run in the VM's own /tmp (a tmpfs): the shared directory is a
  # synchronous 9p mount, far too slow for a capture; copied there after
  local dir="/tmp/vcan/$name"
  rm -rf "$dir"
  mkdir -p "$dir"
  local t0; t0=$(date +%s.%N)
  echo "== vcan case $name"
  candump -L -r 8388608 "vcan0,0:0,#FFFFFFFF" > "$dir/candump.log" 2>/dev/null &
  local cd=$!
  if ! vcan_start_sim "$dir" "$simargs"; then
    vcan_stop "$cd"
    VCAN_FAIL=$((VCAN_FAIL + 1)); VCAN_FAILED="$VCAN_FAILED $name"
    return 0
  fi
  eval "timeout 120 $build/bin/modicasd --hal pa10_can --can vcan0,lockstep --clock sim \
        --rate $VCAN_RATE --scenario tests/vcan/scn/$scn --telemetry-out $dir/tel.csv \
        --ack-log $dir/acks.log $mdargs" 2> "$dir/modicasd.err"
  echo $? > "$dir/rc"
  sleep 0.35 # heartbeats after EXIT belong to the capture
  vcan_stop "$SIM_PID"
  vcan_stop "$cd"
  eval "python3 tests/vcan/check.py $dir --period $(awk "BEGIN{print 1/$VCAN_RATE}") $checkargs" > "$dir/check.txt" 2>&1
  local v=$?
  mkdir -p "$out/cases"
  cp -r "$dir" "$out/cases/"
  sed 's/^/  /' "$dir/check.txt"
  grep -h "^pa10_can: vcan0" "$dir/modicasd.err" | sed 's/^/  /'
  local t1; t1=$(date +%s.%N)
  printf '  (%.1f s)\n' "$(awk "BEGIN{print $t1 - $t0}")"
  if [ $v -eq 0 ]; then
    VCAN_PASS=$((VCAN_PASS + 1))
  else
    VCAN_FAIL=$((VCAN_FAIL + 1)); VCAN_FAILED="$VCAN_FAILED $name"
    echo "  --- modicasd stderr:"; sed 's/^/    /' "$dir/modicasd.err" | tail -20
    echo "  --- pa10-sim stderr:"; sed 's/^/    /' "$dir/sim.log" | tail -20
  fi
}

vcan_finish() {
  echo
  if [ "$VCAN_FAIL" -eq 0 ] && [ "$VCAN_PASS" -gt 0 ]; then
    echo "PASS $VCAN_PASS" > "$out/status"
    echo "in_vm.sh: all $VCAN_PASS vcan cases passed"
    exit 0
  fi
  echo "FAIL $VCAN_FAIL of $((VCAN_PASS + VCAN_FAIL)):$VCAN_FAILED" > "$out/status"
  echo "in_vm.sh: $VCAN_FAIL of $((VCAN_PASS + VCAN_FAIL)) vcan cases FAILED:$VCAN_FAILED"
  exit 1
}
