"use strict";
// Frames: the simulator speaks NED (north, east, down) from home, metres; the scene draws in
// ENU (x east, y north, z up). Angles arrive in radians.
const COLOURS = ["#e4572e", "#29a0f0", "#f2c14e", "#7bd389", "#c678dd", "#ff8fab"];
const VEHICLE = "#e4572e";
const $ = (id) => document.getElementById(id);
const state = { vehicles: new Map(), selected: null, config: null, window: 30 };
const cam = { az: -0.6, el: 0.45, dist: 4.0, target: [0, 0, 0] };

function enu(ned) { return [ned[1], ned[0], -ned[2]]; }
function sub(a, b) { return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]; }
function add(a, b) { return [a[0] + b[0], a[1] + b[1], a[2] + b[2]]; }
function scale(a, k) { return [a[0] * k, a[1] * k, a[2] * k]; }
function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
function cross(a, b) { return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]; }

// Body FRD → NED by ZYX Euler angles (roll, pitch, yaw), as the simulator defines them.
function bodyToNed(e, v) {
  const [r, p, y] = e, cr = Math.cos(r), sr = Math.sin(r), cp = Math.cos(p), sp = Math.sin(p),
    cy = Math.cos(y), sy = Math.sin(y);
  return [
    cp * cy * v[0] + (sr * sp * cy - cr * sy) * v[1] + (cr * sp * cy + sr * sy) * v[2],
    cp * sy * v[0] + (sr * sp * sy + cr * cy) * v[1] + (cr * sp * sy - sr * cy) * v[2],
    -sp * v[0] + sr * cp * v[1] + cr * cp * v[2],
  ];
}

// The thrust axis in the body (FRD), as the model defines it: (−sin β, cos β sin α, −cos β cos α)
// for gimbal roll α and pitch β.
function thrustAxis(g) {
  const [a, b] = g;
  return [-Math.sin(b), Math.cos(b) * Math.sin(a), -Math.cos(b) * Math.cos(a)];
}

