//! The bench sequencing of a run: the set-up, `Arm` and `Start` of a
//! [`RunPlan`] through the typed [`BenchClient`], and the streaming of the
//! rest of a point table while the run goes.
//!
//! Order: `Configure` (after a `Stop` when the MCU is not `Disarmed`: it is
//! `Armed` after the previous run or in the safe state after a fault); on
//! the virtual bench `ClearFaults`, `SetPlant`, `ResetPlant`; the trajectory
//! (`SetTrajectory`, or `BeginPoints` and as many `PointsChunk`s as the
//! table takes); the virtual bench's faults before arming; `Arm`; `Start`;
//! then the virtual bench's faults after the start. The run's trace spans
//! follow: `configure` up to the trajectory, `upload` for it, `running`
//! from the faults before arming on (`super::spans`).

use std::time::Duration;

use ankle_protocol::{EmulatorCommand, ErrorCode, FaultInjection, POINTS_PER_CHUNK, TrajPoint};

use super::plan::{PlannedTrajectory, RunPlan};
use super::spans::{RunPhase, RunSpans};
use crate::link::{BenchClient, BenchError, ChunkWindow, LinkError};

/// Wall time between two looks at a full point table while streaming.
const STREAM_POLL: Duration = Duration::from_millis(1);

/// Why a run could not be set up and started.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SetupError {
    /// A command failed.
    #[error("{0}")]
    Bench(#[from] BenchError),
    /// The point table has more points than a `u32` counts.
    #[error("too many points ({0})")]
    TooManyPoints(usize),
    /// The MCU took a different number of points than sent.
    #[error("the bench took points up to {took}, expected {expected}")]
    PointsNotTaken {
        /// `next_offset` of its `ChunkAck`.
        took: u32,
        /// Where it should be.
        expected: u32,
    },
}

/// A run set up and started.
#[derive(Debug)]
pub struct Started {
    /// The task streaming the rest of the point table, if any is left.
    pub stream: Option<tokio::task::JoinHandle<()>>,
    /// Faults injected right after `Start` (virtual bench).
    pub injected: Vec<FaultInjection>,
}

/// Set up the bench for `plan`, arm and start it (see the module documentation).
pub async fn set_up_and_start(
    bench: &BenchClient,
    plan: &RunPlan,
    spans: &mut RunSpans,
) -> Result<Started, SetupError> {
    use tracing::Instrument as _;
    spans.enter(RunPhase::Configure);
    configure(bench, plan)
        .instrument(spans.current().clone())
        .await?;
    spans.enter(RunPhase::Upload);
    let rest = upload(bench, plan)
        .instrument(spans.current().clone())
        .await?;
    spans.enter(RunPhase::Running);
    arm_and_start(bench, plan, rest)
        .instrument(spans.current().clone())
        .await
}

/// `Configure` (again after a `Stop` when the MCU is not disarmed); on a
/// virtual bench, its plant, its seed and the faults before `Arm`.
async fn configure(bench: &BenchClient, plan: &RunPlan) -> Result<(), SetupError> {
    let virtual_bench = bench.is_virtual();
    match bench.configure(plan.configure).await {
        Ok(()) => {}
        Err(e) if e.nack_code() == Some(ErrorCode::BadState) => {
            bench.stop().await?;
            bench.configure(plan.configure).await?;
        }
        Err(e) => return Err(e.into()),
    }
    if virtual_bench {
        // Faults of an earlier run (link faults survive `ResetPlant`).
        // A still-faulty link may lose the answer: try a few times.
        let mut cleared = bench.inject_fault(FaultInjection::ClearFaults).await;
        for _ in 0..2 {
            if cleared.is_ok() {
                break;
            }
            cleared = bench.inject_fault(FaultInjection::ClearFaults).await;
        }
        cleared?;
        bench.emulator(plan.set_plant).await?;
        bench
            .emulator(EmulatorCommand::ResetPlant { seed: plan.seed })
            .await?;
    }
    Ok(())
}

/// The rest of a point table the MCU's window did not take, and where it is.
type Rest = Option<(Vec<TrajPoint>, ChunkWindow)>;

