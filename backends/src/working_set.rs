//! Active-set solves of problems with many inequality rows of which few are active: solve with
//! a working set of rows, check every row at the answer, add the violated and nearly active
//! ones, and solve again until the answer satisfies the whole problem (issue 6).
//!
//! The answer is then a KKT point of the whole problem: the rows left out are satisfied, and
//! their multipliers are zero. The final [`SolveResult`] is the model's recheck of the whole
//! problem at that point, with the working set's multipliers spread over the whole row vector
//! (zeros elsewhere), so its violations and KKT residual are those of the whole problem.
//!
//! Which rows are "near" is decided without units: row `i` is near at `x` when its first-order
//! model can reach its bound within a step of length `radius` (in the variables' units,
//! Euclidean norm): `g_i + radius |grad g_i| >= upper_i` or `g_i - radius |grad g_i| <= lower_i`.
//! Equality rows are always in the working set.

use std::time::{Duration, Instant};

use nlp_core::{EvalStats, Multipliers, Problem};

use crate::result::{recheck, RawOutcome};
use crate::{Observer, SolveResult, Solver, SolverError, Start, Status};

/// Where each re-solve starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Restart {
    /// From the previous answer (its point; multipliers are not carried).
    FromAnswer,
    /// From the caller's start every time.
    FromStart,
}

/// Settings of [`solve_working_set`].
#[derive(Clone, Debug, PartialEq)]
pub struct WorkingSetOptions {
    /// Radius of the first selection, at the start point (variables' units).
    pub radius: f64,
    /// Radius of the rows added at each answer.
    pub add_radius: f64,
    /// At most this many solves.
    pub max_rounds: usize,
    /// Where each re-solve starts.
    pub restart: Restart,
}

impl Default for WorkingSetOptions {
    /// Radius 0.5 at the start and 0.05 at each answer (chosen on the toy-vehicle task, where
    /// the variables are joint angles in radians: see BENCHMARKS.md), at most 12 solves, each
    /// re-solve from the previous answer.
    fn default() -> Self {
        WorkingSetOptions {
            radius: 0.5,
            add_radius: 0.05,
            max_rounds: 12,
            restart: Restart::FromAnswer,
        }
    }
}

/// One solve of a working set.
#[derive(Clone, Debug, PartialEq)]
pub struct Round {
    /// Rows in the working set.
    pub rows: usize,
    /// The solver's status on the working set.
    pub status: String,
    /// Its iterations, where counted.
    pub iterations: Option<usize>,
    /// Wall-clock time of the solve.
    pub time: Duration,
    /// Rows of the whole problem violated at its answer (beyond the feasibility tolerance).
    pub violated: usize,
    /// Rows added to the working set after it.
    pub added: usize,
}

/// What [`solve_working_set`] returns.
#[derive(Clone, Debug)]
pub struct WorkingSetSolve {
    /// The answer, checked against the whole problem; its times, iterations and evaluations
    /// add up every round and the driver's own evaluations of the whole problem.
    pub result: SolveResult,
    /// The rounds, in order.
    pub rounds: Vec<Round>,
    /// The rows (of the whole problem) of the last working set.
    pub working_set: Vec<usize>,
}

/// The rows of `p` near at `x` (see the module documentation), with the rows' values.
fn near_rows(p: &Problem, x: &[f64], radius: f64) -> Result<(Vec<usize>, Vec<f64>), SolverError> {
    let m = p.m();
    let (rows, _) = p.jacobian_structure();
    let mut g = vec![0.0; m];
    let mut vals = vec![0.0; rows.len()];
    p.constraints_and_jacobian(x, &mut g, &mut vals)
        .map_err(|e| SolverError::Native {
            solver: "working set".into(),
            message: format!("the whole problem cannot be evaluated at the point: {e}"),
        })?;
    let mut norm2 = vec![0.0; m];
    for (&r, v) in rows.iter().zip(&vals) {
        norm2[r] += v * v;
    }
    let (lo, hi) = (p.g_lower(), p.g_upper());
    let near = (0..m)
        .filter(|&i| {
            let reach = radius * norm2[i].sqrt();
            lo[i] == hi[i] || g[i] + reach >= hi[i] || g[i] - reach <= lo[i]
        })
        .collect();
    Ok((near, g))
}

