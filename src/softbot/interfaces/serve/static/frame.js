// Frame robots: /api/frame/modes (`softbot modes ROBOT.toml --json`) and /api/frame/response
// (`softbot response ROBOT.toml --json`) for the chosen robot file; the payload slider is `--set payload=..g`.
"use strict";

const S = softbot;
let view = null;
let frame = 0;
let touched = false;

function fields() {
  const f = {robot: document.getElementById("robot").value, n: document.getElementById("n").value,
             freq: document.getElementById("freq").value, drive: document.getElementById("drive").value, set: []};
  if (touched) f.set.push(`payload=${document.getElementById("payload").value}g`);
  return f;
}


async function update() {
  document.body.dataset.state = "busy";
  S.setText("payload-shown", touched ? `${document.getElementById("payload").value} g` : "the file's");
  const f = fields();
  const m = await S.ask("/api/frame/modes", f);
  if (m === null) return;
  if (!m.ok) { S.showError(m.body); document.body.dataset.state = "error"; return; }
  const r = await S.ask("/api/frame/response", f);
  if (r === null) return;
  if (!r.ok) { S.showError(r.body); document.body.dataset.state = "error"; return; }
  S.clearErrors();
  showModes(m.body.answer, m.body.view);
  showResponse(r.body.answer);
  const flags = [...(m.body.answer.flags || []), ...(r.body.answer.flags || [])];
  S.flagList(flags, "flags");
  S.flagBadges((m.body.answer.flags || []), "modes-flags");
  S.flagBadges((r.body.answer.flags || []), "peak-flags");  // the response's flags qualify its speed
  S.setText("method", `modes: ${m.body.answer.method}; response: ${r.body.answer.method}`);
  window.lastAnswer = {modes: m.body.answer, response: r.body.answer};
  window.lastFields = f;
  document.body.dataset.state = "ready";
}

function showModes(a, v) {
  view = v;
  const tb = document.querySelector("#modes tbody");
  tb.innerHTML = "";
  for (let i = 0; i < (a.rigid_body_modes || 0); i++)
    tb.insertAdjacentHTML("beforeend", `<tr><td>R${i + 1}</td><td>0</td><td>rigid-body</td></tr>`);
  a.frequencies_hz.forEach((f, k) => tb.insertAdjacentHTML("beforeend",
    `<tr><td>${k + 1}</td><td class="freq">${S.fmt(f)}</td><td>${a.symmetry[k] || "-"}</td></tr>`));
  const pick = document.getElementById("mode-pick");
  const keep = pick.value;
  pick.innerHTML = a.frequencies_hz.map((f, k) => `<option value="${k}">mode ${k + 1}: ${S.fmt(f)} Hz</option>`).join("");
  if (keep && Number(keep) < a.frequencies_hz.length) pick.value = keep;
}

let walked = null;  // the walking speed curve of this robot (a walk job's answer), drawn over the estimate
let response = null;

function showResponse(a) {
  response = a;
  S.setText("peak-speed", S.fmt(a.peak.speed_m_s * 1e3));
  S.setText("peak-freq", S.fmt(a.peak.freq_hz));
  S.setText("drive-shown", `${a.drive}, ${S.fmt(a.drive_force_n)} N`);
  const traces = [
    {x: a.freq_hz, y: a.speed_m_s.map((v) => (v === null ? null : v * 1e3)), name: "speed (v = δx·f)", mode: "lines"},
    {x: a.freq_hz, y: a.displacement_m.map((v) => (v === null ? null : v * 1e6)), name: "stroke (µm)",
     mode: "lines", yaxis: "y2", line: {dash: "dot"}},
  ];
  if (walked) traces.push({x: walked.freq_hz, y: walked.speed_mm_s, name: "walked (gait engine)",
    mode: "lines+markers", error_y: {type: "data", array: walked.speed_sem_mm_s, visible: true},
    marker: {color: "#c60"}, line: {color: "#c60"}});
  Plotly.react("speed", traces, {margin: {l: 55, r: 55, t: 30, b: 40}, title: {text: "speed v = δx·f and stroke", font: {size: 13}},
      xaxis: {title: "frequency (Hz)"}, yaxis: {title: "speed (mm/s)"},
      yaxis2: {title: "stroke (µm)", overlaying: "y", side: "right"}, legend: {x: 0, y: 1}});
}

