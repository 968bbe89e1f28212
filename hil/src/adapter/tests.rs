//! The adapter on the emulated card with a kinematic plant behind it (ψ̇ = u1, φ̇ = u2 in
//! rad/s per MU, from `testing::fake_plant`), so every expected value is hand-derived.

use super::*;
use crate::device::{EmulatedBackend, LatencyClock};
use crate::world::PlantWorld;
use cosim::testing::{fake_controller, fake_plant};
use experiment::ce150;
use experiment::config::{FmuEntry, InterfaceKind};
use experiment::{RunOptions, UnitLoader};
use realtime::ClockKind;
use realtime::{OverrunPolicy, VirtualClock};
use std::path::Path;
use std::time::Duration;

type Emulated = Mf624Plant<EmulatedBackend<PlantWorld>>;

const H: f64 = 1e-3;
const DEG_PSI: f64 = 0.167;
const DEG_PHI: f64 = 0.176;

fn adapter(
    faults: &[&str],
    cfg: &HilConfig,
    policy: OverrunPolicy,
    dir: Option<&Path>,
) -> (Emulated, SharedReport) {
    let clock = VirtualClock::new(0);
    let world =
        PlantWorld::new(Box::new(fake_plant("plant")), cfg.wiring.clone(), &[], 0.0).unwrap();
    let faults = faults.iter().map(|f| f.parse().unwrap()).collect();
    let bus = EmulatedBackend::new(world, faults, LatencyClock::Virtual(clock.clone()));
    let pacer = Pacer::new(ClockKind::Virtual, H, policy, clock, Duration::ZERO, 10_000).unwrap();
    let report = SharedReport::default();
    let p = Mf624Plant::new(
        "plant",
        bus,
        pacer,
        cfg,
        dir.map(|d| d.join("card_final.json")),
        report.clone(),
    )
    .unwrap();
    (p, report)
}

fn start(p: &mut Emulated) {
    p.setup_experiment(0.0, None, None).unwrap();
    p.enter_initialization().unwrap();
    p.exit_initialization().unwrap();
}

/// Steps with constant commands; returns the number of completed steps and the error.
fn drive(p: &mut Emulated, u: [f64; 2], steps: usize) -> (usize, Option<FmuError>) {
    for i in 0..steps {
        p.set_real(&[vr_of("u1"), vr_of("u2")], &u).unwrap();
        if let Err(e) = p.do_step(i as f64 * H, H) {
            return (i, Some(e));
        }
    }
    (steps, None)
}

fn get(p: &mut Emulated, r: u32) -> f64 {
    let mut v = [0.0];
    p.get_real(&[r], &mut v).unwrap();
    v[0]
}

/// After a stop: both motor outputs and every data register at 0 V, DACEN clear.
fn assert_safe(p: &Emulated) {
    let card = p.device().bus().card();
    for ch in 0..8 {
        assert_eq!(card.dac_output_volts(ch), 0.0, "DAC {ch} output");
        assert_eq!(card.dac_data_register(ch), Some(0x2000), "DA{ch} register");
    }
    assert!(!p.device().is_active());
}

#[test]
fn angles_are_quantized_encoder_counts_and_rates_are_filtered_differences() {
    let (mut p, _) = adapter(&[], &HilConfig::default(), OverrunPolicy::Count, None);
    start(&mut p);
    assert!(
        (get(&mut p, vr_of("psi")) - (-45f64).to_radians()).abs() < 1e-12,
        "count 0 is the lower stop"
    );
    assert_eq!(drive(&mut p, [0.2, -0.5], 500).0, 500);
    // 0.5 s at 0.2 rad/s: ψ rose 0.1 rad = 5.7296° → 34 counts; φ fell 0.25 rad = 14.324° → −81.
    let psi = (-45.0 + 34.0 * DEG_PSI).to_radians();
    let phi = (-81.0 * DEG_PHI).to_radians();
    assert!((get(&mut p, vr_of("psi")) - psi).abs() < 1e-12);
    assert!((get(&mut p, vr_of("phi")) - phi).abs() < 1e-12);
    // One count every 14.6 ms (ψ) or 6.1 ms (φ); the 20 ms filter leaves a ripple of about
    // a count per filter time constant around the true rate.
    assert!(
        (get(&mut p, vr_of("psi_dot")) - 0.2).abs() < 0.1,
        "{}",
        get(&mut p, vr_of("psi_dot"))
    );
    assert!(
        (get(&mut p, vr_of("phi_dot")) + 0.5).abs() < 0.15,
        "{}",
        get(&mut p, vr_of("phi_dot"))
    );
    p.terminate().unwrap();
    assert_safe(&p);
}

