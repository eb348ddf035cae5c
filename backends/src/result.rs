//! What a solve returns: [`SolveResult`], with the point rechecked by the model.

use std::time::{Duration, Instant};

use nlp_core::{EstimateError, EvalError, EvalStats, Multipliers, PointReport, Problem};

use crate::Status;

/// The outcome of a solve that ran.
///
/// The objective, the violations and the KKT residuals in [`SolveResult::report`] are recomputed
/// by the model at [`SolveResult::x`]; they are not the solver's own numbers (Ipopt, for
/// instance, reports its objective at a point with relaxed bounds).
#[derive(Clone, Debug)]
pub struct SolveResult {
    /// The solver's name (`ipopt`, `ipopt-lbfgs`, `slsqp`, ...).
    pub solver: String,
    /// How the solve ended, after the model's recheck.
    pub status: Status,
    /// The solver's own status: its code and name, e.g. `0 Solve_Succeeded`.
    pub native_status: String,
    /// The returned point, length `n`.
    pub x: Vec<f64>,
    /// The model's report at `x` (objective, terms, violation per family, KKT residuals when
    /// multipliers exist); `None` only when the model cannot evaluate `x` (the status is then
    /// [`Status::EvaluationError`]).
    pub report: Option<PointReport>,
    /// Multipliers in Ipopt's sign convention (see [`nlp_core::Multipliers`]), where the solver
    /// gives them: Ipopt always, Clarabel when it solved the problem, NLopt never.
    pub multipliers: Option<Multipliers>,
    /// Iterations, where the solver counts them (NLopt does not: see
    /// [`SolveResult::evals`] for its evaluation counts).
    pub iterations: Option<usize>,
    /// Model evaluations made during this solve (the difference of
    /// [`nlp_core::Problem::eval_stats`] before and after; it also counts evaluations made
    /// concurrently by other threads on the same `Problem`).
    pub evals: EvalStats,
    /// Wall-clock time of the whole solve, setup included, the final report excluded.
    pub time_total: Duration,
    /// Time spent in model evaluations (from `evals`).
    pub time_in_evaluations: Duration,
    /// `time_total - time_in_evaluations`: the solver's own work.
    pub time_in_solver: Duration,
}

impl SolveResult {
    /// The model's objective at `x`, or NaN without a report.
    pub fn objective(&self) -> f64 {
        self.report.as_ref().map_or(f64::NAN, |r| r.objective)
    }

    /// The model's largest violation (constraints and bounds) at `x`, or NaN without a report.
    pub fn max_violation(&self) -> f64 {
        self.report.as_ref().map_or(f64::NAN, |r| r.max_violation)
    }

    /// The KKT residual from the model's report, where multipliers exist.
    pub fn kkt_residual(&self) -> Option<f64> {
        self.report.as_ref()?.kkt.as_ref().map(|k| k.residual)
    }
}

/// What a backend hands to [`finish`]: its raw outcome, before the model's recheck.
pub(crate) struct RawOutcome {
    /// The native status mapped to a [`Status`].
    pub status: Status,
    /// Native code and name.
    pub native_status: String,
    /// The returned point.
    pub x: Vec<f64>,
    /// Multipliers, if any.
    pub multipliers: Option<Multipliers>,
    /// Iterations, if counted.
    pub iterations: Option<usize>,
    /// The first evaluation error seen during the solve, if any.
    pub eval_error: Option<EvalError>,
}

/// Measures a solve: wall clock and evaluation counters at its start.
pub(crate) struct SolveClock {
    started: Instant,
    stats: EvalStats,
    /// The solve's time limit, which covers the model's recheck too (issue 25, item 12).
    limit: Option<Duration>,
}

impl SolveClock {
    /// Starts the clock.
    pub fn start(p: &Problem) -> Self {
        SolveClock {
            started: Instant::now(),
            stats: p.eval_stats(),
            limit: None,
        }
    }

