//! `hil-runner bench`: wall time of the closed-loop paper scenario (60 s at 1 ms, both
//! FMUs stepped 60 000 times) in three masters that record the same outputs (ψ, φ, u1,
//! u2 every step):
//!
//! - this master, through [`metrics::run`] exactly as `simulate` drives it, in memory, writing
//!   the CSV, and with `--isolate`;
//! - this master in memory on the FMI 3.0 archives of the same models (`dist/fmi3/`), whose
//!   trace must be the FMI 2.0 one bit for bit;
//! - an FMPy script stepping `FMU2Slave`s (`tests/tools/fmpy_master.py`).
//!
//! The direct Rust loop over the models without FMI (the physical limit of this design) is
//! `cargo bench -p hil-runner --bench master`, beside this master.
//!
//! Each timing covers initialization, the steps and the recording, not unpacking or
//! loading the FMUs. The traces are compared too: a fast loop that computes something
//! else would be no benchmark.

use crate::args::BenchArgs;
use anyhow::{Context, Result, anyhow, bail};
use cosim::results::Trace;
use cosim::system::StepPlan;
use experiment::ce150;
use experiment::config::{Config, InterfaceKind};
use experiment::results::read_csv;
use experiment::scenario::{self, Scenario};
use experiment::{FmuLoader, PathOrigin, RunOptions};
use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;

/// Recorded columns after `time`, as the master names them.
pub const COLUMNS: [&str; 4] = ["plant.psi", "plant.phi", "controller.u1", "controller.u2"];

/// Speed target: this master against the direct loop (`benches/master.rs`).
pub const TARGET_VS_DIRECT: f64 = 0.9;

/// Sweep targets: 1000 runs of the 60 s paper scenario within 30 s, and the sweep at least
/// 40 times faster than a loop of FMPy-scripted runs.
pub const SWEEP_TARGET_RUNS: f64 = 1000.0;
pub const SWEEP_TARGET_S: f64 = 30.0;
pub const SWEEP_TARGET_VS_FMPY: f64 = 40.0;

/// Wall times of one master over its runs \[s\].
#[derive(Debug, Clone, PartialEq)]
pub struct Timing {
    pub label: String,
    pub walls: Vec<f64>,
}

impl Timing {
    /// The fastest run (the least disturbed by other load on the machine).
    pub fn best(&self) -> f64 {
        self.walls.iter().copied().fold(f64::INFINITY, f64::min)
    }

    /// The median run.
    pub fn median(&self) -> f64 {
        let mut w = self.walls.clone();
        w.sort_by(f64::total_cmp);
        match w.len() {
            0 => f64::NAN,
            n if n % 2 == 1 => w[n / 2],
            n => 0.5 * (w[n / 2 - 1] + w[n / 2]),
        }
    }
}

/// Largest |difference| per recorded column between two traces of the same grid.
pub fn max_differences(a: &Trace, b: &Trace) -> Result<Vec<(String, f64)>> {
    if a.len() != b.len() {
        bail!("traces have {} and {} rows", a.len(), b.len());
    }
    let dt = a
        .time()
        .iter()
        .zip(b.time())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    if dt > 1e-9 {
        bail!("traces are on different time grids (up to {dt} s apart)");
    }
    COLUMNS
        .iter()
        .map(|c| {
            let (x, y) = a
                .column(c)
                .zip(b.column(c))
                .ok_or_else(|| anyhow!("column '{c}' missing from a trace"))?;
            let d = x
                .iter()
                .zip(y)
                .map(|(p, q)| (p - q).abs())
                // A NaN anywhere is the answer: `f64::max` would drop it at the next number.
                .fold(0.0, |m: f64, d| {
                    if m.is_nan() || d.is_nan() {
                        f64::NAN
                    } else {
                        m.max(d)
                    }
                });
            Ok((c.to_string(), d))
        })
        .collect()
}

