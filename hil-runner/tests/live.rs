//! The live view in a real browser: headless Chromium (Debian's `chromium`, installed by the
//! bootstrap) opens the page of an emulated HIL run on the wall clock seconds after it began
//! and is sent its history, sees the plots update with signed full-precision ticks and legends
//! that show current values, lays out without horizontal scroll at 1280 and 1400 px, is refused
//! an out-of-range reference with a visible message, shows the reference in force after a step,
//! steps a reference and presses STOP; the run's results.csv logs the change and
//! card_final.json shows the card safe. A run that completes reads as finished, calmly, and one
//! a safety check stops as an alarm. And the server against bad and excessive input without a
//! browser.

mod common;

use common::{command, json, require_fmus};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// The run, its stderr lines as they come, the page's address and the run's token.
struct Run {
    child: Child,
    lines: mpsc::Receiver<String>,
    addr: String,
    token: String,
    /// The lines the run printed before the address.
    before: Vec<String>,
}

impl Run {
    /// The page's URL with the token, as the terminal printed it.
    fn url(&self) -> String {
        format!("http://{}/?token={}", self.addr, self.token)
    }

    /// The `Authorization` header of the run's token.
    fn bearer(&self) -> String {
        format!("Authorization: Bearer {}", self.token)
    }

    /// A command from a client that is no browser: the token and a JSON body.
    fn command(&self, body: &str) -> (u16, String) {
        request(
            &self.addr,
            "POST",
            "/api/command",
            &[&self.bearer(), "Content-Type: application/json"],
            body,
        )
    }

    /// A GET with the token.
    fn get(&self, path: &str) -> (u16, String) {
        request(&self.addr, "GET", path, &[&self.bearer()], "")
    }
}

