//! What made a run: the tool, the command, the FMUs (path, GUID), every setting. Written to
//! `run.json` and under `"provenance"` in metrics.json, so a result file can be traced to
//! what produced it and rerun.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The settings a command line adds to an experiment (filled by the CLI).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Invocation {
    /// The program's arguments, as given.
    pub command: Vec<String>,
    /// `--config`, when the experiment came from a file.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub config: Option<String>,
    /// `--ssp`, when the experiment came from an SSP package.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ssp: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub preset: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mismatch: Option<f64>,
    /// `--input`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub input: Option<String>,
    /// Every `--set`, as given.
    pub sets: Vec<String>,
}

/// One unit of the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnitProvenance {
    /// The FMU file (absolute where it could be resolved), or what backs the unit.
    pub path: String,
    pub model_name: String,
    pub guid: String,
    pub interface: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub generation_tool: Option<String>,
}

/// Everything that made one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// `hil-runner 0.1.0`.
    pub tool: String,
    #[serde(flatten)]
    pub invocation: Invocation,
    pub units: BTreeMap<String, UnitProvenance>,
    pub order: String,
    /// The units in stepping order.
    pub sequence: Vec<String>,
    pub start_time: f64,
    pub stop_time: f64,
    pub step: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub output_interval: Option<f64>,
    /// The start values the run applied (experiment file, then `--set`, then scaling), the
    /// last one per variable, as given.
    pub start_values: BTreeMap<String, String>,
    /// Cycles of connections and direct feedthrough, each as its variables.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub algebraic_loops: Vec<Vec<String>>,
    /// The tunable parameters changed during the run.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub events: Vec<EventProvenance>,
}

/// One parameter change.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EventProvenance {
    pub at: f64,
    pub name: String,
    pub value: String,
}

/// `name version` of this program.
pub fn tool() -> String {
    format!("{} {}", env!("CARGO_PKG_NAME"), env!("CARGO_PKG_VERSION"))
}
