//! Asking Linux for real-time treatment: SCHED_FIFO for the calling thread and locked memory
//! for the process. Both need privileges (root, CAP_SYS_NICE / CAP_IPC_LOCK, or rtprio and
//! memlock limits); without them the loop still runs, with a warning.

use std::io;

/// What [`try_realtime`] obtained.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RealtimeStatus {
    /// The calling thread now runs under SCHED_FIFO at `priority`.
    pub sched_fifo: bool,
    pub priority: i32,
    /// All current and future pages of the process are locked in RAM.
    pub memory_locked: bool,
    /// What was not obtained and how to get it; `None` when everything succeeded.
    pub warning: Option<String>,
}

/// Switches the calling thread to SCHED_FIFO at `priority` (clamped to the valid range) and
/// locks the process memory (`mlockall(MCL_CURRENT | MCL_FUTURE)`). Never fails: whatever was
/// not permitted is described in `warning`. Call it from the thread that runs the loop.
pub fn try_realtime(priority: i32) -> RealtimeStatus {
    let mut warnings = Vec::new();
    // SAFETY: plain queries without pointers.
    let (min, max) = unsafe {
        (
            libc::sched_get_priority_min(libc::SCHED_FIFO),
            libc::sched_get_priority_max(libc::SCHED_FIFO),
        )
    };
    let mut prio = priority;
    if min >= 0 && max >= min && !(min..=max).contains(&priority) {
        prio = priority.clamp(min, max);
        warnings.push(format!(
            "SCHED_FIFO priority {priority} is outside {min}..={max}; using {prio}"
        ));
    }
    let param = libc::sched_param {
        sched_priority: prio,
    };
    // SAFETY: `param` is a valid sched_param; pid 0 is the calling thread.
    let sched_fifo = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) } == 0;
    if !sched_fifo {
        let e = io::Error::last_os_error();
        warnings.push(format!(
            "SCHED_FIFO not permitted ({e}); running with normal scheduling: run as root, grant \
             CAP_SYS_NICE, or raise the rtprio limit (/etc/security/limits.conf)"
        ));
    }
    // SAFETY: mlockall takes only flags.
    let memory_locked = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } == 0;
    if !memory_locked {
        let e = io::Error::last_os_error();
        warnings.push(format!(
            "mlockall not permitted ({e}); page faults may delay cycles: grant CAP_IPC_LOCK or \
             raise the memlock limit (ulimit -l)"
        ));
    }
    RealtimeStatus {
        sched_fifo,
        priority: prio,
        memory_locked,
        warning: if warnings.is_empty() {
            None
        } else {
            Some(warnings.join("; "))
        },
    }
}
