//! [`VirtualBench`]: the virtual MCU — the `ankle-firmware` control core
//! driving the `ankle-model` plant on a virtual clock, behind the protocol.
//!
//! One [`VirtualBench::step`] is one control period of bench time: the core
//! reads the sensors (plant state at the start of the period), runs its
//! supervisor, law and PWM and sets the valves; the plant then integrates the
//! period with those valves held (RK4 sub-steps at the profile's physics
//! step, `[physics] step_s`, 1 ms by default). [`VirtualBench::handle`] answers host messages.
//!
//! Telemetry is sent every `telemetry_divider` periods in every state; the
//! samples of a run are the ones with [`StateFlags::RUNNING`] set, between
//! `Start` and `RunFinished` (their count is `RunFinished::samples`).
//! Metrics are computed over exactly those samples, offline and in the daemon.
//!
//! Determinism: `ResetPlant { seed }` puts the plant at rest at θ = 0 (an
//! exact equilibrium with all valves vented) and reseeds the force sensor;
//! `Start` reseeds it again with the same seed, so the samples of a run
//! depend only on configuration, trajectory, plant parameters and seed — not
//! on how much bench time passed between the commands.

mod board;

use ankle_firmware::wire::{Dispatch, Identity, Mcu, Outbox};
use ankle_firmware::{BenchState, ControlSample, Controller};
use ankle_model::{Plant, PlantParams, ValveInputs};
use ankle_protocol::{
    EmulatorCommand, Envelope, ErrorCode, FaultInjection, HostToMcu, McuToHost, PlantReport,
};

use board::PlantBoard;

use crate::physical::PhysicalBench;

/// Firmware name reported in `HelloReply`.
pub const FIRMWARE_NAME: &str = "ankle-emulator";

/// The virtual MCU's identity.
const IDENTITY: Identity = Identity {
    firmware_name: FIRMWARE_NAME,
    firmware_version: env!("CARGO_PKG_VERSION"),
    is_virtual: true,
};

pub use ankle_firmware::wire::SETTLE_PERIODS;

/// What the virtual MCU sends: messages in their envelopes, numbered by the
/// MCU ([`Mcu`]), in order.
pub type Outgoing = Vec<Envelope<McuToHost>>;

/// Link-level faults requested by the host (`CorruptFrames`, `DropFrames`):
/// the virtual bench only stores them; the link layer (`serve`) applies them
/// to outgoing frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LinkFaults {
    /// Outgoing frames to corrupt, per million.
    pub corrupt_per_million: u32,
    /// Outgoing frames to drop, per million.
    pub drop_per_million: u32,
}

/// The plant's figures at the start of the run in progress.
#[derive(Debug, Clone, Copy)]
struct RunBook {
    air_at_start_g: f64,
    switches_at_start: u64,
}

/// The emulator's [`Outbox`]: collects the envelopes and knows the plant's
/// figures for the `PlantReport` of a run that ends.
struct BenchOutbox<'a> {
    out: &'a mut Outgoing,
    plant: &'a Plant,
    run: &'a mut Option<RunBook>,
}

impl Outbox for BenchOutbox<'_> {
    fn send(&mut self, envelope: Envelope<McuToHost>) {
        self.out.push(envelope);
    }

    fn plant_report(&mut self) -> Option<PlantReport> {
        let run = self.run.take()?;
        let air_mg = (self.plant.supply_air_used_g() - run.air_at_start_g) * 1e3;
        let switchings = self.plant.valve_switch_count() - run.switches_at_start;
        Some(PlantReport {
            air_used_mg: saturating_u32(air_mg.round()),
            valve_switchings: u32::try_from(switchings).unwrap_or(u32::MAX),
        })
    }
}

/// Why a [`VirtualBench`] could not be built.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// The plant parameters are out of range.
    #[error(transparent)]
    Params(#[from] ankle_model::ParamsError),
}

/// The virtual MCU: firmware core + plant + sensors on a virtual clock.
#[derive(Debug, Clone)]
pub struct VirtualBench {
    mcu: Mcu,
    /// The plant and its sensors (shared with the PIL plant station).
    phys: PhysicalBench,
    bench_time_us: u64,
    /// Bench time of the last MCU (re)start: MCU clock = bench time − this.
    mcu_epoch_us: u64,
    link_faults: LinkFaults,
    run: Option<RunBook>,
    last_sample: Option<ControlSample>,
    /// Load and disturbance of the true plant that `SetPlant` does not
    /// change (a plant file that sets them: `serve --plant`).
    pinned: PinnedPlant,
}

/// Plant values a plant file fixes against the host's `SetPlant`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PinnedPlant {
    /// True load mass m2, kg.
    pub load_kg: Option<f64>,
    /// True disturbance torque τ_d, N m.
    pub disturbance_nm: Option<f64>,
}

