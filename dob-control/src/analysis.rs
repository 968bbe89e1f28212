//! Linearised loop analysis of one axis: open-loop frequency response, phase and gain
//! margins, closed-loop spectral radius.
//!
//! The controller side is the production axis code itself, made linear by substituting a
//! unit propeller (its inverse cancels the plant's linearised propeller slope), infinite
//! actuator limits and rate limit, no stop or rest hold and no prefilter (the reference does not enter the loop).
//! It is probed state by state to get its exact discrete state-space. The plant side is
//!   a q̈ = τ − B q̇ − κ q,   τ = u / (T s + 1)²   (T = motor time constant)
//! discretised with ZOH, with `delay_samples` extra periods of computation delay. The loop
//! is broken at the plant input: L(z) = −K(z) z^{−d} P(z) with τ_c = K(z) q.

use crate::actuator::Propeller;
use crate::controller::{AXIS_LEN, Axis};
use crate::params::{AxisParams, Mode};
use crate::zoh::discretize;
use nalgebra::{Complex, DMatrix, DVector};

/// Linearised plant of one axis around an operating point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopPlant {
    /// Inertia a [kg·m²].
    pub inertia: f64,
    /// Viscous friction B [N·m·s/rad].
    pub damping: f64,
    /// Position stiffness κ [N·m/rad] (elevation gravity: −τ_g sin ψ0).
    pub stiffness: f64,
    /// Slope of the model torque the controller compensates, d τ_known/dq [N·m/rad].
    pub known_stiffness: f64,
    /// Motor time constant T of 1/(T s + 1)² \[s\]; 0 = no lag.
    pub motor_t: f64,
    /// Whole periods of delay between sampling and actuation.
    pub delay_samples: usize,
}

impl LoopPlant {
    /// Elevation at level flight (gravity stiffness 0), Table II values, T1 = 0.1 s,
    /// one-sample delay.
    pub fn elevation() -> Self {
        Self {
            inertia: 0.005435,
            damping: 0.016,
            stiffness: 0.0,
            known_stiffness: 0.0,
            motor_t: 0.1,
            delay_samples: 1,
        }
    }

    /// Azimuth, Table II values, T2 = 0.25 s, one-sample delay.
    pub fn azimuth() -> Self {
        Self {
            inertia: 0.002,
            damping: 0.006,
            stiffness: 0.0,
            known_stiffness: 0.0,
            motor_t: 0.25,
            delay_samples: 1,
        }
    }
}

/// Stability margins of a loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margins {
    /// Smallest phase margin over all gain crossovers \[deg\].
    pub phase_margin_deg: f64,
    /// Gain crossover of that margin [rad/s].
    pub crossover_rad_s: f64,
    /// Smallest gain margin over all phase crossovers \[dB\] (+∞ when none).
    pub gain_margin_db: f64,
    /// Largest |eigenvalue| of the closed-loop matrix (< 1: stable).
    pub spectral_radius: f64,
}

/// Discrete state-space (A, B, C, D) of a SISO block.
struct Ss {
    a: DMatrix<f64>,
    b: DVector<f64>,
    c: DVector<f64>,
    d: f64,
}

impl Ss {
    fn response(&self, z: Complex<f64>) -> Complex<f64> {
        let n = self.a.nrows();
        if n == 0 {
            return Complex::new(self.d, 0.0);
        }
        let m = DMatrix::<Complex<f64>>::from_fn(n, n, |i, j| {
            let diag = if i == j { z } else { Complex::new(0.0, 0.0) };
            diag - Complex::new(self.a[(i, j)], 0.0)
        });
        let rhs = DVector::<Complex<f64>>::from_fn(n, |i, _| Complex::new(self.b[i], 0.0));
        let x = m
            .lu()
            .solve(&rhs)
            .unwrap_or_else(|| DVector::from_element(n, Complex::new(f64::INFINITY, 0.0)));
        x.iter()
            .zip(self.c.iter())
            .map(|(xi, ci)| xi * *ci)
            .sum::<Complex<f64>>()
            + self.d
    }
}

/// The axis controller from measured q to torque demand, linear.
struct LinearController {
    axis: Axis,
    mode: Mode,
    ts: f64,
    known_stiffness: f64,
    /// Indices of the axis state vector that are dynamic in this configuration.
    active: Vec<usize>,
}

