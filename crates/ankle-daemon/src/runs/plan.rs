//! From a validated [`RunRequest`] to the messages the bench gets.

use std::collections::BTreeMap;
use std::sync::Arc;

use ankle_analysis::RunInputs;
use ankle_protocol::{Configure, EmulatorCommand, FaultInjection, Side, TrajPoint, Trajectory};

use crate::record::{FaultKind, MeasurementLimit, SideName};
use ankle_profile::{BenchProfile, MAX_DURATION_S, TrajectorySpec, mode_name};
use serde::Serialize;
use utoipa::ToSchema;

use crate::record::{
    Controller, FaultRequest, MEASUREMENT_NAMES, PointRequest, RunRequest, TrajectoryRequest,
    bounds,
};

/// The trajectory as the MCU takes it.
#[derive(Debug, Clone, PartialEq)]
pub enum PlannedTrajectory {
    /// A parametric trajectory (`SetTrajectory`).
    Parametric(Trajectory),
    /// A point table (`BeginPoints` + `PointsChunk`s).
    Points {
        /// The vertices.
        points: Vec<TrajPoint>,
        /// Run length, seconds.
        duration_s: f32,
    },
}

/// Everything the run manager sends to run one request, in order:
/// `Configure`, (virtual bench: `SetPlant`, `ResetPlant{seed}`), the
/// trajectory, the plant faults, `Arm`, `Start`, then the link faults and,
/// at their time, the timed faults.
#[derive(Debug, Clone, PartialEq)]
pub struct RunPlan {
    /// The bench configuration from the profile and gain set.
    pub configure: Configure,
    /// Plant parameters for a virtual bench (load, disturbance).
    pub set_plant: EmulatorCommand,
    /// Seed of the virtual plant's noise.
    pub seed: u64,
    /// The trajectory.
    pub trajectory: PlannedTrajectory,
    /// Run length, seconds.
    pub duration_s: f64,
    /// Faults to inject before `Arm` (plant faults at t = 0).
    pub faults_before_arm: Vec<FaultInjection>,
    /// Faults to inject right after `Start` (link faults at t = 0, so the
    /// set-up replies are not corrupted).
    pub faults_after_start: Vec<FaultInjection>,
    /// Faults to inject when the bench time reaches `at_s`, in time order.
    pub faults_timed: Vec<(f64, FaultInjection)>,
    /// Measurement limits (daemon defaults < profile < request).
    pub limits: BTreeMap<String, MeasurementLimit>,
}

/// The protocol's fault injection for a requested fault.
pub fn fault_injection(kind: &FaultKind) -> FaultInjection {
    let side = |s: SideName| match s {
        SideName::A => Side::A,
        SideName::B => Side::B,
    };
    match *kind {
        FaultKind::CorruptFrames { per_million } => FaultInjection::CorruptFrames { per_million },
        FaultKind::DropFrames { per_million } => FaultInjection::DropFrames { per_million },
        FaultKind::McuReset => FaultInjection::McuReset,
        FaultKind::StuckValve {
            side: s,
            index,
            open,
        } => FaultInjection::StuckValve {
            side: side(s),
            index,
            open,
        },
        FaultKind::LeakingPma {
            side: s,
            index,
            leak_orifice_mm,
        } => FaultInjection::LeakingPma {
            side: side(s),
            index,
            leak_orifice_mm: leak_orifice_mm as f32,
        },
        FaultKind::EncoderGlitch { counts } => FaultInjection::EncoderGlitch { counts },
        FaultKind::FrozenForceSensor => FaultInjection::FrozenForceSensor,
    }
}

/// Whether a fault acts on the link (so it is injected after `Start`).
pub fn is_link_fault(f: &FaultInjection) -> bool {
    matches!(
        f,
        FaultInjection::CorruptFrames { .. } | FaultInjection::DropFrames { .. }
    )
}

// ---------------------------------------------------------------------------
// Profiles and request validation
// ---------------------------------------------------------------------------

pub use crate::record::bounds::{MAX_POINTS, MAX_SEED};
/// Largest load mass a request may ask for, kg.
pub const MAX_LOAD_KG: f64 = bounds::LOAD_KG.1;

