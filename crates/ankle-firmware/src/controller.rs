//! [`Controller`]: the control core — supervisor, reference, law, PWM — run
//! one control period at a time by [`Controller::step`].

use crate::board::{Board, Side, counts_to_deg, first_n_mask};
use crate::config::ControlConfig;
use crate::law::{ControlLaw, Law, LawInput, LawOutput};
use crate::pid::RateEstimator;
use crate::pwm::PwmGenerator;
use crate::safety::{
    BenchState, CommandError, Fault, INTERNAL_CLOCK_BACKWARDS, INTERNAL_TABLE_UNDERRUN, Readings,
    Reason, StateChange, check_limits, check_sensors,
};
use crate::trajectory::{PointTable, Progress, Reference, TablePoint, Trajectory};
use ankle_protocol::ErrorCode;
use ankle_protocol::contract::{self, Change, CommandKind, Handshake, Loaded, McuEvent, McuView};

/// Rate at which a controlled stop ramps the reference to 0°, degrees per
/// second: the protocol's (SPEC §6.1).
pub use ankle_protocol::contract::STOP_RAMP_RATE_DEG_S;

/// Bits of [`ControlSample::flags`]: the protocol's own (`Telemetry::flags`).
pub use ankle_protocol::StateFlags;

/// Everything one control period measured and commanded: what the edge turns
/// into the protocol's `Telemetry` (and the emulator into a CSV row).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlSample {
    /// MCU clock at the period, µs.
    pub mcu_time_us: u64,
    /// Control periods since the controller was created.
    pub step_index: u64,
    /// Telemetry sequence: incremented on every sample with `telemetry_due`.
    pub sample_seq: u32,
    /// Whether this sample is due for telemetry (every `telemetry_divider` periods).
    pub telemetry_due: bool,
    /// Time since the start of the run, seconds (0 outside a run).
    pub run_time_s: f32,
    /// Encoder, counts.
    pub encoder_counts: i32,
    /// Measured angle θ, degrees.
    pub angle_deg: f32,
    /// Desired angle θd, degrees (the measured angle outside a run).
    pub desired_angle_deg: f32,
    /// Measured rate θ̇, degrees per second.
    pub velocity_deg_s: f32,
    /// Force transducer F_A − F_B, N.
    pub force_n: f32,
    /// Side A pressure, MPa gauge.
    pub pressure_a_mpa: f32,
    /// Side B pressure, MPa gauge.
    pub pressure_b_mpa: f32,
    /// Valves of side A set this period (bit i = PMA i open to supply).
    pub valve_mask_a: u8,
    /// Valves of side B set this period.
    pub valve_mask_b: u8,
    /// PMAs recruited on side A, n_A.
    pub recruited_a: u8,
    /// PMAs recruited on side B, n_B.
    pub recruited_b: u8,
    /// PWM duty of side A, per mille.
    pub duty_a_permille: u16,
    /// PWM duty of side B, per mille.
    pub duty_b_permille: u16,
    /// Supervisor state after this period.
    pub state: BenchState,
    /// [`StateFlags`] bits.
    pub flags: u8,
}

impl ControlSample {
    /// Combined valve mask: bit i = PMA i of side A, bit 4 + i = PMA i of side B.
    pub fn valve_mask(&self) -> u8 {
        (self.valve_mask_a & 0x0f) | ((self.valve_mask_b & 0x0f) << 4)
    }

    /// Angle error e = θd − θ, degrees.
    pub fn error_deg(&self) -> f32 {
        self.desired_angle_deg - self.angle_deg
    }
}

/// Result of one [`Controller::step`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutput {
    /// The period's sample.
    pub sample: ControlSample,
    /// A state change in this period (fault, trajectory done, stop finished).
    pub state_change: Option<StateChange>,
    /// The fault that caused `state_change`, if it was a fault.
    pub fault: Option<Fault>,
    /// Whether the trajectory ended in this period (`state_change` is then → Armed).
    pub trajectory_done: bool,
}

/// Flow-control status of a point table (the protocol's `ChunkAck`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TableStatus {
    /// Index of the next vertex expected.
    pub next_offset: u32,
    /// Vertices the host may send beyond `next_offset` now.
    pub window: u16,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct StopRamp {
    from_deg: f32,
    began_us: u64,
}

