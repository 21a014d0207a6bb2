#!/usr/bin/env python3
"""console.py - boots the modicas image in QEMU and drives its serial console.

    console.py --qemu 'QEMU ARGV...' --log FILE --out DIR [--password NEW]
               [--boot-timeout S] [--test-timeout S]

Starts QEMU (its stdio is the guest's ttyS0), waits for the login prompt
(that time is the boot time), logs in as root with the image's first-boot
password 'modicas' and sets NEW as the console forces it to, mounts the 9p
share 'modicas_test' on /mnt, runs /mnt/in_guest.sh there, powers the guest
off and writes DIR/console.json: boot_s (QEMU start to login prompt),
login_ok, guest_rc (in_guest.sh's exit code), poweroff_s.
Standard library only. Exit codes: 0 the guest script passed, 1 it failed
or a step timed out (console.json says which), 2 usage.
"""
import argparse, json, os, re, select, shlex, subprocess, sys, time


class Console:
    def __init__(self, argv, log):
        self.p = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                  stderr=subprocess.STDOUT, bufsize=0)
        self.buf = b""
        self.log = open(log, "wb")

    def expect(self, patterns, timeout):
        """Waits for the first of the regexes (bytes); returns its index, or -1 on timeout/EOF."""
        regs = [re.compile(p) for p in patterns]
        end = time.monotonic() + timeout
        while True:
            for i, r in enumerate(regs):
                m = r.search(self.buf)
                if m:
                    self.buf = self.buf[m.end():]
                    return i
            left = end - time.monotonic()
            if left <= 0:
                return -1
            r, _, _ = select.select([self.p.stdout], [], [], min(left, 1.0))
            if r:
                chunk = os.read(self.p.stdout.fileno(), 65536)
                if not chunk:
                    return -1
                self.log.write(chunk)
                self.log.flush()
                self.buf = (self.buf + chunk)[-65536:]

    def send(self, text):
        # slowly: the guest's tty under TCG may drop a burst
        for i in range(0, len(text), 16):
            self.p.stdin.write(text[i:i + 16].encode())
            self.p.stdin.flush()
            time.sleep(0.02)

    def close(self, timeout):
        try:
            self.p.wait(timeout)
        except subprocess.TimeoutExpired:
            self.p.kill()
            self.p.wait()
        self.log.close()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--qemu", required=True)
    ap.add_argument("--log", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--password", default="image-test-Pa10.6c")
    ap.add_argument("--boot-timeout", type=float, default=900)
    ap.add_argument("--test-timeout", type=float, default=900)
    a = ap.parse_args()
    res = {"boot_s": None, "login_ok": False, "guest_rc": None, "poweroff_s": None, "failed_step": None}
    t0 = time.monotonic()
    c = Console(shlex.split(a.qemu), a.log)

    def fail(step):
        res["failed_step"] = step
        print(f"console.py: {step}: timed out or QEMU ended (see {a.log})", file=sys.stderr)

    try:
        if c.expect([rb"modicas-rt login: "], a.boot_timeout) < 0:
            return fail("boot to the login prompt")
        res["boot_s"] = round(time.monotonic() - t0, 1)
        c.send("root\r")
        if c.expect([rb"Password: "], 60) < 0:
            return fail("password prompt")
        c.send("modicas\r")
        # the image's password is expired: the console asks for a new one
        i = c.expect([rb"[Cc]urrent password: ", rb"New password: ", rb"# $"], 120)
        if i < 0:
            return fail("first-login password change")
        if i == 0:
            c.send("modicas\r")
            if c.expect([rb"New password: "], 60) < 0:
                return fail("new password prompt")
        if i in (0, 1):
            c.send(a.password + "\r")
            if c.expect([rb"Retype new password: "], 60) < 0:
                return fail("retype password prompt")
            c.send(a.password + "\r")
            if c.expect([rb"# $"], 120) < 0:
                return fail("shell prompt after the password change")
        res["login_ok"] = True
        c.send("stty cols 200; export TERM=dumb; PS1='G> '\r")
        c.expect([rb"G> $"], 60)
        c.send("mount -t 9p -o trans=virtio,version=9p2000.L,msize=262144 modicas_test /mnt && "
               "bash /mnt/in_guest.sh /mnt/out; echo GUEST_RC=$((0+$?))_END\r")
        if c.expect([rb"GUEST_RC=\d+_END"], a.test_timeout) < 0:
            return fail("in_guest.sh")
        m = re.findall(rb"GUEST_RC=(\d+)_END", open(a.log, "rb").read())
        res["guest_rc"] = int(m[-1]) if m else None
        tp = time.monotonic()
        c.send("sync; umount /mnt; systemctl poweroff\r")
        c.close(180)
        res["poweroff_s"] = round(time.monotonic() - tp, 1)
    finally:
        if c.p.poll() is None:
            c.p.kill()
            c.p.wait()
        with open(os.path.join(a.out, "console.json"), "w") as f:
            json.dump(res, f, indent=1)
            f.write("\n")
    return 0 if res["guest_rc"] == 0 else 1


if __name__ == "__main__":
    rc = main()
    sys.exit(1 if rc is None else rc)