#[test]
fn both_motor_outputs_change_in_the_same_register_access() {
    let (mut p, _) = adapter(&[], &HilConfig::default(), OverrunPolicy::Count, None);
    start(&mut p);
    p.device_mut().bus_mut().card_mut().set_recording(true);
    drive(&mut p, [0.3, -0.4], 1);
    let history = p.device().bus().card().dac_history().to_vec();
    assert_eq!(history.len(), 2, "{history:?}");
    assert_eq!(
        history[0].access, history[1].access,
        "LDAC released both at once: {history:?}"
    );
    // 3 V → code round(16384 · 13 / 20) = 10650; −4 V → 4915.2 → 4915; 1 LSB = 20/16384 V.
    let lsb = 20.0 / 16384.0;
    assert_eq!(history[0].volts, 10650.0 * lsb - 10.0);
    assert_eq!(history[1].volts, 4915.0 * lsb - 10.0);
}

#[test]
fn injected_faults_stop_the_loop_with_the_card_safe() {
    let cases: [(&str, &str); 3] = [
        ("encoder-jump@0.1", "jumped 1000 counts"),
        ("dac-dead@0.1", "DAC read-back of u1"),
        ("adc-timeout@0.1", "did not finish"),
    ];
    for (fault, message) in cases {
        let dir = tempfile::tempdir().unwrap();
        let (mut p, report) = adapter(
            &[fault],
            &HilConfig::default(),
            OverrunPolicy::Count,
            Some(dir.path()),
        );
        start(&mut p);
        let (done, err) = drive(&mut p, [0.2, 0.1], 1000);
        let err = err.unwrap_or_else(|| panic!("{fault} was not caught"));
        assert!(err.to_string().contains(message), "{fault}: {err}");
        assert_eq!(done, 100, "{fault}: the step from t = 0.1 s fails");
        assert_safe(&p);
        let r = lock(&report).clone();
        assert_eq!(r.stop.as_ref().map(StopReason::exit_code), Some(2));
        assert_eq!(r.last_sample_time, Some(0.1));
        let snap = r.snapshot.unwrap();
        assert!(
            !snap.dacen
                && snap
                    .dac
                    .iter()
                    .all(|d| d.code == 0x2000 && d.output_volts == Some(0.0))
        );
        let doc: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join("card_final.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(doc["card"]["dacen"], false, "{fault}: {doc}");
        assert_eq!(doc["card"]["dac"][0]["volts"], 0.0);
        assert_eq!(doc["last_sample_time_s"], 0.1);
        assert!(
            doc["stop_reason"].as_str().unwrap().contains(message),
            "{doc}"
        );
        // A stopped adapter refuses further steps instead of touching the card again.
        assert!(p.do_step(0.1, H).is_err());
    }
}

#[test]
fn the_jump_limit_grows_with_a_late_period_only() {
    assert_eq!(jump_limit(50, 1e-3, 1e-3), 50);
    assert_eq!(
        jump_limit(50, 0.5e-3, 1e-3),
        50,
        "an early wake-up does not tighten it"
    );
    // A 100 ms host stall at 1 kHz: 100 periods' worth.
    assert_eq!(jump_limit(50, 0.1, 1e-3), 5000);
    assert_eq!(jump_limit(50, 1.5e-3, 1e-3), 75);
    assert_eq!(jump_limit(50, f64::NAN, 1e-3), 50);
}

#[test]
fn a_stuck_encoder_under_full_thrust_is_a_stall() {
    // u1 = 1 MU = 10 V: ψ would rise at 1 rad/s, but the counter is frozen from t = 0.
    let (mut p, _) = adapter(
        &["encoder-stuck@0"],
        &HilConfig::default(),
        OverrunPolicy::Count,
        None,
    );
    start(&mut p);
    let (done, err) = drive(&mut p, [1.0, 0.0], 2000);
    let err = err.expect("stall detected").to_string();
    assert!(err.contains("psi encoder shows no motion"), "{err}");
    assert!(
        (990..=1001).contains(&done),
        "after the 1 s stall time: {done}"
    );
    assert_safe(&p);
    // The same thrust with a healthy encoder moves the axis: no stop within 1.2 s.
    let (mut p, _) = adapter(&[], &HilConfig::default(), OverrunPolicy::Count, None);
    start(&mut p);
    assert!(drive(&mut p, [1.0, 0.0], 1200).1.is_none());
}

#[test]
fn leaving_the_envelope_stops_the_loop() {
    let mut cfg = HilConfig::default();
    cfg.wiring.psi.max_deg = -40.0;
    let (mut p, report) = adapter(&[], &cfg, OverrunPolicy::Count, None);
    start(&mut p);
    let (done, err) = drive(&mut p, [0.2, 0.0], 2000);
    assert!(err.unwrap().to_string().contains("left the safe envelope"));
    // −40° is 29.94 counts above the stop, so count 30 is the first outside. The counter
    // reaches it at 29.5 counts = 4.93° = 0.08598 rad, after 0.430 s at 0.2 rad/s.
    assert!((428..=431).contains(&done), "{done}");
    assert_safe(&p);
    assert!(matches!(lock(&report).stop, Some(StopReason::Safety(_))));
}

#[test]
fn register_delays_trip_the_overrun_policy() {
    // ~12 register accesses per period at 300 µs each take longer than the 1 ms period.
    let (mut p, report) = adapter(
        &["delay@0.05:300"],
        &HilConfig::default(),
        OverrunPolicy::StopAfter(3),
        None,
    );
    start(&mut p);
    let (done, err) = drive(&mut p, [0.2, 0.0], 1000);
    assert!(
        err.unwrap()
            .to_string()
            .contains("3 consecutive missed deadlines")
    );
    assert!((52..=54).contains(&done), "{done}");
    assert_safe(&p);
    let r = lock(&report).clone();
    assert!(matches!(r.stop, Some(StopReason::Overrun(_))));
    assert_eq!(r.timing.unwrap().missed_deadlines, 3);
}

#[test]
fn dropping_a_running_adapter_shuts_the_card_down() {
    let dir = tempfile::tempdir().unwrap();
    let (mut p, report) = adapter(
        &[],
        &HilConfig::default(),
        OverrunPolicy::Count,
        Some(dir.path()),
    );
    start(&mut p);
    drive(&mut p, [0.5, 0.5], 10);
    assert_eq!(p.device().bus().card().dac_output_volts(0), 5.0);
    drop(p);
    assert!(matches!(lock(&report).stop, Some(StopReason::Aborted(_))));
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("card_final.json")).unwrap())
            .unwrap();
    assert_eq!(doc["card"]["dacen"], false);
    assert!(
        doc["card"]["dac"]
            .as_array()
            .unwrap()
            .iter()
            .all(|d| d["output_volts"] == 0.0)
    );
}

