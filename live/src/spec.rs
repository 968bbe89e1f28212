//! What the live page shows and lets change, fixed before the run from the experiment and the
//! units' model descriptions: the plotted columns in their display units, the plots, the
//! sources (references) and the tunable parameters with their ranges. Every command the page
//! sends is checked against it before it reaches the loop.

use anyhow::{Result, bail};
use experiment::config::Config;
use experiment::fmi::{Causality, DisplayUnit, ModelInfo, VarInfo, VarType, Variability};
use serde_json::{Value, json};

use crate::link::MAX_COLUMNS;

/// How the page shows a variable: its display unit if it declares one, else its own unit
/// (factor 1).
pub fn display_of(var: Option<&VarInfo>) -> DisplayUnit {
    match var.and_then(|v| v.display(v.display_unit.as_deref()?)) {
        Some(d) => d.clone(),
        None => DisplayUnit {
            name: var.and_then(|v| v.unit.clone()).unwrap_or_default(),
            factor: 1.0,
            offset: 0.0,
        },
    }
}

/// One plotted column.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// The results column's name (`instance.variable`, or a source's name).
    pub name: String,
    /// Its index in a recorded row (time at 0).
    pub row_index: usize,
    /// The unit the page shows it in.
    pub scale: DisplayUnit,
}

/// One plot of the page: an axis against its reference, the motors, or a `[[live]]` plot of
/// the experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct Plot {
    /// The plot's caption (the axis's name, `Motors`, or the `[[live]]` entry's title).
    pub title: String,
    /// Indices into [`LiveSpec::columns`].
    pub columns: Vec<usize>,
}

/// A value the page may change: a source or a tunable parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Setting {
    /// The source's name or the parameter's `instance.variable`.
    pub name: String,
    /// The unit the page shows and takes it in.
    pub scale: DisplayUnit,
    /// The lowest value accepted, in the variable's unit (for a source, the tightest over the
    /// inputs it drives).
    pub min: Option<f64>,
    /// The highest value accepted, in the variable's unit.
    pub max: Option<f64>,
    /// The value at the start of the run, in the variable's unit.
    pub value: Option<f64>,
    /// The model description's text for the variable.
    pub description: Option<String>,
    /// Integer or Enumeration: whole numbers only.
    pub integer: bool,
    /// For a source: its index in [`LiveSpec::columns`], whose samples carry its value as the
    /// run goes (the page's field shows the reference in force, not the table's first value).
    pub column: Option<usize>,
}

impl Setting {
    /// The page's value (display units) in the variable's unit, checked.
    pub fn check(&self, shown: f64) -> Result<f64, String> {
        if !shown.is_finite() {
            return Err(format!("{}: {shown} is not a finite number", self.name));
        }
        let v = self.scale.read(shown);
        let n = cosim_unit::number_text;
        if !v.is_finite() {
            return Err(format!(
                "{}: {} {} is {v} in its unit",
                self.name,
                n(shown),
                self.scale.name
            ));
        }
        if self.integer && v.fract() != 0.0 {
            return Err(format!("{}: {shown} is not a whole number", self.name));
        }
        let below = self.min.is_some_and(|m| v < m);
        let above = self.max.is_some_and(|m| v > m);
        if below || above {
            let b =
                |x: Option<f64>, none: &str| x.map_or(none.to_string(), |x| n(self.scale.show(x)));
            return Err(format!(
                "{} = {} {} is outside its range [{}, {}] {}",
                self.name,
                n(shown),
                self.scale.name,
                b(self.min, "-inf"),
                b(self.max, "inf"),
                self.scale.name
            ));
        }
        Ok(v)
    }

    fn json(&self) -> Value {
        let s = |x: Option<f64>| x.map(|x| self.scale.show(x));
        json!({
            "name": self.name, "unit": self.scale.name, "min": s(self.min), "max": s(self.max),
            "value": s(self.value), "description": self.description, "integer": self.integer,
            "column": self.column,
        })
    }
}

/// Everything the page needs.
#[derive(Debug, Clone, PartialEq)]
pub struct LiveSpec {
    /// The page's title: the experiment's scenario.
    pub title: String,
    /// How the run is paced (device, clock), for the page's header.
    pub about: String,
    /// The communication step \[s\].
    pub period_s: f64,
    /// The run's stop time \[s\].
    pub stop_time: f64,
    /// The columns the samples carry, each once (at most [`MAX_COLUMNS`]): the plotted ones,
    /// then the sources' that no plot shows.
    pub columns: Vec<Column>,
    /// The plots, in the page's order.
    pub plots: Vec<Plot>,
    /// The references the page may step or ramp.
    pub sources: Vec<Setting>,
    /// The units' tunable parameters the page may set.
    pub parameters: Vec<Setting>,
}

