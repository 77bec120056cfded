// The page of `cats serve` (docs/serve.md): a form made from the registry (/api/schema), the
// loader's messages beside the fields (/api/scenario), runs streamed as NDJSON (/api/run,
// /api/sweep) and drawn with uPlot. Plain JS, no framework; nothing is fetched from elsewhere.
"use strict";

const $ = (id) => document.getElementById(id);
const COLOURS = ["#1f5fd1", "#d1431f", "#1b8a3a", "#8a3fb8"];
const MAX_RUNS = 3;
const state = {
  schema: null, source: null, overrides: {}, values: {}, toml: "", valid: true,
  runs: [], nextColour: 0, abort: null, charts: [], sweep: null, validateTimer: 0,
};

// ---------- helpers ----------
function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === "class") e.className = v; else if (k === "text") e.textContent = v; else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c);
  return e;
}
function fmt(v, digits = 4) {
  if (v === null || v === undefined || Number.isNaN(v)) return "–";
  if (v === 0) return "0";
  const a = Math.abs(v);
  return a >= 1e-3 && a < 1e6 ? String(Number(v.toPrecision(digits))) : v.toExponential(digits - 1);
}
function eng(v_m) {  // a length in m with an engineering prefix
  if (v_m === null || v_m === undefined) return "–";
  const a = Math.abs(v_m);
  if (a >= 1e-3) return fmt(v_m * 1e3) + " mm";
  if (a >= 1e-6 || a === 0) return fmt(v_m * 1e6) + " µm";
  return fmt(v_m * 1e9) + " nm";
}
function message(text, isError = false) {
  $("message").textContent = text;
  $("message").className = isError ? "err" : "";
}
function progress(f) { $("progress-bar").style.width = `${Math.round(100 * Math.max(0, Math.min(1, f)))}%`; }
function download(name, text, type) {
  const a = el("a", { href: URL.createObjectURL(new Blob([text], { type })), download: name });
  document.body.append(a);
  a.click();
  setTimeout(() => { URL.revokeObjectURL(a.href); a.remove(); }, 1000);
}
function tomlValue(key, text) {
  // Numbers and booleans as typed; names and strings as TOML strings.
  if (key.range || key.allowed === "true or false" || key.allowed.startsWith("an integer")) return text.trim();
  return JSON.stringify(text);
}
async function getJson(url) {
  const r = await fetch(url);
  if (!r.ok) throw new Error(`${url}: ${r.status}`);
  return r.json();
}
function postJson(url, body, signal) {
  return fetch(url, { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body), signal });
}
function requestBody(extra = {}) {
  const overrides = Object.entries(state.overrides).map(([path, v]) => `${path}=${v.toml}`);
  return { ...state.source, overrides, ...extra };
}

// ---------- the form ----------
function keyOf(path) { return state.schema.keys.find((k) => k.path === path && !k.when) || state.schema.keys.find((k) => k.path === path); }

function buildForm() {
  const form = $("form");
  form.replaceChildren();
  const sections = new Map();
  for (const k of state.schema.keys) {
    const title = k.when ? `${k.section} (${k.when})` : k.section;
    if (!sections.has(title)) sections.set(title, []);
    sections.get(title).push(k);
  }
  for (const [title, keys] of sections) {
    const det = el("details", { "data-section": title }, el("summary", { text: `[${title}]` }));
    for (const k of keys) det.append(fieldFor(k, `f-${title}-${k.key}`));
    form.append(det);
  }
  const dl = $("numeric-keys");
  dl.replaceChildren(...state.schema.keys.filter((k) => k.range).map((k) => el("option", { value: k.path })));
}

