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

    /// How a value given in `unit` is read into this variable's unit: see [`reading`].
    pub fn reading(&self, unit: &str) -> Option<DisplayUnit> {
        reading(unit, Some(self))
    }

    /// The unit and display units a value of this variable may be given in, for messages:
    /// `rad (or deg)`, or `no unit`.
    pub fn units_text(&self) -> String {
        let shown: Vec<&str> = self.display_units.iter().map(|d| d.name.as_str()).collect();
        match (self.unit.as_deref(), shown.is_empty()) {
            (Some(u), true) => u.to_string(),
            (Some(u), false) => format!("{u} (or {})", shown.join(", ")),
            (None, _) => "no unit".to_string(),
        }
    }
}

/// The angle units and how many of each make a radian: the units an angle may be given in
/// without a model description that declares them (an experiment's `unit = "deg"` on a
/// signal whose targets declare no unit).
const ANGLES: [(&str, f64); 2] = [("rad", 1.0), ("deg", 180.0 / std::f64::consts::PI)];

/// How a value given in `unit` is read into the unit of `var` (its variable), as a display
/// unit of that unit whose [`DisplayUnit::read`] converts: an empty `unit` or the variable's
/// own is read as it is; one of the variable's display units by its factor and offset; `deg`
/// and `rad`, for a Real in `rad` or `deg` or without a unit (taken as radians, as the master's
/// signals are), by the angle's factor. `None`: the variable cannot be given in `unit` (a
/// unit it does not declare, or any unit on a variable that is not a Real).
///
/// One rule for every value a user gives in a unit: start values (`"-30 deg"`), an
/// experiment's signal tables (`unit = "deg"`), input files' columns (`psi_ref [deg]`) and
/// the live page's references.
pub fn reading(unit: &str, var: Option<&VarInfo>) -> Option<DisplayUnit> {
    let own = var.and_then(|v| v.unit.as_deref());
    let same = DisplayUnit {
        name: unit.to_string(),
        factor: 1.0,
        offset: 0.0,
    };
    if unit.is_empty() {
        return Some(same);
    }
    if var.is_some_and(|v| v.ty != VarType::Real) {
        return None;
    }
    if own == Some(unit) {
        return Some(same);
    }
    if let Some(d) = var.and_then(|v| v.display(unit)) {
        return Some(d.clone());
    }
    let per_rad = |u: &str| ANGLES.iter().find(|(n, _)| *n == u).map(|&(_, f)| f);
    Some(DisplayUnit {
        factor: per_rad(unit)? / per_rad(own.unwrap_or("rad"))?,
        ..same
    })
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

#[cfg(test)]
mod tests {
    use super::*;

    fn real(unit: Option<&str>, display: &[(&str, f64, f64)]) -> VarInfo {
        VarInfo {
            name: "x".into(),
            vr: 0,
            ty: VarType::Real,
            causality: Causality::Input,
            variability: Variability::Continuous,
            initial: None,
            start: None,
            unit: unit.map(String::from),
            display_unit: None,
            display_units: display
                .iter()
                .map(|&(name, factor, offset)| DisplayUnit {
                    name: name.into(),
                    factor,
                    offset,
                })
                .collect(),
            min: None,
            max: None,
            description: None,
            items: Vec::new(),
            derivative: None,
        }
    }

    #[test]
    fn a_value_is_read_in_its_own_unit_a_display_unit_or_an_angle_unit() {
        let read =
            |unit: &str, var: Option<&VarInfo>, x: f64| reading(unit, var).map(|d| d.read(x));
        let angle = real(Some("rad"), &[("deg", 180.0 / std::f64::consts::PI, 0.0)]);
        let kelvin = real(Some("K"), &[("degC", 1.0, -273.15)]);
        // 90° is π/2 rad, whether the model description declares degrees or not.
        let quarter = std::f64::consts::FRAC_PI_2;
        for var in [
            Some(&angle),
            Some(&real(Some("rad"), &[])),
            Some(&real(None, &[])),
            None,
        ] {
            assert!(
                (read("deg", var, 90.0).unwrap() - quarter).abs() < 1e-15,
                "{var:?}"
            );
            assert_eq!(read("rad", var, 0.5), Some(0.5));
            assert_eq!(read("", var, 0.5), Some(0.5));
        }
        // A variable in degrees takes radians: π rad is 180°.
        let in_deg = real(Some("deg"), &[]);
        assert!((read("rad", Some(&in_deg), std::f64::consts::PI).unwrap() - 180.0).abs() < 1e-12);
        // 20 °C is 293.15 K (the display unit's offset).
        assert!((read("degC", Some(&kelvin), 20.0).unwrap() - 293.15).abs() < 1e-12);
        assert_eq!(read("K", Some(&kelvin), 1.0), Some(1.0));
        // Units the variable does not have, and any unit on an Integer.
        assert_eq!(read("mm", Some(&angle), 1.0), None);
        assert_eq!(read("deg", Some(&kelvin), 1.0), None);
        let mut count = real(None, &[]);
        count.ty = VarType::Integer;
        assert_eq!(read("deg", Some(&count), 1.0), None);
        assert_eq!(read("", Some(&count), 3.0), Some(3.0));
        assert_eq!(angle.units_text(), "rad (or deg)");
        assert_eq!(real(None, &[]).units_text(), "no unit");
    }
}
