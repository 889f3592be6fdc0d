//! The virtual MCU behind the protocol: handshake, command replies, run
//! lifecycle, safety and fault injection.

mod common;

use ankle_emulator::offline::plant_params;
use ankle_emulator::{Outgoing, VirtualBench};
use ankle_profile::{BenchProfile, GainSet, TrajectorySpec};
use ankle_protocol::{
    BenchState, EmulatorCommand, ErrorCode, FaultInjection, HostToMcu, McuToHost, PROTOCOL_VERSION,
    Reason, SCHEMA_FINGERPRINT, Side, StateChange,
};

struct Rig {
    bench: VirtualBench,
    profile: BenchProfile,
    seq: u32,
}

impl Rig {
    /// A virtual MCU after power-up, before any `Hello`.
    fn unconnected() -> Self {
        let profile = common::profile("multi-pma-4");
        let bench = VirtualBench::new(plant_params(&profile), 1).expect("bench");
        Self {
            bench,
            profile,
            seq: 0,
        }
    }

    /// A virtual MCU the host has shaken hands with (`Hello` was seq 0).
    fn new() -> Self {
        let mut rig = Self::unconnected();
        let out = rig.send(HostToMcu::hello());
        assert!(
            matches!(out.as_slice(), [McuToHost::HelloReply(_)]),
            "{out:?}"
        );
        rig
    }

    fn send_enveloped(&mut self, msg: HostToMcu) -> Outgoing {
        let mut out = Vec::new();
        self.bench.handle(self.seq, &msg, &mut out);
        self.seq += 1;
        out
    }

    fn send(&mut self, msg: HostToMcu) -> Vec<McuToHost> {
        self.send_enveloped(msg)
            .into_iter()
            .map(|e| e.msg)
            .collect()
    }

    /// Send and expect `Ack` as the first reply.
    fn ack(&mut self, msg: HostToMcu) -> Vec<McuToHost> {
        let seq = self.seq;
        let out = self.send(msg.clone());
        assert_eq!(
            out.first(),
            Some(&McuToHost::Ack { seq }),
            "{msg:?} → {out:?}"
        );
        out
    }

    fn steps(&mut self, n: usize) -> Vec<McuToHost> {
        let mut out = Vec::new();
        for _ in 0..n {
            self.bench.step(&mut out);
        }
        out.into_iter().map(|e| e.msg).collect()
    }

    /// Configured, plant reset, trajectory loaded, armed and started.
    fn start(&mut self, duration_s: f64) {
        let configure = self.profile.to_configure(GainSet::Experiment);
        self.ack(HostToMcu::Configure(configure));
        self.ack(HostToMcu::Emulator(EmulatorCommand::ResetPlant { seed: 1 }));
        let t = TrajectorySpec::parse("sine:20:1")
            .and_then(|t| t.to_trajectory(duration_s))
            .expect("trajectory");
        self.ack(HostToMcu::SetTrajectory(t));
        self.ack(HostToMcu::Arm);
        self.ack(HostToMcu::Start);
    }

    fn heartbeat(&mut self) {
        let ack_mcu_time_us = self.bench.mcu_time_us();
        self.ack(HostToMcu::Heartbeat {
            host_time_us: 0,
            ack_mcu_time_us,
        });
    }
}

fn states(out: &[McuToHost]) -> Vec<StateChange> {
    out.iter()
        .filter_map(|m| match m {
            McuToHost::State(s) => Some(*s),
            _ => None,
        })
        .collect()
}

fn run_finished(out: &[McuToHost]) -> Option<(u32, Reason)> {
    out.iter().find_map(|m| match m {
        McuToHost::RunFinished { samples, reason } => Some((*samples, *reason)),
        _ => None,
    })
}

#[test]
fn hello_is_answered_as_a_virtual_mcu_and_a_wrong_fingerprint_is_refused() {
    let mut rig = Rig::unconnected();
    let out = rig.send(HostToMcu::Hello {
        protocol_version: PROTOCOL_VERSION,
        schema_fingerprint: SCHEMA_FINGERPRINT,
    });
    match out.as_slice() {
        [McuToHost::HelloReply(r)] => {
            assert!(r.capabilities.is_virtual);
            assert_eq!(r.schema_fingerprint, SCHEMA_FINGERPRINT);
        }
        other => panic!("{other:?}"),
    }
    let out = rig.send(HostToMcu::Hello {
        protocol_version: PROTOCOL_VERSION,
        schema_fingerprint: SCHEMA_FINGERPRINT ^ 1,
    });
    assert_eq!(
        out,
        vec![McuToHost::Nack {
            seq: 1,
            code: ErrorCode::FingerprintMismatch
        }]
    );
}

