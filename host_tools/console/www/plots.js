// plots.js - the Visualization section's live plots (issue 10 section 2;
// docs/console.md "Live plots"): joints [deg], TCP speed [mm/s], wrench at
// the TCP [N, N m] and the fixture deviation [mm, deg], the last WINDOW_S
// seconds of `tel` (target time t), drawn on plain canvases in #plots
// (data-testid plot-joints, plot-speed, plot-wrench, plot-deviation), 5 Hz.
(function () {
  'use strict';
  var M = window.modicas;
  var box = document.getElementById('plots');
  if (!box || !M) return;
  var WINDOW_S = 10, MAX = 4000;
  var COLORS = ['#e6194b', '#3cb44b', '#ffe119', '#4363d8', '#f58231', '#46f0f0'];
  var defs = [
    { id: 'joints', title: 'joints [deg]', names: ['q1', 'q2', 'q3', 'q4', 'q5', 'q6'],
      get: function (t) { return t.q_deg; } },
    { id: 'speed', title: 'TCP speed [mm/s]', names: ['|v|'], get: function (t) { return [t.tcp_speed_mms]; } },
    { id: 'wrench', title: 'wrench at the TCP [N, N m]', names: ['Fx', 'Fy', 'Fz', 'Mx', 'My', 'Mz'],
      get: function (t) { return t.wrench; } },
    { id: 'deviation', title: 'fixture deviation [mm, deg]', names: ['e mm', 'e deg'],
      get: function (t) { return [t.vf_e_mm, t.vf_e_deg]; } }
  ];
  var plots = defs.map(function (d) {
    var wrap = document.createElement('div');
    wrap.className = 'plot';
    var c = document.createElement('canvas');
    c.width = 480; c.height = 150;
    c.setAttribute('data-testid', 'plot-' + d.id);
    c.id = 'plot-' + d.id;
    wrap.appendChild(c);
    box.appendChild(wrap);
    return { def: d, canvas: c, t: [], v: [] };
  });

  var lastT = null;
  M.on('tel', function (t) {
    if (typeof t.t !== 'number') return;
    if (lastT !== null && t.t < lastT) plots.forEach(function (p) { p.t = []; p.v = []; });   // a new run
    lastT = t.t;
    plots.forEach(function (p) {
      var v = p.def.get(t);
      if (!v) return;
      p.t.push(t.t);
      p.v.push(v.map(function (x) { return typeof x === 'number' ? x : NaN; }));
      if (p.t.length > MAX) { p.t.splice(0, p.t.length - MAX); p.v.splice(0, p.v.length - MAX); }
    });
  });

  function nice(x) { return Math.abs(x) >= 100 ? x.toFixed(0) : Math.abs(x) >= 1 ? x.toFixed(1) : x.toFixed(2); }
  function draw(p) {
    // willReadFrequently: a CPU-backed canvas; on a PC without a GPU (and
    // headless chromium) the GPU-emulated one took seconds per frame
    var c = p.canvas, g = c.getContext('2d', { willReadFrequently: true }), W = c.width, H = c.height, L = 46, R = 8, TOP = 16, B = 16;
    g.fillStyle = '#15181e';
    g.fillRect(0, 0, W, H);
    g.fillStyle = '#c8ccd4';
    g.font = '11px sans-serif';
    g.fillText(p.def.title, L, 11);
    var n = p.t.length;
    if (n < 2) return;
    var t1 = p.t[n - 1], t0 = t1 - WINDOW_S, lo = Infinity, hi = -Infinity, i0 = 0;
    while (i0 < n - 1 && p.t[i0] < t0) i0++;
    for (var i = i0; i < n; i++)
      p.v[i].forEach(function (x) { if (isFinite(x)) { lo = Math.min(lo, x); hi = Math.max(hi, x); } });
    if (!isFinite(lo)) return;
    if (hi - lo < 1e-6) { hi += 0.5; lo -= 0.5; }
    var pad = 0.05 * (hi - lo);
    lo -= pad; hi += pad;
    function X(t) { return L + (W - L - R) * (t - t0) / WINDOW_S; }
    function Y(v) { return TOP + (H - TOP - B) * (hi - v) / (hi - lo); }
    g.strokeStyle = '#343844';
    g.beginPath();
    g.moveTo(L, TOP); g.lineTo(L, H - B); g.lineTo(W - R, H - B);
    g.stroke();
    g.fillStyle = '#8a90a0';
    g.fillText(nice(hi), 2, TOP + 8);
    g.fillText(nice(lo), 2, H - B);
    g.fillText('-' + WINDOW_S + ' s', L, H - 3);
    g.fillText('t = ' + t1.toFixed(1) + ' s', W - R - 70, H - 3);
    var k = p.v[n - 1].length;
    // at most ~one point per two pixel columns: the samples are decimated
    var step = Math.max(1, Math.ceil((n - i0) / ((W - L - R) / 2)));
    for (var j = 0; j < k; j++) {
      g.strokeStyle = COLORS[j % COLORS.length];
      g.beginPath();
      var started = false;
      for (var m = i0; m < n; m += (m + step < n || m === n - 1) ? step : n - 1 - m) {
        var x = p.v[m][j];
        if (!isFinite(x)) { started = false; continue; }
        if (!started) { g.moveTo(X(p.t[m]), Y(x)); started = true; } else g.lineTo(X(p.t[m]), Y(x));
      }
      g.stroke();
      g.fillStyle = COLORS[j % COLORS.length];
      g.fillText(p.def.names[j] || '', L + 120 + 44 * j, 11);
    }
  }
  setInterval(function () { if (!document.hidden) plots.forEach(draw); }, 200);
})();
