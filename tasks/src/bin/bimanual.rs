//! The `bimanual` command line: plan a scenario, compare solvers, keep regression records of
//! optima, check a plan on its own.

use anyhow::{Context, Result};
use backends::all_solvers;
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use tasks::plan::ProblemOut;
use tasks::planner::Progress;
use tasks::scenario::solver::build_solver;
use tasks::scenario::Scenario;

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
        /// After a problem not solved, plan the rest of the sequence from its best point
        /// found (the output is then marked as not a plan; exit code 1 all the same).
        #[arg(long)]
        keep_going: bool,
    },
    /// Solvers compared on every problem of the scenario, each from the same start (the
    /// sequence follows the scenario's solver); a line per (problem, solver) as soon as it is
    /// known, then a summary.
    Compare {
        /// The scenario file (TOML).
        scenario: PathBuf,
        /// The solvers, comma-separated, each with its `[solver.NAME]` options (default:
        /// every available backend that takes these problems: ipopt, ipopt-lbfgs, slsqp, sqp).
        #[arg(long, value_delimiter = ',')]
        solvers: Vec<String>,
        /// Only these problems, comma-separated (the sequence is planned whole all the same).
        #[arg(long, value_delimiter = ',')]
        problems: Vec<String>,
        /// Starts of each bounce problem per solver, the same for every solver (default 1: its
        /// own; with --own-sequences, the scenario's bounce_starts).
        #[arg(long)]
        starts: Option<usize>,
        /// Each solver plans the sequence itself (its answers make the later problems'
        /// starts), instead of every solver starting from the reference's sequence.
        #[arg(long)]
        own_sequences: bool,
        /// Write the whole comparison as JSON (schema bimanual-compare/1).
        #[arg(long)]
        json: Option<PathBuf>,
        /// Write the rows as CSV.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Write the Dolan-More performance profile as SVG.
        #[arg(long)]
        profile: Option<PathBuf>,
    },
    /// Solve every problem and compare optima, answers, terms, statuses and sizes with a golden
    /// file, reporting every problem as it is solved; exit code 1 on a regression. `--update`
    /// records anew.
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
    /// Verify a plan against the scenario it pins: the task (objects, grasps, targets,
    /// exemptions, settings) re-derived from the scenario and the robot, joint limits, target
    /// poses, no collision at ten times the planning time resolution with exact distances;
    /// exit code 0 only when all hold.
    Check {
        /// The plan file (plan.json).
        plan: PathBuf,
        /// The scenario file, where it is not the plan's `scenario_file` (resolved against the
        /// plan's folder); its text must have the plan's `scenario_sha256`.
        #[arg(long)]
        scenario: Option<PathBuf>,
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
    /// The derivatives of every cost term and constraint family of every problem, exact
    /// against central differences, at each problem's start; exit code 1 if one fails.
    CheckTerms {
        /// The scenario file (TOML).
        scenario: PathBuf,
    },
    /// The robustness benchmark (issue 24): variants of the shipped scenarios (objects moved,
    /// the hand-over point moved, an extra object, td or n_t changed), each planned with
    /// `bimanual plan` under a time limit; success per family, failures per category, times.
    Robustness {
        /// How many variants (the families taken in turn).
        #[arg(long)]
        variants: usize,
        /// The seed of the generator.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output folder: variants/, runs/, robustness.json, robustness.csv.
        #[arg(long)]
        out: PathBuf,
        /// Time limit of one plan (s); a plan over it is killed.
        #[arg(long, default_value_t = 180.0)]
        timeout: f64,
        /// Plans run at once.
        #[arg(long, default_value_t = 1)]
        jobs: usize,
        /// Only this family: toy-vehicle, toy-vehicle-both or toy-vehicle-base.
        #[arg(long)]
        only: Option<String>,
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
    fn observer(&mut self, problem: &str, solver: &str) -> Option<Box<dyn backends::Observer>> {
        // A line that updates on a terminal only (issue 14).
        Some(Box::new(tasks::study::compare::LiveLine::new(format!(
            "  {problem} {solver}"
        ))))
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
            if !r.stages.is_empty() {
                let parts: Vec<String> = r
                    .stages
                    .iter()
                    .map(|s| {
                        format!(
                            "{} {:.3} s ({} solve{}, {})",
                            s.stage,
                            s.time_s,
                            s.solves,
                            if s.solves == 1 { "" } else { "s" },
                            s.outcome
                        )
                    })
                    .collect();
                eprintln!("    stages: {}", parts.join(", "));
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
            keep_going,
        } => plan_cmd(
            &scenario,
            solver.as_deref(),
            &out,
            timings,
            screening,
            working_set,
            starts,
            keep_going,
        ),
        Command::Compare {
            scenario,
            solvers,
            problems,
            starts,
            own_sequences,
            json,
            csv,
            profile,
        } => compare_cmd(
            &scenario,
            solvers,
            problems,
            starts,
            own_sequences,
            json.as_deref(),
            csv.as_deref(),
            profile.as_deref(),
        ),
        Command::Check { plan, scenario } => check_cmd(&plan, scenario.as_deref()),
        Command::Robustness {
            variants,
            seed,
            out,
            timeout,
            jobs,
            only,
        } => robustness_cmd(variants, seed, out, timeout, jobs, only),
        Command::CheckTerms { scenario } => check_terms_cmd(&scenario),
        Command::View {
            plan,
            out,
            scenario,
        } => {
            let p = tasks::plan::file::read_plan(&plan)?;
            let robot = tasks::plan::file::plan_robot(&p, &plan)?;
            let out = out.unwrap_or_else(|| tasks::report::view::default_output(&plan));
            let name = plan.display().to_string();
            tasks::report::view::write_view(&p, &robot, &name, scenario.as_deref(), &out)?;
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

/// Compares each problem with its record as it is solved (issue 14).
struct LiveRegress<'a> {
    printer: Printer,
    comparer: Option<tasks::study::regress::Comparer<'a>>,
    unsolved: Option<tasks::plan::UnsolvedOut>,
}

impl Progress for LiveRegress<'_> {
    fn observer(&mut self, problem: &str, solver: &str) -> Option<Box<dyn backends::Observer>> {
        self.printer.observer(problem, solver)
    }
    fn start(&mut self, problem: &str, n: usize, m: usize) {
        self.printer.start(problem, n, m);
    }
    fn unsolved(&mut self, u: &tasks::plan::UnsolvedOut) {
        self.unsolved = Some(u.clone());
    }
    fn done(&mut self, row: &ProblemOut) {
        self.printer.done(row);
        let u = self.unsolved.take();
        if let Some(c) = &mut self.comparer {
            let abs = c.abs_tol();
            if let Some(r) = c.row(row, u.as_ref()) {
                println!("{}", r.line(abs));
                for d in r.details() {
                    println!("{d}");
                }
            }
        }
    }
}

fn regress_cmd(scenario: &std::path::Path, golden: &std::path::Path, update: bool) -> Result<()> {
    use tasks::study::regress::{Comparer, Golden, Provenance, Regression, Tolerances};
    let sc = Scenario::from_file(scenario)?;
    let text =
        tasks::files::read_bounded(scenario, tasks::files::SCENARIO_FILE_LIMIT, "a scenario")
            .with_context(|| format!("cannot read {}", scenario.display()))?;
    let s = build_solver(&sc.solver, None)?;
    let old: Option<Golden> = if update && !golden.exists() {
        None
    } else {
        Some(tasks::study::regress::read_golden(golden)?)
    };
    let prov = Provenance::of(&sc, &text, s.name());
    println!(
        "regress `{}` ({}) with {} against {}: every problem is solved; after one that is not, the sequence goes on from its best point found",
        sc.name,
        scenario.display(),
        s.name(),
        golden.display()
    );
    let comparer = old
        .as_ref()
        .map(|g| Comparer::new(g, &sc.name, s.name(), Some(&prov)));
    if let Some(c) = &comparer {
        for p in c.provenance() {
            println!("provenance: {p}");
        }
        println!("{}", Regression::header());
    }
    let mut live = LiveRegress {
        printer: Printer { timings: false },
        comparer,
        unsolved: None,
    };
    let run = tasks::planner::plan_with(
        &sc,
        s.as_ref(),
        &mut live,
        &tasks::planner::PlanOptions { keep_going: true },
    );
    if let Some(e) = &run.error {
        println!("the sequence stopped: {e}");
    }
    let report = live.comparer.map(Comparer::finish);
    if let Some(r) = &report {
        for l in r.footer() {
            println!("{l}");
        }
    }
    if update {
        if let Some(inc) = &run.plan.incomplete {
            anyhow::bail!(
                "{} not recorded: the run made no plan ({})",
                golden.display(),
                inc.reason
            );
        }
        let tol = old.map_or_else(Tolerances::default, |g| g.tolerances);
        tasks::files::write_json_atomic(golden, &Golden::of(&run.plan, tol).with_provenance(prov))
            .with_context(|| format!("cannot write {}", golden.display()))?;
        println!("recorded {}", golden.display());
        return Ok(());
    }
    let Some(r) = report else {
        anyhow::bail!("golden file {}: nothing to compare with", golden.display());
    };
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

fn compare_cmd(
    path: &std::path::Path,
    solvers: Vec<String>,
    problems: Vec<String>,
    starts: Option<usize>,
    own_sequences: bool,
    json: Option<&std::path::Path>,
    csv: Option<&std::path::Path>,
    profile: Option<&std::path::Path>,
) -> Result<()> {
    use tasks::study::compare::{problem_lines, row_header, row_line, summary_lines, Event};
    let mut sc = Scenario::from_file(path)?;
    if starts == Some(0) {
        anyhow::bail!("--starts must be at least 1");
    }
    if let (true, Some(k)) = (own_sequences, starts) {
        sc.settings.bounce_starts = k;
    }
    let starts = starts.unwrap_or(1);
    let solvers = if solvers.is_empty() {
        // Every available backend that takes these problems (Clarabel takes no nonlinear row).
        all_solvers()
            .into_iter()
            .filter(|s| s.available().is_available() && s.name() != "clarabel")
            .map(|s| s.name().to_string())
            .collect()
    } else {
        solvers
    };
    let opts = tasks::study::compare::CompareOptions {
        solvers,
        problems,
        starts,
        own_sequences,
    };
    let reference = build_solver(&sc.solver, None)?;
    println!("compare on `{}`: {}", sc.name, opts.solvers.join(", "));
    if own_sequences {
        println!(
            "each solver plans the sequence itself: its own answers make the later problems' starts, each bounce problem from {} start(s); once two solvers' answers differ, their later rows are of different problems",
            sc.settings.bounce_starts
        );
    } else {
        println!(
            "every solver solves each problem from the same start: the problem's own, made from the answers of the reference solver `{}` before it{}",
            reference.name(),
            if starts > 1 {
                format!("; each bounce problem from the same {starts} starts")
            } else {
                String::new()
            }
        );
    }
    println!("{}", row_header());
    let mut sink = |e: Event<'_>| match e {
        Event::Row(r) => println!("{}", row_line(r)),
        Event::Problem(s, rows) => {
            for l in problem_lines(s, rows) {
                println!("{l}");
            }
        }
    };
    let rep = tasks::study::compare::run(&sc, &opts, &mut Printer { timings: false }, &mut sink)?;
    println!();
    for l in summary_lines(&rep) {
        println!("{l}");
    }
    if let Some(why) = &rep.reference_incomplete {
        println!("the reference sequence is not a plan: {why}");
    }
    if let Some(f) = json {
        tasks::files::write_json_atomic(f, &rep)
            .with_context(|| format!("cannot write {}", f.display()))?;
        println!("wrote {}", f.display());
    }
    if let Some(f) = csv {
        tasks::files::write_atomic(f, tasks::study::compare::csv(&rep).as_bytes())
            .with_context(|| format!("cannot write {}", f.display()))?;
        println!("wrote {}", f.display());
    }
    if let Some(f) = profile {
        let svg = tasks::study::compare::profile_svg(&rep)
            .map_err(|e| anyhow::anyhow!("drawing the performance profile: {e}"))?;
        tasks::files::write_atomic(f, svg.as_bytes())
            .with_context(|| format!("cannot write {}", f.display()))?;
        println!("wrote {}", f.display());
    }
    let missing: Vec<&str> = opts
        .problems
        .iter()
        .filter(|n| !rep.sequence.contains(n))
        .map(String::as_str)
        .collect();
    if !missing.is_empty() {
        anyhow::bail!(
            "--problems: no problem {} in the sequence of `{}` (its problems: {})",
            missing.join(", "),
            sc.name,
            rep.sequence.join(", ")
        );
    }
    Ok(())
}

/// Prints the problems' table, one line per problem (and per term where it has several).
fn print_table<'a>(rows: impl Iterator<Item = &'a ProblemOut>) {
    println!(
        "{:<8} {:>4} {:>6} {:>13} {:<10} {:>6} {:>9} {:>10}",
        "problem", "N", "M", "objective", "status", "iter", "time_s", "max_viol"
    );
    for r in rows {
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

/// Wall time of the stages of a `plan` run after the problems' own (`--timings`): planning
/// (every problem, their stages in each problem's line), the plan's check, the plots, the 3D
/// view, the human-likeness summary with the output set's commit.
struct RunClock {
    since: std::time::Instant,
    laps: Vec<(&'static str, f64)>,
}

impl RunClock {
    /// A clock whose first stage begins now.
    fn start() -> Self {
        Self {
            since: std::time::Instant::now(),
            laps: Vec::new(),
        }
    }

    /// Ends the stage `name` now; the next one begins.
    fn lap(&mut self, name: &'static str) {
        let now = std::time::Instant::now();
        self.laps.push((name, (now - self.since).as_secs_f64()));
        self.since = now;
    }

    fn summary(&self) -> String {
        self.laps
            .iter()
            .map(|(n, t)| format!("{n} {t:.3} s"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

fn plan_cmd(
    path: &std::path::Path,
    solver: Option<&str>,
    out: &std::path::Path,
    timings: bool,
    screening: bool,
    working_set: bool,
    starts: Option<usize>,
    keep_going: bool,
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
    let set = tasks::plan::file::OutputSet::prepare(out)
        .with_context(|| format!("output folder `{}` cannot be written", out.display()))?;
    // The run's own stages after the problems' (`--timings`): wall time of each.
    let mut clock = RunClock::start();
    let run = tasks::planner::plan_with(
        &sc,
        s.as_ref(),
        &mut Printer { timings },
        &tasks::planner::PlanOptions { keep_going },
    );
    clock.lap("planning");
    let rows: Vec<ProblemOut> = run.problems().cloned().collect();
    // An error before any problem was solved (the scene at rest, a model): nothing is known.
    if rows.is_empty() {
        if let Some(e) = run.error {
            return Err(e.into());
        }
    }
    let mut p = run.plan;
    // The robot file named from the plan's folder, where `check` looks for it (issue 12,
    // item 5).
    p.robot = tasks::plan::file::path_from(&p.robot, out);
    // The scenario too: `check` re-derives the task from it (issue 25).
    p.scenario_file = tasks::plan::file::path_from(&path.display().to_string(), out);
    let file = out.join("plan.json");
    // A problem not solved (issue 14): no plan. What is known, marked incomplete, is kept as
    // `plan.failed.json`, like a plan that fails its check; the previous set stays.
    if let Some(inc) = &p.incomplete {
        let failed = out.join(tasks::plan::file::FAILED_PLAN);
        tasks::files::write_json_atomic(&failed, &p)
            .with_context(|| format!("cannot write {}", failed.display()))?;
        print_table(rows.iter());
        let names: Vec<&str> = inc.unsolved.iter().map(|u| u.problem.as_str()).collect();
        for u in &inc.unsolved {
            println!(
                "not solved: {} ({}); worst row at the best point found: {} by {:.3e}",
                u.problem, u.status, u.worst_row, u.violation
            );
        }
        if inc.mode == "kept_going" {
            anyhow::bail!(
                "no plan: {} problem(s) not solved ({}); the rest of the sequence was planned from the best point found of each, in {} (marked incomplete: not a plan); nothing in {} was replaced",
                names.len(),
                names.join(", "),
                failed.display(),
                out.display()
            );
        }
        anyhow::bail!(
            "no plan: {}; the {} movement(s) finished and the problems solved so far are in {} (marked incomplete); nothing in {} was replaced (--keep-going plans the rest from the best point found)",
            inc.reason,
            p.movements.len(),
            failed.display(),
            out.display()
        );
    }
    // The plan's own check, the same as `bimanual check`, whatever N_T (issue 12, item 9): a
    // plan that fails it replaces nothing; it is kept as `plan.failed.json` to be looked at.
    let report = tasks::verify::check_plan(&p, &sc)
        .context("the plan made cannot be checked (a bug of the planner)")?;
    clock.lap("check");
    if !report.passed() {
        let failed = out.join(tasks::plan::file::FAILED_PLAN);
        tasks::files::write_json_atomic(&failed, &p)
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
    tasks::files::write_json_atomic(set.staging().join("plan.json"), &p)
        .with_context(|| format!("cannot write {}", file.display()))?;
    let files = tasks::report::plots::write_plots(&p, &sc.robot, set.staging())
        .with_context(|| format!("cannot write the plots in {}", out.display()))?;
    clock.lap("plots");
    // The 3D view is part of the set (issue 15).
    let view = out.join(tasks::report::view::VIEW_FILE);
    let staged_view = set.staging().join(tasks::report::view::VIEW_FILE);
    tasks::report::view::write_view(
        &p,
        &sc.robot,
        &file.display().to_string(),
        Some(path),
        &staged_view,
    )
    .with_context(|| format!("cannot write {}", view.display()))?;
    clock.lap("view");
    let human = tasks::report::humanlike::humanlike(&p, &sc.robot)?;
    set.commit()
        .with_context(|| format!("cannot move the output into {}", out.display()))?;
    clock.lap("human-likeness and commit");
    if timings {
        eprintln!("stages of the run: {}", clock.summary());
    }
    let st = &sc.settings;
    println!(
        "scenario {} with {}; N_T = {}, T_d = {} s, t_b = {}; pose rows: {}",
        sc.name,
        s.name(),
        st.n_t,
        st.timing.td,
        st.timing.tb,
        match st.pose_mode {
            tasks::scenario::settings::PoseMode::Equality => "equalities".to_string(),
            tasks::scenario::settings::PoseMode::Squared => format!(
                "squared norms (|h1|^2 <= {} mm^2, |h2|^2 <= {})",
                st.delta_pos, st.delta_or
            ),
        }
    );
    print_table(rows.iter());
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

fn check_terms_cmd(path: &std::path::Path) -> Result<()> {
    let sc = Scenario::from_file(path)?;
    println!(
        "derivatives of every term and family of `{}` at each problem's start, against central differences (tolerance 1e-6 on the Jacobian, 1e-5 on the Hessian, relative to 1 + |difference|)",
        sc.name
    );
    println!("{}", tasks::study::check_terms::header());
    let mut sink = |c: &tasks::study::check_terms::ProblemCheck| {
        for l in c.lines() {
            println!("{l}");
        }
    };
    let (checks, stopped) =
        tasks::study::check_terms::check_terms(&sc, &mut Printer { timings: false }, &mut sink)?;
    if let Some(e) = stopped {
        println!("the sequence stopped: {e}");
    }
    let failed: Vec<&str> = checks
        .iter()
        .filter(|c| !c.passed())
        .map(|c| c.problem.as_str())
        .collect();
    if !failed.is_empty() {
        anyhow::bail!(
            "derivatives wrong in {} problem(s): {}",
            failed.len(),
            failed.join(", ")
        );
    }
    println!(
        "every term and family of {} problem(s) passes",
        checks.len()
    );
    Ok(())
}

fn check_cmd(path: &std::path::Path, scenario: Option<&std::path::Path>) -> Result<()> {
    let plan = tasks::plan::file::read_plan(path)?;
    // The scenario the plan was made from, found from the plan file (or given) and pinned by
    // its hash, with its robot, pinned too (issue 12, item 5; issue 25): the robot found from
    // the plan file, then the scenario's, which must be the same description.
    tasks::plan::file::plan_robot(&plan, path)?;
    let sc = tasks::verify::plan_scenario(&plan, path, scenario)?;
    let report = tasks::verify::check_plan(&plan, &sc)
        .with_context(|| format!("plan file `{}`", path.display()))?;
    print!("{report}");
    if !report.passed() {
        anyhow::bail!("the plan fails {} check(s)", report.violations.len());
    }
    println!("plan {} passes every check", path.display());
    Ok(())
}

fn robustness_cmd(
    variants: usize,
    seed: u64,
    out: PathBuf,
    timeout: f64,
    jobs: usize,
    only: Option<String>,
) -> Result<()> {
    use tasks::study::robustness::{record_line, run, summary_lines, Options};
    if !(timeout.is_finite() && timeout > 0.0) {
        anyhow::bail!("--timeout: is {timeout} s, expected more than 0 s");
    }
    let exe = std::env::current_exe().context("cannot find the bimanual program itself")?;
    let opts = Options {
        variants,
        seed,
        out,
        timeout: std::time::Duration::from_secs_f64(timeout),
        jobs,
        only,
        command: vec![exe.into_os_string(), "plan".into()],
    };
    let mut done = 0;
    let report = run(&opts, &mut |r| {
        done += 1;
        println!("[{done}/{variants}] {}", record_line(r));
    })?;
    println!();
    for l in summary_lines(&report.summary) {
        println!("{l}");
    }
    println!("wrote {}", opts.out.join("robustness.json").display());
    println!("wrote {}", opts.out.join("robustness.csv").display());
    Ok(())
}
