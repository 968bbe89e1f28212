//! Every catchable signal whose default action ends the process (Ctrl-C, Ctrl-\\, a closed
//! terminal, `kill`, timers, …) is a stop request: the handler only records the signal in an
//! atomic, and the control loop polls it once per period, so the card is shut down by ordinary
//! code within one period instead of from inside a signal handler. (Faults of the process
//! itself — SIGSEGV, SIGABRT, … — and SIGKILL cannot be handled this way.)
//!
//! A second signal while a stop is pending ends the process at once (the default action),
//! except while a card is live ([`set_card_live`]): then it is ignored with a notice, so a
//! repeated Ctrl-C cannot kill the process between the request and the card's 0 V.
//!
//! A process that drives hardware ([`install_for_hardware`]) also takes the job-control
//! signals (SIGTSTP from Ctrl-Z, SIGTTIN and SIGTTOU from a background job's terminal I/O) as
//! stop requests: suspended, a process would leave a real card driving the motors with its
//! last values. Elsewhere they keep their default (a simulation may well be suspended).

use std::io;
use std::sync::atomic::{AtomicBool, AtomicI32, AtomicU32, Ordering};

/// The first stop signal received, 0 while none.
static PENDING: AtomicI32 = AtomicI32::new(0);

/// Whether a card's DACs may be driving the motors (set by the HIL adapter).
static CARD_LIVE: AtomicBool = AtomicBool::new(false);

/// Stop signals received so far.
static RECEIVED: AtomicU32 = AtomicU32::new(0);

/// The signals handled: those whose default action terminates the process (signal(7)), less
/// the faults, SIGKILL/SIGSTOP (uncatchable), and SIGPIPE (ignored: a closed pipe is an I/O
/// error the writer handles).
pub const STOP_SIGNALS: [libc::c_int; 13] = [
    libc::SIGINT,
    libc::SIGTERM,
    libc::SIGHUP,
    libc::SIGQUIT,
    libc::SIGALRM,
    libc::SIGUSR1,
    libc::SIGUSR2,
    libc::SIGVTALRM,
    libc::SIGPROF,
    libc::SIGXCPU,
    libc::SIGXFSZ,
    libc::SIGIO,
    libc::SIGPWR,
];

/// The job-control signals a hardware run takes as stop requests.
pub const JOB_CONTROL_SIGNALS: [libc::c_int; 3] = [libc::SIGTSTP, libc::SIGTTIN, libc::SIGTTOU];

extern "C" fn on_job_control(sig: libc::c_int) {
    if sig != libc::SIGTSTP {
        // A background job's terminal read or write raises these again each time it is
        // retried: from now on they are ignored, so the I/O goes ahead (a write) or fails
        // (a read) instead of repeating the signal forever.
        // SAFETY: signal() is async-signal-safe (POSIX.1-2008 list).
        unsafe { libc::signal(sig, libc::SIG_IGN) };
    }
    RECEIVED.fetch_add(1, Ordering::SeqCst);
    if PENDING
        .compare_exchange(0, sig, Ordering::SeqCst, Ordering::SeqCst)
        .is_ok()
    {
        return;
    }
    // Never the default action, not even once the card is safe: a process suspended while it
    // writes its results would hold up the run's end (and a supervisor waiting on it).
    if CARD_LIVE.load(Ordering::SeqCst) {
        already_stopping();
    }
}

/// Tells the terminal that a stop is under way (from a signal handler).
fn already_stopping() {
    const NOTE: &[u8] = b"hil: a stop is already under way; the card is being brought to 0 V\n";
    // SAFETY: write(2) is async-signal-safe; a static buffer of its length. errno is saved
    // and restored around it, as the interrupted code may be about to read it.
    unsafe {
        let errno = *libc::__errno_location();
        libc::write(2, NOTE.as_ptr().cast(), NOTE.len());
        *libc::__errno_location() = errno;
    }
}

extern "C" fn on_signal(sig: libc::c_int) {
    RECEIVED.fetch_add(1, Ordering::SeqCst);
    if PENDING
        .compare_exchange(0, sig, Ordering::SeqCst, Ordering::SeqCst)
        .is_ok()
    {
        return;
    }
    if CARD_LIVE.load(Ordering::SeqCst) {
        already_stopping();
        return;
    }
    // SAFETY: signal() and raise() are async-signal-safe (POSIX.1-2008 list).
    unsafe {
        libc::signal(sig, libc::SIG_DFL);
        libc::raise(sig);
    }
}

/// Marks a card live (its DACs enabled) or safe (at 0 V, DACEN cleared).
pub fn set_card_live(live: bool) {
    CARD_LIVE.store(live, Ordering::SeqCst);
}

