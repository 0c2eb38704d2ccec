// The explorer's shared pieces: asking the API, showing numbers, flags and a field's error next to it.
"use strict";

const softbot = (() => {
  // One answer at a time per page: a newer request supersedes the one under way (its answer is dropped).
  const generation = {};

  async function ask(path, fields, channel = "main") {
    const mine = (generation[channel] = (generation[channel] || 0) + 1);
    const t0 = performance.now();
    const r = await fetch(path, {method: "POST", headers: {"Content-Type": "application/json"},
                                 body: JSON.stringify(fields)});
    const body = await r.json();
    const ms = performance.now() - t0;
    if (mine !== generation[channel]) return null;  // superseded
    learnUnits(body);
    if (channel === "main") {
      setText("roundtrip", `${ms.toFixed(1)} ms`);
      document.body.dataset.roundtripMs = ms.toFixed(2);
    }
    return {ok: r.ok, status: r.status, body, ms};
  }

  function setText(id, text) {
    const el = document.getElementById(id);
    if (el) el.textContent = text;
  }

  // a number as the table shows it: 4 significant digits, "-" for null (no value: never a made-up one)
  function fmt(v, digits = 4) {
    if (v === null || v === undefined) return "-";
    if (typeof v === "boolean") return v ? "yes" : "no";
    if (typeof v !== "number") return String(v);
    return Number(v.toPrecision(digits)).toString();
  }

  // clears every field's message, then puts the CLI's one line next to the field it names
  function clearErrors() {
    document.querySelectorAll(".field-error").forEach((e) => { e.textContent = ""; e.hidden = true; });
    document.querySelectorAll(".bad").forEach((e) => e.classList.remove("bad"));
    setText("error", "");
    document.body.classList.remove("stale");
  }

  // an error slot's inputs: the label's just before it, or what its data-inputs names in its fieldset (the
  // chain's table columns); never the whole fieldset, which holds other fields too
  function groupOf(slot) {
    const any = "input, select, textarea";
    if (slot.dataset.inputs) return [...slot.parentElement.querySelectorAll(slot.dataset.inputs)];
    const before = slot.previousElementSibling;
    if (!before || before.classList.contains("field-error")) return [];
    return before.matches(any) ? [before] : [...before.querySelectorAll(any)];
  }

  // a refusal that names one row of a table (a slot's data-rows: the rows, in its fieldset) narrows the slot's
  // inputs to that row's, and to the column it names where it names one of the row's inputs (by class). The
  // API counts rows from 0, as the robot file's list does: "blocks.1.L" or "blocks.1: L" is the second row's L,
  // the row the table numbers 2; "blocks.1" is the second row's inputs
  function rowOf(slot, field, inputs) {
    if (!slot.dataset.rows) return inputs;
    for (const f of (slot.dataset.fields || "").split(" ")) {
      const m = f && field.startsWith(f) && field.slice(f.length).match(/^[.:]\s*(\d+)(?:[.:]\s*(\w+))?/);
      if (!m) continue;
      const row = slot.parentElement.querySelectorAll(slot.dataset.rows)[Number(m[1])];
      if (!row) return inputs;  // a row the table does not have: any of the group may be the wrong one
      const mine = inputs.filter((i) => row.contains(i));
      const named = m[2] ? mine.filter((i) => i.classList.contains(m[2])) : [];
      return named.length ? named : mine;
    }
    return inputs;
  }

  // within: the page section that asked (the frame page has a --freq in its robot and its walking section):
  // its slots first, then the page's
  function showError(err, within) {
    clearErrors();
    const line = err.error || "error";
    const field = err.field || "";
    // a field may be named "--ids", "ids", "blocks.2.D" or "block 2: D"; the page's inputs say which they are
    const names = (e) => (e.dataset.fields || "").split(" ").some((f) => f && (field === f ||
      field.startsWith(f + ":") || field.startsWith(f + ".")));
    const slots = (root) => [...root.querySelectorAll(".field-error")].find(names);
    const slot = (within && slots(within)) || slots(document);
    if (slot) {
      slot.textContent = line;
      slot.hidden = false;
      // the input the message quotes (a chain's wrong ID, say), in the row it names where it names one;
      // quoting none, any of them may be the wrong one, so all are marked
      const inputs = rowOf(slot, field, groupOf(slot));
      const said = ` ${(err.message || line).replace(/['",;:]/g, " ")} `;
      const quoted = inputs.find((i) => i.value.trim() && said.includes(` ${i.value.trim()} `));
      (quoted ? [quoted] : inputs).forEach((i) => i.classList.add("bad"));
    }
    setText("error", line);
    document.body.classList.add("stale");  // the numbers shown are the last good input's, not this one's
  }

  // The unit each flag is shown in, by flag name (the server's view.flag_units: the unit the CLI's flag
  // lines use, from the validity files); a flag's value and limit stay SI in the answer, as in --json.
  const flagUnits = {};

  function learnUnits(body) {
    const u = body && body.view && body.view.flag_units;
    if (u) Object.assign(flagUnits, u);
  }

  // a flag's number in its display unit ("135 V/µm"), or as it is where the flag has no unit (a count)
  function flagNumber(f, v) {
    const u = flagUnits[f.name];
    if (v === null || v === undefined || !u) return fmt(v);
    return u.unit === "%" ? `${fmt(v * u.factor)} %` : `${fmt(v * u.factor)} ${u.unit}`;
  }

  // a flag's reason as the page writes units: its numbers are already in the flag's display unit (the CLI's
  // flag lines'), spelt "um" in ASCII there; the badges' "µm"
  function reasonText(f) {
    return (f.reason || "").replace(/\bum\b/g, "µm");
  }

  // each flag beside the number it qualifies: name, value against its limit, and the reason on hover
  function flagBadges(flags, where) {
    const el = typeof where === "string" ? document.getElementById(where) : where;
    if (!el) return;
    el.innerHTML = "";
    for (const f of flags || []) {
      const b = document.createElement("span");
      b.className = "flag";
      b.dataset.flag = f.name;
      b.title = reasonText(f);
      const lim = f.limit === null || f.limit === undefined ? "" : ` (limit ${flagNumber(f, f.limit)})`;
      b.textContent = `⚑ ${f.name}: ${flagNumber(f, f.value)}${lim}`;
      el.appendChild(b);
    }
  }

  function flagList(flags, id) {
    const el = document.getElementById(id);
    if (!el) return;
    el.innerHTML = "";
    for (const f of flags || []) {
      const li = document.createElement("li");
      li.dataset.flag = f.name;
      const lim = f.limit === null || f.limit === undefined ? "" : ` against ${flagNumber(f, f.limit)}`;
      li.textContent = `${f.name}: ${flagNumber(f, f.value)}${lim} — ${reasonText(f)}`;
      el.appendChild(li);
    }
    if (!(flags || []).length) el.innerHTML = "<li class='none'>no flags: inside the model's validity</li>";
  }

  // The explorer's pages, in the nav bar's order (app.py's PAGES serves them).
  const PAGES = [["/chain", "blocks & chains"], ["/frame", "frame robots"], ["/walk", "walking robots"],
                 ["/grasp", "grippers"], ["/sweep", "sweeps"], ["/design", "designs"],
                 ["/design-gripper", "gripper designs"]];

  // the one nav bar, put first in the body by the shell every page is served in (static/shell.html: a script
  // at the body's start, so the page's own scripts find #roundtrip), the page shown marked "here" and named in
  // the title (the shell's head is every page's)
  function nav() {
    const el = document.createElement("nav");
    const here = location.pathname.replace(/\/+$/, "") || "/chain";
    for (const [href, name] of PAGES) {
      const a = document.createElement("a");
      a.href = href;
      a.textContent = name;
      if (href === here) {
        a.className = "here";
        document.title = `softbot explorer: ${name}`;
      }
      el.appendChild(a);
    }
    const rt = document.createElement("span");
    rt.className = "rt";
    rt.innerHTML = 'round trip <span id="roundtrip">-</span>';
    el.appendChild(rt);
    document.body.prepend(el);
  }

  // The gripper's and its object's fields, one definition for the grasp page and the gripper design page
  // (both send them to the API by these ids): id, label, the grasp command's default, and the names a
  // refusal may give the field (the CLI's option, the field, the robot file's key: showError's slot).
  const GRASP_FIELDS = [
    ["fingers", "fingers", "2", "--fingers fingers"],
    ["object_mass", "object mass", "8g", "--object-mass object_mass object.mass"],
    ["object_width", "object width", "20mm", "--object-width object_width object.width"],
    ["friction", "friction", "0.5", "--friction friction object.friction"],
    ["base_angle", "base angle", "45deg", "--base-angle base_angle gripper.base_angle"],
    ["base_gap", "base gap (or auto)", "auto", "--base-gap base_gap gripper.base_gap"],
    ["voltage", "voltage ramp", "0:2.8:0.1kV", "--voltage voltage"],
  ];

  // writes those fields where the calling script stands in the page (while the page is parsed: its later
  // scripts find them), each with its error slot; ``values``: a page's own defaults (its command's), by id
  function graspFields(values = {}) {
    const here = document.currentScript;
    for (const [id, text, value, names] of GRASP_FIELDS) {
      const label = document.createElement("label");
      const input = document.createElement("input");
      Object.assign(input, {type: "text", id, value: values[id] ?? value});
      label.append(`${text} `, input);
      const slot = document.createElement("span");
      slot.className = "field-error";
      slot.hidden = true;
      slot.dataset.fields = names;
      here.before(label, slot);
    }
  }

  // A job on the server (a gait, a speed curve or map, a design search), one code for every page that runs
  // one: start(path) posts fields() to path; while the job runs, the go buttons are disabled and the progress
  // bar and its text follow it; the stop button cancels it (DELETE: the server stops it, the poll then shows it
  // cancelled); done(result) gets a done job's result ({answer, view}: the page's display), a refusal is shown
  // beside its field (showError), in the section ``within`` first (an element or its id). Options: go (the
  // buttons' ids), stop, progress, text (the ids of the bar and its text), within, state (the body's dataset
  // key: "busy", then the job's end state, done | failed | cancelled, or "error" where it was refused before it
  // started) and name: window.last{name}Fields, last{name}Job and last{name}Answer are for the tests.
  function job({fields, done, go = ["go"], stop = "stop", progress = "progress", text = "progress-text",
                within = null, state = "state", name = ""}) {
    const byId = (id) => document.getElementById(id);
    const section = () => (typeof within === "string" ? byId(within) : within);
    let running = null;

    const busy = (on) => {
      for (const id of go) byId(id).disabled = on;
      byId(stop).disabled = !on;
    };

    async function poll(id) {
      const s = await (await fetch(`/api/jobs/${id}`)).json();
      byId(progress).value = s.progress;
      setText(text, `${s.text} (${fmt(s.elapsed_s, 3)} s)`);
      if (s.state === "running") { setTimeout(() => poll(id), 300); return; }
      running = null;
      busy(false);
      if (s.state === "done") {
        learnUnits(s.result);
        window[`last${name}Answer`] = s.result.answer;
        done(s.result);
      } else if (s.state === "failed") showError(s.error, section());
      document.body.dataset[state] = s.state;
    }

    byId(stop).onclick = async () => {
      if (running !== null) await fetch(`/api/jobs/${running}`, {method: "DELETE"});
    };

    return async function start(path) {
      clearErrors();
      document.body.dataset[state] = "busy";
      const f = (window[`last${name}Fields`] = fields());
      const r = await fetch(path, {method: "POST", headers: {"Content-Type": "application/json"},
                                   body: JSON.stringify(f)});
      const s = await r.json();
      if (!r.ok) { showError(s, section()); document.body.dataset[state] = "error"; return; }
      running = window[`last${name}Job`] = s.id;
      busy(true);
      poll(s.id);
    };
  }

  // A design page's search (its #go, #stop, #progress and #progress-text): show() gets a done job's answer.
  function designJob(path, fields, show) {
    const start = job({fields, done: (result) => show(result.answer)});
    document.getElementById("go").onclick = () => start(path);
  }

  function debounce(fn, ms) {
    let t = null;
    return (...a) => { clearTimeout(t); t = setTimeout(() => fn(...a), ms); };
  }

  return {nav, ask, setText, fmt, clearErrors, showError, flagBadges, flagList, flagNumber, learnUnits, reasonText,
          graspFields, graspNames: GRASP_FIELDS.map((f) => f[0]), job, designJob, debounce};
})();
