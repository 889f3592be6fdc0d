//! Two executions of the protocol's one state function must agree step for
//! step: random command sequences go to the firmware's `wire::Mcu` and to
//! the e2e tests' fake MCU (`ankle_e2e::fake_mcu::InProcess`); at every step
//! each is checked against `ankle_protocol::contract::decide`
//! (`conformance::check_command`), and the two must have sent the same
//! messages (a `ChunkAck`'s window aside: the buffers differ) and be in the
//! same state. The sequences are the shared strategy of
//! `ankle_firmware::host_ops` (the firmware's own contract test draws from
//! it too).

use ankle_e2e::fake_mcu::{InProcess, Script};
use ankle_firmware::host_ops::{Mix, Op, message, op};
use ankle_firmware::wire::{Identity, Mcu};
use ankle_protocol::conformance::check_command;
use ankle_protocol::{Envelope, McuToHost};
use proptest::prelude::*;

/// The fake trusts a `Configure`'s contents (the firmware validates them)
/// and has no control periods: every command of the shared strategy but
/// those.
const AGREEMENT_MIX: Mix = Mix {
    invalid_configure: false,
    control_periods: false,
};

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
        let Some(msg) = message(op) else {
            continue; // no control periods in this mix
        };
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
    fn the_firmware_and_the_fake_mcu_execute_one_contract(ops in prop::collection::vec(op(AGREEMENT_MIX), 1..50)) {
        agree(&ops)?;
    }
}
