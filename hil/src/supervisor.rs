//! The card outlives the loop: `hil-runner hil` runs the control loop (with every FMU) in a
//! child process and stays behind as a small supervisor that loads no FMU. It holds its own
//! access to the card — a mapping of the real card's registers, or, for the emulated card,
//! the page where the child mirrors the card's DAC outputs — and brings the card to 0 V with
//! DACEN cleared when the child ends without having done so (a crash in an FMU, an abort, a
//! kill), when the child's heartbeat stops for `--watchdog-ms` (a hang), or on a second stop
//! signal. Whoever zeroed the card writes `card_final.json`, saying why.
//!
//! The two processes share one page (a memfd the child inherits): the heartbeat the child
//! advances every period, the phase of the card (starting, live, safe), and the mirror.

use super::device::{CardBackend, CardSnapshot};
use anyhow::{Context, Result, bail};
use mf624::Mf624;
use mf624::regs::DAC_ZERO;
use realtime::signals;
use std::os::fd::{AsRawFd, FromRawFd, OwnedFd};
use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// The environment variable that hands the shared page's descriptor to the child.
pub const FD_ENV: &str = "HIL_RUNNER_SUPERVISOR_FD";

/// Phases of the card, as the child reports them.
const STARTING: u32 = 0;
const LIVE: u32 = 1;
const SAFE: u32 = 2;

const MAGIC: u64 = 0x4345_3135_3053_5550; // "CE150SUP"

/// The shared page. Only atomics: both processes read and write it without locks.
#[repr(C)]
pub struct Shared {
    magic: AtomicU64,
    heartbeat: AtomicU64,
    phase: AtomicU32,
    /// The emulated card's outputs: DACEN and each DAC's data code.
    dacen: AtomicU32,
    codes: [AtomicU32; 8],
    /// Bits of the last sample time and the periods so far, for the report.
    last_time_bits: AtomicU64,
    periods: AtomicU64,
}

fn map(fd: &OwnedFd) -> Result<&'static Shared> {
    let len = std::mem::size_of::<Shared>();
    // SAFETY: a fresh shared mapping of a memfd of at least `len` bytes (ftruncated by the
    // creator); the result is checked against MAP_FAILED and never unmapped, so the
    // 'static reference stays valid; `Shared` is all atomics, valid for any bit pattern.
    unsafe {
        let p = libc::mmap(
            std::ptr::null_mut(),
            len,
            libc::PROT_READ | libc::PROT_WRITE,
            libc::MAP_SHARED,
            fd.as_raw_fd(),
            0,
        );
        if p == libc::MAP_FAILED {
            return Err(std::io::Error::last_os_error()).context("mapping the supervisor's page");
        }
        Ok(&*p.cast::<Shared>())
    }
}

/// Creates the shared page; the descriptor is inherited by children (no CLOEXEC).
fn create() -> Result<(OwnedFd, &'static Shared)> {
    // SAFETY: memfd_create with a static NUL-terminated name and no flags.
    let raw = unsafe { libc::memfd_create(c"hil-runner-supervisor".as_ptr(), 0) };
    if raw < 0 {
        return Err(std::io::Error::last_os_error()).context("creating the supervisor's page");
    }
    // SAFETY: a descriptor just returned by memfd_create, owned by nobody else.
    let fd = unsafe { OwnedFd::from_raw_fd(raw) };
    let len = std::mem::size_of::<Shared>() as libc::off_t;
    // SAFETY: ftruncate on the descriptor just created.
    if unsafe { libc::ftruncate(fd.as_raw_fd(), len) } != 0 {
        return Err(std::io::Error::last_os_error()).context("sizing the supervisor's page");
    }
    let shared = map(&fd)?;
    shared.magic.store(MAGIC, Ordering::SeqCst);
    shared.dacen.store(0, Ordering::SeqCst);
    for c in &shared.codes {
        c.store(u32::from(DAC_ZERO), Ordering::SeqCst);
    }
    Ok((fd, shared))
}

/// The page of this process's supervisor, if it runs under one.
static LINK: OnceLock<&'static Shared> = OnceLock::new();

/// In the child: attaches to the supervisor's page named by [`FD_ENV`]; false when the
/// process runs without a supervisor.
pub fn attach() -> Result<bool> {
    let Some(text) = std::env::var_os(FD_ENV) else {
        return Ok(false);
    };
    let raw: i32 = text
        .to_str()
        .and_then(|t| t.parse().ok())
        .with_context(|| format!("{FD_ENV}={text:?} is not a descriptor"))?;
    // SAFETY: the supervisor passes the descriptor of its page, inherited by this process and
    // used by nothing else here.
    let fd = unsafe { OwnedFd::from_raw_fd(raw) };
    let shared = map(&fd)?;
    if shared.magic.load(Ordering::SeqCst) != MAGIC {
        bail!("{FD_ENV}={raw} is not a supervisor's page");
    }
    let _ = LINK.set(shared);
    Ok(true)
}

