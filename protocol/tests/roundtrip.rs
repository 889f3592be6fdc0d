//! Property tests: every message of both directions survives a frame round
//! trip bit for bit, and the frame obeys the framing rules.

use ankle_protocol::samples::truncated_string;
use ankle_protocol::*;
use proptest::prelude::*;
use serde::{Serialize, de::DeserializeOwned};

fn side() -> impl Strategy<Value = Side> {
    prop_oneof![Just(Side::A), Just(Side::B)]
}

fn reason() -> impl Strategy<Value = Reason> {
    use Reason::*;
    prop::sample::select(vec![
        None,
        HostCommand,
        TrajectoryDone,
        HostStop,
        HostAbort,
        EStop,
        EStopReset,
        HeartbeatLost,
        AngleLimit,
        PressureLimit,
        ForceLimit,
        SensorFault,
        InternalFault,
        McuReset,
        ConfigInvalid,
    ])
}

fn error_code() -> impl Strategy<Value = ErrorCode> {
    use ErrorCode::*;
    prop::sample::select(vec![
        BadState,
        BadConfig,
        BadTrajectory,
        NotVirtual,
        Unsupported,
        Busy,
        VersionMismatch,
        FingerprintMismatch,
        NotConfigured,
        NoTrajectory,
        ChunkOutOfOrder,
        TableFull,
        EStopLatched,
        NoHandshake,
    ])
}

fn bench_state() -> impl Strategy<Value = BenchState> {
    use BenchState::*;
    prop::sample::select(vec![
        Disarmed,
        Armed,
        Running,
        Stopping,
        SafeState,
        EStopLatched,
    ])
}

fn log_level() -> impl Strategy<Value = LogLevel> {
    use LogLevel::*;
    prop::sample::select(vec![Error, Warn, Info, Debug])
}

fn mode() -> impl Strategy<Value = Mode> {
    prop::sample::select(vec![Mode::SPma, Mode::DPma, Mode::MultiPma])
}

/// Any f32 bit pattern, NaNs and infinities included.
fn f32_bits() -> impl Strategy<Value = f32> {
    any::<u32>().prop_map(f32::from_bits)
}

fn configure() -> impl Strategy<Value = Configure> {
    let gains = (f32_bits(), f32_bits(), f32_bits()).prop_map(|(kp, ki, kd)| PidGains {
        kp_pct_per_deg: kp,
        ki_pct_per_deg_s: ki,
        kd_pct_s_per_deg: kd,
    });
    let limits = prop::array::uniform4(f32_bits()).prop_map(|l| SafetyLimits {
        angle_min_deg: l[0],
        angle_max_deg: l[1],
        pressure_max_mpa: l[2],
        force_max_n: l[3],
    });
    let actuator = (
        prop::array::uniform3(f32_bits()),
        prop::array::uniform5(f32_bits()),
        prop::array::uniform3(f32_bits()),
    )
        .prop_map(|(a, b, g)| ActuatorModel {
            a,
            b,
            supply_mpa: g[0],
            pulley_radius_m: g[1],
            pretension_mm: g[2],
        });
    let load = prop::array::uniform5(f32_bits()).prop_map(|l| LoadModel {
        foot_mass_kg: l[0],
        load_mass_kg: l[1],
        sole_distance_m: l[2],
        inertia_kgm2: l[3],
        damping_nms_per_rad: l[4],
    });
    (
        (mode(), any::<u8>(), gains, any::<u32>(), any::<u32>()),
        (any::<u16>(), f32_bits(), f32_bits(), limits, any::<u32>()),
        (actuator, load),
    )
        .prop_map(
            |((mode, n, gains, ctl, pwm), (div, band, margin, limits, hb), (actuator, load))| {
                Configure {
                    mode,
                    pmas_per_side: n,
                    controller: if n % 2 == 0 {
                        ControllerKind::Paper
                    } else {
                        ControllerKind::ModelBased
                    },
                    gains,
                    control_period_us: ctl,
                    pwm_period_us: pwm,
                    telemetry_divider: div,
                    error_band_deg: band,
                    recruitment_margin: margin,
                    limits,
                    heartbeat_timeout_ms: hb,
                    actuator,
                    load_model: load,
                }
            },
        )
}

fn trajectory() -> impl Strategy<Value = Trajectory> {
    let four = || prop::array::uniform4(f32_bits());
    prop_oneof![
        four().prop_map(|v| Trajectory::Sine {
            amplitude_deg: v[0],
            omega_rad_s: v[1],
            offset_deg: v[2],
            duration_s: v[3],
        }),
        four().prop_map(|v| Trajectory::Step {
            from_deg: v[0],
            to_deg: v[1],
            at_s: v[2],
            duration_s: v[3],
        }),
        four().prop_map(|v| Trajectory::Ramp {
            from_deg: v[0],
            to_deg: v[1],
            rate_deg_s: v[2],
            duration_s: v[3],
        }),
        four().prop_map(|v| Trajectory::Chirp {
            amplitude_deg: v[0],
            f0_hz: v[1],
            f1_hz: v[2],
            duration_s: v[3],
        }),
    ]
}