#[test]
fn commands_out_of_order_are_refused_with_their_code() {
    let mut rig = Rig::new();
    let nack = |out: &[McuToHost]| match out {
        [McuToHost::Nack { code, .. }] => Some(*code),
        _ => None,
    };
    assert_eq!(
        nack(&rig.send(HostToMcu::Arm)),
        Some(ErrorCode::NotConfigured)
    );
    let t = TrajectorySpec::parse("sine:20:1")
        .and_then(|t| t.to_trajectory(1.0))
        .expect("trajectory");
    assert_eq!(
        nack(&rig.send(HostToMcu::SetTrajectory(t))),
        Some(ErrorCode::NotConfigured)
    );
    assert_eq!(nack(&rig.send(HostToMcu::Start)), Some(ErrorCode::BadState));
    rig.ack(HostToMcu::Configure(
        rig.profile.to_configure(GainSet::Experiment),
    ));
    assert_eq!(
        nack(&rig.send(HostToMcu::Arm)),
        Some(ErrorCode::NoTrajectory)
    );
    // A trajectory beyond the profile's angle limits is refused.
    let too_far = TrajectorySpec::parse("sine:80:1")
        .and_then(|t| t.to_trajectory(1.0))
        .expect("trajectory");
    assert_eq!(
        nack(&rig.send(HostToMcu::SetTrajectory(too_far))),
        Some(ErrorCode::BadTrajectory)
    );
}

#[test]
fn a_run_streams_telemetry_and_ends_with_plant_report_and_run_finished() {
    let mut rig = Rig::new();
    rig.start(0.5);
    let mut out = Vec::new();
    for _ in 0..12 {
        out.extend(rig.steps(50));
        rig.heartbeat();
    }
    let telemetry = out
        .iter()
        .filter(|m| matches!(m, McuToHost::Telemetry(_)))
        .count();
    assert!(telemetry >= 500, "{telemetry} samples");
    let (samples, reason) = run_finished(&out).expect("run finished");
    assert_eq!(reason, Reason::TrajectoryDone);
    assert_eq!(samples, 500, "0.5 s at 1 kHz");
    let report = out
        .iter()
        .position(|m| matches!(m, McuToHost::PlantReport(_)));
    let finished = out
        .iter()
        .position(|m| matches!(m, McuToHost::RunFinished { .. }));
    assert!(report < finished, "PlantReport precedes RunFinished");
    match out[report.expect("plant report")] {
        McuToHost::PlantReport(r) => assert!(r.air_used_mg > 0 && r.valve_switchings > 0, "{r:?}"),
        _ => unreachable!(),
    }
    assert!(!rig.bench.run_in_progress());
}

#[test]
fn abort_mid_run_reaches_the_safe_state_with_its_reason() {
    let mut rig = Rig::new();
    rig.start(10.0);
    rig.steps(300);
    let out = rig.ack(HostToMcu::Abort);
    assert_eq!(
        states(&out),
        vec![StateChange {
            state: BenchState::SafeState,
            reason: Reason::HostAbort
        }]
    );
    assert_eq!(run_finished(&out).map(|r| r.1), Some(Reason::HostAbort));
    // All valves closed from the next period on.
    let after = rig.steps(5);
    for m in &after {
        if let McuToHost::Telemetry(t) = m {
            assert_eq!(t.valve_mask, 0, "{t:?}");
        }
    }
}

#[test]
fn a_silent_host_trips_the_watchdog_in_bench_time() {
    let mut rig = Rig::new();
    rig.start(10.0);
    let timeout_ms = rig.profile.control.heartbeat_timeout_ms as usize;
    let out = rig.steps(timeout_ms + 10);
    let fault = out.iter().find_map(|m| match m {
        McuToHost::Fault(f) => Some(*f),
        _ => None,
    });
    assert_eq!(
        fault.map(|f| f.reason),
        Some(Reason::HeartbeatLost),
        "{out:?}"
    );
    assert_eq!(run_finished(&out).map(|r| r.1), Some(Reason::HeartbeatLost));
    assert_eq!(rig.bench.state(), ankle_firmware::BenchState::SafeState);
}

#[test]
fn e_stop_latches_until_reset() {
    let mut rig = Rig::new();
    rig.start(10.0);
    rig.steps(100);
    let out = rig.ack(HostToMcu::EStop);
    assert_eq!(run_finished(&out).map(|r| r.1), Some(Reason::EStop));
    let out = rig.send(HostToMcu::Arm);
    assert!(
        matches!(
            out.as_slice(),
            [McuToHost::Nack {
                code: ErrorCode::EStopLatched,
                ..
            }]
        ),
        "{out:?}"
    );
    let out = rig.ack(HostToMcu::EStopReset);
    assert_eq!(states(&out)[0].state, BenchState::Disarmed);
}