function fieldFor(k, id) {
  const row = el("div", { class: "field", "data-path": k.path });
  const tip = `${k.path}${k.unit ? ` [${k.unit}]` : ""}\n${k.doc ? k.doc + "\n" : ""}allowed: ${k.allowed}\ndefault: ${k.default}${k.when ? `\nwhen ${k.when}` : ""}`;
  row.append(el("label", { for: id, title: tip, text: k.key }));
  let input;
  if (k.allowed.startsWith("one of ")) {
    input = el("select", { id });
    input.append(el("option", { value: "", text: "—" }));
    for (const n of k.allowed.slice(7).split(/,\s*/)) input.append(el("option", { value: n, text: n }));
  } else if (k.allowed === "true or false") {
    input = el("select", { id }, el("option", { value: "", text: "—" }), el("option", { value: "true", text: "true" }),
               el("option", { value: "false", text: "false" }));
  } else {
    input = el("input", { id, type: "text", spellcheck: "false", placeholder: String(k.default).replace(/^"|"$/g, "") });
  }
  input.title = tip;
  input.addEventListener("change", () => setOverride(k, input.value));
  row.append(input, el("span", { class: "unit", text: k.unit || "", title: k.allowed }), el("div", { class: "err" }));
  return row;
}

function setOverride(k, text, validate = true) {
  if (text === "" || text === undefined) delete state.overrides[k.path];
  else state.overrides[k.path] = { text, toml: tomlValue(k, text) };
  if (validate) scheduleValidate();
}

function showValues() {
  for (const row of document.querySelectorAll("#form .field")) {
    const path = row.dataset.path;
    const input = row.querySelector("input, select");
    const o = state.overrides[path];
    const v = state.values[path];
    if (o) input.value = o.text;
    else if (input.tagName === "SELECT") input.value = typeof v === "string" ? v : "";
    else input.value = v === undefined || v === null ? "" : String(v);
    row.classList.toggle("changed", !!o);
  }
}

function showFieldErrors(fields) {
  for (const row of document.querySelectorAll(".field, .gain")) {
    const msg = fields[row.dataset.path] || "";
    row.querySelector(".err").textContent = msg;
    const input = row.querySelector("input[type=text], select");
    if (input) input.classList.toggle("bad", !!msg);
    if (msg && row.closest("details")) row.closest("details").open = true;
  }
}

function scheduleValidate() {
  clearTimeout(state.validateTimer);
  state.validateTimer = setTimeout(validate, 150);
}

async function validate() {
  const r = await postJson("/api/scenario", requestBody());
  const body = await r.json();
  state.valid = r.ok;
  $("scenario-error").hidden = r.ok;
  if (!r.ok) {
    $("scenario-error").textContent = body.error;
    showFieldErrors(body.fields || {});
    message("The scenario does not load: see the message in red.", true);
    return false;
  }
  showFieldErrors({});
  state.values = body.values;
  state.toml = body.toml;
  $("description").textContent = body.description || "";
  if (body.warnings.length) message(`warning: ${body.warnings.join("; ")}`);
  else if (!state.abort) message("Ready. Change a gain or a key, then Run.");
  showValues();
  buildGains();
  return true;
}

// ---------- gains: a slider for every numeric key of the controller's own section ----------
function sliderScale(k, v) {
  const lo = k.range.lo, hi = k.range.hi;
  if (v > 0 && lo >= 0) {  // log scale over a decade each way, within the range
    const a = Math.max(v / 10, lo > 0 ? lo : v / 10), b = Math.min(v * 10, hi);
    return { log: true, a, b, to: (x) => a * Math.pow(b / a, x), from: (y) => Math.log(y / a) / Math.log(b / a) };
  }
  const a = Math.max(lo, -1), b = Math.min(hi, v === 0 ? 1 : Math.abs(v) * 10);
  return { log: false, a, b, to: (x) => a + (b - a) * x, from: (y) => (y - a) / (b - a) };
}

