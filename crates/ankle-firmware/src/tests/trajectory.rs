//! Core unit tests: trajectory.

use super::*;

// ------------------------------------------------------------ trajectory

#[test]
fn parametric_references_and_their_derivatives() {
    let s = sine(20.0, 10.0).reference(1.0);
    assert!((s.angle_deg - 20.0 * libm::sinf(1.0)).abs() < 1e-4);
    assert!((s.velocity_deg_s - 20.0 * libm::cosf(1.0)).abs() < 1e-4);
    assert!((s.accel_deg_s2 + 20.0 * libm::sinf(1.0)).abs() < 1e-4);
    let ramp = Trajectory::Parametric(Parametric::Ramp {
        from_deg: 5.0,
        to_deg: -5.0,
        rate_deg_s: 4.0,
        duration_s: 5.0,
    });
    assert_eq!(ramp.reference(1.0).angle_deg, 1.0);
    assert_eq!(ramp.reference(1.0).velocity_deg_s, -4.0);
    assert_eq!(ramp.reference(3.0), Reference::hold(-5.0));
    let step = Trajectory::Parametric(Parametric::Step {
        from_deg: 0.0,
        to_deg: 10.0,
        at_s: 0.5,
        duration_s: 1.0,
    });
    assert_eq!(step.reference(0.49).angle_deg, 0.0);
    assert_eq!(step.reference(0.5).angle_deg, 10.0);
    // Chirp derivatives against central differences.
    let chirp = Trajectory::Parametric(Parametric::Chirp {
        amplitude_deg: 15.0,
        f0_hz: 0.2,
        f1_hz: 1.0,
        duration_s: 10.0,
    });
    let h = 1e-3;
    for t in [0.5_f32, 3.0, 7.5] {
        let (a, b, c) = (
            chirp.reference(t - h),
            chirp.reference(t),
            chirp.reference(t + h),
        );
        let v = (c.angle_deg - a.angle_deg) / (2.0 * h);
        let acc = (c.velocity_deg_s - a.velocity_deg_s) / (2.0 * h);
        assert!((v - b.velocity_deg_s).abs() < 0.05 * b.velocity_deg_s.abs().max(1.0));
        assert!((acc - b.accel_deg_s2).abs() < 0.05 * b.accel_deg_s2.abs().max(1.0));
    }
    assert_eq!(sine(1.0, 2.0).progress(1.999), Progress::Running);
    assert_eq!(sine(1.0, 2.0).progress(2.0), Progress::Done);
}

fn pts(list: &[(u32, i32)]) -> Vec<TablePoint> {
    list.iter()
        .map(|&(t_ms, angle_mdeg)| TablePoint { t_ms, angle_mdeg })
        .collect()
}

#[test]
fn point_table_interpolates_streams_and_underruns() {
    let limits = config(Mode::SPma, 1).limits;
    let mut table = crate::trajectory::PointTable::new(4, 2.0).expect("table");
    assert_eq!(
        table.push_chunk(0, &pts(&[(0, 0), (500, 10_000)]), &limits),
        Ok(2)
    );
    // Out of order, not increasing, out of limits: refused, nothing appended.
    assert_eq!(
        table.push_chunk(1, &pts(&[(600, 0)]), &limits),
        Err(TrajectoryError::ChunkOutOfOrder {
            expected: 2,
            got: 1
        })
    );
    assert_eq!(
        table.push_chunk(2, &pts(&[(400, 0)]), &limits),
        Err(TrajectoryError::TableNotIncreasing { index: 2 })
    );
    assert!(matches!(
        table.push_chunk(2, &pts(&[(600, 50_000)]), &limits),
        Err(TrajectoryError::OutsideAngleLimits { .. })
    ));
    let mut traj = Trajectory::Table(table);
    let r = traj.reference(0.25);
    assert!((r.angle_deg - 5.0).abs() < 1e-4);
    assert!((r.velocity_deg_s - 20.0).abs() < 1e-3);
    assert_eq!(traj.progress(0.4), Progress::Running);
    assert_eq!(
        traj.progress(0.6),
        Progress::Underrun,
        "2 of 4 points, past the last"
    );
    traj.consume(0.6);
    let Trajectory::Table(table) = &mut traj else {
        unreachable!()
    };
    assert_eq!(table.buffered(), 1, "the past segment was released");
    assert_eq!(
        table.push_chunk(
            2,
            &pts(&[(1000, -10_000), (1500, -10_000), (1600, 0)]),
            &limits
        ),
        Err(TrajectoryError::TooManyPoints { total_points: 4 })
    );
    assert_eq!(
        table.push_chunk(2, &pts(&[(1000, -10_000), (1500, -10_000)]), &limits),
        Ok(4)
    );
    assert!(table.is_complete());
    assert!((traj.reference(0.75).angle_deg - 0.0).abs() < 1e-3);
    // Complete: holds the last vertex until the run length.
    assert_eq!(traj.progress(1.9), Progress::Running);
    assert_eq!(traj.reference(1.9), Reference::hold(-10.0));
    assert_eq!(traj.progress(2.0), Progress::Done);
}