impl StopRamp {
    fn reference(&self, now_us: u64) -> (Reference, bool) {
        let elapsed_s = now_us.saturating_sub(self.began_us) as f32 * 1e-6;
        let travel = STOP_RAMP_RATE_DEG_S * elapsed_s;
        if travel >= self.from_deg.abs() {
            return (Reference::hold(0.0), true);
        }
        let velocity = -STOP_RAMP_RATE_DEG_S.copysign(self.from_deg);
        let reference = Reference {
            angle_deg: self.from_deg + velocity * elapsed_s,
            velocity_deg_s: velocity,
            accel_deg_s2: 0.0,
        };
        (reference, false)
    }
}

/// The control core: safety supervisor, reference generator, control law,
/// PWM generator. Drive it with the commands and call [`Controller::step`]
/// once per control period.
#[derive(Debug, Clone)]
pub struct Controller {
    config: Option<ControlConfig>,
    trajectory: Option<Trajectory>,
    law: Option<Law>,
    pwm: PwmGenerator,
    rate: RateEstimator,
    state: BenchState,
    reason: Reason,
    last_heartbeat_us: u64,
    rebase_watchdog: bool,
    start_pending: bool,
    run_start_us: u64,
    stop_ramp: Option<StopRamp>,
    last_reference: Reference,
    trajectory_done: bool,
    last_now_us: Option<u64>,
    last_counts: Option<i32>,
    step_index: u64,
    sample_seq: u32,
}

impl Default for Controller {
    fn default() -> Self {
        Self::new()
    }
}

impl Controller {
    /// A controller as after MCU reset: Disarmed, not configured, valves closed.
    pub fn new() -> Self {
        Self {
            config: None,
            trajectory: None,
            law: None,
            pwm: PwmGenerator::new(50_000, 1_000),
            rate: RateEstimator::new(),
            state: BenchState::Disarmed,
            reason: Reason::McuReset,
            last_heartbeat_us: 0,
            rebase_watchdog: false,
            start_pending: false,
            run_start_us: 0,
            stop_ramp: None,
            last_reference: Reference::default(),
            trajectory_done: false,
            last_now_us: None,
            last_counts: None,
            step_index: 0,
            sample_seq: 0,
        }
    }

    /// A Disarmed controller configured with `config`.
    pub fn with_config(config: ControlConfig) -> Result<Self, CommandError> {
        let mut c = Self::new();
        c.configure(config)?;
        Ok(c)
    }

    // ----------------------------------------------------------------- queries

    /// Supervisor state.
    pub fn state(&self) -> BenchState {
        self.state
    }

    /// Reason of the last state change.
    pub fn reason(&self) -> Reason {
        self.reason
    }

    /// The configuration in force.
    pub fn config(&self) -> Option<&ControlConfig> {
        self.config.as_ref()
    }

    /// The loaded trajectory.
    pub fn trajectory(&self) -> Option<&Trajectory> {
        self.trajectory.as_ref()
    }

    /// The control law (present once configured).
    pub fn law(&self) -> Option<&Law> {
        self.law.as_ref()
    }

    /// Flow-control status of the loaded point table.
    pub fn table_status(&self) -> Option<TableStatus> {
        match &self.trajectory {
            Some(Trajectory::Table(t)) => Some(TableStatus {
                next_offset: t.next_offset(),
                window: t.window(),
            }),
            _ => None,
        }
    }

    // ---------------------------------------------------------------- commands

    /// Load a configuration (Disarmed only). Validates it; picks its control law.
    pub fn configure(&mut self, config: ControlConfig) -> Result<(), CommandError> {
        let change = self.admit(CommandKind::Configure)?;
        config.validate()?;
        self.pwm = PwmGenerator::new(config.pwm_period_us, config.control_period_us);
        self.law = Some(Law::new(&config));
        self.config = Some(config);
        self.commit(&change);
        Ok(())
    }

