//! The bench profile: one TOML file per bench set-up in `bench-configs/`.

use std::path::{Path, PathBuf};

use ankle_protocol::{
    ActuatorModel, Configure, ControllerKind, LoadModel, Mode, PidGains, SafetyLimits,
};
use serde::{Deserialize, Serialize};

use crate::error::ProfileError;
use crate::validate::Checker;

/// `[bench]`: what this bench is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BenchSection {
    /// One line for operators.
    pub description: String,
    /// Actuation mode (TOML: `"s-pma"`, `"d-pma"` or `"multi-pma"`).
    #[serde(with = "crate::names::mode_serde")]
    pub mode: Mode,
    /// PMAs mounted per side (S-PMA 1, D-PMA 2, Multi-PMA 2..=4).
    pub pmas_per_side: u8,
}

/// `[pma.force]`: eq 13 with Table 1, F(ε, p) = a(ε) p + b(ε),
/// a = a2 + a1 ε + a0 ε², b = b4 + b3 ε + b2 ε² + b1 ε³ + b0 ε⁴
/// (ε in mm, p in MPa gauge, F in N; the names follow the paper).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForceCoefficients {
    /// a0, N/(MPa mm²).
    pub a0: f64,
    /// a1, N/(MPa mm).
    pub a1: f64,
    /// a2, N/MPa.
    pub a2: f64,
    /// b0, N/mm⁴.
    pub b0: f64,
    /// b1, N/mm³.
    pub b1: f64,
    /// b2, N/mm².
    pub b2: f64,
    /// b3, N/mm.
    pub b3: f64,
    /// b4, N.
    pub b4: f64,
}

/// `[pma]`: the pneumatic muscles (all alike).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PmaSection {
    /// Rest diameter D0, mm.
    pub d0_mm: f64,
    /// Rest length L0, mm.
    pub l0_mm: f64,
    /// Braid angle α0, degrees (eq 21).
    pub braid_angle_deg: f64,
    /// Smallest chamber volume (eq 21 floor), cm³.
    pub min_chamber_volume_cm3: f64,
    /// Width of the force hysteresis loop, N (0 = off).
    pub hysteresis_n: f64,
    /// Scale of the static force law eq 13, dimensionless (1 = Table 1).
    pub force_scale: f64,
    /// Static force model (eq 13, Table 1).
    pub force: ForceCoefficients,
}

/// `[valve]`: the on-off valves (eq 22–23).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ValveSection {
    /// Port diameter D, mm.
    pub port_diameter_mm: f64,
    /// Discharge coefficient C_d.
    pub discharge_coefficient: f64,
    /// Switching dead time, ms (0 = off).
    pub dead_time_ms: f64,
    /// Time constant of the valve's first-order opening lag, ms (0 = off).
    pub time_constant_ms: f64,
}

/// `[air]`: the supply.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AirSection {
    /// Regulated supply pressure, MPa gauge.
    pub supply_mpa: f64,
}

/// `[ankle]`: the mechanism (eq 9–12, 16–18).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnkleSection {
    /// Pulley radius r, m.
    pub pulley_radius_m: f64,
    /// Pretension contraction ε0 at θ = 0, mm.
    pub pretension_mm: f64,
    /// Shaft-to-sole distance d1, m.
    pub sole_distance_m: f64,
    /// Calf length d0, m.
    pub calf_length_m: f64,
    /// Foot link mass m1, kg.
    pub foot_mass_kg: f64,
    /// Driving wheel mass m_p, kg.
    pub driving_wheel_mass_kg: f64,
    /// Load mass m2, kg.
    pub load_mass_kg: f64,
    /// Viscous damping c, N m s/rad.
    pub damping_nms_per_rad: f64,
    /// Disturbance torque τ_d, N m.
    pub disturbance_nm: f64,
    /// End stops at ±this angle, degrees.
    pub end_stop_deg: f64,
    /// End-stop stiffness, N m/rad.
    pub end_stop_stiffness_nm_per_rad: f64,
    /// End-stop damping, N m s/rad.
    pub end_stop_damping_nms_per_rad: f64,
    /// Joint Coulomb friction, N m (0 = off).
    pub friction_nm: f64,
    /// Velocity scale of the smooth sign for friction and hysteresis, rad/s.
    pub coulomb_smoothing_rad_s: f64,
}