/// The trajectory: `SetTrajectory`, or the point table's first chunks.
async fn upload(bench: &BenchClient, plan: &RunPlan) -> Result<Rest, SetupError> {
    let mut rest = None;
    match &plan.trajectory {
        PlannedTrajectory::Parametric(t) => bench.set_trajectory(*t).await?,
        PlannedTrajectory::Points { points, duration_s } => {
            let window = send_points(bench, points, *duration_s).await?;
            if (window.next_offset as usize) < points.len() {
                rest = Some((points.clone(), window));
            }
        }
    }
    Ok(rest)
}

/// On a virtual bench the faults before `Arm`; `Arm`, `Start`, the rest of
/// the point table streamed during the run, and the faults right after
/// `Start`.
async fn arm_and_start(
    bench: &BenchClient,
    plan: &RunPlan,
    rest: Rest,
) -> Result<Started, SetupError> {
    let virtual_bench = bench.is_virtual();
    if virtual_bench {
        for f in &plan.faults_before_arm {
            bench.inject_fault(*f).await?;
        }
    }
    bench.arm().await?;
    bench.start().await?;
    let stream =
        rest.map(|(points, window)| tokio::spawn(stream_points(bench.clone(), points, window)));
    let mut injected = Vec::new();
    if virtual_bench {
        for f in &plan.faults_after_start {
            bench.inject_fault(*f).await?;
            injected.push(*f);
        }
    }
    Ok(Started { stream, injected })
}

/// Send a point table in chunks, one chunk per `ChunkAck`, as far as the
/// MCU's table takes it; returns where the MCU is, for [`stream_points`] to
/// send the rest during the run.
async fn send_points(
    bench: &BenchClient,
    points: &[TrajPoint],
    duration_s: f32,
) -> Result<ChunkWindow, SetupError> {
    let total = u32::try_from(points.len()).map_err(|_| SetupError::TooManyPoints(points.len()))?;
    let mut w = bench.begin_points(total, duration_s).await?;
    while (w.next_offset as usize) < points.len() && w.window > 0 {
        let start = w.next_offset as usize;
        let n = POINTS_PER_CHUNK
            .min(usize::from(w.window))
            .min(points.len() - start);
        let after = bench
            .points_chunk(w.next_offset, &points[start..start + n])
            .await?;
        let expected = w.next_offset + n as u32;
        if after.next_offset != expected {
            return Err(SetupError::PointsNotTaken {
                took: after.next_offset,
                expected,
            });
        }
        w = after;
    }
    Ok(w)
}

/// Streams the rest of a point table while the run goes: whenever the
/// MCU's table has room (`ChunkAck` says how much), the chunks that fill it
/// go out together (the window allows that much before the next answer);
/// a full table is polled with an empty chunk.
async fn stream_points(bench: BenchClient, points: Vec<TrajPoint>, mut w: ChunkWindow) {
    while (w.next_offset as usize) < points.len() {
        if w.window == 0 {
            tokio::time::sleep(STREAM_POLL).await;
        }
        let next = w.next_offset;
        let end = (next as usize + usize::from(w.window)).min(points.len());
        let mut requests = Vec::new();
        let mut offset = next as usize;
        loop {
            let n = POINTS_PER_CHUNK.min(end - offset);
            requests.push(bench.points_chunk(offset as u32, &points[offset..offset + n]));
            offset += n;
            if offset >= end {
                break;
            }
        }
        let mut progressed = false;
        let mut window = w.window;
        for reply in futures::future::join_all(requests).await {
            match reply {
                Ok(after) if after.next_offset >= w.next_offset => {
                    progressed |= after.next_offset > next;
                    w.next_offset = after.next_offset;
                    window = after.window;
                }
                Ok(_) => window = 0,
                Err(e) if matches!(e.cause, LinkError::Timeout(_) | LinkError::Refused(_)) => {
                    window = 0;
                }
                // The link is gone: the run ends with it.
                Err(_) => return,
            }
        }
        w.window = window;
        if !progressed && window > 0 && end > next as usize {
            // Refused though announced as room (the run ended): stop.
            return;
        }
    }
}
