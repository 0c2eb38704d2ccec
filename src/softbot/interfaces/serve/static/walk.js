// Walking robots: a gait (one frequency) or a speed curve (a range) is a job on the server
// (`softbot walk ROBOT.toml --json`): its progress is shown, and it can be cancelled.
"use strict";

const S = softbot;

function fields() {
  return {robot: document.getElementById("robot").value, freq: document.getElementById("freq").value,
          amplitude: document.getElementById("amplitude").value, cycles: document.getElementById("cycles").value,
          steps: document.getElementById("steps").value,
          set: document.getElementById("set").value.split(",").map((s) => s.trim()).filter((s) => s)};
}

function row(name, value, flags) {
  const tr = document.createElement("tr");
  tr.innerHTML = `<th>${name}</th><td>${value}</td><td class="fl"></td>`;
  S.flagBadges(flags || [], tr.querySelector(".fl"));
  document.querySelector("#answer tbody").appendChild(tr);
}

function show(a) {
  document.querySelector("#answer tbody").innerHTML = "";
  const flags = a.flags || [];
  const near = (re) => flags.filter((f) => re.test(f.name));
  if (Array.isArray(a.amplitude)) {  // a speed map: speed over frequency x amplitude
    const outside = a.speed_mm_s.map((row, i) => row.map((_, j) => ["not_converged", "above_coercive_field",
      "deflection_not_small", "modes_unresolved"].filter((k) => a[k][i][j])));
    const mx = [], my = [], mt = [];
    outside.forEach((row, i) => row.forEach((ks, j) => {
      if (ks.length) { mx.push(a.freq_hz[j]); my.push(a.amplitude[i]); mt.push(ks.join(", ")); }
    }));
    row("points", `${a.freq_hz.length} frequencies × ${a.amplitude.length} amplitudes`);
    row("fastest (mm/s)", S.fmt(Math.max(...a.speed_mm_s.flat().filter((v) => v !== null))));
    row("points outside the model (×)", String(mx.length));
    Plotly.react("speed", [
      {type: "heatmap", x: a.freq_hz, y: a.amplitude, z: a.speed_mm_s, colorbar: {title: "mm/s"},
       hovertemplate: `%{x} Hz, %{y} ${a.amplitude_unit}: %{z} mm/s<extra></extra>`},
      {x: mx, y: my, text: mt, mode: "markers", marker: {symbol: "x", size: 9, color: "#c00"},
       hovertemplate: "%{text}<extra>outside the model</extra>"}],
      {margin: {l: 60, r: 10, t: 30, b: 40}, title: {text: `${a.robot}: speed map`, font: {size: 13}},
       xaxis: {title: "frequency (Hz)"}, yaxis: {title: `amplitude (${a.amplitude_unit})`}, showlegend: false});
    S.flagList(flags, "flags");
    S.setText("method", "each amplitude's frequencies in one batch (studies.walking.batched_outputs)");
    return;
  }
  if (Array.isArray(a.freq_hz)) {  // a speed curve
    const pk = a.peak || {};
    row("peak speed (mm/s)", S.fmt(pk.speed_mm_s), flags);
    row("at (Hz)", S.fmt(pk.freq_hz));
    Plotly.react("speed", [{x: a.freq_hz, y: a.speed_mm_s, mode: "lines+markers",
      error_y: {type: "data", array: a.speed_sem_mm_s, visible: true}, name: "speed",
      text: a.regime, hovertemplate: "%{x} Hz: %{y} mm/s (%{text})"}],
      {margin: {l: 55, r: 10, t: 30, b: 40}, title: {text: `${a.robot}: speed vs frequency`, font: {size: 13}},
       xaxis: {title: "frequency (Hz)"}, yaxis: {title: "speed (mm/s)"}});
  } else {
    row("drive", `${S.fmt(a.frequency_hz)} Hz, ${S.fmt(a.amplitude)} ${a.amplitude_unit}`);
    // a flag that qualifies no other row qualifies the speed: the number the gait is asked for
    row("speed (mm/s)", `${S.fmt(a.speed_mm_s)} ± ${S.fmt(a.speed_sem_mm_s, 2)}`,
        flags.filter((f) => !/regime|flight|jump|energy/.test(f.name)));
    row("regime", a.regime, near(/regime|flight|jump/));
    row("step per cycle per foot (µm)", (a.step_um || []).map((x) => S.fmt(x, 3)).join(", "));
    row("body in flight", S.fmt(a.body_flight_fraction, 2));
    row("energy balance residual", S.fmt(a.energy_residual, 2), near(/energy/));
    row("mass (g)", S.fmt(a.mass_g, 3));
    row("free-frame modes (Hz)", (a.free_modes_hz || []).slice(0, 6).map((f) => S.fmt(f)).join(", "));
  }
  S.flagList(flags, "flags");
  S.setText("method", `method: ${a.method}`);
}

