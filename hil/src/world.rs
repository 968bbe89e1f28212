//! The analog world behind the emulated card: a plant unit (normally the CE 150 plant FMU)
//! driven by the DAC voltages, whose angles become encoder positions that the card's
//! counters then quantize, and whose ADC inputs read the DAC outputs back.

use cosim::system::StartValue;
use experiment::fmi::{CoSimUnit, StepEnd, VarType};
use mf624::emulated::{AnalogWorld, Sensors};
use mf624::{Axis, Motor, WiringConfig};

/// A world that can also take the scenario's disturbance torques (only a simulated plant
/// can; a physical one ignores them).
pub trait HilWorld: AnalogWorld {
    /// Sets the disturbance torques [N·m] on ψ and φ; false when the world has none.
    fn set_disturbances(&mut self, _d: [f64; 2]) -> bool {
        false
    }
}

impl HilWorld for mf624::emulated::IntegratorWorld {}

/// Value references of the plant variables the world exchanges.
#[derive(Debug, Clone, Copy)]
struct PlantRefs {
    u1: u32,
    u2: u32,
    d_psi: u32,
    d_phi: u32,
    psi: u32,
    phi: u32,
}

/// A plant unit behind the card. The encoder counters read 0 where the plant starts, as a
/// real incremental encoder does at power-up; the wiring's `zero_deg` says which angle that
/// is (the CE 150 rests on its lower stop, ψ = −45°, φ = 0).
pub struct PlantWorld {
    unit: Box<dyn CoSimUnit>,
    wiring: WiringConfig,
    refs: PlantRefs,
    /// World time; advanced with the same additions the FMU makes, so that every
    /// communication point matches the FMU's own time exactly.
    t: f64,
    disturbances: [f64; 2],
    /// Counts of the starting angles, subtracted so that the counters start at 0.
    origin: [i64; 2],
}

fn real_vr(unit: &dyn CoSimUnit, name: &str) -> Result<u32, String> {
    match unit.info().variable(name) {
        Some(v) if v.ty == VarType::Real => Ok(v.vr),
        Some(_) => Err(format!("plant variable '{name}' is not Real")),
        None => Err(format!(
            "the plant unit '{}' has no variable '{name}'",
            unit.instance_name()
        )),
    }
}

impl PlantWorld {
    /// Sets `params` (plant parameters and start values by name), initializes the unit at
    /// `t0` and reads its starting angles.
    pub fn new(
        mut unit: Box<dyn CoSimUnit>,
        wiring: WiringConfig,
        params: &[(String, StartValue)],
        t0: f64,
    ) -> Result<PlantWorld, String> {
        let u = unit.as_ref();
        let refs = PlantRefs {
            u1: real_vr(u, "u1")?,
            u2: real_vr(u, "u2")?,
            d_psi: real_vr(u, "d_psi")?,
            d_phi: real_vr(u, "d_phi")?,
            psi: real_vr(u, "psi")?,
            phi: real_vr(u, "phi")?,
        };
        unit.setup_experiment(t0, None, None)
            .map_err(|e| e.to_string())?;
        for (name, value) in params {
            set_param(unit.as_mut(), name, value)?;
        }
        unit.enter_initialization().map_err(|e| e.to_string())?;
        unit.exit_initialization().map_err(|e| e.to_string())?;
        let mut world = PlantWorld {
            unit,
            wiring,
            refs,
            t: t0,
            disturbances: [0.0; 2],
            origin: [0; 2],
        };
        let [psi, phi] = world.angles()?;
        world.origin = [
            world.wiring.rad_to_counts(Axis::Psi, psi),
            world.wiring.rad_to_counts(Axis::Phi, phi),
        ];
        Ok(world)
    }

    /// The plant's true (unquantized) angles ψ, φ \[rad\].
    pub fn angles(&mut self) -> Result<[f64; 2], String> {
        let mut y = [0.0; 2];
        self.unit
            .get_real(&[self.refs.psi, self.refs.phi], &mut y)
            .map_err(|e| e.to_string())?;
        Ok(y)
    }

    /// World time \[s\].
    pub fn time(&self) -> f64 {
        self.t
    }
}

fn set_param(unit: &mut dyn CoSimUnit, name: &str, value: &StartValue) -> Result<(), String> {
    let var = unit
        .info()
        .variable(name)
        .ok_or_else(|| format!("the emulated plant has no parameter '{name}'"))?
        .clone();
    let bad = || {
        format!(
            "emulated plant parameter '{name}' is {:?}; {value} does not fit",
            var.ty
        )
    };
    let number = match value {
        StartValue::Real(x) => Some(*x),
        StartValue::Integer(i) => Some(*i as f64),
        StartValue::Text(s) => s.trim().parse().ok(),
        StartValue::Boolean(b) => Some(f64::from(u8::from(*b))),
    };
    let r = match var.ty {
        VarType::Real => {
            let x = number.filter(|x| x.is_finite()).ok_or_else(bad)?;
            unit.set_real(&[var.vr], &[x])
        }
        VarType::Integer | VarType::Enumeration => {
            let x = number
                .filter(|x| x.fract() == 0.0 && x.abs() < 2e9)
                .ok_or_else(bad)?;
            unit.set_integer(&[var.vr], &[x as i32])
        }
        VarType::Boolean => {
            let x = number.filter(|x| *x == 0.0 || *x == 1.0).ok_or_else(bad)?;
            unit.set_boolean(&[var.vr], &[x == 1.0])
        }
        VarType::String => return Err(bad()),
    };
    r.map_err(|e| e.to_string())
}