#[test]
fn point_table_window_is_enforced() {
    let limits = config(Mode::SPma, 1).limits;
    let cap = crate::trajectory::TABLE_CAPACITY as u32;
    let mut table = crate::trajectory::PointTable::new(cap + 10, 100.0).expect("table");
    let full: Vec<TablePoint> = (0..cap)
        .map(|i| TablePoint {
            t_ms: i * 10,
            angle_mdeg: 0,
        })
        .collect();
    assert_eq!(table.push_chunk(0, &full, &limits), Ok(cap));
    assert_eq!(table.window(), 0);
    assert_eq!(
        table.push_chunk(cap, &pts(&[(cap * 10, 0)]), &limits),
        Err(TrajectoryError::WindowFull { window: 0 })
    );
}

#[test]
fn arm_needs_a_complete_table_or_a_full_buffer() {
    let mut ctl = Controller::with_config(config(Mode::SPma, 1)).expect("config");
    ctl.begin_points(40, 1.0).expect("begin");
    ctl.push_points(0, &pts(&[(0, 0), (20, 1000)]))
        .expect("chunk");
    assert_eq!(ctl.arm(), Err(CommandError::NoTrajectory), "2 of 40 points");
    // A complete table arms.
    ctl.begin_points(2, 1.0).expect("begin");
    ctl.push_points(0, &pts(&[(0, 0), (20, 1000)]))
        .expect("chunk");
    ctl.arm().expect("complete table");
    // Chunks are refused while armed (nothing consumes them).
    assert!(matches!(
        ctl.push_points(2, &pts(&[(40, 0)])),
        Err(CommandError::BadState { .. })
    ));
}

#[test]
fn streamed_table_run_underruns_into_the_safe_state() {
    // More vertices than the buffer holds: armed with the buffer full, the
    // rest never streamed.
    let total = crate::trajectory::TABLE_CAPACITY as u32 + 10;
    let mut ctl = Controller::with_config(config(Mode::SPma, 1)).expect("config");
    let status = ctl.begin_points(total, 10.0).expect("begin");
    assert_eq!(status.next_offset, 0);
    let mut offset = 0u32;
    while ctl.table_status().expect("table").window > 0 {
        let chunk: Vec<(u32, i32)> = (offset..offset + 16).map(|i| (i, 0)).collect();
        let window = ctl.table_status().expect("table").window as usize;
        let chunk = &chunk[..chunk.len().min(window)];
        ctl.push_points(offset, &pts(chunk)).expect("chunk");
        offset += chunk.len() as u32;
    }
    ctl.arm().expect("arm with a full buffer");
    ctl.start().expect("start");
    let mut board = TestBoard::new();
    ctl.heartbeat(0);
    let mut out = board.tick(&mut ctl);
    while out.state_change.is_none() {
        out = board.tick(&mut ctl);
        assert!(board.now_us < 1_000_000);
    }
    assert_safe(&out, &board, Reason::InternalFault);
    assert_eq!(out.fault.expect("fault").detail, INTERNAL_TABLE_UNDERRUN);
}
