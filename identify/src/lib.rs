#![warn(missing_docs)]

//! `hil-runner identify --data RUN.csv --param NAME=LO:HI ...`: estimates plant parameters from
//! a logged run by simulating the plant FMU on the logged inputs and minimising the output
//! error with CMA-ES (the `cmaes` crate), a generation's candidates evaluated in parallel, from
//! several seeded restarts whose spread is the estimates' uncertainty.
//!
//! The data: a CSV with `time`, the inputs `u1`, `u2` (held over each interval, as the
//! controller's commands are) and the outputs `psi`, `phi` in rad, each column also accepted as
//! `plant.X` or `controller.X` (a HIL or `simulate` results.csv serves as it is); `d_psi`,
//! `d_phi` are used when present. The plant starts at rest at the first logged angles (within
//! its stops: sensor noise may log them just beyond).
//!
//! Every evaluation simulates the whole log, so its work is bounded before the fit starts: a
//! time step more than [`MAX_GAP`] times the log's median is refused (a gap in the log would
//! be simulated as one long interval on held inputs), and so are bounds that make the plant
//! take more than [`MAX_PLANT_STEPS`] internal steps over the log (`solver_step` far below
//! the logged step).
//!
//! The parameters and the log, read as the command reads them:
//!
//! ```
//! use identify::{Bounded, Data, parse_param};
//!
//! let p = parse_param("plant.a_psi=0.003:0.008").unwrap();
//! assert_eq!(p, Bounded { name: "a_psi".into(), lo: 0.003, hi: 0.008 });
//! assert!(parse_param("a_psi=0.008:0.003").is_err()); // LO < HI
//!
//! // A results.csv serves as it is: `controller.u1`, `plant.psi`, … are found by their names.
//! let mut csv = String::from("time,controller.u1,controller.u2,plant.psi,plant.phi\n");
//! for i in 0..20 {
//!     let t = i as f64 * 0.01;
//!     csv += &format!("{t},0.5,0.0,{},0.0\n", 0.1 * t);
//! }
//! let dir = tempfile::tempdir().unwrap();
//! let path = dir.path().join("run.csv");
//! std::fs::write(&path, csv).unwrap();
//! let data = Data::read(&path).unwrap();
//! assert_eq!((data.t.len(), data.u1[3], data.d_psi.is_none()), (20, 0.5, true));
//!
//! // The objective: RMS output error in degrees. ψ off by 0.01 rad, φ exact.
//! let sim = [data.psi.iter().map(|x| x + 0.01).collect(), data.phi.clone()];
//! let (psi, phi, both) = identify::rms_deg(&data, &sim);
//! let deg = 0.01_f64.to_degrees();
//! assert!((psi - deg).abs() < 1e-12 && phi == 0.0);
//! assert!((both - deg / 2f64.sqrt()).abs() < 1e-12);
//! ```
//!
//! The fit itself simulates the plant FMU (needs it packed):
//!
//! ```no_run
//! use experiment::loader::{PathOrigin, load_fmu};
//!
//! let data = identify::Data::read("run.csv".as_ref())?;
//! let params = [identify::parse_param("a_psi=0.003:0.008").map_err(anyhow::Error::msg)?];
//! let fmu = load_fmu("plant", "dist/CE150Plant.fmu".as_ref(), &PathOrigin::BuiltIn)?;
//! let report = identify::identify(&fmu, &data, &params, 3, 1, 2000)?;
//! let a = &report.params["plant.a_psi"];
//! println!("a_psi = {} ± {} (RMS {} deg)", a.estimate, a.std_over_restarts, report.rms_deg);
//! # Ok::<(), anyhow::Error>(())
//! ```

use anyhow::{Context, Result, anyhow, bail};
use cmaes::{CMAESOptions, DVector};
use experiment::fmi::{Fmu, Interface, UnitOptions};
use experiment::loader::{PathOrigin, load_fmu};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// A fit, as `hil-runner identify` takes it.
#[derive(Debug, Clone)]
pub struct IdentifyOptions {
    /// The logged run (CSV: time, u1, u2, psi, phi; optional d_psi, d_phi).
    pub data: PathBuf,
    /// A plant parameter to estimate and its bounds, e.g. a_psi=0.003:0.008 (repeatable).
    pub params: Vec<String>,
    /// The plant FMU [default: CE150Plant.fmu as for simulate].
    pub plant: Option<PathBuf>,
    /// Independent CMA-ES runs from different seeds (the estimates' spread).
    pub restarts: usize,
    /// The first restart's seed (the others follow it).
    pub seed: u64,
    /// Function evaluations per restart at most.
    pub max_evals: usize,
    /// Where identify.json, params.toml, fitted.csv and fit.png go.
    pub out: PathBuf,
    /// Draw fit.png.
    pub plots: bool,
}