// the chosen mode drawn oscillating: the frame plus scale·sin(t)·shape (magnified to 12 % of its span)
function drawShape() {
  if (!view) return;
  const k = Number(document.getElementById("mode-pick").value || 0);
  const xy = view.xy_mm;
  const shape = view.shapes[k] || xy.map(() => [0, 0]);
  const xs = xy.map((p) => p[0]);
  const span = Math.max(...xs) - Math.min(...xs) || 1;
  const amp = Math.max(...shape.map((u) => Math.hypot(u[0], u[1]))) || 1;
  const s = 0.12 * span / amp * Math.sin(frame / 8);
  const seg = (pairs, moved) => {
    const x = [], y = [];
    for (const [i, j] of pairs) {
      for (const n of [i, j]) {
        x.push(xy[n][0] + (moved ? s * shape[n][0] : 0));
        y.push(xy[n][1] + (moved ? s * shape[n][1] : 0));
      }
      x.push(null); y.push(null);
    }
    return {x, y};
  };
  const rest = seg(view.elements, false), moved = seg(view.elements, true), spr = seg(view.springs, true);
  Plotly.react("shape", [
    {...rest, mode: "lines", line: {color: "#bbb", width: 1}, name: "at rest"},
    {...moved, mode: "lines", line: {color: "#2b5fb3", width: 2}, name: "mode shape (magnified)"},
    {...spr, mode: "lines", line: {color: "orange", dash: "dot"}, name: "springs"},
  ], {margin: {l: 50, r: 10, t: 30, b: 40}, title: {text: `${view.name}: mode shape`, font: {size: 13}},
      xaxis: {title: "x (mm)"}, yaxis: {title: "y (mm)", scaleanchor: "x"}, showlegend: false});
}

// the gait engine's speed curve for a frame robot that walks (its file has a [walk] table): a walk job, its
// progress, cancel and refusals (shown in the walking section first): softbot.js's softbot.job;
// body.dataset.walk says its state, window.lastWalkFields, lastWalkJob and lastWalk are for the tests
const walkCurve = S.job({
  fields: () => ({robot: document.getElementById("robot").value, freq: document.getElementById("walk-freq").value,
                  cycles: document.getElementById("walk-cycles").value,
                  steps: document.getElementById("walk-steps").value, set: fields().set}),
  done: (result) => {
    walked = result.answer;
    window.lastWalk = walked;
    S.flagBadges(walked.flags || [], "walk-flags");  // the walked curve's own flags, beside it
    if (response) showResponse(response);
  },
  go: ["walk-go"], stop: "walk-stop", progress: "walk-progress", text: "walk-text", within: "walking",
  state: "walk", name: "Walk"});

async function init() {
  const r = await fetch("/api/robots");
  const all = (await r.json()).robots;
  const walks = Object.fromEntries(all.map((x) => [x.name, x.walks]));
  const robots = all.filter((x) => x.kind === "frame");
  const showWalking = () => {
    document.getElementById("walking").hidden = !walks[document.getElementById("robot").value];
    walked = null;
  };
  document.getElementById("walk-go").onclick = () => walkCurve("/api/jobs/walk");
  const sel = document.getElementById("robot");
  sel.innerHTML = robots.map((x) => `<option value="${x.name}">${x.title} (${x.name}.toml)</option>`).join("");
  sel.addEventListener("change", () => { showWalking(); update(); });
  showWalking();
  const slide = document.getElementById("payload");
  slide.addEventListener("input", () => { touched = true; updateSoon(); });
  for (const id of ["n", "freq", "drive"]) document.getElementById(id).addEventListener("change", update);
  document.getElementById("mode-pick").addEventListener("change", drawShape);
  if (robots.length) await update();
  else S.setText("error", "no frame robot files are served (softbot serve examples/)");
  setInterval(() => { frame += 1; drawShape(); }, 80);
}

const updateSoon = S.debounce(update, 250);
init();
