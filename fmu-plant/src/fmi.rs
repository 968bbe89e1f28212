//! FMI binding of the plant: maps the model description's variables onto the physics of
//! [`crate::Plant`]. No equation lives here, and no `unsafe`: the C ABI is `fmu-export`'s.

use fmu_export::{EventUpdate, Model, ModelDescription, StateError, StateReader, StateWriter};

use ce150_physics::{Inputs, N_EVENT_INDICATORS, N_STATES, Params, Plant};

/// The generated table: `DESCRIPTION`, `VARIABLES`, `vr::*`, `N_STATES`, `N_EVENT_INDICATORS`.
#[allow(clippy::all)]
pub mod md {
    include!(concat!(env!("OUT_DIR"), "/model_description.rs"));
}
use md::vr;

// The XML and the physics must agree on the sizes; a mismatch does not compile.
const _: () = assert!(md::N_STATES == N_STATES);
const _: () = assert!(md::N_EVENT_INDICATORS == N_EVENT_INDICATORS);

/// The CE 150 plant as served through FMI.
#[derive(Clone)]
pub struct CE150Plant {
    plant: Plant,
}

/// Value references of the states, in the order of the state vector (checked against the XML).
#[cfg(test)]
const STATE_VRS: [u32; N_STATES] = [
    vr::PSI,
    vr::PSI_DOT,
    vr::PHI,
    vr::PHI_DOT,
    vr::OMEGA1,
    vr::OMEGA1_DOT,
    vr::OMEGA2,
    vr::OMEGA2_DOT,
    vr::X_R,
];

/// Value references of the pure derivative variables, with the state index they differentiate.
const DERIVATIVE_VRS: [(u32, usize); 5] = [
    (vr::DER_PSI_DOT_, 1),
    (vr::DER_PHI_DOT_, 3),
    (vr::DER_OMEGA1_DOT_, 5),
    (vr::DER_OMEGA2_DOT_, 7),
    (vr::DER_X_R_, 8),
];

impl CE150Plant {
    /// The FMI name of Real parameter `r` (inputs and outputs are matched before this).
    fn param_name(r: u32) -> Option<&'static str> {
        md::VARIABLES
            .iter()
            .find(|v| {
                v.vr == r
                    && v.ty == fmu_export::VarType::Real
                    && v.causality == fmu_export::Causality::Parameter
            })
            .map(|v| v.name)
    }

    fn param(&self, r: u32) -> Option<f64> {
        self.plant.params.real(Self::param_name(r)?)
    }

    fn set_param(&mut self, r: u32, v: f64) -> bool {
        match Self::param_name(r).and_then(|n| self.plant.params.real_mut(n)) {
            Some(slot) => {
                *slot = v;
                true
            }
            None => false,
        }
    }

    /// Parameters may only change before initialization ends, so the state is rebuilt from
    /// them (e.g. a new `psi0` moves the body) whenever they form a valid set.
    fn rebuild(&mut self) {
        if self.plant.params.validate().is_ok() {
            let inputs = self.plant.inputs;
            self.plant = Plant::new(self.plant.params.clone());
            self.plant.inputs = inputs;
        }
    }
}

impl Model for CE150Plant {
    const DESCRIPTION: &'static ModelDescription = &md::DESCRIPTION;

    fn new() -> Self {
        CE150Plant {
            plant: Plant::new(Params::default()),
        }
    }

    fn get_real(&mut self, r: u32) -> f64 {
        let o = self.plant.outputs();
        match r {
            vr::U1 => self.plant.inputs.u1,
            vr::U2 => self.plant.inputs.u2,
            vr::D_PSI => self.plant.inputs.d_psi,
            vr::D_PHI => self.plant.inputs.d_phi,
            vr::PSI => o.psi,
            vr::PSI_DOT => o.psi_dot,
            vr::PHI => o.phi,
            vr::PHI_DOT => o.phi_dot,
            vr::OMEGA1 => o.omega1,
            vr::OMEGA2 => o.omega2,
            vr::TAU1 => o.tau1,
            vr::TAU2 => o.tau2,
            vr::TAU_R => o.tau_r,
            vr::OMEGA1_DOT => self.plant.x[5],
            vr::OMEGA2_DOT => self.plant.x[7],
            vr::X_R => self.plant.x[8],
            _ => {
                if let Some(&(_, i)) = DERIVATIVE_VRS.iter().find(|(v, _)| *v == r) {
                    let mut dx = [0.0; N_STATES];
                    self.plant.derivatives(&mut dx);
                    dx[i]
                } else {
                    self.param(r).unwrap_or(f64::NAN)
                }
            }
        }
    }

