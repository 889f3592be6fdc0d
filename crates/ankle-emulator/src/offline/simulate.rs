//! `simulate`: one closed-loop run of a [`VirtualBench`], driven with the
//! message sequence the daemon sends, with the metrics of `ankle-analysis`
//! over the run's telemetry samples.

use ankle_analysis::{MetricsAccumulator, RunMetrics, StallCriteria};
use ankle_firmware::StateFlags;
use ankle_model::PlantParams;
use ankle_profile::{BenchProfile, GainSet, TrajectorySpec};
use ankle_protocol as proto;
use ankle_protocol::{ControllerKind, EmulatorCommand, HostToMcu, McuToHost, Telemetry};
use serde::Serialize;

use crate::offline::plant_params::plant_params;
use crate::virtual_bench::{BenchError, Outgoing, VirtualBench};

/// Bench time between two host heartbeats, µs (the daemon's 50 ms).
pub const HEARTBEAT_PERIOD_US: u64 = 50_000;

/// How long past the trajectory's end the run may take to finish, s.
const FINISH_GRACE_S: f64 = 5.0;

/// Plant effects that are not in the paper's equations (docs/model.md §2.10),
/// set over the profile's values; `None` keeps the profile's value.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct PlantOverrides {
    /// Valve switching dead time, ms.
    pub valve_dead_time_ms: Option<f64>,
    /// Width of the PMA force hysteresis loop, N.
    pub pma_hysteresis_n: Option<f64>,
    /// Joint Coulomb friction, N m.
    pub friction_nm: Option<f64>,
    /// Standard deviation of the force transducer's noise, N.
    pub force_noise_std_n: Option<f64>,
}

impl PlantOverrides {
    /// Apply the overrides to `params`.
    pub fn apply(&self, params: &mut PlantParams) {
        if let Some(v) = self.valve_dead_time_ms {
            params.valve.dead_time_ms = v;
        }
        if let Some(v) = self.pma_hysteresis_n {
            params.pma_hysteresis_n = v;
        }
        if let Some(v) = self.friction_nm {
            params.ankle.friction_nm = v;
        }
        if let Some(v) = self.force_noise_std_n {
            params.sensors.force_noise_std_n = v;
        }
    }

    /// Whether every field is `None`.
    pub fn is_empty(&self) -> bool {
        *self == Self::default()
    }
}

/// What to simulate.
#[derive(Debug, Clone, Copy)]
pub struct SimulateRequest<'a> {
    /// The bench profile.
    pub profile: &'a BenchProfile,
    /// The reference θd(t).
    pub trajectory: TrajectorySpec,
    /// Run length, s.
    pub duration_s: f64,
    /// Load mass m2 of the plant, kg (`None`: the profile's).
    pub load_kg: Option<f64>,
    /// Load mass the controller is told (`Configure`'s load model), kg
    /// (`None`: the plant's, `load_kg`). A robustness run tells it the
    /// profile's load while the plant carries another.
    pub told_load_kg: Option<f64>,
    /// Control law (`None`: the profile's `[control] controller`).
    pub controller: Option<ControllerKind>,
    /// Gain set.
    pub gains: GainSet,
    /// Seed of the plant's noise.
    pub seed: u64,
    /// Plant effects over the profile.
    pub overrides: PlantOverrides,
    /// Stall thresholds for the metrics.
    pub stall_criteria: StallCriteria,
    /// The plant to run, when it is not the profile's (a twin on a
    /// calibrated plant; the controller is still configured from the
    /// profile): `None` = `plant_params(profile)`.
    pub plant: Option<PlantParams>,
}

impl<'a> SimulateRequest<'a> {
    /// A request with the profile's load, no overrides and the default
    /// stall criteria.
    pub fn new(
        profile: &'a BenchProfile,
        trajectory: TrajectorySpec,
        duration_s: f64,
        gains: GainSet,
        seed: u64,
    ) -> Self {
        Self {
            profile,
            trajectory,
            duration_s,
            load_kg: None,
            told_load_kg: None,
            controller: None,
            gains,
            seed,
            overrides: PlantOverrides::default(),
            stall_criteria: StallCriteria::default(),
            plant: None,
        }
    }

    /// What the run is made from, for the samples CSV's `# run:` line (the
    /// trajectory in the shape of the daemon's run request, so a bench run's
    /// line and this one compare equal).
    pub fn run_inputs(&self) -> ankle_analysis::RunInputs {
        let mut trajectory = serde_json::to_value(self.trajectory).ok();
        if let Some(serde_json::Value::Object(map)) = trajectory.as_mut() {
            map.insert("duration_s".into(), self.duration_s.into());
        }
        let control = &self.profile.control;
        ankle_analysis::RunInputs {
            profile: Some(self.profile.name().to_owned()),
            controller: Some(ankle_profile::controller_name(self.controller()).to_owned()),
            gains: Some(self.gains.to_string()),
            seed: Some(self.seed),
            load_kg: Some(self.load_kg()),
            trajectory,
            duration_s: Some(self.duration_s),
            telemetry_period_us: Some(
                control
                    .control_period_us
                    .saturating_mul(u32::from(control.telemetry_divider)),
            ),
        }
    }