/// The built-in CE 150 experiment recording only [`COLUMNS`].
pub fn bench_config(plant: &Path, controller: &Path, stop: f64) -> Config {
    let mut cfg = ce150::paper_config(plant, controller, InterfaceKind::Cs);
    cfg.stop_time = Some(stop);
    cfg.record = Some(COLUMNS.iter().map(|s| s.to_string()).collect());
    cfg.record_optional = false;
    cfg.axes.clear();
    cfg.motors.clear();
    cfg
}

/// One run of this master as `simulate` does it (results in memory, and in `csv_dir`'s
/// `results.csv` when given); returns the trace and the wall time of the run itself.
pub fn master_loop(cfg: &Config, csv_dir: Option<&Path>) -> Result<(Trace, f64)> {
    master_loop_with(cfg, csv_dir, false)
}

/// [`master_loop`], with each FMU in a process of its own when `isolate` (`--isolate`).
pub fn master_loop_with(
    cfg: &Config,
    csv_dir: Option<&Path>,
    isolate: bool,
) -> Result<(Trace, f64)> {
    let opts = RunOptions {
        out_dir: csv_dir.map(Path::to_path_buf),
        progress: false,
        // the trajectories are compared row by row
        keep_trace: true,
        ..Default::default()
    };
    let mut loader = FmuLoader {
        tolerance: cfg.tolerance,
        origin: PathOrigin::BuiltIn,
        isolate,
        calls: Default::default(),
    };
    let out = metrics::run(cfg, &mut loader, &opts, &mut [])?;
    if let Some(e) = out.metrics.error {
        bail!("the run stopped early: {e}");
    }
    Ok((out.trace, out.metrics.wall_time_s))
}

/// The scenario as the FMPy script reads it (`tests/tools/fmpy_master.py`).
pub fn scenario_json(sc: &Scenario, stop: f64) -> serde_json::Value {
    let sources: Vec<serde_json::Value> = sc
        .sources
        .iter()
        .map(|s| {
            serde_json::json!({
                "name": s.name,
                "targets": s.targets,
                "times": s.signal.times(),
                "values": s.signal.values(),
            })
        })
        .collect();
    serde_json::json!({"start_time": 0.0, "stop_time": stop, "step": sc.step, "sources": sources})
}

/// One run of the FMPy script; returns its trace and the wall time it measured.
pub fn fmpy_loop(args: &BenchArgs, scenario_file: &Path, csv: &Path) -> Result<(Trace, f64)> {
    let out = Command::new(&args.python)
        .arg(&args.fmpy_script)
        .arg("--plant")
        .arg(&args.plant)
        .arg("--controller")
        .arg(&args.controller)
        .arg("--scenario")
        .arg(scenario_file)
        .arg("--out")
        .arg(csv)
        .output()
        .with_context(|| format!("starting {}", args.python.display()))?;
    if !out.status.success() {
        bail!(
            "{} {} failed ({}):\n{}",
            args.python.display(),
            args.fmpy_script.display(),
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).with_context(|| {
        format!(
            "{} did not print its JSON report: {}",
            args.fmpy_script.display(),
            String::from_utf8_lossy(&out.stdout)
        )
    })?;
    let wall = report["wall_time_s"]
        .as_f64()
        .ok_or_else(|| anyhow!("the FMPy report lacks wall_time_s: {report}"))?;
    Ok((read_csv(csv)?, wall))
}

/// The printed table: wall times, time per step and speed relative to the first row.
pub fn table(steps: usize, runs: usize, timings: &[Timing]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "closed-loop paper scenario: {steps} steps of both models, psi, phi, u1, u2 recorded \
         every step; best (median) of {runs} run(s)"
    );
    let _ = writeln!(
        s,
        "{:<34} {:>10} {:>10} {:>14} {:>12}",
        "master", "best [s]", "median [s]", "per step [us]", "relative"
    );
    let first = timings.first().map(Timing::best).unwrap_or(f64::NAN);
    for t in timings {
        let _ = writeln!(
            s,
            "{:<34} {:>10.4} {:>10.4} {:>14.3} {:>11.3}x",
            t.label,
            t.best(),
            t.median(),
            t.best() / steps.max(1) as f64 * 1e6,
            first / t.best()
        );
    }
    s
}

