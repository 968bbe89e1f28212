use super::*;

/// A description written by hand after the FMI 3.0 standard's examples: every type, an
/// array of fixed and one of structural size, an alias, a clock and a clocked variable.
const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="All &amp; types" instantiationToken="{3c1a}"
    description="every type" generationTool="hand">
  <ModelExchange modelIdentifier="all" needsCompletedIntegratorStep="true"
      canGetAndSetFMUState="true"/>
  <CoSimulation modelIdentifier="all" canHandleVariableCommunicationStepSize="true"
      hasEventMode="true" canBeInstantiatedOnlyOncePerProcess="false"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/><DisplayUnit name="mm" factor="1000"/>
      <DisplayUnit name="per" factor="1" inverse="true"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <Float64Type name="Length" unit="m" displayUnit="mm" min="0"/>
    <EnumerationType name="Mode"><Item name="off" value="0"/><Item name="on" value="7"/></EnumerationType>
    <ClockType name="Tick" intervalVariability="constant" intervalDecimal="0.01"/>
  </TypeDefinitions>
  <LogCategories><Category name="logEvents"/></LogCategories>
  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.01"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="x" valueReference="1" declaredType="Length" start="1 2 3" initial="exact">
      <Dimension start="3"/>
      <Alias name="pos"/>
    </Float64>
    <Float64 name="der(x)" valueReference="2" derivative="1"><Dimension start="3"/></Float64>
    <Float32 name="f32" valueReference="3" causality="input" start="0.5"/>
    <Int8 name="i8" valueReference="4" causality="input" start="-128"/>
    <UInt8 name="u8" valueReference="5" causality="output" max="200"/>
    <Int16 name="i16" valueReference="6" causality="parameter" variability="fixed" start="-3"/>
    <UInt16 name="u16" valueReference="7" causality="output"/>
    <Int32 name="i32" valueReference="8" causality="output"/>
    <UInt32 name="u32" valueReference="9" causality="output"/>
    <Int64 name="i64" valueReference="10" causality="input" start="-9000000000" min="-9223372036854775808"/>
    <UInt64 name="n" valueReference="11" causality="structuralParameter" variability="fixed" start="2"/>
    <Boolean name="flags" valueReference="12" causality="output" start="true false">
      <Dimension valueReference="11"/>
    </Boolean>
    <String name="label" valueReference="13" causality="parameter" variability="fixed">
      <Start value="a &lt;b&gt;"/>
    </String>
    <Binary name="blob" valueReference="14" causality="input" start="0aFF"/>
    <Enumeration name="mode" valueReference="15" declaredType="Mode" causality="input" start="7"/>
    <Clock name="tick" valueReference="16" declaredType="Tick" causality="input"/>
    <Float64 name="sampled" valueReference="17" causality="output" variability="discrete" clocks="16"/>
    <Float64 name="m" valueReference="18" causality="output" start="1 2 3 4 5 6" initial="exact">
      <Dimension start="2"/><Dimension start="3"/>
    </Float64>
    <Float64 name="z" valueReference="19"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="5" dependencies="4 1"/>
    <Output valueReference="7"/>
    <Output valueReference="8" dependencies=""/>
    <Output valueReference="9"/>
    <Output valueReference="12"/>
    <Output valueReference="17"/>
    <Output valueReference="18"/>
    <ContinuousStateDerivative valueReference="2"/>
    <InitialUnknown valueReference="2"/>
    <EventIndicator valueReference="19"/>
  </ModelStructure>
</fmiModelDescription>"#;

fn invalid(xml: &str) -> String {
    match parse(xml) {
        Err(ParseError::Invalid(reason)) => reason,
        other => panic!("expected an invalid description, got {other:?}"),
    }
}

#[test]
fn reads_header_interfaces_and_flags() {
    let d = parse(XML).unwrap();
    let i = &d.info;
    assert_eq!(i.model_name, "All & types");
    assert_eq!(i.guid, "{3c1a}", "the instantiationToken");
    assert_eq!(i.fmi_version, "3.0");
    assert_eq!(i.cs_model_identifier.as_deref(), Some("all"));
    assert_eq!(i.me_model_identifier.as_deref(), Some("all"));
    assert!(i.cs_variable_step && !i.once_per_process);
    let cs = d.co_simulation.as_ref().unwrap();
    assert!(cs.has_event_mode && !cs.might_return_early_from_do_step);
    assert!(
        d.model_exchange
            .as_ref()
            .unwrap()
            .needs_completed_integrator_step
    );
    assert!(d.scheduled_execution.is_none());
    assert!(d.can_get_and_set_fmu_state());
    assert!(d.flags[1].as_ref().unwrap().can_get_and_set_fmu_state);
    assert!(!d.flags[0].as_ref().unwrap().can_get_and_set_fmu_state);
    assert_eq!(d.log_categories, ["logEvents"]);
    assert_eq!(i.default_experiment.unwrap().step, Some(0.01));
}

