//! Entity paths and timelines of a run's recording (the viewer's data model).
//!
//! Every path below that is fed from telemetry gets exactly one row per
//! sample; `link/*` one row per link-health report, [`EVENTS`] one row per
//! event, the schematic one row per frame (decimated).

use ankle_protocol::{MAX_PMAS_PER_SIDE, Side};

/// Timeline of the MCU clock (`mcu_time_us`), a duration since MCU start.
pub const BENCH_TIME: &str = "bench_time";
/// Timeline of the host's receive time, a timestamp (UTC); the gap to
/// [`BENCH_TIME`] shows the link latency.
pub const HOST_TIME: &str = "host_time";

/// Desired angle θd, degrees.
pub const ANGLE_DESIRED: &str = "ankle/angle/desired";
/// Measured angle θ (encoder), degrees.
pub const ANGLE_ACTUAL: &str = "ankle/angle/actual";
/// Angle error e = θd − θ, degrees.
pub const ANGLE_ERROR: &str = "ankle/angle/error";
/// Force transducer reading F_A − F_B, newtons (measured).
pub const NET_FORCE: &str = "pma/net_force_n";
/// Supervisor state flags of the sample (the `StateFlags` bits as a number).
pub const STATE_FLAGS: &str = "mcu/state_flags";
/// State changes, faults and run events, as text log entries.
pub const EVENTS: &str = "events";
/// Root of the animated schematic.
pub const SCHEMATIC: &str = "schematic";
/// The shank (static).
pub const SCHEMATIC_SHANK: &str = "schematic/shank";
/// A faint frame around the drawing (static), so the view's extent does not
/// jump with the foot.
pub const SCHEMATIC_FRAME: &str = "schematic/frame";
/// The pulley outline (static).
pub const SCHEMATIC_PULLEY: &str = "schematic/pulley";
/// The foot at the measured angle.
pub const SCHEMATIC_FOOT: &str = "schematic/foot";
/// The foot at the desired angle (ghost).
pub const SCHEMATIC_FOOT_DESIRED: &str = "schematic/foot_desired";
/// The PMAs, side A then side B, coloured by activation.
pub const SCHEMATIC_PMAS: &str = "schematic/pmas";
/// Samples the live viewer could not take (dropped and counted).
pub const LIVE_DROPPED_SAMPLES: &str = "link/live_dropped_samples";

/// Lower-case letter of a side in entity paths.
pub fn side_letter(side: Side) -> &'static str {
    match side {
        Side::A => "a",
        Side::B => "b",
    }
}

/// Upper-case letter of a side in display names.
pub fn side_name(side: Side) -> &'static str {
    match side {
        Side::A => "A",
        Side::B => "B",
    }
}

/// Total force of a side, newtons (model estimate from pressure, eq 13).
pub fn side_force(side: Side) -> String {
    format!("pma/{}/force_n", side_letter(side))
}

/// Recruited PMAs of a side (n_A / n_B).
pub fn side_recruited(side: Side) -> String {
    format!("pma/{}/recruited", side_letter(side))
}

/// PWM duty of a side, percent.
pub fn side_duty(side: Side) -> String {
    format!("pma/{}/duty", side_letter(side))
}

/// Pressure of PMA `index` of a side, MPa gauge.
pub fn pma_pressure(side: Side, index: u8) -> String {
    format!("pma/{}/{index}/pressure_mpa", side_letter(side))
}

/// Valve of PMA `index` of a side: 1 open (to supply), 0 closed (exhausted).
pub fn pma_valve(side: Side, index: u8) -> String {
    format!("pma/{}/{index}/valve_open", side_letter(side))
}

/// A link-health counter.
pub fn link(counter: &str) -> String {
    format!("link/{counter}")
}

/// Both sides, A first.
pub const SIDES: [Side; 2] = [Side::A, Side::B];

/// Every entity that gets one row per telemetry sample, for a bench with
/// `pmas_per_side` PMAs per side (clamped to 1..=4).
pub fn per_sample_entities(pmas_per_side: u8) -> Vec<String> {
    let n = pmas_per_side.clamp(1, MAX_PMAS_PER_SIDE);
    let mut paths: Vec<String> = [
        ANGLE_DESIRED,
        ANGLE_ACTUAL,
        ANGLE_ERROR,
        NET_FORCE,
        STATE_FLAGS,
    ]
    .iter()
    .map(|s| (*s).to_owned())
    .collect();
    for side in SIDES {
        paths.push(side_force(side));
        paths.push(side_recruited(side));
        paths.push(side_duty(side));
        for i in 0..n {
            paths.push(pma_pressure(side, i));
            paths.push(pma_valve(side, i));
        }
    }
    paths
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn per_sample_entities_cover_every_pma_once() {
        let four = per_sample_entities(4);
        assert_eq!(four.len(), 5 + 2 * (3 + 2 * 4));
        assert!(four.contains(&"pma/b/3/pressure_mpa".to_owned()));
        let mut dedup = four.clone();
        dedup.sort();
        dedup.dedup();
        assert_eq!(dedup.len(), four.len());
        assert_eq!(per_sample_entities(0).len(), 5 + 2 * (3 + 2));
    }
}
