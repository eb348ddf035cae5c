//! NLopt, the comparison backend: SLSQP (and MMA, CCSAQ) through hand-written FFI to Debian's
//! `libnlopt` (package `libnlopt-dev`, NLopt 2.7).
//!
//! - Constraints: equality rows go to `nlopt_add_equality_mconstraint` as `g - value = 0`;
//!   each finite side of the other rows goes to `nlopt_add_inequality_mconstraint` as
//!   `g - upper <= 0` or `lower - g <= 0` (a two-sided row becomes two inequalities, an
//!   infinite side is dropped). Variable bounds go to NLopt's bounds (infinite ones as
//!   `HUGE_VAL`); a start outside them is clamped into them, since NLopt refuses it.
//! - The Jacobian is passed dense (NLopt's layout); fine for the problem sizes SLSQP suits.
//! - Stopping: `xtol_rel`, `ftol_rel`, optional `xtol_abs`/`ftol_abs`, `maxeval` and `maxtime`.
//! - NLopt reports no iterations and no multipliers: [`crate::SolveResult::iterations`] and
//!   [`crate::SolveResult::multipliers`] are `None`; the evaluation counts are in
//!   [`crate::SolveResult::evals`].
//! - The [`crate::Observer`] is fed once per objective evaluation (NLopt has no iteration
//!   callback): [`crate::Iterate::iteration`] is the evaluation number, `inf_pr` the largest
//!   constraint violation at that point (reported once NLopt has evaluated the constraints
//!   there, so one evaluation late), `inf_du` `None`. Stopping uses `nlopt_force_stop`.
//! - An evaluation error (non-finite value, panic in a user function) force-stops NLopt,
//!   which has no way to recover from one, and the result is [`crate::Status::EvaluationError`].
//! - NLopt can report success at infeasible points (NLopt issues 368 and 552): the model's
//!   recheck turns that into [`crate::Status::ReportedSuccessButInfeasible`].
//! - MMA and CCSAQ take no equality constraints: [`crate::Solver::supports`] refuses problems
//!   with equality rows for them, naming the family.

#[cfg(has_nlopt)]
mod ffi;
#[cfg(has_nlopt)]
mod sys;

use nlp_core::Problem;

use crate::solver::{check_positive, SettingsError};
use crate::{Availability, Observer, SolveResult, Solver, SolverError, Start, Status, Unsupported};

/// The NLopt algorithm (all local and gradient-based).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Algorithm {
    /// Sequential least-squares quadratic programming (`NLOPT_LD_SLSQP`): equality and
    /// inequality constraints.
    #[default]
    Slsqp,
    /// Method of moving asymptotes (`NLOPT_LD_MMA`): inequality constraints only.
    Mma,
    /// Conservative convex separable quadratic approximations (`NLOPT_LD_CCSAQ`): inequality
    /// constraints only.
    Ccsaq,
}

impl Algorithm {
    /// The solver name used by [`crate::solver_by_name`].
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::Slsqp => "slsqp",
            Algorithm::Mma => "mma",
            Algorithm::Ccsaq => "ccsaq",
        }
    }

    /// The value of NLopt's `nlopt_algorithm` enum.
    pub fn code(self) -> i32 {
        match self {
            Algorithm::Slsqp => 40,
            Algorithm::Mma => 24,
            Algorithm::Ccsaq => 41,
        }
    }

    /// NLopt's own description of the algorithm (e.g. "Sequential Quadratic Programming (SQP)
    /// (local, derivative)"), asked of the linked library; `None` without it.
    pub fn description(self) -> Option<String> {
        #[cfg(has_nlopt)]
        {
            Some(sys::algorithm_name(self.code()))
        }
        #[cfg(not(has_nlopt))]
        {
            None
        }
    }

    /// Whether the algorithm takes equality constraints.
    pub fn takes_equalities(self) -> bool {
        matches!(self, Algorithm::Slsqp)
    }
}

/// NLopt's settings. Build with [`NloptSettings::builder`], which validates.
#[derive(Clone, Debug, PartialEq)]
pub struct NloptSettings {
    /// The algorithm (default SLSQP).
    pub algorithm: Algorithm,
    /// Relative tolerance on x (`nlopt_set_xtol_rel`, default 1e-8).
    pub xtol_rel: f64,
    /// Absolute tolerance on every x (`nlopt_set_xtol_abs1`), default none.
    pub xtol_abs: Option<f64>,
    /// Relative tolerance on f (`nlopt_set_ftol_rel`, default 1e-10).
    pub ftol_rel: f64,
    /// Absolute tolerance on f (`nlopt_set_ftol_abs`), default none.
    pub ftol_abs: Option<f64>,
    /// Objective-evaluation limit (`nlopt_set_maxeval`, default 10 000).
    pub maxeval: usize,
    /// Time limit in seconds (`nlopt_set_maxtime`), default [`crate::DEFAULT_TIME_LIMIT`]. The
    /// model's callbacks also enforce it (`nlopt_force_stop` once it is passed), since NLopt
    /// checks `maxtime` only between the subproblems of MMA and CCSAQ.
    pub maxtime: f64,
    /// The tolerance NLopt uses for each constraint (default 1e-8).
    pub constraint_tol: f64,
    /// The model-side tolerance above which a reported success becomes
    /// [`Status::ReportedSuccessButInfeasible`] (default 1e-6).
    pub feasibility_tol: f64,
}

