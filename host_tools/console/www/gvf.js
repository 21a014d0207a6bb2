// gvf.js - the GVF planning panel (#panel-gvf; docs/console.md "Planning a
// fixture"): pick a fixture class (thesis 5.8), enter its parameters in mm
// and deg, preview it in the 3D view (the console parses the spec with the
// target's own parser and returns its geometry: `fixture` messages), start
// it, and watch the handle's enabling switches and the deviation while
// guiding. The spec is the scenario syntax (docs/scenario.md), shown and
// editable in gvf-spec. Hooks: gvf-class, gvf-at-tcp, gvf-spec, gvf-preview,
// gvf-start, gvf-stop, gvf-clear, gvf-state, gvf-switches, gvf-deviation.
(function () {
  'use strict';
  var M = window.modicas;
  var box = document.getElementById('panel-gvf');
  if (!box || !M) return;
  // class -> its parameters: [key, label, default]
  var CLASSES = {
    target: [],
    axis: [['l', 'direction l', '0,0,1'], ['r', 'bound r mm (0: none)', '0']],
    rotaxis: [['a', 'axis a', '0,0,1'], ['rur', 'bound deg (0: none)', '0']],
    plane: [['l', 'l1', '1,0,0'], ['l2', 'l2', '0,1,0'], ['r', 'circle r mm (0: none)', '0']],
    square: [['l', 'l1', '1,0,0'], ['l2', 'l2', '0,1,0'], ['r', 'half-side 1 mm', '30'], ['r2', 'half-side 2 mm', '30']],
    rot2: [['a', 'axis a1', '0,0,1'], ['a2', 'axis a2', '1,0,0'], ['rur', 'bound deg (0: none)', '0']],
    tube: [['l', 'axis l', '0,0,1'], ['rv', 'radius mm', '10'], ['r', 'length bound mm (0: none)', '0']],
    cone: [['l', 'l (toward the apex)', '0,0,-1'], ['phi', 'half-angle deg', '25'], ['muv', 'wall transition mm', '2']],
    spline: [['pts', 'points mm x,y,z;x,y,z;...', '600,0,300;650,50,300;700,0,320']],
    free: []
  };
  var opts = Object.keys(CLASSES).map(function (c) { return '<option>' + c + '</option>'; }).join('');
  box.innerHTML =
    '<h3>GVF planning</h3>' +
    '<div class="row"><label>class <select id="gvf-class" data-testid="gvf-class">' + opts + '</select></label>' +
    ' <label><input type="checkbox" id="gvf-at-tcp" data-testid="gvf-at-tcp" checked> at the TCP</label>' +
    ' <span id="gvf-at-fields"></span></div>' +
    '<div class="row" id="gvf-params"></div>' +
    '<div class="row"><label>frame <select id="gvf-frame"><option>base</option><option>target</option><option>tcp</option></select></label>' +
    ' <label>compensation <select id="gvf-comp"><option value="">default</option><option>auto</option><option>manual</option><option>none</option></select></label></div>' +
    '<div class="row"><input id="gvf-spec" data-testid="gvf-spec" class="mono" size="60"></div>' +
    '<div class="row"><button id="gvf-preview" data-testid="gvf-preview">Preview</button>' +
    ' <button id="gvf-start" data-testid="gvf-start">Start</button>' +
    ' <button id="gvf-stop" data-testid="gvf-stop" class="danger">Stop</button>' +
    ' <button id="gvf-clear" data-testid="gvf-clear">Clear</button>' +
    ' <span id="gvf-state" data-testid="gvf-state" class="pill">none</span></div>' +
    '<div class="row small">switches <span id="gvf-switches" data-testid="gvf-switches" class="mono">-</span>' +
    ' &nbsp; deviation <span id="gvf-deviation" data-testid="gvf-deviation" class="mono">-</span>' +
    ' &nbsp; <span id="gvf-text" data-testid="gvf-text"></span></div>';
  function $(id) { return document.getElementById(id); }
  var atNames = ['x', 'y', 'z', 'roll', 'pitch', 'yaw'], atDefault = [620, 0, 330, 180, 0, -90];
  $('gvf-at-fields').innerHTML = atNames.map(function (n, i) {
    return '<label>' + n + ' <input class="gvf-at" id="gvf-at-' + i + '" type="number" step="any" size="5" value="' +
      atDefault[i] + '"></label>';
  }).join(' ');
  var running = false, edited = false;

  function params() {
    var cls = $('gvf-class').value;
    $('gvf-params').innerHTML = CLASSES[cls].map(function (p) {
      return '<label>' + p[1] + ' <input class="gvf-p" data-key="' + p[0] + '" data-testid="gvf-' + p[0] + '" value="' +
        p[2] + '" size="' + (p[0] === 'pts' ? 36 : 8) + '"></label>';
    }).join(' ');
    box.querySelectorAll('.gvf-p').forEach(function (i) { i.addEventListener('input', spec); });
    spec();
  }
  function spec() {
    var cls = $('gvf-class').value, words = [cls];
    var atTcp = $('gvf-at-tcp').checked;
    box.querySelectorAll('.gvf-at').forEach(function (i) { i.disabled = atTcp; });
    if (!atTcp && cls !== 'free')
      words.push('at=' + atNames.map(function (n, i) { return $('gvf-at-' + i).value || '0'; }).join(','));
    box.querySelectorAll('.gvf-p').forEach(function (i) {
      var k = i.getAttribute('data-key'), v = i.value.trim();
      if (v === '' || ((k === 'r' || k === 'rur' || k === 'r2') && parseFloat(v) === 0 && !(cls === 'square'))) return;
      words.push(k + '=' + v);
    });
    if ($('gvf-frame').value !== 'base') words.push('frame=' + $('gvf-frame').value);
    if ($('gvf-comp').value) words.push('comp=' + $('gvf-comp').value);
    $('gvf-spec').value = words.join(' ');
    edited = false;
  }
  function enable() {
    var en = M.enabled || {};
    $('gvf-start').disabled = !M.you || !en.gvf;
    $('gvf-stop').disabled = !M.you || !running;
  }
  function task(action) { M.send({ type: 'task', panel: 'gvf', action: action, spec: $('gvf-spec').value.trim() }); }
  $('gvf-class').addEventListener('change', params);
  ['gvf-at-tcp', 'gvf-frame', 'gvf-comp'].forEach(function (id) { $(id).addEventListener('change', spec); });
  box.querySelectorAll('.gvf-at').forEach(function (i) { i.addEventListener('input', spec); });
  $('gvf-spec').addEventListener('input', function () { edited = true; });
  $('gvf-preview').addEventListener('click', function () { task('preview'); });
  $('gvf-start').addEventListener('click', function () { task('start'); });
  $('gvf-stop').addEventListener('click', function () { task('stop'); });
  $('gvf-clear').addEventListener('click', function () { task('clear'); });
  M.on('fixture', function (m) {
    $('gvf-state').textContent = m.state === 'none' ? 'none' : m.state + ' ' + m.geometry['class'];
    $('gvf-state').className = 'pill' + (m.state === 'active' ? '' : m.state === 'preview' ? ' warn' : ' off');
  });
  M.on('task', function (m) {
    if (m.panel !== 'gvf') return;
    running = m.state === 'running';
    $('gvf-text').textContent = running ? (m.text || '') : m.state + (m.text ? ': ' + m.text : '');
    enable();
  });
  M.on('reply', function (m) {
    // errors of this panel's task messages (a spec that does not parse)
    if (m.status === 'error' && /GVF|gvf/.test(m.reason || '')) $('gvf-text').textContent = m.reason;
  });
  var shown = { sw: '', dev: '' };
  M.on('tel', function (t) {   // the DOM only when the text changes
    var sw = t.switches || 0;
    var s1 = (sw & 1 ? 'S1 pressed' : 'S1 -') + ', ' + (sw & 2 ? 'S2 pressed' : 'S2 -');
    var s2 = (t.vf_e_mm || 0).toFixed(2) + ' mm, ' + (t.vf_e_deg || 0).toFixed(2) + ' deg';
    if (s1 !== shown.sw) { $('gvf-switches').textContent = s1; shown.sw = s1; }
    if (s2 !== shown.dev) { $('gvf-deviation').textContent = s2; shown.dev = s2; }
  });
  ['gui', 'control'].forEach(function (t) { M.on(t, enable); });
  M.on('hello', function (m) { running = !!(m.panels && m.panels.gvf === 'running'); enable(); });
  params();
  enable();
})();
