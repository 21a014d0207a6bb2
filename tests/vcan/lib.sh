# lib.sh - helpers of the in-VM scripts (sourced by in_vm.sh).
#
#   vcase NAME 'PA10-SIM ARGS' 'MODICASD ARGS' SCENARIO 'CHECK ARGS'
#
# One case: candump on vcan0 (error frames too), pa10-sim in the
# background (waits until its nodes are on the bus), modicasd in the
# foreground with --hal pa10_can --can vcan0,lockstep --clock sim --rate 250
# plus MODICASD ARGS (later options win). What they leave goes to the VM's
# /tmp/vcan/NAME (a tmpfs; the shared directory is a synchronous 9p mount,
# far too slow for a capture). vcan_finish then runs tests/vcan/check.py on
# every case in one Python process (starting Python costs seconds under
# TCG), writes OUT/status and copies the logs (and, of a failed case, the
# capture and the telemetry) to OUT/cases/NAME. VCAN_CASES (names,
# space-separated) limits the run to those cases.

VCAN_RATE=250
VCAN_LIST=/tmp/vcan/checks.list
VCAN_BROKEN=""
mkdir -p /tmp/vcan
: > "$VCAN_LIST"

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
  for _ in $(seq 1 400); do
    [ -f "$dir/ready" ] && return 0
    kill -0 "$SIM_PID" 2>/dev/null || break
    sleep 0.05
  done
  echo "  pa10-sim did not come up:"; sed 's/^/    /' "$dir/sim.log"
  vcan_stop "$SIM_PID"
  return 1
}

vcase() {
  local name=$1 simargs=$2 mdargs=$3 scn=$4 checkargs=$5
  vcan_wanted "$name" || return 0
  local dir="/tmp/vcan/$name"
  rm -rf "$dir"
  mkdir -p "$dir"
  local t0; t0=$(date +%s.%N)
  candump -L -r 8388608 "vcan0,0:0,#FFFFFFFF" > "$dir/candump.log" 2>/dev/null &
  local cd=$!
  if ! vcan_start_sim "$dir" "$simargs"; then
    vcan_stop "$cd"
    VCAN_BROKEN="$VCAN_BROKEN $name"
    return 0
  fi
  local t_sim; t_sim=$(date +%s.%N)
  # VCAN_MODICASD: another modicasd command (the packaged one: case pkg_ptp)
  eval "timeout 120 ${VCAN_MODICASD:-$build/bin/modicasd} --hal pa10_can --can vcan0,lockstep --clock sim \
        --rate $VCAN_RATE --scenario tests/vcan/scn/$scn --telemetry-out $dir/tel.csv \
        --ack-log $dir/acks.log $mdargs" 2> "$dir/modicasd.err"
  echo $? > "$dir/rc"
  local t_md; t_md=$(date +%s.%N)
  sleep 0.35 # heartbeats after EXIT belong to the capture
  vcan_stop "$SIM_PID"
  vcan_stop "$cd"
  printf '%s %s --period %s %s\n' "$name" "$dir" "$(awk "BEGIN{print 1/$VCAN_RATE}")" \
    "$checkargs" >> "$VCAN_LIST"
  printf '== vcan case %s: modicasd exit %s, %.1f s (pa10-sim up %.1f, modicasd %.1f)\n' \
    "$name" "$(cat "$dir/rc")" "$(awk "BEGIN{print $(date +%s.%N) - $t0}")" \
    "$(awk "BEGIN{print $t_sim - $t0}")" "$(awk "BEGIN{print $t_md - $t_sim}")"
  grep -h "^pa10_can: vcan0" "$dir/modicasd.err" | sed 's/^/  /'
}

