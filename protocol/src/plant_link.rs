//! The plant link of the processor-in-the-loop (PIL) bench: the firmware on
//! an emulated Cortex-M3 (QEMU `lm3s6965evb`, UART1) and the plant on the host
//! (`ankle-emulator plant`), in lockstep.
//!
//! On hardware the MCU reads its sensors through pins and drives valves
//! through pins; under PIL those pins are this link. Every [`McuToPlant`]
//! request gets exactly one [`PlantToMcu`] reply, so the plant never runs
//! ahead of the firmware and bench time is the plant's clock:
//!
//! | request | the plant does | reply |
//! |---|---|---|
//! | [`McuToPlant::Boot`] | takes note of the MCU (re)start at its present bench time | [`PlantToMcu::Booted`] |
//! | [`McuToPlant::Sense`] | if the pacing allows the next period: reads encoder, force transducer, side pressures | [`PlantToMcu::Sensors`], or [`PlantToMcu::Wait`] |
//! | [`McuToPlant::Actuate`] | holds the valves for one control period | [`PlantToMcu::Advanced`] |
//! | [`McuToPlant::RunStarted`] | reseeds the sensor noise, marks air use and switchings | [`PlantToMcu::Done`] |
//! | [`McuToPlant::RunEnded`] | reports air use, valve switchings and the firmware's step cost since `RunStarted` | [`PlantToMcu::Report`] |
//! | [`McuToPlant::Trace`] | logs a state change or fault of the firmware with bench time (PIL instrumentation) | [`PlantToMcu::Done`] |
//! | [`McuToPlant::Emulator`] | applies a host emulator command (forwarded unchanged) | [`PlantToMcu::Done`] or [`PlantToMcu::Refused`] |
//!
//! One control period of the firmware is `Sense` → control step →
//! `Actuate`; host commands are handled between periods (and while the
//! plant answers `Wait`), so a `RunStarted` or a forwarded `ResetPlant` acts
//! exactly where the in-process virtual bench applies it, and a PIL run
//! gives the samples of `simulate` for the same configuration, trajectory
//! and seed.
//!
//! Pacing: `Sense` carries the MCU time, the newest MCU time the host
//! acknowledged in a `Heartbeat` and whether a run is in progress; the
//! plant answers `Wait` (after at most a millisecond of wall time) while the
//! next period may not start yet, by the policy of `ankle-emulator serve
//! --speed max`: during a run bench time stays within 80 ms of the host's
//! acknowledgement; otherwise, or when the acknowledgements stop, bench time
//! follows the wall clock. The firmware handles host messages and asks
//! again, so its heartbeat watchdog, counted in bench time, means on PIL
//! what it means on hardware.
//!
//! On-target cost: each `Actuate` carries the instructions the firmware
//! spent in that period's control step (SysTick under QEMU `-icount
//! shift=0`, one instruction per virtual nanosecond); the plant keeps them
//! per kind of period and `Report` returns median, p99 and maximum.
//!
//! Frames are those of the bench link ([`crate::encode_frame`],
//! [`crate::FrameDecoder`]: `COBS(postcard(Envelope) ‖ CRC-32) ‖ 0x00`),
//! with their own sequence numbers. Byte-level description: `protocol/SPEC.md`
//! §10; golden vectors: `protocol/vectors/plant_link.json`.

use postcard::experimental::max_size::MaxSize;
use postcard_schema::Schema;
use postcard_schema::key::hash::fnv1a64::hash_ty_path;
use serde::{Deserialize, Serialize};

use crate::messages::{
    EmulatorCommand, Envelope, ErrorCode, Fault, PlantReport, Reason, StateChange,
};

/// The salt of [`PLANT_LINK_FINGERPRINT`].
pub const PLANT_LINK_SALT: &str = "ankle-hil/plant-link";

/// Fingerprint of the plant-link schema (64-bit FNV-1a of
/// [`PLANT_LINK_SALT`] and the postcard schema of both directions), sent in
/// [`McuToPlant::Boot`] and checked by the plant.
pub const PLANT_LINK_FINGERPRINT: u64 = u64::from_le_bytes(hash_ty_path::<(
    Envelope<McuToPlant>,
    Envelope<PlantToMcu>,
)>(PLANT_LINK_SALT));

