#!/usr/bin/env python3
"""The external interface (docs/external-interface.md) from a plain socket
client: the real external producer (host_tools/console/ext_producer.c) in
front of a fake event consumer (tests/xml/fake_console.c, which logs every
request it is handed and answers like a small target).

Checked: every request of the contract and the command line it becomes,
accepted/done with wait, GET's data, failures with code and reason, the
consumer's own errors, malformed XML, documents the schema refuses,
over-long lines, DTDs, a request while external control is not granted,
several connections, too many connections, a client that goes away; every
reply is one line, parses with Python's own XML parser and validates against
proto/external.xsd with xmllint (an independent reader of the schema). Then a
fuzz-ish run: random bytes, truncated and mutated documents; the producer
(built with ASan + UBSan) must answer a valid request afterwards and exit
cleanly (no sanitizer report, no leak).

  test_external.py --fake BIN [--fake-plain BIN] --xsd proto/external.xsd --out DIR
Exit 0: all passed; 1: a check failed (each printed).
"""
import argparse
import os
import random
import signal
import socket
import subprocess
import sys
import time
import xml.etree.ElementTree as ET

FAILS = []
REPLIES = []          # every reply line received, for the schema check


def check(cond, what):
    if cond:
        print("  ok   " + what)
    else:
        print("  FAIL " + what)
        FAILS.append(what)
    return cond


class Fake:
    def __init__(self, binary, out, name, extra=(), env=None):
        self.out = out
        self.ready = os.path.join(out, name + ".port")
        self.log = os.path.join(out, name + ".requests")
        self.err = open(os.path.join(out, name + ".stderr"), "w")
        if os.path.exists(self.ready):
            os.unlink(self.ready)
        e = dict(os.environ)
        e.update(env or {})
        self.p = subprocess.Popen([binary, "--xml", "127.0.0.1:0", "--ready", self.ready, "--log", self.log]
                                  + list(extra), stderr=self.err, env=e)
        t0 = time.time()
        while not (os.path.exists(self.ready) and open(self.ready).read().strip()):
            if self.p.poll() is not None or time.time() - t0 > 20:
                raise SystemExit("fake console did not start (see %s.stderr)" % name)
            time.sleep(0.02)
        self.port = int(open(self.ready).read())

    def requests(self):
        with open(self.log) as f:
            return [l.rstrip("\n") for l in f]

    def alive(self):
        return self.p.poll() is None

    def stop(self):
        if self.p.poll() is None:
            self.p.send_signal(signal.SIGTERM)
        try:
            rc = self.p.wait(20)
        except subprocess.TimeoutExpired:
            self.p.kill()
            rc = self.p.wait()
        self.err.close()
        return rc


class Client:
    def __init__(self, port):
        self.s = socket.create_connection(("127.0.0.1", port), timeout=5)
        self.buf = b""

    def send(self, text):
        self.s.sendall(text.encode() + b"\n")

    def send_raw(self, data):
        self.s.sendall(data)

    def line(self, timeout=5.0):
        t0 = time.time()
        while b"\n" not in self.buf:
            left = timeout - (time.time() - t0)
            if left <= 0:
                return None
            self.s.settimeout(left)
            try:
                d = self.s.recv(65536)
            except socket.timeout:
                return None
            if not d:
                return None
            self.buf += d
        l, self.buf = self.buf.split(b"\n", 1)
        t = l.decode("utf-8")
        REPLIES.append(t)
        return t

    def eof(self, timeout=5.0):
        """True once the console has closed the connection (b"" from recv)."""
        t0 = time.time()
        while time.time() - t0 < timeout:
            self.s.settimeout(max(0.01, timeout - (time.time() - t0)))
            try:
                d = self.s.recv(65536)
            except socket.timeout:
                return False
            except OSError:
                return True
            if not d:
                return True
            self.buf += d
        return False

    def reply(self, timeout=5.0):
        """The next reply as (element, text) or (None, None)."""
        t = self.line(timeout)
        if t is None:
            return None, None
        try:
            return ET.fromstring(t), t
        except ET.ParseError as e:
            check(False, "reply parses as XML: %r (%s)" % (t, e))
            return None, t

    def ask(self, text, n=1):
        self.send(text)
        return [self.reply() for _ in range(n)]

    def close(self):
        self.s.close()


