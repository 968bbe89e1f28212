//! SSP 1.0 packages written by hand to the standard run through `simulate --ssp` exactly as
//! the same system written as an experiment file; what the reader cannot honour is refused
//! with the file and line.

mod common;
#[path = "../../tests/fixtures/probe_fmu.rs"]
mod probe_fmu;

use common::{hil, json, require_fmus, text};
use probe_fmu::{Build, scratch, with_probe, zip_dir};
use std::path::{Path, PathBuf};

/// Two probes in a chain, a → b: dx/dt = -k (x - u). a is driven by the system input
/// `drive`; a's k comes from an inline component binding, b's k and x0 from a parameter file
/// bound at system level with the prefix "b.".
const SSD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="chain"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssd:System name="chain">
    <ssd:Connectors>
      <ssd:Connector name="drive" kind="input"><ssc:Real/></ssd:Connector>
      <ssd:Connector name="result" kind="output"><ssc:Real/></ssd:Connector>
    </ssd:Connectors>
    <ssd:ParameterBindings>
      <ssd:ParameterBinding source="resources/b.ssv" prefix="b."/>
    </ssd:ParameterBindings>
    <ssd:Elements>
      <ssd:Component name="a" source="resources/probe.fmu" implementation="CoSimulation">
        <ssd:Connectors>
          <ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="x" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding>
            <ssd:ParameterValues>
              <ssv:ParameterSet version="1.0" name="a">
                <ssv:Parameters>
                  <ssv:Parameter name="k"><ssv:Real value="2"/></ssv:Parameter>
                  <ssv:Parameter name="level"><ssv:Real value="-1"/></ssv:Parameter>
                </ssv:Parameters>
              </ssv:ParameterSet>
            </ssd:ParameterValues>
          </ssd:ParameterBinding>
        </ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="b" source="resources/probe.fmu" implementation="ModelExchange">
        <ssd:Connectors>
          <ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="x" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startConnector="drive" endElement="a" endConnector="u"/>
      <ssd:Connection startElement="a" startConnector="x" endElement="b" endConnector="u"/>
      <ssd:Connection startElement="b" startConnector="x" endConnector="result"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="1.5"/>
</ssd:SystemStructureDescription>
"#;

const SSV: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet version="1.0" name="b"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssv:Parameters>
    <ssv:Parameter name="k"><ssv:Real value="3"/></ssv:Parameter>
    <ssv:Parameter name="x0"><ssv:Real value="0.25"/></ssv:Parameter>
    <ssv:Parameter name="level"><ssv:Real value="-1"/></ssv:Parameter>
  </ssv:Parameters>
</ssv:ParameterSet>
"#;

/// The package in `dir`: `system.ssp` from SystemStructure.ssd `ssd` and resources.
fn package(dir: &Path, probe: &Path, ssd: &str) -> PathBuf {
    let pkg = dir.join("pkg");
    std::fs::create_dir_all(pkg.join("resources")).unwrap();
    zip_dir(probe, &pkg.join("resources/probe.fmu"));
    std::fs::write(pkg.join("resources/b.ssv"), SSV).unwrap();
    std::fs::write(pkg.join("SystemStructure.ssd"), ssd).unwrap();
    let ssp = dir.join("system.ssp");
    zip_dir(&pkg, &ssp);
    ssp
}

/// Column `name` of a results file, read by the crate's own reader.
fn column(results: &Path, name: &str) -> Vec<f64> {
    let trace = experiment::results::read_csv(results).unwrap();
    trace
        .column(name)
        .unwrap_or_else(|| panic!("no {name} in {:?}", trace.names()))
        .to_vec()
}

