//! Tuning sweep of the model-based law: the firmware core over the plant
//! (as `VirtualBench` steps them), with a `ModelTuning` given on the command
//! line, on the experiment cases and the robustness cases.
//!
//! `cargo run -p ankle-emulator --example model_law_sweep -- [key=value ...]`
//! keys: the `ModelTuning` field names; `controller=paper|model`.

use ankle_emulator::offline::plant_params;
use ankle_firmware::{Board, ControlConfig, Controller, ControllerKind, ModelTuning, Side};
use ankle_model::{Plant, Sensors, ValveInputs};
use ankle_profile::{BenchProfile, GainSet};

struct PlantBoard<'a> {
    plant: &'a Plant,
    sensors: &'a mut Sensors,
    now_us: u64,
    valves: (u8, u8),
    recruited: (u8, u8),
}

impl Board for PlantBoard<'_> {
    fn set_valves(&mut self, a: u8, b: u8) {
        self.valves = (a, b);
    }
    fn set_recruited(&mut self, a: u8, b: u8) {
        self.recruited = (a, b);
    }
    fn encoder_counts(&mut self) -> i32 {
        self.sensors.encoder.counts(self.plant.angle_rad())
    }
    fn force_n(&mut self) -> f32 {
        self.sensors.force.read_n(self.plant.net_tendon_force_n()) as f32
    }
    fn pressure_mpa(&mut self, side: Side) -> f32 {
        let s = match side {
            Side::A => ankle_model::Side::A,
            Side::B => ankle_model::Side::B,
        };
        self.plant.side_pressure_mpa(s) as f32
    }
    fn now_us(&self) -> u64 {
        self.now_us
    }
}

struct Case {
    profile: &'static str,
    omega: f32,
    load_kg: f64,
    dead_ms: f64,
    noise_n: f64,
}

fn run(case: &Case, kind: ControllerKind, tuning: ModelTuning) -> (f64, f64, f64, f64, f64) {
    let profile =
        BenchProfile::load(format!("bench-configs/{}.toml", case.profile)).expect("profile");
    let mut params = plant_params(&profile);
    params.ankle.load_mass_kg = case.load_kg;
    params.valve.dead_time_ms = case.dead_ms;
    params.sensors.force_noise_std_n = case.noise_n;
    let mut plant = Plant::new(params).expect("plant");
    let mut sensors = Sensors::new(&params.sensors, 1).expect("sensors");
    let mut cfg = ControlConfig::from(profile.to_configure_with_load(GainSet::Experiment, 3.0));
    cfg.controller = kind;
    cfg.model_tuning = tuning;
    cfg.heartbeat_timeout_ms = 0;
    let mut ctl = Controller::with_config(cfg).expect("config");
    ctl.set_trajectory(ankle_firmware::Trajectory::Parametric(
        ankle_firmware::Parametric::Sine {
            amplitude_deg: 20.0,
            omega_rad_s: case.omega,
            offset_deg: 0.0,
            duration_s: 12.0,
        },
    ))
    .expect("traj");
    let mut now_us = 0u64;
    let mut step = |ctl: &mut Controller, plant: &mut Plant, sensors: &mut Sensors| {
        let mut board = PlantBoard {
            plant,
            sensors,
            now_us,
            valves: (0, 0),
            recruited: (0, 0),
        };
        let out = ctl.step(&mut board);
        let (va, vb) = board.valves;
        let (na, nb) = board.recruited;
        let first = |n: u8| ankle_firmware::board::first_n_mask(n);
        plant.advance(
            1e-3,
            &ValveInputs::new(va | (vb << 4), first(na) | (first(nb) << 4)),
        );
        now_us += 1000;
        out
    };
    for _ in 0..14 {
        step(&mut ctl, &mut plant, &mut sensors);
    }
    ctl.arm().expect("arm");
    ctl.start().expect("start");
    let air0 = plant.supply_air_used_g();
    let sw0 = plant.valve_switch_count();
    let (mut n, mut sq, mut lo, mut hi) = (0u64, 0.0f64, f64::MAX, f64::MIN);
    loop {
        let out = step(&mut ctl, &mut plant, &mut sensors);
        if out.sample.flags & ankle_firmware::StateFlags::RUNNING != 0 {
            let e = f64::from(out.sample.error_deg());
            n += 1;
            sq += e * e;
            lo = lo.min(e);
            hi = hi.max(e);
        }
        if !ctl.state().is_controlling() {
            break;
        }
    }
    let sw = (plant.valve_switch_count() - sw0) as f64 / 12.0;
    (
        (sq / n as f64).sqrt(),
        lo,
        hi,
        plant.supply_air_used_g() - air0,
        sw,
    )
}

