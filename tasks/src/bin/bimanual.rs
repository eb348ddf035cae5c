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

/// Output that never panics (issue 12, item 6): these shadow the standard macros in this file.
/// A write to stdout or stderr that fails (a closed pipe: `bimanual plan ... | head -1`)
/// stops further writes to that stream; the program goes on, its files written, and exits with
/// its own exit code.
macro_rules! println {
    () => { say(false, format_args!("\n")) };
    ($($t:tt)*) => { say(false, format_args!("{}\n", format_args!($($t)*))) };
}
macro_rules! print {
    ($($t:tt)*) => { say(false, format_args!($($t)*)) };
}
macro_rules! eprintln {
    ($($t:tt)*) => { say(true, format_args!("{}\n", format_args!($($t)*))) };
}

static STDOUT_CLOSED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
static STDERR_CLOSED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Writes to stdout (or stderr) unless an earlier write to it failed.
fn say(stderr: bool, args: std::fmt::Arguments<'_>) {
    use std::io::Write;
    use std::sync::atomic::Ordering;
    let closed = if stderr {
        &STDERR_CLOSED
    } else {
        &STDOUT_CLOSED
    };
    if closed.load(Ordering::Relaxed) {
        return;
    }
    let ok = if stderr {
        std::io::stderr().lock().write_fmt(args).is_ok()
    } else {
        let mut out = std::io::stdout().lock();
        out.write_fmt(args).and_then(|()| out.flush()).is_ok()
    };
    if !ok {
        closed.store(true, Ordering::Relaxed);
    }
}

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
        /// Solver, overriding the scenario's: ipopt, ipopt-lbfgs, slsqp, sqp.
        #[arg(long)]
        solver: Option<String>,
        /// Output folder for plan.json and the plots.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Print the time spent in the solver and in model evaluations per problem.
        #[arg(long)]
        timings: bool,
        /// Screen far-apart pairs out of the bounce problems (overrides the scenario).
        #[arg(long)]
        screening: bool,
        /// Solve every problem by working sets (overrides the scenario).
        #[arg(long)]
        working_set: bool,
        /// Starts of each bounce problem, the best verified optimum kept (overrides the
        /// scenario's `bounce_starts`; 1: the problem's own start only).
        #[arg(long)]
        starts: Option<usize>,
    },
    /// Every available backend on every problem of the scenario (the sequence follows the
    /// scenario's solver); one table.
    Compare {
        /// The scenario file (TOML).
        scenario: PathBuf,
    },
    /// Solve every problem and compare optima, statuses and sizes with a golden file; exit
    /// code 1 on a regression. `--update` records anew.
    Regress {
        /// The scenario file (TOML).
        scenario: PathBuf,
        /// The golden file (JSON).
        #[arg(long)]
        golden: PathBuf,
        /// Write the golden file from this run instead of comparing.
        #[arg(long)]
        update: bool,
    },
    /// Verify a plan on its own: joint limits, target poses, no collision at ten times the
    /// planning time resolution with exact distances; exit code 0 only when all hold.
    Check {
        /// The plan file (plan.json).
        plan: PathBuf,
    },
    /// Write an interactive 3D view of a plan: one self-contained HTML file (three.js
    /// inlined) that opens from disk in a browser.
    View {
        /// The plan file (plan.json).
        plan: PathBuf,
        /// The page to write (default: view.html beside the plan).
        #[arg(long)]
        out: Option<PathBuf>,
        /// The plan's scenario file, for the objects' declared shapes (cylinders, boxes);
        /// without it they are drawn as the plan's ellipsoids.
        #[arg(long)]
        scenario: Option<PathBuf>,
    },
    /// List the solver backends and whether this build has them.
    Solvers,
}

/// Runs every available backend on each problem the planner meets.
struct Comparer {
    solvers: Vec<Box<dyn backends::Solver>>,
    tables: Vec<backends::Comparison>,
}

impl Progress for Comparer {
    fn start(&mut self, problem: &str, n: usize, m: usize) {
        eprintln!("comparing on {problem} ({n} variables, {m} rows) ...");
    }
    fn problem(&mut self, p: &nlp_core::Problem) {
        let s: Vec<&dyn backends::Solver> = self.solvers.iter().map(|s| s.as_ref()).collect();
        self.tables.push(backends::compare(p, &s));
    }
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
        if let Some(w) = &r.working_set {
            eprintln!(
                "  {}: working set of {} of {} rows after {} solve(s)",
                r.name, w.rows, r.m, w.rounds
            );
        }
        if let Some(sr) = &r.search {
            if sr.at_lower_bound {
                eprintln!(
                    "  {}: its own start is a verified optimum at the lower bound 0: no other start",
                    r.name
                );
            } else {
                let objs: Vec<String> = sr
                    .objectives
                    .iter()
                    .map(|o| o.map_or("-".into(), |v| format!("{v:.6}")))
                    .collect();
                eprintln!(
                    "  {}: {} starts, start {} chosen; objectives [{}]",
                    r.name,
                    sr.starts,
                    sr.chosen,
                    objs.join(", ")
                );
            }
        }
        if self.timings {
            eprintln!(
                "  {}: {} in {:.3} s ({:.3} s in evaluations, {:.3} s in the solver)",
                r.name,
                r.status,
                r.time_s,
                r.time_eval_s,
                r.time_s - r.time_eval_s
            );
            if let Some(e) = &r.evaluations {
                let kinds = [
                    ("f", e.f),
                    ("grad f", e.grad),
                    ("g", e.g),
                    ("Jacobian", e.jac),
                    ("Hessian", e.hess),
                ];
                let parts: Vec<String> = kinds
                    .iter()
                    .map(|(k, c)| format!("{k} {} ({:.3} s)", c.calls, c.time_s))
                    .collect();
                eprintln!("    evaluations: {}", parts.join(", "));
            }
        } else {
            eprintln!("  {}: {} in {:.3} s", r.name, r.status, r.time_s);
        }
    }
}

