//! The plant parameters of a bench profile (key for key, see `ankle-profile`).

use ankle_model::{
    AnkleParams, FaultParams, PlantParams, PmaForceCoefficients, PmaGeometry, SensorParams,
    ValveParams,
};
use ankle_profile::BenchProfile;

/// `ankle_model::PlantParams` from a profile: `[pma]` → geometry, force
/// (eq 13, Table 1) and hysteresis; `[valve]`; `[air]`; `[ankle]`;
/// `[sensors]`; `[physics] step_s`. No fault injected.
pub fn plant_params(profile: &BenchProfile) -> PlantParams {
    let pma = &profile.pma;
    let f = &pma.force;
    let a = &profile.ankle;
    PlantParams {
        pmas_per_side: usize::from(profile.bench.pmas_per_side),
        pma_geometry: PmaGeometry {
            d0_mm: pma.d0_mm,
            l0_mm: pma.l0_mm,
            braid_angle_deg: pma.braid_angle_deg,
            min_chamber_volume_cm3: pma.min_chamber_volume_cm3,
        },
        pma_force: PmaForceCoefficients {
            a0: f.a0,
            a1: f.a1,
            a2: f.a2,
            b0: f.b0,
            b1: f.b1,
            b2: f.b2,
            b3: f.b3,
            b4: f.b4,
        },
        pma_hysteresis_n: pma.hysteresis_n,
        pma_force_scale: pma.force_scale,
        valve: ValveParams {
            port_diameter_mm: profile.valve.port_diameter_mm,
            discharge_coefficient: profile.valve.discharge_coefficient,
            dead_time_ms: profile.valve.dead_time_ms,
            time_constant_ms: profile.valve.time_constant_ms,
        },
        supply_mpa: profile.air.supply_mpa,
        ankle: AnkleParams {
            pulley_radius_m: a.pulley_radius_m,
            pretension_mm: a.pretension_mm,
            sole_distance_m: a.sole_distance_m,
            calf_length_m: a.calf_length_m,
            foot_mass_kg: a.foot_mass_kg,
            driving_wheel_mass_kg: a.driving_wheel_mass_kg,
            load_mass_kg: a.load_mass_kg,
            damping_nms_per_rad: a.damping_nms_per_rad,
            disturbance_nm: a.disturbance_nm,
            end_stop_deg: a.end_stop_deg,
            end_stop_stiffness_nm_per_rad: a.end_stop_stiffness_nm_per_rad,
            end_stop_damping_nms_per_rad: a.end_stop_damping_nms_per_rad,
            friction_nm: a.friction_nm,
            coulomb_smoothing_rad_s: a.coulomb_smoothing_rad_s,
        },
        physics_step_s: profile.physics.step_s,
        faults: FaultParams::default(),
        sensors: SensorParams {
            encoder_counts_per_rev: profile.sensors.encoder_counts_per_rev,
            force_bias_n: profile.sensors.force_bias_n,
            force_noise_std_n: profile.sensors.force_noise_std_n,
        },
    }
}
