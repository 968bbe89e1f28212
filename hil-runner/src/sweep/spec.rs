//! The sweep spec (TOML): the base experiment, the parameters to vary and how, the modes, the
//! number of samples and the seed. Every problem is found before any run and names the item.
//!
//! ```toml
//! # base experiment: the built-in paper loop unless `config` (or `ssp`) names one
//! config = "my-loop.toml"          # relative to this file
//! modes = ["dob", "pd"]            # default: every [[modes]] of the base experiment
//! samples = 200                    # Monte Carlo draws per grid point (default 1)
//! seed = 7
//! stop_time = 60.0                 # optional: overrides the experiment's
//!
//! [[vary]]
//! names = ["plant.a_psi", "plant.C_phi"]   # or name = "plant.a_psi"
//! dist = "uniform"                 # uniform | normal | lognormal | grid
//! spread = 0.3                     # relative to the start value (± 30 %), or
//! absolute = false                 # true: spread in the variable's unit
//!
//! [[vary]]
//! name = "plant.T2"
//! dist = "grid"
//! values = [0.2, 0.25, 0.3]
//! ```
//!
//! A uniform spread s draws from [x0 − s·x0, x0 + s·x0] (relative) or [x0 − s, x0 + s]; a normal
//! one has σ = s·x0 or s; a lognormal one is x0·exp(σ z) with σ = s (relative only). A
//! distribution whose range leaves the variable's declared `min`/`max` is refused (a normal one
//! on a bounded variable too: its tails are unbounded); a grid value outside it as well.

use serde::Deserialize;
use std::path::{Path, PathBuf};

/// How one parameter is varied.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Dist {
    Uniform,
    Normal,
    Lognormal,
    Grid,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VaryEntry {
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default)]
    pub names: Vec<String>,
    pub dist: Dist,
    #[serde(default)]
    pub spread: Option<f64>,
    #[serde(default)]
    pub absolute: bool,
    #[serde(default)]
    pub values: Vec<f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpecFile {
    #[serde(default)]
    pub config: Option<PathBuf>,
    #[serde(default)]
    pub ssp: Option<PathBuf>,
    #[serde(default)]
    pub modes: Option<Vec<String>>,
    #[serde(default)]
    pub samples: Option<usize>,
    #[serde(default)]
    pub seed: u64,
    #[serde(default)]
    pub stop_time: Option<f64>,
    #[serde(default)]
    pub vary: Vec<VaryEntry>,
}

/// One varied parameter, resolved to a single name.
#[derive(Debug, Clone, PartialEq)]
pub struct Varied {
    /// `instance.variable`.
    pub name: String,
    pub dist: Dist,
    pub spread: f64,
    pub absolute: bool,
    /// Grid values.
    pub values: Vec<f64>,
}

/// A parsed spec; paths are resolved against the spec file's directory.
#[derive(Debug, Clone)]
pub struct Spec {
    pub path: PathBuf,
    pub config: Option<PathBuf>,
    pub ssp: Option<PathBuf>,
    pub modes: Option<Vec<String>>,
    pub samples: usize,
    pub seed: u64,
    pub stop_time: Option<f64>,
    pub varied: Vec<Varied>,
}

/// The most runs one sweep takes (grid points × samples × modes).
pub const MAX_RUNS: usize = 10_000_000;

