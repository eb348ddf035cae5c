//! Ipopt, the primary backend: an interior-point method for general smooth NLPs, through
//! hand-written FFI to Debian's `libipopt` (package `coinor-libipopt-dev`, Ipopt 3.11 with MUMPS).
//!
//! - Exact Hessian by default ([`Hessian::Exact`]); [`Hessian::LimitedMemory`] uses Ipopt's
//!   L-BFGS and never evaluates the model's Hessian.
//! - Common options are typed in [`IpoptSettings`]; any other by name, with
//!   [`crate::SolverError::InvalidOption`] naming it when Ipopt rejects it.
//! - Warm start: when [`crate::Start::multipliers`] is given, the point and the multipliers
//!   are passed to Ipopt with `warm_start_init_point yes`. Other `warm_start_*` options (bound
//!   pushes) can be passed by name.
//! - Solves are serialised process-wide by one lock: Debian's MUMPS is not thread-safe. Solves
//!   from many threads are safe, they just take turns.
//! - No panic crosses into Ipopt: every callback catches panics. Model evaluation errors
//!   (non-finite values, panics in user functions, both reported by the model as
//!   [`nlp_core::EvalError`]) make the callback return false; Ipopt then cuts its step back
//!   (a non-finite value at a trial point is recoverable). A panic stops the solve at the next
//!   iteration. A solve that does not succeed after an evaluation error ends with
//!   [`crate::Status::EvaluationError`] naming the family. A panic in the [`crate::Observer`]
//!   stops the solve and is resumed after Ipopt has returned.
//! - Ipopt supports every problem the model can express (bounds, two-sided rows, equalities).

mod settings;

#[cfg(has_ipopt)]
mod ffi;
#[cfg(has_ipopt)]
mod sys;

pub use settings::{Hessian, IpoptSettings, IpoptSettingsBuilder, MuStrategy, OptionValue};

use nlp_core::Problem;

use crate::{Availability, Observer, SolveResult, Solver, SolverError, Start, Status, Unsupported};

/// The Ipopt solver with its settings. Exists in every build; without the `ipopt` feature or
/// without libipopt it reports so in [`Solver::available`] and refuses to solve.
#[derive(Clone, Debug, Default)]
pub struct Ipopt {
    settings: IpoptSettings,
}

impl Ipopt {
    /// Ipopt with the given (already validated) settings.
    pub fn new(settings: IpoptSettings) -> Self {
        Ipopt { settings }
    }

    /// Ipopt with defaults and the limited-memory (L-BFGS) Hessian: the `ipopt-lbfgs` entry.
    pub fn lbfgs() -> Self {
        Ipopt::new(IpoptSettings {
            hessian: Hessian::LimitedMemory,
            ..IpoptSettings::default()
        })
    }

    /// The settings.
    pub fn settings(&self) -> &IpoptSettings {
        &self.settings
    }

    /// The Ipopt version linked (from pkg-config at build time), if any.
    pub fn library_version() -> Option<&'static str> {
        option_env!("BACKENDS_IPOPT_VERSION").filter(|v| !v.is_empty())
    }
}

impl Solver for Ipopt {
    fn feasibility_tol(&self) -> f64 {
        self.settings.feasibility_tol
    }

    fn name(&self) -> &str {
        match self.settings.hessian {
            Hessian::Exact => "ipopt",
            Hessian::LimitedMemory => "ipopt-lbfgs",
        }
    }

    fn available(&self) -> Availability {
        Availability::of(
            cfg!(feature = "ipopt"),
            cfg!(has_ipopt),
            "ipopt",
            "coinor-libipopt-dev",
        )
    }

    fn supports(&self, _p: &Problem) -> Result<(), Unsupported> {
        Ok(())
    }

    fn solve(
        &self,
        p: &Problem,
        start: &Start,
        obs: &mut dyn Observer,
    ) -> Result<SolveResult, SolverError> {
        crate::solver::precheck(self, p, start)?;
        self.settings.validate()?;
        check_relaxation(&self.settings, p)?;
        #[cfg(has_ipopt)]
        {
            ffi::solve(self.name(), &self.settings, p, start, obs)
        }
        #[cfg(not(has_ipopt))]
        {
            let _ = obs;
            unreachable!("precheck refuses an unavailable backend")
        }
    }
}

