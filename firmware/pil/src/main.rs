//! `ankle-pil`: the ankle-hil MCU firmware for processor-in-the-loop runs on
//! QEMU's `lm3s6965evb` (Cortex-M3, the STM32F103's core and instruction
//! set, soft-float), with its sensors and valves on the host.
//!
//! * The bench link: the host protocol, answered by the same
//!   `ankle_firmware::wire::Mcu` as on the STM32F103 board and in the
//!   emulator, carried by the plant (`plant.rs`).
//! * The plant link (`ankle_protocol::plant_link`) to `ankle-emulator
//!   plant`: per control period `Sense` (what the pins would read) → the
//!   control step → `Actuate` (the valve outputs); its frames go through
//!   semihosting files, UART1 only wakes the firmware.
//! * Bench time comes from the plant, so a run is as fast as QEMU executes
//!   and deterministic for a seed.
//! * SysTick under `-icount shift=0` counts the instructions of every
//!   control step; the plant summarises them per kind of period.
//!
//! See `docs/firmware.md`.

#![no_std]
#![no_main]

mod board;
mod host_rx;
mod hw;
mod link;
mod plant;

use ankle_firmware::wire::{Dispatch, Identity, Mcu, SETTLE_PERIODS};
use ankle_protocol::plant_link::{Actuation, Pacing, PeriodKind, PlantToMcu};
use ankle_protocol::{
    EmulatorCommand, ErrorCode, FaultInjection, HostToMcu, McuDecoder, McuToPlant,
};
use cortex_m_rt::entry;
use lm3s6965 as _;

use board::PilBoard;
use link::BenchOut;
use plant::{PlantFiles, PlantLink};

/// Who this firmware is (`HelloReply`).
const IDENTITY: Identity = Identity {
    firmware_name: "ankle-pil",
    firmware_version: env!("CARGO_PKG_VERSION"),
    is_virtual: true,
};

/// The firmware's state between control periods.
struct Pil {
    mcu: Mcu,
    plant: PlantLink,
    out: BenchOut,
    decoder: McuDecoder,
    /// Bench time of this boot (MCU clock = bench time − this).
    epoch_bench_us: u64,
    /// MCU clock at the start of the next period.
    mcu_time_us: u64,
    /// MCU clock when the last host heartbeat was handled.
    last_heartbeat_mcu_us: u64,
    /// Running periods since `Start` (for the kind of period).
    run_periods: u32,
}

#[entry]
fn main() -> ! {
    hw::paint_stack();
    let mut core = cortex_m::Peripherals::take().unwrap_or_else(|| hw::exit_plant_gone());
    hw::init_clocks();
    hw::start_cycle_counter(&mut core.SYST);
    let files = PlantFiles::open();
    let mut plant = PlantLink::new(files.requests, files.replies, hw::UART1);
    let (epoch_bench_us, previous_boots) = match plant.request(McuToPlant::boot()) {
        PlantToMcu::Booted {
            bench_time_us,
            previous_boots,
        } => (bench_time_us, previous_boots),
        _ => hw::exit_plant_gone(),
    };
    let mut pil = Pil {
        mcu: Mcu::new(IDENTITY),
        plant,
        out: BenchOut::new(files.to_host),
        decoder: McuDecoder::new(),
        epoch_bench_us,
        mcu_time_us: 0,
        last_heartbeat_mcu_us: 0,
        run_periods: 0,
    };
    if previous_boots > 0 {
        // Back from an MCU reset: the first frame says so.
        let mut sink = pil.out.sink(&mut pil.plant, 0, 0);
        pil.mcu.announce_boot(&mut sink);
        sink.flush();
    }
    loop {
        pil.host_frames();
        pil.period(true);
    }
}

impl Pil {
    /// Handle every complete host frame received.
    fn host_frames(&mut self) {
        while let Some(byte) = self.plant.host_rx.next_byte() {
            let Some(Ok(envelope)) = self.decoder.feed(byte) else {
                continue;
            };
            self.host_message(envelope.seq, &envelope.msg);
        }
    }

    fn host_message(&mut self, seq: u32, msg: &HostToMcu) {
        let now = self.mcu_time_us;
        if matches!(msg, HostToMcu::Heartbeat { .. }) {
            self.last_heartbeat_mcu_us = now;
        }
        let was_running = self.mcu.run_in_progress();
        let mut sink = self
            .out
            .sink(&mut self.plant, now, self.last_heartbeat_mcu_us);
        let dispatch = self.mcu.handle(seq, msg, now, &mut sink);
        sink.flush();
        if !was_running && self.mcu.run_in_progress() {
            // `Start` accepted: the plant reseeds its noise and starts counting.
            self.plant.request(McuToPlant::RunStarted);
            self.run_periods = 0;
        }
        if let Dispatch::Emulator { seq, command } = dispatch {
            self.emulator(seq, command);
        }
    }

