//! Validation of a [`SystemSpec`]: each check a function of its own that resolves names and
//! returns what it found wrong, so [`System::new`] lists every problem at once.

use super::*;

/// The inputs' feeds and the links between units, as the connections and sources make them.
pub(super) struct Wiring {
    /// Drivers of every input, with a description for messages.
    pub drivers: HashMap<VarKey, (String, Vec<String>)>,
    /// Per unit: its driven inputs and their feeds.
    pub inputs: Vec<Vec<(Port, Feed)>>,
    /// Per unit: the links it drives.
    pub outputs: Vec<Vec<usize>>,
    pub links: Vec<Link>,
    pub text_links: Vec<TextLink>,
}

/// The start values: typed numbers, and texts for String variables.
pub(super) struct Starts {
    pub values: Vec<(Port, Value)>,
    pub texts: Vec<(TextPort, String)>,
}

/// The recorded columns: numbers (in the rows) and texts (String variables, file only).
pub(super) struct Columns {
    pub columns: Vec<Column>,
    pub text_columns: Vec<TextPort>,
    pub text_names: Vec<String>,
}

/// Unit names must be unique and free of '.' (it separates instance and variable).
pub(super) fn index_units(units: &[Box<dyn CoSimUnit>]) -> (HashMap<String, usize>, Vec<String>) {
    let mut problems = Vec::new();
    let mut index = HashMap::new();
    for (i, u) in units.iter().enumerate() {
        let name = u.instance_name().to_string();
        if name.contains('.') {
            problems.push(format!("instance name '{name}' must not contain '.'"));
        }
        if index.insert(name.clone(), i).is_some() {
            problems.push(format!("two units are named '{name}'"));
        }
    }
    (index, problems)
}

impl Wiring {
    /// An input driven twice (by connections and sources alike).
    pub fn duplicate_drivers(&self) -> Vec<String> {
        let mut dups: Vec<String> = self
            .drivers
            .values()
            .filter(|(_, d)| d.len() > 1)
            .map(|(to, d)| format!("input '{to}' has {} drivers: {}", d.len(), d.join(", ")))
            .collect();
        dups.sort();
        dups
    }
}

