//! What made a run: the tool, the command, the FMUs (path, GUID), every setting. Written to
//! `run.json` and under `"provenance"` in metrics.json, so a result file can be traced to
//! what produced it and rerun.

use cosim::system::{StartValue, TimedSet};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::Arc;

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
    /// `--preset`, the built-in loop's controller preset.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub preset: Option<String>,
    /// `--mismatch`, the built-in loop's plant-parameter mismatch (a fraction).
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
    /// The model description's `modelName`.
    pub model_name: String,
    /// The model description's `guid`: which build of the model ran.
    pub guid: String,
    /// `cs` or `me`.
    pub interface: String,
    /// The model description's `generationTool`, if it names one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub generation_tool: Option<String>,
}

/// Everything that made one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// `hil-runner 0.1.0`.
    pub tool: String,
    /// What the command line added.
    #[serde(flatten)]
    pub invocation: Invocation,
    /// Each unit, by instance name.
    pub units: BTreeMap<String, UnitProvenance>,
    /// `gauss-seidel` or `jacobi`.
    pub order: String,
    /// The units in stepping order.
    pub sequence: Vec<String>,
    /// \[s\]
    pub start_time: f64,
    /// \[s\]
    pub stop_time: f64,
    /// The communication step \[s\].
    pub step: f64,
    /// The experiment's relative tolerance, if it gave one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    /// The interval of results.csv's rows, if not every step \[s\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub output_interval: Option<f64>,
    /// The start values the run applied (experiment file, then `--set`, then scaling), the
    /// last one per variable, as given.
    pub start_values: BTreeMap<String, String>,
    /// Cycles of connections and direct feedthrough, each as its variables.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub algebraic_loops: Vec<Vec<String>>,
    /// The tunable parameters changed during the run.
    #[serde(default, skip_serializing_if = "Events::is_empty")]
    pub events: Events,
}

/// One parameter change, as run.json gives it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EventProvenance {
    /// When it applies \[s\].
    pub at: f64,
    /// `instance.variable`.
    pub name: String,
    /// As given (a number, `true`/`false`, text such as `30 deg`).
    pub value: String,
}

/// The parameter changes of a run: the list the system runs, shared by every copy of the
/// provenance (run.json's, metrics.json's, a stopped run's), each value formatted only as it
/// is written — a run may have many.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Events(pub Arc<[TimedSet]>);

impl Events {
    /// Whether the run changed no parameter.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

impl Serialize for Events {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::{SerializeSeq, SerializeStruct};
        /// One change, its value as given, written without a String of its own.
        struct Change<'a>(&'a TimedSet);
        impl Serialize for Change<'_> {
            fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                let mut e = s.serialize_struct("EventProvenance", 3)?;
                e.serialize_field("at", &self.0.at)?;
                e.serialize_field("name", &self.0.name)?;
                e.serialize_field("value", &format_args!("{}", self.0.value.given()))?;
                e.end()
            }
        }
        let mut seq = s.serialize_seq(Some(self.0.len()))?;
        for e in self.0.iter() {
            seq.serialize_element(&Change(e))?;
        }
        seq.end()
    }
}

impl<'de> Deserialize<'de> for Events {
    /// run.json's list; each value as the text it was given.
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Events, D::Error> {
        let list = Vec::<EventProvenance>::deserialize(d)?;
        Ok(Events(
            list.into_iter()
                .map(|e| TimedSet {
                    at: e.at,
                    name: e.name,
                    value: StartValue::Text(e.value),
                })
                .collect(),
        ))
    }
}

/// `name version` of this program.
pub fn tool() -> String {
    format!("hil-runner {}", env!("CARGO_PKG_VERSION"))
}
