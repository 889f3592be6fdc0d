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
pub mod mapping;

use ankle_firmware::{BenchState, CommandError, ControlSample, Controller, StateFlags};
use ankle_model::{Plant, PlantParams, Sensors, ValveFault, ValveInputs};
use ankle_protocol as proto;
use ankle_protocol::{
    Capabilities, EmulatorCommand, ErrorCode, FaultInjection, HelloReply, HostToMcu, McuToHost,
    PlantReport,
};

use board::PlantBoard;

/// Firmware name reported in `HelloReply`.
pub const FIRMWARE_NAME: &str = "ankle-emulator";

/// Most trajectory points the core buffers (its point table capacity).
const MAX_TRAJECTORY_POINTS: u32 = ankle_firmware::TABLE_CAPACITY as u32;

/// Idle control periods run after `ResetPlant`: longer than the core's
/// encoder rate window, so its history is the rest position.
pub const SETTLE_PERIODS: usize = ankle_firmware::pid::RATE_WINDOW_SAMPLES + 4;

/// Control period before any `Configure`, µs (the paper's 1 ms).
const DEFAULT_CONTROL_PERIOD_US: u32 = 1_000;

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

/// Book-keeping of the run in progress.
#[derive(Debug, Clone, Copy)]
struct RunBook {
    samples: u32,
    air_at_start_g: f64,
    switches_at_start: u64,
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
    controller: Controller,
    plant: Plant,
    /// The plant parameters without injected faults (load and disturbance
    /// as last set by `SetPlant`).
    base_params: PlantParams,
    sensors: Sensors,
    seed: u64,
    bench_time_us: u64,
    /// Bench time of the last MCU (re)start: MCU clock = bench time − this.
    mcu_epoch_us: u64,
    link_faults: LinkFaults,
    run: Option<RunBook>,
    last_ack_mcu_time_us: u64,
    last_sample: Option<ControlSample>,
}

impl VirtualBench {
    /// A virtual MCU just out of reset (Disarmed, not configured) on a plant
    /// at rest with `params`, force noise seeded with `seed`.
    pub fn new(params: PlantParams, seed: u64) -> Result<Self, BenchError> {
        let plant = Plant::new(params)?;
        let sensors = Sensors::new(&params.sensors, seed)?;
        Ok(Self {
            controller: Controller::new(),
            plant,
            base_params: params,
            sensors,
            seed,
            bench_time_us: 0,
            mcu_epoch_us: 0,
            link_faults: LinkFaults::default(),
            run: None,
            last_ack_mcu_time_us: 0,
            last_sample: None,
        })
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
        self.last_ack_mcu_time_us
    }

    /// Control period in force, µs (1000 before `Configure`).
    pub fn control_period_us(&self) -> u32 {
        self.controller
            .config()
            .map_or(DEFAULT_CONTROL_PERIOD_US, |c| c.control_period_us)
    }

    /// Link faults requested by the host, for the link layer to apply.
    pub fn link_faults(&self) -> LinkFaults {
        self.link_faults
    }

    /// The supervisor's state.
    pub fn state(&self) -> BenchState {
        self.controller.state()
    }

    /// Whether a run is in progress (between `Start` and `RunFinished`).
    pub fn run_in_progress(&self) -> bool {
        self.run.is_some()
    }

    /// The control core.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The sample of the last control period.
    pub fn last_sample(&self) -> Option<&ControlSample> {
        self.last_sample.as_ref()
    }

    // -------------------------------------------------------------------- step

    /// One control period of bench time; messages for the host (telemetry,
    /// state changes, faults, end of run) are appended to `out`.
    pub fn step(&mut self, out: &mut Vec<McuToHost>) -> ControlSample {
        let period_us = self.control_period_us();
        let mut board = PlantBoard {
            plant: &self.plant,
            sensors: &mut self.sensors,
            now_us: self.bench_time_us - self.mcu_epoch_us,
            valves: (0, 0),
            recruited: (0, 0),
        };
        let output = self.controller.step(&mut board);
        let (mask_a, mask_b) = board.valves;
        let (n_a, n_b) = board.recruited;
        let sample = output.sample;
        let inputs = ValveInputs::new(mask_a | (mask_b << 4), first_n(n_a) | (first_n(n_b) << 4));
        self.plant.advance(f64::from(period_us) * 1e-6, &inputs);
        self.bench_time_us += u64::from(period_us);

        if sample.telemetry_due {
            out.push(McuToHost::Telemetry(mapping::telemetry(&sample)));
            if let Some(run) = self.run.as_mut()
                && sample.flags & StateFlags::RUNNING != 0
            {
                run.samples += 1;
            }
        }
        if let Some(fault) = &output.fault {
            out.push(McuToHost::Fault(mapping::fault(fault)));
        }
        if let Some(change) = &output.state_change {
            out.push(McuToHost::State(mapping::state_change(change)));
        }
        if self.run.is_some() && !self.controller.state().is_controlling() {
            self.finish_run(mapping::reason(self.controller.reason()), out);
        }
        self.last_sample = Some(sample);
        sample
    }

