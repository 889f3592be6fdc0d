//! Core unit tests: safety.

use super::*;

// --------------------------------------------------------------- safety

#[test]
fn estop_latches_closes_valves_and_only_estop_reset_clears_it() {
    let (mut ctl, mut board) = running(config(Mode::SPma, 1), hold(5.0, 10.0));
    ctl.heartbeat(0);
    board.tick(&mut ctl);
    assert_ne!(board.last_valves().0, 0, "side A open before the e-stop");
    let change = ctl.estop().expect("a change");
    assert_eq!(
        (change.state, change.reason),
        (BenchState::EStopLatched, Reason::EStop)
    );
    assert_eq!(ctl.estop(), None, "latched already: nothing changes");
    for _ in 0..100 {
        ctl.heartbeat(board.now_us);
        let out = board.tick(&mut ctl);
        assert_eq!(board.last_valves(), (0, 0));
        assert_ne!(out.sample.flags & StateFlags::ESTOP_LATCHED, 0);
    }
    // Everything but estop_reset (and heartbeat / estop) is refused.
    assert_eq!(
        ctl.arm(),
        Err(CommandError::EStopLatched {
            command: CommandKind::Arm
        })
    );
    assert!(matches!(ctl.stop(), Err(CommandError::EStopLatched { .. })));
    assert!(matches!(
        ctl.configure(config(Mode::SPma, 1)),
        Err(CommandError::EStopLatched { .. })
    ));
    assert_eq!(ctl.state(), BenchState::EStopLatched);
    let change = ctl.estop_reset().expect("reset");
    assert_eq!(
        (change.state, change.reason),
        (BenchState::Disarmed, Reason::EStopReset)
    );
    // The run's trajectory is gone: a new one is needed to arm.
    assert_eq!(ctl.arm(), Err(CommandError::NoTrajectory));
}

#[test]
fn lost_heartbeat_enters_the_safe_state_in_mcu_time() {
    let (mut ctl, mut board) = running(config(Mode::SPma, 1), hold(5.0, 10.0));
    // Timeout 500 ms. Heartbeats every 100 ms for 1 s keep it running.
    for k in 0..1000 {
        if k % 100 == 0 {
            ctl.heartbeat(board.now_us);
        }
        let out = board.tick(&mut ctl);
        assert_eq!(out.sample.state, BenchState::Running, "step {k}");
    }
    assert!(board.any_valve_opened, "side A was driven");
    // Then silence: the last heartbeat was at 900 ms; the fault comes after 1400 ms.
    let mut fault_at = None;
    for _ in 0..1000 {
        let out = board.tick(&mut ctl);
        if out.state_change.is_some() {
            assert_safe(&out, &board, Reason::HeartbeatLost);
            assert!(out.fault.expect("fault").detail > 500);
            fault_at = Some(board.now_us);
            break;
        }
    }
    assert_eq!(fault_at, Some(1_401_000));
    // Disabled watchdog (0 ms) never trips.
    let mut cfg = config(Mode::SPma, 1);
    cfg.heartbeat_timeout_ms = 0;
    let (mut ctl, mut board) = running(cfg, hold(5.0, 10.0));
    for _ in 0..5000 {
        assert_eq!(board.tick(&mut ctl).sample.state, BenchState::Running);
    }
}

#[test]
fn each_limit_enters_the_safe_state_with_its_reason_and_detail() {
    type Poke = fn(&mut TestBoard);
    let cases: [(Poke, Reason, i32); 5] = [
        (|b| b.set_angle_deg(41.0), Reason::AngleLimit, 41_004),
        (|b| b.set_angle_deg(-41.0), Reason::AngleLimit, -41_004),
        (|b| b.pressure_a_mpa = 0.55, Reason::PressureLimit, 550),
        (|b| b.pressure_b_mpa = 0.6, Reason::PressureLimit, 600),
        (|b| b.force_n = -1200.0, Reason::ForceLimit, -120_000),
    ];
    for (poke, reason, detail) in cases {
        let (mut ctl, mut board) = running(config(Mode::MultiPma, 4), hold(5.0, 10.0));
        ctl.heartbeat(0);
        // The angle is walked there at a plausible speed (no encoder-jump fault).
        board.tick(&mut ctl);
        assert_ne!(
            board.last_valves(),
            (0, 0),
            "{reason:?}: valves open before"
        );
        let mut probe = TestBoard::new();
        poke(&mut probe);
        while board.counts != probe.counts {
            board.counts += (probe.counts - board.counts).clamp(-50, 50);
            if board.counts == probe.counts {
                break;
            }
            ctl.heartbeat(board.now_us);
            assert_eq!(board.tick(&mut ctl).sample.state, BenchState::Running);
        }
        poke(&mut board);
        ctl.heartbeat(board.now_us);
        let out = board.tick(&mut ctl);
        assert_safe(&out, &board, reason);
        let fault = out.fault.expect("fault");
        assert!(
            (fault.detail - detail).abs() <= 20,
            "{reason:?}: {}",
            fault.detail
        );
        // Stays safe; `stop` acknowledges → Disarmed.
        for _ in 0..10 {
            board.tick(&mut ctl);
            assert_eq!(board.last_valves(), (0, 0));
        }
        assert_eq!(ctl.stop().map(|c| c.state), Ok(BenchState::Disarmed));
    }
}