function buildGains() {
  const c = $("controller").value;
  $("gain-controller").textContent = c;
  const box = $("gains");
  const keys = state.schema.keys.filter((k) => k.section === c && k.range);
  const sig = c + keys.map((k) => k.path).join();
  if (box.dataset.sig === sig) {  // only the values changed
    for (const row of box.children) updateGain(row);
    return;
  }
  box.dataset.sig = sig;
  box.replaceChildren();
  for (const k of keys) {
    const id = `g-${k.path}`;
    const row = el("div", { class: "gain", "data-path": k.path });
    const slider = el("input", { type: "range", min: "0", max: "1000", step: "1", id: `${id}-slider`, "aria-label": k.path });
    const text = el("input", { type: "text", id: `${id}-value`, spellcheck: "false" });
    row.append(el("label", { for: `${id}-value`, title: `${k.path} [${k.unit}] ${k.doc}\nallowed: ${k.allowed}`, text: k.key }),
               slider, text, el("div", { class: "err" }));
    slider.addEventListener("input", () => {
      const s = row.scale;
      text.value = String(Number(s.to(slider.value / 1000).toPrecision(4)));
      setOverride(k, text.value, false);
      row.classList.add("changed");
    });
    slider.addEventListener("change", () => {
      scheduleValidate();
      if ($("autorun").checked) run();
    });
    text.addEventListener("change", () => { setOverride(k, text.value); });
    box.append(row);
    updateGain(row);
  }
}

function updateGain(row) {
  const k = keyOf(row.dataset.path);
  const o = state.overrides[k.path];
  const v = o ? Number(o.text) : Number(state.values[k.path] ?? k.default);
  const [slider, text] = row.querySelectorAll("input");
  if (!row.scale || !o) row.scale = sliderScale(k, Number.isFinite(v) ? v : 0);
  text.value = o ? o.text : String(state.values[k.path] ?? "");
  if (Number.isFinite(v)) slider.value = String(Math.round(1000 * Math.max(0, Math.min(1, row.scale.from(v)))));
  row.classList.toggle("changed", !!o);
}

// ---------- running ----------
async function readStream(response, onLine) {
  const reader = response.body.getReader();
  const decoder = new TextDecoder();
  let buffer = "";
  for (;;) {
    const { value, done } = await reader.read();
    if (done) break;
    buffer += decoder.decode(value, { stream: true });
    let nl;
    while ((nl = buffer.indexOf("\n")) >= 0) {
      const line = buffer.slice(0, nl);
      buffer = buffer.slice(nl + 1);
      if (line) onLine(JSON.parse(line));
    }
  }
}

function busy(on) {
  $("run").disabled = on; $("compare").disabled = on; $("sweep-run").disabled = on;
  $("cancel").disabled = !on;
  if (!on) state.abort = null;
}

// One request that streams: progress lines, then a result or an error. Returns the result or null.
async function streamed(url, body, label) {
  state.abort = new AbortController();
  const t0 = performance.now();
  progress(0);
  message(`${label}: sending…`);
  let response;
  try {
    response = await postJson(url, body, state.abort.signal);
  } catch (e) {
    message(`${label}: ${e.name === "AbortError" ? "cancelled" : e.message}`, true);
    return null;
  }
  if (!response.ok) {
    const err = await response.json().catch(() => ({ error: response.statusText }));
    message(`${label}: ${response.status === 503 ? "server busy, try again: " : ""}${err.error}`, true);
    if (err.fields) showFieldErrors(err.fields);
    return null;
  }
  let result = null;
  try {
    await readStream(response, (m) => {
      if (m.type === "queued") message(`${label}: waiting for a worker…`);
      else if (m.type === "progress") {
        progress(m.fraction);
        message(`${label}: ${Math.round(100 * m.fraction)} %${m.total ? ` (run ${m.done + 1} of ${m.total})` : ""}`);
      } else if (m.type === "result") result = m;
      else if (m.type === "error") message(`${label}: ${m.message}`, true);
    });
  } catch (e) {
    message(`${label}: ${e.name === "AbortError" ? "cancelled" : e.message}`, true);
    return null;
  }
  if (result) result.client_time_s = (performance.now() - t0) / 1000;
  return result;
}

function changedGains(controller) {
  return Object.entries(state.overrides).filter(([p]) => p.startsWith(controller + ".")).map(([p, v]) => `${p.slice(controller.length + 1)}=${v.text}`);
}

async function runOne(controller) {
  const label = `${controller} on ${state.source.scenario || state.source.filename}`;
  const result = await streamed("/api/run", requestBody({ controller }), label);
  if (!result) return null;
  const gains = changedGains(controller);
  const other = Object.keys(state.overrides).filter((p) => !p.startsWith(controller + ".")).length;
  result.label = `${controller}${gains.length ? " " + gains.join(" ") : ""}${other ? ` +${other} keys` : ""}`;
  result.colour = COLOURS[state.nextColour++ % COLOURS.length];
  result.pinned = false;
  return result;
}