def attrs(el):
    return dict(el.attrib) if el is not None else {}


def test_contract(fake):
    print("contract: every request, its command line, its replies")
    c = Client(fake.port)
    before = len(fake.requests())

    (a, ta), (d, td) = c.ask('<request id="7"><ptp q="0 30 90 0 60 0" wait="true"/></request>', 2)
    check(attrs(a) == {"id": "7", "status": "accepted"}, "ptp wait: accepted first (%s)" % ta)
    check(attrs(d) == {"id": "7", "status": "done"}, "ptp wait: then done (%s)" % td)

    (a, ta), (d, td) = c.ask('<request id="8"><lin p="620 0 330" rpy="180 0 -90" wait="true"/></request>', 2)
    check(attrs(a) == {"id": "8", "status": "accepted"} and attrs(d) == {"id": "8", "status": "done"},
          "lin wait: accepted, done (%s | %s)" % (ta, td))

    [(d, td)] = c.ask('<request id="9"><gvf spec="cone at=620,0,330,180,0,-90 l=0,0,-1 phi=25 muv=2"/></request>')
    check(attrs(d) == {"id": "9", "status": "done"}, "gvf without wait: done at once (%s)" % td)

    [(d, td)] = c.ask('<request id="10"><get what="joints"/></request>')
    j = d.find("joints") if d is not None else None
    ok = j is not None and j.get("unit") == "deg" and len(j.text.split()) == 6
    if ok:
        vals = [float(x) for x in j.text.split()]
        ok = all(abs(v - w) < 1e-9 for v, w in zip(vals, [0, 30, 90, 0, 60, 0]))
    check(attrs(d) == {"id": "10", "status": "done"} and ok,
          "get joints: the PTP's target, six numbers in deg within 1e-9 (%s)" % td)

    [(d, td)] = c.ask('<request id="12"><get what="tcp"/></request>')
    t = d.find("tcp") if d is not None else None
    check(t is not None and [float(x) for x in t.get("p").split()] == [620, 0, 330]
          and [float(x) for x in t.get("rpy").split()] == [180, 0, -90], "get tcp: p and rpy (%s)" % td)

    [(d, td)] = c.ask('<request id="13"><get what="state"/></request>')
    check(d is not None and d.findtext("state") == "RUNNING", "get state: RUNNING (%s)" % td)

    [(d, td)] = c.ask('<request id="11"><stop/></request>')
    check(attrs(d) == {"id": "11", "status": "done"}, "stop: done (%s)" % td)

    # xs:boolean's other spelling, xs:double's exponent form, blanks in lists
    (a, _), (d, td) = c.ask('<request id="14"><ptp q=" 1e1  -2.5E0 9.0e1 0 6e1 0.125 " wait="1"/></request>', 2)
    check(attrs(d) == {"id": "14", "status": "done"}, "ptp wait=\"1\" with exponents: done (%s)" % td)

    # CRLF line ending
    c.send_raw(b'<request id="15"><stop/></request>\r\n')
    d, td = c.reply()
    check(attrs(d) == {"id": "15", "status": "done"}, "a CRLF-terminated line is a request (%s)" % td)

    # an id at the top of its range
    [(d, td)] = c.ask('<request id="18446744073709551615"><get what="state"/></request>')
    check(d is not None and d.get("id") == "18446744073709551615", "id 2^64-1 echoed (%s)" % td)

    reqs = fake.requests()[before:]
    want = [
        "REQ src=1 client=1 id=7 wait=1 PTP 0 30 90 0 60 0",
        "REQ src=1 client=1 id=8 wait=1 LIN 620 0 330 180 0 -90",
        "REQ src=1 client=1 id=9 wait=0 GVF cone at=620,0,330,180,0,-90 l=0,0,-1 phi=25 muv=2",
        "REQ src=1 client=1 id=10 wait=0 GET joints",
        "REQ src=1 client=1 id=12 wait=0 GET tcp",
        "REQ src=1 client=1 id=13 wait=0 GET state",
        "REQ src=1 client=1 id=11 wait=0 STOP",
        "REQ src=1 client=1 id=14 wait=1 PTP 10 -2.5 90 0 60 0.125",
        "REQ src=1 client=1 id=15 wait=0 STOP",
        "REQ src=1 client=1 id=18446744073709551615 wait=0 GET state",
    ]
    for w, g in zip(want, reqs + [None] * len(want)):
        check(w == g, "consumer got %r" % w + ("" if w == g else " (got %r)" % g))
    check(len(reqs) == len(want), "exactly %d requests reached the consumer (%d)" % (len(want), len(reqs)))
    c.close()


