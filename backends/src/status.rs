//! How a solve ended: [`Status`], separate from the errors that prevent a solve
//! ([`crate::SolverError`]).
//!
//! Every native code of every backend maps to exactly one variant; the native code and name are
//! kept alongside in [`crate::SolveResult::native_status`].
//!
//! | Status | Ipopt `ApplicationReturnStatus` | NLopt `nlopt_result` | Clarabel `SolverStatus` |
//! |---|---|---|---|
//! | [`Optimal`](Status::Optimal) | `Solve_Succeeded` (0) | `SUCCESS` (1), `FTOL_REACHED` (3), `XTOL_REACHED` (4) | `Solved` |
//! | [`Acceptable`](Status::Acceptable) | `Solved_To_Acceptable_Level` (1) | `STOPVAL_REACHED` (2) | `AlmostSolved` |
//! | [`Feasible`](Status::Feasible) | `Feasible_Point_Found` (6) | – | – |
//! | [`LocalInfeasible`](Status::LocalInfeasible) | `Infeasible_Problem_Detected` (2) | – | `PrimalInfeasible`, `AlmostPrimalInfeasible` |
//! | [`Unbounded`](Status::Unbounded) | `Diverging_Iterates` (4) | – | `DualInfeasible`, `AlmostDualInfeasible` |
//! | [`MaxIterations`](Status::MaxIterations) | `Maximum_Iterations_Exceeded` (-1) | `MAXEVAL_REACHED` (5) | `MaxIterations` |
//! | [`MaxTime`](Status::MaxTime) | `Maximum_CpuTime_Exceeded` (-4) | `MAXTIME_REACHED` (6) | `MaxTime` |
//! | [`Stopped`](Status::Stopped) | `User_Requested_Stop` (5) | `FORCED_STOP` (-5) | `CallbackTerminated` |
//! | [`EvaluationError`](Status::EvaluationError) | any code, when a model evaluation failed and the solve did not succeed; `Invalid_Number_Detected` (-13) after one | `FORCED_STOP` (-5) after one | – (evaluated before the solve) |
//! | [`NumericalTrouble`](Status::NumericalTrouble) | `Search_Direction_Becomes_Too_Small` (3), `Restoration_Failed` (-2), `Error_In_Step_Computation` (-3), `Invalid_Number_Detected` (-13) when no model evaluation failed | `ROUNDOFF_LIMITED` (-4) | `NumericalError`, `InsufficientProgress` |
//! | [`InvalidProblem`](Status::InvalidProblem) | `Not_Enough_Degrees_Of_Freedom` (-10), `Invalid_Problem_Definition` (-11), `Invalid_Option` (-12) | `INVALID_ARGS` (-2) | – |
//! | [`Failed`](Status::Failed) | `Unrecoverable_Exception` (-100), `NonIpopt_Exception_Thrown` (-101), `Insufficient_Memory` (-102), `Internal_Error` (-199), any unknown code | `FAILURE` (-1), `OUT_OF_MEMORY` (-3), any unknown code | `Unsolved` |
//! | [`ReportedSuccessButInfeasible`](Status::ReportedSuccessButInfeasible) | a success code (0, 1, 6) at a point the model finds infeasible | a success code (1–4) likewise | `Solved` / `AlmostSolved` likewise |
//! | [`NotVerified`](Status::NotVerified) | – (Ipopt gives multipliers) | a success code (1–4) at a feasible point whose KKT residual, with the model's estimated multipliers, is above tolerance | – |
//! | [`NotMinimum`](Status::NotMinimum) | – | a success code (1–4) at a verified first-order point where the Lagrangian has negative curvature along the active rows (a saddle point) | – |

use nlp_core::EvalError;