    fn set_real(&mut self, r: u32, v: f64) -> Result<(), String> {
        let i = &mut self.plant.inputs;
        match r {
            vr::U1 => i.u1 = v,
            vr::U2 => i.u2 = v,
            vr::D_PSI => i.d_psi = v,
            vr::D_PHI => i.d_phi = v,
            _ if self.set_param(r, v) => self.rebuild(),
            _ => return Err("not a settable variable of this model".into()),
        }
        Ok(())
    }

    fn get_boolean(&mut self, _r: u32) -> bool {
        self.plant.params.quantize
    }

    fn set_boolean(&mut self, _r: u32, v: bool) -> Result<(), String> {
        self.plant.params.quantize = v;
        Ok(())
    }

    fn exit_initialization(&mut self, _t0: f64) -> Result<(), String> {
        self.plant.params.validate()?;
        self.rebuild();
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        self.plant.step(t, h)
    }

    fn get_states(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.plant.x);
    }

    fn set_states(&mut self, x: &[f64]) {
        self.plant.x.copy_from_slice(x);
    }

    fn derivatives(&mut self, dx: &mut [f64]) {
        let mut d = [0.0; N_STATES];
        self.plant.derivatives(&mut d);
        dx.copy_from_slice(&d);
    }

    fn event_indicators(&mut self, z: &mut [f64]) {
        let mut e = [0.0; N_EVENT_INDICATORS];
        self.plant.event_indicators(&mut e);
        z.copy_from_slice(&e);
    }

    fn nominals(&self, n: &mut [f64]) {
        n.copy_from_slice(&Plant::nominals());
    }

    fn update_discrete(&mut self) -> EventUpdate {
        EventUpdate {
            states_changed: self.plant.update_modes(),
            ..EventUpdate::default()
        }
    }

    fn save(&self, w: &mut StateWriter) {
        let p = &self.plant.params;
        for name in Params::REAL_NAMES {
            w.f64(name, p.real(name).expect("a name of the table"));
        }
        w.bool("quantize", p.quantize);
        let i = &self.plant.inputs;
        w.f64s("inputs", &[i.u1, i.u2, i.d_psi, i.d_phi]);
        w.f64s("x", &self.plant.x);
        let m = self.plant.modes_code();
        w.f64s("modes", &m.map(f64::from));
    }

    fn restore(&mut self, r: &mut StateReader<'_>) -> Result<(), StateError> {
        let mut p = Params::default();
        for name in Params::REAL_NAMES {
            *p.real_mut(name).expect("a name of the table") = r.f64(name)?;
        }
        p.quantize = r.bool("quantize")?;
        let mut u = [0.0; 4];
        r.f64s_into("inputs", &mut u)?;
        let mut plant = Plant::new(p);
        plant.inputs = Inputs {
            u1: u[0],
            u2: u[1],
            d_psi: u[2],
            d_phi: u[3],
        };
        r.f64s_into("x", &mut plant.x)?;
        let mut m = [0.0; 4];
        r.f64s_into("modes", &mut m)?;
        plant
            .set_modes_code(m.map(|c| c as i32))
            .map_err(StateError)?;
        self.plant = plant;
        Ok(())
    }
}

// The library exports one FMI version: FMI 2.0 by default (`dist/CE150Plant.fmu`), FMI 3.0 with
// the `fmi3` feature (`dist/fmi3/CE150Plant.fmu`), so each archive ships a binary of its own
// version and the FMI 2.0 one stays what it was.
#[cfg(not(feature = "fmi3"))]
fmu_export::export_fmu!(CE150Plant);
#[cfg(feature = "fmi3")]
fmu_export::export_fmu3!(CE150Plant);

