//! The twin and the calibration (docs/model.md §5), offline: a bench whose
//! true plant differs from its profile (≥ 4 parameters, a dead time and a
//! force scale among them) is recorded on three trajectories; the twin on
//! the profile's plant diverges; the calibration recovers every perturbed
//! parameter from the recordings and brings a held-out run's twin close;
//! a pair the runs cannot separate is reported as such; bad input is
//! refused with the item named.

use ankle_emulator::PlantFile;
use ankle_emulator::offline::calibrate::{
    CalibrationError, CalibrationRequest, Recording, calibrate, fit_param, parse_fit_param,
};
use ankle_emulator::offline::twin::twin;
use ankle_emulator::offline::{SimulateRequest, plant_params, simulate};
use ankle_model::PlantParams;
use ankle_profile::{BenchProfile, GainSet, TrajectorySpec};
use ankle_protocol::Telemetry;

/// The bench's true plant: four parameters away from the profile.
const TRUE_PLANT: &str = "\
[pma]
force_scale = 0.9
[valve]
dead_time_ms = 8.0
discharge_coefficient = 0.55
[ankle]
damping_nms_per_rad = 2.5
";

/// Run length of the recordings, s (short: the test must stay cheap).
const RUN_S: f64 = 4.0;

fn profile() -> BenchProfile {
    BenchProfile::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../bench-configs/multi-pma-4.toml"
    ))
    .expect("profile")
}

fn true_plant(profile: &BenchProfile) -> PlantParams {
    let file = PlantFile::parse("true-plant.toml", TRUE_PLANT).expect("plant file");
    plant_params(&file.apply(profile).expect("apply"))
}

fn record(profile: &BenchProfile, plant: Option<PlantParams>, trajectory: &str) -> Vec<Telemetry> {
    let mut req = SimulateRequest::new(
        profile,
        TrajectorySpec::parse(trajectory).expect("trajectory"),
        RUN_S,
        GainSet::Experiment,
        1,
    );
    req.plant = plant;
    let mut samples = Vec::new();
    simulate(&req, |t| samples.push(*t)).expect("simulate");
    samples
}

fn recording(name: &str, samples: Vec<Telemetry>) -> Recording {
    Recording {
        name: name.to_owned(),
        samples,
        control_period_us: 1000,
    }
}

fn twin_rmse(
    profile: &BenchProfile,
    plant: PlantParams,
    trajectory: &str,
    bench: &[Telemetry],
) -> f64 {
    let mut req = SimulateRequest::new(
        profile,
        TrajectorySpec::parse(trajectory).expect("trajectory"),
        RUN_S,
        GainSet::Experiment,
        1,
    );
    req.plant = Some(plant);
    twin(&req, bench).expect("twin").comparison.angle_rmse_deg
}

#[test]
fn the_twin_of_a_plain_run_agrees_exactly() {
    let profile = profile();
    let bench = record(&profile, None, "sine:20:2");
    let mut req = SimulateRequest::new(
        &profile,
        TrajectorySpec::parse("sine:20:2").expect("trajectory"),
        RUN_S,
        GainSet::Experiment,
        1,
    );
    req.plant = Some(plant_params(&profile));
    let c = twin(&req, &bench).expect("twin").comparison;
    assert_eq!(c.samples_compared, bench.len() as u64);
    assert_eq!(c.angle_rmse_deg, 0.0);
    assert_eq!(c.angle_max_abs_deg, 0.0);
    assert_eq!((c.pressure_rmse_kpa.a, c.pressure_rmse_kpa.b), (0.0, 0.0));
    assert_eq!(c.valve_agreement, 1.0);
    assert_eq!(c.recruitment_agreement, 1.0);
}

