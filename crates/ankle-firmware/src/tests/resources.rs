//! Core unit tests: resources.

use super::*;

// ------------------------------------------------------------ resources

#[test]
fn controller_fits_the_mcu_ram_budget() {
    // STM32F103C8: 20 KiB RAM for stack, buffers and the core. The point
    // table is 2 KiB of it; the rest of the core must stay small.
    let bytes = core::mem::size_of::<Controller>();
    std::println!("size_of::<Controller>() = {bytes} B");
    assert!(bytes <= 3 * 1024, "{bytes} B");
    assert!(core::mem::size_of::<crate::trajectory::PointTable>() >= 2048);
}
