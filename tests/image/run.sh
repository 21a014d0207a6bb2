#!/bin/bash
# tests/image/run.sh [IMAGE] - make image-test: boots the flashable image in
# QEMU (TCG, UEFI by OVMF, 2 CPUs, 2 GiB) with two emulated SJA1000 CAN
# controllers (kvaser_pci) on one virtual bus, logs in on the serial console
# and runs tests/image/in_guest.sh there (docs/deployment.md, "Testing the
# image"). The image file is never written (the disk is a snapshot).
#
# Writes build/image-test/: console.log (all the guest printed), console.json
# (boot time), out/ (what the guest wrote: checks.txt, candump.log, ...),
# report.json (boot time, bus load, the checks, check-rt) and prints one line
# per check and a summary. Needs qemu-system-x86, ovmf, python3.
# Exit codes: 0 every check passed, 1 a check failed, 2 no image or tools.
set -uo pipefail
TOP=$(cd "$(dirname "$0")/../.." && pwd)
IMG=${1:-$TOP/build/image/modicas-rt.img}
OUT=${IMAGE_TEST_OUT:-$TOP/build/image-test}
CAN_LOAD=${CAN_LOAD:-$TOP/build/bin/can_load}
OVMF_CODE=/usr/share/OVMF/OVMF_CODE_4M.fd
OVMF_VARS=/usr/share/OVMF/OVMF_VARS_4M.fd
case "${1:-}" in -h|--help) sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;; esac
[ -f "$IMG" ] || { echo "image-test: no image $IMG (make image)" >&2; exit 2; }
for f in "$OVMF_CODE" "$OVMF_VARS"; do [ -f "$f" ] || { echo "image-test: $f missing (apt-get install ovmf)" >&2; exit 2; }; done
command -v qemu-system-x86_64 >/dev/null || { echo "image-test: qemu-system-x86_64 missing" >&2; exit 2; }

rm -rf "$OUT"; mkdir -p "$OUT/share/out"
cp "$TOP/tests/image/in_guest.sh" "$TOP/tests/image/ptp.txt" "$TOP/config/cyclonedds-loopback.xml" "$OUT/share/"
cp "$OVMF_VARS" "$OUT/ovmf_vars.fd"
QEMU="qemu-system-x86_64 -machine q35 -accel tcg -cpu max -smp 2 -m 2048
 -drive if=pflash,format=raw,unit=0,readonly=on,file=$OVMF_CODE
 -drive if=pflash,format=raw,unit=1,file=$OUT/ovmf_vars.fd
 -drive file=$IMG,format=raw,if=virtio,snapshot=on
 -object can-bus,id=canbus0
 -device kvaser_pci,canbus=canbus0 -device kvaser_pci,canbus=canbus0
 -nic user,model=virtio-net-pci,restrict=on
 -virtfs local,path=$OUT/share,mount_tag=modicas_test,security_model=none
 -display none -monitor none -serial stdio -no-reboot"
echo "== image test: booting $(basename "$IMG") in QEMU (TCG); the console goes to $OUT/console.log"
t0=$(date +%s)
python3 "$TOP/tests/image/console.py" --qemu "$QEMU" --log "$OUT/console.log" --out "$OUT"
crc=$?
echo "== image test: QEMU done after $(( $(date +%s) - t0 )) s (console.py exit $crc)"

load_json=null
if [ -s "$OUT/share/out/candump.log" ] && [ -x "$CAN_LOAD" ]; then
    "$CAN_LOAD" --skip-first 1 --skip-last 3 "$OUT/share/out/candump.log" > "$OUT/can_load.json" 2> "$OUT/can_load.err" \
        && load_json=$OUT/can_load.json
fi
python3 - "$OUT" "$load_json" "$(( $(date +%s) - t0 ))" <<'PY'
import json, os, re, sys
out, load_path, wall = sys.argv[1], sys.argv[2], int(sys.argv[3])
g = os.path.join(out, "share", "out")
def read(name, default=""):
    try:
        return open(os.path.join(g, name)).read()
    except OSError:
        return default