#[test]
fn reset_plant_is_refused_during_a_run() {
    let mut rig = Rig::new();
    rig.start(10.0);
    let out = rig.send(HostToMcu::Emulator(EmulatorCommand::ResetPlant { seed: 2 }));
    assert!(
        matches!(
            out.as_slice(),
            [McuToHost::Nack {
                code: ErrorCode::BadState,
                ..
            }]
        ),
        "{out:?}"
    );
}

#[test]
fn link_faults_are_stored_for_the_link_layer_and_cleared() {
    let mut rig = Rig::new();
    rig.ack(HostToMcu::Emulator(EmulatorCommand::InjectFault(
        FaultInjection::CorruptFrames {
            per_million: 10_000,
        },
    )));
    rig.ack(HostToMcu::Emulator(EmulatorCommand::InjectFault(
        FaultInjection::DropFrames { per_million: 5 },
    )));
    let f = rig.bench.link_faults();
    assert_eq!((f.corrupt_per_million, f.drop_per_million), (10_000, 5));
    rig.ack(HostToMcu::Emulator(EmulatorCommand::InjectFault(
        FaultInjection::ClearFaults,
    )));
    assert_eq!(rig.bench.link_faults(), Default::default());
}

#[test]
fn an_encoder_glitch_is_caught_as_a_sensor_fault() {
    let mut rig = Rig::new();
    rig.start(10.0);
    rig.steps(200);
    rig.heartbeat();
    rig.ack(HostToMcu::Emulator(EmulatorCommand::InjectFault(
        FaultInjection::EncoderGlitch { counts: 2_000 },
    )));
    let out = rig.steps(2);
    assert_eq!(
        run_finished(&out).map(|r| r.1),
        Some(Reason::SensorFault),
        "{out:?}"
    );
}

#[test]
fn a_valve_stuck_open_inflates_its_pma_while_the_bench_is_idle() {
    let mut rig = Rig::new();
    rig.ack(HostToMcu::Emulator(EmulatorCommand::InjectFault(
        FaultInjection::StuckValve {
            side: Side::A,
            index: 0,
            open: true,
        },
    )));
    rig.steps(200);
    let p = rig.bench.plant().pma_pressure_mpa(ankle_model::Side::A, 0);
    assert!(p > 0.3, "stuck-open PMA at {p} MPa");
    let out = rig.send(HostToMcu::Emulator(EmulatorCommand::InjectFault(
        FaultInjection::StuckValve {
            side: Side::B,
            index: 7,
            open: false,
        },
    )));
    assert!(
        matches!(out.as_slice(), [McuToHost::Nack { .. }]),
        "index 7 refused: {out:?}"
    );
}

#[test]
fn mcu_reset_comes_back_disarmed_with_its_clock_from_zero() {
    let mut rig = Rig::new();
    rig.start(10.0);
    rig.steps(250);
    let out = rig.ack(HostToMcu::Emulator(EmulatorCommand::InjectFault(
        FaultInjection::McuReset,
    )));
    assert_eq!(
        states(&out),
        vec![StateChange {
            state: BenchState::Disarmed,
            reason: Reason::McuReset
        }]
    );
    assert_eq!(rig.bench.mcu_time_us(), 0);
    assert!(rig.bench.bench_time_us() > 0);
    assert!(
        rig.send(HostToMcu::Arm).is_empty(),
        "a reset MCU waits for a new handshake"
    );
    rig.send(HostToMcu::hello());
    let out = rig.send(HostToMcu::Arm);
    assert!(
        matches!(
            out.as_slice(),
            [McuToHost::Nack {
                code: ErrorCode::NotConfigured,
                ..
            }]
        ),
        "not configured after reset: {out:?}"
    );
}

#[test]
fn set_plant_changes_the_load_and_rejects_a_negative_one() {
    let mut rig = Rig::new();
    rig.ack(HostToMcu::Emulator(EmulatorCommand::SetPlant {
        load_kg: 5.0,
        disturbance_nm: 0.1,
    }));
    assert_eq!(rig.bench.plant().params().ankle.load_mass_kg, 5.0);
    let out = rig.send(HostToMcu::Emulator(EmulatorCommand::SetPlant {
        load_kg: -1.0,
        disturbance_nm: 0.0,
    }));
    assert!(matches!(
        out.as_slice(),
        [McuToHost::Nack {
            code: ErrorCode::BadConfig,
            ..
        }]
    ));
    assert_eq!(rig.bench.plant().params().ankle.load_mass_kg, 5.0);
}