impl Resolver<'_> {
    /// Output-to-input connections, typed (Strings on their own path).
    pub(super) fn connect(&self, connections: &[(String, String)]) -> (Wiring, Vec<String>) {
        // Drivers of every input, with a description for messages.
        let mut drivers: HashMap<VarKey, (String, Vec<String>)> = HashMap::new();
        let mut problems = Vec::new();
        let mut inputs: Vec<Vec<(Port, Feed)>> = vec![Vec::new(); self.units.len()];
        let mut outputs: Vec<Vec<usize>> = vec![Vec::new(); self.units.len()];
        let mut links = Vec::new();
        let mut text_links = Vec::new();
        for (from, to) in connections {
            let is_text = |n: &str| self.var(n).is_ok_and(|(_, v)| v.ty == VarType::String);
            if is_text(from) || is_text(to) {
                match (
                    self.text_port(from, Causality::Output),
                    self.text_port(to, Causality::Input),
                ) {
                    (Ok(a), Ok(b)) => {
                        if let Some(l) = text_links
                            .iter()
                            .find(|l: &&TextLink| (l.to.unit, l.to.vr) == (b.unit, b.vr))
                        {
                            problems.push(format!(
                                "input '{to}' has 2 drivers: {}.{}, {from}",
                                self.units[l.from.unit].instance_name(),
                                l.from.variable
                            ));
                            continue;
                        }
                        text_links.push(TextLink {
                            from: a,
                            to: b,
                            read: None,
                            value: None,
                        });
                    }
                    (a, b) => problems.extend(
                        a.err()
                            .into_iter()
                            .chain(b.err())
                            .map(|e| format!("connection {from} -> {to}: {e}")),
                    ),
                }
                continue;
            }
            let src = self.port(from, Causality::Output, "the start of a connection");
            let dst = self.port(to, Causality::Input, "the end of a connection");
            match (src, dst) {
                (Ok(s), Ok(d)) => {
                    if s.key.kind != d.key.kind {
                        problems.push(format!(
                            "connection {from} -> {to}: {:?} output cannot drive {:?} input",
                            s.key.kind, d.key.kind
                        ));
                        continue;
                    }
                    drivers
                        .entry(d.key)
                        .or_insert_with(|| (to.clone(), Vec::new()))
                        .1
                        .push(from.clone());
                    outputs[s.key.unit].push(links.len());
                    inputs[d.key.unit].push((d, Feed::Link(links.len())));
                    links.push(Link {
                        from: s,
                        slot: Slot {
                            kind: Kind::Real,
                            index: 0,
                        },
                        value: None,
                    });
                }
                (s, d) => problems.extend(s.err().into_iter().chain(d.err())),
            }
        }
        (
            Wiring {
                drivers,
                inputs,
                outputs,
                links,
                text_links,
            },
            problems,
        )
    }

    /// The master's sources as feeds of the inputs they target; a table read by its targets'
    /// variability gets its interpolation here.
    pub(super) fn feed_sources(&self, sources: &mut [Source], w: &mut Wiring) -> Vec<String> {
        let mut problems = Vec::new();
        for (k, src) in sources.iter_mut().enumerate() {
            if src.rule == InterpolationRule::ByTarget {
                let continuous = src.targets.iter().all(|to| {
                    self.var(to).is_ok_and(|(_, v)| {
                        v.ty == VarType::Real && v.variability == Variability::Continuous
                    })
                });
                let how = if continuous {
                    Interpolation::Linear
                } else {
                    Interpolation::Hold
                };
                src.signal = src.signal.clone().interpolated(how);
            }
            for to in &src.targets {
                match self.port(
                    to,
                    Causality::Input,
                    &format!("the target of source '{}'", src.name),
                ) {
                    Ok(d) if let Err(e) = source_fits(&src.signal, d.key.kind) => {
                        problems.push(format!("source '{}' cannot drive '{to}': {e}", src.name))
                    }
                    Ok(d) => {
                        w.drivers
                            .entry(d.key)
                            .or_insert_with(|| (to.clone(), Vec::new()))
                            .1
                            .push(format!("source '{}'", src.name));
                        w.inputs[d.key.unit].push((d, Feed::Source(k)));
                    }
                    Err(e) => problems.push(e),
                }
            }
        }
        problems
    }

    /// Start values, converted to their variables' types; the last one per variable wins.
    pub(super) fn start_values(
        &self,
        start_values: &[(String, StartValue)],
    ) -> (Starts, Vec<String>) {
        let mut problems = Vec::new();
        // Start values: last one per variable wins, applied where it was given (an earlier one
        // is blanked, found by key, so that many start values take linear time).
        let mut starts: Vec<Option<(Port, Value)>> = Vec::new();
        let mut text_starts: Vec<Option<(TextPort, String)>> = Vec::new();
        let mut start_at: HashMap<VarKey, usize> = HashMap::new();
        let mut text_at: HashMap<(usize, u32), usize> = HashMap::new();
        for (full, v) in start_values {
            match self.var(full) {
                Ok((unit, var)) if var.ty == VarType::String && settable(var) => match v {
                    StartValue::Text(t) => {
                        let port = TextPort {
                            unit,
                            vr: var.vr,
                            variable: var.name.clone(),
                        };
                        if let Some(i) = text_at.insert((unit, var.vr), text_starts.len()) {
                            text_starts[i] = None;
                        }
                        text_starts.push(Some((port, t.clone())));
                    }
                    other => problems.push(format!(
                        "'{full}' is a String; {other} is not text (quote it in a config)"
                    )),
                },
                Ok((_, var)) if !settable(var) => problems.push(format!(
                    "cannot set '{full}': it is {}{}",
                    causality_name(var.causality),
                    if var.variability == Variability::Constant {
                        " and constant"
                    } else {
                        " without an exact start"
                    }
                )),
                Ok((unit_idx, var)) => match (convert(var, full, v), Port::of(unit_idx, var)) {
                    (Ok(val), Some(port)) => {
                        if let Some(i) = start_at.insert(port.key, starts.len()) {
                            starts[i] = None;
                        }
                        starts.push(Some((port, val)));
                    }
                    (Err(e), _) => problems.push(e),
                    // `convert` refuses String variables, so this arm is not reached.
                    (Ok(_), None) => problems.push(format!("cannot set String variable '{full}'")),
                },
                Err(e) => problems.push(e),
            }
        }

        (
            Starts {
                values: starts.into_iter().flatten().collect(),
                texts: text_starts.into_iter().flatten().collect(),
            },
            problems,
        )
    }

    /// An input with neither a driver nor a start value.
    pub(super) fn undriven_inputs(
        &self,
        w: &Wiring,
        starts: &[(Port, Value)],
        text_starts: &[(TextPort, String)],
    ) -> Vec<String> {
        let mut problems = Vec::new();
        // What drives or sets a variable, by key: checking every input takes linear time.
        let text_driven: std::collections::HashSet<(usize, u32)> =
            w.text_links.iter().map(|l| (l.to.unit, l.to.vr)).collect();
        let text_set: std::collections::HashSet<(usize, u32)> =
            text_starts.iter().map(|(p, _)| (p.unit, p.vr)).collect();
        let set: std::collections::HashSet<VarKey> = starts.iter().map(|(p, _)| p.key).collect();
        for (u, unit) in self.units.iter().enumerate() {
            for var in unit
                .info()
                .variables
                .iter()
                .filter(|v| v.causality == Causality::Input)
            {
                let key = Port::of(u, var).map(|p| p.key);
                if key.is_some_and(|k| w.drivers.contains_key(&k)) {
                    continue;
                }
                if var.ty == VarType::String && text_driven.contains(&(u, var.vr)) {
                    continue;
                }
                let user_text = var.ty == VarType::String && text_set.contains(&(u, var.vr));
                let user_start = key.is_some_and(|k| set.contains(&k));
                let full = format!("{}.{}", unit.instance_name(), var.name);
                if user_start || user_text || var.start.is_some() {
                    log::info!("input '{full}' is not connected; it keeps its start value");
                } else {
                    problems.push(format!("input '{full}' has no driver and no start value"));
                }
            }
        }

        problems
    }

    /// The stepping order: the sequence's units first, the rest in `unit_order`.
    pub(super) fn sequence(
        &self,
        sequence: &[String],
        unit_order: Vec<usize>,
    ) -> (Vec<usize>, Vec<String>) {
        let mut problems = Vec::new();
        let mut seq = Vec::new();
        for name in sequence {
            match self.index.get(name) {
                Some(&u) if seq.contains(&u) => {
                    problems.push(format!("sequence names '{name}' twice"))
                }
                Some(&u) => seq.push(u),
                None => problems.push(format!("sequence names unknown instance '{name}'")),
            }
        }
        // Units the sequence does not name follow in the order of the connections.
        seq.extend(
            unit_order
                .into_iter()
                .filter(|u| !sequence.iter().any(|n| self.index.get(n) == Some(u))),
        );

        (seq, problems)
    }

    /// The recorded columns: a unit's variable (into `readouts`), else a source.
    pub(super) fn columns(
        &self,
        record: &[String],
        sources: &[Source],
        readouts: &mut [Readout],
    ) -> (Columns, Vec<String>) {
        let mut problems = Vec::new();
        let mut columns = Vec::new();
        let (mut text_columns, mut text_column_names) = (Vec::new(), Vec::new());
        // The first source of each name (an input file may add thousands).
        let mut source_at: HashMap<&str, usize> = HashMap::new();
        for (k, s) in sources.iter().enumerate() {
            source_at.entry(s.name.as_str()).or_insert(k);
        }
        for name in record {
            // A unit's variable first: a source named after the input it drives (an input
            // file's column) is recorded as the unit sees it, as FMPy records it.
            let is_var = self.var(name).is_ok();
            if let Some(&k) = source_at.get(name.as_str())
                && !is_var
            {
                columns.push(Column::Source(k));
                continue;
            }
            match self.var(name) {
                Ok((unit, var)) => match Port::of(unit, var) {
                    Some(port) => {
                        columns.push(Column::Probe(unit, readouts[unit].slot(&port)));
                    }
                    None => {
                        text_columns.push(TextPort {
                            unit,
                            vr: var.vr,
                            variable: var.name.clone(),
                        });
                        text_column_names.push(name.clone());
                    }
                },
                Err(_) if !name.contains('.') => problems.push(format!(
                    "cannot record '{name}': no source of that name{}",
                    match self.owners_hint(name) {
                        hint if hint.is_empty() => crate::suggest::did_you_mean(
                            name,
                            sources.iter().map(|s| s.name.as_str())
                        ),
                        hint => hint,
                    }
                )),
                Err(e) => problems.push(format!("cannot record {e}")),
            }
        }

        (
            Columns {
                columns,
                text_columns,
                text_names: text_column_names,
            },
            problems,
        )
    }

    /// Parameter changes during the run: tunable parameters only, values as start values.
    /// Each of `events` resolved and checked (a tunable parameter, a value that fits); `what`
    /// names them in messages ("the event", "the change").
    pub(super) fn events(&self, events: &[TimedSet], what: &str) -> (Vec<Event>, Vec<String>) {
        let mut problems = Vec::new();
        let mut timed = Vec::with_capacity(events.len());
        for e in events {
            // Formatted only for a problem: a run may have many events.
            let what = || format!("{what} at {} s", e.at);
            match self.var(&e.name) {
                Ok((_, var))
                    if var.causality != Causality::Parameter
                        || var.variability != Variability::Tunable =>
                {
                    problems.push(format!(
                        "{} cannot set '{}': it is {}{}; only a tunable parameter may \
                     change during a run",
                        what(),
                        e.name,
                        causality_name(var.causality),
                        match var.variability {
                            Variability::Fixed => " (fixed)",
                            Variability::Constant => " (constant)",
                            _ => "",
                        }
                    ))
                }
                Ok((unit, var)) => match (convert(var, &e.name, &e.value), Port::of(unit, var)) {
                    (Ok(value), Some(port)) => timed.push(Event {
                        at: e.at,
                        key: port.key,
                        value,
                    }),
                    (Err(msg), _) => problems.push(format!("{}: {msg}", what())),
                    (Ok(_), None) => problems.push(format!(
                        "{}: cannot set String variable '{}'",
                        what(),
                        e.name
                    )),
                },
                Err(msg) => problems.push(format!("{}: {msg}", what())),
            }
        }
        timed.sort_by(|a, b| a.at.total_cmp(&b.at));

        (timed, problems)
    }
}
