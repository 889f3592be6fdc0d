//! Every parameter of the plant (docs/model.md §2.8), with its unit in its
//! name. Built by the caller from a bench profile; [`PlantParams::validate`]
//! checks ranges.

use serde::{Deserialize, Serialize};

use crate::consts::GRAVITY_M_PER_S2;
use crate::pma::{PmaForceCoefficients, PmaGeometry};

/// Most PMAs per side the bench carries (the paper's prototype: 4).
pub const MAX_PMAS_PER_SIDE: usize = 4;

/// The on-off valve of each PMA (H103L-DL), eq 22–23.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ValveParams {
    /// Port diameter D, mm (S = π D² / 4).
    pub port_diameter_mm: f64,
    /// Discharge coefficient C_d, dimensionless.
    pub discharge_coefficient: f64,
    /// Dead time between a command and the valve's switch, ms (0 = ideal).
    pub dead_time_ms: f64,
    /// Time constant τ_v of the valve's first-order opening lag, ms (0 =
    /// ideal, the valve switches at once; docs/model.md §2.10): the
    /// effective opening x follows the switched valve by ẋ = (v − x) / τ_v,
    /// and the port passes x of the filling flow and 1 − x of the venting one.
    pub time_constant_ms: f64,
}

/// The ankle mechanism (eq 9–12, 17–18) and its end stops.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AnkleParams {
    /// Pulley radius r, m (eq 17–18).
    pub pulley_radius_m: f64,
    /// Pretension contraction ε0 of every PMA at θ = 0, mm (eq 17).
    pub pretension_mm: f64,
    /// Shaft-to-sole distance d1, m (eq 9–10).
    pub sole_distance_m: f64,
    /// Calf length d0, m (eq 1–2; it does not enter eq 9–12).
    pub calf_length_m: f64,
    /// Foot link mass m1, kg.
    pub foot_mass_kg: f64,
    /// Driving wheel mass m_p, kg (J_P = ½ m_p r², eq 11).
    pub driving_wheel_mass_kg: f64,
    /// Load mass m2 at the end of the sole, kg.
    pub load_mass_kg: f64,
    /// Viscous damping c, N m s/rad (eq 12).
    pub damping_nms_per_rad: f64,
    /// Disturbance torque τ_d, N m (eq 12): positive resists positive rotation.
    pub disturbance_nm: f64,
    /// Mechanical end stops at ±this angle, degrees.
    pub end_stop_deg: f64,
    /// Stiffness of the end stops, N m/rad.
    pub end_stop_stiffness_nm_per_rad: f64,
    /// Damping of the end stops while engaged, N m s/rad.
    pub end_stop_damping_nms_per_rad: f64,
    /// Coulomb friction of the joint, N m (0 = none; not in the paper).
    pub friction_nm: f64,
    /// Velocity scale of the smooth sign tanh(θ̇ / this) used for Coulomb
    /// friction and PMA hysteresis, rad/s.
    pub coulomb_smoothing_rad_s: f64,
}

impl AnkleParams {
    /// J1 = m1 d1² / 12, kg m²: the foot link as a slender rod (docs/model.md §2.1).
    pub fn foot_inertia_kg_m2(&self) -> f64 {
        self.foot_mass_kg * self.sole_distance_m.powi(2) / 12.0
    }

    /// J_P = ½ m_p r², kg m²: the driving wheel as a disc (eq 11).
    pub fn wheel_inertia_kg_m2(&self) -> f64 {
        0.5 * self.driving_wheel_mass_kg * self.pulley_radius_m.powi(2)
    }

    /// Total inertia about the ankle shaft, kg m² (eq 10–11):
    /// J = J1 + (m1 d1² + 4 m2 d1²) / 4 + J_P.
    pub fn total_inertia_kg_m2(&self) -> f64 {
        let d1_sq = self.sole_distance_m.powi(2);
        self.foot_inertia_kg_m2()
            + (self.foot_mass_kg * d1_sq + 4.0 * self.load_mass_kg * d1_sq) / 4.0
            + self.wheel_inertia_kg_m2()
    }

    /// Amplitude of the gravity torque, N m: ((m1 + 2 m2) / 2) g d1 (eq 10).
    pub fn gravity_torque_amplitude_nm(&self) -> f64 {
        (self.foot_mass_kg + 2.0 * self.load_mass_kg) / 2.0
            * GRAVITY_M_PER_S2
            * self.sole_distance_m
    }

    /// T_m(θ) = ((m1 + 2 m2) / 2) g d1 sin θ, N m (eq 10): the torque of the
    /// foot and the load about the shaft, restoring towards θ = 0.
    pub fn gravity_torque_nm(&self, angle_rad: f64) -> f64 {
        self.gravity_torque_amplitude_nm() * angle_rad.sin()
    }
}

/// A fault of one valve, for fault injection.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum ValveFault {
    /// The valve follows its command.
    #[default]
    None,
    /// The valve stays open (connected to the supply) whatever the command.
    StuckOpen,
    /// The valve stays closed (exhausting) whatever the command.
    StuckClosed,
}

