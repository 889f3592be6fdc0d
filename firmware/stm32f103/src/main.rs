//! `ankle-stm32f103`: the ankle-hil bench firmware for the STM32F103C8
//! (Cortex-M3, 72 MHz, 64 KiB flash, 20 KiB RAM) — the board of the paper.
//!
//! The same control core and the same protocol module
//! (`ankle_firmware::wire::Mcu`) as the PIL binary and the emulator; this
//! crate adds only the board: pins, peripherals, the 1 kHz tick.
//!
//! # Pin map
//!
//! | function | pin | peripheral |
//! |---|---|---|
//! | valve A0..A3 (side A PMA 0..3) | PB12, PB13, PB14, PB15 | GPIO push-pull, high = open to supply |
//! | valve B0..B3 (side B PMA 0..3) | PB8, PB9, PB10, PB11 | GPIO push-pull, high = open to supply |
//! | encoder A / B (2500 lines) | PB6 / PB7 | TIM4 CH1 / CH2, quadrature (encoder mode 3) |
//! | pressure side A / side B | PA2 / PA3 | ADC1 IN2 / IN3, scan + DMA1 CH1 |
//! | force transducer | PA4 | ADC1 IN4, scan + DMA1 CH1 |
//! | bench link TX / RX | PA9 / PA10 | USART1, DMA1 CH4 / CH5, 921 600 Bd 8N1 |
//! | control tick | — | TIM2 (embassy time driver), 1 kHz |
//! | watchdog | — | IWDG, 50 ms |
//! | e-stop (active low, pull-up) | PB1 | EXTI1, highest priority: clears every valve pin itself |
//! | SWD | PA13 / PA14 | probe-rs |
//!
//! Flash: `probe-rs run --chip STM32F103C8 <elf>`; host: `ankle-daemon
//! --serial /dev/ttyUSB0` (see `docs/firmware.md`).

#![no_std]
#![no_main]

mod board;
mod hw;

use core::cell::RefCell;

use ankle_firmware::step_cost::{RunStepCosts, end_of_run_line, period_kind};
use ankle_firmware::wire::{Dispatch, Identity, Mcu, Outbox};
use ankle_protocol::plant_link::PeriodKind;
use ankle_protocol::{
    Envelope, ErrorCode, HostToMcu, MAX_FRAME_LEN, McuDecoder, McuToHost, encode_frame,
};
use embassy_executor::Spawner;
use embassy_futures::join::join;
use embassy_stm32::gpio::{Flex, Input, Level, Output, Pull, Speed};
use embassy_stm32::time::Hertz;
use embassy_stm32::timer::qei::{Qei, QeiPin};
use embassy_stm32::usart::{self, Uart};
use embassy_stm32::wdg::IndependentWatchdog;
use embassy_stm32::{bind_interrupts, peripherals};
use embassy_sync::blocking_mutex::raw::NoopRawMutex;
use embassy_sync::channel::Channel;
use embassy_time::{Duration, Ticker};
use panic_halt as _;

use board::StmBoard;

bind_interrupts!(struct Irqs {
    USART1 => usart::InterruptHandler<peripherals::USART1>;
});

const IDENTITY: Identity = Identity {
    firmware_name: "ankle-stm32f103",
    firmware_version: env!("CARGO_PKG_VERSION"),
    is_virtual: false,
};

/// Frames waiting for the UART's DMA.
const TX_QUEUE_FRAMES: usize = 8;

/// One encoded frame.
type Frame = heapless::Vec<u8, MAX_FRAME_LEN>;

/// Outgoing frames; telemetry is dropped (and visible to the host as a
/// sample-sequence gap) when the link cannot carry it.
type TxQueue = Channel<NoopRawMutex, Frame, TX_QUEUE_FRAMES>;

/// The MCU's messages into the transmit queue; at the end of a run, the
/// DWT cycles its control steps took (median / p99 / max per kind of
/// period), as an `Info` `Log` (`step cycles ctl …/…/… rec …/…/…`).
struct QueueOut<'a> {
    queue: &'a TxQueue,
    costs: &'a RefCell<RunStepCosts>,
}

impl Outbox for QueueOut<'_> {
    fn send(&mut self, envelope: Envelope<McuToHost>) {
        let mut buf = [0u8; MAX_FRAME_LEN];
        if let Ok(frame) = encode_frame(&envelope, &mut buf) {
            if let Ok(frame) = Frame::from_slice(frame) {
                let _ = self.queue.try_send(frame);
            }
        }
    }

    fn end_of_run_log(&mut self) -> Option<heapless::String<{ ankle_protocol::LOG_TEXT_LEN }>> {
        let costs = self.costs.borrow();
        Some(end_of_run_line(
            "cycles",
            &costs.control.summary(),
            &costs.recruitment.summary(),
        ))
    }
}

/// Control periods per PWM period in force (the recruitment period), 50 by default.
fn pwm_ratio(mcu: &Mcu) -> u32 {
    mcu.controller()
        .config()
        .map_or(50, |c| (c.pwm_period_us / c.control_period_us.max(1)).max(1))
}

fn rcc_config() -> embassy_stm32::Config {
    use embassy_stm32::rcc::*;
    let mut config = embassy_stm32::Config::default();
    // 8 MHz crystal × 9 = 72 MHz; APB1 36 MHz; ADC 12 MHz.
    config.rcc.hse = Some(Hse {
        freq: Hertz(8_000_000),
        mode: HseMode::Oscillator,
    });
    config.rcc.pll = Some(Pll {
        src: PllSource::HSE,
        prediv: PllPreDiv::DIV1,
        mul: PllMul::MUL9,
    });
    config.rcc.sys = Sysclk::PLL1_P;
    config.rcc.ahb_pre = AHBPrescaler::DIV1;
    config.rcc.apb1_pre = APBPrescaler::DIV2;
    config.rcc.apb2_pre = APBPrescaler::DIV1;
    config.rcc.adc_pre = ADCPrescaler::DIV6;
    config
}