/// Starts the binary with `args` (which serve a live view) and waits for its address.
fn spawn_live(args: &[&str]) -> Run {
    require_fmus();
    let mut child = command(args)
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .expect("hil-runner starts");
    let (tx, lines) = mpsc::channel();
    let err = child.stderr.take().unwrap();
    std::thread::spawn(move || {
        for line in BufReader::new(err).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut before = Vec::new();
    let (addr, token) = loop {
        let line = lines
            .recv_timeout(deadline.saturating_duration_since(Instant::now()))
            .unwrap_or_else(|_| panic!("the run names its live view: {before:?}"));
        if let Some(rest) = line.strip_prefix("live view: http://") {
            let (addr, token) = rest
                .split_once("/?token=")
                .unwrap_or_else(|| panic!("the URL carries the token: {line}"));
            break (addr.to_string(), token.to_string());
        }
        before.push(line);
    };
    Run {
        child,
        lines,
        addr,
        token,
        before,
    }
}

/// An emulated HIL run on the wall clock, watched live.
fn start_run(out: &Path, stop: &str) -> Run {
    spawn_live(&[
        "hil",
        "--device",
        "emulated",
        "--stop",
        stop,
        "--live",
        "127.0.0.1:0",
        "--no-plot",
        "--out",
        out.to_str().unwrap(),
    ])
}

fn wait_exit(run: &mut Run) -> (i32, String) {
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        if let Some(s) = run.child.try_wait().unwrap() {
            let rest: Vec<String> = run.lines.try_iter().collect();
            return (s.code().unwrap_or(-1), rest.join("\n"));
        }
        assert!(Instant::now() < deadline, "the run did not end");
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// Waits for a run the page stopped: exit 0 and the stop named; its results.csv's header
/// index of each of `columns` and its rows.
fn stopped_results(
    run: &mut Run,
    out: &Path,
    columns: &[&str],
) -> (Vec<usize>, Vec<csv::StringRecord>) {
    let (code, stderr) = wait_exit(run);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stderr.contains("stopped by the live view's STOP"),
        "{stderr}"
    );
    let mut r = csv::Reader::from_path(out.join("results.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let idx = columns
        .iter()
        .map(|name| {
            h.iter()
                .position(|c| c == *name)
                .unwrap_or_else(|| panic!("no column {name}"))
        })
        .collect();
    (idx, r.records().map(Result::unwrap).collect())
}

/// One HTTP/1.1 request on a fresh connection (Host: `addr`); the status and body.
fn http(addr: &str, method: &str, path: &str, body: &str) -> (u16, String) {
    request(addr, method, path, &[], body)
}

/// One HTTP/1.1 request with `headers` (Host: `addr` unless one is given); status and body.
fn request(addr: &str, method: &str, path: &str, headers: &[&str], body: &str) -> (u16, String) {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    let mut head = format!("{method} {path} HTTP/1.1\r\n");
    if !headers
        .iter()
        .any(|h| h.to_ascii_lowercase().starts_with("host:"))
    {
        head.push_str(&format!("Host: {addr}\r\n"));
    }
    for h in headers {
        head.push_str(&format!("{h}\r\n"));
    }
    write!(
        s,
        "{head}Content-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    )
    .unwrap();
    let mut reply = String::new();
    let _ = s.read_to_string(&mut reply);
    let status = reply
        .split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0);
    let body = reply
        .split_once("\r\n\r\n")
        .map(|(_, b)| b.to_string())
        .unwrap_or_default();
    (status, body)
}

fn chromium() -> PathBuf {
    ["/usr/bin/chromium", "/usr/bin/chromium-browser"]
        .iter()
        .map(PathBuf::from)
        .find(|p| p.is_file())
        .expect("headless Chromium (Debian package chromium) is missing: run scripts/bootstrap.sh")
}

/// A headless browser and a DevTools connection to one page.
struct Browser {
    child: Child,
    ws: tungstenite::WebSocket<tungstenite::stream::MaybeTlsStream<TcpStream>>,
    next: u64,
    _profile: tempfile::TempDir,
}

impl Browser {
    fn open(url: &str) -> Browser {
        let profile = tempfile::tempdir().unwrap();
        let mut child = std::process::Command::new(chromium())
            .args([
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--disable-dev-shm-usage",
                "--no-first-run",
                "--remote-debugging-port=0",
                "--window-size=1400,1000",
            ])
            .arg(format!("--user-data-dir={}", profile.path().display()))
            .arg("about:blank")
            .stderr(Stdio::piped())
            .stdout(Stdio::null())
            .spawn()
            .expect("chromium starts");
        let err = BufReader::new(child.stderr.take().unwrap());
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            for line in err.lines().map_while(Result::ok) {
                let _ = tx.send(line);
            }
        });
        let port = loop {
            let line = rx
                .recv_timeout(Duration::from_secs(60))
                .expect("chromium prints its DevTools address");
            if let Some(rest) = line.split("ws://127.0.0.1:").nth(1) {
                break rest.split('/').next().unwrap().to_string();
            }
        };
        let devtools = format!("127.0.0.1:{port}");
        let (code, body) = http(&devtools, "PUT", &format!("/json/new?{url}"), "");
        assert_eq!(code, 200, "{body}");
        let target: serde_json::Value = serde_json::from_str(&body).unwrap();
        let ws_url = target["webSocketDebuggerUrl"].as_str().unwrap().to_string();
        let (ws, _) = tungstenite::connect(ws_url.as_str()).expect("DevTools WebSocket");
        Browser {
            child,
            ws,
            next: 1,
            _profile: profile,
        }
    }

    /// One DevTools call; its result.
    fn call(&mut self, method: &str, params: serde_json::Value) -> serde_json::Value {
        let id = self.next;
        self.next += 1;
        let msg = serde_json::json!({"id": id, "method": method, "params": params});
        self.ws
            .send(tungstenite::Message::Text(msg.to_string().into()))
            .unwrap();
        loop {
            let m = self.ws.read().expect("DevTools answers");
            let Ok(t) = m.into_text() else { continue };
            let v: serde_json::Value = serde_json::from_str(&t).unwrap();
            if v["id"] == id {
                return v["result"].clone();
            }
        }
    }

    /// Evaluates `expr` in the page; its JSON value.
    fn eval(&mut self, expr: &str) -> serde_json::Value {
        let params = serde_json::json!({"expression": expr, "returnByValue": true,
            "awaitPromise": true});
        self.call("Runtime.evaluate", params)["result"]["value"].clone()
    }

    /// The page as a PNG.
    fn screenshot(&mut self, path: &Path) {
        let r = self.call(
            "Page.captureScreenshot",
            serde_json::json!({"format": "png"}),
        );
        let png = data_encoding::BASE64
            .decode(r["data"].as_str().expect("a screenshot").as_bytes())
            .unwrap();
        std::fs::write(path, png).unwrap();
    }

    /// Lays the page out at `width` x `height` CSS pixels, as a window of that size.
    fn viewport(&mut self, width: u32, height: u32) {
        self.call(
            "Emulation.setDeviceMetricsOverride",
            serde_json::json!({"width": width, "height": height, "deviceScaleFactor": 1,
                               "mobile": false}),
        );
        // Two frames: the resize observed and the plots redrawn at the new width.
        self.eval("new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))");
    }

    /// Waits until `expr` is true in the page.
    fn wait_for(&mut self, expr: &str, what: &str) {
        let deadline = Instant::now() + Duration::from_secs(30);
        while self.eval(&format!("!!({expr})")) != serde_json::Value::Bool(true) {
            assert!(Instant::now() < deadline, "the page never showed {what}");
            std::thread::sleep(Duration::from_millis(100));
        }
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// What the layout check finds wrong at the page's present size: a horizontal scrollbar, a
/// control row whose content overflows it, a button cut by its row or the window.
const LAYOUT_FAULTS: &str = "(() => {
  const faults = [];
  const root = document.documentElement;
  if (root.scrollWidth > root.clientWidth)
    faults.push(`horizontal scroll: ${root.scrollWidth} > ${root.clientWidth}`);
  for (const row of document.querySelectorAll('aside .row')) {
    if (row.scrollWidth > row.clientWidth + 1)
      faults.push(`${row.id} overflows: ${row.scrollWidth} > ${row.clientWidth}`);
    const r = row.getBoundingClientRect();
    for (const b of row.querySelectorAll('button')) {
      const q = b.getBoundingClientRect();
      if (q.right > r.right + 0.5 || q.right > root.clientWidth || b.scrollWidth > b.clientWidth + 1)
        faults.push(`${row.id}: its ${b.textContent} button is cut (${q.left}..${q.right} in ${r.left}..${r.right})`);
    }
  }
  for (const id of ['pause', 'stop']) {
    const q = document.getElementById(id).getBoundingClientRect();
    if (q.right > root.clientWidth) faults.push(`${id} is cut at ${q.right}`);
  }
  return faults;
})()";

/// The tick labels of the value axis of plot `k`, their splits, and how many of them do not
/// fit the axis (a label wider than the axis minus its ticks and gap is cut at the canvas's
/// edge, as the minus sign of "-19.96" was), measured in the axis's font.
fn ticks(k: usize) -> String {
    format!(
        "(() => {{
  const u = live.charts[{k}].chart, a = u.axes[1];
  const ctx = document.createElement('canvas').getContext('2d');
  ctx.font = a.font[0];
  const room = a._size - a.ticks.size - a.gap;
  const cut = a._values.filter(v => ctx.measureText(v).width / devicePixelRatio > room);
  return {{labels: a._values, splits: a._splits, cut, room}};
}})()"
    )
}