/// A ratio line: `name = x (target >= y): met|MISSED`.
pub fn ratio_line(name: &str, ratio: f64, target: f64) -> String {
    let verdict = if ratio >= target { "met" } else { "MISSED" };
    format!("{name} = {ratio:.3}x (target >= {target}x): {verdict}")
}

fn agreement_line(what: &str, diffs: &[(String, f64)]) -> String {
    let parts: Vec<String> = diffs.iter().map(|(c, d)| format!("{c} {d:.1e}")).collect();
    format!("max |difference| {what}: {}", parts.join(", "))
}

/// Whether `--python` runs and has FMPy, before anything is measured.
fn check_python(args: &BenchArgs) -> Result<()> {
    let ok = Command::new(&args.python)
        .args(["-c", "import fmpy"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        bail!(
            "{} cannot import fmpy: run scripts/bootstrap.sh (it creates .venv with FMPy), give \
             --python, or leave the FMPy script out with --no-fmpy",
            args.python.display()
        );
    }
    Ok(())
}

/// `bench`; returns the exit status (1 when the masters disagree).
pub fn bench(args: &BenchArgs) -> Result<i32> {
    if args.runs == 0 {
        bail!("--runs 0: at least one run is needed");
    }
    if !(args.stop.is_finite() && args.stop > 0.0) {
        bail!("--stop {}: must be a positive number", args.stop);
    }
    if cfg!(debug_assertions) {
        eprintln!(
            "warning: unoptimized build; the master is not compiled like the FMUs. \
             Measure with `cargo run --release -p hil-runner -- bench`."
        );
    }
    // The FMPy script's interpreter first: a missing one must not cost the measurements.
    if !args.no_fmpy {
        check_python(args)?;
    }
    if let Some(spec) = &args.sweep {
        return sweep_bench(args, spec);
    }
    let sc = scenario::paper();
    let h = sc.step;
    let steps = StepPlan::new(0.0, args.stop, h).whole;
    let cfg = bench_config(&args.plant, &args.controller, args.stop);
    let tmp = tempfile::tempdir().context("creating a temporary directory")?;

    let mut memory = Timing {
        label: "hil-runner (in memory)".into(),
        walls: vec![],
    };
    let mut csv = Timing {
        label: "hil-runner (in memory + CSV file)".into(),
        walls: vec![],
    };
    let mut isolated = Timing {
        label: "hil-runner --isolate".into(),
        walls: vec![],
    };
    // The FMI 3.0 row when its archives are there: a tree with only the FMI 2.0 archives still
    // benches, with a note.
    let fmi3 = !args.no_fmi3 && args.plant3.is_file() && args.controller3.is_file();
    if !args.no_fmi3 && !fmi3 {
        eprintln!(
            "note: no FMI 3.0 row: {} or {} is missing (cargo xtask fmus builds them)",
            args.plant3.display(),
            args.controller3.display()
        );
    }
    let cfg3 = bench_config(&args.plant3, &args.controller3, args.stop);
    let mut memory3 = Timing {
        label: "hil-runner, FMI 3.0 (in memory)".into(),
        walls: vec![],
    };
    let mut isolated_trace = None;
    let mut master_trace = None;
    let mut fmi3_trace = None;
    for run in 0..args.runs {
        eprintln!("run {}/{} ...", run + 1, args.runs);
        let (tr, w) = master_loop(&cfg, None)?;
        memory.walls.push(w);
        master_trace = Some(tr);
        if fmi3 {
            // right after the FMI 2.0 run, so that both see the same load
            let (tr, w) = master_loop(&cfg3, None)?;
            memory3.walls.push(w);
            fmi3_trace = Some(tr);
        }
        let (_, w) = master_loop(&cfg, Some(tmp.path()))?;
        csv.walls.push(w);
        let (tr, w) = master_loop_with(&cfg, None, true)?;
        isolated.walls.push(w);
        isolated_trace = Some(tr);
    }
    let master_trace = master_trace.ok_or_else(|| anyhow!("no run"))?;
    let mut timings = vec![memory, csv, isolated];
    let fmi3_row = fmi3.then_some(timings.len());
    if fmi3 {
        timings.push(memory3);
    }
    let mut fmpy_trace = None;
    if !args.no_fmpy {
        let mut fmpy = Timing {
            label: "FMPy script (FMU2Slave)".into(),
            walls: vec![],
        };
        let sc_file = tmp.path().join("scenario.json");
        std::fs::write(&sc_file, scenario_json(&sc, args.stop).to_string())?;
        for run in 0..args.runs {
            eprintln!("FMPy run {}/{} ...", run + 1, args.runs);
            let (tr, w) = fmpy_loop(args, &sc_file, &tmp.path().join("fmpy.csv"))?;
            fmpy.walls.push(w);
            fmpy_trace = Some(tr);
        }
        timings.push(fmpy);
    }

    let mut text = table(steps, args.runs, &timings);
    let master = timings[0].best();
    if let Some(row) = fmi3_row {
        text.push_str(&format!(
            "FMI 3.0 loop / FMI 2.0 loop time = {:.3}",
            timings[row].best() / master
        ));
        text.push('\n');
    }
    if let Some(f) = timings.iter().find(|t| t.label.starts_with("FMPy")) {
        text.push_str(&format!(
            "hil-runner / FMPy script speed = {:.1}x",
            f.best() / master
        ));
        text.push('\n');
    }
    let mut agree = true;
    let mut check = |what: &str, other: &Trace, tolerance: f64| -> Result<()> {
        let d = max_differences(&master_trace, other)?;
        agree &= d.iter().all(|(_, x)| *x <= tolerance);
        text.push_str(&agreement_line(what, &d));
        text.push('\n');
        Ok(())
    };
    if let Some(i) = &isolated_trace {
        check("hil-runner vs hil-runner --isolate", i, 1e-9)?;
    }
    if let Some(t) = &fmi3_trace {
        // one plain-Rust model behind both bindings: the same numbers, bit for bit
        check("FMI 2.0 vs FMI 3.0 FMUs", t, 0.0)?;
    }
    if let Some(f) = &fmpy_trace {
        check("hil-runner vs FMPy script", f, 1e-9)?;
    }
    crate::output::print(&text)?;
    if !agree {
        eprintln!(
            "error: the masters computed different trajectories (tolerance 1e-9; 0 between \
             the FMI 2.0 and FMI 3.0 FMUs)"
        );
        return Ok(1);
    }
    Ok(0)
}

/// `bench --sweep SPEC`: the sweep's wall time against FMPy-scripted runs of the same FMUs
/// on the paper scenario, `--runs` of them before the sweep and as many after it, so that a
/// change in the machine's speed during the measurement shows in their spread. A loop of N
/// FMPy-scripted runs is estimated as N times their median run (each timed inside the
/// script: initialization, steps and recording, not Python's start or the unpacking).
fn sweep_bench(args: &BenchArgs, spec: &Path) -> Result<i32> {
    use clap::Parser;
    if args.no_fmpy {
        bail!(
            "bench --sweep measures the sweep against FMPy-scripted runs: --no-fmpy leaves nothing to compare"
        );
    }
    let loaded = sweep::spec::Spec::load(spec).map_err(anyhow::Error::msg)?;
    if let Some(t) = loaded.stop_time
        && t != args.stop
    {
        bail!(
            "the spec's runs last {t} s and the FMPy runs --stop {} s: give --stop {t} for a fair ratio",
            args.stop
        );
    }
    if loaded.config.is_some() || loaded.ssp.is_some() {
        eprintln!(
            "note: the FMPy runs step --plant and --controller on the paper loop; the spec names \
             an experiment of its own"
        );
    }
    #[derive(Parser)]
    struct Wrapper {
        #[command(flatten)]
        sweep: crate::args::SweepArgs,
    }
    let tmp = tempfile::tempdir().context("creating a temporary directory")?;
    let out = tmp.path().join("sweep");
    let sweep_args = Wrapper::try_parse_from([
        "sweep".as_ref(),
        spec.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "--no-plot".as_ref(),
        "--keep-worst".as_ref(),
        "0".as_ref(),
    ])
    .map_err(|e| anyhow!("bench --sweep {}: {e}", spec.display()))?
    .sweep;
    let sc = scenario::paper();
    let sc_file = tmp.path().join("scenario.json");
    std::fs::write(&sc_file, scenario_json(&sc, args.stop).to_string())?;
    let mut fmpy = Timing {
        label: "FMPy script (FMU2Slave), one run".into(),
        walls: vec![],
    };
    let fmpy_runs = |when: &str, fmpy: &mut Timing| -> Result<()> {
        for run in 0..args.runs {
            eprintln!("FMPy run {}/{} {when} the sweep ...", run + 1, args.runs);
            let (_, w) = fmpy_loop(args, &sc_file, &tmp.path().join("fmpy.csv"))?;
            fmpy.walls.push(w);
        }
        Ok(())
    };
    fmpy_runs("before", &mut fmpy)?;
    eprintln!("sweep {} ...", spec.display());
    let start = std::time::Instant::now();
    let status = sweep::sweep(&sweep_args.options()?)?;
    let wall = start.elapsed().as_secs_f64();
    if status != 0 {
        bail!("the sweep was interrupted: no timing");
    }
    fmpy_runs("after", &mut fmpy)?;
    let meta_path = out.join("sweep.json");
    let meta: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(&meta_path)
            .with_context(|| format!("reading {}", meta_path.display()))?,
    )
    .with_context(|| format!("parsing {}", meta_path.display()))?;
    let varied = meta["varied"].as_array().map_or(0, Vec::len);
    let (_, rows, _) = sweep::table::read(&out.join("runs.csv"), varied)?;
    let failed = rows
        .iter()
        .filter(|r| r.status == sweep::table::Status::Failed)
        .count();
    if rows.is_empty() {
        bail!("the sweep of {} made no runs: no timing", spec.display());
    }
    if failed > 0 {
        eprintln!("warning: {failed} of the sweep's runs failed (they count in its time)");
    }
    let n = rows.len() as f64;
    let jobs = std::thread::available_parallelism().map_or(1, |n| n.get());
    let per_run = wall / n;
    let mut text = String::new();
    let _ = writeln!(
        text,
        "sweep {}: {} runs in {wall:.2} s on {jobs} core(s), {:.1} ms a run",
        spec.display(),
        rows.len(),
        per_run * 1e3
    );
    let projected = per_run * SWEEP_TARGET_RUNS;
    let verdict = if projected <= SWEEP_TARGET_S {
        "met"
    } else {
        "MISSED"
    };
    let _ = writeln!(
        text,
        "{} runs at that rate: {projected:.1} s (target <= {SWEEP_TARGET_S} s): {verdict}",
        SWEEP_TARGET_RUNS
    );
    let _ = writeln!(
        text,
        "{}: best {:.3} s, median {:.3} s over {} runs ({} before and {} after the sweep)",
        fmpy.label,
        fmpy.best(),
        fmpy.median(),
        fmpy.walls.len(),
        args.runs,
        args.runs
    );
    let _ = writeln!(
        text,
        "a loop of {} FMPy-scripted runs: {:.0} s at the median run",
        rows.len(),
        fmpy.median() * n
    );
    text.push_str(&ratio_line(
        "sweep / FMPy-scripted runs speed (median FMPy run)",
        fmpy.median() / per_run,
        SWEEP_TARGET_VS_FMPY,
    ));
    text.push('\n');
    text.push_str(&ratio_line(
        "sweep / FMPy-scripted runs speed (fastest FMPy run)",
        fmpy.best() / per_run,
        SWEEP_TARGET_VS_FMPY,
    ));
    text.push('\n');
    crate::output::print(&text)?;
    Ok(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn best_and_median() {
        let t = Timing {
            label: "x".into(),
            walls: vec![3.0, 1.0, 2.0, 10.0],
        };
        assert_eq!(t.best(), 1.0);
        assert_eq!(t.median(), 2.5);
        let t = Timing {
            label: "x".into(),
            walls: vec![0.5, 0.2, 0.9],
        };
        assert_eq!(t.median(), 0.5);
    }

    #[test]
    fn table_reports_per_step_time_and_speed_relative_to_the_first_row() {
        let timings = [
            Timing {
                label: "direct".into(),
                walls: vec![0.06],
            },
            Timing {
                label: "candidate".into(),
                walls: vec![0.08, 0.12],
            },
        ];
        let s = table(60_000, 2, &timings);
        let row = s.lines().find(|l| l.starts_with("candidate")).unwrap();
        let cols: Vec<&str> = row.split_whitespace().collect();
        // 0.08 s / 60 000 steps = 1.333 us; speed 0.06 / 0.08 = 0.75.
        assert_eq!(cols[1..], ["0.0800", "0.1000", "1.333", "0.750x"]);
        assert!(s.contains("60000 steps"));
        assert!(ratio_line("r", 0.75, 0.7).ends_with("met"));
        assert!(ratio_line("r", 150.0, 200.0).ends_with("MISSED"));
    }

    #[test]
    fn differences_need_the_same_grid_and_see_nan() {
        let names: Vec<String> = COLUMNS.iter().map(|s| s.to_string()).collect();
        let mut a = Trace::new(&names);
        let mut b = Trace::new(&names);
        a.push(&[0.0, 1.0, 2.0, 3.0, 4.0]).unwrap();
        b.push(&[0.0, 1.5, 2.0, 3.0, -4.0]).unwrap();
        let d = max_differences(&a, &b).unwrap();
        assert_eq!(
            d.iter().map(|(_, x)| *x).collect::<Vec<_>>(),
            [0.5, 0.0, 0.0, 8.0]
        );
        // A NaN in an early row stays the answer, whatever rows follow.
        a.push(&[0.001, f64::NAN, 0.0, 0.0, 0.0]).unwrap();
        b.push(&[0.001, 0.0, 0.0, 0.0, 0.0]).unwrap();
        a.push(&[0.002, 1.0, 0.0, 0.0, 0.0]).unwrap();
        b.push(&[0.002, 0.0, 0.0, 0.0, 0.0]).unwrap();
        assert!(max_differences(&a, &b).unwrap()[0].1.is_nan());
        // Same number of rows on another grid.
        let mut c = Trace::new(&names);
        for row in [[0.0, 1.0, 2.0, 3.0, 4.0], [0.001001, 0.0, 0.0, 0.0, 0.0]] {
            c.push(&row).unwrap();
        }
        let mut d2 = Trace::new(&names);
        for row in [[0.0, 1.0, 2.0, 3.0, 4.0], [0.001, 0.0, 0.0, 0.0, 0.0]] {
            d2.push(&row).unwrap();
        }
        let e = max_differences(&c, &d2).unwrap_err().to_string();
        assert!(e.contains("different time grids"), "{e}");
        b.push(&[0.003, 0.0, 0.0, 0.0, 0.0]).unwrap();
        let e = max_differences(&a, &b).unwrap_err().to_string();
        assert!(e.contains("3 and 4 rows"), "{e}");
    }

    #[test]
    fn csv_reader_reads_the_written_format() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("r.csv");
        std::fs::write(&p, "\"time\",\"a\"\n0,1.5\n0.001,-2e-3\n").unwrap();
        let t = read_csv(&p).unwrap();
        assert_eq!(t.time(), &[0.0, 0.001]);
        assert_eq!(t.column("a").unwrap(), &[1.5, -0.002]);
        std::fs::write(&p, "\"time\",\"a\"\n0,x\n").unwrap();
        let e = format!("{:#}", read_csv(&p).unwrap_err());
        assert!(e.contains("line 2"), "{e}");
    }
}