/// Injected faults (all off by default).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct FaultParams {
    /// Diameter of a leak orifice from each PMA to the atmosphere, mm
    /// (`[side][pma]`, side 0 = A; 0 = no leak). Same C_d as the valve.
    pub leak_diameter_mm: [[f64; MAX_PMAS_PER_SIDE]; 2],
    /// Fault of each valve (`[side][pma]`, side 0 = A).
    pub valve_faults: [[ValveFault; MAX_PMAS_PER_SIDE]; 2],
}

/// The sensors: encoder and force transducer.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorParams {
    /// Encoder counts per revolution (2500 lines, quadrature: 10 000).
    pub encoder_counts_per_rev: u32,
    /// Constant bias of the force transducer, N.
    pub force_bias_n: f64,
    /// Standard deviation of the force transducer's Gaussian noise, N.
    pub force_noise_std_n: f64,
}

/// Every parameter of the plant (docs/model.md §2.8) with its unit in its name.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlantParams {
    /// PMAs mounted on each side, 1..=4.
    pub pmas_per_side: usize,
    /// Chamber geometry of every PMA (eq 21).
    pub pma_geometry: PmaGeometry,
    /// Static force model of every PMA (eq 13, Table 1).
    pub pma_force: PmaForceCoefficients,
    /// Width of the PMA force hysteresis loop, N (0 = none; not in the
    /// paper): a shortening PMA gives F − h/2, a lengthening one F + h/2.
    pub pma_hysteresis_n: f64,
    /// Scale s of the static force law, dimensionless (1 = Table 1 as
    /// published): every PMA gives s · max(0, a(ε) p + b(ε)) (eq 13).
    pub pma_force_scale: f64,
    /// The valves (eq 22–23).
    pub valve: ValveParams,
    /// Supply pressure behind the valves, MPa gauge.
    pub supply_mpa: f64,
    /// The ankle mechanism (eq 9–12, 17–18).
    pub ankle: AnkleParams,
    /// Fixed RK4 step of the physics, s (independent of the control period).
    pub physics_step_s: f64,
    /// Injected faults.
    pub faults: FaultParams,
    /// The sensors.
    pub sensors: SensorParams,
}

/// A plant parameter out of its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("plant parameter `{field}` = {value}: {reason}")]
pub struct ParamsError {
    /// Name of the parameter.
    pub field: &'static str,
    /// Its value.
    pub value: f64,
    /// Why it is rejected.
    pub reason: &'static str,
}

fn check(
    field: &'static str,
    value: f64,
    ok: bool,
    reason: &'static str,
) -> Result<(), ParamsError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(ParamsError {
            field,
            value,
            reason,
        })
    }
}

fn positive(field: &'static str, value: f64) -> Result<(), ParamsError> {
    check(field, value, value > 0.0, "must be finite and > 0")
}

fn non_negative(field: &'static str, value: f64) -> Result<(), ParamsError> {
    check(field, value, value >= 0.0, "must be finite and >= 0")
}

impl PlantParams {
    /// The reference set of docs/model.md §2.8 (Table 1, Table 2 and the
    /// calibrated values), with all optional effects and faults off. The
    /// bench profiles in `bench-configs/` hold the same numbers; this is for
    /// tests, benches and documentation.
    pub fn bench_model_reference(pmas_per_side: usize) -> Self {
        Self {
            pmas_per_side,
            pma_geometry: PmaGeometry {
                d0_mm: 12.5,
                l0_mm: 200.0,
                braid_angle_deg: 25.0,
                min_chamber_volume_cm3: 1.0,
            },
            pma_force: PmaForceCoefficients::PAPER_TABLE_1,
            pma_hysteresis_n: 0.0,
            pma_force_scale: 1.0,
            valve: ValveParams {
                port_diameter_mm: 1.0,
                discharge_coefficient: 0.7,
                dead_time_ms: 0.0,
                time_constant_ms: 0.0,
            },
            supply_mpa: 0.4,
            ankle: AnkleParams {
                pulley_radius_m: 0.045,
                pretension_mm: 2.0,
                sole_distance_m: 0.172,
                calf_length_m: 0.40,
                foot_mass_kg: 0.5,
                driving_wheel_mass_kg: 0.2,
                load_mass_kg: 3.0,
                damping_nms_per_rad: 1.5,
                disturbance_nm: 0.0,
                end_stop_deg: 35.0,
                end_stop_stiffness_nm_per_rad: 5000.0,
                end_stop_damping_nms_per_rad: 20.0,
                friction_nm: 0.0,
                coulomb_smoothing_rad_s: 0.01,
            },
            physics_step_s: 1.0e-4,
            faults: FaultParams::default(),
            sensors: SensorParams {
                encoder_counts_per_rev: 10_000,
                force_bias_n: 0.0,
                force_noise_std_n: 0.0,
            },
        }
    }

