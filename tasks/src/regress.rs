//! Regression records of optima: a golden file holds, per problem of a scenario, its size, status
//! and optimum, with the tolerances it is compared under.

use crate::plan::Plan;
use serde::{Deserialize, Serialize};
use std::fmt;

/// Schema name of golden files.
pub const GOLDEN_SCHEMA: &str = "bimanual-golden/1";

/// The tolerances of a comparison (issue 10's rule). A problem regresses when its answer
/// - is worse than the record: `f > f_golden + max(objective_abs, objective_rel |f_golden|)`;
/// - is not feasible: the model's largest violation above `feasibility`;
/// - is not a verified local optimum: the model's KKT residual of the whole problem above `kkt`
///   (or unknown, for a solver without multipliers);
/// - or changed status or size.
///
/// An objective better than the record by more than the tolerance is an improvement, to be
/// recorded with `--update`; it is not a regression.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance on an optimum.
    pub objective_rel: f64,
    /// Absolute floor (for optima at or near zero).
    pub objective_abs: f64,
    /// The largest violation an answer may have.
    #[serde(default = "default_feasibility")]
    pub feasibility: f64,
    /// The largest KKT residual of a local optimum.
    #[serde(default = "default_kkt")]
    pub kkt: f64,
}

fn default_feasibility() -> f64 {
    1e-6
}

fn default_kkt() -> f64 {
    1e-6
}

impl Default for Tolerances {
    fn default() -> Self {
        // Issue 10: no worse than 1e-6 relative (1e-9 absolute, for the zero optima of bounce
        // problems that need no bounce), feasible to 1e-6, KKT residual at most 1e-6.
        Self {
            objective_rel: 1e-6,
            objective_abs: 1e-9,
            feasibility: default_feasibility(),
            kkt: default_kkt(),
        }
    }
}

/// One problem's record.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct GoldenProblem {
    /// Problem name (`P1a`, ...).
    pub name: String,
    /// Variables.
    pub n: usize,
    /// Rows.
    pub m: usize,
    /// Status after the model's recheck.
    pub status: String,
    /// The optimum.
    pub objective: f64,
    /// The model's largest violation at the recorded answer.
    #[serde(default)]
    pub max_violation: f64,
    /// The model's KKT residual at the recorded answer, where known.
    #[serde(default)]
    pub kkt_residual: Option<f64>,
}

/// A golden file.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Golden {
    /// Always [`GOLDEN_SCHEMA`].
    pub schema: String,
    /// The scenario's name.
    pub scenario: String,
    /// The solver the record was made with.
    pub solver: String,
    /// Tolerances.
    pub tolerances: Tolerances,
    /// Every problem, in solve order.
    pub problems: Vec<GoldenProblem>,
}

impl Golden {
    /// The record of a plan, with the given tolerances.
    pub fn of(plan: &Plan, tolerances: Tolerances) -> Self {
        Self {
            schema: GOLDEN_SCHEMA.into(),
            scenario: plan.scenario.clone(),
            solver: plan.solver.clone(),
            tolerances,
            problems: plan
                .movements
                .iter()
                .flat_map(|m| &m.problems)
                .map(|p| GoldenProblem {
                    name: p.name.clone(),
                    n: p.n,
                    m: p.m,
                    status: p.status.clone(),
                    objective: p.objective,
                    max_violation: p.max_violation,
                    kkt_residual: p.kkt_residual,
                })
                .collect(),
        }
    }
}

/// How one problem compares with its record.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// Within the tolerance of the record, feasible, a verified local optimum.
    Same,
    /// Better than the record: to be recorded anew with `--update`.
    Better,
    /// A regression (see [`Tolerances`]).
    Regressed,
}

/// One problem's line of a [`Regression`].
#[derive(Clone, Debug, PartialEq)]
pub struct RegressionRow {
    /// Problem name.
    pub name: String,
    /// The recorded optimum.
    pub golden: f64,
    /// The new objective.
    pub now: f64,
    /// The new answer's largest violation.
    pub violation: f64,
    /// The new answer's KKT residual, where known.
    pub kkt: Option<f64>,
    /// The verdict.
    pub verdict: Verdict,
}

impl RegressionRow {
    /// `(now - golden) / |golden|`, or `None` for a record at zero (below the absolute
    /// tolerance), where a relative change means nothing.
    pub fn relative_change(&self, abs_tol: f64) -> Option<f64> {
        (self.golden.abs() > abs_tol).then(|| (self.now - self.golden) / self.golden.abs())
    }
}