/// Where the last panic happened (`file:line`), for the internal error's message.
static PANIC_AT: std::sync::Mutex<Option<String>> = std::sync::Mutex::new(None);

/// Exit codes (README, "Bad input"): 0 success, 1 an error or a failed check, 2 a usage error
/// (clap's own). A panic would be a bug: it is caught and reported as an internal error with
/// exit code 1, never Rust's 101.
fn main() {
    // The default hook would print the panic first; the message below says it once, with
    // where it happened.
    std::panic::set_hook(Box::new(|info| {
        if let Some(l) = info.location() {
            if let Ok(mut at) = PANIC_AT.lock() {
                *at = Some(format!("{}:{}", l.file(), l.line()));
            }
        }
    }));
    let cli = Cli::parse();
    let code = match std::panic::catch_unwind(move || run(cli)) {
        Ok(Ok(())) => 0,
        Ok(Err(e)) => {
            eprintln!("error: {}", message(&e));
            1
        }
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown".into());
            let at = PANIC_AT
                .lock()
                .ok()
                .and_then(|a| a.clone())
                .map_or_else(String::new, |a| format!(" at {a}"));
            eprintln!("error: internal error (a bug of bimanual, please report it): {what}{at}");
            1
        }
    };
    std::process::exit(code);
}

/// The error and its causes, each said once: a cause whose text its parent's message already
/// holds (`cannot read x: No such file (os error 2)` over `No such file (os error 2)`) is not
/// repeated.
fn message(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let s = cause.to_string();
        if out.contains(&s) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&s);
    }
    out
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Solvers => {
            // Every name `--solver` and `[solver] name` accept (issue 12, item 8).
            for s in backends::SOLVER_NAMES
                .iter()
                .filter_map(|n| backends::solver_by_name(n))
            {
                println!("{:<12} {}", s.name(), s.available());
            }
            Ok(())
        }
        Command::Plan {
            scenario,
            solver,
            out,
            timings,
            screening,
            working_set,
            starts,
        } => plan_cmd(
            &scenario,
            solver.as_deref(),
            &out,
            timings,
            screening,
            working_set,
            starts,
        ),
        Command::Compare { scenario } => {
            let sc = Scenario::from_file(&scenario)?;
            let s = build_solver(&sc.solver, None)?;
            let mut c = Comparer {
                solvers: all_solvers()
                    .into_iter()
                    .filter(|s| s.available().is_available())
                    .collect(),
                tables: Vec::new(),
            };
            let result = plan(&sc, s.as_ref(), &mut c);
            for t in &c.tables {
                println!("{t}");
            }
            result?;
            Ok(())
        }
        Command::Check { plan } => check_cmd(&plan),
        Command::View {
            plan,
            out,
            scenario,
        } => {
            let p = tasks::io::read_plan(&plan)?;
            let robot = tasks::io::plan_robot(&p, &plan)?;
            let out = out.unwrap_or_else(|| tasks::view::default_output(&plan));
            let name = plan.display().to_string();
            tasks::view::write_view(&p, &robot, &name, scenario.as_deref(), &out)?;
            println!("wrote {}", out.display());
            Ok(())
        }
        Command::Regress {
            scenario,
            golden,
            update,
        } => regress_cmd(&scenario, &golden, update),
    }
}

fn regress_cmd(scenario: &std::path::Path, golden: &std::path::Path, update: bool) -> Result<()> {
    use tasks::regress::{compare, Golden, Tolerances};
    let sc = Scenario::from_file(scenario)?;
    let s = build_solver(&sc.solver, None)?;
    let old: Option<Golden> = if update && !golden.exists() {
        None
    } else {
        Some(tasks::io::read_golden(golden)?)
    };
    let p = plan(&sc, s.as_ref(), &mut Printer { timings: false })?;
    if update {
        let tol = old.map_or_else(Tolerances::default, |g| g.tolerances);
        tasks::io::write_json_atomic(golden, &Golden::of(&p, tol))
            .with_context(|| format!("cannot write {}", golden.display()))?;
        println!("recorded {}", golden.display());
        return Ok(());
    }
    let Some(g) = old else {
        anyhow::bail!("golden file {}: nothing to compare with", golden.display());
    };
    let r = compare(&g, &p);
    print!("{r}");
    if !r.passed() {
        anyhow::bail!(
            "{} regression(s) against {}",
            r.failures.len(),
            golden.display()
        );
    }
    println!("no regression against {}", golden.display());
    Ok(())
}

