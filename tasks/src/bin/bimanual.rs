//! The `bimanual` command line: plan a scenario, compare solvers, keep regression records of
//! optima, check a plan on its own.

use anyhow::{Context, Result};
use backends::all_solvers;
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use tasks::plan::ProblemOut;
use tasks::scenario::Scenario;
use tasks::sequence::{plan, Progress};
use tasks::solver_setup::build_solver;

#[derive(Parser)]
#[command(
    name = "bimanual",
    about = "Human-like bimanual movement planning for ARoS"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Plan a scenario's sequence, print the table, write plan.json and the plots.
    Plan {
        /// The scenario file (TOML).
        scenario: PathBuf,
        /// Solver, overriding the scenario's: ipopt, ipopt-lbfgs, slsqp.
        #[arg(long)]
        solver: Option<String>,
        /// Output folder for plan.json and the plots.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Print the time spent in the solver and in model evaluations per problem.
        #[arg(long)]
        timings: bool,
    },
    /// List the solver backends and whether this build has them.
    Solvers,
}

/// Prints each problem as it is solved, on stderr.
struct Printer {
    timings: bool,
}

impl Progress for Printer {
    fn start(&mut self, problem: &str, n: usize, m: usize) {
        eprintln!("solving {problem} ({n} variables, {m} rows) ...");
    }
    fn done(&mut self, r: &ProblemOut) {
        if self.timings {
            eprintln!(
                "  {}: {} in {:.3} s ({:.3} s in evaluations, {:.3} s in the solver)",
                r.name,
                r.status,
                r.time_s,
                r.time_eval_s,
                r.time_s - r.time_eval_s
            );
        } else {
            eprintln!("  {}: {} in {:.3} s", r.name, r.status, r.time_s);
        }
    }
}

fn main() {
    if let Err(e) = run(Cli::parse()) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Solvers => {
            for s in all_solvers() {
                println!("{:<12} {}", s.name(), s.available());
            }
            Ok(())
        }
        Command::Plan {
            scenario,
            solver,
            out,
            timings,
        } => plan_cmd(&scenario, solver.as_deref(), &out, timings),
    }
}

fn plan_cmd(
    path: &std::path::Path,
    solver: Option<&str>,
    out: &std::path::Path,
    timings: bool,
) -> Result<()> {
    let sc = Scenario::from_file(path)?;
    let s = build_solver(&sc.solver, solver)?;
    if !s.available().is_available() {
        anyhow::bail!("solver `{}`: {}", s.name(), s.available());
    }
    let p = plan(&sc, s.as_ref(), &mut Printer { timings })?;
    println!(
        "{:<8} {:>4} {:>6} {:>13} {:<10} {:>6} {:>9} {:>10}",
        "problem", "N", "M", "objective", "status", "iter", "time_s", "max_viol"
    );
    for m in &p.movements {
        for r in &m.problems {
            println!(
                "{:<8} {:>4} {:>6} {:>13.8} {:<10} {:>6} {:>9.3} {:>10.2e}",
                r.name,
                r.n,
                r.m,
                r.objective,
                r.status,
                r.iterations.map_or("-".into(), |i| i.to_string()),
                r.time_s,
                r.max_violation
            );
        }
    }
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let file = out.join("plan.json");
    tasks::io::write_json_atomic(&file, &p)
        .with_context(|| format!("cannot write {}", file.display()))?;
    println!("wrote {}", file.display());
    Ok(())
}