impl LiveSpec {
    /// The spec as `/api/info` sends it: ranges and values in display units.
    pub fn json(&self) -> Value {
        json!({
            "title": self.title, "about": self.about, "period_s": self.period_s,
            "stop_time": self.stop_time,
            "columns": self.columns.iter().map(|c| json!({"name": c.name, "unit": c.scale.name})).collect::<Vec<_>>(),
            "plots": self.plots.iter().map(|p| json!({"title": p.title, "columns": p.columns})).collect::<Vec<_>>(),
            "sources": self.sources.iter().map(Setting::json).collect::<Vec<_>>(),
            "parameters": self.parameters.iter().map(Setting::json).collect::<Vec<_>>(),
        })
    }

    /// Row indices of the columns the samples carry, in order.
    pub fn row_indices(&self) -> Vec<usize> {
        self.columns.iter().map(|c| c.row_index).collect()
    }

    /// The source `name`, if the page may change it.
    pub fn source(&self, name: &str) -> Option<&Setting> {
        self.sources.iter().find(|s| s.name == name)
    }

    /// The tunable parameter `name` (`instance.variable`), if the page may set it.
    pub fn parameter(&self, name: &str) -> Option<&Setting> {
        self.parameters.iter().find(|s| s.name == name)
    }
}

/// The index in `spec_columns` of source `name`'s column, added when no plot has it and there
/// is room; `None` when the run does not record it or the samples are full (the page's field
/// then follows the changes it applies only).
fn source_column(
    spec_columns: &mut Vec<Column>,
    columns: &[String],
    name: &str,
    scale: DisplayUnit,
) -> Option<usize> {
    if let Some(k) = spec_columns.iter().position(|c| c.name == name) {
        return Some(k);
    }
    let pos = columns.iter().position(|c| c == name)?;
    if spec_columns.len() >= MAX_COLUMNS {
        log::warn!(
            "live view: no room in a sample for source '{name}' (at most {MAX_COLUMNS} columns): \
             its field shows the values set from the page only"
        );
        return None;
    }
    spec_columns.push(Column {
        name: name.to_string(),
        row_index: pos + 1,
        scale,
    });
    Some(spec_columns.len() - 1)
}

fn var<'a>(cfg: &Config, infos: &'a [ModelInfo], full: &str) -> Option<&'a VarInfo> {
    let (inst, name) = full.split_once('.')?;
    let k = cfg.fmus.keys().position(|i| i == inst)?;
    infos.get(k)?.variable(name)
}

