//! The live view's HTTP side (`tiny_http`, threads of its own, kept off the loop's CPU):
//! the page and its assets, `/api/info` (the [`LiveSpec`]), `/events` (Server-Sent Events:
//! samples at most every 40 ms, the run's state, the outcome of each command), and
//! `POST /api/command` (a reference step or ramp, a tunable parameter: checked against the
//! spec and rate-limited before it is queued for the loop; STOP: the stop flag at once).

use super::board::{Board, RunState};
use super::link::{Command, Outcome, ServerEnd};
use super::page;
use super::spec::LiveSpec;
use anyhow::{Context, Result, anyhow};
use cosim::steer::Change;
use serde_json::{Value, json};
use std::io::Write;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Pages watching at once (each is a thread and a connection).
pub const MAX_CLIENTS: usize = 8;
/// Commands let through: a burst of this many, refilled at [`COMMANDS_PER_S`].
pub const COMMAND_BURST: f64 = 10.0;
pub const COMMANDS_PER_S: f64 = 5.0;
/// Largest command body taken: tiny_http reads a body up to 1 KB before it hands the request
/// over, so taking no larger one means no handler ever waits on a client's slow body.
const MAX_BODY: usize = 1024;
/// Requests handled at once (each on a short thread of its own, so none can hold up another).
const MAX_REQUESTS: usize = 32;
/// How often the page is sent what is new.
const TICK: Duration = Duration::from_millis(40);
/// Samples a second the page is sent at most (every row of a slower run).
const DISPLAY_RATE: f64 = 200.0;
/// Messages waiting for a slow page before it is dropped.
const CLIENT_BACKLOG: usize = 64;
/// The longest ramp a command may ask for \[s\].
const MAX_RAMP_S: f64 = 3600.0;

struct Bucket {
    tokens: f64,
    at: Instant,
}

struct Shared {
    spec: LiveSpec,
    info: String,
    commands: Mutex<rtrb::Producer<Command>>,
    clients: Mutex<Vec<SyncSender<Arc<str>>>>,
    /// Stream threads alive, counted until they end: one stuck writing to a page that stopped
    /// reading still holds its place, so they stay bounded.
    streams: Arc<AtomicUsize>,
    next_id: AtomicU64,
    bucket: Mutex<Bucket>,
    board: Arc<Board>,
    /// Each queued command's description in the page's display units, by id: an applied
    /// change is told back as asked (the loop's own text has the variable's unit).
    asked: Mutex<std::collections::HashMap<u64, String>>,
    /// Set by [`LiveServer::finish`]: the hub sends the final state and closes the streams.
    finished: Mutex<Option<String>>,
    done: AtomicBool,
}

/// The running server; [`LiveServer::finish`] ends it (dropped without, it ends by itself,
/// telling the pages the run ended early).
pub struct LiveServer {
    shared: Arc<Shared>,
    threads: Vec<JoinHandle<()>>,
    pub addr: SocketAddr,
}

impl Drop for LiveServer {
    fn drop(&mut self) {
        if let Ok(mut f) = self.shared.finished.lock()
            && f.is_none()
        {
            *f = Some("the run ended before it started".into());
        }
    }
}

