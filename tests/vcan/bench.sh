# bench.sh - the CAN benchmark inside the VM (sourced by in_vm.sh bench):
# frames and bits per cycle from candump captures (classic and CAN FD, in
# lockstep), the bus load they mean at 200/250/500/1000/2000 Hz, and the SYNC
# period jitter of modicasd --clock realtime next to a bare sender of the
# same period (bench/can_sync_sender.c), each captured by candump on vcan0;
# for both profiles (per joint, classic and CAN FD; multi-axis, CAN FD).
# "profiles" has one entry per profile and data rate, measured from the
# capture and computed here from the profile's frame list (ISO 11898-1,
# written again in Python, not read from hal/can_budget.c): they must agree.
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
bench_run maxis 250 "--lockstep --fd --multi-axis" "--can vcan0,fd,lockstep,multi_axis --clock sim" \
  bench_ls.scn
echo "== frames per cycle (lockstep, 2 kHz: the FT sample with every second SYNC)"
bench_run fd_2k 2000 "--lockstep --fd" "--can vcan0,fd,lockstep --clock sim" bench_ls.scn
bench_run maxis_2k 2000 "--lockstep --fd --multi-axis" \
  "--can vcan0,fd,lockstep,multi_axis --clock sim" bench_ls.scn
for rate in 250 500 1000 2000; do
  echo "== SYNC jitter at $rate Hz, multi-axis profile: modicasd --clock realtime"
  bench_run "rt_maxis_$rate" "$rate" "--priority 70 --fd --multi-axis" \
    "--can vcan0,fd,multi_axis --clock realtime" bench_rt.scn
done
bare_run bare_2000 2000 2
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
classic, fd, maxis = load("classic"), load("fd"), load("maxis")
fd_2k, maxis_2k = load("fd_2k"), load("maxis_2k")

# The profiles' cycles, frame by frame: (bytes, fd) per cyclic frame.
PROFILE_FRAMES = {
    "per_joint_classic": [(1, False)] + [(8, False)] * 6 + [(8, False)] * 6 + [(8, False)] * 2,
    "per_joint_fd": [(1, True), (48, True)] + [(8, True)] * 6 + [(16, True)],
    "multi_axis_fd": [(1, True), (32, True), (48, True), (16, True)],
}
FT_FRAME = {"per_joint_classic": None, "per_joint_fd": (16, True), "multi_axis_fd": (16, True)}
def classic_bits(n):  # 11-bit id, IFS included, worst-case stuffing
    return 47 + 8 * n + (34 + 8 * n - 1) // 4
def fd_bits(n):  # (nominal, data) bits with BRS, worst-case dynamic stuffing
    crc, fixed = (17, 6) if n <= 16 else (21, 7)
    stuff_all, stuff_arb = (17 + 5 + 8 * n - 1) // 4, (17 - 1) // 4
    return 29 + stuff_arb, 5 + 8 * n + 4 + crc + fixed + 1 + stuff_all - stuff_arb
