//! A host written from protocol/SPEC.md §7's point-table rule alone (not
//! the daemon): it streams a 10 000-point table through the MCU's 256-point
//! window to the end of the run. The rule: `BeginPoints` → `ChunkAck {
//! next_offset: 0, window }`; chunks of ≤ 16 points at consecutive offsets,
//! never more than `window` beyond the last acknowledged `next_offset`;
//! when the window is 0, poll with an empty `PointsChunk` at `next_offset`
//! (answered `ChunkAck` with the current window); `Arm` once the table is
//! complete or the window is 0.

use ankle_firmware::scripted_board::ScriptedBoard;
use ankle_firmware::wire::{Identity, Mcu};
use ankle_firmware::{ControlConfig, Mode, TABLE_CAPACITY};
use ankle_protocol::{Envelope, HostToMcu, McuToHost, POINTS_PER_CHUNK, Reason, TrajPoint};
use heapless::Vec as HVec;

const TOTAL: u32 = 10_000;
/// Vertex spacing, ms (the run lasts 20 s of MCU time).
const SPACING_MS: u32 = 2;

struct Host {
    seq: u32,
    next_offset: u32,
    window: u16,
    polls: u32,
    chunks: u32,
}

impl Host {
    /// Send one command and return everything the MCU sent in answer.
    fn send(&mut self, mcu: &mut Mcu, msg: HostToMcu, now_us: u64) -> Vec<McuToHost> {
        let seq = self.seq;
        self.seq += 1;
        let mut out = Vec::new();
        mcu.handle(seq, &msg, now_us, &mut |e: Envelope<McuToHost>| {
            out.push(e.msg)
        });
        for m in &out {
            match m {
                McuToHost::ChunkAck {
                    seq: s,
                    next_offset,
                    window,
                } if *s == seq => {
                    self.next_offset = *next_offset;
                    self.window = *window;
                }
                McuToHost::Nack { seq: s, code } if *s == seq => {
                    panic!("{:?} refused: {code:?}", msg.kind())
                }
                _ => {}
            }
        }
        out
    }

    /// Fill the window (the SPEC's flow control), or poll when it is shut.
    fn stream(&mut self, mcu: &mut Mcu, now_us: u64) {
        if self.next_offset >= TOTAL {
            return;
        }
        if self.window == 0 {
            self.polls += 1;
            let poll = HostToMcu::PointsChunk {
                offset: self.next_offset,
                points: HVec::new(),
            };
            self.send(mcu, poll, now_us);
        }
        while self.window > 0 && self.next_offset < TOTAL {
            let n = (POINTS_PER_CHUNK as u32)
                .min(u32::from(self.window))
                .min(TOTAL - self.next_offset);
            let offset = self.next_offset;
            let points = (offset..offset + n)
                .map(|i| TrajPoint {
                    t_ms: i * SPACING_MS,
                    angle_mdeg: ((i % 200) as i32 - 100) * 20,
                })
                .collect::<Vec<_>>();
            let points = HVec::from_slice(&points).expect("≤ 16 points");
            self.chunks += 1;
            self.send(mcu, HostToMcu::PointsChunk { offset, points }, now_us);
            assert_eq!(self.next_offset, offset + n, "every point taken");
        }
    }
}

#[test]
fn a_spec_host_streams_10_000_points_through_a_256_point_window() {
    assert_eq!(TABLE_CAPACITY, 256);
    let mut mcu = Mcu::new(Identity {
        firmware_name: "point-table-host",
        firmware_version: "0",
        is_virtual: false,
    });
    let mut board = ScriptedBoard::new();
    let mut host = Host {
        seq: 0,
        next_offset: 0,
        window: 0,
        polls: 0,
        chunks: 0,
    };
    let mut configure = ControlConfig::paper(Mode::MultiPma, 4).wire;
    configure.heartbeat_timeout_ms = 0;
    host.send(&mut mcu, HostToMcu::hello(), 0);
    host.send(&mut mcu, HostToMcu::Configure(configure), 0);
    let duration_s = (TOTAL * SPACING_MS) as f32 / 1000.0;
    host.send(
        &mut mcu,
        HostToMcu::BeginPoints {
            total_points: TOTAL,
            duration_s,
        },
        0,
    );
    assert_eq!(host.window, 256, "the whole buffer is free");
    host.stream(&mut mcu, 0);
    assert_eq!((host.next_offset, host.window), (256, 0), "the buffer full");
    host.send(&mut mcu, HostToMcu::Arm, 0);
    host.send(&mut mcu, HostToMcu::Start, 0);
    let mut finished = None;
    let mut periods = 0u64;
    while finished.is_none() {
        periods += 1;
        assert!(periods < 30_000, "the run did not end");
        board.now_us += 1_000;
        let mut out = Vec::new();
        mcu.step(&mut board, &mut |e: Envelope<McuToHost>| out.push(e.msg));
        for m in out {
            match m {
                McuToHost::Fault(f) => panic!("fault at period {periods}: {f:?}"),
                McuToHost::RunFinished { reason, .. } => finished = Some(reason),
                _ => {}
            }
        }
        // The host looks at its window every 10 ms.
        if periods.is_multiple_of(10) {
            host.stream(&mut mcu, board.now_us);
        }
    }
    assert_eq!(finished, Some(Reason::TrajectoryDone));
    assert_eq!(host.next_offset, TOTAL, "every point sent");
    assert!(host.polls > 0, "the window shut and was reopened by polls");
    assert!(host.chunks >= TOTAL / POINTS_PER_CHUNK as u32);
}
