#!/usr/bin/env bash
# test_modicas_gvf.sh - `modicas gvf CLASS KEY=VALUE ... [--wait]` (the
# scenario syntax as arguments, docs/scenario.md; issue 10 section 4).
#
#   bash tests/tools/test_modicas_gvf.sh BIN_DIR
#
# Without a target: usage errors exit 2 with the parser's message, before
# any DDS traffic. Against modicasd --hal mujoco --clock sim --pace 1 (DDS
# domain 151, a partition of this run's own, loopback only): a cone fixture
# is accepted (CMD-DONE, the instance GVF), the target's sub-state becomes
# the guidance controller's; with --wait the command returns only when the
# fixture ends (ABORT from another host command); a fixture the target
# refuses (in the wrong state) exits 1 with its code; the --spec JSON form
# still reaches the target. Exit 0: all passed.
set -uo pipefail
BIN=${1:-build/bin}
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
OUT=${OUT:-build/gvf-cli-test}
mkdir -p "$OUT"
export CYCLONEDDS_URI="file://$ROOT/config/cyclonedds-loopback.xml"
export EGL_PLATFORM=${EGL_PLATFORM:-surfaceless}
DOMAIN=151
PART=modicas-gvftest-$$
M0=("$BIN/modicas" --domain "$DOMAIN" --partition "$PART" --connect-timeout 30)
M=("${M0[@]}" --timeout 30)   # acknowledgements: generous on a loaded machine
fails=0
pass() { echo "  ok   $*"; }
fail() { echo "  FAIL $*"; fails=$((fails + 1)); }

expect_rc() {   # WANT DESCRIPTION CMD...
  local want=$1 what=$2
  shift 2
  "$@" > "$OUT/out.txt" 2> "$OUT/err.txt"
  local rc=$?
  if [ "$rc" = "$want" ]; then pass "$what (exit $rc)"; else
    fail "$what: exit $rc, wanted $want"; sed 's/^/       /' "$OUT/out.txt" "$OUT/err.txt" | head -5; fi
}

echo "usage errors (no target needed)"
expect_rc 2 "an unknown class" "${M[@]}" gvf bogus l=0,0,1
grep -q "unknown class 'bogus'" "$OUT/err.txt" && pass "... names it" || fail "no 'unknown class' message"
expect_rc 2 "a value that is not a number" "${M[@]}" gvf cone phi=abc
grep -q "phi" "$OUT/err.txt" && pass "... names the key" || fail "the key is not named"
expect_rc 2 "an unknown key" "${M[@]}" gvf axis colour=red
expect_rc 2 "'wait' as a word (the flag is --wait)" "${M[@]}" gvf free wait
expect_rc 2 "a word with a blank" "${M[@]}" gvf "cone phi=25"
expect_rc 2 "CLASS words and --spec together" "${M[@]}" gvf free --spec '{}'
expect_rc 0 "--help" "${M[@]}" gvf --help
grep -q "CLASS" "$OUT/out.txt" && grep -q "scenario syntax" "$OUT/out.txt" && pass "--help shows the syntax" ||
  fail "--help does not show CLASS and the scenario syntax"
# the refusals came before any connection: fast, far below the connect timeout
t0=$(date +%s.%N)
"${M[@]}" gvf cone l=0 > /dev/null 2>&1
t1=$(date +%s.%N)
awk -v a="$t0" -v b="$t1" 'BEGIN { exit !(b - a < 3) }' && pass "refused without waiting for a target" ||
  fail "a usage error waited for the target"

echo "against modicasd --hal mujoco --clock sim --pace 1 (domain $DOMAIN, partition $PART)"
# --host-lease 5: a loaded machine stalls processes for seconds (as in tests/console)
"$BIN/modicasd" --hal mujoco --clock sim --pace 1 --domain "$DOMAIN" --partition "$PART" --host-lease 5 \
  --ack-log "$OUT/acks.log" 2> "$OUT/modicasd.log" &
target=$!
waiter=
cleanup() {
  [ -n "$waiter" ] && kill "$waiter" 2> /dev/null
  kill "$target" 2> /dev/null
  wait 2> /dev/null
}
trap cleanup EXIT

cat > "$OUT/prelude.run" << 'EOF'
INIT tcp=0,0,100,0,0,0 mass=0.15 com=0,0,50
START
UNLOCK
sleep 0.3
PTP -90 20 90 0 70 0 vmax=25 amax=50 wait
LIN 635 10 390 180 0 -90 wait
EOF
expect_rc 1 "a GVF before INIT/START is refused by the target" \
  "${M[@]}" --json gvf cone at=620,0,330,180,0,-90 l=0,0,-1 phi=25 muv=2
