//! Input files (`--input`, see [`cosim::input`]) applied to an experiment: a column named after
//! a signal of the experiment replaces its table (its targets, unit, recorded column and
//! metrics stay as they are); any other column, `instance.variable` or the variable alone when
//! the experiment has one FMU, becomes a signal driving that input, in the input's unit.
//!
//! A header's unit (`psi_ref [deg]`, `plant.u1 [MU]`) wins over the signal's; the run reads
//! each column into its inputs' unit and checks it against their ranges before it starts
//! ([`Config::sources_for`]), naming the file, the column and the line.

pub use cosim::input::InputFile;

use crate::config::{Config, SignalEntry, SignalInterpolation, TableOrigin};
use std::collections::HashMap;

impl Config {
    /// Lets `input` drive the experiment: a column named after a signal replaces its table;
    /// any other column becomes a signal of its own driving the input it names. A column
    /// whose input something else drives already is refused, naming both.
    pub fn apply_input(&mut self, input: &InputFile) -> Result<(), String> {
        let file = input.path.display().to_string();
        // Signals by name, inputs by the first signal driving them, connections by the input
        // they drive: each column is matched in constant time (a file may have 10^5 columns).
        let mut by_name: HashMap<String, usize> = HashMap::new();
        let mut driven: HashMap<String, usize> = HashMap::new();
        for (k, s) in self.signals.iter().enumerate() {
            by_name.entry(s.name.clone()).or_insert(k);
            for t in &s.to {
                driven.entry(t.clone()).or_insert(k);
            }
        }
        let connected: HashMap<&str, &str> = self
            .connections
            .iter()
            .rev()
            .map(|c| (c.to.as_str(), c.from.as_str()))
            .collect();
        let table = |entry: &mut SignalEntry, j: usize| {
            entry.times = input.times.clone();
            entry.values = input.columns[j].clone();
            if input.units[j].is_some() {
                entry.unit = input.units[j].clone();
            }
            entry.interpolation = SignalInterpolation::Auto;
            entry.origin = Some(TableOrigin::column_of(input, j));
        };
        for (j, name) in input.names.iter().enumerate() {
            if let Some(&k) = by_name.get(name) {
                table(&mut self.signals[k], j);
                continue;
            }
            let full = self.qualify(name).ok_or_else(|| {
                let signals: Vec<&str> = self.signals.iter().map(|s| s.name.as_str()).collect();
                let instances: Vec<&str> = self.fmus.keys().map(String::as_str).collect();
                format!(
                    "input file {file}: column '{name}' names neither a signal of the \
                     experiment ({}) nor instance.variable (instances: {})",
                    if signals.is_empty() {
                        "it has none".to_string()
                    } else {
                        signals.join(", ")
                    },
                    instances.join(", ")
                )
            })?;
            if let Some(&k) = driven.get(&full) {
                let s = &self.signals[k].name;
                return Err(format!(
                    "input file {file}: column '{name}' drives '{full}', which signal '{s}' \
                     drives already; name the column '{s}' to replace that signal's table"
                ));
            }
            if let Some(from) = connected.get(full.as_str()) {
                return Err(format!(
                    "input file {file}: column '{name}' drives '{full}', which the connection \
                     from '{from}' drives already"
                ));
            }
            let mut entry = SignalEntry {
                name: full.clone(),
                to: vec![full.clone()],
                times: Vec::new(),
                values: Vec::new(),
                unit: None,
                interpolation: SignalInterpolation::Auto,
                origin: None,
            };
            table(&mut entry, j);
            by_name.entry(full.clone()).or_insert(self.signals.len());
            driven.insert(full, self.signals.len());
            self.signals.push(entry);
        }
        // The tables are checked as the experiment file's are (time jumps, finite values).
        for s in &self.signals {
            self.signal_of(s).map_err(|e| match &s.origin {
                Some(_) => format!("input file {file}: {e}"),
                None => e,
            })?;
        }
        Ok(())
    }
}