    /// With the solve's time limit in seconds: the recheck's multiplier estimate stops there
    /// ([`Status::MaxTime`]).
    pub fn with_limit(mut self, seconds: f64) -> Self {
        self.limit = Duration::try_from_secs_f64(seconds).ok();
        self
    }

    /// When the time limit ends, if there is one.
    pub fn deadline(&self) -> Option<Instant> {
        self.limit.and_then(|l| self.started.checked_add(l))
    }
}

/// The name used for bound violations when they are the worst.
pub const BOUNDS: &str = "variable bounds";

/// Turns a raw outcome into a [`SolveResult`]: stops the clock, recomputes the report at `x`,
/// and decides the final status:
///
/// - the model cannot evaluate `x`: [`Status::EvaluationError`];
/// - an evaluation failed during the solve and the solver did not succeed:
///   [`Status::EvaluationError`] with that error;
/// - the solver succeeded but the model's violation exceeds `feasibility_tol`:
///   [`Status::ReportedSuccessButInfeasible`], naming the worst family;
/// - otherwise the mapped native status.
pub(crate) fn finish(
    solver: &str,
    p: &Problem,
    clock: SolveClock,
    raw: RawOutcome,
    feasibility_tol: f64,
) -> SolveResult {
    let time_total = clock.started.elapsed();
    let evals = p.eval_stats().since(&clock.stats);
    let time_in_evaluations = Duration::from_nanos(
        [evals.f, evals.grad, evals.g, evals.jac, evals.hess]
            .iter()
            .map(|c| c.nanos)
            .sum(),
    )
    .min(time_total);
    let (status, report) = recheck(p, &raw, feasibility_tol, clock.deadline());
    SolveResult {
        solver: solver.to_string(),
        status,
        native_status: raw.native_status,
        x: raw.x,
        report,
        multipliers: raw.multipliers,
        iterations: raw.iterations,
        evals,
        time_total,
        time_in_evaluations,
        time_in_solver: time_total.saturating_sub(time_in_evaluations),
    }
}

/// The bound on the model's KKT residual of a success found without multipliers (NLopt), with
/// the multipliers the model estimates ([`nlp_core::Problem::estimate_multipliers`]), relative
/// to `max(1, |grad f|_inf)`: the `kkt` tolerance of the regress rule (1e-6, README, issue 10),
/// scaled as `sqp` scales its own stopping test. Above it the success becomes
/// [`Status::NotVerified`].
pub const VERIFY_KKT_TOL: f64 = 1e-6;

/// The model's report at the raw outcome's point and the final status (see [`finish`]). The
/// multiplier estimate of a success without multipliers stops at `deadline` (the solve's time
/// limit, issue 25): [`Status::MaxTime`]; an estimate that is not finite leaves the success
/// [`Status::NotVerified`].
pub(crate) fn recheck(
    p: &Problem,
    raw: &RawOutcome,
    feasibility_tol: f64,
    deadline: Option<Instant>,
) -> (Status, Option<PointReport>) {
    // A success without multipliers is checked with the model's own estimate of them.
    let estimated = match (&raw.multipliers, raw.status.is_success()) {
        (None, true) => match p.estimate_multipliers_until(&raw.x, deadline) {
            Ok(m) => Some(m),
            Err(EstimateError::Eval(error)) => return (eval_status(error), None),
            Err(EstimateError::Deadline) => return (Status::MaxTime, p.report(&raw.x, None).ok()),
            Err(e @ EstimateError::NotFinite(_)) => {
                return (
                    Status::NotVerified {
                        kkt_residual: f64::NAN,
                        tolerance: VERIFY_KKT_TOL,
                        worst_variable: format!("none: {e}"),
                    },
                    p.report(&raw.x, None).ok(),
                )
            }
        },
        _ => None,
    };
    let multipliers = raw.multipliers.as_ref().or(estimated.as_ref());
    match p.report(&raw.x, multipliers) {
        Err(error) => (eval_status(error), None),
        Ok(report) => {
            let status = match &raw.eval_error {
                Some(error) if !raw.status.is_success() => eval_status(error.clone()),
                _ if raw.status.is_success() => {
                    let (worst_family, violation) = worst(&report);
                    if violation > feasibility_tol || violation.is_nan() {
                        Status::ReportedSuccessButInfeasible {
                            worst_family,
                            violation,
                        }
                    } else if let Some(m) = &estimated {
                        match unverified(p, &raw.x, &report) {
                            Some(status) => status,
                            None => match not_minimum(p, &raw.x, m) {
                                Some(status) => status,
                                None => raw.status.clone(),
                            },
                        }
                    } else {
                        raw.status.clone()
                    }
                }
                _ => raw.status.clone(),
            };
            (status, Some(report))
        }
    }
}

