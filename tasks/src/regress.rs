//! Regression records of optima: a golden file holds, per problem of a scenario, its size, status
//! and optimum, with the tolerances it is compared under.

use crate::plan::Plan;
use serde::{Deserialize, Serialize};
use std::fmt;

/// Schema name of golden files.
pub const GOLDEN_SCHEMA: &str = "bimanual-golden/1";

/// The tolerances of a comparison: an optimum has moved when
/// `|f - f_golden| > max(objective_abs, objective_rel * |f_golden|)`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance on an optimum.
    pub objective_rel: f64,
    /// Absolute floor (for optima at or near zero).
    pub objective_abs: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        // Issue 6: no optimum may move by more than 1e-6 relative; 1e-9 absolute for the zero
        // optima of bounce problems that need no bounce.
        Self {
            objective_rel: 1e-6,
            objective_abs: 1e-9,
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
                })
                .collect(),
        }
    }
}

/// What moved between a golden record and a new plan.
#[derive(Clone, Debug, PartialEq)]
pub struct Regression {
    /// Per problem: name, golden objective, new objective, relative change, within tolerance.
    pub rows: Vec<(String, f64, f64, f64, bool)>,
    /// Every difference that is a regression, in words.
    pub failures: Vec<String>,
}

impl Regression {
    /// Whether nothing moved beyond the tolerances.
    pub fn passed(&self) -> bool {
        self.failures.is_empty()
    }
}

impl fmt::Display for Regression {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{:<8} {:>16} {:>16} {:>10}  ok",
            "problem", "golden", "now", "rel.change"
        )?;
        for (name, g, n, rel, ok) in &self.rows {
            writeln!(
                f,
                "{name:<8} {g:>16.10} {n:>16.10} {rel:>10.2e}  {}",
                if *ok { "yes" } else { "NO" }
            )?;
        }
        for fail in &self.failures {
            writeln!(f, "regression: {fail}")?;
        }
        Ok(())
    }
}

/// Compares a new plan with a golden record.
pub fn compare(golden: &Golden, plan: &Plan) -> Regression {
    let now = Golden::of(plan, golden.tolerances.clone());
    let tol = &golden.tolerances;
    let mut rows = Vec::new();
    let mut failures = Vec::new();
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
        let diff = (p.objective - g.objective).abs();
        let ok = diff <= tol.objective_abs.max(tol.objective_rel * g.objective.abs());
        let rel = diff / g.objective.abs().max(f64::MIN_POSITIVE);
        rows.push((g.name.clone(), g.objective, p.objective, rel, ok));
        if !ok {
            failures.push(format!(
                "{}: objective {} -> {} (change {:.3e}, tolerance {:.1e} relative, {:.1e} absolute)",
                g.name, g.objective, p.objective, diff, tol.objective_rel, tol.objective_abs
            ));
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
    }
    for p in &now.problems {
        if !golden.problems.iter().any(|g| g.name == p.name) {
            failures.push(format!("{}: new problem, not in the record", p.name));
        }
    }
    Regression { rows, failures }
}
