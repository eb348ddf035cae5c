//! The cross-crate suite, one test binary: the Hock–Schittkowski catalogue (transcription,
//! derivatives, declared classes) and every (problem, solver) pair.
//!
//! Test names are `hs::<problem>::<check>`, e.g. `cargo test -p nlp-tests hs::hs071::` or
//! `cargo test -p nlp-tests ::slsqp`.

mod catalogue;
mod checks;
mod hs;
mod hygiene;