// The gait over its last cycle (the server's view.gait: nodes in mm, travel true to scale, vibration
// magnified), drawn frame by frame; the view follows the body, the ground's ticks show it moving.
let gaitTimer = null;

function animateGait(g, name) {
  clearInterval(gaitTimer);
  const el = document.getElementById("gait");
  if (!g) { el.hidden = true; return; }
  el.hidden = false;
  const all = g.xy_mm.flat();
  const ys = all.map((p) => p[1]);
  const span = Math.max(...all.map((p) => p[0])) - Math.min(...all.map((p) => p[0]));
  const lo = Math.min(g.ground_y_mm, ...ys), hi = Math.max(...ys);
  const pad = 0.15 * span;
  let k = 0;
  const frame = () => {
    const xy = g.xy_mm[k];
    const x = [], y = [];
    for (const [i, j] of g.elements) { x.push(xy[i][0], xy[j][0], null); y.push(xy[i][1], xy[j][1], null); }
    const mid = xy.reduce((s, p) => s + p[0], 0) / xy.length;
    const feet = g.feet.map((n) => xy[n]);
    const touch = g.in_contact[k];
    Plotly.react("gait", [
      {x, y, mode: "lines", line: {color: "#2b5fb3", width: 2}, name: "frame"},
      {x: feet.map((p) => p[0]), y: feet.map((p) => p[1]), mode: "markers", name: "feet",
       marker: {size: 9, color: touch.map((c) => (c ? "#222" : "#fff")), line: {color: "#222", width: 1.5}}},
      {x: [mid - span, mid + span], y: [g.ground_y_mm, g.ground_y_mm], mode: "lines", name: "ground",
       line: {color: "#8a6d3b", width: 1}},
    ], {margin: {l: 50, r: 10, t: 30, b: 40}, showlegend: false,
        title: {text: `${name}: t = ${S.fmt(g.t_ms[k], 3)} ms, vibration ×${S.fmt(g.magnify, 2)}, ` +
                      `travel ${S.fmt(g.travel_mm, 3)} mm over the cycle`, font: {size: 13}},
        xaxis: {title: "x (mm)", range: [mid - span / 2 - pad, mid + span / 2 + pad], zeroline: false},
        yaxis: {title: "y (mm)", range: [lo - pad, hi + pad], scaleanchor: "x", zeroline: false}});
    document.body.dataset.gaitFrame = String(k);
    k = (k + 1) % g.t_ms.length;
  };
  frame();
  gaitTimer = setInterval(frame, 60);
}

// a walk (#go) or a speed map (#map) as a job, its progress, cancel and refusals: softbot.js's softbot.job
const walk = S.job({fields, go: ["go", "map"], done: (result) => {
  show(result.answer);
  animateGait(result.view.gait, result.view.name);
  window.lastView = result.view;
}});

async function init() {
  const r = await fetch("/api/robots");
  const robots = (await r.json()).robots.filter((x) => x.walks);
  document.getElementById("robot").innerHTML =
    robots.map((x) => `<option value="${x.name}">${x.title} (${x.name}.toml)</option>`).join("");
  document.getElementById("go").onclick = () => walk("/api/jobs/walk");
  document.getElementById("map").onclick = () => walk("/api/jobs/speed-map");
  if (!robots.length) S.setText("error", "no walking robot files are served (softbot serve examples/)");
}
init();