impl VirtualBench {
    /// A virtual MCU just out of reset (Disarmed, not configured) on a plant
    /// at rest with `params`, force noise seeded with `seed`.
    pub fn new(params: PlantParams, seed: u64) -> Result<Self, BenchError> {
        Ok(Self {
            mcu: Mcu::new(IDENTITY),
            phys: PhysicalBench::new(params, seed)?,
            bench_time_us: 0,
            mcu_epoch_us: 0,
            link_faults: LinkFaults::default(),
            run: None,
            last_sample: None,
            pinned: PinnedPlant::default(),
        })
    }

    /// Fixes the true plant's load and/or disturbance: a host's `SetPlant`
    /// no longer changes them (the bench's physics is not the host's to set).
    pub fn pin_plant(&mut self, pinned: PinnedPlant) {
        self.pinned = pinned;
    }

    // ----------------------------------------------------------------- queries

    /// Bench time since the virtual bench was created, µs (monotonic; an MCU
    /// reset restarts the MCU clock, not this).
    pub fn bench_time_us(&self) -> u64 {
        self.bench_time_us
    }

    /// The MCU clock (what telemetry carries), µs since the last MCU start.
    pub fn mcu_time_us(&self) -> u64 {
        self.bench_time_us - self.mcu_epoch_us
    }

    /// The newest MCU time the host acknowledged in a `Heartbeat`, µs (flow
    /// control for `--speed max`).
    pub fn last_ack_mcu_time_us(&self) -> u64 {
        self.mcu.last_ack_mcu_time_us()
    }

    /// Control period in force, µs (1000 before `Configure`).
    pub fn control_period_us(&self) -> u32 {
        self.mcu.control_period_us()
    }

    /// Link faults requested by the host, for the link layer to apply.
    pub fn link_faults(&self) -> LinkFaults {
        self.link_faults
    }

    /// The supervisor's state.
    pub fn state(&self) -> BenchState {
        self.mcu.state()
    }

    /// Whether a run is in progress (between `Start` and `RunFinished`).
    pub fn run_in_progress(&self) -> bool {
        self.mcu.run_in_progress()
    }

    /// The control core.
    pub fn controller(&self) -> &Controller {
        self.mcu.controller()
    }

