#!/usr/bin/env bash
# run_vm.sh - boots a Debian kernel with virtme-ng (TCG, no KVM), runs the
# vcan tests (MODE test), the CAN benchmark (MODE bench) or the thesis's
# experiments on the CAN path (MODE experiments: tests/vcan/experiments.sh,
# docs/experiments.md "On the CAN path") inside it, and
# brings the result back: the VM's exit status AND a status file written by
# the VM into a shared directory must both say PASS.
#
#   bash tests/vcan/run_vm.sh test|bench|experiments BUILD_DIR
#   VCAN_CASES='ptp_lockstep fault_emcy' bash tests/vcan/run_vm.sh test build
#
# Results: BUILD_DIR/vcan-MODE/ (log, status, cases/NAME/ with the
# telemetry, acks, stderr of both programs, candump capture, checks).
# See DEVELOPERS.md, "vcan tests in a VM".
set -uo pipefail

mode=${1:-}
build=${2:-build}
case "$mode" in
  test|bench|experiments) ;;
  *) echo "usage: run_vm.sh test|bench|experiments BUILD_DIR" >&2; exit 2 ;;
esac
root=$(pwd)
build=$(realpath "$build")
out="$build/vcan-$mode"
rm -rf "$out"
mkdir -p "$out"

# The Debian kernel from linux-image-amd64; never a hard-coded version.
kernel=$(ls -1 /boot/vmlinuz-*-amd64 2>/dev/null | sort -V | tail -n 1)
if [ -z "$kernel" ]; then
  echo "run_vm.sh: no /boot/vmlinuz-*-amd64 (install linux-image-amd64: make deps)" >&2
  exit 1
fi
if ! command -v vng >/dev/null 2>&1; then
  echo "run_vm.sh: vng (virtme-ng) not found (make deps installs it from PyPI)" >&2
  exit 1
fi

# The programs the cases run, before a 30-50 s boot rather than inside it
# (mk/can.mk: VCAN_TEST_BINS; bench: VCAN_BINS + CAN_BENCH_TOOLS).
case "$mode" in
  test) needed="modicasd pa10-sim modicas" ;;
  bench) needed="modicasd pa10-sim can_load can_sync_sender" ;;
  experiments) needed="modicas-experiments pa10-sim" ;;
esac
for p in $needed; do
  if [ ! -x "$build/bin/$p" ]; then
    echo "run_vm.sh: $build/bin/$p is missing (make all builds it)" >&2
    echo "FAIL missing $p" > "$out/status"
    exit 1
  fi
done

echo "run_vm.sh: booting $(basename "$kernel") under TCG (KVM off), results in $out"
t0=$(date +%s)
# Through a pipe: QEMU opens the VM's console as a file on /proc/self/fd/1
# and /proc/self/fd/2 and truncates it, which wiped a `make test > log`
# that redirected to a file. A pipe cannot be truncated.
# Two emulated Kvaser PCIcan boards (one SJA1000 each) on one virtual CAN
# bus for the kvaser cases (tests/vcan/kvaser.sh): can0 and can1 in the VM.
qemu_can=()
if [ "$mode" = test ]; then
  qemu_can=("--qemu-opts=-object can-bus,id=canbus0 -device kvaser_pci,canbus=canbus0 -device kvaser_pci,canbus=canbus0")
fi
timeout "${VCAN_VM_TIMEOUT:-900}" vng --run "$kernel" --disable-kvm --memory 1G --cpus 2 \
  --rwdir="$out" "${qemu_can[@]}" \
  --exec "VCAN_CASES='${VCAN_CASES:-}' EXP_CANFD_ONLY='${EXP_CANFD_ONLY:-}' EXP_CANFD_ATTEMPTS='${EXP_CANFD_ATTEMPTS:-}' EXP_CANFD_TIMEOUT='${EXP_CANFD_TIMEOUT:-}' bash $root/tests/vcan/in_vm.sh $mode $root $build $out" 2>&1 | cat
rc=${PIPESTATUS[0]}
t1=$(date +%s)
status=$(cat "$out/status" 2>/dev/null || true)
echo
echo "run_vm.sh: VM exit status $rc, status file: '${status:-missing}', $((t1 - t0)) s including boot"
if [ "$rc" -ne 0 ] || [ "${status%% *}" != "PASS" ]; then
  echo "run_vm.sh: FAILED (see $out/log and $out/cases/)" >&2
  exit 1
fi
if [ "$mode" = bench ]; then
  mkdir -p "$build/bench"
  cp "$out/can.json" "$build/bench/can.json"
  echo "run_vm.sh: wrote $build/bench/can.json"
fi
exit 0
