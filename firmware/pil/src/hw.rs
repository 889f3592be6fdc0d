//! The LM3S6965's registers as QEMU's `lm3s6965evb` models them: the only
//! `unsafe` of the PIL binary lives here.
//!
//! * UART1, the plant link's doorbell: a Stellaris UART, PL011 compatible;
//!   8N1 with the 16-byte FIFOs on, polled (QEMU holds bytes in its
//!   character device while the receive FIFO is full, so polling loses
//!   nothing). The `lm3s6965` crate gives the vector table only, so the
//!   handful of registers used is written here.
//! * The system clock: RCC's SYSDIV = 0 makes QEMU's SysTick count at
//!   200 MHz of virtual time; under `-icount shift=0` (one instruction per
//!   virtual nanosecond) one SysTick count is five instructions.
//! * SYSRESETREQ for a real MCU reset (`FaultInjection::McuReset`).
//! * Semihosting files ([`HostFile`]): the plant link's data path, two
//!   FIFOs of the plant's, one host `read`/`write` per frame.

#![allow(unsafe_code)]

use core::ptr::{read_volatile, write_volatile};

const UART1_BASE: usize = 0x4000_D000;
const UART_DR: usize = 0x000;
const UART_FR: usize = 0x018;
const UART_LCRH: usize = 0x02C;
const UART_CTL: usize = 0x030;
const UART_IMSC: usize = 0x038;
const IMSC_RXIM: u32 = 1 << 4;
const IMSC_RTIM: u32 = 1 << 6;
const FR_RXFE: u32 = 1 << 4;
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

/// A UART.
#[derive(Clone, Copy)]
pub struct Uart {
    base: usize,
    irq: lm3s6965::Interrupt,
}

/// The plant link's doorbell (see `plant.rs`).
pub const UART1: Uart = Uart {
    base: UART1_BASE,
    irq: lm3s6965::Interrupt::UART1,
};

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

impl core::fmt::Debug for Uart {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "Uart@{:#x}", self.base)
    }
}

impl Uart {
    /// 8N1, FIFOs on, transmitter and receiver on; the receive interrupt
    /// enabled in the UART and the NVIC but never taken (PRIMASK stays set):
    /// it only wakes [`Uart::wait`]'s WFI.
    pub fn init(self) {
        write(self.base + UART_CTL, 0);
        write(self.base + UART_LCRH, LCRH_WLEN_8 | LCRH_FEN);
        write(self.base + UART_CTL, CTL_UARTEN | CTL_TXE | CTL_RXE);
        write(self.base + UART_IMSC, IMSC_RXIM | IMSC_RTIM);
        cortex_m::peripheral::NVIC::unpend(self.irq);
        // SAFETY: PRIMASK is set for the whole run (`init_clocks`), so the
        // handler (the default one) never runs; the pending bit only ends WFI.
        unsafe { cortex_m::peripheral::NVIC::unmask(self.irq) };
    }

    /// Sleep until a byte arrives or SysTick wraps (at most 84 ms of virtual
    /// time). Sleeping instead of polling lets QEMU's I/O thread deliver the
    /// host's bytes at once (a polling vCPU holds QEMU's big lock).
    pub fn wait(self) {
        cortex_m::asm::wfi();
        cortex_m::peripheral::NVIC::unpend(self.irq);
        cortex_m::peripheral::SCB::clear_pendst();
    }

    /// A received byte, if one is waiting.
    pub fn try_read(self) -> Option<u8> {
        if read(self.base + UART_FR) & FR_RXFE != 0 {
            None
        } else {
            Some(read(self.base + UART_DR) as u8)
        }
    }

    /// Whether a received byte is waiting (without taking it).
    pub fn try_read_pending(self) -> bool {
        read(self.base + UART_FR) & FR_RXFE == 0
    }
}

/// Interrupts masked for good (PRIMASK: pending interrupts only wake WFI);
/// clocks on for UART1; system clock divider 1 (see the module docs).
pub fn init_clocks() {
    cortex_m::interrupt::disable();
    write(SYSCTL_RCGC1, read(SYSCTL_RCGC1) | 0b10);
    let rcc = read(SYSCTL_RCC) & !RCC_SYSDIV_MASK;
    write(SYSCTL_RCC, rcc | RCC_USESYSDIV);
}

/// SysTick free-running from the processor clock, 24 bits.
pub fn start_cycle_counter(syst: &mut cortex_m::peripheral::SYST) {
    syst.set_clock_source(cortex_m::peripheral::syst::SystClkSource::Core);
    syst.set_reload(0x00FF_FFFF);
    syst.clear_current();
    // The wrap exception only wakes `Uart::wait` (PRIMASK is set).
    syst.enable_interrupt();
    syst.enable_counter();
}

/// Whether SysTick wrapped since the last call (COUNTFLAG, cleared by reading).
pub fn systick_wrapped() -> bool {
    const SYST_CSR: usize = 0xE000_E010;
    read(SYST_CSR) & (1 << 16) != 0
}

