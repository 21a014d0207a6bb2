#!/usr/bin/python3
"""bench_console.py - the console's figures for `make bench` (issue 10,
section 6): modicasd (MuJoCo plant, --clock realtime, 1 kHz) and
modicas-console at --tel-hz 60 with two WebSocket clients (python3-websocket)
for --seconds (default 10), DDS domain 182, loopback only. Writes JSON:

  rate_hz            telemetry frames a client received per second, per client
  latency_ms.console the console's part: its DDS receipt of the packet (tel
                     `rx`, CLOCK_MONOTONIC) -> the client's receipt, p50/p99
  latency_ms.cycle_to_client
                     the target's cycle -> the client. The target stamps a
                     packet with t = tick * period, not with a clock the host
                     shares, so the cycle's time on the host clock is taken as
                     t + min(rx - t) over each second (the fastest packet of
                     that second: its own DDS transit, tens of microseconds on
                     loopback, is left out): a lower bound, p50/p99
  latency_ms.cycle_to_dds
                     the same for the console's DDS receipt alone
  cpu_percent        the console's CPU time over the window / wall time (100 = one core)
  load_avg           the machine's 1-minute load at the end (the machine is shared)
"""
import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), 'tests', 'console'))
from console_env import Client, Stack  # noqa: E402


def pct(v, p):
    if not v:
        return None
    s = sorted(v)
    return s[min(len(s) - 1, int(round(p / 100.0 * (len(s) - 1))))]


def cpu_s(pid):
    with open('/proc/%d/stat' % pid) as f:
        fields = f.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--build', default='build')
    ap.add_argument('--out', default='build/bench/console.json')
    ap.add_argument('--seconds', type=float, default=10)
    ap.add_argument('--domain', type=int, default=182)
    a = ap.parse_args()
    logdir = os.path.join(os.path.abspath(a.build), 'bench', 'console-logs')
    st = Stack(a.build, a.domain, 'console-bench', clock='realtime', console_args=['--tel-hz', '60'], logdir=logdir)
    try:
        clients = [Client(st.url), Client(st.url)]
        for c in clients:
            c.wait(lambda m: m['type'] == 'tel', 20)
        time.sleep(1.0)
        marks = [c.mark() for c in clients]
        c0, w0 = cpu_s(st.console.pid), time.monotonic()
        time.sleep(a.seconds)
        c1, w1 = cpu_s(st.console.pid), time.monotonic()
        res = {'seconds': round(w1 - w0, 3), 'tel_hz_set': 60, 'clients': len(clients)}
        rates, lat_con, lat_tot, lat_dds = [], [], [], []
        for c, mk in zip(clients, marks):
            with c.cv:
                tel = [(t, m) for t, m in c.msgs[mk:] if m['type'] == 'tel' and w0 <= t <= w1]
            rates.append(round(len(tel) / (w1 - w0), 2))
            # per second: the offset of the target's t on the host clock
            by_sec = {}
            for t, m in tel:
                k = int(m['t'])
                by_sec[k] = min(by_sec.get(k, 1e9), m['rx'] - m['t'])
            for t, m in tel:
                off = by_sec[int(m['t'])]
                lat_con.append((t - m['rx']) * 1e3)
                lat_tot.append((t - (m['t'] + off)) * 1e3)
                lat_dds.append((m['rx'] - (m['t'] + off)) * 1e3)
        q = lambda v: {'p50': round(pct(v, 50), 3), 'p99': round(pct(v, 99), 3), 'n': len(v)}
        res['rate_hz'] = rates
        res['latency_ms'] = {'console': q(lat_con), 'cycle_to_client': q(lat_tot), 'cycle_to_dds': q(lat_dds)}
        res['cpu_percent'] = round(100.0 * (c1 - c0) / (w1 - w0), 2)
        res['load_avg'] = os.getloadavg()[0]
        for c in clients:
            c.close()
    finally:
        st.stop()
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    with open(a.out, 'w') as f:
        json.dump(res, f, indent=2)
        f.write('\n')
    print(json.dumps(res))
    return 0


if __name__ == '__main__':
    sys.exit(main())
