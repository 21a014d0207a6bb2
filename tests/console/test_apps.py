#!/usr/bin/python3
"""test_apps.py - the console's Application and Visualization sections in a
real browser (issue 10 sections 2 and 5): headless chromium through Debian's
selenium against modicasd --hal mujoco --clock sim --pace 1 and
modicas-console, DDS domain 183 and a partition of this run's own, loopback
only. Screenshots and logs go to BUILD/console/apps/.

Checks (each prints PASS/FAIL; exit 0 when all pass, 1 otherwise, 2 when the
stack did not come up):
  - the 3D view loads /model.json; its canvas is not blank (pixels that are
    not the background) and changes between two poses (pixel comparison of
    canvas screenshots)
  - teach: three poses (PTPs from the General purpose widget) stored with
    teach-store, saved to a file (the file's q_rad checked against the
    targets), the list cleared, the page reloaded, the file loaded, the list
    played as PTP moves with teach-play: each pose reached (the joints the
    target measured at each move's end within 0.1 deg of the taught pose),
    progress to done
  - GVF planning: the issue's cone previewed - drawn in the 3D view (the
    canvas's data-fixture and a pixel comparison), the geometry from the
    server (apex, half-angle) as specified; a bad spec answered with the
    parser's reason
  - tool calibration: runs with progress; while it runs the motion widgets
    (ptp-go, jog-j1-plus, teach-play, gvf-start) are disabled, after it they
    are enabled again; the estimated mass is the plant's true tool (0.15 kg,
    sim_hal/models/pa10_6c.xml) within 10 g
  - no JavaScript errors in the browser log

Usage: test_apps.py [--build DIR] [--domain N]
"""
import argparse
import io
import json
import math
import os
import shutil
import subprocess
import sys
import time

from selenium import webdriver
from selenium.webdriver.chrome.options import Options
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
POSES = {'A': [0, 30, 90, 0, 60, 0], 'B': [20, 40, 70, 10, 50, -10], 'C': [-20, 20, 100, -10, 70, 15]}
AWAY = [5, 10, 60, 0, 40, 0]
TRUE_TOOL_KG = 0.15


class Result:
    def __init__(self):
        self.failed = []
        self.n = 0

    def check(self, name, ok, detail=''):
        self.n += 1
        print('%s %s%s' % ('PASS' if ok else 'FAIL', name, (': ' + detail) if detail else ''), flush=True)
        if not ok:
            self.failed.append(name)
        return ok


def until(fn, timeout=10, period=0.05):
    end = time.monotonic() + timeout
    v = fn()
    while not v and time.monotonic() < end:
        time.sleep(period)
        v = fn()
    return v


class Stack:
    """modicasd on the MuJoCo plant and modicas-console, own domain/partition."""

    def __init__(self, build, domain, out, teach_dir):
        self.procs = []
        env = dict(os.environ)
        env['CYCLONEDDS_URI'] = 'file://' + os.path.join(ROOT, 'config', 'cyclonedds-loopback.xml')
        env.setdefault('EGL_PLATFORM', 'surfaceless')
        env['MODICAS_TEACH_DIR'] = teach_dir
        part = 'consoleapps-test-%d' % os.getpid()
        b = os.path.join(build, 'bin')
        # --host-lease 5: a starting chromium can starve a participant on a loaded 2-core machine (console-test saw HOST_LOST at load 26 with 2)
        self._spawn([os.path.join(b, 'modicasd'), '--hal', 'mujoco', '--clock', 'sim', '--pace', '1', '--domain',
                     str(domain), '--partition', part, '--host-lease', '5'], os.path.join(out, 'modicasd.log'), env)
        p = self._spawn([os.path.join(b, 'modicas-console'), '--domain', str(domain), '--partition', part, '--http',
                         '127.0.0.1:0', '--connect-timeout', '30'], os.path.join(out, 'console.log'), env, True)
        self.url = p.stdout.readline().decode().strip()
        if not self.url.startswith('http://'):
            raise RuntimeError('modicas-console printed no URL (see %s/console.log)' % out)

    def _spawn(self, argv, log, env, pipe=False):
        f = open(log, 'w')
        p = subprocess.Popen(argv, env=env, stdout=subprocess.PIPE if pipe else f, stderr=f, stdin=subprocess.DEVNULL)
        self.procs.append(p)
        return p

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