#[test]
fn every_type_is_read_as_declared_and_mapped_for_the_master() {
    let d = parse(XML).unwrap();
    let ty = |name: &str| d.by_name(name).unwrap().ty;
    use Fmi3Type::*;
    for (name, want) in [
        ("f32", Float32),
        ("i8", Int8),
        ("u8", UInt8),
        ("i16", Int16),
        ("u16", UInt16),
        ("i32", Int32),
        ("u32", UInt32),
        ("i64", Int64),
        ("n", UInt64),
        ("flags", Boolean),
        ("label", String),
        ("blob", Binary),
        ("mode", Enumeration),
        ("tick", Clock),
    ] {
        assert_eq!(ty(name), want, "{name}");
    }
    let info = &d.info;
    let m = |name: &str| info.variable(name).unwrap_or_else(|| panic!("{name}"));
    assert_eq!(m("f32").ty, VarType::Real);
    assert_eq!(m("f32").start.as_deref(), Some("0.5"));
    for name in ["i8", "u8", "i16", "u16", "i32", "u32", "i64", "n"] {
        assert_eq!(m(name).ty, VarType::Integer, "{name}");
    }
    assert_eq!(m("blob").ty, VarType::String, "Binary as hexadecimal text");
    assert_eq!(m("blob").start.as_deref(), Some("0aFF"));
    assert_eq!(m("label").start.as_deref(), Some("a <b>"));
    assert_eq!(m("mode").ty, VarType::Enumeration);
    assert_eq!(m("mode").item("on"), Some(7));
    assert_eq!(m("u8").max, Some(200.0));
    // A type narrower than the master's Integer bounds it where the declaration does not.
    assert_eq!((m("i8").min, m("i8").max), (Some(-128.0), Some(127.0)));
    assert_eq!((m("u8").min, m("u8").max), (Some(0.0), Some(200.0)));
    assert_eq!((m("u16").min, m("u16").max), (Some(0.0), Some(65535.0)));
    assert_eq!((m("u32").min, m("u32").max), (Some(0.0), None));
    assert_eq!((m("i32").min, m("i32").max), (None, None));
    assert_eq!(m("i64").max, None);
    assert_eq!(m("i64").start.as_deref(), Some("-9000000000"));
    // Defaults: Float continuous, others discrete; a structural parameter is never set.
    assert_eq!(m("z").variability, Variability::Continuous);
    assert_eq!(m("i32").variability, Variability::Discrete);
    assert_eq!(m("n").causality, Causality::Local);
    assert_eq!(
        d.by_name("n").unwrap().causality,
        Causality3::StructuralParameter
    );
    // A clock has no place in the master's view; what it clocks is listed there.
    assert!(info.variable("tick").is_none());
    let sampled = d.by_name("sampled").unwrap();
    assert_eq!(sampled.clocks, [16]);
    let tick = d.by_name("tick").unwrap();
    assert_eq!(tick.clock.interval_variability.as_deref(), Some("constant"));
    assert_eq!(tick.clock.interval_decimal, Some(0.01));
}