    /// Load a parametric (or pre-filled table) trajectory (Disarmed only),
    /// checked against the angle limits.
    pub fn set_trajectory(&mut self, trajectory: Trajectory) -> Result<(), CommandError> {
        let change = self.admit(CommandKind::SetTrajectory)?;
        let cfg = self.config.as_ref().ok_or(CommandError::NotConfigured)?;
        trajectory.validate(&cfg.limits)?;
        self.trajectory = Some(trajectory);
        self.commit(&change);
        Ok(())
    }

    /// Begin an empty point table of `total_points` vertices and run length
    /// `duration_s` (Disarmed only); fill it with [`Controller::push_points`].
    pub fn begin_points(
        &mut self,
        total_points: u32,
        duration_s: f32,
    ) -> Result<TableStatus, CommandError> {
        let change = self.admit(CommandKind::BeginPoints)?;
        let table = PointTable::new(total_points, duration_s)?;
        let status = TableStatus {
            next_offset: 0,
            window: table.window(),
        };
        self.trajectory = Some(Trajectory::Table(table));
        self.commit(&change);
        Ok(status)
    }

    /// Append a chunk of vertices starting at table index `offset` (Disarmed
    /// while loading; Running or Stopping while streaming the rest of a table
    /// larger than the buffer; refused while Armed, where nothing consumes).
    pub fn push_points(
        &mut self,
        offset: u32,
        points: &[TablePoint],
    ) -> Result<TableStatus, CommandError> {
        let change = self.admit(CommandKind::PointsChunk)?;
        let cfg = self.config.as_ref().ok_or(CommandError::NotConfigured)?;
        let Some(Trajectory::Table(table)) = self.trajectory.as_mut() else {
            return Err(CommandError::NoTrajectory);
        };
        let next_offset = table.push_chunk(offset, points, &cfg.limits)?;
        let status = TableStatus {
            next_offset,
            window: table.window(),
        };
        self.commit(&change);
        Ok(status)
    }

    /// Disarmed → Armed: needs a configuration and a trajectory valid under
    /// its limits. The heartbeat watchdog starts, with a full timeout from the
    /// next step.
    pub fn arm(&mut self) -> Result<StateChange, CommandError> {
        let change = self.admit(CommandKind::Arm)?;
        let cfg = self.config.as_ref().ok_or(CommandError::NotConfigured)?;
        let trajectory = self.trajectory.as_ref().ok_or(CommandError::NoTrajectory)?;
        trajectory.validate(&cfg.limits)?;
        self.rebase_watchdog = true;
        self.trajectory_done = false;
        Ok(self.transition(&change))
    }

    /// Armed → Running: t = 0 of the trajectory is the next step.
    pub fn start(&mut self) -> Result<StateChange, CommandError> {
        let change = self.admit(CommandKind::Start)?;
        self.start_pending = true;
        self.trajectory_done = false;
        Ok(self.transition(&change))
    }

    /// Running → Stopping (the reference ramps to 0° at
    /// [`STOP_RAMP_RATE_DEG_S`], then → Armed); Armed → Disarmed;
    /// SafeState → Disarmed (acknowledges the fault).
    pub fn stop(&mut self) -> Result<StateChange, CommandError> {
        let change = self.admit(CommandKind::Stop)?;
        // Running → Stopping: the ramp is set at the next step, with the MCU time.
        self.stop_ramp = None;
        Ok(self.transition(&change))
    }

    /// Armed / Running / Stopping → SafeState (`HostAbort`): valves closed at the next step.
    pub fn abort(&mut self) -> Result<StateChange, CommandError> {
        let change = self.admit(CommandKind::Abort)?;
        Ok(self.transition(&change))
    }

    /// Any state → EStopLatched: valves closed at the next step, latched
    /// until [`Controller::estop_reset`]. Never refused; `None` when already
    /// latched (nothing changes, no `State`).
    pub fn estop(&mut self) -> Option<StateChange> {
        // EStop is accepted in every state (the table's rule).
        let change = self.admit(CommandKind::EStop).ok()?;
        self.commit(&change)
    }

    /// EStopLatched → Disarmed; refused in any other state.
    pub fn estop_reset(&mut self) -> Result<StateChange, CommandError> {
        let change = self.admit(CommandKind::EStopReset)?;
        Ok(self.transition(&change))
    }