/// The bench profiles the daemon knows (`--profiles DIR`, loaded at start).
#[derive(Debug, Clone, Default)]
pub struct ProfileCatalog {
    profiles: BTreeMap<String, BenchProfile>,
}

/// One line of `GET /api/v1/profiles`.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct ProfileSummary {
    /// Name (file stem), e.g. `multi-pma-4`.
    pub name: String,
    /// One line for operators.
    pub description: String,
    /// `s-pma`, `d-pma` or `multi-pma`.
    pub mode: String,
    /// PMAs per side.
    pub pmas_per_side: u8,
    /// Gain set used when a run names none.
    pub default_gains: String,
    /// Default load mass, kg.
    pub load_mass_kg: f64,
    /// Lowest allowed angle, degrees.
    pub angle_min_deg: f64,
    /// Highest allowed angle, degrees.
    pub angle_max_deg: f64,
}

impl ProfileCatalog {
    /// Every profile in `dir`.
    pub fn load_dir(dir: &std::path::Path) -> Result<Self, ankle_profile::ProfileError> {
        let profiles = BenchProfile::list_dir(dir)?
            .into_iter()
            .map(|p| (p.name().to_owned(), p))
            .collect();
        Ok(Self { profiles })
    }

    /// A catalog of the given profiles.
    pub fn from_profiles(profiles: impl IntoIterator<Item = BenchProfile>) -> Self {
        Self {
            profiles: profiles
                .into_iter()
                .map(|p| (p.name().to_owned(), p))
                .collect(),
        }
    }

    /// The profile called `name`.
    pub fn get(&self, name: &str) -> Option<&BenchProfile> {
        self.profiles.get(name)
    }

    /// Summaries of every profile, by name.
    pub fn summaries(&self) -> Vec<ProfileSummary> {
        self.profiles
            .values()
            .map(|p| ProfileSummary {
                name: p.name().to_owned(),
                description: p.bench.description.clone(),
                mode: mode_name(p.bench.mode).to_owned(),
                pmas_per_side: p.bench.pmas_per_side,
                default_gains: p.default_gain_set().to_string(),
                load_mass_kg: p.ankle.load_mass_kg,
                angle_min_deg: p.limits.angle_min_deg,
                angle_max_deg: p.limits.angle_max_deg,
            })
            .collect()
    }

    /// Every parameter of profile `name` as JSON (the TOML's structure), with its `name`.
    pub fn detail(&self, name: &str) -> Option<serde_json::Value> {
        let profile = self.profiles.get(name)?;
        let mut value = serde_json::to_value(profile).ok()?;
        if let Some(obj) = value.as_object_mut() {
            obj.insert("name".into(), serde_json::Value::String(name.to_owned()));
        }
        Some(value)
    }

    /// Names of the profiles.
    pub fn names(&self) -> Vec<&str> {
        self.profiles.keys().map(String::as_str).collect()
    }
}

/// What the run manager plans runs with and which runs it takes.
#[derive(Debug, Clone)]
pub struct Planning {
    /// The bench profiles.
    pub profiles: Arc<ProfileCatalog>,
    /// Daemon-wide plan options.
    pub options: Arc<PlanOptions>,
    /// The profiles this bench serves (runs for any bench of one of them
    /// are taken here).
    pub serves: Vec<String>,
}

/// Daemon-wide settings applied to every plan.
#[derive(Debug, Clone, Default)]
pub struct PlanOptions {
    /// Override of the profile's heartbeat watchdog, ms: the host knows its
    /// own heartbeat period, so it sets how soon the MCU gives up on it.
    pub heartbeat_timeout_ms: Option<u32>,
}

/// A run request that cannot be planned: the field at fault (dotted path)
/// and what is wrong with it. The API answers it as a validation error.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct PlanError {
    /// Dotted path of the field.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

fn invalid(field: impl Into<String>, message: impl Into<String>) -> PlanError {
    PlanError {
        field: field.into(),
        message: message.into(),
    }
}

fn finite(field: &str, v: f64) -> Result<f64, PlanError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(invalid(field, "must be a finite number"))
    }
}

