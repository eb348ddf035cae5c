//! The bimanual movement planner of ARoS (Costa e Silva et al., 2015): the final posture
//! problem Pa and the bounce posture problem Pb of each movement, written in the modelling
//! language of `nlp-core` over the robot model of `robot-model`, solved by the `backends`.
//!
//! The crate is laid out along the data flow (issue 23), one module a stage, each importing
//! only the stages listed before it (`tests/layout.rs` enforces it):
//!
//! | stage | job | may use |
//! |---|---|---|
//! | [`files`] | bounded reads, atomic writes into regular files, hashes | |
//! | [`plan`] | the plan file: its schema, reading it, the output set, the robot pin | files |
//! | [`motion`] | postures from variables, spheres at a posture, the movement's profile in time | |
//! | [`error`](PlanError) | the planner's errors | |
//! | [`terms`] | what a problem is made of as a user writes it: cost terms, expressions, the arm's setting a term sees | motion, error |
//! | [`scenario`] | reading and validating a scenario, its settings, its solver, and the task's semantics (contact schedule, holding rules, supports) | files, motion, terms, error |
//! | [`verify`] | `check`: a plan judged against the scenario's semantics and the robot | files, plan, motion, scenario |
//! | [`planner`] | movement kinds, their problems, the pipeline that solves them | files, plan, motion, terms, scenario, error |
//! | [`report`] | the table's neighbours: human-likeness, plots, the 3D view (from the verifier's measurements) | files, plan, motion, verify |
//! | [`study`] | what runs the planner many times: compare, regress, check-terms, the robustness benchmark | all of the above |
//!
//! The `bimanual` CLI (`src/bin`) sits on top.

mod error;
pub mod files;
pub mod motion;
pub mod plan;
pub mod planner;
pub mod report;
pub mod scenario;
pub mod study;
pub mod terms;
pub mod verify;

pub use error::PlanError;