function addRun(result) {
  state.runs.push(result);
  while (state.runs.length > MAX_RUNS) {
    const i = state.runs.findIndex((r) => !r.pinned);
    state.runs.splice(i >= 0 ? i : 0, 1);
  }
}

async function run() {
  if (state.abort) return;
  busy(true);
  const t0 = performance.now();
  const result = await runOne($("controller").value);
  if (result) {
    addRun(result);
    redraw();
    finished(result, t0);
  }
  busy(false);
}

async function compare() {
  if (state.abort) return;
  busy(true);
  const t0 = performance.now();
  const fresh = [];
  for (const c of state.schema.controllers.filter((x) => x.default_compare).map((x) => x.name)) {
    const r = await runOne(c);
    if (!r) break;
    fresh.push(r);
  }
  if (fresh.length) {
    state.runs = state.runs.filter((r) => r.pinned).slice(0, MAX_RUNS - fresh.length).concat(fresh.slice(0, MAX_RUNS));
    redraw();
    finished(fresh[fresh.length - 1], t0);
  }
  busy(false);
}

function finished(result, t0) {
  const plotted = (performance.now() - t0) / 1000;
  progress(1);
  const m = result.metrics;
  const s = result.stride > 1 ? ` (every ${result.stride}th of ${result.total_rows} rows shown)` : "";
  message(`${result.label}: ${m.complete ? "complete" : "INCOMPLETE: " + m.error}; run ${result.server_time_s.toFixed(3)} s on the server, ` +
          `plotted ${plotted.toFixed(3)} s after Run${s}`, !m.complete);
  $("message").dataset.plottedS = String(plotted);
}

// ---------- figures ----------
const FIGURES = [
  { title: "Fig 5a: tracking x, x_d", unit: "mm", series: [["x_m", 1e3, "x"], ["xd_m", 1e3, "x_d", true]] },
  { title: "e(t) = x − x_d", unit: "µm", series: [["error_m", 1e6, "e"]] },
  { title: "Fig 5b: control input u", unit: "V", series: [["u_v", 1, "u"]] },
  { title: "Fig 6a: sliding surface s (dobapc)", unit: "mm/s", series: [["s_mps", 1e3, "s"]] },
  { title: "Fig 6b: chamber pressure x3 = P1, y3", unit: "bar", series: [["p1_pa", 1e-5, "P1"], ["y3_pa", 1e-5, "y3", false, [6, 3]]] },
  { title: "Fig 7a: velocity v, observer v̂", unit: "mm/s", series: [["v_mps", 1e3, "v"], ["v_hat_mps", 1e3, "v̂", false, [6, 3]]] },
  { title: "Fig 7b: load torque T, estimate T̂", unit: "MN·m", series: [["load_torque_nm", 1e-6, "T", true], ["t_hat_nm", 1e-6, "T̂", false, [6, 3]]] },
  { title: "Fig 7b: damping estimate B̂", unit: "N·m·s", series: [["b_hat_n_m_s", 1, "B̂"]] },
];

function column(run, name) {
  const i = run.columns.indexOf(name);
  return i < 0 ? null : run.data[i];
}

function redraw() {
  renderRuns();
  for (const c of state.charts) c.destroy();
  state.charts = [];
  const box = $("figures");
  box.replaceChildren();
  const runs = state.runs.filter((r) => r.shown !== false);
  if (!runs.length) return;
  const width = Math.max(300, Math.floor((box.clientWidth - 12) / 2));
  for (const f of FIGURES) {
    const tables = [], series = [{ label: "t [s]" }];
    let truthDone = false;
    for (const r of runs) {
      const t = column(r, "t_s");
      for (const [name, scale, label, truth, dash] of f.series) {
        const y = column(r, name);
        if (!y || (truth && truthDone)) continue;
        tables.push([t, y.map((v) => (v === null ? null : v * scale))]);
        series.push({ label: truth ? label : `${label} ${r.label}`, stroke: truth ? "#000" : r.colour, width: truth ? 2 : 1.25,
                      dash, spanGaps: true, points: { show: false } });
      }
      truthDone = true;
    }
    if (tables.length === 0) continue;
    const data = uPlot.join(tables);
    const div = el("div", { class: "figure" }, el("h3", { text: `${f.title} [${f.unit}]` }));
    box.append(div);
    state.charts.push(new uPlot({ width, height: 165, series, legend: { show: true, live: false },
                                  scales: { x: { time: false } }, axes: [{}, { size: 60, values: (u, splits) => splits.map((v) => fmt(v, 3)) }], cursor: { drag: { x: true, y: false } } }, data, div));
  }
}