#[test]
fn outputs_cannot_be_set_and_unknown_references_are_named() {
    let (mut p, _) = adapter(&[], &HilConfig::default(), OverrunPolicy::Count, None);
    let e = p.set_real(&[vr_of("psi")], &[0.0]).unwrap_err();
    assert!(e.to_string().contains("'psi' is an output"), "{e}");
    let e = p.set_real(&[vr_of("u1")], &[f64::NAN]).unwrap_err();
    assert!(e.to_string().contains("'u1' = NaN"), "{e}");
    assert!(
        p.get_real(&[99], &mut [0.0])
            .unwrap_err()
            .to_string()
            .contains("99")
    );
    assert!(p.set_integer(&[3], &[1]).is_err());
}

/// Loads the fake controller and the adapter over the fake plant.
struct Loader {
    report: SharedReport,
    dir: std::path::PathBuf,
}

impl UnitLoader for Loader {
    fn load(&mut self, instance: &str, _: &FmuEntry) -> anyhow::Result<Box<dyn CoSimUnit>> {
        if instance == "controller" {
            return Ok(Box::new(fake_controller(instance)));
        }
        let clock = VirtualClock::new(0);
        let cfg = HilConfig::default();
        let world = PlantWorld::new(Box::new(fake_plant("p")), cfg.wiring.clone(), &[], 0.0)
            .map_err(anyhow::Error::msg)?;
        let bus = EmulatedBackend::new(world, vec![], LatencyClock::Virtual(clock.clone()));
        let pacer = Pacer::new(
            ClockKind::Virtual,
            H,
            OverrunPolicy::Count,
            clock,
            Duration::ZERO,
            5000,
        )
        .map_err(anyhow::Error::msg)?;
        let p = Mf624Plant::new(
            instance,
            bus,
            pacer,
            &cfg,
            Some(self.dir.join("card_final.json")),
            self.report.clone(),
        );
        Ok(Box::new(p.map_err(anyhow::Error::msg)?))
    }
}