# vcase_host NAME 'PA10-SIM ARGS' 'MODICASD ARGS' HOST_SCRIPT 'CHECK ARGS'
# As vcase, but modicasd takes its commands over DDS (loopback, unicast
# discovery: config/cyclonedds-loopback.xml) from `modicas run HOST_SCRIPT`.
vcase_host() {
  local name=$1 simargs=$2 mdargs=$3 script=$4 checkargs=$5
  vcan_wanted "$name" || return 0
  local dir="/tmp/vcan/$name"
  rm -rf "$dir"
  mkdir -p "$dir"
  local t0; t0=$(date +%s.%N)
  ip link set lo up
  export CYCLONEDDS_URI="file://$(pwd)/config/cyclonedds-loopback.xml"
  candump -L -r 8388608 "vcan0,0:0,#FFFFFFFF" > "$dir/candump.log" 2>/dev/null &
  local cd=$!
  if ! vcan_start_sim "$dir" "$simargs"; then
    vcan_stop "$cd"
    VCAN_BROKEN="$VCAN_BROKEN $name"
    return 0
  fi
  eval "exec timeout 120 $build/bin/modicasd --hal pa10_can --can vcan0,lockstep --clock sim \
        --rate $VCAN_RATE --telemetry-out $dir/tel.csv --ack-log $dir/acks.log $mdargs" \
        2> "$dir/modicasd.err" &
  local md=$!
  timeout 100 "$build/bin/modicas" --domain 17 --lease 5 --connect-timeout 30 --timeout 30 \
    run "tests/vcan/scn/$script" > "$dir/host.log" 2>&1
  echo $? > "$dir/host_rc"
  wait "$md"
  echo $? > "$dir/rc"
  sleep 0.35
  vcan_stop "$SIM_PID"
  vcan_stop "$cd"
  printf '%s %s --period %s --host-exit 0 %s\n' "$name" "$dir" "$(awk "BEGIN{print 1/$VCAN_RATE}")" \
    "$checkargs" >> "$VCAN_LIST"
  printf '== vcan case %s: modicas exit %s, modicasd exit %s, %.1f s\n' "$name" \
    "$(cat "$dir/host_rc")" "$(cat "$dir/rc")" "$(awk "BEGIN{print $(date +%s.%N) - $t0}")"
  sed 's/^/  /' "$dir/host.log"
  grep -h "^pa10_can: vcan0" "$dir/modicasd.err" | sed 's/^/  /'
}

vcan_finish() {
  echo
  echo "== checking every case (tests/vcan/check.py), VM up $(cut -d' ' -f1 /proc/uptime) s"
  python3 tests/vcan/check.py --batch "$VCAN_LIST" > /tmp/vcan/checks.txt 2>&1
  local v=$?
  echo "== checks done, VM up $(cut -d' ' -f1 /proc/uptime) s"
  cat /tmp/vcan/checks.txt
  local verdict; verdict=$(tail -n 1 /tmp/vcan/checks.txt)
  local failed=""
  case "$verdict" in FAIL*) failed=${verdict#*: } ;; esac
  while read -r name dir _; do
    mkdir -p "$out/cases/$name"
    cp "$dir/rc" "$dir/sim.log" "$dir/modicasd.err" "$dir/acks.log" "$out/cases/$name/" 2>/dev/null
    case " $failed " in
      *" $name "*)
        cp "$dir/candump.log" "$dir/tel.csv" "$out/cases/$name/" 2>/dev/null
        echo "--- $name: modicasd stderr"; sed 's/^/    /' "$dir/modicasd.err" | tail -20
        echo "--- $name: pa10-sim stderr"; sed 's/^/    /' "$dir/sim.log" | tail -20 ;;
    esac
  done < "$VCAN_LIST"
  cp /tmp/vcan/checks.txt "$out/checks.txt"
  if [ -n "$VCAN_BROKEN" ]; then
    echo "FAIL could not start:$VCAN_BROKEN; $verdict" > "$out/status"
    echo "in_vm.sh: cases that could not start:$VCAN_BROKEN"
    exit 1
  fi
  echo "$verdict" > "$out/status"
  echo "in_vm.sh: $verdict"
  [ $v -eq 0 ] && exit 0
  exit 1
}
