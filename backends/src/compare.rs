//! One problem on several solvers: [`compare`] and its table.

use std::fmt;
use std::time::Duration;

use nlp_core::Problem;

use crate::{NoObserver, SolveResult, Solver, Start};

/// One solver's line in a [`Comparison`].
#[derive(Clone, Debug)]
pub struct ComparisonRow {
    /// The solver's name.
    pub solver: String,
    /// The result, or why there is none (not available, unsupported, rejected options).
    pub outcome: Result<SolveResult, String>,
}

/// The rows of [`compare`]; `Display` prints the table.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// The problem's name.
    pub problem: String,
    /// One row per solver, in the order given.
    pub rows: Vec<ComparisonRow>,
}

/// Solves `p` from its own start point with each solver in turn and collects the results.
/// A solver that is unavailable or does not take the problem gets a row saying why.
///
/// Pass [`crate::all_solvers`] for every backend (Ipopt with exact and with limited-memory
/// Hessians, SLSQP, Clarabel).
pub fn compare(p: &Problem, solvers: &[&dyn Solver]) -> Comparison {
    let start = Start::of(p);
    let rows = solvers
        .iter()
        .map(|s| ComparisonRow {
            solver: s.name().to_string(),
            outcome: s
                .solve(p, &start, &mut NoObserver)
                .map_err(|e| e.to_string()),
        })
        .collect();
    Comparison {
        problem: p.name().to_string(),
        rows,
    }
}

fn ms(d: Duration) -> String {
    format!("{:.2}", d.as_secs_f64() * 1e3)
}

fn opt(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.2e}"))
}

impl fmt::Display for Comparison {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let header = [
            "solver",
            "status",
            "objective",
            "violation",
            "KKT",
            "iter",
            "evals",
            "total ms",
            "solver ms",
            "eval ms",
        ];
        let mut lines: Vec<Vec<String>> = vec![header.iter().map(|s| s.to_string()).collect()];
        let mut notes = Vec::new();
        for row in &self.rows {
            let line = match &row.outcome {
                Ok(r) => {
                    // A failure with more to say than its name (not verified, infeasible, an
                    // evaluation error) says it under the table.
                    let full = r.status.to_string();
                    if !r.status.is_success() && full != r.status.short() {
                        notes.push(format!("{}: {full}", row.solver));
                    }
                    vec![
                        row.solver.clone(),
                        r.status.short().to_string(),
                        format!("{:.10e}", r.objective()),
                        format!("{:.2e}", r.max_violation()),
                        opt(r.kkt_residual()),
                        r.iterations.map_or("-".into(), |i| i.to_string()),
                        r.evals.calls().to_string(),
                        ms(r.time_total),
                        ms(r.time_in_solver),
                        ms(r.time_in_evaluations),
                    ]
                }
                Err(why) => {
                    notes.push(format!("{}: {why}", row.solver));
                    let mut l = vec![row.solver.clone(), "not run".into()];
                    l.resize(header.len(), "-".into());
                    l
                }
            };
            lines.push(line);
        }
        let widths: Vec<usize> = (0..header.len())
            .map(|c| lines.iter().map(|l| l[c].len()).max().unwrap_or(0))
            .collect();
        writeln!(f, "problem `{}`", self.problem)?;
        for l in &lines {
            let cells: Vec<String> = l
                .iter()
                .zip(&widths)
                .enumerate()
                .map(|(c, (s, &w))| {
                    if c < 2 {
                        format!("{s:<w$}")
                    } else {
                        format!("{s:>w$}")
                    }
                })
                .collect();
            writeln!(f, "{}", cells.join("  ").trim_end())?;
        }
        for note in notes {
            writeln!(f, "  {note}")?;
        }
        Ok(())
    }
}