def test_failures(fake):
    print("failures: the consumer's codes and reasons, its parse errors")
    c = Client(fake.port)
    [(d, td)] = c.ask('<request id="20"><lin p="2620 0 330" rpy="180 0 -90" wait="true"/></request>')
    check(attrs(d).get("status") == "failed" and d.get("code") == "7" and d.get("id") == "20"
          and len(d.get("reason", "")) > 0, "lin out of reach: failed, code 7, a reason (%s)" % td)
    [(d, td)] = c.ask('<request id="21"><ptp q="200 0 0 0 0 0"/></request>')
    check(attrs(d).get("status") == "failed" and d.get("code") == "3" and "J1" in d.get("reason", ""),
          "ptp beyond J1's limit: failed, code 3, the reason names J1 (%s)" % td)
    [(d, td)] = c.ask('<request id="22"><gvf spec="cone phi=abc"/></request>')
    check(attrs(d).get("status") == "error" and d.get("id") == "22" and "GVF" in d.get("reason", "")
          and "code" not in attrs(d), "gvf spec the parser refuses: error with its message (%s)" % td)
    # markup in a reason is escaped (the consumer echoes the spec's words)
    [(d, td)] = c.ask('<request id="23"><gvf spec="cone &lt;&amp;&quot;&gt;=1"/></request>')
    check(d is not None and d.get("status") == "error" and "<&\">" in d.get("reason", ""),
          "a reason with < & \" > comes back escaped and readable (%s)" % td)
    c.close()