/// The largest time step of a log, as a multiple of its median step.
pub const MAX_GAP: f64 = 100.0;

/// The most internal steps the plant may take over the log in one evaluation (each
/// logged interval at least one): at some 0.1 µs a step, a second an evaluation.
pub const MAX_PLANT_STEPS: f64 = 1e7;

/// A logged run: time and the columns the fit uses.
#[derive(Debug, Clone)]
pub struct Data {
    /// The logged times, strictly increasing \[s\] (of two rows at one time, a Model Exchange
    /// run's rows either side of an event, the later one is kept).
    pub t: Vec<f64>,
    /// The main motor's input, held from each time to the next \[MU\].
    pub u1: Vec<f64>,
    /// The side motor's input, held likewise \[MU\].
    pub u2: Vec<f64>,
    /// The disturbance torque on the elevation axis, if logged \[N·m\].
    pub d_psi: Option<Vec<f64>>,
    /// The disturbance torque on the azimuth axis, if logged \[N·m\].
    pub d_phi: Option<Vec<f64>>,
    /// The measured elevation \[rad\].
    pub psi: Vec<f64>,
    /// The measured azimuth \[rad\].
    pub phi: Vec<f64>,
}

impl Data {
    /// Reads `path`; every problem names the file and the column or line.
    pub fn read(path: &Path) -> Result<Data> {
        let at = |m: String| anyhow!("data {}: {m}", path.display());
        let file = cosim::file::open_limited(path, cosim::file::DATA_LIMIT)
            .map_err(|e| at(e.to_string()))?;
        let mut r = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(file);
        let header: Vec<String> = r
            .headers()
            .map_err(|e| at(e.to_string()))?
            .iter()
            .map(String::from)
            .collect();
        let find = |name: &str| {
            [
                name.to_string(),
                format!("plant.{name}"),
                format!("controller.{name}"),
            ]
            .iter()
            .find_map(|n| header.iter().position(|h| h == n))
        };
        let need = |name: &str| {
            find(name).ok_or_else(|| {
                at(format!(
                    "no column '{name}' (nor plant.{name} or controller.{name}); it has {}",
                    header.join(", ")
                ))
            })
        };
        let cols = [
            need("time")?,
            need("u1")?,
            need("u2")?,
            need("psi")?,
            need("phi")?,
        ];
        let (dp, df) = (find("d_psi"), find("d_phi"));
        // The line of each row, for the time-step check once the median is known.
        let mut lines = Vec::new();
        let mut d = Data {
            t: vec![],
            u1: vec![],
            u2: vec![],
            d_psi: dp.map(|_| vec![]),
            d_phi: df.map(|_| vec![]),
            psi: vec![],
            phi: vec![],
        };
        for rec in r.records() {
            let rec = rec.map_err(|e| at(e.to_string()))?;
            let line = rec.position().map_or(0, |p| p.line());
            let num = |k: usize| -> Result<f64> {
                rec.get(k)
                    .and_then(|s| s.parse::<f64>().ok())
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| {
                        at(format!(
                            "line {line}, column '{}': '{}' is not a finite number",
                            header[k],
                            rec.get(k).unwrap_or("")
                        ))
                    })
            };
            let t = num(cols[0])?;
            if let Some(&last) = d.t.last()
                && t <= last
            {
                if t < last {
                    return Err(at(format!(
                        "line {line}: time {t} does not increase (previous {last})"
                    )));
                }
                // The same time twice: the rows a Model Exchange run records just before and
                // just after an event (as FMPy does); the one after it stands.
                d.t.pop();
                lines.pop();
                for v in [&mut d.u1, &mut d.u2, &mut d.psi, &mut d.phi] {
                    v.pop();
                }
                for v in [d.d_psi.as_mut(), d.d_phi.as_mut()].into_iter().flatten() {
                    v.pop();
                }
            }
            d.t.push(t);
            lines.push(line);
            d.u1.push(num(cols[1])?);
            d.u2.push(num(cols[2])?);
            d.psi.push(num(cols[3])?);
            d.phi.push(num(cols[4])?);
            if let (Some(k), Some(v)) = (dp, d.d_psi.as_mut()) {
                v.push(num(k)?);
            }
            if let (Some(k), Some(v)) = (df, d.d_phi.as_mut()) {
                v.push(num(k)?);
            }
        }
        if d.t.len() < 10 {
            return Err(at(format!("{} rows: too few to fit anything", d.t.len())));
        }
        let median = median_step(&d);
        for (i, w) in d.t.windows(2).enumerate() {
            if w[1] - w[0] > MAX_GAP * median {
                return Err(at(format!(
                    "line {}: time {} is {} s after the previous row's {}, more than {MAX_GAP} \
                     times the log's median step of {median} s: every evaluation would simulate \
                     the gap on held inputs; give the log without it",
                    lines[i + 1],
                    w[1],
                    w[1] - w[0],
                    w[0]
                )));
            }
        }
        Ok(d)
    }
}

