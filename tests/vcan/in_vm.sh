#!/bin/bash
# in_vm.sh - runs inside the virtme-ng VM (started by run_vm.sh): sets up
# vcan0, runs the test cases (tests/vcan/cases.sh) or the benchmark
# (tests/vcan/bench.sh), writes OUT/status ("PASS n" or "FAIL ...") and
# exits non-zero on any failure. Everything it prints also goes to OUT/log.
#
#   in_vm.sh test|bench|experiments ROOT BUILD OUT
set -u
mode=$1 root=$2 build=$3 out=$4
cd "$root" || exit 1
exec > >(tee -a "$out/log") 2>&1
echo
echo "in_vm.sh: kernel $(uname -r), $(nproc) CPUs, mode $mode, up $(cut -d' ' -f1 /proc/uptime) s"
echo "FAIL setup" > "$out/status"
if ! { modprobe vcan && ip link add dev vcan0 type vcan && ip link set up vcan0; }; then
  echo "in_vm.sh: could not set up vcan0"
  exit 1
fi
echo "in_vm.sh: $(ip -br link show vcan0)"
source tests/vcan/lib.sh
source tests/vcan/kvaser.sh
case "$mode" in
  test) source tests/vcan/cases.sh; vcan_finish ;;
  bench) source tests/vcan/bench.sh ;;
  experiments) source tests/vcan/experiments.sh ;;
esac
