// app.js - the page's frame: the WebSocket to modicas-console (docs/console.md),
// window.modicas for the panels, the System status and General purpose sections.
(function () {
  'use strict';
  var handlers = {};
  var pending = {};
  var nextId = 1;
  var ws = null;
  var M = {
    status: null, tel: null, config: null, you: false, client: 0, readonly: true, enabled: {},
    on: function (type, fn) { (handlers[type] = handlers[type] || []).push(fn); },
    send: function (obj) {
      if (ws && ws.readyState === 1) { ws.send(JSON.stringify(obj)); return true; }
      return false;
    },
    // one command line (scenario syntax, mm/deg); resolves with the final reply
    cmd: function (line, wait) {
      var id = nextId++;
      return new Promise(function (resolve) {
        pending[id] = resolve;
        if (!M.send({ type: 'cmd', id: id, line: line, wait: !!wait })) {
          delete pending[id];
          resolve({ type: 'reply', id: id, status: 'error', code: 0, reason: 'not connected', data: '' });
        }
      });
    }
  };
  window.modicas = M;

  function $(id) { return document.getElementById(id); }
  function emit(type, msg) { (handlers[type] || []).forEach(function (fn) { try { fn(msg); } catch (e) { console.error(e); } }); }
  function fmt(a, d) { return a.map(function (x) { return x.toFixed(d); }).join(' '); }
  function log(text, err) {
    var el = $('log'), line = document.createElement('div');
    line.textContent = new Date().toLocaleTimeString() + '  ' + text;
    if (err) line.className = 'err';
    el.appendChild(line);
    while (el.childNodes.length > 60) el.removeChild(el.firstChild);
    el.scrollTop = el.scrollHeight;
  }

  function send_line(line, wait) {
    log('> ' + line + (wait ? ' (wait)' : ''));
    return M.cmd(line, wait).then(function (r) {
      var ok = r.status === 'done';
      log('< ' + line.split(' ')[0] + ': ' + r.status + (r.code ? ' code ' + r.code : '') +
          (r.reason ? ' ' + r.reason : '') + (r.data ? ' [' + r.data + ']' : ''), !ok);
      return r;
    });
  }

  // ---- widgets built from the configuration ----
  function fields(id, names, units, mins, maxs) {
    var box = $(id);
    box.innerHTML = '';
    names.forEach(function (n, i) {
      var l = document.createElement('label');
      var lim = (mins && maxs) ? ' [' + mins[i] + ', ' + maxs[i] + ']' : '';
      l.textContent = n + ' ' + units + lim;
      var inp = document.createElement('input');
      inp.type = 'number';
      inp.step = 'any';
      inp.value = '0';
      inp.id = id.replace('-fields', '') + '-' + (i + 1);
      inp.setAttribute('data-testid', id.replace('-fields', '-') + (id.indexOf('ptp') === 0 ? 'q' : '') + (i + 1));
      if (mins) { inp.min = mins[i]; inp.max = maxs[i]; }
      inp.setAttribute('data-widget', id.replace('-fields', ''));
      l.appendChild(inp);
      box.appendChild(l);
    });
  }
  function values(prefix) {
    var v = [];
    for (var i = 1; i <= 6; i++) v.push(parseFloat($(prefix + '-' + i).value || '0'));
    return v;
  }
  function build(cfg) {
    var qmin = cfg.q_min_deg.map(function (x) { return Math.round(x); });
    var qmax = cfg.q_max_deg.map(function (x) { return Math.round(x); });
    var qd = cfg.qd_max_degs.map(function (x) { return Math.round(x); });
    var v = Math.round(cfg.v_max_mms);
    fields('ptp-fields', ['q1', 'q2', 'q3', 'q4', 'q5', 'q6'], 'deg', qmin, qmax);
    fields('lin-fields', ['x', 'y', 'z', 'roll', 'pitch', 'yaw'], '', null, null);
    fields('jvel-fields', ['qd1', 'qd2', 'qd3', 'qd4', 'qd5', 'qd6'], 'deg/s',
           qd.map(function (x) { return -x; }), qd);
    fields('cvel-fields', ['vx', 'vy', 'vz', 'wx', 'wy', 'wz'], '', null, null);
    ['x', 'y', 'z'].forEach(function (n, i) { $('cvel-fields').children[i].firstChild.textContent = n === 'x' ? 'vx mm/s [|v| <= ' + v + ']' : 'v' + n + ' mm/s'; });
    var jb = $('jog-buttons');
    jb.innerHTML = '';
    for (var j = 0; j < 6; j++) {
      var cell = document.createElement('div');
      cell.className = 'row';
      [[-1, 'minus', '\u2212'], [1, 'plus', '+']].forEach(function (d) {
        var b = document.createElement('button');
        b.textContent = (j + 1) + ' ' + d[2];
        b.setAttribute('data-testid', 'jog-j' + (j + 1) + '-' + d[1]);
        b.setAttribute('data-widget', 'jog');
        jog_button(b, j, d[0]);
        cell.appendChild(b);
      });
      jb.appendChild(cell);
    }
    apply_enabled();
  }

  // ---- jog: `jog` every 100 ms while held; `jog_stop` on release ----
  var jogTimer = null;
  function jog_mode() { var r = document.querySelector('input[name=jogmode]:checked'); return r ? r.value : 'jvel'; }
  function jog_end() {
    if (jogTimer) { clearInterval(jogTimer); jogTimer = null; M.send({ type: 'jog_stop' }); }
  }
  function jog_button(b, axis, dir) {
    b.addEventListener('pointerdown', function (ev) {
      ev.preventDefault();
      if (b.disabled) return;
      jog_end();
      var msg = { type: 'jog', axis: axis, dir: dir, mode: jog_mode() };
      M.send(msg);
      jogTimer = setInterval(function () { M.send(msg); }, 100);
    });
    ['pointerup', 'pointerleave', 'pointercancel'].forEach(function (e) { b.addEventListener(e, jog_end); });
  }
  window.addEventListener('blur', jog_end);
  document.addEventListener('visibilitychange', function () { if (document.hidden) jog_end(); });

  // ---- the GUI handler's enables ----
  function apply_enabled() {
    var en = M.enabled || {};
    document.querySelectorAll('[data-widget]').forEach(function (el) {
      var w = el.getAttribute('data-widget');
      el.disabled = !en[w];
    });
    if (!en.jog) jog_end();
  }

  // ---- status and telemetry ----
  function show_status(s) {
    $('state').textContent = s.state;
    $('substate').textContent = s.substate;
    $('servo').textContent = s.servo_on ? 'on' : 'off';
    $('brakes').innerHTML = s.brakes.map(function (on, i) {
      return '<span class="brake ' + (on ? 'on' : 'off') + '" title="joint ' + (i + 1) + (on ? ' braked' : ' released') + '">' + (i + 1) + '</span>';
    }).join('');
    var ft = (M.config && M.config.fault_text) || {}, st = (M.config && M.config.safety_text) || {};
    $('faults').textContent = s.faults.length ? s.faults.map(function (f) { return f + (ft[f] ? ': ' + ft[f] : ''); }).join('; ') : 'none';
    $('safety').textContent = s.safety.length ? s.safety.map(function (f) { return f + (st[f] ? ': ' + st[f] : ''); }).join('; ') : 'none';
    var r = s.rates || {};
    $('rates').textContent = Object.keys(r).map(function (k) { return k + ' ' + r[k].toFixed(0) + ' Hz'; }).join(', ');
    $('lateness').textContent = s.lateness_us >= 0 ? s.lateness_us.toFixed(0) + ' us (max ' + s.late_max_us.toFixed(0) + ' us)' : '-';
    $('link').textContent = (s.link.dds ? 'telemetry' : 'no telemetry') + ', lease ' + (s.link.lease_ok ? 'ok' : 'LOST');
    $('holder').textContent = s.holder ? 'browser ' + s.holder.client + ' (' + s.holder.host + ')' + (s.holder.client === M.client ? ' - you' : '') : 'nobody';
    $('grant-external').checked = !!s.external_granted;
  }
  function show_tel(t) {
    $('joints').textContent = fmt(t.q_deg, 2);
    $('tcp').textContent = fmt(t.tcp_mm, 1) + ' | ' + fmt(t.rpy_deg, 1);
  }

  function dispatch(m) {
    switch (m.type) {
      case 'hello':
        M.client = m.client; M.readonly = m.readonly; M.config = m.config;
        $('target').textContent = (m.config.target || '?') + '; this console is host ' +
          ('00000000' + (m.config.host_id >>> 0).toString(16)).slice(-8) + (m.config.identity ? ' (' + m.config.identity + ')' : '');
        $('mdl').textContent = (m.config.mdl || []).join(' ');
        build(m.config);
        break;
      case 'status': M.status = m; show_status(m); break;
      case 'tel': M.tel = m; show_tel(m); break;
      case 'gui':
        M.enabled = m.enabled;
        apply_enabled();
        document.querySelectorAll('#general fieldset').forEach(function (f) {
          f.classList.toggle('blanked', (m.blanked || []).indexOf('motion') >= 0 && f.querySelector('[data-widget=ptp],[data-widget=lin],[data-widget=jvel],[data-widget=cvel],[data-widget=jog]') !== null);
        });
        break;
      case 'control':
        M.you = m.you;
        $('you').textContent = m.you ? 'in control' : (M.readonly ? 'read-only (no token)' : 'watching');
        break;
      case 'reply':
        if (m.status !== 'accepted' && pending[m.id]) { var f = pending[m.id]; delete pending[m.id]; f(m); }
        else if (m.status === 'error' && !pending[m.id]) log('error: ' + m.reason, true);
        break;
    }
    emit(m.type, m);
  }

  function connect() {
    var q = new URLSearchParams(location.search);
    var url = (location.protocol === 'https:' ? 'wss://' : 'ws://') + location.host + '/ws' +
              (q.get('token') ? '?token=' + encodeURIComponent(q.get('token')) : '');
    ws = new WebSocket(url);
    ws.onopen = function () { $('conn').textContent = 'connected'; $('conn').className = 'pill'; };
    ws.onmessage = function (ev) {
      var m;
      try { m = JSON.parse(ev.data); } catch (e) { console.error('bad frame', e); return; }
      dispatch(m);
    };
    ws.onclose = function () {
      $('conn').textContent = 'disconnected'; $('conn').className = 'pill off';
      M.enabled = {}; apply_enabled(); jog_end();
      Object.keys(pending).forEach(function (id) { pending[id]({ type: 'reply', id: +id, status: 'error', code: 0, reason: 'connection lost', data: '' }); delete pending[id]; });
      setTimeout(connect, 1000);
    };
  }

  // ---- buttons ----
  document.addEventListener('DOMContentLoaded', function () {
    document.querySelectorAll('button[data-line]').forEach(function (b) {
      b.addEventListener('click', function () { send_line(b.getAttribute('data-line'), false); });
    });
    $('take-control').addEventListener('click', function () { M.send({ type: 'take_control' }); });
    $('release-control').addEventListener('click', function () { M.send({ type: 'release_control' }); });
    $('grant-external').addEventListener('change', function (e) { M.send({ type: 'grant_external', on: e.target.checked }); });
    $('ptp-go').addEventListener('click', function () { send_line('PTP ' + values('ptp').join(' '), true); });
    $('ptp-here').addEventListener('click', function () { if (M.tel) M.tel.q_deg.forEach(function (x, i) { $('ptp-' + (i + 1)).value = x.toFixed(2); }); });
    $('lin-go').addEventListener('click', function () { send_line('LIN ' + values('lin').join(' '), true); });
    $('lin-here').addEventListener('click', function () {
      if (!M.tel) return;
      M.tel.tcp_mm.concat(M.tel.rpy_deg).forEach(function (x, i) { $('lin-' + (i + 1)).value = x.toFixed(2); });
    });
    $('jvel-go').addEventListener('click', function () { send_line('JVEL ' + values('jvel').join(' '), false); });
    $('jvel-zero').addEventListener('click', function () { send_line('JVEL 0 0 0 0 0 0', false); });
    $('cvel-go').addEventListener('click', function () { send_line('CVEL ' + values('cvel').join(' '), false); });
    $('cvel-zero').addEventListener('click', function () { send_line('CVEL 0 0 0 0 0 0', false); });
    $('get-go').addEventListener('click', function () {
      send_line('GET ' + $('get-what').value, false).then(function (r) { $('get-out').textContent = r.data || r.reason; });
    });
    $('set-go').addEventListener('click', function () { send_line('SET ' + $('set-line').value, false); });
    connect();
  });
})();