function renderRuns() {
  const body = $("runs").tBodies[0];
  body.replaceChildren();
  state.runs.forEach((r, i) => {
    const m = r.metrics;
    const show = el("input", { type: "checkbox", title: "show in the figures" });
    show.checked = r.shown !== false;
    show.addEventListener("change", () => { r.shown = show.checked; redraw(); });
    const pin = el("input", { type: "checkbox", title: "keep: a new run replaces the oldest run not kept" });
    pin.checked = r.pinned;
    pin.addEventListener("change", () => { r.pinned = pin.checked; });
    const cell = (text, key) => {
      const td = el("td", { text });
      if (key) { td.dataset.metric = key; td.dataset.value = String(m[key]); }
      return td;
    };
    const violated = m.spec.violations.map((v) => `${v.key}: ${fmt(v.value)} (limit ${fmt(v.limit)})`).join("\n");
    const spec = el("td", { class: m.spec.pass ? "pass" : "fail", text: m.spec.pass ? "pass" : `FAIL (${m.spec.violations.length})`,
                            title: m.spec.pass ? "passes the scenario's [spec]" : violated });
    const tr = el("tr", { "data-run": String(i) }, el("td", {}, show, el("span", { class: "swatch", style: `background:${r.colour}` })),
                  el("td", { text: r.label }), cell(eng(m.max_abs_error_m), "max_abs_error_m"),
                  cell(eng(m.max_abs_error_after_0p3s_m), "max_abs_error_after_0p3s_m"), cell(eng(m.rms_error_m), "rms_error_m"),
                  cell(`${fmt(m.max_abs_u_v)} V`, "max_abs_u_v"), spec, cell(`${r.server_time_s.toFixed(2)} s`),
                  el("td", { title: "keep" }, pin));
    body.append(tr);
  });
}

function runsCsv(r) {
  const lines = [r.columns.join(",")];
  const n = r.data[0].length;
  for (let i = 0; i < n; i++) lines.push(r.data.map((c) => (c[i] === null ? "" : String(c[i]))).join(","));
  const note = r.stride > 1 ? `# every ${r.stride}th of ${r.total_rows} rows\n` : "";
  return note + lines.join("\n") + "\n";
}

// ---------- sweep and Monte Carlo ----------
function sweepControllers() {
  const box = $("sweep-controllers");
  box.replaceChildren();
  for (const c of state.schema.controllers) {
    const cb = el("input", { type: "checkbox", value: c.name });
    cb.checked = c.default_compare;
    box.append(el("label", { class: "check" }, cb, c.name));
  }
}

async function runSweep() {
  if (state.abort) return;
  const key = $("sweep-key").value.trim();
  const values = $("sweep-values").value.split(",").map((s) => s.trim()).filter(Boolean);
  const samples = $("sweep-samples").value.split("\n").map((s) => s.trim()).filter(Boolean);
  const controllers = [...$("sweep-controllers").querySelectorAll("input:checked")].map((c) => c.value);
  const body = requestBody({ controllers, axes: key ? [{ key, values }] : [], samples,
                             runs: Number($("sweep-runs").value), seed: Number($("sweep-seed").value), lhs: $("sweep-lhs").checked });
  $("sweep-error").hidden = true;
  busy(true);
  const result = await streamed("/api/sweep", body, "sweep");
  busy(false);
  if (!result) {
    $("sweep-error").hidden = false;
    $("sweep-error").textContent = $("message").textContent;
    return;
  }
  state.sweep = result;
  const sel = $("sweep-metric");
  const keep = sel.value;
  sel.replaceChildren(...result.metrics.map((m) => el("option", { value: m, text: m })));
  sel.value = result.metrics.includes(keep) ? keep : "max_abs_error_after_0p3s_m";
  const pass = result.rows.filter((r) => r.spec_pass).length;
  message(`sweep: ${result.rows.length} runs in ${result.server_time_s.toFixed(2)} s, ${pass} pass the spec`);
  progress(1);
  drawSweep();
}