/// Every stop signal: [`STOP_SIGNALS`], SIGSTKFLT and the real-time signals (all of which end
/// a process by default).
fn all_stop_signals() -> impl Iterator<Item = libc::c_int> {
    STOP_SIGNALS
        .into_iter()
        .chain([libc::SIGSTKFLT])
        .chain(libc::SIGRTMIN()..=libc::SIGRTMAX())
}

/// Sets the handler of `sig`; returns the action it replaced.
fn catch(sig: libc::c_int, handler: extern "C" fn(libc::c_int)) -> io::Result<libc::sigaction> {
    catch_with(sig, handler, 0)
}

/// [`catch`] with `flags` (`SA_ONSTACK`: on the thread's alternate stack, where Rust's runtime
/// has one, so a stack overflow still reaches it).
fn catch_with(
    sig: libc::c_int,
    handler: extern "C" fn(libc::c_int),
    flags: libc::c_int,
) -> io::Result<libc::sigaction> {
    // SAFETY: a zeroed sigaction is a valid "no flags, empty mask" value; the handler is an
    // `extern "C" fn(c_int)` that touches only atomics and async-signal-safe calls; `old` is
    // written by sigaction.
    unsafe {
        let mut action: libc::sigaction = std::mem::zeroed();
        action.sa_sigaction = handler as *const () as libc::sighandler_t;
        action.sa_flags = flags;
        libc::sigemptyset(&mut action.sa_mask);
        let mut old: libc::sigaction = std::mem::zeroed();
        if libc::sigaction(sig, &action, &mut old) != 0 {
            return Err(io::Error::last_os_error());
        }
        Ok(old)
    }
}

/// Whether `sig` is a real-time signal the system keeps for itself (a profiler such as
/// valgrind reserves one), which sigaction refuses with EINVAL.
fn reserved(sig: libc::c_int, e: &io::Error) -> bool {
    (libc::SIGRTMIN()..=libc::SIGRTMAX()).contains(&sig) && e.raw_os_error() == Some(libc::EINVAL)
}

/// An error of sigaction for `sig`, naming it.
fn refused(sig: libc::c_int, e: io::Error) -> io::Error {
    io::Error::new(
        e.kind(),
        format!("the handler of {} (signal {sig}): {e}", name(sig)),
    )
}

/// Installs the handler for every stop signal (idempotent). A reserved real-time signal is
/// left alone and named at debug level; any other refusal is an error naming the signal.
pub fn install() -> io::Result<()> {
    let mut kept = Vec::new();
    for sig in all_stop_signals() {
        match catch(sig, on_signal) {
            Ok(_) => {}
            Err(e) if reserved(sig, &e) => kept.push(sig),
            Err(e) => return Err(refused(sig, e)),
        }
    }
    if !kept.is_empty() {
        log::debug!(
            "stop signals: real-time signal(s) {kept:?} are reserved on this system (a profiler?) \
             and keep their own handling"
        );
    }
    Ok(())
}

/// [`install`], and the job-control signals as stop requests too: for a process that drives
/// hardware, which must never be suspended with its outputs live.
pub fn install_for_hardware() -> io::Result<()> {
    install()?;
    for sig in JOB_CONTROL_SIGNALS {
        catch(sig, on_job_control).map_err(|e| refused(sig, e))?;
    }
    Ok(())
}

/// The handler installed while this lives, the actions before it restored when it drops: for
/// a load before any run (an SSP package unpacked into a temporary folder), which polls
/// [`pending`] and ends with an error (its folder removed) where the signal's default action
/// would end the process and leave the folder behind. A signal received stays [`pending`].
pub struct Catching {
    saved: Vec<(libc::c_int, libc::sigaction)>,
}

impl Catching {
    pub fn start() -> io::Result<Catching> {
        let mut guard = Catching { saved: Vec::new() };
        for sig in all_stop_signals() {
            match catch(sig, on_signal) {
                Ok(old) => guard.saved.push((sig, old)),
                Err(e) if reserved(sig, &e) => {}
                // The guard restores the ones already replaced.
                Err(e) => return Err(refused(sig, e)),
            }
        }
        Ok(guard)
    }
}

impl Drop for Catching {
    fn drop(&mut self) {
        for (sig, old) in self.saved.iter().rev() {
            // SAFETY: restores an action sigaction returned for this signal.
            unsafe { libc::sigaction(*sig, old, std::ptr::null_mut()) };
        }
    }
}

/// Not a signal: the stop request of the live view's STOP button, answered as SIGINT is (the
/// same safe stop, exit status 0).
pub const LIVE_STOP: i32 = 0x1_0000;