/// `v` finite and within `[lo, hi]`: every bound of [`bounds`] keeps the
/// value representable after the wire's conversion (f32, ms as u32) and
/// meaningful to the MCU.
fn within(field: &str, v: f64, (lo, hi): (f64, f64)) -> Result<f64, PlanError> {
    let v = finite(field, v)?;
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(invalid(field, format!("must be within [{lo}, {hi}]")))
    }
}

/// Validate `request` against its profile and build the run's plan; the
/// returned request has the defaults (load, seed, gains, controller) filled in.
pub fn build_plan(
    catalog: &ProfileCatalog,
    options: &PlanOptions,
    mut request: RunRequest,
) -> Result<(RunRequest, RunPlan), PlanError> {
    let profile = catalog.get(&request.profile).ok_or_else(|| {
        invalid(
            "profile",
            format!(
                "unknown profile {:?} (known: {})",
                request.profile,
                catalog.names().join(", ")
            ),
        )
    })?;
    let gains = request.gains.unwrap_or_else(|| profile.default_gain_set());
    let controller = request
        .controller
        .map_or(profile.control.controller, Controller::kind);
    let load_kg = within(
        "load_kg",
        request.load_kg.unwrap_or(profile.ankle.load_mass_kg),
        (0.0, MAX_LOAD_KG),
    )?;
    let seed = request.seed.unwrap_or(1);
    if seed > MAX_SEED {
        return Err(invalid(
            "seed",
            format!("{seed} is beyond the largest seed, {MAX_SEED}"),
        ));
    }
    let trajectory = plan_trajectory(profile, &request.trajectory)?;
    let duration_s = request.trajectory.duration_s();
    let limits = plan_limits(&request)?;
    let (faults_before_arm, faults_after_start, faults_timed) =
        plan_faults(profile, &request.faults, duration_s)?;
    let mut configure = profile.to_configure_with_load(gains, load_kg);
    configure.controller = controller;
    if let Some(ms) = options.heartbeat_timeout_ms {
        configure.heartbeat_timeout_ms = ms;
    }
    request.load_kg = Some(load_kg);
    request.seed = Some(seed);
    request.gains = Some(gains);
    request.controller = Some(Controller::of(controller));
    let plan = RunPlan {
        configure,
        set_plant: EmulatorCommand::SetPlant {
            load_kg: load_kg as f32,
            disturbance_nm: profile.ankle.disturbance_nm as f32,
        },
        seed,
        trajectory,
        duration_s,
        faults_before_arm,
        faults_after_start,
        faults_timed,
        limits,
    };
    Ok((request, plan))
}

/// What the run is made from, for its samples CSV's `# run:` line: the
/// request with its defaults filled in (as [`build_plan`] returns it) and
/// the plan's telemetry period.
pub fn run_inputs(request: &RunRequest, plan: &RunPlan) -> RunInputs {
    let c = &plan.configure;
    RunInputs {
        profile: Some(request.profile.clone()),
        controller: Some(Controller::of(c.controller).as_str().to_owned()),
        gains: request.gains.map(|g| g.as_str().to_owned()),
        seed: Some(plan.seed),
        load_kg: request.load_kg,
        trajectory: serde_json::to_value(&request.trajectory).ok(),
        duration_s: Some(plan.duration_s),
        telemetry_period_us: Some(
            c.control_period_us
                .saturating_mul(u32::from(c.telemetry_divider)),
        ),
    }
}

fn check_angle(profile: &BenchProfile, field: &str, lo: f64, hi: f64) -> Result<(), PlanError> {
    let (min, max) = (profile.limits.angle_min_deg, profile.limits.angle_max_deg);
    if lo < min || hi > max {
        return Err(invalid(
            field,
            format!(
                "the trajectory reaches [{lo}, {hi}]° beyond the profile's limits [{min}, {max}]°"
            ),
        ));
    }
    Ok(())
}