/// The child's card is live (from the card's initialization on).
pub fn card_live() {
    if let Some(s) = LINK.get() {
        s.phase.store(LIVE, Ordering::SeqCst);
    }
}

/// The child's card is safe and `card_final.json` written: the supervisor has nothing to do.
pub fn card_safe() {
    if let Some(s) = LINK.get() {
        for c in &s.codes {
            c.store(u32::from(DAC_ZERO), Ordering::SeqCst);
        }
        s.dacen.store(0, Ordering::SeqCst);
        s.phase.store(SAFE, Ordering::SeqCst);
    }
}

/// One period done: the heartbeat, and the emulated card's outputs now (`codes`, DACEN).
pub fn beat(time: f64, periods: u64, dacen: bool, codes: &[u16; 8]) {
    if let Some(s) = LINK.get() {
        for (slot, &c) in s.codes.iter().zip(codes) {
            slot.store(u32::from(c), Ordering::Relaxed);
        }
        s.dacen.store(u32::from(dacen), Ordering::Relaxed);
        s.last_time_bits.store(time.to_bits(), Ordering::Relaxed);
        s.periods.store(periods, Ordering::Relaxed);
        s.heartbeat.fetch_add(1, Ordering::Release);
    }
}

/// How the supervisor reaches the card.
pub enum CardAccess {
    /// Its own mapping of the real card.
    Uio(Box<mf624::uio::UioBus>),
    /// The emulated card lives in the child: its outputs are the shared page's mirror.
    Emulated,
}

/// Why the supervisor zeroed the card.
fn zero(access: &mut CardAccess, shared: &Shared) -> (bool, CardSnapshot) {
    for c in &shared.codes {
        c.store(u32::from(DAC_ZERO), Ordering::SeqCst);
    }
    shared.dacen.store(0, Ordering::SeqCst);
    match access {
        CardAccess::Uio(bus) => {
            let mut dev = Mf624::new(bus.as_mut());
            let ok = dev.safe_shutdown().is_ok();
            let snapshot = dev.bus_mut().snapshot(&[DAC_ZERO; 8]);
            (ok, snapshot)
        }
        CardAccess::Emulated => (
            true,
            CardSnapshot::new("emulated MF624 (the supervisor's mirror)".into(), 0, |ch| {
                let code = shared.codes[usize::from(ch)].load(Ordering::SeqCst) as u16;
                (code, Some(mf624::regs::dac_code_to_volts(code)))
            }),
        ),
    }
}

/// Runs `hil` in a child process (this program with the same arguments) and supervises it;
/// returns the exit status.
pub fn supervise(out: &Path, access: CardAccess, watchdog: Duration) -> Result<i32> {
    signals::install_for_hardware().context("installing the stop-signal handlers")?;
    // The supervisor's own handler must never end it by a repeated signal: it counts them.
    signals::set_card_live(true);
    let (fd, shared) = create()?;
    let exe = std::env::current_exe().context("finding this program to start the loop")?;
    let child = Command::new(exe)
        .args(std::env::args_os().skip(1))
        .env(FD_ENV, fd.as_raw_fd().to_string())
        .spawn()
        .context("starting the loop process")?;
    let final_json = out.join(super::command::CARD_FINAL);
    let mut s = Supervisor {
        child,
        shared,
        access,
        watchdog,
        final_json,
        forwarded: false,
    };
    s.run()
}

struct Supervisor {
    child: Child,
    shared: &'static Shared,
    access: CardAccess,
    watchdog: Duration,
    final_json: PathBuf,
    forwarded: bool,
}

