//! The live view in a real browser: headless Chromium (Debian's `chromium`, installed by the
//! bootstrap) opens the page of an emulated HIL run on the wall clock, sees the plots update,
//! is refused an out-of-range reference with a visible message, steps a reference and presses
//! STOP; the run's results.csv logs the change and card_final.json shows the card safe. And
//! the server against bad and excessive input without a browser.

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
    /// The lines before the address.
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

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus) and chromium; cargo xtask test runs it"]
fn a_browser_watches_the_run_changes_a_reference_and_stops_it_safely() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("live");
    let mut run = start_run(&out, "30");
    let mut b = Browser::open(&run.url());
    b.wait_for("window.live && live.charts.length >= 3", "its plots");
    b.wait_for("live.samples > 50", "samples");
    let first = b.eval("[live.updates, live.t.length, live.t[live.t.length - 1]]");
    std::thread::sleep(Duration::from_millis(1500));
    let later = b.eval("[live.updates, live.t.length, live.t[live.t.length - 1]]");
    let n = |v: &serde_json::Value, k: usize| v[k].as_f64().unwrap();
    assert!(
        n(&later, 0) > n(&first, 0) + 5.0,
        "the plots did not redraw: {first} {later}"
    );
    assert!(
        n(&later, 2) > n(&first, 2) + 0.5,
        "time did not advance: {first} {later}"
    );

    // Out of range: refused on the page, visibly, and nothing reaches the loop.
    b.eval(
        "(() => { const r = document.getElementById('src-psi_ref');
                  r.querySelector('input').value = '1000'; r.querySelector('button').click(); })()",
    );
    b.wait_for(
        "document.getElementById('messages').textContent.includes('outside its range')",
        "the refusal",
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
    // LIVE_SCREENSHOT=FILE: the page a few seconds after the change (the README's picture).
    if let Some(path) = std::env::var_os("LIVE_SCREENSHOT") {
        std::thread::sleep(Duration::from_secs(4));
        b.screenshot(Path::new(&path));
    }
    b.eval("document.getElementById('stop').click()");
    b.wait_for(
        "live.state === 'stopping' || live.state === 'finished'",
        "the stop",
    );
    // results.csv: the change in its row, the reference at 10° from there on; the run ended
    // well before its 30 s.
    let (c, rows) = stopped_results(&mut run, &out, &["time", "psi_ref", "live_change"]);
    let (t, psi_ref, change) = (c[0], c[1], c[2]);
    let logged: Vec<&csv::StringRecord> = rows.iter().filter(|x| !x[change].is_empty()).collect();
    assert_eq!(logged.len(), 1, "{logged:?}");
    assert!(
        logged[0][change].contains("psi_ref steps to 0.1745329251"),
        "{:?}",
        logged[0]
    );
    let at: f64 = logged[0][t].parse().unwrap();
    let ten = 10f64.to_radians();
    for x in rows.iter().filter(|x| x[t].parse::<f64>().unwrap() >= at) {
        assert!(
            (x[psi_ref].parse::<f64>().unwrap() - ten).abs() < 1e-12,
            "{x:?}"
        );
    }
    let end: f64 = rows.last().unwrap()[t].parse().unwrap();
    assert!(end > at && end < 29.0, "the run went on to {end} s");
    let card = json(&out.join("card_final.json"));
    assert_eq!(card["card"]["dacen"], false, "{card}");
    for d in card["card"]["dac"].as_array().unwrap() {
        assert_eq!(d["output_volts"].as_f64(), Some(0.0), "{card}");
    }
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
    let mut run = spawn_live(&[
        "simulate",
        "--realtime",
        "--stop",
        "20",
        "--live",
        "127.0.0.1:0",
        "--no-plot",
        "--out",
        out.to_str().unwrap(),
    ]);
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
