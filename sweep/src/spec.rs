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
    /// Uniform on the start value ± the spread.
    Uniform,
    /// Normal around the start value, σ the spread.
    Normal,
    /// The start value times exp(σ z), z standard normal, σ the spread (relative only).
    Lognormal,
    /// Each of the listed values, every grid point run `samples` times.
    Grid,
}

/// One `[[vary]]` table as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct VaryEntry {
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

/// The spec file as written, before it is checked into a [`Spec`].
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SpecFile {
    #[serde(default)]
    pub config: Option<PathBuf>,
    #[serde(default)]
    pub ssp: Option<PathBuf>,
    #[serde(default)]
    pub modes: Option<Vec<String>>,
    #[serde(default)]
    pub samples: Option<u64>,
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
    /// How it is varied.
    pub dist: Dist,
    /// The spread as given (0 for a grid): relative to the start value unless `absolute`.
    pub spread: f64,
    /// The spread is in the variable's unit, not a fraction of its start value.
    pub absolute: bool,
    /// Grid values.
    pub values: Vec<f64>,
}

/// A parsed spec; paths are resolved against the spec file's directory.
#[derive(Debug, Clone)]
pub struct Spec {
    /// The spec file (what errors and sweep.json name).
    pub path: PathBuf,
    /// The base experiment file, if the spec names one.
    pub config: Option<PathBuf>,
    /// The base SSP package or SSD file, if the spec names one.
    pub ssp: Option<PathBuf>,
    /// The mode labels to run (each listed once); `None`: every mode of the experiment.
    pub modes: Option<Vec<String>>,
    /// Monte Carlo draws per grid point (at least 1).
    pub samples: u64,
    /// The seed every draw's stream derives from.
    pub seed: u64,
    /// Overrides the experiment's stop time \[s\].
    pub stop_time: Option<f64>,
    /// The varied parameters, one per name, in spec order.
    pub varied: Vec<Varied>,
    /// Grid points × samples: the draws every mode runs (at most [`MAX_RUNS`]).
    pub draws: u64,
    /// SHA-256 of the spec's text (part of the sweep's fingerprint).
    pub sha256: String,
}

/// The most runs one sweep takes (grid points × samples × modes).
pub const MAX_RUNS: u64 = 10_000_000;

impl Spec {
    /// Reads and checks the spec file at `path` (see [`Spec::from_toml`]).
    pub fn load(path: &Path) -> Result<Spec, String> {
        let text = cosim::file::read_text(path, cosim::file::SETTINGS_LIMIT)
            .map_err(|e| format!("sweep spec {}: {e}", path.display()))?;
        Spec::from_toml(&text, path)
    }