/// Every label is its split written exactly (to the step's decimals) with its sign, and none
/// is cut.
fn assert_signed_full_precision(t: &serde_json::Value) {
    let labels: Vec<&str> = t["labels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    let splits: Vec<f64> = t["splits"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!(labels.len() >= 3, "{t}");
    let step = (splits[1] - splits[0]).abs();
    for (label, split) in labels.iter().zip(&splits) {
        let x: f64 = label
            .parse()
            .unwrap_or_else(|_| panic!("a tick label {label:?} is no number: {t}"));
        assert!(
            (x - split).abs() < step * 1e-6,
            "{label} for the split {split}: {t}"
        );
        assert_eq!(
            label.starts_with('-'),
            *split < 0.0 && x != 0.0,
            "{label}'s sign: {t}"
        );
    }
    assert_eq!(t["cut"], serde_json::json!([]), "labels cut: {t}");
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus) and chromium; cargo xtask test runs it"]
fn a_browser_watches_the_run_changes_a_reference_and_stops_it_safely() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("live");
    let mut run = start_run(&out, "60");
    // The page opens seconds into the run: the stream's first event is the run's past.
    std::thread::sleep(Duration::from_secs(3));
    let mut b = Browser::open(&run.url());
    b.wait_for("window.live && live.charts.length >= 3", "its plots");
    b.wait_for("live.history > 0", "the run's history");
    let past = b.eval("[live.history, live.t[0], live.t[live.history - 1]]");
    let n = |v: &serde_json::Value, k: usize| v[k].as_f64().unwrap();
    // 50 rows a second from the run's start to the moment the page connected.
    assert!(
        n(&past, 0) >= 100.0 && n(&past, 1) < 0.1 && n(&past, 2) > 2.0,
        "a late page's history: {past}"
    );
    let rate = n(&past, 0) / (n(&past, 2) - n(&past, 1));
    assert!((rate - 50.0).abs() < 2.0, "{rate} rows a second: {past}");
    b.wait_for("live.samples > 50", "samples");
    let first = b.eval("[live.updates, live.t.length, live.t[live.t.length - 1]]");
    std::thread::sleep(Duration::from_millis(1500));
    let later = b.eval("[live.updates, live.t.length, live.t[live.t.length - 1]]");
    assert!(
        n(&later, 0) > n(&first, 0) + 5.0,
        "the plots did not redraw: {first} {later}"
    );
    assert!(
        n(&later, 2) > n(&first, 2) + 0.5,
        "time did not advance: {first} {later}"
    );

    // No horizontal scroll, no cut button at 1400 and at 1280 x 800; STOP stays on its row.
    let stop_top = "document.getElementById('stop').getBoundingClientRect().top";
    let mut stop_at = Vec::new();
    for (w, h) in [(1400, 1000), (1280, 800)] {
        b.viewport(w, h);
        assert_eq!(b.eval(LAYOUT_FAULTS), serde_json::json!([]), "at {w} px");
        stop_at.push((w, h, b.eval(stop_top)));
    }

    // The elevation's ticks: the plant lies on its lower stop (about -45 deg), each label
    // signed and whole. Zoomed to the 0.04 deg a late page once autoscaled to, still whole.
    assert_signed_full_precision(&b.eval(&ticks(0)));
    b.eval("document.getElementById('pause').click()");
    b.eval("live.charts[0].chart.setScale('y', {min: -19.99, max: -19.95})");
    let narrow = b.eval(&ticks(0));
    assert_signed_full_precision(&narrow);
    assert!(
        narrow["labels"]
            .as_array()
            .unwrap()
            .iter()
            .any(|l| l.as_str().unwrap().starts_with("-19.9")),
        "{narrow}"
    );
    b.eval("document.getElementById('pause').click()");

    // Out of range: refused on the page, visibly, and nothing reaches the loop.
    b.eval(
        "(() => { const r = document.getElementById('src-psi_ref');
                  r.querySelector('input').value = '1000'; r.querySelector('button').click(); })()",
    );
    b.wait_for(
        "document.getElementById('messages').textContent.includes('outside its range')",
        "the refusal",
    );
    // A step of the azimuth reference sent by another client: the page's field shows it (the
    // value in force, not the table's first, 0).
    let (code, reply) = run.command(r#"{"kind": "reference", "name": "phi_ref", "value": -30}"#);
    assert_eq!(code, 202, "{reply}");
    b.wait_for(
        "document.querySelector('#src-phi_ref input').value === '-30'",
        "the azimuth reference in force",
    );
    // A step of the elevation reference to 10 degrees, applied by the loop.
    b.eval(
        "(() => { const r = document.getElementById('src-psi_ref');
                  r.querySelector('input').value = '10'; r.querySelector('button').click(); })()",
    );
    b.wait_for(
        "Object.values(live.outcomes).some(o => o.ok && o.text.includes('psi_ref steps to'))",
        "the change applied",
    );
    // The legends show the latest values (the cursor is off the plots): the references as
    // set, the angle as last sampled, no "--".
    let legend = "(() => { const v = {};
        live.charts.forEach((c, k) => c.chart.root.querySelectorAll('.u-series').forEach(s => {
          const l = s.querySelector('.u-label'), x = s.querySelector('.u-value');
          if (l && x) v[l.textContent] = x.textContent; }));
        return v; })()";
    b.wait_for(
        "document.querySelector('#src-psi_ref input').value === '10'",
        "the elevation reference in force",
    );
    std::thread::sleep(Duration::from_millis(300));
    let shown = b.eval(legend);
    assert_eq!(shown["psi_ref [deg]"], "10", "{shown}");
    assert_eq!(shown["phi_ref [deg]"], "-30", "{shown}");
    assert!(
        shown.as_object().unwrap().values().all(|v| v != "--"),
        "{shown}"
    );
    let psi: f64 = shown["plant.psi [deg]"].as_str().unwrap().parse().unwrap();
    assert!((-50.0..15.0).contains(&psi), "{shown}");
    // LIVE_SCREENSHOT=FILE: the page a few seconds after the change (the README's picture).
    if let Some(path) = std::env::var_os("LIVE_SCREENSHOT") {
        b.viewport(1400, 1000);
        std::thread::sleep(Duration::from_secs(4));
        b.screenshot(Path::new(&path));
        b.viewport(1280, 800);
    }
    b.eval("document.getElementById('stop').click()");
    b.wait_for(
        "live.state === 'stopping' || live.state === 'finished'",
        "the stop",
    );
    // A stop that was asked for reads as such: no alarm; and STOP kept its place.
    b.wait_for("live.end", "how the run ended");
    let end = b.eval(
        "[live.end.kind, document.getElementById('state').textContent,
          getComputedStyle(document.getElementById('alarm')).display]",
    );
    assert_eq!(
        end,
        serde_json::json!(["stopped", "stopped", "none"]),
        "{end}"
    );
    for (w, h, top) in stop_at {
        b.viewport(w, h);
        assert_eq!(b.eval(stop_top), top, "STOP moved at {w} px");
        assert_eq!(
            b.eval(LAYOUT_FAULTS),
            serde_json::json!([]),
            "at {w} px, ended"
        );
    }
    // results.csv: each change in its row (the azimuth's, then the elevation's), the
    // elevation reference at 10° from there on; the run ended well before its 60 s.
    let (c, rows) = stopped_results(&mut run, &out, &["time", "psi_ref", "live_change"]);
    let (t, psi_ref, change) = (c[0], c[1], c[2]);
    let logged: Vec<&csv::StringRecord> = rows.iter().filter(|x| !x[change].is_empty()).collect();
    assert_eq!(logged.len(), 2, "{logged:?}");
    assert!(
        logged[0][change].contains("phi_ref steps to -0.523598775598"),
        "{:?}",
        logged[0]
    );
    assert!(
        logged[1][change].contains("psi_ref steps to 0.1745329251"),
        "{:?}",
        logged[1]
    );
    let at: f64 = logged[1][t].parse().unwrap();
    let ten = 10f64.to_radians();
    for x in rows.iter().filter(|x| x[t].parse::<f64>().unwrap() >= at) {
        assert!(
            (x[psi_ref].parse::<f64>().unwrap() - ten).abs() < 1e-12,
            "{x:?}"
        );
    }
    let end: f64 = rows.last().unwrap()[t].parse().unwrap();
    assert!(end > at && end < 59.0, "the run went on to {end} s");
    let card = json(&out.join("card_final.json"));
    assert_eq!(card["card"]["dacen"], false, "{card}");
    for d in card["card"]["dac"].as_array().unwrap() {
        assert_eq!(d["output_volts"].as_f64(), Some(0.0), "{card}");
    }
}

