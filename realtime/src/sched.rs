//! Asking Linux for real-time treatment: SCHED_FIFO for the calling thread and locked memory
//! for the process (both need privileges: root, CAP_SYS_NICE / CAP_IPC_LOCK, or rtprio and
//! memlock limits), the smallest timer slack, and optionally one CPU for the thread. Without
//! them the loop still runs, with a warning.

use std::io;

/// What [`try_realtime`] obtained.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RealtimeStatus {
    /// The calling thread now runs under SCHED_FIFO at `priority`.
    pub sched_fifo: bool,
    pub priority: i32,
    /// All current and future pages of the process are locked in RAM.
    pub memory_locked: bool,
    /// The thread's timer slack as read back \[ns\]. Linux lets a normal thread's sleep end
    /// up to this late (50 µs by default) to batch wake-ups; recent kernels report 0 for a
    /// SCHED_FIFO thread.
    pub timer_slack_ns: Option<u64>,
    /// The one CPU the thread is pinned to, when asked for and granted.
    pub cpu: Option<usize>,
    /// What was not obtained and how to get it; `None` when everything succeeded.
    pub warning: Option<String>,
}

/// Switches the calling thread to SCHED_FIFO at `priority` (clamped to the valid range),
/// locks the process memory (`mlockall(MCL_CURRENT | MCL_FUTURE)`), sets the thread's timer
/// slack to 1 ns and, with `cpu`, pins the thread to that CPU. Never fails: whatever was not
/// permitted is described in `warning`. Call it from the thread that runs the loop.
pub fn try_realtime(priority: i32, cpu: Option<usize>) -> RealtimeStatus {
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
    // SAFETY: PR_SET_TIMERSLACK takes an integer argument, no pointer.
    if unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong) } != 0 {
        let e = io::Error::last_os_error();
        warnings.push(format!("could not set the timer slack to 1 ns ({e})"));
    }
    // SAFETY: PR_GET_TIMERSLACK takes no argument and returns the slack.
    let timer_slack_ns = unsafe { libc::prctl(libc::PR_GET_TIMERSLACK) };
    let timer_slack_ns = u64::try_from(timer_slack_ns).ok();
    let cpu = cpu.and_then(|c| match pin_to_cpu(c) {
        Ok(()) => Some(c),
        Err(e) => {
            warnings.push(format!("could not pin the loop to CPU {c}: {e}"));
            None
        }
    });
    RealtimeStatus {
        sched_fifo,
        priority: prio,
        memory_locked,
        timer_slack_ns,
        cpu,
        warning: if warnings.is_empty() {
            None
        } else {
            Some(warnings.join("; "))
        },
    }
}

/// Restricts the calling thread to CPU `cpu` (`sched_setaffinity`). Fails for a CPU number
/// beyond the kernel's set size or one the process may not use (offline, outside its cpuset).
pub fn pin_to_cpu(cpu: usize) -> io::Result<()> {
    pin_to_cpus(&[cpu])
}

/// Restricts the calling thread to `cpus` (as [`pin_to_cpu`], for a set).
pub fn pin_to_cpus(cpus: &[usize]) -> io::Result<()> {
    // SAFETY: cpu_set_t is plain data; all-zero bytes are the empty set.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    for &cpu in cpus {
        if cpu >= 8 * std::mem::size_of::<libc::cpu_set_t>() {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("CPU {cpu} is beyond the largest CPU number this build can address"),
            ));
        }
        // SAFETY: `cpu` is within the set's bit range (checked above).
        unsafe { libc::CPU_SET(cpu, &mut set) };
    }
    // SAFETY: `set` is a valid cpu_set_t of the size passed; pid 0 is the calling thread.
    let rc = unsafe { libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) };
    if rc == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

/// Puts the calling thread back to normal scheduling (SCHED_OTHER): a helper thread spawned
/// by a SCHED_FIFO loop inherits its policy and priority, and must not compete with it.
pub fn normal_scheduling() -> io::Result<()> {
    // SAFETY: sched_param is plain data; priority 0 is the only one SCHED_OTHER takes.
    let param: libc::sched_param = unsafe { std::mem::zeroed() };
    // SAFETY: pid 0 is the calling thread; `param` is a valid sched_param.
    if unsafe { libc::sched_setscheduler(0, libc::SCHED_OTHER, &param) } == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

/// A helper thread of a real-time loop: normal scheduling, and off the loop's CPU `cpu` (when
/// it is pinned).
pub fn helper_thread(cpu: Option<usize>) {
    let _ = normal_scheduling();
    if let Some(cpu) = cpu {
        let _ = avoid_cpu(cpu);
    }
}

/// Keeps the calling thread off CPU `cpu` (a real-time loop's): every other allowed CPU.
/// Nothing changes when `cpu` is the only one.
pub fn avoid_cpu(cpu: usize) -> io::Result<()> {
    let others: Vec<usize> = allowed_cpus()?.into_iter().filter(|&c| c != cpu).collect();
    if others.is_empty() {
        return Ok(());
    }
    pin_to_cpus(&others)
}

/// The CPUs the calling thread may run on (`sched_getaffinity`).
pub fn allowed_cpus() -> io::Result<Vec<usize>> {
    // SAFETY: cpu_set_t is plain data; all-zero bytes are the empty set.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    // SAFETY: `set` is a writable cpu_set_t of the size passed; pid 0 is the calling thread.
    let rc =
        unsafe { libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) };
    if rc != 0 {
        return Err(io::Error::last_os_error());
    }
    let bits = 8 * std::mem::size_of::<libc::cpu_set_t>();
    // SAFETY: every index is within the set's bit range.
    Ok((0..bits)
        .filter(|&c| unsafe { libc::CPU_ISSET(c, &set) })
        .collect())
}