#[test]
fn arrays_are_one_entry_per_element_named_as_fmpy_does() {
    let d = parse(XML).unwrap();
    let info = &d.info;
    let x = d.by_name("x").unwrap();
    assert_eq!((x.shape.clone(), x.len()), (vec![3], 3));
    assert_eq!(x.start, ["1", "2", "3"]);
    let names: Vec<&str> = info
        .variables
        .iter()
        .filter(|v| v.name.starts_with("x[") || v.name.starts_with("pos["))
        .map(|v| v.name.as_str())
        .collect();
    assert_eq!(
        names,
        ["x[1]", "pos[1]", "x[2]", "pos[2]", "x[3]", "pos[3]"]
    );
    let x2 = info.variable("x[2]").unwrap();
    assert_eq!(x2.start.as_deref(), Some("2"));
    assert_eq!(x2.unit.as_deref(), Some("m"), "from the declared type");
    assert_eq!(x2.display_unit.as_deref(), Some("mm"));
    // the inverse display unit is left out
    let units: Vec<&str> = x2.display_units.iter().map(|u| u.name.as_str()).collect();
    assert_eq!(units, ["mm"]);
    assert_eq!(x2.min, Some(0.0));
    // Elements get references past every declared one (the largest is 19), aliases share.
    assert!(x2.vr > 19);
    assert_eq!(info.variable("pos[2]").unwrap().vr, x2.vr);
    let all: std::collections::HashSet<u32> = info
        .variables
        .iter()
        .filter(|v| !v.name.starts_with("pos"))
        .map(|v| v.vr)
        .collect();
    assert_eq!(
        all.len(),
        info.variables.len() - 3,
        "one reference per element"
    );
    let k = info
        .variables
        .iter()
        .position(|v| v.name == "x[3]")
        .unwrap();
    assert_eq!(d.elements[k].index, 2);
    assert_eq!(d.variables[d.elements[k].variable].name, "x");
    // A matrix, row major, 1-based: m[1,1] m[1,2] m[1,3] m[2,1] ...
    let m: Vec<(&str, &str)> = info
        .variables
        .iter()
        .filter(|v| v.name.starts_with("m["))
        .map(|v| (v.name.as_str(), v.start.as_deref().unwrap()))
        .collect();
    assert_eq!(
        m,
        [
            ("m[1,1]", "1"),
            ("m[1,2]", "2"),
            ("m[1,3]", "3"),
            ("m[2,1]", "4"),
            ("m[2,2]", "5"),
            ("m[2,3]", "6")
        ]
    );
    // The size of `flags` is the structural parameter n's start value, 2.
    let flags = d.by_name("flags").unwrap();
    assert_eq!(flags.dimensions, [Dimension::Variable(11)]);
    assert_eq!(flags.shape, [2]);
    assert_eq!(
        info.variable("flags[2]").unwrap().start.as_deref(),
        Some("false")
    );
}

#[test]
fn the_model_structure_is_counted_in_elements() {
    let d = parse(XML).unwrap();
    let info = &d.info;
    assert_eq!(info.n_states, 3);
    assert_eq!(info.n_event_indicators, 1);
    let idx = |name: &str| info.variables.iter().position(|v| v.name == name).unwrap();
    assert_eq!(
        info.variable("der(x)[2]").unwrap().derivative,
        Some(idx("x[2]"))
    );
    // u8 depends on i8 and every element of x
    let u8 = info
        .outputs
        .iter()
        .find(|o| o.variable == idx("u8"))
        .unwrap();
    assert_eq!(
        u8.depends_on,
        Some(vec![idx("i8"), idx("x[1]"), idx("x[2]"), idx("x[3]")])
    );
    assert!(info.feeds_through(idx("i8"), idx("u8")));
    assert!(!info.feeds_through(idx("f32"), idx("u8")));
    assert!(!info.feeds_through(idx("f32"), idx("i32")));
    assert!(
        info.feeds_through(idx("f32"), idx("u16")),
        "no list: all inputs"
    );
    // one entry per element of an output array
    assert!(info.outputs.iter().any(|o| o.variable == idx("m[2,3]")));
    assert_eq!(d.continuous_state_derivatives, [2]);
    assert_eq!(d.event_indicators, [19]);
    assert_eq!(d.initial_unknowns, [2]);
}