/// Ipopt's tolerances agree with the recheck by construction: a `bound_relax_factor` above 0
/// must not move any bound of `p` by more than a tenth of `feasibility_tol` (Ipopt relaxes a
/// bound `b` by `bound_relax_factor max(1, |b|)`), and the same options cannot be given by name
/// behind the typed settings' back.
fn check_relaxation(s: &IpoptSettings, p: &Problem) -> Result<(), SolverError> {
    const TYPED: [&str; 3] = [
        "bound_relax_factor",
        "constr_viol_tol",
        "acceptable_constr_viol_tol",
    ];
    if let Some((name, value)) = s.options.iter().find(|(n, _)| TYPED.contains(&n.as_str())) {
        return Err(SolverError::InvalidOption {
            solver: "ipopt".into(),
            name: name.clone(),
            value: value.to_string(),
            hint: Some(
                "set it through the typed settings (bound_relax_factor, constr_viol_tol), \
                 which keep Ipopt's tolerances within the model's recheck"
                    .into(),
            ),
        });
    }
    if s.bound_relax_factor == 0.0 {
        return Ok(());
    }
    let largest = p
        .x_lower()
        .iter()
        .chain(p.x_upper())
        .chain(p.g_lower())
        .chain(p.g_upper())
        .filter(|b| b.is_finite())
        .fold(1.0f64, |a, b| a.max(b.abs()));
    let shift = s.bound_relax_factor * largest;
    if shift > crate::ipopt::CONSTR_VIOL_SHARE * s.feasibility_tol {
        return Err(SolverError::Settings(crate::SettingsError {
            name: "bound_relax_factor",
            value: s.bound_relax_factor.to_string(),
            requirement: "times max(1, |largest finite bound|) must stay within a tenth of \
                          feasibility_tol, or Ipopt succeeds at points the recheck rejects",
        }));
    }
    Ok(())
}

/// Ipopt's own constraint tolerance (`constr_viol_tol`, `acceptable_constr_viol_tol`), and the
/// largest bound relaxation allowed, as a share of the model's recheck tolerance: a point just
/// at Ipopt's limit can fail the model's recheck by a hair (seen: 1.007e-6 against 1e-6 on a
/// bounce problem, with the bounds relaxed). A tenth leaves that margin.
pub(crate) const CONSTR_VIOL_SHARE: f64 = 0.1;

/// Maps an Ipopt `ApplicationReturnStatus` code to a [`Status`] and the code's name.
///
/// Success codes (0, 1, 6) are later rechecked against the model; see [`crate::status`] for
/// the full table.
pub fn map_status(code: i32) -> (Status, &'static str) {
    match code {
        0 => (Status::Optimal, "Solve_Succeeded"),
        1 => (Status::Acceptable, "Solved_To_Acceptable_Level"),
        2 => (Status::LocalInfeasible, "Infeasible_Problem_Detected"),
        3 => (
            Status::NumericalTrouble,
            "Search_Direction_Becomes_Too_Small",
        ),
        4 => (Status::Unbounded, "Diverging_Iterates"),
        5 => (Status::Stopped, "User_Requested_Stop"),
        6 => (Status::Feasible, "Feasible_Point_Found"),
        -1 => (Status::MaxIterations, "Maximum_Iterations_Exceeded"),
        -2 => (Status::NumericalTrouble, "Restoration_Failed"),
        -3 => (Status::NumericalTrouble, "Error_In_Step_Computation"),
        -4 => (Status::MaxTime, "Maximum_CpuTime_Exceeded"),
        -10 => (Status::InvalidProblem, "Not_Enough_Degrees_Of_Freedom"),
        -11 => (Status::InvalidProblem, "Invalid_Problem_Definition"),
        -12 => (Status::InvalidProblem, "Invalid_Option"),
        -13 => (Status::NumericalTrouble, "Invalid_Number_Detected"),
        -100 => (
            Status::Failed("Ipopt: unrecoverable exception".into()),
            "Unrecoverable_Exception",
        ),
        -101 => (
            Status::Failed("Ipopt: non-Ipopt exception thrown".into()),
            "NonIpopt_Exception_Thrown",
        ),
        -102 => (
            Status::Failed("Ipopt: insufficient memory".into()),
            "Insufficient_Memory",
        ),
        -199 => (
            Status::Failed("Ipopt: internal error".into()),
            "Internal_Error",
        ),
        other => (
            Status::Failed(format!("Ipopt: unknown return code {other}")),
            "Unknown",
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_native_code_maps_and_successes_are_successes() {
        let codes = [
            0, 1, 2, 3, 4, 5, 6, -1, -2, -3, -4, -10, -11, -12, -13, -100, -101, -102, -199,
        ];
        for c in codes {
            let (status, name) = map_status(c);
            assert_ne!(name, "Unknown", "code {c}");
            assert_eq!(status.is_success(), matches!(c, 0 | 1 | 6), "code {c}");
        }
        assert_eq!(map_status(42).1, "Unknown");
    }

    #[test]
    fn names_follow_the_hessian() {
        assert_eq!(Ipopt::default().name(), "ipopt");
        assert_eq!(Ipopt::lbfgs().name(), "ipopt-lbfgs");
    }
}