fn plan_trajectory(
    profile: &BenchProfile,
    t: &TrajectoryRequest,
) -> Result<PlannedTrajectory, PlanError> {
    let duration_s = within("trajectory.duration_s", t.duration_s(), bounds::DURATION_S)?;
    let max_s = profile.limits.max_run_duration_s.min(MAX_DURATION_S);
    if duration_s > max_s {
        return Err(invalid(
            "trajectory.duration_s",
            format!("exceeds the profile's limits.max_run_duration_s ({max_s} s)"),
        ));
    }
    let spec = match *t {
        TrajectoryRequest::Sine {
            amplitude_deg,
            omega_rad_s,
            offset_deg,
            ..
        } => {
            let a = within("trajectory.amplitude_deg", amplitude_deg, bounds::ANGLE_DEG)?;
            let w = within("trajectory.omega_rad_s", omega_rad_s, bounds::OMEGA_RAD_S)?;
            let o = within("trajectory.offset_deg", offset_deg, bounds::ANGLE_DEG)?;
            check_angle(profile, "trajectory.offset_deg", o, o)?;
            check_angle(
                profile,
                "trajectory.amplitude_deg",
                o - a.abs(),
                o + a.abs(),
            )?;
            TrajectorySpec::Sine {
                amplitude_deg: a,
                omega_rad_s: w,
                offset_deg: o,
            }
        }
        TrajectoryRequest::Step {
            from_deg,
            to_deg,
            at_s,
            ..
        } => {
            let f = within("trajectory.from_deg", from_deg, bounds::ANGLE_DEG)?;
            let to = within("trajectory.to_deg", to_deg, bounds::ANGLE_DEG)?;
            let at = within("trajectory.at_s", at_s, (0.0, duration_s))?;
            check_angle(profile, "trajectory.from_deg", f, f)?;
            check_angle(profile, "trajectory.to_deg", to, to)?;
            TrajectorySpec::Step {
                from_deg: f,
                to_deg: to,
                at_s: at,
            }
        }
        TrajectoryRequest::Ramp {
            from_deg,
            to_deg,
            rate_deg_s,
            ..
        } => {
            let f = within("trajectory.from_deg", from_deg, bounds::ANGLE_DEG)?;
            let to = within("trajectory.to_deg", to_deg, bounds::ANGLE_DEG)?;
            let r = within("trajectory.rate_deg_s", rate_deg_s, bounds::RATE_DEG_S)?;
            if r <= 0.0 {
                return Err(invalid("trajectory.rate_deg_s", "must be > 0"));
            }
            check_angle(profile, "trajectory.from_deg", f, f)?;
            check_angle(profile, "trajectory.to_deg", to, to)?;
            TrajectorySpec::Ramp {
                from_deg: f,
                to_deg: to,
                rate_deg_s: r,
            }
        }
        TrajectoryRequest::Chirp {
            amplitude_deg,
            f0_hz,
            f1_hz,
            ..
        } => {
            let a = within("trajectory.amplitude_deg", amplitude_deg, bounds::ANGLE_DEG)?;
            let f0 = within("trajectory.f0_hz", f0_hz, bounds::FREQUENCY_HZ)?;
            let f1 = within("trajectory.f1_hz", f1_hz, bounds::FREQUENCY_HZ)?;
            check_angle(profile, "trajectory.amplitude_deg", -a.abs(), a.abs())?;
            TrajectorySpec::Chirp {
                amplitude_deg: a,
                f0_hz: f0,
                f1_hz: f1,
            }
        }
        TrajectoryRequest::Points { ref points, .. } => {
            return plan_points(profile, points, duration_s);
        }
    };
    spec.to_trajectory(duration_s)
        .map(PlannedTrajectory::Parametric)
        .map_err(|e| invalid("trajectory", e.reason))
}