impl AnkleSection {
    /// J = J1 + (m1 d1² + 4 m2 d1²)/4 + J_P with J1 = m1 d1²/12 (slender rod)
    /// and J_P = ½ m_p r² (disc), kg m² (eq 10–11), for a load of `load_mass_kg`.
    pub fn inertia_kg_m2(&self, load_mass_kg: f64) -> f64 {
        let d1_sq = self.sole_distance_m.powi(2);
        let j1 = self.foot_mass_kg * d1_sq / 12.0;
        let jp = 0.5 * self.driving_wheel_mass_kg * self.pulley_radius_m.powi(2);
        j1 + (self.foot_mass_kg * d1_sq + 4.0 * load_mass_kg * d1_sq) / 4.0 + jp
    }
}

/// `[sensors]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorsSection {
    /// Encoder counts per revolution (must be the protocol's 10 000).
    pub encoder_counts_per_rev: u32,
    /// Force transducer bias, N.
    pub force_bias_n: f64,
    /// Force transducer noise standard deviation, N.
    pub force_noise_std_n: f64,
}

/// The paper's two gain sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GainSet {
    /// The prototype's gains (experiment section): Kp = 1000 %/rad, Kd = 50 %/(rad/s).
    Experiment,
    /// The simulation section's gains: Kp = 50 %/deg, Kd = 5 %/(deg/s).
    Simulation,
}

/// The gain sets' names, as profiles, the command line and the API give them.
pub const GAIN_SET_NAMES: [&str; 2] = ["experiment", "simulation"];

impl GainSet {
    /// `"experiment"` or `"simulation"`.
    pub fn as_str(self) -> &'static str {
        match self {
            GainSet::Experiment => GAIN_SET_NAMES[0],
            GainSet::Simulation => GAIN_SET_NAMES[1],
        }
    }
}

impl std::fmt::Display for GainSet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for GainSet {
    type Err = ProfileError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "experiment" => Ok(GainSet::Experiment),
            "simulation" => Ok(GainSet::Simulation),
            other => Err(ProfileError::UnknownGainSet(other.to_owned())),
        }
    }
}

/// One gain set: PID on the angle error and the recruitment error band.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gains {
    /// Kp, % duty per degree.
    pub kp_pct_per_deg: f64,
    /// Ki, % duty per (degree second).
    pub ki_pct_per_deg_s: f64,
    /// Kd, % duty per (degree / second).
    pub kd_pct_s_per_deg: f64,
    /// Recruitment error band δ, degrees (Fig. 5).
    pub error_band_deg: f64,
}

/// `[control.gains]`: both of the paper's gain sets.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainsSection {
    /// Experiment section (the prototype).
    pub experiment: Gains,
    /// Simulation section.
    pub simulation: Gains,
}

/// `[control]`: the firmware's timing and control law.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlSection {
    /// Control law (TOML: `"paper"` or `"model"`).
    #[serde(with = "crate::names::controller_serde")]
    pub controller: ControllerKind,
    /// Control period, µs.
    pub control_period_us: u32,
    /// PWM carrier (and recruitment) period, µs; a multiple of the control period.
    pub pwm_period_us: u32,
    /// Telemetry every this many control periods.
    pub telemetry_divider: u16,
    /// Force-matching margin (recruit until F_o ≥ (1 + margin) F_l).
    pub recruitment_margin: f64,
    /// Gain set used when a run does not name one.
    pub default_gains: GainSet,
    /// Host heartbeat watchdog, ms (0 = off).
    pub heartbeat_timeout_ms: u32,
    /// Both gain sets.
    pub gains: GainsSection,
}

/// `[limits]`: beyond these the bench goes to the safe state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsSection {
    /// Lowest allowed angle, degrees.
    pub angle_min_deg: f64,
    /// Highest allowed angle, degrees.
    pub angle_max_deg: f64,
    /// Highest allowed side pressure, MPa gauge.
    pub pressure_max_mpa: f64,
    /// Highest allowed |F_A − F_B|, N.
    pub force_max_n: f64,
    /// Longest run the daemon accepts on this bench, s (at most
    /// [`crate::MAX_DURATION_S`]): bounds the records one run can write
    /// (about 100 bytes of CSV and 500 bytes of `.rrd` per sample at 1 kHz).
    pub max_run_duration_s: f64,
}

/// `[twin]` (optional): how far a run may stray from its model twin
/// (docs/model.md §5) before the verdict fails.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TwinSection {
    /// Largest angle RMSE between the bench and its twin, degrees (absent:
    /// the twin is reported, not judged).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_angle_rmse_deg: Option<f64>,
}

/// `[physics]`: the emulator's integrator.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicsSection {
    /// Fixed RK4 step, s.
    pub step_s: f64,
}