#[test]
fn the_master_runs_the_controller_against_the_adapter_unchanged() {
    let dir = tempfile::tempdir().unwrap();
    let mut cfg = ce150::paper_config(
        Path::new("plant.fmu"),
        Path::new("controller.fmu"),
        InterfaceKind::Cs,
    );
    cfg.stop_time = Some(4.0);
    for s in &mut cfg.signals {
        if s.name.ends_with("_ref") {
            s.times = vec![0.0, 2.0];
            s.unit = None; // the values below are in rad
            s.values = if s.name == "psi_ref" {
                vec![-0.5, 0.0]
            } else {
                vec![0.4, -0.2]
            };
        }
    }
    let report = SharedReport::default();
    let mut loader = Loader {
        report: report.clone(),
        dir: dir.path().to_path_buf(),
    };
    let opts = RunOptions {
        out_dir: Some(dir.path().to_path_buf()),
        flush_each_row: true,
        ..Default::default()
    };
    let out = metrics::run(&cfg, &mut loader, &opts, &mut []).unwrap();
    assert!(out.metrics.error.is_none(), "{:?}", out.metrics.error);
    // u = 2 (ref − y) on ψ̇ = u: after 2 s the error is e0·e^{−4} plus at most the
    // quantization the controller sees (a count, 0.167° = 2.9 mrad).
    let psi = out.trace.column("plant.psi").unwrap();
    let phi = out.trace.column("plant.phi").unwrap();
    assert_eq!(psi.len(), 4001);
    let decay = (-4.0f64).exp();
    assert!(
        (psi[4000] - 0.0).abs() <= 0.5 * decay + DEG_PSI.to_radians(),
        "{}",
        psi[4000]
    );
    assert!(
        (phi[4000] + 0.2).abs() <= 0.6 * decay + DEG_PHI.to_radians(),
        "{}",
        phi[4000]
    );
    // Every sample is a whole number of counts from the zero.
    for &y in psi {
        let counts = (y.to_degrees() + 45.0) / DEG_PSI;
        assert!(
            (counts - counts.round()).abs() < 1e-6,
            "{y} is not on the count grid"
        );
    }
    let r = lock(&report).clone();
    assert_eq!(r.stop, Some(StopReason::Completed));
    assert_eq!((r.periods, r.timing.unwrap().cycles), (4000, 4001));
    assert_eq!(r.last_sample_time, Some(4.0));
    let csv = std::fs::read_to_string(dir.path().join("results.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 4001);
    assert!(!r.snapshot.unwrap().dacen);
}

#[test]
fn the_adapter_declares_the_plants_own_variables() {
    // Read off the plant's XML as text: each variable's valueReference, by name.
    let xml = include_str!("../../../modelDescription/CE150Plant.xml");
    let vr_in_xml = |name: &str| -> u32 {
        let at = xml
            .find(&format!("name=\"{name}\" valueReference=\""))
            .unwrap_or_else(|| panic!("{name} not in the XML"));
        let rest = &xml[at + name.len() + 24..];
        rest[..rest.find('"').unwrap()].parse().unwrap()
    };
    let info = model_info("emulated card");
    let names: Vec<&str> = info.variables.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "u1", "u2", "d_psi", "d_phi", "psi", "psi_dot", "phi", "phi_dot"
        ]
    );
    for v in &info.variables {
        assert_eq!(v.vr, vr_in_xml(&v.name), "{}", v.name);
        assert_eq!(v.ty, VarType::Real, "{}", v.name);
    }
    assert_eq!(info.variable("psi").unwrap().unit.as_deref(), Some("rad"));
    assert_eq!(
        info.variable("psi").unwrap().display_unit.as_deref(),
        Some("deg")
    );
}
