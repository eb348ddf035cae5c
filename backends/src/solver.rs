//! The [`Solver`] interface shared by every backend, and what it says about itself.

use nlp_core::{Multipliers, Problem};
use thiserror::Error;

use crate::{Observer, SolveResult};

/// Whether a backend can run in this build.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Availability {
    /// Compiled in and linked.
    Available,
    /// The backend's cargo feature was off when this crate was built.
    CompiledOut {
        /// What to do to get it (e.g. "enable the `ipopt` feature of the `backends` crate").
        how_to_enable: String,
    },
    /// The feature is on, but `pkg-config` did not find the native library at build time.
    LibraryMissing {
        /// The Debian package that provides it.
        package: String,
        /// What to do.
        how_to_fix: String,
    },
}

impl Availability {
    /// `true` for [`Availability::Available`].
    pub fn is_available(&self) -> bool {
        matches!(self, Availability::Available)
    }

    /// The availability of a backend behind `feature`, linked to a native library from
    /// `package` when `linked` (for pure-Rust backends, pass `linked = true`).
    pub(crate) fn of(feature_on: bool, linked: bool, feature: &str, package: &str) -> Self {
        if !feature_on {
            Availability::CompiledOut {
                how_to_enable: format!(
                    "enable the `{feature}` feature of the `backends` crate \
                     (it is on by default: `backends = {{ features = [\"{feature}\"] }}`)"
                ),
            }
        } else if !linked {
            Availability::LibraryMissing {
                package: package.to_string(),
                how_to_fix: format!(
                    "install the Debian package `{package}` (scripts/setup.sh does), \
                     then rebuild: pkg-config did not find it when `backends` was built"
                ),
            }
        } else {
            Availability::Available
        }
    }
}

impl std::fmt::Display for Availability {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Availability::Available => f.write_str("available"),
            Availability::CompiledOut { how_to_enable } => {
                write!(f, "compiled out: {how_to_enable}")
            }
            Availability::LibraryMissing { how_to_fix, .. } => {
                write!(f, "library missing: {how_to_fix}")
            }
        }
    }
}

/// Why a solver does not take a problem, in words (e.g. "Clarabel: family `collision` is
/// nonlinear").
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[error("{solver}: {reason}")]
pub struct Unsupported {
    /// The solver's name.
    pub solver: String,
    /// What it does not support, naming the family or term.
    pub reason: String,
}

/// Where a solve starts: a point and, optionally, multipliers for a warm start.
#[derive(Clone, Debug)]
pub struct Start {
    /// The starting point, length `n`.
    pub x: Vec<f64>,
    /// Multipliers in Ipopt's convention (see [`nlp_core::Multipliers`]); used by backends that
    /// warm-start duals (Ipopt), ignored by the others.
    pub multipliers: Option<Multipliers>,
}

impl Start {
    /// The problem's own starting point, without multipliers.
    pub fn of(p: &Problem) -> Self {
        Start {
            x: p.start().to_vec(),
            multipliers: None,
        }
    }

    /// A given point, without multipliers.
    pub fn point(x: Vec<f64>) -> Self {
        Start {
            x,
            multipliers: None,
        }
    }

    /// A warm start from a point and multipliers (e.g. a previous [`SolveResult`]).
    pub fn warm(x: Vec<f64>, multipliers: Multipliers) -> Self {
        Start {
            x,
            multipliers: Some(multipliers),
        }
    }

    /// Checks the lengths against the problem.
    pub(crate) fn check(&self, p: &Problem) -> Result<(), SolverError> {
        let bad = |what: &'static str, expected: usize, got: usize| {
            Err(SolverError::BadStart {
                what,
                expected,
                got,
            })
        };
        if self.x.len() != p.n() {
            return bad("x", p.n(), self.x.len());
        }
        if let Some(m) = &self.multipliers {
            if m.rows.len() != p.m() {
                return bad("multipliers.rows", p.m(), m.rows.len());
            }
            if m.lower.len() != p.n() {
                return bad("multipliers.lower", p.n(), m.lower.len());
            }
            if m.upper.len() != p.n() {
                return bad("multipliers.upper", p.n(), m.upper.len());
            }
        }
        if let Some(i) = self.x.iter().position(|v| !v.is_finite()) {
            return Err(SolverError::NonFiniteStart { index: i });
        }
        Ok(())
    }
}