/// One parameter to estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct Bounded {
    /// The plant's variable, without `plant.`.
    pub name: String,
    /// The lower bound of the search (in the variable's unit).
    pub lo: f64,
    /// The upper bound, above `lo`.
    pub hi: f64,
}

/// `NAME=LO:HI` (NAME with or without `plant.`).
pub fn parse_param(s: &str) -> Result<Bounded, String> {
    let bad = || format!("--param {s}: expected NAME=LO:HI, e.g. a_psi=0.003:0.008");
    let (name, range) = s.split_once('=').ok_or_else(bad)?;
    let (lo, hi) = range.split_once(':').ok_or_else(bad)?;
    let (lo, hi): (f64, f64) = (
        lo.trim().parse().map_err(|_| bad())?,
        hi.trim().parse().map_err(|_| bad())?,
    );
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(format!(
            "--param {s}: the bounds must be finite with LO < HI"
        ));
    }
    let name = name.trim();
    Ok(Bounded {
        name: name.strip_prefix("plant.").unwrap_or(name).to_string(),
        lo,
        hi,
    })
}

/// Simulates the plant on the logged inputs with `values` of `params`; returns ψ and φ at
/// every logged time (the first the logged start).
pub fn simulate(
    fmu: &Fmu,
    data: &Data,
    params: &[Bounded],
    values: &[f64],
) -> Result<[Vec<f64>; 2]> {
    let mut unit = fmu.instantiate("plant", Interface::CoSimulation, &UnitOptions::default())?;
    let info = unit.info().clone();
    let vr = |name: &str| -> Result<u32> {
        info.variable(name)
            .map(|v| v.vr)
            .ok_or_else(|| anyhow!("the plant FMU has no variable '{name}'"))
    };
    let (t0, t1) = (data.t[0], data.t[data.t.len() - 1]);
    unit.setup_experiment(t0, Some(t1), None)?;
    unit.enter_initialization()?;
    // The first logged angles, inside the stops (sensor noise may put them just beyond).
    let start_of = |name: &str| {
        params
            .iter()
            .zip(values)
            .find(|(p, _)| p.name == name)
            .map(|(_, v)| *v)
            .or_else(|| info.variable(name)?.start.as_deref()?.trim().parse().ok())
    };
    let inside = |x: f64, lo: &str, hi: &str| {
        let x = start_of(lo).map_or(x, |l| x.max(l));
        start_of(hi).map_or(x, |h| x.min(h))
    };
    let mut vrs = vec![vr("psi0")?, vr("phi0")?];
    let mut xs = vec![
        inside(data.psi[0], "psi_min", "psi_max"),
        inside(data.phi[0], "phi_min", "phi_max"),
    ];
    for (p, v) in params.iter().zip(values) {
        vrs.push(vr(&p.name)?);
        xs.push(*v);
    }
    unit.set_real(&vrs, &xs)?;
    unit.exit_initialization()?;
    let inputs = [vr("u1")?, vr("u2")?, vr("d_psi")?, vr("d_phi")?];
    let outputs = [vr("psi")?, vr("phi")?];
    let (mut psi, mut phi) = (vec![data.psi[0]], vec![data.phi[0]]);
    let mut y = [0.0; 2];
    for i in 0..data.t.len() - 1 {
        let d = |c: &Option<Vec<f64>>| c.as_ref().map_or(0.0, |v| v[i]);
        unit.set_real(
            &inputs,
            &[data.u1[i], data.u2[i], d(&data.d_psi), d(&data.d_phi)],
        )?;
        unit.do_step(data.t[i], data.t[i + 1] - data.t[i])?;
        unit.get_real(&outputs, &mut y)?;
        psi.push(y[0]);
        phi.push(y[1]);
    }
    unit.terminate()?;
    Ok([psi, phi])
}

