//! The four bench profiles load; malformed ones are refused with the file,
//! the key and the reason.

use std::path::PathBuf;

use ankle_profile::{BenchProfile, GainSet, ProfileError, controller_name, parse_controller};
use ankle_protocol::ControllerKind;
use ankle_protocol::Mode;

fn configs_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../bench-configs")
}

fn reference_text() -> String {
    std::fs::read_to_string(configs_dir().join("multi-pma-4.toml")).expect("profile is readable")
}

fn invalid(result: Result<BenchProfile, ProfileError>) -> (String, String, String) {
    match result {
        Err(ProfileError::Invalid { file, key, reason }) => (file, key, reason),
        other => panic!("expected an Invalid error, got {other:?}"),
    }
}

#[test]
fn every_profile_loads_with_its_mode() {
    let cases = [
        ("s-pma", Mode::SPma, 1),
        ("d-pma", Mode::DPma, 2),
        ("multi-pma-2", Mode::MultiPma, 2),
        ("multi-pma-4", Mode::MultiPma, 4),
    ];
    for (name, mode, n) in cases {
        let profile = BenchProfile::load(configs_dir().join(format!("{name}.toml")))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(profile.name(), name);
        assert_eq!(profile.bench.mode, mode);
        assert_eq!(profile.bench.pmas_per_side, n);
        assert_eq!(profile.default_gain_set(), GainSet::Experiment);
        for set in [GainSet::Experiment, GainSet::Simulation] {
            let configure = profile.to_configure(set);
            configure
                .validate()
                .unwrap_or_else(|e| panic!("{name} {set}: {e}"));
        }
    }
}

#[test]
fn list_dir_finds_the_four_profiles_sorted() {
    let names: Vec<String> = BenchProfile::list_dir(configs_dir())
        .expect("bench-configs loads")
        .iter()
        .map(|p| p.name().to_owned())
        .collect();
    assert_eq!(names, ["d-pma", "multi-pma-2", "multi-pma-4", "s-pma"]);
}

/// The profile holds the numbers of docs/model.md §2.8 and §3.2, and `Configure` carries them
/// with the selected gains: experiment Kp = 1000 %/rad = 17.453 %/deg,
/// Kd = 50 %/(rad/s) = 0.8727 %/(deg/s), δ = 1°; simulation 50, 5, δ = 2°.
#[test]
fn configure_carries_the_profile_and_the_gain_set() {
    let profile = BenchProfile::load(configs_dir().join("multi-pma-4.toml")).expect("loads");
    let exp = profile.to_configure(GainSet::Experiment);
    assert_eq!(exp.mode, Mode::MultiPma);
    assert_eq!(exp.pmas_per_side, 4);
    assert_eq!(exp.gains.kp_pct_per_deg, 17.453);
    assert_eq!(exp.gains.kd_pct_s_per_deg, 0.8727);
    assert_eq!(exp.error_band_deg, 1.0);
    assert_eq!(exp.control_period_us, 1000);
    assert_eq!(exp.pwm_period_us, 50_000);
    assert_eq!(exp.actuator, ankle_protocol::ActuatorModel::PAPER);
    let sim = profile.to_configure(GainSet::Simulation);
    assert_eq!(sim.gains.kp_pct_per_deg, 50.0);
    assert_eq!(sim.gains.kd_pct_s_per_deg, 5.0);
    assert_eq!(sim.error_band_deg, 2.0);
    // J = 0.5·0.172²/12 + (0.5 + 12)·0.172²/4 + ½·0.2·0.045² = 0.0938852 kg m².
    assert!((f64::from(exp.load_model.inertia_kgm2) - 0.093_885_17).abs() < 1e-6);
    let heavier = profile.to_configure_with_load(GainSet::Experiment, 5.0);
    assert_eq!(heavier.load_model.load_mass_kg, 5.0);
    assert!(heavier.load_model.inertia_kgm2 > exp.load_model.inertia_kgm2);
}

#[test]
fn unknown_key_is_rejected_with_file_key_reason() {
    let text = reference_text().replace(
        "dead_time_ms = 0.0",
        "dead_time_ms = 0.0\nvalve_lag_ms = 3.0",
    );
    let (file, key, reason) = invalid(BenchProfile::from_toml_str("bad-unknown", &text));
    assert_eq!(file, "bad-unknown");
    assert_eq!(key, "valve.valve_lag_ms");
    assert!(reason.contains("unknown field"), "{reason}");
}

#[test]
fn unknown_section_is_rejected() {
    let text = format!("{}\n[turbo]\nboost = 1\n", reference_text());
    let (_, key, reason) = invalid(BenchProfile::from_toml_str("bad-section", &text));
    assert_eq!(key, "turbo");
    assert!(reason.contains("unknown field"), "{reason}");
}

#[test]
fn missing_key_is_rejected_with_file_key_reason() {
    let text = reference_text().replace("pulley_radius_m = 0.045", "");
    let (file, key, reason) = invalid(BenchProfile::from_toml_str("bad-missing", &text));
    assert_eq!(file, "bad-missing");
    assert_eq!(key, "ankle.pulley_radius_m");
    assert!(reason.contains("missing field"), "{reason}");
}