    /// A host emulator command: the MCU's own (reset, its UART's faults)
    /// here, the plant's forwarded.
    fn emulator(&mut self, seq: u32, command: EmulatorCommand) {
        let result = match command {
            EmulatorCommand::InjectFault(FaultInjection::McuReset) => {
                let mut sink = self.out.sink(&mut self.plant, self.mcu_time_us, 0);
                self.mcu.answer(seq, Ok(()), &mut sink);
                sink.flush();
                self.out.send_batch();
                self.plant.read_posted();
                hw::reset();
            }
            EmulatorCommand::InjectFault(FaultInjection::CorruptFrames { per_million }) => {
                self.out.faults.corrupt_per_million = per_million.min(1_000_000);
                Ok(())
            }
            EmulatorCommand::InjectFault(FaultInjection::DropFrames { per_million }) => {
                self.out.faults.drop_per_million = per_million.min(1_000_000);
                Ok(())
            }
            other => match self.plant.request(McuToPlant::Emulator(other)) {
                PlantToMcu::Done => {
                    if matches!(
                        other,
                        EmulatorCommand::InjectFault(FaultInjection::ClearFaults)
                    ) {
                        self.out.faults = link::LinkFaults::default();
                    }
                    Ok(())
                }
                PlantToMcu::Refused { code } => Err(code),
                _ => Err(ErrorCode::Busy),
            },
        };
        let mut sink = self.out.sink(&mut self.plant, self.mcu_time_us, 0);
        self.mcu.answer(seq, result, &mut sink);
        sink.flush();
        if result.is_ok() && matches!(command, EmulatorCommand::ResetPlant { .. }) {
            // Settled as one block, as the virtual bench does: the host's
            // next commands (sent on the answer above) wait until it is done.
            for _ in 0..SETTLE_PERIODS {
                self.period(false);
            }
        }
    }

    /// One control period: `Sense` (waiting for the plant's doorbell, and
    /// answering the host if `host`, while the plant's pacing holds it), the
    /// step, `Actuate` (posted: its reply comes with the next request's).
    fn period(&mut self, host: bool) {
        let period_us = self.mcu.control_period_us();
        let readings = loop {
            let pacing = Pacing {
                mcu_time_us: self.mcu_time_us,
                period_us,
                host_ack_mcu_time_us: self.mcu.last_ack_mcu_time_us(),
                run_in_progress: self.mcu.run_in_progress(),
            };
            match self.plant.request(McuToPlant::Sense(pacing)) {
                PlantToMcu::Sensors(r) => break r,
                _ => {
                    // The host's bytes that came with the `Wait` first,
                    // then sleep until the doorbell.
                    if host {
                        self.host_frames();
                    }
                    self.out.send_batch();
                    self.plant.await_go();
                }
            }
        };
        let mut board = PilBoard {
            readings,
            epoch_bench_us: self.epoch_bench_us,
            valves: (0, 0),
            recruited: (0, 0),
        };
        let kind = ankle_firmware::step_cost::period_kind(
            self.mcu.run_in_progress(),
            self.run_periods,
            self.pwm_ratio(),
        );
        let now = board.readings.bench_time_us - self.epoch_bench_us;
        let mut sink = self
            .out
            .sink(&mut self.plant, now, self.last_heartbeat_mcu_us);
        let t0 = hw::cycle_counter_now();
        self.mcu.step(&mut board, &mut sink);
        let ticks = t0.wrapping_sub(hw::cycle_counter_now()) & 0x00FF_FFFF;
        // The period that ends a run waited for the plant's report: not a cost.
        let kind = if sink.plant_io {
            PeriodKind::Idle
        } else {
            kind
        };
        sink.flush();
        if kind != PeriodKind::Idle {
            self.run_periods = self.run_periods.wrapping_add(1);
        }
        let (mask_a, mask_b) = board.valves;
        let actuation = Actuation {
            period_us,
            valve_mask: mask_a | (mask_b << 4),
            recruited_a: board.recruited.0,
            recruited_b: board.recruited.1,
            step_instructions: ticks * hw::INSTRUCTIONS_PER_TICK,
            kind,
        };
        // The plant advances bench time by the period; its reply says so
        // and is read with the next request's.
        self.mcu_time_us = now + u64::from(period_us);
        let advanced = PlantToMcu::Advanced {
            bench_time_us: self.epoch_bench_us + self.mcu_time_us,
        };
        self.plant.post(McuToPlant::Actuate(actuation), advanced);
        self.out.period_done();
    }

    /// Control periods per PWM period (the recruitment period), 50 by default.
    fn pwm_ratio(&self) -> u32 {
        self.mcu.controller().config().map_or(50, |c| {
            (c.pwm_period_us / c.control_period_us.max(1)).max(1)
        })
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    hw::exit_plant_gone()
}