fn fault_injection() -> impl Strategy<Value = FaultInjection> {
    use FaultInjection::*;
    prop_oneof![
        any::<u32>().prop_map(|per_million| CorruptFrames { per_million }),
        any::<u32>().prop_map(|per_million| DropFrames { per_million }),
        Just(McuReset),
        (side(), any::<u8>(), any::<bool>()).prop_map(|(side, index, open)| StuckValve {
            side,
            index,
            open
        }),
        (side(), any::<u8>(), f32_bits()).prop_map(|(side, index, leak_orifice_mm)| {
            LeakingPma {
                side,
                index,
                leak_orifice_mm,
            }
        }),
        any::<i32>().prop_map(|counts| EncoderGlitch { counts }),
        Just(FrozenForceSensor),
        Just(ClearFaults),
    ]
}

fn emulator_command() -> impl Strategy<Value = EmulatorCommand> {
    prop_oneof![
        (f32_bits(), f32_bits()).prop_map(|(load_kg, disturbance_nm)| {
            EmulatorCommand::SetPlant {
                load_kg,
                disturbance_nm,
            }
        }),
        any::<u64>().prop_map(|seed| EmulatorCommand::ResetPlant { seed }),
        fault_injection().prop_map(EmulatorCommand::InjectFault),
    ]
}

fn points() -> impl Strategy<Value = heapless::Vec<TrajPoint, POINTS_PER_CHUNK>> {
    prop::collection::vec((any::<u32>(), any::<i32>()), 0..=POINTS_PER_CHUNK).prop_map(|v| {
        v.into_iter()
            .map(|(t_ms, angle_mdeg)| TrajPoint { t_ms, angle_mdeg })
            .collect()
    })
}

fn host_to_mcu() -> impl Strategy<Value = HostToMcu> {
    prop_oneof![
        (any::<u16>(), any::<u64>()).prop_map(|(protocol_version, schema_fingerprint)| {
            HostToMcu::Hello {
                protocol_version,
                schema_fingerprint,
            }
        }),
        configure().prop_map(HostToMcu::Configure),
        trajectory().prop_map(HostToMcu::SetTrajectory),
        (any::<u32>(), f32_bits()).prop_map(|(total_points, duration_s)| {
            HostToMcu::BeginPoints {
                total_points,
                duration_s,
            }
        }),
        (any::<u32>(), points())
            .prop_map(|(offset, points)| HostToMcu::PointsChunk { offset, points }),
        Just(HostToMcu::Arm),
        Just(HostToMcu::Start),
        Just(HostToMcu::Stop),
        Just(HostToMcu::Abort),
        (any::<u64>(), any::<u64>()).prop_map(|(host_time_us, ack_mcu_time_us)| {
            HostToMcu::Heartbeat {
                host_time_us,
                ack_mcu_time_us,
            }
        }),
        Just(HostToMcu::EStop),
        Just(HostToMcu::EStopReset),
        emulator_command().prop_map(HostToMcu::Emulator),
    ]
}

fn telemetry() -> impl Strategy<Value = Telemetry> {
    (
        (
            any::<u64>(),
            any::<u32>(),
            any::<i32>(),
            any::<i32>(),
            any::<i32>(),
        ),
        (
            any::<u16>(),
            any::<u16>(),
            any::<u8>(),
            any::<u8>(),
            any::<u8>(),
        ),
        (any::<u16>(), any::<u16>(), any::<u8>()),
    )
        .prop_map(
            |((t, s, enc, des, f), (pa, pb, vm, ra, rb), (da, db, flags))| Telemetry {
                mcu_time_us: t,
                sample_seq: s,
                encoder_counts: enc,
                desired_angle_mdeg: des,
                force_cn: f,
                pressure_a_kpa: pa,
                pressure_b_kpa: pb,
                valve_mask: vm,
                recruited_a: ra,
                recruited_b: rb,
                duty_a_permille: da,
                duty_b_permille: db,
                flags,
            },
        )
}

fn hello_reply() -> impl Strategy<Value = HelloReply> {
    (
        any::<u16>(),
        any::<u64>(),
        any::<String>(),
        any::<String>(),
        (
            any::<u8>(),
            any::<u32>(),
            any::<u32>(),
            any::<u32>(),
            any::<u32>(),
        ),
        any::<bool>(),
    )
        .prop_map(
            |(v, fp, name, version, (n, cpr, ctl, hz, pts), is_virtual)| HelloReply {
                protocol_version: v,
                schema_fingerprint: fp,
                firmware_name: truncated_string(&name),
                firmware_version: truncated_string(&version),
                capabilities: Capabilities {
                    pmas_per_side_max: n,
                    encoder_counts_per_rev: cpr,
                    control_period_us: ctl,
                    max_telemetry_hz: hz,
                    max_trajectory_points: pts,
                    is_virtual,
                },
            },
        )
}