fn plan_points(
    profile: &BenchProfile,
    points: &[PointRequest],
    duration_s: f64,
) -> Result<PlannedTrajectory, PlanError> {
    if points.is_empty() || points.len() > MAX_POINTS {
        return Err(invalid(
            "trajectory.points",
            format!("must have 1..={MAX_POINTS} points"),
        ));
    }
    let mut out = Vec::with_capacity(points.len());
    let mut last_ms: Option<u32> = None;
    for (i, p) in points.iter().enumerate() {
        let t_field = format!("trajectory.points[{i}].t_s");
        let a_field = format!("trajectory.points[{i}].angle_deg");
        let t_s = within(&t_field, p.t_s, (0.0, duration_s))?;
        let angle = within(&a_field, p.angle_deg, bounds::ANGLE_DEG)?;
        check_angle(profile, &a_field, angle, angle)?;
        let t_ms = (t_s * 1000.0).round() as u32;
        if last_ms.is_some_and(|l| t_ms <= l) {
            return Err(invalid(t_field, "times must increase by at least 1 ms"));
        }
        last_ms = Some(t_ms);
        out.push(TrajPoint {
            t_ms,
            angle_mdeg: ankle_protocol::deg_to_mdeg(angle),
        });
    }
    Ok(PlannedTrajectory::Points {
        points: out,
        duration_s: duration_s as f32,
    })
}

fn plan_limits(request: &RunRequest) -> Result<BTreeMap<String, MeasurementLimit>, PlanError> {
    let mut limits = super::verdict::default_limits();
    for (name, limit) in &request.limits {
        let field = format!("limits.{name}");
        if !MEASUREMENT_NAMES.contains(&name.as_str()) {
            return Err(invalid(
                field,
                format!(
                    "unknown measurement (known: {})",
                    MEASUREMENT_NAMES.join(", ")
                ),
            ));
        }
        let lo = limit
            .min
            .map(|v| finite(&format!("{field}.min"), v))
            .transpose()?;
        let hi = limit
            .max
            .map(|v| finite(&format!("{field}.max"), v))
            .transpose()?;
        if let (Some(lo), Some(hi)) = (lo, hi)
            && lo > hi
        {
            return Err(invalid(field, "min must not exceed max"));
        }
        limits.insert(name.clone(), *limit);
    }
    Ok(limits)
}

type PlannedFaults = (
    Vec<FaultInjection>,
    Vec<FaultInjection>,
    Vec<(f64, FaultInjection)>,
);

fn plan_faults(
    profile: &BenchProfile,
    faults: &[FaultRequest],
    duration_s: f64,
) -> Result<PlannedFaults, PlanError> {
    let (mut before, mut after, mut timed) = (Vec::new(), Vec::new(), Vec::new());
    for (i, f) in faults.iter().enumerate() {
        let at_field = format!("faults[{i}].at_s");
        let at_s = within(&at_field, f.at_s, (0.0, duration_s))?;
        match f.fault {
            FaultKind::CorruptFrames { per_million } | FaultKind::DropFrames { per_million }
                if u64::from(per_million) > bounds::PER_MILLION_MAX =>
            {
                return Err(invalid(
                    format!("faults[{i}].fault.per_million"),
                    format!("must be at most {}", bounds::PER_MILLION_MAX),
                ));
            }
            FaultKind::StuckValve { index, .. } | FaultKind::LeakingPma { index, .. }
                if index >= profile.bench.pmas_per_side =>
            {
                return Err(invalid(
                    format!("faults[{i}].fault.index"),
                    format!(
                        "the profile has {} PMAs per side",
                        profile.bench.pmas_per_side
                    ),
                ));
            }
            FaultKind::LeakingPma {
                leak_orifice_mm, ..
            } => {
                let field = format!("faults[{i}].fault.leak_orifice_mm");
                if within(&field, leak_orifice_mm, bounds::LEAK_ORIFICE_MM)? <= 0.0 {
                    return Err(invalid(field, "must be > 0"));
                }
            }
            _ => {}
        }
        let injection = fault_injection(&f.fault);
        match (at_s > 0.0, is_link_fault(&injection)) {
            (true, _) => timed.push((at_s, injection)),
            (false, true) => after.push(injection),
            (false, false) => before.push(injection),
        }
    }
    timed.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok((before, after, timed))
}

#[cfg(test)]
mod tests {
    use super::*;
    use ankle_protocol::ControllerKind;

    fn catalog() -> ProfileCatalog {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../bench-configs");
        ProfileCatalog::load_dir(&dir).expect("bench-configs load")
    }

