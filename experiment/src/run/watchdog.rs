//! `--call-timeout`: the thread that ends the process when a call into a unit does not return
//! in time (a call cannot be cancelled), after the hooks have written what they can of the
//! rows on disk.

use cosim::system::CallWatch;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// What a hook writes when a call hangs, given why; called on the watchdog's thread.
pub type TimeoutWriter = Box<dyn FnOnce(&str) + Send>;

/// The watching thread; dropped, it stops watching.
pub(super) struct Watchdog {
    done: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Watchdog {
    pub(super) fn start(
        watch: Arc<CallWatch>,
        limit: Duration,
        names: Vec<String>,
        writers: Vec<TimeoutWriter>,
    ) -> Watchdog {
        let done = Arc::new(AtomicBool::new(false));
        let stop = done.clone();
        let thread = std::thread::Builder::new()
            .name("call-timeout".into())
            .spawn(move || {
                while !stop.load(Ordering::Acquire) {
                    if let Some((u, call, t)) = watch.overdue(limit) {
                        let name = names.get(u).map_or("?", String::as_str);
                        let why = format!(
                            "instance '{name}': {call} at t = {t} s did not return within {} s \
                             (--call-timeout)",
                            limit.as_secs_f64()
                        );
                        write_and_exit(&why, writers);
                    }
                    std::thread::sleep(Duration::from_millis(10));
                }
            })
            .ok();
        Watchdog { done, thread }
    }
}

impl Drop for Watchdog {
    fn drop(&mut self) {
        self.done.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The hooks write from the rows on disk (the hung thread keeps its own); then the FMUs'
/// temporary folders go, and the process ends.
fn write_and_exit(why: &str, writers: Vec<TimeoutWriter>) -> ! {
    eprintln!("error: the run stopped early: {why}");
    for w in writers {
        w(why);
    }
    for dir in crate::fmi::extractions() {
        let _ = std::fs::remove_dir_all(dir);
    }
    std::process::exit(2)
}