/// The page of a run of `cfg` whose units describe themselves as `infos` (in the order of
/// `cfg.fmus`) and whose rows have `columns` after the time.
pub fn build(
    cfg: &Config,
    infos: &[ModelInfo],
    columns: &[String],
    about: String,
    period_s: f64,
    stop_time: f64,
) -> Result<LiveSpec> {
    // A source's display is its first target's; a name without a dot is a source.
    let scale_of = |name: &str| -> DisplayUnit {
        if name.contains('.') {
            return display_of(var(cfg, infos, name));
        }
        let target = cfg
            .signals
            .iter()
            .find(|s| s.name == name)
            .and_then(|s| s.to.first())
            .and_then(|t| var(cfg, infos, t));
        display_of(target)
    };
    let mut wanted: Vec<(String, Vec<String>)> = Vec::new();
    for a in &cfg.axes {
        wanted.push((a.name.clone(), vec![a.output.clone(), a.reference.clone()]));
    }
    if !cfg.motors.is_empty() {
        wanted.push((
            "Motors".into(),
            cfg.motors.iter().map(|m| m.signal.clone()).collect(),
        ));
    }
    for p in &cfg.live {
        wanted.push((p.title.clone(), p.columns.clone()));
    }
    let mut spec_columns: Vec<Column> = Vec::new();
    let mut plots = Vec::new();
    for (title, names) in wanted {
        let mut idx = Vec::new();
        for n in names {
            // The built-in loop's units may lack a plotted variable (dropped from the record
            // with a warning already): the plot goes without it.
            let Some(pos) = columns.iter().position(|c| *c == n) else {
                log::warn!("live plot '{title}': no column '{n}' in this run; plotted without it");
                continue;
            };
            let k = match spec_columns.iter().position(|c| c.name == n) {
                Some(k) => k,
                None => {
                    spec_columns.push(Column {
                        scale: scale_of(&n),
                        name: n,
                        row_index: pos + 1,
                    });
                    spec_columns.len() - 1
                }
            };
            idx.push(k);
        }
        if !idx.is_empty() {
            plots.push(Plot {
                title,
                columns: idx,
            });
        }
    }
    if spec_columns.len() > MAX_COLUMNS {
        bail!(
            "the live view plots at most {MAX_COLUMNS} columns; the experiment's plots name {}",
            spec_columns.len()
        );
    }
    let mut sources = Vec::new();
    for s in &cfg.signals {
        // Range: the tightest over the inputs it drives.
        let targets: Vec<&VarInfo> = s.to.iter().filter_map(|t| var(cfg, infos, t)).collect();
        let min = targets.iter().filter_map(|v| v.min).reduce(f64::max);
        let max = targets.iter().filter_map(|v| v.max).reduce(f64::min);
        // The table's first value in its targets' unit, read as the run reads it (the run
        // was refused already if it cannot be).
        let known: Vec<(&str, Option<&VarInfo>)> =
            s.to.iter()
                .map(|t| (t.as_str(), var(cfg, infos, t)))
                .collect();
        let reading = s.reading(&known).ok();
        sources.push(Setting {
            name: s.name.clone(),
            scale: scale_of(&s.name),
            min,
            max,
            value: s.values.first().zip(reading).map(|(&v, d)| d.read(v)),
            description: None,
            integer: targets.iter().any(|v| !matches!(v.ty, VarType::Real)),
            column: source_column(&mut spec_columns, columns, &s.name, scale_of(&s.name)),
        });
    }
    let mut parameters = Vec::new();
    for (inst, info) in cfg.fmus.keys().zip(infos) {
        for v in &info.variables {
            if v.causality != Causality::Parameter || v.variability != Variability::Tunable {
                continue;
            }
            if !matches!(
                v.ty,
                VarType::Real | VarType::Integer | VarType::Enumeration
            ) {
                continue;
            }
            let name = format!("{inst}.{}", v.name);
            let start = cfg
                .start
                .get(&name)
                .and_then(|x| x.as_float().or_else(|| x.as_integer().map(|i| i as f64)))
                .or_else(|| v.start.as_deref()?.trim().parse().ok());
            parameters.push(Setting {
                scale: display_of(Some(v)),
                name,
                min: v.min,
                max: v.max,
                value: start,
                description: v.description.clone(),
                integer: v.ty != VarType::Real,
                column: None,
            });
        }
    }
    Ok(LiveSpec {
        title: cfg.scenario.clone(),
        about,
        period_s,
        stop_time,
        columns: spec_columns,
        plots,
        sources,
        parameters,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_setting_reads_display_units_and_refuses_what_does_not_fit() {
        let deg = DisplayUnit {
            name: "deg".into(),
            factor: 180.0 / std::f64::consts::PI,
            offset: 0.0,
        };
        let s = Setting {
            name: "psi_ref".into(),
            scale: deg,
            min: Some(-0.5),
            max: Some(1.0),
            value: None,
            description: None,
            integer: false,
            column: None,
        };
        let v = s.check(45.0).unwrap();
        assert!((v - std::f64::consts::FRAC_PI_4).abs() < 1e-15);
        let e = s.check(60.0).unwrap_err();
        assert!(
            e.contains("psi_ref = 60 deg is outside its range [-28.6"),
            "{e}"
        );
        assert!(
            s.check(f64::NAN)
                .unwrap_err()
                .contains("not a finite number")
        );
        let i = Setting {
            integer: true,
            scale: DisplayUnit {
                name: String::new(),
                factor: 1.0,
                offset: 0.0,
            },
            ..s
        };
        assert!(i.check(0.5).unwrap_err().contains("not a whole number"));
        // A display unit whose factor carries a finite number beyond any.
        let tiny = Setting {
            scale: DisplayUnit {
                name: "Mm".into(),
                factor: 1e-6,
                offset: 0.0,
            },
            min: None,
            max: None,
            ..i
        };
        assert_eq!(
            tiny.check(1e305).unwrap_err(),
            "psi_ref: 1e305 Mm is inf in its unit"
        );
    }

    /// The page of the built-in loop offers every tunable parameter of DOBController within
    /// the range its model description declares: the values that once aborted a run or gave
    /// finite garbage are refused before they reach it, the defaults are accepted.
    #[test]
    fn the_controllers_gains_and_observer_poles_are_refused_outside_their_ranges() {
        let read = |path: &str, xml: &str| {
            fmi_import::read_model_description(std::path::Path::new(path), xml).unwrap()
        };
        let cfg = experiment::ce150::paper_config(
            std::path::Path::new("P.fmu"),
            std::path::Path::new("C.fmu"),
            experiment::config::InterfaceKind::Cs,
        );
        // In the order of the experiment's units.
        let infos: Vec<ModelInfo> = cfg
            .fmus
            .keys()
            .map(|inst| match inst.as_str() {
                "plant" => read(
                    "CE150Plant.xml",
                    include_str!("../../modelDescription/CE150Plant.xml"),
                ),
                "controller" => read(
                    "DOBController.xml",
                    include_str!("../../modelDescription/DOBController.xml"),
                ),
                other => panic!("unit {other}"),
            })
            .collect();
        let spec = build(&cfg, &infos, &[], String::new(), 1e-3, 60.0).unwrap();
        let tunable: Vec<&Setting> = spec
            .parameters
            .iter()
            .filter(|s| s.name.starts_with("controller."))
            .collect();
        assert_eq!(tunable.len(), 4 + 2 * 10, "limits and ten per axis");
        for s in &tunable {
            assert!(
                s.min.is_some() && s.max.is_some(),
                "{} has no range",
                s.name
            );
            let v = s.value.unwrap();
            assert_eq!(s.check(v), Ok(v), "the default of {}", s.name);
        }
        let k = spec.parameter("controller.k_psi").unwrap();
        assert_eq!(
            k.check(-5.0).unwrap_err(),
            "controller.k_psi = -5 1/s is outside its range [0.1, 100] 1/s"
        );
        let l1 = spec.parameter("controller.l1_psi").unwrap();
        assert_eq!(
            l1.check(1e308).unwrap_err(),
            "controller.l1_psi = 1e308 1/s2 is outside its range [0.01, 10000] 1/s2"
        );
        assert!(l1.check(1e300).is_err() && l1.check(0.0).is_err());
        // The references: the experiment's table (in degrees) read as the run reads it, and
        // shown in the input's display unit: -20° at the start, within ±45°.
        let psi_ref = spec.source("psi_ref").unwrap();
        assert_eq!(psi_ref.value, Some((-20f64).to_radians()));
        assert_eq!(psi_ref.scale.name, "deg");
        assert!((psi_ref.scale.show(psi_ref.value.unwrap()) + 20.0).abs() < 1e-12);
        assert!(
            psi_ref
                .check(-50.0)
                .unwrap_err()
                .contains("outside its range [-45, 45] deg")
        );
    }

    /// Each source's field follows a column of the samples: a plotted reference's own, else
    /// one added after the plotted ones; a source the run does not record has none.
    #[test]
    fn every_recorded_source_has_a_column_in_the_samples() {
        let cfg = experiment::ce150::paper_config(
            std::path::Path::new("P.fmu"),
            std::path::Path::new("C.fmu"),
            experiment::config::InterfaceKind::Cs,
        );
        let row: Vec<String> = [
            "psi_ref",
            "phi_ref",
            "d_psi",
            "plant.psi",
            "plant.phi",
            "controller.u1",
            "controller.u2",
            "controller.tau_dis_hat_psi",
            "controller.tau_dis_hat_phi",
        ]
        .map(String::from)
        .to_vec();
        let spec = build(&cfg, &[], &row, String::new(), 1e-3, 60.0).unwrap();
        let names: Vec<&str> = spec.columns.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "plant.psi",
                "psi_ref",
                "plant.phi",
                "phi_ref",
                "controller.u1",
                "controller.u2",
                "controller.tau_dis_hat_psi",
                "controller.tau_dis_hat_phi",
                "d_psi"
            ]
        );
        let column = |n: &str| spec.source(n).unwrap().column;
        assert_eq!(
            [column("psi_ref"), column("phi_ref"), column("d_psi")],
            [Some(1), Some(3), Some(8)]
        );
        assert_eq!(column("d_phi"), None, "not recorded");
        // d_psi is the row's third column (time at 0).
        assert_eq!(spec.columns[8].row_index, 3);
        assert_eq!(spec.json()["sources"][2]["column"], 8);
    }
}
