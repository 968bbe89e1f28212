//! What a run is made of, worked out from the experiment and its units before anything runs:
//! start values, the mode's label, the recorded columns, the timing.

use super::{DEFAULT_STEP, RunOptions};
use crate::config::Config;
use crate::fmi::CoSimUnit;
use anyhow::{Result, anyhow, bail};
use cosim::system::StartValue;

fn numeric(v: &StartValue) -> Option<f64> {
    match v {
        StartValue::Real(x) => Some(*x),
        StartValue::Integer(i) => Some(*i as f64),
        StartValue::Text(s) => s.trim().parse().ok(),
        StartValue::Boolean(_) => None,
    }
}

pub(super) fn find_var<'a>(
    units: &'a [Box<dyn CoSimUnit>],
    full: &str,
) -> Option<&'a crate::fmi::VarInfo> {
    let (inst, var) = full.split_once('.')?;
    units
        .iter()
        .find(|u| u.instance_name() == inst)?
        .info()
        .variable(var)
}

/// Start values in order: config, then `sets` (`--set`), then scaled entries (whose base,
/// when not given, is the variable's start in its model description, found by `lookup`).
pub fn start_values(
    cfg: &Config,
    sets: &[(String, StartValue)],
    lookup: &dyn Fn(&str) -> Option<crate::fmi::VarInfo>,
) -> Result<Vec<(String, StartValue)>> {
    let mut starts = cfg.start_values()?;
    starts.extend(sets.iter().cloned());
    for (full, factor) in &cfg.scale {
        let given = starts
            .iter()
            .rev()
            .find(|(n, _)| n == full)
            .and_then(|(_, v)| numeric(v));
        let base = match given {
            Some(b) => b,
            None => {
                let var = lookup(full)
                    .ok_or_else(|| anyhow!("cannot scale '{full}': no such variable"))?;
                var.start
                    .as_deref()
                    .and_then(|s| s.trim().parse::<f64>().ok())
                    .ok_or_else(|| {
                        anyhow!("cannot scale '{full}': it has no numeric start value")
                    })?
            }
        };
        starts.push((full.clone(), StartValue::Real(base * factor)));
    }
    Ok(starts)
}

/// The mode label of metrics.json: the config's `mode`, else the label of the effective value
/// of its `mode_variable`, else "custom". A config label naming one mode while the variable
/// selects another is refused: the rows of a comparison would be mislabelled.
pub(super) fn mode_label(
    cfg: &Config,
    starts: &[(String, StartValue)],
    units: &[Box<dyn CoSimUnit>],
) -> Result<String> {
    let variable = cfg.mode_variable.as_deref().unwrap_or_default();
    // A value given by an Enumeration item's name (`--set controller.mode=pd`) is its value.
    let item = |v: &StartValue| match v {
        StartValue::Text(s) => Some(find_var(units, variable)?.item(s.trim())? as f64),
        _ => None,
    };
    let given = starts
        .iter()
        .rev()
        .find(|(n, _)| n == variable)
        .and_then(|(_, v)| numeric(v).or_else(|| item(v)));
    let xml =
        || find_var(units, variable).and_then(|v| v.start.as_deref()?.trim().parse::<f64>().ok());
    let value = given.or_else(xml);
    let effective = value.and_then(|m| cfg.mode_label(m as i64));
    match (&cfg.mode, effective) {
        (Some(label), Some(actual))
            if cfg.modes.iter().any(|m| &m.label == label) && label != actual =>
        {
            bail!(
                "the experiment is labelled mode '{label}' but {variable} = {} selects '{actual}'",
                value.unwrap_or_default()
            )
        }
        (Some(label), _) => Ok(label.clone()),
        (None, Some(actual)) => Ok(actual.to_string()),
        (None, None) => Ok("custom".to_string()),
    }
}

/// The names `patterns` stand for: each name as it is (with one FMU a variable may be named
/// alone), each glob pattern (`*`, `?`, `[…]`) as every signal and `instance.variable` it
/// matches, in declaration order — with one FMU matched against the variable's own name too
/// (`--record 'h*'`). The independent variable (time, already the first column) is no match;
/// String variables are (they go to the file's text columns). A pattern that matches nothing
/// is an error naming it. A name that is exactly a signal's or a variable's is that one, not a
/// pattern: an FMI 3.0 array element (`osc.y[2]`) would otherwise be the class `[2]`.
fn expand_patterns(
    patterns: &[String],
    cfg: &Config,
    units: &[Box<dyn CoSimUnit>],
) -> Result<Vec<String>> {
    let single = units.len() == 1;
    let exact = |p: &str| {
        cfg.signals.iter().any(|s| s.name == p)
            || units.iter().any(|u| {
                u.info().variables.iter().any(|v| {
                    (single && v.name == p)
                        || p.strip_prefix(u.instance_name())
                            .and_then(|rest| rest.strip_prefix('.'))
                            == Some(v.name.as_str())
                })
            })
    };
    let mut out = Vec::new();
    for p in patterns {
        if !p.contains(['*', '?', '[']) || exact(p) {
            let signal = cfg.signals.iter().any(|s| &s.name == p);
            out.push(match signal {
                true => p.clone(),
                false => cfg.qualify(p).unwrap_or_else(|| p.clone()),
            });
            continue;
        }
        let pattern = glob::Pattern::new(p).map_err(|e| anyhow!("record pattern '{p}': {e}"))?;
        let signals = cfg
            .signals
            .iter()
            .filter(|s| pattern.matches(&s.name))
            .map(|s| s.name.clone());
        let variables = units.iter().flat_map(|u| {
            u.info()
                .variables
                .iter()
                .filter(|v| v.causality != crate::fmi::Causality::Independent)
                .filter(|v| {
                    pattern.matches(&format!("{}.{}", u.instance_name(), v.name))
                        || (single && pattern.matches(&v.name))
                })
                .map(|v| format!("{}.{}", u.instance_name(), v.name))
        });
        let before = out.len();
        out.extend(signals.chain(variables));
        if out.len() == before {
            bail!("record pattern '{p}' matches no signal or variable");
        }
    }
    Ok(out)
}