/// Binds `addr` and starts the server's threads (kept off CPU `avoid` when given).
pub fn start(
    addr: &str,
    spec: LiveSpec,
    end: ServerEnd,
    board: Arc<Board>,
    avoid: Option<usize>,
) -> Result<LiveServer> {
    // Made on a helper thread: tiny_http's own threads (its acceptor, each connection's)
    // inherit that thread's normal scheduling, not a real-time loop's SCHED_FIFO and CPU.
    let (tx, rx) = std::sync::mpsc::channel();
    let bind = addr.to_string();
    std::thread::Builder::new()
        .name("live-bind".into())
        .spawn(move || {
            realtime::helper_thread(avoid);
            let _ = tx.send(tiny_http::Server::http(bind).map_err(|e| e.to_string()));
        })
        .context("starting the live view")?;
    let server = rx
        .recv()
        .map_err(|_| anyhow!("--live {addr}: the server did not start"))?
        .map_err(|e| anyhow!("--live {addr}: cannot listen there: {e}"))?;
    let local = server
        .server_addr()
        .to_ip()
        .ok_or_else(|| anyhow!("--live {addr}: not an IP address"))?;
    let ServerEnd {
        samples,
        commands,
        outcomes,
        dropped,
    } = end;
    let shared = Arc::new(Shared {
        info: spec.json().to_string(),
        spec,
        commands: Mutex::new(commands),
        clients: Mutex::new(Vec::new()),
        streams: Arc::new(AtomicUsize::new(0)),
        next_id: AtomicU64::new(1),
        bucket: Mutex::new(Bucket {
            tokens: COMMAND_BURST,
            at: Instant::now(),
        }),
        board,
        asked: Mutex::new(std::collections::HashMap::new()),
        finished: Mutex::new(None),
        done: AtomicBool::new(false),
    });
    let spawn = |name: &str, f: Box<dyn FnOnce() + Send>| {
        std::thread::Builder::new()
            .name(name.into())
            .spawn(move || {
                realtime::helper_thread(avoid);
                f()
            })
            .with_context(|| format!("starting the live view's {name} thread"))
    };
    let s = shared.clone();
    let hub = spawn(
        "live-hub",
        Box::new(move || hub(&s, samples, outcomes, &dropped)),
    )?;
    let s = shared.clone();
    let accept = spawn(
        "live-http",
        Box::new(move || {
            let busy = Arc::new(AtomicUsize::new(0));
            while !s.done.load(Ordering::Relaxed) {
                match server.recv_timeout(Duration::from_millis(100)) {
                    Ok(Some(rq)) if busy.load(Ordering::Relaxed) >= MAX_REQUESTS => {
                        respond_json(rq, 503, &json!({"error": "too many requests at once"}));
                    }
                    Ok(Some(rq)) => {
                        busy.fetch_add(1, Ordering::Relaxed);
                        let (shared, done) = (s.clone(), busy.clone());
                        let spawned = std::thread::Builder::new()
                            .name("live-request".into())
                            .spawn(move || {
                                realtime::helper_thread(avoid);
                                handle(&shared, rq, avoid);
                                done.fetch_sub(1, Ordering::Relaxed);
                            });
                        if spawned.is_err() {
                            busy.fetch_sub(1, Ordering::Relaxed);
                        }
                    }
                    Ok(None) => {}
                    Err(_) => break,
                }
            }
        }),
    )?;
    Ok(LiveServer {
        shared,
        threads: vec![hub, accept],
        addr: local,
    })
}

impl LiveServer {
    /// Sends the pages the run's last state (`note`: how it ended), closes their streams and
    /// stops the server.
    pub fn finish(mut self, note: &str) {
        if let Ok(mut f) = self.shared.finished.lock() {
            *f = Some(note.to_string());
        }
        // Both end within a tick and a receive timeout: neither waits on a page.
        for t in std::mem::take(&mut self.threads) {
            let _ = t.join();
        }
    }
}

fn sse(event: &str, data: &Value) -> String {
    format!("event: {event}\ndata: {data}\n\n")
}

/// Every [`TICK`]: the new samples (thinned to [`DISPLAY_RATE`]), outcomes and the state,
/// to every page; at the end the final state, then the streams close.
fn hub(
    s: &Shared,
    mut samples: rtrb::Consumer<super::link::Sample>,
    mut outcomes: rtrb::Consumer<Outcome>,
    dropped: &AtomicU64,
) {
    let spec = &s.spec;
    let mut last_kept = f64::NEG_INFINITY;
    let min_dt = 1.0 / DISPLAY_RATE - 1e-9;
    loop {
        std::thread::sleep(TICK);
        let finished = s.finished.lock().ok().and_then(|f| f.clone());
        let mut t = Vec::new();
        let mut cols: Vec<Vec<f64>> = vec![Vec::new(); spec.columns.len()];
        while let Ok(x) = samples.pop() {
            if x.v[0] < last_kept + min_dt {
                continue;
            }
            last_kept = x.v[0];
            t.push(x.v[0]);
            for (k, c) in spec.columns.iter().enumerate() {
                cols[k].push(c.scale.show(x.v[k + 1]));
            }
        }
        let mut msg = String::new();
        if !t.is_empty() {
            msg.push_str(&sse("samples", &json!({"t": t, "v": cols})));
        }
        while let Ok(o) = outcomes.pop() {
            let asked = s.asked.lock().ok().and_then(|mut a| a.remove(&o.id));
            let (ok, text) = match o.result {
                Ok(t) => (true, asked.unwrap_or(t)),
                Err(e) => (false, e),
            };
            msg.push_str(&sse(
                "outcome",
                &json!({"id": o.id, "t": o.t, "ok": ok, "text": text}),
            ));
        }
        let r = s.board.read();
        let clients = s.clients.lock().map_or(0, |c| c.len());
        let state = match &finished {
            Some(_) => RunState::Finished,
            None if crate::hil::signals::pending().is_some() => RunState::Stopping,
            None => r.state,
        };
        msg.push_str(&sse(
            "status",
            &json!({
                "time": r.time, "periods": r.periods, "missed": r.missed,
                "latency_us": r.latency_ns as f64 / 1e3,
                "latency_max_us": r.latency_max_ns as f64 / 1e3,
                "errors": r.errors, "state": state.label(), "note": finished,
                "dropped": dropped.load(Ordering::Relaxed), "clients": clients,
            }),
        ));
        let msg: Arc<str> = msg.into();
        if let Ok(mut list) = s.clients.lock() {
            list.retain(|c| match c.try_send(msg.clone()) {
                Ok(()) => true,
                // A page that cannot keep up is let go (it reconnects and starts afresh).
                Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) => false,
            });
            if finished.is_some() {
                list.clear();
            }
        }
        if finished.is_some() {
            s.done.store(true, Ordering::Relaxed);
            return;
        }
    }
}

