// Replay: the recorded CSVs as a log viewer, with a slider, play and speed. Every chart spans
// the whole flight (or the window chosen, around the cursor), a cursor marks the slider's time
// and a click on a chart jumps there. A quantity the model lacks (a null column) is shown as
// absent; beside a changed replay of a recorded flight, the flight as recorded is drawn dashed.
const REPLAY_CHARTS = [
  ["c_alt", [(d, i) => -d.down[i]], ["#e4572e"], SPANS.alt, "m", ["down"]],
  ["c_att", [(d, i) => d.roll[i] * DEG, (d, i) => d.pitch[i] * DEG, (d, i) => d.yaw[i] * DEG],
    ["#e4572e", "#29a0f0", "#f2c14e"], SPANS.att, "°", ["roll", "pitch", "yaw"]],
  ["c_thrust", [(d, i) => d.thrust[i]], ["#29a0f0"], SPANS.thrust, "N", ["thrust"]],
  ["c_rpm", [(d, i) => d.rpm_upper[i], (d, i) => d.rpm_lower[i]], ["#e4572e", "#29a0f0"], SPANS.rpm, "rpm",
    ["rpm_upper", "rpm_lower"]],
  ["c_gimbal", [(d, i) => d.gimbal_roll[i] * DEG, (d, i) => d.gimbal_pitch[i] * DEG], ["#e4572e", "#29a0f0"],
    SPANS.gimbal, "°", ["gimbal_roll", "gimbal_pitch"]],
  ["c_batt", [(d, i) => d.batt_voltage[i]], ["#7bd389"], SPANS.batt, "V", ["batt_voltage"]],
];
const COMPARE = "#8a96a3";

// The last sample at or before `t` of the times `ts`.
function sampleAt(ts, t) {
  let lo = 0, hi = ts.length - 1;
  while (lo < hi) { const m = (lo + hi + 1) >> 1; if (ts[m] <= t + 1e-9) lo = m; else hi = m - 1; }
  return lo;
}
// The span the charts show: the whole flight, or the window around the cursor.
function replaySpan() {
  const R = state.replay, w = state.window;
  if (!w || w >= R.tmax) return [0, Math.max(R.tmax, 1e-9)];
  const t0 = Math.min(Math.max(0, R.cursor - w / 2), R.tmax - w);
  return [t0, t0 + w];
}
function selectedTrack() {
  const R = state.replay;
  return R.tracks.find((k) => k.v.id === state.selected) || R.tracks[0];
}
function replayChart([id, series, colours, minSpan, unit, cols]) {
  const c = $(id), r = c.getBoundingClientRect();
  if (c.width !== Math.round(r.width)) { c.width = Math.round(r.width); c.height = Math.round(r.height); }
  const g = c.getContext("2d"); g.fillStyle = "#0d1115"; g.fillRect(0, 0, c.width, c.height);
  const R = state.replay, tr = selectedTrack(), d = tr.d, [t0, t1] = replaySpan();
  Object.assign(c.dataset, { t0, t1, cursor: R.cursor, absent: "" });
  if (cols.some((k) => d[k] === null)) {
    c.dataset.absent = "1";
    g.fillStyle = "#6c7a88"; g.font = "12px system-ui";
    g.fillText("not in this model's record", CHART_LEFT, c.height / 2 + 4);
    return;
  }
  const runs = [{ d, colours, dash: [] }];
  const cmp = R.compare;
  if (cmp && tr === R.tracks[0] && !cols.some((k) => cmp[k] === null)) {
    runs.unshift({ d: cmp, colours: colours.map(() => COMPARE), dash: [5, 4] });
  }
  const ranges = runs.map((u) => [sampleAt(u.d.t, t0), sampleAt(u.d.t, t1)]);
  let lo = Infinity, hi = -Infinity;
  runs.forEach((u, k) => {
    for (let i = ranges[k][0]; i <= ranges[k][1]; i++) {
      for (const f of series) { const x = f(u.d, i); if (Number.isFinite(x)) { lo = Math.min(lo, x); hi = Math.max(hi, x); } }
    }
  });
  if (!Number.isFinite(lo)) return;
  if (hi - lo < minSpan) { const mid = (hi + lo) / 2; lo = mid - minSpan / 2; hi = mid + minSpan / 2; }
  const pad = (hi - lo) * 0.1; lo -= pad; hi += pad;
  c.dataset.lo = tickText(lo, hi - lo, unit); c.dataset.hi = tickText(hi, hi - lo, unit);
  const L = CHART_LEFT, W = c.width - L - 4;
  const X = (t) => ((t - t0) / (t1 - t0)) * W + L, Y = (x) => c.height - 4 - ((x - lo) / (hi - lo)) * (c.height - 8);
  g.fillStyle = "#6c7a88"; g.font = "10px system-ui";
  g.fillText(c.dataset.hi, 2, 10); g.fillText(tickText((hi + lo) / 2, hi - lo, unit), 2, c.height / 2 + 3); g.fillText(c.dataset.lo, 2, c.height - 4);
  runs.forEach((u, k) => {
    const [i0, i1] = ranges[k], stride = Math.max(1, Math.floor((i1 - i0) / (2 * W)));
    series.forEach((f, j) => {
      g.strokeStyle = u.colours[j]; g.lineWidth = 1.3; g.setLineDash(u.dash); g.beginPath();
      let started = false;
      for (let i = i0; ; i = Math.min(i + stride, i1)) {
        const x = f(u.d, i);
        if (!Number.isFinite(x)) started = false;
        else if (started) g.lineTo(X(u.d.t[i]), Y(x));
        else { g.moveTo(X(u.d.t[i]), Y(x)); started = true; }
        if (i >= i1) break;
      }
      g.stroke();
    });
  });
  g.setLineDash([]);
  g.strokeStyle = "#ffffff"; g.lineWidth = 1; g.beginPath();
  g.moveTo(X(R.cursor) + 0.5, 0); g.lineTo(X(R.cursor) + 0.5, c.height); g.stroke();
}

