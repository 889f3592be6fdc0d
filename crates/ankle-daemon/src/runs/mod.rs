//! Runs: turning a request (the record model is [`crate::record`]) into
//! the bench's messages ([`plan`]), the run manager's handle ([`manager`])
//! and its actor ([`actor`]: the one task that owns the bench), what they
//! say to each other ([`commands`]); the actor's parts, each owning its
//! state: the bench's part of the queue ([`queue`]), what is known of the
//! MCU ([`mcu`]), the run on the bench ([`active`]) with its bounded event
//! log ([`event_log`]), and the runs ended and not yet recorded
//! ([`finish`], by the rules in [`rules`]); the bench sequencing of a run
//! ([`sequence`]), the measurements and verdict ([`verdict`]), retention of
//! old records ([`retention`]) and the trace spans of a run's phases
//! ([`spans`]).

mod active;
mod actor;
mod commands;
mod event_log;
mod finish;
pub mod manager;
mod mcu;
pub mod plan;
mod queue;
pub mod retention;
mod rules;
pub mod sequence;
pub mod spans;
pub mod verdict;

/// The request and record model, by its former path (for users of the
/// library; the daemon's own code names [`crate::record`]).
pub use crate::record as model;
