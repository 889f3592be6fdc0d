//! The model-based law (`ankle_firmware::law::model_based`) against the paper's
//! law on the same plant (docs/model.md §3.5, §4.3), through `reproduce`'s runs: both laws
//! see the same profile, trajectory, seed and plant; both are told the
//! nominal 3 kg load.
//!
//! The margins are the ones measured with `ankle-emulator reproduce` (seed 1,
//! the parameters of docs/model.md §2.8), less a tolerance for later calibration of the
//! plant; each test states the measured figures.

use std::path::PathBuf;

use ankle_emulator::VirtualBench;
use ankle_emulator::offline::plant_params;
use ankle_emulator::offline::reproduce::{
    CaseResult, ReproduceOptions, Section, Variant, paper_cases, robustness_cases, run_case_with,
};
use ankle_firmware::Law;
use ankle_profile::{BenchProfile, GainSet, TrajectorySpec};
use ankle_protocol::{ControllerKind, EmulatorCommand, HostToMcu, McuToHost};

fn options() -> ReproduceOptions {
    ReproduceOptions::new(PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../bench-configs"
    )))
}

/// Both laws on one case and variant: (paper, model).
fn both(
    case: &ankle_emulator::offline::reproduce::PaperCase,
    variant: &Variant,
) -> (CaseResult, CaseResult) {
    let o = options();
    let run = |c| run_case_with(case, c, variant, &o).expect("runs");
    (run(ControllerKind::Paper), run(ControllerKind::ModelBased))
}

fn air(c: &CaseResult) -> f64 {
    c.air_g.expect("the virtual MCU reports air")
}

/// Measured (paper RMSE − model RMSE, paper air − model air):
/// N = 2 ω = 1: 2.042 − 0.244 = 1.80°, 5.208 − 4.611 = 0.60 g;
/// N = 2 ω = 2: 2.225 − 0.423 = 1.80°, 5.353 − 5.075 = 0.28 g;
/// N = 4 ω = 1: 1.838 − 0.244 = 1.59°, 9.899 − 4.611 = 5.29 g;
/// N = 4 ω = 2: 2.027 − 0.423 = 1.60°, 9.951 − 5.075 = 4.88 g.
#[test]
fn model_law_beats_the_papers_in_every_experiment_case_with_less_air() {
    let margins = [
        ("multi-pma-2", 1.0, 1.5, 0.4),
        ("multi-pma-2", 2.0, 1.5, 0.15),
        ("multi-pma-4", 1.0, 1.3, 4.5),
        ("multi-pma-4", 2.0, 1.3, 4.0),
    ];
    let o = options();
    let cases: Vec<_> = paper_cases()
        .into_iter()
        .filter(|c| c.section == Section::Experiment)
        .collect();
    assert_eq!(cases.len(), margins.len());
    for (profile, omega, rmse_margin_deg, air_margin_g) in margins {
        let case = cases
            .iter()
            .find(|c| c.profile == profile && c.omega_rad_s == omega)
            .expect("an experiment case");
        let (paper, model) = both(case, &Variant::nominal(Section::Experiment, &o));
        let label = format!("{profile} ω = {omega}");
        assert!(
            paper.rmse_deg - model.rmse_deg >= rmse_margin_deg,
            "{label}: RMSE paper {:.4}° model {:.4}°, margin below {rmse_margin_deg}°",
            paper.rmse_deg,
            model.rmse_deg
        );
        assert!(
            air(&paper) - air(&model) >= air_margin_g,
            "{label}: air paper {:.3} g model {:.3} g, margin below {air_margin_g} g",
            air(&paper),
            air(&model)
        );
    }
}

/// The model-based law's targets (docs/model.md §4.3), N = 4: RMSE ≤ 0.6° at 20 sin t and ≤ 1.0° at
/// 20 sin 2t. Measured 0.244° and 0.423°, error ranges [−0.66, 1.07]° and
/// [−0.88, 2.21]° (the largest errors are the first 0.2 s, from rest); held
/// here at 0.35° and 0.55°.
#[test]
fn model_law_meets_the_n4_targets_with_room() {
    let o = options();
    for (omega, held_deg, target_deg) in [(1.0, 0.35, 0.6), (2.0, 0.55, 1.0)] {
        let case = paper_cases()
            .into_iter()
            .find(|c| {
                c.section == Section::Experiment
                    && c.profile == "multi-pma-4"
                    && c.omega_rad_s == omega
            })
            .expect("case");
        let model = run_case_with(
            &case,
            ControllerKind::ModelBased,
            &Variant::nominal(Section::Experiment, &o),
            &o,
        )
        .expect("runs");
        assert!(
            model.rmse_deg <= target_deg,
            "ω = {omega}: {}",
            model.rmse_deg
        );
        assert!(
            model.rmse_deg <= held_deg,
            "ω = {omega}: {}",
            model.rmse_deg
        );
        assert!(
            model.err_max_deg < 2.6 && model.err_min_deg > -1.2,
            "ω = {omega}: [{}, {}]",
            model.err_min_deg,
            model.err_max_deg
        );
        assert!(model.stall_intervals_s.is_empty(), "{model:?}");
    }
}