    /// End the run in progress: `PlantReport` (air, valve switchings) and
    /// `RunFinished`.
    fn finish_run(&mut self, reason: proto::Reason, out: &mut Vec<McuToHost>) {
        let Some(run) = self.run.take() else { return };
        let air_mg = (self.plant.supply_air_used_g() - run.air_at_start_g) * 1e3;
        let switchings = self.plant.valve_switch_count() - run.switches_at_start;
        out.push(McuToHost::PlantReport(PlantReport {
            air_used_mg: saturating_u32(air_mg.round()),
            valve_switchings: u32::try_from(switchings).unwrap_or(u32::MAX),
        }));
        out.push(McuToHost::RunFinished {
            samples: run.samples,
            reason,
        });
    }

    // ---------------------------------------------------------------- commands

    /// Answer one host message carried in the envelope numbered `seq`.
    /// Replies and events are appended to `out`.
    ///
    /// Commands answer `Ack { seq }` or `Nack { seq, code }` (before the
    /// events they cause, e.g. the `State` of `Arm`); `Hello` answers
    /// `HelloReply`, `BeginPoints` and `PointsChunk` answer `ChunkAck`.
    /// Heartbeats are acknowledged too (the host can time the round trip).
    pub fn handle(&mut self, seq: u32, msg: &HostToMcu, out: &mut Vec<McuToHost>) {
        let mark = out.len();
        let result = match msg {
            HostToMcu::Hello {
                protocol_version,
                schema_fingerprint,
            } => return self.hello(seq, *protocol_version, *schema_fingerprint, out),
            HostToMcu::Configure(c) => self.configure(c),
            HostToMcu::SetTrajectory(t) => self
                .controller
                .set_trajectory(mapping::trajectory(t))
                .map_err(|e| mapping::error_code(&e)),
            HostToMcu::BeginPoints {
                total_points,
                duration_s,
            } => return self.begin_points(seq, *total_points, *duration_s, out),
            HostToMcu::PointsChunk { offset, points } => {
                return self.points_chunk(seq, *offset, points, out);
            }
            HostToMcu::Arm => self.command(out, |c| c.arm()),
            HostToMcu::Start => self.start(out),
            HostToMcu::Stop => self.command(out, |c| c.stop()),
            HostToMcu::Abort => self.command(out, |c| c.abort()),
            HostToMcu::EStop => {
                let change = self.controller.estop();
                out.push(McuToHost::State(mapping::state_change(&change)));
                Ok(())
            }
            HostToMcu::EStopReset => self.command(out, |c| c.estop_reset()),
            HostToMcu::Heartbeat {
                ack_mcu_time_us, ..
            } => {
                self.controller.heartbeat(self.mcu_time_us());
                self.last_ack_mcu_time_us = self.last_ack_mcu_time_us.max(*ack_mcu_time_us);
                Ok(())
            }
            HostToMcu::Emulator(cmd) => self.emulator(cmd, out),
        };
        match result {
            Ok(()) => out.insert(mark, McuToHost::Ack { seq }),
            Err(code) => out.insert(mark, McuToHost::Nack { seq, code }),
        }
        if self.run.is_some() && !self.controller.state().is_controlling() {
            self.finish_run(mapping::reason(self.controller.reason()), out);
        }
    }

    fn hello(&mut self, seq: u32, version: u16, fingerprint: u64, out: &mut Vec<McuToHost>) {
        if let Err(e) = proto::check_handshake(version, fingerprint) {
            let code = if e.version_differs() {
                ErrorCode::VersionMismatch
            } else {
                ErrorCode::FingerprintMismatch
            };
            out.push(McuToHost::Nack { seq, code });
            return;
        }
        out.push(McuToHost::HelloReply(hello_reply(self.control_period_us())));
    }