/// SysTick's current value (counts down).
pub fn cycle_counter_now() -> u32 {
    cortex_m::peripheral::SYST::get_current()
}

/// Reset the MCU (AIRCR.SYSRESETREQ); QEMU restarts the firmware.
#[allow(dead_code)] // used once the host protocol lands (McuReset)
pub fn reset() -> ! {
    cortex_m::peripheral::SCB::sys_reset()
}

/// End QEMU (semihosting exit): the plant is gone.
///
/// The message goes out in one `SYS_WRITE0` whatever becomes of it:
/// `hprintln!` retries a write until the host takes every byte, and the
/// host's stdout is a pipe to the plant, which is gone — QEMU would spin
/// on `EPIPE` for ever instead of exiting (an orphan burning a core).
pub fn exit_plant_gone() -> ! {
    const MESSAGE: &[u8] = b"ankle-pil: the plant link is gone; exiting\n\0";
    // SAFETY: SYS_WRITE0 reads the NUL-terminated string at the pointer,
    // a static here; the call has no other effect on the target.
    unsafe {
        cortex_m_semihosting::syscall1!(WRITE0, MESSAGE.as_ptr());
    }
    cortex_m_semihosting::debug::exit(cortex_m_semihosting::debug::EXIT_FAILURE);
    #[allow(clippy::empty_loop)]
    loop {}
}

/// A file of the host, opened through semihosting (`SYS_OPEN`, relative to
/// QEMU's working directory): one host `write(2)` per [`HostFile::write_all`]
/// chunk and one `read(2)` per [`HostFile::read`], however many bytes —
/// where a UART moves one byte per round of QEMU's I/O thread.
///
/// QEMU executes a semihosting call holding its big lock, so a read that
/// blocks stops QEMU's device I/O (the doorbell) until it returns: the plant
/// answers every request at once and never holds one.
#[derive(Debug, Clone, Copy)]
pub struct HostFile(usize);

impl HostFile {
    /// Open `name` (NUL-terminated) for writing (`write`) or reading.
    pub fn open(name: &'static [u8], write: bool) -> Option<Self> {
        use cortex_m_semihosting::nr::open;
        let mode = if write {
            open::W_TRUNC_BINARY
        } else {
            open::R_BINARY
        };
        // SAFETY: SYS_OPEN reads `name.len() - 1` bytes at the pointer, a
        // static NUL-terminated string; the call has no other effect on the target.
        let handle =
            unsafe { cortex_m_semihosting::syscall!(OPEN, name.as_ptr(), mode, name.len() - 1) };
        (handle as isize >= 0).then_some(Self(handle))
    }

    /// Write all of `bytes`; false if the host refused (the plant is gone).
    pub fn write_all(self, mut bytes: &[u8]) -> bool {
        while !bytes.is_empty() {
            // SAFETY: SYS_WRITE reads `bytes.len()` bytes at the pointer.
            let left = unsafe {
                cortex_m_semihosting::syscall!(WRITE, self.0, bytes.as_ptr(), bytes.len())
            };
            if left >= bytes.len() {
                return false;
            }
            bytes = &bytes[bytes.len() - left..];
        }
        true
    }

    /// Read what the host has (waiting for at least one byte) into `buf`;
    /// the count, 0 at the end of the file (the plant is gone).
    pub fn read(self, buf: &mut [u8]) -> usize {
        // SAFETY: SYS_READ writes at most `buf.len()` bytes at the pointer,
        // an exclusive borrow.
        let left =
            unsafe { cortex_m_semihosting::syscall!(READ, self.0, buf.as_mut_ptr(), buf.len()) };
        buf.len().saturating_sub(left)
    }
}

/// Fill word of the unused stack.
const STACK_PAINT: u32 = 0xA5A5_A5A5;

unsafe extern "C" {
    /// End of `.bss`/`.uninit` (cortex-m-rt's `link.x`): the stack may grow down to here.
    static mut __euninit: u32;
    /// Top of the stack (cortex-m-rt's `link.x`).
    static mut _stack_start: u32;
}

/// Paint the free stack (from the end of the statics to 256 bytes below
/// the present stack pointer) so that [`stack_peak_bytes`] can find the
/// deepest point the stack reached.
pub fn paint_stack() {
    let bottom = &raw mut __euninit as usize;
    let limit = cortex_m::register::msp::read() as usize - 256;
    let mut p = (bottom + 3) & !3;
    while p < limit {
        // SAFETY: [bottom, limit) is RAM between the statics and the live
        // stack, used by nothing yet.
        unsafe { write_volatile(p as *mut u32, STACK_PAINT) };
        p += 4;
    }
}

/// Deepest stack use since [`paint_stack`], bytes.
pub fn stack_peak_bytes() -> u32 {
    let bottom = ((&raw mut __euninit as usize) + 3) & !3;
    let top = &raw mut _stack_start as usize;
    let mut p = bottom;
    // SAFETY: reads of RAM inside [bottom, top), the stack region.
    while p < top && unsafe { read_volatile(p as *const u32) } == STACK_PAINT {
        p += 4;
    }
    (top - p) as u32
}