def test_refusals(fake):
    print("refusals by the producer: not well-formed, invalid, too long, DTD")
    c = Client(fake.port)
    before = len(fake.requests())
    cases_wf = [
        "<request id=\"30\"><ptp q=\"0 30 90 0 60 0\"/>",   # truncated
        "<request id=30><stop/></request>",                  # unquoted attribute
        "just text",
        "<request id=\"31\"><stop></request>",               # mismatched tags
        "<a>&undefined;</a>",
        "<request id=\"32\"><stop/></request><request id=\"33\"><stop/></request>",  # two documents
    ]
    for m in cases_wf:
        [(d, td)] = c.ask(m)
        check(d is not None and d.get("status") == "error" and d.get("reason", "").startswith("not well-formed: ")
              and "id" not in attrs(d), "not well-formed -> error without id: %r (%s)" % (m, td))
    c.send_raw(b'<request id="34"><st\x00op/></request>\n')
    d, td = c.reply()
    check(d is not None and d.get("reason", "").startswith("not well-formed"), "a NUL byte: not well-formed (%s)" % td)
    c.send_raw(b'<request id="35"><gvf spec="\xff\xfe"/></request>\n')
    d, td = c.reply()
    check(d is not None and d.get("status") == "error", "bytes that are not UTF-8: error (%s)" % td)

    cases_inv = [
        ('<request id="40"><ptp q="0 30 90 0 60"/></request>', "40"),          # five joints
        ('<request id="41"><ptp q="0 30 90 0 60 x"/></request>', "41"),        # not a number
        ('<request id="42"><get what="wrench"/></request>', "42"),             # not in the contract
        ('<request id="43"><jump/></request>', "43"),                          # unknown command
        ('<request id="44"><stop/><stop/></request>', "44"),                   # two commands
        ('<request id="45"></request>', "45"),                                 # none
        ('<request id="46"><lin p="1 2 3"/></request>', "46"),                 # rpy missing
        ('<request id="47"><stop now="1"/></request>', "47"),                  # unknown attribute
        ('<request id="48"><ptp q="0 0 0 0 0 0" wait="yes"/></request>', "48"),  # not a boolean
        ('<request id="49"><gvf spec=""/></request>', "49"),                   # empty spec
        ('<request id="50"><gvf spec="axis&#10;r=1"/></request>', "50"),       # a newline inside
        ('<request><stop/></request>', None),                                 # no id
        ('<request id="x1"><stop/></request>', None),                          # id not a number
        ('<reply id="51" status="done"/>', None),                              # a reply is no request
        ('<request id="52" xmlns="urn:other"><stop/></request>', "52"),        # namespace
        ('<request id="53">text<stop/></request>', "53"),                      # text content
        ('<request id="54"><gvf spec="free WAIT"/></request>', "54"),           # the word wait: use the attribute
    ]
    for m, rid in cases_inv:
        [(d, td)] = c.ask(m)
        ok = d is not None and d.get("status") == "error" and d.get("reason", "").startswith("invalid: ")
        ok = ok and d.get("id") == rid
        check(ok, "schema refuses -> error 'invalid: ...', id %s: %r (%s)" % (rid, m, td))

    c.send("<request id=\"60\"><gvf spec=\"" + "x" * 5000 + "\"/></request>")
    d, td = c.reply()
    check(d is not None and d.get("status") == "error" and "line too long" in d.get("reason", ""),
          "a 5000-byte line: error 'line too long' (%s)" % td)
    check(c.line(0.3) is None, "... answered once, the rest of that line skipped")
    c.send("<request id=\"61\"><gvf spec=\"" + "x" * 950 + "\"/></request>")   # fits the line, not the schema
    d, td = c.reply()
    check(d is not None and d.get("id") == "61" and "invalid" in d.get("reason", ""),
          "a 900+ character spec: invalid (%s)" % (td or "")[:120])

    for m in ['<!DOCTYPE request [<!ENTITY a "aaaaaaaaaa">]><request id="62"><gvf spec="&a;"/></request>',
              '<!DOCTYPE lolz [<!ENTITY l "lol"><!ENTITY l2 "&l;&l;&l;&l;&l;&l;&l;&l;&l;&l;">'
              '<!ENTITY l3 "&l2;&l2;&l2;&l2;&l2;&l2;&l2;&l2;&l2;&l2;">]><request id="63"><gvf spec="&l3;"/></request>',
              '<!DOCTYPE r SYSTEM "http://127.0.0.1:9/x.dtd"><request id="64"><stop/></request>']:
        [(d, td)] = c.ask(m)
        check(d is not None and d.get("status") == "error" and "DOCTYPE" in d.get("reason", ""),
              "a DTD is refused: %s... (%s)" % (m[:30], td))

    [(d, td)] = c.ask('<request id="65"><stop/></request>')
    check(attrs(d) == {"id": "65", "status": "done"}, "the connection still works after all that (%s)" % td)
    reqs = fake.requests()[before:]
    check(len(reqs) == 1 and reqs[0].startswith("REQ src=1 client=") and reqs[0].endswith(" id=65 wait=0 STOP"),
          "nothing refused reached the consumer (%s)" % reqs[:3])
    c.close()


def set_grant(fake, c, on, rid):
    """Grant or withdraw through the fake's signal and wait until the producer
    sees it (a probe that is refused reaches no consumer; one that is taken
    is a harmless GET state)."""
    fake.p.send_signal(signal.SIGUSR1 if on else signal.SIGUSR2)
    t0 = time.time()
    while time.time() - t0 < 10:
        [(d, _)] = c.ask('<request id="%d"><get what="state"/></request>' % rid)
        refused = d is not None and "not granted" in d.get("reason", "")
        if refused != on:
            return True
        time.sleep(0.05)
    return False