fn mcu_to_host() -> impl Strategy<Value = McuToHost> {
    prop_oneof![
        hello_reply().prop_map(McuToHost::HelloReply),
        telemetry().prop_map(McuToHost::Telemetry),
        (bench_state(), reason())
            .prop_map(|(state, reason)| McuToHost::State(StateChange { state, reason })),
        (reason(), any::<i32>())
            .prop_map(|(reason, detail)| McuToHost::Fault(Fault { reason, detail })),
        any::<u32>().prop_map(|seq| McuToHost::Ack { seq }),
        (any::<u32>(), error_code()).prop_map(|(seq, code)| McuToHost::Nack { seq, code }),
        (any::<u32>(), any::<u32>(), any::<u16>()).prop_map(|(seq, next_offset, window)| {
            McuToHost::ChunkAck {
                seq,
                next_offset,
                window,
            }
        }),
        (any::<u32>(), reason())
            .prop_map(|(samples, reason)| McuToHost::RunFinished { samples, reason }),
        (log_level(), any::<String>()).prop_map(|(level, text)| McuToHost::Log {
            level,
            text: truncated_string(&text),
        }),
        (any::<u32>(), any::<u32>()).prop_map(|(air_used_mg, valve_switchings)| {
            McuToHost::PlantReport(PlantReport {
                air_used_mg,
                valve_switchings,
            })
        }),
    ]
}

/// Encode, check the framing rules, decode, and compare bit for bit (postcard
/// is injective, so equal payloads mean equal messages, NaN payloads included).
fn round_trip<M>(seq: u32, msg: M) -> Result<(), TestCaseError>
where
    M: Serialize + DeserializeOwned + std::fmt::Debug,
{
    let envelope = Envelope { seq, msg };
    let mut buf = [0u8; MAX_FRAME_LEN];
    let frame =
        encode_frame(&envelope, &mut buf).map_err(|e| TestCaseError::fail(e.to_string()))?;
    prop_assert!(frame.len() <= MAX_FRAME_LEN);
    prop_assert_eq!(frame.last(), Some(&0u8));
    prop_assert!(!frame[..frame.len() - 1].contains(&0));
    let original =
        postcard::to_stdvec(&envelope).map_err(|e| TestCaseError::fail(e.to_string()))?;

    let mut copy = frame.to_vec();
    let decoded: Envelope<M> =
        decode_frame(&mut copy).map_err(|e| TestCaseError::fail(e.to_string()))?;
    let again = postcard::to_stdvec(&decoded).map_err(|e| TestCaseError::fail(e.to_string()))?;
    prop_assert_eq!(again, original);

    // The streaming decoder agrees with the one-shot one.
    let mut decoder = FrameDecoder::<M>::new();
    let mut got = Vec::new();
    decoder.push(frame, |e| got.push(e));
    prop_assert_eq!(got.len(), 1);
    prop_assert_eq!(decoder.counters().frames_ok, 1);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2_000))]

    #[test]
    fn host_to_mcu_round_trips(seq in any::<u32>(), msg in host_to_mcu()) {
        round_trip(seq, msg)?;
    }

    #[test]
    fn mcu_to_host_round_trips(seq in any::<u32>(), msg in mcu_to_host()) {
        round_trip(seq, msg)?;
    }

    #[test]
    fn every_telemetry_frame_is_at_most_48_bytes_for_plausible_values(
        t in 0u64..=86_400_000_000, s in 0u32..=86_400_000,
        enc in -2_000i32..=2_000, des in -90_000i32..=90_000, f in -100_000i32..=100_000,
        pa in 0u16..=1_000, pb in 0u16..=1_000, vm in any::<u8>(),
        ra in 0u8..=4, rb in 0u8..=4, da in 0u16..=1_000, db in 0u16..=1_000, flags in any::<u8>(),
        seq in any::<u32>(),
    ) {
        let tel = Telemetry {
            mcu_time_us: t, sample_seq: s, encoder_counts: enc, desired_angle_mdeg: des,
            force_cn: f, pressure_a_kpa: pa, pressure_b_kpa: pb, valve_mask: vm,
            recruited_a: ra, recruited_b: rb, duty_a_permille: da, duty_b_permille: db, flags,
        };
        let mut buf = [0u8; MAX_FRAME_LEN];
        let frame = encode_frame(&Envelope { seq, msg: McuToHost::Telemetry(tel) }, &mut buf)
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert!(frame.len() <= 48, "{} bytes", frame.len());
    }
}