/// The firmware's pacing view, sent with every [`McuToPlant::Sense`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema, MaxSize)]
pub struct Pacing {
    /// MCU clock at the start of the coming period, microseconds since MCU start.
    pub mcu_time_us: u64,
    /// Length of the coming period, microseconds.
    pub period_us: u32,
    /// Newest `Heartbeat::ack_mcu_time_us` the firmware received from the
    /// host since MCU start (0: none).
    pub host_ack_mcu_time_us: u64,
    /// A run is in progress (between `Start` and `RunFinished`): the plant
    /// paces by the host's acknowledgements instead of the wall clock.
    pub run_in_progress: bool,
}

/// Which kind of control period a step cost belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema, MaxSize)]
pub enum PeriodKind {
    /// Not in a run (Disarmed, Armed, safe state): supervisor and telemetry only.
    Idle,
    /// A running period without a recruitment decision.
    Control,
    /// A running period that ends a PWM period: the recruitment decision too.
    Recruitment,
}

/// The valve outputs and recruitment of one control period.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema, MaxSize)]
pub struct Actuation {
    /// Length of the period to hold these outputs, microseconds.
    pub period_us: u32,
    /// Valve outputs as in `Telemetry::valve_mask`: bit i = PMA i of side A
    /// open to supply, bit 4 + i = PMA i of side B; 0 = closed, vented.
    pub valve_mask: u8,
    /// PMAs recruited on side A (the first n_A are engaged).
    pub recruited_a: u8,
    /// PMAs recruited on side B.
    pub recruited_b: u8,
    /// Instructions the firmware executed in this period's control step
    /// (0 where the firmware cannot count them).
    pub step_instructions: u32,
    /// The kind of period `step_instructions` belongs to.
    pub kind: PeriodKind,
}

/// Median, 99th percentile and maximum of the instructions per control
/// step of one [`PeriodKind`] over a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, Schema, MaxSize)]
pub struct StepCost {
    /// Periods counted.
    pub periods: u32,
    /// Median instructions per step.
    pub median: u32,
    /// 99th percentile (nearest rank).
    pub p99: u32,
    /// Largest.
    pub max: u32,
}

/// Answer to [`McuToPlant::RunEnded`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema, MaxSize)]
pub struct RunReport {
    /// Air and valve statistics, as a virtual bench reports them to the host.
    pub plant: PlantReport,
    /// Cost of the running periods without a recruitment decision.
    pub control: StepCost,
    /// Cost of the recruitment periods.
    pub recruitment: StepCost,
}

/// What the MCU's sensor inputs read at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Schema, MaxSize)]
pub struct SensorReadings {
    /// Bench time of the reading, microseconds since the plant started.
    pub bench_time_us: u64,
    /// Quadrature encoder, counts (10 000 per revolution, 0 = θ 0,
    /// positive = counterclockwise).
    pub encoder_counts: i32,
    /// Force transducer F_A − F_B, newtons (as the firmware's ADC path gives it).
    pub force_n: f32,
    /// Side A manifold pressure, MPa gauge.
    pub pressure_a_mpa: f32,
    /// Side B manifold pressure, MPa gauge.
    pub pressure_b_mpa: f32,
}

/// A supervisor event of the firmware, copied to the plant so that a test
/// can see when (in bench time) the safe state was reached.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema, MaxSize)]
pub enum TraceEvent {
    /// The supervisor changed state (as sent to the host in `McuToHost::State`).
    State(StateChange),
    /// A fault (as sent to the host in `McuToHost::Fault`).
    Fault(Fault),
    /// The run ended (as sent to the host in `McuToHost::RunFinished`).
    RunFinished {
        /// Telemetry samples sent during the run.
        samples: u32,
        /// Why it ended.
        reason: Reason,
    },
}

