//! Input files (`--input`, see [`cosim::input`]) applied to an experiment: a column named after
//! a signal of the experiment replaces its table (its targets, recorded column and metrics stay
//! as they are); any other column, `instance.variable` or the variable alone when the
//! experiment has one FMU, becomes a signal driving that input.

pub use cosim::input::InputFile;

use crate::config::{Config, SignalEntry, SignalInterpolation};

impl Config {
    /// Lets `input` drive the experiment: a column named after a signal replaces its table;
    /// any other column becomes a signal of its own driving the input it names. A column
    /// whose input something else drives already is refused, naming both.
    pub fn apply_input(&mut self, input: &InputFile) -> Result<(), String> {
        let file = input.path.display().to_string();
        for (name, values) in input.names.iter().zip(&input.columns) {
            let table = |entry: &mut SignalEntry| {
                entry.times = input.times.clone();
                entry.values = values.clone();
                entry.unit = None;
                entry.interpolation = SignalInterpolation::Auto;
            };
            if let Some(entry) = self.signals.iter_mut().find(|s| &s.name == name) {
                table(entry);
                continue;
            }
            let full = self.input_name(name).ok_or_else(|| {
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
            if let Some(s) = self.signals.iter().find(|s| s.to.contains(&full)) {
                return Err(format!(
                    "input file {file}: column '{name}' drives '{full}', which signal '{}' \
                     drives already; name the column '{}' to replace that signal's table",
                    s.name, s.name
                ));
            }
            if let Some(c) = self.connections.iter().find(|c| c.to == full) {
                return Err(format!(
                    "input file {file}: column '{name}' drives '{full}', which the connection \
                     from '{}' drives already",
                    c.from
                ));
            }
            let mut entry = SignalEntry {
                name: full.clone(),
                to: vec![full],
                times: Vec::new(),
                values: Vec::new(),
                unit: None,
                interpolation: SignalInterpolation::Auto,
            };
            table(&mut entry);
            self.signals.push(entry);
        }
        // The tables are checked as the experiment file's are (time jumps, finite values).
        for s in &self.signals {
            self.signal_of(s)
                .map_err(|e| format!("input file {file}: {e}"))?;
        }
        Ok(())
    }

    /// `instance.variable` of a column name: as given when its instance exists, else the
    /// variable of the experiment's one FMU (FMPy's files name variables alone).
    fn input_name(&self, column: &str) -> Option<String> {
        if let Some((inst, _)) = column.split_once('.')
            && self.fmus.contains_key(inst)
        {
            return Some(column.to_string());
        }
        match self.fmus.keys().collect::<Vec<_>>()[..] {
            [only] => Some(format!("{only}.{column}")),
            _ => None,
        }
    }
}
