#!/usr/bin/python3
"""test_console.py - the operator console in a real browser (issue 10,
section 5; docs/console.md): headless chromium through Debian's selenium
against modicasd --hal mujoco --clock sim --pace 1 and modicas-console, DDS
domain 181 and a partition of this run's own, loopback only. Screenshots and
logs in BUILD/console/. Prints one line per check and 'N passed, M failed';
exit 0 only if every check passed.

The oracles: the joint angles typed into the PTP widget (the page must show
them within 0.1 deg once the move is done), the telemetry the console sends
(independent of the page: a WebSocket client of its own), the state table
of Fig. 4.6 as docs/protocol.md writes it.
"""
import argparse
import os
import sys
import time

from selenium import webdriver
from selenium.webdriver.chrome.options import Options
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from console_env import Client, Stack  # noqa: E402

APP_SCRIPTS = ['view3d.js', 'plots.js', 'teach.js', 'calib.js', 'gvf.js']   # the Application/Visualization parts


class Checks:
    def __init__(self, out):
        self.passed = 0
        self.failed = []
        self.out = out
        self.page = None   # the driver whose page log and screenshot a failure keeps

    def check(self, name, ok, detail=''):
        print('%s  %s%s' % ('PASS' if ok else 'FAIL', name, ('  (' + detail + ')') if detail else ''), flush=True)
        if ok:
            self.passed += 1
        else:
            self.failed.append(name)
            if self.page:
                try:
                    n = len(self.failed)
                    self.page.save_screenshot(os.path.join(self.out, 'fail-%d.png' % n))
                    print('      page log: ' + ' | '.join(text(self.page, 'log').splitlines()[-6:]), flush=True)
                except Exception:
                    pass
        return ok


def browser():
    o = Options()
    for a in ['--headless=new', '--use-angle=swiftshader', '--no-sandbox', '--disable-gpu-sandbox',
              '--window-size=1400,1200', '--disable-dev-shm-usage']:
        o.add_argument(a)
    o.binary_location = '/usr/bin/chromium'
    o.set_capability('goog:loggingPrefs', {'browser': 'ALL'})
    return webdriver.Chrome(service=Service('/usr/bin/chromedriver'), options=o)


def until(fn, timeout=10, period=0.05):
    end = time.monotonic() + timeout
    v = fn()
    while not v and time.monotonic() < end:
        time.sleep(period)
        v = fn()
    return v


def tid(d, name):
    return d.find_element(By.CSS_SELECTOR, '[data-testid="%s"]' % name)


def text(d, name):
    return tid(d, name).text.strip()


def joints(d):
    try:
        return [float(x) for x in text(d, 'joints').split()]
    except ValueError:
        return None