fn respond(rq: tiny_http::Request, code: u16, ctype: &str, body: Vec<u8>) {
    let header = tiny_http::Header::from_bytes(&b"Content-Type"[..], ctype.as_bytes())
        .expect("a valid header");
    let nocache = tiny_http::Header::from_bytes(&b"Cache-Control"[..], &b"no-store"[..])
        .expect("a valid header");
    let _ = rq.respond(
        tiny_http::Response::from_data(body)
            .with_status_code(code)
            .with_header(header)
            .with_header(nocache),
    );
}

fn respond_json(rq: tiny_http::Request, code: u16, v: &Value) {
    respond(rq, code, "application/json", v.to_string().into_bytes());
}

fn handle(s: &Arc<Shared>, mut rq: tiny_http::Request, avoid: Option<usize>) {
    use tiny_http::Method;
    let path = rq.url().split('?').next().unwrap_or("").to_string();
    match (rq.method(), path.as_str()) {
        (Method::Get, "/" | "/index.html") => {
            respond(rq, 200, "text/html; charset=utf-8", page::INDEX.into())
        }
        (Method::Get, "/live.js") => respond(rq, 200, "text/javascript", page::SCRIPT.into()),
        (Method::Get, "/uPlot.iife.min.js") => {
            respond(rq, 200, "text/javascript", page::UPLOT_JS.into())
        }
        (Method::Get, "/uPlot.min.css") => respond(rq, 200, "text/css", page::UPLOT_CSS.into()),
        (Method::Get, "/api/info") => {
            respond(rq, 200, "application/json", s.info.clone().into_bytes())
        }
        (Method::Get, "/events") => subscribe(s, rq, avoid),
        (Method::Post, "/api/command") => {
            if rq.body_length().is_none_or(|n| n > MAX_BODY) {
                let e = format!("a command is at most {MAX_BODY} bytes, with its length given");
                return respond_json(rq, 413, &json!({ "error": e }));
            }
            let mut body = Vec::new();
            {
                use std::io::Read;
                if rq
                    .as_reader()
                    .take(MAX_BODY as u64)
                    .read_to_end(&mut body)
                    .is_err()
                {
                    let e = "the command could not be read";
                    return respond_json(rq, 400, &json!({ "error": e }));
                }
            }
            let (code, v) = command(s, &body);
            respond_json(rq, code, &v);
        }
        (Method::Get, _) => respond_json(rq, 404, &json!({"error": format!("no page {path}")})),
        _ => respond_json(rq, 405, &json!({"error": "only GET and POST /api/command"})),
    }
}

/// A page's event stream: the response head, then what the hub sends, until either side ends.
fn subscribe(s: &Arc<Shared>, rq: tiny_http::Request, avoid: Option<usize>) {
    let (tx, rx) = sync_channel::<Arc<str>>(CLIENT_BACKLOG);
    {
        let Ok(mut list) = s.clients.lock() else {
            return;
        };
        if s.streams.load(Ordering::Relaxed) >= MAX_CLIENTS || s.done.load(Ordering::Relaxed) {
            drop(list);
            return respond_json(
                rq,
                503,
                &json!({"error": format!("at most {MAX_CLIENTS} pages at once")}),
            );
        }
        list.push(tx);
        s.streams.fetch_add(1, Ordering::Relaxed);
    }
    let streams = s.streams.clone();
    let mut w = rq.into_writer();
    let spawned = std::thread::Builder::new()
        .name("live-client".into())
        .spawn(move || {
            realtime::helper_thread(avoid);
            stream(&mut *w, &rx);
            streams.fetch_sub(1, Ordering::Relaxed);
        });
    if spawned.is_err() {
        s.streams.fetch_sub(1, Ordering::Relaxed);
        log::warn!("live view: could not start a page's stream");
    }
}

