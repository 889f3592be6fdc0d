//! Trajectory specs of the command line.

use ankle_profile::TrajectorySpec;
use ankle_protocol::Trajectory;

#[test]
fn sine_spec_becomes_the_protocol_sine() {
    let spec = TrajectorySpec::parse("sine:20:1").expect("valid");
    assert_eq!(
        spec.to_trajectory(10.0).expect("valid"),
        Trajectory::Sine {
            amplitude_deg: 20.0,
            omega_rad_s: 1.0,
            offset_deg: 0.0,
            duration_s: 10.0
        }
    );
    assert_eq!(spec.angle_range_deg(), (-20.0, 20.0));
    let offset = TrajectorySpec::parse("sine:10:2:5").expect("valid");
    assert_eq!(offset.angle_range_deg(), (-5.0, 15.0));
}

#[test]
fn step_ramp_chirp_specs() {
    assert_eq!(
        TrajectorySpec::parse("step:0:15:0.5")
            .expect("valid")
            .to_trajectory(2.0)
            .expect("valid"),
        Trajectory::Step {
            from_deg: 0.0,
            to_deg: 15.0,
            at_s: 0.5,
            duration_s: 2.0
        }
    );
    assert_eq!(
        TrajectorySpec::parse("ramp:-10:10:5")
            .expect("valid")
            .to_trajectory(6.0)
            .expect("valid"),
        Trajectory::Ramp {
            from_deg: -10.0,
            to_deg: 10.0,
            rate_deg_s: 5.0,
            duration_s: 6.0
        }
    );
    assert_eq!(
        TrajectorySpec::parse("chirp:15:0.1:2")
            .expect("valid")
            .to_trajectory(20.0)
            .expect("valid"),
        Trajectory::Chirp {
            amplitude_deg: 15.0,
            f0_hz: 0.1,
            f1_hz: 2.0,
            duration_s: 20.0
        }
    );
}

#[test]
fn display_round_trips() {
    for text in [
        "sine:20:1",
        "sine:10:2:5",
        "step:0:15:0.5",
        "ramp:-10:10:5",
        "chirp:15:0.1:2",
    ] {
        let spec = TrajectorySpec::parse(text).expect("valid");
        assert_eq!(spec.to_string(), text);
        assert_eq!(
            TrajectorySpec::parse(&spec.to_string()).expect("valid"),
            spec
        );
    }
}

#[test]
fn bad_specs_are_refused_with_a_reason() {
    for (text, needle) in [
        ("", "unknown kind"),
        ("square:1:2", "unknown kind"),
        ("sine:20", "wrong number of fields"),
        ("sine:20:1:0:9", "wrong number of fields"),
        ("step:0:x:1", "not a finite number"),
        ("sine:20:NaN", "not a finite number"),
        ("sine:20:inf", "not a finite number"),
        ("sine:120:1", "beyond"),
        ("sine:20:-1", "omega_rad_s"),
        ("ramp:0:10:0", "rate_deg_s"),
        ("chirp:10:-1:2", "f0_hz"),
        ("step:0:10:-1", "at_s"),
    ] {
        let err = TrajectorySpec::parse(text).expect_err(text);
        let message = err.to_string();
        assert!(message.contains(needle), "{text}: {message}");
        assert!(message.contains(&format!("`{text}`")), "{text}: {message}");
    }
}

#[test]
fn duration_must_be_positive_and_bounded() {
    let spec = TrajectorySpec::parse("sine:20:1").expect("valid");
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, 1.0e6] {
        assert!(spec.to_trajectory(bad).is_err(), "{bad}");
    }
}
