#!/bin/bash
# tests/image/in_guest.sh OUT - the image test inside the booted image (as
# root, typed on its serial console by console.py; this file and its
# companions come in on the 9p share /mnt). Writes into OUT (on the share):
# checks.txt (PASS/FAIL NAME per check), the facts the host side evaluates
# (get_*.json, candump.log, check_rt.*, systemd-analyze.txt, ...), and the
# logs. Exit code 0 if every check here passed, 1 otherwise.
#
# What it does: both kvaser_pci controllers (one emulated bus) are there
# with the SJA1000 driver; can0 was brought up by the image (service) at
# 1 Mbit/s; can1 is brought up here for pa10-sim; modicasd.service, enabled
# and started at boot, is restarted at 25 Hz (TCG is many times slower than
# a PC) and drives pa10-sim through can0 -> QEMU's bus -> can1; the modicas
# CLI of modicas-host runs a PTP away from the start pose and GETs; check-rt if
# modicasd has it.
set -u
out=$1
share=$(dirname "$0")
mkdir -p "$out"
: > "$out/checks.txt"
ok=1
pass() { echo "PASS $1" >> "$out/checks.txt"; }
flunk() { echo "FAIL $1${2:+: $2}" >> "$out/checks.txt"; ok=0; }
check() { local n=$1; shift; if "$@" >> "$out/commands.log" 2>&1; then pass "$n"; else flunk "$n"; fi; }
exec 3>&2 2>> "$out/guest.err"

# ---- the system as it booted ---------------------------------------------------------------
uname -a > "$out/uname.txt"
check realtime_kernel grep -qx 1 /sys/kernel/realtime
systemd-analyze time > "$out/systemd-analyze.txt" 2>&1
systemctl --no-pager list-units --failed > "$out/failed-units.txt" 2>&1
check service_enabled test "$(systemctl is-enabled modicasd.service)" = enabled
check service_started_at_boot test -n "$(systemctl show -p InvocationID --value modicasd.service)"
systemctl --no-pager status modicasd.service > "$out/modicasd.boot-status.txt" 2>&1
check firstboot_done test -e /var/lib/modicas/firstboot-done
check ssh_host_key test -s /etc/ssh/ssh_host_ed25519_key
check machine_id test -s /etc/machine-id
check esp_mounted mountpoint -q /boot/efi
journalctl --no-pager -b -u boot-efi.mount -u modicas-firstboot.service > "$out/esp-firstboot.journal" 2>&1
check esp_has_the_kernel test -s "/boot/efi/modicas/vmlinuz-$(uname -r)"
networkctl --no-pager status > "$out/network.txt" 2>&1
check ethernet_by_dhcp sh -c "ip -4 -o addr show | grep -v ' lo ' | grep -q 'inet '"

# ---- both controllers on the SJA1000 driver ------------------------------------------------
for i in can0 can1; do
    drv=$(basename "$(readlink -f /sys/class/net/$i/device/driver 2>/dev/null)" 2>/dev/null)
    if [ "$drv" = kvaser_pci ]; then pass "${i}_kvaser_pci"; else flunk "${i}_kvaser_pci" "driver '$drv'"; fi
done
lsmod | grep -E 'kvaser|sja1000|can' > "$out/lsmod.txt"
ip -details link show can0 > "$out/can0.boot.txt" 2>&1
check can0_up_1mbit_by_the_image sh -c "grep -q 'state UP\|,UP' $out/can0.boot.txt && grep -q 'bitrate 1000000' $out/can0.boot.txt"
ip link set can1 down 2>/dev/null
check can1_up sh -c 'ip link set can1 type can bitrate 1000000 restart-ms 100 && ip link set can1 txqueuelen 128 up'
# QEMU's bus carries a frame the moment it is written (no bit time): the
# receiving SJA1000's 64-byte FIFO (4-5 frames) overruns whenever the guest,
# under TCG, takes its interrupt late. As the vcan VM's SJA1000 cases do
# (tests/vcan/kvaser.sh): both controllers' interrupts, the service and
# pa10-sim on one vCPU (CPU 1), so that an interrupt is taken as soon as a
# frame is written; and the bus in lockstep (the master sends the next SYNC
# once every drive has answered the last one), since TCG cannot keep a real
# period. (A token-bucket qdisc spacing the frames was tried before: the
# PTP still latched DRIVE faults.) A real bus and a real PC need none of this.
# On PREEMPT_RT the handlers are threads (irq/N-canX, SCHED_FIFO 50): pa10-sim
# at 70 would keep them off the CPU while it answers a SYNC with a burst of
# TPDOs, so they go to 90, above every program (as on a real RT PC: the CAN
# controller's interrupt thread above the cycle).
for i in can0 can1; do
    irq=$(cat "/sys/class/net/$i/device/irq")
    check "${i}_irq_on_cpu1" sh -c "echo 2 > /proc/irq/$irq/smp_affinity"
    for t in $(pgrep "^irq/$irq-"); do
        check "${i}_irq_thread_fifo90" chrt -f -p 90 "$t"
    done
