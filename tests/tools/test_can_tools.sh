#!/usr/bin/env bash
# test_can_tools.sh - the CAN programs on the command line, without CAN:
# pa10-sim's usage and fault lines, modicasd --hal pa10_can's errors, and
# can_load's figures on a synthetic capture of one profile cycle.
#   bash tests/tools/test_can_tools.sh BIN_DIR
set -uo pipefail
bin=${1:-build/bin}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0
check() { # NAME EXPECTED_RC CMD... : runs CMD, compares its exit code, keeps its output
  local name=$1 want=$2; shift 2
  "$@" > "$tmp/out" 2>&1
  local rc=$?
  if [ "$rc" -eq "$want" ]; then echo "  ok    $name"; else
    echo "  FAIL  $name: exit $rc, expected $want"; sed 's/^/        /' "$tmp/out" | head -5
    fails=$((fails + 1)); fi
}
says() { # NAME REGEX : the last output matches
  if grep -Eq -e "$2" "$tmp/out"; then echo "  ok    $1"; else
    echo "  FAIL  $1: no /$2/ in:"; sed 's/^/        /' "$tmp/out" | head -5; fails=$((fails + 1)); fi
}

echo "== CAN tools"
check "pa10-sim --help" 0 "$bin/pa10-sim" --help
says "pa10-sim --help names the fault lines" "heartbeat-stop NODE"
says "pa10-sim --help names the control socket" "--control PATH"
check "pa10-sim without --can" 2 "$bin/pa10-sim"
says "pa10-sim says --can is required" "--can IFACE is required"
check "pa10-sim with a bad fault line" 2 "$bin/pa10-sim" --can vcan0 --inject 'at 1 melt S1'
says "pa10-sim names the bad fault" "unknown fault 'melt'"
printf 'at 0.5 emcy S2 0x2310\nat 1 silent X9\n' > "$tmp/faults"
check "pa10-sim with a bad fault file" 2 "$bin/pa10-sim" --can vcan0 --inject-file "$tmp/faults"
says "pa10-sim names the file and the line" "faults:2: silent: 'X9' is not a node"
check "pa10-sim with a negative FT noise" 2 "$bin/pa10-sim" --can vcan0 --fts-noise -1
says "pa10-sim names the option" "--fts-noise: '-1' is not a sigma"
check "pa10-sim on an interface that does not exist" 1 "$bin/pa10-sim" --can nosuchcan0
says "pa10-sim names the failed call" "(socket|ioctl SIOCGIFINDEX)\\(nosuchcan0\\)"
printf '@1 EXIT\n' > "$tmp/x.scn"
check "modicasd --hal pa10_can with an unknown CAN option" 3 \
  "$bin/modicasd" --hal pa10_can --can vcan0,bogus --scenario "$tmp/x.scn"
says "modicasd names the option" "unknown CAN option 'bogus'"
check "modicasd --hal pa10_can on an interface that does not exist" 3 \
  "$bin/modicasd" --hal pa10_can --can nosuchcan0 --scenario "$tmp/x.scn"
says "modicasd names the interface" "nosuchcan0"
check "modicasd --help lists pa10_can" 0 "$bin/modicasd" --help
says "the HAL list has pa10_can" "pa10_can"

# one classic cycle of the profile, 100 times at 250 Hz, and heartbeats
python3 - > "$tmp/cycle.log" <<'PY'
t = 1000.0
for k in range(100):
    t = 1000.0 + k * 0.004
    for n in range(1, 7): print("(%.6f) vcan0 %03X#%s" % (t, 0x200 + n, "00" * 8))
    print("(%.6f) vcan0 080#%02X" % (t + 1e-4, k % 240 + 1))
    for n in range(1, 7): print("(%.6f) vcan0 %03X#%s" % (t + 2e-4, 0x180 + n, "55" * 8))
    print("(%.6f) vcan0 190#%s" % (t + 3e-4, "00" * 8)); print("(%.6f) vcan0 290#%s" % (t + 3e-4, "00" * 8))
PY
check "can_load on a synthetic capture" 0 "$bin/can_load" --period 0.004 "$tmp/cycle.log"
says "15 frames per cycle" '"all": 15.0000'
says "1955 bits per cycle at 1 Mbit/s (docs/can-profile.md)" '"bits_per_cycle_worst": 1955.0'
says "48.9 % at 250 Hz" '"250": 48.88'
says "no jitter in a perfect capture" '"p99": 0.000000000'
# one cycle of the multi-axis profile (CAN FD): RPDO 0x201 (32 bytes), SYNC,
# TPDO 0x181 (48 bytes), FT 0x190 (16 bytes); the figures by hand from
# ISO 11898-1 (docs/can-profile.md, "The multi-axis profile"): per frame 33
# nominal bits at 1 Mbit/s; data phase 44 (1 byte), 359 (32), 519 (48),
# 194 (16) bits: 5 Mbit/s 41.8 + 104.8 + 136.8 + 71.8 = 355.2 us
python3 - > "$tmp/maxis.log" <<'PY'
for k in range(100):
    t = 1000.0 + k * 0.001
    print("(%.6f) vcan0 201##1%s" % (t, "00" * 32))
    print("(%.6f) vcan0 080##1%02X" % (t + 1e-5, k % 240 + 1))
    print("(%.6f) vcan0 181##1%s" % (t + 2e-5, "55" * 48))
    print("(%.6f) vcan0 190##1%s" % (t + 3e-5, "00" * 16))
PY
check "can_load on a multi-axis capture" 0 "$bin/can_load" --period 0.001 "$tmp/maxis.log"
says "4 frames per cycle" '"all": 4.0000'
says "355.2 us per cycle at 5 Mbit/s" '"bus_time_per_cycle_us_worst": 355.20'
says "35.5 % at 1 kHz, 5 Mbit/s" '"1000": 35.52'
says "132 nominal + 1116 data-phase bits per cycle" '"nominal_bits_per_cycle_worst": 132.0, "data_bits_per_cycle_worst": 1116.0'
# at 2 kHz the FT sample comes with every second SYNC (odd counters):
# 8 Mbit/s 38.5 + 77.875 + 97.875 + 57.25 / 2 = 242.875 us, 48.6 % of 500 us
python3 - > "$tmp/maxis2k.log" <<'PY'
for k in range(101):  # 100 cycles between the first and the last SYNC, 50 with the FT
    t = 1000.0 + k * 0.0005
    print("(%.6f) vcan0 201##1%s" % (t, "00" * 32))
    print("(%.6f) vcan0 080##1%02X" % (t + 1e-5, k % 240 + 1))
    print("(%.6f) vcan0 181##1%s" % (t + 2e-5, "55" * 48))
    if k % 2 == 0: print("(%.6f) vcan0 190##1%s" % (t + 3e-5, "00" * 16))
PY
check "can_load on a multi-axis capture at 2 kHz" 0 "$bin/can_load" --period 0.0005 "$tmp/maxis2k.log"
says "3.5 frames per cycle" '"all": 3.5000'
says "242.9 us per cycle at 8 Mbit/s" '"bus_time_per_cycle_us_worst": 242.88'
says "48.6 % at 2 kHz, 8 Mbit/s" '"2000": 48.5[0-9]'
check "can_load needs SYNCs" 1 "$bin/can_load" /dev/null
if [ "$fails" -ne 0 ]; then echo "test_can_tools.sh: $fails FAILED"; exit 1; fi
echo "test_can_tools.sh: all passed"
