//! `ankle-emulator`: the virtual MCU of the ankle-hil bench.
//!
//! * [`VirtualBench`] — the `ankle-firmware` control core driving the
//!   `ankle-model` plant on a virtual clock, behind the `ankle-protocol`
//!   messages: [`VirtualBench::handle`] answers host messages,
//!   [`VirtualBench::step`] runs one control period of bench time.
//! * [`offline`] — the offline commands: `simulate` (one closed-loop run
//!   driven with the daemon's message sequence, metrics from
//!   `ankle-analysis`), `reproduce` (the paper's cases beside its figures)
//!   and `pma-curve` (eq 13 as a table).
//! * [`plant_file`] — a bench's true plant: profile keys over a profile
//!   (`serve --plant`, `calibrate --out`).
//! * [`serve`] — the virtual bench on a real link; [`plant_link`] — the
//!   processor-in-the-loop bench: the compiled firmware under QEMU with the
//!   plant here (`ankle-emulator plant`).

pub mod offline;
pub mod physical;
pub mod plant_file;
pub mod plant_link;
pub mod serve;
pub mod virtual_bench;

pub use plant_file::{PlantFile, PlantFileError};
pub use virtual_bench::{BenchError, LinkFaults, Outgoing, PinnedPlant, VirtualBench};