#[test]
fn a_hand_written_package_runs_as_the_same_system_written_as_an_experiment_file() {
    with_probe(Build::Full, |probe| {
        let dir = scratch("ssp-chain");
        let ssp = package(&dir, probe, SSD);
        let input = dir.join("drive.csv");
        std::fs::write(&input, "time,drive\n0,0\n0.5,0\n0.5,1\n1.5,1\n").unwrap();
        let out_ssp = dir.join("out-ssp");
        let o = hil(&[
            "simulate",
            "--ssp",
            ssp.to_str().unwrap(),
            "--input",
            input.to_str().unwrap(),
            "--step",
            "0.01",
            "--no-plot",
            "--out",
            out_ssp.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", text(&o.stderr));

        let fmu = dir.join("pkg/resources/probe.fmu");
        let toml = format!(
            r#"
scenario = "chain"
stop_time = 1.5
record = ["drive", "a.x", "b.x"]
[fmus.a]
path = "{0}"
[fmus.b]
path = "{0}"
interface = "me"
[[connections]]
from = "a.x"
to = "b.u"
[start]
"a.k" = 2.0
"a.level" = -1.0
"b.k" = 3.0
"b.x0" = 0.25
"b.level" = -1.0
[[signals]]
name = "drive"
to = ["a.u"]
times = [0, 0.5, 0.5, 1.5]
values = [0, 0, 1, 1]
interpolation = "auto"
"#,
            fmu.display()
        );
        let cfg = dir.join("chain.toml");
        std::fs::write(&cfg, toml).unwrap();
        let out_toml = dir.join("out-toml");
        let o = hil(&[
            "simulate",
            "--config",
            cfg.to_str().unwrap(),
            "--step",
            "0.01",
            "--no-plot",
            "--out",
            out_toml.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", text(&o.stderr));

        let (a, b) = (out_ssp.join("results.csv"), out_toml.join("results.csv"));
        for name in ["time", "a.x", "b.x"] {
            assert_eq!(column(&a, name), column(&b, name), "{name}");
        }
        // The bindings took effect: b starts at its x0 from the parameter file, and a decays
        // from 1 at its rate 2 while the drive is 0.
        let (t, ax, bx) = (column(&a, "time"), column(&a, "a.x"), column(&a, "b.x"));
        // 151 communication points, and b's time event at t_event = 0.25 s (ME: a row just
        // before it as well, as FMPy records events).
        assert_eq!((t.len(), t[151]), (152, 1.5));
        assert_eq!((t[25], t[26]), (0.25, 0.25));
        assert_eq!(bx[0], 0.25);
        let at05 = t.iter().position(|&ti| ti == 0.5).unwrap();
        assert!(
            (ax[at05] - (-1.0f64).exp()).abs() < 1e-12,
            "a.x(0.5) = {}",
            ax[at05]
        );
        let run = std::fs::read_to_string(out_ssp.join("run.json")).unwrap();
        assert!(run.contains("\"interface\": \"me\""), "{run}");
        assert!(
            run.contains(&format!("\"ssp\": \"{}\"", ssp.display())) && !run.contains("\"config\""),
            "{run}"
        );
    });
}

#[test]
fn what_the_reader_cannot_honour_is_refused_with_the_file_and_line() {
    with_probe(Build::Full, |probe| {
        let cases = [
            (
                SSD.replace(
                    r#"endElement="b" endConnector="u"/>"#,
                    r#"endElement="b" endConnector="u"><ssc:LinearTransformation factor="2"/></ssd:Connection>"#,
                ),
                "line 42: a connection with <LinearTransformation> is not supported",
            ),
            (
                SSD.replace(r#"endConnector="u"/>
      <ssd:Connection startElement="a""#, r#"endConnector="nothing"/>
      <ssd:Connection startElement="a""#),
                "line 41: component 'a' declares no connector 'nothing'",
            ),
            (
                SSD.replace(
                    "</ssd:Elements>",
                    r#"<ssd:System name="inner"/></ssd:Elements>"#,
                ),
                "nested system 'inner' is not supported",
            ),
            (
                SSD.replace(r#"source="resources/b.ssv""#, r#"source="../b.ssv""#),
                "line 12: source '../b.ssv' is not a path inside the package",
            ),
            (
                SSD.replace("<ssd:ParameterBinding>", r#"<ssd:ParameterBinding><ssd:ParameterMapping source="m.ssm"/>"#),
                "parameter mappings are not supported",
            ),
        ];
        for (i, (ssd, want)) in cases.iter().enumerate() {
            let dir = scratch(&format!("ssp-bad-{i}"));
            let ssp = package(&dir, probe, ssd);
            let input = dir.join("drive.csv");
            std::fs::write(&input, "time,drive\n0,0\n").unwrap();
            let out = dir.join("out");
            let o = hil(&[
                "simulate",
                "--ssp",
                ssp.to_str().unwrap(),
                "--input",
                input.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ]);
            let err = text(&o.stderr);
            assert_eq!(o.status.code(), Some(1), "{want}: {err}");
            assert!(
                err.contains("system.ssp!SystemStructure.ssd") && err.contains(want),
                "{want}: {err}"
            );
            assert!(!out.exists(), "nothing written for {want}");
        }
        // A system input without a table says how to give one.
        let dir = scratch("ssp-no-drive");
        let ssp = package(&dir, probe, SSD);
        let o = hil(&["simulate", "--ssp", ssp.to_str().unwrap()]);
        assert!(
            text(&o.stderr).contains("system input 'drive' (to a.u) has no signal: give it as a column 'drive' of --input"),
            "{}",
            text(&o.stderr)
        );
    });
}

#[test]
fn implementation_any_runs_an_fmu_without_co_simulation_as_model_exchange() {
    with_probe(Build::Full, |probe| {
        let dir = scratch("ssp-any");
        // The probe with its <CoSimulation> element removed: Model Exchange only.
        let me_only = dir.join("me-only");
        probe_fmu::copy_dir(probe, &me_only);
        let md = me_only.join("modelDescription.xml");
        let xml = std::fs::read_to_string(&md).unwrap();
        let start = xml.find("<CoSimulation").unwrap();
        let end = start + xml[start..].find("/>").unwrap() + 2;
        std::fs::write(&md, format!("{}{}", &xml[..start], &xml[end..])).unwrap();
        let pkg = dir.join("pkg");
        std::fs::create_dir_all(pkg.join("resources")).unwrap();
        zip_dir(&me_only, &pkg.join("resources/probe.fmu"));
        std::fs::write(
            pkg.join("SystemStructure.ssd"),
            r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="any"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription">
  <ssd:System name="any">
    <ssd:Elements>
      <ssd:Component name="p" source="resources/probe.fmu">
        <ssd:Connectors><ssd:Connector name="x" kind="output"/></ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="0.2"/>
</ssd:SystemStructureDescription>
"#,
        )
        .unwrap();
        let ssp = dir.join("any.ssp");
        zip_dir(&pkg, &ssp);
        let out = dir.join("out");
        let o = hil(&[
            "simulate",
            "--ssp",
            ssp.to_str().unwrap(),
            "--step",
            "0.01",
            "--no-plot",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        let run = std::fs::read_to_string(out.join("run.json")).unwrap();
        assert!(run.contains("\"interface\": \"me\""), "{run}");
        // x' = -x from 1 (the probe's defaults; its first reset level 0.5 is not reached).
        let x = column(&out.join("results.csv"), "p.x");
        assert!((x[20] - (-0.2f64).exp()).abs() < 1e-6, "x(0.2) = {}", x[20]);
    });
}

#[test]
fn export_carries_the_tolerance_and_refuses_what_ssp_cannot_describe() {
    with_probe(Build::Full, |probe| {
        let dir = scratch("ssp-export");
        let fmu = dir.join("probe.fmu");
        zip_dir(probe, &fmu);
        let base = format!(
            "stop_time = 0.5\ntolerance = 1e-9\nrecord = [\"p.x\"]\n[fmus.p]\npath = \"{}\"\n\
             interface = \"me\"\n",
            fmu.display()
        );
        let (cfg, ssp) = (dir.join("exp.toml"), dir.join("exp.ssp"));
        std::fs::write(&cfg, &base).unwrap();
        let o = hil(&[
            "export-ssp",
            "--config",
            cfg.to_str().unwrap(),
            ssp.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        let out = dir.join("out");
        let o = hil(&[
            "simulate",
            "--ssp",
            ssp.to_str().unwrap(),
            "--no-plot",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        let run = std::fs::read_to_string(out.join("run.json")).unwrap();
        assert!(run.contains("\"tolerance\": 1e-9"), "{run}");

        // Parameter changes during the run have no place in SSP 1.0: refused, not dropped.
        let with_event = format!("{base}[[events]]\nat = 0.2\nset = {{ \"p.k\" = 2.0 }}\n");
        std::fs::write(&cfg, with_event).unwrap();
        let o = hil(&[
            "export-ssp",
            "--config",
            cfg.to_str().unwrap(),
            ssp.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(1));
        assert!(
            text(&o.stderr).contains("([[events]]), which SSP 1.0 cannot describe"),
            "{}",
            text(&o.stderr)
        );
    });
}

/// The SSP 1.0 namespaces the reader checks roots against.
const SSD_NS: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
const SSV_NS: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";

#[test]
fn a_root_element_outside_its_ssp_namespace_is_refused_naming_both() {
    // A system whose one component binds the parameter set `binding` (after the root `root`).
    let system = |root: &str, binding: &str| {
        format!(
            r#"{root}
  <ssd:System name="s">
    <ssd:Elements>
      <ssd:Component name="a" source="a.fmu" implementation="CoSimulation">
        <ssd:ParameterBindings>{binding}</ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
  </ssd:System>
</ssd:SystemStructureDescription>
"#
        )
    };
    let ssd_root = format!(
        r#"<ssd:SystemStructureDescription version="1.0" name="s" xmlns:ssd="{SSD_NS}" xmlns:ssv="{SSV_NS}">"#
    );
    let file = r#"<ssd:ParameterBinding source="p.ssv"/>"#;
    let inline = r#"<ssd:ParameterBinding><ssd:ParameterValues>
          <ParameterSet version="1.0" name="p"><Parameters/></ParameterSet>
        </ssd:ParameterValues></ssd:ParameterBinding>"#;
    let ssv = |ns: &str| {
        format!(
            r#"<ssv:ParameterSet version="1.0" name="p" xmlns:ssv="{ns}"><ssv:Parameters/></ssv:ParameterSet>"#
        )
    };
    let ssp2 = "http://ssp-standard.org/SSP2/SystemStructureDescription";
    let cases = [
        // No namespace at all, as a hand-written file might have it.
        (
            system(r#"<SystemStructureDescription version="1.0" name="s">"#, "")
                .replace("ssd:", ""),
            ssv(SSV_NS),
            format!(
                "x.ssd line 1: <SystemStructureDescription> is in no namespace, not in SSP 1.0's '{SSD_NS}'"
            ),
        ),
        // Another standard's (or version's) namespace.
        (
            system(&ssd_root.replace(SSD_NS, ssp2), ""),
            ssv(SSV_NS),
            format!(
                "x.ssd line 1: <SystemStructureDescription> is in the namespace '{ssp2}', not in SSP 1.0's '{SSD_NS}'"
            ),
        ),
        // A parameter file that is no parameter-values document.
        (
            system(&ssd_root, file),
            ssv(SSD_NS),
            format!(
                "x.ssd!p.ssv line 1: <ParameterSet> is in the namespace '{SSD_NS}', not in SSP 1.0's '{SSV_NS}'"
            ),
        ),
        // Inline values whose set lacks its prefix.
        (
            system(&ssd_root, inline),
            ssv(SSV_NS),
            format!("x.ssd line 6: <ParameterSet> is in no namespace, not in SSP 1.0's '{SSV_NS}'"),
        ),
    ];
    for (i, (ssd, ssv, want)) in cases.iter().enumerate() {
        let dir = scratch(&format!("ssp-namespace-{i}"));
        std::fs::write(dir.join("a.fmu"), "").unwrap();
        std::fs::write(dir.join("p.ssv"), ssv).unwrap();
        let path = dir.join("x.ssd");
        std::fs::write(&path, ssd).unwrap();
        let o = hil(&["simulate", "--ssp", path.to_str().unwrap()]);
        let err = text(&o.stderr);
        let want = format!("{}/{want}", dir.display());
        assert_eq!(o.status.code(), Some(1), "{want}: {err}");
        assert!(err.contains(&want), "{want}: {err}");
    }
}

/// A stop signal while a package is read: the reading ends with the package's temporary
/// folder removed (the signal's default action would end the process and leave it behind).
#[test]
fn a_stop_signal_while_a_package_is_read_leaves_no_temporary_folder() {
    use std::os::unix::process::ExitStatusExt;
    let dir = scratch("ssp-stopped");
    let tmp = dir.join("tmp");
    std::fs::create_dir_all(&tmp).unwrap();
    // Some 10^6 elements: reading them takes long enough to be interrupted (before the line
    // numbers were counted incrementally, hours).
    let mut ssd = format!(
        r#"<ssd:SystemStructureDescription version="1.0" name="s" xmlns:ssd="{SSD_NS}">
  <ssd:System name="s"><ssd:Elements>
"#
    );
    for _ in 0..900_000 {
        ssd.push_str("<ssd:E/>\n");
    }
    ssd.push_str("</ssd:Elements></ssd:System></ssd:SystemStructureDescription>\n");
    let pkg = dir.join("pkg");
    std::fs::create_dir_all(&pkg).unwrap();
    std::fs::write(pkg.join("SystemStructure.ssd"), ssd).unwrap();
    let ssp = dir.join("big.ssp");
    zip_dir(&pkg, &ssp);
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_hil-runner"))
        .args(["simulate", "--ssp", ssp.to_str().unwrap()])
        .env("TMPDIR", &tmp)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Once the package's folder exists the process is reading it: then the signal.
    let unpacking = || {
        std::fs::read_dir(&tmp)
            .unwrap()
            .any(|e| e.unwrap().file_name().to_string_lossy().starts_with("ssp-"))
    };
    while !unpacking() && child.try_wait().unwrap().is_none() {
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    // SAFETY: kill(2) on the child this test spawned and has not yet waited for.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGINT) }, 0);
    let out = child.wait_with_output().unwrap();
    let err = text(&out.stderr);
    assert_eq!(out.status.signal(), None, "ended by a signal: {err}");
    // Stopped while reading (128 + SIGINT), or refused once read (no component).
    match out.status.code() {
        Some(130) => assert!(err.contains("big.ssp: reading stopped by SIGINT"), "{err}"),
        code => assert!(
            code == Some(1) && err.contains("the system has no FMU component"),
            "{code:?}: {err}"
        ),
    }
    let left: Vec<_> = std::fs::read_dir(&tmp).unwrap().collect();
    assert!(left.is_empty(), "temporary folders left: {left:?}");
}

/// The issue's command: every option that says how a run is executed or reported is refused,
/// all of them named, before anything is loaded or written.
#[test]
fn export_refuses_the_options_a_package_cannot_carry_naming_every_one() {
    let dir = scratch("ssp-export-refused");
    let ssp = dir.join("x.ssp");
    let o = hil(&[
        "export-ssp",
        "--record",
        "plant.psi",
        "--output-interval",
        "0.5",
        "--isolate",
        "--call-timeout",
        "1",
        "--json",
        ssp.to_str().unwrap(),
    ]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("export-ssp cannot carry --json, --call-timeout, --isolate:"),
        "{err}"
    );
    assert!(!ssp.exists());
    for (flag, value) in [("--no-plot", None), ("--out", Some("elsewhere"))] {
        let mut args = vec!["export-ssp", flag];
        args.extend(value);
        args.push(ssp.to_str().unwrap());
        let err = text(&hil(&args).stderr);
        assert!(
            err.contains(&format!("export-ssp cannot carry {flag}: ")),
            "{err}"
        );
    }
}

/// Two probes, a → b, with a String connection, b's rate a parameter, a driven from an input
/// file whose column names the input `a.u`.
fn chain(dir: &Path, fmu: &Path) -> (PathBuf, PathBuf) {
    let cfg = dir.join("chain.toml");
    std::fs::write(
        &cfg,
        format!(
            r#"
scenario = "chain"
stop_time = 1.0
step = 0.01
[fmus.a]
path = "{0}"
[fmus.b]
path = "{0}"
interface = "me"
[[connections]]
from = "a.x"
to = "b.u"
[[connections]]
from = "a.tag_out"
to = "b.tag_in"
[start]
"b.k" = 3.0
"a.label" = "first"
"#,
            fmu.display()
        ),
    )
    .unwrap();
    let input = dir.join("drive.csv");
    std::fs::write(&input, "time,a.u\n0,0\n0.5,0\n0.5,2\n1,2\n").unwrap();
    (cfg, input)
}

#[test]
fn an_export_runs_back_recording_what_it_recorded_at_its_interval() {
    with_probe(Build::Full, |probe| {
        let dir = scratch("ssp-export-record");
        let fmu = dir.join("probe.fmu");
        zip_dir(probe, &fmu);
        let (cfg, input) = chain(&dir, &fmu);
        let given = [
            "--config",
            cfg.to_str().unwrap(),
            "--input",
            input.to_str().unwrap(),
            "--record",
            "b.x,a.crossings,a.ticked,b.tag_out",
            "--output-interval",
            "0.05",
        ];
        let ssp = dir.join("chain.ssp");
        let o = hil(&[&["export-ssp"][..], &given[..], &[ssp.to_str().unwrap()]].concat());
        assert!(o.status.success(), "{}", text(&o.stderr));
        let run = |args: &[&str], out: &Path| {
            let o = hil(&[args, &["--no-plot", "--out", out.to_str().unwrap()]].concat());
            assert!(o.status.success(), "{}", text(&o.stderr));
            std::fs::read_to_string(out.join("results.csv")).unwrap()
        };
        let direct = run(
            &[&["simulate"][..], &given[..]].concat(),
            &dir.join("direct"),
        );
        let back = run(
            &["simulate", "--ssp", ssp.to_str().unwrap()],
            &dir.join("back"),
        );
        // The same columns at the same rows, every value the same.
        assert_eq!(back, direct);
        let header = back.lines().next().unwrap();
        assert_eq!(
            header,
            r#""time","b.x","a.crossings","a.ticked","b.tag_out""#
        );
        // Rows every 0.05 s of 1 s, and b's (Model Exchange) time event at 0.25 s recorded
        // before and after it as FMPy records events: that point's row is one side of it.
        let times: Vec<&str> = back
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap())
            .collect();
        let mut distinct = times.clone();
        distinct.dedup();
        assert_eq!(distinct.len(), 21, "rows every 0.05 s of 1 s: {times:?}");
        assert_eq!(times.len(), 22, "one event row: {times:?}");
        assert_eq!(times[5..7], ["0.25", "0.25"], "{times:?}");

        // The connectors are typed as their variables; the input-file column `a.u` is the
        // system connector `a_u` (SSP tools read a dotted name as a component's connector).
        let unpacked = dir.join("unpacked");
        zip::ZipArchive::new(std::fs::File::open(&ssp).unwrap())
            .unwrap()
            .extract(&unpacked)
            .unwrap();
        let ssd = std::fs::read_to_string(unpacked.join("SystemStructure.ssd")).unwrap();
        for line in [
            r#"<ssd:Connector name="a_u" kind="input"><ssc:Real/></ssd:Connector>"#,
            r#"<ssd:Connector name="crossings" kind="output"><ssc:Integer/></ssd:Connector>"#,
            r#"<ssd:Connector name="ticked" kind="output"><ssc:Boolean/></ssd:Connector>"#,
            r#"<ssd:Connector name="tag_out" kind="output"><ssc:String/></ssd:Connector>"#,
            r#"<ssd:Connector name="tag_in" kind="input"><ssc:String/></ssd:Connector>"#,
            r#"<ssd:Connection startConnector="a_u" endElement="a" endConnector="u"/>"#,
            r#"<ssd:ParameterBinding source="resources/b.ssv"/>"#,
            r#"<ResultColumns><Column name="b.x"/><Column name="a.crossings"/>"#,
            r#"outputInterval="0.05""#,
        ] {
            assert!(ssd.contains(line), "{line}\n{ssd}");
        }
        let b = std::fs::read_to_string(unpacked.join("resources/b.ssv")).unwrap();
        assert!(
            b.contains(r#"<ssv:Parameter name="k"><ssv:Real value="3.0"/></ssv:Parameter>"#),
            "{b}"
        );
        let a = std::fs::read_to_string(unpacked.join("resources/a.ssv")).unwrap();
        assert!(a.contains(r#"<ssv:String value="first"/>"#), "{a}");

        // Options given to the run still win over the package's.
        let o = hil(&[
            "simulate",
            "--ssp",
            ssp.to_str().unwrap(),
            "--record",
            "a.x",
            "--output-interval",
            "0.5",
            "--no-plot",
            "--out",
            dir.join("over").to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        let over = std::fs::read_to_string(dir.join("over/results.csv")).unwrap();
        assert_eq!(over.lines().next(), Some(r#""time","a.x""#));
        assert_eq!(over.lines().count(), 1 + 3);
    });
}

#[test]
fn the_profile_without_system_connectors_runs_back_as_the_standard_one() {
    with_probe(Build::Full, |probe| {
        let dir = scratch("ssp-export-profile");
        let fmu = dir.join("probe.fmu");
        zip_dir(probe, &fmu);
        let (cfg, input) = chain(&dir, &fmu);
        let mut results = Vec::new();
        for profile in ["standard", "no-system-connectors"] {
            let ssp = dir.join(format!("{profile}.ssp"));
            let o = hil(&[
                "export-ssp",
                "--config",
                cfg.to_str().unwrap(),
                "--input",
                input.to_str().unwrap(),
                "--profile",
                profile,
                ssp.to_str().unwrap(),
            ]);
            assert!(o.status.success(), "{}", text(&o.stderr));
            let mut ssd = String::new();
            use std::io::Read as _;
            zip::ZipArchive::new(std::fs::File::open(&ssp).unwrap())
                .unwrap()
                .by_name("SystemStructure.ssd")
                .unwrap()
                .read_to_string(&mut ssd)
                .unwrap();
            // Without system connectors the signal and its target are the annotation's.
            let bare = profile == "no-system-connectors";
            assert_eq!(ssd.contains("startConnector=\"a_u\""), !bare, "{ssd}");
            assert_eq!(
                ssd.contains(r#"<Signal name="a_u"><Target name="a.u"/></Signal>"#),
                bare,
                "{ssd}"
            );
            let out = dir.join(profile);
            let o = hil(&[
                "simulate",
                "--ssp",
                ssp.to_str().unwrap(),
                "--no-plot",
                "--out",
                out.to_str().unwrap(),
            ]);
            assert!(o.status.success(), "{}", text(&o.stderr));
            results.push(std::fs::read_to_string(out.join("results.csv")).unwrap());
        }
        assert_eq!(results[0], results[1]);
        assert!(results[0].lines().next().unwrap().contains("\"a_u\""));
    });
}

/// The paper loop comes back as its mode, with its axes' metrics and figures and its modes
/// for `compare`: identical to the built-in run.
#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn the_exported_paper_loop_comes_back_with_its_mode_axes_motors_and_figures() {
    require_fmus();
    let dir = scratch("ssp-export-paper");
    let ssp = dir.join("paper.ssp");
    let o = hil(&[
        "export-ssp",
        "--stop",
        "2",
        "--set",
        "controller.mode=pd",
        ssp.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let (a, b) = (dir.join("built-in"), dir.join("back"));
    for (args, out) in [
        (vec!["--stop", "2", "--set", "controller.mode=pd"], &a),
        (vec!["--ssp", ssp.to_str().unwrap()], &b),
    ] {
        let o = hil(&[&["simulate", "--out", out.to_str().unwrap()][..], &args[..]].concat());
        assert!(o.status.success(), "{}", text(&o.stderr));
    }
    let (ma, mb) = (json(&a.join("metrics.json")), json(&b.join("metrics.json")));
    assert_eq!(mb["mode"], "pd");
    for key in ["mode", "axes", "motors"] {
        assert_eq!(ma[key], mb[key], "{key}");
    }
    assert!(mb["axes"]["psi"]["iae"].as_f64().unwrap() > 0.0);
    let files = |d: &Path| {
        let mut f: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        f.sort();
        f
    };
    // Every figure of the built-in run, and the recorded variables' (a package's run draws).
    let mut want = files(&a);
    want.extend(["recorded.png".to_string(), "recorded.svg".to_string()]);
    want.sort();
    assert_eq!(files(&b), want);
    assert_eq!(
        std::fs::read_to_string(a.join("results.csv")).unwrap(),
        std::fs::read_to_string(b.join("results.csv")).unwrap()
    );
    // Its modes: compare runs the package's three.
    let c = dir.join("compare");
    let o = hil(&[
        "compare",
        "--ssp",
        ssp.to_str().unwrap(),
        "--stop",
        "1",
        "--no-plot",
        "--out",
        c.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let modes = json(&c.join("compare.json"));
    let labels: Vec<&String> = modes.as_object().unwrap().keys().collect();
    assert_eq!(labels, ["dob", "pd", "pid"]);
}

/// One FMU with no recorded list: the run records every output, and so does the run of its
/// package (before, the package ran back recording only time); a variable named alone is the
/// one FMU's.
#[test]
fn a_one_fmu_export_runs_back_recording_every_output_or_the_names_given_alone() {
    with_probe(Build::Full, |probe| {
        let dir = scratch("ssp-export-alone");
        let fmu = dir.join("probe.fmu");
        zip_dir(probe, &fmu);
        let cfg = dir.join("alone.toml");
        std::fs::write(
            &cfg,
            format!(
                "stop_time = 0.5\nstep = 0.01\n[fmus.p]\npath = \"{}\"\n",
                fmu.display()
            ),
        )
        .unwrap();
        for record in [None, Some("x,crossings")] {
            let mut given = vec!["--config", cfg.to_str().unwrap()];
            if let Some(r) = record {
                given.extend(["--record", r]);
            }
            let ssp = dir.join("alone.ssp");
            let o = hil(&[&["export-ssp"][..], &given[..], &[ssp.to_str().unwrap()]].concat());
            assert!(o.status.success(), "{}", text(&o.stderr));
            let run = |args: &[&str], out: &str| {
                let out = dir.join(out);
                let o = hil(&[args, &["--no-plot", "--out", out.to_str().unwrap()]].concat());
                assert!(o.status.success(), "{}", text(&o.stderr));
                std::fs::read_to_string(out.join("results.csv")).unwrap()
            };
            let direct = run(&[&["simulate"][..], &given[..]].concat(), "direct");
            let back = run(&["simulate", "--ssp", ssp.to_str().unwrap()], "back");
            assert_eq!(back, direct, "{record:?}");
            let header = back.lines().next().unwrap();
            match record {
                None => assert!(
                    header.contains(r#""p.x","p.crossings","p.ticked""#),
                    "{header}"
                ),
                Some(_) => assert_eq!(header, r#""time","p.x","p.crossings""#),
            }
        }
    });
}
