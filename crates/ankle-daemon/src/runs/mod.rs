//! Runs: the request and record model ([`model`]), turning a request into
//! the bench's messages ([`plan`]), the run manager ([`manager`]) and the
//! measurements and verdict ([`verdict`]), retention of old records
//! ([`retention`]).

pub mod manager;
pub mod model;
pub mod plan;
pub mod retention;
pub mod verdict;