impl LinearController {
    fn new(p: &AxisParams, mode: Mode, ts: f64, known_stiffness: f64) -> Self {
        let lin = AxisParams {
            w_ref: 0.0,
            stop_band: 0.0,
            c_ff: 0.0,
            t_rest: 0.0,
            du_max: 0.0,
            db: 0.0,
            ..*p
        };
        let mut axis = Axis::new(
            lin,
            Propeller::side(0.0, 1.0),
            f64::NEG_INFINITY,
            f64::INFINITY,
            ts,
        );
        axis.initialize(0.0);
        // q_prev, velocity filter, observer; motor model only with a lag; PID integral only in PID.
        let mut active = vec![0, 4, 5, 6];
        if p.t_motor > 0.0 {
            active.extend([7, 8]);
        }
        if mode == Mode::Pid {
            active.push(9);
        }
        if p.t_u > 0.0 && mode == Mode::Dob {
            active.push(13);
        }
        if p.t_motor > 0.0 && p.tc > 0.0 && mode != Mode::Pid {
            active.extend([14, 15]);
        }
        Self {
            axis,
            mode,
            ts,
            known_stiffness,
            active,
        }
    }

    fn dim(&self) -> usize {
        self.active.len()
    }

    /// One step from reduced state `x` and input q: (next state, torque demand).
    fn step(&mut self, x: &[f64], q: f64) -> (Vec<f64>, f64) {
        let mut full = vec![0.0; AXIS_LEN];
        for (xi, &i) in x.iter().zip(&self.active) {
            full[i] = *xi;
        }
        self.axis.read_state(&full);
        let out = self
            .axis
            .sample(self.mode, self.ts, q, 0.0, self.known_stiffness * q, 0.0);
        let mut after = Vec::with_capacity(AXIS_LEN);
        self.axis.write_state(&mut after);
        (self.active.iter().map(|&i| after[i]).collect(), out.tau)
    }

    /// Probe the exact discrete state-space.
    fn state_space(&mut self) -> Ss {
        let n = self.dim();
        let mut ss = Ss {
            a: DMatrix::zeros(n, n),
            b: DVector::zeros(n),
            c: DVector::zeros(n),
            d: 0.0,
        };
        for j in 0..n {
            let mut e = vec![0.0; n];
            e[j] = 1.0;
            let (next, tau) = self.step(&e, 0.0);
            ss.a.column_mut(j).copy_from_slice(&next);
            ss.c[j] = tau;
        }
        let (next, tau) = self.step(&vec![0.0; n], 1.0);
        ss.b.copy_from_slice(&next);
        ss.d = tau;
        ss
    }
}

/// ZOH-discretised plant from torque command to q, including the delay as extra states.
fn plant_state_space(pl: &LoopPlant, ts: f64) -> Ss {
    let a = pl.inertia;
    let (ac, bc) = if pl.motor_t > 0.0 {
        let t = pl.motor_t;
        (
            DMatrix::from_row_slice(
                4,
                4,
                &[
                    0.0,
                    1.0,
                    0.0,
                    0.0,
                    -pl.stiffness / a,
                    -pl.damping / a,
                    1.0 / a,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    1.0,
                    0.0,
                    0.0,
                    -1.0 / (t * t),
                    -2.0 / t,
                ],
            ),
            DMatrix::from_row_slice(4, 1, &[0.0, 0.0, 0.0, 1.0 / (t * t)]),
        )
    } else {
        (
            DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -pl.stiffness / a, -pl.damping / a]),
            DMatrix::from_row_slice(2, 1, &[0.0, 1.0 / a]),
        )
    };
    let (phi, gam) = discretize(&ac, &bc, ts);
    let np = phi.nrows();
    let nd = pl.delay_samples;
    let n = np + nd;
    // States: plant, then the delay line (d_1 newest … d_nd oldest feeds the plant).
    let mut ad = DMatrix::zeros(n, n);
    let mut bd = DVector::zeros(n);
    ad.view_mut((0, 0), (np, np)).copy_from(&phi);
    if nd == 0 {
        bd.rows_mut(0, np).copy_from(&gam.column(0));
    } else {
        for i in 0..np {
            ad[(i, np + nd - 1)] = gam[(i, 0)];
        }
        bd[np] = 1.0;
        for k in 1..nd {
            ad[(np + k, np + k - 1)] = 1.0;
        }
    }
    let mut c = DVector::zeros(n);
    c[0] = 1.0;
    Ss {
        a: ad,
        b: bd,
        c,
        d: 0.0,
    }
}