def browser():
    o = Options()
    for a in ['--headless=new', '--use-angle=swiftshader', '--no-sandbox', '--disable-gpu-sandbox',
              '--window-size=1400,1400', '--disable-dev-shm-usage']:
        o.add_argument(a)
    o.binary_location = '/usr/bin/chromium'
    o.set_capability('goog:loggingPrefs', {'browser': 'ALL'})
    return webdriver.Chrome(service=Service('/usr/bin/chromedriver'), options=o)


def tid(d, name):
    return d.find_element(By.CSS_SELECTOR, '[data-testid="%s"]' % name)


def click(d, name):
    el = tid(d, name)
    d.execute_script('arguments[0].scrollIntoView({block: "center"});', el)
    el.click()


def joints(d):
    try:
        return [float(x) for x in tid(d, 'joints').text.split()]
    except ValueError:
        return None


def near(a, b, tol):
    return a is not None and len(a) == len(b) and max(abs(x - y) for x, y in zip(a, b)) <= tol


def canvas_png(d, path):
    """The 3D canvas as PNG bytes (an element screenshot), also written to path."""
    el = tid(d, 'view3d')
    d.execute_script('arguments[0].scrollIntoView({block: "center"});', el)
    time.sleep(0.3)   # a frame after the scroll and the last change
    png = el.screenshot_as_png
    with open(path, 'wb') as f:
        f.write(png)
    return png


