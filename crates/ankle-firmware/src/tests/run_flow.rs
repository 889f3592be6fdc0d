//! Core unit tests: run flow.

use super::*;

// ------------------------------------------------------------- run flow

#[test]
fn trajectory_done_returns_to_armed_and_stop_disarms() {
    let (mut ctl, mut board) = running(config(Mode::SPma, 1), sine(10.0, 0.1));
    let mut done_at = None;
    for _ in 0..200 {
        ctl.heartbeat(board.now_us);
        let out = board.tick(&mut ctl);
        if out.trajectory_done {
            let change = out.state_change.expect("change");
            assert_eq!(
                (change.state, change.reason),
                (BenchState::Armed, Reason::TrajectoryDone)
            );
            assert_eq!(board.last_valves(), (0, 0));
            assert_ne!(out.sample.flags & StateFlags::TRAJECTORY_DONE, 0);
            done_at = Some(out.sample.mcu_time_us);
            break;
        }
    }
    // Started at the first step (1 ms), 0.1 s long → done at 101 ms.
    assert_eq!(done_at, Some(101_000));
    assert_eq!(ctl.start(), Err(CommandError::NoTrajectory));
    assert_eq!(ctl.stop().map(|c| c.state), Ok(BenchState::Disarmed));
}

#[test]
fn controlled_stop_ramps_the_reference_to_zero_then_arms() {
    let (mut ctl, mut board) = running(config(Mode::MultiPma, 2), hold(10.0, 100.0));
    for _ in 0..5 {
        ctl.heartbeat(board.now_us);
        board.tick(&mut ctl);
    }
    assert_eq!(ctl.stop().map(|c| c.state), Ok(BenchState::Stopping));
    let mut desired = Vec::new();
    loop {
        ctl.heartbeat(board.now_us);
        let out = board.tick(&mut ctl);
        if let Some(change) = out.state_change {
            assert_eq!(
                (change.state, change.reason),
                (BenchState::Armed, Reason::HostStop)
            );
            break;
        }
        desired.push(out.sample.desired_angle_deg);
        assert!(desired.len() < 1000, "stop ramp must end");
    }
    // 10° at 20 °/s: 0.5 s, monotonically down.
    assert!((desired.len() as i32 - 500).abs() <= 2, "{}", desired.len());
    assert!(desired.windows(2).all(|w| w[1] <= w[0]));
    assert!((desired[0] - 10.0).abs() < 0.1);
}

#[test]
fn telemetry_divider_marks_every_nth_sample_with_a_gapless_sequence() {
    let mut cfg = config(Mode::SPma, 1);
    cfg.telemetry_divider = 10;
    let mut ctl = Controller::with_config(cfg).expect("config");
    let mut board = TestBoard::new();
    let due: Vec<u32> = (0..100)
        .map(|_| board.tick(&mut ctl).sample)
        .filter(|s| s.telemetry_due)
        .map(|s| s.sample_seq)
        .collect();
    assert_eq!(due, (0..10).collect::<Vec<_>>());
}

#[test]
fn multi_pma_run_reports_recruitment_and_masks_match_it() {
    // Hold 20° against a heavy measured load on A: recruits beyond 1 on A.
    let (mut ctl, mut board) = running(config(Mode::MultiPma, 4), hold(25.0, 10.0));
    board.set_angle_deg(20.0);
    board.force_n = 90.0;
    board.pressure_a_mpa = 0.4;
    let mut last = None;
    for _ in 0..120 {
        ctl.heartbeat(board.now_us);
        let out = board.tick(&mut ctl);
        let (a, b) = board.last_valves();
        assert_eq!(a & !first_n_mask(out.sample.recruited_a), 0);
        assert_eq!(b & !first_n_mask(out.sample.recruited_b), 0);
        last = Some(out.sample);
    }
    let s = last.expect("samples");
    assert_eq!(
        s.recruited_a, 4,
        "90 N + antagonist resistance, lagging 5° > δ"
    );
    assert_eq!(s.recruited_b, 2);
}