/// Open-loop response L(e^{jωTs}) at `w` [rad/s] (negative feedback convention).
pub fn loop_response(
    p: &AxisParams,
    mode: Mode,
    ts: f64,
    plant: &LoopPlant,
    w: f64,
) -> Complex<f64> {
    let k = LinearController::new(p, mode, ts, plant.known_stiffness).state_space();
    let g = plant_state_space(plant, ts);
    open_loop(&k, &g, ts, w)
}

fn open_loop(k: &Ss, g: &Ss, ts: f64, w: f64) -> Complex<f64> {
    let z = Complex::from_polar(1.0, w * ts);
    -(k.response(z) * g.response(z))
}

/// Closed-loop spectral radius of controller `k` and plant `g` in negative feedback.
fn spectral_radius(k: &Ss, g: &Ss) -> f64 {
    // u = τ_c = Ck xk + Dk q, q = Cg xg (no feedthrough): xg⁺ = Ag xg + Bg u, xk⁺ = Ak xk + Bk q.
    let (nk, ng) = (k.a.nrows(), g.a.nrows());
    let mut a = DMatrix::zeros(nk + ng, nk + ng);
    a.view_mut((0, 0), (ng, ng))
        .copy_from(&(&g.a + &g.b * (k.d * g.c.transpose())));
    a.view_mut((0, ng), (ng, nk))
        .copy_from(&(&g.b * k.c.transpose()));
    a.view_mut((ng, 0), (nk, ng))
        .copy_from(&(&k.b * g.c.transpose()));
    a.view_mut((ng, ng), (nk, nk)).copy_from(&k.a);
    a.complex_eigenvalues()
        .iter()
        .map(|l| l.norm())
        .fold(0.0, f64::max)
}