grep -q '"result":"refused"' "$OUT/out.txt" && grep -q '"code":"WRONG_STATE"' "$OUT/out.txt" &&
  pass "... refused, code WRONG_STATE" || fail "not refused with WRONG_STATE: $(cat "$OUT/out.txt")"

expect_rc 0 "INIT, START, UNLOCK, PTP, LIN (modicas run)" "${M[@]}" run "$OUT/prelude.run"

expect_rc 0 "modicas gvf cone at=620,0,330,180,0,-90 l=0,0,-1 phi=25 muv=2" \
  "${M[@]}" --json gvf cone at=620,0,330,180,0,-90 l=0,0,-1 phi=25 muv=2
grep -q '"result":"done"' "$OUT/out.txt" && grep -q '"tag":"GVF' "$OUT/out.txt" &&
  pass "... CMD-DONE for the GVF instance" || fail "no done GVF result: $(cat "$OUT/out.txt")"
sleep 0.3
"${M[@]}" --json get state > "$OUT/state1.json" 2>&1
grep -q '"state":"RUNNING"' "$OUT/state1.json" && grep -q '"substate":"GVF"' "$OUT/state1.json" &&
  pass "the target runs the fixture (GET state: $(tr -d '\n' < "$OUT/state1.json" | cut -c1-120))" ||
  fail "GET state does not show the fixture: $(cat "$OUT/state1.json")"

expect_rc 0 "ABORT (ends the fixture, stays RUNNING)" "${M[@]}" abort
sleep 0.3

# --wait: returns only when the fixture ends
"${M0[@]}" --json --timeout 60 gvf axis at=620,0,310,180,0,-90 l=0,0,1 r=20 mu=4 --wait \
  > "$OUT/wait.json" 2> "$OUT/wait.err" &
waiter=$!
sleep 2
if kill -0 "$waiter" 2> /dev/null; then pass "gvf --wait still waits while the fixture runs"; else
  fail "gvf --wait returned while the fixture runs: $(cat "$OUT/wait.json" "$OUT/wait.err")"; fi
expect_rc 0 "ABORT from another host command" "${M[@]}" abort
for _ in $(seq 50); do kill -0 "$waiter" 2> /dev/null || break; sleep 0.1; done
if kill -0 "$waiter" 2> /dev/null; then fail "gvf --wait did not return after ABORT"; else
  wait "$waiter"
  wrc=$?
  waiter=
  grep -q '"task":"TSK-DONE"' "$OUT/wait.json" && pass "gvf --wait returned with its TSK-DONE (exit $wrc)" ||
    fail "gvf --wait: no TSK-DONE: $(cat "$OUT/wait.json" "$OUT/wait.err")"
fi

# the JSON --spec form still works beside it
expect_rc 1 "--spec JSON (today's form) still reaches the target" "${M[@]}" --json gvf --spec '{}'
grep -q '"code":"BAD_ARGUMENT"' "$OUT/out.txt" && pass "... which refuses the all-zero fixture (BAD_ARGUMENT)" ||
  fail "--spec '{}': $(cat "$OUT/out.txt")"
# TRK from the command line (issue 11): without a registration the target
# refuses it, with its reason; `trk stop` is ABORT
expect_rc 2 "trk with an unknown word" "${M[@]}" trk bogus
expect_rc 1 "trk without a registration: refused by the target" "${M[@]}" --json trk
grep -q '"code":"NOT_AVAILABLE"' "$OUT/out.txt" && grep -q 'registration' "$OUT/out.txt" &&
  pass "... NOT_AVAILABLE, naming the registration" || fail "trk: $(cat "$OUT/out.txt" "$OUT/err.txt")"
expect_rc 0 "trk stop (ABORT)" "${M[@]}" trk stop
expect_rc 0 "STOP" "${M[@]}" stop
expect_rc 0 "EXIT" "${M[@]}" exit
for _ in $(seq 100); do kill -0 "$target" 2> /dev/null || break; sleep 0.1; done
kill -0 "$target" 2> /dev/null && fail "modicasd did not end at EXIT"
wait "$target" 2> /dev/null
trap - EXIT
grep -c "GVF" "$OUT/acks.log" > /dev/null && pass "the target's ack log has the GVF commands" ||
  fail "no GVF in the target's ack log"

if [ "$fails" -ne 0 ]; then
  echo "gvf-cli-test: $fails checks failed (logs in $OUT)"
  exit 1
fi
echo "gvf-cli-test: all passed"
