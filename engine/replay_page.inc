// The replay page (engine/replay.cpp fills in three.js and the data). Only drawing happens here:
// every pose comes precomputed. URL hash: #t=SECONDS opens paused at that time; #test=seek:T,
// #test=bench:N, #test=controls:0 and #test=raf:SPEED write JSON results into <pre id=result> (docs/replay.md).
R"NWPAGE(<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>neurowalk replay</title>
<style>
html,body{margin:0;height:100%;overflow:hidden;background:#dde3ea;font:13px/1.35 sans-serif}
#view{position:absolute;inset:0}
#hud{position:absolute;left:8px;top:8px;background:rgba(255,255,255,.82);padding:6px 9px;border-radius:4px;white-space:pre;font-family:monospace}
#bar{position:absolute;left:0;right:0;bottom:0;display:flex;gap:8px;align-items:center;padding:6px 10px;background:rgba(255,255,255,.88)}
#bar input[type=range]{flex:1}
#result{display:none}
.warn{color:#c00;font-weight:bold}
</style></head><body>
<div id="view"></div>
<div id="hud"></div>
<div id="bar">
 <button id="play" title="space">&#9654;</button>
 <button id="back" title="left arrow">&#8676;</button><button id="fwd" title="right arrow">&#8677;</button>
 <label>speed <select id="speed"><option>0.1</option><option>0.25</option><option>0.5</option><option selected>1</option><option>2</option><option>4</option></select>x</label>
 <input id="slider" type="range" min="0" max="1000" step="1" value="0">
 <label><input id="follow" type="checkbox" checked> follow camera</label>
 <label id="overlayl"><input id="overlay" type="checkbox"> overlay</label>
</div>
<pre id="result"></pre>
<script>
var nwErrors = [];
window.addEventListener('error', function (e) {
  nwErrors.push(String(e.message));
  if (/test=/.test(location.hash)) document.getElementById('result').textContent = JSON.stringify({fatal: String(e.message), errors: nwErrors});
});
(function () { var ce = console.error; console.error = function () { nwErrors.push(Array.prototype.join.call(arguments, ' ')); ce.apply(console, arguments); }; })();
</script>
<script>/*NW_THREE_JS*/</script>
<script type="application/json" id="nw-data">/*NW_DATA*/</script>
<script>
(function () {
  'use strict';
  var D = JSON.parse(document.getElementById('nw-data').textContent);
  var $ = function (id) { return document.getElementById(id); };
  var esc = function (x) { return String(x).replace(/&/g, '&amp;').replace(/</g, '&lt;').replace(/>/g, '&gt;'); };
  function dec(a) {  // {scale, b64} -> Float64Array of int32 / scale
    if (!a) return null;
    var s = atob(a.b64), u = new Uint8Array(s.length);
    for (var i = 0; i < s.length; ++i) u[i] = s.charCodeAt(i);
    var v = new Int32Array(u.buffer), out = new Float64Array(v.length);
    for (var k = 0; k < v.length; ++k) out[k] = v[k] / a.scale;
    return out;
  }
  var NB = D.bodies.length, SIDE = 1.0;  // compare: second walk 1 m to the left
  var colours = [[0x4f7cac, 0x9db8d6], [0xd9822b, 0xf0c08a]];

  var renderer = new THREE.WebGLRenderer({antialias: true, preserveDrawingBuffer: true});
  renderer.setPixelRatio(1);
  $('view').appendChild(renderer.domElement);
  var scene = new THREE.Scene();
  scene.background = new THREE.Color(0xdde3ea);
  var camera = new THREE.PerspectiveCamera(40, 1, 0.05, 300);
  camera.up.set(0, 0, 1);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x667788, 0.75));
  var sun = new THREE.DirectionalLight(0xffffff, 0.55);
  sun.position.set(2, -3, 5);
  scene.add(sun);
  // Ground, footprints and discs are drawn first, in this order, without depth writes: no
  // depth fighting between coplanar layers whatever the depth buffer's precision.
  function flat(o, order) { o.renderOrder = order; o.material.depthWrite = false; return o; }
  // A checkerboard of 0.5 m squares (a 2 x 2 texture repeated once a metre).
  var c1 = [201, 207, 196, 255], c2 = [181, 187, 176, 255];
  var tex = new THREE.DataTexture(new Uint8Array(c1.concat(c2, c2, c1)), 2, 2, THREE.RGBAFormat);
  tex.wrapS = tex.wrapT = THREE.RepeatWrapping;
  tex.repeat.set(400, 400);
  tex.magFilter = THREE.NearestFilter;
  tex.minFilter = THREE.LinearMipmapLinearFilter;
  tex.generateMipmaps = true;
  tex.needsUpdate = true;
  var ground = flat(new THREE.Mesh(new THREE.PlaneBufferGeometry(400, 400), new THREE.MeshLambertMaterial({map: tex})), -3);
  scene.add(ground);

  var robots = D.robots.map(function (r, k) {
    var R = {name: r.name, n: r.n, t: dec(r.t), pose: dec(r.pose), com: dec(r.com), cop: dec(r.cop),
             force: dec(r.force), fcop: dec(r.foot_cop), flags: r.flags, v_ref: dec(r.v_ref), h_ref: dec(r.h_ref),
             frame: 0, root: new THREE.Group(), links: []};
    var c = colours[k % 2];
    R.legMat = new THREE.MeshLambertMaterial({color: c[0]});
    var bodyMat = new THREE.MeshLambertMaterial({color: c[1]});
    D.boxes.forEach(function (b) {
      var g = new THREE.Group();
      var m = new THREE.Mesh(new THREE.BoxBufferGeometry(b.s[0], b.s[1], b.s[2]), b.geometry ? R.legMat : bodyMat);
      m.position.set(b.c[0], b.c[1], b.c[2]);
      g.add(m);
      R.root.add(g);
      R.links.push({slot: D.bodies.indexOf(b.body), group: g});
    });
    R.comBall = new THREE.Mesh(new THREE.SphereBufferGeometry(0.03, 16, 12), new THREE.MeshLambertMaterial({color: 0xd62728}));
    R.comShadow = new THREE.Mesh(new THREE.CircleBufferGeometry(0.02, 16), new THREE.MeshBasicMaterial({color: 0xd62728}));
    R.copDot = new THREE.Mesh(new THREE.CircleBufferGeometry(0.025, 16), new THREE.MeshBasicMaterial({color: 0x2ca02c}));
    flat(R.comShadow, -1);
    flat(R.copDot, -1);
    [R.comBall, R.comShadow, R.copDot].forEach(function (o) { R.root.add(o); });
    R.arrows = [0, 1].map(function () { var a = new THREE.ArrowHelper(new THREE.Vector3(0, 0, 1), new THREE.Vector3(), 0.1, 0x2ca02c, 0.06, 0.04); R.root.add(a); return a; });
    var fl = D.foot.x_front - D.foot.x_back, fw = 2 * D.foot.half_width, fxc = 0.5 * (D.foot.x_front + D.foot.x_back);
    var fpMat = [new THREE.MeshBasicMaterial({color: 0x3b5b92}), new THREE.MeshBasicMaterial({color: 0x9b3b3b})];
    R.prints = r.footprints.map(function (p) {  // [t, side, x, y, yaw]
      var m = flat(new THREE.Mesh(new THREE.PlaneBufferGeometry(fl, fw), fpMat[p[1]]), -1);
      m.position.set(p[2] + fxc * Math.cos(p[4]), p[3] + fxc * Math.sin(p[4]), 0.001);
      m.rotation.z = p[4];
      m.userData.t = p[0];
      R.root.add(m);
      return m;
    });
    scene.add(R.root);
    return R;
  });
  var tStart = Math.min.apply(null, robots.map(function (R) { return R.t[0]; }));
  var tEnd = Math.max.apply(null, robots.map(function (R) { return R.t[R.n - 1]; }));
  var time = tStart, playing = false, speed = 1, follow = true, overlay = false;
  var camAz = -1.35, camEl = 0.28, camDist = 3.4, fixedTarget = null;

  function frameAt(R, t) {  // last frame at or before t
    var lo = 0, hi = R.n - 1;
    if (t <= R.t[0]) return 0;
    while (lo < hi) { var mid = (lo + hi + 1) >> 1; if (R.t[mid] <= t + 1e-9) lo = mid; else hi = mid - 1; }
    return lo;
  }
  function pelvis(k) { var R = robots[k || 0], o = R.frame * NB * 7; return [R.pose[o], R.pose[o + 1], R.pose[o + 2]]; }
  function apply() {
    robots.forEach(function (R, k) {
      var i = R.frame = frameAt(R, time), base = i * NB * 7;
      R.root.position.y = overlay ? 0 : k * SIDE;
      R.links.forEach(function (L) {
        var o = base + L.slot * 7, p = R.pose;
        L.group.position.set(p[o], p[o + 1], p[o + 2]);
        L.group.quaternion.set(p[o + 4], p[o + 5], p[o + 6], p[o + 3]);
      });
      if (R.com) {
        R.comBall.position.set(R.com[3 * i], R.com[3 * i + 1], R.com[3 * i + 2]);
        R.comShadow.position.set(R.com[3 * i], R.com[3 * i + 1], 0.002);
      }
      R.comBall.visible = R.comShadow.visible = !!R.com;
      R.copDot.visible = !!R.cop;
      if (R.cop) R.copDot.position.set(R.cop[2 * i], R.cop[2 * i + 1], 0.003);
      R.arrows.forEach(function (a, s) {
        if (!R.force || !R.fcop) { a.visible = false; return; }
        var f = new THREE.Vector3(R.force[6 * i + 3 * s], R.force[6 * i + 3 * s + 1], R.force[6 * i + 3 * s + 2]);
        var len = f.length() / 600;  // 1 m per 600 N
        a.visible = len > 0.005;
        if (!a.visible) return;
        a.position.set(R.fcop[4 * i + 2 * s], R.fcop[4 * i + 2 * s + 1], 0.004);
        a.setDirection(f.normalize());
        a.setLength(len, Math.min(0.06, 0.4 * len), Math.min(0.04, 0.3 * len));
      });
      R.prints.forEach(function (m) { m.visible = m.userData.t <= time + 1e-9; });
      R.legMat.emissive.setHex(R.flags[i] & 4 ? 0xcc0000 : 0x000000);
    });
    var hud = 't = ' + time.toFixed(3) + ' s' + (playing ? '' : '  (paused)') + '  speed ' + speed + 'x';
    robots.forEach(function (R, k) {
      var i = R.frame, p = pelvis(k);
      hud += '\n' + (robots.length > 1 ? ['blue', 'orange'][k % 2] + ' ' : '') + esc(R.name) + '  frame ' + (i + 1) + '/' + R.n;
      if (R.v_ref) hud += '  v_ref ' + R.v_ref[i].toFixed(2) + ' m/s';
      if (R.h_ref) hud += '  h_ref ' + R.h_ref[i].toFixed(3);
      hud += '  pelvis ' + p.map(function (x) { return x.toFixed(3); }).join(' ');
      if (R.flags[i] & 4) hud += '  <span class=warn>leg contact</span>';
      if (R.flags[i] & 8) hud += '  <span class=warn>fell</span>';
    });
    $('hud').innerHTML = hud;
    $('slider').value = Math.round(1000 * (time - tStart) / Math.max(1e-9, tEnd - tStart));
    $('play').innerHTML = playing ? '&#10074;&#10074;' : '&#9654;';
  }
  function target() {
    var c = new THREE.Vector3();
    robots.forEach(function (R, k) { var p = pelvis(k); c.add(new THREE.Vector3(p[0], p[1] + R.root.position.y, p[2] - 0.25)); });
    c.divideScalar(robots.length);
    if (follow) return c;
    if (!fixedTarget) fixedTarget = c;
    return fixedTarget;
  }
  function render() {
    var w = window.innerWidth, h = window.innerHeight;
    renderer.setSize(w, h, false);
    renderer.domElement.style.width = '100%';
    renderer.domElement.style.height = '100%';
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
    var c = target();
    camera.position.set(c.x + camDist * Math.cos(camEl) * Math.cos(camAz), c.y + camDist * Math.cos(camEl) * Math.sin(camAz), c.z + camDist * Math.sin(camEl));
    camera.lookAt(c);
    renderer.render(scene, camera);
  }
  function seek(t) { time = Math.min(tEnd, Math.max(tStart, t)); apply(); render(); return robots.map(function (R) { return R.t[R.frame]; }); }
  function step(d) {
    var R = robots[0], i = Math.min(R.n - 1, Math.max(0, frameAt(R, time) + d));
    playing = false;
    seek(R.t[i]);
  }

  $('play').onclick = function () { if (time >= tEnd) time = tStart; playing = !playing; apply(); };
  $('back').onclick = function () { step(-1); };
  $('fwd').onclick = function () { step(1); };
  $('speed').onchange = function () { speed = parseFloat(this.value); apply(); };
  $('slider').oninput = function () { playing = false; seek(tStart + (tEnd - tStart) * this.value / 1000); };
  $('follow').onchange = function () { follow = this.checked; fixedTarget = null; render(); };
  $('overlay').onchange = function () { overlay = this.checked; fixedTarget = null; seek(time); };
  if (robots.length < 2) $('overlayl').style.display = 'none';
  window.addEventListener('keydown', function (e) {
    if (e.key === ' ') { $('play').onclick(); e.preventDefault(); }
    if (e.key === 'ArrowLeft') step(-1);
    if (e.key === 'ArrowRight') step(1);
  });
  var drag = null;  // mouse: drag turns the camera, the wheel zooms
  renderer.domElement.addEventListener('mousedown', function (e) { drag = [e.clientX, e.clientY]; });
  window.addEventListener('mouseup', function () { drag = null; });
  window.addEventListener('mousemove', function (e) {
    if (!drag) return;
    camAz -= 0.008 * (e.clientX - drag[0]);
    camEl = Math.min(1.5, Math.max(-0.05, camEl + 0.008 * (e.clientY - drag[1])));
    drag = [e.clientX, e.clientY];
    render();
  });
  renderer.domElement.addEventListener('wheel', function (e) { camDist = Math.min(30, Math.max(0.5, camDist * Math.exp(0.001 * e.deltaY))); render(); e.preventDefault(); });
  window.addEventListener('resize', render);

  var last = null;
  function tick(now) {
    if (playing && last !== null) {
      time += speed * (now - last) / 1000;
      if (time >= tEnd) { time = tEnd; playing = false; }
      apply();
    }
    last = now;
    render();
    requestAnimationFrame(tick);
  }

  function pixels() {  // non-background pixels and a checksum of the drawn image
    var gl = renderer.getContext(), w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
    var buf = new Uint8Array(w * h * 4), bg = 0, sum = 0;
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, buf);
    for (var i = 0; i < buf.length; i += 4) {
      if (Math.abs(buf[i] - 0xdd) + Math.abs(buf[i + 1] - 0xe3) + Math.abs(buf[i + 2] - 0xea) < 6) ++bg;
      sum = (sum * 31 + buf[i] + 7 * buf[i + 1] + 13 * buf[i + 2]) % 1000000007;
    }
    return {width: w, height: h, non_background: w * h - bg, checksum: sum};
  }
  window.replay = {seek: seek, pelvis: pelvis, frames: robots.map(function (R) { return R.n; }), robots: robots.length,
                   names: robots.map(function (R) { return R.name; }), time: function () { return time; }, pixels: pixels};

  var hash = decodeURIComponent(location.hash.slice(1)), m;
  if ((m = /(?:^|&)t=([-0-9.e]+)/.exec(hash))) seek(parseFloat(m[1])); else seek(tStart);
  if ((m = /(?:^|&)test=(\w+):([-0-9.e]+)/.exec(hash))) {
    var res = {robots: robots.length, frames: window.replay.frames};
    if (m[1] === 'seek') {
      res.frame_t = seek(parseFloat(m[2]));
      res.pelvis = robots.map(function (R, k) { return pelvis(k); });
      res.footprints = robots.map(function (R) { return R.prints.filter(function (q) { return q.visible; }).length; });
      res.pixels = pixels();
    } else if (m[1] === 'bench') {  // N frames posed and drawn back to back: ms per frame
      var n = parseInt(m[2], 10), t0 = performance.now();
      for (var i = 0; i < n; ++i) seek(tStart + (tEnd - tStart) * i / n);
      renderer.getContext().finish();
      res.ms_per_frame = (performance.now() - t0) / n;
    } else if (m[1] === 'controls') {  // the buttons, slider and boxes, driven as a user would
      var c = {};
      seek(tStart);
      $('fwd').onclick();
      c.after_step_forward = robots[0].frame;
      $('fwd').onclick();
      $('back').onclick();
      c.after_step_back = robots[0].frame;
      $('slider').value = 500;
      $('slider').oninput.call($('slider'));
      c.slider_t = time;
      $('speed').value = '4';
      $('speed').onchange.call($('speed'));
      c.speed = speed;
      $('follow').checked = false;
      $('follow').onchange.call($('follow'));
      c.follow = follow;
      $('play').onclick();
      c.played = playing;
      $('play').onclick();
      c.paused = !playing;
      $('overlay').checked = true;
      $('overlay').onchange.call($('overlay'));
      c.overlay_offsets = robots.map(function (R) { return R.root.position.y; });
      res.controls = c;
    } else if (m[1] === 'raf') {  // plays at 1x; the result, rewritten each frame, counts the animation frames
      var frames = 0, w0 = performance.now();
      playing = true;
      speed = parseFloat(m[2]) || 1;
      var count = function (now) {
        ++frames;
        res.raf_frames = frames;
        res.wall_ms = performance.now() - w0;
        res.replay_t = time;
        res.errors = nwErrors;
        $('result').textContent = JSON.stringify(res);
        requestAnimationFrame(count);
      };
      requestAnimationFrame(tick);
      requestAnimationFrame(count);
    }
    res.errors = nwErrors;
    $('result').textContent = JSON.stringify(res);
  } else {
    requestAnimationFrame(tick);
  }
})();
</script>
</body></html>
)NWPAGE"