/// Phase and gain margins and closed-loop stability of one axis' linearised loop.
pub fn loop_margins(p: &AxisParams, mode: Mode, ts: f64, plant: &LoopPlant) -> Margins {
    let k = LinearController::new(p, mode, ts, plant.known_stiffness).state_space();
    let g = plant_state_space(plant, ts);
    let l = |w: f64| open_loop(&k, &g, ts, w);
    let (w_lo, w_hi) = (1e-3, 0.999 * std::f64::consts::PI / ts);
    let n = 6000;
    let grid: Vec<f64> = (0..=n)
        .map(|i| w_lo * (w_hi / w_lo).powf(i as f64 / n as f64))
        .collect();
    let bisect = |f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64| {
        for _ in 0..60 {
            let m = (a * b).sqrt();
            if (f(a) > 0.0) == (f(m) > 0.0) {
                a = m
            } else {
                b = m
            }
        }
        (a * b).sqrt()
    };
    let gain = |w: f64| l(w).norm().ln();
    let imag = |w: f64| l(w).im;
    let mut pm = f64::INFINITY;
    let mut wc = f64::NAN;
    let mut gm = f64::INFINITY;
    for pair in grid.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        if (gain(a) > 0.0) != (gain(b) > 0.0) {
            let w = bisect(&gain, a, b);
            let margin = 180.0 + l(w).arg().to_degrees();
            let margin = if margin > 180.0 {
                margin - 360.0
            } else {
                margin
            };
            if margin < pm {
                pm = margin;
                wc = w;
            }
        }
        if (imag(a) > 0.0) != (imag(b) > 0.0) {
            let w = bisect(&imag, a, b);
            let lw = l(w);
            if lw.re < 0.0 {
                gm = gm.min(-20.0 * lw.norm().log10());
            }
        }
    }
    Margins {
        phase_margin_deg: pm,
        crossover_rad_s: wc,
        gain_margin_db: gm,
        spectral_radius: spectral_radius(&k, &g),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::ControllerParams;

    fn pd_axis(k: f64, k1: f64, a_n: f64) -> AxisParams {
        AxisParams {
            k,
            k1,
            a_n,
            t_vel: 0.0,
            t_motor: 0.0,
            v_obs: 0.0,
            t_u: 0.0,
            ..ControllerParams::default().psi
        }
    }

    #[test]
    fn pd_on_double_integrator_matches_continuous_margin() {
        // Continuous L = ((k + k1) s + k k1)/s²: crossover ω⁴ = (k k1)² + (k + k1)² ω²,
        // PM = atan((k + k1) ω / (k k1)). At Ts = 0.1 ms, ZOH and backward difference shift
        // the phase by ≈ −ω Ts (< 0.1°).
        let (k, k1) = (3.0, 4.0);
        let plant = LoopPlant {
            inertia: 0.005,
            damping: 0.0,
            stiffness: 0.0,
            known_stiffness: 0.0,
            motor_t: 0.0,
            delay_samples: 0,
        };
        let m = loop_margins(&pd_axis(k, k1, 0.005), Mode::Pd, 1e-4, &plant);
        let (s, p) = (k + k1, k * k1);
        let w2 = (s * s + (s.powi(4) + 4.0 * p * p).sqrt()) / 2.0;
        let wc = w2.sqrt();
        let pm = (s * wc / p).atan().to_degrees();
        assert!(
            (m.crossover_rad_s - wc).abs() < 1e-3 * wc,
            "{} vs {wc}",
            m.crossover_rad_s
        );
        assert!(
            (m.phase_margin_deg - pm).abs() < 0.2,
            "{} vs {pm}",
            m.phase_margin_deg
        );
        assert!(m.spectral_radius < 1.0);
        // Only the discrete derivative near Nyquist can bring the phase to −180°.
        assert!(m.gain_margin_db > 40.0, "{}", m.gain_margin_db);
    }

    #[test]
    fn delay_costs_omega_times_delay_in_phase() {
        // Ten samples of delay at Ts = 1 ms remove ≈ ω·10 ms of phase at the crossover.
        let (k, k1, ts) = (3.0, 4.0, 1e-3);
        let base = LoopPlant {
            inertia: 0.005,
            damping: 0.0,
            stiffness: 0.0,
            known_stiffness: 0.0,
            motor_t: 0.0,
            delay_samples: 0,
        };
        let m0 = loop_margins(&pd_axis(k, k1, 0.005), Mode::Pd, ts, &base);
        let m10 = loop_margins(
            &pd_axis(k, k1, 0.005),
            Mode::Pd,
            ts,
            &LoopPlant {
                delay_samples: 10,
                ..base
            },
        );
        let lost = m0.phase_margin_deg - m10.phase_margin_deg;
        let want = (m0.crossover_rad_s * 10.0 * ts).to_degrees();
        assert!((lost - want).abs() < 0.05 * want, "{lost} vs {want}");
    }

    #[test]
    fn motor_lag_phase_matches_analytic() {
        // L = ((k + k1) s + k k1) / s² / (T s + 1)²: evaluate the continuous formula at the
        // discrete crossover and compare the phase (Ts = 0.1 ms, no delay).
        let (k, k1, t) = (3.0, 4.0, 0.1);
        let pl = LoopPlant {
            inertia: 0.005,
            damping: 0.0,
            stiffness: 0.0,
            known_stiffness: 0.0,
            motor_t: t,
            delay_samples: 0,
        };
        let m = loop_margins(&pd_axis(k, k1, 0.005), Mode::Pd, 1e-4, &pl);
        let w = m.crossover_rad_s;
        let s = Complex::new(0.0, w);
        let l = (s * (k + k1) + k * k1) / (s * s) / ((s * t + 1.0) * (s * t + 1.0));
        assert!((l.norm() - 1.0).abs() < 2e-3);
        let pm = 180.0 + l.arg().to_degrees();
        assert!(
            (m.phase_margin_deg - pm).abs() < 0.2,
            "{} vs {pm}",
            m.phase_margin_deg
        );
    }

    #[test]
    fn unstable_loop_has_spectral_radius_above_one() {
        // The paper's azimuth gains with the 0.25 s motor lag (docs/design.md §4: unstable).
        let p = ControllerParams::paper();
        let m = loop_margins(&p.phi, Mode::Pd, p.ts, &LoopPlant::azimuth());
        assert!(m.phase_margin_deg < 0.0);
        assert!(m.spectral_radius > 1.0);
    }
}
