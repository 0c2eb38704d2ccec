// Blocks and chains: the blocks' table, the voltage slider and the load ask /api/chain (the answer of
// `softbot chain --json` for the same input); the chain is drawn at the slider's voltage.
"use strict";

const S = softbot;
const tbody = document.querySelector("#blocks tbody");
const START = [{id: "63", phi: "0"}, {id: "35", phi: "90"}, {id: "4", phi: "0"}];

function addRow(b) {
  const tr = document.createElement("tr");
  tr.innerHTML = `<td class="n"></td><td><input class="id" type="text"></td><td><input class="D" type="text"></td>
    <td><input class="L" type="text"></td><td><input class="lambda1" type="text"></td>
    <td><input class="phi" type="text"></td><td><button type="button" class="rm">×</button></td>`;
  for (const k of ["id", "D", "L", "lambda1", "phi"]) tr.querySelector("." + k).value = b[k] || "";
  tr.querySelector(".rm").onclick = () => { tr.remove(); renumber(); updateAll(); };
  tr.querySelectorAll("input").forEach((i) => i.addEventListener("input", updateAll));
  tbody.appendChild(tr);
  renumber();
}

function renumber() {
  [...tbody.rows].forEach((r, k) => { r.querySelector(".n").textContent = k + 1; });
}


// The fields as the CLI takes them: --ids when every block is an ID, else the blocks of a chain file
function fields(voltage) {
  const rows = [...tbody.rows].map((r) => Object.fromEntries(
    ["id", "D", "L", "lambda1", "phi"].map((k) => [k, r.querySelector("." + k).value.trim()])));
  const f = {voltage, load: document.getElementById("load").value,
             phi: rows.map((r) => r.phi || "0").join(",") + "deg",
             set: document.getElementById("set").value.split(",").map((s) => s.trim()).filter((s) => s)};
  if (rows.every((r) => r.id)) f.ids = rows.map((r) => r.id).join(",");
  else f.blocks = rows.map((r) => (r.id ? r.id : {D: r.D, L: r.L, lambda1: r.lambda1}));
  if (/[a-z]/i.test(rows.map((r) => r.phi).join(""))) f.phi = rows.map((r) => r.phi || "0deg").join(",");
  return f;
}

function lastSolved(a) {
  for (let k = a.voltage_kV.length - 1; k >= 0; k--) if (a.tip_position_mm[k][0] !== null) return k;
  return -1;
}

function where(flag) {
  const n = flag.name;
  if (/field|breakdown|tension|slack/.test(n)) return "field";
  if (/payload|load/.test(n)) return "load";
  if (/voltage/.test(n)) return "voltage";
  if (/strain|cap_contact|angle|theta/.test(n)) return "angle";
  return "other";
}

function show(a, curve) {
  const k = lastSolved(a);
  const last = a.voltage_kV.length - 1;
  S.setText("at-voltage", S.fmt(a.voltage_kV[last]));
  const stable = a.stable[last];
  const st = document.getElementById("stable");
  const sf = document.getElementById("stable-flags");
  // The slider's answer is one voltage solved from the straight chain; the ramp follows the branch up from
  // 0 kV. Where the ramp lost its equilibrium (a fold: snap-through or pull-in) below the slider's voltage,
  // the slider's equilibrium lies on another branch, past the snap: the chain is flagged unstable there.
  const lost = curve ? curve.instability_voltage_kV : null;
  const past = lost !== null && a.voltage_kV[last] >= lost;
  st.textContent = S.fmt(stable && !past);
  sf.innerHTML = "";
  if (!stable || past) {
    const b = document.createElement("span");
    b.className = "flag unstable";
    b.dataset.flag = "unstable";
    b.textContent = !stable ? "⚑ unstable: no equilibrium at this voltage"
      : `⚑ unstable: the ramp from 0 kV lost its equilibrium at ${S.fmt(lost)} kV; this one is past the snap`;
    b.title = "softbot chain --json: stable false / instability_voltage_kV (the fold the path following located)";
    sf.appendChild(b);
  }
  S.setText("instability", S.fmt(a.instability_voltage_kV !== null ? a.instability_voltage_kV : lost));
  S.setText("total", S.fmt(a.total_theta_deg[last]));
  S.setText("tip", a.tip_position_mm[last].map((x) => S.fmt(x)).join(", "));
  S.setText("load-n", S.fmt(a.force_N ? Math.hypot(...a.force_N) : a.load_N));
  const flags = a.flags || [];
  S.flagBadges(flags.filter((f) => where(f) === "angle"), "angle-flags");
  S.flagBadges(flags.filter((f) => where(f) === "load"), "load-flags");
  S.flagBadges(flags.filter((f) => where(f) === "voltage"), "voltage-flags");
  S.flagBadges(flags.filter((f) => where(f) === "field" || where(f) === "other"), "field-flags");
  S.setText("field-max", S.fmt(Math.max(...a.field_V_per_um[last].filter((x) => x !== null))));
  const pb = document.querySelector("#per-block tbody");
  pb.innerHTML = "";
  a.theta_deg[last].forEach((t, j) => {
    const tr = document.createElement("tr");
    const bd = a.above_breakdown[last][j] ? "<span class='flag' data-flag='above_breakdown'>⚑ above breakdown</span>" : "";
    const sl = a.slack[last][j] ? "<span class='flag' data-flag='slack'>⚑ slack film</span>" : "";
    tr.innerHTML = `<td>${j + 1}</td><td class="theta">${S.fmt(t)}</td><td class="field">${S.fmt(a.field_V_per_um[last][j])}</td>` +
      `<td class="fl">${bd}${sl}</td>`;
    pb.appendChild(tr);
  });
  S.flagList(flags, "flags");
  S.setText("method", `method: ${a.method}; ${a.model}`);
  draw(a, k >= 0 ? k : 0, curve);
}

