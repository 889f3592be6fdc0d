//! The host follows the MCU's state it is told. After a run the MCU is
//! `Armed` (`State(Armed, TrajectoryDone)`), where the protocol's table
//! refuses `Configure`: the next run must not send a `Configure` the MCU
//! must refuse — the daemon's client refuses it locally, and the run's
//! set-up sends `Stop` (Armed → Disarmed) then `Configure`. The device is the
//! fake MCU, which executes the protocol's state function and records every
//! command it refused.

use std::time::Duration;

use ankle_e2e::fake_mcu::{FakeBench, Script};
use ankle_e2e::sine_run;

#[test]
fn back_to_back_runs_send_no_command_the_mcu_must_refuse() {
    let b = FakeBench::connected(Script::default());
    for _ in 0..2 {
        let id = b.daemon.submit(&sine_run("multi-pma-4", 10.0, 1.0, 1.0));
        let run = b.daemon.wait_finished(id, Duration::from_secs(30));
        assert_eq!(run["state"], "completed", "{run}");
        assert_eq!(run["verdict"], "pass", "{run}");
    }
    let seen = b.fake.observed();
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
    drop(b);
}