#[test]
fn missing_nested_key_is_rejected() {
    let text = reference_text().replace("kd_pct_s_per_deg = 5.0", "");
    let (_, key, _) = invalid(BenchProfile::from_toml_str("bad-nested", &text));
    assert_eq!(key, "control.gains.simulation.kd_pct_s_per_deg");
}

#[test]
fn out_of_range_value_is_rejected_with_file_key_reason() {
    let text = reference_text().replace("load_mass_kg = 3.0", "load_mass_kg = -2.0");
    let err = BenchProfile::from_toml_str("bad-range", &text).expect_err("must fail");
    let message = err.to_string();
    assert!(message.contains("bad-range"), "{message}");
    assert!(message.contains("ankle.load_mass_kg"), "{message}");
    assert!(message.contains("out of range"), "{message}");
    assert_eq!(err.key(), Some("ankle.load_mass_kg"));
}

#[test]
fn wrong_type_is_rejected_with_its_key() {
    let text = reference_text().replace("supply_mpa = 0.4", "supply_mpa = \"high\"");
    let (_, key, _) = invalid(BenchProfile::from_toml_str("bad-type", &text));
    assert_eq!(key, "air.supply_mpa");
}

#[test]
fn mode_and_pma_count_must_agree() {
    let text = reference_text().replace("mode = \"multi-pma\"", "mode = \"s-pma\"");
    let (_, key, reason) = invalid(BenchProfile::from_toml_str("bad-mode", &text));
    assert_eq!(key, "bench.pmas_per_side");
    assert!(reason.contains("s-pma"), "{reason}");
}

#[test]
fn pwm_period_must_be_a_multiple_of_the_control_period() {
    let text = reference_text().replace("pwm_period_us = 50000", "pwm_period_us = 50500");
    let (_, key, _) = invalid(BenchProfile::from_toml_str("bad-pwm", &text));
    assert_eq!(key, "control.pwm_period_us");
}

#[test]
fn malformed_toml_names_the_line() {
    let text = reference_text().replace("[valve]", "[valve");
    let (_, key, reason) = invalid(BenchProfile::from_toml_str("bad-syntax", &text));
    assert_eq!(key, "(document)");
    assert!(reason.contains("line"), "{reason}");
}

#[test]
fn load_names_the_path_of_a_bad_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("broken.toml");
    let text = reference_text().replace("step_s = 1e-3", "step_s = 0.5");
    std::fs::write(&path, text).expect("write");
    let err = BenchProfile::load(&path).expect_err("must fail");
    let message = err.to_string();
    assert!(message.contains(&path.display().to_string()), "{message}");
    assert!(message.contains("physics.step_s"), "{message}");
    assert!(matches!(
        BenchProfile::load(dir.path().join("absent.toml")),
        Err(ProfileError::Read { .. })
    ));
}

#[test]
fn gain_set_names_parse() {
    assert_eq!(
        "experiment".parse::<GainSet>().expect("known"),
        GainSet::Experiment
    );
    assert_eq!(
        "simulation".parse::<GainSet>().expect("known"),
        GainSet::Simulation
    );
    assert!("paper".parse::<GainSet>().is_err());
}

#[test]
fn controller_key_chooses_the_control_law() {
    assert_eq!(
        parse_controller("paper").expect("known"),
        ControllerKind::Paper
    );
    assert_eq!(
        parse_controller("model").expect("known"),
        ControllerKind::ModelBased
    );
    assert_eq!(controller_name(ControllerKind::ModelBased), "model");
    assert!(parse_controller("pid").is_err());
    let profile = BenchProfile::load(configs_dir().join("multi-pma-4.toml")).expect("loads");
    assert_eq!(profile.control.controller, ControllerKind::Paper);
    let text = reference_text().replace("controller = \"paper\"", "controller = \"model\"");
    let path = std::env::temp_dir().join(format!("model-law-{}.toml", std::process::id()));
    std::fs::write(&path, text).expect("temp profile");
    let model = BenchProfile::load(&path).expect("a model-law profile loads");
    let _ = std::fs::remove_file(&path);
    assert_eq!(
        model.to_configure(GainSet::Experiment).controller,
        ControllerKind::ModelBased
    );
}

/// The profile holds the protocol's `Mode` and `ControllerKind`; their TOML
/// names stay `"multi-pma"` and `"paper"`, both ways, and a wire spelling is
/// refused with the key.
#[test]
fn mode_and_controller_keep_their_toml_names() {
    let profile = BenchProfile::load(configs_dir().join("multi-pma-4.toml")).expect("loads");
    assert_eq!(profile.bench.mode, Mode::MultiPma);
    let bench = toml::to_string(&profile.bench).expect("serialises");
    assert!(bench.contains("mode = \"multi-pma\""), "{bench}");
    let control = toml::to_string(&profile.control).expect("serialises");
    assert!(control.contains("controller = \"paper\""), "{control}");
    let text = reference_text().replace("mode = \"multi-pma\"", "mode = \"MultiPma\"");
    let (_, key, reason) = invalid(BenchProfile::from_toml_str("bad-mode", &text));
    assert_eq!(key, "bench.mode");
    assert!(reason.contains("multi-pma"), "{reason}");
}
