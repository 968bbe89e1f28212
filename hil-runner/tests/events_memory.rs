//! What an experiment keeps per `[[events]]` entry: its time, name and value, each once (10^6
//! events took 3.4 GB when every one was a table of TOML values, copied into the run and
//! again into its record). Measured with a counting allocator, in a test binary of its own
//! (the allocator is the whole process's).

use cosim::system::{Order, System, SystemSpec, TimedSet};
use cosim::testing::{Fake, var};
use cosim::unit::{Causality, VarType, Variability};
use experiment::config::Config;
use std::alloc::{GlobalAlloc, Layout, System as Heap};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The heap, counting the bytes it has handed out and not yet taken back.
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call is passed on to the system allocator unchanged.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LIVE.fetch_add(layout.size(), Ordering::SeqCst);
        // SAFETY: the caller's layout, as GlobalAlloc::alloc requires.
        unsafe { Heap.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size(), Ordering::SeqCst);
        // SAFETY: a block this allocator gave with this layout.
        unsafe { Heap.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static HEAP: Counting = Counting;

fn live() -> usize {
    LIVE.load(Ordering::SeqCst)
}

#[test]
fn an_event_keeps_its_time_name_and_value_once() {
    let n = 100_000;
    let mut text = String::from("events = [\n");
    for i in 0..n {
        text.push_str(&format!(
            "{{ at = {}.5, set = {{ \"s.r\" = 1.5 }} }},\n",
            i + 1
        ));
    }
    text.push_str("]\n[fmus.s]\npath = \"s.fmu\"\n");

    let before = live();
    let cfg = Config::from_toml(&text, "events.toml").unwrap();
    let per_event = (live() - before) / n;
    // The entry (time 8 bytes, set 16; the list at most twice as long as it grew), its one
    // name and value (24 + 24) and the name's 3 bytes: 99 at most.
    assert!(
        per_event <= 99,
        "the experiment keeps {per_event} bytes an event"
    );

    let before = live();
    let events: Arc<[TimedSet]> = cfg.events().into();
    let per_event = (live() - before) / n;
    // Time, name and value (8 + 24 + 24) and the name's 3 bytes, once for the system and
    // the run's record (run.json) together.
    assert!(
        per_event <= 59,
        "the run's list keeps {per_event} bytes an event"
    );

    let mut rate = var("r", 0, VarType::Real, Causality::Parameter, Some("1"));
    rate.variability = Variability::Tunable;
    let unit = Fake::new("s", vec![rate]);
    let before = live();
    let system = System::new(SystemSpec {
        units: vec![Box::new(unit)],
        connections: vec![],
        sources: vec![],
        start_values: vec![],
        order: Order::GaussSeidel,
        sequence: vec![],
        record: vec![],
        tolerance: None,
        events: events.clone(),
    })
    .unwrap();
    assert_eq!(system.event_times().len(), n);
    let per_event = (live() - before) / n;
    // Resolved: the time, the variable's unit, type and reference, the typed value
    // (8 + 16 + 16), its name left to the unit's model description.
    assert!(
        per_event <= 40,
        "the system keeps {per_event} bytes an event"
    );
    drop(system);
}