class View {
  constructor(canvas) {
    this.c = canvas; this.g = canvas.getContext("2d");
    let drag = null;
    canvas.addEventListener("mousedown", (e) => { drag = [e.clientX, e.clientY]; });
    window.addEventListener("mouseup", () => { drag = null; });
    window.addEventListener("mousemove", (e) => {
      if (!drag) return;
      cam.az -= (e.clientX - drag[0]) * 0.01;
      cam.el = Math.max(0.05, Math.min(1.5, cam.el + (e.clientY - drag[1]) * 0.01));
      drag = [e.clientX, e.clientY];
    });
    canvas.addEventListener("wheel", (e) => {
      e.preventDefault();
      cam.dist = Math.max(0.8, Math.min(400, cam.dist * Math.exp(e.deltaY * 0.001)));
    }, { passive: false });
  }
  resize() {
    const r = this.c.getBoundingClientRect();
    if (this.c.width !== Math.round(r.width) || this.c.height !== Math.round(r.height)) {
      this.c.width = Math.round(r.width); this.c.height = Math.round(r.height);
    }
  }
  basis() {
    const t = cam.target;
    const eye = add(t, [cam.dist * Math.cos(cam.el) * Math.sin(cam.az),
      -cam.dist * Math.cos(cam.el) * Math.cos(cam.az), cam.dist * Math.sin(cam.el)]);
    const fwd = scale(sub(t, eye), 1 / cam.dist);
    let right = cross(fwd, [0, 0, 1]);
    const n = Math.hypot(...right) || 1; right = scale(right, 1 / n);
    const up = cross(right, fwd);
    return { eye, fwd, right, up, f: this.c.height * 0.9 };
  }
  project(b, p, near) {
    const v = sub(p, b.eye), z = dot(v, b.fwd);
    if (z < (near === undefined ? 0.05 : near)) return null;
    return [this.c.width / 2 + b.f * dot(v, b.right) / z, this.c.height / 2 - b.f * dot(v, b.up) / z, z];
  }
  line(b, a, c, colour, width) {
    // Clipped at the near plane, so that a line passing behind the camera still shows its
    // visible part.
    const near = 0.05, za = dot(sub(a, b.eye), b.fwd), zc = dot(sub(c, b.eye), b.fwd);
    if (za < near && zc < near) return;
    if (za < near) a = add(a, scale(sub(c, a), (near - za) / (zc - za)));
    else if (zc < near) c = add(c, scale(sub(a, c), (near - zc) / (za - zc)));
    const p = this.project(b, a, near * 0.999), q = this.project(b, c, near * 0.999);
    if (!p || !q) return;
    const g = this.g; g.strokeStyle = colour; g.lineWidth = width || 1;
    g.beginPath(); g.moveTo(p[0], p[1]); g.lineTo(q[0], q[1]); g.stroke();
  }
  poly(b, pts, fill, stroke) {
    const ps = pts.map((p) => this.project(b, p));
    if (ps.some((p) => !p)) return;
    const g = this.g; g.beginPath(); g.moveTo(ps[0][0], ps[0][1]);
    for (const p of ps.slice(1)) g.lineTo(p[0], p[1]);
    g.closePath();
    if (fill) { g.fillStyle = fill; g.fill(); }
    if (stroke) { g.strokeStyle = stroke; g.lineWidth = 1; g.stroke(); }
  }
  grid(b) {
    // 1 m lines over ±20 m around the view's centre, 10 m lines brighter; home marked.
    const c = cam.target, n = 20, x0 = Math.round(c[0]), y0 = Math.round(c[1]);
    for (let i = -n; i <= n; i++) {
      const major = (x0 + i) % 10 === 0;
      this.line(b, [x0 + i, y0 - n, 0], [x0 + i, y0 + n, 0], major ? "#4a5866" : "#26313b");
      const majorY = (y0 + i) % 10 === 0;
      this.line(b, [x0 - n, y0 + i, 0], [x0 + n, y0 + i, 0], majorY ? "#4a5866" : "#26313b");
    }
    const h = this.project(b, [0, 0, 0]);
    if (h) { const g = this.g; g.fillStyle = "#7bd389"; g.font = "bold 13px system-ui"; g.fillText("H", h[0] - 4, h[1] + 4); }
    this.line(b, [0, 0, 0], [1, 0, 0], "#7bd389", 2);
    const e = this.project(b, [1.05, 0, 0]);
    if (e) { this.g.fillStyle = "#7bd389"; this.g.fillText("E 1 m", e[0], e[1]); }
  }
  vehicle(b, v, colour, now) {
    const s = v.last; if (!s) return;
    const o = enu(s.pos);
    const toWorld = (frd) => add(o, enu(bodyToNed(s.euler, frd)));
    // Body: a box 0.16 × 0.16 m, 0.30 m tall, the gimbal pivot on top.
    const w = 0.08, top = -0.15, bot = 0.15;
    const corners = (z) => [[w, w, z], [w, -w, z], [-w, -w, z], [-w, w, z]].map(toWorld);
    const up = corners(top), dn = corners(bot);
    // Faces far to near (painter's order), so that the near ones cover the far.
    const faces = [up, dn];
    for (let i = 0; i < 4; i++) { const j = (i + 1) % 4; faces.push([up[i], up[j], dn[j], dn[i]]); }
    const depth = (f) => f.reduce((z, p) => z + dot(sub(p, b.eye), b.fwd), 0) / f.length;
    faces.sort((f, h) => depth(h) - depth(f));
    for (const f of faces) this.poly(b, f, colour, "#000");
    // The thrust axis through the gimbal, both rotors in its plane, blades turning at a rate
    // proportional to rpm (1/600 of it, so that it reads on a screen).
    const ax = thrustAxis(s.gimbal), pivot = [0, 0, top];
    const axW = (k) => toWorld(add(pivot, scale(ax, k)));
    let u = cross(ax, [0, 0, 1]); if (Math.hypot(...u) < 1e-6) u = [1, 0, 0];
    u = scale(u, 1 / Math.hypot(...u)); const w2 = cross(ax, u);
    const disc = (h, rpm, dir) => {
      const c = add(pivot, scale(ax, h)), pts = [];
      for (let k = 0; k < 24; k++) {
        const a = (k / 24) * 2 * Math.PI;
        pts.push(toWorld(add(c, add(scale(u, 0.25 * Math.cos(a)), scale(w2, 0.25 * Math.sin(a))))));
      }
      this.poly(b, pts, "rgba(200,210,220,0.15)", "#9aa7b4");
      const phase = dir * (rpm / 60) * 2 * Math.PI * now / 600;
      for (const off of [0, Math.PI]) {
        const a = phase + off;
        this.line(b, toWorld(c), toWorld(add(c, add(scale(u, 0.25 * Math.cos(a)), scale(w2, 0.25 * Math.sin(a))))), "#dde3ea", 2);
      }
    };
    disc(0.06, s.rpm[0], 1);
    disc(0.12, s.rpm[1], -1);
    // Thrust vector: 0.5 m for the hover thrust (about 9 N).
    this.line(b, axW(0), axW(0.12 + 0.5 * s.thrust / 9.0), "#29a0f0", 3);
    // Screen-space marker and label, so that a vehicle far away stays visible.
    const p = this.project(b, o);
    if (p) {
      const g = this.g; g.fillStyle = colour; g.beginPath(); g.arc(p[0], p[1], 5, 0, 2 * Math.PI); g.fill();
      g.fillStyle = "#fff"; g.font = "12px system-ui"; g.fillText("sys " + v.id, p[0] + 8, p[1] - 8);
    }
  }
  trail(b, v, colour) {
    const pts = v.trail; if (pts.length < 2) return;
    const g = this.g; g.strokeStyle = colour; g.globalAlpha = 0.6; g.lineWidth = 1.5; g.beginPath();
    let started = false;
    for (const q of pts) {
      const p = this.project(b, enu(q));
      if (!p) { started = false; continue; }
      if (!started) { g.moveTo(p[0], p[1]); started = true; } else g.lineTo(p[0], p[1]);
    }
    g.stroke(); g.globalAlpha = 1;
  }
  waypoints(b, wps) {
    let prev = null;
    for (const w of wps) {
      const q = enu(w);
      this.line(b, [q[0], q[1], 0], q, "#f2c14e");
      const p = this.project(b, q);
      if (p) { this.g.fillStyle = "#f2c14e"; this.g.fillRect(p[0] - 3, p[1] - 3, 6, 6); }
      if (prev) this.line(b, prev, q, "#f2c14e");
      prev = q;
    }
  }
  draw(now) {
    this.resize();
    const g = this.g; g.fillStyle = "#182028"; g.fillRect(0, 0, this.c.width, this.c.height);
    const sel = state.vehicles.get(state.selected);
    if ($("cam").value === "follow" && sel && sel.last) cam.target = enu(sel.last.pos);
    else if ($("cam").value === "home") cam.target = [0, 0, 0];
    const b = this.basis();
    this.grid(b);
    if (sel && sel.waypoints) this.waypoints(b, sel.waypoints);
    let k = 0;
    for (const v of state.vehicles.values()) {
      const colour = v.id === state.selected ? VEHICLE : COLOURS[1 + (k++ % (COLOURS.length - 1))];
      this.trail(b, v, colour);
      this.vehicle(b, v, colour, now);
    }
  }
}

