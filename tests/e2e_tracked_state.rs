//! The host follows the MCU's state it is told. After a run the MCU is
//! `Armed` (`State(Armed, TrajectoryDone)`), where the protocol's table
//! refuses `Configure`: the next run must not send a `Configure` the MCU
//! must refuse — the daemon's client refuses it locally, and the run's
//! set-up sends `Stop` (Armed → Disarmed) then `Configure`. The device is the
//! fake MCU, which executes the protocol's state function and records every
//! command it refused.

use std::time::Duration;

use ankle_e2e::fake_mcu::{FakeMcu, Script};
use ankle_e2e::{Daemon, RELAXED_WATCHDOG, sine_run};

#[test]
fn back_to_back_runs_send_no_command_the_mcu_must_refuse() {
    let dir = tempfile::tempdir().expect("temp dir");
    let fake = FakeMcu::start(Script::default());
    let daemon = Daemon::start(
        &dir.path().join("data"),
        &[
            "--serial",
            &fake.path,
            RELAXED_WATCHDOG[0],
            RELAXED_WATCHDOG[1],
        ],
    );
    daemon.wait_connected(Duration::from_secs(15));
    for _ in 0..2 {
        let id = daemon.submit(&sine_run("multi-pma-4", 10.0, 1.0, 1.0));
        let run = daemon.wait_finished(id, Duration::from_secs(30));
        assert_eq!(run["state"], "completed", "{run}");
        assert_eq!(run["verdict"], "pass", "{run}");
    }
    let seen = fake.observed();
    assert_eq!(seen.runs, 2);
    assert_eq!(seen.refusals, vec![], "commands: {:?}", seen.commands);
    let first_start = seen
        .commands
        .iter()
        .position(|c| *c == "Start")
        .expect("a Start");
    assert_eq!(
        &seen.commands[first_start + 1..],
        &["Stop", "Configure", "SetTrajectory", "Arm", "Start"],
        "the second run's set-up: {:?}",
        seen.commands
    );
    drop(daemon);
}