/// Solves `p` by working sets (see the module documentation). A working set whose solve fails
/// is given up for one solve of the whole problem from `start` (the last round then has all
/// `p.m()` rows). Errors are those of the inner solves, and an evaluation of the whole problem
/// that fails at the start.
pub fn solve_working_set(
    solver: &dyn Solver,
    p: &Problem,
    start: &Start,
    obs: &mut dyn Observer,
    opts: &WorkingSetOptions,
) -> Result<WorkingSetSolve, SolverError> {
    let started = Instant::now();
    let stats0 = p.eval_stats();
    if start.x.len() != p.n() {
        return Err(SolverError::BadStart {
            what: "x",
            expected: p.n(),
            got: start.x.len(),
        });
    }
    let tol = solver.feasibility_tol();
    let (mut set, _) = near_rows(p, &start.x, opts.radius)?;
    let mut rounds = Vec::new();
    let mut inner_evals = EvalStats::default();
    let mut iterations: Option<usize> = None;
    let mut from = start.x.clone();
    let (last, used) = loop {
        let sub = p.restrict(&set).map_err(|e| SolverError::Native {
            solver: "working set".into(),
            message: e.to_string(),
        })?;
        let r = solver.solve(&sub, &Start::point(from.clone()), obs)?;
        inner_evals = inner_evals.plus(&r.evals);
        iterations = add_iterations(iterations, r.iterations);
        if !r.status.is_success() && set.len() < p.m() {
            // The working set's solve failed (a nonconvex problem can fail on a relaxation
            // where it succeeds in full): solve the whole problem from the caller's start.
            // Its evaluations are counted by `stats0`.
            rounds.push(round(&r, set.len(), 0, 0));
            let r = solver.solve(p, start, obs)?;
            iterations = add_iterations(iterations, r.iterations);
            rounds.push(round(&r, p.m(), 0, 0));
            break (r, (0..p.m()).collect());
        }
        let (near, g) = near_rows(p, &r.x, opts.add_radius)?;
        let (lo, hi) = (p.g_lower(), p.g_upper());
        let violated: Vec<usize> = (0..p.m())
            .filter(|&i| !(g[i] <= hi[i] + tol && g[i] >= lo[i] - tol))
            .collect();
        let before = set.len();
        let mut grown = set.clone();
        grown.extend(violated.iter().copied().chain(near));
        grown.sort_unstable();
        grown.dedup();
        let added = grown.len() - before;
        rounds.push(round(&r, before, violated.len(), added));
        let done = violated.is_empty() || !r.status.is_success() || added == 0;
        if done || rounds.len() >= opts.max_rounds {
            break (r, set);
        }
        set = grown;
        from = match opts.restart {
            Restart::FromAnswer => r.x,
            Restart::FromStart => start.x.clone(),
        };
    };
    Ok(finish(
        p,
        &used,
        last,
        rounds,
        started,
        (stats0, inner_evals),
        iterations,
        tol,
    ))
}

/// Iterations of two solves together, where either counts them.
fn add_iterations(a: Option<usize>, b: Option<usize>) -> Option<usize> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a + b),
        (a, b) => a.or(b),
    }
}

/// The record of one solve of `rows` rows.
fn round(r: &SolveResult, rows: usize, violated: usize, added: usize) -> Round {
    Round {
        rows,
        status: r.status.to_string(),
        iterations: r.iterations,
        time: r.time_total,
        violated,
        added,
    }
}

/// The last round's answer rechecked against the whole problem.
fn finish(
    p: &Problem,
    set: &[usize],
    last: SolveResult,
    rounds: Vec<Round>,
    started: Instant,
    (stats0, inner): (EvalStats, EvalStats),
    iterations: Option<usize>,
    tol: f64,
) -> WorkingSetSolve {
    let multipliers = last.multipliers.as_ref().map(|mu| {
        let mut rows = vec![0.0; p.m()];
        for (j, &r) in set.iter().enumerate() {
            rows[r] = mu.rows.get(j).copied().unwrap_or(0.0);
        }
        Multipliers {
            rows,
            lower: mu.lower.clone(),
            upper: mu.upper.clone(),
        }
    });
    let raw = RawOutcome {
        status: last.status.clone(),
        native_status: last.native_status.clone(),
        x: last.x.clone(),
        multipliers,
        iterations,
        eval_error: match &last.status {
            Status::EvaluationError { error, .. } => Some(error.clone()),
            _ => None,
        },
    };
    let (status, report) = recheck(p, &raw, tol, None);
    let time_total = started.elapsed();
    // The whole problem's evaluations since the start, and the working sets' own.
    let evals = p.eval_stats().since(&stats0).plus(&inner);
    let time_in_evaluations = Duration::from_secs_f64(evals.seconds()).min(time_total);
    WorkingSetSolve {
        result: SolveResult {
            solver: last.solver,
            status,
            native_status: last.native_status,
            x: raw.x,
            report,
            multipliers: raw.multipliers,
            iterations,
            evals,
            time_total,
            time_in_evaluations,
            time_in_solver: time_total.saturating_sub(time_in_evaluations),
        },
        rounds,
        working_set: set.to_vec(),
    }
}