// Strip charts: the last `state.window` seconds of the selected vehicle. Each series has a
// smallest span (a hovering vehicle shows flat lines, not its 1e-13 m noise blown up), and the
// axis is labelled in plain numbers with the unit.
const SPANS = { alt: 1, att: 2, thrust: 1, rpm: 100, gimbal: 2, batt: 0.2 };
// Pixels left of a chart's data, for its labels.
const CHART_LEFT = 58;
function tickText(x, span, unit) {
  const digits = Math.max(0, Math.min(3, Math.ceil(-Math.log10(span / 4))));
  const t = x.toFixed(digits);
  return (Number(t) === 0 ? (0).toFixed(digits) : t) + " " + unit;
}
function chart(id, series, colours, minSpan, unit) {
  const c = $(id), r = c.getBoundingClientRect();
  if (c.width !== Math.round(r.width)) { c.width = Math.round(r.width); c.height = Math.round(r.height); }
  const g = c.getContext("2d"); g.fillStyle = "#0d1115"; g.fillRect(0, 0, c.width, c.height);
  c.dataset.lo = ""; c.dataset.hi = "";
  const v = state.vehicles.get(state.selected); if (!v || v.samples.length < 2) return;
  const tEnd = v.samples[v.samples.length - 1].t, t0 = state.window ? tEnd - state.window : v.samples[0].t;
  const span = Math.max(tEnd - t0, 1e-9);
  const rows = v.samples.filter((s) => s.t >= t0);
  let lo = Infinity, hi = -Infinity;
  for (const s of rows) for (const f of series) { const x = f(s); if (Number.isFinite(x)) { lo = Math.min(lo, x); hi = Math.max(hi, x); } }
  if (!Number.isFinite(lo)) return;
  if (hi - lo < minSpan) { const mid = (hi + lo) / 2; lo = mid - minSpan / 2; hi = mid + minSpan / 2; }
  const pad = (hi - lo) * 0.1; lo -= pad; hi += pad;
  c.dataset.lo = tickText(lo, hi - lo, unit); c.dataset.hi = tickText(hi, hi - lo, unit);
  const L = CHART_LEFT;
  const X = (t) => ((t - t0) / span) * (c.width - L - 4) + L, Y = (x) => c.height - 4 - ((x - lo) / (hi - lo)) * (c.height - 8);
  g.fillStyle = "#6c7a88"; g.font = "10px system-ui";
  g.fillText(c.dataset.hi, 2, 10); g.fillText(tickText((hi + lo) / 2, hi - lo, unit), 2, c.height / 2 + 3); g.fillText(c.dataset.lo, 2, c.height - 4);
  series.forEach((f, i) => {
    g.strokeStyle = colours[i]; g.lineWidth = 1.3; g.beginPath();
    let started = false;
    rows.forEach((s) => { const x = f(s); if (!Number.isFinite(x)) { started = false; return; } if (started) g.lineTo(X(s.t), Y(x)); else { g.moveTo(X(s.t), Y(x)); started = true; } });
    g.stroke();
  });
}
const DEG = 180 / Math.PI;
function charts() {
  if (state.replay) { REPLAY_CHARTS.forEach(replayChart); return; }
  chart("c_alt", [(s) => -s.pos[2], (s) => (s.target ? -s.target[2] : NaN)], ["#e4572e", "#6c7a88"], SPANS.alt, "m");
  chart("c_att", [(s) => s.euler[0] * DEG, (s) => s.euler[1] * DEG, (s) => s.euler[2] * DEG], ["#e4572e", "#29a0f0", "#f2c14e"], SPANS.att, "°");
  chart("c_thrust", [(s) => s.thrust], ["#29a0f0"], SPANS.thrust, "N");
  chart("c_rpm", [(s) => s.rpm[0], (s) => s.rpm[1]], ["#e4572e", "#29a0f0"], SPANS.rpm, "rpm");
  chart("c_gimbal", [(s) => s.gimbal[0] * DEG, (s) => s.gimbal[1] * DEG], ["#e4572e", "#29a0f0"], SPANS.gimbal, "°");
  chart("c_batt", [(s) => s.batt_v], ["#7bd389"], SPANS.batt, "V");
}