fn plan_cmd(
    path: &std::path::Path,
    solver: Option<&str>,
    out: &std::path::Path,
    timings: bool,
    screening: bool,
    working_set: bool,
    starts: Option<usize>,
) -> Result<()> {
    let mut sc = Scenario::from_file(path)?;
    sc.settings.screening |= screening;
    sc.settings.working_set |= working_set;
    if let Some(k) = starts {
        sc.settings.bounce_starts = k;
        sc.settings.validate().context("--starts")?;
    }
    let s = build_solver(&sc.solver, solver)?;
    if !s.available().is_available() {
        anyhow::bail!("solver `{}`: {}", s.name(), s.available());
    }
    // The output folder must take the output before anything is solved (issue 12, item 7).
    let set = tasks::io::OutputSet::prepare(out)
        .with_context(|| format!("output folder `{}` cannot be written", out.display()))?;
    let mut p = plan(&sc, s.as_ref(), &mut Printer { timings })?;
    // The robot file named from the plan's folder, where `check` looks for it (issue 12,
    // item 5).
    p.robot = tasks::io::robot_path_from(&p.robot, out);
    let file = out.join("plan.json");
    // The plan's own check, the same as `bimanual check`, whatever N_T (issue 12, item 9): a
    // plan that fails it replaces nothing; it is kept as `plan.failed.json` to be looked at.
    let report = tasks::check::check_plan(&p, &sc.robot)
        .context("the plan made cannot be checked (a bug of the planner)")?;
    if !report.passed() {
        let failed = out.join(tasks::io::FAILED_PLAN);
        tasks::io::write_json_atomic(&failed, &p)
            .with_context(|| format!("cannot write {}", failed.display()))?;
        print!("{report}");
        anyhow::bail!(
            "the plan fails its check ({} violation(s), N_T = {}): nothing in {} was replaced; the plan is in {}",
            report.violations.len(),
            sc.settings.n_t,
            out.display(),
            failed.display()
        );
    }
    // Every file is written before anything is printed (issue 12, item 6); the whole set
    // replaces the previous one, or nothing does.
    tasks::io::write_json_atomic(set.staging().join("plan.json"), &p)
        .with_context(|| format!("cannot write {}", file.display()))?;
    let files = tasks::plots::write_plots(&p, &sc.robot, set.staging())
        .with_context(|| format!("cannot write the plots in {}", out.display()))?;
    // The 3D view is part of the set (issue 15).
    let view = out.join(tasks::view::VIEW_FILE);
    let staged_view = set.staging().join(tasks::view::VIEW_FILE);
    tasks::view::write_view(
        &p,
        &sc.robot,
        &file.display().to_string(),
        Some(path),
        &staged_view,
    )
    .with_context(|| format!("cannot write {}", view.display()))?;
    let human = tasks::humanlike::humanlike(&p, &sc.robot)?;
    set.commit()
        .with_context(|| format!("cannot move the output into {}", out.display()))?;
    let st = &sc.settings;
    println!(
        "scenario {} with {}; N_T = {}, T_d = {} s, t_b = {}; pose rows: {}",
        sc.name,
        s.name(),
        st.n_t,
        st.timing.td,
        st.timing.tb,
        match st.pose_mode {
            tasks::families::PoseMode::Equality => "equalities".to_string(),
            tasks::families::PoseMode::Squared => format!(
                "squared norms (|h1|^2 <= {} mm^2, |h2|^2 <= {})",
                st.delta_pos, st.delta_or
            ),
        }
    );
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
            // One line per term when the objective has several (issue 13).
            if r.terms.len() > 1 {
                for t in &r.terms {
                    println!("  {:<24} {:>13.8}", t.name, t.value);
                }
            }
        }
    }
    println!("wrote {}", file.display());
    println!("wrote {} plots in {}", files.len(), out.display());
    println!("wrote {}", view.display());
    for h in human {
        println!("{h}");
    }
    println!(
        "check: the plan passes every check (at {} times the planning resolution)",
        report.refine
    );
    Ok(())
}

fn check_cmd(path: &std::path::Path) -> Result<()> {
    let plan = tasks::io::read_plan(path)?;
    // The robot the plan was made with, found from the plan file and pinned by its hash
    // (issue 12, item 5).
    let robot = tasks::io::plan_robot(&plan, path)?;
    let report = tasks::check::check_plan(&plan, &robot)
        .with_context(|| format!("plan file `{}`", path.display()))?;
    print!("{report}");
    if !report.passed() {
        anyhow::bail!("the plan fails {} check(s)", report.violations.len());
    }
    println!("plan {} passes every check", path.display());
    Ok(())
}
