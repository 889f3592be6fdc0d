//! Version/fingerprint/handshake, unit helpers, enum wire bytes, validation.

use ankle_protocol::samples::{paper_experiment_configure, running_telemetry};
use ankle_protocol::*;
use postcard_schema::Schema;
use postcard_schema::key::hash::fnv1a64::hash_ty_path;

/// The fingerprint of this schema, also quoted in SPEC.md. If this test fails
/// you changed the wire schema: bump `PROTOCOL_VERSION` if the meaning
/// changed, update this literal and SPEC.md, and regenerate the vectors.
#[test]
fn schema_fingerprint_is_the_documented_value() {
    assert_eq!(SCHEMA_FINGERPRINT, 0x6e12_8d72_c7d6_8024);
    let spec = include_str!("../SPEC.md");
    assert!(
        spec.contains("0x6e128d72c7d68024"),
        "SPEC.md must quote the fingerprint"
    );
}

#[allow(dead_code)]
mod original {
    use super::Schema;
    #[derive(Schema)]
    pub struct Sample {
        pub encoder_counts: i32,
        pub force_cn: i32,
    }
}
#[allow(dead_code)]
mod renamed {
    use super::Schema;
    #[derive(Schema)]
    pub struct Sample {
        pub encoder_counts: i32,
        pub force_mn: i32,
    }
}
#[allow(dead_code)]
mod retyped {
    use super::Schema;
    #[derive(Schema)]
    pub struct Sample {
        pub encoder_counts: i32,
        pub force_cn: i64,
    }
}
#[allow(dead_code)]
mod reordered {
    use super::Schema;
    #[derive(Schema)]
    pub struct Sample {
        pub force_cn: i32,
        pub encoder_counts: i32,
    }
}

#[test]
fn the_fingerprint_method_sees_renames_retypes_and_reorders() {
    let h = |x: [u8; 8]| u64::from_le_bytes(x);
    let base = h(hash_ty_path::<original::Sample>("salt"));
    assert_ne!(base, h(hash_ty_path::<renamed::Sample>("salt")));
    assert_ne!(base, h(hash_ty_path::<retyped::Sample>("salt")));
    assert_ne!(base, h(hash_ty_path::<reordered::Sample>("salt")));
    assert_ne!(base, h(hash_ty_path::<original::Sample>("other salt")));
    assert_eq!(base, h(hash_ty_path::<original::Sample>("salt")));
}

#[test]
fn handshake_accepts_only_identical_version_and_fingerprint() {
    assert_eq!(
        check_handshake(PROTOCOL_VERSION, SCHEMA_FINGERPRINT),
        Ok(())
    );
    let err = check_handshake(PROTOCOL_VERSION + 1, 0xdead_beef).expect_err("must refuse");
    assert!(err.version_differs());
    let text = err.to_string();
    for needle in [
        format!("version {PROTOCOL_VERSION}"),
        format!("version {}", PROTOCOL_VERSION + 1),
        format!("{SCHEMA_FINGERPRINT:#018x}"),
        "0x00000000deadbeef".to_owned(),
    ] {
        assert!(text.contains(&needle), "{text:?} lacks {needle:?}");
    }
    let err = check_handshake(PROTOCOL_VERSION, SCHEMA_FINGERPRINT ^ 1).expect_err("refuse");
    assert!(!err.version_differs());
    match HostToMcu::hello() {
        HostToMcu::Hello {
            protocol_version,
            schema_fingerprint,
        } => assert_eq!(
            check_handshake(protocol_version, schema_fingerprint),
            Ok(())
        ),
        other => panic!("hello() gave {other:?}"),
    }
}

fn one_byte<T: serde::Serialize>(value: &T) -> Vec<u8> {
    postcard::to_stdvec(value).expect("serialises")
}

#[test]
fn unit_enums_travel_as_their_discriminant_byte() {
    assert_eq!(one_byte(&ControllerKind::Paper), vec![0]);
    assert_eq!(one_byte(&ControllerKind::ModelBased), vec![1]);
    use Reason::*;
    for r in [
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
    ] {
        assert_eq!(one_byte(&r), vec![r as u8], "{r:?}");
    }
    use ErrorCode as E;
    for c in [
        E::BadState,
        E::BadConfig,
        E::BadTrajectory,
        E::NotVirtual,
        E::Unsupported,
        E::Busy,
        E::VersionMismatch,
        E::FingerprintMismatch,
        E::NotConfigured,
        E::NoTrajectory,
        E::ChunkOutOfOrder,
        E::TableFull,
        E::EStopLatched,
    ] {
        assert_eq!(one_byte(&c), vec![c as u8], "{c:?}");
    }
    use BenchState as B;
    for s in [
        B::Disarmed,
        B::Armed,
        B::Running,
        B::Stopping,
        B::SafeState,
        B::EStopLatched,
    ] {
        assert_eq!(one_byte(&s), vec![s as u8], "{s:?}");
    }
    use LogLevel as L;
    for l in [L::Error, L::Warn, L::Info, L::Debug] {
        assert_eq!(one_byte(&l), vec![l as u8], "{l:?}");
    }
}