def test_grant(fake):
    print("external control not granted")
    c = Client(fake.port)
    check(set_grant(fake, c, False, 69), "withdrawn (SIGUSR2 to the fake)")
    before = len(fake.requests())
    [(d, td)] = c.ask('<request id="70"><ptp q="0 0 0 0 0 0" wait="true"/></request>')
    check(d is not None and d.get("status") == "error" and d.get("id") == "70"
          and "not granted" in d.get("reason", ""), "refused with a reason while not granted (%s)" % td)
    [(d, td)] = c.ask('<request id="71"><get what="joints"/></request>')
    check(d is not None and d.get("status") == "error", "a GET too (%s)" % td)
    check(len(fake.requests()) == before, "nothing reached the consumer")
    check(c.line(0.2) is None, "one reply each")
    check(set_grant(fake, c, True, 73), "granted again (SIGUSR1)")
    [(d, td)] = c.ask('<request id="72"><stop/></request>')
    check(attrs(d) == {"id": "72", "status": "done"}, "granted again: done (%s)" % td)
    c.close()


def test_connections(fake):
    print("several connections")
    cs = [Client(fake.port) for _ in range(3)]
    for i, c in enumerate(cs):
        c.send('<request id="%d"><ptp q="%d 0 0 0 0 0" wait="true"/></request>' % (100 + i, i))
    for i, c in enumerate(cs):
        got = [c.reply()[0] for _ in range(2)]
        check([attrs(g) for g in got] == [{"id": str(100 + i), "status": "accepted"},
                                          {"id": str(100 + i), "status": "done"}],
              "client %d gets its own two replies" % i)
        check(c.line(0.2) is None, "client %d gets nothing else" % i)
    # a client that goes away with a request in flight: its reply is dropped
    cs[0].send('<request id="110"><ptp q="0 0 0 0 0 0" wait="true"/></request>')
    cs[0].close()
    time.sleep(0.2)
    [(d, td)] = cs[1].ask('<request id="111"><stop/></request>')
    check(attrs(d) == {"id": "111", "status": "done"}, "the others go on (%s)" % td)
    for c in cs[1:]:
        c.close()
    time.sleep(0.3)

    # a client that shuts its sending side still gets the replies in flight
    c = Client(fake.port)
    c.send_raw(b'<request id="120"><ptp q="0 0 0 0 0 0" wait="true"/></request>\n<request id="121"><stop/></request>')
    c.s.shutdown(socket.SHUT_WR)
    got = [c.reply()[0] for _ in range(3)]
    check(sorted((g.get("id"), g.get("status")) for g in got if g is not None)
          == [("120", "accepted"), ("120", "done"), ("121", "done")],
          "half-closed: the replies to both requests (the last without its newline)")
    check(c.eof(5.0), "then the console closes it")
    c.close()

    # at most 8 at once (the default): the ninth is told and closed
    served = lambda: (lambda c: (c.ask('<request id="1"><get what="state"/></request>')[0][0], c))(Client(fake.port))
    t0 = time.time()
    cs = []
    while len(cs) < 8 and time.time() - t0 < 10:   # the earlier ones' closing may still be under way
        d, c = served()
        if d is not None and d.get("status") == "done":
            cs.append(c)
        else:
            c.close()
            time.sleep(0.05)
    check(len(cs) == 8, "8 connections served at once")
    extra = Client(fake.port)
    d, td = extra.reply()
    check(d is not None and d.get("status") == "error" and "too many" in d.get("reason", ""),
          "a ninth connection: error 'too many connections' (%s)" % td)
    check(extra.eof(5.0), "... and closed")
    extra.close()
    for c in cs:
        c.close()
    t0 = time.time()
    ok = False
    while not ok and time.time() - t0 < 10:
        d, c = served()
        ok = d is not None and d.get("status") == "done"
        c.close()
        if not ok:
            time.sleep(0.05)
    check(ok, "after they closed a new one is served")


