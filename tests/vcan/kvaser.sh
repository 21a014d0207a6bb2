# kvaser.sh - the CAN cases on a real kernel driver (sourced inside the VM by
# in_vm.sh, after lib.sh). run_vm.sh gives the VM two emulated Kvaser
# PCIcan boards (QEMU's kvaser_pci: one SJA1000 each) on one virtual bus
# (-object can-bus); the Debian kernel's kvaser_pci and sja1000 drivers make
# them can0 and can1 at 1 Mbit/s. modicasd is on can0, pa10-sim on can1:
# every frame goes through the SJA1000 driver of one side, QEMU's bus and
# the driver of the other. DEVELOPERS.md, "CAN through the SJA1000 driver",
# says what QEMU's SJA1000 does and does not emulate.
#
#   kvcase NAME 'PA10-SIM ARGS' 'MODICASD ARGS' SCENARIO 'CHECK ARGS'
#
# As vcase (lib.sh) on can0/can1, plus: the links' statistics before and
# after the case (ip -j -details -statistics: DIR/link{0,1}.{before,after}.json).
# The capture (DIR/candump.log) is on can0: modicasd's frames as the driver
# echoes them once sent (on QEMU's bus, in can1's FIFO), pa10-sim's as can0
# received them.
# KV_OFF_AFTER=N kvcase ...: the master's controller leaves the bus after N
# SYNCs have crossed it (ip link set can0 down: the driver puts the SJA1000
# into reset mode, as the chip does at bus-off) and stays off until modicasd
# has ended; then ip link set can0 up (the driver programs bit timing and
# mode again, as a restart does). The wall-clock times before and after
# each `ip` go to DIR/off_t and DIR/on_t. (Brought back during the run, the
# `ip` commands took 1-6 s under TCG on a loaded machine: no scenario time
# could be relied on to fall before or after.)

KV_BITRATE=1000000
KV_RESTART_MS=100
KV_TXQUEUELEN=100
KV_UP=""

kv_setup() { # once per boot: the driver, can0 and can1 up at KV_BITRATE
  [ -n "$KV_UP" ] && return 0
  if ! modprobe kvaser_pci; then
    echo "kvaser: modprobe kvaser_pci failed"
    return 1
  fi
  local i
  for _ in $(seq 1 100); do
    [ -e /sys/class/net/can0 ] && [ -e /sys/class/net/can1 ] && break
    sleep 0.05
  done
  for i in can0 can1; do
    # txqueuelen: the default 10 is less than what pa10-sim writes at once
    # (8 TPDOs, 7 heartbeats) when the controller sends slower than that
    if ! { ip link set "$i" type can bitrate "$KV_BITRATE" restart-ms "$KV_RESTART_MS" &&
           ip link set "$i" txqueuelen "$KV_TXQUEUELEN" && ip link set "$i" up; }; then
      echo "kvaser: could not bring up $i (two -device kvaser_pci in run_vm.sh?)"
      ip -details link show "$i" 2>&1 | sed 's/^/  /'
      return 1
    fi
    echo "kvaser: $i $(ip -details link show "$i" | grep -o 'bitrate [0-9]* sample-point [0-9.]*'),"\
      "driver $(basename "$(readlink /sys/class/net/$i/device/driver)")"
  done
  dmesg | grep -o 'can[01]: setting BTR0=.*' | sed 's/^/kvaser: /'
  # Both controllers' interrupts and the case's programs (kvcase) on one
  # CPU, CPU 1. QEMU's bus has no bit time: a frame is in the other
  # controller's receive FIFO (64 bytes: 5 frames of 8 bytes) the moment it
  # is written, and the next one follows once the sender's transmit
  # interrupt has been handled. With the interrupts on different vCPUs a
  # sender ran on while the receiver's vCPU waited for the host (TCG, a
  # loaded machine) and the FIFO overran (SDO answers lost at start-up);
  # with the interrupts on one vCPU and the programs on the other, every
  # frame waited for that vCPU to be scheduled by the host (a cycle's 15
  # frames took 100-600 ms, heartbeats came late). On one vCPU the
  # interrupts are taken as the frames are written, as on vcan.
  for i in can0 can1; do
    local irq; irq=$(cat "/sys/class/net/$i/device/irq")
    if ! echo 2 > "/proc/irq/$irq/smp_affinity"; then
      echo "kvaser: could not route IRQ $irq ($i) to CPU 1"
      return 1
    fi
    echo "kvaser: $i IRQ $irq on CPU $(cat "/proc/irq/$irq/smp_affinity_list")"
  done
  KV_UP=1
}

kv_links() { # DIR WHEN: both links' statistics as JSON
  ip -j -details -statistics link show can0 > "$1/link0.$2.json"
  ip -j -details -statistics link show can1 > "$1/link1.$2.json"
}

