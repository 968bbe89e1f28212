//! What the master needs to know from `modelDescription.xml`, as plain owned data.

/// The parsed model description of an FMI 2.0 FMU.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelInfo {
    pub model_name: String,
    pub guid: String,
    pub fmi_version: String,
    pub description: Option<String>,
    pub generation_tool: Option<String>,
    pub cs_model_identifier: Option<String>,
    /// `<CoSimulation canHandleVariableCommunicationStepSize="true">`.
    pub cs_variable_step: bool,
    pub me_model_identifier: Option<String>,
    /// `canBeInstantiatedOnlyOncePerProcess="true"` on either interface: the binary keeps
    /// global state, so one loaded copy serves one instance at a time.
    pub once_per_process: bool,
    pub variables: Vec<VarInfo>,
    pub default_experiment: Option<DefaultExperiment>,
    /// Number of continuous states: the `<Unknown>` entries of `<ModelStructure><Derivatives>`.
    pub n_states: usize,
    /// The `numberOfEventIndicators` attribute (0 when absent).
    pub n_event_indicators: usize,
    /// `<ModelStructure><Outputs>`: what each output depends on directly.
    pub outputs: Vec<OutputDependencies>,
}

/// One `<Outputs><Unknown>`: the output `variable` and the variables it depends on at the
/// same instant (indices into [`ModelInfo::variables`]). `None`: the attribute is absent, and
/// the standard says to assume it depends on every input.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputDependencies {
    pub variable: usize,
    pub depends_on: Option<Vec<usize>>,
}

impl ModelInfo {
    /// Whether output `output` (an index into `variables`) may depend directly on input
    /// `input`: as the model structure says, and conservatively yes for an output it does not
    /// list or lists without dependencies.
    pub fn feeds_through(&self, input: usize, output: usize) -> bool {
        match self.outputs.iter().find(|o| o.variable == output) {
            Some(OutputDependencies {
                depends_on: Some(deps),
                ..
            }) => deps.contains(&input),
            _ => true,
        }
    }

    /// The variable called `name`, if any.
    pub fn variable(&self, name: &str) -> Option<&VarInfo> {
        self.variables.iter().find(|v| v.name == name)
    }
}

/// The `<DefaultExperiment>` element; each attribute is optional in the standard.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DefaultExperiment {
    pub start: Option<f64>,
    pub stop: Option<f64>,
    pub tolerance: Option<f64>,
    pub step: Option<f64>,
}

/// One `<ScalarVariable>`.
#[derive(Debug, Clone, PartialEq)]
pub struct VarInfo {
    pub name: String,
    pub vr: u32,
    pub ty: VarType,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    /// The `start` attribute verbatim (its meaning depends on `ty`).
    pub start: Option<String>,
    /// The unit, from the variable or else from its declared type.
    pub unit: Option<String>,
    /// The `displayUnit` attribute, from the variable or else from its declared type.
    pub display_unit: Option<String>,
    /// Every display unit that `<UnitDefinitions>` gives the variable's unit.
    pub display_units: Vec<DisplayUnit>,
    /// The `min` and `max` attributes (Real, Integer), from the variable or its declared type.
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub description: Option<String>,
    /// An Enumeration's items, from its declared type (empty for other types).
    pub items: Vec<EnumItem>,
    /// `derivative="k"`: the 0-based index of the variable this one is the derivative of.
    pub derivative: Option<usize>,
}

/// One `<Item>` of an Enumeration type: a name for an Integer value.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EnumItem {
    pub name: String,
    pub value: i32,
    pub description: Option<String>,
}

impl VarInfo {
    /// The value of the Enumeration item called `name`.
    pub fn item(&self, name: &str) -> Option<i32> {
        self.items.iter().find(|i| i.name == name).map(|i| i.value)
    }

    /// The name of the Enumeration item of `value`.
    pub fn item_name(&self, value: i32) -> Option<&str> {
        self.items
            .iter()
            .find(|i| i.value == value)
            .map(|i| i.name.as_str())
    }

    /// The display unit called `name` of this variable's unit.
    pub fn display(&self, name: &str) -> Option<&DisplayUnit> {
        self.display_units.iter().find(|d| d.name == name)
    }
}

/// A `<DisplayUnit>`: a value in the unit shows as `factor · value + offset` in this one.
#[derive(Debug, Clone, PartialEq)]
pub struct DisplayUnit {
    pub name: String,
    pub factor: f64,
    pub offset: f64,
}

impl DisplayUnit {
    /// A value in the variable's unit, shown in this one.
    pub fn show(&self, value: f64) -> f64 {
        self.factor * value + self.offset
    }

    /// A value given in this unit, in the variable's unit.
    pub fn read(&self, shown: f64) -> f64 {
        (shown - self.offset) / self.factor
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
    Enumeration,
}

/// Which family of `fmi2Get/Set*` functions reads a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ValueKind {
    Real,
    Integer,
    Boolean,
    String,
}

impl VarType {
    /// The type whose `fmi2Get/Set*` functions read the variable (an Enumeration is read as an
    /// Integer).
    pub fn access(self) -> VarType {
        match self {
            VarType::Enumeration => VarType::Integer,
            t => t,
        }
    }

    pub fn value_kind(self) -> ValueKind {
        match self {
            VarType::Real => ValueKind::Real,
            VarType::Integer | VarType::Enumeration => ValueKind::Integer,
            VarType::Boolean => ValueKind::Boolean,
            VarType::String => ValueKind::String,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}