impl Supervisor {
    fn run(&mut self) -> Result<i32> {
        let (mut beat, mut beat_seen) = (
            self.shared.heartbeat.load(Ordering::Acquire),
            Instant::now(),
        );
        loop {
            if let Some(status) = self.child.try_wait().context("watching the loop process")? {
                return Ok(self.after_exit(status));
            }
            let live = self.shared.phase.load(Ordering::SeqCst) == LIVE;
            // A stop signal goes to the loop (which stops the card itself); a second one, or
            // one while the loop does not answer, is made immediate here.
            if let Some(sig) = signals::pending() {
                // Once the card is safe the loop only writes its results: let it finish.
                let safe = self.shared.phase.load(Ordering::SeqCst) == SAFE;
                if signals::count() >= 2 && !safe {
                    let why = format!("a second stop signal ({})", signals::name(sig));
                    return Ok(self.take_over(&why, signal_code(sig)));
                }
                if !self.forwarded {
                    self.forwarded = true;
                    // SAFETY: kill(2) on the pid of a child this process started and has
                    // not reaped.
                    unsafe { libc::kill(self.child.id() as libc::pid_t, sig) };
                }
            }
            let now = self.shared.heartbeat.load(Ordering::Acquire);
            if now != beat || !live {
                (beat, beat_seen) = (now, Instant::now());
            } else if beat_seen.elapsed() > self.watchdog {
                let why = format!(
                    "watchdog: the loop's heartbeat stopped for {} ms (a hung FMU call?)",
                    self.watchdog.as_millis()
                );
                return Ok(self.take_over(&why, 2));
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    /// The loop process ended: if it left the card live, zero it here.
    fn after_exit(&mut self, status: std::process::ExitStatus) -> i32 {
        use std::os::unix::process::ExitStatusExt;
        let phase = self.shared.phase.load(Ordering::SeqCst);
        let code = match (status.code(), status.signal()) {
            (Some(c), _) => c,
            (None, Some(sig)) => 128 + sig,
            (None, None) => 2,
        };
        if phase == SAFE {
            return code; // the loop stopped the card and wrote card_final.json itself
        }
        let how = match (status.code(), status.signal()) {
            (Some(c), _) => format!("exited with status {c}"),
            (None, Some(sig)) => format!("was killed by {}", signal_text(sig)),
            _ => "ended".into(),
        };
        if phase == STARTING {
            // The card was never enabled: nothing drives the motors, and an earlier run's
            // card_final.json is left as it was (this run wrote none).
            eprintln!("hil: supervisor: the loop process {how} before the card was enabled");
            return code.max(1);
        }
        self.zero_and_report(&format!("the loop process {how} with the card live"));
        code.max(2)
    }

    /// Stops the loop process now and zeroes the card.
    fn take_over(&mut self, why: &str, code: i32) -> i32 {
        let _ = self.child.kill();
        let _ = self.child.wait();
        if self.shared.phase.load(Ordering::SeqCst) == SAFE {
            return code;
        }
        self.zero_and_report(why);
        code
    }

    fn zero_and_report(&mut self, why: &str) {
        let (ok, snapshot) = zero(&mut self.access, self.shared);
        self.write_final(why, ok, Some(&snapshot));
        let state = if ok && !snapshot.dacen {
            "card at 0 V, DACEN cleared"
        } else {
            "CARD SHUTDOWN NOT CONFIRMED"
        };
        eprintln!(
            "hil: supervisor: {why}; {state} (see {})",
            self.final_json.display()
        );
    }

    fn write_final(&self, why: &str, ok: bool, card: Option<&CardSnapshot>) {
        let doc = serde_json::json!({
            "stop_reason": format!("supervisor: {why}"),
            "stop": {"kind": "supervisor", "detail": why},
            "written_by": "supervisor",
            "last_sample_time_s": f64::from_bits(self.shared.last_time_bits.load(Ordering::SeqCst)),
            "periods": self.shared.periods.load(Ordering::SeqCst),
            "safe_shutdown_ok": ok,
            "card": card,
        });
        let text = serde_json::to_string_pretty(&doc).unwrap_or_default() + "\n";
        if let Err(e) = std::fs::write(&self.final_json, text) {
            eprintln!(
                "hil: supervisor: cannot write {}: {e}",
                self.final_json.display()
            );
        }
    }
}

/// The exit status for a stop by `sig`: 0 for Ctrl-C (a normal way to end a HIL run).
fn signal_code(sig: i32) -> i32 {
    if sig == libc::SIGINT { 0 } else { 128 + sig }
}

/// A signal's name, for faults as well as stop requests.
fn signal_text(sig: i32) -> String {
    match sig {
        libc::SIGSEGV => "SIGSEGV".into(),
        libc::SIGABRT => "SIGABRT".into(),
        libc::SIGBUS => "SIGBUS".into(),
        libc::SIGFPE => "SIGFPE".into(),
        libc::SIGILL => "SIGILL".into(),
        libc::SIGKILL => "SIGKILL".into(),
        s => match signals::name(s) {
            "signal" => format!("signal {s}"),
            n => n.into(),
        },
    }
}