    /// Parses and checks a spec's text; `path` names it in errors and resolves its relative
    /// `config` and `ssp`. The error names the file and the item at fault.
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
        if let Some(modes) = &file.modes {
            if modes.is_empty() {
                return Err(at(
                    "modes = []: name at least one mode, or leave modes out to run every mode \
                     of the experiment"
                        .into(),
                ));
            }
            if let Some((k, m)) = modes
                .iter()
                .enumerate()
                .find(|(k, m)| modes[..*k].contains(m))
            {
                return Err(at(format!(
                    "modes: '{m}' is listed twice (#{} and #{}); list each mode once",
                    modes.iter().position(|x| x == m).unwrap_or(0) + 1,
                    k + 1
                )));
            }
        }
        // Counted without overflow and before anything is built for them.
        let mut points: u64 = 1;
        for v in varied.iter().filter(|v| v.dist == Dist::Grid) {
            points = points
                .checked_mul(v.values.len() as u64)
                .filter(|&p| p <= MAX_RUNS)
                .ok_or_else(|| {
                    at(format!(
                        "the grids have more than {MAX_RUNS} points together, the limit of runs"
                    ))
                })?;
        }
        let draws = points
            .checked_mul(samples)
            .filter(|&d| d <= MAX_RUNS)
            .ok_or_else(|| {
                at(format!(
                    "{points} grid point(s) × {samples} samples is more than the limit of \
                     {MAX_RUNS} runs"
                ))
            })?;
        Ok(Spec {
            path: path.to_path_buf(),
            config: file.config.map(|p| dir.join(p)),
            ssp: file.ssp.map(|p| dir.join(p)),
            modes: file.modes,
            samples,
            seed: file.seed,
            stop_time: file.stop_time,
            varied,
            draws,
            sha256: super::fingerprint::sha256(text.as_bytes()),
        })
    }

    /// The number of grid points: the product of the grids' lengths (1 without a grid).
    pub fn grid_len(&self) -> u64 {
        self.draws / self.samples
    }

    /// Grid point `g` (below [`Spec::grid_len`]) of the cartesian product of every grid's
    /// values, in spec order, the first grid varying slowest; empty without a grid.
    pub fn grid_point(&self, g: u64) -> Vec<f64> {
        let grids: Vec<&[f64]> = self
            .varied
            .iter()
            .filter(|v| v.dist == Dist::Grid)
            .map(|v| v.values.as_slice())
            .collect();
        let mut rest = g;
        let mut point = vec![0.0; grids.len()];
        for (k, values) in grids.iter().enumerate().rev() {
            let n = values.len() as u64;
            point[k] = values[(rest % n) as usize];
            rest /= n;
        }
        point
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
        assert_eq!((s.grid_len(), s.draws), (6, 18));
        assert_eq!(s.grid_point(0), [0.2, 0.1]);
        assert_eq!(s.grid_point(1), [0.2, 0.12]);
        assert_eq!(s.grid_point(3), [0.3, 0.1]);
        assert_eq!(s.grid_point(5), [0.3, 0.14]);
        assert_eq!(s.sha256.len(), 64);
    }

    #[test]
    fn runs_past_the_limit_are_refused_without_overflow_or_building_them() {
        // 6148914691236517206 · 3 = 2^64 + 2: wrapped, it was 2 runs and passed the limit.
        let e = spec("samples = 6148914691236517206").unwrap_err();
        assert!(
            e.contains("1 grid point(s) × 6148914691236517206 samples is more than the limit"),
            "{e}"
        );
        // 9 grids of 10 values: 10^9 points, refused by counting (listing them took 2.7 GB).
        let grids = |n: usize| -> String {
            (1..=n)
                .map(|k| {
                    format!(
                        "[[vary]]\nname = \"p.x{k}\"\ndist = \"grid\"\n\
                         values = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]\n"
                    )
                })
                .collect()
        };
        let e = spec(&grids(9)).unwrap_err();
        assert!(e.contains("grids have more than 10000000 points"), "{e}");
        // 10^6 points × 10 samples is the limit itself, each point found by its number.
        let s = spec(&format!("samples = 10\n{}", grids(6))).unwrap();
        assert_eq!(s.draws, MAX_RUNS);
        assert_eq!(s.grid_point(123_456), [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(s.grid_point(999_999), [9.0; 6]);
        let e = spec(&format!("samples = 11\n{}", grids(6))).unwrap_err();
        assert!(
            e.contains("1000000 grid point(s) × 11 samples is more than the limit"),
            "{e}"
        );
    }

    #[test]
    fn a_spec_that_is_no_regular_file_is_refused_unread() {
        // /dev/zero never ends: read whole it filled memory.
        let e = Spec::load(Path::new("/dev/zero")).unwrap_err();
        assert!(
            e.starts_with("sweep spec /dev/zero: ") && e.contains("not a regular file"),
            "{e}"
        );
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
            (
                "modes = []",
                "modes = []: name at least one mode, or leave modes out",
            ),
            (
                "modes = [\"dob\", \"pd\", \"dob\"]",
                "'dob' is listed twice (#1 and #3); list each mode once",
            ),
        ] {
            let e = spec(text).unwrap_err();
            assert!(e.contains("/d/s.toml") && e.contains(want), "{text:?}: {e}");
        }
    }
}