def test_fuzz(fake, seed=1, rounds=3000):
    print("fuzz-ish: random bytes, truncated and mutated documents (seed %d, %d inputs)" % (seed, rounds))
    rng = random.Random(seed)
    valid = [
        '<request id="7"><ptp q="0 30 90 0 60 0" wait="true"/></request>',
        '<request id="8"><lin p="620 0 330" rpy="180 0 -90" wait="true"/></request>',
        '<request id="9"><gvf spec="cone at=620,0,330,180,0,-90 l=0,0,-1 phi=25 muv=2"/></request>',
        '<request id="10"><get what="joints"/></request>',
        '<request id="11"><stop/></request>',
    ]
    conns = [Client(fake.port) for _ in range(4)]
    sent = 0
    for i in range(rounds):
        c = conns[rng.randrange(len(conns))]
        v = rng.choice(valid).encode()
        r = rng.random()
        if r < 0.25:
            data = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 200)))
        elif r < 0.5:
            data = v[:rng.randrange(len(v))] + b"\n"
        elif r < 0.8:
            b = bytearray(v)
            for _ in range(rng.randrange(1, 6)):
                b[rng.randrange(len(b))] = rng.randrange(256)
            data = bytes(b) + b"\n"
        elif r < 0.9:
            data = v.replace(b'"', b"", rng.randrange(3)) + b"\n"
        else:
            data = bytes(rng.randrange(256) for _ in range(rng.randrange(4000, 9000)))
        try:
            c.send_raw(data)
            sent += 1
        except OSError:
            pass
        if i % 200 == 199:      # read what came back so that no output buffer fills
            for c in conns:
                while c.line(0.01) is not None:
                    pass
    # end the lines in flight and drain
    for c in conns:
        try:
            c.send_raw(b"\n")
        except OSError:
            pass
    time.sleep(0.5)
    for c in conns:
        while c.line(0.1) is not None:
            pass
        c.close()
    check(fake.alive(), "the producer survived %d random inputs" % sent)
    c = Client(fake.port)
    [(d, td)] = c.ask('<request id="999"><get what="state"/></request>')
    check(d is not None and d.get("status") == "done", "and answers a valid request afterwards (%s)" % td)
    c.close()
    # a client that never reads: its replies pile up to the bound, then it is dropped
    t1 = time.time()
    c = Client(fake.port)
    c.s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    # long requests whose replies are long too (the schema quotes the value)
    big = ('<request id="5"><lin p="%s" rpy="0 0 0"/></request>\n' % ("9" * 900)).encode() * 200
    dropped = False
    for _ in range(150):
        try:
            c.send_raw(big)
        except OSError:
            break
        if "more than 262144 bytes of replies not read" in open(fake.err.name).read():
            dropped = True
            break
    c.close()
    for _ in range(50):
        dropped = dropped or "more than 262144 bytes of replies not read" in open(fake.err.name).read()
        if dropped:
            break
        time.sleep(0.1)
    check(dropped, "a client that never reads is closed once 256 KiB of replies wait (%.1f s)" % (time.time() - t1))
    c = Client(fake.port)
    [(d, td)] = c.ask('<request id="998"><get what="state"/></request>')
    check(fake.alive() and d is not None and d.get("status") == "done",
          "and the others go on (%s)" % td)
    c.close()