/// A validated bench profile. Every key of the TOML file is required;
/// unknown keys are refused.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BenchProfile {
    #[serde(skip)]
    name: String,
    /// `[bench]`.
    pub bench: BenchSection,
    /// `[pma]`.
    pub pma: PmaSection,
    /// `[valve]`.
    pub valve: ValveSection,
    /// `[air]`.
    pub air: AirSection,
    /// `[ankle]`.
    pub ankle: AnkleSection,
    /// `[sensors]`.
    pub sensors: SensorsSection,
    /// `[control]`.
    pub control: ControlSection,
    /// `[limits]`.
    pub limits: LimitsSection,
    /// `[physics]`.
    pub physics: PhysicsSection,
    /// `[twin]` (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub twin: Option<TwinSection>,
}

impl BenchProfile {
    /// Reads and validates the profile at `path`; its name is the file stem.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ProfileError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ProfileError::Read {
            file: path.display().to_string(),
            source,
        })?;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        Self::parse(&path.display().to_string(), name, &text)
    }

    /// Parses and validates a profile from TOML text; `name` stands for the
    /// file (in `name()` and in error messages).
    pub fn from_toml_str(name: &str, text: &str) -> Result<Self, ProfileError> {
        Self::parse(name, name.to_owned(), text)
    }

    fn parse(file: &str, name: String, text: &str) -> Result<Self, ProfileError> {
        let mut profile: BenchProfile = crate::error::deserialize_toml(file, text)?;
        profile.name = name;
        profile.validate(file)?;
        Ok(profile)
    }

    /// Every `*.toml` profile in `dir`, loaded and validated, sorted by name.
    pub fn list_dir(dir: impl AsRef<Path>) -> Result<Vec<BenchProfile>, ProfileError> {
        let dir = dir.as_ref();
        let list_error = |source| ProfileError::ListDir {
            dir: dir.display().to_string(),
            source,
        };
        let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(list_error)?
            .map(|entry| entry.map(|e| e.path()))
            .collect::<Result<_, _>>()
            .map_err(list_error)?;
        paths.retain(|p| p.extension().is_some_and(|e| e == "toml") && p.is_file());
        paths.sort();
        paths.iter().map(Self::load).collect()
    }

    /// The profile's name: the file stem (e.g. `multi-pma-4`).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Renames the profile (a profile derived from another, e.g. with a
    /// plant file's keys over it, keeps the original's name).
    pub fn set_name(&mut self, name: &str) {
        name.clone_into(&mut self.name);
    }

    /// One of the two gain sets.
    pub fn gains(&self, set: GainSet) -> &Gains {
        match set {
            GainSet::Experiment => &self.control.gains.experiment,
            GainSet::Simulation => &self.control.gains.simulation,
        }
    }

    /// The gain set named by `[control] default_gains`.
    pub fn default_gain_set(&self) -> GainSet {
        self.control.default_gains
    }

    /// The `Configure` message for this profile with the given gain set and
    /// the profile's load.
    pub fn to_configure(&self, set: GainSet) -> Configure {
        self.to_configure_with_load(set, self.ankle.load_mass_kg)
    }

    /// The `Configure` message for this profile with the given gain set and
    /// a run's load mass (kg) in the load model.
    pub fn to_configure_with_load(&self, set: GainSet, load_mass_kg: f64) -> Configure {
        let gains = self.gains(set);
        let f = &self.pma.force;
        Configure {
            mode: self.bench.mode,
            pmas_per_side: self.bench.pmas_per_side,
            controller: self.control.controller,
            gains: PidGains {
                kp_pct_per_deg: gains.kp_pct_per_deg as f32,
                ki_pct_per_deg_s: gains.ki_pct_per_deg_s as f32,
                kd_pct_s_per_deg: gains.kd_pct_s_per_deg as f32,
            },
            control_period_us: self.control.control_period_us,
            pwm_period_us: self.control.pwm_period_us,
            telemetry_divider: self.control.telemetry_divider,
            error_band_deg: gains.error_band_deg as f32,
            recruitment_margin: self.control.recruitment_margin as f32,
            limits: SafetyLimits {
                angle_min_deg: self.limits.angle_min_deg as f32,
                angle_max_deg: self.limits.angle_max_deg as f32,
                pressure_max_mpa: self.limits.pressure_max_mpa as f32,
                force_max_n: self.limits.force_max_n as f32,
            },
            heartbeat_timeout_ms: self.control.heartbeat_timeout_ms,
            actuator: ActuatorModel {
                a: [f.a0 as f32, f.a1 as f32, f.a2 as f32],
                b: [
                    f.b0 as f32,
                    f.b1 as f32,
                    f.b2 as f32,
                    f.b3 as f32,
                    f.b4 as f32,
                ],
                supply_mpa: self.air.supply_mpa as f32,
                pulley_radius_m: self.ankle.pulley_radius_m as f32,
                pretension_mm: self.ankle.pretension_mm as f32,
            },
            load_model: LoadModel {
                foot_mass_kg: self.ankle.foot_mass_kg as f32,
                load_mass_kg: load_mass_kg as f32,
                sole_distance_m: self.ankle.sole_distance_m as f32,
                inertia_kgm2: self.ankle.inertia_kg_m2(load_mass_kg) as f32,
                damping_nms_per_rad: self.ankle.damping_nms_per_rad as f32,
            },
        }
    }

    fn validate(&self, file: &str) -> Result<(), ProfileError> {
        let c = Checker::new(file);
        self.validate_bench(&c)?;
        self.validate_pma(&c)?;
        self.validate_air_and_valve(&c)?;
        self.validate_ankle(&c)?;
        self.validate_sensors(&c)?;
        self.validate_control(&c)?;
        self.validate_limits(&c)?;
        if let Some(limit) = self.twin.and_then(|t| t.max_angle_rmse_deg) {
            c.range_open_low("twin.max_angle_rmse_deg", limit, 0.0, 90.0)?;
        }
        c.range("physics.step_s", self.physics.step_s, 1e-6, 1e-3)
    }

    fn validate_bench(&self, c: &Checker) -> Result<(), ProfileError> {
        let n = self.bench.pmas_per_side;
        let (ok, reason) = match self.bench.mode {
            Mode::SPma => (n == 1, "mode s-pma needs exactly 1 PMA per side"),
            Mode::DPma => (n == 2, "mode d-pma needs exactly 2 PMAs per side"),
            Mode::MultiPma => (
                (2..=4).contains(&n),
                "mode multi-pma needs 2..=4 PMAs per side",
            ),
        };
        c.require("bench.pmas_per_side", &n.to_string(), ok, reason)
    }

    fn validate_pma(&self, c: &Checker) -> Result<(), ProfileError> {
        let p = &self.pma;
        c.range_open_low("pma.d0_mm", p.d0_mm, 0.0, 100.0)?;
        c.range_open_low("pma.l0_mm", p.l0_mm, 0.0, 2000.0)?;
        c.range_open("pma.braid_angle_deg", p.braid_angle_deg, 0.0, 54.7)?;
        c.range_open_low(
            "pma.min_chamber_volume_cm3",
            p.min_chamber_volume_cm3,
            0.0,
            100.0,
        )?;
        c.range("pma.hysteresis_n", p.hysteresis_n, 0.0, 100.0)?;
        c.range_open_low("pma.force_scale", p.force_scale, 0.0, 10.0)?;
        let f = &p.force;
        for (key, value) in [
            ("pma.force.a0", f.a0),
            ("pma.force.a1", f.a1),
            ("pma.force.a2", f.a2),
            ("pma.force.b0", f.b0),
            ("pma.force.b1", f.b1),
            ("pma.force.b2", f.b2),
            ("pma.force.b3", f.b3),
            ("pma.force.b4", f.b4),
        ] {
            c.finite(key, value)?;
        }
        c.range_open_low("pma.force.a2", f.a2, 0.0, 1.0e4)
    }

    fn validate_air_and_valve(&self, c: &Checker) -> Result<(), ProfileError> {
        c.range_open_low("air.supply_mpa", self.air.supply_mpa, 0.0, 1.0)?;
        let v = &self.valve;
        c.range_open_low("valve.port_diameter_mm", v.port_diameter_mm, 0.0, 10.0)?;
        c.range_open_low(
            "valve.discharge_coefficient",
            v.discharge_coefficient,
            0.0,
            1.0,
        )?;
        c.range("valve.dead_time_ms", v.dead_time_ms, 0.0, 100.0)?;
        c.range("valve.time_constant_ms", v.time_constant_ms, 0.0, 1000.0)
    }

    fn validate_ankle(&self, c: &Checker) -> Result<(), ProfileError> {
        let a = &self.ankle;
        c.range_open_low("ankle.pulley_radius_m", a.pulley_radius_m, 0.0, 0.5)?;
        c.range("ankle.pretension_mm", a.pretension_mm, -50.0, 50.0)?;
        c.range_open_low("ankle.sole_distance_m", a.sole_distance_m, 0.0, 1.0)?;
        c.range("ankle.calf_length_m", a.calf_length_m, 0.0, 2.0)?;
        c.range("ankle.foot_mass_kg", a.foot_mass_kg, 0.0, 20.0)?;
        c.range(
            "ankle.driving_wheel_mass_kg",
            a.driving_wheel_mass_kg,
            0.0,
            10.0,
        )?;
        c.range("ankle.load_mass_kg", a.load_mass_kg, 0.0, 50.0)?;
        c.range(
            "ankle.damping_nms_per_rad",
            a.damping_nms_per_rad,
            0.0,
            100.0,
        )?;
        c.range("ankle.disturbance_nm", a.disturbance_nm, -100.0, 100.0)?;
        c.range_open_low("ankle.end_stop_deg", a.end_stop_deg, 0.0, 90.0)?;
        c.range_open_low(
            "ankle.end_stop_stiffness_nm_per_rad",
            a.end_stop_stiffness_nm_per_rad,
            0.0,
            1.0e6,
        )?;
        c.range(
            "ankle.end_stop_damping_nms_per_rad",
            a.end_stop_damping_nms_per_rad,
            0.0,
            1.0e4,
        )?;
        c.range("ankle.friction_nm", a.friction_nm, 0.0, 20.0)?;
        c.range_open_low(
            "ankle.coulomb_smoothing_rad_s",
            a.coulomb_smoothing_rad_s,
            0.0,
            10.0,
        )
    }

    fn validate_sensors(&self, c: &Checker) -> Result<(), ProfileError> {
        let s = &self.sensors;
        c.require(
            "sensors.encoder_counts_per_rev",
            &s.encoder_counts_per_rev.to_string(),
            s.encoder_counts_per_rev == ankle_protocol::COUNTS_PER_REV,
            "must be 10000, the protocol's encoder resolution",
        )?;
        c.range("sensors.force_bias_n", s.force_bias_n, -100.0, 100.0)?;
        c.range("sensors.force_noise_std_n", s.force_noise_std_n, 0.0, 100.0)
    }

    fn validate_control(&self, c: &Checker) -> Result<(), ProfileError> {
        let k = &self.control;
        c.range_u(
            "control.control_period_us",
            k.control_period_us.into(),
            100,
            100_000,
        )?;
        c.range_u(
            "control.pwm_period_us",
            k.pwm_period_us.into(),
            100,
            10_000_000,
        )?;
        c.require(
            "control.pwm_period_us",
            &k.pwm_period_us.to_string(),
            k.pwm_period_us.is_multiple_of(k.control_period_us),
            "must be a whole multiple of control.control_period_us",
        )?;
        c.range_u(
            "control.telemetry_divider",
            k.telemetry_divider.into(),
            1,
            1000,
        )?;
        c.range("control.recruitment_margin", k.recruitment_margin, 0.0, 2.0)?;
        c.range_u(
            "control.heartbeat_timeout_ms",
            k.heartbeat_timeout_ms.into(),
            0,
            60_000,
        )?;
        for (set, g) in [
            ("experiment", &k.gains.experiment),
            ("simulation", &k.gains.simulation),
        ] {
            let key = |name: &str| format!("control.gains.{set}.{name}");
            c.range(&key("kp_pct_per_deg"), g.kp_pct_per_deg, 0.0, 1000.0)?;
            c.range(&key("ki_pct_per_deg_s"), g.ki_pct_per_deg_s, 0.0, 1000.0)?;
            c.range(&key("kd_pct_s_per_deg"), g.kd_pct_s_per_deg, 0.0, 1000.0)?;
            c.range_open_low(&key("error_band_deg"), g.error_band_deg, 0.0, 45.0)?;
        }
        Ok(())
    }

    fn validate_limits(&self, c: &Checker) -> Result<(), ProfileError> {
        let l = &self.limits;
        c.range("limits.angle_min_deg", l.angle_min_deg, -90.0, 0.0)?;
        c.range("limits.angle_max_deg", l.angle_max_deg, 0.0, 90.0)?;
        c.require(
            "limits.angle_max_deg",
            &l.angle_max_deg.to_string(),
            l.angle_max_deg > l.angle_min_deg,
            "must be above limits.angle_min_deg",
        )?;
        c.range_open_low("limits.pressure_max_mpa", l.pressure_max_mpa, 0.0, 1.0)?;
        c.range_open_low("limits.force_max_n", l.force_max_n, 0.0, 10_000.0)?;
        c.range_open_low(
            "limits.max_run_duration_s",
            l.max_run_duration_s,
            0.0,
            crate::MAX_DURATION_S,
        )
    }
}
