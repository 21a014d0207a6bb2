// calib.js - the tool calibration panel (#panel-calib; docs/console.md "Tool
// calibration"): the calibrate-tool procedure (thesis 5.1) run by the
// console's calib module with progress; while it runs the console's GUI
// handler blanks the motion widgets of every browser. Hooks: calib-settle,
// calib-collect, calib-vmax, calib-name, calib-apply, calib-start, calib-stop,
// calib-progress, calib-text, calib-result.
(function () {
  'use strict';
  var M = window.modicas;
  var box = document.getElementById('panel-calib');
  if (!box || !M) return;
  box.innerHTML =
    '<h3>Tool calibration</h3>' +
    '<p class="small">Nobody touches the handle: only the wrist turns, around the pose the arm stands in.</p>' +
    '<div class="row"><label>settle s <input id="calib-settle" data-testid="calib-settle" type="number" step="any" value="0.5" size="4"></label>' +
    ' <label>collect s <input id="calib-collect" data-testid="calib-collect" type="number" step="any" value="1" size="4"></label>' +
    ' <label>vmax deg/s <input id="calib-vmax" data-testid="calib-vmax" type="number" step="any" value="20" size="4"></label>' +
    ' <label>name <input id="calib-name" data-testid="calib-name" value="tool" size="8"></label>' +
    ' <label><input id="calib-apply" data-testid="calib-apply" type="checkbox"> apply (SET tool)</label></div>' +
    '<div class="row"><button id="calib-start" data-testid="calib-start">Calibrate</button>' +
    ' <button id="calib-stop" data-testid="calib-stop" class="danger">Stop</button>' +
    ' <progress id="calib-progress" data-testid="calib-progress" max="1" value="0"></progress>' +
    ' <span id="calib-text" data-testid="calib-text" class="small"></span></div>' +
    '<pre id="calib-result" data-testid="calib-result" class="mono small"></pre>';
  function $(id) { return document.getElementById(id); }
  var running = false;
  function enable() {
    $('calib-start').disabled = !M.you || running;
    $('calib-stop').disabled = !M.you || !running;
  }
  M.on('task', function (m) {
    if (m.panel !== 'calib') return;
    running = m.state === 'running';
    $('calib-progress').value = m.progress || 0;
    $('calib-text').textContent = running ? (m.text || 'running') : m.state + (m.text ? ': ' + m.text : '');
    enable();
  });
  M.on('calib', function (m) {
    var r = m.result;
    $('calib-result').textContent =
      'mass ' + r.mass_kg.toFixed(4) + ' kg (sd ' + r.sd_mass_kg.toFixed(4) + ')\n' +
      'centre of mass ' + r.com_mm.map(function (x) { return x.toFixed(2); }).join(' ') + ' mm (flange frame)\n' +
      'bias ' + r.bias_f_n.map(function (x) { return x.toFixed(3); }).join(' ') + ' N, ' +
      r.bias_m_nm.map(function (x) { return x.toFixed(4); }).join(' ') + ' N m\n' +
      'residual ' + r.rms_force_n.toFixed(3) + ' N, ' + r.rms_torque_nm.toFixed(4) + ' N m; ' +
      r.samples + ' samples, ' + r.poses + ' poses' + (r.applied ? '; applied' : '') + '\n\n' + r.record;
  });
  ['control', 'gui'].forEach(function (t) { M.on(t, enable); });
  M.on('hello', function (m) { running = !!(m.panels && m.panels.calib === 'running'); enable(); });
  $('calib-start').addEventListener('click', function () {
    M.send({ type: 'task', panel: 'calib', action: 'start', settle_s: parseFloat($('calib-settle').value),
             collect_s: parseFloat($('calib-collect').value), vmax_degs: parseFloat($('calib-vmax').value),
             amax_degs2: 2 * parseFloat($('calib-vmax').value), name: $('calib-name').value.trim(),
             apply: $('calib-apply').checked });
  });
  $('calib-stop').addEventListener('click', function () { M.send({ type: 'task', panel: 'calib', action: 'stop' }); });
  enable();
})();