done
# Still, one controller's interrupt thread sends a whole burst (pa10-sim's
# TPDOs for a SYNC) before the other's drains its FIFO (both at 90, FIFO
# order): a token bucket spaces the frames (16 bytes each in the kernel) by
# 1 ms (128 kbit/s), so the receiver has 4 ms before its FIFO is full; the
# lockstep master waits for the slower bus (15.5 frames per cycle: 25 Hz).
for i in can0 can1; do
    check "${i}_paced" tc qdisc replace dev "$i" root tbf rate 128kbit burst 16 limit 1600
done

# ---- the service, at a rate TCG can keep, commands over loopback DDS ------------------------
systemctl stop modicasd.service
mkdir -p /run/modicas-test /run/systemd/system/modicasd.service.d
cp "$share/cyclonedds-loopback.xml" /run/modicas-test/cyclonedds.xml
export CYCLONEDDS_URI=file:///run/modicas-test/cyclonedds.xml
printf '[Service]\nEnvironment=CYCLONEDDS_URI=%s\nCPUAffinity=1\n' "$CYCLONEDDS_URI" \
    > /run/systemd/system/modicasd.service.d/50-image-test.conf
cp /etc/modicas/modicasd.ini "$out/modicasd.ini.orig"
sed -i -e 's/^rate_hz *=.*/rate_hz = 25 ; image test under TCG/' \
    -e 's/^clock *=.*/clock = sim ; image test under TCG: lockstep with the drives/' \
    -e 's/^pace *=.*/pace = 1/' \
    -e 's/^can *= *can0.*/can = can0,lockstep ; image test under TCG/' \
    -e 's/^hpl_nav_timeout_ms *=.*/hpl_nav_timeout_ms = 0 ; no camera on pa10_can; 25 Hz is below its floor/' /etc/modicas/modicasd.ini
# the host's liveliness lease: TCG stalls a guest process for longer than the default 0.5 s
echo 'MODICASD_ARGS="--host-lease 5"' > /etc/default/modicasd
systemctl daemon-reload
systemctl reset-failed modicasd.service
candump -L -r 8388608 'can1,0:0,#FFFFFFFF' > /tmp/candump.log 2>/dev/null &
cd_pid=$!
rm -f /tmp/sim.ready
# pa10-sim at SCHED_FIFO 70, as the vcan realtime case: the drives must answer SDOs within
# modicasd's 500 ms in a guest that TCG on a loaded machine runs many times slower
taskset -c 1 pa10-sim --can can1 --lockstep --priority 70 --sync-timeout 2 --ready /tmp/sim.ready -v 2> "$out/pa10-sim.err" &
sim_pid=$!
for _ in $(seq 100); do [ -e /tmp/sim.ready ] && break; sleep 0.2; done
check pa10_sim_ready test -e /tmp/sim.ready
t_start=$(date +%s.%N)
check service_starts_on_the_drives timeout 300 systemctl start modicasd.service
sleep 5
check service_active test "$(systemctl is-active modicasd.service)" = active
t_host=$(date +%s.%N)
active() { [ "$(systemctl is-active modicasd.service)" = active ]; }
active && timeout 300 modicas --connect-timeout 60 --timeout 60 run "$share/ptp.txt" > "$out/host_run.log" 2>&1
echo $? > "$out/host_rc"
check host_ptp test "$(cat "$out/host_rc")" = 0
t_host_end=$(date +%s.%N)
active && modicas --connect-timeout 60 --json get joints > "$out/get_joints.json" 2>> "$out/host_run.log"
check host_get_joints test $? = 0
active && modicas --connect-timeout 60 --json get state > "$out/get_state.json" 2>> "$out/host_run.log"
active && modicas --connect-timeout 60 --json get tcp > "$out/get_tcp.json" 2>> "$out/host_run.log"
check service_still_active test "$(systemctl is-active modicasd.service)" = active
echo "{\"service_start_s\": $t_start, \"host_start_s\": $t_host, \"host_end_s\": $t_host_end}" > "$out/times.json"
ip -details -statistics link show can0 > "$out/can0.txt" 2>&1
ip -details -statistics link show can1 > "$out/can1.txt" 2>&1
check can0_error_active grep -q 'state ERROR-ACTIVE' "$out/can0.txt"
systemctl stop modicasd.service
journalctl --no-pager -b -u modicasd.service > "$out/modicasd.journal" 2>&1
kill "$sim_pid" "$cd_pid" 2>/dev/null; wait "$sim_pid" "$cd_pid" 2>/dev/null
cp /tmp/candump.log "$out/candump.log"

# ---- check-rt (when this modicasd has it) ------------------------------------------------------
if modicasd --help 2>&1 | grep -q -- '--check-rt'; then
    modicasd --config /etc/modicas/modicasd.ini --check-rt --json > "$out/check_rt.json" 2> "$out/check_rt.err"
    echo $? > "$out/check_rt_rc"
    quick=""; modicasd --help 2>&1 | grep -q -- '--check-seconds' && quick="--check-seconds 0"
    modicasd --config /etc/modicas/modicasd.ini --check-rt $quick > "$out/check_rt.txt" 2>&1
else
    echo absent > "$out/check_rt_rc"
fi
exec 2>&3
grep -c PASS "$out/checks.txt" | sed 's/^/guest checks passed: /'
grep FAIL "$out/checks.txt"
[ $ok = 1 ]
