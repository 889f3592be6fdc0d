//! Runs: the request and record model ([`model`]), turning a request into
//! the bench's messages ([`plan`]), the run manager's handle ([`manager`])
//! and actor ([`actor`]) with the run on the bench ([`active`]), the bench
//! sequencing of a run ([`sequence`]), its end and record ([`finish`]), the
//! measurements and verdict ([`verdict`]), and retention of old records
//! ([`retention`]).

mod active;
mod actor;
mod finish;
pub mod manager;
pub mod model;
pub mod plan;
pub mod retention;
pub mod sequence;
pub mod verdict;