def pixels(png):
    """RGB rows of a PNG, decoded with zlib (no imaging library needed)."""
    import struct
    import zlib
    data = io.BytesIO(png)
    assert data.read(8) == b'\x89PNG\r\n\x1a\n'
    w = h = 0
    idat = b''
    ctype = 0
    while True:
        ln, typ = struct.unpack('>I4s', data.read(8))
        chunk = data.read(ln)
        data.read(4)
        if typ == b'IHDR':
            w, h, depth, ctype = struct.unpack('>IIBB', chunk[:10])
            assert depth == 8 and ctype in (2, 6), 'PNG: 8-bit RGB(A) expected'
        elif typ == b'IDAT':
            idat += chunk
        elif typ == b'IEND':
            break
    bpp = 4 if ctype == 6 else 3
    raw = zlib.decompress(idat)
    stride = w * bpp
    rows, prev = [], bytearray(stride)
    i = 0
    for _ in range(h):
        f = raw[i]
        line = bytearray(raw[i + 1:i + 1 + stride])
        i += 1 + stride
        for x in range(stride):
            a = line[x - bpp] if x >= bpp else 0
            b = prev[x]
            c = prev[x - bpp] if x >= bpp else 0
            if f == 1:
                line[x] = (line[x] + a) & 255
            elif f == 2:
                line[x] = (line[x] + b) & 255
            elif f == 3:
                line[x] = (line[x] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(bytes(line))
        prev = line
    return w, h, bpp, rows


def not_background(png):
    """Fraction of pixels that differ from the view's clear colour (0x1c1f26)."""
    w, h, bpp, rows = pixels(png)
    n = 0
    for r in rows:
        for x in range(0, w * bpp, bpp):
            if abs(r[x] - 0x1c) + abs(r[x + 1] - 0x1f) + abs(r[x + 2] - 0x26) > 24:
                n += 1
    return n / float(w * h)


def changed(png_a, png_b):
    """Fraction of pixels whose colour differs by more than 24 (sum over RGB)."""
    wa, ha, bpa, ra = pixels(png_a)
    wb, hb, bpb, rb = pixels(png_b)
    if (wa, ha) != (wb, hb):
        return 1.0
    n = 0
    for y in range(ha):
        a, b = ra[y], rb[y]
        for x in range(wa):
            i, j = x * bpa, x * bpb
            if abs(a[i] - b[j]) + abs(a[i + 1] - b[j + 1]) + abs(a[i + 2] - b[j + 2]) > 24:
                n += 1
    return n / float(wa * ha)


def ptp(d, q, res, what):
    for i, v in enumerate(q):
        el = tid(d, 'ptp-q%d' % (i + 1))
        el.clear()
        el.send_keys(str(v))
    click(d, 'ptp-go')
    ok = until(lambda: near(joints(d), q, 0.1), timeout=30)
    res.check('PTP to %s from the widget: joints within 0.1 deg' % what, bool(ok), str(joints(d)))
    return ok


def take_control_and_run(d, res):
    until(lambda: tid(d, 'take-control').is_enabled(), timeout=15)
    click(d, 'take-control')
    ok = until(lambda: 'in control' in d.find_element(By.ID, 'you').text, 10)
    res.check('control taken', bool(ok), d.find_element(By.ID, 'you').text)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--build', default='build')
    ap.add_argument('--domain', type=int, default=183)
    a = ap.parse_args()
    build = os.path.abspath(a.build)
    out = os.path.join(build, 'console', 'apps')
    teach_dir = os.path.join(out, 'teach')
    shutil.rmtree(out, ignore_errors=True)
    os.makedirs(teach_dir)
    res = Result()
    t0 = time.monotonic()
    try:
        st = Stack(build, a.domain, out, teach_dir)
    except Exception as e:
        print('FAIL the stack did not come up: %s' % e)
        return 2
    d = None
    try:
        d = browser()
        d.set_page_load_timeout(30)
        d.get(st.url)
        res.check('3D view: /model.json loaded',
                  until(lambda: tid(d, 'view3d').get_attribute('data-model') in ('loaded', 'error'), 20) and
                  tid(d, 'view3d').get_attribute('data-model') == 'loaded')
        until(lambda: joints(d) is not None, 20)
        take_control_and_run(d, res)
        for b in ('init', 'start', 'unlock'):
            until(lambda: tid(d, b).is_enabled(), 15)
            click(d, b)
            time.sleep(0.3)
        res.check('RUNNING', bool(until(lambda: tid(d, 'state').text.strip() == 'RUNNING', 20)), tid(d, 'state').text)
        until(lambda: tid(d, 'ptp-go').is_enabled(), 10)

        # ---- the 3D view: not blank, changes between two poses ----
        ptp(d, AWAY, res, 'a start pose')
        png0 = canvas_png(d, os.path.join(out, 'view3d-pose0.png'))
        fg = not_background(png0)
        res.check('3D view: the canvas is not blank', fg > 0.02, '%.1f %% of the pixels drawn' % (100 * fg))

        # ---- teach three poses ----
        for k, (name, q) in enumerate(sorted(POSES.items())):
            ptp(d, q, res, name)
            if k == 0:
                png1 = canvas_png(d, os.path.join(out, 'view3d-pose1.png'))
                ch = changed(png0, png1)
                res.check('3D view: the canvas changes between two poses', ch > 0.01, '%.1f %% of the pixels' % (100 * ch))
            until(lambda: tid(d, 'teach-store').is_enabled(), 5)
            tid(d, 'teach-name').clear()
            tid(d, 'teach-name').send_keys(name)
            click(d, 'teach-store')
            res.check('teach: pose %s stored' % name,
                      bool(until(lambda: len(d.find_elements(By.CSS_SELECTOR, '[data-testid="teach-row"]')) == k + 1, 5)))
        tid(d, 'teach-file').clear()
        tid(d, 'teach-file').send_keys('apps_test')
        click(d, 'teach-save')
        path = os.path.join(teach_dir, 'apps_test.json')
        ok = until(lambda: os.path.exists(path), 5)
        saved_ok, detail = False, 'no file'
        if ok:
            doc = json.load(open(path))
            got = {p['name']: [x * 180 / math.pi for x in p['q_rad']] for p in doc['poses']}
            saved_ok = doc['format'] == 'modicas-teach/1' and sorted(got) == sorted(POSES) and \
                all(near(got[n], POSES[n], 0.1) for n in POSES)
            detail = json.dumps({n: [round(x, 3) for x in v] for n, v in got.items()})
        res.check('teach: saved to a file, the poses within 0.1 deg of the targets', saved_ok, detail)
        click(d, 'teach-clear')
        until(lambda: len(d.find_elements(By.CSS_SELECTOR, '[data-testid="teach-row"]')) == 0, 5)

        # ---- reload the page, load, play ----
        d.refresh()
        until(lambda: joints(d) is not None, 20)
        take_control_and_run(d, res)
        res.check('teach: the list is empty after the reload',
                  len(d.find_elements(By.CSS_SELECTOR, '[data-testid="teach-row"]')) == 0)
        ptp(d, AWAY, res, 'away from the taught poses')
        tid(d, 'teach-file').clear()
        tid(d, 'teach-file').send_keys('apps_test')
        until(lambda: tid(d, 'teach-load').is_enabled(), 5)
        click(d, 'teach-load')
        res.check('teach: loaded, three poses',
                  bool(until(lambda: len(d.find_elements(By.CSS_SELECTOR, '[data-testid="teach-row"]')) == 3, 5)))
        d.execute_script("window.__reached = []; window.modicas.on('teach_reached', function (m) { window.__reached.push(m); });"
                         "window.__teach = []; window.modicas.on('task', function (m) { if (m.panel === 'teach') window.__teach.push(m); });")
        until(lambda: tid(d, 'teach-play').is_enabled(), 5)
        click(d, 'teach-play')
        done = until(lambda: any(m['state'] != 'running' for m in d.execute_script('return window.__teach;')), 60)
        tasks = d.execute_script('return window.__teach;')
        final = [m for m in tasks if m['state'] != 'running']
        res.check('teach: the play ended done', bool(done) and final and final[-1]['state'] == 'done',
                  json.dumps(final[-1] if final else None))
        prog = [m['progress'] for m in tasks if m['state'] == 'running']
        res.check('teach: progress reported, rising', len(prog) >= 3 and prog == sorted(prog), str(prog))
        reached = d.execute_script('return window.__reached;')
        order = sorted(POSES)
        ok = len(reached) == 3 and all(r['name'] == order[i] and near(r['q_deg'], POSES[order[i]], 0.1)
                                       for i, r in enumerate(reached))
        res.check('teach: each pose reached (measured joints within 0.1 deg)', ok,
                  json.dumps([[r['name'], [round(x, 3) for x in r['q_deg']]] for r in reached]))
        res.check('teach: the arm ends at the last pose', near(joints(d), POSES[order[-1]], 0.1), str(joints(d)))

        # ---- GVF preview ----
        png_before = canvas_png(d, os.path.join(out, 'view3d-before-gvf.png'))
        d.execute_script("window.__fix = []; window.modicas.on('fixture', function (m) { window.__fix.push(m); });")
        spec = tid(d, 'gvf-spec')
        spec.clear()
        spec.send_keys('cone at=620,0,330,180,0,-90 l=0,0,-1 phi=25 muv=2')
        click(d, 'gvf-preview')
        ok = until(lambda: tid(d, 'view3d').get_attribute('data-fixture') == 'preview cone', 5)
        res.check('GVF: the cone previewed in the 3D view', bool(ok), str(tid(d, 'view3d').get_attribute('data-fixture')))
        fix = d.execute_script('return window.__fix;')
        g = fix[-1]['geometry'] if fix else {}
        ok = bool(g) and near(g['p'], [0.62, 0.0, 0.33], 1e-12) and abs(g['phi'] - math.radians(25)) < 1e-12 and \
            near(g['l'][0], [0, 0, -1], 1e-12) and g['trans'] == 'CONE'
        res.check('GVF: the geometry from the server is the spec (apex, axis, half-angle)', ok, json.dumps(g)[:200])
        png_gvf = canvas_png(d, os.path.join(out, 'view3d-gvf-preview.png'))
        ch = changed(png_before, png_gvf)
        res.check('GVF: the preview is drawn (canvas pixels changed)', ch > 0.002, '%.2f %% of the pixels' % (100 * ch))
        spec.clear()
        spec.send_keys('cone phi=abc')
        click(d, 'gvf-preview')
        res.check('GVF: a bad spec is answered with the parser\'s reason',
                  bool(until(lambda: 'not a number' in tid(d, 'gvf-text').text, 5)), tid(d, 'gvf-text').text)
        d.save_screenshot(os.path.join(out, 'page-gvf.png'))

        # ---- GVF start and guiding: switches and deviation shown ----
        def tcp_z():
            try:
                return float(d.find_element(By.ID, 'tcp').text.split('|')[0].split()[2])
            except (ValueError, IndexError):
                return None
        spec.clear()
        spec.send_keys('axis l=0,0,1 r=40')
        until(lambda: tid(d, 'gvf-start').is_enabled(), 5)
        click(d, 'gvf-start')
        ok = until(lambda: tid(d, 'view3d').get_attribute('data-fixture') == 'active axis', 10)
        res.check('GVF: started, drawn as active', bool(ok), str(tid(d, 'view3d').get_attribute('data-fixture')))
        res.check('GVF: switches released before the hand', 'S1 -' in tid(d, 'gvf-switches').text,
                  tid(d, 'gvf-switches').text)
        z0 = tcp_z()
        tid(d, 'set-line').clear()
        tid(d, 'set-line').send_keys('hand wrench 0 0 8 0 0 0')
        click(d, 'set-go')
        ok = until(lambda: 'S1 pressed' in tid(d, 'gvf-switches').text, 5)
        res.check('GVF: the enabling switch shown pressed while the (simulated) hand pushes', bool(ok),
                  tid(d, 'gvf-switches').text)
        moved = until(lambda: tcp_z() is not None and z0 is not None and tcp_z() > z0 + 5, 10)
        res.check('GVF: guided along the axis (TCP z rose by more than 5 mm)', bool(moved), '%s -> %s' % (z0, tcp_z()))
        dev = tid(d, 'gvf-deviation').text
        try:
            e_mm = float(dev.split()[0])
        except (ValueError, IndexError):
            e_mm = None
        res.check('GVF: the deviation is shown (under 2 mm on the axis)', e_mm is not None and 0 <= e_mm < 2, dev)
        d.save_screenshot(os.path.join(out, 'page-gvf-guiding.png'))
        tid(d, 'set-line').clear()
        tid(d, 'set-line').send_keys('hand off')
        click(d, 'set-go')
        time.sleep(0.3)
        click(d, 'gvf-stop')
        ok = until(lambda: tid(d, 'view3d').get_attribute('data-fixture') == 'ended axis', 10)
        res.check('GVF: stopped, the fixture ended', bool(ok), str(tid(d, 'view3d').get_attribute('data-fixture')))
        until(lambda: tid(d, 'state').text.strip() == 'RUNNING' and tid(d, 'substate').text.strip() == 'HOLD', 10)

        # ---- tool calibration: progress, the motion widgets blanked meanwhile ----
        for k, v in (('calib-settle', '0.1'), ('calib-collect', '0.3'), ('calib-vmax', '30')):
            tid(d, k).clear()
            tid(d, k).send_keys(v)
        d.execute_script("window.__cal = []; window.modicas.on('task', function (m) { if (m.panel === 'calib') window.__cal.push(m); });"
                         "window.__calres = null; window.modicas.on('calib', function (m) { window.__calres = m.result; });")
        click(d, 'calib-start')
        running = until(lambda: any(m['state'] == 'running' and m.get('text', '').startswith('pose')
                                    for m in d.execute_script('return window.__cal;')), 30)
        res.check('calibration: running, progress by pose', bool(running))
        motion = ['ptp-go', 'jog-j1-plus', 'teach-play', 'gvf-start']
        blanked = until(lambda: all(not tid(d, w).is_enabled() for w in motion), 5)
        res.check('calibration: the motion widgets are blanked while it runs', bool(blanked),
                  str({w: tid(d, w).is_enabled() for w in motion}))
        d.save_screenshot(os.path.join(out, 'page-calibrating.png'))
        done = until(lambda: any(m['state'] != 'running' for m in d.execute_script('return window.__cal;')), 120)
        cal = d.execute_script('return window.__cal;')
        final = [m for m in cal if m['state'] != 'running']
        res.check('calibration: done', bool(done) and final[-1]['state'] == 'done',
                  json.dumps(final[-1] if final else None))
        r = d.execute_script('return window.__calres;')
        res.check('calibration: the mass is the plant\'s true tool (0.15 kg) within 10 g',
                  r is not None and abs(r['mass_kg'] - TRUE_TOOL_KG) < 0.01, json.dumps(r)[:300] if r else 'no result')
        prog = [m['progress'] for m in cal if m['state'] == 'running']
        res.check('calibration: progress rises to the end', len(prog) >= 5 and prog == sorted(prog) and prog[-1] >= 0.99,
                  str([round(p, 2) for p in prog]))
        back = until(lambda: all(tid(d, w).is_enabled() for w in ('ptp-go', 'jog-j1-plus', 'teach-play')), 5)
        res.check('calibration: the motion widgets are enabled again after it', bool(back))
        d.save_screenshot(os.path.join(out, 'page-end.png'))

        # the browser's own request for /favicon.ico is not the page's script
        errs = [e['message'] for e in d.get_log('browser') if e['level'] == 'SEVERE' and
                not ('/favicon.ico' in e['message'] and '404' in e['message'])]
        res.check('no JavaScript errors in the browser log', not errs, '; '.join(errs)[:500])
    except Exception as e:
        res.check('the test ran to its end', False, '%s: %s' % (type(e).__name__, e))
        if d is not None:
            try:
                d.save_screenshot(os.path.join(out, 'page-exception.png'))
            except Exception:
                pass
    finally:
        if d is not None:
            d.quit()
        st.stop()
    print('console apps: %d checks, %d failed, %.1f s%s' % (res.n, len(res.failed), time.monotonic() - t0,
                                                          (': ' + ', '.join(res.failed)) if res.failed else ''))
    return 1 if res.failed else 0


if __name__ == '__main__':
    sys.exit(main())
