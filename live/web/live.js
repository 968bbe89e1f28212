// The live view: plots the run's columns as they arrive (Server-Sent Events from /events),
// shows its state, and sends reference changes, parameter changes and STOP to /api/command.
// Every call carries the run's token (from the URL the terminal printed) in an Authorization
// header: no cookie, so another site's page cannot borrow the operator's access.
"use strict";
const TOKEN = (() => {
  const q = new URLSearchParams(location.search);
  const t = q.get("token");
  if (t) {
    // Kept for reloads of this tab, and taken out of the address bar (and its history).
    sessionStorage.setItem("live-token", t);
    history.replaceState(null, "", location.pathname);
    return t;
  }
  return sessionStorage.getItem("live-token");
})();
const auth = () => (TOKEN ? {"Authorization": "Bearer " + TOKEN} : {});
const WINDOW_S = 30;
const COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b"];
const live = {info: null, t: [], cols: [], charts: [], paused: false, zoomed: false,
              samples: 0, history: 0, updates: 0, outcomes: {}, state: "connecting", end: null,
              ended: false, fields: []};
window.live = live;

function el(tag, attrs, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
  for (const c of children) e.append(c);
  return e;
}

function say(text, ok) {
  const box = document.getElementById("messages");
  box.prepend(el("div", {class: ok ? "ok" : "err"}, text));
}

// A value as the legends and fields show it: five significant digits, no trailing zeros,
// the sign always written ("-0" shown as "0").
function fmtValue(v) {
  if (v === null || v === undefined || !Number.isFinite(v)) return "--";
  const s = String(Number(v.toPrecision(5)));
  return s === "-0" ? "0" : s;
}

// The decimals a tick step needs to be written exactly (0.02 needs 2, 2.5 needs 1).
function decimals(incr) {
  for (let d = 0; d <= 15; d++) {
    const x = incr * 10 ** d;
    if (Math.abs(x - Math.round(x)) <= 1e-9 * Math.max(1, Math.abs(x))) return d;
  }
  return 15;
}

// Tick labels at the step's full precision, signed: -19.96, -19.98, -20 (uPlot's default
// rounds to three decimals and groups thousands by the browser's locale).
function fmtTick(v, incr) {
  const s = v.toFixed(decimals(incr));
  return /^-0(\.0*)?$/.test(s) ? s.slice(1) : s;
}

// An axis as wide as its widest label, and at least uPlot's default 50 px, so that plots whose
// labels are short keep their time axes aligned (the fixed 50 px cut the minus sign off
// "-19.96"); measured in the axis's own font.
function axisSize(u, values, axisIdx, cycleNum) {
  const axis = u.axes[axisIdx];
  if (cycleNum > 1) return axis._size;  // settle: uPlot recomputes until the size converges
  let w = 0;
  u.ctx.font = axis.font[0];
  for (const v of values || []) w = Math.max(w, u.ctx.measureText(v).width / devicePixelRatio);
  return Math.max(50, Math.ceil(w + axis.ticks.size + axis.gap + 4));
}

async function send(cmd) {
  try {
    const r = await fetch("/api/command", {method: "POST", body: JSON.stringify(cmd),
      headers: Object.assign({"Content-Type": "application/json"}, auth())});
    const v = await r.json();
    if (r.status !== 202) { say(v.error || ("refused: HTTP " + r.status), false); return null; }
    // The loop's answer may come (over /events) before this one does.
    const entry = live.outcomes[v.id] || {pending: true};
    entry.cmd = cmd;
    live.outcomes[v.id] = entry;
    if (entry.pending === false) applied(entry);
    return v.id;
  } catch (e) { say("not sent: " + e, false); return null; }
}

// A setting's row: its value in force (a reference's from the run's samples, a parameter's
// as last applied) until the operator types a new one, which stays marked until it is sent.
function settingRow(s, kind) {
  const id = (kind === "reference" ? "src-" : "par-") + s.name.replace(/\W/g, "_");
  const value = el("input", {type: "number", step: "any", value: fmtValue(s.value), "data-name": s.name,
                             title: "the value in force; type a new one to send it"});
  if (s.value === null || s.value === undefined) value.value = "";
  const row = el("div", {class: "row", id}, el("label", {title: s.description || s.name},
      s.name + (s.unit ? " [" + s.unit + "]" : "")), value);
  const range = [s.min, s.max].map(x => x === null || x === undefined ? "" : fmtValue(x));
  if (range.join("")) row.title = "range [" + range.join(", ") + "]";
  const field = {name: s.name, kind, input: value, column: s.column ?? null, edited: false};
  value.addEventListener("input", () => { field.edited = true; value.classList.add("edited"); });
  value.addEventListener("keydown", e => {
    if (e.key === "Escape") { field.edited = false; value.classList.remove("edited"); showCurrent(field); }
  });
  const sent = () => { field.edited = false; value.classList.remove("edited"); };
  if (kind === "reference") {
    const ramp = el("input", {type: "number", step: "any", min: "0", value: "0", class: "ramp",
                              title: "ramp time [s] (0: a step)"});
    const step = el("button", {class: "apply"}, "Go");
    step.onclick = () => { sent(); send({kind, name: s.name, value: parseFloat(value.value),
                                         ramp_s: parseFloat(ramp.value) || 0}); };
    row.append(ramp, step);
  } else {
    const set = el("button", {class: "apply"}, "Set");
    set.onclick = () => { sent(); send({kind, name: s.name, value: parseFloat(value.value)}); };
    row.append(set);
  }
  live.fields.push(field);
  return row;
}

