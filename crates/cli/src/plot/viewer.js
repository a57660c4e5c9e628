// The interactive robot viewer of `tt ik query --html` and `tt plan query --html`: plain
// JavaScript on a 2-D canvas (no library, no network), a perspective camera orbiting the
// scene. The page embeds its data as JSON (`<script id="tt-data">`, schema in viewer.rs).
// `render` and the geometry helpers are pure (they only call the canvas context they are
// given), so that the tests can run them under Node with a recording context.
(function (g) {
  'use strict';

  const PALETTE = ['#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd',
    '#8c564b', '#e377c2', '#7f7f7f', '#bcbd22', '#17becf'];

  function add(a, b) { return [a[0] + b[0], a[1] + b[1], a[2] + b[2]]; }
  function sub(a, b) { return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]; }
  function scale(a, s) { return [a[0] * s, a[1] * s, a[2] * s]; }
  function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  function cross(a, b) {
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  }

  // Rotate v by the unit quaternion q = [w, x, y, z].
  function quatRot(q, v) {
    const w = q[0], u = [q[1], q[2], q[3]];
    const t = scale(cross(u, v), 2);
    return add(add(v, scale(t, w)), cross(u, t));
  }

  // The 8 corners of a box shape {center, size, quaternion}, corner i having bit k set for
  // the + side of axis k.
  function boxCorners(s) {
    const q = s.quaternion || [1, 0, 0, 0];
    const out = [];
    for (let i = 0; i < 8; i++) {
      const local = [0, 1, 2].map((k) => ((i >> k) & 1 ? 0.5 : -0.5) * s.size[k]);
      out.push(add(s.center, quatRot(q, local)));
    }
    return out;
  }
  const BOX_EDGES = [[0, 1], [2, 3], [4, 5], [6, 7], [0, 2], [1, 3], [4, 6], [5, 7],
    [0, 4], [1, 5], [2, 6], [3, 7]];

  // Every point of the data, for the camera's framing.
  function points(data) {
    const pts = [];
    for (const s of data.scene.shapes) {
      if (s.kind === 'box') pts.push(...boxCorners(s));
      else if (s.kind === 'sphere') pts.push(s.center);
      else if (s.kind === 'capsule') pts.push(s.a, s.b);
    }
    for (const p of data.poses) pts.push(...p.points);
    for (const p of data.motion || []) pts.push(...p.points);
    pts.push(...data.targets);
    return pts;
  }

  // Centre and radius of the data's bounding box.
  function bounds(data) {
    const pts = points(data);
    if (pts.length === 0) return { center: [0, 0, 0], radius: 1 };
    const lo = pts[0].slice(), hi = pts[0].slice();
    for (const p of pts) {
      for (let k = 0; k < 3; k++) { lo[k] = Math.min(lo[k], p[k]); hi[k] = Math.max(hi[k], p[k]); }
    }
    const center = scale(add(lo, hi), 0.5);
    const radius = Math.max(0.5 * Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]), 1e-3);
    return { center, radius };
  }

  // A perspective camera orbiting `center` at azimuth `yaw` and elevation `pitch` (radians;
  // z up), `zoom` times closer than the distance that frames the whole data. Returns
  // project(p) -> [screen x, screen y, depth, pixels per metre at p].
  function camera(view, bnd, w, h) {
    const fov = 40 * Math.PI / 180;
    const dist = bnd.radius / Math.sin(fov / 2) * 1.05 / view.zoom;
    const cp = Math.cos(view.pitch), sp = Math.sin(view.pitch);
    const cy = Math.cos(view.yaw), sy = Math.sin(view.yaw);
    const eye = add(bnd.center, scale([cp * cy, cp * sy, sp], dist));
    const f = scale([cp * cy, cp * sy, sp], -1);
    const r = [-sy, cy, 0];
    const u = cross(r, f);
    const focal = 0.5 * Math.min(w, h) / Math.tan(fov / 2);
    return function project(p) {
      const rel = sub(p, eye);
      const z = Math.max(dot(rel, f), 1e-6);
      const s = focal / z;
      return [w / 2 + dot(rel, r) * s, h / 2 - dot(rel, u) * s, z, s];
    };
  }

  // Draw the scene, the targets and the selected poses on `ctx` (w x h pixels): far things
  // first. `view`: {yaw, pitch, zoom, pose (-1: all), time (motion index), spheres}.
  // Returns the number of primitives drawn.
  function render(ctx, data, view, w, h) {
    const project = camera(view, bounds(data), w, h);
    const items = [];
    const line = (a, b, color, width) => {
      const pa = project(a), pb = project(b);
      items.push({ z: 0.5 * (pa[2] + pb[2]), kind: 'line', pa, pb, color, width });
    };
    const disc = (c, radius, fill, stroke) => {
      const pc = project(c);
      items.push({ z: pc[2], kind: 'disc', pc, r: radius * pc[3], fill, stroke });
    };
    for (const s of data.scene.shapes) {
      if (s.kind === 'box') {
        const c = boxCorners(s);
        for (const [i, j] of BOX_EDGES) line(c[i], c[j], '#444', 1);
      } else if (s.kind === 'sphere') {
        disc(s.center, s.radius, 'rgba(120,120,120,0.25)', '#444');
      } else if (s.kind === 'capsule') {
        disc(s.a, s.radius, 'rgba(120,120,120,0.25)', '#444');
        disc(s.b, s.radius, 'rgba(120,120,120,0.25)', '#444');
        line(s.a, s.b, 'rgba(90,90,90,0.6)', 2);
      }
    }
    const drawPose = (pose, color, width, withSpheres) => {
      for (let k = 0; k + 1 < pose.points.length; k++) {
        line(pose.points[k], pose.points[k + 1], color, width);
      }
      if (withSpheres) {
        for (const sp of pose.spheres) {
          disc([sp[0], sp[1], sp[2]], sp[3], 'rgba(120,160,220,0.18)', 'rgba(70,110,190,0.6)');
        }
      }
    };
    const motion = data.motion || [];
    if (motion.length > 0) {
      const tip = motion.map((p) => p.points[p.points.length - 1]);
      for (let k = 0; k + 1 < tip.length; k++) line(tip[k], tip[k + 1], '#bbb', 1);
      const t = Math.min(Math.max(view.time | 0, 0), motion.length - 1);
      drawPose(motion[t], PALETTE[0], 3, view.spheres);
      data.poses.forEach((p) => drawPose(p, 'rgba(150,150,150,0.7)', 1.5, false));
    } else {
      data.poses.forEach((p, i) => {
        if (view.pose < 0 || view.pose === i) {
          drawPose(p, PALETTE[i % PALETTE.length], view.pose === i || i === 0 ? 3 : 2,
            view.spheres && (view.pose === i || (view.pose < 0 && i === 0)));
        }
      });
    }
    for (const t of data.targets) {
      const pt = project(t);
      items.push({ z: pt[2], kind: 'target', pc: pt });
    }
    items.sort((a, b) => b.z - a.z);
    ctx.clearRect(0, 0, w, h);
    for (const it of items) {
      if (it.kind === 'line') {
        ctx.strokeStyle = it.color;
        ctx.lineWidth = it.width;
        ctx.beginPath();
        ctx.moveTo(it.pa[0], it.pa[1]);
        ctx.lineTo(it.pb[0], it.pb[1]);
        ctx.stroke();
      } else if (it.kind === 'disc') {
        ctx.beginPath();
        ctx.arc(it.pc[0], it.pc[1], Math.max(it.r, 0.5), 0, 2 * Math.PI);
        ctx.fillStyle = it.fill;
        ctx.fill();
        ctx.strokeStyle = it.stroke;
        ctx.lineWidth = 1;
        ctx.stroke();
      } else {
        ctx.strokeStyle = '#dc1e1e';
        ctx.lineWidth = 2;
        ctx.beginPath();
        ctx.moveTo(it.pc[0] - 7, it.pc[1]);
        ctx.lineTo(it.pc[0] + 7, it.pc[1]);
        ctx.moveTo(it.pc[0], it.pc[1] - 7);
        ctx.lineTo(it.pc[0], it.pc[1] + 7);
        ctx.stroke();
      }
    }
    return items.length;
  }

  g.ttViewer = { render, bounds, boxCorners, quatRot, camera };
  if (typeof document === 'undefined') return;

  // The page: a canvas filling the window, a bar of controls, mouse orbit and zoom. Its
  // state for tests and scripts: body[data-error] holds an uncaught error's message,
  // canvas[data-items] the number of primitives the last draw painted.
  window.addEventListener('error', (e) => { document.body.dataset.error = String(e.message); });
  const data = JSON.parse(document.getElementById('tt-data').textContent);
  const canvas = document.getElementById('view');
  const ctx = canvas.getContext('2d');
  const home = () => ({
    yaw: data.planar ? -Math.PI / 2 : -Math.PI / 3,
    pitch: data.planar ? Math.PI / 2 - 1e-3 : Math.PI / 7,
    zoom: data.planar ? 1 : 1.3,
  });
  const view = Object.assign(home(), { pose: -1, time: 0, spheres: true });
  function draw() {
    const dpr = window.devicePixelRatio || 1;
    const w = canvas.clientWidth, h = canvas.clientHeight;
    canvas.width = Math.round(w * dpr);
    canvas.height = Math.round(h * dpr);
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    canvas.dataset.items = String(render(ctx, data, view, w, h));
  }
  document.getElementById('title').textContent = data.title;
  const sel = document.getElementById('pose');
  const motion = data.motion || [];
  if (motion.length > 0) {
    sel.style.display = 'none';
  } else {
    data.poses.forEach((p, i) => {
      const o = document.createElement('option');
      o.value = String(i);
      o.textContent = p.label + (p.cost !== undefined ? ' (cost ' + p.cost.toPrecision(3) + ')' : '');
      sel.appendChild(o);
    });
    sel.onchange = () => { view.pose = Number(sel.value); draw(); };
  }
  const slider = document.getElementById('time');
  const play = document.getElementById('play');
  if (motion.length > 0) {
    slider.max = String(motion.length - 1);
    slider.oninput = () => { view.time = Number(slider.value); draw(); };
    let timer = null;
    play.onclick = () => {
      if (timer) { clearInterval(timer); timer = null; play.textContent = 'play'; return; }
      play.textContent = 'pause';
      timer = setInterval(() => {
        view.time = (view.time + 1) % motion.length;
        slider.value = String(view.time);
        draw();
      }, 40);
    };
  } else {
    slider.style.display = 'none';
    play.style.display = 'none';
  }
  const sph = document.getElementById('spheres');
  sph.onchange = () => { view.spheres = sph.checked; draw(); };
  let drag = null;
  canvas.onmousedown = (e) => { drag = [e.clientX, e.clientY, view.yaw, view.pitch]; };
  window.onmouseup = () => { drag = null; };
  window.onmousemove = (e) => {
    if (!drag) return;
    view.yaw = drag[2] - (e.clientX - drag[0]) * 0.01;
    view.pitch = Math.min(Math.max(drag[3] + (e.clientY - drag[1]) * 0.01, -1.55), 1.57);
    draw();
  };
  canvas.onwheel = (e) => {
    e.preventDefault();
    view.zoom = Math.min(Math.max(view.zoom * Math.exp(-e.deltaY * 0.001), 0.2), 20);
    draw();
  };
  canvas.ondblclick = () => { Object.assign(view, home()); draw(); };
  window.onresize = draw;
  draw();
})(globalThis);
