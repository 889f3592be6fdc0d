//! The platform edge: protocol messages ↔ the firmware core's own types.
//!
//! Field by field, same names and units on both sides (the firmware's
//! `ControlConfig` mirrors the protocol's `Configure`).

use ankle_firmware as fw;
use ankle_protocol as proto;

/// The control core's configuration for a protocol `Configure`. The load
/// force for recruitment comes from the force transducer (the paper's bench).
pub fn control_config(c: &proto::Configure) -> fw::ControlConfig {
    fw::ControlConfig {
        mode: mode(c.mode),
        pmas_per_side: c.pmas_per_side,
        controller: match c.controller {
            proto::ControllerKind::Paper => fw::ControllerKind::Paper,
            proto::ControllerKind::ModelBased => fw::ControllerKind::ModelBased,
        },
        gains: fw::PidGains {
            kp_pct_per_deg: c.gains.kp_pct_per_deg,
            ki_pct_per_deg_s: c.gains.ki_pct_per_deg_s,
            kd_pct_s_per_deg: c.gains.kd_pct_s_per_deg,
        },
        control_period_us: c.control_period_us,
        pwm_period_us: c.pwm_period_us,
        telemetry_divider: c.telemetry_divider,
        error_band_deg: c.error_band_deg,
        recruitment_margin: c.recruitment_margin,
        load_force_source: fw::LoadForceSource::Transducer,
        model_tuning: fw::ModelTuning::DEFAULT,
        limits: fw::SafetyLimits {
            angle_min_deg: c.limits.angle_min_deg,
            angle_max_deg: c.limits.angle_max_deg,
            pressure_max_mpa: c.limits.pressure_max_mpa,
            force_max_n: c.limits.force_max_n,
        },
        heartbeat_timeout_ms: c.heartbeat_timeout_ms,
        actuator: fw::ActuatorModel {
            a: c.actuator.a,
            b: c.actuator.b,
            supply_mpa: c.actuator.supply_mpa,
            pulley_radius_m: c.actuator.pulley_radius_m,
            pretension_mm: c.actuator.pretension_mm,
        },
        load_model: fw::LoadModel {
            foot_mass_kg: c.load_model.foot_mass_kg,
            load_mass_kg: c.load_model.load_mass_kg,
            sole_distance_m: c.load_model.sole_distance_m,
            inertia_kgm2: c.load_model.inertia_kgm2,
            damping_nms_per_rad: c.load_model.damping_nms_per_rad,
        },
    }
}

fn mode(m: proto::Mode) -> fw::Mode {
    match m {
        proto::Mode::SPma => fw::Mode::SPma,
        proto::Mode::DPma => fw::Mode::DPma,
        proto::Mode::MultiPma => fw::Mode::MultiPma,
    }
}

/// The core's reference generator for a parametric protocol trajectory.
pub fn trajectory(t: &proto::Trajectory) -> fw::Trajectory {
    match *t {
        proto::Trajectory::Sine {
            amplitude_deg,
            omega_rad_s,
            offset_deg,
            duration_s,
        } => fw::Trajectory::Sine {
            amplitude_deg,
            omega_rad_s,
            offset_deg,
            duration_s,
        },
        proto::Trajectory::Step {
            from_deg,
            to_deg,
            at_s,
            duration_s,
        } => fw::Trajectory::Step {
            from_deg,
            to_deg,
            at_s,
            duration_s,
        },
        proto::Trajectory::Ramp {
            from_deg,
            to_deg,
            rate_deg_s,
            duration_s,
        } => fw::Trajectory::Ramp {
            from_deg,
            to_deg,
            rate_deg_s,
            duration_s,
        },
        proto::Trajectory::Chirp {
            amplitude_deg,
            f0_hz,
            f1_hz,
            duration_s,
        } => fw::Trajectory::Chirp {
            amplitude_deg,
            f0_hz,
            f1_hz,
            duration_s,
        },
    }
}

/// A protocol table vertex as the core's.
pub fn table_point(p: &proto::TrajPoint) -> fw::TablePoint {
    fw::TablePoint {
        t_ms: p.t_ms,
        angle_mdeg: p.angle_mdeg,
    }
}