/// How a solve ended, after the model has rechecked the returned point.
#[derive(Clone, Debug, PartialEq)]
pub enum Status {
    /// The solver converged to a (local) optimum to its tolerances, and the model finds the point
    /// feasible to the feasibility tolerance.
    Optimal,
    /// The solver stopped at a point satisfying its looser "acceptable" tolerances (Ipopt), at
    /// the objective stop value (NLopt), or at reduced accuracy (Clarabel); the model finds the
    /// point feasible.
    Acceptable,
    /// Ipopt found a feasible point without establishing optimality (returned for square
    /// problems); the model finds the point feasible.
    Feasible,
    /// The solver concluded the constraints are (locally) infeasible.
    LocalInfeasible,
    /// The iterates diverge (Ipopt) or the problem is dual infeasible (Clarabel).
    Unbounded,
    /// The iteration limit (Ipopt, Clarabel) or evaluation limit (NLopt) was reached.
    MaxIterations,
    /// The time limit was reached.
    MaxTime,
    /// The [`crate::Observer`] asked to stop.
    Stopped,
    /// A model evaluation failed (a user function panicked or returned a non-finite value) and
    /// the solve did not succeed, or the returned point itself cannot be evaluated.
    EvaluationError {
        /// The family or objective term at fault (`"?"` where the model names none).
        family: String,
        /// The model's error.
        error: EvalError,
    },
    /// The solver gave up for numerical reasons (tiny steps, failed restoration, round-off,
    /// singular linear systems, invalid numbers inside the solver).
    NumericalTrouble,
    /// The solver found the problem ill-posed (too few degrees of freedom, invalid definition,
    /// invalid arguments or options).
    InvalidProblem,
    /// The solver reported success, but the model's recomputed violation at the returned point
    /// exceeds the feasibility tolerance. Never reported as success.
    ReportedSuccessButInfeasible {
        /// The family (or `"variable bounds"`) with the largest violation.
        worst_family: String,
        /// That violation.
        violation: f64,
    },
    /// The solver reported success without multipliers (NLopt), and the model's KKT residual at
    /// the returned point, with the multipliers the model estimates there
    /// ([`nlp_core::Problem::estimate_multipliers`]), is above the tolerance
    /// ([`crate::VERIFY_KKT_TOL`] `max(1, |grad f|_inf)`): the solver stopped, but
    /// not at a verified optimum. Never reported as success.
    NotVerified {
        /// The model's KKT residual with the estimated multipliers.
        kkt_residual: f64,
        /// The tolerance it exceeds.
        tolerance: f64,
        /// The variable where stationarity is worst.
        worst_variable: String,
    },
    /// The solver reported success without multipliers (NLopt), the model verified the point
    /// to first order with its estimated multipliers, but the Hessian of the Lagrangian has
    /// negative curvature along a direction that keeps every active row and bound
    /// ([`nlp_core::Problem::second_order`]): a first-order point that is not a local minimum
    /// (a saddle point). Never reported as success.
    NotMinimum {
        /// The least curvature found (the smallest eigenvalue of the reduced Hessian).
        curvature: f64,
        /// The bound below which it proves the point is no minimum
        /// ([`crate::SECOND_ORDER_TOL`] times the Hessian's scale).
        tolerance: f64,
        /// The variable with the largest component of that direction.
        worst_variable: String,
    },
    /// Any other failure; the text says what the solver reported.
    Failed(String),
}

impl Status {
    /// `true` for [`Optimal`](Status::Optimal), [`Acceptable`](Status::Acceptable) and
    /// [`Feasible`](Status::Feasible): a feasible point the solver stands behind.
    pub fn is_success(&self) -> bool {
        matches!(
            self,
            Status::Optimal | Status::Acceptable | Status::Feasible
        )
    }

    /// A short name for tables (`optimal`, `max-iterations`, ...).
    pub fn short(&self) -> &'static str {
        match self {
            Status::Optimal => "optimal",
            Status::Acceptable => "acceptable",
            Status::Feasible => "feasible",
            Status::LocalInfeasible => "infeasible",
            Status::Unbounded => "unbounded",
            Status::MaxIterations => "max-iterations",
            Status::MaxTime => "max-time",
            Status::Stopped => "stopped",
            Status::EvaluationError { .. } => "eval-error",
            Status::NumericalTrouble => "numerical-trouble",
            Status::InvalidProblem => "invalid-problem",
            Status::ReportedSuccessButInfeasible { .. } => "success-but-infeasible",
            Status::NotVerified { .. } => "not-verified",
            Status::NotMinimum { .. } => "not-a-minimum",
            Status::Failed(_) => "failed",
        }
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Status::EvaluationError { error, .. } => write!(f, "evaluation error: {error}"),
            Status::ReportedSuccessButInfeasible {
                worst_family,
                violation,
            } => write!(
                f,
                "solver reported success, but `{worst_family}` is violated by {violation:.3e}"
            ),
            Status::NotVerified {
                kkt_residual,
                tolerance,
                worst_variable,
            } => write!(
                f,
                "stopped, not a verified optimum: the model's KKT residual with its estimated \
                 multipliers is {kkt_residual:.3e} > {tolerance:.1e} (worst stationarity at \
                 `{worst_variable}`)"
            ),
            Status::NotMinimum {
                curvature,
                tolerance,
                worst_variable,
            } => write!(
                f,
                "first-order point, not a local minimum: the Lagrangian's curvature along a \
                 direction that keeps every active row is {curvature:.3e} < -{tolerance:.1e} \
                 (largest at `{worst_variable}`)"
            ),
            Status::Failed(why) => write!(f, "failed: {why}"),
            other => f.write_str(other.short()),
        }
    }
}