    fn configure(&mut self, c: &proto::Configure) -> Result<(), ErrorCode> {
        c.validate().map_err(|_| ErrorCode::BadConfig)?;
        self.controller
            .configure(mapping::control_config(c))
            .map_err(|e| mapping::error_code(&e))
    }

    fn begin_points(
        &mut self,
        seq: u32,
        total_points: u32,
        duration_s: f32,
        out: &mut Vec<McuToHost>,
    ) {
        match self.controller.begin_points(total_points, duration_s) {
            Ok(status) => out.push(McuToHost::ChunkAck {
                next_offset: status.next_offset,
                window: status.window,
            }),
            Err(e) => out.push(McuToHost::Nack {
                seq,
                code: mapping::error_code(&e),
            }),
        }
    }

    fn points_chunk(
        &mut self,
        seq: u32,
        offset: u32,
        points: &[proto::TrajPoint],
        out: &mut Vec<McuToHost>,
    ) {
        let mut converted =
            heapless::Vec::<ankle_firmware::TablePoint, { proto::POINTS_PER_CHUNK }>::new();
        for p in points {
            // A chunk never holds more than POINTS_PER_CHUNK points (its type's capacity).
            let _ = converted.push(mapping::table_point(p));
        }
        match self.controller.push_points(offset, &converted) {
            Ok(status) => out.push(McuToHost::ChunkAck {
                next_offset: status.next_offset,
                window: status.window,
            }),
            Err(e) => out.push(McuToHost::Nack {
                seq,
                code: mapping::error_code(&e),
            }),
        }
    }

    /// A supervisor command whose state change is reported as a `State` event.
    fn command(
        &mut self,
        out: &mut Vec<McuToHost>,
        f: impl FnOnce(&mut Controller) -> Result<ankle_firmware::StateChange, CommandError>,
    ) -> Result<(), ErrorCode> {
        let change = f(&mut self.controller).map_err(|e| mapping::error_code(&e))?;
        out.push(McuToHost::State(mapping::state_change(&change)));
        Ok(())
    }

    /// `Start`: the run begins at the next step; the force noise restarts
    /// from the seed so the run does not depend on the idle time before it.
    fn start(&mut self, out: &mut Vec<McuToHost>) -> Result<(), ErrorCode> {
        self.command(out, |c| c.start())?;
        self.sensors.force.reseed(self.seed);
        self.run = Some(RunBook {
            samples: 0,
            air_at_start_g: self.plant.supply_air_used_g(),
            switches_at_start: self.plant.valve_switch_count(),
        });
        Ok(())
    }

    // ---------------------------------------------------------------- emulator

    fn emulator(
        &mut self,
        cmd: &EmulatorCommand,
        out: &mut Vec<McuToHost>,
    ) -> Result<(), ErrorCode> {
        match *cmd {
            EmulatorCommand::SetPlant {
                load_kg,
                disturbance_nm,
            } => self.set_plant(f64::from(load_kg), f64::from(disturbance_nm)),
            EmulatorCommand::ResetPlant { seed } => self.reset_plant(seed, out),
            EmulatorCommand::InjectFault(fault) => self.inject(fault, out),
        }
    }

    fn set_plant(&mut self, load_kg: f64, disturbance_nm: f64) -> Result<(), ErrorCode> {
        let mut base = self.base_params;
        base.ankle.load_mass_kg = load_kg;
        base.ankle.disturbance_nm = disturbance_nm;
        base.validate().map_err(|_| ErrorCode::BadConfig)?;
        let mut params = *self.plant.params();
        params.ankle.load_mass_kg = load_kg;
        params.ankle.disturbance_nm = disturbance_nm;
        self.plant
            .set_params(params)
            .map_err(|_| ErrorCode::BadConfig)?;
        self.base_params = base;
        Ok(())
    }

    /// Plant back to rest at θ = 0 with the base parameters (injected plant
    /// and sensor faults cleared; link faults kept), sensors reseeded; then
    /// [`SETTLE_PERIODS`] idle control periods so that the core's encoder
    /// history (rate estimate, jump check) holds the rest position and not
    /// where the previous run left the ankle. Refused while armed or running.
    fn reset_plant(&mut self, seed: u64, out: &mut Vec<McuToHost>) -> Result<(), ErrorCode> {
        if self.controller.state().is_active() {
            return Err(ErrorCode::BadState);
        }
        let plant = Plant::new(self.base_params).map_err(|_| ErrorCode::BadConfig)?;
        let sensors =
            Sensors::new(&self.base_params.sensors, seed).map_err(|_| ErrorCode::BadConfig)?;
        self.plant = plant;
        self.sensors = sensors;
        self.seed = seed;
        for _ in 0..SETTLE_PERIODS {
            self.step(out);
        }
        Ok(())
    }

