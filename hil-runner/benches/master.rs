//! `cargo bench -p hil-runner --bench master`: the master against the physical limit of this
//! design, on the closed-loop paper scenario (60 s at 1 ms; needs `cargo xtask fmus`):
//!
//! - a direct Rust loop over the plant and controller models, without FMI;
//! - this master through `run::run`, in memory, recording psi, phi, u1, u2;
//! - the whole `simulate` pipeline with the paper's 20 recorded columns, in memory and
//!   writing results.csv (21 columns with time).
//!
//! It prints the table and two ratios: master / direct loop (target >= 0.9) and simulate with
//! the CSV / in memory (target: within 2x); and it checks that master and direct loop computed
//! the same trajectories. Wall times on a shared machine move: compare ratios of one run.

#[path = "support/direct_loop.rs"]
mod direct_loop;

use experiment::ce150;
use experiment::config::InterfaceKind;
use experiment::scenario;
use hil_runner::bench::{self, TARGET_VS_DIRECT, Timing};

fn main() -> anyhow::Result<()> {
    let runs: usize = std::env::var("BENCH_RUNS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5);
    let sc = scenario::paper();
    let (stop, h) = (sc.stop_time, sc.step);
    let (plant, controller) = (
        ce150::default_fmu(ce150::PLANT_FILE),
        ce150::default_fmu(ce150::CONTROLLER_FILE),
    );
    let four = bench::bench_config(&plant, &controller, stop);
    let paper = ce150::paper_config(&plant, &controller, InterfaceKind::Cs);
    let tmp = tempfile::tempdir()?;
    let timing = |label: &str| Timing {
        label: label.into(),
        walls: vec![],
    };
    let mut t = [
        timing("direct Rust loop (no FMI)"),
        timing("hil-runner, 4 columns in memory"),
        timing("simulate, 20 columns in memory"),
        timing("simulate, 20 columns + results.csv"),
    ];
    let (mut direct, mut master) = (None, None);
    for run in 0..runs {
        eprintln!("run {}/{runs} ...", run + 1);
        let (tr, w) = direct_loop::direct_loop(&sc, stop, h)?;
        t[0].walls.push(w);
        direct = Some(tr);
        let (tr, w) = bench::master_loop(&four, None)?;
        t[1].walls.push(w);
        master = Some(tr);
        t[2].walls.push(bench::master_loop(&paper, None)?.1);
        t[3].walls
            .push(bench::master_loop(&paper, Some(tmp.path()))?.1);
    }
    let steps = (stop / h).round() as usize;
    let mut text = bench::table(steps, runs, &t);
    text.push_str(&bench::ratio_line(
        "hil-runner / direct loop speed",
        t[0].best() / t[1].best(),
        TARGET_VS_DIRECT,
    ));
    text.push('\n');
    let csv_cost = t[3].best() / t[2].best();
    text.push_str(&format!(
        "simulate with results.csv / in memory = {csv_cost:.2}x (target <= 2x): {}\n",
        if csv_cost <= 2.0 { "met" } else { "MISSED" }
    ));
    let (direct, master) = (direct.expect("a run"), master.expect("a run"));
    let diffs = bench::max_differences(&master, &direct)?;
    for (column, d) in &diffs {
        text.push_str(&format!("max |master - direct| {column}: {d:.1e}\n"));
    }
    print!("{text}");
    if !diffs.iter().all(|(_, d)| *d <= 1e-9) {
        anyhow::bail!("the master and the direct loop computed different trajectories");
    }
    Ok(())
}