/// The plant's internal steps over the log in one evaluation, at the smallest `solver_step`
/// the bounds allow (its start in the model description when not estimated): refused above
/// [`MAX_PLANT_STEPS`], naming the parameter. A plant without `solver_step` steps once an
/// interval, which the log's size bounds.
pub fn plant_steps_bounded(fmu: &Fmu, data: &Data, params: &[Bounded]) -> Result<()> {
    const NAME: &str = "solver_step";
    let Some(var) = fmu.info().variable(NAME) else {
        return Ok(());
    };
    let given = params.iter().find(|p| p.name == NAME);
    let h = match given {
        Some(p) => p.lo,
        None => match var
            .start
            .as_deref()
            .and_then(|s| s.trim().parse::<f64>().ok())
        {
            Some(h) => h,
            None => return Ok(()),
        },
    };
    let steps: f64 = data
        .t
        .windows(2)
        .map(|w| ((w[1] - w[0]) / h).ceil().max(1.0))
        .sum();
    if steps.is_nan() || steps > MAX_PLANT_STEPS {
        let horizon = data.t[data.t.len() - 1] - data.t[0];
        let (what, remedy) = match given {
            Some(p) => (
                format!("--param {NAME}={:?}:{:?}: at {h:?} s", p.lo, p.hi),
                "raise the lower bound",
            ),
            None => (
                format!("the plant's {NAME} of {h} s (its start value)"),
                "give a shorter log",
            ),
        };
        bail!(
            "{what} the plant takes {steps:.3e} steps over the log's {horizon} s in every \
             evaluation, more than the {MAX_PLANT_STEPS:e} identify takes: {remedy} (the log's \
             median step is {} s)",
            median_step(data)
        );
    }
    Ok(())
}

/// The median of the log's time steps.
fn median_step(data: &Data) -> f64 {
    let mut steps: Vec<f64> = data.t.windows(2).map(|w| w[1] - w[0]).collect();
    let mid = steps.len() / 2;
    *steps.select_nth_unstable_by(mid, f64::total_cmp).1
}

/// RMS errors in degrees: (ψ, φ, both).
pub fn rms_deg(data: &Data, sim: &[Vec<f64>; 2]) -> (f64, f64, f64) {
    let ms = |a: &[f64], b: &[f64]| {
        a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64
    };
    let (p, f) = (ms(&sim[0], &data.psi), ms(&sim[1], &data.phi));
    let d = 180.0 / std::f64::consts::PI;
    (p.sqrt() * d, f.sqrt() * d, ((p + f) / 2.0).sqrt() * d)
}

/// One parameter's result in identify.json.
#[derive(Debug, Clone, Serialize)]
pub struct Estimate {
    /// The value of the best restart (lowest RMS error).
    pub estimate: f64,
    /// Standard deviation over the restarts' results (0 with one restart).
    pub std_over_restarts: f64,
    /// The search's lower bound.
    pub lo: f64,
    /// The search's upper bound.
    pub hi: f64,
    /// Each restart's best value, in restart order.
    pub restarts: Vec<f64>,
}

/// A fit's result, as identify.json holds it.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// The logged run's path (empty until [`command`] fills it in).
    pub data: String,
    /// The logged rows fitted.
    pub samples: usize,
    /// The estimates by `plant.NAME`.
    pub params: std::collections::BTreeMap<String, Estimate>,
    /// RMS error of ψ with the estimates \[deg\].
    pub rms_deg_psi: f64,
    /// RMS error of φ with the estimates \[deg\].
    pub rms_deg_phi: f64,
    /// RMS error of both axes together, the objective minimised \[deg\].
    pub rms_deg: f64,
    /// Objective evaluations (each a simulation of the whole log) over every restart.
    pub evaluations: usize,
}

