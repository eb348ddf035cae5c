//! Prints every (problem, solver) outcome of the catalogue with the suite's settings: the
//! measurements behind the known-failure table of the test suite.
//!
//! `cargo run -p nlp-tests --example hs_table [--defaults] [problem ...]`: with `--defaults`,
//! the backends' default settings instead of the suite's.

use nlp_tests::run::{solve, suite_solver, SOLVERS};
use nlp_tests::CATALOGUE;

fn main() {
    let mut only: Vec<String> = std::env::args().skip(1).collect();
    let defaults = only.iter().any(|a| a == "--defaults");
    only.retain(|a| a != "--defaults");
    for (name, build) in CATALOGUE {
        if !only.is_empty() && !only.iter().any(|o| o == name) {
            continue;
        }
        for s in SOLVERS {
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
            match solve(hs, solver.as_ref()) {
                Ok(o) => println!(
                    "{name} {s:<12} {} {:<22} [{}] f {:>20.12e} ferr {:.2e} viol {:.2e} it {:?} fev {} x {:?}",
                    if o.passes() { "PASS" } else { "FAIL" },
                    o.status.short(),
                    o.native_status,
                    o.f,
                    o.f_error,
                    o.violation,
                    o.iterations,
                    o.f_evals,
                    o.x.iter().map(|v| format!("{v:.9}")).collect::<Vec<_>>()
                ),
                Err(e) => println!("{name} {s:<12} -- {e}"),
            }
        }
    }
}