/// [`Status::NotVerified`] when the report's KKT residual (with estimated multipliers) is above
/// [`VERIFY_KKT_TOL`] `max(1, |grad f|_inf)`; `None` when the point is verified.
fn unverified(p: &Problem, x: &[f64], report: &PointReport) -> Option<Status> {
    let kkt = report.kkt.as_ref()?;
    let mut grad = vec![0.0; p.n()];
    let scale = match p.gradient(x, &mut grad) {
        Ok(()) => grad.iter().fold(1.0f64, |s, v| s.max(v.abs())),
        Err(_) => f64::NAN,
    };
    let tolerance = VERIFY_KKT_TOL * scale;
    if kkt.residual <= tolerance {
        None
    } else {
        Some(Status::NotVerified {
            kkt_residual: kkt.residual,
            tolerance,
            worst_variable: kkt.worst_variable.clone(),
        })
    }
}

/// The bound on negative curvature of a first-order point found without multipliers:
/// [`Status::NotMinimum`] when the least curvature of the Lagrangian along the active rows
/// ([`nlp_core::Problem::second_order`]) is below `-SECOND_ORDER_TOL max(1, |H|_max)`. The
/// multipliers it uses are estimated to a KKT residual of [`VERIFY_KKT_TOL`], so the curvature
/// they give is uncertain by about that much times the rows' second derivatives; a thousand
/// times more is a margin against calling a minimum a saddle (a choice of this project).
pub const SECOND_ORDER_TOL: f64 = 1e-3;

/// [`Status::NotMinimum`] when the second-order check finds negative curvature; `None` when
/// it does not, or when it cannot be evaluated (the first-order verification stands).
fn not_minimum(p: &Problem, x: &[f64], m: &nlp_core::Multipliers) -> Option<Status> {
    let so = p.second_order(x, m).ok()?;
    let tolerance = SECOND_ORDER_TOL * so.scale;
    (so.min_curvature < -tolerance).then_some(Status::NotMinimum {
        curvature: so.min_curvature,
        tolerance,
        worst_variable: so.worst_variable,
    })
}

/// [`Status::EvaluationError`] for an error, naming its family.
pub(crate) fn eval_status(error: EvalError) -> Status {
    Status::EvaluationError {
        family: error.family().unwrap_or("?").to_string(),
        error,
    }
}