/// What prevents a solve from running at all. How a solve that ran ended is a
/// [`crate::Status`] instead.
#[derive(Debug, Error)]
pub enum SolverError {
    /// The backend is compiled out or its library is missing.
    #[error("{solver} is not available: {availability}")]
    NotAvailable {
        /// The solver.
        solver: String,
        /// Why, and what to do.
        availability: Availability,
    },
    /// The solver does not take this problem.
    #[error(transparent)]
    Unsupported(#[from] Unsupported),
    /// The solver rejected an option passed by name (or a typed one).
    #[error("{solver} rejected option `{name}` = {value}{}", hint.as_deref().map(|h| format!(": {h}")).unwrap_or_default())]
    InvalidOption {
        /// The solver.
        solver: String,
        /// The option's name.
        name: String,
        /// The value given, as text.
        value: String,
        /// A hint, where there is one.
        hint: Option<String>,
    },
    /// Settings that fail validation.
    #[error(transparent)]
    Settings(#[from] SettingsError),
    /// A start vector of the wrong length.
    #[error("start: {what} has length {got}, the problem needs {expected}")]
    BadStart {
        /// Which vector.
        what: &'static str,
        /// The length the problem needs.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A start point with a NaN or infinite entry.
    #[error("start: x[{index}] is not finite")]
    NonFiniteStart {
        /// The first bad index.
        index: usize,
    },
    /// The problem is too large for the native library's index type.
    #[error("{solver}: the problem is too large ({what} = {value} does not fit a C int)")]
    TooLarge {
        /// The solver.
        solver: String,
        /// The quantity.
        what: &'static str,
        /// Its value.
        value: usize,
    },
    /// The native library failed before solving (e.g. could not create its problem object).
    #[error("{solver}: {message}")]
    Native {
        /// The solver.
        solver: String,
        /// What failed.
        message: String,
    },
}

/// A setting outside its valid range.
#[derive(Clone, Debug, PartialEq, Error)]
#[error("invalid setting `{name}` = {value}: {requirement}")]
pub struct SettingsError {
    /// The setting.
    pub name: &'static str,
    /// The value given, as text.
    pub value: String,
    /// What it must satisfy.
    pub requirement: &'static str,
}

/// Validation helpers for settings builders.
pub(crate) fn check_positive(name: &'static str, v: f64) -> Result<(), SettingsError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SettingsError {
            name,
            value: v.to_string(),
            requirement: "must be finite and positive",
        })
    }
}

/// A solver for [`nlp_core::Problem`]s.
///
/// Implementations say what they are ([`Solver::name`]), whether they run in this build
/// ([`Solver::available`]) and which problems they take, with an explanation when they do not
/// ([`Solver::supports`]). [`Solver::solve`] rechecks the returned point with the model
/// ([`nlp_core::Problem::report`]) and bases the final [`crate::Status`] on that check.
pub trait Solver: Send + Sync {
    /// The solver's name, as [`crate::solver_by_name`] takes it (`ipopt`, `ipopt-lbfgs`,
    /// `slsqp`, `mma`, `ccsaq`, `clarabel`).
    fn name(&self) -> &str;

    /// Whether the backend is compiled in and its library linked.
    fn available(&self) -> Availability;

    /// `Ok` when the solver takes the problem; otherwise why not, naming the family or term.
    fn supports(&self, p: &Problem) -> Result<(), Unsupported>;

    /// The largest violation the model's recheck of a returned point accepts (the backend's
    /// `feasibility_tol` setting).
    fn feasibility_tol(&self) -> f64;

    /// Solves `p` from `start`, reporting progress to `obs`.
    ///
    /// Returns `Err` only when the solve cannot run (not available, unsupported, bad options or
    /// start); every outcome of a solve that ran, failures included, is an `Ok` result with a
    /// [`crate::Status`].
    fn solve(
        &self,
        p: &Problem,
        start: &Start,
        obs: &mut dyn Observer,
    ) -> Result<SolveResult, SolverError>;
}

/// The common checks at the start of every `solve`: availability, support, start lengths.
pub(crate) fn precheck(solver: &dyn Solver, p: &Problem, start: &Start) -> Result<(), SolverError> {
    let availability = solver.available();
    if !availability.is_available() {
        return Err(SolverError::NotAvailable {
            solver: solver.name().to_string(),
            availability,
        });
    }
    solver.supports(p)?;
    start.check(p)
}
