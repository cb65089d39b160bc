// scope replay: a small canvas-2D renderer for a recorded hexapod trace.
//
// Everything the page needs is inline: the data is the JSON block with id "scope-data" (written by
// `scope replay`, schema "scope-replay-1", see crates/scope/src/replay.rs), and this script draws it
// with a hand-written perspective projection and a painter's sort. No libraries, no network.
(function () {
  "use strict";

  const D = JSON.parse(document.getElementById("scope-data").textContent);
  const N = D.t_s.length;
  const LEGS = D.legs.length; // 6 for the Mantis, 4 for the quadruped
  const PTS_PER_LEG = D.pts_per_leg;
  // Legs removed by sim.damage (kind "missing") are not drawn.
  const MISSING = new Set(D.missing_legs || []); // each joint root to tip (Mantis: coxa, femur, tibia), then the foot centre
  const FOOT = PTS_PER_LEG - 1;
  const PTS_PER_FRAME = LEGS * PTS_PER_LEG * 3;

  const canvas = document.getElementById("scene");
  const ctx = canvas.getContext("2d");
  const el = (id) => document.getElementById(id);
  const ui = {
    play: el("play"), speed: el("speed"), scrub: el("scrub"), camera: el("camera"),
    trial: el("trial"), step: el("step"), time: el("time"), distance: el("distance"),
    trials: el("trials"), params: el("params").tBodies[0],
  };
  el("title").textContent = D.title;
  el("source").textContent = D.source;
  document.title = D.title;

  // ---- timeline: playback time of every frame (trial resets of t_s are bridged by one step) ----
  const diffs = [];
  for (let i = 1; i < N; i++) {
    const d = D.t_s[i] - D.t_s[i - 1];
    if (d > 0) diffs.push(d);
  }
  diffs.sort((a, b) => a - b);
  const nominalDt = diffs.length ? diffs[diffs.length >> 1] : 0.032;
  const timeline = new Float64Array(Math.max(N, 1));
  for (let i = 1; i < N; i++) {
    const d = D.t_s[i] - D.t_s[i - 1];
    timeline[i] = timeline[i - 1] + (d > 0 && d < 10 * nominalDt ? d : nominalDt);
  }
  const trialOf = new Int32Array(Math.max(N, 1));
  D.trials.forEach((tr, k) => { for (let i = tr.start; i < tr.end; i++) trialOf[i] = k; });

  // ---- small vector helpers (arrays of 3 numbers) ----
  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const norm = (a) => { const l = Math.hypot(a[0], a[1], a[2]) || 1; return [a[0] / l, a[1] / l, a[2] / l]; };
  // Rotates v by the unit quaternion q = (w, x, y, z): v' = v + 2w (u x v) + 2 u x (u x v).
  function rotate(q, v) {
    const u = [q[1], q[2], q[3]];
    const t = cross(u, v);
    const t2 = cross(u, t);
    return [v[0] + 2 * (q[0] * t[0] + t2[0]), v[1] + 2 * (q[0] * t[1] + t2[1]), v[2] + 2 * (q[0] * t[2] + t2[2])];
  }
  const bodyPos = (i) => [D.body[3 * i], D.body[3 * i + 1], D.body[3 * i + 2]];
  const bodyQuat = (i) => [D.quat[4 * i], D.quat[4 * i + 1], D.quat[4 * i + 2], D.quat[4 * i + 3]];
  const point = (i, leg, p) => {
    const o = i * PTS_PER_FRAME + (leg * PTS_PER_LEG + p) * 3;
    return [D.points[o], D.points[o + 1], D.points[o + 2]];
  };
  // Heading of the body's +x axis in the ground plane.
  function yaw(q) {
    return Math.atan2(2 * (q[0] * q[3] + q[1] * q[2]), 1 - 2 * (q[2] * q[2] + q[3] * q[3]));
  }

  // ---- camera ----
  const cam = { az: -2.2, el: 0.42, dist: 9.5, fovY: 0.9, near: 0.1 };
  let view = null; // { eye, r, u, f, F, cx, cy } for the frame being drawn

  function setupView(frame, wallS) {
    const mode = ui.camera.value;
    const q = bodyQuat(frame);
    let target = bodyPos(frame);
    let az = cam.az;
    let dist = cam.dist;
    if (mode === "chase") az = yaw(q) + Math.PI + (cam.az + 2.2);
    if (mode === "orbit") az = cam.az + 0.25 * wallS;
    if (mode === "fixed") {
      const s = D.trials[trialOf[frame]].start;
      target = bodyPos(s);
      dist = cam.dist * 1.6;
    }
    target = [target[0], target[1], 0.5 * target[2]];
    const ce = Math.cos(cam.el);
    const eye = [target[0] + dist * ce * Math.cos(az), target[1] + dist * ce * Math.sin(az), target[2] + dist * Math.sin(cam.el)];
    const f = norm(sub(target, eye));
    const r = norm(cross(f, [0, 0, 1]));
    const u = cross(r, f);
    const w = canvas.width, h = canvas.height;
    view = { eye, r, u, f, F: h / (2 * Math.tan(cam.fovY / 2)), cx: w / 2, cy: h / 2, target };
  }
  // World point -> camera coordinates [right, up, depth].
  function toCam(p) {
    const d = sub(p, view.eye);
    return [dot(d, view.r), dot(d, view.u), dot(d, view.f)];
  }
  const screen = (c) => [view.cx + (view.F * c[0]) / c[2], view.cy - (view.F * c[1]) / c[2]];
  // Projects a world point; null when behind the near plane.
  function project(p) {
    const c = toCam(p);
    return c[2] < cam.near ? null : [...screen(c), c[2]];
  }
  // A world segment clipped to the near plane, as two screen points, or null.
  function clipSegment(a, b) {
    let ca = toCam(a), cb = toCam(b);
    if (ca[2] < cam.near && cb[2] < cam.near) return null;
    if (ca[2] < cam.near || cb[2] < cam.near) {
      const s = (cam.near - ca[2]) / (cb[2] - ca[2]);
      const m = [ca[0] + s * (cb[0] - ca[0]), ca[1] + s * (cb[1] - ca[1]), cam.near];
      if (ca[2] < cam.near) ca = m; else cb = m;
    }
    return [screen(ca), screen(cb), 0.5 * (ca[2] + cb[2])];
  }
  function strokeSegment(a, b, style, widthPx) {
    const s = clipSegment(a, b);
    if (!s) return;
    ctx.strokeStyle = style;
    ctx.lineWidth = widthPx;
    ctx.beginPath();
    ctx.moveTo(s[0][0], s[0][1]);
    ctx.lineTo(s[1][0], s[1][1]);
    ctx.stroke();
  }
  function strokePath(points, style, widthPx, dash) {
    ctx.strokeStyle = style;
    ctx.lineWidth = widthPx;
    ctx.setLineDash(dash || []);
    ctx.beginPath();
    for (let k = 1; k < points.length; k++) {
      const s = clipSegment(points[k - 1], points[k]);
      if (!s) continue;
      ctx.moveTo(s[0][0], s[0][1]);
      ctx.lineTo(s[1][0], s[1][1]);
    }
    ctx.stroke();
    ctx.setLineDash([]);
  }

  // ---- colours ----
  const LEG_COLOUR = (leg) => (D.legs[leg][0] === "R" ? [47, 109, 181] : [217, 120, 38]);
  const rgb = (c, k) => `rgb(${Math.round(c[0] * k)},${Math.round(c[1] * k)},${Math.round(c[2] * k)})`;
  const LIGHT = norm([0.35, 0.5, 0.8]);

  // ---- the ground: flat (z = 0) or the terrain grid embedded by `scope replay` ----
  const T = D.terrain || null;
  // Ground height at (x, y): bilinear in the terrain grid (clamped at its edges), else 0.
  function groundZ(x, y) {
    if (!T) return 0;
    const fx = Math.max(0, Math.min(T.nx - 1.000001, (x - T.x0) / T.dx));
    const fy = Math.max(0, Math.min(T.ny - 1.000001, (y - T.y0) / T.dx));
    const i = Math.floor(fx), j = Math.floor(fy), a = fx - i, b = fy - j;
    const z = (ii, jj) => T.z[jj * T.nx + ii];
    return (1 - a) * (1 - b) * z(i, j) + a * (1 - b) * z(i + 1, j) + (1 - a) * b * z(i, j + 1) + a * b * z(i + 1, j + 1);
  }
  const onGround = (x, y, lift) => [x, y, groundZ(x, y) + lift];

  // ---- drawing ----
  function drawTerrain() {
    const t = view.target;
    const R = 14;
    // Lines every metre (or every grid step if coarser), following the surface in 0.25 m pieces.
    const step = Math.max(1, T.dx);
    const piece = Math.max(0.25, T.dx);
    const gx = Math.round(t[0]), gy = Math.round(t[1]);
    ctx.lineCap = "butt";
    for (let k = -R; k <= R; k += step) {
      const major = Math.round(gx + k) % 5 === 0;
      const style = major ? "rgba(90,104,122,0.55)" : "rgba(120,134,152,0.3)";
      const ptsX = [], ptsY = [];
      for (let u = -R; u <= R; u += piece) {
        ptsX.push(onGround(gx + k, gy + u, 0));
        ptsY.push(onGround(gx + u, gy + k, 0));
      }
      strokePath(ptsX, style, major ? 1.4 : 1);
      const majorY = Math.round(gy + k) % 5 === 0;
      strokePath(ptsY, majorY ? "rgba(90,104,122,0.55)" : "rgba(120,134,152,0.3)", majorY ? 1.4 : 1);
    }
  }

  function drawGround() {
    if (T) { drawTerrain(); return; }
    const t = view.target;
    const R = 14;
    const gx = Math.round(t[0]), gy = Math.round(t[1]);
    ctx.lineCap = "butt";
    for (let k = -R; k <= R; k++) {
      const major = (gx + k) % 5 === 0;
      const style = major ? "rgba(90,104,122,0.55)" : "rgba(120,134,152,0.3)";
      strokeSegment([gx + k, gy - R, 0], [gx + k, gy + R, 0], style, major ? 1.4 : 1);
      const majorY = (gy + k) % 5 === 0;
      const styleY = majorY ? "rgba(90,104,122,0.55)" : "rgba(120,134,152,0.3)";
      strokeSegment([gx - R, gy + k, 0], [gx + R, gy + k, 0], styleY, majorY ? 1.4 : 1);
    }
  }

  function bodyCorners(frame) {
    const [L, W, H] = D.body_size_m;
    const p = bodyPos(frame), q = bodyQuat(frame);
    const corners = [];
    for (const sx of [-1, 1]) for (const sy of [-1, 1]) for (const sz of [-1, 1]) {
      const v = rotate(q, [sx * L / 2, sy * W / 2, sz * H / 2]);
      corners.push([p[0] + v[0], p[1] + v[1], p[2] + v[2]]);
    }
    return corners; // index = 4*(sx>0) + 2*(sy>0) + (sz>0)
  }
  const FACES = [ // corner indices, outward normal in the body frame
    { c: [0, 2, 3, 1], n: [-1, 0, 0] }, { c: [4, 5, 7, 6], n: [1, 0, 0] },
    { c: [0, 1, 5, 4], n: [0, -1, 0] }, { c: [2, 6, 7, 3], n: [0, 1, 0] },
    { c: [0, 4, 6, 2], n: [0, 0, -1] }, { c: [1, 3, 7, 5], n: [0, 0, 1] },
  ];

  function drawShadows(frame, corners) {
    ctx.fillStyle = "rgba(40,48,60,0.16)";
    const flat = (p) => onGround(p[0], p[1], 0.002);
    const bottom = [0, 4, 6, 2].map((k) => project(flat(corners[k])));
    if (bottom.every(Boolean)) {
      ctx.beginPath();
      bottom.forEach((s, k) => (k ? ctx.lineTo(s[0], s[1]) : ctx.moveTo(s[0], s[1])));
      ctx.closePath();
      ctx.fill();
    }
    ctx.lineCap = "round";
    for (let leg = 0; leg < LEGS; leg++) {
      if (MISSING.has(leg)) continue;
      for (let p = 0; p < PTS_PER_LEG - 1; p++) {
        const a = flat(point(frame, leg, p)), b = flat(point(frame, leg, p + 1));
        const s = clipSegment(a, b);
        if (s) strokeSegment(a, b, "rgba(40,48,60,0.14)", Math.max(1, (view.F * 0.15) / s[2]));
      }
    }
  }

  function drawTrails(frame) {
    const k = trialOf[frame];
    for (let j = 0; j <= k; j++) {
      const tr = D.trials[j];
      const end = j === k ? frame + 1 : tr.end;
      const pts = [];
      const stride = j === k ? 1 : 3;
      for (let i = tr.start; i < end; i += stride) pts.push(onGround(D.body[3 * i], D.body[3 * i + 1], 0.004));
      pts.push(onGround(D.body[3 * (end - 1)], D.body[3 * (end - 1) + 1], 0.004));
      ctx.lineCap = "round";
      ctx.lineJoin = "round";
      if (j === k) strokePath(pts, "rgba(200,40,90,0.85)", 3);
      else strokePath(pts, "rgba(110,120,135,0.55)", 1.5);
    }
    // The fitness is the straight ground-plane distance from the trial's start: show it.
    const s = bodyPos(D.trials[k].start), c = bodyPos(frame);
    strokePath([onGround(s[0], s[1], 0.006), onGround(c[0], c[1], 0.006)], "rgba(200,40,90,0.6)", 1.5, [6, 5]);
    const m = project(onGround(s[0], s[1], 0.006));
    if (m) {
      ctx.fillStyle = "rgba(200,40,90,0.9)";
      ctx.beginPath();
      ctx.arc(m[0], m[1], 4, 0, 2 * Math.PI);
      ctx.fill();
    }
  }

  function drawRobot(frame, corners) {
    const prims = []; // { depth, draw } sorted far to near (painter's algorithm)
    const q = bodyQuat(frame), p = bodyPos(frame);
    for (const face of FACES) {
      const nW = rotate(q, face.n);
      const pts = face.c.map((k) => corners[k]);
      const centre = pts.reduce((a, b) => [a[0] + b[0] / 4, a[1] + b[1] / 4, a[2] + b[2] / 4], [0, 0, 0]);
      if (dot(nW, sub(view.eye, centre)) <= 0) continue; // back face
      const scr = pts.map(project);
      if (!scr.every(Boolean)) continue;
      const shade = 0.55 + 0.45 * Math.max(0, dot(nW, LIGHT));
      const top = face.n[2] > 0;
      prims.push({
        depth: toCam(centre)[2] + (top ? 0 : 0.01),
        draw: () => {
          ctx.fillStyle = rgb(top ? [150, 160, 176] : [112, 122, 138], shade);
          ctx.strokeStyle = "rgba(30,36,46,0.8)";
          ctx.lineWidth = 1;
          ctx.beginPath();
          scr.forEach((s, k) => (k ? ctx.lineTo(s[0], s[1]) : ctx.moveTo(s[0], s[1])));
          ctx.closePath();
          ctx.fill();
          ctx.stroke();
          if (top) drawHeadingArrow(q, p);
        },
      });
    }
    const [, W] = D.body_size_m;
    for (let leg = 0; leg < LEGS; leg++) {
      if (MISSING.has(leg)) continue;
      const colour = LEG_COLOUR(leg);
      const hip = point(frame, leg, 0);
      // Mount: from the body's side to the coxa joint (the middle legs sit 0.2 m outside the box).
      const local = rotate([q[0], -q[1], -q[2], -q[3]], sub(hip, p));
      local[1] = Math.max(-W / 2, Math.min(W / 2, local[1]));
      const mountL = rotate(q, local);
      const chain = [[p[0] + mountL[0], p[1] + mountL[1], p[2] + mountL[2]]];
      for (let j = 0; j < PTS_PER_LEG; j++) chain.push(point(frame, leg, j));
      // Segment widths (m) and shades: the Mantis's mount, coxa, femur, tibia; longer legs
      // repeat the last.
      const W_SEG = [0.1, 0.1, 0.2, 0.12], S_SEG = [0.7, 0.8, 1.0, 0.9];
      const widths = chain.map((_, s) => W_SEG[Math.min(s, W_SEG.length - 1)]);
      const shades = chain.map((_, s) => S_SEG[Math.min(s, S_SEG.length - 1)]);
      for (let s = 0; s < chain.length - 1; s++) {
        const seg = clipSegment(chain[s], chain[s + 1]);
        if (!seg) continue;
        const widthPx = Math.max(1.5, (view.F * widths[s]) / seg[2]);
        prims.push({
          depth: seg[2],
          draw: () => {
            ctx.lineCap = "round";
            ctx.strokeStyle = "rgba(20,26,36,0.9)";
            ctx.lineWidth = widthPx + 2;
            ctx.beginPath(); ctx.moveTo(seg[0][0], seg[0][1]); ctx.lineTo(seg[1][0], seg[1][1]); ctx.stroke();
            ctx.strokeStyle = rgb(colour, shades[s]);
            ctx.lineWidth = widthPx;
            ctx.beginPath(); ctx.moveTo(seg[0][0], seg[0][1]); ctx.lineTo(seg[1][0], seg[1][1]); ctx.stroke();
          },
        });
      }
      for (let j = 1; j < FOOT; j++) { // the joints after the first (Mantis: knee and ankle)
        const s = project(point(frame, leg, j));
        if (!s) continue;
        const rPx = Math.max(1.5, (view.F * 0.09) / s[2]);
        prims.push({ depth: s[2] - 0.05, draw: () => disc(s, rPx, "#2b3340", null) });
      }
      const foot = point(frame, leg, FOOT);
      const fs = project(foot);
      if (fs) {
        const contact = (D.contact[frame] >> leg) & 1;
        const rPx = Math.max(2, (view.F * D.foot_radius_m) / fs[2]);
        prims.push({ depth: fs[2] - 0.1, draw: () => disc(fs, rPx, contact ? "#22a34a" : "#f4f6f8", "#1d2430") });
      }
    }
    prims.sort((a, b) => b.depth - a.depth);
    for (const prim of prims) prim.draw();
  }

  function disc(s, rPx, fill, stroke) {
    ctx.beginPath();
    ctx.arc(s[0], s[1], rPx, 0, 2 * Math.PI);
    ctx.fillStyle = fill;
    ctx.fill();
    if (stroke) { ctx.lineWidth = 1.5; ctx.strokeStyle = stroke; ctx.stroke(); }
  }

  function drawHeadingArrow(q, p) {
    const [L, , H] = D.body_size_m;
    const pts = [[0.95 * L / 2, 0, H / 2], [0.55 * L / 2, 0.22, H / 2], [0.55 * L / 2, -0.22, H / 2]]
      .map((v) => { const w = rotate(q, v); return project([p[0] + w[0], p[1] + w[1], p[2] + w[2] + 0.002]); });
    if (!pts.every(Boolean)) return;
    ctx.fillStyle = "rgba(200,40,90,0.9)";
    ctx.beginPath();
    pts.forEach((s, k) => (k ? ctx.lineTo(s[0], s[1]) : ctx.moveTo(s[0], s[1])));
    ctx.closePath();
    ctx.fill();
  }

  // Rings on the ground under the feet in contact, drawn before (under) the robot: twice the
  // foot's radius (the Mantis's: 0.3 m).
  const RING = 2 * D.foot_radius_m;
  function drawContactMarks(frame) {
    for (let leg = 0; leg < LEGS; leg++) {
      if (MISSING.has(leg) || !((D.contact[frame] >> leg) & 1)) continue;
      const foot = point(frame, leg, FOOT);
      const ring = [];
      for (let k = 0; k <= 16; k++) {
        const a = (k / 16) * 2 * Math.PI;
        const x = foot[0] + RING * Math.cos(a), y = foot[1] + RING * Math.sin(a);
        ring.push(onGround(x, y, 0.003));
      }
      strokePath(ring, "rgba(34,163,74,0.85)", 2);
    }
  }

  // Pushes (sim.push): the frames a push acts in, drawn as a violet arrow into the torso along
  // the push's direction, with its size. A kick lasts one frame, so it is shown for 0.5 s.
  const PUSH_AT = new Map();
  for (const m of D.pushes || []) {
    const kick = m.kick_m_s[0] !== 0 || m.kick_m_s[1] !== 0;
    const v = kick ? m.kick_m_s : m.force_n;
    const label = kick ? `kick ${Math.hypot(v[0], v[1]).toFixed(2)} m/s` : `push ${Math.hypot(v[0], v[1]).toFixed(0)} N`;
    const frames = kick ? Math.max(1, Math.round(0.5 / nominalDt)) : 1;
    for (let k = 0; k < frames && m.frame + k < N; k++) {
      if (k > 0 && trialOf[m.frame + k] !== trialOf[m.frame]) break;
      PUSH_AT.set(m.frame + k, { v, label });
    }
  }
  function drawPush(frame) {
    const push = PUSH_AT.get(frame);
    if (!push) return;
    const p = bodyPos(frame);
    const len = Math.hypot(push.v[0], push.v[1]);
    const u = [push.v[0] / len, push.v[1] / len];
    // Just above the torso's top, ending at its edge, 1.5 m long, so it shows from any camera.
    const r = 0.55 * D.body_size_m[0], L = 1.5, z = p[2] + D.body_size_m[2] / 2 + 0.15;
    const at = (d, side) => project([p[0] - u[0] * d - u[1] * side, p[1] - u[1] * d + u[0] * side, z]);
    const tip = at(r, 0), tail = at(r + L, 0), w1 = at(r + 0.35, 0.2), w2 = at(r + 0.35, -0.2);
    if (!tip || !tail || !w1 || !w2) return;
    const colour = "rgba(111,66,193,0.95)"; // violet: unlike the legs, the trail and the heading
    ctx.lineCap = "round";
    ctx.strokeStyle = "rgba(255,255,255,0.9)";
    ctx.lineWidth = 9;
    ctx.beginPath(); ctx.moveTo(tail[0], tail[1]); ctx.lineTo(tip[0], tip[1]); ctx.stroke();
    ctx.strokeStyle = colour;
    ctx.lineWidth = 5;
    ctx.beginPath(); ctx.moveTo(tail[0], tail[1]); ctx.lineTo(tip[0], tip[1]); ctx.stroke();
    ctx.fillStyle = colour;
    ctx.beginPath(); ctx.moveTo(tip[0], tip[1]); ctx.lineTo(w1[0], w1[1]); ctx.lineTo(w2[0], w2[1]); ctx.closePath(); ctx.fill();
    ctx.font = "bold 14px system-ui, sans-serif";
    const w = ctx.measureText(push.label).width;
    ctx.fillStyle = "rgba(255,255,255,0.9)";
    ctx.fillRect(tail[0] + 6, tail[1] - 22, w + 8, 20);
    ctx.fillStyle = colour;
    ctx.fillText(push.label, tail[0] + 10, tail[1] - 7);
  }

  function render(wallS) {
    const w = canvas.width, h = canvas.height;
    ctx.fillStyle = "#e6ebf1"; // flat: cheap to draw and keeps screenshots small
    ctx.fillRect(0, 0, w, h);
    if (N === 0) {
      ctx.fillStyle = "#1d2430";
      ctx.font = "16px system-ui, sans-serif";
      ctx.fillText("The trace is empty.", 20, 30);
      return;
    }
    setupView(frame, wallS);
    drawGround();
    const corners = bodyCorners(frame);
    drawShadows(frame, corners);
    drawTrails(frame);
    drawContactMarks(frame);
    drawRobot(frame, corners);
    drawPush(frame);
  }

  // ---- panel ----
  let shownFrame = -1, shownParams = -1;
  const fmt = (x, d) => (Math.abs(x) < 0.5 * Math.pow(10, -d) ? 0 : x).toFixed(d);
  function paramsIndex(frame) {
    let lo = 0, hi = D.params.length - 1, ans = -1;
    while (lo <= hi) {
      const mid = (lo + hi) >> 1;
      if (D.params[mid].frame <= frame) { ans = mid; lo = mid + 1; } else hi = mid - 1;
    }
    return ans;
  }
  function buildParamTable() {
    for (let m = 0; m < D.motors.length; m++) {
      const tr = document.createElement("tr");
      const name = document.createElement("td");
      name.textContent = D.motors[m];
      tr.appendChild(name);
      for (let k = 0; k < 3; k++) tr.appendChild(document.createElement("td"));
      ui.params.appendChild(tr);
    }
    D.trials.forEach((tr, k) => {
      const span = document.createElement("span");
      span.textContent = tr.fault ? `trial ${tr.trial}: fault, 0 m` : `trial ${tr.trial}: ${tr.distance_m.toFixed(3)} m`;
      span.title = tr.fault ? `ended in a fault: ${tr.fault} (click to jump)` : "jump to the start of this trial";
      span.style.cursor = "pointer";
      span.addEventListener("click", () => { pause(); seek(tr.start); });
      span.dataset.index = String(k);
      ui.trials.appendChild(span);
    });
  }
  function updatePanel() {
    if (N === 0 || shownFrame === frame) return;
    shownFrame = frame;
    const k = trialOf[frame];
    const tr = D.trials[k];
    ui.trial.textContent = `${tr.trial} (${k + 1} of ${D.trials.length})`;
    ui.step.textContent = `${D.step[frame]} (${frame - tr.start + 1} of ${tr.end - tr.start} in trial)`;
    ui.time.textContent = `${D.t_s[frame].toFixed(3)} s`;
    const d = D.distance_m[frame];
    ui.distance.textContent = `${d.toFixed(3)} m`;
    ui.distance.dataset.distanceM = String(d);
    ui.distance.dataset.trial = String(tr.trial);
    ui.distance.dataset.trialEnd = frame === tr.end - 1 ? "1" : "0";
    for (const span of ui.trials.children) span.className = span.dataset.index === String(k) ? "current" : "";
    const pi = paramsIndex(frame);
    if (pi !== shownParams) {
      const cur = pi >= 0 ? D.params[pi].p : null;
      const prev = pi > 0 ? D.params[pi - 1].p : null;
      for (let m = 0; m < D.motors.length; m++) {
        const cells = ui.params.rows[m].cells;
        for (let c = 0; c < 3; c++) {
          const v = cur ? cur[3 * m + c] : NaN;
          cells[c + 1].textContent = cur ? fmt(v, 3) : "-";
          cells[c + 1].className = prev && prev[3 * m + c] !== v ? "changed" : "";
        }
      }
      shownParams = pi;
    }
    ui.scrub.value = String(frame);
  }

  // ---- playback ----
  let frame = 0, playing = N > 1, playT = 0, lastWall = null;
  const wallStart = performance.now();
  function seek(i) {
    frame = Math.max(0, Math.min(N - 1, i | 0));
    playT = timeline[frame];
    draw();
  }
  function pause() { playing = false; ui.play.textContent = "Play"; }
  function play() {
    if (frame >= N - 1) seek(0);
    playing = true; lastWall = null; ui.play.textContent = "Pause";
  }
  function draw() {
    render((performance.now() - wallStart) / 1000);
    updatePanel();
  }
  function tick(now) {
    if (playing && N > 1) {
      if (lastWall !== null) {
        playT += ((now - lastWall) / 1000) * Number(ui.speed.value);
        while (frame < N - 1 && timeline[frame + 1] <= playT) frame++;
        if (frame >= N - 1) pause();
      }
      lastWall = now;
      draw();
    } else if (ui.camera.value === "orbit") {
      draw();
    }
    requestAnimationFrame(tick);
  }

  function resize() {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(canvas.clientWidth * dpr));
    const h = Math.max(1, Math.round(canvas.clientHeight * dpr));
    if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
    draw();
  }

  // ---- input ----
  ui.scrub.max = String(Math.max(0, N - 1));
  ui.scrub.addEventListener("input", () => { pause(); seek(Number(ui.scrub.value)); });
  ui.play.addEventListener("click", () => (playing ? pause() : play()));
  ui.camera.addEventListener("change", draw);
  let drag = null;
  canvas.addEventListener("pointerdown", (e) => { drag = [e.clientX, e.clientY]; canvas.setPointerCapture(e.pointerId); });
  canvas.addEventListener("pointerup", () => { drag = null; });
  canvas.addEventListener("pointermove", (e) => {
    if (!drag) return;
    cam.az -= (e.clientX - drag[0]) * 0.008;
    cam.el = Math.max(0.05, Math.min(1.5, cam.el + (e.clientY - drag[1]) * 0.006));
    drag = [e.clientX, e.clientY];
    draw();
  });
  canvas.addEventListener("wheel", (e) => {
    e.preventDefault();
    cam.dist = Math.max(3, Math.min(80, cam.dist * Math.exp(e.deltaY * 0.001)));
    draw();
  }, { passive: false });
  window.addEventListener("keydown", (e) => {
    // Form controls handle their own keys (the scrubber steps with the arrows itself).
    if (e.target instanceof HTMLSelectElement || e.target instanceof HTMLInputElement) return;
    if (e.key === " ") { e.preventDefault(); playing ? pause() : play(); }
    else if (e.key === "ArrowRight") { pause(); seek(frame + (e.shiftKey ? 10 : 1)); }
    else if (e.key === "ArrowLeft") { pause(); seek(frame - (e.shiftKey ? 10 : 1)); }
    else if (e.key === "Home") { pause(); seek(0); }
    else if (e.key === "End") { pause(); seek(N - 1); }
  });
  window.addEventListener("resize", resize);

  buildParamTable();
  if (!playing) ui.play.textContent = "Play";
  resize();
  requestAnimationFrame(tick);
  // For scripted use (tests, the console): the frame count, seek and the current frame.
  window.scopeReplay = { frames: N, seek: (i) => { pause(); seek(i); }, frame: () => frame, pause };
})();