/// The recorded columns, and the names `--record` chose for results.csv, if it did.
pub(super) fn record_list(
    cfg: &Config,
    opts: &RunOptions,
    units: &[Box<dyn CoSimUnit>],
    extra: &[String],
) -> Result<(Vec<String>, Option<Vec<String>>)> {
    let chosen = match &opts.record {
        Some(r) => Some(expand_patterns(r, cfg, units)?),
        None => None,
    };
    let mut list: Vec<String> = match (&chosen, &cfg.record) {
        (Some(c), _) => c.clone(),
        (None, Some(r)) => expand_patterns(r, cfg, units)?,
        // As FMPy records: the signals, and every output of every unit.
        (None, None) => cfg
            .signals
            .iter()
            .map(|s| s.name.clone())
            .chain(cfg.connections.iter().map(|c| c.from.clone()))
            .chain(units.iter().flat_map(|u| {
                u.info()
                    .variables
                    .iter()
                    .filter(|v| v.causality == crate::fmi::Causality::Output)
                    .map(|v| format!("{}.{}", u.instance_name(), v.name))
            }))
            .collect(),
    };
    // What the hooks show is recorded too (it stays out of a --record file).
    let needed = cfg
        .axes
        .iter()
        .flat_map(|a| [a.output.clone(), a.reference.clone()])
        .chain(cfg.motors.iter().map(|m| m.signal.clone()))
        .chain(extra.iter().cloned());
    for n in needed {
        if !list.contains(&n) {
            list.push(n);
        }
    }
    let mut seen = std::collections::HashSet::new();
    list.retain(|n| seen.insert(n.clone()));
    if cfg.record_optional && chosen.is_none() {
        list.retain(|n| {
            let keep = !n.contains('.') || find_var(units, n).is_some();
            if !keep {
                log::warn!("not recording '{n}': the FMU has no such variable");
            }
            keep
        });
    }
    Ok((list, chosen))
}

/// Positions of the chosen names among the system's numeric columns (String variables go to
/// the file's text columns whatever is chosen).
pub(super) fn selection_of(chosen: &[String], columns: &[String]) -> Vec<usize> {
    let mut seen = std::collections::HashSet::new();
    chosen
        .iter()
        .filter(|n| seen.insert(n.as_str()))
        .filter_map(|n| columns.iter().position(|c| c == n))
        .collect()
}

/// Says once, when the FMUs' default experiments differ, which one the run takes (the
/// first FMU's that has one).
fn note_differing_defaults(infos: &[&crate::fmi::ModelInfo]) {
    let with: Vec<_> = infos
        .iter()
        .filter_map(|i| Some((i.model_name.as_str(), i.default_experiment?)))
        .collect();
    let key = |d: &crate::fmi::DefaultExperiment| (d.start, d.stop, d.step);
    if with.iter().all(|(_, d)| key(d) == key(&with[0].1)) {
        return;
    }
    let f = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v} s"));
    let list: Vec<String> = with
        .iter()
        .map(|(m, d)| {
            format!(
                "{m}: start {}, stop {}, step {}",
                f(d.start),
                f(d.stop),
                f(d.step)
            )
        })
        .collect();
    log::warn!(
        "the FMUs' default experiments differ ({}): the run takes {}'s where the experiment \
         and the command line give none",
        list.join("; "),
        with[0].0
    );
}

/// Start time, stop time and communication step of a run: the command line, else the
/// experiment, else the first FMU's default experiment (else t0 = 0 and [`DEFAULT_STEP`]);
/// refused when they cannot make a run.
pub fn timing(
    cfg: &Config,
    opts: &RunOptions,
    infos: &[&crate::fmi::ModelInfo],
) -> Result<(f64, f64, f64)> {
    let default_exp = infos.iter().find_map(|i| i.default_experiment);
    let given = (
        cfg.start_time.is_some(),
        opts.stop.or(cfg.stop_time).is_some(),
        opts.step.or(cfg.step).is_some(),
    );
    if given != (true, true, true) {
        note_differing_defaults(infos);
    }
    let t0 = cfg
        .start_time
        .or(default_exp.as_ref().and_then(|d| d.start))
        .unwrap_or(0.0);
    let stop = opts
        .stop
        .or(cfg.stop_time)
        .or(default_exp.as_ref().and_then(|d| d.stop))
        .ok_or_else(|| anyhow!("no stop time: give stop_time in the config or --stop"))?;
    let h = opts
        .step
        .or(cfg.step)
        .or(default_exp.as_ref().and_then(|d| d.step))
        .unwrap_or(DEFAULT_STEP);
    let step_ok = h > 0.0 && h.is_finite();
    if !step_ok {
        bail!("the communication step must be positive and finite, got {h}");
    }
    let stop_ok = stop > t0 && stop.is_finite();
    if !stop_ok {
        bail!("the stop time {stop} s must be finite and after the start time {t0} s");
    }
    if h > stop - t0 {
        bail!(
            "the communication step {h} s is longer than the run from {t0} s to {stop} s: \
             give a shorter --step or a later --stop"
        );
    }
    Ok((t0, stop, h))
}