fn stream(w: &mut dyn Write, rx: &Receiver<Arc<str>>) {
    let head = "HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\nCache-Control: no-store\r\n\
                Connection: close\r\n\r\nretry: 1000\n\n";
    if w.write_all(head.as_bytes())
        .and_then(|()| w.flush())
        .is_err()
    {
        return;
    }
    while let Ok(msg) = rx.recv() {
        if w.write_all(msg.as_bytes())
            .and_then(|()| w.flush())
            .is_err()
        {
            return;
        }
    }
}

/// Checks, rate-limits and queues one command; the HTTP status and the answer.
fn command(s: &Shared, body: &[u8]) -> (u16, Value) {
    let bad = |e: String| (400, json!({"error": e}));
    let v: Value = match serde_json::from_slice(body) {
        Ok(v) => v,
        Err(e) => return bad(format!("not a JSON command: {e}")),
    };
    let kind = v["kind"].as_str().unwrap_or("");
    let name = v["name"].as_str().unwrap_or("");
    let number = |key: &str| v[key].as_f64();
    let id = s.next_id.fetch_add(1, Ordering::Relaxed);
    let (cmd, text) = match kind {
        // Straight to the flag Ctrl-C sets (an atomic the loop polls every period): a full
        // command ring, a rate limit or a loop behind cannot hold a stop back.
        "stop" => {
            crate::hil::signals::request_stop();
            return (202, json!({"id": id, "stopping": true}));
        }
        "reference" => {
            let Some(setting) = s.spec.source(name) else {
                return bad(format!("no reference '{name}'"));
            };
            let Some(shown) = number("value") else {
                return bad(format!("{name}: the value is missing or not a number"));
            };
            let to = match setting.check(shown) {
                Ok(x) => x,
                Err(e) => return bad(e),
            };
            let ramp_s = match v.get("ramp_s") {
                None | Some(Value::Null) => 0.0,
                Some(r) => match r.as_f64() {
                    Some(r) if r.is_finite() && (0.0..=MAX_RAMP_S).contains(&r) => r,
                    _ => {
                        return bad(format!(
                            "{name}: the ramp time must be a number of seconds in [0, {MAX_RAMP_S}]"
                        ));
                    }
                },
            };
            if setting.integer && ramp_s > 0.0 {
                return bad(format!(
                    "{name} drives a whole-number input: only a step (ramp 0) reaches it unrounded"
                ));
            }
            let unit = &setting.scale.name;
            let text = if ramp_s > 0.0 {
                format!("{name} ramps to {shown} {unit} over {ramp_s} s")
            } else {
                format!("{name} steps to {shown} {unit}")
            };
            (
                Command::Change {
                    id,
                    change: Change::Source {
                        name: name.to_string(),
                        to,
                        ramp_s,
                    },
                },
                text,
            )
        }
        "parameter" => {
            let Some(setting) = s.spec.parameter(name) else {
                return bad(format!("no tunable parameter '{name}'"));
            };
            let Some(shown) = number("value") else {
                return bad(format!("{name}: the value is missing or not a number"));
            };
            match setting.check(shown) {
                Ok(value) => (
                    Command::Change {
                        id,
                        change: Change::Set {
                            variable: name.to_string(),
                            value,
                        },
                    },
                    format!("{name} = {shown} {}", setting.scale.name),
                ),
                Err(e) => return bad(e),
            }
        }
        other => {
            return bad(format!(
                "unknown command kind '{other}' (reference, parameter or stop)"
            ));
        }
    };
    if s.done.load(Ordering::Relaxed) || s.finished.lock().map_or(true, |f| f.is_some()) {
        return (409, json!({"error": "the run is over"}));
    }
    {
        let Ok(mut b) = s.bucket.lock() else {
            return (500, json!({"error": "rate limiter unavailable"}));
        };
        let now = Instant::now();
        b.tokens =
            (b.tokens + now.duration_since(b.at).as_secs_f64() * COMMANDS_PER_S).min(COMMAND_BURST);
        b.at = now;
        if b.tokens < 1.0 {
            return (
                429,
                json!({"error": format!("too many commands: at most {COMMANDS_PER_S} a second")}),
            );
        }
        b.tokens -= 1.0;
    }
    if let Ok(mut a) = s.asked.lock() {
        a.insert(id, text.trim_end().to_string());
    }
    let pushed = s.commands.lock().map(|mut q| q.push(cmd).is_ok());
    if !matches!(pushed, Ok(true))
        && let Ok(mut a) = s.asked.lock()
    {
        a.remove(&id);
    }
    match pushed {
        Ok(true) => (202, json!({"id": id, "queued": true})),
        _ => (
            503,
            json!({"error": "the loop has not taken the earlier commands yet"}),
        ),
    }
}