function drawSweep() {
  const s = state.sweep;
  if (!s) return;
  const metric = $("sweep-metric").value;
  const head = [...s.axes, ...(s.samples.length ? ["draw", ...s.samples.map((k) => k.split("=")[0])] : []), "controller", metric, "spec", "error"];
  $("sweep-table").tHead.replaceChildren(el("tr", {}, ...head.map((h) => el("th", { text: h }))));
  $("sweep-table").tBodies[0].replaceChildren(...s.rows.map((r) => el("tr", {},
    ...r.values.map((v) => el("td", { text: v })),
    ...(s.samples.length ? [el("td", { text: String(r.draw) }), ...r.drawn.map((v) => el("td", { text: fmt(v) }))] : []),
    el("td", { text: r.controller }), el("td", { text: fmt(r.metrics[metric]) }),
    el("td", { class: r.spec_pass ? "pass" : "fail", text: r.spec_pass ? "pass" : "fail" }), el("td", { text: r.error || "" }))));
  // The plot: the metric against the swept key, or (Monte Carlo) its empirical CDF, per controller.
  const box = $("sweep-plot");
  box.replaceChildren();
  const controllers = [...new Set(s.rows.map((r) => r.controller))];
  const tables = [], series = [{ label: s.samples.length ? metric : s.axes[0] || "run" }];
  controllers.forEach((c, i) => {
    const rows = s.rows.filter((r) => r.controller === c && r.metrics[metric] !== undefined && r.metrics[metric] !== null);
    let xs, ys;
    if (s.samples.length) {
      ys = rows.map((r) => r.metrics[metric]).sort((a, b) => a - b);
      xs = ys.slice();
      ys = ys.map((_, j) => (j + 1) / ys.length);
    } else {
      const pts = rows.map((r, j) => [s.axes.length ? Number(r.values[0]) : j, r.metrics[metric]]).sort((a, b) => a[0] - b[0]);
      xs = pts.map((p) => p[0]); ys = pts.map((p) => p[1]);
    }
    if (!xs.length) return;
    tables.push([xs, ys]);
    series.push({ label: c, stroke: COLOURS[i % COLOURS.length], width: 1.5, spanGaps: true, points: { show: true, size: 5 } });
  });
  if (!tables.length) return;
  const title = s.samples.length ? `ECDF of ${metric}` : `${metric} against ${s.axes[0] || "run"}`;
  box.append(el("h3", { text: title }));
  // Numbers that span decades (a metric of pid and dobapc) on a log axis; ticks in fmt's form.
  const xs = tables.flatMap((t) => t[0]).filter((v) => Number.isFinite(v));
  const lo = Math.min(...xs), hi = Math.max(...xs);
  const log = lo > 0 && hi / lo > 100;
  const ticks = (u, splits) => splits.map((v) => fmt(v, 3));
  new uPlot({ width: Math.min(860, box.clientWidth || 860), height: 220, series,
              scales: { x: log ? { time: false, distr: 3 } : { time: false } },
              axes: [{ values: ticks }, { size: 70, values: ticks }] },
            uPlot.join(tables), box);
}

function sweepCsv(s) {
  const metrics = s.metrics;
  const head = [...s.axes, "draw", ...s.samples.map((k) => k.split("=")[0]), "controller", "complete", "error", ...metrics, "spec_pass", "spec_violations"];
  const q = (t) => `"${String(t).replace(/"/g, '""').replace(/\n/g, " ")}"`;
  const lines = [head.join(",")];
  for (const r of s.rows) {
    lines.push([...r.values.map(q), r.draw, ...r.drawn.map((v) => (v === null ? "" : v)), r.controller, r.complete, q(r.error || ""),
                ...metrics.map((m) => (r.metrics[m] === undefined || r.metrics[m] === null ? "" : r.metrics[m])), r.spec_pass,
                q(r.spec_violations.join(";"))].join(","));
  }
  return lines.join("\n") + "\n";
}

