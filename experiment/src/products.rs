//! The files the commands write into an output directory. Before a command writes, once its
//! experiment has passed validation, it removes the files of these names left by an earlier
//! run, so a directory never shows the figures or metrics of another run beside new results
//! (a rerun with `--no-plot`, or with a controller that has no disturbance estimate).
//! Files of other names are left alone.

use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// The recorded rows of a run.
pub const RESULTS_CSV: &str = "results.csv";
/// The metrics of a run.
pub const METRICS_JSON: &str = "metrics.json";
/// What made a run and how it ended.
pub const RUN_JSON: &str = "run.json";
/// How a HIL run left the card (written by the loop or its supervisor).
pub const CARD_FINAL: &str = "card_final.json";
/// The metrics of every mode of a comparison.
pub const COMPARE_JSON: &str = "compare.json";

/// The file extensions of every figure, in the order they are written.
pub const FIGURE_FORMATS: [&str; 2] = ["png", "svg"];

/// File stem of an axis figure: the CE 150 axes get their physical names.
pub fn axis_stem(axis: &str) -> String {
    match axis {
        "psi" => "elevation".into(),
        "phi" => "azimuth".into(),
        other => format!("{AXIS_PREFIX}{other}"),
    }
}

/// Stem prefix of an axis figure of another name than the CE 150's two.
pub const AXIS_PREFIX: &str = "axis_";
/// Stem of the motor inputs' figure.
pub const CONTROL: &str = "control";
/// Stem of the tracking errors' figure.
pub const ERROR: &str = "error";
/// Stem of the disturbance estimate's figure.
pub const DISTURBANCE: &str = "disturbance";
/// Stem of the figure of every recorded variable (an experiment of the user's own).
pub const RECORDED: &str = "recorded";
/// Prefix of a comparison's figures.
pub const COMPARE_PREFIX: &str = "compare_";

fn figure_stem(file: &str) -> Option<&str> {
    let (stem, ext) = file.rsplit_once('.')?;
    FIGURE_FORMATS.contains(&ext).then_some(stem)
}

fn is_axis_stem(stem: &str) -> bool {
    matches!(stem, "elevation" | "azimuth")
        || stem
            .strip_prefix(AXIS_PREFIX)
            .is_some_and(|a| !a.is_empty())
}

/// Whether `file` is a name a run's figures take, for any configuration: a rerun into the
/// same directory removes these first, so no figure of an earlier run stays beside new
/// results.
pub fn is_run_figure(file: &str) -> bool {
    figure_stem(file)
        .is_some_and(|s| is_axis_stem(s) || matches!(s, CONTROL | ERROR | DISTURBANCE | RECORDED))
}

/// Whether `file` is a name a comparison's figures take, for any configuration.
pub fn is_compare_figure(file: &str) -> bool {
    figure_stem(file)
        .and_then(|s| s.strip_prefix(COMPARE_PREFIX))
        .is_some_and(|s| is_axis_stem(s) || matches!(s, CONTROL | ERROR))
}

/// Whether `file` is a name one run writes (`simulate`, `hil`, each mode of `compare`).
pub fn is_run_product(file: &str) -> bool {
    matches!(file, RESULTS_CSV | METRICS_JSON | RUN_JSON | CARD_FINAL) || is_run_figure(file)
}

/// Whether `file` is a name `compare` writes beside its modes' folders.
pub fn is_compare_product(file: &str) -> bool {
    file == COMPARE_JSON || is_compare_figure(file)
}

/// Removes the regular files in `dir` whose names `is_product` accepts; a missing `dir` has
/// none. Returns how many were removed.
pub fn clear(dir: &Path, is_product: fn(&str) -> bool) -> Result<usize> {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(0),
        Err(e) => {
            return Err(e).with_context(|| format!("reading output directory {}", dir.display()));
        }
    };
    let mut removed = 0;
    for entry in entries {
        let entry = entry.with_context(|| format!("reading output directory {}", dir.display()))?;
        let name = entry.file_name();
        let Some(name) = name.to_str() else { continue };
        // A folder or link of a product's name is the user's, not an earlier run's.
        let is_file = entry.file_type().is_ok_and(|t| t.is_file());
        if is_file && is_product(name) {
            let path = entry.path();
            std::fs::remove_file(&path)
                .with_context(|| format!("removing {} (left by an earlier run)", path.display()))?;
            removed += 1;
        }
    }
    Ok(removed)
}

/// Writes a JSON document (pretty, trailing newline) and returns its path.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<PathBuf> {
    let mut text = serde_json::to_string_pretty(value)?;
    text.push('\n');
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
    Ok(path.to_path_buf())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_match_what_the_writers_produce() {
        for f in [
            "results.csv",
            "metrics.json",
            "elevation.png",
            "azimuth.svg",
            "axis_theta.png",
            "control.svg",
            "error.png",
            "disturbance.svg",
            "card_final.json",
        ] {
            assert!(is_run_product(f), "{f}");
            assert!(!is_compare_product(f), "{f}");
        }
        for f in [
            "compare.json",
            "compare_elevation.svg",
            "compare_axis_x.png",
            "compare_control.png",
            "compare_error.svg",
        ] {
            assert!(is_compare_product(f), "{f}");
            assert!(!is_run_product(f), "{f}");
        }
        for f in [
            "notes.txt",
            "control.pdf",
            "axis_.png",
            "results.csv.bak",
            "my_error.png",
            "compare_disturbance.png",
        ] {
            assert!(!is_run_product(f) && !is_compare_product(f), "{f}");
        }
    }

    #[test]
    fn clear_removes_only_products_and_keeps_folders() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path();
        for f in ["results.csv", "control.png", "notes.txt", "compare.json"] {
            std::fs::write(p.join(f), "x").unwrap();
        }
        std::fs::create_dir(p.join("error.png")).unwrap();
        assert_eq!(clear(p, is_run_product).unwrap(), 2);
        let mut left: Vec<String> = std::fs::read_dir(p)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        left.sort();
        assert_eq!(left, ["compare.json", "error.png", "notes.txt"]);
        assert_eq!(clear(&p.join("missing"), is_run_product).unwrap(), 0);
    }
}
