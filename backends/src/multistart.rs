//! Several starts of one solver on one problem, keeping the best verified local optimum
//! (issue 10): problems with several local optima, whose solver path to one of them is
//! chaotic, are solved from the caller's start and from perturbed copies of it, on as many
//! threads as asked.
//!
//! - Start 0 is the caller's. Start `k >= 1` adds `spread * u` to it, `u` uniform in
//!   `[-1, 1]^n` from a fixed pseudo-random stream of `(seed, k)`, clamped into the bounds: the
//!   same starts on every run and machine.
//! - A result is *verified* when its status is a success after the model's recheck and the
//!   model's KKT residual with its multipliers is at most [`MultiStartOptions::kkt_tol`].
//!   The best verified result (least objective; the lowest start on ties) is returned.
//! - Start 0 runs first. When it is verified at the problem's known lower bound
//!   ([`MultiStartOptions::lower_bound`], e.g. 0 for a sum of squares), nothing can be better
//!   and no other start runs: a bounce problem that needs no bounce costs one solve.
//! - Without any verified result, start 0's result is returned as it is.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use nlp_core::Problem;

use crate::{NoObserver, SolveResult, Solver, SolverError, Start};

/// Settings of [`solve_multistart`].
#[derive(Clone, Debug, PartialEq)]
pub struct MultiStartOptions {
    /// Starts in all, the caller's included (at least 1).
    pub starts: usize,
    /// Half-width of the perturbation of each variable (the variables' units).
    pub spread: f64,
    /// Seed of the perturbations.
    pub seed: u64,
    /// Threads to solve on (at least 1).
    pub threads: usize,
    /// A known lower bound of the objective: a verified start 0 at it (within `1e-12 max(1,
    /// |bound|)`) ends the search.
    pub lower_bound: Option<f64>,
    /// The bound on the model's KKT residual for a result to count as a local optimum.
    pub kkt_tol: f64,
}

impl Default for MultiStartOptions {
    /// One start on one thread, no lower bound, KKT residual 1e-6.
    fn default() -> Self {
        MultiStartOptions {
            starts: 1,
            spread: 0.3,
            seed: 1,
            threads: 1,
            lower_bound: None,
            kkt_tol: 1e-6,
        }
    }
}

/// One start's outcome.
#[derive(Clone, Debug, PartialEq)]
pub struct StartOutcome {
    /// The start's number (0: the caller's).
    pub index: usize,
    /// The status after the recheck.
    pub status: String,
    /// The model's objective at the answer.
    pub objective: f64,
    /// Whether it counts as a verified local optimum.
    pub verified: bool,
    /// Iterations, where counted.
    pub iterations: Option<usize>,
    /// Wall-clock time of its solve.
    pub time: Duration,
}

/// What [`solve_multistart`] returns.
#[derive(Clone, Debug)]
pub struct MultiStartSolve {
    /// The chosen answer. Its `time_total` is the wall-clock time of the whole search, its
    /// `evals` every evaluation made by every start (so `time_in_evaluations` can exceed
    /// `time_total` on several threads), its iterations those of the chosen start.
    pub result: SolveResult,
    /// Every start that ran, in order of its number.
    pub starts: Vec<StartOutcome>,
    /// The number of the chosen start.
    pub chosen: usize,
    /// Whether the search ended at start 0 on the lower bound.
    pub at_lower_bound: bool,
}

/// The starting point number `k` (see the module documentation).
pub fn perturbed_start(p: &Problem, x: &[f64], k: usize, spread: f64, seed: u64) -> Vec<f64> {
    if k == 0 {
        return x.to_vec();
    }
    // SplitMix64 over (seed, k).
    let mut s = seed ^ (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    let mut next = || {
        s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = s;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    x.iter()
        .enumerate()
        .map(|(j, &v)| (v + spread * next()).clamp(p.x_lower()[j], p.x_upper()[j]))
        .collect()
}

fn verified(r: &SolveResult, kkt_tol: f64) -> bool {
    r.status.is_success() && r.kkt_residual().is_some_and(|k| k <= kkt_tol)
}

fn outcome(index: usize, r: &SolveResult, kkt_tol: f64) -> StartOutcome {
    StartOutcome {
        index,
        status: r.status.to_string(),
        objective: r.objective(),
        verified: verified(r, kkt_tol),
        iterations: r.iterations,
        time: r.time_total,
    }
}

/// Solves `p` from several starts (see the module documentation). Errors are those of a
/// solve that cannot run (checked on start 0) and invalid options.
pub fn solve_multistart(
    solver: &dyn Solver,
    p: &Problem,
    start: &Start,
    opts: &MultiStartOptions,
) -> Result<MultiStartSolve, SolverError> {
    if opts.starts == 0 || opts.threads == 0 || !(opts.spread >= 0.0 && opts.spread.is_finite()) {
        return Err(SolverError::Settings(crate::SettingsError {
            name: "multistart",
            value: format!(
                "starts {}, threads {}, spread {}",
                opts.starts, opts.threads, opts.spread
            ),
            requirement: "starts and threads at least 1, spread finite and non-negative",
        }));
    }
    let started = Instant::now();
    let stats0 = p.eval_stats();
    let first = solver.solve(p, start, &mut NoObserver)?;
    let mut results: Vec<Option<SolveResult>> = vec![None; opts.starts];
    let at_bound = verified(&first, opts.kkt_tol)
        && opts
            .lower_bound
            .is_some_and(|b| first.objective() <= b + 1e-12 * b.abs().max(1.0));
    results[0] = Some(first);
    if !at_bound && opts.starts > 1 {
        let next = AtomicUsize::new(1);
        let slots = Mutex::new(&mut results);
        let work = || loop {
            let k = next.fetch_add(1, Ordering::Relaxed);
            if k >= opts.starts {
                break;
            }
            let x = perturbed_start(p, &start.x, k, opts.spread, opts.seed);
            // A start that cannot run (it passed for start 0) leaves its slot empty.
            if let Ok(r) = solver.solve(p, &Start::point(x), &mut NoObserver) {
                if let Ok(mut s) = slots.lock() {
                    s[k] = Some(r);
                }
            }
        };
        std::thread::scope(|sc| {
            for _ in 1..opts.threads.min(opts.starts - 1) {
                sc.spawn(work);
            }
            work();
        });
    }
    let starts: Vec<StartOutcome> = results
        .iter()
        .enumerate()
        .filter_map(|(k, r)| r.as_ref().map(|r| outcome(k, r, opts.kkt_tol)))
        .collect();
    let chosen = starts
        .iter()
        .filter(|s| s.verified)
        .min_by(|a, b| {
            a.objective
                .total_cmp(&b.objective)
                .then(a.index.cmp(&b.index))
        })
        .map_or(0, |s| s.index);
    let mut result = results[chosen].take().expect("the chosen start ran");
    result.time_total = started.elapsed();
    result.evals = p.eval_stats().since(&stats0);
    result.time_in_evaluations = Duration::from_secs_f64(result.evals.seconds());
    result.time_in_solver = result.time_total.saturating_sub(result.time_in_evaluations);
    Ok(MultiStartSolve {
        result,
        starts,
        chosen,
        at_lower_bound: at_bound,
    })
}
