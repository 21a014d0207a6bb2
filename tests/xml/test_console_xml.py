#!/usr/bin/env python3
"""The external interface end to end: a plain socket client against
modicas-console (its real event consumer, libmodicas over DDS) and modicasd
--hal mujoco --clock sim --pace 1 (docs/external-interface.md).

The target is brought to RUNNING by the `modicas` CLI under the same host
id as the console (MODICAS_HOST_ID: the target's owner rule sees one host).
The arm's pose is checked through an independent path: `modicas get joints
--json` / `get tcp --json` over DDS, and the commanded values.

Checked: not granted (console without --allow-external): refused with a
reason and the arm does not move; the page's switch (grant_external from
the browser holding control, over the console's WebSocket) grants and
withdraws it; granted (--allow-external): get state, ptp wait
(accepted/done, joints within 0.1 deg of the target), lin wait (the TCP
within 0.5 mm), a lin out of reach (failed, the target's code and reason),
a ptp beyond a joint limit (failed JOINT_LIMIT), gvf (done, the target's
sub-state GVF), a gvf the console's parser refuses (error), stop (done,
state WAIT), malformed XML and a document the schema refuses (error, the
connection stays open); every reply validates against the schema.

  test_console_xml.py --build build --xsd proto/external.xsd --out DIR
Exit 0: all passed; 1: a check failed.
"""
import argparse
import json
import os
import re
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
import socket

DOMAIN = 152
FAILS = []
REPLIES = []


def check(cond, what):
    print(("  ok   " if cond else "  FAIL ") + what)
    if not cond:
        FAILS.append(what)
    return cond


class Client:
    def __init__(self, port):
        self.s = socket.create_connection(("127.0.0.1", port), timeout=10)
        self.buf = b""

    def reply(self, timeout=30.0):
        t0 = time.time()
        while b"\n" not in self.buf:
            left = timeout - (time.time() - t0)
            if left <= 0:
                return None, None
            self.s.settimeout(left)
            try:
                d = self.s.recv(65536)
            except socket.timeout:
                return None, None
            if not d:
                return None, None
            self.buf += d
        l, self.buf = self.buf.split(b"\n", 1)
        t = l.decode()
        REPLIES.append(t)
        try:
            return ET.fromstring(t), t
        except ET.ParseError:
            check(False, "reply parses: %r" % t)
            return None, t

    def ask(self, text, n=1, timeout=30.0):
        self.s.sendall(text.encode() + b"\n")
        return [self.reply(timeout) for _ in range(n)]


def st(el):
    return dict(el.attrib) if el is not None else {}


class Run:
    def __init__(self, a):
        self.a = a
        self.bin = os.path.join(a.build, "bin")
        self.part = "modicas-xmltest-%d" % os.getpid()
        self.env = dict(os.environ)
        root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        self.env["CYCLONEDDS_URI"] = "file://" + os.path.join(root, "config", "cyclonedds-loopback.xml")
        self.env["MODICAS_HOST_ID"] = "4711"
        self.env.setdefault("EGL_PLATFORM", "surfaceless")
        self.procs = []

    def cli(self, *args, check_rc=None):
        r = subprocess.run([os.path.join(self.bin, "modicas"), "--domain", str(DOMAIN), "--partition", self.part,
                            "--connect-timeout", "30", "--timeout", "60"] + list(args), env=self.env, stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True, timeout=120)
        return r

    def target(self):
        log = open(os.path.join(self.a.out, "modicasd.log"), "w")
        p = subprocess.Popen([os.path.join(self.bin, "modicasd"), "--hal", "mujoco", "--clock", "sim", "--pace", "1",
                              "--domain", str(DOMAIN), "--partition", self.part,
                              # a loaded machine stalls processes for seconds (COMM_LOST / HOST_LOST seen
                              # at load 26 with the default lease, as in tests/console)
                              "--host-lease", "5"], env=self.env, stderr=log,
                             stdout=log)
        self.procs.append(p)
        return p

    def console(self, name, allow):
        errp = os.path.join(self.a.out, name + ".stderr")
        err = open(errp, "w")
        args = [os.path.join(self.bin, "modicas-console"), "--domain", str(DOMAIN), "--partition", self.part,
                "--http", "127.0.0.1:0", "--xml", "127.0.0.1:0", "--connect-timeout", "30"]
        if allow:
            args.append("--allow-external")
        p = subprocess.Popen(args, env=self.env, stdout=subprocess.PIPE, stderr=err, text=True)
        self.procs.append(p)
        t0 = time.time()
        port = None
        while time.time() - t0 < 40 and p.poll() is None:
            m = re.search(r"XML over TCP\) on \S+ port (\d+)", open(errp).read())
            if m and p.stdout is not None:
                port = int(m.group(1))
                break
            time.sleep(0.05)
        if port is None:
            raise SystemExit("modicas-console did not start (%s): %s" % (name, open(errp).read()[-2000:]))
        # the URL line on stdout says the console is serving
        p.url = p.stdout.readline().strip()
        return p, port

    def stop(self, p):
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
        try:
            return p.wait(20)
        except subprocess.TimeoutExpired:
            p.kill()
            return p.wait()

    def cleanup(self):
        for p in self.procs:
            if p.poll() is None:
                p.kill()
                p.wait()