function draw(a, k, c) {
  const pts = [[0, 0, 0]];
  if (a.centroids_mm) for (const c of a.centroids_mm[k]) pts.push(c);
  pts.push(a.tip_position_mm[k]);
  const ok = pts.every((p) => p[0] !== null);
  const line = {type: "scatter3d", mode: "lines+markers", name: `${S.fmt(a.voltage_kV[k])} kV`,
                x: pts.map((p) => p[0]), y: pts.map((p) => p[1]), z: pts.map((p) => p[2]),
                line: {width: 8, color: ok ? "#2b5fb3" : "#c00"}, marker: {size: 4}};
  const rest = {type: "scatter3d", mode: "lines", name: "0 kV", line: {width: 3, color: "#bbb"}, x: [], y: [], z: []};
  // the chain at rest: the first point of the ramp (0 kV) when it has been answered
  const r0 = c || a;
  const p0 = [[0, 0, 0], ...(r0.centroids_mm ? r0.centroids_mm[0] : []), r0.tip_position_mm[0]];
  rest.x = p0.map((p) => p[0]); rest.y = p0.map((p) => p[1]); rest.z = p0.map((p) => p[2]);
  const all = [...pts, ...p0].filter((p) => p[0] !== null);
  const span = 1.1 * Math.max(10, ...all.map((p) => Math.max(Math.abs(p[0]), Math.abs(p[1]), Math.abs(p[2]))));
  const axis = (t) => ({range: [-span, span], title: t});
  Plotly.react("chain3d", [rest, line], {
    margin: {l: 0, r: 0, t: 30, b: 0}, title: {text: "chain (mm), base at the origin", font: {size: 13}},
    scene: {aspectmode: "cube", xaxis: axis("x"), yaxis: axis("y"), zaxis: axis("z"),
            camera: {eye: {x: 1.5, y: -1.5, z: 0.8}}}, uirevision: "keep"});
  if (!c) return;
  const traces = c.theta_deg[0].map((_, j) => ({x: c.voltage_kV, y: c.theta_deg.map((r) => r[j]), name: `θ${j + 1}`,
                                               mode: "lines"}));
  traces.push({x: c.voltage_kV, y: c.total_theta_deg, name: "total", mode: "lines", line: {dash: "dot"}});
  traces.push({x: [a.voltage_kV[k]], y: [a.total_theta_deg[k]], name: "slider", mode: "markers",
               marker: {size: 11, color: "#c00"}});
  const vi = c.instability_voltage_kV;
  Plotly.react("curve", traces, {margin: {l: 50, r: 10, t: 30, b: 40},
    title: {text: `angles vs voltage (ramp ${document.getElementById("ramp").value})`, font: {size: 13}},
    xaxis: {title: "voltage (kV)"}, yaxis: {title: "deg"},
    shapes: vi === null ? [] : [{type: "line", x0: vi, x1: vi, yref: "paper", y0: 0, y1: 1, line: {color: "#c00", dash: "dash"}}]});
}

let curve = null;

// the chain at the slider's voltage (one solve: the answer a drag waits for)
async function update() {
  const v = document.getElementById("voltage").value;
  S.setText("voltage-shown", `${v} kV`);
  document.body.dataset.state = "busy";
  const f = fields(`${v}kV`);
  const r = await S.ask("/api/chain", f);
  if (r === null) return;
  if (!r.ok) { S.showError(r.body); document.body.dataset.state = "error"; return; }
  S.clearErrors();
  show(r.body.answer, curve);
  window.lastAnswer = r.body.answer;
  window.lastFields = f;
  document.body.dataset.state = "ready";
}

// the angles along the ramp (asked when the chain or its load changes, not on a drag of the slider)
async function updateCurve() {
  const f = fields(document.getElementById("ramp").value);
  document.body.dataset.state = "busy";
  const r = await S.ask("/api/chain", f, "curve");
  if (r === null) return;
  if (!r.ok) { S.showError(r.body); document.body.dataset.state = "error"; return; }
  curve = r.body.answer;
  window.lastCurve = curve;
  window.lastCurveFields = f;
  await update();
}

const updateSoon = S.debounce(update, 60);
const updateAll = S.debounce(updateCurve, 200);
START.forEach(addRow);
document.getElementById("add").onclick = () => { addRow({id: "36", phi: "0"}); updateAll(); };
document.getElementById("voltage").addEventListener("input", updateSoon);
for (const id of ["ramp", "load", "set"]) document.getElementById(id).addEventListener("input", updateAll);
updateCurve();
