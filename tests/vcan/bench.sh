# bench.sh - the CAN benchmark inside the VM (sourced by in_vm.sh bench):
# frames and bits per cycle from candump captures (classic and CAN FD, in
# lockstep), the bus load they mean at 200/250/500/1000 Hz, and the SYNC
# period jitter of modicasd --clock realtime next to a bare sender of the
# same period (bench/can_sync_sender.c), each captured by candump on vcan0.
# Writes OUT/can.json; run_vm.sh copies it to BUILD/bench/can.json.

BENCH_DIR=/tmp/vcan/bench
mkdir -p "$BENCH_DIR"
bench_ok=1

capture_start() { # FILE
  candump -L -r 8388608 "vcan0,0:0,#FFFFFFFF" > "$1" 2>/dev/null &
  CD_PID=$!
  sleep 0.3
}

bench_run() { # NAME RATE SIMARGS MDARGS SCENARIO
  local name=$1 rate=$2 simargs=$3 mdargs=$4 scn=$5
  local dir="$BENCH_DIR/$name"
  mkdir -p "$dir"
  capture_start "$dir/candump.log"
  if ! vcan_start_sim "$dir" "$simargs"; then
    vcan_stop "$CD_PID"; bench_ok=0; return 1
  fi
  eval "timeout 60 $build/bin/modicasd --hal pa10_can --rate $rate --scenario tests/vcan/scn/$scn \
        --stats-json $dir/stats.json $mdargs" 2> "$dir/modicasd.err"
  echo "  $name: modicasd exit $?; $(grep -h '^pa10_can: vcan0.*cycles' "$dir/modicasd.err")"
  sleep 0.2
  vcan_stop "$SIM_PID"
  vcan_stop "$CD_PID"
  # the start-up SYNC and the three of EXIT and the close are no cycles
  "$build/bin/can_load" --period "$(awk "BEGIN{print 1/$rate}")" --skip-first 1 --skip-last 3 \
    "$dir/candump.log" > "$dir/load.json" || bench_ok=0
}

bare_run() { # NAME RATE SECONDS
  local dir="$BENCH_DIR/$1"
  mkdir -p "$dir"
  capture_start "$dir/candump.log"
  "$build/bin/can_sync_sender" --can vcan0 --rate "$2" --count "$(awk "BEGIN{print int($2 * $3)}")" \
    2> "$dir/sender.err" || bench_ok=0
  sleep 0.2
  vcan_stop "$CD_PID"
  "$build/bin/can_load" --period "$(awk "BEGIN{print 1/$2}")" "$dir/candump.log" > "$dir/load.json" || bench_ok=0
}

echo "== frames per cycle (lockstep, 250 Hz)"
bench_run classic 250 "--lockstep" "--can vcan0,lockstep --clock sim" bench_ls.scn
bench_run fd 250 "--lockstep --fd" "--can vcan0,fd,lockstep --clock sim" bench_ls.scn
for rate in 200 250 500 1000; do
  echo "== SYNC jitter at $rate Hz: modicasd --clock realtime, then a bare sender"
  bench_run "rt_$rate" "$rate" "--priority 70" "--can vcan0 --clock realtime" bench_rt.scn
  bare_run "bare_$rate" "$rate" 2
done

python3 - "$BENCH_DIR" "$out/can.json" <<'PY' || bench_ok=0
import json, os, platform, sys
d, outp = sys.argv[1], sys.argv[2]
def load(name):
    p = os.path.join(d, name, "load.json")
    return json.load(open(p)) if os.path.exists(p) and os.path.getsize(p) else None
def stats(name):
    p = os.path.join(d, name, "stats.json")
    return json.load(open(p)) if os.path.exists(p) and os.path.getsize(p) else None
classic, fd = load("classic"), load("fd")
res = {
    "what": "CAN profile of the PA10-6C (docs/can-profile.md): frames and bits per control "
            "cycle measured from candump captures on vcan0, the bus load they mean, and the "
            "SYNC period jitter of modicasd next to a bare periodic sender",
    "environment": {"kernel": platform.release(), "vm": "virtme-ng, QEMU TCG (no KVM), 2 vCPUs",
                    "note": "vcan has no bit timing: loads are computed from the captured frames "
                            "with hal/can_budget.h (worst-case bit stuffing); jitter is what "
                            "candump's kernel time stamps show inside an emulated VM, far worse "
                            "than a real-time kernel on hardware"},
    "frames_per_cycle": {"classic": classic and classic["frames_per_cycle"],
                         "can_fd": fd and fd["frames_per_cycle"]},
    "bits_per_cycle": {
        "classic_1mbit_worst": classic and classic["classic_1mbit"]["bits_per_cycle_worst"],
        "classic_1mbit_no_stuff": classic and classic["classic_1mbit"]["bits_per_cycle_no_stuff"],
        "note": "SYNC, RPDOs and TPDOs; heartbeats are background load: 'background_bits_per_s'",
    },
    "background_bits_per_s": classic and classic["background"],
    "bus_load_percent": {
        "classic_1mbit": classic and classic["classic_1mbit"]["load_percent_worst"],
        "classic_1mbit_max_rate_hz_at_50_percent": classic and classic["classic_1mbit"]["max_rate_hz_at_50_percent"],
        "can_fd": fd and [{"nominal_bps": x["nominal_bps"], "data_bps": x["data_bps"],
                           "bus_time_per_cycle_us": x["bus_time_per_cycle_us_worst"],
                           "load_percent": x["load_percent_worst"],
                           "max_rate_hz_at_50_percent": x["max_rate_hz_at_50_percent"]}
                          for x in fd["can_fd"]],
    },
    "sync_jitter": {},
    "captures": {"classic": classic, "can_fd": fd},
}
for rate in (200, 250, 500, 1000):
    rt, bare, st = load("rt_%d" % rate), load("bare_%d" % rate), stats("rt_%d" % rate)
    res["sync_jitter"][str(rate)] = {
        "period_s": 1.0 / rate,
        "modicasd": rt and {"cycles": rt["cycles"], "period_median_s": rt["period_s"]["median"],
                            "jitter_p50_s": rt["jitter_s"]["p50"], "jitter_p99_s": rt["jitter_s"]["p99"],
                            "jitter_max_s": rt["jitter_s"]["max"],
                            "executive_overruns": st and st["overruns"],
                            "executive_cycles": st and st["cycles"],
                            "faults_at_end": st and st["faults"],
                            "wakeup_late_p99_s": st and st["late_p99_s"]},
        "bare_sender": bare and {"cycles": bare["cycles"], "period_median_s": bare["period_s"]["median"],
                                 "jitter_p50_s": bare["jitter_s"]["p50"], "jitter_p99_s": bare["jitter_s"]["p99"],
                                 "jitter_max_s": bare["jitter_s"]["max"]},
    }
json.dump(res, open(outp, "w"), indent=2)
print(json.dumps({k: res[k] for k in ("frames_per_cycle", "bits_per_cycle", "bus_load_percent")}, indent=1))
for r, v in res["sync_jitter"].items():
    m, b = v["modicasd"], v["bare_sender"]
    print("%5s Hz: modicasd p50 %s p99 %s | bare p50 %s p99 %s" % (
        r, m and "%.6f" % m["jitter_p50_s"], m and "%.6f" % m["jitter_p99_s"],
        b and "%.6f" % b["jitter_p50_s"], b and "%.6f" % b["jitter_p99_s"]))
PY

if [ $bench_ok -eq 1 ] && [ -s "$out/can.json" ]; then
  echo "PASS bench" > "$out/status"
  exit 0
fi
echo "FAIL bench" > "$out/status"
exit 1