#[test]
fn calibration_recovers_a_perturbed_plant_and_closes_the_twin_gap() {
    let profile = profile();
    let truth = true_plant(&profile);
    let runs = vec![
        recording("sine 1", record(&profile, Some(truth), "sine:20:1")),
        recording("sine 2", record(&profile, Some(truth), "sine:20:2")),
        recording("step", record(&profile, Some(truth), "step:0:15:0.5")),
    ];
    let held_out_trajectory = "sine:15:3:5";
    let held_out = record(&profile, Some(truth), held_out_trajectory);

    // The twin on the profile's plant sees the difference.
    let before = twin_rmse(
        &profile,
        plant_params(&profile),
        held_out_trajectory,
        &held_out,
    );
    assert!(before > 0.05, "twin RMSE before calibration {before}°");

    let params = [
        "pma.force_scale",
        "valve.dead_time_ms",
        "valve.discharge_coefficient",
        "ankle.damping_nms_per_rad",
    ]
    .iter()
    .map(|k| parse_fit_param(k).expect("param"))
    .collect();
    let req = CalibrationRequest {
        base: plant_params(&profile),
        runs: &runs,
        held_out: &[],
        params,
        stride: 10,
        max_iters: 300,
    };
    let report = calibrate(&req, &|_| {}).expect("calibrate");
    let value = |key: &str| {
        report
            .params
            .iter()
            .find(|p| p.key == key)
            .map(|p| p.value)
            .expect("fitted")
    };
    let within = |key: &str, truth: f64| {
        let v = value(key);
        assert!(
            (v - truth).abs() <= 0.05 * truth.abs(),
            "{key}: fitted {v}, true {truth}\n{report:#?}"
        );
    };
    within("pma.force_scale", 0.9);
    within("valve.discharge_coefficient", 0.55);
    within("ankle.damping_nms_per_rad", 2.5);
    let dead = value("valve.dead_time_ms");
    assert!(
        (dead - 8.0).abs() <= 1.0,
        "dead time {dead} ms\n{report:#?}"
    );
    assert!(report.after.cost < report.before.cost);
    assert!(report.not_identifiable.is_empty(), "{report:#?}");
    assert!(report.params.iter().all(|p| p.std_error.is_some()));

    // The twin on the calibrated plant, on the run it was not fitted to.
    let file = PlantFile::from_values("calibrated.toml", report.values()).expect("values");
    let calibrated = plant_params(&file.apply(&profile).expect("apply"));
    let after = twin_rmse(&profile, calibrated, held_out_trajectory, &held_out);
    assert!(
        after <= 0.1 * before,
        "held-out twin RMSE {after}° after vs {before}° before"
    );
}

#[test]
fn a_pair_the_runs_cannot_separate_is_reported_as_not_identifiable() {
    // The valve flow depends on C_d D² only: the runs cannot tell C_d from D.
    let profile = profile();
    let truth = true_plant(&profile);
    let runs = vec![recording(
        "sine 2",
        record(&profile, Some(truth), "sine:20:2"),
    )];
    let req = CalibrationRequest {
        base: plant_params(&profile),
        runs: &runs,
        held_out: &[],
        params: vec![
            parse_fit_param("valve.discharge_coefficient").expect("param"),
            parse_fit_param("valve.port_diameter_mm").expect("param"),
        ],
        stride: 20,
        max_iters: 60,
    };
    let report = calibrate(&req, &|_| {}).expect("calibrate");
    assert!(
        report
            .not_identifiable
            .contains(&"valve.discharge_coefficient")
            && report.not_identifiable.contains(&"valve.port_diameter_mm"),
        "{report:#?}"
    );
    assert!(!report.correlations.is_empty());
}

#[test]
fn bad_calibration_input_is_refused_naming_the_item() {
    let unknown = parse_fit_param("valve.dead_time").expect_err("unknown");
    assert!(matches!(unknown, CalibrationError::UnknownParam(ref k) if k == "valve.dead_time"));
    let bounds = fit_param("valve.dead_time_ms", -5.0, 10.0).expect_err("bounds");
    assert!(
        bounds.to_string().contains("valve.dead_time_ms"),
        "{bounds}"
    );
    let bounds = parse_fit_param("pma.force_scale=0.1:0.9").expect_err("bounds");
    assert!(bounds.to_string().contains("pma.force_scale"), "{bounds}");
    let profile = profile();
    let empty = vec![recording("empty run", Vec::new())];
    let req = CalibrationRequest {
        base: plant_params(&profile),
        runs: &empty,
        held_out: &[],
        params: vec![parse_fit_param("pma.force_scale").expect("param")],
        stride: 1,
        max_iters: 10,
    };
    let err = calibrate(&req, &|_| {}).expect_err("no samples");
    assert!(err.to_string().contains("empty run"), "{err}");
}
