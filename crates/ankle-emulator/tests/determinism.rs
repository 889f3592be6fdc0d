//! A run depends only on profile, trajectory, load and seed: same inputs →
//! identical CSV bytes; the bench time the host spends between its commands
//! (a daemon over a real link) does not change the samples.

mod common;

use ankle_analysis::MetricsAccumulator;
use ankle_emulator::offline::{SampleCsv, SimulateRequest, plant_params, simulate_with_truth};
use ankle_emulator::{Outgoing, VirtualBench};
use ankle_firmware::StateFlags;
use ankle_profile::{BenchProfile, GainSet, TrajectorySpec};
use ankle_protocol::{EmulatorCommand, HostToMcu, McuToHost, Telemetry};

/// The multi-pma-4 profile with a noisy force transducer, so that the seed matters.
fn noisy_profile() -> BenchProfile {
    let path = common::profiles_dir().join("multi-pma-4.toml");
    let text = std::fs::read_to_string(path).expect("profile text");
    let noisy = text.replace("force_noise_std_n = 0.0", "force_noise_std_n = 2.0");
    assert_ne!(noisy, text, "the profile has a force_noise_std_n key");
    BenchProfile::from_toml_str("multi-pma-4-noisy", &noisy).expect("profile parses")
}

fn csv_bytes(profile: &BenchProfile, seed: u64) -> Vec<u8> {
    let trajectory = TrajectorySpec::parse("sine:20:1").expect("spec");
    let req = SimulateRequest::new(profile, trajectory, 3.0, GainSet::Experiment, seed);
    let mut csv = SampleCsv::new(Vec::new(), Some(&req.run_inputs())).expect("csv");
    simulate_with_truth(&req, |t, truth| {
        csv.write_with_truth(t, Some(truth)).expect("row")
    })
    .expect("runs");
    csv.finish().expect("flush")
}

#[test]
fn same_seed_gives_identical_csv_bytes_and_another_seed_does_not() {
    let profile = noisy_profile();
    let a = csv_bytes(&profile, 7);
    let b = csv_bytes(&profile, 7);
    assert!(a.len() > 3000 * 20, "CSV has {} bytes", a.len());
    assert!(a == b, "same seed, different CSV");
    let c = csv_bytes(&profile, 8);
    assert!(a != c, "the seed does not reach the force noise");
}

/// Drive a bench like the daemon over a link: `idle` control periods of
/// bench time pass before each command; returns the run's samples.
fn run_with_idle_periods(
    bench: &mut VirtualBench,
    profile: &BenchProfile,
    idle: usize,
) -> Vec<Telemetry> {
    let trajectory = TrajectorySpec::parse("sine:20:1")
        .and_then(|t| t.to_trajectory(2.0))
        .expect("trajectory");
    let commands = [
        HostToMcu::hello(),
        HostToMcu::Configure(profile.to_configure(GainSet::Experiment)),
        HostToMcu::Emulator(EmulatorCommand::SetPlant {
            load_kg: 3.0,
            disturbance_nm: 0.0,
        }),
        HostToMcu::Emulator(EmulatorCommand::ResetPlant { seed: 3 }),
        HostToMcu::SetTrajectory(trajectory),
        HostToMcu::Arm,
        HostToMcu::Start,
    ];
    let mut out = Vec::new();
    let mut samples = Vec::new();
    let collect = |out: &mut Outgoing, samples: &mut Vec<Telemetry>| -> bool {
        let mut finished = false;
        for env in out.drain(..) {
            match env.msg {
                McuToHost::Telemetry(t) if t.flags & StateFlags::RUNNING != 0 => samples.push(t),
                McuToHost::RunFinished { .. } => finished = true,
                McuToHost::Nack { code, .. } => panic!("refused: {code:?}"),
                _ => {}
            }
        }
        finished
    };
    // After a completed run the core holds Armed; `Stop` disarms it.
    if bench.state() == ankle_firmware::BenchState::Armed {
        bench.handle(1000, &HostToMcu::Stop, &mut out);
        collect(&mut out, &mut samples);
    }
    for (seq, cmd) in commands.iter().enumerate() {
        for _ in 0..idle {
            bench.step(&mut out);
        }
        bench.handle(seq as u32, cmd, &mut out);
        collect(&mut out, &mut samples);
    }
    let mut seq = commands.len() as u32;
    loop {
        bench.step(&mut out);
        if collect(&mut out, &mut samples) {
            return samples;
        }
        if bench.bench_time_us().is_multiple_of(50_000) {
            let hb = HostToMcu::Heartbeat {
                host_time_us: 0,
                ack_mcu_time_us: bench.mcu_time_us(),
            };
            bench.handle(seq, &hb, &mut out);
            seq += 1;
            collect(&mut out, &mut samples);
        }
    }
}

/// The error samples and recruitment of a run, without the MCU clock and
/// sequence numbers (those legitimately depend on what came before).
fn shape(samples: &[Telemetry]) -> Vec<(i32, i32, i32, u8, u8, u16, u16)> {
    samples
        .iter()
        .map(|t| {
            (
                t.encoder_counts,
                t.desired_angle_mdeg,
                t.force_cn,
                t.recruited_a,
                t.recruited_b,
                t.duty_a_permille,
                t.duty_b_permille,
            )
        })
        .collect()
}

fn rmse(samples: &[Telemetry]) -> f64 {
    let mut acc = MetricsAccumulator::default();
    samples.iter().for_each(|t| acc.push(t));
    acc.finish().rmse_deg.expect("samples")
}

#[test]
fn idle_time_between_commands_and_a_previous_run_do_not_change_the_samples() {
    let profile = noisy_profile();
    let fresh = |idle| {
        let mut bench = VirtualBench::new(plant_params(&profile), 99).expect("bench");
        run_with_idle_periods(&mut bench, &profile, idle)
    };
    let immediate = fresh(0);
    let slow_host = fresh(37);
    assert_eq!(immediate.len(), 2000);
    assert!(
        shape(&immediate) == shape(&slow_host),
        "idle periods changed the run"
    );
    // A second run on the same bench, after the first left the ankle away
    // from 0: ResetPlant makes it the same run again.
    let mut bench = VirtualBench::new(plant_params(&profile), 5).expect("bench");
    let first = run_with_idle_periods(&mut bench, &profile, 3);
    let second = run_with_idle_periods(&mut bench, &profile, 11);
    assert!(
        shape(&first) == shape(&second),
        "the previous run leaked into the next"
    );
    assert_eq!(rmse(&first).to_bits(), rmse(&immediate).to_bits());
}
