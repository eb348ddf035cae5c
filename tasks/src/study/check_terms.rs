//! `bimanual check-terms` (issue 13, item 6): the exact derivatives of every cost term and
//! every constraint family of every problem of a scenario, against central differences, at the
//! problem's start ([`nlp_core::Problem::check_derivatives`], the library's own check). An
//! entry that central differences at the default step do not confirm is looked at again at a
//! tenth of the step, then with one-sided differences: a kink at the start (the exact distance
//! to a box or a cylinder changes its formula across the borders of the regions nearest to a
//! face, an edge or a corner) is reported as such, with the differences on each side, and
//! passes only where the exact derivative agrees with one of them.
//!
//! The sequence is planned with the scenario's solver, going on from the best point found of a
//! problem it does not solve, so that every problem is built as the planner builds it (its
//! start comes from the answers before it).

use crate::plan::{ProblemOut, UnsolvedOut};
use crate::planner::{plan_with, PlanOptions, Progress};
use crate::scenario::Scenario;
use nlp_core::{CheckOptions, FamilyCheck, Problem};

/// One problem's check.
#[derive(Clone, Debug)]
pub struct ProblemCheck {
    /// The problem.
    pub problem: String,
    /// `final` or `bounce`.
    pub kind: String,
    /// Per cost term, then per family (or why the model could not be evaluated at the start).
    pub checks: Result<Vec<FamilyCheck>, String>,
}

impl ProblemCheck {
    /// Whether every term and family passed.
    pub fn passed(&self) -> bool {
        self.checks
            .as_ref()
            .is_ok_and(|c| c.iter().all(|f| f.passed))
    }

    /// The lines printed: one per term or family, the worst Jacobian and Hessian entries
    /// (automatic differentiation, central differences, relative error) and their blocks.
    pub fn lines(&self) -> Vec<String> {
        let mut out = Vec::new();
        match &self.checks {
            Err(e) => out.push(format!(
                "{}: cannot evaluate at the start: {e}",
                self.problem
            )),
            Ok(checks) => {
                for c in checks {
                    let (j, jb) = &c.jacobian;
                    let (h, hb) = &c.hessian;
                    let verdict = match (c.passed, c.one_sided) {
                        (false, _) => "FAILED".to_string(),
                        (true, 0) => "ok".to_string(),
                        (true, n) => format!("ok at a kink ({n} one-sided)"),
                    };
                    out.push(format!(
                        "{:<8} {:<28} {:>6} {:>9.1e} {:>9.1e} {:<24} {}",
                        self.problem,
                        c.name,
                        c.blocks,
                        j.error,
                        h.error,
                        if jb.is_empty() { "-" } else { jb.as_str() },
                        verdict
                    ));
                    if !c.passed {
                        out.push(format!(
                            "  Jacobian [{}, {}] exact {:.9e} differences {:.9e}; Hessian [{}, {}] exact {:.9e} differences {:.9e} (block {}); curvature of a linear family {:.1e}",
                            j.row, j.col, j.ad, j.fd, h.row, h.col, h.ad, h.fd,
                            if hb.is_empty() { "-" } else { hb.as_str() },
                            c.curvature_if_linear
                        ));
                    }
                    if c.refined > 0 {
                        out.push(format!(
                            "  {} entries within tolerance only at a tenth of the step or, for the Hessian, row by row (large higher derivatives, cancellation between rows, or a kink within the step)",
                            c.refined
                        ));
                    }
                    if let Some((k, b)) = &c.worst_kink {
                        out.push(format!(
                            "  {} entries at a kink: central differences straddle it, one-sided ones agree with the exact derivative; worst: {} [{}, {}] of row {} (block {}) exact {:.9e} central {:.9e} forward {:.9e} backward {:.9e}",
                            c.one_sided,
                            if k.hessian { "Hessian" } else { "Jacobian" },
                            k.row, k.col, k.output, b, k.ad, k.central, k.forward, k.backward
                        ));
                    }
                }
            }
        }
        out
    }
}

/// The header of [`ProblemCheck::lines`].
pub fn header() -> String {
    format!(
        "{:<8} {:<28} {:>6} {:>9} {:>9} {:<24} verdict",
        "problem", "term or family", "blocks", "jac err", "hess err", "worst Jacobian block"
    )
}

struct Checker<'a> {
    inner: &'a mut dyn Progress,
    sink: &'a mut dyn FnMut(&ProblemCheck),
    opts: CheckOptions,
    out: Vec<ProblemCheck>,
}

impl Progress for Checker<'_> {
    fn observer(&mut self, problem: &str, solver: &str) -> Option<Box<dyn backends::Observer>> {
        self.inner.observer(problem, solver)
    }
    fn start(&mut self, problem: &str, n: usize, m: usize) {
        self.inner.start(problem, n, m);
    }
    fn problem(&mut self, kind: &str, p: &Problem, relaxed: Option<&Problem>) {
        self.inner.problem(kind, p, relaxed);
        let c = ProblemCheck {
            problem: p.name().to_string(),
            kind: kind.to_string(),
            checks: p
                .check_derivatives(p.start(), &self.opts)
                .map_err(|e| e.to_string()),
        };
        (self.sink)(&c);
        self.out.push(c);
    }
    fn unsolved(&mut self, u: &UnsolvedOut) {
        self.inner.unsolved(u);
    }
    fn done(&mut self, row: &ProblemOut) {
        self.inner.done(row);
    }
}

/// Checks every problem of `sc` with the library's default tolerances
/// ([`CheckOptions::default`]); `sink` receives each problem's check as soon as it is made.
/// Returns them all, and the error that stopped the sequence, if one did.
pub fn check_terms(
    sc: &Scenario,
    inner: &mut dyn Progress,
    sink: &mut dyn FnMut(&ProblemCheck),
) -> Result<(Vec<ProblemCheck>, Option<String>), crate::scenario::solver::SetupError> {
    let solver = crate::scenario::solver::build_solver(&sc.solver, None)?;
    let mut c = Checker {
        inner,
        sink,
        opts: CheckOptions::default(),
        out: Vec::new(),
    };
    let run = plan_with(
        sc,
        solver.as_ref(),
        &mut c,
        &PlanOptions { keep_going: true },
    );
    Ok((c.out, run.error.map(|e| e.to_string())))
}