function panels() {
  const v = state.vehicles.get(state.selected); if (!v || !v.last) return;
  const s = v.last;
  $("sys").textContent = v.id;
  $("mode").textContent = s.mode;
  // A quantity the record does not hold (null) is shown absent, not as 0.
  $("armed").textContent = s.armed === null ? "–" : s.armed ? "ARMED" : "disarmed";
  $("landed").textContent = s.landed ? "on ground" : "in air";
  $("alt").textContent = (-s.pos[2]).toFixed(2);
  $("batt").textContent = s.batt_v === null ? "–" : s.batt_v.toFixed(2) + " V " + Math.round(s.batt_pct) + " %";
  $("seq").textContent = s.seq === null ? "–" : s.seq;
  $("t").textContent = s.t.toFixed(2);
  $("rtf").textContent = s.rtf.toFixed(3);
}

function fleetList() {
  const ul = $("fleet"), ids = [...state.vehicles.keys()].sort((a, b) => a - b);
  if (ul.children.length !== ids.length) {
    ul.innerHTML = "";
    for (const id of ids) {
      const li = document.createElement("li"); li.dataset.id = id; li.textContent = "sys " + id;
      li.onclick = () => { state.selected = id; };
      ul.appendChild(li);
    }
  }
  for (const li of ul.children) li.classList.toggle("sel", Number(li.dataset.id) === state.selected);
}