function replay(data) {
  $("player").style.display = "flex";
  $("conn").textContent = "replay: " + data.name; $("conn").className = "ok";
  const tracks = data.vehicles.map((d) => ({ v: vehicle(d.id), d }));
  const tmax = Math.max(...data.vehicles.map((d) => d.t[d.t.length - 1]));
  state.replay = { tracks, tmax, cursor: 0, compare: data.compare || null };
  $("window").value = "0"; state.window = 0;
  const slider = $("slider"); slider.max = tmax;
  let playing = false, last = null;
  const col = (d, k, i) => (d[k] === null ? null : d[k][i]);
  const at = (d, i) => ({
    t: d.t[i], pos: [d.north[i], d.east[i], d.down[i]], euler: [d.roll[i], d.pitch[i], d.yaw[i]],
    thrust: d.thrust[i], gimbal: [d.gimbal_roll[i], d.gimbal_pitch[i]], rpm: [d.rpm_upper[i], d.rpm_lower[i]],
    landed: d.landed[i] > 0, batt_v: col(d, "batt_voltage", i), batt_pct: col(d, "batt_remaining", i),
    mode: d.mode[i], armed: null, seq: null, rtf: Number($("speed").value),
  });
  const show = (t) => {
    state.replay.cursor = t;
    slider.value = t;
    $("tslider").textContent = t.toFixed(2);
    for (const { v, d } of tracks) {
      const i = sampleAt(d.t, t);
      v.trail = [];
      const step = Math.max(1, Math.floor(i / 3000));
      for (let j = 0; j <= i; j += step) v.trail.push([d.north[j], d.east[j], d.down[j]]);
      v.last = at(d, i);
    }
  };
  slider.addEventListener("input", () => { show(Number(slider.value)); });
  for (const [id] of REPLAY_CHARTS) {
    const c = $(id);
    c.addEventListener("click", (e) => {
      const r = c.getBoundingClientRect(), x = (e.clientX - r.left) * (c.width / r.width);
      const [t0, t1] = replaySpan(), f = (x - CHART_LEFT) / (c.width - CHART_LEFT - 4);
      show(Math.min(tmax, Math.max(0, t0 + Math.min(1, Math.max(0, f)) * (t1 - t0))));
    });
  }
  $("play").onclick = () => { playing = !playing; $("play").textContent = playing ? "pause" : "play"; last = null; };
  const tick = (now) => {
    if (playing) {
      if (last !== null) {
        const t = Math.min(tmax, Number(slider.value) + ((now - last) / 1000) * Number($("speed").value));
        show(t);
        if (t >= tmax) { playing = false; $("play").textContent = "play"; }
      }
      last = now;
    }
    requestAnimationFrame(tick);
  };
  requestAnimationFrame(tick);
  show(0);
}