/// The fit: each restart's best point, the best over restarts as the estimate.
pub fn identify(
    fmu: &Fmu,
    data: &Data,
    params: &[Bounded],
    restarts: usize,
    seed: u64,
    max_evals: usize,
) -> Result<Report> {
    // A first run with the bounds' midpoints: an unknown name or a refused value fails here,
    // naming it, instead of as a large objective value.
    let mid: Vec<f64> = params.iter().map(|p| 0.5 * (p.lo + p.hi)).collect();
    simulate(fmu, data, params, &mid).context("the plant at the bounds' midpoints")?;
    let evaluations = std::sync::atomic::AtomicUsize::new(0);
    // Normalised coordinates in [0, 1]; outside them the point is clamped and penalised.
    let objective = |x: &DVector<f64>| -> f64 {
        evaluations.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let mut penalty = 0.0;
        let values: Vec<f64> = params
            .iter()
            .zip(x.iter())
            .map(|(p, &z)| {
                let c = z.clamp(0.0, 1.0);
                penalty += (z - c).powi(2);
                p.lo + c * (p.hi - p.lo)
            })
            .collect();
        match simulate(fmu, data, params, &values) {
            Ok(sim) => rms_deg(data, &sim).2 + 1e3 * penalty,
            Err(_) => f64::MAX,
        }
    };
    if fmu.info().once_per_process {
        eprintln!(
            "note: {} declares canBeInstantiatedOnlyOncePerProcess: candidates one at a time",
            fmu.path().display()
        );
    }
    let mut points = Vec::new();
    for r in 0..restarts.max(1) {
        let mut state = CMAESOptions::new(vec![0.5; params.len()], 0.3)
            .seed(seed.wrapping_add(r as u64))
            .max_function_evals(max_evals)
            .tol_fun(1e-10)
            .tol_x(1e-6)
            .build(&objective)
            .map_err(|e| anyhow!("CMA-ES options: {e:?}"))?;
        // Candidates in parallel are instances at once: not for an FMU that allows one.
        let end = if fmu.info().once_per_process {
            state.run()
        } else {
            state.run_parallel()
        };
        let best = end
            .overall_best
            .ok_or_else(|| anyhow!("CMA-ES found no valid point (reasons: {:?})", end.reasons))?;
        let values: Vec<f64> = params
            .iter()
            .zip(best.point.iter())
            .map(|(p, &z)| p.lo + z.clamp(0.0, 1.0) * (p.hi - p.lo))
            .collect();
        points.push((best.value, values));
    }
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    let best = points[0].1.clone();
    let sim = simulate(fmu, data, params, &best)?;
    let (rp, rf, r) = rms_deg(data, &sim);
    let n = points.len() as f64;
    let estimates = params
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let all: Vec<f64> = points.iter().map(|(_, v)| v[k]).collect();
            let mean = all.iter().sum::<f64>() / n;
            let std = if all.len() > 1 {
                (all.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
            } else {
                0.0
            };
            (
                format!("plant.{}", p.name),
                Estimate {
                    estimate: best[k],
                    std_over_restarts: std,
                    lo: p.lo,
                    hi: p.hi,
                    restarts: all,
                },
            )
        })
        .collect();
    Ok(Report {
        data: String::new(),
        samples: data.t.len(),
        params: estimates,
        rms_deg_psi: rp,
        rms_deg_phi: rf,
        rms_deg: r,
        evaluations: evaluations.into_inner(),
    })
}