/// What moved between a golden record and a new plan.
#[derive(Clone, Debug, PartialEq)]
pub struct Regression {
    /// Per problem of the record.
    pub rows: Vec<RegressionRow>,
    /// Every difference that is a regression, in words.
    pub failures: Vec<String>,
    /// Every better optimum, in words (to record with `--update`).
    pub improvements: Vec<String>,
    /// The absolute tolerance, for printing relative changes.
    abs_tol: f64,
}

impl Regression {
    /// Whether nothing regressed (improvements are not regressions).
    pub fn passed(&self) -> bool {
        self.failures.is_empty()
    }
}

impl fmt::Display for Regression {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{:<8} {:>16} {:>16} {:>10} {:>9} {:>9}  verdict",
            "problem", "golden", "now", "rel.change", "max_viol", "kkt"
        )?;
        for r in &self.rows {
            let rel = r
                .relative_change(self.abs_tol)
                .map_or_else(|| "-".to_string(), |v| format!("{v:.2e}"));
            let kkt = r
                .kkt
                .map_or_else(|| "-".to_string(), |v| format!("{v:.1e}"));
            writeln!(
                f,
                "{:<8} {:>16.10} {:>16.10} {rel:>10} {:>9.1e} {kkt:>9}  {}",
                r.name,
                r.golden,
                r.now,
                r.violation,
                match r.verdict {
                    Verdict::Same => "same",
                    Verdict::Better => "BETTER",
                    Verdict::Regressed => "REGRESSED",
                }
            )?;
        }
        for imp in &self.improvements {
            writeln!(f, "improvement: {imp}")?;
        }
        for fail in &self.failures {
            writeln!(f, "regression: {fail}")?;
        }
        Ok(())
    }
}

/// Compares a new plan with a golden record under the record's [`Tolerances`].
pub fn compare(golden: &Golden, plan: &Plan) -> Regression {
    let now = Golden::of(plan, golden.tolerances.clone());
    let tol = &golden.tolerances;
    let mut rows = Vec::new();
    let mut failures = Vec::new();
    let mut improvements = Vec::new();
    if golden.scenario != now.scenario {
        failures.push(format!(
            "scenario `{}` against a record of `{}`",
            now.scenario, golden.scenario
        ));
    }
    if golden.solver != now.solver {
        failures.push(format!(
            "solver `{}` against a record made with `{}`",
            now.solver, golden.solver
        ));
    }
    for g in &golden.problems {
        let Some(p) = now.problems.iter().find(|p| p.name == g.name) else {
            failures.push(format!("{}: missing from the new plan", g.name));
            continue;
        };
        let slack = tol.objective_abs.max(tol.objective_rel * g.objective.abs());
        let before = failures.len();
        if p.objective > g.objective + slack || p.objective.is_nan() {
            failures.push(format!(
                "{}: objective {} -> {} (worse by {:.3e}; tolerance {:.1e} relative, {:.1e} absolute)",
                g.name,
                g.objective,
                p.objective,
                p.objective - g.objective,
                tol.objective_rel,
                tol.objective_abs
            ));
        }
        if p.max_violation > tol.feasibility || p.max_violation.is_nan() {
            failures.push(format!(
                "{}: not feasible: largest violation {:.3e} > {:.1e}",
                g.name, p.max_violation, tol.feasibility
            ));
        }
        match p.kkt_residual {
            Some(k) if k <= tol.kkt => {}
            Some(k) => failures.push(format!(
                "{}: not a verified local optimum: KKT residual {k:.3e} > {:.1e}",
                g.name, tol.kkt
            )),
            None => failures.push(format!(
                "{}: not a verified local optimum: the solver gave no multipliers",
                g.name
            )),
        }
        if (p.n, p.m) != (g.n, g.m) {
            failures.push(format!(
                "{}: size {} x {} -> {} x {}",
                g.name, g.n, g.m, p.n, p.m
            ));
        }
        if p.status != g.status {
            failures.push(format!("{}: status {} -> {}", g.name, g.status, p.status));
        }
        let verdict = if failures.len() > before {
            Verdict::Regressed
        } else if p.objective < g.objective - slack {
            improvements.push(format!(
                "{}: objective {} -> {} (better by {:.3e}): record it with --update",
                g.name,
                g.objective,
                p.objective,
                g.objective - p.objective
            ));
            Verdict::Better
        } else {
            Verdict::Same
        };
        rows.push(RegressionRow {
            name: g.name.clone(),
            golden: g.objective,
            now: p.objective,
            violation: p.max_violation,
            kkt: p.kkt_residual,
            verdict,
        });
    }
    for p in &now.problems {
        if !golden.problems.iter().any(|g| g.name == p.name) {
            failures.push(format!("{}: new problem, not in the record", p.name));
        }
    }
    Regression {
        rows,
        failures,
        improvements,
        abs_tol: tol.objective_abs,
    }
}