    fn request(json: serde_json::Value) -> RunRequest {
        serde_json::from_value(json).expect("request parses")
    }

    fn field_of(json: serde_json::Value) -> Option<String> {
        match build_plan(&catalog(), &PlanOptions::default(), request(json)) {
            Ok(_) => None,
            Err(e) => Some(e.field),
        }
    }

    #[test]
    fn the_readme_request_gets_the_profile_defaults() {
        let r = request(serde_json::json!({"profile": "multi-pma-4",
            "trajectory": {"kind": "sine", "amplitude_deg": 20, "omega_rad_s": 1, "duration_s": 12}}));
        let (resolved, plan) =
            build_plan(&catalog(), &PlanOptions::default(), r).expect("valid request");
        assert_eq!(resolved.load_kg, Some(3.0));
        assert_eq!(resolved.seed, Some(1));
        assert_eq!(resolved.gains, Some(ankle_profile::GainSet::Experiment));
        assert_eq!(resolved.controller, Some(Controller::Paper));
        assert_eq!(plan.duration_s, 12.0);
        assert_eq!(plan.configure.pmas_per_side, 4);
        assert_eq!(plan.configure.controller, ControllerKind::Paper);
    }

    #[test]
    fn a_run_may_choose_the_controller() {
        let sine = serde_json::json!({"kind": "sine", "amplitude_deg": 20, "omega_rad_s": 1, "duration_s": 12});
        let r = request(
            serde_json::json!({"profile": "multi-pma-4", "trajectory": sine, "controller": "model"}),
        );
        let (resolved, plan) =
            build_plan(&catalog(), &PlanOptions::default(), r).expect("valid request");
        assert_eq!(resolved.controller, Some(Controller::Model));
        assert_eq!(plan.configure.controller, ControllerKind::ModelBased);
        // An unknown law is refused by the request's type (the API's 422
        // names the field: `api::json`), before any plan.
        let unknown = serde_json::from_value::<RunRequest>(
            serde_json::json!({"profile": "multi-pma-4", "trajectory": sine, "controller": "pid"}),
        );
        assert!(
            unknown.is_err_and(|e| e.to_string().contains("unknown variant `pid`")),
            "pid is not a law"
        );
    }

    #[test]
    fn validation_names_the_field() {
        let sine = |a: f64, d: f64| serde_json::json!({"kind": "sine", "amplitude_deg": a, "omega_rad_s": 1, "duration_s": d});
        assert_eq!(
            field_of(serde_json::json!({"profile": "nope", "trajectory": sine(20.0, 12.0)}))
                .as_deref(),
            Some("profile")
        );
        assert_eq!(
            field_of(serde_json::json!({"profile": "multi-pma-4", "trajectory": sine(45.0, 12.0)}))
                .as_deref(),
            Some("trajectory.amplitude_deg")
        );
        assert_eq!(
            field_of(serde_json::json!({"profile": "multi-pma-4", "trajectory": sine(20.0, 0.0)}))
                .as_deref(),
            Some("trajectory.duration_s")
        );
        assert_eq!(
            field_of(
                serde_json::json!({"profile": "multi-pma-4", "trajectory": sine(20.0, 5.0),
                "limits": {"speed": {"max": 1}}})
            )
            .as_deref(),
            Some("limits.speed")
        );
        assert_eq!(
            field_of(
                serde_json::json!({"profile": "multi-pma-4", "trajectory": sine(20.0, 5.0),
                "load_kg": -1})
            )
            .as_deref(),
            Some("load_kg")
        );
        // The document's int64 range: 2^63 is refused, 2^63 - 1 taken.
        assert_eq!(
            field_of(
                serde_json::json!({"profile": "multi-pma-4", "trajectory": sine(20.0, 5.0),
                "seed": 9_223_372_036_854_775_808_u64})
            )
            .as_deref(),
            Some("seed")
        );
        assert_eq!(
            field_of(
                serde_json::json!({"profile": "multi-pma-4", "trajectory": sine(20.0, 5.0),
                "seed": 9_223_372_036_854_775_807_u64})
            ),
            None
        );
    }
}