// ---------- scenario choice ----------
async function chooseScenario(source) {
  state.source = source;
  state.overrides = {};
  const ok = await validate();
  if (ok) {
    $("controller").value = state.values["control.controller"];
    $("plant").value = state.values["plant.model"];
    buildGains();
  }
}

async function init() {
  state.schema = await getJson("/api/schema");
  const list = (await getJson("/api/scenarios")).scenarios;
  $("scenario").replaceChildren(...list.map((s) => el("option", { value: s.file, text: s.file, title: s.description || s.error || "" })));
  $("controller").replaceChildren(...state.schema.controllers.map((c) => el("option", { value: c.name, text: c.name, title: c.summary })));
  $("plant").replaceChildren(...state.schema.plants.map((p) => el("option", { value: p.name, text: p.name, title: p.summary })));
  buildForm();
  sweepControllers();
  $("scenario").addEventListener("change", () => chooseScenario({ scenario: $("scenario").value }));
  $("upload").addEventListener("change", async () => {
    const f = $("upload").files[0];
    if (!f) return;
    if (f.size > state.schema.limits.max_body_bytes) { message(`${f.name}: larger than the server takes`, true); return; }
    await chooseScenario({ toml: await f.text(), filename: f.name });
  });
  $("controller").addEventListener("change", () => { buildGains(); });
  $("plant").addEventListener("change", () => {
    const k = keyOf("plant.model");
    setOverride(k, $("plant").value === state.values["plant.model"] && !state.overrides["plant.model"] ? "" : $("plant").value);
  });
  $("run").addEventListener("click", run);
  $("compare").addEventListener("click", compare);
  $("cancel").addEventListener("click", () => { if (state.abort) state.abort.abort(); });
  $("sweep-run").addEventListener("click", runSweep);
  $("sweep-metric").addEventListener("change", drawSweep);
  $("filter").addEventListener("input", () => {
    const q = $("filter").value.trim().toLowerCase();
    for (const row of document.querySelectorAll("#form .field")) row.hidden = q !== "" && !row.dataset.path.toLowerCase().includes(q);
    for (const d of document.querySelectorAll("#form details")) d.open = q !== "" && [...d.querySelectorAll(".field")].some((r) => !r.hidden);
  });
  for (const b of document.querySelectorAll(".tabs button")) {
    b.addEventListener("click", () => {
      for (const x of document.querySelectorAll(".tabs button")) x.classList.toggle("active", x === b);
      for (const t of document.querySelectorAll(".tab")) t.hidden = t.id !== `tab-${b.dataset.tab}`;
    });
  }
  $("download-toml").addEventListener("click", (e) => {
    e.preventDefault();
    const name = (state.source.scenario || state.source.filename || "scenario.toml").replace(/\.toml$/, "");
    download(`${name}-edited.toml`, state.toml, "application/toml");
  });
  $("download-csv").addEventListener("click", (e) => {
    e.preventDefault();
    const r = state.runs[state.runs.length - 1];
    if (r) download(`${r.metrics.scenario}-${r.controller}.csv`, runsCsv(r), "text/csv");
    else message("Run first: the CSV holds the newest run's rows.", true);
  });
  $("download-sweep").addEventListener("click", (e) => {
    e.preventDefault();
    if (state.sweep) download("sweep.csv", sweepCsv(state.sweep), "text/csv");
  });
  window.addEventListener("resize", () => { clearTimeout(state.resize); state.resize = setTimeout(redraw, 200); });
  const first = list.find((s) => s.file === "paper.toml") || list[0];
  if (first) {
    $("scenario").value = first.file;
    await chooseScenario({ scenario: first.file });
  }
  document.body.dataset.ready = "1";
}

init().catch((e) => message(`the page could not start: ${e.message}`, true));
