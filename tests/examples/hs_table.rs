//! Prints every (problem, solver) outcome of the catalogue with the suite's settings: the
//! measurements behind the known-failure table of the test suite.
//!
//! `cargo run -p nlp-tests --example hs_table [--defaults] [--all] [--solver NAME] [--timeout S]
//! [problem ...]`:
//! with `--defaults`, the backends' default settings instead of the suite's; with `--all`, every
//! name `backends::solver_by_name` takes (MMA and CCSAQ too; implies `--defaults`); with
//! `--timeout S`, a solve that has not returned after S seconds is reported as such (and left
//! running until the program ends).

use std::sync::mpsc;
use std::time::Duration;

use nlp_tests::run::{solve, suite_solver, SOLVERS};
use nlp_tests::CATALOGUE;

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let all = args.iter().any(|a| a == "--all");
    let defaults = all || args.iter().any(|a| a == "--defaults");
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
    args.retain(|a| a != "--defaults" && a != "--all");
    let mut names: Vec<&str> = if all {
        backends::SOLVER_NAMES.to_vec()
    } else {
        SOLVERS.to_vec()
    };
    if let Some(o) = &only {
        names.retain(|n| n == o);
    }
    for (name, build) in CATALOGUE {
        if !args.is_empty() && !args.iter().any(|o| o == name) {
            continue;
        }
        for &s in &names {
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
}