#[test]
fn a_leaking_pma_holds_less_pressure_than_a_tight_one() {
    let stuck_open = |rig: &mut Rig, index| {
        rig.ack(HostToMcu::Emulator(EmulatorCommand::InjectFault(
            FaultInjection::StuckValve {
                side: Side::A,
                index,
                open: true,
            },
        )));
    };
    let mut rig = Rig::new();
    stuck_open(&mut rig, 0);
    stuck_open(&mut rig, 1);
    rig.ack(HostToMcu::Emulator(EmulatorCommand::InjectFault(
        FaultInjection::LeakingPma {
            side: Side::A,
            index: 1,
            leak_orifice_mm: 0.8,
        },
    )));
    rig.steps(500);
    let plant = rig.bench.plant();
    let (tight, leaky) = (
        plant.pma_pressure_mpa(ankle_model::Side::A, 0),
        plant.pma_pressure_mpa(ankle_model::Side::A, 1),
    );
    assert!(
        tight > 0.35 && leaky < tight - 0.02,
        "tight {tight} MPa, leaky {leaky} MPa"
    );
}

#[test]
fn a_frozen_force_sensor_repeats_its_reading_while_the_plant_moves() {
    let mut rig = Rig::new();
    rig.start(10.0);
    rig.steps(300);
    rig.heartbeat();
    rig.ack(HostToMcu::Emulator(EmulatorCommand::InjectFault(
        FaultInjection::FrozenForceSensor,
    )));
    let out = rig.steps(200);
    let forces: Vec<i32> = out
        .iter()
        .filter_map(|m| match m {
            McuToHost::Telemetry(t) => Some(t.force_cn),
            _ => None,
        })
        .collect();
    assert!(forces.len() >= 190);
    assert!(
        forces.iter().all(|f| *f == forces[0]),
        "frozen reading changed"
    );
    let true_force = rig.bench.plant().net_tendon_force_n();
    assert!(
        (true_force - f64::from(forces[0]) / 100.0).abs() > 0.5,
        "plant force {true_force} N"
    );
}

#[test]
fn nothing_is_answered_before_the_handshake_and_everything_is_refused_after_a_bad_one() {
    let mut rig = Rig::unconnected();
    let configure = rig.profile.to_configure(GainSet::Experiment);
    assert!(rig.send(HostToMcu::Configure(configure)).is_empty());
    assert!(rig.send(HostToMcu::Arm).is_empty());
    assert!(
        rig.steps(20).is_empty(),
        "no telemetry before the handshake"
    );
    assert_eq!(rig.bench.mcu().ignored_before_handshake(), 2);
    let out = rig.send(HostToMcu::Hello {
        protocol_version: PROTOCOL_VERSION,
        schema_fingerprint: SCHEMA_FINGERPRINT ^ 1,
    });
    assert!(matches!(
        out.as_slice(),
        [McuToHost::Nack {
            code: ErrorCode::FingerprintMismatch,
            ..
        }]
    ));
    let out = rig.send(HostToMcu::Configure(configure));
    assert_eq!(
        out,
        vec![McuToHost::Nack {
            seq: 3,
            code: ErrorCode::NoHandshake
        }]
    );
    assert!(matches!(
        rig.send(HostToMcu::hello()).as_slice(),
        [McuToHost::HelloReply(_)]
    ));
    assert_eq!(
        rig.send(HostToMcu::Configure(configure)),
        vec![McuToHost::Ack { seq: 5 }]
    );
}

#[test]
fn an_mcu_reset_restarts_the_envelope_sequence_and_needs_a_new_handshake() {
    let mut rig = Rig::new();
    rig.steps(5);
    let out = rig.send_enveloped(HostToMcu::Emulator(EmulatorCommand::InjectFault(
        FaultInjection::McuReset,
    )));
    let last = out.last().expect("reset announced");
    assert_eq!(last.seq, 0, "{out:?}");
    assert_eq!(
        last.msg,
        McuToHost::State(StateChange {
            state: BenchState::Disarmed,
            reason: Reason::McuReset
        })
    );
    assert!(rig.steps(5).is_empty(), "silent until a new Hello");
    assert!(rig.send(HostToMcu::Arm).is_empty());
    let out = rig.send_enveloped(HostToMcu::hello());
    assert_eq!(out.first().map(|e| e.seq), Some(1));
}