/// `identify`: writes identify.json, params.toml (for `--params`), fitted.csv and fit.png.
pub fn command(args: &IdentifyOptions) -> Result<i32> {
    let params: Vec<Bounded> = args
        .params
        .iter()
        .map(|s| parse_param(s))
        .collect::<Result<_, _>>()
        .map_err(anyhow::Error::msg)?;
    for (k, p) in params.iter().enumerate() {
        if params[..k].iter().any(|q| q.name == p.name) {
            bail!("--param {}: given twice", p.name);
        }
    }
    let data = Data::read(&args.data)?;
    let path = args
        .plant
        .clone()
        .unwrap_or_else(|| experiment::ce150::default_fmu(experiment::ce150::PLANT_FILE));
    let fmu = load_fmu("plant", &path, &PathOrigin::BuiltIn)?;
    for p in &params {
        let v = fmu
            .info()
            .variable(&p.name)
            .ok_or_else(|| anyhow!("--param {}: the plant FMU has no such parameter", p.name))?;
        if v.causality != experiment::fmi::Causality::Parameter
            || v.ty != experiment::fmi::VarType::Real
        {
            bail!("--param {}: not a Real parameter of the plant", p.name);
        }
        if v.min.is_some_and(|m| p.lo < m) || v.max.is_some_and(|m| p.hi > m) {
            bail!(
                "--param {}: bounds [{}, {}] leave the parameter's range [{}, {}]",
                p.name,
                p.lo,
                p.hi,
                v.min.map_or("-inf".into(), |m| m.to_string()),
                v.max.map_or("inf".into(), |m| m.to_string())
            );
        }
    }
    plant_steps_bounded(&fmu, &data, &params)?;
    let mut report = identify(
        &fmu,
        &data,
        &params,
        args.restarts,
        args.seed,
        args.max_evals,
    )?;
    report.data = args.data.display().to_string();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let text = serde_json::to_string_pretty(&report)? + "\n";
    std::fs::write(args.out.join("identify.json"), text)?;
    let mut toml = String::from(
        "# Identified by hil-runner identify: `simulate --params FILE` (and hil) take these.\n[start]\n",
    );
    for (name, e) in &report.params {
        toml.push_str(&format!("\"{name}\" = {:?}\n", e.estimate));
    }
    std::fs::write(args.out.join("params.toml"), toml)?;
    let values: Vec<f64> = params
        .iter()
        .map(|p| report.params[&format!("plant.{}", p.name)].estimate)
        .collect();
    let sim = simulate(&fmu, &data, &params, &values)?;
    let mut w = csv::Writer::from_path(args.out.join("fitted.csv"))?;
    w.write_record([
        "time",
        "psi_measured",
        "psi_fitted",
        "phi_measured",
        "phi_fitted",
    ])?;
    let fitted = sim[0].iter().zip(&sim[1]);
    for (((t, psi), phi), (psi_fit, phi_fit)) in
        data.t.iter().zip(&data.psi).zip(&data.phi).zip(fitted)
    {
        w.write_record([t, psi, psi_fit, phi, phi_fit].map(|x| x.to_string()))?;
    }
    w.flush()?;
    if args.plots {
        fit_figure(&args.out, &data, &sim, report.rms_deg)?;
    }
    for (name, e) in &report.params {
        println!(
            "{name:<14} {:>12.6e}  ± {:.2e} over {} restart(s)  in [{}, {}]",
            e.estimate,
            e.std_over_restarts,
            e.restarts.len(),
            e.lo,
            e.hi
        );
    }
    println!(
        "RMS error {:.4} deg (psi {:.4}, phi {:.4}) over {} samples, {} evaluations; wrote {}",
        report.rms_deg,
        report.rms_deg_psi,
        report.rms_deg_phi,
        report.samples,
        report.evaluations,
        args.out.display()
    );
    Ok(0)
}

