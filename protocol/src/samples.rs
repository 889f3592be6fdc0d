//! Example messages: one or more of every message kind, with realistic
//! values. They are the source of the golden vectors in `protocol/vectors/`
//! (`cargo run -p ankle-protocol --example gen_vectors --features std`) and
//! handy fixtures for other crates' tests.

use heapless::{String, Vec};

use crate::messages::*;
use crate::version::{PROTOCOL_VERSION, SCHEMA_FINGERPRINT};

/// Copy `s` into a bounded string, dropping the characters that do not fit.
pub fn truncated_string<const N: usize>(s: &str) -> String<N> {
    let mut out = String::new();
    for c in s.chars() {
        if out.push(c).is_err() {
            break;
        }
    }
    out
}

/// The paper's experiment-section configuration (Kp = 1000 %/rad, Kd = 50
/// %/(rad/s), δ = 1°) for Multi-PMA with `pmas_per_side` PMAs per side, 3 kg load.
pub fn paper_experiment_configure(pmas_per_side: u8) -> Configure {
    Configure {
        mode: Mode::MultiPma,
        pmas_per_side,
        controller: ControllerKind::Paper,
        gains: PidGains {
            kp_pct_per_deg: 17.453_292,
            ki_pct_per_deg_s: 0.0,
            kd_pct_s_per_deg: 0.872_664_6,
        },
        control_period_us: 1_000,
        pwm_period_us: 50_000,
        telemetry_divider: 1,
        error_band_deg: 1.0,
        recruitment_margin: 0.2,
        limits: SafetyLimits {
            angle_min_deg: -35.0,
            angle_max_deg: 35.0,
            pressure_max_mpa: 0.45,
            force_max_n: 600.0,
        },
        heartbeat_timeout_ms: 500,
        actuator: ActuatorModel::PAPER,
        load_model: LoadModel {
            foot_mass_kg: 0.5,
            load_mass_kg: 3.0,
            sole_distance_m: 0.172,
            inertia_kgm2: 0.048_3,
            damping_nms_per_rad: 1.5,
        },
    }
}

/// A mid-run telemetry sample (20 sin t at t = 1.234 s, Multi-PMA, n_A = 2).
pub fn running_telemetry() -> Telemetry {
    Telemetry {
        mcu_time_us: 12_345_678,
        sample_seq: 1_234,
        encoder_counts: 520,
        desired_angle_mdeg: 18_870,
        force_cn: 15_210,
        pressure_a_kpa: 312,
        pressure_b_kpa: 0,
        valve_mask: 0b0000_0011,
        recruited_a: 2,
        recruited_b: 1,
        duty_a_permille: 874,
        duty_b_permille: 0,
        flags: StateFlags::ARMED | StateFlags::RUNNING,
    }
}

/// Envelope sequence number after one day of telemetry at 1 kHz (a 4-byte varint).
pub const WORST_CASE_SEQ: u32 = 86_400_000;

/// The largest plausible telemetry sample (a day of uptime, every field far
/// from 0); sent with [`WORST_CASE_SEQ`] it gives the frame size the link
/// budget in SPEC.md is computed from.
pub fn worst_case_telemetry() -> Telemetry {
    Telemetry {
        mcu_time_us: 86_400_000_000, // one day
        sample_seq: 86_400_000,
        encoder_counts: -972,        // −35°
        desired_angle_mdeg: -35_000, // −35°
        force_cn: -60_000,           // −600 N
        pressure_a_kpa: 450,
        pressure_b_kpa: 450,
        valve_mask: 0xFF,
        recruited_a: 4,
        recruited_b: 4,
        duty_a_permille: 1_000,
        duty_b_permille: 1_000,
        flags: StateFlags::ARMED | StateFlags::RUNNING | StateFlags::FAULT,
    }
}

/// A point table chunk of `n` points (n ≤ 16): a ±20° triangle wave with a
/// 4 s period, one point every 50 ms.
pub fn points_chunk(offset: u32, n: usize) -> HostToMcu {
    let mut points = Vec::new();
    for i in 0..n.min(POINTS_PER_CHUNK) as u32 {
        let t_ms = (offset + i) * 50;
        let phase_ms = (t_ms % 4_000) as i32;
        let angle_mdeg = 20_000 - 20 * (phase_ms - 2_000).abs();
        // Capacity is POINTS_PER_CHUNK and i < POINTS_PER_CHUNK: cannot fail.
        let _ = points.push(TrajPoint { t_ms, angle_mdeg });
    }
    HostToMcu::PointsChunk { offset, points }
}

