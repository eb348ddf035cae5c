// The plan viewer of `bimanual view` (issue 15; tasks/src/view.rs writes it into the page).
//
// It draws the data of <script id="plan-data"> (schema bimanual-view/1, mm and s, world frame
// W with z up) with three.js (the global THREE of the vendored bundle). Every position comes
// from the data, computed in Rust with the robot model: the page does no kinematics; between
// two samples of a movement it interpolates the drawn positions linearly.
//
// State for tests and tools: <pre id="view-state"> holds a JSON summary after every redraw
// (mesh counts, the time, the frame, the camera's matrices, the canvas' place, errors), and
// window.bimanualView the same objects.
(function () {
  "use strict";
  var T = window.THREE;
  var D = JSON.parse(document.getElementById("plan-data").textContent);
  var stateEl = document.getElementById("view-state");
  var $ = function (id) { return document.getElementById(id); };

  var COLOURS = {
    // The moving arm: a hue kept away from the objects' (tasks/src/view.rs, colour_of), the
    // clearance scale (red to green), the ghost and the hand paths, so that a pixel of this
    // hue is the moving arm's (the browser test relies on it).
    moving: "#00a0d8",
    idle: "#5b6770", // the other arm
    path: "#1d2430", // the current movement's hand path; the others are fainter
    ghost: "#7a5cff", // the bounce posture
    target: "#e0e000",
    torso: "#b0b6bd",
    table: "#d9d2c5",
    background: "#f4f5f7",
  };
  // Clearance colour: red at 0 mm (touching) to green at GREEN_MM and above; 50 mm is the
  // planner's target clearance eps (settings.target_clearance of the toy-vehicle scenario).
  var GREEN_MM = 50;
  var LINK_RADIUS = 22, JOINT_RADIUS = 30, FINGER_RADIUS = 9, PALM_RADIUS = 45, PALM_DEPTH = 30;

  // ---------------------------------------------------------------- renderer, camera
  var viewport = $("viewport");
  var renderer = new T.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.outputColorSpace = T.SRGBColorSpace;
  viewport.insertBefore(renderer.domElement, viewport.firstChild);
  var scene = new T.Scene();
  scene.background = new T.Color(COLOURS.background);
  var camera = new T.PerspectiveCamera(40, 1, 20, 40000);
  camera.up.set(0, 0, 1);
  var controls = new T.OrbitControls(camera, renderer.domElement);
  controls.enableDamping = false;
  scene.add(new T.HemisphereLight(0xffffff, 0x8a8070, 2.2));
  var sun = new T.DirectionalLight(0xffffff, 1.6);
  sun.position.set(1500, -1000, 2500);
  scene.add(sun);

  // ---------------------------------------------------------------- geometry helpers
  var Y = new T.Vector3(0, 1, 0);
  var unitCylinder = new T.CylinderGeometry(1, 1, 1, 20); // along y, height 1
  var zCylinder = new T.CylinderGeometry(1, 1, 2, 48).rotateX(Math.PI / 2); // along z, -1..1
  var unitSphere = new T.SphereGeometry(1, 28, 18);
  var unitBox = new T.BoxGeometry(2, 2, 2);
  var v3 = function (p) { return new T.Vector3(p[0], p[1], p[2]); };
  var tmpA = new T.Vector3(), tmpB = new T.Vector3(), tmpM = new T.Matrix4();

  function lambert(colour, opts) {
    var m = new T.MeshLambertMaterial({ color: colour });
    if (opts) Object.assign(m, opts);
    return m;
  }
  function mesh(geometry, material, kind, extra) {
    var m = new T.Mesh(geometry, material);
    m.userData = Object.assign({ kind: kind }, extra || {});
    return m;
  }
  // A cylinder mesh stretched from a to b.
  function setLink(m, a, b, r) {
    tmpA.set(a[0], a[1], a[2]);
    tmpB.set(b[0], b[1], b[2]);
    var len = tmpA.distanceTo(tmpB);
    m.visible = len > 1e-6;
    if (!m.visible) return;
    m.position.copy(tmpA).add(tmpB).multiplyScalar(0.5);
    m.quaternion.setFromUnitVectors(Y, tmpB.sub(tmpA).normalize());
    m.scale.set(r, len, r);
  }
  function setPose(m, pose) {
    var r = pose.r;
    tmpM.makeBasis(v3(r[0]), v3(r[1]), v3(r[2]));
    m.quaternion.setFromRotationMatrix(tmpM);
    m.position.set(pose.c[0], pose.c[1], pose.c[2]);
  }
  function lerp(a, b, s) {
    return [a[0] + (b[0] - a[0]) * s, a[1] + (b[1] - a[1]) * s, a[2] + (b[2] - a[2]) * s];
  }
  function lineOf(points, colour, opacity, kind) {
    var g = new T.BufferGeometry();
    var flat = [];
    points.forEach(function (p) { flat.push(p[0], p[1], p[2]); });
    g.setAttribute("position", new T.Float32BufferAttribute(flat, 3));
    var l = new T.Line(g, new T.LineBasicMaterial({ color: colour, transparent: opacity < 1, opacity: opacity }));
    l.userData = { kind: kind };
    return l;
  }

  // ---------------------------------------------------------------- the static scene
  var tb = D.table;
  var table = mesh(unitBox, lambert(COLOURS.table), "table");
  table.scale.set((tb.x[1] - tb.x[0]) / 2, (tb.y[1] - tb.y[0]) / 2, 15);
  table.position.set((tb.x[0] + tb.x[1]) / 2, (tb.y[0] + tb.y[1]) / 2, tb.height - 15);
  scene.add(table);
  var to = D.torso;
  var torso = mesh(zCylinder, lambert(COLOURS.torso), "torso");
  torso.scale.set(to.semi_axes[0], to.semi_axes[1], (to.z[1] - to.z[0]) / 2);
  torso.position.set(to.centre[0], to.centre[1], (to.z[0] + to.z[1]) / 2);
  scene.add(torso);

  // Objects: one mesh in the true shape, one ellipsoid (toggle), and the spheres of a held one.
  var objects = D.objects.map(function (o) {
    var geo = o.shape === "cylinder" ? zCylinder : o.shape === "box" ? unitBox : unitSphere;
    var body = mesh(geo, lambert(o.colour), "object", { object: o.name });
    body.scale.set(o.semi_axes[0], o.semi_axes[1], o.semi_axes[2]);
    var ell = mesh(unitSphere, new T.MeshBasicMaterial({
      color: o.colour, wireframe: true, transparent: true, opacity: 0.35,
    }), "ellipsoid", { object: o.name });
    ell.scale.copy(body.scale);
    scene.add(body);
    scene.add(ell);
    var spheres = [];
    for (var i = 0; i < o.spheres; i++) {
      var s = mesh(unitSphere, lambert(o.colour, { transparent: true, opacity: 0.22, depthWrite: false }),
        "sphere", { object: o.name, held: true });
      s.scale.setScalar(o.sphere_radius);
      scene.add(s);
      spheres.push(s);
    }
    return { data: o, body: body, ellipsoid: ell, spheres: spheres };
  });

  // The two arms: links between the frame origins, joints, the palm, fingers, 15 spheres.
  function makeArm(side, radii) {
    var material = lambert(COLOURS.idle);
    var sphereMaterial = lambert(COLOURS.idle, { transparent: true, opacity: 0.2, depthWrite: false });
    var group = new T.Group();
    var links = [], joints = [], fingers = [], spheres = [];
    for (var i = 0; i < 7; i++) links.push(mesh(unitCylinder, material, "link", { arm: side }));
    [1, 3, 5].forEach(function () { joints.push(mesh(unitSphere, material, "joint", { arm: side })); });
    var palm = mesh(zCylinder, material, "palm", { arm: side });
    for (var k = 0; k < 3; k++) {
      var f = [];
      for (var j = 0; j < 4; j++) f.push(mesh(unitCylinder, material, "finger", { arm: side }));
      fingers.push(f);
    }
    radii.forEach(function (r, k) {
      var s = mesh(unitSphere, sphereMaterial, "sphere", { arm: side, sphere: D.sphere_names[k] });
      s.scale.setScalar(r);
      spheres.push(s);
    });
    links.concat(joints, [palm], spheres).forEach(function (m) { group.add(m); });
    fingers.forEach(function (f) { f.forEach(function (m) { group.add(m); }); });
    scene.add(group);
    return { side: side, material: material, sphereMaterial: sphereMaterial, links: links,
      joints: joints, palm: palm, fingers: fingers, spheres: spheres };
  }
  var arms = [makeArm("right", D.radii[0]), makeArm("left", D.radii[1])];

  function placeArm(arm, v) {
    for (var i = 0; i < 7; i++) setLink(arm.links[i], v.chain[i], v.chain[i + 1], LINK_RADIUS);
    [1, 3, 5].forEach(function (c, i) {
      arm.joints[i].position.set(v.chain[c][0], v.chain[c][1], v.chain[c][2]);
      arm.joints[i].scale.setScalar(JOINT_RADIUS);
    });
    var h = v.chain[7], z = v.palm[2];
    setPose(arm.palm, { c: [h[0] - z[0] * PALM_DEPTH / 2, h[1] - z[1] * PALM_DEPTH / 2,
      h[2] - z[2] * PALM_DEPTH / 2], r: v.palm });
    arm.palm.scale.set(PALM_RADIUS, PALM_RADIUS, PALM_DEPTH / 2);
    for (var k = 0; k < 3; k++) {
      var pts = [h].concat(v.fingers[k]);
      for (var j = 0; j < 4; j++) setLink(arm.fingers[k][j], pts[j], pts[j + 1], FINGER_RADIUS);
    }
    v.spheres.forEach(function (p, k) { arm.spheres[k].position.set(p[0], p[1], p[2]); });
  }
  function lerpArm(a, b, s) {
    if (s === 0) return a;
    var l = function (x, y) { return x.map(function (p, i) { return lerp(p, y[i], s); }); };
    return {
      chain: l(a.chain, b.chain),
      fingers: a.fingers.map(function (f, k) { return l(f, b.fingers[k]); }),
      palm: l(a.palm, b.palm),
      spheres: l(a.spheres, b.spheres),
    };
  }

  // Per movement: its hand path, its bounce ghosts, its targets.
  var ghostMaterial = new T.MeshBasicMaterial({ color: COLOURS.ghost, transparent: true, opacity: 0.3, depthWrite: false });
  // Targets lie inside the objects they are on: drawn over everything.
  var targetMaterial = new T.MeshBasicMaterial({ color: COLOURS.target, depthTest: false });
  var movs = D.movements.map(function (m) {
    // A movement of both arms has the second hand's path too.
    var paths = [m.hand_path].concat(m.second_hand_path.length ? [m.second_hand_path] : [])
      .map(function (p) {
        var line = lineOf(p, COLOURS.path, 1, "path");
        scene.add(line);
        return line;
      });
    var ghosts = m.ghosts.map(function (g) {
      var grp = new T.Group();
      for (var i = 0; i < 7; i++) {
        var l = mesh(unitCylinder, ghostMaterial, "ghost");
        setLink(l, g.chain[i], g.chain[i + 1], LINK_RADIUS);
        grp.add(l);
      }
      g.fingers.forEach(function (f) {
        var pts = [g.chain[7]].concat(f);
        for (var j = 0; j < 4; j++) {
          var l = mesh(unitCylinder, ghostMaterial, "ghost");
          setLink(l, pts[j], pts[j + 1], FINGER_RADIUS);
          grp.add(l);
        }
      });
      scene.add(grp);
      return grp;
    });
    var targets = m.targets.map(function (t) {
      var grp = new T.Group();
      var dot = mesh(unitSphere, targetMaterial, "target");
      dot.scale.setScalar(10);
      dot.renderOrder = 9;
      dot.position.set(t.x_tar[0], t.x_tar[1], t.x_tar[2]);
      grp.add(dot);
      var tip = [t.x_tar[0] + 80 * t.z_tar[0], t.x_tar[1] + 80 * t.z_tar[1], t.x_tar[2] + 80 * t.z_tar[2]];
      var axis = lineOf([t.x_tar, tip], "#8a8a00", 1, "target-axis");
      axis.material.depthTest = false;
      axis.renderOrder = 9;
      grp.add(axis);
      scene.add(grp);
      return grp;
    });
    return { data: m, paths: paths, ghosts: ghosts, targets: targets };
  });

  // The smallest clearance: a line from the sphere to the obstacle.
  var clearLine = lineOf([[0, 0, 0], [0, 0, 1]], "#ff0000", 1, "clearance");
  clearLine.material.depthTest = false;
  clearLine.renderOrder = 10;
  scene.add(clearLine);
  var clearEnds = [0, 1].map(function () {
    var m = mesh(unitSphere, new T.MeshBasicMaterial({ color: "#ff0000", depthTest: false }), "clearance-end");
    m.scale.setScalar(6);
    m.renderOrder = 10;
    scene.add(m);
    return m;
  });
  function clearanceColour(c) {
    var s = Math.max(0, Math.min(1, c / GREEN_MM));
    return new T.Color().setHSL(s / 3, 0.85, 0.45);
  }

  // ---------------------------------------------------------------- camera framing
  var home = (function () {
    var lo = [tb.x[0], tb.y[0], tb.height], hi = [tb.x[1], tb.y[1], to.z[1]];
    lo[0] = Math.min(lo[0], to.centre[0] - to.semi_axes[0]);
    var c = new T.Vector3((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, tb.height + 250);
    var size = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
    var dir = new T.Vector3(1.0, -0.55, 0.75).normalize();
    return { target: c, position: c.clone().add(dir.multiplyScalar(1.3 * size)) };
  })();
  function resetView() {
    camera.position.copy(home.position);
    controls.target.copy(home.target);
    controls.update();
    redraw();
  }

  // ---------------------------------------------------------------- time
  var F = D.frames;
  // played: the seconds of clock time spent playing (the time advances by speed times that).
  var view = { t: 0, playing: false, speed: 1, frame: 0, movement: 0, played: 0 };
  var show = { spheres: true, ellipsoids: false, paths: true, ghosts: true, targets: true };

  // The last frame at or before t (at a boundary between movements: the later movement's
  // first frame), and the fraction towards the next frame of the same movement.
  function locate(t) {
    var lo = 0, hi = F.length - 1;
    while (lo < hi) {
      var mid = (lo + hi + 1) >> 1;
      if (F[mid].t <= t + 1e-9) lo = mid; else hi = mid - 1;
    }
    var j = lo + 1;
    var s = 0;
    if (j < F.length && F[j].m === F[lo].m && F[j].t > F[lo].t) {
      s = Math.max(0, Math.min(1, (t - F[lo].t) / (F[j].t - F[lo].t)));
    }
    return { i: lo, j: s > 0 ? j : lo, s: s };
  }

  function apply() {
    var at = locate(view.t);
    var a = F[at.i], b = F[at.j], s = at.s;
    var near = s < 0.5 ? a : b;
    view.frame = s < 0.5 ? at.i : at.j;
    view.movement = a.m;
    var mv = D.movements[a.m];
    arms.forEach(function (arm, k) {
      var moving = mv.arm === arm.side;
      arm.material.color.set(moving ? COLOURS.moving : COLOURS.idle);
      arm.sphereMaterial.color.set(moving ? COLOURS.moving : COLOURS.idle);
      placeArm(arm, lerpArm(a.arms[k], b.arms[k], s));
      arm.spheres.forEach(function (m) { m.visible = show.spheres; });
    });
    // Objects: in a hand, else where the movement's scene has them, else hidden.
    objects.forEach(function (o) { o.body.visible = false; o.ellipsoid.visible = false;
      o.spheres.forEach(function (m) { m.visible = false; }); });
    mv.scene.forEach(function (pl) {
      var o = objects[pl.object];
      setPose(o.body, pl.pose); setPose(o.ellipsoid, pl.pose);
      o.body.visible = true; o.ellipsoid.visible = show.ellipsoids;
    });
    a.held.forEach(function (h, n) {
      var o = objects[h.object];
      var hb = b.held[n] && b.held[n].object === h.object ? b.held[n] : h;
      var pose = { c: lerp(h.pose.c, hb.pose.c, s), r: h.pose.r.map(function (v, i) { return lerp(v, hb.pose.r[i], s); }) };
      setPose(o.body, pose); setPose(o.ellipsoid, pose);
      o.body.visible = true; o.ellipsoid.visible = show.ellipsoids;
      h.spheres.forEach(function (p, i) {
        var q = lerp(p, hb.spheres[i], s);
        o.spheres[i].position.set(q[0], q[1], q[2]);
        o.spheres[i].visible = show.spheres;
      });
    });
    movs.forEach(function (m, k) {
      var current = k === a.m;
      m.paths.forEach(function (p) {
        p.visible = show.paths;
        p.material.opacity = current ? 1 : 0.3;
        p.material.transparent = !current;
      });
      m.ghosts.forEach(function (g) { g.visible = current && show.ghosts; });
      m.targets.forEach(function (g) { g.visible = current && show.targets; });
    });
    var c = near.clearance;
    clearLine.visible = !!c;
    clearEnds.forEach(function (e) { e.visible = !!c; });
    var el = $("clearance");
    if (c) {
      var col = clearanceColour(c.value);
      clearLine.geometry.attributes.position.setXYZ(0, c.a[0], c.a[1], c.a[2]);
      clearLine.geometry.attributes.position.setXYZ(1, c.b[0], c.b[1], c.b[2]);
      clearLine.geometry.attributes.position.needsUpdate = true;
      clearLine.geometry.computeBoundingSphere();
      clearLine.material.color.copy(col);
      clearEnds[0].position.set(c.a[0], c.a[1], c.a[2]);
      clearEnds[1].position.set(c.b[0], c.b[1], c.b[2]);
      clearEnds.forEach(function (e) { e.material.color.copy(col); });
      el.innerHTML = "";
      var sw = document.createElement("span");
      sw.className = "swatch";
      sw.style.background = "#" + col.getHexString();
      el.appendChild(sw);
      el.appendChild(document.createTextNode("min clearance " + c.value.toFixed(1) + " mm: " +
        c.sphere + " – " + c.obstacle + " (sample t = " + c.t.toFixed(3) + " s)"));
    } else {
      el.textContent = "min clearance: –";
    }
    $("time").value = String(view.t);
    $("clock").textContent = "t = " + view.t.toFixed(3) + " / " + D.duration.toFixed(3) + " s · movement " +
      mv.index + " · sample " + (view.frame - mv.first_frame) + " of " + (mv.frame_count - 1);
    var items = $("movements").children;
    for (var k = 0; k < items.length; k++) items[k].classList.toggle("current", k === a.m);
  }

  function redraw() {
    apply();
    renderer.render(scene, camera);
    publish();
  }

  // ---------------------------------------------------------------- state for tests
  function summary() {
    var counts = {};
    scene.traverse(function (o) {
      if (o.isMesh) counts[o.userData.kind] = (counts[o.userData.kind] || 0) + 1;
    });
    var names = [];
    scene.traverse(function (o) { if (o.isMesh && o.userData.kind === "object") names.push(o.userData.object); });
    camera.updateMatrixWorld();
    var rect = renderer.domElement.getBoundingClientRect();
    var f = F[view.frame], mv = D.movements[view.movement];
    var moving = mv.arm === "right" ? f.arms[0] : f.arms[1];
    var resources = (performance.getEntriesByType ? performance.getEntriesByType("resource") : [])
      .map(function (e) { return e.name; });
    return {
      ready: true,
      errors: window.__viewErrors || [],
      three: T.REVISION,
      schema: D.schema,
      duration: D.duration,
      frames: F.length,
      movements: D.movements.length,
      meshes: counts,
      object_meshes: names,
      time: view.t,
      frame: view.frame,
      frame_time: f.t,
      movement: mv.index,
      playing: view.playing,
      speed: view.speed,
      played: view.played,
      show: show,
      moving_arm: { arm: mv.arm, colour: COLOURS.moving, palm: moving.chain[7] },
      idle_colour: COLOURS.idle,
      clearance: f.clearance,
      camera: {
        projection: camera.projectionMatrix.elements.slice(),
        view: camera.matrixWorldInverse.elements.slice(),
        position: camera.position.toArray(),
      },
      canvas: { left: rect.left, top: rect.top, width: rect.width, height: rect.height,
        dpr: window.devicePixelRatio || 1 },
      resources: resources,
    };
  }
  function publish() {
    var s = summary();
    window.__viewReady = true;
    window.bimanualView.state = s;
    stateEl.textContent = JSON.stringify(s);
    if (logState) console.log("bimanual-view-state " + stateEl.textContent);
  }
  // #log=1: every state also goes to the console (headless runs read it from the browser's log).
  var logState = /(^#|&)log=1(&|$)/.test(location.hash);
  window.bimanualView = { data: D, scene: scene, camera: camera, renderer: renderer, state: null,
    setTime: function (t) { setTime(t); } };

  // ---------------------------------------------------------------- controls
  function setTime(t) {
    view.t = Math.max(0, Math.min(D.duration, t));
    redraw();
  }
  // One animation loop at a time: a loop ends when a newer one starts or playing stops.
  var loop = 0;
  function setPlaying(p) {
    view.playing = p && D.duration > 0;
    $("play").textContent = view.playing ? "Pause" : "Play";
    loop++;
    if (view.playing) {
      last = null;
      var mine = loop;
      requestAnimationFrame(function (now) { tick(now, mine); });
    }
    publish();
  }
  var last = null;
  function tick(now, mine) {
    if (!view.playing || mine !== loop) return;
    if (last !== null) {
      var dt = (now - last) / 1000;
      view.played += dt;
      var t = view.t + dt * view.speed;
      if (t > D.duration) t = 0; // loop
      view.t = t;
      redraw();
    }
    last = now;
    requestAnimationFrame(function (n) { tick(n, mine); });
  }
  function step(d) { // to the previous / next sample
    var at = locate(view.t);
    var i = d > 0 ? (at.s > 0 ? at.j : at.i + 1) : (at.s > 0 ? at.i : at.i - 1);
    i = Math.max(0, Math.min(F.length - 1, i));
    setTime(F[i].t);
  }
  function jump(k) {
    k = Math.max(0, Math.min(D.movements.length - 1, k));
    setTime(D.movements[k].t0);
  }

  $("title").textContent = D.scenario;
  $("subtitle").textContent = D.plan_file + " · solver " + D.solver + " · N_T = " + D.n_t + " · " +
    D.frames.length + " samples · " + D.duration.toFixed(2) + " s · three.js r" + T.REVISION;
  $("time").max = String(D.duration);
  $("time").addEventListener("input", function (e) { setTime(parseFloat(e.target.value)); });
  // Buttons give the focus back, so that space does not press them again.
  $("play").addEventListener("click", function (e) { e.currentTarget.blur(); setPlaying(!view.playing); });
  $("reset").addEventListener("click", function (e) { e.currentTarget.blur(); resetView(); });
  $("speed").addEventListener("change", function (e) { view.speed = parseFloat(e.target.value); publish(); });
  Object.keys(show).forEach(function (k) {
    $("show-" + k).addEventListener("change", function (e) { show[k] = e.target.checked; redraw(); });
  });
  var list = $("movements");
  D.movements.forEach(function (m, k) {
    var li = document.createElement("li");
    var b = document.createElement("button");
    b.type = "button";
    b.textContent = m.name;
    b.title = "jump to movement " + m.index;
    b.addEventListener("click", function (e) { e.currentTarget.blur(); jump(k); });
    li.appendChild(b);
    var info = document.createElement("div");
    info.className = "muted mono";
    info.textContent = m.arm + " · " + m.kind + " · " + m.duration.toFixed(2) + " s · " +
      m.problems.map(function (p) { return p.name + " " + p.objective.toFixed(4); }).join(", ") +
      (m.min_clearance ? " · min " + m.min_clearance.value.toFixed(1) + " mm" : "");
    li.appendChild(info);
    list.appendChild(li);
  });
  var legend = [["moving arm", COLOURS.moving], ["other arm", COLOURS.idle], ["bounce posture", COLOURS.ghost],
    ["target", COLOURS.target]].concat(D.objects.map(function (o) { return [o.name + " (" + o.shape + ")", o.colour]; }));
  legend.forEach(function (e) {
    var d = document.createElement("div");
    var sw = document.createElement("span");
    sw.className = "swatch";
    sw.style.background = e[1];
    d.appendChild(sw);
    d.appendChild(document.createTextNode(e[0]));
    $("legend").appendChild(d);
  });
  $("notes").textContent = D.shapes_from
    ? "Object shapes as declared in " + D.shapes_from + "; the planner sees each as its enclosing ellipsoid (toggle)."
    : "Objects drawn as their ellipsoids: plan.json records only the ellipsoid of each object " +
      "(bimanual view --scenario FILE draws the declared cylinders and boxes).";
  document.addEventListener("keydown", function (e) {
    if (e.target && e.target.tagName === "SELECT") return;
    var handled = true;
    if (e.key === " " || e.code === "Space") setPlaying(!view.playing);
    else if (e.key === "ArrowRight") step(1);
    else if (e.key === "ArrowLeft") step(-1);
    else if (e.key === "ArrowDown") jump(view.movement + 1);
    else if (e.key === "ArrowUp") jump(D.movements[view.movement].t0 < view.t - 1e-9 ? view.movement : view.movement - 1);
    else handled = false;
    if (handled) e.preventDefault();
  });
  controls.addEventListener("change", function () { if (!view.playing) { renderer.render(scene, camera); publish(); } });
  function resize() {
    var w = Math.max(1, viewport.clientWidth), h = Math.max(1, viewport.clientHeight);
    renderer.setSize(w, h);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
    redraw();
  }
  window.addEventListener("resize", resize);

  // #t=1.5 opens paused at that time, #m=3 at movement 3's start; else it plays from 0. Also
  // &speed=0.5, &spheres=0, &ellipsoids=1, &paths=0, &ghosts=0, &targets=0, &play=1.
  var hash = {};
  location.hash.replace(/^#/, "").split("&").forEach(function (kv) {
    var p = kv.split("=");
    if (p[0]) hash[decodeURIComponent(p[0])] = decodeURIComponent(p[1] || "");
  });
  Object.keys(show).forEach(function (k) {
    if (k in hash) { show[k] = hash[k] !== "0"; $("show-" + k).checked = show[k]; }
  });
  if (hash.speed) { view.speed = parseFloat(hash.speed) || 1; $("speed").value = String(view.speed); }
  camera.position.copy(home.position);
  controls.target.copy(home.target);
  controls.update();
  if ("t" in hash) view.t = Math.max(0, Math.min(D.duration, parseFloat(hash.t) || 0));
  else if ("m" in hash) view.t = D.movements[Math.max(1, Math.min(D.movements.length, parseInt(hash.m, 10) || 1)) - 1].t0;
  resize();
  setPlaying(hash.play === "1" || !("t" in hash || "m" in hash));
})();
