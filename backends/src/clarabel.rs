//! Clarabel, the convex backend: an interior-point solver for conic programs, in pure Rust.
//!
//! It takes problems whose objective is at most quadratic and whose constraint families are all
//! linear (by the classes declared in the model); anything else is refused by
//! [`Solver::supports`] with an explanation naming the term or family. The data are built from
//! the model's exact derivatives at the start point `x0`, which is exact for such problems:
//!
//! - `P` = the Hessian of the objective (upper triangle), `q = grad f(x0) - P x0`;
//! - each row `g(x) = a x + c` with `a` the Jacobian row and `c = g(x0) - a x0`; an equality
//!   row becomes a zero-cone row `a x = value - c`, each finite side of the other rows a
//!   non-negative-cone row (`a x + s = upper - c`, `-a x + s = c - lower`);
//! - variable bounds become rows too (`x_j + s = upper`, `-x_j + s = -lower`, or a zero-cone
//!   row for `lower == upper`).
//!
//! Convexity (a positive semidefinite `P`) is the model's responsibility: Clarabel reports
//! trouble on a non-convex objective rather than a wrong answer.
//!
//! Multipliers are recovered in Ipopt's convention from Clarabel's duals `z` (its KKT system is
//! `P x + q + A' z = 0`) when Clarabel solved the problem: a row's multiplier is `z` of its
//! upper side minus `z` of its lower side (or `z` of its equality), a variable's bound
//! multipliers are the `z` of its bound rows. The [`crate::Observer`] is fed from Clarabel's
//! termination callback (the solver runs on a scoped helper thread while the observer runs on
//! the calling one).

use nlp_core::{Class, Problem};

use crate::solver::{check_positive, SettingsError};
use crate::{Availability, Observer, SolveResult, Solver, SolverError, Start, Unsupported};

#[cfg(feature = "clarabel")]
mod conic;

/// Clarabel's settings: the few that matter here; the rest are Clarabel's defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct ClarabelSettings {
    /// Iteration limit (default 200).
    pub max_iter: u32,
    /// Time limit in seconds (default none).
    pub time_limit: Option<f64>,
    /// Absolute and relative duality-gap tolerances (defaults 1e-8).
    pub tol_gap_abs: f64,
    /// Relative duality-gap tolerance.
    pub tol_gap_rel: f64,
    /// Feasibility tolerance of Clarabel itself (default 1e-8).
    pub tol_feas: f64,
    /// Print Clarabel's log (default false).
    pub verbose: bool,
    /// The model-side tolerance above which a reported success becomes
    /// [`crate::Status::ReportedSuccessButInfeasible`] (default 1e-6).
    pub feasibility_tol: f64,
}

impl Default for ClarabelSettings {
    fn default() -> Self {
        ClarabelSettings {
            max_iter: 200,
            time_limit: None,
            tol_gap_abs: 1e-8,
            tol_gap_rel: 1e-8,
            tol_feas: 1e-8,
            verbose: false,
            feasibility_tol: 1e-6,
        }
    }
}

impl ClarabelSettings {
    /// Checks every setting.
    pub fn validate(&self) -> Result<(), SettingsError> {
        check_positive("tol_gap_abs", self.tol_gap_abs)?;
        check_positive("tol_gap_rel", self.tol_gap_rel)?;
        check_positive("tol_feas", self.tol_feas)?;
        check_positive("feasibility_tol", self.feasibility_tol)?;
        if let Some(t) = self.time_limit {
            check_positive("time_limit", t)?;
        }
        if self.max_iter == 0 {
            return Err(SettingsError {
                name: "max_iter",
                value: "0".into(),
                requirement: "must be positive",
            });
        }
        Ok(())
    }
}

/// The Clarabel solver with its settings. Exists in every build; without the `clarabel`
/// feature it reports so in [`Solver::available`] and refuses to solve.
#[derive(Clone, Debug, Default)]
pub struct Clarabel {
    settings: ClarabelSettings,
}

impl Clarabel {
    /// Clarabel with the given settings (checked at solve time).
    pub fn new(settings: ClarabelSettings) -> Self {
        Clarabel { settings }
    }

    /// The settings.
    pub fn settings(&self) -> &ClarabelSettings {
        &self.settings
    }
}

/// Checks that a quadratic objective is convex: its (constant) Hessian, taken at the start,
/// must be positive semidefinite. The test is a Cholesky factorisation of `P + delta I` with
/// `delta = 1e-10 max(1, max |P_jj|)`; the message names the variable at which it breaks down.
/// Dense, so `O(n^3)`: fine for the problems Clarabel is given here (a few hundred variables).
fn convex_objective(p: &Problem) -> Result<(), String> {
    let n = p.n();
    let (hr, hc) = p.hessian_structure();
    let mut hv = vec![0.0; hr.len()];
    p.hessian_values(p.start(), 1.0, &vec![0.0; p.m()], &mut hv)
        .map_err(|e| format!("the objective's Hessian cannot be evaluated at the start: {e}"))?;
    let mut a = vec![0.0; n * n];
    for ((&r, &c), &v) in hr.iter().zip(hc).zip(&hv) {
        a[r * n + c] += v;
        if r != c {
            a[c * n + r] += v;
        }
    }
    let scale = (0..n).map(|j| a[j * n + j].abs()).fold(1.0f64, f64::max);
    let delta = 1e-10 * scale;
    for j in 0..n {
        a[j * n + j] += delta;
    }
    // Cholesky, lower triangle in place.
    for j in 0..n {
        let d = a[j * n + j] - (0..j).map(|k| a[j * n + k] * a[j * n + k]).sum::<f64>();
        if d.is_nan() || d <= 0.0 {
            return Err(format!(
                "the objective is not convex: its Hessian is not positive semidefinite \
                 (the Cholesky factorisation breaks down at {} with pivot {d:.3e}); Clarabel \
                 takes convex quadratic objectives",
                p.var_label(j)
            ));
        }
        let l = d.sqrt();
        a[j * n + j] = l;
        for i in j + 1..n {
            let s = a[i * n + j] - (0..j).map(|k| a[i * n + k] * a[j * n + k]).sum::<f64>();
            a[i * n + j] = s / l;
        }
    }
    Ok(())
}

impl Solver for Clarabel {
    fn feasibility_tol(&self) -> f64 {
        self.settings.feasibility_tol
    }

    fn name(&self) -> &str {
        "clarabel"
    }

    fn available(&self) -> Availability {
        Availability::of(cfg!(feature = "clarabel"), true, "clarabel", "")
    }

    fn supports(&self, p: &Problem) -> Result<(), Unsupported> {
        let refuse = |reason: String| {
            Err(Unsupported {
                solver: "Clarabel".into(),
                reason,
            })
        };
        if p.objective_class() > Class::Quadratic {
            return refuse(format!(
                "the objective is {} (Clarabel takes at most quadratic objectives)",
                p.objective_class()
            ));
        }
        if let Some(fam) = p.families().iter().find(|f| f.class != Class::Linear) {
            return refuse(format!(
                "family `{}` is {} (Clarabel takes only linear constraints)",
                fam.name, fam.class
            ));
        }
        if p.objective_class() == Class::Quadratic {
            if let Err(why) = convex_objective(p) {
                return refuse(why);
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
        #[cfg(feature = "clarabel")]
        {
            conic::solve(&self.settings, p, start, obs)
        }
        #[cfg(not(feature = "clarabel"))]
        {
            let _ = obs;
            unreachable!("precheck refuses an unavailable backend")
        }
    }
}