/// Host → MCU samples: every variant (and every emulator command and fault).
pub fn host_to_mcu_samples() -> [(&'static str, HostToMcu); 29] {
    use EmulatorCommand as E;
    use FaultInjection as F;
    [
        ("hello", HostToMcu::hello()),
        (
            "configure_multi_pma_n4",
            HostToMcu::Configure(paper_experiment_configure(4)),
        ),
        (
            "set_trajectory_sine_20deg_1rad_s",
            HostToMcu::SetTrajectory(Trajectory::Sine {
                amplitude_deg: 20.0,
                omega_rad_s: 1.0,
                offset_deg: 0.0,
                duration_s: 12.566_371,
            }),
        ),
        (
            "set_trajectory_step",
            HostToMcu::SetTrajectory(Trajectory::Step {
                from_deg: 0.0,
                to_deg: 15.0,
                at_s: 0.5,
                duration_s: 3.0,
            }),
        ),
        (
            "set_trajectory_ramp",
            HostToMcu::SetTrajectory(Trajectory::Ramp {
                from_deg: -10.0,
                to_deg: 25.0,
                rate_deg_s: 10.0,
                duration_s: 5.0,
            }),
        ),
        (
            "set_trajectory_chirp",
            HostToMcu::SetTrajectory(Trajectory::Chirp {
                amplitude_deg: 10.0,
                f0_hz: 0.1,
                f1_hz: 2.0,
                duration_s: 20.0,
            }),
        ),
        (
            "begin_points",
            HostToMcu::BeginPoints {
                total_points: 126,
                duration_s: 6.3,
            },
        ),
        ("points_chunk_full", points_chunk(16, POINTS_PER_CHUNK)),
        ("points_chunk_last", points_chunk(112, 14)),
        ("arm", HostToMcu::Arm),
        ("start", HostToMcu::Start),
        ("stop", HostToMcu::Stop),
        ("abort", HostToMcu::Abort),
        (
            "heartbeat",
            HostToMcu::Heartbeat {
                host_time_us: 1_765_000_000_000_000,
                ack_mcu_time_us: 12_345_678,
            },
        ),
        ("estop", HostToMcu::EStop),
        ("estop_reset", HostToMcu::EStopReset),
        (
            "emulator_set_plant",
            HostToMcu::Emulator(E::SetPlant {
                load_kg: 3.0,
                disturbance_nm: 0.0,
            }),
        ),
        (
            "emulator_reset_plant",
            HostToMcu::Emulator(E::ResetPlant { seed: 42 }),
        ),
        (
            "emulator_fault_corrupt_frames",
            HostToMcu::Emulator(E::InjectFault(F::CorruptFrames { per_million: 1_000 })),
        ),
        (
            "emulator_fault_drop_frames",
            HostToMcu::Emulator(E::InjectFault(F::DropFrames { per_million: 500 })),
        ),
        (
            "emulator_fault_mcu_reset",
            HostToMcu::Emulator(E::InjectFault(F::McuReset)),
        ),
        (
            "emulator_fault_stuck_valve",
            HostToMcu::Emulator(E::InjectFault(F::StuckValve {
                side: Side::B,
                index: 1,
                open: true,
            })),
        ),
        (
            "emulator_fault_leaking_pma",
            HostToMcu::Emulator(E::InjectFault(F::LeakingPma {
                side: Side::A,
                index: 0,
                leak_orifice_mm: 0.3,
            })),
        ),
        (
            "emulator_fault_encoder_glitch",
            HostToMcu::Emulator(E::InjectFault(F::EncoderGlitch { counts: -50 })),
        ),
        (
            "emulator_fault_frozen_force_sensor",
            HostToMcu::Emulator(E::InjectFault(F::FrozenForceSensor)),
        ),
        (
            "emulator_fault_clear",
            HostToMcu::Emulator(E::InjectFault(F::ClearFaults)),
        ),
        (
            "configure_s_pma_simulation_gains",
            HostToMcu::Configure(Configure {
                mode: Mode::SPma,
                pmas_per_side: 1,
                gains: PidGains {
                    kp_pct_per_deg: 50.0,
                    ki_pct_per_deg_s: 0.0,
                    kd_pct_s_per_deg: 5.0,
                },
                error_band_deg: 2.0,
                ..paper_experiment_configure(1)
            }),
        ),
        ("points_chunk_empty", points_chunk(0, 0)),
        // The window-reopen rule (SPEC §7): with the MCU's 256-point buffer
        // full (its last `ChunkAck` said `next_offset: 256, window: 0`), the
        // host polls with an empty chunk at `next_offset`; the answer is
        // `chunk_ack_window_reopened`.
        ("points_chunk_poll", points_chunk(256, 0)),
    ]
}

/// MCU → host samples: every variant.
pub fn mcu_to_host_samples() -> [(&'static str, McuToHost); 28] {
    [
        (
            "hello_reply_virtual",
            McuToHost::HelloReply(HelloReply {
                protocol_version: PROTOCOL_VERSION,
                schema_fingerprint: SCHEMA_FINGERPRINT,
                firmware_name: truncated_string("ankle-emulator"),
                firmware_version: truncated_string("0.1.0"),
                capabilities: Capabilities {
                    pmas_per_side_max: 4,
                    encoder_counts_per_rev: COUNTS_PER_REV,
                    control_period_us: 1_000,
                    max_telemetry_hz: 1_000,
                    max_trajectory_points: 4_096,
                    is_virtual: true,
                },
            }),
        ),
        (
            "telemetry_running",
            McuToHost::Telemetry(running_telemetry()),
        ),
        (
            "telemetry_worst_case",
            McuToHost::Telemetry(worst_case_telemetry()),
        ),
        ("telemetry_zero", McuToHost::Telemetry(Telemetry::default())),
        (
            "state_running",
            McuToHost::State(StateChange {
                state: BenchState::Running,
                reason: Reason::HostCommand,
            }),
        ),
        (
            "fault_angle_limit",
            McuToHost::Fault(Fault {
                reason: Reason::AngleLimit,
                detail: 35_412,
            }),
        ),
        ("ack", McuToHost::Ack { seq: 7 }),
        (
            "nack_not_virtual",
            McuToHost::Nack {
                seq: 8,
                code: ErrorCode::NotVirtual,
            },
        ),
        (
            "chunk_ack",
            McuToHost::ChunkAck {
                seq: 9,
                next_offset: 32,
                window: 64,
            },
        ),
        (
            "run_finished",
            McuToHost::RunFinished {
                samples: 12_566,
                reason: Reason::TrajectoryDone,
            },
        ),
        (
            "log_info",
            McuToHost::Log {
                level: LogLevel::Info,
                text: truncated_string("recruited n_A=2 at t=1.002 s"),
            },
        ),
        (
            "plant_report",
            McuToHost::PlantReport(PlantReport {
                air_used_mg: 48_250,
                valve_switchings: 503,
            }),
        ),
        (
            "state_estop_latched",
            McuToHost::State(StateChange {
                state: BenchState::EStopLatched,
                reason: Reason::EStop,
            }),
        ),
        (
            "fault_heartbeat_lost",
            McuToHost::Fault(Fault {
                reason: Reason::HeartbeatLost,
                detail: 512,
            }),
        ),
        // One Nack per error code (`nack_not_virtual` above is the 14th).
        (
            "nack_bad_state",
            McuToHost::Nack {
                seq: 20,
                code: ErrorCode::BadState,
            },
        ),
        (
            "nack_bad_config",
            McuToHost::Nack {
                seq: 21,
                code: ErrorCode::BadConfig,
            },
        ),
        (
            "nack_bad_trajectory",
            McuToHost::Nack {
                seq: 22,
                code: ErrorCode::BadTrajectory,
            },
        ),
        (
            "nack_unsupported",
            McuToHost::Nack {
                seq: 23,
                code: ErrorCode::Unsupported,
            },
        ),
        (
            "nack_busy",
            McuToHost::Nack {
                seq: 24,
                code: ErrorCode::Busy,
            },
        ),
        (
            "nack_version_mismatch",
            McuToHost::Nack {
                seq: 25,
                code: ErrorCode::VersionMismatch,
            },
        ),
        (
            "nack_fingerprint_mismatch",
            McuToHost::Nack {
                seq: 26,
                code: ErrorCode::FingerprintMismatch,
            },
        ),
        (
            "nack_not_configured",
            McuToHost::Nack {
                seq: 27,
                code: ErrorCode::NotConfigured,
            },
        ),
        (
            "nack_no_trajectory",
            McuToHost::Nack {
                seq: 28,
                code: ErrorCode::NoTrajectory,
            },
        ),
        (
            "nack_chunk_out_of_order",
            McuToHost::Nack {
                seq: 29,
                code: ErrorCode::ChunkOutOfOrder,
            },
        ),
        (
            "nack_table_full",
            McuToHost::Nack {
                seq: 30,
                code: ErrorCode::TableFull,
            },
        ),
        (
            "nack_e_stop_latched",
            McuToHost::Nack {
                seq: 31,
                code: ErrorCode::EStopLatched,
            },
        ),
        (
            "nack_no_handshake",
            McuToHost::Nack {
                seq: 32,
                code: ErrorCode::NoHandshake,
            },
        ),
        // The answer to the poll `points_chunk_poll` (host vector 28, seq
        // 28 · 4099): the vertices before 256 were consumed, the window has
        // reopened by 16.
        (
            "chunk_ack_window_reopened",
            McuToHost::ChunkAck {
                seq: 114_772,
                next_offset: 256,
                window: 16,
            },
        ),
    ]
}
