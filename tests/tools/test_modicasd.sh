#!/usr/bin/env bash
# test_modicasd.sh - modicasd as a person or a script uses it: help, exit
# codes, error messages, determinism of the CSV telemetry, snapshots, the
# realtime clock. Usage: bash tests/tools/test_modicasd.sh build/bin/modicasd
set -u
BIN=${1:?usage: test_modicasd.sh path/to/modicasd}
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
pass=0
fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }

# --help: exit 0, names the exit codes and the HAL instances
out=$("$BIN" --help); rc=$?
[ $rc -eq 0 ] && ok || bad "--help exit $rc"
grep -q "Exit codes" <<<"$out" && grep -q "mujoco" <<<"$out" && grep -q "ideal" <<<"$out" && ok || bad "--help text"

# usage errors: exit 2
"$BIN" --bogus >/dev/null 2>&1; [ $? -eq 2 ] && ok || bad "unknown option not exit 2"
"$BIN" --rate abc >/dev/null 2>"$TMP/e"; [ $? -eq 2 ] && grep -q "rate" "$TMP/e" && ok || bad "--rate abc"
"$BIN" --clock never >/dev/null 2>&1; [ $? -eq 2 ] && ok || bad "--clock never"
"$BIN" --hal nosuch --max-time 0.01 >/dev/null 2>"$TMP/e"; rc=$?
[ $rc -eq 2 ] && grep -q "known: .*ideal" "$TMP/e" && ok || bad "unknown hal: rc $rc $(cat "$TMP/e")"

# configuration errors name file, line, section and key
printf '[executive]\nrate_hz = 1000\n[limits]\nqd_max_deg_s = 30 30 abc\n' >"$TMP/bad.ini"
"$BIN" --config "$TMP/bad.ini" 2>"$TMP/e"; rc=$?
[ $rc -eq 2 ] && grep -q "bad.ini:4: \[limits\] qd_max_deg_s" "$TMP/e" && ok || bad "bad value: rc $rc $(cat "$TMP/e")"
printf '[executive]\nrate_hz = 1000000\n' >"$TMP/bad2.ini"
"$BIN" --config "$TMP/bad2.ini" 2>"$TMP/e"; [ $? -eq 2 ] && grep -q "bad2.ini:2: \[executive\] rate_hz: .*outside" "$TMP/e" && ok || bad "out of range: $(cat "$TMP/e")"
printf '[nosuch]\nkey = 1\n' >"$TMP/bad3.ini"
"$BIN" --config "$TMP/bad3.ini" 2>"$TMP/e"; [ $? -eq 2 ] && grep -q "unknown key" "$TMP/e" && ok || bad "unknown key: $(cat "$TMP/e")"
"$BIN" --config "$TMP/none.ini" 2>"$TMP/e"; [ $? -eq 2 ] && grep -q "cannot open" "$TMP/e" && ok || bad "missing config"
# the documented example is valid
"$BIN" --config "$(dirname "$0")/../../config/modicasd.ini" --hal ideal --max-time 0.01 2>/dev/null; rc=$?
[ $rc -le 1 ] && ok || bad "config/modicasd.ini rejected (rc $rc)"

# scenario errors name file and line
printf '@0 INIT\n@5 PTP 0 30 90\n' >"$TMP/bad.scn"
"$BIN" --hal ideal --scenario "$TMP/bad.scn" 2>"$TMP/e"; [ $? -eq 2 ] && grep -q "bad.scn:2: PTP needs 6 numbers" "$TMP/e" && ok || bad "bad scenario: $(cat "$TMP/e")"

# a run on the plant: exit 0 at EXIT, telemetry has one row per cycle
cat >"$TMP/run.scn" <<'SCN'
@0 INIT
@1 START
@2 UNLOCK
@200 PTP 10 35 85 5 55 -10 wait
done LIN 60 600 340 -180 0 10 wait
done+0.1 GET joints
+0.1 EXIT
SCN
"$BIN" --hal mujoco --scenario "$TMP/run.scn" --telemetry-out "$TMP/a.csv" --ack-log "$TMP/acks" \
  --snapshot "$TMP/arm.png" 2>"$TMP/e"; rc=$?
[ $rc -eq 0 ] && ok || bad "plant run exit $rc: $(cat "$TMP/e")"
head -1 "$TMP/a.csv" | grep -q "^tick,time_s,state,substate" && ok || bad "CSV header"
rows=$(($(wc -l <"$TMP/a.csv") - 1)); last=$(tail -1 "$TMP/a.csv" | cut -d, -f1)
[ "$rows" -eq $((last + 1)) ] && ok || bad "CSV rows $rows vs last tick $last"
grep -q "TSK-DONE PTP" "$TMP/acks" && grep -q "TSK-DONE LIN" "$TMP/acks" && ok || bad "acks: $(cat "$TMP/acks")"
grep -Eq "CMD-DONE GET data=(-?[0-9.e-]+ ){5}-?[0-9.e-]+$" "$TMP/acks" && ok || bad "GET joints data"
[ -s "$TMP/arm.png" ] && head -c 8 "$TMP/arm.png" | od -An -c | grep -q "P   N   G" && ok || bad "snapshot PNG"