/// The page's end of a run: the `end` object, the state badge's words and colour, and
/// whether the alarm banner shows, with its text.
const ENDING: &str =
    "(() => { const st = document.getElementById('state'), al = document.getElementById('alarm');
  return {kind: live.end.kind, state: st.textContent, badge: getComputedStyle(st).backgroundColor,
          alarm: getComputedStyle(al).display !== 'none', alarm_text: al.textContent,
          status: document.getElementById('status').textContent}; })()";

/// A run that reaches its stop time ends calmly: "finished", a green badge, no alarm. One that
/// a safety check stops (a spurious encoder jump) ends in a red banner headed SAFETY STOP.
#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus) and chromium; cargo xtask test runs it"]
fn a_completed_run_reads_as_finished_and_a_safety_stop_as_an_alarm() {
    let dir = tempfile::tempdir().unwrap();
    // The browser first, so that it is up before the short runs end.
    let mut b = Browser::open("about:blank");
    let out = dir.path().join("complete");
    let mut run = start_run(&out, "4");
    b.call("Page.navigate", serde_json::json!({"url": run.url()}));
    b.wait_for("window.live && live.end", "the run's end");
    let (code, stderr) = wait_exit(&mut run);
    assert_eq!(code, 0, "{stderr}");
    let end = b.eval(ENDING);
    assert_eq!(end["kind"], "complete", "{end}");
    assert_eq!(end["state"], "finished", "{end}");
    assert_eq!(end["badge"], "rgb(226, 243, 228)", "a calm green: {end}");
    assert_eq!(end["alarm"], false, "{end}");
    let status = end["status"].as_str().unwrap();
    let t: f64 = status
        .strip_prefix("the run is complete · t = ")
        .and_then(|r| r.split(' ').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("{end}"));
    assert!((t - 4.0).abs() < 0.01, "{end}");

    let out = dir.path().join("safety");
    let mut run = spawn_live(&[
        "hil",
        "--device",
        "emulated",
        "--stop",
        "20",
        "--fault",
        "encoder-jump@3",
        "--live",
        "127.0.0.1:0",
        "--no-plot",
        "--out",
        out.to_str().unwrap(),
    ]);
    b.call("Page.navigate", serde_json::json!({"url": run.url()}));
    b.wait_for("window.live && live.end", "the run's end");
    let (code, stderr) = wait_exit(&mut run);
    assert_eq!(code, 2, "{stderr}");
    let end = b.eval(ENDING);
    assert_eq!(end["kind"], "alarm", "{end}");
    assert_eq!(end["state"], "SAFETY STOP", "{end}");
    assert_eq!(end["badge"], "rgb(187, 0, 0)", "{end}");
    assert_eq!(end["alarm"], true, "{end}");
    let text = end["alarm_text"].as_str().unwrap();
    assert!(
        text.starts_with("SAFETY STOP") && text.contains("safety stop:"),
        "{end}"
    );
    // The banner says what the run's log says.
    let card = json(&out.join("card_final.json"));
    let why = card["stop_reason"].as_str().unwrap();
    assert!(why.starts_with("safety stop: "), "{card}");
    assert!(text.contains(why), "{text} / {why}");
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn bad_commands_floods_and_a_second_page_leave_the_run_going() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("robust");
    let mut run = start_run(&out, "6");
    let addr = run.addr.clone();
    let (code, info) = run.get("/api/info");
    assert_eq!(code, 200);
    let info: serde_json::Value = serde_json::from_str(&info).unwrap();
    assert!(
        info["sources"]
            .as_array()
            .unwrap()
            .iter()
            .any(|s| s["name"] == "psi_ref")
    );
    let tunable: Vec<&str> = info["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert!(tunable.contains(&"controller.u1_max"), "{tunable:?}");
    for (body, want) in [
        ("{not json", "not a JSON command"),
        (r#"{"kind": "launch"}"#, "unknown command kind 'launch'"),
        (
            r#"{"kind": "parameter", "name": "controller.Ts", "value": 1}"#,
            "no tunable parameter",
        ),
        (
            r#"{"kind": "reference", "name": "psi_ref", "value": "x"}"#,
            "not a number",
        ),
        (
            r#"{"kind": "reference", "name": "psi_ref", "value": 5, "ramp_s": -1}"#,
            "ramp time",
        ),
    ] {
        let (code, reply) = run.command(body);
        assert_eq!(code, 400, "{body}: {reply}");
        assert!(reply.contains(want), "{body}: {reply}");
    }
    let (code, _) = run.command(&"x".repeat(10_000));
    assert_eq!(code, 413);
    // A client that announces a body and stalls holds up nobody: the next command is taken.
    let mut stalled = TcpStream::connect(&addr).unwrap();
    write!(
        stalled,
        "POST /api/command HTTP/1.1\r\nHost: {addr}\r\n{}\r\nContent-Type: application/json\r\n\
         Content-Length: 500\r\n\r\n{{\"kind\"",
        run.bearer()
    )
    .unwrap();
    let (code, reply) =
        run.command(r#"{"kind": "parameter", "name": "controller.u1_max", "value": 1}"#);
    assert_eq!(code, 202, "{reply}");
    // Two pages' streams at once.
    let mut pages: Vec<TcpStream> = (0..2)
        .map(|_| {
            let mut s = TcpStream::connect(&addr).unwrap();
            write!(
                s,
                "GET /events HTTP/1.1\r\nHost: {addr}\r\n{}\r\n\r\n",
                run.bearer()
            )
            .unwrap();
            s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
            s
        })
        .collect();
    for p in &mut pages {
        let mut buf = [0u8; 4096];
        let n = p.read(&mut buf).unwrap();
        assert!(String::from_utf8_lossy(&buf[..n]).contains("text/event-stream"));
    }
    // A flood: the first burst goes through, the rest is refused as too many.
    let body = r#"{"kind": "parameter", "name": "controller.u1_max", "value": 1}"#;
    let codes: Vec<u16> = (0..40).map(|_| run.command(body).0).collect();
    assert!(
        codes.iter().filter(|&&c| c == 202).count() >= 5,
        "{codes:?}"
    );
    assert!(codes.contains(&429), "{codes:?}");
    drop(pages);
    drop(stalled);
    let (code, stderr) = wait_exit(&mut run);
    assert_eq!(code, 0, "{stderr}");
    let m = json(&out.join("metrics.json"));
    // Every period ran: 6 s at 1 ms.
    assert_eq!(m["hil"]["periods"], 6000, "{m}");
    assert_eq!(m["hil"]["stop_reason"], "completed");
    // After the run: nothing listens any more.
    assert!(
        TcpStream::connect(&addr).is_err(),
        "the server outlived the run"
    );
}

/// `simulate --realtime --live`: the co-simulation at wall-clock speed takes a tunable
/// parameter from the page's API (logged in results.csv and binding from the next sample) and
/// ends at STOP with status 0.
#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn simulate_realtime_takes_changes_and_stops_from_the_live_view() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sim");
    // Served on every address, with a fixed token, a public view and one more host name.
    let token = "0123456789abcdef0123456789abcdef-fixed";
    let token_file = dir.path().join("token");
    std::fs::write(&token_file, format!("{token}\n")).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&token_file, std::fs::Permissions::from_mode(0o644)).unwrap();
    let mut run = spawn_live(&[
        "simulate",
        "--realtime",
        "--stop",
        "20",
        "--live",
        "0.0.0.0:0",
        "--live-token",
        token_file.to_str().unwrap(),
        "--live-public-view",
        "--live-allow-host",
        "rig.example",
        "--no-plot",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(run.token, token);
    let said = run.before.join("\n");
    assert!(
        said.contains("is served to every network this machine is on")
            && said.contains("can watch the run")
            && said.contains("SSH tunnel"),
        "{said}"
    );
    assert!(
        said.contains("other users can read it"),
        "a 0644 token file: {said}"
    );
    // Watching needs no token now; steering still does. The named host and any IP literal
    // (which no rebinding can forge) are this server; another name is not.
    let port = run.addr.rsplit(':').next().unwrap().to_string();
    for host in ["rig.example", "10.1.2.3", "localhost"] {
        let h = format!("Host: {host}:{port}");
        let (code, body) = request(&run.addr, "GET", "/api/info", &[&h], "");
        assert_eq!(code, 200, "{host}: {body}");
    }
    let h = format!("Host: other.example:{port}");
    assert_eq!(request(&run.addr, "GET", "/api/info", &[&h], "").0, 421);
    let (code, body) = request(
        &run.addr,
        "POST",
        "/api/command",
        &["Content-Type: application/json"],
        r#"{"kind": "stop"}"#,
    );
    assert_eq!(code, 401, "{body}");
    std::thread::sleep(Duration::from_millis(1500));
    let (code, reply) =
        run.command(r#"{"kind": "parameter", "name": "controller.u1_max", "value": 0.3}"#);
    assert_eq!(code, 202, "{reply}");
    std::thread::sleep(Duration::from_millis(1000));
    let (code, reply) = run.command(r#"{"kind": "stop"}"#);
    assert_eq!(code, 202, "{reply}");
    let (c, rows) = stopped_results(&mut run, &out, &["time", "controller.u1", "live_change"]);
    let (t, u1, change) = (c[0], c[1], c[2]);
    let k = rows
        .iter()
        .position(|x| x[change].contains("controller.u1_max = 0.3"))
        .expect("the change is logged");
    let at: f64 = rows[k][t].parse().unwrap();
    assert!(at > 1.0 && at < 5.0, "applied at {at} s");
    // The controller samples every 1 ms: from the row after the change's, u1 ≤ 0.3.
    for x in &rows[k + 1..] {
        assert!(x[u1].parse::<f64>().unwrap() <= 0.3 + 1e-12, "{x:?}");
    }
    let end: f64 = rows.last().unwrap()[t].parse().unwrap();
    assert!(end < 19.0, "the run went on to {end} s");
}

/// On the virtual clock the summary has no wake-up latency, and the built-in loop's variables
/// the card cannot provide are not warned about.
#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn a_virtual_clock_run_prints_no_latency_and_no_warnings_nobody_asked_for() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("v");
    let o = command(&[
        "hil",
        "--device",
        "emulated",
        "--stop",
        "1",
        "--no-plot",
        "--out",
        out.to_str().unwrap(),
    ])
    .output()
    .unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert!(o.status.success(), "{stderr}");
    assert!(
        stdout.contains("on the virtual clock (no wake-up latency"),
        "{stdout}"
    );
    assert!(
        !stdout.contains("latency p50") && !stdout.contains("latency p99"),
        "{stdout}"
    );
    assert!(!stderr.to_lowercase().contains("warn"), "{stderr}");
}

/// A web site of another origin (another port of this machine) whose page tries every way a
/// page can send the live view a command without its token: "simple" cross-origin POSTs in
/// `no-cors` mode (text/plain, form-urlencoded and multipart bodies: a reference step, a
/// parameter, STOP), a CORS JSON POST, a read of the run's data, and a form POST into a frame.
/// Returns its address; it serves until the test ends.
fn hostile_site(live: &str) -> String {
    let page = format!(
        r#"<!doctype html><html><body>
<iframe name="sink" style="display:none"></iframe>
<form id="f" method="POST" action="http://{live}/api/command" enctype="text/plain" target="sink">
<input name='{{"kind":"parameter","name":"controller.u1_max","value":0.4,"x":"' value='"}}'>
</form>
<script>
window.attempts = {{done: false, results: []}};
const target = "http://{live}/api/command";
const tries = [
  ["text/plain", '{{"kind":"parameter","name":"controller.u1_max","value":0.5}}'],
  ["application/x-www-form-urlencoded", '{{"kind":"reference","name":"psi_ref","value":40}}'],
  ["multipart/form-data; boundary=x", '{{"kind":"stop"}}'],
  ["text/plain", '{{"kind":"stop"}}'],
];
async function go() {{
  for (const [type, body] of tries) {{
    try {{
      await fetch(target, {{mode: "no-cors", method: "POST", headers: {{"Content-Type": type}}, body}});
      attempts.results.push("sent " + type);
    }} catch (e) {{ attempts.results.push("failed " + type + ": " + e); }}
  }}
  try {{
    const r = await fetch(target, {{method: "POST", headers: {{"Content-Type": "application/json"}},
                                   body: '{{"kind":"stop"}}'}});
    attempts.results.push("cors answered " + r.status);
  }} catch (e) {{ attempts.results.push("cors blocked"); }}
  try {{
    const r = await fetch("http://{live}/api/info");
    attempts.results.push("info answered " + r.status);
  }} catch (e) {{ attempts.results.push("info blocked"); }}
  document.getElementById("f").submit();
  await new Promise(r => setTimeout(r, 1500));
  attempts.done = true;
}}
go();
</script></body></html>"#
    );
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap().to_string();
    std::thread::spawn(move || {
        for stream in listener.incoming() {
            let Ok(mut s) = stream else { continue };
            let mut buf = [0u8; 4096];
            let _ = s.read(&mut buf);
            let _ = write!(
                s,
                "HTTP/1.1 200 OK\r\nContent-Type: text/html\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{page}",
                page.len()
            );
        }
    });
    addr
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus) and chromium; cargo xtask test runs it"]
fn a_page_of_another_origin_cannot_steer_or_stop_the_run_but_the_operators_page_can() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("hostile");
    let mut run = start_run(&out, "40");
    let site = hostile_site(&run.addr);
    let mut b = Browser::open(&format!("http://{site}/"));
    b.wait_for(
        "window.attempts && attempts.done",
        "the hostile page's attempts",
    );
    let seen = b.eval("attempts.results");
    // The no-cors requests went out (the browser sends them; their answers are opaque), the
    // CORS ones were stopped by the browser: no preflight is ever granted.
    let seen: Vec<&str> = seen
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(
        seen.iter().filter(|r| r.starts_with("sent ")).count(),
        4,
        "{seen:?}"
    );
    assert!(
        seen.contains(&"cors blocked") && seen.contains(&"info blocked"),
        "{seen:?}"
    );
    // The server saw them and said why it refused, once per kind.
    let mut log = run.before.clone();
    let deadline = Instant::now() + Duration::from_secs(5);
    while Instant::now() < deadline
        && !(log.iter().any(|l| l.contains("(origin)"))
            && log.iter().any(|l| l.contains("(preflight)")))
    {
        if let Ok(l) = run.lines.recv_timeout(Duration::from_millis(200)) {
            log.push(l);
        }
    }
    let origin: Vec<&String> = log.iter().filter(|l| l.contains("(origin)")).collect();
    assert_eq!(origin.len(), 1, "logged once: {log:#?}");
    assert!(origin[0].contains(&format!("http://{site}")), "{origin:?}");
    assert!(log.iter().any(|l| l.contains("(preflight)")), "{log:#?}");
    assert_eq!(
        run.child.try_wait().unwrap(),
        None,
        "a foreign page stopped the run"
    );

    // The operator's page, with the token, still steers and stops it.
    b.call("Page.navigate", serde_json::json!({"url": run.url()}));
    b.wait_for(
        "window.live && live.charts.length >= 3 && live.samples > 50",
        "its plots",
    );
    // The token left the address bar once read.
    assert_eq!(
        b.eval("location.search"),
        "",
        "the token stays in the address bar"
    );
    b.eval(
        "(() => { const r = document.getElementById('src-psi_ref');
                  r.querySelector('input').value = '10'; r.querySelector('button').click(); })()",
    );
    b.wait_for(
        "Object.values(live.outcomes).some(o => o.ok && o.text.includes('psi_ref steps to'))",
        "the change applied",
    );
    b.eval("document.getElementById('stop').click()");
    let (c, rows) = stopped_results(&mut run, &out, &["time", "controller.u1", "live_change"]);
    let logged: Vec<&str> = rows
        .iter()
        .map(|x| &x[c[2]])
        .filter(|x| !x.is_empty())
        .collect();
    // Only the operator's change: none of u1_max = 0.5 / 0.4, psi_ref = 40°.
    assert_eq!(logged.len(), 1, "{logged:?}");
    assert!(
        logged[0].contains("psi_ref steps to 0.1745329251"),
        "{logged:?}"
    );
    // u1 was never capped at 0.4 or 0.5 (the default limit is 1): it went above them.
    assert!(
        rows.iter().any(|x| x[c[1]].parse::<f64>().unwrap() > 0.55),
        "u1 stayed low, as if a foreign u1_max had been applied"
    );
}

/// `curl`, one case per header: what a foreign page or a rebinding name could send.
fn curl(args: &[&str]) -> (u16, String) {
    let o = std::process::Command::new("curl")
        .args([
            "-s",
            "-S",
            "--max-time",
            "10",
            "-o",
            "-",
            "-w",
            "\n%{http_code}",
        ])
        .args(args)
        .output()
        .expect("curl runs");
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let (body, code) = text.rsplit_once('\n').unwrap_or(("", "0"));
    (code.trim().parse().unwrap_or(0), body.to_string())
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn every_request_without_the_token_or_from_a_foreign_origin_or_host_is_refused_naming_why() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("headers");
    let mut run = start_run(&out, "6");
    let base = format!("http://{}", run.addr);
    let cmd = format!("{base}/api/command");
    let auth = run.bearer();
    let evil_host = format!(
        "Host: evil.example:{}",
        run.addr.rsplit(':').next().unwrap()
    );
    let u1 = r#"{"kind":"parameter","name":"controller.u1_max","value":0.5}"#;
    let psi = r#"{"kind":"reference","name":"psi_ref","value":40}"#;
    let stop = r#"{"kind":"stop"}"#;
    let (page, info, events) = (
        format!("{base}/"),
        format!("{base}/api/info"),
        format!("{base}/events"),
    );
    let info_query = format!("{base}/api/info?token={}", run.token);
    let cases: Vec<(Vec<&str>, u16, &str)> = vec![
        // Cross-site "simple" POSTs: any page can make a browser send these.
        (
            vec![
                "-H",
                "Origin: http://evil.example",
                "-H",
                "Content-Type: text/plain",
                "--data",
                u1,
                &cmd,
            ],
            403,
            "another page's origin",
        ),
        (
            vec![
                "-H",
                "Origin: http://evil.example",
                "-H",
                "Content-Type: application/x-www-form-urlencoded",
                "--data",
                psi,
                &cmd,
            ],
            403,
            "origin",
        ),
        (
            vec!["-H", "Origin: http://evil.example", "-F", "a=b", &cmd],
            403,
            "origin",
        ),
        (
            vec![
                "-H",
                "Origin: http://evil.example",
                "-H",
                "Content-Type: text/plain",
                "--data",
                stop,
                &cmd,
            ],
            403,
            "origin",
        ),
        // Even with the token, a command is JSON only.
        (
            vec![
                "-H",
                &auth,
                "-H",
                "Content-Type: text/plain",
                "--data",
                u1,
                &cmd,
            ],
            415,
            "application/json",
        ),
        (
            vec![
                "-H",
                &auth,
                "-H",
                "Content-Type: application/x-www-form-urlencoded",
                "--data",
                stop,
                &cmd,
            ],
            415,
            "application/json",
        ),
        // DNS rebinding: a foreign name for this address.
        (vec!["-H", &evil_host, &page], 421, "not this server's name"),
        (
            vec!["-H", &evil_host, "-H", &auth, &info],
            421,
            "--live-allow-host",
        ),
        (
            vec!["-H", &evil_host, "-H", &auth, &events],
            421,
            "evil.example",
        ),
        (
            vec![
                "-H",
                &evil_host,
                "-H",
                &auth,
                "-H",
                "Content-Type: application/json",
                "--data",
                stop,
                &cmd,
            ],
            421,
            "evil.example",
        ),
        // No token, a wrong one, the token in the query instead of the header.
        (vec![&info], 401, "no token"),
        (vec![&events], 401, "no token"),
        (
            vec!["-H", "Content-Type: application/json", "--data", stop, &cmd],
            401,
            "steering the run needs the run's token",
        ),
        (
            vec![
                "-H",
                "Authorization: Bearer 0123456789abcdef0123456789abcdef",
                "-H",
                "Content-Type: application/json",
                "--data",
                stop,
                &cmd,
            ],
            401,
            "a wrong token",
        ),
        (vec![&info_query], 401, "no token"),
        // A preflight is never granted.
        (
            vec![
                "-X",
                "OPTIONS",
                "-H",
                "Origin: http://evil.example",
                "-H",
                "Access-Control-Request-Method: POST",
                &cmd,
            ],
            403,
            "cross-origin",
        ),
    ];
    for (args, code, why) in &cases {
        let (got, body) = curl(args);
        assert_eq!(got, *code, "{args:?}: {body}");
        assert!(body.contains(why), "{args:?}: {body}");
        assert!(!body.contains("Access-Control-Allow"), "{body}");
    }
    // The page itself (nothing secret) needs no token but a right Host, and forbids framing.
    let o = std::process::Command::new("curl")
        .args(["-s", "-i", &format!("{base}/")])
        .output()
        .unwrap();
    let page = String::from_utf8_lossy(&o.stdout);
    assert!(page.starts_with("HTTP/1.1 200"), "{page}");
    assert!(
        page.contains("frame-ancestors 'none'") && page.contains("Referrer-Policy: no-referrer"),
        "{page}"
    );
    let (code, licence) = curl(&[&format!("{base}/licenses")]);
    assert_eq!(code, 200);
    assert!(
        licence.contains("MIT") && licence.contains("Leon Sorokin"),
        "{licence}"
    );
    // With the token the API answers.
    let (code, info) = curl(&["-H", &auth, &format!("{base}/api/info")]);
    assert_eq!(code, 200, "{info}");
    assert!(info.contains("psi_ref"), "{info}");
    // Nothing was applied, the run went on to its end, and each kind of refusal was logged once.
    let (code, stderr) = wait_exit(&mut run);
    assert_eq!(code, 0, "{stderr}");
    let m = json(&out.join("metrics.json"));
    assert_eq!(m["hil"]["periods"], 6000, "{m}");
    let mut r = csv::Reader::from_path(out.join("results.csv")).unwrap();
    let k = r
        .headers()
        .unwrap()
        .iter()
        .position(|h| h == "live_change")
        .unwrap();
    assert!(
        r.records().all(|x| x.unwrap()[k].is_empty()),
        "a refused command was applied"
    );
    let log = format!("{}\n{stderr}", run.before.join("\n"));
    for kind in [
        "(origin)",
        "(content-type)",
        "(host)",
        "(token)",
        "(preflight)",
    ] {
        assert_eq!(log.matches(kind).count(), 1, "{kind} logged once: {log}");
    }
}

/// The loop process of a supervised `hil` run (the supervisor's child).
fn loop_pid(supervisor: u32) -> u32 {
    let children =
        std::fs::read_to_string(format!("/proc/{supervisor}/task/{supervisor}/children"))
            .unwrap_or_default();
    children
        .split_whitespace()
        .next()
        .and_then(|p| p.parse().ok())
        .expect("the loop process")
}

/// A figure of /proc/PID/status in kB (`VmHWM`: the peak resident set).
fn status_kb(pid: u32, key: &str) -> Option<u64> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = s.lines().find(|l| l.starts_with(key))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn floods_of_headers_and_stalled_pages_leave_the_loop_bounded_and_every_period_run() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("flood");
    let mut run = start_run(&out, "20");
    let pid = loop_pid(run.child.id());
    std::thread::sleep(Duration::from_millis(1500));
    let before = status_kb(pid, "VmHWM:").expect("the loop's peak memory");
    let addr = run.addr.clone();
    let mut attackers = Vec::new();
    // Three clients that send 64 MB header lines.
    for _ in 0..3 {
        let addr = addr.clone();
        attackers.push(std::thread::spawn(move || {
            let mut s = TcpStream::connect(&addr).unwrap();
            let _ = write!(s, "GET / HTTP/1.1\r\nHost: {addr}\r\nX-Flood: ");
            let chunk = vec![b'a'; 1 << 20];
            let mut sent = 0usize;
            while sent < 64 << 20 && s.write_all(&chunk).is_ok() {
                sent += chunk.len();
            }
            sent
        }));
    }
    // Twelve pages that open the event stream and never read it, and forty clients that send
    // their request a byte a second.
    let bearer = run.bearer();
    let stalled: Vec<TcpStream> = (0..12)
        .map(|_| {
            let mut s = TcpStream::connect(&addr).unwrap();
            write!(
                s,
                "GET /events HTTP/1.1\r\nHost: {addr}\r\n{bearer}\r\n\r\n"
            )
            .unwrap();
            s
        })
        .collect();
    let slow: Vec<TcpStream> = (0..40)
        .map(|_| {
            let mut s = TcpStream::connect(&addr).unwrap();
            let _ = s.write_all(b"G");
            s
        })
        .collect();
    for a in attackers {
        let sent = a.join().unwrap();
        // The server stopped reading at its limit and closed: far less than 64 MB went in.
        assert!(
            sent < 16 << 20,
            "the server read {sent} bytes of one header"
        );
    }
    // The stalled pages are let go: a new page gets its stream within seconds.
    let deadline = Instant::now() + Duration::from_secs(15);
    loop {
        let (code, _) = {
            let mut s = TcpStream::connect(&addr).unwrap();
            s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
            write!(
                s,
                "GET /events HTTP/1.1\r\nHost: {addr}\r\n{bearer}\r\n\r\n"
            )
            .unwrap();
            let mut buf = [0u8; 256];
            let n = s.read(&mut buf).unwrap_or(0);
            let head = String::from_utf8_lossy(&buf[..n]).into_owned();
            (
                head.split_whitespace()
                    .nth(1)
                    .and_then(|c| c.parse::<u16>().ok())
                    .unwrap_or(0),
                head,
            )
        };
        if code == 200 {
            break;
        }
        assert_eq!(code, 503, "a new page while the slots are held");
        assert!(
            Instant::now() < deadline,
            "the stalled pages kept every slot"
        );
        std::thread::sleep(Duration::from_millis(500));
    }
    // The peak resident memory of the loop process while the flood went on.
    let mut peak = before;
    while run.child.try_wait().unwrap().is_none() {
        match status_kb(pid, "VmHWM:") {
            Some(kb) => peak = peak.max(kb),
            None => break,
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    drop(stalled);
    drop(slow);
    let (code, stderr) = wait_exit(&mut run);
    assert_eq!(code, 0, "{stderr}");
    let grew_mb = (peak.saturating_sub(before)) as f64 / 1024.0;
    eprintln!(
        "loop process: peak resident memory {before} kB before the flood, {peak} kB during it"
    );
    assert!(
        grew_mb < 40.0,
        "the loop process grew by {grew_mb:.1} MB under the flood"
    );
    let m = json(&out.join("metrics.json"));
    assert_eq!(m["hil"]["periods"], 20000, "{m}");
    assert_eq!(m["hil"]["stop_reason"], "completed");
}

/// Every file of `dir` with its bytes.
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| e.file_type().unwrap().is_file())
        .map(|e| {
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    files.sort();
    files
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn a_run_that_is_refused_leaves_the_earlier_results_as_they_were() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let busy = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let busy = busy.local_addr().unwrap().to_string();
    let _held = std::net::TcpListener::bind(&busy).ok();
    let run = |args: &[&str]| command(args).output().unwrap();

    // simulate: results, metrics and run.json of a finished run.
    let sim = dir.path().join("sim");
    let d = sim.to_str().unwrap();
    let o = run(&["simulate", "--stop", "2", "--out", d]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let kept = snapshot(&sim);
    assert!(
        kept.iter().any(|(n, _)| n == "results.csv") && kept.iter().any(|(n, _)| n == "run.json")
    );
    let busy_live = format!("--live={busy}");
    for (live, why) in [
        ("--live=127.0.0.1:99999", "not an address"),
        ("--live=nonsense", "not an address"),
        ("--live=", "not an address"),
        (busy_live.as_str(), "cannot listen there"),
    ] {
        let o = run(&[
            "simulate",
            "--realtime",
            live,
            "--stop",
            "2",
            "--no-plot",
            "--out",
            d,
        ]);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{live}: {stderr}");
        assert!(stderr.contains(why), "{live}: {stderr}");
        assert!(snapshot(&sim) == kept, "{live} changed {d}");
    }

    // hil: the same, and card_final.json too.
    let hil = dir.path().join("hil");
    let d = hil.to_str().unwrap();
    let o = run(&[
        "hil",
        "--device",
        "emulated",
        "--stop",
        "1",
        "--no-plot",
        "--out",
        d,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let kept = snapshot(&hil);
    assert!(kept.iter().any(|(n, _)| n == "card_final.json"), "{kept:?}");
    for (args, why) in [
        (vec![busy_live.as_str()], "cannot listen there"),
        (
            vec!["--wiring", "/nonexistent/wiring.toml"],
            "/nonexistent/wiring.toml",
        ),
        (vec!["--fault", "bogus@1"], "bogus"),
    ] {
        let mut all = vec![
            "hil",
            "--device",
            "emulated",
            "--stop",
            "1",
            "--no-plot",
            "--out",
            d,
        ];
        all.extend(&args);
        let o = run(&all);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(stderr.contains(why), "{args:?}: {stderr}");
        assert!(snapshot(&hil) == kept, "{args:?} changed {d}");
    }
}
