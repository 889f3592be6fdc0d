//! Open-loop replay of a recorded run on the plant (docs/model.md §5.2):
//! the valve commands and recruited counts exactly as recorded drive the
//! model from the run's first angle at rest, and the model's angle and side
//! pressures are read at every sample's instant. No controller is in the
//! loop, so a fit of the plant's parameters is not also a fit of the
//! controller's reaction to the plant's errors.

use ankle_model::{ParamsError, Plant, PlantParams, Side, ValveInputs};
use ankle_protocol::Telemetry;

/// The model's signals at each recorded sample.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReplayTrace {
    /// Model angle, degrees (unquantised).
    pub angle_deg: Vec<f64>,
    /// Model side A pressure (mean over the recruited PMAs), kPa gauge.
    pub pressure_a_kpa: Vec<f64>,
    /// Model side B pressure, kPa gauge.
    pub pressure_b_kpa: Vec<f64>,
}

/// Mask of the first `n` PMAs of a side (as the virtual bench recruits).
fn first_n(n: u8) -> u8 {
    ((1u16 << n.min(4)) - 1) as u8
}

/// Replays `samples` (one run, in time order) open loop on a plant with
/// `params`; `control_period_us` is the interval after the last sample.
pub fn replay_open_loop(
    params: &PlantParams,
    samples: &[Telemetry],
    control_period_us: u32,
) -> Result<ReplayTrace, ParamsError> {
    let mut plant = Plant::new(*params)?;
    let mut trace = ReplayTrace {
        angle_deg: Vec::with_capacity(samples.len()),
        pressure_a_kpa: Vec::with_capacity(samples.len()),
        pressure_b_kpa: Vec::with_capacity(samples.len()),
    };
    let Some(first) = samples.first() else {
        return Ok(trace);
    };
    plant.reset(first.angle_deg().to_radians());
    for (k, s) in samples.iter().enumerate() {
        trace.angle_deg.push(plant.angle_rad().to_degrees());
        trace
            .pressure_a_kpa
            .push(plant.side_pressure_mpa(Side::A) * 1.0e3);
        trace
            .pressure_b_kpa
            .push(plant.side_pressure_mpa(Side::B) * 1.0e3);
        let dt_us = samples
            .get(k + 1)
            .map_or(u64::from(control_period_us), |next| {
                next.mcu_time_us.saturating_sub(s.mcu_time_us)
            });
        let inputs = ValveInputs::new(
            s.valve_mask,
            first_n(s.recruited_a) | (first_n(s.recruited_b) << 4),
        );
        plant.advance(dt_us as f64 * 1.0e-6, &inputs);
    }
    Ok(trace)
}
