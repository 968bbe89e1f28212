//! Co-simulation accuracy: step-size independence and agreement with model exchange.

use ce150_physics::{N_EVENT_INDICATORS, N_STATES, Params, Plant, idx};
use hybrid_ode::{DormandPrince45, EventOutcome, HybridSystem};

const COMM: f64 = 0.01;
const STEPS: usize = 3000; // 30 s

/// Inputs of the reference sequence: u1 0 → 0.5 → 0.62 → 0.55, u2 0 → 0.2 → −0.1 → 0.15,
/// switching every 7.5 s.
fn inputs_at(k: usize) -> (f64, f64) {
    match k * 4 / STEPS {
        0 => (0.0, 0.0),
        1 => (0.5, 0.2),
        2 => (0.62, -0.1),
        _ => (0.55, 0.15),
    }
}

/// (ψ, φ) after every communication step of the CS `step`.
fn cs_trajectory(solver_step: f64) -> (Vec<[f64; 2]>, u64) {
    let mut plant = Plant::new(Params {
        solver_step,
        ..Params::default()
    });
    let mut out = Vec::with_capacity(STEPS);
    for k in 0..STEPS {
        (plant.inputs.u1, plant.inputs.u2) = inputs_at(k);
        plant.step(k as f64 * COMM, COMM).unwrap();
        out.push([plant.x[idx::PSI], plant.x[idx::PHI]]);
    }
    (out, plant.event_count())
}

fn max_diff_deg(a: &[[f64; 2]], b: &[[f64; 2]]) -> [f64; 2] {
    let mut m = [0.0_f64; 2];
    for (p, q) in a.iter().zip(b) {
        for (mi, (pi, qi)) in m.iter_mut().zip(p.iter().zip(q)) {
            *mi = mi.max((pi - qi).abs().to_degrees());
        }
    }
    m
}

#[test]
fn halving_the_solver_step_changes_angles_by_less_than_1e_4_deg() {
    let h = Params::default().solver_step;
    let (coarse, events) = cs_trajectory(h);
    let (fine, _) = cs_trajectory(h / 2.0);
    let [dpsi, dphi] = max_diff_deg(&coarse, &fine);
    println!("h = {h}: max |Δψ| = {dpsi:.2e}°, max |Δφ| = {dphi:.2e}°, {events} events");
    assert!(dpsi < 1e-4 && dphi < 1e-4, "Δψ = {dpsi}°, Δφ = {dphi}°");
    // The runs must really differ (RK4 truncation, ~1e-10° here, far above rounding): equal
    // trajectories would mean `solver_step` is ignored.
    assert!(dpsi > 1e-12 && dphi > 1e-12, "Δψ = {dpsi}°, Δφ = {dphi}°");
    // The sequence exercises lift-off, the azimuth stop and stick/slip.
    assert!(events >= 4, "only {events} events");
    let psi_max = coarse.iter().map(|s| s[0]).fold(f64::MIN, f64::max);
    let phi_min = coarse.iter().map(|s| s[1]).fold(f64::MAX, f64::min);
    assert!(psi_max > 0.0, "no lift-off to level flight");
    assert_eq!(phi_min, (-130f64).to_radians(), "azimuth stop not reached");
}

/// The plant driven as a model-exchange FMU would be: the master owns the state vector and
/// calls derivatives, indicators and event iteration.
struct ModelExchange<'a> {
    plant: &'a mut Plant,
}

impl ModelExchange<'_> {
    fn load(&mut self, x: &[f64]) {
        self.plant.x.copy_from_slice(x);
    }
}

impl HybridSystem for ModelExchange<'_> {
    type Error = String;
    fn n_states(&self) -> usize {
        N_STATES
    }
    fn n_indicators(&self) -> usize {
        N_EVENT_INDICATORS
    }
    fn derivatives(&mut self, _: f64, x: &[f64], dx: &mut [f64]) -> Result<(), String> {
        self.load(x);
        let mut d = [0.0; N_STATES];
        self.plant.derivatives(&mut d);
        dx.copy_from_slice(&d);
        Ok(())
    }
    fn indicators(&mut self, _: f64, x: &[f64], z: &mut [f64]) -> Result<(), String> {
        self.load(x);
        let mut zz = [0.0; N_EVENT_INDICATORS];
        self.plant.event_indicators(&mut zz);
        z.copy_from_slice(&zz);
        Ok(())
    }
    fn handle_event(&mut self, _: f64, x: &mut [f64]) -> Result<EventOutcome, String> {
        self.load(x);
        let states_changed = self.plant.update_modes();
        x.copy_from_slice(&self.plant.x);
        Ok(EventOutcome {
            states_changed,
            ..EventOutcome::default()
        })
    }
}

#[test]
fn model_exchange_with_dopri_agrees_with_cs_step() {
    let (cs, _) = cs_trajectory(Params::default().solver_step);
    let mut plant = Plant::new(Params::default());
    let mut x = plant.x;
    let mut solver = DormandPrince45::new(1e-10, 1e-12);
    let mut max = [0.0_f64; 2];
    for (k, cs_k) in cs.iter().enumerate() {
        let inputs = inputs_at(k);
        if inputs != (plant.inputs.u1, plant.inputs.u2) {
            // Input step: event iteration at the communication point, restart the step size.
            (plant.inputs.u1, plant.inputs.u2) = inputs;
            plant.x = x;
            plant.update_modes();
            x = plant.x;
            solver.reset_step_size();
        }
        let t = k as f64 * COMM;
        let mut me = ModelExchange { plant: &mut plant };
        solver.integrate(&mut me, t, t + COMM, &mut x).unwrap();
        for (m, (xi, ci)) in max
            .iter_mut()
            .zip([x[idx::PSI], x[idx::PHI]].iter().zip(cs_k))
        {
            *m = m.max((xi - ci).abs().to_degrees());
        }
    }
    let stats = solver.stats();
    println!(
        "ME vs CS: max |Δψ| = {:.2e}°, max |Δφ| = {:.2e}°, {stats:?}",
        max[0], max[1]
    );
    // Both sides are far more accurate than 1e-3°: the CS step's RK4 error at 1 ms is ~1.6e-10°
    // (params.rs) and DOPRI runs at rtol 1e-10; measured 1.8e-10°, so 1e-9° leaves a 5x margin.
    assert!(
        max[0] <= 1e-9 && max[1] <= 1e-9,
        "Δψ = {}°, Δφ = {}°",
        max[0],
        max[1]
    );
    assert!(stats.state_events >= 4);
}