function vehicle(id) {
  if (!state.vehicles.has(id)) state.vehicles.set(id, { id, last: null, samples: [], trail: [], waypoints: null });
  if (state.selected === null) state.selected = id;
  return state.vehicles.get(id);
}
function record(v, s) {
  v.last = s;
  const n = v.samples.length;
  if (n && s.t < v.samples[n - 1].t) { v.samples = []; v.trail = []; } // time went back (replay seek)
  v.samples.push(s);
  if (v.samples.length > 300 * 60) v.samples.shift();
  const tl = v.trail, q = tl[tl.length - 1];
  if (!q || Math.hypot(q[0] - s.pos[0], q[1] - s.pos[1], q[2] - s.pos[2]) > 0.05) tl.push(s.pos.slice());
  if (tl.length > 2000) tl.shift();
}

// Live: state over a WebSocket at the rate the page asks for; with --web-control, commands
// for the selected vehicle from the buttons, answered on the same socket.
let socket = null;
function controls() {
  $("controls").classList.remove("hidden");
  for (const b of $("controls").querySelectorAll("button")) {
    b.onclick = () => {
      if (!socket || state.selected === null) return;
      socket.send(JSON.stringify({ ...JSON.parse(b.dataset.cmd), id: state.selected }));
    };
  }
}
// The token for control off loopback comes in the URL the daemon logs (?token=…): it is kept
// for this tab only and taken out of the address bar, so it appears in no later URL.
const TOKEN = (() => {
  const q = new URLSearchParams(location.search), t = q.get("token");
  if (t) { sessionStorage.setItem("coaxsim-token", t); history.replaceState(null, "", location.pathname); }
  return sessionStorage.getItem("coaxsim-token");
})();
function live() {
  const ws = new WebSocket((location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/ws");
  let retry = 1000;
  ws.onopen = () => {
    $("conn").textContent = "connected"; $("conn").className = "ok";
    if (TOKEN) ws.send(JSON.stringify({ token: TOKEN }));
    ws.send(JSON.stringify({ rate_hz: 30 }));
  };
  ws.onclose = () => { if ($("conn").className !== "bad") { $("conn").textContent = "disconnected"; $("conn").className = "bad"; } setTimeout(live, retry); };
  socket = ws;
  ws.onmessage = (e) => {
    const m = JSON.parse(e.data);
    if (m.error) { $("conn").textContent = "refused: " + m.error; $("conn").className = "bad"; retry = 10000; return; }
    if (m.auth) { $("answer").textContent = "token: " + m.auth; return; }
    if (m.result) { $("answer").textContent = m.command + ": " + m.result; return; }
    if (m.waypoints) { for (const w of m.waypoints) vehicle(w.id).waypoints = w.points; return; }
    for (const s of m.vehicles) record(vehicle(s.id), s);
  };
}

const view = new View($("scene"));
$("window").onchange = () => { state.window = Number($("window").value); };
function frame(now) {
  view.draw(now / 1000); charts(); panels(); fleetList();
  requestAnimationFrame(frame);
}
fetch("/config.json").then((r) => r.json()).then((cfg) => {
  state.config = cfg;
  if (cfg.mode === "replay") fetch("/replay.json").then((r) => r.json()).then(replay);
  else { live(); if (cfg.control) controls(); }
  requestAnimationFrame(frame);
});
