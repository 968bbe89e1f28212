//! Static description of a model, generated at build time from its `modelDescription.xml`
//! by `fmu-build`, so the XML stays the one source of truth for every variable.

// The FMI 2.0 attribute types are the project's one set, shared with the model-description
// reader and the master.
pub use cosim_unit::{Causality, Initial, VarType, Variability};

/// One `<ScalarVariable>` as the export layer serves it.
#[derive(Clone, Copy, Debug)]
pub struct Variable {
    pub name: &'static str,
    pub vr: u32,
    pub ty: VarType,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Initial,
    /// Start value as written in the XML (absent for calculated variables).
    pub start: Option<&'static str>,
    /// The declared range: a value set outside it is refused (fmi2Error naming it).
    pub min: Option<f64>,
    pub max: Option<f64>,
}

/// What the layer needs to know about a model to serve it through the C ABI.
#[derive(Debug)]
pub struct ModelDescription {
    pub model_name: &'static str,
    pub model_identifier: &'static str,
    pub guid: &'static str,
    pub co_simulation: bool,
    pub model_exchange: bool,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub number_of_continuous_states: usize,
    pub number_of_event_indicators: usize,
    pub log_categories: &'static [&'static str],
    pub variables: &'static [Variable],
}

impl ModelDescription {
    /// Variable by access type and value reference (value references are unique per type).
    pub fn find(&self, access: VarType, vr: u32) -> Option<&'static Variable> {
        self.variables
            .iter()
            .find(|v| v.vr == vr && v.ty.access() == access)
    }

    /// Variable by name.
    pub fn by_name(&self, name: &str) -> Option<&'static Variable> {
        self.variables.iter().find(|v| v.name == name)
    }
}

/// O(1) lookup from (type, value reference) to the variable, built once per instance.
#[derive(Debug, Clone)]
pub struct VrIndex {
    tables: [Vec<u16>; 4],
}

const NONE: u16 = u16::MAX;

impl VrIndex {
    pub fn new(md: &ModelDescription) -> Self {
        let mut tables: [Vec<u16>; 4] = Default::default();
        for (i, v) in md.variables.iter().enumerate() {
            let t = &mut tables[Self::slot(v.ty.access())];
            let vr = v.vr as usize;
            if t.len() <= vr {
                t.resize(vr + 1, NONE);
            }
            t[vr] = i as u16;
        }
        VrIndex { tables }
    }

    #[inline]
    fn slot(t: VarType) -> usize {
        match t {
            VarType::Real => 0,
            VarType::Integer | VarType::Enumeration => 1,
            VarType::Boolean => 2,
            VarType::String => 3,
        }
    }

    #[inline]
    pub fn get(&self, access: VarType, vr: u32) -> Option<usize> {
        match self.tables[Self::slot(access)].get(vr as usize) {
            Some(&i) if i != NONE => Some(i as usize),
            _ => None,
        }
    }
}