#[embassy_executor::main]
async fn main(_spawner: Spawner) {
    let p = embassy_stm32::init(rcc_config());

    // Valves: outputs low (closed, vented) from the first instruction on;
    // from here on only `hw::set_valves` and the e-stop handler drive them.
    let valves = [
        Output::new(p.PB8, Level::Low, Speed::Low),
        Output::new(p.PB9, Level::Low, Speed::Low),
        Output::new(p.PB10, Level::Low, Speed::Low),
        Output::new(p.PB11, Level::Low, Speed::Low),
        Output::new(p.PB12, Level::Low, Speed::Low),
        Output::new(p.PB13, Level::Low, Speed::Low),
        Output::new(p.PB14, Level::Low, Speed::Low),
        Output::new(p.PB15, Level::Low, Speed::Low),
    ];
    core::mem::forget(valves);
    let estop_pin = Input::new(p.PB1, Pull::Up);
    core::mem::forget(estop_pin);
    let mut cp = cortex_m::Peripherals::take().unwrap_or_else(|| panic!());
    hw::estop_init(&mut cp.NVIC);
    // DWT's cycle counter times every control step (`step cycles` at the end of a run).
    cp.DCB.enable_trace();
    cp.DWT.enable_cycle_counter();

    // Sensors.
    let adc = embassy_stm32::adc::Adc::new(p.ADC1);
    core::mem::forget(adc);
    let mut analog = (Flex::new(p.PA2), Flex::new(p.PA3), Flex::new(p.PA4));
    analog.0.set_as_analog();
    analog.1.set_as_analog();
    analog.2.set_as_analog();
    core::mem::forget(analog);
    hw::adc_dma_start();
    let qei = Qei::new(p.TIM4, QeiPin::new(p.PB6), QeiPin::new(p.PB7));
    let mut board = StmBoard::new(qei);

    // Bench link.
    let mut uart_config = usart::Config::default();
    uart_config.baudrate = 921_600;
    let Ok(uart) = Uart::new(
        p.USART1,
        p.PA10,
        p.PA9,
        Irqs,
        p.DMA1_CH4,
        p.DMA1_CH5,
        uart_config,
    ) else {
        panic!()
    };
    let (mut tx, rx) = uart.split();
    let mut rx_dma = [0u8; 256];
    let mut rx = rx.into_ring_buffered(&mut rx_dma);

    let mut watchdog = IndependentWatchdog::new(p.IWDG, 50_000);
    watchdog.unleash();

    let mcu = RefCell::new(Mcu::new(IDENTITY));
    let queue = TxQueue::new();
    // 4 KiB: one 2 KiB histogram per kind of period.
    let costs = RefCell::new(RunStepCosts::new());
    let out = || QueueOut {
        queue: &queue,
        costs: &costs,
    };

    let control = async {
        let mut ticker = Ticker::every(Duration::from_micros(1_000));
        let mut was_running = false;
        let mut run_periods = 0u32;
        loop {
            ticker.next().await;
            watchdog.pet();
            let mut mcu = mcu.borrow_mut();
            if hw::ESTOP.load(core::sync::atomic::Ordering::Acquire)
                && mcu.state() != ankle_firmware::BenchState::EStopLatched
            {
                // The hardware already closed the valves; the core records it.
                let now = embassy_time::Instant::now().as_micros();
                let _ = mcu.handle(0, &HostToMcu::EStop, now, &mut out());
            }
            let running = mcu.run_in_progress();
            if running && !was_running {
                costs.borrow_mut().clear();
                run_periods = 0;
            }
            was_running = running;
            let kind = period_kind(running, run_periods, pwm_ratio(&mcu));
            let t0 = cortex_m::peripheral::DWT::cycle_count();
            mcu.step(&mut board, &mut out());
            let cycles = cortex_m::peripheral::DWT::cycle_count().wrapping_sub(t0);
            // The step that ends the run reports the others: not itself.
            if kind != PeriodKind::Idle && mcu.run_in_progress() {
                costs.borrow_mut().record(kind, cycles);
                run_periods = run_periods.wrapping_add(1);
            }
        }
    };
    let receive = async {
        let mut decoder = McuDecoder::new();
        let mut buf = [0u8; 64];
        loop {
            let Ok(n) = rx.read(&mut buf).await else {
                continue;
            };
            for &byte in &buf[..n] {
                let Some(Ok(envelope)) = decoder.feed(byte) else {
                    continue;
                };
                let now = embassy_time::Instant::now().as_micros();
                let mut mcu = mcu.borrow_mut();
                let mut out = out();
                if matches!(envelope.msg, HostToMcu::EStopReset) && !hw::estop_release() {
                    // The contact is still open: the latch stays.
                    mcu.answer(envelope.seq, Err(ErrorCode::EStopLatched), &mut out);
                    continue;
                }
                if let Dispatch::Emulator { seq, .. } =
                    mcu.handle(envelope.seq, &envelope.msg, now, &mut out)
                {
                    mcu.answer(seq, Err(ErrorCode::NotVirtual), &mut out);
                }
            }
        }
    };
    let transmit = async {
        loop {
            let frame = queue.receive().await;
            let _ = tx.write(&frame).await;
        }
    };
    join(control, join(receive, transmit)).await;
}
