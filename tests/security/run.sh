#!/usr/bin/env bash
# tests/security/run.sh - the DDS Security tests (docs/security.md; make
# security-test, part of make test).
#
#   tests/security/run.sh BIN_DIR PKI_DIR OUT_DIR
#
# BIN_DIR has modicasd, modicas, modicas-console and sec_peer; PKI_DIR is what make pki
# wrote; OUT_DIR gets the logs (emptied first). Over loopback only
# (config/cyclonedds-loopback.xml), DDS domain 133 (SEC_DOMAIN), a partition
# of this run's own. Needs python3 with cyclonedds==11.0.1 (the current-
# Cyclone peer) and python3-cryptography (the oracle of the host id).
# Exit codes: 0 every check passed, 1 a check failed (named), 2 usage.
set -uo pipefail

[[ $# -eq 3 ]] || { sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
BIN=$(cd "$1" && pwd); PKI=$(cd "$2" && pwd); OUT=$3
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
rm -rf "$OUT"; mkdir -p "$OUT"; OUT=$(cd "$OUT" && pwd)

export CYCLONEDDS_URI="file://$ROOT/config/cyclonedds-loopback.xml"
unset MODICAS_SECURITY MODICAS_HOST_ID MODICAS_SECURITY_PLUGINS
DOM=${SEC_DOMAIN:-133}
PART="modicas-sec-$$"
D=(--domain "$DOM" --partition "$PART")
M=("$BIN/modicas" "${D[@]}")

fails=0; checks=0
pass() { checks=$((checks + 1)); echo "  ok   $1"; }
fail() { checks=$((checks + 1)); fails=$((fails + 1)); echo "  FAIL $1"; [[ $# -gt 1 ]] && echo "       $2"; }
# check NAME COND...: passes if the command succeeds
check() { local n=$1; shift; if "$@"; then pass "$n"; else fail "$n"; fi; }
has() { grep -q -- "$2" "$1"; }
jget() { python3 -c "import json,sys; d=json.loads(open(sys.argv[1]).read().strip().splitlines()[-1]); print(eval(sys.argv[2], {}, d))" "$1" "$2"; }

DPID=
start_target() {  # LOG [modicasd options]
  local log=$1; shift
  "$BIN/modicasd" --hal ideal --clock sim --pace 1 "${D[@]}" -v "$@" > "$log" 2>&1 &
  DPID=$!
}
stop_target() {  # -> modicasd's exit code in RC
  RC=
  [[ -n "$DPID" ]] || return
  for _ in $(seq 1 100); do kill -0 "$DPID" 2>/dev/null || break; sleep 0.05; done
  kill -0 "$DPID" 2>/dev/null && kill "$DPID"
  wait "$DPID"; RC=$?
  DPID=
}
cleanup() { [[ -n "$DPID" ]] && kill "$DPID" 2>/dev/null; }
trap cleanup EXIT

python3 -c 'import cyclonedds, cryptography' 2>/dev/null || {
  echo "security-test: needs python3 cyclonedds==11.0.1 and cryptography (scripts/install-deps.sh)" >&2; exit 1; }

# The oracle: host id = first 4 bytes of SHA-256 of the certificate's DER subject.
hostid() {
  python3 - "$1" <<'PY'
import hashlib, sys
from cryptography import x509
c = x509.load_pem_x509_certificate(open(sys.argv[1] + "/cert.pem", "rb").read())
h = int.from_bytes(hashlib.sha256(c.subject.public_bytes()).digest()[:4], "big")
print(h or 1)
PY
}
OPH=$(hostid "$PKI/operator"); OP2H=$(hostid "$PKI/operator2")

echo "-- control: the same peers against a target WITHOUT security (they must get in)"
start_target "$OUT/plain.log"
sleep 1
timeout 60 python3 "$HERE/py_peer.py" "${D[@]}" --wait 8 --send 1 --garbage 20 > "$OUT/plain_py.json" 2> "$OUT/plain_py.err"
check "control: current-Cyclone peer sees the 4 topics" \
  test "$(jget "$OUT/plain_py.json" 'len(topics)')" = 4
check "control: its INIT is taken (CMD-DONE)" test "$(jget "$OUT/plain_py.json" 'done')" -ge 1
"${M[@]}" --host-id 4242 exit > /dev/null 2>&1
stop_target
check "control: target ended with EXIT (exit 0)" test "$RC" = 0

echo "-- a target with --security: unauthenticated peers"
start_target "$OUT/secure.log" --security "$PKI/target"
sleep 1
timeout 60 python3 "$HERE/py_peer.py" "${D[@]}" --wait 3 --send 5 --garbage 500 > "$OUT/py.json" 2> "$OUT/py.err"
check "current-Cyclone unauthenticated peer ran" test -s "$OUT/py.json"
check "current-Cyclone peer sees no topic" test "$(jget "$OUT/py.json" 'len(topics)')" = 0
check "current-Cyclone peer receives no MDL, no telemetry" \
  test "$(jget "$OUT/py.json" 'mdl_samples + telemetry_samples')" = 0
check "current-Cyclone peer's 505 commands: no acknowledgement" test "$(jget "$OUT/py.json" 'acks')" = 0
"$BIN/sec_peer" "${D[@]}" --wait 2 --send 5 > "$OUT/raw.json" 2> "$OUT/raw.err"
check "Debian-Cyclone unauthenticated peer: no MDL, no match, no ack" \
  test "$(jget "$OUT/raw.json" 'mdl + matched + acks')" = 0
"${M[@]}" --connect-timeout 2 get state > /dev/null 2> "$OUT/plaincli.err"
check "modicas without --security: no target (exit 3)" test $? = 3
check "the target is still running" kill -0 "$DPID"

echo "-- authenticated: operator, operator2, viewer"
"${M[@]}" --security "$PKI/operator" --json get state > "$OUT/state0.json" 2> "$OUT/state0.err"
check "operator: GET state works; no peer's INIT was taken (CONFIGURATION)" \
  test "$(jget "$OUT/state0.json" 'state')" = CONFIGURATION
"${M[@]}" --security "$PKI/operator" --host-id $((OPH + 1)) init > /dev/null 2> "$OUT/hostid.err"
rc=$?
check "operator: --host-id not the certificate's: usage (exit 2)" test "$rc" = 2
check "  ... the message names the identity's host id ($OPH)" has "$OUT/hostid.err" "host id is the identity's: $OPH"
MODICAS_SECURITY="$PKI/operator" "${M[@]}" --host-id "$OPH" init > "$OUT/init.out" 2>&1
check "operator: INIT (MODICAS_SECURITY, --host-id = the oracle's SHA-256 host id) done" test $? = 0
"$BIN/sec_peer" "${D[@]}" --security "$PKI/operator2" --host "$OPH" --wait 3 > "$OUT/spoof.json" 2> "$OUT/spoof.err"
check "operator2 claiming the operator's host id: CMD-FAIL NOT_OWNER (13)" \
  test "$(jget "$OUT/spoof.json" 'fail_codes')" = "[13]"
check "  ... because it is not its authenticated identity's ($OP2H)" \
  test "$(jget "$OUT/spoof.json" 'reason')" = "host id $OPH is not the authenticated identity's ($OP2H)"
"$BIN/sec_peer" "${D[@]}" --security "$PKI/operator2" --wait 3 > "$OUT/op2.json" 2> "$OUT/op2.err"
check "operator2 as itself: NOT_OWNER (the operator owns the target)" \
  test "$(jget "$OUT/op2.json" 'fail_codes')" = "[13]"
check "  ... its host id is the oracle's ($OP2H)" test "$(jget "$OUT/op2.json" 'host')" = "$OP2H"

"${M[@]}" --security "$PKI/viewer" monitor --count 3 > "$OUT/monitor.out" 2> "$OUT/monitor.err"
check "viewer: monitor works (exit 0, 3 lines)" test $? = 0 -a "$(wc -l < "$OUT/monitor.out")" -ge 3
"${M[@]}" --security "$PKI/viewer" record --out "$OUT/viewer.csv" --duration 1 > /dev/null 2> "$OUT/record.err"
check "viewer: record works (exit 0, rows)" test $? = 0 -a "$(wc -l < "$OUT/viewer.csv")" -gt 100
for cmd in "start" "stop" "reset" "ptp 0 30 90 0 60 0" "exit"; do
  "${M[@]}" --security "$PKI/viewer" $cmd > /dev/null 2> "$OUT/viewer_cmd.err"
  rc=$?
  check "viewer: '$cmd' refused (exit 1) naming the permission" \
    test "$rc" = 1 -a -n "$(grep 'permissions.p7s) do not allow publishing modicas/Command' "$OUT/viewer_cmd.err")"
done

echo "-- the operator's procedure after all that (the target is intact)"
O=("${M[@]}" --security "$PKI/operator")
ok=1
for step in start unlock "ptp 0 30 90 0 60 0 --wait" stop; do
  "${O[@]}" $step >> "$OUT/proc.out" 2>&1 || { ok=0; echo "       step '$step' failed" ; }
done
check "operator: START, UNLOCK, PTP --wait, STOP" test $ok = 1
"${O[@]}" --json get joints > "$OUT/joints.json" 2>> "$OUT/proc.out"
check "  ... the arm reached the PTP goal (joint 2 at 30 deg)" \
  python3 -c "import json,sys; q=json.load(open(sys.argv[1]))['q_deg']; sys.exit(0 if abs(q[1]-30)<0.05 and abs(q[2]-90)<0.05 else 1)" "$OUT/joints.json"
echo "-- the operator console is one host identity (issue 10: modicas-console --security)"
"$BIN/modicas-console" "${D[@]}" --http 127.0.0.1:0 --xml 127.0.0.1:0 --connect-timeout 2 \
  > "$OUT/console_plain.out" 2> "$OUT/console_plain.err"
check "console without --security: no target (exit 3)" test $? = 3
"$BIN/modicas-console" "${D[@]}" --security "$PKI/operator" --http 127.0.0.1:0 --xml 127.0.0.1:0 \
  --connect-timeout 30 > "$OUT/console.out" 2> "$OUT/console.err" &
CPID=$!
url=
for _ in $(seq 1 300); do
  url=$(grep -m1 '^http://' "$OUT/console.out" 2>/dev/null); [[ -n "$url" ]] && break; sleep 0.1
done
check "console with the operator's keystore: prints its URL" test -n "$url"
/usr/bin/python3 - "$url" > "$OUT/console_ws.json" 2> "$OUT/console_ws.err" <<'PY'
import json, sys, time, websocket
ws = websocket.create_connection(sys.argv[1].split('?')[0].replace('http://', 'ws://') + 'ws', timeout=10)
end = time.time() + 20
while time.time() < end:
    m = json.loads(ws.recv())
    if m.get('type') == 'status' and m.get('state') not in (None, '?'):
        print(json.dumps({'state': m['state'], 'dds': bool(m.get('link', {}).get('dds'))}))
        break
PY
check "  ... its page's status shows the secured target's state (WAIT) over DDS Security" \
  test "$(jget "$OUT/console_ws.json" 'state')" = WAIT
kill "$CPID" 2>/dev/null; wait "$CPID" 2>/dev/null
"${O[@]}" exit >> "$OUT/proc.out" 2>&1
stop_target
check "target ended with EXIT (exit 0): no peer crashed or stalled it" test "$RC" = 0

echo "-- keystores that must be refused"
for bad in foreign expired tampered; do
  K="$PKI/bad/$bad"
  "${M[@]}" --connect-timeout 1 --security "$K" init > /dev/null 2> "$OUT/bad_$bad.modicas"
  rc=$?
  "$BIN/modicasd" --hal ideal "${D[@]}" --security "$K" --max-time 1 > /dev/null 2> "$OUT/bad_$bad.modicasd"
  drc=$?
  "$BIN/sec_peer" "${D[@]}" --security "$K" --raw --wait 0.1 > /dev/null 2> "$OUT/bad_$bad.peer"
  prc=$?
  case $bad in
    foreign) why='cert.pem (".*CN=operator") refused: not signed by the identity CA' ;;
    expired) why='cert.pem (".*CN=operator") refused: expired on 2020-01-02' ;;
    tampered) why='permissions.p7s: the signature does not verify against the permissions CA' ;;
  esac
  check "$bad: modicas refuses (exit 2) and says why" test "$rc" = 2 -a -n "$(grep -- "$why" "$OUT/bad_$bad.modicas")"
  check "$bad: modicasd refuses (exit 4) and says why" test "$drc" = 4 -a -n "$(grep -- "$why" "$OUT/bad_$bad.modicasd")"
  check "$bad: Cyclone's plugins refuse it on their own too (no participant)" \
    test "$prc" = 4 -a -n "$(grep 'create participant' "$OUT/bad_$bad.peer")"
done
MODICAS_SECURITY_PLUGINS=/nonexistent "${M[@]}" --security "$PKI/operator" init > /dev/null 2> "$OUT/noplugin.err"
rc=$?
check "plugins missing: refused (exit 2), the message names the plugin path" \
  test "$rc" = 2 -a -n "$(grep '/nonexistent/libdds_security_auth.so is missing' "$OUT/noplugin.err")"
"${M[@]}" --security "$OUT/nonexistent" init > /dev/null 2> "$OUT/nodir.err"
check "keystore missing: refused (exit 2), the message names the file" \
  test $? = 2 -a -n "$(grep 'nonexistent/cert.pem is missing' "$OUT/nodir.err")"

echo "security-test: $((checks - fails)) of $checks checks passed (logs in $OUT)"
[[ $fails -eq 0 ]]
