//! Cost of one control period of the virtual MCU: `VirtualBench::step` =
//! firmware `Controller::step` + the plant's RK4 sub-steps at the profile's
//! physics step (1 ms by default) + sensors
//! + telemetry, Multi-PMA N = 4 running 20 sin t with a 3 kg load.
//!
//! Run: `cargo bench -p ankle-emulator --bench control_period`.
//! The long-run figure (simulated seconds per wall second) is the
//! `simulate_speed` bench: `cargo bench -p ankle-emulator --bench simulate_speed`.

use std::hint::black_box;
use std::path::Path;

use ankle_emulator::VirtualBench;
use ankle_emulator::offline::plant_params;
use ankle_profile::{BenchProfile, GainSet, TrajectorySpec};
use ankle_protocol::{EmulatorCommand, HostToMcu, McuToHost};
use criterion::{Criterion, criterion_group, criterion_main};

fn running_bench(profile_name: &str, gains: GainSet) -> VirtualBench {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../bench-configs");
    let profile = BenchProfile::load(dir.join(format!("{profile_name}.toml"))).expect("profile");
    let mut bench = VirtualBench::new(plant_params(&profile), 1).expect("plant");
    let mut configure = profile.to_configure(gains);
    configure.heartbeat_timeout_ms = 0; // the bench loop sends no heartbeats
    let trajectory = TrajectorySpec::parse("sine:20:1")
        .and_then(|t| t.to_trajectory(86_400.0))
        .expect("trajectory");
    let mut out = Vec::new();
    let msgs = [
        HostToMcu::hello(),
        HostToMcu::Configure(configure),
        HostToMcu::Emulator(EmulatorCommand::SetPlant {
            load_kg: 3.0,
            disturbance_nm: 0.0,
        }),
        HostToMcu::Emulator(EmulatorCommand::ResetPlant { seed: 1 }),
        HostToMcu::SetTrajectory(trajectory),
        HostToMcu::Arm,
        HostToMcu::Start,
    ];
    for (seq, msg) in msgs.iter().enumerate() {
        out.clear();
        bench.handle(seq as u32, msg, &mut out);
        assert!(
            !out.iter().any(|m| matches!(m.msg, McuToHost::Nack { .. })),
            "refused: {msg:?} → {out:?}"
        );
    }
    // Into the motion, past the start transient.
    for _ in 0..1_000 {
        out.clear();
        bench.step(&mut out);
    }
    bench
}

fn control_period(c: &mut Criterion) {
    for (profile, gains) in [
        ("multi-pma-4", GainSet::Simulation),
        ("multi-pma-4", GainSet::Experiment),
        ("s-pma", GainSet::Simulation),
    ] {
        let mut bench = running_bench(profile, gains);
        let mut out = Vec::with_capacity(8);
        c.bench_function(&format!("virtual_bench_step/{profile}/{gains}"), |b| {
            b.iter(|| {
                out.clear();
                black_box(bench.step(&mut out));
            });
        });
    }
}

criterion_group!(benches, control_period);
criterion_main!(benches);