# determinism: the same scenario again gives a byte-identical file
"$BIN" --hal mujoco --scenario "$TMP/run.scn" --telemetry-out "$TMP/b.csv" 2>/dev/null
cmp -s "$TMP/a.csv" "$TMP/b.csv" && ok || bad "telemetry differs between two identical runs"
# ... and a different seed with sensor noise does not
printf '[hal]\nseed = 7\n[sim]\nfts_noise_n = 0.3\n' >"$TMP/noise.ini"
"$BIN" --config "$TMP/noise.ini" --scenario "$TMP/run.scn" --telemetry-out "$TMP/c.csv" 2>/dev/null
cmp -s "$TMP/a.csv" "$TMP/c.csv" && bad "noise did not change the telemetry" || ok

# the realtime clock: a short run ends at EXIT
printf 't=0 INIT\nt=0.05 START\nt=0.1 UNLOCK\nt=0.3 EXIT\n' >"$TMP/rt.scn"
"$BIN" --hal ideal --clock realtime --scenario "$TMP/rt.scn" --stats-json "$TMP/st.json" --max-time 2 2>"$TMP/e"; rc=$?
[ $rc -eq 0 ] && grep -q '"final_state": "EXIT"' "$TMP/st.json" && ok || bad "realtime run rc $rc: $(cat "$TMP/e") $(cat "$TMP/st.json" 2>/dev/null)"

# a run that ends by the time limit with a fault is exit 1
printf '@0 INIT\n@1 START\n@5 FAULT drive 1\n' >"$TMP/f.scn"
"$BIN" --hal ideal --scenario "$TMP/f.scn" --max-time 0.2 2>"$TMP/e"; rc=$?
[ $rc -eq 1 ] && grep -q "DRIVE" "$TMP/e" && ok || bad "fault run rc $rc: $(cat "$TMP/e")"

# --check-rt (docs/check-rt.md): the exit code is the JSON's verdict; every
# documented key is there; a CAN HAL on an interface that is no controller fails.
"$BIN" --check-rt --json --check-seconds 0.2 >"$TMP/crt.json" 2>"$TMP/e"; rc=$?
/usr/bin/python3 - "$TMP/crt.json" "$rc" <<'PY' && ok || bad "check-rt json (rc $rc): $(cat "$TMP/e")"
import json, sys
j = json.load(open(sys.argv[1])); rc = int(sys.argv[2])
keys = ["preempt_rt", "clocksource", "sched_rt_runtime_us", "cpu_dma_latency", "control_cpu",
        "cpu_governor", "isolcpus", "nohz_full", "rcu_nocbs", "smt_sibling", "memlock", "rtprio",
        "can_link", "can_bitrate", "can_restart_ms", "can_txqueuelen", "can_errors", "wakeup_latency"]
assert list(j["checks"]) == keys, list(j["checks"])
failed = [k for k in keys if j["checks"][k]["verdict"] == "fail"]
assert j["failed"] == failed and j["ready"] == (not failed) and rc == (0 if not failed else 1), (rc, failed)
assert all(j["checks"][k]["verdict"] == "skip" for k in keys if k.startswith("can_")), "simulated HAL: CAN skipped"
assert j["checks"]["control_cpu"]["verdict"] == "fail", "rt_cpu = -1 is not ready"
L = j["latency"]
assert L["measured"] and L["samples"] == 200 and 0 <= L["p50_s"] <= L["p99_s"] <= L["max_s"] + 1e-6, L
PY
printf '[executive]\nrt_cpu = 0\n[hal]\ninstance = pa10_can\ncan = lo,lockstep\n' >"$TMP/crt.ini"
"$BIN" --config "$TMP/crt.ini" --check-rt --check-seconds 0 >"$TMP/crt.txt" 2>&1; rc=$?
[ $rc -eq 1 ] && grep -q "^can_link *fail  lo: kind (none) (not a controller)" "$TMP/crt.txt" && grep -q "^not ready: .*can_link" "$TMP/crt.txt" \
  && grep -q "^wakeup_latency *skip" "$TMP/crt.txt" && ok || bad "check-rt on lo: rc $rc $(cat "$TMP/crt.txt")"
"$BIN" --check-rt --check-seconds -1 >/dev/null 2>&1; [ $? -eq 2 ] && ok || bad "--check-seconds -1 not exit 2"
"$BIN" --json --hal ideal --max-time 0.01 >/dev/null 2>&1; [ $? -eq 2 ] && ok || bad "--json without --check-rt not exit 2"

echo "modicasd tests: $pass passed, $fail failed"
[ $fail -eq 0 ]