def cycle(name, data_bps, rate):
    # above 1 kHz (CAN FD) the FT sample answers every n-th SYNC: n x period >= 1 ms
    every = 1
    if FT_FRAME[name] and rate > 1000:
        every = -(-rate // 1000)
    nom = dat = frames = 0.0
    for f in PROFILE_FRAMES[name]:
        w = 1.0 / every if f == FT_FRAME[name] else 1.0
        n, is_fd = f
        frames += w
        if is_fd:
            a, b = fd_bits(n); nom += w * a; dat += w * b
        else:
            nom += w * classic_bits(n)
    return frames, nom + dat, nom / 1e6 + dat / data_bps
def computed(name, data_bps):
    f, bits, t = cycle(name, data_bps, 1000)
    f2, bits2, t2 = cycle(name, data_bps, 2000)
    return {"frames_per_cycle": f, "bits_per_cycle": bits,
            "bus_time_per_cycle_us": round(t * 1e6, 2),
            "load_pct": {str(r): round(100 * cycle(name, data_bps, r)[2] * r, 2)
                         for r in (250, 500, 1000, 2000)},
            "at_2000hz": {"frames_per_cycle": f2, "bits_per_cycle": bits2,
                          "bus_time_per_cycle_us": round(t2 * 1e6, 2)}}
profiles, agree = {}, True
def cyclic(cap):
    f = cap["frames_per_cycle"]
    return f["sync"] + f["rpdo"] + f["tpdo"]
for base, cap, cap2, is_fd in (("per_joint_classic", classic, classic, False),
                               ("per_joint_fd", fd, fd_2k, True),
                               ("multi_axis_fd", maxis, maxis_2k, True)):
    if not cap or not cap2:
        agree = False
        continue
    rates = [x for x in cap["can_fd"]] if is_fd else [None]
    for i, x in enumerate(rates):
        if is_fd:
            name = "%s_%dmbit" % (base, x["data_bps"] / 1e6)
            bits = cap["as_sent"]["nominal_bits_per_cycle_worst"] + cap["as_sent"]["data_bits_per_cycle_worst"]
            lp = x["load_percent_worst"]
            data_bps = x["data_bps"]
        else:
            name = base + "_1mbit"
            bits = cap["classic_1mbit"]["bits_per_cycle_worst"]
            lp = cap["classic_1mbit"]["load_percent_worst"]
            data_bps = 1e6
        c = computed(base, data_bps)
        lpct = {r: lp[r] for r in ("250", "500", "1000")}
        at2 = None
        if is_fd:
            # 2 kHz from its own capture (the FT with every second SYNC)
            x2 = cap2["can_fd"][i]
            lpct["2000"] = x2["load_percent_worst"]["2000"]
            at2 = {"frames_per_cycle": round(cyclic(cap2), 4),
                   "bits_per_cycle": cap2["as_sent"]["nominal_bits_per_cycle_worst"] +
                                     cap2["as_sent"]["data_bits_per_cycle_worst"],
                   "bus_time_per_cycle_us": x2["bus_time_per_cycle_us_worst"]}
        else:
            lpct["2000"] = lp["2000"]
        e = {"fd": is_fd, "data_bps": int(data_bps), "nominal_bps": 1000000,
             "frames_per_cycle": round(cyclic(cap), 4), "bits_per_cycle": bits,
             "load_pct": lpct, "computed": c}
        if at2:
            e["at_2000hz"] = at2
        ok = (abs(e["frames_per_cycle"] - c["frames_per_cycle"]) < 1e-9 and
              abs(bits - c["bits_per_cycle"]) < 0.05 and
              all(abs(e["load_pct"][r] - c["load_pct"][r]) <= 0.011 for r in e["load_pct"]) and
              (not at2 or abs(at2["frames_per_cycle"] - c["at_2000hz"]["frames_per_cycle"]) < 0.01))
        e["measured_equals_computed"] = ok
        agree = agree and ok
        profiles[name] = e
res = {
    "profiles": profiles,
    "profiles_note": "measured: the cyclic frames (SYNC, RPDO, TPDO) of candump captures on vcan0 "
                     "(lockstep; 250 Hz, and 2000 Hz for load_pct['2000'] and at_2000hz of CAN FD, "
                     "where the FT sample answers every second SYNC), their worst-case bit lengths, "
                     "arbitration 1 Mbit/s; computed: the same from the profile's frame list; "
                     "load_pct = bus time per cycle x rate",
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
    "sync_jitter_multi_axis": {},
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
for rate in (250, 500, 1000, 2000):
    rt, st = load("rt_maxis_%d" % rate), stats("rt_maxis_%d" % rate)
    bare = load("bare_%d" % rate)
    res["sync_jitter_multi_axis"][str(rate)] = {
        "period_s": 1.0 / rate,
        "modicasd": rt and {"cycles": rt["cycles"], "period_median_s": rt["period_s"]["median"],
                            "jitter_p50_s": rt["jitter_s"]["p50"], "jitter_p99_s": rt["jitter_s"]["p99"],
                            "jitter_max_s": rt["jitter_s"]["max"],
                            "executive_overruns": st and st["overruns"],
                            "executive_cycles": st and st["cycles"],
                            "faults_at_end": st and st["faults"]},
        "bare_sender": bare and {"jitter_p50_s": bare["jitter_s"]["p50"],
                                 "jitter_p99_s": bare["jitter_s"]["p99"]},
    }
json.dump(res, open(outp, "w"), indent=2)
for n, e in profiles.items():
    print("%-26s %5.2f frames %7.1f bits  load %% 250/500/1000/2000 Hz: %s  (computed %s)%s" % (
        n, e["frames_per_cycle"], e["bits_per_cycle"], "/".join("%.1f" % e["load_pct"][r] for r in e["load_pct"]),
        "/".join("%.1f" % e["computed"]["load_pct"][r] for r in e["computed"]["load_pct"]),
        "" if e["measured_equals_computed"] else "  MISMATCH"))
for r, v in res["sync_jitter_multi_axis"].items():
    m = v["modicasd"]
    print("multi-axis %5s Hz: modicasd p50 %s p99 %s overruns %s" % (
        r, m and "%.6f" % m["jitter_p50_s"], m and "%.6f" % m["jitter_p99_s"], m and m["executive_overruns"]))
if not agree:
    print("bench.sh: measured and computed bus figures differ (or a capture is missing)")
    sys.exit(1)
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