/// Requests the stop a Ctrl-C requests, from inside the process (the live view's STOP). A
/// signal that came first keeps its name.
pub fn request_stop() {
    let _ = PENDING.compare_exchange(0, LIVE_STOP, Ordering::SeqCst, Ordering::SeqCst);
}

/// How many stop signals arrived so far.
pub fn count() -> u32 {
    RECEIVED.load(Ordering::SeqCst)
}

/// The stop signal received so far, if any.
pub fn pending() -> Option<i32> {
    match PENDING.load(Ordering::SeqCst) {
        0 => None,
        s => Some(s),
    }
}

/// A readable name for the signals this module handles.
pub fn name(sig: i32) -> &'static str {
    match sig {
        libc::SIGINT => "SIGINT",
        libc::SIGTERM => "SIGTERM",
        libc::SIGHUP => "SIGHUP",
        libc::SIGQUIT => "SIGQUIT",
        libc::SIGALRM => "SIGALRM",
        libc::SIGUSR1 => "SIGUSR1",
        libc::SIGUSR2 => "SIGUSR2",
        libc::SIGVTALRM => "SIGVTALRM",
        libc::SIGPROF => "SIGPROF",
        libc::SIGXCPU => "SIGXCPU",
        libc::SIGXFSZ => "SIGXFSZ",
        libc::SIGIO => "SIGIO",
        libc::SIGPWR => "SIGPWR",
        libc::SIGSTKFLT => "SIGSTKFLT",
        libc::SIGSEGV => "SIGSEGV",
        libc::SIGBUS => "SIGBUS",
        libc::SIGILL => "SIGILL",
        libc::SIGFPE => "SIGFPE",
        libc::SIGTSTP => "SIGTSTP (Ctrl-Z: a run that drives hardware is stopped, never suspended)",
        libc::SIGTTIN => "SIGTTIN (a background job read the terminal)",
        libc::SIGTTOU => "SIGTTOU (a background job wrote to the terminal)",
        LIVE_STOP => "the live view's STOP",
        s if (libc::SIGRTMIN()..=libc::SIGRTMAX()).contains(&s) => "a real-time signal",
        _ => "signal",
    }
}

/// The faults [`note_faults`] says a word about.
const FAULTS: [libc::c_int; 4] = [libc::SIGSEGV, libc::SIGBUS, libc::SIGILL, libc::SIGFPE];

/// The note and the actions before [`note_faults`], for its handler.
static FAULT_NOTE: std::sync::OnceLock<&'static str> = std::sync::OnceLock::new();
static FAULT_BEFORE: [std::sync::OnceLock<libc::sigaction>; 4] =
    [const { std::sync::OnceLock::new() }; 4];

extern "C" fn on_fault(sig: libc::c_int) {
    if let Some(note) = FAULT_NOTE.get() {
        // SAFETY: write(2) is async-signal-safe; the note is a static string.
        unsafe { libc::write(2, note.as_ptr().cast(), note.len()) };
    }
    // The action before comes back (Rust's own, which names a stack overflow, or the default)
    // and the faulting instruction runs again into it.
    if let Some(k) = FAULTS.iter().position(|&f| f == sig)
        && let Some(old) = FAULT_BEFORE[k].get()
    {
        // SAFETY: restores an action sigaction returned for this signal.
        unsafe { libc::sigaction(sig, old, std::ptr::null_mut()) };
    } else {
        // SAFETY: signal() is async-signal-safe.
        unsafe { libc::signal(sig, libc::SIG_DFL) };
    }
}

/// Writes `note` to standard error when a fault of the process itself (SIGSEGV, SIGBUS,
/// SIGILL, SIGFPE: most likely in a loaded library's code) is about to end it, instead of a
/// bare "Segmentation fault"; the fault then ends the process as it would have. Once per
/// process; later calls keep the first note.
pub fn note_faults(note: &'static str) -> io::Result<()> {
    if FAULT_NOTE.set(note).is_err() {
        return Ok(());
    }
    for (k, sig) in FAULTS.into_iter().enumerate() {
        let old = catch_with(sig, on_fault, libc::SA_ONSTACK).map_err(|e| refused(sig, e))?;
        let _ = FAULT_BEFORE[k].set(old);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names() {
        assert_eq!(name(libc::SIGINT), "SIGINT");
        assert_eq!(name(libc::SIGTERM), "SIGTERM");
        assert_eq!(name(libc::SIGHUP), "SIGHUP");
        assert_eq!(
            name(libc::SIGCHLD),
            "signal",
            "not a signal this module handles"
        );
        for sig in STOP_SIGNALS {
            assert_ne!(name(sig), "signal", "{sig} has a name");
        }
    }
}