impl AnalogWorld for PlantWorld {
    fn advance(
        &mut self,
        dt: f64,
        dac_volts: &[f64; 8],
        sensors: &mut Sensors,
    ) -> Result<(), String> {
        let w = &self.wiring;
        let u1 = w.volts_to_mu(dac_volts[usize::from(w.dac_channel(Motor::U1))]);
        let u2 = w.volts_to_mu(dac_volts[usize::from(w.dac_channel(Motor::U2))]);
        let r = self.refs;
        let [d_psi, d_phi] = self.disturbances;
        self.unit
            .set_real(&[r.u1, r.u2, r.d_psi, r.d_phi], &[u1, u2, d_psi, d_phi])
            .map_err(|e| e.to_string())?;
        if dt > 0.0 {
            match self.unit.do_step(self.t, dt).map_err(|e| e.to_string())? {
                StepEnd::Completed => self.t += dt,
                StepEnd::Terminated { time } => {
                    return Err(format!(
                        "the emulated plant FMU asked to end the simulation at t = {time} s; a \
                         physical plant cannot stop there"
                    ));
                }
            }
        }
        let [psi, phi] = self.angles()?;
        for (k, (axis, angle)) in [(Axis::Psi, psi), (Axis::Phi, phi)].into_iter().enumerate() {
            if !angle.is_finite() {
                return Err(format!("plant {axis} = {angle} at t = {} s", self.t));
            }
            let ch = usize::from(self.wiring.axis(axis).encoder);
            sensors.encoder_counts[ch] = self.wiring.rad_to_counts(axis, angle) - self.origin[k];
        }
        // Every ADC input is wired to the DAC output of the same number.
        sensors.adc_volts = *dac_volts;
        Ok(())
    }
}

impl HilWorld for PlantWorld {
    fn set_disturbances(&mut self, d: [f64; 2]) -> bool {
        self.disturbances = d;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cosim::testing::fake_plant;

    #[test]
    fn dac_volts_drive_the_plant_and_angles_become_counts() {
        // The fake plant integrates: ψ̇ = u1, φ̇ = u2 (rad/s per MU).
        let wiring = WiringConfig::default();
        let mut w =
            PlantWorld::new(Box::new(fake_plant("plant")), wiring.clone(), &[], 0.0).unwrap();
        let mut volts = [0.0; 8];
        volts[0] = 2.0; // u1 = 0.2 MU
        volts[1] = -5.0; // u2 = -0.5 MU
        let mut s = Sensors::default();
        w.advance(0.5, &volts, &mut s).unwrap();
        // ψ rose by 0.1 rad = 5.7296° = 34.3 counts of 0.167°; φ fell by 0.25 rad = 14.3239°
        // = 81.4 counts of 0.176°.
        assert_eq!(
            s.encoder_counts[0],
            (0.1f64.to_degrees() / 0.167).round() as i64
        );
        assert_eq!(s.encoder_counts[0], 34);
        assert_eq!(s.encoder_counts[1], -81);
        assert_eq!(s.adc_volts, volts, "ADC n reads DAC n back");
        assert!((w.time() - 0.5).abs() < 1e-15);
        let [psi, phi] = w.angles().unwrap();
        assert!(
            (psi - (-std::f64::consts::FRAC_PI_4 + 0.1)).abs() < 1e-12
                && (phi + 0.25).abs() < 1e-12
        );
    }

    #[test]
    fn encoders_count_from_where_the_plant_starts() {
        // A real encoder counts from power-on: started at ψ = −0.5 rad (not the wiring's
        // zero of −45°), the counts are 0 there and count the motion from it.
        let mut plant = fake_plant("plant");
        plant.values[0] = -0.5;
        let mut w = PlantWorld::new(Box::new(plant), WiringConfig::default(), &[], 0.0).unwrap();
        let mut volts = [0.0; 8];
        let mut s = Sensors::default();
        w.advance(0.0, &volts, &mut s).unwrap();
        assert_eq!(s.encoder_counts[0], 0);
        volts[0] = 2.0; // u1 = 0.2 MU: ψ rises 0.1 rad in 0.5 s
        w.advance(0.5, &volts, &mut s).unwrap();
        // Counts of 0.167° from the wiring's zero at −45°, less those of the start.
        let counts = |rad: f64| ((rad.to_degrees() + 45.0) / 0.167).round();
        assert_eq!(s.encoder_counts[0], (counts(-0.4) - counts(-0.5)) as i64);
        assert_eq!(s.encoder_counts[0], 34);
    }

    #[test]
    fn parameters_are_checked_by_name_and_type() {
        let mut ok = PlantWorld::new(
            Box::new(fake_plant("plant")),
            WiringConfig::default(),
            &[("tau_g".into(), StartValue::Real(0.08))],
            0.0,
        )
        .unwrap();
        let tau_g = ok.unit.info().variable("tau_g").unwrap().vr;
        let mut v = [0.0];
        ok.unit.get_real(&[tau_g], &mut v).unwrap();
        assert_eq!(v[0], 0.08, "the value reached the plant");
        let err = PlantWorld::new(
            Box::new(fake_plant("plant")),
            WiringConfig::default(),
            &[("tau_g".into(), StartValue::Text("abc".into()))],
            0.0,
        )
        .err()
        .unwrap();
        assert!(err.contains("'tau_g' is Real; 'abc' does not fit"), "{err}");
        let err = PlantWorld::new(
            Box::new(fake_plant("plant")),
            WiringConfig::default(),
            &[("nothing".into(), StartValue::Real(1.0))],
            0.0,
        )
        .err()
        .unwrap();
        assert!(err.contains("no parameter 'nothing'"), "{err}");
    }
}
