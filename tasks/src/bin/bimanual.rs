//! The `bimanual` command line. This version plans the paper's movement 1 (final and bounce
//! posture of the left arm reaching for the magenta column) and lists the solver backends; the
//! scenario-driven `plan`, `compare`, `regress` and `check` commands are the next step.

use anyhow::{bail, Context, Result};
use backends::{all_solvers, solver_by_name, NoObserver, Start};
use clap::{Parser, Subcommand, ValueEnum};
use robot_model::Robot;
use tasks::families::PoseMode;
use tasks::problems::{bounce_posture, final_posture, PlannerSettings};

#[derive(Parser)]
#[command(
    name = "bimanual",
    about = "Human-like bimanual movement planning for ARoS"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum Pose {
    /// True equalities (the default).
    Equality,
    /// The paper's squared norms with delta.
    Squared,
}

#[derive(Subcommand)]
enum Command {
    /// Plan movement 1 of the toy-vehicle task (P1a then P1b) and print the table.
    Movement1 {
        /// Solver: ipopt, ipopt-lbfgs, slsqp.
        #[arg(long, default_value = "ipopt")]
        solver: String,
        /// Number of time steps N_T of the bounce problem.
        #[arg(long, default_value_t = 20)]
        n_t: usize,
        /// How the pose rows are written.
        #[arg(long, value_enum, default_value_t = Pose::Equality)]
        pose: Pose,
    },
    /// List the solver backends and whether this build has them.
    Solvers,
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
        Command::Movement1 { solver, n_t, pose } => movement1(&solver, n_t, pose),
    }
}

fn movement1(solver: &str, n_t: usize, pose: Pose) -> Result<()> {
    let s = solver_by_name(solver)
        .with_context(|| format!("unknown solver `{solver}` (try `bimanual solvers`)"))?;
    if !s.available().is_available() {
        bail!("solver `{solver}`: {}", s.available());
    }
    let robot = Robot::aros();
    let settings = PlannerSettings {
        n_t,
        pose_mode: match pose {
            Pose::Equality => PoseMode::Equality,
            Pose::Squared => PoseMode::Squared,
        },
        ..PlannerSettings::default()
    };
    let (setting, target, column) = tasks::toy_vehicle::movement1(&robot)?;
    println!(
        "{:<6} {:>4} {:>6} {:>14} {:<22} {:>6} {:>9} {:>11}",
        "problem", "N", "M", "objective", "status", "iter", "time_s", "max_viol"
    );
    let pa = final_posture("P1a", &robot, &setting, &target, &settings)?.compile()?;
    let ra = s.solve(&pa, &Start::of(&pa), &mut NoObserver)?;
    row("P1a", &pa, &ra);
    if !ra.status.is_success() {
        bail!("P1a did not solve: {}", ra.status);
    }
    let mut thetaf = setting.theta0;
    thetaf[..7].copy_from_slice(&ra.x);
    thetaf[7..].copy_from_slice(&target.hand);
    let pb = bounce_posture(
        "P1b",
        &robot,
        &setting,
        &thetaf,
        true,
        Some(&column),
        &settings,
    )?
    .compile()?;
    let rb = s.solve(&pb, &Start::of(&pb), &mut NoObserver)?;
    row("P1b", &pb, &rb);
    if !rb.status.is_success() {
        bail!("P1b did not solve: {}", rb.status);
    }
    Ok(())
}

fn row(name: &str, p: &nlp_core::Problem, r: &backends::SolveResult) {
    println!(
        "{:<7} {:>4} {:>6} {:>14.8} {:<22} {:>6} {:>9.3} {:>11.2e}",
        name,
        p.n(),
        p.m(),
        r.objective(),
        r.status.to_string(),
        r.iterations.map_or("-".to_string(), |i| i.to_string()),
        r.time_total.as_secs_f64(),
        r.max_violation()
    );
}
