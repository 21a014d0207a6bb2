#!/usr/bin/env python3
"""notify_test.py - modicasd's systemd notifications against a fake NOTIFY_SOCKET.

A datagram socket plays systemd's side of sd_notify(3). modicasd runs on the
`ideal` HAL, paced to real time, with DDS on (loopback, a partition of its
own, domain 171) and WATCHDOG_USEC=200000 (pings due every 0.1 s). Checks:
  1. READY=1 arrives (after the HAL and the comm process are open);
  2. WATCHDOG=1 arrives at about half the interval while all is well;
  3. SIGSTOP of the comm child (modicasd-comm) stops the pings: none from
     0.25 s after the stop until the supervisor has replaced the child (it
     counts a stall after the host lease, 0.5 s), then they come again;
  4. WATCHDOG_PID naming another process: READY=1 but no pings;
  5. SIGTERM: STOPPING=1 and exit.
Usage: notify_test.py BIN_DIR [WORK_DIR]   (exit 0 pass, 1 fail; WORK_DIR
gets the socket and modicasd's stderr, default a temporary directory,
removed after a pass)
"""
import os, shutil, signal, socket, subprocess, sys, tempfile, time

BIN = sys.argv[1] if len(sys.argv) > 1 else "build/bin"
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
URI = "file://" + os.path.join(ROOT, "config", "cyclonedds-loopback.xml")
fails = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        fails.append(what)


def children(pid):
    out = []
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/stat") as f:
                st = f.read()
            comm = st[st.index("(") + 1:st.rindex(")")]
            ppid = int(st[st.rindex(")") + 2:].split()[1])
        except (OSError, ValueError):
            continue
        if ppid == pid:
            out.append((int(d), comm))
    return out


def start(tmp, extra_env):
    path = os.path.join(tmp, "notify.sock")
    if os.path.exists(path):
        os.unlink(path)
    s = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    s.bind(path)
    env = dict(os.environ, NOTIFY_SOCKET=path, CYCLONEDDS_URI=URI)
    env.update(extra_env)
    err = open(os.path.join(tmp, "modicasd.err"), "w")
    p = subprocess.Popen([os.path.join(BIN, "modicasd"), "--hal", "ideal", "--clock", "sim",
                          "--pace", "1", "--domain", "171", "--partition",
                          f"modicas-test-{os.getpid()}", "--host-lease", "0.5"],
                         env=env, stdout=subprocess.DEVNULL, stderr=err)
    return s, p


def recv_until(s, deadline, log):
    """Collects (t, message) until the deadline."""
    while True:
        left = deadline - time.monotonic()
        if left <= 0:
            return
        s.settimeout(left)
        try:
            m = s.recv(4096).decode()
        except socket.timeout:
            return
        log.append((time.monotonic(), m))


def wait_for(s, word, timeout, log):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        s.settimeout(max(0.01, end - time.monotonic()))
        try:
            m = s.recv(4096).decode()
        except socket.timeout:
            break
        log.append((time.monotonic(), m))
        if word in m.split("\n"):
            return True
    return False


def stop(p, s, log):
    p.send_signal(signal.SIGTERM)
    got = wait_for(s, "STOPPING=1", 10, log)
    try:
        rc = p.wait(10)
    except subprocess.TimeoutExpired:
        p.kill()
        rc = p.wait()
    s.close()
    return got, rc


def main():
    own = len(sys.argv) <= 2
    tmp = tempfile.mkdtemp(prefix="modicas-notify-") if own else os.path.abspath(sys.argv[2])
    os.makedirs(tmp, exist_ok=True)
    # --- 1-3, 5: the watchdog on -----------------------------------------
    s, p = start(tmp, {"WATCHDOG_USEC": "200000"})
    log = []
    try:
        check(wait_for(s, "READY=1", 30, log), "READY=1 received")
        t_ready = time.monotonic()
        recv_until(s, t_ready + 1.5, log)
        pings = [t for t, m in log if t >= t_ready and m == "WATCHDOG=1"]
        gaps = [b - a for a, b in zip(pings, pings[1:])]
        check(len(pings) >= 8, f"WATCHDOG=1 while all is well: {len(pings)} in 1.5 s (>= 8)")
        med = sorted(gaps)[len(gaps) // 2] if gaps else -1
        check(0.09 <= med <= 0.15, f"median gap between pings {med:.3f} s (half the interval)")
        check(bool(gaps) and max(gaps) < 1.0,
              f"largest gap between pings {max(gaps) if gaps else -1:.3f} s (< 1.0, a loaded machine)")
        kids = [k for k, c in children(p.pid) if c == "modicasd-comm"]
        check(len(kids) == 1, f"one comm child (modicasd-comm): {kids}")
        if kids:
            t_stop = time.monotonic()
            os.kill(kids[0], signal.SIGSTOP)
            log2 = []
            recv_until(s, t_stop + 6.0, log2)
            after = [t - t_stop for t, m in log2 if m == "WATCHDOG=1"]
            silent = [t for t in after if 0.25 <= t <= 0.5]
            check(not silent, f"no WATCHDOG=1 from 0.25 s to 0.5 s after SIGSTOP (got {silent})")
            resumed = [t for t in after if t > 0.5]
            check(bool(resumed), "pings resume once the supervisor replaced the child "
                                 f"(first at {resumed[0] if resumed else -1:.2f} s)")
            new = [k for k, c in children(p.pid) if c == "modicasd-comm"]
            check(bool(new) and kids[0] not in new, f"a new comm child: {new}")
            try:
                os.kill(kids[0], signal.SIGCONT)  # if it still exists
            except ProcessLookupError:
                pass
        got, rc = stop(p, s, log)
        check(got, "STOPPING=1 on SIGTERM")
        check(rc in (0, 1), f"modicasd exit code {rc} (0 or 1 after SIGTERM)")
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    # --- 4: WATCHDOG_PID names another process ---------------------------
    s, p = start(tmp, {"WATCHDOG_USEC": "200000", "WATCHDOG_PID": "1"})
    log = []
    try:
        check(wait_for(s, "READY=1", 30, log), "READY=1 with WATCHDOG_PID of another process")
        recv_until(s, time.monotonic() + 0.8, log)
        check(not [m for _, m in log if m == "WATCHDOG=1"], "no WATCHDOG=1 then")
        stop(p, s, log)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    if fails:
        sys.stderr.write(open(os.path.join(tmp, "modicasd.err")).read())
        print(f"notify_test: {len(fails)} check(s) failed")
        return 1
    print("notify_test: all checks passed")
    if own:
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
