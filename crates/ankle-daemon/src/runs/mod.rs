//! Runs: the request and record model ([`model`]), turning a request into
//! the bench's messages ([`plan`]), the run manager's handle ([`manager`])
//! and actor ([`actor`]) with the run on the bench ([`active`]), the bench
//! sequencing of a run ([`sequence`]), its end and record ([`finish`]), and
//! the measurements and verdict ([`verdict`]).

mod active;
mod actor;
mod finish;
pub mod manager;
pub mod model;
pub mod plan;
pub mod sequence;
pub mod verdict;