#[test]
fn another_fmi_version_is_refused_before_anything_else() {
    let fmi2 = XML.replace(r#"fmiVersion="3.0""#, r#"fmiVersion="2.0""#);
    assert_eq!(
        parse(&fmi2).unwrap_err(),
        ParseError::Version(Some("2.0".into()))
    );
    let newer = XML.replace(r#"fmiVersion="3.0""#, r#"fmiVersion="3.0.2""#);
    assert_eq!(parse(&newer).unwrap().info.fmi_version, "3.0.2");
    // and the FMI 2.0 reader says the same of an FMI 3.0 document
    assert_eq!(
        crate::parse(XML).unwrap_err(),
        ParseError::Version(Some("3.0".into()))
    );
}

#[test]
fn errors_name_the_offending_item() {
    let cases = [
        (
            r#"<Dimension start="3"/>
      <Alias"#,
            r#"<Dimension start="-3"/>
      <Alias"#,
            "<Dimension> of variable 'x': start=\"-3\" is not a size",
        ),
        (
            r#"start="1 2 3" initial"#,
            r#"start="1 2" initial"#,
            "variable 'x' has 2 start values for its 3 elements",
        ),
        (
            r#"<Dimension valueReference="11"/>"#,
            r#"<Dimension valueReference="3"/>"#,
            "'f32' is not a scalar integer structural parameter",
        ),
        (
            r#"<Dimension valueReference="11"/>"#,
            r#"<Dimension valueReference="99"/>"#,
            "no variable has that reference",
        ),
        (
            r#"name="u16" valueReference="7""#,
            r#"name="u16" valueReference="8""#,
            "variables 'u16' and 'i32' share value reference 8",
        ),
        (
            r#"name="z" valueReference="19""#,
            r#"name="f32" valueReference="19""#,
            "two variables are named 'f32'",
        ),
        (
            r#"<Int32 name="i32" valueReference="8" causality="output"/>"#,
            r#"<Int32 name="i32" valueReference="8" causality="output" variability="continuous"/>"#,
            "only Float32 and Float64 variables are continuous",
        ),
        (
            r#"<ContinuousStateDerivative valueReference="2"/>"#,
            r#"<ContinuousStateDerivative valueReference="12"/>"#,
            "'flags' is a Boolean, not a Float32 or Float64",
        ),
        (
            r#"<Output valueReference="7"/>"#,
            r#"<Output valueReference="4"/>"#,
            "is 'i8', which is not an output",
        ),
        (
            r#"<Item name="on" value="7"/>"#,
            r#"<Item name="on" value="9000000000"/>"#,
            "is not a 32-bit integer",
        ),
        (
            r#"declaredType="Mode" causality="input""#,
            r#"declaredType="Length" causality="input""#,
            "declares type 'Length', which is a Float64",
        ),
        (
            r#"<Float64 name="z" valueReference="19"/>"#,
            r#"<Real name="z" valueReference="19"/>"#,
            "<Real>, which is no FMI 3.0 variable type",
        ),
    ];
    for (from, to, want) in cases {
        let xml = XML.replacen(from, to, 1);
        assert_ne!(xml, XML, "{from}");
        let e = invalid(&xml);
        assert!(e.contains(want), "{to}: {e}");
    }
    let huge = XML.replace(
        r#"<Dimension start="2"/><Dimension start="3"/>"#,
        r#"<Dimension start="100000"/><Dimension start="100000"/>"#,
    );
    let e = invalid(&huge);
    assert!(
        e.contains("variable 'm' has shape [100000, 100000], more than"),
        "{e}"
    );
    let overflow = XML.replace(
        r#"<Dimension start="2"/><Dimension start="3"/>"#,
        r#"<Dimension start="18446744073709551615"/><Dimension start="3"/>"#,
    );
    assert!(invalid(&overflow).contains("more than this importer's limit"));
    assert!(parse(&XML[..XML.len() / 2]).is_err());
    let none = XML
        .replace(
            r#"<ModelExchange modelIdentifier="all" needsCompletedIntegratorStep="true"
      canGetAndSetFMUState="true"/>"#,
            "",
        )
        .replace(
            r#"<CoSimulation modelIdentifier="all" canHandleVariableCommunicationStepSize="true"
      hasEventMode="true" canBeInstantiatedOnlyOncePerProcess="false"/>"#,
            "",
        );
    assert!(invalid(&none).contains("neither"));
}

#[test]
fn scheduled_execution_alone_is_read_for_an_importer_to_refuse() {
    let xml = XML
        .replace(
            r#"<ModelExchange modelIdentifier="all" needsCompletedIntegratorStep="true"
      canGetAndSetFMUState="true"/>"#,
            r#"<ScheduledExecution modelIdentifier="all"/>"#,
        )
        .replace(
            r#"<CoSimulation modelIdentifier="all" canHandleVariableCommunicationStepSize="true"
      hasEventMode="true" canBeInstantiatedOnlyOncePerProcess="false"/>"#,
            "",
        );
    let d = parse(&xml).unwrap();
    assert_eq!(d.scheduled_execution.as_deref(), Some("all"));
    assert!(d.info.cs_model_identifier.is_none() && d.info.me_model_identifier.is_none());
}

#[test]
fn element_names_are_row_major_and_one_based() {
    assert_eq!(element_name("x", &[], 0), "x");
    assert_eq!(element_name("x", &[4], 3), "x[4]");
    assert_eq!(element_name("a", &[2, 2, 2], 5), "a[2,1,2]");
}