// The field shows the value in force, unless the operator is typing a new one.
function showCurrent(field, v) {
  if (field.edited) return;
  if (v === undefined) {
    if (field.column === null) return;
    const c = live.cols[field.column];
    v = c && c.length ? c[c.length - 1] : undefined;
    if (v === undefined || v === null) return;
  }
  field.current = v;
  field.input.value = fmtValue(v);
}

// The latest value of column `k` (the legend's value when the cursor is off the plot).
function latest(k) {
  const c = k === null ? live.t : live.cols[k];
  return c && c.length ? c[c.length - 1] : null;
}

function makeCharts() {
  const info = live.info;
  const host = document.getElementById("plots");
  const width = Math.max(300, host.clientWidth);
  const values = (u, splits, i, space, incr) => splits.map(v => fmtTick(v, incr));
  for (const p of info.plots) {
    const columns = p.columns;
    // Off the plot, each legend shows its curve's latest value; over it, the value at the cursor.
    const value = k => (u, v, sidx, idx) => fmtValue(idx == null ? latest(k) : v);
    const series = [{label: "t [s]", value: value(null)}].concat(columns.map((c, k) => ({
      label: info.columns[c].name + (info.columns[c].unit ? " [" + info.columns[c].unit + "]" : ""),
      stroke: COLORS[k % COLORS.length], width: 1.5, value: value(c)})));
    const div = el("div", {class: "plot"});
    host.append(div);
    const chart = new uPlot({title: p.title, width, height: 190, series,
      scales: {x: {time: false}},
      axes: [{values}, {values, size: axisSize}],
      cursor: {drag: {x: true, y: false}},
      hooks: {setSelect: [u => { if (u.select.width > 0) live.zoomed = true; }]},
    }, [[]].concat(columns.map(() => [])), div);
    div.ondblclick = () => { live.zoomed = false; redraw(true); };
    live.charts.push({chart, columns});
  }
  // The plots follow the window's width (the side panel keeps its own).
  new ResizeObserver(() => {
    const w = Math.max(300, host.clientWidth);
    for (const c of live.charts) if (c.chart.width !== w) c.chart.setSize({width: w, height: 190});
  }).observe(host);
}

function legends() {
  for (const c of live.charts) if (c.chart.cursor.left < 0 || c.chart.cursor.left === undefined) c.chart.setLegend({idx: null});
}

function redraw(force) {
  const n = live.t.length;
  if (!n) return;
  for (const f of live.fields) if (f.column !== null) showCurrent(f);
  if ((live.paused || live.zoomed) && !force) { legends(); return; }
  const tEnd = live.t[n - 1];
  for (const c of live.charts) {
    c.chart.setData([live.t].concat(c.columns.map(k => live.cols[k])), false);
    c.chart.setScale("x", {min: Math.max(live.t[0], tEnd - WINDOW_S), max: Math.max(tEnd, live.t[0] + 1e-9)});
  }
  legends();
  live.updates++;
}

// The run's recent past, the first thing the stream sends: it replaces what the page had.
function onHistory(d) {
  live.t = d.t.slice();
  live.cols = live.info.columns.map((_, k) => (d.v[k] || []).slice());
  live.history = d.t.length;
  redraw(false);
}

function onSamples(d) {
  for (let i = 0; i < d.t.length; i++) {
    live.t.push(d.t[i]);
    for (let k = 0; k < live.cols.length; k++) live.cols[k].push(d.v[k][i]);
  }
  live.samples += d.t.length;
  // Keep a little more than the visible window.
  const tEnd = live.t[live.t.length - 1];
  let drop = 0;
  while (drop < live.t.length && live.t[drop] < tEnd - 2 * WINDOW_S) drop++;
  if (drop > 0) { live.t.splice(0, drop); for (const c of live.cols) c.splice(0, drop); }
  redraw(false);
}

