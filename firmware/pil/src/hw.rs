//! The LM3S6965's registers as QEMU's `lm3s6965evb` models them: the only
//! `unsafe` of the PIL binary lives here.
//!
//! * UART0 (bench link) and UART1 (plant link): Stellaris UARTs, PL011
//!   compatible; 8N1 with the 16-byte FIFOs on, polled (QEMU holds bytes in
//!   its character device while the receive FIFO is full, so polling loses
//!   nothing). The `lm3s6965` crate gives the vector table only, so the
//!   handful of registers used is written here.
//! * The system clock: RCC's SYSDIV = 0 makes QEMU's SysTick count at
//!   200 MHz of virtual time; under `-icount shift=0` (one instruction per
//!   virtual nanosecond) one SysTick count is five instructions.
//! * SYSRESETREQ for a real MCU reset (`FaultInjection::McuReset`).

use core::ptr::{read_volatile, write_volatile};

const UART0_BASE: usize = 0x4000_C000;
const UART1_BASE: usize = 0x4000_D000;
const UART_DR: usize = 0x000;
const UART_FR: usize = 0x018;
const UART_LCRH: usize = 0x02C;
const UART_CTL: usize = 0x030;
const FR_RXFE: u32 = 1 << 4;
const FR_TXFF: u32 = 1 << 5;
const LCRH_WLEN_8: u32 = 0b11 << 5;
const LCRH_FEN: u32 = 1 << 4;
const CTL_UARTEN: u32 = 1 << 0;
const CTL_TXE: u32 = 1 << 8;
const CTL_RXE: u32 = 1 << 9;

const SYSCTL_RCC: usize = 0x400F_E060;
const SYSCTL_RCGC1: usize = 0x400F_E104;
const RCC_SYSDIV_MASK: u32 = 0xF << 23;
const RCC_USESYSDIV: u32 = 1 << 22;

/// Instructions per SysTick count with SYSDIV = 0 (200 MHz) under `-icount shift=0`.
pub const INSTRUCTIONS_PER_TICK: u32 = 5;

/// One of the two UARTs.
#[derive(Debug, Clone, Copy)]
pub struct Uart {
    base: usize,
}

/// The bench link (host protocol).
pub const UART0: Uart = Uart { base: UART0_BASE };
/// The plant link.
pub const UART1: Uart = Uart { base: UART1_BASE };

fn read(addr: usize) -> u32 {
    // SAFETY: `addr` is one of the LM3S6965 peripheral registers above
    // (always mapped, 32-bit aligned, reads have no side effect but
    // popping the UART receive FIFO, which is what `try_read` wants).
    unsafe { read_volatile(addr as *const u32) }
}

fn write(addr: usize, value: u32) {
    // SAFETY: as in `read`; writes only configure these peripherals.
    unsafe { write_volatile(addr as *mut u32, value) }
}

impl Uart {
    /// 8N1, FIFOs on, transmitter and receiver on.
    pub fn init(self) {
        write(self.base + UART_CTL, 0);
        write(self.base + UART_LCRH, LCRH_WLEN_8 | LCRH_FEN);
        write(self.base + UART_CTL, CTL_UARTEN | CTL_TXE | CTL_RXE);
    }

    /// A received byte, if one is waiting.
    pub fn try_read(self) -> Option<u8> {
        if read(self.base + UART_FR) & FR_RXFE != 0 {
            None
        } else {
            Some(read(self.base + UART_DR) as u8)
        }
    }

    /// Send `bytes`, waiting while the transmit FIFO is full.
    pub fn write_all(self, bytes: &[u8]) {
        for &b in bytes {
            while read(self.base + UART_FR) & FR_TXFF != 0 {}
            write(self.base + UART_DR, u32::from(b));
        }
    }
}

/// Clocks on for both UARTs; system clock divider 1 (see the module docs).
pub fn init_clocks() {
    write(SYSCTL_RCGC1, read(SYSCTL_RCGC1) | 0b11);
    let rcc = read(SYSCTL_RCC) & !RCC_SYSDIV_MASK;
    write(SYSCTL_RCC, rcc | RCC_USESYSDIV);
}

/// SysTick free-running from the processor clock, 24 bits.
pub fn start_cycle_counter(syst: &mut cortex_m::peripheral::SYST) {
    syst.set_clock_source(cortex_m::peripheral::syst::SystClkSource::Core);
    syst.set_reload(0x00FF_FFFF);
    syst.clear_current();
    syst.enable_counter();
}

/// SysTick's current value (counts down).
pub fn cycle_counter_now() -> u32 {
    cortex_m::peripheral::SYST::get_current()
}

/// Reset the MCU (AIRCR.SYSRESETREQ); QEMU restarts the firmware.
pub fn reset() -> ! {
    cortex_m::peripheral::SCB::sys_reset()
}

/// End QEMU (semihosting exit): the plant is gone.
pub fn exit_plant_gone() -> ! {
    cortex_m_semihosting::hprintln!("ankle-pil: the plant link is silent; exiting");
    cortex_m_semihosting::debug::exit(cortex_m_semihosting::debug::EXIT_FAILURE);
    #[allow(clippy::empty_loop)]
    loop {}
}
