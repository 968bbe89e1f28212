//! The files the commands write into an output directory. Before a command writes, once its
//! experiment has passed validation, it removes the files of these names left by an earlier
//! run, so a directory never shows the figures or metrics of another run beside new results
//! (a rerun with `--no-plot`, or with a controller that has no disturbance estimate).
//! Files of other names are left alone.

use crate::figures;
use anyhow::{Context, Result};
use std::path::Path;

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

/// Whether `file` is a name one run writes (`simulate`, `hil`, each mode of `compare`).
pub fn is_run_product(file: &str) -> bool {
    matches!(file, RESULTS_CSV | METRICS_JSON | RUN_JSON | CARD_FINAL)
        || figures::is_run_figure(file)
}

/// Whether `file` is a name `compare` writes beside its modes' folders.
pub fn is_compare_product(file: &str) -> bool {
    file == COMPARE_JSON || figures::is_compare_figure(file)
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
