//! Two executions of the protocol's one state function must agree step for
//! step: random command sequences go to the firmware's `wire::Mcu` and to
//! the e2e tests' fake MCU (`ankle_e2e::fake_mcu::InProcess`); at every step
//! each is checked against `ankle_protocol::contract::decide`
//! (`conformance::check_command`), and the two must have sent the same
//! messages (a `ChunkAck`'s window aside: the buffers differ) and be in the
//! same state.

use ankle_e2e::fake_mcu::{InProcess, Script};
use ankle_firmware::wire::{Identity, Mcu};
use ankle_firmware::{ControlConfig, Mode};
use ankle_protocol::conformance::check_command;
use ankle_protocol::{
    Envelope, HostToMcu, McuToHost, PROTOCOL_VERSION, SCHEMA_FINGERPRINT, TrajPoint, Trajectory,
};
use proptest::prelude::*;

#[derive(Debug, Clone)]
enum Op {
    Hello { good: bool },
    Configure,
    SetTrajectory,
    BeginPoints { total: u32 },
    PointsChunk { offset: u32, len: usize },
    Arm,
    Start,
    Stop,
    Abort,
    Heartbeat,
    EStop,
    EStopReset,
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        4 => Just(Op::Hello { good: true }),
        1 => Just(Op::Hello { good: false }),
        3 => Just(Op::Configure),
        3 => Just(Op::SetTrajectory),
        2 => prop_oneof![Just(2u32), Just(20), Just(40)].prop_map(|total| Op::BeginPoints { total }),
        3 => (0u32..40, 0usize..=16).prop_map(|(offset, len)| Op::PointsChunk { offset, len }),
        3 => Just(Op::Arm),
        3 => Just(Op::Start),
        2 => Just(Op::Stop),
        1 => Just(Op::Abort),
        2 => Just(Op::Heartbeat),
        1 => Just(Op::EStop),
        1 => Just(Op::EStopReset),
    ]
}

fn message(op: &Op) -> HostToMcu {
    match *op {
        Op::Hello { good } => HostToMcu::Hello {
            protocol_version: PROTOCOL_VERSION,
            schema_fingerprint: if good {
                SCHEMA_FINGERPRINT
            } else {
                !SCHEMA_FINGERPRINT
            },
        },
        Op::Configure => {
            let mut c = ControlConfig::paper(Mode::MultiPma, 4).wire;
            c.heartbeat_timeout_ms = 0;
            HostToMcu::Configure(c)
        }
        Op::SetTrajectory => HostToMcu::SetTrajectory(Trajectory::Sine {
            amplitude_deg: 10.0,
            omega_rad_s: 1.0,
            offset_deg: 0.0,
            duration_s: 0.05,
        }),
        Op::BeginPoints { total } => HostToMcu::BeginPoints {
            total_points: total,
            duration_s: 0.5,
        },
        Op::PointsChunk { offset, len } => {
            let mut points = heapless::Vec::new();
            for i in 0..len as u32 {
                let _ = points.push(TrajPoint {
                    t_ms: (offset + i) * 2,
                    angle_mdeg: 0,
                });
            }
            HostToMcu::PointsChunk { offset, points }
        }
        Op::Arm => HostToMcu::Arm,
        Op::Start => HostToMcu::Start,
        Op::Stop => HostToMcu::Stop,
        Op::Abort => HostToMcu::Abort,
        Op::Heartbeat => HostToMcu::Heartbeat {
            host_time_us: 0,
            ack_mcu_time_us: 0,
        },
        Op::EStop => HostToMcu::EStop,
        Op::EStopReset => HostToMcu::EStopReset,
    }
}

/// A message with what may differ between the two executions taken out.
fn comparable(m: &McuToHost) -> McuToHost {
    match m {
        McuToHost::ChunkAck {
            seq, next_offset, ..
        } => McuToHost::ChunkAck {
            seq: *seq,
            next_offset: *next_offset,
            window: 0,
        },
        McuToHost::HelloReply(_) => McuToHost::Ack { seq: u32::MAX },
        other => other.clone(),
    }
}

fn agree(ops: &[Op]) -> Result<(), TestCaseError> {
    let mut mcu = Mcu::new(Identity {
        firmware_name: "agreement",
        firmware_version: "0",
        is_virtual: false,
    });
    let mut fake = InProcess::new(Script::default());
    for (seq, op) in ops.iter().enumerate() {
        let seq = seq as u32;
        let msg = message(op);
        let (mcu_before, fake_before) = (mcu.view(), fake.view());
        prop_assert_eq!(mcu_before, fake_before, "the views differ before {:?}", op);
        let mut from_mcu = Vec::new();
        mcu.handle(seq, &msg, 0, &mut |e: Envelope<McuToHost>| {
            from_mcu.push(e.msg)
        });
        let from_fake = fake.handle(seq, msg.clone());
        for (who, sent, after) in [
            ("firmware", &from_mcu, mcu.view()),
            ("fake", &from_fake, fake.view()),
        ] {
            if let Err(m) = check_command(&mcu_before, seq, &msg, sent, &after) {
                prop_assert!(
                    false,
                    "{} on {:?} in {:?}: {} — sent {:?}",
                    who,
                    op,
                    mcu_before,
                    m,
                    sent
                );
            }
        }
        let a: Vec<_> = from_mcu.iter().map(comparable).collect();
        let b: Vec<_> = from_fake.iter().map(comparable).collect();
        prop_assert_eq!(a, b, "{:?} in {:?}", op, mcu_before);
        prop_assert_eq!(mcu.view(), fake.view(), "the views differ after {:?}", op);
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]
    #[test]
    fn the_firmware_and_the_fake_mcu_execute_one_contract(ops in prop::collection::vec(op(), 1..50)) {
        agree(&ops)?;
    }
}
