//! The stop-signal handler in a process of its own (it is process-wide state): a repeated
//! signal is ignored while a card is live, and ends the process once it is safe.

use realtime::signals;

#[test]
fn a_repeated_signal_waits_for_the_card_and_then_ends_the_process() {
    signals::install().unwrap();
    signals::set_card_live(true);
    // SAFETY: raise() sends the signal to this thread; the handler installed above runs.
    unsafe { libc::raise(libc::SIGUSR2) };
    assert_eq!(
        signals::pending(),
        Some(libc::SIGUSR2),
        "the first one is the request"
    );
    // The second and third, with the card live: ignored (else this process would die here).
    // SAFETY: as above.
    unsafe {
        libc::raise(libc::SIGUSR2);
        libc::raise(libc::SIGHUP);
    }
    assert_eq!(
        signals::pending(),
        Some(libc::SIGUSR2),
        "still the first request"
    );
    // Once the card is safe a repeated signal takes its default action: checked in a child,
    // whose death by SIGUSR2 this process observes.
    // SAFETY: fork in a test process; the child only calls async-signal-safe functions
    // (the handler's store, raise, _exit) before it ends.
    let pid = unsafe { libc::fork() };
    assert!(pid >= 0, "fork failed");
    if pid == 0 {
        signals::set_card_live(false);
        // SAFETY: in the child; _exit does not run the parent's atexit handlers.
        unsafe {
            libc::raise(libc::SIGUSR2);
            libc::_exit(0);
        }
    }
    let mut status = 0;
    // SAFETY: waits for the child just forked.
    assert_eq!(unsafe { libc::waitpid(pid, &mut status, 0) }, pid);
    assert!(
        libc::WIFSIGNALED(status) && libc::WTERMSIG(status) == libc::SIGUSR2,
        "the child ended by status {status:#x}, not by SIGUSR2"
    );
}