    /// Host heartbeat received at MCU time `now_us` (feeds the watchdog).
    pub fn heartbeat(&mut self, now_us: u64) {
        self.last_heartbeat_us = self.last_heartbeat_us.max(now_us);
    }

    /// What the protocol's state machine sees of this controller (the
    /// handshake is the wire's business: done, as far as the core goes).
    pub fn view(&self) -> McuView {
        McuView {
            handshake: Handshake::Done,
            state: self.state,
            configured: self.config.is_some(),
            trajectory: self.loaded(),
            run_in_progress: self.state.is_controlling(),
        }
    }

    /// The trajectory as the protocol's preconditions see it: a table is
    /// armable complete, or with as many vertices as the buffer holds (the
    /// rest streams during the run).
    pub fn loaded(&self) -> Loaded {
        match &self.trajectory {
            None => Loaded::None,
            Some(Trajectory::Table(t)) => Loaded::Table {
                armable: t.buffered() > 0 && (t.is_complete() || t.window() == 0),
            },
            Some(_) => Loaded::Parametric,
        }
    }

    /// The protocol's decision on `command` in the current state
    /// (`ankle_protocol::contract::admit`): the change it makes, or why not.
    fn admit(&self, command: CommandKind) -> Result<Change, CommandError> {
        match contract::admit(&self.view(), command) {
            Ok(Some(change)) => Ok(change),
            // Platform commands (`Emulator(..)`) never reach the core.
            Ok(None) => Err(CommandError::from_code(
                command,
                self.state,
                ErrorCode::NotVirtual,
            )),
            Err(code) => Err(CommandError::from_code(command, self.state, code)),
        }
    }

    /// Carry out an admitted change: the trajectory used up, the new state.
    fn commit(&mut self, change: &Change) -> Option<StateChange> {
        if change.consumes_trajectory {
            self.end_run();
        }
        if let Some(to) = change.state {
            self.state = to.state;
            self.reason = to.reason;
        }
        change.state
    }

    /// [`Controller::commit`] of a change the table says moves the state.
    fn transition(&mut self, change: &Change) -> StateChange {
        let state = StateChange {
            state: self.state,
            reason: self.reason,
        };
        self.commit(change).unwrap_or(state)
    }

    /// A command-less transition (`ankle_protocol::contract::on_event`).
    fn event(&mut self, event: McuEvent) -> Option<StateChange> {
        let change = contract::on_event(&self.view(), event)?;
        self.commit(&change)
    }

    /// A run consumes its trajectory: after done, stop, abort, fault or
    /// e-stop the host loads a new one.
    fn end_run(&mut self) {
        self.trajectory = None;
        self.stop_ramp = None;
        self.start_pending = false;
    }

    // -------------------------------------------------------------------- step

    /// One control period: read the sensors, supervise, run the law and the
    /// PWM, set the valves. Valves are set on every call (all closed outside
    /// Running / Stopping), so the safe state is re-asserted every period.
    pub fn step(&mut self, board: &mut impl Board) -> StepOutput {
        let now_us = board.now_us();
        let readings = Readings {
            encoder_counts: board.encoder_counts(),
            force_n: board.force_n(),
            pressure_a_mpa: board.pressure_mpa(Side::A),
            pressure_b_mpa: board.pressure_mpa(Side::B),
        };
        let dt_s = self.config.map_or(1e-3, |c| c.control_period_s());
        let sensor_fault = check_sensors(&readings, self.last_counts, dt_s);
        let velocity_deg_s = self.rate.push(readings.encoder_counts, dt_s);

        let mut out = Outcome::default();
        if self.state.is_active()
            && let Some(fault) = self.supervise(now_us, &readings, sensor_fault)
        {
            out.fault = Some(fault);
            out.state_change = self.event(McuEvent::Fault(fault.reason));
        }
        let (law_out, reference) = if self.state.is_controlling() {
            self.control(now_us, &readings, velocity_deg_s, &mut out)
        } else {
            (LawOutput::default(), Reference::hold(readings.angle_deg()))
        };
        let (mask_a, mask_b) = self.valve_masks(&law_out);
        board.set_recruited(law_out.recruited_a, law_out.recruited_b);
        board.set_valves(mask_a, mask_b);

        self.last_now_us = Some(now_us);
        self.last_counts = Some(readings.encoder_counts);
        let sample = self.sample(
            now_us,
            &readings,
            velocity_deg_s,
            &reference,
            &law_out,
            (mask_a, mask_b),
            sensor_fault.is_some(),
        );
        self.step_index += 1;
        StepOutput {
            sample,
            state_change: out.state_change,
            fault: out.fault,
            trajectory_done: out.trajectory_done,
        }
    }