impl Spec {
    pub fn load(path: &Path) -> Result<Spec, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("sweep spec {}: {e}", path.display()))?;
        Spec::from_toml(&text, path)
    }

    pub fn from_toml(text: &str, path: &Path) -> Result<Spec, String> {
        let at = |m: String| format!("sweep spec {}: {m}", path.display());
        let file: SpecFile = toml::from_str(text).map_err(|e| at(e.to_string()))?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let mut varied = Vec::new();
        for (k, v) in file.vary.iter().enumerate() {
            let item = format!("[[vary]] #{}", k + 1);
            let mut names = v.names.clone();
            names.extend(v.name.clone());
            if names.is_empty() {
                return Err(at(format!("{item} names no parameter (name or names)")));
            }
            let spread = match (v.dist, v.spread) {
                (Dist::Grid, Some(_)) => {
                    return Err(at(format!("{item}: a grid takes values, not a spread")));
                }
                (Dist::Grid, None) => 0.0,
                (_, None) => return Err(at(format!("{item}: {:?} needs a spread", v.dist))),
                (_, Some(s)) if !(s.is_finite() && s > 0.0) => {
                    return Err(at(format!("{item}: spread {s} must be a positive number")));
                }
                (_, Some(s)) => s,
            };
            match v.dist {
                Dist::Grid if v.values.is_empty() => {
                    return Err(at(format!("{item}: a grid needs values")));
                }
                Dist::Grid => {
                    if let Some(x) = v.values.iter().find(|x| !x.is_finite()) {
                        return Err(at(format!("{item}: grid value {x} is not finite")));
                    }
                }
                _ if !v.values.is_empty() => {
                    return Err(at(format!("{item}: values belong to a grid only")));
                }
                Dist::Lognormal if v.absolute => {
                    return Err(at(format!(
                        "{item}: a lognormal spread is relative (σ of the logarithm)"
                    )));
                }
                _ => {}
            }
            for name in names {
                if !name.contains('.') {
                    return Err(at(format!("{item}: '{name}' is not instance.variable")));
                }
                if varied.iter().any(|x: &Varied| x.name == name) {
                    return Err(at(format!("{item}: '{name}' is varied twice")));
                }
                varied.push(Varied {
                    name,
                    dist: v.dist,
                    spread,
                    absolute: v.absolute,
                    values: v.values.clone(),
                });
            }
        }
        let samples = file.samples.unwrap_or(1);
        if samples == 0 {
            return Err(at("samples = 0: at least one run per grid point".into()));
        }
        if let Some(t) = file.stop_time
            && !(t.is_finite() && t > 0.0)
        {
            return Err(at(format!("stop_time {t} must be a positive number")));
        }
        if file.config.is_some() && file.ssp.is_some() {
            return Err(at("give config or ssp, not both".into()));
        }
        Ok(Spec {
            path: path.to_path_buf(),
            config: file.config.map(|p| dir.join(p)),
            ssp: file.ssp.map(|p| dir.join(p)),
            modes: file.modes,
            samples,
            seed: file.seed,
            stop_time: file.stop_time,
            varied,
        })
    }

    /// The grid points: the cartesian product of every grid's values (one point, empty, when
    /// there is no grid), the first grid varying slowest.
    pub fn grid_points(&self) -> Vec<Vec<f64>> {
        let mut points = vec![Vec::new()];
        for v in self.varied.iter().filter(|v| v.dist == Dist::Grid) {
            points = points
                .into_iter()
                .flat_map(|p| {
                    v.values.iter().map(move |x| {
                        let mut q = p.clone();
                        q.push(*x);
                        q
                    })
                })
                .collect();
        }
        points
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(text: &str) -> Result<Spec, String> {
        Spec::from_toml(text, Path::new("/d/s.toml"))
    }

    #[test]
    fn reads_grids_and_distributions_and_resolves_paths() {
        let s = spec(
            r#"
            config = "loop.toml"
            modes = ["dob"]
            samples = 3
            seed = 9
            [[vary]]
            names = ["plant.a_psi", "plant.C_phi"]
            dist = "uniform"
            spread = 0.3
            [[vary]]
            name = "plant.T2"
            dist = "grid"
            values = [0.2, 0.3]
            [[vary]]
            name = "plant.T1"
            dist = "grid"
            values = [0.1, 0.12, 0.14]
            "#,
        )
        .unwrap();
        assert_eq!(s.config.as_deref(), Some(Path::new("/d/loop.toml")));
        assert_eq!((s.samples, s.seed), (3, 9));
        assert_eq!(s.varied.len(), 4);
        assert_eq!(s.varied[1].name, "plant.C_phi");
        let g = s.grid_points();
        assert_eq!(g.len(), 6);
        assert_eq!(g[0], [0.2, 0.1]);
        assert_eq!(g[1], [0.2, 0.12]);
        assert_eq!(g[5], [0.3, 0.14]);
    }

    #[test]
    fn every_mistake_is_named() {
        for (text, want) in [
            (
                "[[vary]]\ndist = \"uniform\"\nspread = 1",
                "#1 names no parameter",
            ),
            (
                "[[vary]]\nname = \"plant.a\"\ndist = \"normal\"",
                "Normal needs a spread",
            ),
            (
                "[[vary]]\nname = \"plant.a\"\ndist = \"uniform\"\nspread = -1",
                "spread -1",
            ),
            (
                "[[vary]]\nname = \"plant.a\"\ndist = \"grid\"",
                "a grid needs values",
            ),
            (
                "[[vary]]\nname = \"a\"\ndist = \"uniform\"\nspread = 0.1",
                "'a' is not instance",
            ),
            (
                "[[vary]]\nname = \"p.a\"\ndist = \"lognormal\"\nspread = 0.1\nabsolute = true",
                "lognormal spread is relative",
            ),
            (
                "[[vary]]\nnames = [\"p.a\", \"p.a\"]\ndist = \"uniform\"\nspread = 0.1",
                "'p.a' is varied twice",
            ),
            ("samples = 0", "samples = 0"),
            ("sample = 3", "unknown field `sample`"),
        ] {
            let e = spec(text).unwrap_err();
            assert!(e.contains("/d/s.toml") && e.contains(want), "{text:?}: {e}");
        }
    }
}