def js_errors(d, www):
    bad = []
    for e in d.get_log('browser'):
        if e['level'] != 'SEVERE':
            continue
        msg = e['message']
        # a panel's script that is not installed in this build (another part of issue 10)
        if any(('/static/' + s) in msg and not os.path.exists(os.path.join(www, s)) for s in APP_SCRIPTS) and '404' in msg:
            continue
        bad.append(msg)
    return bad


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--build', default='build')
    ap.add_argument('--domain', type=int, default=181)
    a = ap.parse_args()
    out = os.path.join(os.path.abspath(a.build), 'console')
    www = os.path.join(os.path.abspath(a.build), 'share', 'modicas', 'console')
    os.makedirs(out, exist_ok=True)
    c = Checks(out)
    t_start = time.monotonic()
    st = Stack(a.build, a.domain, 'console-test', console_args=['--selftest'], logdir=out)
    d1 = d2 = watch = None
    try:
        watch = Client(st.url)   # an independent view of the telemetry
        c.check('the console says hello', watch.wait(lambda m: m['type'] == 'hello') is not None)

        d1 = browser()
        c.page = d1
        d1.get(st.url)
        c.check('page shows the state CONFIGURATION', until(lambda: text(d1, 'state') == 'CONFIGURATION', 15),
                text(d1, 'state'))
        d1.save_screenshot(os.path.join(out, '01-loaded.png'))
        c.check('without control INIT is disabled', not tid(d1, 'init').is_enabled())

        tid(d1, 'take-control').click()
        c.check('take control: INIT enabled', until(lambda: tid(d1, 'init').is_enabled()))
        c.check('in CONFIGURATION the state forbids START and PTP (disabled)',
                not tid(d1, 'start').is_enabled() and not tid(d1, 'ptp-go').is_enabled())

        tid(d1, 'init').click()
        c.check('INIT from the button: WAIT', until(lambda: text(d1, 'state') == 'WAIT', 15), text(d1, 'state'))
        c.check('in WAIT: START enabled, PTP disabled',
                until(lambda: tid(d1, 'start').is_enabled()) and not tid(d1, 'ptp-go').is_enabled())
        tid(d1, 'start').click()
        c.check('START from the button: RUNNING', until(lambda: text(d1, 'state') == 'RUNNING', 15),
                text(d1, 'state'))
        until(lambda: tid(d1, 'unlock').is_enabled())
        tid(d1, 'unlock').click()
        ok = until(lambda: (watch.latest('status') or {}).get('brakes') == [False] * 6, 10)
        c.check('UNLOCK from the button: every brake released (status)', bool(ok))

        # PTP from the widget
        target = [12.5, 25.0, 40.0, -10.0, 35.0, 20.0]
        until(lambda: tid(d1, 'ptp-go').is_enabled())
        for i, v in enumerate(target):
            e = tid(d1, 'ptp-q%d' % (i + 1))
            e.clear()
            e.send_keys(str(v))
        tid(d1, 'ptp-go').click()
        def reached():
            q = joints(d1)
            return q and len(q) == 6 and max(abs(x - y) for x, y in zip(q, target)) < 0.1
        ok = until(reached, 30)
        c.check('PTP from the widget: the joints shown within 0.1 deg of the target', bool(ok), str(joints(d1)))
        d1.save_screenshot(os.path.join(out, '02-ptp.png'))

        # second browser: read-only
        d2 = browser()
        d2.get(st.url)
        until(lambda: text(d2, 'state') == 'RUNNING', 15)
        tid(d2, 'take-control').click()
        time.sleep(0.5)
        c.check('a second browser is read-only (its commands disabled, control stays)',
                not tid(d2, 'ptp-go').is_enabled() and not tid(d2, 'stop').is_enabled() and
                not tid(d2, 'jog-j1-plus').is_enabled() and 'you' not in text(d2, 'holder') and
                'you' in text(d1, 'holder'), text(d2, 'holder'))
        d2.save_screenshot(os.path.join(out, '03-second-browser.png'))

        # jog j1+ held 1 s
        def q1():
            t = watch.latest('tel')
            return t['q_deg'][0], t['qd_degs'][0]
        q_before = q1()[0]
        btn = tid(d1, 'jog-j1-plus')
        ActionChains(d1).click_and_hold(btn).perform()
        time.sleep(1.0)
        moving = q1()
        ActionChains(d1).release(btn).perform()
        t_rel = time.monotonic()
        c.check('jog j1+ held 1 s moves joint 1', moving[0] - q_before > 1.0 and moving[1] > 1.0,
                'q1 %.2f -> %.2f deg, qd1 %.2f deg/s' % (q_before, moving[0], moving[1]))
        time.sleep(0.6)
        a_ = q1()
        time.sleep(0.3)
        b_ = q1()
        c.check('releasing it stops the arm', abs(b_[1]) < 0.05 and abs(b_[0] - a_[0]) < 0.02,
                'qd1 %.3f deg/s, q1 moved %.3f deg in 0.3 s' % (b_[1], b_[0] - a_[0]))
        others = [j for j in range(1, 6) if abs(watch.latest('tel')['q_deg'][j] - target[j]) > 0.1]
        c.check('only joint 1 moved', not others, str(others))

        # closing the page while jogging (no release: the socket goes). The
        # browser stays: the page's tab is closed, another tab remains.
        page = d1.current_window_handle
        d1.switch_to.new_window('tab')
        spare = d1.current_window_handle
        d1.switch_to.window(page)
        btn = tid(d1, 'jog-j1-minus')
        ActionChains(d1).click_and_hold(btn).perform()
        ok = until(lambda: q1()[1] < -1.0, 3)
        mark = watch.mark()
        t_close = time.monotonic()
        d1.close()
        d1.switch_to.window(spare)
        c.page = d2
        # first telemetry after the close with the arm at rest, and it stays so
        def stopped_at():
            with watch.cv:
                tel = [(m['rx'], m['qd_degs']) for _, m in watch.msgs[mark:] if m['type'] == 'tel']
            for i, (rx, qd) in enumerate(tel):
                if rx > t_close and all(abs(x) < 0.05 for x in qd) and len(tel) - i > 5 and \
                        all(all(abs(x) < 0.05 for x in q) for _, q in tel[i:]):
                    return rx
            return None
        time.sleep(1.0)
        t_stop = stopped_at()
        dt = (t_stop - t_close) if t_stop else None
        c.check('closing the page while jogging stops the arm within 0.2 s', bool(ok) and dt is not None and dt < 0.2,
                'jogging %s; at rest %s s after the close' % (bool(ok), '%.3f' % dt if dt is not None else 'never'))
        c.check('the browser that went released control',
                until(lambda: (watch.latest('status') or {}).get('holder', 1) is None, 3) is not None)

        # execution modules (exec.h) through the selftest panels, from a WebSocket client
        watch.send({'type': 'take_control'})
        watch.wait(lambda m: m['type'] == 'control' and m['you'])
        m0 = watch.mark()
        watch.send({'type': 'task', 'panel': 'selftest', 'action': 'run', 'seconds': 5})
        r1 = watch.wait(lambda m: m['type'] == 'task' and m['panel'] == 'selftest' and m['state'] == 'running' and
                        m['progress'] > 0, 5, m0)
        m1 = watch.mark()
        watch.send({'type': 'task', 'panel': 'selftest', 'action': 'run', 'seconds': 1})
        ended = watch.wait(lambda m: m['type'] == 'task' and m['panel'] == 'selftest' and m['state'] != 'running',
                           5, m1)
        c.check('exec: a new task of a panel ends its old one', r1 is not None and ended is not None and
                ended['state'] == 'stopped', str(ended))
        m2 = watch.mark()
        watch.send({'type': 'task', 'panel': 'selftest2', 'action': 'run', 'seconds': 1, 'blank': True})
        done1 = watch.wait(lambda m: m['type'] == 'task' and m['panel'] == 'selftest' and m['state'] == 'done', 5, m2)
        done2 = watch.wait(lambda m: m['type'] == 'task' and m['panel'] == 'selftest2' and m['state'] == 'done', 5, m2)
        c.check('exec: tasks of two panels run in parallel, both end done', done1 is not None and done2 is not None)
        blanked = any(m['type'] == 'gui' and not m['enabled']['ptp'] and 'motion' in m['blanked']
                      for _, m in watch.msgs[m2:])
        c.check('exec: a task that blanks motion disables PTP meanwhile', blanked)
        r = watch.cmd('PTP 0 0 0 0 0 0', wait=False)
        c.check('GUI handler blanks only: the command still goes (the target decides)', r and r['status'] == 'done',
                str(r))

        # waited tasks: a newer motion supersedes the older (its own participant each)
        until(lambda: watch.latest('status')['substate'] == 'HOLD', 10)
        m3 = watch.mark()
        watch.send({'type': 'cmd', 'id': 1, 'line': 'PTP 40 0 0 0 0 0', 'wait': True})
        time.sleep(0.4)
        watch.send({'type': 'cmd', 'id': 2, 'line': 'PTP 0 30 90 0 60 0', 'wait': True})
        fin = lambda i: (lambda m: m['type'] == 'reply' and m['id'] == i and m['status'] != 'accepted')
        r1 = watch.wait(fin(1), 20, m3)
        r2 = watch.wait(fin(2), 30, m3)
        acc1 = watch.wait(lambda m: m['type'] == 'reply' and m['id'] == 1 and m['status'] == 'accepted', 1, m3)
        c.check('a waited PTP superseded by a newer one: accepted, then failed with SUPERSEDED (16); the newer done',
                acc1 is not None and r1 and r1['status'] == 'failed' and r1['code'] == 16 and r2 and
                r2['status'] == 'done', '%s / %s' % (r1, r2))
        # jog in CVEL: the TCP moves along base z only
        p0 = watch.latest('tel')['tcp_mm']
        for _ in range(6):
            watch.send({'type': 'jog', 'axis': 2, 'dir': 1, 'mode': 'cvel'})
            time.sleep(0.1)
        watch.send({'type': 'jog_stop'})
        time.sleep(0.5)
        p1 = watch.latest('tel')['tcp_mm']
        dz, dxy = p1[2] - p0[2], max(abs(p1[0] - p0[0]), abs(p1[1] - p0[1]))
        c.check('jog in CVEL along z moves the TCP up, not sideways', dz > 1.0 and dxy < 0.1 * dz,
                'dz %.2f mm, dxy %.2f mm' % (dz, dxy))
        # one jog message and no more: the console stops the set points after 250 ms
        m4 = watch.mark()
        watch.send({'type': 'jog', 'axis': 1, 'dir': 1, 'mode': 'jvel'})
        time.sleep(1.0)
        with watch.cv:
            tel = [(m['t'], m['qd_degs'][1]) for _, m in watch.msgs[m4:] if m['type'] == 'tel']
        fast = [t for t, qd in tel if qd > 1.0]
        span = fast[-1] - fast[0] if fast else 0   # target time: the console repeated the set point
        c.check('one jog message alone: joint 2 moves for about 250 ms (repeated; the target alone '
                'would stop after 0.1 s), then stops', 0.18 < span < 0.6 and all(abs(x) < 0.05 for _, x in tel[-5:]),
                'moving %.3f s, last qd2 %.3f deg/s' % (span, tel[-1][1] if tel else 0))
        # the planning software's switch
        watch.send({'type': 'grant_external', 'on': True})
        on = until(lambda: watch.latest('status')['external_granted'], 2)
        watch.send({'type': 'grant_external', 'on': False})
        off = until(lambda: not watch.latest('status')['external_granted'], 2)
        c.check('grant_external switches external control on and off (status)', bool(on) and bool(off))

        # the page of the second browser: no JavaScript errors anywhere
        d2.save_screenshot(os.path.join(out, '04-end.png'))
        errs = js_errors(d2, www)
        c.check('no JavaScript errors in the browser log', not errs, '; '.join(errs)[:400])
        # telemetry is decimated (at most --tel-hz 50; the rate it reaches is
        # a speed figure: make console-bench)
        with watch.cv:
            tel = [m['rx'] for _, m in watch.msgs if m['type'] == 'tel']
        span = tel[-1] - tel[-200] if len(tel) > 200 else 0
        rate = 199 / span if span > 0 else 0
        c.check('telemetry flows, decimated to at most 50 Hz (of 1 kHz)', 1 < rate <= 52, '%.1f Hz' % rate)

        # a console on another address needs the token
        console1 = st.console
        url2 = st.start_console([], log='console-token.log', http='127.0.0.2:0')
        token = url2.split('token=')[1] if 'token=' in url2 else ''
        anon = Client(url2)
        h = anon.wait(lambda m: m['type'] == 'hello')
        anon.send({'type': 'take_control'})
        refused = anon.wait(lambda m: m['type'] == 'reply' and m['status'] == 'error', 5)
        withtok = Client(url2, '?token=' + token)
        h2 = withtok.wait(lambda m: m['type'] == 'hello')
        c.check('on 127.0.0.2 the URL carries a token; without it read-only, take_control refused',
                bool(token) and h and h['readonly'] and refused is not None and h2 and not h2['readonly'],
                url2.split('?')[0])
        anon.close()
        r = withtok.cmd('GET joints')
        c.check('a command from a browser that does not hold control is refused (error)',
                r is not None and r['status'] == 'error' and 'control' in r['reason'], str(r))

        # the console dies while jogging: the target's set-point timeout (0.1 s) stops the arm
        for _ in range(5):
            watch.send({'type': 'jog', 'axis': 0, 'dir': 1, 'mode': 'jvel'})
            time.sleep(0.1)
        moving = withtok.latest('tel')['qd_degs'][0]
        mark = withtok.mark()
        t_kill = time.monotonic()
        console1.kill()
        console1.wait()
        time.sleep(1.0)
        with withtok.cv:
            tel = [(m['rx'], m['qd_degs']) for _, m in withtok.msgs[mark:] if m['type'] == 'tel']
        rest = next((rx for i, (rx, qd) in enumerate(tel) if rx > t_kill and
                     all(all(abs(x) < 0.05 for x in q) for _, q in tel[i:])), None)
        dt = rest - t_kill if rest else None
        c.check('the console killed while jogging: the arm at rest within 0.3 s (cmd_timeout 0.1 s + ramp)',
                moving > 1.0 and dt is not None and dt < 0.3,
                'qd1 %.2f deg/s before; at rest after %s s' % (moving, '%.3f' % dt if dt is not None else 'never'))
        withtok.close()
        watch.close()
    except Exception as e:   # a failure of the harness is a failed check, not a crash
        c.check('the test ran to its end', False, repr(e))
    finally:
        for d in (d1, d2):
            if d:
                try:
                    d.quit()
                except Exception:
                    pass
        st.stop()
    print('console-test: %.0f s' % (time.monotonic() - t_start))
    print('%d passed, %d failed' % (c.passed, len(c.failed)))
    return 0 if not c.failed else 1


if __name__ == '__main__':
    sys.exit(main())