    fn inject(&mut self, fault: FaultInjection, out: &mut Vec<McuToHost>) -> Result<(), ErrorCode> {
        match fault {
            FaultInjection::CorruptFrames { per_million } => {
                self.link_faults.corrupt_per_million = per_million.min(1_000_000);
            }
            FaultInjection::DropFrames { per_million } => {
                self.link_faults.drop_per_million = per_million.min(1_000_000);
            }
            FaultInjection::McuReset => self.mcu_reset(out),
            FaultInjection::StuckValve { side, index, open } => {
                let slot = self.pma_slot(side, index)?;
                let mut params = *self.plant.params();
                params.faults.valve_faults[slot.0][slot.1] = if open {
                    ValveFault::StuckOpen
                } else {
                    ValveFault::StuckClosed
                };
                self.plant
                    .set_params(params)
                    .map_err(|_| ErrorCode::BadConfig)?;
            }
            FaultInjection::LeakingPma {
                side,
                index,
                leak_orifice_mm,
            } => {
                let slot = self.pma_slot(side, index)?;
                let mut params = *self.plant.params();
                params.faults.leak_diameter_mm[slot.0][slot.1] = f64::from(leak_orifice_mm);
                self.plant
                    .set_params(params)
                    .map_err(|_| ErrorCode::BadConfig)?;
            }
            FaultInjection::EncoderGlitch { counts } => {
                let offset = self
                    .sensors
                    .encoder
                    .glitch_offset_counts()
                    .saturating_add(counts);
                self.sensors.encoder.set_glitch_offset_counts(offset);
            }
            FaultInjection::FrozenForceSensor => self.sensors.force.set_frozen(true),
            FaultInjection::ClearFaults => self.clear_faults()?,
        }
        Ok(())
    }

    /// `[side][pma]` indices of a mounted PMA, or `BadConfig`.
    fn pma_slot(&self, side: proto::Side, index: u8) -> Result<(usize, usize), ErrorCode> {
        let pma = usize::from(index);
        if pma >= self.plant.params().pmas_per_side {
            return Err(ErrorCode::BadConfig);
        }
        let side = match side {
            proto::Side::A => 0,
            proto::Side::B => 1,
        };
        Ok((side, pma))
    }

    fn clear_faults(&mut self) -> Result<(), ErrorCode> {
        let mut params = *self.plant.params();
        params.faults = self.base_params.faults;
        self.plant
            .set_params(params)
            .map_err(|_| ErrorCode::BadConfig)?;
        self.sensors.encoder.set_glitch_offset_counts(0);
        self.sensors.force.set_frozen(false);
        self.link_faults = LinkFaults::default();
        Ok(())
    }

    /// The MCU restarts: a fresh control core (Disarmed, not configured,
    /// valves closed from the next period), the MCU clock from 0. The plant
    /// and its faults are physical and stay. A run in progress just stops
    /// (a reset MCU sends no `RunFinished`; the host sees the `McuReset` state).
    fn mcu_reset(&mut self, out: &mut Vec<McuToHost>) {
        self.controller = Controller::new();
        self.mcu_epoch_us = self.bench_time_us;
        self.run = None;
        self.last_ack_mcu_time_us = 0;
        out.push(McuToHost::State(proto::StateChange {
            state: proto::BenchState::Disarmed,
            reason: proto::Reason::McuReset,
        }));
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

fn hello_reply(control_period_us: u32) -> HelloReply {
    let mut firmware_name = heapless::String::new();
    let _ = firmware_name.push_str(FIRMWARE_NAME);
    let mut firmware_version = heapless::String::new();
    let _ = firmware_version.push_str(env!("CARGO_PKG_VERSION"));
    HelloReply {
        protocol_version: proto::PROTOCOL_VERSION,
        schema_fingerprint: proto::SCHEMA_FINGERPRINT,
        firmware_name,
        firmware_version,
        capabilities: Capabilities {
            pmas_per_side_max: proto::MAX_PMAS_PER_SIDE,
            encoder_counts_per_rev: proto::COUNTS_PER_REV,
            control_period_us,
            max_telemetry_hz: 1_000_000 / control_period_us.max(1),
            max_trajectory_points: MAX_TRAJECTORY_POINTS,
            is_virtual: true,
        },
    }
}
