//! Prints every (problem, solver) outcome of the catalogue with the suite's settings: the
//! measurements behind the known-failure table of the test suite, then a summary per backend.
//!
//! `cargo run -p nlp-tests --example hs_table [--defaults] [--all] [--solver NAME] [--timeout S]
//! [--summary-only] [problem ...]`:
//! with `--defaults`, the backends' default settings instead of the suite's; with `--all`, every
//! name `backends::solver_by_name` takes (MMA and CCSAQ too; implies `--defaults`); with
//! `--timeout S`, a solve that has not returned after S seconds is reported as such (and left
//! running until the program ends); with `--summary-only`, only the summary.
//!
//! The summary counts, per backend: `refused` (the backend does not take the problem),
//! `solved` (a success status at the published optimum: `|f - f*| <= 1e-6 max(1, |f*|)`, the
//! model's violation <= 1e-6), `other local` (a success status elsewhere: verified by the
//! recheck, a local optimum that is not the published one), `not-verified`,
//! `success-but-infeasible`, `limit` (iterations, time, evaluations, stopped), `other failure`
//! and `no result` (past `--timeout`).

use std::collections::BTreeMap;
use std::sync::mpsc;
use std::time::Duration;

use backends::SolverError;
use nlp_tests::run::{solve, suite_solver, RunError, SOLVERS};
use nlp_tests::CATALOGUE;

/// The summary's columns, in order.
const COLUMNS: [&str; 8] = [
    "refused",
    "solved",
    "other local",
    "not-verified",
    "success-but-infeasible",
    "limit",
    "other failure",
    "no result",
];

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let all = args.iter().any(|a| a == "--all");
    let defaults = all || args.iter().any(|a| a == "--defaults");
    let summary_only = args.iter().any(|a| a == "--summary-only");
    let timeout = args.iter().position(|a| a == "--timeout").map(|i| {
        let v = args.get(i + 1).and_then(|v| v.parse::<f64>().ok());
        let v = v.unwrap_or_else(|| panic!("--timeout needs a number of seconds"));
        args.drain(i..i + 2);
        v
    });
    let only = args.iter().position(|a| a == "--solver").map(|i| {
        let v = args.get(i + 1).cloned().expect("--solver needs a name");
        args.drain(i..i + 2);
        v
    });
    args.retain(|a| a != "--defaults" && a != "--all" && a != "--summary-only");
    let mut names: Vec<&str> = if all {
        backends::SOLVER_NAMES.to_vec()
    } else {
        SOLVERS.to_vec()
    };
    if let Some(o) = &only {
        names.retain(|n| n == o);
    }
    let mut summary: BTreeMap<usize, [usize; COLUMNS.len()]> = BTreeMap::new();
    let mut problems = 0;
    for (name, build) in CATALOGUE {
        if !args.is_empty() && !args.iter().any(|o| o == name) {
            continue;
        }
        problems += 1;
        for (k, &s) in names.iter().enumerate() {
            let solver = if defaults {
                backends::solver_by_name(s)
            } else {
                suite_solver(s)
            };
            let Some(solver) = solver else { continue };
            let hs = match build() {
                Ok(hs) => hs,
                Err(e) => {
                    println!("{name} {s}: model error {e}");
                    continue;
                }
            };
            let (tx, rx) = mpsc::channel();
            let started = std::time::Instant::now();
            std::thread::spawn(move || {
                let _ = tx.send(solve(hs, solver.as_ref()));
            });
            let got = match timeout {
                Some(t) => rx.recv_timeout(Duration::from_secs_f64(t)).ok(),
                None => rx.recv().ok(),
            };
            let secs = started.elapsed().as_secs_f64();
            let column = match &got {
                None => 7,
                Some(Err(RunError::Solver(SolverError::Unsupported(_)))) => 0,
                Some(Err(_)) => 6,
                Some(Ok(o)) if o.passes() => 1,
                // By the short names, so that this program also builds against the backends
                // before issue 17 (for the before/after table).
                Some(Ok(o)) if o.status.is_success() => 2,
                Some(Ok(o)) => match o.status.short() {
                    "not-verified" => 3,
                    "success-but-infeasible" => 4,
                    "max-iterations" | "max-time" | "stopped" => 5,
                    _ => 6,
                },
            };
            summary.entry(k).or_insert([0; COLUMNS.len()])[column] += 1;
            if summary_only {
                continue;
            }
            match got {
                None => println!("{name} {s:<12} -- no result after {secs:.1} s"),
                Some(Ok(o)) => println!(
                    "{name} {s:<12} {} {:<22} [{}] f {:>20.12e} ferr {:.2e} viol {:.2e} kkt {} it {:?} fev {} time {secs:.2} s x {:?}",
                    if o.passes() { "PASS" } else { "FAIL" },
                    o.status.short(),
                    o.native_status,
                    o.f,
                    o.f_error,
                    o.violation,
                    o.kkt.map_or("-".to_string(), |k| format!("{k:.2e}")),
                    o.iterations,
                    o.f_evals,
                    o.x.iter().map(|v| format!("{v:.9}")).collect::<Vec<_>>()
                ),
                Some(Err(e)) => println!("{name} {s:<12} -- {e}"),
            }
        }
    }
    println!(
        "\n{problems} problems, {} settings\n",
        if defaults { "default" } else { "the suite's" }
    );
    println!("| backend | {} |", COLUMNS.join(" | "));
    println!("|---|{}", "---|".repeat(COLUMNS.len()));
    for (k, counts) in &summary {
        let cells: Vec<String> = counts.iter().map(|c| c.to_string()).collect();
        println!("| {} | {} |", names[*k], cells.join(" | "));
    }
}