    /// Watchdog, clock, sensors, limits — in that order; the first fault wins.
    fn supervise(&mut self, now_us: u64, r: &Readings, sensor: Option<Fault>) -> Option<Fault> {
        let cfg = self.config?;
        if self.last_now_us.is_some_and(|last| now_us < last) {
            return Some(Fault {
                reason: Reason::InternalFault,
                detail: INTERNAL_CLOCK_BACKWARDS,
            });
        }
        if self.rebase_watchdog {
            self.rebase_watchdog = false;
            self.last_heartbeat_us = self.last_heartbeat_us.max(now_us);
        }
        let timeout_us = u64::from(cfg.heartbeat_timeout_ms) * 1_000;
        let silent_us = now_us.saturating_sub(self.last_heartbeat_us);
        if timeout_us > 0 && silent_us > timeout_us {
            return Some(Fault {
                reason: Reason::HeartbeatLost,
                detail: i32::try_from(silent_us / 1_000).unwrap_or(i32::MAX),
            });
        }
        sensor.or_else(|| check_limits(r, &cfg.limits))
    }

    /// Running / Stopping: reference, law. May end the run (done, underrun, stop finished).
    fn control(
        &mut self,
        now_us: u64,
        r: &Readings,
        velocity_deg_s: f32,
        out: &mut Outcome,
    ) -> (LawOutput, Reference) {
        let Some(cfg) = self.config else {
            return (LawOutput::default(), Reference::hold(r.angle_deg()));
        };
        if self.start_pending {
            self.begin_run(now_us, &cfg);
        }
        let t_s = now_us.saturating_sub(self.run_start_us) as f32 * 1e-6;
        let reference = match self.reference_now(now_us, t_s, out) {
            Some(reference) => reference,
            None => return (LawOutput::default(), Reference::hold(r.angle_deg())),
        };
        self.last_reference = reference;
        let Some(trajectory) = self.trajectory.as_ref() else {
            return (LawOutput::default(), reference);
        };
        let input = LawInput {
            config: &cfg,
            trajectory,
            t_s,
            reference,
            stopping: self.state == BenchState::Stopping,
            angle_deg: r.angle_deg(),
            velocity_deg_s,
            force_n: r.force_n,
            pressure_a_mpa: r.pressure_a_mpa,
            pressure_b_mpa: r.pressure_b_mpa,
            pwm_period_start: self.pwm.is_period_start(),
        };
        let law_out = match self.law.as_mut() {
            Some(law) => law.update(&input),
            None => LawOutput::default(),
        };
        (law_out, reference)
    }

    fn begin_run(&mut self, now_us: u64, cfg: &ControlConfig) {
        self.start_pending = false;
        self.run_start_us = now_us;
        self.pwm.reset();
        if let Some(law) = self.law.as_mut() {
            law.reset(cfg);
        }
    }

    /// The reference of this period, or `None` if the run ended in it.
    fn reference_now(&mut self, now_us: u64, t_s: f32, out: &mut Outcome) -> Option<Reference> {
        if self.state == BenchState::Stopping {
            return self.stop_reference(now_us, out);
        }
        let trajectory = self.trajectory.as_mut()?;
        match trajectory.progress(t_s) {
            Progress::Running => {
                let reference = trajectory.reference(t_s);
                trajectory.consume(t_s);
                Some(reference)
            }
            Progress::Done => {
                self.trajectory_done = true;
                out.trajectory_done = true;
                out.state_change = self.event(McuEvent::TrajectoryDone);
                None
            }
            Progress::Underrun => {
                let fault = Fault {
                    reason: Reason::InternalFault,
                    detail: INTERNAL_TABLE_UNDERRUN,
                };
                out.fault = Some(fault);
                out.state_change = self.event(McuEvent::Fault(fault.reason));
                None
            }
        }
    }