    /// Load mass of the run (the plant's), kg.
    pub fn load_kg(&self) -> f64 {
        self.load_kg.unwrap_or(self.profile.ankle.load_mass_kg)
    }

    /// Load mass the controller is told, kg.
    pub fn told_load_kg(&self) -> f64 {
        self.told_load_kg.unwrap_or_else(|| self.load_kg())
    }

    /// The control law of the run.
    pub fn controller(&self) -> ControllerKind {
        self.controller.unwrap_or(self.profile.control.controller)
    }
}

/// Result of one simulated run.
#[derive(Debug, Clone, Serialize)]
pub struct SimulationOutcome {
    /// Why the run ended (the `RunFinished` reason).
    pub finish_reason: String,
    /// Telemetry samples of the run according to the MCU (`RunFinished::samples`).
    pub mcu_reported_samples: u32,
    /// Faults the MCU reported during the run.
    pub faults: Vec<String>,
    /// Metrics over the run's samples.
    pub metrics: RunMetrics,
}

/// Why a simulation could not run.
#[derive(Debug, thiserror::Error)]
pub enum SimulateError {
    /// The plant parameters are out of range.
    #[error(transparent)]
    Bench(#[from] BenchError),
    /// The trajectory spec and duration do not make a trajectory.
    #[error(transparent)]
    Trajectory(#[from] ankle_profile::TrajectoryError),
    /// The virtual MCU refused a command.
    #[error("the virtual MCU refused {command}: {code:?}")]
    Refused {
        /// The command.
        command: &'static str,
        /// Its error code.
        code: proto::ErrorCode,
    },
    /// The virtual MCU did not answer a command.
    #[error("the virtual MCU did not answer {command}")]
    NoReply {
        /// The command.
        command: &'static str,
    },
    /// The run did not end within the trajectory's length plus a grace time.
    #[error("the run did not finish within {0} s of bench time")]
    NotFinished(f64),
}

/// The host side of the link, as the daemon drives it: numbered commands,
/// replies checked, heartbeats acknowledging the newest telemetry.
struct Host {
    bench: VirtualBench,
    seq: u32,
    newest_mcu_time_us: u64,
    out: Outgoing,
}

impl Host {
    /// Send `msg`; `Ok(replies)` (all messages the MCU sent in answer) if it
    /// was accepted.
    fn send(&mut self, command: &'static str, msg: &HostToMcu) -> Result<(), SimulateError> {
        let seq = self.seq;
        self.seq = self.seq.wrapping_add(1);
        self.out.clear();
        self.bench.handle(seq, msg, &mut self.out);
        let mut answered = false;
        for env in &self.out {
            match &env.msg {
                McuToHost::Ack { seq: s } | McuToHost::ChunkAck { seq: s, .. } if *s == seq => {
                    answered = true;
                }
                McuToHost::HelloReply(_) => answered = true,
                McuToHost::Nack { seq: s, code } if *s == seq => {
                    return Err(SimulateError::Refused {
                        command,
                        code: *code,
                    });
                }
                McuToHost::Telemetry(t) => self.newest_mcu_time_us = t.mcu_time_us,
                _ => {}
            }
        }
        if answered {
            Ok(())
        } else {
            Err(SimulateError::NoReply { command })
        }
    }

    fn heartbeat(&mut self) -> Result<(), SimulateError> {
        let msg = HostToMcu::Heartbeat {
            host_time_us: self.bench.bench_time_us(),
            ack_mcu_time_us: self.newest_mcu_time_us,
        };
        self.send("Heartbeat", &msg)
    }
}

/// What the plant really did at the instant of a telemetry sample (the
/// emulator knows more than the bench's sensors: the forces of the paper's
/// Fig. 8–10 per side) — the plant-truth columns of the samples row.
pub type PlantTruth = ankle_analysis::PlantTruthColumns;

const SIDES: [ankle_model::Side; 2] = [ankle_model::Side::A, ankle_model::Side::B];

/// The plant's forces and contractions at the start of a period (what the
/// sensors read in that period).
#[derive(Debug, Clone, Copy)]
struct PlantAtSample {
    tendon_force_n: [f64; 2],
    contraction_mm: [f64; 2],
}

impl PlantAtSample {
    fn of(plant: &ankle_model::Plant) -> Self {
        Self {
            tendon_force_n: SIDES.map(|s| plant.tendon_force_n(s)),
            contraction_mm: SIDES.map(|s| plant.contraction_mm(s)),
        }
    }

    /// With the counts the core recruited in that period.
    fn truth(&self, plant: &ankle_model::Plant, recruited: [u8; 2]) -> PlantTruth {
        let params = plant.params();
        let max = |i: usize| {
            f64::from(recruited[i])
                * params.pma_force_scale
                * params
                    .pma_force
                    .force_n(self.contraction_mm[i], params.supply_mpa)
        };
        PlantTruth {
            tendon_force_n: self.tendon_force_n,
            max_force_n: [max(0), max(1)],
        }
    }
}

/// Run `req` to the end of its trajectory. Every telemetry sample of the run
/// (flag `RUNNING`) goes to the metrics and to `on_sample`, in order.
pub fn simulate(
    req: &SimulateRequest<'_>,
    mut on_sample: impl FnMut(&Telemetry),
) -> Result<SimulationOutcome, SimulateError> {
    simulate_with_truth(req, |t, _| on_sample(t))
}

/// [`simulate`], with the plant's true forces at each sample beside it.
pub fn simulate_with_truth(
    req: &SimulateRequest<'_>,
    mut on_sample: impl FnMut(&Telemetry, &PlantTruth),
) -> Result<SimulationOutcome, SimulateError> {
    let mut params = req.plant.unwrap_or_else(|| plant_params(req.profile));
    req.overrides.apply(&mut params);
    let load_kg = req.load_kg();
    let trajectory = req.trajectory.to_trajectory(req.duration_s)?;
    let mut host = Host {
        bench: VirtualBench::new(params, req.seed)?,
        seq: 0,
        newest_mcu_time_us: 0,
        out: Vec::new(),
    };
    host.send(
        "Hello",
        &HostToMcu::Hello {
            protocol_version: proto::PROTOCOL_VERSION,
            schema_fingerprint: proto::SCHEMA_FINGERPRINT,
        },
    )?;
    let mut configure = req
        .profile
        .to_configure_with_load(req.gains, req.told_load_kg());
    configure.controller = req.controller();
    host.send("Configure", &HostToMcu::Configure(configure))?;
    host.send(
        "SetPlant",
        &HostToMcu::Emulator(EmulatorCommand::SetPlant {
            load_kg: load_kg as f32,
            disturbance_nm: req.profile.ankle.disturbance_nm as f32,
        }),
    )?;
    host.send(
        "ResetPlant",
        &HostToMcu::Emulator(EmulatorCommand::ResetPlant { seed: req.seed }),
    )?;
    host.send("SetTrajectory", &HostToMcu::SetTrajectory(trajectory))?;
    host.send("Arm", &HostToMcu::Arm)?;
    host.send("Start", &HostToMcu::Start)?;
    run_to_end(&mut host, req, &mut on_sample)
}

fn run_to_end(
    host: &mut Host,
    req: &SimulateRequest<'_>,
    on_sample: &mut impl FnMut(&Telemetry, &PlantTruth),
) -> Result<SimulationOutcome, SimulateError> {
    let mut metrics = MetricsAccumulator::new(req.stall_criteria);
    let mut faults = Vec::new();
    let limit_us = host.bench.bench_time_us() + ((req.duration_s + FINISH_GRACE_S) * 1e6) as u64;
    let mut next_heartbeat_us = host.bench.bench_time_us() + HEARTBEAT_PERIOD_US;
    let mut out = Vec::new();
    loop {
        out.clear();
        // The plant as the sensors see it at the start of this period.
        let before = PlantAtSample::of(host.bench.plant());
        let sample = host.bench.step(&mut out);
        let truth = before.truth(host.bench.plant(), [sample.recruited_a, sample.recruited_b]);
        for env in &out {
            match &env.msg {
                McuToHost::Telemetry(t) => {
                    host.newest_mcu_time_us = t.mcu_time_us;
                    if t.flags & StateFlags::RUNNING != 0 {
                        metrics.push(t);
                        on_sample(t, &truth);
                    }
                }
                McuToHost::Fault(f) => faults.push(format!("{:?} (detail {})", f.reason, f.detail)),
                McuToHost::PlantReport(r) => metrics.set_plant_report(r),
                McuToHost::RunFinished { samples, reason } => {
                    return Ok(SimulationOutcome {
                        finish_reason: format!("{reason:?}"),
                        mcu_reported_samples: *samples,
                        faults,
                        metrics: metrics.finish(),
                    });
                }
                _ => {}
            }
        }
        if host.bench.bench_time_us() >= limit_us {
            return Err(SimulateError::NotFinished(req.duration_s + FINISH_GRACE_S));
        }
        if host.bench.bench_time_us() >= next_heartbeat_us {
            host.heartbeat()?;
            next_heartbeat_us += HEARTBEAT_PERIOD_US;
        }
    }
}
