//! The live view's HTTP side, on threads of its own kept off the loop's CPU: the page and its
//! assets, `/api/info` (the [`LiveSpec`]), `/events` (Server-Sent Events: first the last
//! [`HISTORY_S`] of samples, so that a page opened mid-run starts with the run's recent past,
//! then new samples at most every 40 ms, the run's state, the outcome of each command, and
//! how the run ended), and `POST /api/command` (a
//! reference step or ramp, a tunable parameter: checked against the spec and rate-limited
//! before it is queued for the loop; STOP: the stop flag at once).
//!
//! Every request is checked by [`access`](crate::access) (Host, Origin, token, content type)
//! before it is routed, and read within `http::Limits`: one request per connection, each on
//! a short thread of its own with a small stack, at most [`MAX_CONNECTIONS`] at once. An event
//! stream's writes time out after [`STREAM_WRITE_TIMEOUT`] through a small send buffer, so a
//! page that stops reading is let go within seconds and its place freed. What the process
//! holds for its clients is bounded whatever they send.

use crate::access::{Access, Need, Refusal};
use crate::http::{self, Limits, ReadError, Request};
use crate::link::{Command, Outcome, ServerEnd};
use crate::page;
use crate::spec::LiveSpec;
use anyhow::{Context, Result, anyhow};
use cosim::steer::Change;
use experiment::board::{Board, RunState};
use serde_json::{Value, json};
use std::collections::HashSet;
use std::io::{Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Pages watching at once (each an open event stream).
pub const MAX_CLIENTS: usize = 8;
/// Connections served at once (requests and streams); more are answered 503 and closed.
pub const MAX_CONNECTIONS: usize = 64;
/// Commands let through: a burst of this many, refilled at [`COMMANDS_PER_S`].
pub const COMMAND_BURST: f64 = 10.0;
/// The rate the command allowance refills at \[1/s\].
pub const COMMANDS_PER_S: f64 = 5.0;
/// A write to a page that does not finish in this time drops the page.
pub const STREAM_WRITE_TIMEOUT: Duration = Duration::from_secs(2);
/// The send buffer of an event stream: small, so a page that stops reading blocks its
/// writer (and is dropped) after seconds, not after megabytes.
const STREAM_SEND_BUFFER: libc::c_int = 32 * 1024;
/// A connection thread's stack: the handlers keep no large values on it.
const THREAD_STACK: usize = 128 * 1024;
/// How often the page is sent what is new.
const TICK: Duration = Duration::from_millis(40);
/// Samples a second the page is sent at most (every row of a slower run).
const DISPLAY_RATE: f64 = 200.0;
/// Messages waiting for a slow page before it is dropped.
const CLIENT_BACKLOG: usize = 64;
/// The longest ramp a command may ask for \[s\].
const MAX_RAMP_S: f64 = 3600.0;
/// The span of samples a page gets when it connects \[s\]: the plots' visible window.
pub const HISTORY_S: f64 = 30.0;
/// Samples a second the history keeps: a late page's window is drawn from these (1500 rows,
/// 198 kB of JSON for the built-in loop's ten columns), finer than a plot's pixels and a fixed
/// bound on what is held.
const HISTORY_RATE: f64 = 50.0;
/// Rows the history holds at most.
pub const HISTORY_ROWS: usize = (HISTORY_S * HISTORY_RATE) as usize;

/// How a run ended, as the page tells it: a calm end, a stop that was asked for, or an alarm.
#[derive(Debug, Clone, PartialEq)]
pub enum Ending {
    /// The run reached its stop time (or a unit ended it, as it may: the text says so).
    Complete(String),
    /// Stopped early because someone asked (the page's STOP, Ctrl-C, a terminating signal).
    Stopped(String),
    /// Stopped early by a safety check, a card or unit failure, an overrun: the page shows an
    /// alarm, headed `SAFETY STOP` when a safety check stopped it.
    Alarm(String),
}

impl Ending {
    /// The ending of a run whose error (why it stopped early) and terminate note are these.
    /// An early stop is one that was asked for when the stop flag is up and the error is the
    /// stop it asked for; any other is an alarm.
    pub fn of(error: Option<&str>, note: Option<&str>) -> Ending {
        match error {
            None => Ending::Complete(match note {
                Some(n) => format!("the run is complete ({n})"),
                None => "the run is complete".into(),
            }),
            Some(e) => match realtime::signals::pending() {
                Some(sig)
                    if e.contains(&format!("stopped by {}", realtime::signals::name(sig))) =>
                {
                    Ending::Stopped(e.to_string())
                }
                _ => Ending::Alarm(e.to_string()),
            },
        }
    }

    /// The page's `end` object: `kind` (complete, stopped, alarm), a `headline` in a word or
    /// two, and the `text`.
    fn json(&self) -> Value {
        let (kind, headline, text) = match self {
            Ending::Complete(t) => ("complete", "finished", t),
            Ending::Stopped(t) => ("stopped", "stopped", t),
            Ending::Alarm(t) if t.contains("safety stop") => ("alarm", "SAFETY STOP", t),
            Ending::Alarm(t) => ("alarm", "STOPPED EARLY", t),
        };
        json!({"kind": kind, "headline": headline, "text": text})
    }
}

/// The last [`HISTORY_S`] of samples (in display units), thinned to [`HISTORY_RATE`]: what a
/// page that connects mid-run is sent first. Its rows are allocated once, at the start.
struct History {
    /// Each row: the time, then the columns' values.
    rows: std::collections::VecDeque<[f64; crate::link::MAX_COLUMNS + 1]>,
    columns: usize,
    last: f64,
}

impl History {
    fn new(columns: usize) -> History {
        History {
            rows: std::collections::VecDeque::with_capacity(HISTORY_ROWS),
            columns: columns.min(crate::link::MAX_COLUMNS),
            last: f64::NEG_INFINITY,
        }
    }

    /// The samples a tick sends (`t` and, per column, its values), thinned; the oldest rows
    /// make room.
    fn extend(&mut self, t: &[f64], cols: &[Vec<f64>]) {
        for (i, &ti) in t.iter().enumerate() {
            if ti < self.last + 1.0 / HISTORY_RATE - 1e-9 {
                continue;
            }
            self.last = ti;
            if self.rows.len() == HISTORY_ROWS {
                self.rows.pop_front();
            }
            let mut row = [f64::NAN; crate::link::MAX_COLUMNS + 1];
            row[0] = ti;
            for (slot, c) in row[1..=self.columns].iter_mut().zip(cols) {
                *slot = c[i];
            }
            self.rows.push_back(row);
        }
    }

    /// The history as a `history` event: the shape of a `samples` event, which the page
    /// takes in place of what it had (a page that reconnects starts afresh from it).
    fn event(&self) -> String {
        let t: Vec<f64> = self.rows.iter().map(|r| r[0]).collect();
        let v: Vec<Vec<f64>> = (1..=self.columns)
            .map(|k| self.rows.iter().map(|r| r[k]).collect())
            .collect();
        sse("history", &json!({"t": t, "v": v}))
    }
}

struct Bucket {
    tokens: f64,
    at: Instant,
}

struct Shared {
    spec: LiveSpec,
    info: String,
    access: Access,
    bound: SocketAddr,
    commands: Mutex<rtrb::Producer<Command>>,
    clients: Mutex<Vec<SyncSender<Arc<str>>>>,
    /// What a new page is sent first; updated and read under `clients`' lock, so a page gets
    /// every sample once: those before it joined in the history, the rest in the stream.
    history: Mutex<History>,
    /// Stream threads alive, counted until they end: one stuck writing to a page that stopped
    /// reading still holds its place, so they stay bounded.
    streams: Arc<AtomicUsize>,
    next_id: AtomicU64,
    bucket: Mutex<Bucket>,
    board: Arc<Board>,
    /// Each queued command's description in the page's display units, by id: an applied
    /// change is told back as asked (the loop's own text has the variable's unit).
    asked: Mutex<std::collections::HashMap<u64, String>>,
    /// The kinds of refusal already logged (each is logged once), and how many there were.
    refused_kinds: Mutex<HashSet<&'static str>>,
    refusals: AtomicU64,
    /// Set by [`LiveServer::finish`]: the hub sends the final state and closes the streams.
    finished: Mutex<Option<Ending>>,
    done: AtomicBool,
}

/// The running server; [`LiveServer::finish`] ends it (dropped without, it ends by itself,
/// telling the pages the run ended early).
pub struct LiveServer {
    shared: Arc<Shared>,
    threads: Vec<JoinHandle<()>>,
    /// The address it listens at (the port resolved when `:0` was asked for).
    pub addr: SocketAddr,
}

impl Drop for LiveServer {
    fn drop(&mut self) {
        if let Ok(mut f) = self.shared.finished.lock()
            && f.is_none()
        {
            *f = Some(Ending::Alarm("the run ended before it started".into()));
        }
    }
}

/// Binds `addr` (`HOST:PORT`), naming it in any error: done before a run touches its output,
/// so an address that cannot be served loses nothing.
pub fn bind(addr: &str) -> Result<TcpListener> {
    use std::net::ToSocketAddrs;
    let addrs: Vec<SocketAddr> = addr
        .to_socket_addrs()
        .map_err(|e| anyhow!("--live {addr:?}: not an address of the form HOST:PORT ({e})"))?
        .collect();
    let listener = TcpListener::bind(&addrs[..])
        .map_err(|e| anyhow!("--live {addr}: cannot listen there: {e}"))?;
    listener
        .set_nonblocking(true)
        .context("--live: making the listener non-blocking")?;
    Ok(listener)
}

/// Starts the server's threads on a bound `listener` (kept off CPU `avoid` when given).
pub fn start(
    listener: TcpListener,
    access: Access,
    spec: LiveSpec,
    end: ServerEnd,
    board: Arc<Board>,
    avoid: Option<usize>,
) -> Result<LiveServer> {
    let local = listener.local_addr().context("--live: the bound address")?;
    if let Some(w) = crate::access::exposure_warning(local, access.public_view) {
        log::warn!("{w}");
    }
    let ServerEnd {
        samples,
        commands,
        outcomes,
        dropped,
    } = end;
    let shared = Arc::new(Shared {
        history: Mutex::new(History::new(spec.columns.len())),
        info: spec.json().to_string(),
        spec,
        access,
        bound: local,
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
        refused_kinds: Mutex::new(HashSet::new()),
        refusals: AtomicU64::new(0),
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
    let accept = spawn("live-http", Box::new(move || accept(&s, &listener, avoid)))?;
    Ok(LiveServer {
        shared,
        threads: vec![hub, accept],
        addr: local,
    })
}

impl LiveServer {
    /// The page's address with the run's token, as the terminal shows it.
    pub fn url(&self) -> String {
        format!(
            "http://{}/?token={}",
            self.addr,
            self.shared.access.token.as_str()
        )
    }

    /// Sends the pages the run's last state and how it ended, closes their streams and stops
    /// the server.
    pub fn finish(mut self, ending: Ending) {
        if let Ok(mut f) = self.shared.finished.lock() {
            *f = Some(ending);
        }
        // Both end within a tick and an accept poll: neither waits on a page.
        for t in std::mem::take(&mut self.threads) {
            let _ = t.join();
        }
        let n = self.shared.refusals.load(Ordering::Relaxed);
        if n > 0 {
            log::info!("live view: {n} request(s) refused in all");
        }
    }
}

/// Takes connections until the run is over, each on a thread of its own.
fn accept(s: &Arc<Shared>, listener: &TcpListener, avoid: Option<usize>) {
    let open = Arc::new(AtomicUsize::new(0));
    while !s.done.load(Ordering::Relaxed) {
        let stream = match listener.accept() {
            Ok((stream, _)) => stream,
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                std::thread::sleep(Duration::from_millis(20));
                continue;
            }
            Err(e) => {
                log::debug!("live view: accept: {e}");
                std::thread::sleep(Duration::from_millis(20));
                continue;
            }
        };
        if open.load(Ordering::Relaxed) >= MAX_CONNECTIONS {
            // Answered without waiting on the client: whatever fits its buffer now.
            let mut stream = stream;
            let _ = stream.set_nonblocking(true);
            let body =
                format!("{{\"error\": \"more than {MAX_CONNECTIONS} connections at once\"}}");
            let _ = http::respond(&mut stream, 503, "application/json", "", body.as_bytes());
            continue;
        }
        open.fetch_add(1, Ordering::Relaxed);
        let (shared, count) = (s.clone(), open.clone());
        let spawned = std::thread::Builder::new()
            .name("live-conn".into())
            .stack_size(THREAD_STACK)
            .spawn(move || {
                realtime::helper_thread(avoid);
                connection(&shared, stream);
                count.fetch_sub(1, Ordering::Relaxed);
            });
        if spawned.is_err() {
            open.fetch_sub(1, Ordering::Relaxed);
        }
    }
}

/// Answers `status` with `{"error": why}`, then lets the client read it before closing.
fn answer_error(stream: &mut TcpStream, status: u16, why: &str) {
    let body = json!({ "error": why }).to_string();
    let extra = if status == 401 {
        "WWW-Authenticate: Bearer realm=\"hil-runner live view\"\r\n"
    } else {
        ""
    };
    let _ = http::respond(stream, status, "application/json", extra, body.as_bytes());
    linger(stream);
}

/// Closes gracefully: a client still sending (a body that was refused unread) would otherwise
/// get a reset that may discard the answer before it reads it. Bounded in bytes and time.
fn linger(stream: &mut TcpStream) {
    let _ = stream.shutdown(Shutdown::Write);
    let _ = stream.set_read_timeout(Some(Duration::from_millis(200)));
    let mut sink = [0u8; 4096];
    let mut left = 256 * 1024usize;
    while left > 0 {
        match stream.read(&mut sink) {
            Ok(0) | Err(_) => break,
            Ok(n) => left = left.saturating_sub(n),
        }
    }
}

/// Logs a refusal the first time its kind occurs, and counts every one.
fn refused(s: &Shared, rq: Option<&Request>, kind: &'static str, why: &str) {
    s.refusals.fetch_add(1, Ordering::Relaxed);
    let first = s.refused_kinds.lock().is_ok_and(|mut k| k.insert(kind));
    if first {
        let what = rq.map_or(String::new(), |r| format!("{} {} ", r.method, r.path));
        log::warn!(
            "live view: refused {what}({kind}): {why} (further refusals of this kind are not logged)"
        );
    }
}

fn connection(s: &Arc<Shared>, mut stream: TcpStream) {
    let _ = stream.set_nonblocking(false);
    let _ = stream.set_nodelay(true);
    let _ = stream.set_write_timeout(Some(STREAM_WRITE_TIMEOUT));
    let rq = match http::read_request(&mut stream, Limits::default()) {
        Ok(rq) => rq,
        Err(ReadError::Gone) => return,
        Err(ReadError::Refuse(status, kind, why)) => {
            refused(s, None, kind, &why);
            return answer_error(&mut stream, status, &why);
        }
    };
    let (need, route) = match (rq.method.as_str(), rq.path.as_str()) {
        ("GET", "/" | "/index.html") => (Need::Page, Route::Index),
        ("GET", "/live.js") => (Need::Page, Route::Asset("text/javascript", page::SCRIPT)),
        ("GET", "/uPlot.iife.min.js") => {
            (Need::Page, Route::Asset("text/javascript", page::UPLOT_JS))
        }
        ("GET", "/uPlot.min.css") => (Need::Page, Route::Asset("text/css", page::UPLOT_CSS)),
        ("GET", "/licenses") => (
            Need::Page,
            Route::Asset("text/plain; charset=utf-8", page::UPLOT_LICENSE),
        ),
        ("GET", "/api/info") => (Need::Read, Route::Info),
        ("GET", "/events") => (Need::Read, Route::Events),
        ("POST", "/api/command") => (Need::Steer, Route::Command),
        // A CORS preflight: never granted, so no other origin gets past the browser.
        ("OPTIONS", _) => (Need::Page, Route::Preflight),
        ("GET", _) => (Need::Page, Route::Missing),
        _ => (Need::Page, Route::Method),
    };
    if let Err(Refusal {
        status,
        kind,
        reason,
    }) = s.access.check(s.bound, need, &|name| rq.header(name))
    {
        refused(s, Some(&rq), kind, &reason);
        return answer_error(&mut stream, status, &reason);
    }
    let ok = |stream: &mut TcpStream, ctype: &str, extra: &str, body: &[u8]| {
        let _ = http::respond(stream, 200, ctype, extra, body);
    };
    match route {
        Route::Index => ok(
            &mut stream,
            "text/html; charset=utf-8",
            http::PAGE_POLICY,
            page::INDEX.as_bytes(),
        ),
        Route::Asset(ctype, body) => ok(&mut stream, ctype, "", body.as_bytes()),
        Route::Info => ok(&mut stream, "application/json", "", s.info.as_bytes()),
        Route::Events => subscribe(s, stream),
        Route::Command => {
            let (code, v) = command(s, &rq.body);
            if code >= 400 {
                let why = v["error"].as_str().unwrap_or("refused");
                log::debug!("live view: command refused: {why}");
            }
            let _ = http::respond(
                &mut stream,
                code,
                "application/json",
                "",
                v.to_string().as_bytes(),
            );
        }
        Route::Preflight => {
            let why = "cross-origin requests are not allowed";
            refused(s, Some(&rq), "preflight", why);
            answer_error(&mut stream, 403, why);
        }
        Route::Missing => answer_error(&mut stream, 404, &format!("no page {}", rq.path)),
        Route::Method => answer_error(&mut stream, 405, "only GET, and POST /api/command"),
    }
}

enum Route {
    Index,
    Asset(&'static str, &'static str),
    Info,
    Events,
    Command,
    Preflight,
    Missing,
    Method,
}

/// A page's event stream: the response head, then what the hub sends, until either side ends.
/// Runs on the connection's own thread.
fn subscribe(s: &Arc<Shared>, mut stream: TcpStream) {
    let (tx, rx) = sync_channel::<Arc<str>>(CLIENT_BACKLOG);
    {
        let Ok(mut list) = s.clients.lock() else {
            return;
        };
        if s.streams.load(Ordering::Relaxed) >= MAX_CLIENTS || s.done.load(Ordering::Relaxed) {
            drop(list);
            let why = format!("at most {MAX_CLIENTS} pages at once");
            return answer_error(&mut stream, 503, &why);
        }
        // The page's first message: the run's recent past (the channel is empty, so it fits).
        let Ok(history) = s.history.lock().map(|h| h.event()) else {
            return;
        };
        let _ = tx.try_send(history.into());
        list.push(tx);
        s.streams.fetch_add(1, Ordering::Relaxed);
    }
    small_send_buffer(&stream);
    stream_to(&mut stream, &rx);
    s.streams.fetch_sub(1, Ordering::Relaxed);
}

/// Shrinks a socket's send buffer, so that a reader that stops blocks its writer soon.
fn small_send_buffer(stream: &TcpStream) {
    use std::os::fd::AsRawFd;
    let size = STREAM_SEND_BUFFER;
    // SAFETY: setsockopt on an open socket this function borrows, with a pointer to a live
    // c_int and its size.
    let rc = unsafe {
        libc::setsockopt(
            stream.as_raw_fd(),
            libc::SOL_SOCKET,
            libc::SO_SNDBUF,
            (&raw const size).cast(),
            std::mem::size_of::<libc::c_int>() as libc::socklen_t,
        )
    };
    if rc != 0 {
        log::debug!(
            "live view: setting a stream's send buffer: {}",
            std::io::Error::last_os_error()
        );
    }
}

fn stream_to(w: &mut TcpStream, rx: &Receiver<Arc<str>>) {
    if w.write_all(http::stream_head().as_bytes())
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

fn sse(event: &str, data: &Value) -> String {
    format!("event: {event}\ndata: {data}\n\n")
}

/// Every [`TICK`]: the new samples (thinned to [`DISPLAY_RATE`]), outcomes and the state,
/// to every page; at the end the final state, then the streams close.
fn hub(
    s: &Shared,
    mut samples: rtrb::Consumer<crate::link::Sample>,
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
            None if realtime::signals::pending().is_some() => RunState::Stopping,
            None => r.state,
        };
        msg.push_str(&sse(
            "status",
            &json!({
                "time": r.time, "periods": r.periods, "missed": r.missed,
                "latency_us": r.latency_ns as f64 / 1e3,
                "latency_max_us": r.latency_max_ns as f64 / 1e3,
                "errors": r.errors, "state": state.label(),
                "end": finished.as_ref().map(Ending::json),
                "dropped": dropped.load(Ordering::Relaxed), "clients": clients,
            }),
        ));
        let msg: Arc<str> = msg.into();
        if let Ok(mut list) = s.clients.lock() {
            if let Ok(mut h) = s.history.lock() {
                h.extend(&t, &cols);
            }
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
            realtime::signals::request_stop();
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A page that connects after a minute of a run streamed at 200 rows a second gets the
    /// last 30 s at 50 rows a second: 1500 rows from t = 30 s to 59.98 s, whatever the run's
    /// length, each as it was streamed.
    #[test]
    fn the_history_keeps_the_last_window_of_samples_at_a_fixed_count() {
        let mut h = History::new(2);
        let allocated = h.rows.capacity();
        // 60 s in ticks of 40 ms, as the hub sends them (already thinned to 200/s).
        for tick in 0..1500 {
            let t: Vec<f64> = (0..8).map(|i| (tick * 8 + i) as f64 * 0.005).collect();
            let cols = vec![
                t.iter().map(|x| -x).collect(),
                t.iter().map(|x| 2.0 * x).collect(),
            ];
            h.extend(&t, &cols);
            assert!(h.rows.len() <= HISTORY_ROWS);
        }
        assert_eq!(h.rows.len(), HISTORY_ROWS);
        assert_eq!(
            h.rows.capacity(),
            allocated,
            "the history grew its allocation"
        );
        let event = h.event();
        let data = event
            .strip_prefix("event: history\ndata: ")
            .and_then(|d| d.strip_suffix("\n\n"))
            .unwrap();
        let v: Value = serde_json::from_str(data).unwrap();
        let t: Vec<f64> = serde_json::from_value(v["t"].clone()).unwrap();
        assert_eq!(t.len(), 1500);
        // Kept: every fourth sample from t = 0 (20 ms apart), the last of them at 59.98 s.
        let last = 59.98;
        assert!((t[1499] - last).abs() < 1e-9, "{}", t[1499]);
        // Every 20 ms back to 30 s before the last.
        for (k, w) in t.windows(2).enumerate() {
            assert!((w[1] - w[0] - 0.02).abs() < 1e-9, "row {k}: {w:?}");
        }
        assert!((t[0] - (last - 1499.0 * 0.02)).abs() < 1e-9, "{}", t[0]);
        assert_eq!(v["v"][0][0].as_f64(), Some(-t[0]));
        assert_eq!(v["v"][1][1499].as_f64(), Some(2.0 * t[1499]));
        assert_eq!(v["v"].as_array().unwrap().len(), 2);
    }

    #[test]
    fn an_ending_is_calm_when_complete_and_an_alarm_when_a_safety_check_stopped_it() {
        assert_eq!(
            Ending::of(None, None).json(),
            json!({"kind": "complete", "headline": "finished", "text": "the run is complete"})
        );
        let e = "plant: fmi2DoStep at t = 2.5 s: safety stop: psi outside its envelope";
        assert_eq!(Ending::of(Some(e), None).json()["headline"], "SAFETY STOP");
        let e = Ending::of(Some("controller: fmi2DoStep failed"), None).json();
        assert_eq!(
            (&e["kind"], &e["headline"]),
            (&json!("alarm"), &json!("STOPPED EARLY"))
        );
    }
}
