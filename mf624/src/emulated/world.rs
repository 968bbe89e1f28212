//! The analog world behind the emulated card: what the DAC outputs drive and what the ADC
//! and encoder inputs see. The master plugs a plant simulation in here.

/// Sensor signals at the card's inputs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sensors {
    /// Axis positions at the IRC inputs, in quadrature counts relative to power-up (the card's
    /// counters read 0 at power-up).
    pub encoder_counts: [i64; 4],
    /// Voltages at the ADC inputs.
    pub adc_volts: [f64; 8],
}

/// A simulation driven by the DAC outputs. `advance` moves it forward by `dt` seconds with the
/// given DAC voltages held, and updates the sensor signals it models (fields it leaves alone
/// keep their values, e.g. those set with `EmulatedCard::set_adc_input`). An `Err` is a
/// message that ends the emulated run.
pub trait AnalogWorld {
    fn advance(
        &mut self,
        dt: f64,
        dac_volts: &[f64; 8],
        sensors: &mut Sensors,
    ) -> Result<(), String>;
}

impl<W: AnalogWorld + ?Sized> AnalogWorld for Box<W> {
    fn advance(
        &mut self,
        dt: f64,
        dac_volts: &[f64; 8],
        sensors: &mut Sensors,
    ) -> Result<(), String> {
        (**self).advance(dt, dac_volts, sensors)
    }
}

/// No world: the inputs change only through the card's setters.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoWorld;

impl AnalogWorld for NoWorld {
    fn advance(&mut self, _: f64, _: &[f64; 8], _: &mut Sensors) -> Result<(), String> {
        Ok(())
    }
}

/// A simple world for tests and demos: encoder n is the integral of DAC n's voltage times
/// `counts_per_volt_second[n]` (a velocity-controlled axis), and ADC n reads DAC n back.
#[derive(Debug, Clone, PartialEq)]
pub struct IntegratorWorld {
    pub counts_per_volt_second: [f64; 4],
    /// Exact (unrounded) positions.
    pub positions: [f64; 4],
}

impl IntegratorWorld {
    pub fn new(counts_per_volt_second: [f64; 4]) -> Self {
        IntegratorWorld {
            counts_per_volt_second,
            positions: [0.0; 4],
        }
    }
}

impl AnalogWorld for IntegratorWorld {
    fn advance(
        &mut self,
        dt: f64,
        dac_volts: &[f64; 8],
        sensors: &mut Sensors,
    ) -> Result<(), String> {
        for (n, pos) in self.positions.iter_mut().enumerate() {
            *pos += self.counts_per_volt_second[n] * dac_volts[n] * dt;
            if !pos.is_finite() {
                return Err(format!(
                    "integrator world: encoder {n} position is not finite"
                ));
            }
            sensors.encoder_counts[n] = pos.round() as i64;
        }
        sensors.adc_volts = *dac_volts;
        Ok(())
    }
}
