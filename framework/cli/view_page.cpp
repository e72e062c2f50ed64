// The page of `aippms view`: HTML, its styles and its script (all written for aippms, no library), with the
// folder's data as JSON in a <script type="application/json"> element between the two halves.
#include "view_page.hpp"

#include <string_view>

namespace aippms::cli {

namespace {

constexpr std::string_view page_before_data = R"AIPPMS_PAGE(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>aippms report</title>
<style>
body { font: 14px/1.4 system-ui, sans-serif; margin: 1em 2em; color: #222; }
h1 { font-size: 1.4em; } h2 { font-size: 1.15em; margin-top: 1.5em; }
table { border-collapse: collapse; margin: .5em 0; }
td, th { border: 1px solid #ccc; padding: 2px 8px; text-align: left; }
th { background: #f3f3f3; }
tr.trial { cursor: pointer; } tr.trial:hover { background: #eef4ff; }
tr.selected, tr.current { background: #dde8ff; }
.controls { display: flex; gap: 1em; align-items: center; margin: .5em 0; flex-wrap: wrap; }
.controls input[type=range] { width: 320px; }
.row { display: flex; gap: 2em; align-items: flex-start; flex-wrap: wrap; }
svg { background: #fafafa; border: 1px solid #ddd; }
.note { color: #666; }
.legend { font-size: 12px; }
details { margin: .3em 0; }
#tree ul { list-style: none; padding-left: 1.4em; margin: 0; }
#tree details { margin: 0; }
.visits { display: inline-block; height: 8px; background: #2a6fb0; vertical-align: middle; }
</style>
</head>
<body>
<h1 id="title">aippms report</h1>
<p class="note" id="folder-note"></p>
<section><h2>Results</h2><div id="results"></div></section>
<section><h2>Trials</h2><p class="note">Click a trial to play its episode.</p><div id="trial-list"></div></section>
<section id="player" hidden>
  <h2 id="player-title"></h2>
  <div class="controls">
    <button id="play" type="button">play</button>
    <input id="slider" type="range" min="0" max="0" value="0">
    <span id="step-label"></span>
    <span id="layers"></span>
    <span class="note">keys: ← → step, space play/pause</span>
  </div>
  <div class="row">
    <div><svg id="map" width="420" height="420"></svg><div class="legend" id="legend"></div></div>
    <div><table id="step-info"></table></div>
  </div>
  <div class="row" id="curves"></div>
  <div id="step-list"></div>
  <div id="tree"></div>
</section>
<pre id="aippms-selftest" hidden></pre>
<script type="application/json" id="aippms-data">)AIPPMS_PAGE";

constexpr std::string_view page_after_data = R"AIPPMS_PAGE(</script>
<script>
"use strict";
// Errors of this page, for the self-test (a headless browser reads them from the DOM).
const pageErrors = [];
window.addEventListener("error", (e) => pageErrors.push(String(e.message)));

const data = JSON.parse(document.getElementById("aippms-data").textContent);
const byId = (id) => document.getElementById(id);
const SVG_NS = "http://www.w3.org/2000/svg";

function element(tag, attributes, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attributes || {})) node.setAttribute(k, v);
  for (const c of children) node.append(c instanceof Node ? c : String(c));
  return node;
}
function shape(tag, attributes) {
  const node = document.createElementNS(SVG_NS, tag);
  for (const [k, v] of Object.entries(attributes || {})) node.setAttribute(k, v);
  return node;
}
// Short text for a value; the exact value stays in data-value.
function shortText(v) {
  if (v === null || v === undefined) return "–";
  if (typeof v === "number") return Number.isInteger(v) ? String(v) : v.toPrecision(4);
  if (typeof v === "string") return v;
  return JSON.stringify(v);
}
const returnOf = (t) => (t.discount < 1 ? t.discounted_reward : t.total_reward);
const isField = (t) => Array.isArray(t.locations);

// ---- the table of the run or experiment ----
function inlineMarkdown(text, cell) {
  // **bold** is the best of a row; everything else is plain text.
  text.split(/(\*\*[^*]+\*\*)/).forEach((part) => {
    if (part.startsWith("**") && part.endsWith("**") && part.length > 4) cell.append(element("b", {}, part.slice(2, -2)));
    else if (part) cell.append(part);
  });
}
function markdownBlock(text) {
  const box = element("div");
  let table = null;
  for (const line of text.split("\n")) {
    if (line.startsWith("|")) {
      const cells = line.split("|").slice(1, -1).map((c) => c.trim());
      if (cells.every((c) => /^-+$/.test(c))) continue;
      const header = !table;
      if (!table) table = box.appendChild(element("table"));
      const row = table.appendChild(element("tr"));
      for (const c of cells) inlineMarkdown(c, row.appendChild(element(header ? "th" : "td")));
    } else {
      table = null;
      if (line.startsWith("# ")) byId("title").textContent = line.slice(2);
      else if (line.trim()) inlineMarkdown(line, box.appendChild(element("p")));
    }
  }
  return box;
}
function summaryBlock(summaries) {
  const table = element("table");
  table.append(element("tr", {}, element("th", {}, "configuration"), element("th", {}, "cell"),
                       element("th", {}, "trials"), element("th", {}, "return"), element("th", {}, "success")));
  for (const s of summaries) {
    const discounted = s.discount < 1;
    const mean = discounted ? s.discounted_reward_mean : s.total_reward_mean;
    const se = discounted ? s.discounted_reward_standard_error : s.total_reward_standard_error;
    table.append(element("tr", {}, element("td", {}, s.label), element("td", {}, s.cell || ""),
                         element("td", {}, shortText(s.trials)),
                         element("td", {}, `${shortText(mean)} ± ${shortText(se)}${discounted ? " (discounted)" : ""}`),
                         element("td", {}, s.success_rate === undefined ? "–" : `${Math.round(100 * s.success_rate)}%`)));
  }
  return table;
}
function showResults() {
  const box = byId("results");
  byId("folder-note").textContent = `results folder: ${data.folder}` +
      (data.cut_lines ? ` (${data.cut_lines} lines cut short were left out)` : "");
  if (typeof data.table === "string") box.append(markdownBlock(data.table));
  else if (Array.isArray(data.summary)) box.append(summaryBlock(data.summary));
  else box.append(element("p", { class: "note" }, "no table.md or summary.json in the folder"));
  if (!data.table) byId("title").textContent = `aippms run: ${data.trials[0].label}`;
}

// ---- the trials, by configuration and cell ----
function showTrialList() {
  const groups = new Map();
  data.trials.forEach((t, i) => {
    const key = `${t.label}${t.cell ? " (" + t.cell + ")" : ""}`;
    if (!groups.has(key)) groups.set(key, []);
    groups.get(key).push(i);
  });
  // Trials finish in any order on --jobs threads: listed by number.
  for (const indices of groups.values()) indices.sort((a, b) => data.trials[a].trial - data.trials[b].trial);
  const box = byId("trial-list");
  for (const [name, indices] of groups) {
    const details = box.appendChild(element("details", groups.size <= 4 ? { open: "" } : {}));
    details.append(element("summary", {}, `${name}: ${indices.length} trial${indices.length === 1 ? "" : "s"}`));
    const table = details.appendChild(element("table"));
    table.append(element("tr", {}, element("th", {}, "trial"), element("th", {}, "return"),
                         element("th", {}, "sum of rewards"), element("th", {}, "steps"), element("th", {}, "status")));
    for (const i of indices) {
      const t = data.trials[i];
      const status = t.status !== "ok" ? `${t.status}: ${t.error || ""}` :
                     t.success ? "success" : `failed${t.failure ? ": " + t.failure : ""}`;
      const row = table.appendChild(element("tr", { class: "trial", "data-trial": i },
          element("td", {}, t.trial), element("td", { "data-value": returnOf(t) }, shortText(returnOf(t))),
          element("td", {}, shortText(t.total_reward)), element("td", {}, t.steps), element("td", {}, status)));
      row.addEventListener("click", () => select(i));
    }
  }
}

// ---- the episode player ----
let current = null;   // the trial shown
let step = 0;         // steps taken so far (0: before the first)
let layer = null;     // what the map's colours show: world, mean or variance
let timer = null;

function layersOf(t) {
  const out = [];
  if (t.belief_record && t.belief_record.mean && t.belief_record.mean.length) out.push("mean", "variance");
  if (Array.isArray(t.world)) out.push("world");
  return out;
}
// The values the map colours at `k` steps, or null.
function layerValues(t, name, k) {
  if (name === "world") return t.world;
  if (!t.belief_record) return null;
  const series = name === "mean" ? t.belief_record.mean : t.belief_record.variance;
  return k < series.length ? series[k] : null;
}
// One colour scale per trial and layer, so that a step's change shows as a change of colour.
function layerRange(t, name) {
  let lo = Infinity, hi = -Infinity;
  const all = name === "world" ? [t.world] : (name === "mean" ? t.belief_record.mean : t.belief_record.variance);
  for (const values of all) for (const v of values) if (v !== null) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  return [lo, hi > lo ? hi : lo + 1];
}
function colour(v, range) {
  if (v === null || v === undefined) return "#bbb";
  const s = Math.max(0, Math.min(1, (v - range[0]) / (range[1] - range[0])));
  // dark blue -> teal -> yellow
  const stops = [[30, 40, 110], [30, 150, 140], [250, 230, 60]];
  const [a, b, f] = s < 0.5 ? [stops[0], stops[1], s * 2] : [stops[1], stops[2], (s - 0.5) * 2];
  return `rgb(${a.map((x, i) => Math.round(x + (b[i] - x) * f)).join(",")})`;
}
function locationAfter(t, k) {
  const map = data.maps[t.map];
  return k === 0 ? map.start : t.locations[k - 1];
}

function select(i) {
  stop();
  current = data.trials[i];
  step = 0;
  document.querySelectorAll("tr.trial").forEach((r) => r.classList.toggle("selected", Number(r.dataset.trial) === i));
  byId("player").hidden = false;
  byId("player-title").textContent =
      `${current.label}${current.cell ? " (" + current.cell + ")" : ""}, trial ${current.trial}: return ${shortText(returnOf(current))}`;
  const slider = byId("slider");
  slider.max = current.steps;
  slider.value = 0;
  const layers = layersOf(current);
  layer = layers.length ? layers[0] : null;
  const box = byId("layers");
  box.replaceChildren();
  for (const name of layers) {
    const input = element("input", { type: "radio", name: "layer", value: name, id: `layer-${name}` });
    input.checked = name === layer;
    input.addEventListener("change", () => { layer = name; render(); });
    box.append(input, element("label", { for: `layer-${name}` }, name === "world" ? "true field" : `belief ${name}`), " ");
  }
  buildStepList();
  render();
}

function buildStepList() {
  const box = byId("step-list");
  box.replaceChildren();
  if (isField(current)) return;
  const table = box.appendChild(element("table", { id: "steps-table" }));
  table.append(element("tr", {}, element("th", {}, "step"), element("th", {}, "action"),
                       element("th", {}, "observation"), element("th", {}, "reward")));
  for (let k = 1; k <= current.steps; ++k) {
    const observation = current.observations ? current.observations[k - 1] : undefined;
    const row = table.appendChild(element("tr", { "data-step": k }, element("td", {}, k),
        element("td", {}, current.actions[k - 1]), element("td", {}, shortText(observation)),
        element("td", { "data-value": current.rewards[k - 1] }, shortText(current.rewards[k - 1]))));
    row.addEventListener("click", () => setStep(k));
  }
}

function infoRow(table, name, id, value, text) {
  const cell = element("td", { id, "data-value": value === undefined ? "" : JSON.stringify(value) },
                       text === undefined ? shortText(value) : text);
  table.append(element("tr", {}, element("th", {}, name), cell));
}

function render() {
  const t = current, k = step;
  byId("slider").value = k;
  byId("step-label").textContent = `step ${k} of ${t.steps}`;
  const info = byId("step-info");
  info.replaceChildren();
  infoRow(info, "step", "v-step", k);
  infoRow(info, "action", "v-action", k ? t.actions[k - 1] : undefined);
  infoRow(info, "reward", "v-reward", k ? t.rewards[k - 1] : undefined);
  if (t.observations) infoRow(info, "observation", "v-observation", k ? t.observations[k - 1] : undefined);
  if (t.belief_record && t.belief_record.states) {
    // A non-field belief's summary: the most frequent of the states drawn from it, with their shares.
    const frequent = t.belief_record.states[k];
    const stateText = (state) => (state && typeof state === "object" && !Array.isArray(state)
        ? Object.entries(state).map(([key, v]) => `${key} ${typeof v === "string" ? v : JSON.stringify(v)}`).join(", ")
        : JSON.stringify(state));
    infoRow(info, `belief (of ${t.belief_record.samples} sampled states)`, "v-belief", frequent,
            frequent ? frequent.map((s) => `${stateText(s.state)}: ${Math.round(100 * s.share)}%`).join("; ") : "not recorded");
  }
  if (isField(t)) {
    infoRow(info, "location", "v-location", data.maps[t.map] && data.maps[t.map].coordinates ? locationAfter(t, k) :
                                                                                             (k ? t.locations[k - 1] : undefined));
    infoRow(info, "spent", "v-spent", k ? t.spent[k - 1] : 0);
    if (t.readings) infoRow(info, "readings", "v-readings", k ? t.readings[k - 1] : undefined);
    if (t.trace_sigma) infoRow(info, "TrSigma", "v-trace-sigma", t.trace_sigma[k]);
    if (t.rmse) infoRow(info, "RMSE", "v-rmse", t.rmse[k]);
    const map = data.maps[t.map];
    if (t.belief_record && map && map.coordinates) {
      const here = locationAfter(t, k);
      const mean = layerValues(t, "mean", k), variance = layerValues(t, "variance", k);
      infoRow(info, "belief mean here", "v-mean-here", mean ? mean[here] : undefined);
      infoRow(info, "belief variance here", "v-variance-here", variance ? variance[here] : undefined);
    }
    drawMap();
    drawCurves();
    drawTree();
  } else {
    byId("map").parentElement.hidden = true;
    byId("curves").replaceChildren();
    drawTree();
    document.querySelectorAll("#steps-table tr[data-step]").forEach((r) => r.classList.toggle("current", Number(r.dataset.step) === k));
  }
}

function drawMap() {
  const t = current, svgNode = byId("map"), legend = byId("legend");
  svgNode.parentElement.hidden = false;
  svgNode.replaceChildren();
  const map = data.maps[t.map];
  if (!map || !map.coordinates) {
    legend.textContent = `no map: ${map && map.unavailable ? map.unavailable : "not recorded"}`;
    return;
  }
  const xs = map.coordinates.map((p) => p[0]), ys = map.coordinates.map((p) => p[1]);
  const [minX, maxX, minY, maxY] = [Math.min(...xs), Math.max(...xs), Math.min(...ys), Math.max(...ys)];
  const size = 420, pad = 20, span = Math.max(maxX - minX, maxY - minY, 1e-9);
  const scale = (size - 2 * pad) / span;
  const px = (p) => pad + (p[0] - minX) * scale, py = (p) => size - pad - (p[1] - minY) * scale;
  for (const [a, b] of map.edges.length <= 20000 ? map.edges : []) {
    const p = map.coordinates[a], q = map.coordinates[b];
    svgNode.append(shape("line", { x1: px(p), y1: py(p), x2: px(q), y2: py(q), stroke: "#e2e2e2" }));
  }
  const values = layer ? layerValues(t, layer, step) : null;
  const range = layer ? layerRange(t, layer) : [0, 1];
  const radius = Math.max(2, Math.min(12, scale * 0.42));
  map.coordinates.forEach((p, v) => {
    const node = shape("circle", { cx: px(p), cy: py(p), r: radius, fill: colour(values ? values[v] : null, range), class: "location" });
    const title = shape("title");
    title.textContent = `location ${v}${values ? ": " + shortText(values[v]) : ""}`;
    node.append(title);
    svgNode.append(node);
  });
  const path = [];
  for (let k = 0; k <= step; ++k) path.push(map.coordinates[locationAfter(t, k)]);
  svgNode.append(shape("polyline", { id: "path", points: path.map((p) => `${px(p)},${py(p)}`).join(" "),
                                     fill: "none", stroke: "#d33", "stroke-width": 2.5 }));
  const mark = (v, fill, r) => svgNode.append(shape("circle", { cx: px(map.coordinates[v]), cy: py(map.coordinates[v]), r,
                                                              fill: "none", stroke: fill, "stroke-width": 2.5 }));
  mark(map.start, "#fff", radius + 3);
  mark(map.goal, "#000", radius + 3);
  const here = map.coordinates[locationAfter(t, step)];
  svgNode.append(shape("circle", { id: "agent", cx: px(here), cy: py(here), r: radius * 0.6, fill: "#d33" }));
  legend.textContent = layer ? `colours: ${layer === "world" ? "true field" : "belief " + layer} from ${shortText(range[0])} ` +
                               `(dark) to ${shortText(range[1])} (yellow); white ring: start, black ring: goal; red: the path`
                             : "no field recorded (run with --set run.record_belief=true or run.record_world=true)";
  if (layer && layer !== "world" && !values) legend.textContent += `; the belief after step ${step} was not recorded (bound)`;
}

function drawCurves() {
  const box = byId("curves");
  box.replaceChildren();
  const t = current;
  for (const [name, series] of [["TrSigma", t.trace_sigma], ["RMSE", t.rmse]]) {
    if (!series) continue;
    const width = 360, height = 180, pad = 46;
    const svgNode = shape("svg", { width, height, id: `curve-${name}` });
    const known = series.map((v, i) => [i, v]).filter((p) => p[1] !== null);
    if (!known.length) continue;
    const hi = Math.max(...known.map((p) => p[1])), lo = Math.min(0, ...known.map((p) => p[1]));
    const x = (i) => pad + (i / Math.max(1, series.length - 1)) * (width - 2 * pad);
    const y = (v) => height - pad - ((v - lo) / (hi - lo || 1)) * (height - 2 * pad);
    svgNode.append(shape("line", { x1: pad, y1: height - pad, x2: width - pad, y2: height - pad, stroke: "#999" }));
    svgNode.append(shape("line", { x1: pad, y1: pad, x2: pad, y2: height - pad, stroke: "#999" }));
    svgNode.append(shape("polyline", { points: known.map((p) => `${x(p[0])},${y(p[1])}`).join(" "), fill: "none",
                                       stroke: "#2a6fb0", "stroke-width": 2 }));
    svgNode.append(shape("line", { class: "current-step", x1: x(step), y1: pad, x2: x(step), y2: height - pad,
                                   stroke: "#d33", "stroke-dasharray": "4 3" }));
    const label = (text, lx, ly, anchor) => {
      const node = shape("text", { x: lx, y: ly, "font-size": 11, "text-anchor": anchor || "start" });
      node.textContent = text;
      svgNode.append(node);
    };
    label(`${name} (step ${step}: ${shortText(series[step])})`, pad, 16);
    label(shortText(hi), pad - 4, pad + 4, "end");
    label(shortText(lo), pad - 4, height - pad, "end");
    label("step", width - pad, height - 8, "end");
    box.append(svgNode);
  }
}

// The search tree the planner held when it chose step `step + 1` (aippms view --trees): each node with
// its visits (the bar's length, against the root's), each action with its visits and value; collapsible.
function drawTree() {
  const box = byId("tree");
  box.replaceChildren();
  if (!data.trees) return;
  const planned = step + 1;
  const tree = data.trees[String(planned)];
  if (!tree) {
    box.append(element("p", { class: "note" }, planned > current.steps ? "the episode is over: no plan after the last step"
                                                                    : `no search tree was written for step ${planned}`));
    return;
  }
  box.append(element("h3", {}, `search tree of step ${planned}: ${tree.solver}, ${tree.iterations} iterations, ` +
                               `${tree.tree_nodes} nodes (${tree.nodes.length} shown, to depth ${tree.depth_limit})`));
  const byNode = new Map(tree.nodes.map((n) => [n.id, n]));
  const root = tree.nodes.find((n) => n.parent === -1) || tree.nodes[0];
  const rootVisits = Math.max(1, root.N);
  const taken = current.actions[step];
  const nodeView = (node, depth) => {
    const details = element("details", depth < 1 ? { open: "" } : {});
    const bar = element("span", { class: "visits", style: `width:${Math.max(2, Math.round(160 * node.N / rootVisits))}px` });
    details.append(element("summary", { class: "tree-node", "data-visits": node.N }, bar, ` ${node.label}: N ${node.N}`));
    const list = details.appendChild(element("ul"));
    for (const a of node.actions || []) {
      const item = list.appendChild(element("li"));
      const text = `${a.action}: N ${a.N}, Q ${shortText(a.Q)}`;
      item.append(depth === 0 && a.action === taken ? element("b", {}, `${text} (taken)`) : text);
      for (const id of a.children || []) if (byNode.has(id)) item.append(nodeView(byNode.get(id), depth + 1));
    }
    return details;
  };
  box.append(nodeView(root, 0));
}

function setStep(k) {
  if (!current) return;
  step = Math.max(0, Math.min(current.steps, k));
  render();
}
function stop() {
  if (timer) clearInterval(timer);
  timer = null;
  byId("play").textContent = "play";
}
function play() {
  if (timer) return stop();
  if (step >= current.steps) setStep(0);
  byId("play").textContent = "pause";
  timer = setInterval(() => (step >= current.steps ? stop() : setStep(step + 1)), 400);
}
byId("slider").addEventListener("input", (e) => setStep(Number(e.target.value)));
byId("play").addEventListener("click", () => current && play());
document.addEventListener("keydown", (e) => {
  if (!current) return;
  if (e.key === "ArrowRight") { setStep(step + 1); e.preventDefault(); }
  else if (e.key === "ArrowLeft") { setStep(step - 1); e.preventDefault(); }
  else if (e.key === " ") { play(); e.preventDefault(); }
});

// ---- the self-test: report.html#selftest steps through the first trial and writes what it showed ----
function selfTest() {
  const shown = [];
  let tree = null;
  const value = (id) => { const node = byId(id); return node && node.dataset.value ? JSON.parse(node.dataset.value) : null; };
  select(Number(document.querySelector("tr.trial").dataset.trial));
  for (let k = 0; k <= current.steps; ++k) {
    document.dispatchEvent(new KeyboardEvent("keydown", { key: k === 0 ? "Home" : "ArrowRight" }));
    shown.push({ step: value("v-step"), action: value("v-action"), reward: value("v-reward"),
                 observation: value("v-observation"), location: value("v-location"), trace_sigma: value("v-trace-sigma"),
                 rmse: value("v-rmse"), belief: value("v-belief"), mean_here: value("v-mean-here"), variance_here: value("v-variance-here"),
                 path_points: byId("path") ? byId("path").getAttribute("points").split(" ").length : null });
    if (k === 0 && data.trees) {
      const nodes = document.querySelectorAll("#tree .tree-node");
      tree = { nodes: nodes.length, root_visits: nodes.length ? Number(nodes[0].dataset.visits) : null };
    }
  }
  const out = byId("aippms-selftest");
  out.textContent = JSON.stringify({ label: current.label, cell: current.cell || "", trial: current.trial,
                                     trials_listed: document.querySelectorAll("tr.trial").length,
                                     player_steps: Number(byId("slider").max), locations_drawn: document.querySelectorAll("circle.location").length,
                                     step_rows: document.querySelectorAll("#steps-table tr[data-step]").length,
                                     shown, tree, errors: pageErrors });
  out.hidden = false;
}

try {
  showResults();
  showTrialList();
  // report.html#trial=I&step=K opens trial I (its place in trials.jsonl, from 0) at step K.
  const link = new URLSearchParams(location.hash.slice(1));
  if (location.hash === "#selftest") selfTest();
  else if (link.has("trial") && data.trials[Number(link.get("trial"))]) {
    select(Number(link.get("trial")));
    setStep(Number(link.get("step") || 0));
  } else select(Number(document.querySelector("tr.trial").dataset.trial));
} catch (e) {
  pageErrors.push(String(e && e.stack || e));
  const out = byId("aippms-selftest");
  out.textContent = JSON.stringify({ errors: pageErrors });
  out.hidden = false;
  throw e;
}
</script>
</body>
</html>
)AIPPMS_PAGE";

}  // namespace

std::string report_page(const nlohmann::json& data) {
  // JSON inside <script> must not hold "</script" or "<!--": every '<' (only ever inside a JSON string) is
  // written as \u003c, which JSON reads back as the same character.
  const std::string text = data.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  std::string escaped;
  escaped.reserve(text.size());
  for (const char c : text) {
    if (c == '<') escaped += "\\u003c";
    else escaped += c;
  }
  std::string page(page_before_data);
  page += escaped;
  page += page_after_data;
  return page;
}

}  // namespace aippms::cli
