// teach.js - the Teach panel (#panel-teach; docs/console.md "Teaching"):
// store the current pose with a name, reorder, delete, save to and load from
// a JSON file on the console's machine, play the list as PTP or LIN moves
// with progress and a stop button. The list lives in the console's teach
// module (app_teach.cpp); this panel shows its `teach` messages and sends
// `task` {panel: "teach", action, ...}. Hooks: teach-name, teach-store,
// teach-list (rows teach-row), teach-file, teach-save, teach-load,
// teach-files, teach-clear, teach-mode, teach-play, teach-stop, teach-progress, teach-text.
(function () {
  'use strict';
  var M = window.modicas;
  var box = document.getElementById('panel-teach');
  if (!box || !M) return;
  box.innerHTML =
    '<h3>Teach</h3>' +
    '<div class="row"><input id="teach-name" data-testid="teach-name" placeholder="name (P1, P2, ...)" size="12">' +
    ' <button id="teach-store" data-testid="teach-store">Store pose</button></div>' +
    '<table class="teach mono small"><thead><tr><th>#</th><th>name</th><th>joints [deg]</th><th></th></tr></thead>' +
    '<tbody id="teach-list" data-testid="teach-list"></tbody></table>' +
    '<div class="row"><input id="teach-file" data-testid="teach-file" placeholder="file" size="12" value="poses">' +
    ' <button id="teach-save" data-testid="teach-save">Save</button>' +
    ' <button id="teach-load" data-testid="teach-load">Load</button>' +
    ' <select id="teach-files" data-testid="teach-files"></select>' +
    ' <button id="teach-clear" data-testid="teach-clear">Clear list</button></div>' +
    '<div class="row"><select id="teach-mode" data-testid="teach-mode"><option value="ptp">PTP</option>' +
    '<option value="lin">LIN</option></select>' +
    ' <button id="teach-play" data-testid="teach-play">Play</button>' +
    ' <button id="teach-stop" data-testid="teach-stop" class="danger">Stop</button>' +
    ' <progress id="teach-progress" data-testid="teach-progress" max="1" value="0"></progress>' +
    ' <span id="teach-text" data-testid="teach-text" class="small"></span></div>';
  function $(id) { return document.getElementById(id); }
  var running = false, list = { poses: [], files: [] };

  function task(action, extra) {
    var m = { type: 'task', panel: 'teach', action: action };
    Object.keys(extra || {}).forEach(function (k) { m[k] = extra[k]; });
    M.send(m);
  }
  function enable() {
    var you = !!M.you, en = M.enabled || {};
    var mode = $('teach-mode').value;
    $('teach-store').disabled = !you || running;
    $('teach-save').disabled = !you;
    $('teach-clear').disabled = !you || running;
    $('teach-load').disabled = !you || running;
    $('teach-play').disabled = !you || running || !en[mode] || list.poses.length === 0;
    $('teach-stop').disabled = !you || !running;
    box.querySelectorAll('button.teach-edit').forEach(function (b) { b.disabled = !you || running; });
  }
  function render() {
    var tb = $('teach-list');
    tb.innerHTML = '';
    list.poses.forEach(function (p, i) {
      var tr = document.createElement('tr');
      tr.setAttribute('data-testid', 'teach-row');
      tr.innerHTML = '<td>' + (i + 1) + '</td><td class="name"></td><td>' +
        p.q_deg.map(function (x) { return x.toFixed(2); }).join(' ') + '</td><td></td>';
      tr.children[1].textContent = p.name;
      [['\u2191', 'move', { from: i, to: i - 1 }, i === 0], ['\u2193', 'move', { from: i, to: i + 1 }, i === list.poses.length - 1],
       ['\u2715', 'delete', { index: i }, false]].forEach(function (b) {
        var btn = document.createElement('button');
        btn.textContent = b[0];
        btn.className = 'teach-edit small';
        btn.setAttribute('data-testid', 'teach-' + (b[1] === 'delete' ? 'delete' : b[0] === '\u2191' ? 'up' : 'down') + '-' + (i + 1));
        if (b[3]) btn.style.visibility = 'hidden';
        btn.addEventListener('click', function () { task(b[1], b[2]); });
        tr.children[3].appendChild(btn);
      });
      tb.appendChild(tr);
    });
    var sel = $('teach-files');
    sel.innerHTML = '';
    (list.files || []).forEach(function (f) {
      var o = document.createElement('option');
      o.textContent = f;
      sel.appendChild(o);
    });
    enable();
  }
  M.on('teach', function (m) { list = m; render(); });
  M.on('reply', function (m) { if (m.status === 'error' && /teach/.test(m.reason || '')) $('teach-text').textContent = m.reason; });
  M.on('teach_reached', function (m) { $('teach-text').textContent = 'reached ' + m.name; });
  M.on('task', function (m) {
    if (m.panel !== 'teach') return;
    running = m.state === 'running';
    $('teach-progress').value = m.progress || 0;
    if (m.text) $('teach-text').textContent = m.text;
    if (!running && m.state !== 'idle') $('teach-text').textContent = m.state + (m.text ? ': ' + m.text : '');
    enable();
  });
  ['gui', 'control', 'status'].forEach(function (t) { M.on(t, enable); });
  M.on('hello', function (m) {
    task('list');
    running = !!(m.panels && m.panels.teach === 'running');
  });
  $('teach-store').addEventListener('click', function () {
    task('store', { name: $('teach-name').value.trim() });
    $('teach-name').value = '';
  });
  $('teach-save').addEventListener('click', function () { task('save', { file: $('teach-file').value.trim() }); });
  $('teach-load').addEventListener('click', function () { task('load', { file: $('teach-file').value.trim() }); });
  $('teach-files').addEventListener('change', function (e) { $('teach-file').value = e.target.value.replace(/\.json$/, ''); });
  $('teach-clear').addEventListener('click', function () { task('clear'); });
  $('teach-mode').addEventListener('change', enable);
  $('teach-play').addEventListener('click', function () { task('play', { mode: $('teach-mode').value }); });
  $('teach-stop').addEventListener('click', function () { task('stop'); });
  enable();
})();