checks = []
for line in read("checks.txt").splitlines():
    word, _, rest = line.partition(" ")
    checks.append({"name": rest.split(":")[0], "ok": word == "PASS", "line": line})
con = {}
try:
    con = json.load(open(os.path.join(out, "console.json")))
except (OSError, ValueError):
    pass
checks.insert(0, {"name": "console_login", "ok": bool(con.get("login_ok")), "line": "console login (root, forced password change)"})
# the PTP's goal (tests/image/ptp.txt; pa10-sim starts at 0 30 90 0 60 0, so a PTP
# that never ran fails this): GET joints against it (tolerance as the vcan realtime case)
home = [10, 20, 80, 10, 50, 10]
try:
    q = json.loads(read("get_joints.json"))["q_deg"]
    err = max(abs(a - b) for a, b in zip(q, home))
    checks.append({"name": "get_joints_at_the_ptp_goal", "ok": len(q) == 6 and err < 0.06, "line": f"GET joints {q}, max |q - goal| = {err:.4f} deg"})
except (ValueError, KeyError, TypeError):
    checks.append({"name": "get_joints_at_the_ptp_goal", "ok": False, "line": "GET joints: no JSON"})
load = None
if load_path != "null":
    lj = json.load(open(load_path))
    per = lj["period_s"]["median"]
    bits = lj["classic_1mbit"]["bits_per_cycle_worst"]
    bg = lj["background"]["bits_per_s_worst"]
    load = {"rate_hz": round(1 / per, 2), "bits_per_cycle_worst": bits,
            "bus_load_percent_at_run_rate": round(100 * (bits / per + bg) / 1e6, 2),
            "bus_load_percent_at_1khz_classic": lj["classic_1mbit"]["load_percent_worst"]["1000"],
            "frames_per_cycle": lj["frames_per_cycle"]["all"], "cycles": lj["cycles"],
            "sync_jitter_s": lj["jitter_s"]}
    checks.append({"name": "bus_cycles", "ok": lj["cycles"] >= 50 and lj["frames_per_cycle"]["all"] >= 13, "line": f"{lj['cycles']:.0f} cycles on the bus, {lj['frames_per_cycle']['all']:.2f} frames per cycle"})
else:
    checks.append({"name": "bus_cycles", "ok": False, "line": "no candump capture (or can_load failed)"})
m = re.search(r"=\s*([0-9.]+)s\s*$", read("systemd-analyze.txt").splitlines()[0] if read("systemd-analyze.txt") else "")
rt = read("check_rt_rc").strip()
report = {"boot_s_to_login": con.get("boot_s"), "systemd_analyze": read("systemd-analyze.txt").strip(),
          "kernel": read("uname.txt").strip(), "bus": load, "check_rt_rc": rt or None,
          "check_rt": read("check_rt.txt").strip() or None, "wall_s": wall,
          "checks": checks, "passed": all(c["ok"] for c in checks) and con.get("guest_rc") == 0}
json.dump(report, open(os.path.join(out, "report.json"), "w"), indent=1)
for c in checks:
    print(("  ok   " if c["ok"] else "  FAIL ") + re.sub(r"^(PASS|FAIL) ", "", c["line"]))
print(f"== image test: boot to login {con.get('boot_s')} s; {report['systemd_analyze'].splitlines()[0] if report['systemd_analyze'] else 'no systemd-analyze'}")
if load:
    print(f"== image test: bus load {load['bus_load_percent_at_run_rate']} % at {load['rate_hz']} Hz, 1 Mbit/s ({load['bits_per_cycle_worst']:.0f} bits per cycle worst case)")
print(f"== image test: check-rt: {'not in this modicasd' if rt == 'absent' else 'exit ' + rt}")
print("== image test: " + ("PASS" if report["passed"] else "FAIL") + f" ({sum(c['ok'] for c in checks)} of {len(checks)} checks, {wall} s)")
sys.exit(0 if report["passed"] else 1)
PY