/// The family (or [`BOUNDS`]) with the largest violation, and that violation; also covers a
/// `max_violation` that the families do not explain.
pub(crate) fn worst(report: &PointReport) -> (String, f64) {
    let mut name = BOUNDS.to_string();
    let mut value = report.bound_violation;
    for fam in &report.families {
        if fam.worst > value || fam.worst.is_nan() {
            value = fam.worst;
            name = fam.name.clone();
        }
    }
    if report.max_violation > value {
        value = report.max_violation;
    }
    (name, value)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nlp_core::{Block, Class, IndexSet, Model, Scalar};

    struct Lin;
    impl Block for Lin {
        fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
            out[0] = x[0];
        }
    }

    /// min x over [0, 1] subject to the family `row`: x >= 0.5.
    fn tiny() -> Problem {
        let mut m = Model::new("tiny");
        let x = m.variables("x", 1).bounds(0.0, 1.0).add().expect("vars");
        m.objective("f", Lin)
            .reads(&[x.all()])
            .class(Class::Linear)
            .add()
            .expect("objective");
        m.constraints("row", IndexSet::scalar(), Lin)
            .reads(&[x.all()])
            .class(Class::Linear)
            .lower(0.5)
            .add()
            .expect("family");
        m.compile().expect("compile")
    }

    fn outcome(status: Status, x: f64, eval_error: Option<EvalError>) -> RawOutcome {
        RawOutcome {
            status,
            native_status: "test".into(),
            x: vec![x],
            multipliers: None,
            iterations: None,
            eval_error,
        }
    }

    // Issue 25, item 12: the solve's time limit covers the recheck's multiplier estimate.
    #[test]
    fn the_time_limit_covers_the_multiplier_estimate() {
        let p = tiny();
        let within = SolveClock::start(&p).with_limit(300.0);
        assert_eq!(
            finish(
                "test",
                &p,
                within,
                outcome(Status::Optimal, 0.5, None),
                1e-6
            )
            .status,
            Status::Optimal
        );
        let spent = SolveClock::start(&p).with_limit(1e-9);
        std::thread::sleep(Duration::from_millis(2));
        assert_eq!(
            finish("test", &p, spent, outcome(Status::Optimal, 0.5, None), 1e-6).status,
            Status::MaxTime
        );
    }

    #[test]
    fn success_at_an_infeasible_point_is_not_success() {
        let p = tiny();
        let run = |raw| finish("test", &p, SolveClock::start(&p), raw, 1e-6).status;
        // At the optimum x = 0.5 the model's estimated multipliers verify the success.
        assert_eq!(run(outcome(Status::Optimal, 0.5, None)), Status::Optimal);
        // A feasible point that is not stationary: not a verified optimum.
        match run(outcome(Status::Optimal, 0.7, None)) {
            Status::NotVerified {
                kkt_residual,
                tolerance,
                worst_variable,
            } => {
                assert!((kkt_residual - 1.0).abs() < 1e-12, "{kkt_residual}");
                assert_eq!(tolerance, VERIFY_KKT_TOL);
                assert_eq!(worst_variable, "x[0]");
            }
            other => panic!("{other}"),
        }
        assert_eq!(
            run(outcome(Status::Acceptable, 0.2, None)),
            Status::ReportedSuccessButInfeasible {
                worst_family: "row".into(),
                violation: 0.3
            }
        );
        match run(outcome(Status::Optimal, 1.5, None)) {
            Status::ReportedSuccessButInfeasible { worst_family, .. } => {
                assert_eq!(worst_family, BOUNDS)
            }
            other => panic!("{other}"),
        }
        // A failure stays a failure, whatever the point.
        assert_eq!(
            run(outcome(Status::MaxIterations, 0.2, None)),
            Status::MaxIterations
        );
    }

    #[test]
    fn an_evaluation_error_explains_a_failure_but_not_a_success() {
        let p = tiny();
        let err = EvalError::Panicked {
            family: "row".into(),
            label: "row".into(),
            message: "boom".into(),
        };
        let r = finish(
            "test",
            &p,
            SolveClock::start(&p),
            outcome(Status::Stopped, 0.7, Some(err.clone())),
            1e-6,
        );
        assert_eq!(
            r.status,
            Status::EvaluationError {
                family: "row".into(),
                error: err.clone()
            }
        );
        let r = finish(
            "test",
            &p,
            SolveClock::start(&p),
            outcome(Status::Optimal, 0.5, Some(err)),
            1e-6,
        );
        assert_eq!(r.status, Status::Optimal);
        assert!(r.report.is_some());
    }
}
