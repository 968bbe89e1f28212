//! Every catchable signal whose default action ends the process (Ctrl-C, Ctrl-\\, a closed
//! terminal, `kill`, timers, …) is a stop request: the handler only records the signal in an
//! atomic, and the control loop polls it once per period, so the card is shut down by ordinary
//! code within one period instead of from inside a signal handler. (Faults of the process
//! itself — SIGSEGV, SIGABRT, … — and SIGKILL cannot be handled this way.)
//!
//! A second signal while a stop is pending ends the process at once (the default action),
//! except while a card is live ([`set_card_live`]): then it is ignored with a notice, so a
//! repeated Ctrl-C cannot kill the process between the request and the card's 0 V.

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

extern "C" fn on_signal(sig: libc::c_int) {
    RECEIVED.fetch_add(1, Ordering::SeqCst);
    if PENDING
        .compare_exchange(0, sig, Ordering::SeqCst, Ordering::SeqCst)
        .is_ok()
    {
        return;
    }
    if CARD_LIVE.load(Ordering::SeqCst) {
        const NOTE: &[u8] = b"hil: a stop is already under way; the card is being brought to 0 V\n";
        // SAFETY: write(2) is async-signal-safe; a static buffer of its length. errno is
        // saved and restored around it, as the interrupted code may be about to read it.
        unsafe {
            let errno = *libc::__errno_location();
            libc::write(2, NOTE.as_ptr().cast(), NOTE.len());
            *libc::__errno_location() = errno;
        }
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
fn catch(sig: libc::c_int) -> io::Result<libc::sigaction> {
    // SAFETY: a zeroed sigaction is a valid "no flags, empty mask" value; the handler is an
    // `extern "C" fn(c_int)` that touches only an atomic and async-signal-safe calls; `old`
    // is written by sigaction.
    unsafe {
        let mut action: libc::sigaction = std::mem::zeroed();
        action.sa_sigaction = on_signal as *const () as libc::sighandler_t;
        libc::sigemptyset(&mut action.sa_mask);
        let mut old: libc::sigaction = std::mem::zeroed();
        if libc::sigaction(sig, &action, &mut old) != 0 {
            return Err(io::Error::last_os_error());
        }
        Ok(old)
    }
}

/// Installs the handler for every stop signal (idempotent).
pub fn install() -> io::Result<()> {
    for sig in all_stop_signals() {
        catch(sig)?;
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
        let realtime = libc::SIGRTMIN()..=libc::SIGRTMAX();
        let mut guard = Catching { saved: Vec::new() };
        for sig in all_stop_signals() {
            match catch(sig) {
                Ok(old) => guard.saved.push((sig, old)),
                // A real-time signal the system keeps for itself (a profiler reserves one).
                Err(e) if realtime.contains(&sig) && e.raw_os_error() == Some(libc::EINVAL) => {}
                // The guard restores the ones already replaced.
                Err(e) => return Err(e),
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
        LIVE_STOP => "the live view's STOP",
        s if (libc::SIGRTMIN()..=libc::SIGRTMAX()).contains(&s) => "a real-time signal",
        _ => "signal",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names() {
        assert_eq!(name(libc::SIGINT), "SIGINT");
        assert_eq!(name(libc::SIGTERM), "SIGTERM");
        assert_eq!(name(libc::SIGHUP), "SIGHUP");
        assert_eq!(name(libc::SIGSEGV), "signal", "a fault is no stop request");
        for sig in STOP_SIGNALS {
            assert_ne!(name(sig), "signal", "{sig} has a name");
        }
    }
}