#[test]
fn telemetry_helpers_convert_units() {
    let t = Telemetry {
        encoder_counts: 2_500, // quarter turn
        desired_angle_mdeg: 91_500,
        force_cn: -12_345,
        pressure_a_kpa: 400,
        pressure_b_kpa: 25,
        duty_a_permille: 875,
        duty_b_permille: 0,
        mcu_time_us: 1_500_000,
        valve_mask: valve_bit(Side::A, 1) | valve_bit(Side::B, 3),
        flags: StateFlags::ARMED | StateFlags::RUNNING,
        ..Telemetry::default()
    };
    assert_eq!(COUNTS_PER_REV, 10_000);
    assert!((t.angle_deg() - 90.0).abs() < 1e-12);
    assert!((t.desired_deg() - 91.5).abs() < 1e-12);
    assert!((t.error_deg() - 1.5).abs() < 1e-12);
    assert!((t.force_n() + 123.45).abs() < 1e-12);
    assert!((t.pressure_a_mpa() - 0.4).abs() < 1e-12);
    assert!((t.pressure_b_mpa() - 0.025).abs() < 1e-12);
    assert!((t.duty_a() - 0.875).abs() < 1e-12);
    assert!((t.mcu_time_s() - 1.5).abs() < 1e-12);
    assert_eq!(t.valve_mask, 0b1000_0010);
    assert!(t.valve_open(Side::A, 1) && t.valve_open(Side::B, 3));
    assert!(!t.valve_open(Side::A, 0) && !t.valve_open(Side::B, 1));
    assert!(!t.valve_open(Side::A, 9));
    assert!(t.state_flags().contains(StateFlags::RUNNING));
    assert!(!t.state_flags().contains(StateFlags::FAULT));
}

#[test]
fn unit_conversions_round_and_saturate() {
    assert_eq!(deg_to_counts(90.0), 2_500);
    assert_eq!(deg_to_counts(-0.018), -1); // half a count rounds away from 0
    assert_eq!(deg_to_counts(f64::NAN), 0);
    assert_eq!(deg_to_mdeg(-20.0004), -20_000);
    assert_eq!(deg_to_mdeg(1e12), i32::MAX);
    assert_eq!(n_to_cn(152.106), 15_211);
    assert_eq!(n_to_cn(-0.004), 0);
    assert_eq!(mpa_to_kpa(0.4), 400);
    assert_eq!(mpa_to_kpa(-0.1), 0);
    assert_eq!(mpa_to_kpa(1e9), u16::MAX);
    assert_eq!(mpa_to_kpa(f64::NAN), 0);
    assert!((counts_to_deg(-10_000) + 360.0).abs() < 1e-12);
    assert_eq!(running_telemetry().encoder_counts, deg_to_counts(18.72));
}

#[test]
fn configure_validation() {
    assert_eq!(paper_experiment_configure(4).validate(), Ok(()));
    assert_eq!(paper_experiment_configure(2).validate(), Ok(()));
    let bad_n = paper_experiment_configure(5).validate();
    assert!(matches!(
        bad_n,
        Err(ConfigError::PmaCount {
            pmas_per_side: 5,
            ..
        })
    ));
    let s_pma_with_two = Configure {
        mode: Mode::SPma,
        ..paper_experiment_configure(2)
    };
    assert!(s_pma_with_two.validate().is_err());
    let odd_pwm = Configure {
        pwm_period_us: 50_500,
        ..paper_experiment_configure(4)
    };
    assert!(matches!(
        odd_pwm.validate(),
        Err(ConfigError::Periods {
            pwm_period_us: 50_500,
            ..
        })
    ));
    let ratio_one = Configure {
        pwm_period_us: 1_000,
        ..paper_experiment_configure(4)
    };
    assert!(
        matches!(ratio_one.validate(), Err(ConfigError::Periods { .. })),
        "a PWM period of one control period has no duty resolution"
    );
    let mut nan_gain = paper_experiment_configure(4);
    nan_gain.gains.kp_pct_per_deg = f32::NAN;
    assert_eq!(
        nan_gain.validate(),
        Err(ConfigError::NotFinite {
            field: "gains.kp_pct_per_deg"
        })
    );
    let mut negative_gain = paper_experiment_configure(4);
    negative_gain.gains.kd_pct_s_per_deg = -1.0;
    assert_eq!(
        negative_gain.validate(),
        Err(ConfigError::OutOfRange {
            field: "gains.kd_pct_s_per_deg"
        })
    );
    let mut empty = paper_experiment_configure(4);
    empty.limits.angle_min_deg = empty.limits.angle_max_deg;
    assert_eq!(empty.validate(), Err(ConfigError::AngleLimits));
    let mut no_inertia = paper_experiment_configure(4);
    no_inertia.load_model.inertia_kgm2 = 0.0;
    assert_eq!(
        no_inertia.validate(),
        Err(ConfigError::OutOfRange {
            field: "load_model.inertia_kgm2"
        })
    );
    let no_telemetry = Configure {
        telemetry_divider: 0,
        ..paper_experiment_configure(4)
    };
    assert_eq!(no_telemetry.validate(), Err(ConfigError::TelemetryDivider));
}

