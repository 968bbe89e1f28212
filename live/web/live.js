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
              samples: 0, updates: 0, outcomes: {}, state: "connecting", ended: false};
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
    return v.id;
  } catch (e) { say("not sent: " + e, false); return null; }
}

function settingRow(s, kind) {
  const id = (kind === "reference" ? "src-" : "par-") + s.name.replace(/\W/g, "_");
  const value = el("input", {type: "number", step: "any", value: s.value ?? "", "data-name": s.name});
  const row = el("div", {class: "row", id}, el("label", {title: s.description || s.name},
      s.name + (s.unit ? " [" + s.unit + "]" : "")), value);
  const range = [s.min, s.max].map(x => x === null || x === undefined ? "" : x.toPrecision(4));
  if (range.join("")) row.title = "range [" + range.join(", ") + "]";
  if (kind === "reference") {
    const ramp = el("input", {type: "number", step: "any", min: "0", value: "0", class: "ramp"});
    const step = el("button", {class: "apply"}, "Go");
    step.onclick = () => send({kind, name: s.name, value: parseFloat(value.value),
                               ramp_s: parseFloat(ramp.value) || 0});
    row.append(ramp, step);
  } else {
    const set = el("button", {class: "apply"}, "Set");
    set.onclick = () => send({kind, name: s.name, value: parseFloat(value.value)});
    row.append(set);
  }
  return row;
}

function makeCharts() {
  const info = live.info;
  const host = document.getElementById("plots");
  const width = Math.max(400, host.clientWidth - 10);
  for (const p of info.plots) {
    const series = [{label: "t [s]"}].concat(p.columns.map((c, k) => ({
      label: info.columns[c].name + (info.columns[c].unit ? " [" + info.columns[c].unit + "]" : ""),
      stroke: COLORS[k % COLORS.length], width: 1.5})));
    const div = el("div", {class: "plot"});
    host.append(div);
    const chart = new uPlot({title: p.title, width, height: 210, series,
      scales: {x: {time: false}},
      cursor: {drag: {x: true, y: false}},
      hooks: {setSelect: [u => { if (u.select.width > 0) live.zoomed = true; }]},
    }, [[]].concat(p.columns.map(() => [])), div);
    div.ondblclick = () => { live.zoomed = false; redraw(true); };
    live.charts.push({chart, columns: p.columns});
  }
}

function redraw(force) {
  if ((live.paused || live.zoomed) && !force) return;
  const n = live.t.length;
  if (!n) return;
  const tEnd = live.t[n - 1];
  for (const c of live.charts) {
    c.chart.setData([live.t].concat(c.columns.map(k => live.cols[k])), false);
    c.chart.setScale("x", {min: Math.max(live.t[0], tEnd - WINDOW_S), max: Math.max(tEnd, live.t[0] + 1e-9)});
  }
  live.updates++;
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
  const lat = s.latency_max_us > 0 ? `, wake-up latency ${s.latency_us.toFixed(0)} µs (max ${s.latency_max_us.toFixed(0)} µs)` : "";
  const st = document.getElementById("status");
  st.textContent = `t = ${s.time.toFixed(3)} s, ${s.periods} periods, ${s.missed} missed deadline(s)${lat}, ` +
                   `${s.state}${s.note ? ": " + s.note : ""}`;
  st.className = "state-" + s.state;
  if (s.state === "finished" || s.state === "stopping") document.getElementById("stop").disabled = true;
  if (s.state === "finished") live.ended = true;
}

function onOutcome(o) {
  const entry = live.outcomes[o.id] || {};
  entry.pending = false; entry.ok = o.ok; entry.text = o.text; entry.t = o.t;
  live.outcomes[o.id] = entry;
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
        document.getElementById("status").textContent = "not allowed";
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
    if (!live.ended) await sleep(1000);
  }
  document.getElementById("status").textContent += " (the run is over)";
}

async function main() {
  const r = await fetch("/api/info", {headers: auth(), cache: "no-store"});
  const info = await r.json();
  if (!r.ok) {
    say("not allowed: " + (info.error || ("HTTP " + r.status)), false);
    document.getElementById("status").textContent = "not allowed: open the URL with ?token=… that the terminal printed";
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