/// Every robustness case (N = 4, ω = 1 and 2: plant load 1/3/5 kg with both
/// laws told 3 kg, valve dead time 10 ms, force noise 5 N): the model-based
/// law has the lower RMSE and uses less air. Smallest measured margins:
/// RMSE 1.39° (1 kg, ω = 1: 1.626 − 0.238), air 3.55 g (5 kg, ω = 2:
/// 10.252 − 6.700); held at 1.2° and 3.0 g. The model law's worst RMSE is
/// 0.54° (5 kg, ω = 2), held at 0.8°.
#[test]
fn model_law_stays_ahead_in_every_robustness_case() {
    let o = options();
    let cases = robustness_cases(&o);
    assert_eq!(cases.len(), 10);
    for (case, variant) in &cases {
        let (paper, model) = both(case, variant);
        let label = format!("ω = {} {}", case.omega_rad_s, variant.name);
        assert!(
            paper.rmse_deg - model.rmse_deg >= 1.2,
            "{label}: RMSE paper {:.4}° model {:.4}°",
            paper.rmse_deg,
            model.rmse_deg
        );
        assert!(
            air(&paper) - air(&model) >= 3.0,
            "{label}: air paper {:.3} g model {:.3} g",
            air(&paper),
            air(&model)
        );
        assert!(
            model.rmse_deg < 0.8,
            "{label}: model {:.4}°",
            model.rmse_deg
        );
    }
}

/// The load the law is not told: the plant carries 1 or 5 kg, the law is
/// told 3 kg; by the end of a 12 s 20 sin t run its estimate (eq 9–12 from
/// the force transducer) is within 0.2 kg of the truth (measured: 1.061 kg
/// and 4.939 kg; the rest is the prior and J (θ̈ − θ̈d)).
#[test]
fn model_law_estimates_a_load_it_was_not_told() {
    let profile = BenchProfile::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../bench-configs/multi-pma-4.toml"
    ))
    .expect("profile");
    for plant_kg in [1.0, 5.0] {
        let estimate = f64::from(estimated_load_after_run(&profile, plant_kg, 3.0));
        assert!(
            (estimate - plant_kg).abs() < 0.2,
            "plant {plant_kg} kg, told 3 kg: estimate {estimate:.3} kg"
        );
    }
}

/// Run 20 sin t for 12 s on a `VirtualBench` whose plant carries `plant_kg`
/// while `Configure` says `told_kg`; the model law's load estimate at the end.
fn estimated_load_after_run(profile: &BenchProfile, plant_kg: f64, told_kg: f64) -> f32 {
    let mut bench = VirtualBench::new(plant_params(profile), 1).expect("bench");
    let mut configure = profile.to_configure_with_load(GainSet::Experiment, told_kg);
    configure.controller = ControllerKind::ModelBased;
    configure.heartbeat_timeout_ms = 0;
    let trajectory = TrajectorySpec::parse("sine:20:1")
        .expect("spec")
        .to_trajectory(12.0)
        .expect("trajectory");
    let mut out = Vec::new();
    let messages = [
        HostToMcu::hello(),
        HostToMcu::Configure(configure),
        HostToMcu::Emulator(EmulatorCommand::SetPlant {
            load_kg: plant_kg as f32,
            disturbance_nm: 0.0,
        }),
        HostToMcu::Emulator(EmulatorCommand::ResetPlant { seed: 1 }),
        HostToMcu::SetTrajectory(trajectory),
        HostToMcu::Arm,
        HostToMcu::Start,
    ];
    for (seq, msg) in messages.iter().enumerate() {
        bench.handle(seq as u32, msg, &mut out);
        assert!(
            !out.iter().any(|m| matches!(m.msg, McuToHost::Nack { .. })),
            "{msg:?} refused: {out:?}"
        );
        out.clear();
    }
    let mut estimate = f32::NAN;
    for _ in 0..11_990 {
        bench.step(&mut out);
        out.clear();
        if let Some(Law::ModelBased(law)) = bench.controller().law() {
            estimate = law.estimator().load_mass_kg();
        }
    }
    estimate
}
