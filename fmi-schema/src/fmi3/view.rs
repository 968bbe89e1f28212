//! The master's view of an FMI 3.0 description: one [`VarInfo`] per scalar or array element,
//! in the master's types, with the model structure counted in elements.

use std::collections::HashMap;

use super::{Causality3, Description, Element, Raw, master_var};
use crate::{Causality, MAX_ARRAY, ModelInfo, OutputDependencies, VarInfo};

pub(super) fn build(raw: Raw) -> Result<Description, String> {
    let Raw {
        root,
        co_simulation,
        model_exchange,
        scheduled_execution,
        flags,
        default_experiment,
        log_categories,
        variables,
        outputs,
        derivatives,
        clocked,
        initial_unknowns,
        indicators,
        dependencies,
        display_units,
    } = raw;
    let elem = "<fmiModelDescription>";
    let by_vr: HashMap<u32, usize> = variables
        .iter()
        .enumerate()
        .map(|(i, v)| (v.vr, i))
        .collect();
    // Array elements are numbered past every declared reference, so none collides.
    let mut next_vr = variables
        .iter()
        .map(|v| u64::from(v.vr) + 1)
        .max()
        .unwrap_or(0);
    let mut info_vars: Vec<VarInfo> = Vec::new();
    let mut elements: Vec<Element> = Vec::new();
    // Per declared variable: the master's index of each element (its own name, not an alias).
    let mut first: Vec<Vec<usize>> = vec![Vec::new(); variables.len()];
    for (i, v) in variables.iter().enumerate() {
        let n = v.len();
        if info_vars.len() + n * (1 + v.aliases.len()) > MAX_ARRAY {
            return Err(format!(
                "the variables have more than this importer's limit of {MAX_ARRAY} elements"
            ));
        }
        let mut vrs = Vec::with_capacity(n);
        for _ in 0..n {
            if v.is_array() {
                let vr = u32::try_from(next_vr).map_err(|_| {
                    format!(
                        "variable '{}': its elements need references past 2^32 - 1 (the \
                         declared ones reach the top)",
                        v.name
                    )
                })?;
                next_vr += 1;
                vrs.push(vr);
            } else {
                vrs.push(v.vr);
            }
        }
        let units = v
            .unit
            .as_ref()
            .and_then(|u| display_units.get(u))
            .cloned()
            .unwrap_or_default();
        for (k, &vr) in vrs.iter().enumerate() {
            let Some(mut var) = master_var(v, k, vr) else {
                break; // a Clock
            };
            var.display_units = units.clone();
            first[i].push(info_vars.len());
            info_vars.push(var.clone());
            elements.push(Element {
                variable: i,
                index: k,
            });
            for a in &v.aliases {
                let mut alias = var.clone();
                alias.name = super::element_name(&a.name, &v.shape, k);
                alias.description = a.description.clone().or(alias.description);
                alias.display_unit = a.display_unit.clone().or(alias.display_unit);
                // An alias is never settable itself: its variable is.
                if matches!(alias.causality, Causality::Parameter | Causality::Input) {
                    alias.causality = Causality::Local;
                }
                info_vars.push(alias);
                elements.push(Element {
                    variable: i,
                    index: k,
                });
            }
        }
    }
    let find = |vr: u32, what: &str| -> Result<usize, String> {
        by_vr
            .get(&vr)
            .copied()
            .ok_or_else(|| format!("{what} names value reference {vr}, which no variable has"))
    };
    // derivative="vr": element k of the derivative is the derivative of element k of the state.
    for (i, v) in variables.iter().enumerate() {
        let Some(of) = v.derivative else { continue };
        let s = find(of, &format!("variable '{}' derivative", v.name))?;
        if variables[s].len() != v.len() {
            return Err(format!(
                "variable '{}' ({} elements) is the derivative of '{}' ({} elements)",
                v.name,
                v.len(),
                variables[s].name,
                variables[s].len()
            ));
        }
        for (k, &m) in first[i].iter().enumerate() {
            info_vars[m].derivative = first[s].get(k).copied();
        }
    }
    let count = |list: &[u32], what: &str| -> Result<usize, String> {
        let mut n = 0usize;
        for &vr in list {
            let i = find(vr, what)?;
            if !variables[i].ty.is_float() {
                return Err(format!(
                    "{what}: '{}' is a {}, not a Float32 or Float64",
                    variables[i].name,
                    variables[i].ty.name()
                ));
            }
            n += variables[i].len();
        }
        if n > MAX_ARRAY {
            return Err(format!(
                "{what} count {n} elements, more than this importer's limit of {MAX_ARRAY}"
            ));
        }
        Ok(n)
    };
    let n_states = count(&derivatives, "<ContinuousStateDerivative>")?;
    let n_event_indicators = count(&indicators, "<EventIndicator>")?;
    for &vr in clocked.iter().chain(&initial_unknowns) {
        find(vr, "<ModelStructure>")?;
    }
    let mut master_outputs = Vec::new();
    for &vr in &outputs {
        let i = find(vr, "<Output>")?;
        if variables[i].causality != Causality3::Common(Causality::Output) {
            return Err(format!(
                "<Output valueReference=\"{vr}\"> is '{}', which is not an output",
                variables[i].name
            ));
        }
        let depends_on = match dependencies.get(&vr).cloned().flatten() {
            None => None,
            Some(list) => {
                let mut all = Vec::new();
                for d in list {
                    let j = find(d, &format!("output '{}' dependencies", variables[i].name))?;
                    all.extend_from_slice(&first[j]);
                }
                Some(all)
            }
        };
        for &m in &first[i] {
            master_outputs.push(OutputDependencies {
                variable: m,
                depends_on: depends_on.clone(),
            });
        }
    }
    let once_per_process = flags
        .iter()
        .flatten()
        .any(|f| f.can_be_instantiated_only_once_per_process);
    let info = ModelInfo {
        model_name: crate::required(&root, "modelName", elem)?,
        guid: crate::required(&root, "instantiationToken", elem)?,
        fmi_version: crate::required(&root, "fmiVersion", elem)?,
        description: root.get("description").cloned(),
        generation_tool: root.get("generationTool").cloned(),
        cs_model_identifier: co_simulation.as_ref().map(|c| c.model_identifier.clone()),
        cs_variable_step: co_simulation
            .as_ref()
            .is_some_and(|c| c.can_handle_variable_communication_step_size),
        me_model_identifier: model_exchange.as_ref().map(|m| m.model_identifier.clone()),
        once_per_process,
        variables: info_vars,
        default_experiment,
        n_states,
        n_event_indicators,
        outputs: master_outputs,
    };
    Ok(Description {
        info,
        elements,
        variables,
        co_simulation,
        model_exchange,
        scheduled_execution,
        flags,
        log_categories,
        outputs,
        continuous_state_derivatives: derivatives,
        clocked_states: clocked,
        initial_unknowns,
        event_indicators: indicators,
    })
}
