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

use ankle_firmware::wire::{Dispatch, Identity, Mcu, Outbox};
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

/// The MCU's messages into the transmit queue.
struct QueueOut<'a>(&'a TxQueue);

impl Outbox for QueueOut<'_> {
    fn send(&mut self, envelope: Envelope<McuToHost>) {
        let mut buf = [0u8; MAX_FRAME_LEN];
        if let Ok(frame) = encode_frame(&envelope, &mut buf) {
            if let Ok(frame) = Frame::from_slice(frame) {
                let _ = self.0.try_send(frame);
            }
        }
    }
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

    let control = async {
        let mut ticker = Ticker::every(Duration::from_micros(1_000));
        loop {
            ticker.next().await;
            watchdog.pet();
            let mut mcu = mcu.borrow_mut();
            if hw::ESTOP.load(core::sync::atomic::Ordering::Acquire)
                && mcu.state() != ankle_firmware::BenchState::EStopLatched
            {
                // The hardware already closed the valves; the core records it.
                let now = embassy_time::Instant::now().as_micros();
                let _ = mcu.handle(0, &HostToMcu::EStop, now, &mut QueueOut(&queue));
            }
            mcu.step(&mut board, &mut QueueOut(&queue));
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
                let mut out = QueueOut(&queue);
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
