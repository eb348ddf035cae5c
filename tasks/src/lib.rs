//! The bimanual movement planner of ARoS (Costa e Silva et al., 2015): the final posture
//! problem Pa and the bounce posture problem Pb of each movement, written in the modelling
//! language of `nlp-core` over the robot model of `robot-model`, solved by the `backends`.

pub mod check;
pub mod check_terms;
pub mod compare;
pub mod costs;
mod error;
pub mod expr;
pub mod families;
pub mod humanlike;
pub mod io;
pub mod kin;
pub mod plan;
pub mod plots;
pub mod problems;
pub mod regress;
pub mod scenario;
pub mod sequence;
pub mod solver_setup;
pub mod toy_vehicle;
pub mod trajectory;
pub mod view;

pub use error::PlanError;