/// Requests of the PIL firmware to the plant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Schema, MaxSize)]
pub enum McuToPlant {
    /// The firmware (re)started. Answer: [`PlantToMcu::Booted`], or
    /// `Refused { code: FingerprintMismatch }` when the fingerprints differ.
    Boot {
        /// The firmware's [`PLANT_LINK_FINGERPRINT`].
        fingerprint: u64,
    },
    /// Read the sensors for the coming period, when the pacing allows it.
    /// Answer: [`PlantToMcu::Sensors`] or [`PlantToMcu::Wait`].
    Sense(Pacing),
    /// Hold these outputs for one period. Answer: [`PlantToMcu::Advanced`].
    Actuate(Actuation),
    /// The host's `Start` was accepted: the run's samples begin with the next
    /// period. Answer: [`PlantToMcu::Done`].
    RunStarted,
    /// The run ended (just before the firmware sends `PlantReport` and
    /// `RunFinished` to the host). Answer: [`PlantToMcu::Report`].
    RunEnded {
        /// Deepest stack the firmware has used since it started, bytes
        /// (stack painted at boot; 0 where not measured).
        stack_peak_bytes: u32,
    },
    /// A supervisor event. Answer: [`PlantToMcu::Done`].
    Trace {
        /// The event.
        event: TraceEvent,
        /// MCU clock now, microseconds.
        mcu_time_us: u64,
        /// MCU clock when the last host `Heartbeat` was handled (0: none).
        last_heartbeat_mcu_time_us: u64,
    },
    /// A `HostToMcu::Emulator` command the firmware received from the host.
    /// Answer: [`PlantToMcu::Done`] or [`PlantToMcu::Refused`].
    Emulator(EmulatorCommand),
}

/// Replies of the plant, one per request.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Schema, MaxSize)]
pub enum PlantToMcu {
    /// Answer to `Boot`: the plant's bench time now (the MCU clock starts here).
    Booted {
        /// Bench time, microseconds since the plant started.
        bench_time_us: u64,
        /// Boots of the firmware the plant saw before this one (0 at power-up;
        /// more after an MCU reset, which the firmware then announces to the host).
        previous_boots: u32,
    },
    /// Answer to `Sense`: the readings for the coming period.
    Sensors(SensorReadings),
    /// Answer to `Sense`: not yet (pacing); handle the host and ask again.
    Wait,
    /// Answer to `Actuate`: the period has passed.
    Advanced {
        /// Bench time at the end of the period, microseconds.
        bench_time_us: u64,
    },
    /// The request was carried out.
    Done,
    /// The request was refused (e.g. `ResetPlant` while the plant cannot,
    /// a PMA index the plant does not have, a fingerprint mismatch).
    Refused {
        /// Why, as the host would be told in `Nack`.
        code: ErrorCode,
    },
    /// Answer to `RunEnded`.
    Report(RunReport),
}

/// Largest frame of the plant link, bytes on the wire (terminator included).
pub const PLANT_LINK_MAX_FRAME_LEN: usize = {
    let a = <Envelope<McuToPlant> as MaxSize>::POSTCARD_MAX_SIZE;
    let b = <Envelope<PlantToMcu> as MaxSize>::POSTCARD_MAX_SIZE;
    let body = (if a > b { a } else { b }) + crate::framing::CRC_LEN;
    // COBS adds one byte per 254 and the terminator.
    body + body / 254 + 2
};

const _: () = assert!(PLANT_LINK_MAX_FRAME_LEN <= crate::framing::MAX_FRAME_LEN);

/// The transport's FIFO of the firmware's requests (SPEC §10), in QEMU's
/// working directory, opened by semihosting (NUL-terminated for `SYS_OPEN`).
pub const REQUESTS_FIFO: &core::ffi::CStr = c"mcu-to-plant";
/// The transport's FIFO of the plant's replies.
pub const REPLIES_FIFO: &core::ffi::CStr = c"plant-to-mcu";
/// The transport's FIFO of the firmware's host-protocol frames.
pub const HOST_OUT_FIFO: &core::ffi::CStr = c"mcu-to-host";
/// Most of the host's bytes one reply record carries (SPEC §10).
pub const HOST_BYTES_PER_REPLY: usize = 512;

impl McuToPlant {
    /// Name of the variant (for logs).
    pub fn kind(&self) -> &'static str {
        match self {
            McuToPlant::Boot { .. } => "Boot",
            McuToPlant::Sense(_) => "Sense",
            McuToPlant::Actuate(_) => "Actuate",
            McuToPlant::RunStarted => "RunStarted",
            McuToPlant::RunEnded { .. } => "RunEnded",
            McuToPlant::Trace { .. } => "Trace",
            McuToPlant::Emulator(_) => "Emulator",
        }
    }

    /// `Boot` with this build's fingerprint.
    pub const fn boot() -> Self {
        McuToPlant::Boot {
            fingerprint: PLANT_LINK_FINGERPRINT,
        }
    }
}

impl PlantToMcu {
    /// Name of the variant (for logs).
    pub fn kind(&self) -> &'static str {
        match self {
            PlantToMcu::Booted { .. } => "Booted",
            PlantToMcu::Sensors(_) => "Sensors",
            PlantToMcu::Wait => "Wait",
            PlantToMcu::Advanced { .. } => "Advanced",
            PlantToMcu::Done => "Done",
            PlantToMcu::Refused { .. } => "Refused",
            PlantToMcu::Report(_) => "Report",
        }
    }
}