function onStatus(s) {
  live.state = s.state;
  live.end = s.end || null;
  const lat = s.latency_max_us > 0 ? ` · wake-up latency ${s.latency_us.toFixed(0)} µs (max ${s.latency_max_us.toFixed(0)} µs)` : "";
  const missed = `${s.missed} missed deadline${s.missed === 1 ? "" : "s"}`;
  const figures = `t = ${s.time.toFixed(3)} s · ${s.periods} periods · ${missed}${lat}`;
  const st = document.getElementById("status");
  const state = document.getElementById("state");
  if (s.end) {
    state.textContent = s.end.headline;
    st.textContent = `${s.end.text} · ${figures}`;
    document.body.className = "state-finished end-" + s.end.kind;
    const alarm = document.getElementById("alarm");
    alarm.replaceChildren(el("strong", {}, s.end.headline), s.end.text);
  } else {
    state.textContent = s.state === "stopping" ? "stopping…" : s.state;
    st.textContent = figures;
    document.body.className = "state-" + s.state;
  }
  st.title = st.textContent;
  if (s.state === "finished" || s.state === "stopping") document.getElementById("stop").disabled = true;
  if (s.state === "finished") live.ended = true;
}

// An applied change puts its value in the field (a parameter's only way to learn it).
function applied(entry) {
  if (!entry.ok || !entry.cmd || entry.cmd.kind === "stop") return;
  const f = live.fields.find(f => f.kind === entry.cmd.kind && f.name === entry.cmd.name);
  if (f && (f.column === null || entry.cmd.kind === "parameter")) showCurrent(f, entry.cmd.value);
}

function onOutcome(o) {
  const entry = live.outcomes[o.id] || {};
  entry.pending = false; entry.ok = o.ok; entry.text = o.text; entry.t = o.t;
  live.outcomes[o.id] = entry;
  applied(entry);
  say(`t = ${o.t.toFixed(3)} s: ${o.ok ? "applied: " : "refused: "}${o.text}`, o.ok);
}

const sleep = ms => new Promise(r => setTimeout(r, ms));

// One Server-Sent Event block ("event: …\ndata: …").
function dispatch(block) {
  let event = "message", data = "";
  for (const line of block.split("\n")) {
    if (line.startsWith("event: ")) event = line.slice(7);
    else if (line.startsWith("data: ")) data += line.slice(6);
  }
  if (!data) return;
  const v = JSON.parse(data);
  if (event === "samples") onSamples(v);
  else if (event === "history") onHistory(v);
  else if (event === "status") onStatus(v);
  else if (event === "outcome") onOutcome(v);
}

// The event stream, read with fetch (EventSource cannot send the token header); reconnects
// until the run is over.
async function follow() {
  while (!live.ended) {
    try {
      const r = await fetch("/events", {headers: auth(), cache: "no-store"});
      if (r.status === 401 || r.status === 403 || r.status === 421) {
        const v = await r.json().catch(() => ({}));
        say("not allowed to watch: " + (v.error || ("HTTP " + r.status)), false);
        document.getElementById("state").textContent = "not allowed";
        return;
      }
      if (r.ok) {
        const reader = r.body.getReader();
        const text = new TextDecoder();
        let buf = "";
        for (;;) {
          const {value, done} = await reader.read();
          if (done) break;
          buf += text.decode(value, {stream: true});
          let k;
          while ((k = buf.indexOf("\n\n")) >= 0) { dispatch(buf.slice(0, k)); buf = buf.slice(k + 2); }
        }
      }
    } catch (e) { /* the server went away or the page's stream was let go: retry */ }
    if (!live.ended) {
      document.getElementById("state").textContent = "reconnecting…";
      await sleep(1000);
    }
  }
}

async function main() {
  const r = await fetch("/api/info", {headers: auth(), cache: "no-store"});
  const info = await r.json();
  if (!r.ok) {
    say("not allowed: " + (info.error || ("HTTP " + r.status)), false);
    document.getElementById("state").textContent = "not allowed";
    document.getElementById("status").textContent = "open the URL with ?token=… that the terminal printed";
    return;
  }
  live.info = info;
  live.cols = info.columns.map(() => []);
  document.getElementById("title").textContent = info.title;
  document.getElementById("about").textContent = info.about;
  for (const s of info.sources) document.getElementById("references").append(settingRow(s, "reference"));
  for (const s of info.parameters) document.getElementById("parameters").append(settingRow(s, "parameter"));
  makeCharts();
  document.getElementById("pause").onclick = e => {
    live.paused = !live.paused; e.target.textContent = live.paused ? "Resume" : "Pause"; redraw(!live.paused);
  };
  document.getElementById("stop").onclick = () => send({kind: "stop"});
  if (!TOKEN) {
    // A public view: watching only.
    for (const b of document.querySelectorAll("button.apply, #stop")) b.disabled = true;
    say("read-only view: steering needs the URL with the run's token", false);
  }
  follow();
}
main();