#[test]
fn seq_counter_numbers_envelopes_and_wraps() {
    let mut c = SeqCounter::new();
    assert_eq!(c.envelope(HostToMcu::Arm).seq, 0);
    assert_eq!(c.envelope(HostToMcu::Start).seq, 1);
    assert_eq!(c.peek(), 2);
    let mut t = SeqTracker::default();
    assert_eq!(t.observe(u32::MAX), SeqEvent::InOrder);
    assert_eq!(t.observe(0), SeqEvent::InOrder);
    assert_eq!(t.observe(3), SeqEvent::Gap { missing: 2 });
    assert_eq!(t.observe(3), SeqEvent::Duplicate);
    // A swapped pair: 5 before 4 is a gap filled late, not a loss or a restart.
    assert_eq!(t.observe(5), SeqEvent::Gap { missing: 1 });
    assert_eq!(t.observe(4), SeqEvent::Late);
    assert_eq!(t.observe(4), SeqEvent::Duplicate);
    assert_eq!(t.observe(6), SeqEvent::InOrder);
    // Far back: the peer restarted.
    assert_eq!(t.observe(1_000), SeqEvent::Gap { missing: 993 });
    assert_eq!(t.observe(0), SeqEvent::Backwards);
    assert_eq!(t.observe(1), SeqEvent::InOrder);
}

#[test]
fn encode_reports_a_small_buffer() {
    let mut small = [0u8; 8];
    let env = Envelope {
        seq: 1,
        msg: McuToHost::Telemetry(running_telemetry()),
    };
    assert_eq!(encode_frame(&env, &mut small), Err(FrameError::BufferFull));
}

#[test]
fn link_counters_serialise_as_plain_json() {
    let counters = LinkCounters {
        crc_errors: 3,
        ..LinkCounters::default()
    };
    let json = serde_json::to_value(counters).expect("json");
    assert_eq!(json["crc_errors"], 3);
    assert_eq!(json["frames_ok"], 0);
}

fn frame_len(msg: McuToHost, seq: u32) -> usize {
    let mut buf = [0u8; MAX_FRAME_LEN];
    encode_frame(&Envelope { seq, msg }, &mut buf)
        .expect("encodes")
        .len()
}

/// SPEC.md §8 quotes the measured frame sizes and the rates they allow.
#[test]
fn spec_rate_table_matches_the_measured_frame_sizes() {
    use ankle_protocol::samples::{WORST_CASE_SEQ, worst_case_telemetry};
    let typical = frame_len(McuToHost::Telemetry(running_telemetry()), 4_099);
    let worst = frame_len(McuToHost::Telemetry(worst_case_telemetry()), WORST_CASE_SEQ);
    let spec = include_str!("../SPEC.md");
    assert!(
        spec.contains(&format!("**{typical} bytes** for a typical")),
        "{typical}"
    );
    assert!(
        spec.contains(&format!("**{worst} bytes** for the worst")),
        "{worst}"
    );
    for baud in [115_200u32, 460_800, 921_600] {
        let bytes_per_s = baud / 10; // 8N1: start + 8 data + stop
        let row = format!(
            "| {baud} | {bytes_per_s} | {} | {} |",
            bytes_per_s / typical as u32,
            bytes_per_s / worst as u32
        );
        assert!(spec.contains(&row), "SPEC.md lacks {row:?}");
    }
}

#[test]
fn worst_case_frame_bounds_are_quoted_in_the_spec() {
    let spec = include_str!("../SPEC.md");
    for (name, value) in [
        ("HOST_TO_MCU_MAX_FRAME_LEN", HOST_TO_MCU_MAX_FRAME_LEN),
        ("MCU_TO_HOST_MAX_FRAME_LEN", MCU_TO_HOST_MAX_FRAME_LEN),
    ] {
        let quoted = format!("`{name}` = {value}");
        assert!(spec.contains(&quoted), "SPEC.md lacks {quoted:?}");
        assert!(value <= MAX_FRAME_LEN);
    }
}