impl Default for NloptSettings {
    fn default() -> Self {
        NloptSettings {
            algorithm: Algorithm::Slsqp,
            xtol_rel: 1e-8,
            xtol_abs: None,
            ftol_rel: 1e-10,
            ftol_abs: None,
            maxeval: 10_000,
            maxtime: crate::DEFAULT_TIME_LIMIT,
            constraint_tol: 1e-8,
            feasibility_tol: 1e-6,
        }
    }
}

impl NloptSettings {
    /// A builder starting from the defaults.
    pub fn builder() -> NloptSettingsBuilder {
        NloptSettingsBuilder(NloptSettings::default())
    }

    /// Checks every setting.
    pub fn validate(&self) -> Result<(), SettingsError> {
        check_positive("xtol_rel", self.xtol_rel)?;
        check_positive("ftol_rel", self.ftol_rel)?;
        check_positive("constraint_tol", self.constraint_tol)?;
        check_positive("feasibility_tol", self.feasibility_tol)?;
        check_positive("maxtime", self.maxtime)?;
        if self.constraint_tol > self.feasibility_tol {
            return Err(SettingsError {
                name: "constraint_tol",
                value: self.constraint_tol.to_string(),
                requirement: "must not exceed feasibility_tol (NLopt would accept points the \
                              model's recheck rejects)",
            });
        }
        for (name, v) in [("xtol_abs", self.xtol_abs), ("ftol_abs", self.ftol_abs)] {
            if let Some(v) = v {
                check_positive(name, v)?;
            }
        }
        if self.maxeval == 0 || i32::try_from(self.maxeval).is_err() {
            return Err(SettingsError {
                name: "maxeval",
                value: self.maxeval.to_string(),
                requirement: "must be positive and fit a C int",
            });
        }
        Ok(())
    }
}

/// Builds [`NloptSettings`]; [`NloptSettingsBuilder::build`] validates.
///
/// ```
/// use backends::{Algorithm, NloptSettings};
/// let s = NloptSettings::builder().algorithm(Algorithm::Mma).maxeval(500).build().unwrap();
/// assert_eq!(s.maxeval, 500);
/// assert!(NloptSettings::builder().maxeval(0).build().is_err());
/// ```
#[derive(Clone, Debug)]
pub struct NloptSettingsBuilder(NloptSettings);

impl NloptSettingsBuilder {
    /// Chooses the algorithm.
    pub fn algorithm(mut self, a: Algorithm) -> Self {
        self.0.algorithm = a;
        self
    }
    /// Sets `xtol_rel`.
    pub fn xtol_rel(mut self, v: f64) -> Self {
        self.0.xtol_rel = v;
        self
    }
    /// Sets `xtol_abs` for every variable.
    pub fn xtol_abs(mut self, v: f64) -> Self {
        self.0.xtol_abs = Some(v);
        self
    }
    /// Sets `ftol_rel`.
    pub fn ftol_rel(mut self, v: f64) -> Self {
        self.0.ftol_rel = v;
        self
    }
    /// Sets `ftol_abs`.
    pub fn ftol_abs(mut self, v: f64) -> Self {
        self.0.ftol_abs = Some(v);
        self
    }
    /// Sets the evaluation limit.
    pub fn maxeval(mut self, v: usize) -> Self {
        self.0.maxeval = v;
        self
    }
    /// Sets the time limit in seconds.
    pub fn maxtime(mut self, seconds: f64) -> Self {
        self.0.maxtime = seconds;
        self
    }
    /// Sets NLopt's per-constraint tolerance.
    pub fn constraint_tol(mut self, v: f64) -> Self {
        self.0.constraint_tol = v;
        self
    }
    /// Sets the model-side feasibility tolerance.
    pub fn feasibility_tol(mut self, v: f64) -> Self {
        self.0.feasibility_tol = v;
        self
    }
    /// Validates and returns the settings.
    pub fn build(self) -> Result<NloptSettings, SettingsError> {
        self.0.validate()?;
        Ok(self.0)
    }
}

/// An NLopt solver with its settings. Exists in every build; without the `nlopt` feature or
/// without libnlopt it reports so in [`Solver::available`] and refuses to solve.
#[derive(Clone, Debug, Default)]
pub struct Nlopt {
    settings: NloptSettings,
}

