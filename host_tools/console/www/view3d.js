// view3d.js - the Visualization section's 3D view (issue 10 section 2;
// docs/console.md "The 3D view"): the arm built from /model.json (the MJCF's
// bodies and geoms, scripts/mjcf2json.py) with the joint angles of each `tel`,
// the TCP trace, and the fixture of the GVF panel (`fixture` messages: a
// preview before it starts, active while guiding). three.js r111 (Debian's
// libjs-three) on the canvas data-testid="view3d". Base frame Z up, SI.
//
// Mouse: drag turns the view about the arm, wheel zooms, double click resets.
// For scripts and tests the canvas carries data-model ("loaded" / "error"),
// data-fixture ("none" / "preview CLASS" / "active CLASS" / "ended CLASS")
// and data-frames (frames rendered).
(function () {
  'use strict';
  var M = window.modicas;
  var canvas = document.getElementById('view3d');
  if (!canvas || !window.THREE || !M) {
    if (canvas) canvas.setAttribute('data-model', 'error');
    if (!window.THREE) console.error('view3d: three.js not loaded');
    return;
  }
  var T = window.THREE;
  var renderer = new T.WebGLRenderer({ canvas: canvas, antialias: false });
  renderer.setPixelRatio(1);
  renderer.setSize(canvas.width, canvas.height, false);
  renderer.setClearColor(0x1c1f26, 1);
  var scene = new T.Scene();
  var camera = new T.PerspectiveCamera(40, canvas.width / canvas.height, 0.01, 20);
  camera.up.set(0, 0, 1);
  scene.add(new T.AmbientLight(0xffffff, 0.45));
  var key = new T.DirectionalLight(0xffffff, 0.7);
  key.position.set(1.5, -1.5, 2.5);
  scene.add(key);
  var fill = new T.DirectionalLight(0xffffff, 0.3);
  fill.position.set(-1.5, 1.0, 1.0);
  scene.add(fill);
  var grid = new T.GridHelper(2, 20, 0x555a66, 0x343844);
  grid.rotation.x = Math.PI / 2;   // the XY plane (Z up)
  scene.add(grid);
  scene.add(new T.AxesHelper(0.15));

  // ---- camera: spherical coordinates about a target ----
  var view = { az: -0.65, el: 0.45, dist: 2.2, target: new T.Vector3(0.3, 0, 0.45) };
  var home = { az: view.az, el: view.el, dist: view.dist };
  function place_camera() {
    var c = Math.cos(view.el);
    camera.position.set(view.target.x + view.dist * c * Math.cos(view.az),
                        view.target.y + view.dist * c * Math.sin(view.az),
                        view.target.z + view.dist * Math.sin(view.el));
    camera.lookAt(view.target);
    dirty = true;
  }
  var drag = null;
  canvas.addEventListener('pointerdown', function (e) { drag = { x: e.clientX, y: e.clientY }; });
  window.addEventListener('pointerup', function () { drag = null; });
  canvas.addEventListener('pointermove', function (e) {
    if (!drag) return;
    view.az -= (e.clientX - drag.x) * 0.01;
    view.el = Math.max(-1.4, Math.min(1.4, view.el + (e.clientY - drag.y) * 0.01));
    drag = { x: e.clientX, y: e.clientY };
    place_camera();
  });
  canvas.addEventListener('wheel', function (e) {
    e.preventDefault();
    view.dist = Math.max(0.4, Math.min(8, view.dist * (e.deltaY > 0 ? 1.1 : 0.9)));
    place_camera();
  }, { passive: false });
  canvas.addEventListener('dblclick', function () { view.az = home.az; view.el = home.el; view.dist = home.dist; place_camera(); });

  // ---- the arm from /model.json ----
  var joints = [];        // qpos index -> {group: the rotating Object3D, axis, type}
  var dirty = true;
  function quat(q) { return new T.Quaternion(q[1], q[2], q[3], q[0]); }   // model: w x y z
  function material(rgba) {
    return new T.MeshLambertMaterial({ color: new T.Color(rgba[0], rgba[1], rgba[2]), transparent: rgba[3] < 1,
                                       opacity: rgba[3] });
  }
  function geom_mesh(g) {
    var s = g.size, mat = material(g.rgba), obj;
    switch (g.type) {
      case 'sphere': obj = new T.Mesh(new T.SphereBufferGeometry(s[0], 16, 10), mat); break;
      case 'ellipsoid':
        obj = new T.Mesh(new T.SphereBufferGeometry(1, 20, 14), mat);
        obj.scale.set(s[0], s[1], s[2]);
        break;
      case 'box': obj = new T.Mesh(new T.BoxBufferGeometry(2 * s[0], 2 * s[1], 2 * s[2]), mat); break;
      case 'cylinder':
      case 'capsule': {
        var cyl = new T.CylinderBufferGeometry(s[0], s[0], 2 * s[1], 20);
        cyl.rotateX(Math.PI / 2);   // three's cylinders are along y; MuJoCo's along z
        obj = new T.Group();
        obj.add(new T.Mesh(cyl, mat));
        if (g.type === 'capsule') {
          [-1, 1].forEach(function (d) {
            var cap = new T.Mesh(new T.SphereBufferGeometry(s[0], 16, 8), mat);
            cap.position.set(0, 0, d * s[1]);
            obj.add(cap);
          });
        }
        break;
      }
      default: return null;   // planes: the grid stands for the floor
    }
    obj.position.set(g.pos[0], g.pos[1], g.pos[2]);
    obj.quaternion.copy(quat(g.quat));
    return obj;
  }
  var tcpSite = null;
  function build_body(b, parentObj, byName) {
    var body = new T.Group();
    body.name = b.name;
    body.position.set(b.pos[0], b.pos[1], b.pos[2]);
    body.quaternion.copy(quat(b.quat));
    parentObj.add(body);
    var content = body;
    if (b.joint) {
      // turn about `axis` through `pos` (the body's frame): pivot * R(q) * pivot^-1
      var pivot = new T.Group(), rot = new T.Group(), back = new T.Group();
      pivot.position.set(b.joint.pos[0], b.joint.pos[1], b.joint.pos[2]);
      back.position.set(-b.joint.pos[0], -b.joint.pos[1], -b.joint.pos[2]);
      body.add(pivot); pivot.add(rot); rot.add(back);
      content = back;
      joints[b.joint.qpos] = { group: rot, axis: new T.Vector3(b.joint.axis[0], b.joint.axis[1], b.joint.axis[2]),
                               type: b.joint.type, name: b.joint.name };
    }
    b.geoms.forEach(function (g) {
      if (g.group >= 3) return;   // MuJoCo hides groups 3-5 by default
      var m = geom_mesh(g);
      if (m) content.add(m);
    });
    b.sites.forEach(function (s) {
      if (s.name === 'tcp') {
        tcpSite = new T.Mesh(new T.SphereBufferGeometry(0.008, 12, 8), new T.MeshBasicMaterial({ color: 0x3aa0ff }));
        tcpSite.position.set(s.pos[0], s.pos[1], s.pos[2]);
        content.add(tcpSite);
      }
    });
    byName[b.name] = content;
  }
  var qShown = [];
  function set_joints(qdeg) {
    var same = qShown.length === qdeg.length;
    for (var k = 0; same && k < qdeg.length; k++) same = Math.abs(qdeg[k] - qShown[k]) < 1e-3;
    if (same && joints.length) return;   // nothing to draw anew
    qShown = qdeg.slice();
    for (var i = 0; i < joints.length && i < qdeg.length; i++) {
      var j = joints[i];
      if (!j) continue;
      if (j.type === 'hinge') j.group.quaternion.setFromAxisAngle(j.axis, qdeg[i] * Math.PI / 180);
      else j.group.position.copy(j.axis).multiplyScalar(qdeg[i]);
    }
    dirty = true;
  }
  fetch('/model.json').then(function (r) {
    if (!r.ok) throw new Error('/model.json: HTTP ' + r.status);
    return r.json();
  }).then(function (model) {
    var byName = { };
    var root = new T.Group();
    scene.add(root);
    model.bodies.forEach(function (b) {
      if (b.parent === null) { byName[b.name] = root; b.geoms.forEach(function (g) { var m = geom_mesh(g); if (m) root.add(m); }); return; }
      build_body(b, byName[b.parent], byName);
    });
    canvas.setAttribute('data-model', 'loaded');
    qShown = [];
    if (M.tel) set_joints(M.tel.q_deg);
    dirty = true;
  }).catch(function (e) {
    canvas.setAttribute('data-model', 'error');
    console.error('view3d: ' + e.message);
  });

  // ---- the TCP trace: the last TRACE_N positions ----
  var TRACE_N = 3000;
  var tracePos = new Float32Array(TRACE_N * 3);
  var traceGeo = new T.BufferGeometry();
  traceGeo.setAttribute('position', new T.BufferAttribute(tracePos, 3));
  traceGeo.setDrawRange(0, 0);
  var traceLine = new T.Line(traceGeo, new T.LineBasicMaterial({ color: 0x3aa0ff }));
  traceLine.frustumCulled = false;
  scene.add(traceLine);
  var traceN = 0, last = null;
  function trace_add(p) {
    if (last && Math.abs(p[0] - last[0]) + Math.abs(p[1] - last[1]) + Math.abs(p[2] - last[2]) < 5e-4) return;
    if (traceN === TRACE_N) {   // drop the oldest half
      tracePos.copyWithin(0, (TRACE_N / 2) * 3);
      traceN = TRACE_N / 2;
    }
    tracePos[3 * traceN] = p[0]; tracePos[3 * traceN + 1] = p[1]; tracePos[3 * traceN + 2] = p[2];
    traceN++;
    last = p;
    traceGeo.setDrawRange(0, traceN);
    traceGeo.attributes.position.needsUpdate = true;
    dirty = true;
  }
  window.modicasView3d = { clear_trace: function () { traceN = 0; last = null; traceGeo.setDrawRange(0, 0); dirty = true; } };

  // ---- the fixture ----
  var fixture = null;
  var COLORS = { preview: 0xffb020, active: 0x30d060, ended: 0x808890 };
  function v3(a) { return new T.Vector3(a[0], a[1], a[2]); }
  function line_between(a, b, mat) {
    var g = new T.BufferGeometry().setFromPoints([a, b]);
    return new T.Line(g, mat);
  }
  // an orthonormal pair perpendicular to n
  function perp(n) {
    var t = Math.abs(n.x) < 0.9 ? new T.Vector3(1, 0, 0) : new T.Vector3(0, 1, 0);
    var u = new T.Vector3().crossVectors(n, t).normalize();
    return [u, new T.Vector3().crossVectors(n, u).normalize()];
  }
  // a mesh whose local +y runs along dir, centred at c
  function along(mesh, dir, c) {
    mesh.quaternion.setFromUnitVectors(new T.Vector3(0, 1, 0), dir.clone().normalize());
    mesh.position.copy(c);
    return mesh;
  }
  function draw_fixture(g, state) {
    var grp = new T.Group();
    var color = COLORS[state] || COLORS.preview;
    var lmat = new T.LineBasicMaterial({ color: color });
    var smat = new T.MeshBasicMaterial({ color: color, transparent: true, opacity: 0.25, side: T.DoubleSide,
                                         depthWrite: false });
    var wmat = new T.MeshBasicMaterial({ color: color, wireframe: true, transparent: true, opacity: 0.6 });
    var p = v3(g.p), l1 = v3(g.l[0]), l2 = v3(g.l[1]);
    var dot = new T.Mesh(new T.SphereBufferGeometry(0.008, 12, 8), new T.MeshBasicMaterial({ color: color }));
    dot.position.copy(p);
    grp.add(dot);
    var span = g.bounded_u ? g.r_u[0] : 0.25;
    switch (g.trans) {
      case 'LINE':
        grp.add(line_between(p.clone().addScaledVector(l1, -span), p.clone().addScaledVector(l1, span), lmat));
        break;
      case 'TUBE': {
        var len = g.bounded_u ? 2 * g.r_u[0] : 0.5;
        var tube = new T.CylinderBufferGeometry(g.r_v, g.r_v, len, 32, 1, true);
        grp.add(along(new T.Mesh(tube, smat), l1, p));
        grp.add(along(new T.Mesh(tube, wmat), l1, p));
        grp.add(line_between(p.clone().addScaledVector(l1, -len / 2), p.clone().addScaledVector(l1, len / 2), lmat));
        break;
      }
      case 'PLANE': {
        var pts = [];
        if (g.square) {
          var a = g.r_u[0], b = g.r_u[1];
          [[a, b], [-a, b], [-a, -b], [a, -b], [a, b]].forEach(function (c) {
            pts.push(p.clone().addScaledVector(l1, c[0]).addScaledVector(l2, c[1]));
          });
        } else {
          var r = g.bounded_u ? g.r_u[0] : 0.2;
          for (var k = 0; k <= 64; k++) {
            var th = 2 * Math.PI * k / 64;
            pts.push(p.clone().addScaledVector(l1, r * Math.cos(th)).addScaledVector(l2, r * Math.sin(th)));
          }
        }
        grp.add(new T.Line(new T.BufferGeometry().setFromPoints(pts), lmat));
        var shape = new T.BufferGeometry().setFromPoints(pts);
        var idx = [];
        for (var i = 1; i + 1 < pts.length; i++) idx.push(0, i, i + 1);
        shape.setIndex(idx);
        grp.add(new T.Mesh(shape, smat));
        break;
      }
      case 'CONE': {
        // apex at p; l1 points toward the apex, so the cone opens along -l1
        var h = 0.15, rad = h * Math.tan(g.phi);
        var cone = new T.ConeBufferGeometry(rad, h, 40, 1, true);
        var axis = l1.clone().negate();
        // three's cone: apex at +h/2 along y; put the apex on p, opening along axis
        var c = p.clone().addScaledVector(axis, h / 2);
        grp.add(along(new T.Mesh(cone, smat), l1, c));
        grp.add(along(new T.Mesh(cone, wmat), l1, c));
        grp.add(line_between(p, p.clone().addScaledVector(axis, h), lmat));
        break;
      }
      case 'SPLINE': {
        var cps = g.pts.map(v3);
        if (cps.length >= 2) {
          var curve = new T.CatmullRomCurve3(cps);
          grp.add(new T.Line(new T.BufferGeometry().setFromPoints(curve.getPoints(20 * cps.length)), lmat));
          cps.forEach(function (q) {
            var m = new T.Mesh(new T.SphereBufferGeometry(0.005, 10, 6), new T.MeshBasicMaterial({ color: color }));
            m.position.copy(q);
            grp.add(m);
          });
          if (g.r_v > 0) grp.add(new T.Mesh(new T.TubeBufferGeometry(curve, 16 * cps.length, g.r_v, 16, false), wmat));
        }
        break;
      }
      default: {   // FIXED (target) / FREE: the target frame's axes
        var R = g.R;
        [[R[0], R[3], R[6], 0xff4040], [R[1], R[4], R[7], 0x40ff40], [R[2], R[5], R[8], 0x4080ff]].forEach(function (ax) {
          grp.add(line_between(p, p.clone().add(new T.Vector3(ax[0], ax[1], ax[2]).multiplyScalar(0.08)),
                               new T.LineBasicMaterial({ color: ax[3] })));
        });
      }
    }
    // rotational part: the axes about which the tool may turn
    if (g.rot === 'AXIS' || g.rot === 'TWO_AXES') {
      var n = g.rot === 'AXIS' ? 1 : 2;
      for (var q = 0; q < n; q++) {
        var ax = v3(g.a[q]);
        grp.add(new T.ArrowHelper(ax, p, 0.12, color, 0.03, 0.015));
        var ring = [], pp = perp(ax), rr = 0.04;
        for (var s = 0; s <= 40; s++) {
          var t = 2 * Math.PI * s / 40;
          ring.push(p.clone().addScaledVector(pp[0], rr * Math.cos(t)).addScaledVector(pp[1], rr * Math.sin(t)));
        }
        grp.add(new T.Line(new T.BufferGeometry().setFromPoints(ring), lmat));
      }
    }
    return grp;
  }
  function set_fixture(msg) {
    if (fixture) { scene.remove(fixture); fixture = null; }
    if (msg.state === 'none' || !msg.geometry) {
      canvas.setAttribute('data-fixture', 'none');
    } else {
      fixture = draw_fixture(msg.geometry, msg.state);
      scene.add(fixture);
      canvas.setAttribute('data-fixture', msg.state + ' ' + msg.geometry['class']);
    }
    dirty = true;
  }
  canvas.setAttribute('data-fixture', 'none');

  M.on('tel', function (t) {
    if (t.q_deg) set_joints(t.q_deg);
    if (t.tcp_mm) trace_add([t.tcp_mm[0] / 1000, t.tcp_mm[1] / 1000, t.tcp_mm[2] / 1000]);
  });
  M.on('fixture', set_fixture);

  // ---- render only what changed, at most ~12 frames a second, no MSAA:
  // swiftshader (a headless browser, a PC without a GPU) renders on the CPU,
  // and the page's own timers (jog: a message every 100 ms) must not starve ----
  var frames = 0, lastDraw = 0;
  function loop(ts) {
    requestAnimationFrame(loop);
    if (!dirty || document.hidden || ts - lastDraw < 80) return;
    lastDraw = ts;
    dirty = false;
    renderer.render(scene, camera);
    frames++;
    if (frames % 10 === 1) canvas.setAttribute('data-frames', String(frames));
  }
  place_camera();
  requestAnimationFrame(loop);
})();