/// `fit.png` and `fit.svg` in `dir`: per axis the measured angle (solid, above) over the fitted
/// one (dashed, beneath: where they agree both still show), and below them the residual
/// measured − fitted, all in degrees.
pub fn fit_figure(
    dir: &Path,
    data: &Data,
    sim: &[Vec<f64>; 2],
    rms_deg: f64,
) -> Result<Vec<PathBuf>, figures::PlotError> {
    use figures::plot::{PALETTE, Panel, Series, Style};
    let d = 180.0 / std::f64::consts::PI;
    let deg = |v: &[f64]| v.iter().map(|x| x * d).collect::<Vec<f64>>();
    let panel = |axis: &str, measured: &[f64], fitted: &[f64]| Panel {
        title: format!("{}: measured and fitted", figures::run::quantity(axis)),
        y_label: format!("{} [deg]", figures::run::quantity(axis)),
        series: vec![
            Series {
                label: "fitted".into(),
                t: &data.t,
                y: deg(fitted),
                style: Style {
                    color: Some(PALETTE[1]),
                    dashed: true,
                    width: 3,
                },
            },
            Series {
                label: "measured".into(),
                t: &data.t,
                y: deg(measured),
                style: Style {
                    width: 2,
                    ..Style::solid(PALETTE[0])
                },
            },
        ],
        ..Panel::default()
    };
    let residual = |axis: &str, measured: &[f64], fitted: &[f64]| {
        let sym = figures::run::symbol(axis);
        Panel {
            title: format!("residual, {}", figures::run::quantity(axis)),
            y_label: format!("{sym} − {sym}_fit [deg]"),
            series: vec![Series {
                label: "measured − fit".into(),
                t: &data.t,
                y: measured
                    .iter()
                    .zip(fitted)
                    .map(|(m, f)| (m - f) * d)
                    .collect(),
                style: Style {
                    width: 2,
                    ..Style::solid(PALETTE[3])
                },
            }],
            ..Panel::default()
        }
    };
    figures::plot::write_figure_grid(
        dir,
        "fit",
        &format!("identification: measured and fitted angles, RMS {rms_deg:.3} deg"),
        &[
            panel("psi", &data.psi, &sim[0]),
            panel("phi", &data.phi, &sim[1]),
            residual("psi", &data.psi, &sim[0]),
            residual("phi", &data.phi, &sim[1]),
        ],
        2,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_are_read_and_refused_by_name() {
        assert_eq!(
            parse_param("plant.a_psi=0.003:0.008"),
            Ok(Bounded {
                name: "a_psi".into(),
                lo: 0.003,
                hi: 0.008
            })
        );
        assert!(
            parse_param("a_psi=0.008:0.003")
                .unwrap_err()
                .contains("LO < HI")
        );
        assert!(parse_param("a_psi").unwrap_err().contains("NAME=LO:HI"));
    }

    /// A results.csv of a Model Exchange run holds two rows at each event's time (before and
    /// after it, as FMPy records them): the log keeps the one after it.
    #[test]
    fn rows_either_side_of_an_event_leave_the_one_after_it() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("me.csv");
        let mut text = String::from("\"time\",\"plant.u1\",\"u2\",\"plant.psi\",\"phi\"\n");
        for i in 0..12 {
            let t = i as f64 * 0.01;
            text.push_str(&format!("{t},0.5,0,{},0\n", -0.7 + t));
            if i == 5 {
                text.push_str(&format!("{t},0.5,0,{},0\n", -0.6 + t));
            }
        }
        std::fs::write(&p, text).unwrap();
        let d = Data::read(&p).unwrap();
        assert_eq!(d.t.len(), 12);
        assert!(d.t.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(d.psi[5], -0.6 + 0.05);
        assert_eq!(d.psi[6], -0.7 + 0.06);
    }

    #[test]
    fn the_fit_figure_shows_the_measurement_above_the_fit_and_the_residuals() {
        use figures::plot::{PALETTE, svg::Svg};
        let t: Vec<f64> = (0..400).map(|i| i as f64 * 0.05).collect();
        let psi: Vec<f64> = t.iter().map(|t| 0.2 * (1.0 - (-t).exp())).collect();
        let phi: Vec<f64> = t.iter().map(|t| 0.1 * t.sin()).collect();
        // The fit 0.01 rad (0.573 deg) below the measurement throughout.
        let sim = [
            psi.iter().map(|v| v - 0.01).collect(),
            phi.iter().map(|v| v - 0.01).collect(),
        ];
        let data = Data {
            u1: vec![0.0; t.len()],
            u2: vec![0.0; t.len()],
            d_psi: None,
            d_phi: None,
            t,
            psi,
            phi,
        };
        let dir = tempfile::tempdir().unwrap();
        let files = fit_figure(dir.path(), &data, &sim, 0.573).unwrap();
        let svg = Svg::read(&files[1]);
        if !figures::fonts_available() {
            return;
        }
        for text in [
            "elevation ψ [deg]",
            "azimuth φ [deg]",
            "ψ − ψ_fit [deg]",
            "φ − φ_fit [deg]",
            "measured",
            "fitted",
            "measured − fit",
        ] {
            assert!(svg.has_text(text), "{text:?} in {:?}", svg.texts);
        }
        // The measured curve (solid) is drawn after the dashed fit of its panel: above it.
        let (measured, fitted) = (PALETTE[0].hex(), PALETTE[1].hex());
        let first = |c: &str| svg.strokes.iter().position(|(s, _, _)| s == c).unwrap();
        assert!(first(&fitted) < first(&measured));
        assert!(svg.curve_colors(100).contains(&measured));
        // The residual, 0.573 deg everywhere: its axis reads 0.573 +- 5 %, ticks at 0.56 ..
        assert!(svg.signed_zeros().is_empty());
        assert!(
            svg.texts.iter().any(|t| t.starts_with("0.5")),
            "{:?}",
            svg.texts
        );
    }
}