impl Nlopt {
    /// The algorithm with default settings.
    pub fn new(algorithm: Algorithm) -> Self {
        Nlopt::with_settings(NloptSettings {
            algorithm,
            ..NloptSettings::default()
        })
    }

    /// Given (already validated) settings.
    pub fn with_settings(settings: NloptSettings) -> Self {
        Nlopt { settings }
    }

    /// The settings.
    pub fn settings(&self) -> &NloptSettings {
        &self.settings
    }

    /// The NLopt version linked (from pkg-config at build time), if any.
    pub fn library_version() -> Option<&'static str> {
        option_env!("BACKENDS_NLOPT_VERSION").filter(|v| !v.is_empty())
    }
}

impl Solver for Nlopt {
    fn feasibility_tol(&self) -> f64 {
        self.settings.feasibility_tol
    }

    fn name(&self) -> &str {
        self.settings.algorithm.name()
    }

    fn available(&self) -> Availability {
        Availability::of(
            cfg!(feature = "nlopt"),
            cfg!(has_nlopt),
            "nlopt",
            "libnlopt-dev",
        )
    }

    fn supports(&self, p: &Problem) -> Result<(), Unsupported> {
        let alg = self.settings.algorithm;
        if alg.takes_equalities() {
            return Ok(());
        }
        let (gl, gu) = (p.g_lower(), p.g_upper());
        for fam in p.families() {
            let eq = fam.rows.clone().filter(|&r| gl[r] == gu[r]).count();
            if eq > 0 {
                return Err(Unsupported {
                    solver: format!("NLopt {}", alg.name().to_uppercase()),
                    reason: format!(
                        "family `{}` has {eq} equality row(s) and {} takes only inequality \
                         constraints (use slsqp or ipopt)",
                        fam.name,
                        alg.name().to_uppercase()
                    ),
                });
            }
        }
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
        #[cfg(has_nlopt)]
        {
            ffi::solve(&self.settings, p, start, obs)
        }
        #[cfg(not(has_nlopt))]
        {
            let _ = obs;
            unreachable!("precheck refuses an unavailable backend")
        }
    }
}

/// Maps an `nlopt_result` code to a [`Status`] and the code's name. Success codes (1–4) are
/// later rechecked against the model; see [`crate::status`] for the full table.
pub fn map_status(code: i32) -> (Status, &'static str) {
    match code {
        1 => (Status::Optimal, "NLOPT_SUCCESS"),
        2 => (Status::Acceptable, "NLOPT_STOPVAL_REACHED"),
        3 => (Status::Optimal, "NLOPT_FTOL_REACHED"),
        4 => (Status::Optimal, "NLOPT_XTOL_REACHED"),
        5 => (Status::MaxIterations, "NLOPT_MAXEVAL_REACHED"),
        6 => (Status::MaxTime, "NLOPT_MAXTIME_REACHED"),
        -1 => (
            Status::Failed("NLopt: generic failure".into()),
            "NLOPT_FAILURE",
        ),
        -2 => (Status::InvalidProblem, "NLOPT_INVALID_ARGS"),
        -3 => (
            Status::Failed("NLopt: out of memory".into()),
            "NLOPT_OUT_OF_MEMORY",
        ),
        -4 => (Status::NumericalTrouble, "NLOPT_ROUNDOFF_LIMITED"),
        -5 => (Status::Stopped, "NLOPT_FORCED_STOP"),
        other => (
            Status::Failed(format!("NLopt: unknown result code {other}")),
            "Unknown",
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_native_code_maps() {
        for c in [-5, -4, -3, -2, -1, 1, 2, 3, 4, 5, 6] {
            let (status, name) = map_status(c);
            assert_ne!(name, "Unknown");
            assert_eq!(status.is_success(), (1..=4).contains(&c), "code {c}");
        }
    }

    #[test]
    #[cfg(has_nlopt)]
    fn algorithm_codes_match_the_linked_library() {
        let d = |a: Algorithm| a.description().unwrap_or_default();
        assert!(
            d(Algorithm::Slsqp).contains("SQP"),
            "{}",
            d(Algorithm::Slsqp)
        );
        assert!(d(Algorithm::Mma).contains("MMA"), "{}", d(Algorithm::Mma));
        assert!(
            d(Algorithm::Ccsaq).contains("CCSA"),
            "{}",
            d(Algorithm::Ccsaq)
        );
    }

    #[test]
    fn settings_validate() {
        assert!(NloptSettings::builder().xtol_rel(0.0).build().is_err());
        assert!(NloptSettings::builder().maxtime(f64::NAN).build().is_err());
        assert!(NloptSettings::builder().build().is_ok());
    }
}
