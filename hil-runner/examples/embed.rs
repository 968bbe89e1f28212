//! The master as a library: a system built in code from any FMU, run with a row observer,
//! its results read back by name; then an experiment file run through the pipeline of
//! `simulate` (the `experiment` crate), scored as metrics.json scores it (the `metrics` crate).
//!
//! ```sh
//! cargo xtask fmus                              # packs dist/CE150Plant.fmu, DOBController.fmu
//! cargo run -p hil-runner --example embed
//! ```

use cosim::results::ResultSink;
use cosim::signal::{InterpolationRule, Signal, Source};
use cosim::system::{Order, StartValue, System, SystemSpec};
use experiment::ce150;
use experiment::fmi::{Fmu, Interface, UnitOptions};
use experiment::{Config, FmuLoader, PathOrigin, RunOptions};
use std::cell::Cell;
use std::ops::ControlFlow;
use std::rc::Rc;

fn main() -> anyhow::Result<()> {
    // 1. In code: the plant alone, its main motor stepped to 0.62 MU at 0.5 s.
    let plant = Fmu::load(ce150::default_fmu(ce150::PLANT_FILE))?;
    let unit = plant.instantiate("plant", Interface::CoSimulation, &UnitOptions::default())?;
    let spec = SystemSpec {
        units: vec![unit],
        connections: vec![],
        sources: vec![Source {
            name: "u1".into(),
            signal: Signal::new(vec![0.0, 0.5], vec![0.0, 0.62])?,
            targets: vec!["plant.u1".into()],
            rule: InterpolationRule::Given,
        }],
        start_values: vec![("plant.psi0".into(), StartValue::Text("-40 deg".into()))],
        order: Order::GaussSeidel,
        sequence: vec![],
        record: vec!["u1".into(), "plant.psi".into(), "plant.omega1".into()],
        tolerance: None,
        events: Default::default(),
    };
    let mut system = System::new(spec)?; // every problem of the model at once, or a system
    let mut sink = ResultSink::in_memory(system.column_names());
    let highest = Rc::new(Cell::new(f64::NEG_INFINITY));
    let seen = highest.clone();
    // A row is the time, then the system's columns: find the one to watch by its name.
    let psi_at = 1 + system
        .column_names()
        .iter()
        .position(|c| c == "plant.psi")
        .expect("recorded");
    sink.observe(move |row| seen.set(seen.get().max(row[psi_at])));
    let plan = system.plan(0.0, 3.0, 1e-3);
    let stats = system.run(plan, &mut sink, &mut |_t| ControlFlow::Continue(()))?;
    let psi = sink.trace.column("plant.psi").expect("recorded");
    println!(
        "plant alone: {} steps, psi from {:.1} deg to {:.1} deg (highest {:.1} deg)",
        stats.steps,
        psi[0].to_degrees(),
        psi[psi.len() - 1].to_degrees(),
        highest.get().to_degrees()
    );

    // 2. From a file: the paper's experiment, shortened, through simulate's own pipeline.
    let mut cfg = Config::from_toml(ce150::PAPER_TOML, "examples/paper.toml")?;
    for (name, entry) in cfg.fmus.iter_mut() {
        let file = match name.as_str() {
            "plant" => ce150::PLANT_FILE,
            _ => ce150::CONTROLLER_FILE,
        };
        entry.path = ce150::default_fmu(file);
    }
    let opts = RunOptions {
        stop: Some(5.0),
        ..Default::default()
    };
    let mut loader = FmuLoader::new(PathOrigin::BuiltIn);
    let outcome = metrics::run(&cfg, &mut loader, &opts, &mut [])?;
    let psi = &outcome.metrics.axes["psi"];
    let measured = outcome.trace.column("plant.psi").expect("recorded");
    println!(
        "paper loop, 5 s: mode {}, {} rows, psi IAE {:.3} rad s, psi at the end {:.2} deg",
        outcome.metrics.mode,
        outcome.rows,
        psi.iae,
        measured[measured.len() - 1].to_degrees()
    );
    Ok(())
}