#[test]
fn invalid_sensors_and_clock_are_faults() {
    type Poke = fn(&mut TestBoard);
    let cases: [(Poke, Reason, i32); 6] = [
        (
            |b| b.force_n = f32::NAN,
            Reason::SensorFault,
            SENSOR_FORCE_INVALID,
        ),
        (
            |b| b.pressure_a_mpa = f32::INFINITY,
            Reason::SensorFault,
            SENSOR_PRESSURE_A_INVALID,
        ),
        (
            |b| b.pressure_b_mpa = -0.5,
            Reason::SensorFault,
            SENSOR_PRESSURE_B_INVALID,
        ),
        (
            |b| b.counts += 500,
            Reason::SensorFault,
            SENSOR_ENCODER_JUMP,
        ),
        (
            |b| b.now_us -= 5_000,
            Reason::InternalFault,
            INTERNAL_CLOCK_BACKWARDS,
        ),
        (
            |b| b.pressure_a_mpa = f32::NAN,
            Reason::SensorFault,
            SENSOR_PRESSURE_A_INVALID,
        ),
    ];
    for (poke, reason, detail) in cases {
        let (mut ctl, mut board) = running(config(Mode::SPma, 1), hold(5.0, 10.0));
        ctl.heartbeat(0);
        for _ in 0..10 {
            board.tick(&mut ctl);
        }
        assert_ne!(board.last_valves(), (0, 0));
        poke(&mut board);
        let out = board.tick(&mut ctl);
        assert_safe(&out, &board, reason);
        assert_eq!(out.fault.expect("fault").detail, detail);
    }
}

#[test]
fn sensor_fault_flag_is_reported_even_when_disarmed() {
    let mut ctl = Controller::with_config(config(Mode::SPma, 1)).expect("config");
    let mut board = TestBoard::new();
    board.force_n = f32::NAN;
    let out = board.tick(&mut ctl);
    assert_ne!(out.sample.flags & StateFlags::SENSOR_FAULT, 0);
    assert_eq!(out.sample.state, BenchState::Disarmed);
    assert!(out.state_change.is_none());
    assert_eq!(board.last_valves(), (0, 0));
}

#[test]
fn armed_watches_limits_with_valves_closed() {
    let mut ctl = Controller::with_config(config(Mode::SPma, 1)).expect("config");
    ctl.set_trajectory(hold(0.0, 1.0)).expect("trajectory");
    ctl.arm().expect("arm");
    let mut board = TestBoard::new();
    ctl.heartbeat(0);
    board.tick(&mut ctl);
    assert_eq!(board.last_valves(), (0, 0));
    board.force_n = 5_000.0;
    let out = board.tick(&mut ctl);
    assert_safe(&out, &board, Reason::ForceLimit);
}

#[test]
fn abort_is_a_safe_state_but_not_a_fault() {
    let (mut ctl, mut board) = running(config(Mode::SPma, 1), hold(5.0, 10.0));
    ctl.heartbeat(0);
    board.tick(&mut ctl);
    assert_ne!(board.last_valves(), (0, 0));
    let change = ctl.abort().expect("abort");
    assert_eq!(
        (change.state, change.reason),
        (BenchState::SafeState, Reason::HostAbort)
    );
    let out = board.tick(&mut ctl);
    assert_eq!(board.last_valves(), (0, 0));
    assert_ne!(out.sample.flags & StateFlags::SAFE_STATE, 0);
    assert_eq!(out.sample.flags & StateFlags::FAULT, 0);
}

// ------------------------------------------------------ illegal commands

#[test]
fn commands_out_of_state_are_refused_with_typed_errors() {
    let mut ctl = Controller::new();
    let bad = |command, state| CommandError::BadState { command, state };
    assert_eq!(ctl.arm(), Err(CommandError::NotConfigured));
    assert_eq!(
        ctl.set_trajectory(hold(0.0, 1.0)),
        Err(CommandError::NotConfigured)
    );
    assert_eq!(
        ctl.start(),
        Err(bad(CommandKind::Start, BenchState::Disarmed))
    );
    assert_eq!(
        ctl.stop(),
        Err(bad(CommandKind::Stop, BenchState::Disarmed))
    );
    assert_eq!(
        ctl.abort(),
        Err(bad(CommandKind::Abort, BenchState::Disarmed))
    );
    assert_eq!(
        ctl.estop_reset(),
        Err(bad(CommandKind::EStopReset, BenchState::Disarmed))
    );
    assert!(matches!(
        ctl.configure(config(Mode::MultiPma, 7)),
        Err(CommandError::BadConfig(ConfigError::PmaCount { .. }))
    ));
    ctl.configure(config(Mode::SPma, 1)).expect("config");
    assert_eq!(ctl.arm(), Err(CommandError::NoTrajectory));
    assert!(matches!(
        ctl.set_trajectory(sine(60.0, 1.0)),
        Err(CommandError::BadTrajectory(
            TrajectoryError::OutsideAngleLimits { .. }
        ))
    ));
    assert!(matches!(
        ctl.push_points(0, &[]),
        Err(CommandError::NoTrajectory)
    ));
    ctl.set_trajectory(sine(20.0, 1.0)).expect("trajectory");
    ctl.arm().expect("arm");
    assert_eq!(ctl.arm(), Err(bad(CommandKind::Arm, BenchState::Armed)));
    assert_eq!(
        ctl.configure(config(Mode::SPma, 1)),
        Err(bad(CommandKind::Configure, BenchState::Armed))
    );
    ctl.start().expect("start");
    assert_eq!(
        ctl.start(),
        Err(bad(CommandKind::Start, BenchState::Running))
    );
    assert_eq!(
        ctl.set_trajectory(sine(10.0, 1.0)),
        Err(bad(CommandKind::SetTrajectory, BenchState::Running))
    );
    assert_eq!(
        ctl.begin_points(4, 1.0),
        Err(bad(CommandKind::BeginPoints, BenchState::Running))
    );
}
