"""console_env.py - starts modicasd (MuJoCo plant, simulated clock paced to
real time) and modicas-console on a DDS domain and a partition of their own,
loopback only (config/cyclonedds-loopback.xml), for the console's tests and
benchmark. modicasd gets --host-lease 5 (default 0.5), which is also how long
its comm process may fall silent: on the shared 2-core machine at load 20-30 a
starting chromium starved a participant's liveliness past 0.5 s (HOST_LOST)
and the comm process past 2 s (COMM_LOST);
the lease is not what is tested here; a WebSocket client (python3-websocket) that records what comes."""
import json
import os
import subprocess
import threading
import time

import websocket

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


class Stack:
    def __init__(self, build, domain, tag, clock='sim', console_args=(), logdir=None, host_lease=5.0):
        self.build = os.path.abspath(build)
        self.domain = domain
        self.partition = '%s-%d' % (tag, os.getpid())
        self.logdir = logdir or os.path.join(self.build, 'console')
        os.makedirs(self.logdir, exist_ok=True)
        self.env = dict(os.environ)
        self.env['CYCLONEDDS_URI'] = 'file://' + os.path.join(ROOT, 'config', 'cyclonedds-loopback.xml')
        self.env.setdefault('EGL_PLATFORM', 'surfaceless')
        self.procs = []
        bin_ = os.path.join(self.build, 'bin')
        md = [os.path.join(bin_, 'modicasd'), '--hal', 'mujoco', '--clock', clock, '--domain', str(domain),
              '--host-lease', str(host_lease),
              '--partition', self.partition]
        if clock == 'sim':
            md += ['--pace', '1']
        self.md = self._spawn(md, 'modicasd.log')
        self.url = self.start_console(list(console_args))

    def _spawn(self, argv, log, stdout=None):
        f = open(os.path.join(self.logdir, log), 'w')
        p = subprocess.Popen(argv, env=self.env, stdout=stdout or f, stderr=f, stdin=subprocess.DEVNULL)
        self.procs.append(p)
        return p

    def start_console(self, extra, log='console.log', http='127.0.0.1:0'):
        argv = [os.path.join(self.build, 'bin', 'modicas-console'), '--domain', str(self.domain), '--partition',
                self.partition, '--http', http, '--connect-timeout', '30'] + extra
        if '--xml' not in extra:    # the external producer on a free port: consoles side by side
            argv += ['--xml', '127.0.0.1:0']
        p = self._spawn(argv, log, stdout=subprocess.PIPE)
        line = p.stdout.readline().decode().strip()
        if not line.startswith('http://'):
            raise RuntimeError('modicas-console printed no URL (see %s)' % os.path.join(self.logdir, log))
        self.console = p
        return line

    def stop(self):
        for p in reversed(self.procs):
            if p.poll() is None:
                p.terminate()
        for p in reversed(self.procs):
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


class Client:
    """A WebSocket client of the console: keeps every message with the time it came."""

    def __init__(self, url, query=''):
        ws_url = url.split('?')[0].replace('http://', 'ws://') + 'ws' + query
        self.ws = websocket.create_connection(ws_url, timeout=10)
        self.msgs = []
        self.cv = threading.Condition()
        self.next_id = 1000
        self.closed = False
        self.th = threading.Thread(target=self._run, daemon=True)
        self.th.start()

    def _run(self):
        while True:
            try:
                s = self.ws.recv()
            except Exception:
                break
            now = time.monotonic()
            try:
                m = json.loads(s)
            except ValueError:
                continue
            with self.cv:
                self.msgs.append((now, m))
                self.cv.notify_all()
        with self.cv:
            self.closed = True
            self.cv.notify_all()

    def send(self, obj):
        self.ws.send(json.dumps(obj))

    def wait(self, pred, timeout=10, start=0):
        """The first message (index >= start) for which pred holds, or None."""
        end = time.monotonic() + timeout
        i = start
        with self.cv:
            while True:
                while i < len(self.msgs):
                    if pred(self.msgs[i][1]):
                        return self.msgs[i][1]
                    i += 1
                left = end - time.monotonic()
                if left <= 0 or self.closed:
                    return None
                self.cv.wait(left)

    def mark(self):
        with self.cv:
            return len(self.msgs)

    def cmd(self, line, wait=False, timeout=30):
        self.next_id += 1
        i = self.next_id
        start = self.mark()
        self.send({'type': 'cmd', 'id': i, 'line': line, 'wait': wait})
        return self.wait(lambda m: m['type'] == 'reply' and m['id'] == i and m['status'] != 'accepted', timeout,
                         start)

    def latest(self, type_):
        with self.cv:
            for _, m in reversed(self.msgs):
                if m['type'] == type_:
                    return m
        return None

    def close(self):
        try:
            self.ws.close()
        except Exception:
            pass