/// One sample of every plant-link message (the golden vectors
/// `protocol/vectors/{mcu_to_plant,plant_to_mcu}.json` are made from them).
pub mod samples {
    use super::*;
    use crate::messages::{BenchState, FaultInjection, Side};

    /// Every [`McuToPlant`] variant at least once.
    pub fn mcu_to_plant_samples() -> [(&'static str, McuToPlant); 10] {
        [
            ("boot", McuToPlant::boot()),
            (
                "sense_idle",
                McuToPlant::Sense(Pacing {
                    mcu_time_us: 16_000,
                    period_us: 1_000,
                    host_ack_mcu_time_us: 0,
                    run_in_progress: false,
                }),
            ),
            (
                "sense_running",
                McuToPlant::Sense(Pacing {
                    mcu_time_us: 86_400_000_000,
                    period_us: 1_000,
                    host_ack_mcu_time_us: 86_399_950_000,
                    run_in_progress: true,
                }),
            ),
            (
                "actuate_recruitment",
                McuToPlant::Actuate(Actuation {
                    period_us: 1_000,
                    valve_mask: 0b0001_0011,
                    recruited_a: 3,
                    recruited_b: 1,
                    step_instructions: 9_215,
                    kind: PeriodKind::Recruitment,
                }),
            ),
            ("run_started", McuToPlant::RunStarted),
            (
                "run_ended",
                McuToPlant::RunEnded {
                    stack_peak_bytes: 3_412,
                },
            ),
            (
                "trace_fault_heartbeat",
                McuToPlant::Trace {
                    event: TraceEvent::Fault(Fault {
                        reason: Reason::HeartbeatLost,
                        detail: 91,
                    }),
                    mcu_time_us: 3_091_000,
                    last_heartbeat_mcu_time_us: 3_000_000,
                },
            ),
            (
                "trace_run_finished",
                McuToPlant::Trace {
                    event: TraceEvent::RunFinished {
                        samples: 12_000,
                        reason: Reason::TrajectoryDone,
                    },
                    mcu_time_us: 12_016_000,
                    last_heartbeat_mcu_time_us: 12_010_000,
                },
            ),
            (
                "trace_state_safe",
                McuToPlant::Trace {
                    event: TraceEvent::State(StateChange {
                        state: BenchState::SafeState,
                        reason: Reason::HeartbeatLost,
                    }),
                    mcu_time_us: 3_091_000,
                    last_heartbeat_mcu_time_us: 3_000_000,
                },
            ),
            (
                "emulator_stuck_valve",
                McuToPlant::Emulator(EmulatorCommand::InjectFault(FaultInjection::StuckValve {
                    side: Side::B,
                    index: 1,
                    open: true,
                })),
            ),
        ]
    }

    /// Every [`PlantToMcu`] variant at least once.
    pub fn plant_to_mcu_samples() -> [(&'static str, PlantToMcu); 7] {
        let cost = |periods, median, p99, max| StepCost {
            periods,
            median,
            p99,
            max,
        };
        [
            (
                "booted",
                PlantToMcu::Booted {
                    bench_time_us: 1_234_000,
                    previous_boots: 1,
                },
            ),
            (
                "sensors",
                PlantToMcu::Sensors(SensorReadings {
                    bench_time_us: 2_000_000,
                    encoder_counts: -556,
                    force_n: 41.25,
                    pressure_a_mpa: 0.3125,
                    pressure_b_mpa: 0.0,
                }),
            ),
            ("wait", PlantToMcu::Wait),
            (
                "advanced",
                PlantToMcu::Advanced {
                    bench_time_us: 2_001_000,
                },
            ),
            ("done", PlantToMcu::Done),
            (
                "refused_fingerprint",
                PlantToMcu::Refused {
                    code: ErrorCode::FingerprintMismatch,
                },
            ),
            (
                "report",
                PlantToMcu::Report(RunReport {
                    plant: PlantReport {
                        air_used_mg: 5_321,
                        valve_switchings: 1_187,
                    },
                    control: cost(11_760, 6_105, 7_020, 8_890),
                    recruitment: cost(240, 9_215, 10_400, 10_950),
                }),
            ),
        ]
    }
}