    fn stop_reference(&mut self, now_us: u64, out: &mut Outcome) -> Option<Reference> {
        let from_deg = self.last_reference.angle_deg;
        let ramp = *self.stop_ramp.get_or_insert(StopRamp {
            from_deg,
            began_us: now_us,
        });
        let (reference, finished) = ramp.reference(now_us);
        if finished {
            out.state_change = self.event(McuEvent::StopRampDone);
            return None;
        }
        Some(reference)
    }

    /// PWM: the recruited PMAs of a side share its signal; others stay closed.
    fn valve_masks(&mut self, law_out: &LawOutput) -> (u8, u8) {
        if !self.state.is_controlling() {
            return (0, 0);
        }
        let side_mask = |recruited: u8, duty: u16, pwm: &PwmGenerator| {
            if pwm.is_on(duty) {
                first_n_mask(recruited)
            } else {
                0
            }
        };
        let a = side_mask(law_out.recruited_a, law_out.duty_a_permille, &self.pwm);
        let b = side_mask(law_out.recruited_b, law_out.duty_b_permille, &self.pwm);
        self.pwm.advance();
        (a, b)
    }

    #[allow(clippy::too_many_arguments)]
    fn sample(
        &mut self,
        now_us: u64,
        r: &Readings,
        velocity_deg_s: f32,
        reference: &Reference,
        law_out: &LawOutput,
        masks: (u8, u8),
        sensor_fault: bool,
    ) -> ControlSample {
        let divider = self
            .config
            .map_or(1, |c| u64::from(c.telemetry_divider.max(1)));
        let telemetry_due = self.step_index.is_multiple_of(divider);
        if telemetry_due && self.step_index > 0 {
            self.sample_seq = self.sample_seq.wrapping_add(1);
        }
        let controlling = self.state.is_controlling();
        ControlSample {
            mcu_time_us: now_us,
            step_index: self.step_index,
            sample_seq: self.sample_seq,
            telemetry_due,
            run_time_s: if controlling {
                now_us.saturating_sub(self.run_start_us) as f32 * 1e-6
            } else {
                0.0
            },
            encoder_counts: r.encoder_counts,
            angle_deg: counts_to_deg(r.encoder_counts),
            desired_angle_deg: reference.angle_deg,
            velocity_deg_s,
            force_n: r.force_n,
            pressure_a_mpa: r.pressure_a_mpa,
            pressure_b_mpa: r.pressure_b_mpa,
            valve_mask_a: masks.0,
            valve_mask_b: masks.1,
            recruited_a: law_out.recruited_a,
            recruited_b: law_out.recruited_b,
            duty_a_permille: law_out.duty_a_permille,
            duty_b_permille: law_out.duty_b_permille,
            state: self.state,
            flags: self.flags(sensor_fault),
        }
    }

    fn flags(&self, sensor_fault: bool) -> u8 {
        let mut f = 0;
        let set = |f: &mut u8, bit: u8, on: bool| {
            if on {
                *f |= bit;
            }
        };
        set(&mut f, StateFlags::ARMED, self.state.is_active());
        set(
            &mut f,
            StateFlags::RUNNING,
            self.state == BenchState::Running,
        );
        set(
            &mut f,
            StateFlags::SAFE_STATE,
            matches!(self.state, BenchState::SafeState | BenchState::EStopLatched),
        );
        set(
            &mut f,
            StateFlags::ESTOP_LATCHED,
            self.state == BenchState::EStopLatched,
        );
        set(
            &mut f,
            StateFlags::FAULT,
            self.state == BenchState::SafeState && self.reason.is_fault(),
        );
        set(&mut f, StateFlags::TRAJECTORY_DONE, self.trajectory_done);
        set(&mut f, StateFlags::SENSOR_FAULT, sensor_fault);
        f
    }
}

#[derive(Debug, Default)]
struct Outcome {
    state_change: Option<StateChange>,
    fault: Option<Fault>,
    trajectory_done: bool,
}
