//! Solver backends for [`nlp_core::Problem`]s behind one interface, [`Solver`]:
//!
//! | name | backend | takes | feature |
//! |---|---|---|---|
//! | `ipopt` | [`Ipopt`], exact Hessian | every problem | `ipopt` |
//! | `ipopt-lbfgs` | [`Ipopt`], limited-memory Hessian | every problem | `ipopt` |
//! | `slsqp` | [`Nlopt`] SLSQP | every problem (dense) | `nlopt` |
//! | `mma`, `ccsaq` | [`Nlopt`] MMA / CCSAQ | no equality rows | `nlopt` |
//! | `clarabel` | [`Clarabel`] | objective at most quadratic, every family linear | `clarabel` |
//! | `sqp` | [`Sqp`], dense SQP with a dual active-set QP (pure Rust) | at most [`sqp::MAX_VARIABLES`] variables | always |
//!
//! All three features are on by default. A backend that is compiled out still exists: it is
//! listed by [`all_solvers`], says how to enable it in [`Solver::available`], and its
//! [`Solver::solve`] returns [`SolverError::NotAvailable`].
//!
//! Every solve ends with the model's own check ([`nlp_core::Problem::report`]) at the returned
//! point: the [`SolveResult`] holds the recomputed objective and violations, and a solver's
//! success at a point that the model finds infeasible becomes
//! [`Status::ReportedSuccessButInfeasible`]. A success without multipliers (NLopt) is checked
//! with multipliers the model estimates at the point: above [`VERIFY_KKT_TOL`] its KKT residual
//! makes it [`Status::NotVerified`]. [`compare`] runs one problem on several solvers
//! and prints a table.
//!
//! Progress goes to an [`Observer`], which can stop the solve.

pub mod clarabel;
mod compare;
pub mod ipopt;
pub mod multistart;
pub mod nlopt;
mod observer;
// Unused only in a build with no backend at all.
#[cfg_attr(not(any(has_ipopt, has_nlopt, feature = "clarabel")), allow(dead_code))]
mod result;
mod solver;
pub mod sqp;
pub mod status;
pub mod working_set;

pub use crate::clarabel::{Clarabel, ClarabelSettings};
pub use compare::{compare, Comparison, ComparisonRow};
pub use ipopt::{Hessian, Ipopt, IpoptSettings, IpoptSettingsBuilder, MuStrategy, OptionValue};
pub use multistart::{solve_multistart, MultiStartOptions, MultiStartSolve, StartOutcome};
pub use nlopt::{Algorithm, Nlopt, NloptSettings, NloptSettingsBuilder};
pub use observer::{Iterate, NoObserver, Observer, Recorder};
pub use result::{SolveResult, BOUNDS, SECOND_ORDER_TOL, VERIFY_KKT_TOL};
pub use solver::{Availability, SettingsError, Solver, SolverError, Start, Unsupported};
pub use sqp::{Sqp, SqpSettings};
pub use status::Status;
pub use working_set::{solve_working_set, Restart, WorkingSetOptions, WorkingSetSolve};

/// The default wall-clock limit of one solve, in seconds, for every backend that has no tighter
/// one of its own: about 7 times the longest solve measured in this project (43.5 s, Ipopt on a
/// whole bounce problem, `bimanual compare`, BENCHMARKS.md), so that it stops only a runaway
/// solve (MMA on hs108 ran for more than 580 s without it, issue 17). Ipopt and NLopt enforce
/// it in the model's callbacks as well as through the library's own option, so that even an
/// inner loop that never checks the library's clock ends (MMA's dual subproblems: NLopt checks
/// its limits only between them).
pub const DEFAULT_TIME_LIMIT: f64 = 300.0;

/// The default limit on objective evaluations of one Ipopt solve (NLopt has its own `maxeval`,
/// 10 000 by default): about 40 times the most measured in one solve (2572, Ipopt on P3a,
/// BENCHMARKS.md).
pub const DEFAULT_EVALUATION_LIMIT: usize = 100_000;

/// The names [`solver_by_name`] takes, in the order of [`all_solvers`] (then the extra NLopt
/// algorithms).
pub const SOLVER_NAMES: [&str; 7] = [
    "ipopt",
    "ipopt-lbfgs",
    "slsqp",
    "clarabel",
    "sqp",
    "mma",
    "ccsaq",
];

/// Every backend with default settings, available or not: Ipopt with exact and with
/// limited-memory Hessians, NLopt SLSQP and Clarabel.
pub fn all_solvers() -> Vec<Box<dyn Solver>> {
    SOLVER_NAMES[..5]
        .iter()
        .filter_map(|n| solver_by_name(n))
        .collect()
}

/// A backend with default settings by name: `ipopt`, `ipopt-lbfgs`, `slsqp`, `mma`, `ccsaq`,
/// `clarabel`. `None` for any other name. The solver may be unavailable in this build (see
/// [`Solver::available`]).
pub fn solver_by_name(name: &str) -> Option<Box<dyn Solver>> {
    Some(match name {
        "ipopt" => Box::new(Ipopt::default()),
        "ipopt-lbfgs" => Box::new(Ipopt::lbfgs()),
        "slsqp" => Box::new(Nlopt::new(Algorithm::Slsqp)),
        "mma" => Box::new(Nlopt::new(Algorithm::Mma)),
        "ccsaq" => Box::new(Nlopt::new(Algorithm::Ccsaq)),
        "clarabel" => Box::new(Clarabel::default()),
        "sqp" => Box::new(Sqp::default()),
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_resolves_to_a_solver_of_that_name() {
        for name in SOLVER_NAMES {
            let s = solver_by_name(name).expect("listed name");
            assert_eq!(s.name(), name);
        }
        assert!(solver_by_name("cplex").is_none());
        assert_eq!(all_solvers().len(), 5);
    }

    #[test]
    fn availability_follows_the_features() {
        for s in all_solvers() {
            const ON: [(&str, bool); 5] = [
                ("ipopt", cfg!(feature = "ipopt")),
                ("ipopt-lbfgs", cfg!(feature = "ipopt")),
                ("slsqp", cfg!(feature = "nlopt")),
                ("clarabel", cfg!(feature = "clarabel")),
                ("sqp", true),
            ];
            let feature = ON.iter().any(|&(n, on)| n == s.name() && on);
            match s.available() {
                Availability::CompiledOut { how_to_enable } => {
                    assert!(!feature, "{}", s.name());
                    assert!(how_to_enable.contains("feature"), "{how_to_enable}");
                }
                Availability::Available | Availability::LibraryMissing { .. } => {
                    assert!(feature, "{}", s.name())
                }
            }
        }
    }
}
