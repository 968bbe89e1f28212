//! Cost of one communication step through the importer: CS (the FMU's own solver) and ME
//! (the master's Dormand–Prince solver driving the FMU), on the probe FMU of `tests/probe/`
//! and, when built, on the CE 150 plant FMU (`dist/CE150Plant.fmu`).

#[path = "../tests/common/mod.rs"]
mod common;

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use fmi_import::{CoSimUnit, Fmu, Interface, UnitOptions};

fn started(fmu: &Fmu, interface: Interface) -> Box<dyn CoSimUnit> {
    let mut u = fmu
        .instantiate("bench", interface, &UnitOptions::default())
        .unwrap();
    u.setup_experiment(0.0, None, None).unwrap();
    u.enter_initialization().unwrap();
    u.exit_initialization().unwrap();
    u
}

fn bench_fmu(c: &mut Criterion, label: &str, fmu: &Fmu, h: f64, input: Option<(u32, f64)>) {
    for interface in [Interface::CoSimulation, Interface::ModelExchange] {
        let mut u = started(fmu, interface);
        if let Some((vr, v)) = input {
            u.set_real(&[vr], &[v]).unwrap();
        }
        let mut i = 0u64;
        c.bench_function(&format!("{label} {interface:?} do_step h = {h}"), |b| {
            b.iter(|| {
                u.do_step(i as f64 * h, h).unwrap();
                i += 1;
            })
        });
    }
}

fn steps(c: &mut Criterion) {
    let fmu = Fmu::load(common::probe_dir()).unwrap();
    bench_fmu(c, "probe", &fmu, 0.01, None);
    let plant = Path::new(env!("CARGO_MANIFEST_DIR")).join("../dist/CE150Plant.fmu");
    if plant.is_file() {
        let fmu = Fmu::load(&plant).unwrap();
        let u1 = fmu.info().variable("u1").map(|v| v.vr).unwrap();
        // Hover input: the body leaves the stop and stays in free flight.
        bench_fmu(c, "CE150Plant", &fmu, 0.001, Some((u1, 0.55)));
    } else {
        eprintln!("note: dist/CE150Plant.fmu absent; plant benchmarks skipped");
    }
}

criterion_group!(benches, steps);
criterion_main!(benches);
