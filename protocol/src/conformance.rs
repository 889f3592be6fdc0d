//! Whether one step of an MCU kept the contract: given what the state
//! machine saw before a command ([`McuView`]), the command, every message
//! the MCU sent in answer, and the view after, [`check_command`] says
//! whether that is what [`decide`] decided, message for message.
//!
//! The firmware's property test and fuzz target and the e2e tests' fake MCU
//! run their executions through it, so that each of them is held to the one
//! function and not to a copy of it.

use crate::contract::{Handshake, Loaded, McuView, Reply, Verdict, decide};
use crate::messages::{ErrorCode, HostToMcu, McuToHost};

/// How an MCU's step departed from the contract.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Mismatch {
    /// What the contract decided.
    pub verdict: Verdict,
    /// What was wrong.
    pub what: &'static str,
}

impl core::fmt::Display for Mismatch {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{} (the contract decided {:?})", self.what, self.verdict)
    }
}

/// Check one command's step (see the module documentation). `sent` is
/// everything the MCU sent while handling it, in order.
pub fn check_command(
    before: &McuView,
    seq: u32,
    msg: &HostToMcu,
    sent: &[McuToHost],
    after: &McuView,
) -> Result<(), Mismatch> {
    let verdict = decide(before, msg);
    let fail = |what| Err(Mismatch { verdict, what });
    let nack = |code: ErrorCode| McuToHost::Nack { seq, code };
    let same = |a: &McuView, b: &McuView| {
        a.handshake == b.handshake && a.state == b.state && a.run_in_progress == b.run_in_progress
    };
    match verdict {
        Verdict::Ignore => {
            if !sent.is_empty() {
                return fail("answered a command that must be ignored");
            }
            if !same(before, after) {
                return fail("an ignored command changed the state");
            }
        }
        Verdict::Refuse(code) => {
            if sent != [nack(code)] {
                return fail("not refused with exactly the contract's Nack");
            }
            if !same(before, after) {
                return fail("a refused command changed the state");
            }
        }
        Verdict::Hello(Ok(())) => {
            if !matches!(sent, [McuToHost::HelloReply(_)]) {
                return fail("a matching Hello not answered with exactly one HelloReply");
            }
            if after.handshake != Handshake::Done {
                return fail("the handshake is not done after a matching Hello");
            }
        }
        Verdict::Hello(Err(code)) => {
            if sent != [nack(code)] {
                return fail("a mismatching Hello not refused with its code");
            }
            if after.handshake != Handshake::Refused {
                return fail("the handshake is not refused after a mismatching Hello");
            }
        }
        Verdict::Platform => match sent.first() {
            Some(McuToHost::Ack { seq: s }) if *s == seq => {}
            Some(McuToHost::Nack { seq: s, code })
                if *s == seq && msg.kind().content_refusals().contains(code) => {}
            _ => return fail("a platform command not answered Ack or Nack with its seq"),
        },
        Verdict::Accept { reply, change } => {
            let Some(first) = sent.first() else {
                return fail("an accepted command got no answer");
            };
            if let McuToHost::Nack { seq: s, code } = first {
                if *s != seq || !msg.kind().content_refusals().contains(code) {
                    return fail("refused with a code the command's content cannot give");
                }
                if sent.len() != 1 || !same(before, after) {
                    return fail("a content refusal sent more or changed the state");
                }
                return Ok(());
            }
            let answered = match (reply, first, msg) {
                (Reply::Ack, McuToHost::Ack { seq: s }, _) => *s == seq,
                (
                    Reply::ChunkAck,
                    McuToHost::ChunkAck {
                        seq: s,
                        next_offset,
                        ..
                    },
                    HostToMcu::PointsChunk { offset, points },
                ) => *s == seq && *next_offset as usize == *offset as usize + points.len(),
                (
                    Reply::ChunkAck,
                    McuToHost::ChunkAck {
                        seq: s,
                        next_offset,
                        ..
                    },
                    _,
                ) => *s == seq && *next_offset == 0,
                _ => false,
            };
            if !answered {
                return fail("not answered with the command's reply and seq");
            }
            let mut rest = &sent[1..];
            if let Some(state) = change.state {
                if rest.first() != Some(&McuToHost::State(state)) {
                    return fail("the answer not followed by the contract's State");
                }
                rest = &rest[1..];
            }
            if change.run_ends {
                while let Some(McuToHost::PlantReport(_) | McuToHost::Log { .. }) = rest.first() {
                    rest = &rest[1..];
                }
                let reason = change.state.map(|s| s.reason);
                match rest.first() {
                    Some(McuToHost::RunFinished { reason: r, .. }) if Some(*r) == reason => {
                        rest = &rest[1..];
                    }
                    _ => return fail("the run's end not reported by RunFinished with its reason"),
                }
            }
            if !rest.is_empty() {
                return fail("more sent than the contract's answer and events");
            }
            let expected = change.apply(before);
            if !same(&expected, after) {
                return fail("the state after is not the contract's");
            }
            if change.consumes_trajectory && after.trajectory != Loaded::None {
                return fail("the trajectory was not used up");
            }
        }
    }
    Ok(())
}