/// The protocol's side for the core's.
pub fn side(s: proto::Side) -> fw::Side {
    match s {
        proto::Side::A => fw::Side::A,
        proto::Side::B => fw::Side::B,
    }
}

/// The protocol's state for the core's.
pub fn bench_state(s: fw::BenchState) -> proto::BenchState {
    match s {
        fw::BenchState::Disarmed => proto::BenchState::Disarmed,
        fw::BenchState::Armed => proto::BenchState::Armed,
        fw::BenchState::Running => proto::BenchState::Running,
        fw::BenchState::Stopping => proto::BenchState::Stopping,
        fw::BenchState::SafeState => proto::BenchState::SafeState,
        fw::BenchState::EStopLatched => proto::BenchState::EStopLatched,
    }
}

/// The protocol's reason for the core's.
pub fn reason(r: fw::Reason) -> proto::Reason {
    match r {
        fw::Reason::None => proto::Reason::None,
        fw::Reason::HostCommand => proto::Reason::HostCommand,
        fw::Reason::TrajectoryDone => proto::Reason::TrajectoryDone,
        fw::Reason::HostStop => proto::Reason::HostStop,
        fw::Reason::HostAbort => proto::Reason::HostAbort,
        fw::Reason::EStop => proto::Reason::EStop,
        fw::Reason::EStopReset => proto::Reason::EStopReset,
        fw::Reason::HeartbeatLost => proto::Reason::HeartbeatLost,
        fw::Reason::AngleLimit => proto::Reason::AngleLimit,
        fw::Reason::PressureLimit => proto::Reason::PressureLimit,
        fw::Reason::ForceLimit => proto::Reason::ForceLimit,
        fw::Reason::SensorFault => proto::Reason::SensorFault,
        fw::Reason::InternalFault => proto::Reason::InternalFault,
        fw::Reason::McuReset => proto::Reason::McuReset,
        fw::Reason::ConfigInvalid => proto::Reason::ConfigInvalid,
    }
}

/// A state change as the protocol reports it.
pub fn state_change(c: &fw::StateChange) -> proto::StateChange {
    proto::StateChange {
        state: bench_state(c.state),
        reason: reason(c.reason),
    }
}

/// A fault as the protocol reports it.
pub fn fault(f: &fw::Fault) -> proto::Fault {
    proto::Fault {
        reason: reason(f.reason),
        detail: f.detail,
    }
}

/// The protocol's error code for a refused command.
pub fn error_code(e: &fw::CommandError) -> proto::ErrorCode {
    match e {
        fw::CommandError::BadState { .. } => proto::ErrorCode::BadState,
        fw::CommandError::EStopLatched { .. } => proto::ErrorCode::EStopLatched,
        fw::CommandError::NotConfigured => proto::ErrorCode::NotConfigured,
        fw::CommandError::NoTrajectory => proto::ErrorCode::NoTrajectory,
        fw::CommandError::BadConfig(_) => proto::ErrorCode::BadConfig,
        fw::CommandError::BadTrajectory(t) => match t {
            fw::TrajectoryError::ChunkOutOfOrder { .. } => proto::ErrorCode::ChunkOutOfOrder,
            fw::TrajectoryError::TableFull { .. } | fw::TrajectoryError::TooManyPoints { .. } => {
                proto::ErrorCode::TableFull
            }
            _ => proto::ErrorCode::BadTrajectory,
        },
    }
}

/// The telemetry sample of one control period.
pub fn telemetry(s: &fw::ControlSample) -> proto::Telemetry {
    proto::Telemetry {
        mcu_time_us: s.mcu_time_us,
        sample_seq: s.sample_seq,
        encoder_counts: s.encoder_counts,
        desired_angle_mdeg: proto::deg_to_mdeg(f64::from(s.desired_angle_deg)),
        force_cn: proto::n_to_cn(f64::from(s.force_n)),
        pressure_a_kpa: proto::mpa_to_kpa(f64::from(s.pressure_a_mpa)),
        pressure_b_kpa: proto::mpa_to_kpa(f64::from(s.pressure_b_mpa)),
        valve_mask: s.valve_mask(),
        recruited_a: s.recruited_a,
        recruited_b: s.recruited_b,
        duty_a_permille: s.duty_a_permille,
        duty_b_permille: s.duty_b_permille,
        flags: s.flags,
    }
}
