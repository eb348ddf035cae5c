//! Cross-crate test suite: Hock–Schittkowski problems written in the modelling language of
//! `nlp-core`, with their published optima ([`hs`]), the suite's solver settings and criteria
//! ([`run`]) and the measured known failures ([`known`]). The integration tests in
//! `tests/suite/` run every problem on every applicable backend.

pub mod hs;
pub mod known;
pub mod run;

pub use hs::{by_name, HsProblem, Kind, CATALOGUE};