def joints_cli(run):
    r = run.cli("--json", "get", "joints")
    try:
        return json.loads(r.stdout)["q_deg"]
    except Exception:
        return None


def tcp_cli(run):
    r = run.cli("--json", "get", "tcp")
    try:
        return json.loads(r.stdout)
    except Exception:
        return None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build")
    ap.add_argument("--xsd", default="proto/external.xsd")
    ap.add_argument("--out", default="build/xml-console-test")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    t0 = time.time()
    run = Run(a)
    try:
        run.target()
        r = run.cli("init")
        check(r.returncode == 0, "INIT from the CLI (same host id as the console) (%s)" % r.stderr.strip())
        for c in (["start"], ["unlock"]):
            r = run.cli(*c)
            check(r.returncode == 0, "%s (%s)" % (c[0].upper(), r.stderr.strip()))
        time.sleep(0.5)
        q0 = joints_cli(run)

        print("a console without --allow-external")
        p, port = run.console("console-denied", False)
        c = Client(port)
        [(d, td)] = c.ask('<request id="1"><ptp q="0 30 90 0 60 0" wait="true"/></request>')
        check(d is not None and d.get("status") == "error" and d.get("id") == "1"
              and "not granted" in d.get("reason", ""), "ptp refused: not granted (%s)" % td)
        [(d, td)] = c.ask('<request id="2"><get what="joints"/></request>')
        check(d is not None and d.get("status") == "error", "get refused too (%s)" % td)
        time.sleep(0.5)
        q1 = joints_cli(run)
        check(q0 is not None and q1 is not None and max(abs(x - y) for x, y in zip(q0, q1)) < 0.05,
              "the arm did not move (%s -> %s)" % (q0, q1))

        # the page's switch: the browser that holds control grants it (docs/console.md)
        try:
            import websocket
        except ImportError:
            websocket = None
        if check(websocket is not None, "python3-websocket for the page's switch (/usr/bin/python3)"):
            ws_url = re.sub(r"^http://([^/]+)/.*$", r"ws://\1/ws", p.url)
            ws = websocket.create_connection(ws_url, timeout=10)
            ws.send(json.dumps({"type": "take_control"}))
            time.sleep(0.3)
            ws.send(json.dumps({"type": "grant_external", "on": True}))

            def probe(rid, want_granted):
                t1 = time.time()
                while time.time() - t1 < 10:
                    [(d, _)] = c.ask('<request id="%d"><get what="state"/></request>' % rid)
                    if d is not None and (d.get("status") == "done") == want_granted:
                        return True
                    time.sleep(0.1)
                return False
            check(probe(3, True), "granted by the page's switch (grant_external from the holder's WebSocket)")
            ws.send(json.dumps({"type": "grant_external", "on": False}))
            check(probe(4, False), "withdrawn by the switch: refused again")
            ws.close()
        c.s.close()
        check(run.stop(p) == 0, "that console exits 0 at SIGTERM")

        print("a console with --allow-external")
        p, port = run.console("console", True)
        c = Client(port)
        [(d, td)] = c.ask('<request id="10"><get what="state"/></request>')
        check(d is not None and d.get("status") == "done" and d.findtext("state") == "RUNNING",
              "get state: RUNNING (%s)" % td)

        target = [0, 30, 90, 0, 60, 0]
        (x, tx), (y, ty) = c.ask('<request id="11"><ptp q="0 30 90 0 60 0" wait="true"/></request>', 2, 90)
        check(st(x) == {"id": "11", "status": "accepted"}, "ptp wait: accepted (%s)" % tx)
        check(st(y) == {"id": "11", "status": "done"}, "ptp wait: done (%s)" % ty)
        [(d, td)] = c.ask('<request id="12"><get what="joints"/></request>')
        j = d.find("joints") if d is not None else None
        qx = [float(v) for v in j.text.split()] if j is not None else None
        check(qx is not None and max(abs(v - w) for v, w in zip(qx, target)) < 0.1,
              "get joints: within 0.1 deg of the PTP's target (%s)" % td)
        qc = joints_cli(run)
        check(qc is not None and qx is not None and max(abs(v - w) for v, w in zip(qx, qc)) < 0.05,
              "... and of `modicas get joints` over DDS (%s)" % qc)

        (x, tx), (y, ty) = c.ask('<request id="13"><lin p="620 0 330" rpy="180 0 -90" wait="true"/></request>',
                                 2, 90)
        check(st(x).get("status") == "accepted" and st(y) == {"id": "13", "status": "done"},
              "lin wait: accepted, done (%s | %s)" % (tx, ty))
        [(d, td)] = c.ask('<request id="14"><get what="tcp"/></request>')
        t = d.find("tcp") if d is not None else None
        pp = [float(v) for v in t.get("p").split()] if t is not None else None
        check(pp is not None and max(abs(v - w) for v, w in zip(pp, [620, 0, 330])) < 0.5,
              "get tcp: within 0.5 mm of the LIN's target (%s)" % td)
        tc = tcp_cli(run)
        check(tc is not None and pp is not None and max(abs(v - w) for v, w in zip(pp, tc["p_mm"])) < 0.1,
              "... and of `modicas get tcp` over DDS (%s)" % (tc,))

        [(d, td)] = c.ask('<request id="15"><lin p="2620 0 330" rpy="180 0 -90" wait="true"/></request>')
        check(d is not None and d.get("status") == "failed" and d.get("id") == "15" and int(d.get("code", "0")) > 0
              and len(d.get("reason", "")) > 0, "lin out of reach: failed with the target's code and reason (%s)" % td)
        [(d, td)] = c.ask('<request id="16"><ptp q="400 0 0 0 0 0"/></request>')
        check(d is not None and d.get("status") == "failed" and d.get("code") == "3",
              "ptp beyond J1's limit: failed, code 3 JOINT_LIMIT (%s)" % td)

        [(d, td)] = c.ask('<request id="17"><gvf spec="cone at=620,0,330,180,0,-90 l=0,0,-1 phi=25 muv=2"/></request>')
        check(st(d).get("status") in ("accepted", "done") and d.get("id") == "17", "gvf cone: taken (%s)" % td)
        if st(d).get("status") == "accepted":
            d, td = c.reply()
            check(st(d) == {"id": "17", "status": "done"}, "gvf: done (%s)" % td)
        r = run.cli("--json", "get", "state")
        check('"substate":"GVF"' in r.stdout, "the target runs the fixture (%s)" % r.stdout.strip())
        [(d, td)] = c.ask('<request id="18"><gvf spec="cone phi=abc"/></request>')
        check(d is not None and d.get("status") == "error" and "phi" in d.get("reason", ""),
              "a spec the parser refuses: error naming the key (%s)" % td)

        [(d, td)] = c.ask('<request id=7>')
        check(d is not None and d.get("status") == "error" and d.get("reason", "").startswith("not well-formed"),
              "malformed XML: error (%s)" % td)
        [(d, td)] = c.ask('<request id="19"><ptp q="1 2 3"/></request>')
        check(d is not None and d.get("id") == "19" and d.get("reason", "").startswith("invalid"),
              "a document the schema refuses: error (%s)" % td)

        # the round trip of a GET through console, libmodicas and the target
        # (a figure, not a check: speed targets belong to `make bench`)
        rtt = []
        for i in range(20):
            t1 = time.time()
            [(d, _)] = c.ask('<request id="%d"><get what="joints"/></request>' % (1000 + i))
            if d is not None and d.get("status") == "done":
                rtt.append((time.time() - t1) * 1e3)
        rtt.sort()
        if rtt:
            print("  GET joints round trip over XML: median %.1f ms, max %.1f ms (%d)" % (rtt[len(rtt) // 2], rtt[-1],
                                                                                      len(rtt)))
        [(d, td)] = c.ask('<request id="20"><stop/></request>')
        check(st(d).get("id") == "20" and st(d).get("status") in ("accepted", "done"), "stop: taken (%s)" % td)
        if st(d).get("status") == "accepted":
            d, td = c.reply()
        time.sleep(0.3)
        [(d, td)] = c.ask('<request id="21"><get what="state"/></request>')
        check(d is not None and d.findtext("state") == "WAIT", "then the state is WAIT (%s)" % td)
        c.s.close()
        check(run.stop(p) == 0, "the console exits 0 at SIGTERM")
        r = run.cli("exit")
        check(r.returncode == 0, "EXIT (%s)" % r.stderr.strip())
    finally:
        run.cleanup()

    d = os.path.join(a.out, "replies")
    os.makedirs(d, exist_ok=True)
    files = []
    for i, r in enumerate(REPLIES):
        f = os.path.join(d, "r%03d.xml" % i)
        open(f, "w").write(r + "\n")
        files.append(f)
    res = subprocess.run(["xmllint", "--noout", "--schema", a.xsd] + files, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    check(res.returncode == 0, "all %d replies validate against the schema%s"
          % (len(files), "" if res.returncode == 0 else ": " + res.stderr[-300:]))
    print("xml-console-test: %d checks failed, %.1f s" % (len(FAILS), time.time() - t0))
    return 1 if FAILS else 0


if __name__ == "__main__":
    sys.exit(main())