    /// Checks every parameter's range; the first violation is returned.
    pub fn validate(&self) -> Result<(), ParamsError> {
        let n = self.pmas_per_side as f64;
        check(
            "pmas_per_side",
            n,
            (1..=MAX_PMAS_PER_SIDE).contains(&self.pmas_per_side),
            "must be 1..=4",
        )?;
        self.validate_pma()?;
        self.validate_valve_and_air()?;
        self.validate_ankle()?;
        self.validate_faults()?;
        self.validate_sensors()
    }

    fn validate_pma(&self) -> Result<(), ParamsError> {
        let g = &self.pma_geometry;
        positive("pma_geometry.d0_mm", g.d0_mm)?;
        positive("pma_geometry.l0_mm", g.l0_mm)?;
        check(
            "pma_geometry.braid_angle_deg",
            g.braid_angle_deg,
            g.braid_angle_deg > 0.0 && g.braid_angle_deg < 54.7,
            "must lie in (0, 54.7) degrees (below the neutral braid angle)",
        )?;
        positive(
            "pma_geometry.min_chamber_volume_cm3",
            g.min_chamber_volume_cm3,
        )?;
        let f = &self.pma_force;
        for (name, value) in [
            ("pma_force.a0", f.a0),
            ("pma_force.a1", f.a1),
            ("pma_force.a2", f.a2),
            ("pma_force.b0", f.b0),
            ("pma_force.b1", f.b1),
            ("pma_force.b2", f.b2),
            ("pma_force.b3", f.b3),
            ("pma_force.b4", f.b4),
        ] {
            check(name, value, true, "must be finite")?;
        }
        non_negative("pma_hysteresis_n", self.pma_hysteresis_n)?;
        check(
            "pma_force_scale",
            self.pma_force_scale,
            self.pma_force_scale > 0.0 && self.pma_force_scale <= 10.0,
            "must lie in (0, 10]",
        )
    }

    fn validate_valve_and_air(&self) -> Result<(), ParamsError> {
        positive("valve.port_diameter_mm", self.valve.port_diameter_mm)?;
        let cd = self.valve.discharge_coefficient;
        check(
            "valve.discharge_coefficient",
            cd,
            cd > 0.0 && cd <= 1.0,
            "must lie in (0, 1]",
        )?;
        non_negative("valve.dead_time_ms", self.valve.dead_time_ms)?;
        non_negative("valve.time_constant_ms", self.valve.time_constant_ms)?;
        positive("supply_mpa", self.supply_mpa)?;
        let h = self.physics_step_s;
        check(
            "physics_step_s",
            h,
            h > 0.0 && h <= 1.0e-3,
            "must lie in (0, 1e-3] s",
        )
    }

    fn validate_ankle(&self) -> Result<(), ParamsError> {
        let a = &self.ankle;
        positive("ankle.pulley_radius_m", a.pulley_radius_m)?;
        check(
            "ankle.pretension_mm",
            a.pretension_mm,
            true,
            "must be finite",
        )?;
        positive("ankle.sole_distance_m", a.sole_distance_m)?;
        non_negative("ankle.calf_length_m", a.calf_length_m)?;
        non_negative("ankle.foot_mass_kg", a.foot_mass_kg)?;
        non_negative("ankle.driving_wheel_mass_kg", a.driving_wheel_mass_kg)?;
        non_negative("ankle.load_mass_kg", a.load_mass_kg)?;
        non_negative("ankle.damping_nms_per_rad", a.damping_nms_per_rad)?;
        check(
            "ankle.disturbance_nm",
            a.disturbance_nm,
            true,
            "must be finite",
        )?;
        check(
            "ankle.end_stop_deg",
            a.end_stop_deg,
            a.end_stop_deg > 0.0 && a.end_stop_deg <= 90.0,
            "must lie in (0, 90] degrees",
        )?;
        non_negative(
            "ankle.end_stop_stiffness_nm_per_rad",
            a.end_stop_stiffness_nm_per_rad,
        )?;
        non_negative(
            "ankle.end_stop_damping_nms_per_rad",
            a.end_stop_damping_nms_per_rad,
        )?;
        non_negative("ankle.friction_nm", a.friction_nm)?;
        positive("ankle.coulomb_smoothing_rad_s", a.coulomb_smoothing_rad_s)?;
        positive("ankle.total_inertia_kg_m2", a.total_inertia_kg_m2())
    }

    fn validate_faults(&self) -> Result<(), ParamsError> {
        for side in &self.faults.leak_diameter_mm {
            for &d in side {
                non_negative("faults.leak_diameter_mm", d)?;
            }
        }
        Ok(())
    }

    fn validate_sensors(&self) -> Result<(), ParamsError> {
        let counts = self.sensors.encoder_counts_per_rev;
        check(
            "sensors.encoder_counts_per_rev",
            f64::from(counts),
            counts > 0,
            "must be > 0",
        )?;
        check(
            "sensors.force_bias_n",
            self.sensors.force_bias_n,
            true,
            "must be finite",
        )?;
        non_negative("sensors.force_noise_std_n", self.sensors.force_noise_std_n)
    }
}