def schema_check(xsd, out):
    print("every reply (%d) against the schema with xmllint" % len(REPLIES))
    d = os.path.join(out, "replies")
    os.makedirs(d, exist_ok=True)
    for f in os.listdir(d):
        os.unlink(os.path.join(d, f))
    files = []
    for i, r in enumerate(REPLIES):
        check_line = "\n" not in r and "\r" not in r
        if not check_line:
            check(False, "reply %d is one line" % i)
        p = os.path.join(d, "r%05d.xml" % i)
        with open(p, "w") as f:
            f.write(r + "\n")
        files.append(p)
    bad = []
    for k in range(0, len(files), 200):
        res = subprocess.run(["xmllint", "--noout", "--schema", xsd] + files[k:k + 200],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for line in res.stderr.splitlines():
            if line.endswith(" validates"):
                continue
            bad.append(line)
    check(not bad, "all %d replies validate against %s%s" % (len(files), xsd, "" if not bad else ": " + "; ".join(bad[:5])))
    # and the examples of the contract (requests) validate too
    ex = os.path.join(out, "examples")
    os.makedirs(ex, exist_ok=True)
    samples = [
        '<request id="7"><ptp q="0 30 90 0 60 0" wait="true"/></request>',
        '<request id="8"><lin p="620 0 330" rpy="180 0 -90" wait="true"/></request>',
        '<request id="9"><gvf spec="cone at=620,0,330,180,0,-90 l=0,0,-1 phi=25 muv=2"/></request>',
        '<request id="10"><get what="joints"/></request>',
        '<request id="11"><stop/></request>',
    ]
    fs = []
    for i, s in enumerate(samples):
        p = os.path.join(ex, "q%d.xml" % i)
        open(p, "w").write(s + "\n")
        fs.append(p)
    res = subprocess.run(["xmllint", "--noout", "--schema", xsd] + fs, stderr=subprocess.PIPE, text=True,
                         stdout=subprocess.PIPE)
    check(res.returncode == 0, "the contract's example requests validate with xmllint")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fake", required=True, help="the fake console (ASan build)")
    ap.add_argument("--fake-plain", help="the fake console built as the console builds the producer")
    ap.add_argument("--xsd", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--fuzz-rounds", type=int, default=3000)
    ap.add_argument("--tsan", action="store_true", help="--fake is a ThreadSanitizer build")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    t0 = time.time()
    env = {"ASAN_OPTIONS": "detect_leaks=1:abort_on_error=1:log_path=" + os.path.join(a.out, "asan"),
           "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1:log_path=" + os.path.join(a.out, "ubsan"),
           "TSAN_OPTIONS": "halt_on_error=1:second_deadlock_stack=1:log_path=" + os.path.join(a.out, "tsan")}
    san = "tsan" if a.tsan else "asan"
    for f in os.listdir(a.out):
        if f.startswith(("asan.", "ubsan.", "tsan.")) and f.split(".")[-1].isdigit():
            os.unlink(os.path.join(a.out, f))
    fake = Fake(a.fake, a.out, san + "-run", ["--allow-external", "--task-ms", "30"], env)
    try:
        for t in (test_contract, test_failures, test_refusals, test_grant, test_connections,
                  lambda f: test_fuzz(f, rounds=a.fuzz_rounds)):
            t1 = time.time()
            t(fake)
            print("  (%.1f s)" % (time.time() - t1))
    finally:
        rc = fake.stop()
    check(rc == 0, "the %s build exits 0 at SIGTERM (rc %d)" % (san, rc))
    reports = [f for f in os.listdir(a.out) if f.startswith(("asan.", "ubsan.", "tsan.")) and f.split(".")[-1].isdigit()]
    check(not reports, "no sanitizer report (%s)" % reports)

    if a.fake_plain:
        print("the plain build (the object modicas-console links)")
        plain = Fake(a.fake_plain, a.out, "plain")   # not granted: started without --allow-external
        c = Client(plain.port)
        [(d, td)] = c.ask('<request id="1"><stop/></request>')
        check(d is not None and d.get("status") == "error" and "not granted" in d.get("reason", ""),
              "without --allow-external every request is refused (%s)" % td)
        check(set_grant(plain, c, True, 3), "granted by SIGUSR1")
        (x, tx), (y, ty) = c.ask('<request id="2"><ptp q="0 30 90 0 60 0" wait="true"/></request>', 2)
        check(attrs(x) == {"id": "2", "status": "accepted"} and attrs(y) == {"id": "2", "status": "done"},
              "granted: accepted, done (%s | %s)" % (tx, ty))
        c.close()
        check(plain.stop() == 0, "the plain build exits 0")

    schema_check(a.xsd, a.out)
    print("xml-test: %d checks failed, %.1f s" % (len(FAILS), time.time() - t0))
    return 1 if FAILS else 0


if __name__ == "__main__":
    sys.exit(main())
