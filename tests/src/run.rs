//! Running the catalogue on the backends with the suite's settings, and the suite's criteria.

use backends::{Clarabel, ClarabelSettings, Solver, Sqp, SqpSettings};
use backends::{
    Hessian, Ipopt, IpoptSettings, Nlopt, NloptSettings, NoObserver, SolverError, Start, Status,
};
use nlp_core::{CheckOptions, ModelError, Problem};

use crate::hs::HsProblem;

/// The bound on the relative objective error: `|f - f*| <= F_TOL * max(1, |f*|)`.
pub const F_TOL: f64 = 1e-6;
/// The bound on the model's recomputed violation (constraints and bounds).
pub const FEAS_TOL: f64 = 1e-6;
/// The backends the suite runs, in the order of [`backends::all_solvers`].
pub const SOLVERS: [&str; 5] = ["ipopt", "ipopt-lbfgs", "slsqp", "clarabel", "sqp"];

/// `|f - f*| / max(1, |f*|)`.
pub fn f_error(f: f64, f_star: f64) -> f64 {
    (f - f_star).abs() / f_star.abs().max(1.0)
}

/// The backend `name` with the suite's settings: tolerances tighter than the defaults, so that
/// the solvers that can meet [`F_TOL`] do (Ipopt `tol` 1e-10; SLSQP `ftol_rel` 1e-14,
/// `xtol_rel` 1e-10; Clarabel gap and feasibility tolerances 1e-10; SQP `tol` 1e-10). `None` for a
/// name outside
/// [`SOLVERS`].
pub fn suite_solver(name: &str) -> Option<Box<dyn Solver>> {
    let ipopt = |hessian| IpoptSettings {
        tol: 1e-10,
        hessian,
        ..IpoptSettings::default()
    };
    Some(match name {
        "ipopt" => Box::new(Ipopt::new(ipopt(Hessian::Exact))),
        "ipopt-lbfgs" => Box::new(Ipopt::new(ipopt(Hessian::LimitedMemory))),
        "slsqp" => Box::new(Nlopt::with_settings(NloptSettings {
            ftol_rel: 1e-14,
            xtol_rel: 1e-10,
            ..NloptSettings::default()
        })),
        "clarabel" => Box::new(Clarabel::new(ClarabelSettings {
            tol_gap_abs: 1e-10,
            tol_gap_rel: 1e-10,
            tol_feas: 1e-10,
            ..ClarabelSettings::default()
        })),
        "sqp" => Box::new(Sqp::new(SqpSettings {
            tol: 1e-10,
            ..SqpSettings::default()
        })),
        _ => return None,
    })
}

/// How one solve of one catalogue problem ended, measured against the published optimum.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The solver's name.
    pub solver: String,
    /// The status after the model's recheck.
    pub status: Status,
    /// The solver's own status.
    pub native_status: String,
    /// The model's objective at the returned point.
    pub f: f64,
    /// [`f_error`] against the published optimum.
    pub f_error: f64,
    /// The model's largest violation at the returned point.
    pub violation: f64,
    /// Iterations, where counted.
    pub iterations: Option<usize>,
    /// Objective evaluations.
    pub f_evals: u64,
    /// The returned point.
    pub x: Vec<f64>,
    /// The model's KKT residual at `x` (with the solver's multipliers, or those the model
    /// estimates for a success without them), where there is one.
    pub kkt: Option<f64>,
}

impl Outcome {
    /// Success status, objective within [`F_TOL`] and violation within [`FEAS_TOL`].
    pub fn passes(&self) -> bool {
        self.status.is_success() && self.f_error <= F_TOL && self.violation <= FEAS_TOL
    }
}

impl std::fmt::Display for Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: status {} ({}), f = {:.12e}, |f - f*| / max(1, |f*|) = {:.2e}, violation {:.2e}, \
             iterations {}, f evaluations {}",
            self.solver,
            self.status,
            self.native_status,
            self.f,
            self.f_error,
            self.violation,
            self.iterations.map_or("-".to_string(), |i| i.to_string()),
            self.f_evals,
        )
    }
}

/// Compiles `hs` and solves it with `solver` from the book's start point.
pub fn solve(hs: HsProblem, solver: &dyn Solver) -> Result<Outcome, RunError> {
    let f_star = hs.published_optimum_f;
    let p = hs.model.compile()?;
    let r = solver.solve(&p, &Start::of(&p), &mut NoObserver)?;
    let kkt = r.kkt_residual();
    Ok(Outcome {
        solver: r.solver.clone(),
        f: r.objective(),
        f_error: f_error(r.objective(), f_star),
        violation: r.max_violation(),
        status: r.status,
        native_status: r.native_status,
        iterations: r.iterations,
        f_evals: r.evals.f.calls,
        kkt,
        x: r.x,
    })
}

/// Why a catalogue problem could not be run.
#[derive(Debug)]
pub enum RunError {
    /// The model did not compile.
    Model(ModelError),
    /// The solve could not run.
    Solver(SolverError),
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunError::Model(e) => write!(f, "model: {e}"),
            RunError::Solver(e) => write!(f, "solver: {e}"),
        }
    }
}

impl std::error::Error for RunError {}

impl From<ModelError> for RunError {
    fn from(e: ModelError) -> Self {
        RunError::Model(e)
    }
}

impl From<SolverError> for RunError {
    fn from(e: SolverError) -> Self {
        RunError::Solver(e)
    }
}

/// A point near `x`: every entry moved by up to 5 % of `max(1, |x_i|)`, pseudo-randomly from
/// `seed` (xorshift; deterministic), then clipped to the bounds of `p`.
pub fn nearby_point(p: &Problem, x: &[f64], seed: u64) -> Vec<f64> {
    let mut s = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    x.iter()
        .enumerate()
        .map(|(j, &v)| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let u = (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
            (v + 0.05 * u * v.abs().max(1.0)).clamp(p.x_lower()[j], p.x_upper()[j])
        })
        .collect()
}

/// The derivative check of every family and term at `x`: `Err` with the failing entries.
pub fn check_derivatives(p: &Problem, x: &[f64]) -> Result<(), String> {
    let checks = p
        .check_derivatives(x, &CheckOptions::default())
        .map_err(|e| e.to_string())?;
    let bad: Vec<String> = checks
        .iter()
        .filter(|c| !c.passed)
        .map(|c| format!("{c:?}"))
        .collect();
    if bad.is_empty() {
        Ok(())
    } else {
        Err(bad.join("\n"))
    }
}