    /// The MCU (control core, handshake, envelope numbering).
    pub fn mcu(&self) -> &Mcu {
        &self.mcu
    }

    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.phys.plant
    }

    /// How much bench time a point table still being streamed covers beyond
    /// the run's present, µs (0 when the run has caught up with the last
    /// vertex received); `None` unless a run follows a table whose last
    /// vertices have not all arrived. An accelerated bench waits on this as
    /// it waits on heartbeat acknowledgements: the host streams the table as
    /// fast as the bench consumes it, in bench time.
    pub fn streamed_table_lead_us(&self) -> Option<u64> {
        if !self.mcu.run_in_progress() {
            return None;
        }
        let ankle_firmware::Trajectory::Table(table) = self.mcu.controller().trajectory()? else {
            return None;
        };
        if table.is_complete() {
            return None;
        }
        let last_us = u64::from(table.last_buffered_t_ms().unwrap_or(0)) * 1_000;
        let now_us = self
            .last_sample
            .map_or(0, |s| (f64::from(s.run_time_s) * 1e6) as u64);
        Some(last_us.saturating_sub(now_us))
    }

    /// The sample of the last control period.
    pub fn last_sample(&self) -> Option<&ControlSample> {
        self.last_sample.as_ref()
    }

    // -------------------------------------------------------------------- step

    /// One control period of bench time; messages for the host (telemetry,
    /// state changes, faults, end of run) are appended to `out`.
    pub fn step(&mut self, out: &mut Outgoing) -> ControlSample {
        let period_us = self.control_period_us();
        let mut board = PlantBoard {
            plant: &self.phys.plant,
            sensors: &mut self.phys.sensors,
            now_us: self.bench_time_us - self.mcu_epoch_us,
            valves: (0, 0),
            recruited: (0, 0),
        };
        let mut outbox = BenchOutbox {
            out,
            plant: &self.phys.plant,
            run: &mut self.run,
        };
        let output = self.mcu.step(&mut board, &mut outbox);
        let (mask_a, mask_b) = board.valves;
        let (n_a, n_b) = board.recruited;
        let sample = output.sample;
        let inputs = ValveInputs::new(mask_a | (mask_b << 4), first_n(n_a) | (first_n(n_b) << 4));
        self.phys
            .plant
            .advance(f64::from(period_us) * 1e-6, &inputs);
        self.bench_time_us += u64::from(period_us);
        self.last_sample = Some(sample);
        sample
    }

    // ---------------------------------------------------------------- commands

    /// Answer one host message carried in the envelope numbered `seq`.
    /// Replies and events are appended to `out`: the firmware's
    /// [`Mcu::handle`] answers everything but the emulator commands, which
    /// the virtual bench carries out on its plant.
    pub fn handle(&mut self, seq: u32, msg: &HostToMcu, out: &mut Outgoing) {
        let was_running = self.mcu.run_in_progress();
        let now_us = self.mcu_time_us();
        let mut outbox = BenchOutbox {
            out: &mut *out,
            plant: &self.phys.plant,
            run: &mut self.run,
        };
        let dispatch = self.mcu.handle(seq, msg, now_us, &mut outbox);
        if !was_running && self.mcu.run_in_progress() {
            // `Start`: the force noise restarts from the seed so the run does
            // not depend on the idle time before it.
            self.phys.sensors.force.reseed(self.phys.seed);
            self.run = Some(RunBook {
                air_at_start_g: self.phys.plant.supply_air_used_g(),
                switches_at_start: self.phys.plant.valve_switch_count(),
            });
        }
        if let Dispatch::Emulator { seq, command } = dispatch {
            if command == EmulatorCommand::InjectFault(FaultInjection::McuReset) {
                // Acknowledged by the MCU that is about to restart; the new
                // one announces itself with envelope seq 0.
                let mut outbox = BenchOutbox {
                    out: &mut *out,
                    plant: &self.phys.plant,
                    run: &mut self.run,
                };
                self.mcu.answer(seq, Ok(()), &mut outbox);
                self.mcu_reset(out);
                return;
            }
            if let EmulatorCommand::ResetPlant { seed } = command {
                self.reset_plant(seq, seed, out);
                return;
            }
            let result = self.emulator(&command, out);
            let mut outbox = BenchOutbox {
                out,
                plant: &self.phys.plant,
                run: &mut self.run,
            };
            self.mcu.answer(seq, result, &mut outbox);
        }
    }

    // ---------------------------------------------------------------- emulator

    fn emulator(&mut self, cmd: &EmulatorCommand, out: &mut Outgoing) -> Result<(), ErrorCode> {
        match *cmd {
            // A plant file's load and disturbance hold against the host's.
            EmulatorCommand::SetPlant {
                load_kg,
                disturbance_nm,
            } => self.phys.set_plant(
                self.pinned.load_kg.unwrap_or(f64::from(load_kg)),
                self.pinned
                    .disturbance_nm
                    .unwrap_or(f64::from(disturbance_nm)),
            ),
            // Answered by `handle` through `reset_plant`.
            EmulatorCommand::ResetPlant { .. } => Ok(()),
            EmulatorCommand::InjectFault(fault) => self.inject(fault, out),
        }
    }

    /// Plant back to rest at θ = 0 with the base parameters (injected plant
    /// and sensor faults cleared; link faults kept), sensors reseeded; then
    /// [`SETTLE_PERIODS`] idle control periods so that the core's encoder
    /// history (rate estimate, jump check) holds the rest position and not
    /// where the previous run left the ankle. Refused while armed or running.
    /// `ResetPlant`, answered before its settle periods run (their
    /// telemetry follows the `Ack`, in envelope order).
    fn reset_plant(&mut self, seq: u32, seed: u64, out: &mut Outgoing) {
        // (Refused while armed or running by the protocol's state function,
        // in `Mcu::handle`, before it reaches here.)
        let result = self.phys.reset(seed);
        let mut outbox = BenchOutbox {
            out: &mut *out,
            plant: &self.phys.plant,
            run: &mut self.run,
        };
        self.mcu.answer(seq, result, &mut outbox);
        if result.is_err() {
            return;
        }
        for _ in 0..SETTLE_PERIODS {
            self.step(out);
        }
    }

    /// A fault: the MCU's own (its reset, its UART) here, the physical
    /// ones on the plant and sensors.
    fn inject(&mut self, fault: FaultInjection, out: &mut Outgoing) -> Result<(), ErrorCode> {
        match fault {
            FaultInjection::CorruptFrames { per_million } => {
                self.link_faults.corrupt_per_million = per_million.min(1_000_000);
            }
            FaultInjection::DropFrames { per_million } => {
                self.link_faults.drop_per_million = per_million.min(1_000_000);
            }
            FaultInjection::McuReset => self.mcu_reset(out), // (handled in `handle`)
            FaultInjection::ClearFaults => {
                self.phys.clear_faults()?;
                self.link_faults = LinkFaults::default();
            }
            physical => self.phys.inject(physical)?,
        }
        Ok(())
    }

    /// The MCU restarts: a fresh MCU (Disarmed, not configured, handshake
    /// required again, envelope sequence from 0; valves closed from the next
    /// period), the MCU clock from 0. The plant and its faults are physical
    /// and stay. A run in progress just stops (a reset MCU sends no
    /// `RunFinished`): the host sees `State { Disarmed, McuReset }` as the
    /// first frame (seq 0) of the new MCU.
    fn mcu_reset(&mut self, out: &mut Outgoing) {
        self.mcu_epoch_us = self.bench_time_us;
        self.run = None;
        self.mcu.reset(&mut |env| out.push(env));
    }
}

/// Bitmask of the first `n` PMAs of a side (n clamped to 4).
fn first_n(n: u8) -> u8 {
    ankle_firmware::board::first_n_mask(n)
}

fn saturating_u32(x: f64) -> u32 {
    // `as` saturates and maps NaN to 0.
    x.max(0.0) as u32
}
