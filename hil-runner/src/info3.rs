//! What `hil-runner info` adds for an FMI 3.0 FMU: the variables as declared (FMI 3.0 type,
//! array shape, clocks), which the master's table (one row per element, in the master's
//! types) does not show, and whether this master can run it.

use std::fmt::Write as _;

use experiment::fmi::fmi_schema::fmi3::{Description, Dimension, Fmi3Type};

/// The FMI 3.0 section of `info`.
pub fn describe_fmi3(d: &Description) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "FMI 3.0 interfaces");
    if let Some(cs) = &d.co_simulation {
        let _ = writeln!(
            s,
            "  CoSimulation        variable step {}, event mode {}, early return {}",
            yes(cs.can_handle_variable_communication_step_size),
            yes(cs.has_event_mode),
            yes(cs.might_return_early_from_do_step)
        );
    }
    if let Some(me) = &d.model_exchange {
        let _ = writeln!(
            s,
            "  ModelExchange       needs fmi3CompletedIntegratorStep {}",
            yes(me.needs_completed_integrator_step)
        );
    }
    if let Some(id) = &d.scheduled_execution {
        let _ = writeln!(s, "  ScheduledExecution  {id} (not run by this master)");
    }
    let _ = writeln!(
        s,
        "  FMU state           {}",
        yes(d.can_get_and_set_fmu_state())
    );
    let arrays: Vec<_> = d.variables.iter().filter(|v| v.is_array()).collect();
    let clocks: Vec<_> = d
        .variables
        .iter()
        .filter(|v| v.ty == Fmi3Type::Clock)
        .collect();
    let mut types: Vec<&str> = d.variables.iter().map(|v| v.ty.name()).collect();
    types.sort_unstable();
    types.dedup();
    let _ = writeln!(s, "FMI 3.0 types      {}", types.join(", "));
    if !arrays.is_empty() {
        let _ = writeln!(s, "arrays");
        for v in arrays {
            let dims: Vec<String> = v
                .dimensions
                .iter()
                .zip(&v.shape)
                .map(|(d, n)| match d {
                    Dimension::Fixed(_) => n.to_string(),
                    Dimension::Variable(vr) => format!("{n} (structural parameter {vr})"),
                })
                .collect();
            let _ = writeln!(
                s,
                "  {:<20} {} [{}]  recorded as {} .. {}",
                v.name,
                v.ty.name(),
                dims.join(" x "),
                v.element_name(0),
                v.element_name(v.len().saturating_sub(1))
            );
        }
    }
    if !clocks.is_empty() {
        let _ = writeln!(s, "clocks");
        for c in clocks {
            let clocked: Vec<&str> = d
                .variables
                .iter()
                .filter(|v| v.clocks.contains(&c.vr))
                .map(|v| v.name.as_str())
                .collect();
            let _ = writeln!(
                s,
                "  {:<20} vr {}  {}{}  clocks: {}",
                c.name,
                c.vr,
                c.clock.interval_variability.as_deref().unwrap_or("-"),
                c.clock
                    .interval_decimal
                    .map(|i| format!(" every {i} s"))
                    .unwrap_or_default(),
                if clocked.is_empty() {
                    "-".to_string()
                } else {
                    clocked.join(", ")
                }
            );
        }
    }
    let by_type: Vec<String> = d
        .variables
        .iter()
        .filter(|v| !matches!(v.ty, Fmi3Type::Float64 | Fmi3Type::Clock))
        .map(|v| format!("{} {}", v.name, v.ty.name()))
        .collect();
    if !by_type.is_empty() {
        let _ = writeln!(s, "not Float64         {}", by_type.join(", "));
    }
    match experiment::fmi::fmi3_refusal(d) {
        None => {
            let _ = writeln!(s, "runs here          yes");
        }
        Some(why) => {
            let _ = writeln!(s, "runs here          no: {why}");
        }
    }
    s
}

fn yes(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}