kv_off() { # DIR: can0 off the bus after KV_OFF_AFTER SYNCs, back when modicasd has ended
  candump -n "$KV_OFF_AFTER" "can1,080:7FF" > /dev/null 2>&1 &
  echo $! > "$1/off_cd.pid"
  wait $!
  [ -f "$1/off_cancel" ] && return 0 # ended by kv_hook: modicasd stopped before that many SYNCs
  date +%s.%N > "$1/off_t"
  ip link set can0 down
  date +%s.%N >> "$1/off_t"
  while [ ! -f "$1/md_done" ]; do sleep 0.1; done
  date +%s.%N > "$1/on_t"
  ip link set can0 up
  date +%s.%N >> "$1/on_t"
}

KV_OFF_PID=""
kv_hook() { # PHASE DIR: called by vcase (lib.sh) at begin, run and end
  case "$1" in
    begin)
      kv_links "$2" before ;;
    run)
      if [ -n "${KV_OFF_AFTER:-}" ]; then
        kv_off "$2" &
        KV_OFF_PID=$!
      fi ;;
    end)
      if [ -n "$KV_OFF_PID" ]; then
        if [ ! -f "$2/off_t" ]; then
          : > "$2/off_cancel"
          kill "$(cat "$2/off_cd.pid" 2>/dev/null)" 2>/dev/null
        fi
        : > "$2/md_done"
        wait "$KV_OFF_PID" 2>/dev/null
      fi
      KV_OFF_PID=""
      kv_links "$2" after ;;
  esac
}

kvcase() {
  vcan_wanted "$1" || return 0
  if ! kv_setup; then
    VCAN_BROKEN="$VCAN_BROKEN $1"
    return 0
  fi
  # the case's programs (modicasd, pa10-sim, candump, ip) on CPU 1, with
  # the controllers' interrupts (kv_setup)
  taskset -pc 1 $$ > /dev/null
  VCAN_IF=can0 VCAN_SIM_IF=can1 VCAN_HOOK=kv_hook
  vcase "$@"
  VCAN_IF=vcan0 VCAN_SIM_IF=vcan0 VCAN_HOOK=""
  taskset -pc "0-$(($(nproc) - 1))" $$ > /dev/null
}

# kv_check_rt NAME: modicasd --check-rt (docs/check-rt.md) on a real CAN
# controller: can0 as kv_setup brought it up (bit rate, restart-ms,
# txqueuelen) must pass every CAN check; vcan0 (no controller, no bit
# timing) must fail can_link and can_bitrate. The rest of the report is
# this VM's (no PREEMPT_RT: not ready, exit 1). A failed check makes the
# case broken (VCAN_BROKEN), with the report in cases/NAME/.
kv_check_rt() {
  local name=$1
  vcan_wanted "$name" || return 0
  local dir="/tmp/vcan/$name" bad=""
  rm -rf "$dir"; mkdir -p "$dir"
  if ! kv_setup; then
    VCAN_BROKEN="$VCAN_BROKEN $name"
    return 0
  fi
  printf '[executive]\nrt_cpu = 1\n[hal]\ninstance = pa10_can\ncan = can0\ncan_bitrate = %s\ncan_restart_ms = %s\ncan_txqueuelen = %s\n' \
    "$KV_BITRATE" "$KV_RESTART_MS" "$KV_TXQUEUELEN" > "$dir/can0.ini"
  sed 's/^can = can0/can = vcan0/' "$dir/can0.ini" > "$dir/vcan0.ini"
  "$build/bin/modicasd" --config "$dir/can0.ini" --check-rt --json --check-seconds 0 \
    > "$dir/can0.json" 2> "$dir/can0.err"
  local rc0=$?
  "$build/bin/modicasd" --config "$dir/vcan0.ini" --check-rt --json --check-seconds 0 \
    > "$dir/vcan0.json" 2> "$dir/vcan0.err"
  local rc1=$?
  local k
  for k in can_link can_bitrate can_restart_ms can_txqueuelen can_errors; do
    grep -q "\"$k\": {\"verdict\": \"pass\"" "$dir/can0.json" || bad="$bad can0:$k"
  done
  for k in can_link can_bitrate; do
    grep -q "\"$k\": {\"verdict\": \"fail\"" "$dir/vcan0.json" || bad="$bad vcan0:$k"
  done
  grep -q '"can_link": {"verdict": "fail", "value": "vcan0: kind vcan' "$dir/vcan0.json" || bad="$bad vcan0:kind"
  [ "$rc0" -le 1 ] && [ "$rc1" -eq 1 ] || bad="$bad exit:$rc0/$rc1"
  mkdir -p "$out/cases/$name"
  cp "$dir"/*.json "$dir"/*.err "$out/cases/$name/" 2>/dev/null
  if [ -n "$bad" ]; then
    echo "== check-rt case $name: FAILED:$bad"
    sed 's/^/    /' "$dir/can0.json"
    VCAN_BROKEN="$VCAN_BROKEN $name($bad)"
  else
    echo "== check-rt case $name: can0 passes every CAN check, vcan0 is no controller"
    grep -o '"can_bitrate": {[^}]*}' "$dir/can0.json" | sed 's/^/    /'
  fi
}