fn main() {
    let mut t = ModelTuning::DEFAULT;
    let mut only_model = false;
    for arg in std::env::args().skip(1) {
        let (k, v) = arg.split_once('=').expect("key=value");
        if k == "only" {
            only_model = v == "model";
            continue;
        }
        let v: f32 = v.parse().expect("number");
        match k {
            "kp" => t.kp_nm_per_deg = v,
            "ki" => t.ki_nm_per_deg_s = v,
            "kd" => t.kd_nm_s_per_deg = v,
            "ilim" => t.integral_limit_nm = v,
            "kpp" => t.pressure_gain_per_mpa = v,
            "lead" => t.pressure_lead_s = v,
            "horizon" => t.recruit_horizon_s = v,
            "samples" => t.recruit_samples = v as u8,
            "margin" => t.recruit_margin = v,
            "usable" => t.usable_supply_fraction = v,
            "mem" => t.estimator_memory_s = v,
            "prior" => t.estimator_prior_weight = v,
            other => panic!("unknown key {other}"),
        }
    }
    let c = |profile, omega, load_kg, dead_ms, noise_n| Case {
        profile,
        omega,
        load_kg,
        dead_ms,
        noise_n,
    };
    let cases = [
        c("multi-pma-2", 1.0, 3.0, 0.0, 0.0),
        c("multi-pma-2", 2.0, 3.0, 0.0, 0.0),
        c("multi-pma-4", 1.0, 3.0, 0.0, 0.0),
        c("multi-pma-4", 2.0, 3.0, 0.0, 0.0),
        c("multi-pma-4", 1.0, 1.0, 0.0, 0.0),
        c("multi-pma-4", 2.0, 1.0, 0.0, 0.0),
        c("multi-pma-4", 1.0, 5.0, 0.0, 0.0),
        c("multi-pma-4", 2.0, 5.0, 0.0, 0.0),
        c("multi-pma-4", 1.0, 3.0, 10.0, 0.0),
        c("multi-pma-4", 2.0, 3.0, 10.0, 0.0),
        c("multi-pma-4", 1.0, 3.0, 0.0, 5.0),
        c("multi-pma-4", 2.0, 3.0, 0.0, 5.0),
    ];
    println!(
        "case                         paper: rmse  range          air   sw/s | model: rmse  range          air   sw/s"
    );
    for case in &cases {
        let label = format!(
            "{} w{} {}kg {}ms {}N",
            case.profile, case.omega, case.load_kg, case.dead_ms, case.noise_n
        );
        let m = run(case, ControllerKind::ModelBased, t);
        let p = if only_model {
            (f64::NAN, f64::NAN, f64::NAN, f64::NAN, f64::NAN)
        } else {
            run(case, ControllerKind::Paper, t)
        };
        println!(
            "{label:<30} {:6.3} [{:5.2},{:5.2}] {:6.3} {:5.1} | {:6.3} [{:5.2},{:5.2}] {:6.3} {:5.1} {}",
            p.0,
            p.1,
            p.2,
            p.3,
            p.4,
            m.0,
            m.1,
            m.2,
            m.3,
            m.4,
            if m.0 < p.0 && m.3 <= p.3 { "ok" } else { "" }
        );
    }
}
