//! Results read back: a results CSV (a run's, or another tool's in FMPy's conventions) as a
//! trace.

use anyhow::{Context, Result, anyhow, bail};
use cosim::results::Trace;
use std::path::Path;

/// Reads a results CSV as the master (and FMPy) writes one into a trace.
pub fn read_csv(path: &Path) -> Result<Trace> {
    let text = cosim::file::read_text(path, cosim::file::DATA_LIMIT)
        .with_context(|| format!("reading {}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .ok_or_else(|| anyhow!("{} is empty", path.display()))?
        .split(',')
        .map(|h| h.trim().trim_matches('"').to_string())
        .collect();
    if header.first().map(String::as_str) != Some("time") {
        bail!("{}: the first column is not 'time'", path.display());
    }
    let mut trace = Trace::new(&header[1..]);
    for (i, line) in lines.enumerate() {
        let row: Vec<f64> = line
            .split(',')
            .map(|v| v.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .with_context(|| format!("{} line {}", path.display(), i + 2))?;
        trace
            .push(&row)
            .with_context(|| format!("{} line {}", path.display(), i + 2))?;
    }
    Ok(trace)
}