#[cfg(test)]
mod tests {
    use super::*;
    use ce150_physics::{idx, physics};
    use fmu_export::Causality;

    #[test]
    fn every_variable_of_the_xml_is_served() {
        let mut m = CE150Plant::new();
        for v in md::VARIABLES.iter() {
            match v.ty {
                fmu_export::VarType::Real => {
                    assert!(m.get_real(v.vr).is_finite(), "{} has no value", v.name)
                }
                fmu_export::VarType::Boolean => assert!(!m.get_boolean(v.vr)),
                t => panic!("unexpected type {t:?} of {}", v.name),
            }
            if let Some(s) = v.start
                && v.ty == fmu_export::VarType::Real
            {
                let start: f64 = s.parse().unwrap();
                assert_eq!(m.get_real(v.vr), start, "start value of {}", v.name);
            }
        }
        assert_eq!(STATE_VRS.len(), md::STATE_NAMES.len());
        for (r, name) in STATE_VRS.iter().zip(md::STATE_NAMES) {
            assert_eq!(
                md::DESCRIPTION
                    .find(fmu_export::VarType::Real, *r)
                    .unwrap()
                    .name,
                name
            );
        }

        // Inputs, states, derivatives and outputs come from the plant (above they were only
        // finite, mostly 0).
        for (r, u) in [
            (vr::U1, 0.3),
            (vr::U2, -0.2),
            (vr::D_PSI, 1e-3),
            (vr::D_PHI, -2e-3),
        ] {
            m.set_real(r, u).unwrap();
            assert_eq!(m.get_real(r), u);
        }
        // Distinct values inside the stops, so a value reference served from the wrong state
        // shows; both axes moving, so they slide and every derivative is nonzero.
        let x: [f64; N_STATES] = std::array::from_fn(|i| 0.1 * (i + 1) as f64);
        m.set_states(&x);
        m.plant.reinit_modes();
        assert_eq!(m.plant.x, x, "sliding inside the stops keeps the state");
        for (i, r) in STATE_VRS.iter().enumerate() {
            assert_eq!(m.get_real(*r), x[i], "state {}", md::STATE_NAMES[i]);
        }
        // The variable the XML's `derivative` attributes name for each state, in state order.
        let der_vrs = [
            vr::PSI_DOT,
            vr::DER_PSI_DOT_,
            vr::PHI_DOT,
            vr::DER_PHI_DOT_,
            vr::OMEGA1_DOT,
            vr::DER_OMEGA1_DOT_,
            vr::OMEGA2_DOT,
            vr::DER_OMEGA2_DOT_,
            vr::DER_X_R_,
        ];
        let mut dx = [0.0; N_STATES];
        m.plant.derivatives(&mut dx);
        for (i, r) in der_vrs.iter().enumerate() {
            assert_ne!(dx[i], 0.0, "derivative {i} is zero in this state");
            assert_eq!(
                m.get_real(*r),
                dx[i],
                "derivative of {}",
                md::STATE_NAMES[i]
            );
        }
        let mut me = [0.0; N_STATES];
        m.derivatives(&mut me);
        assert_eq!(me, dx, "fmi2GetDerivatives and the der(·) variables agree");
        let p = Params::default();
        let torques = [
            (vr::TAU1, physics::tau1(&p, x[idx::OMEGA1])),
            (vr::TAU2, physics::tau2(&p, x[idx::OMEGA2])),
            (vr::TAU_R, physics::tau_r(&p, 0.3, x[idx::X_R])),
        ];
        for (r, tau) in torques {
            assert_ne!(tau, 0.0);
            assert_eq!(m.get_real(r), tau, "vr {r}");
        }
        // Nothing computed is left unchecked.
        for v in md::VARIABLES.iter() {
            if matches!(v.causality, Causality::Output | Causality::Local) {
                assert!(
                    STATE_VRS.contains(&v.vr)
                        || der_vrs.contains(&v.vr)
                        || torques.iter().any(|(r, _)| *r == v.vr),
                    "{} is not checked",
                    v.name
                );
            }
        }
    }
}
