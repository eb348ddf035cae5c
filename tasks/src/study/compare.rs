//! Solvers compared on the problems of a scenario (issue 14): `bimanual compare`.
//!
//! The sequence is planned with the scenario's solver (the *reference*), going on from the best
//! point found of a problem it does not solve; every problem it meets is solved by each solver
//! compared, each from the same start (the problem's own, built from the reference's earlier
//! answers; with [`CompareOptions::starts`] `> 1`, the same perturbed starts of a bounce problem
//! for every solver), so the rows compare like with like. Each (problem, solver) row is
//! reported as soon as it is known ([`Event::Row`]), each problem's summary (best objective,
//! who reached it, time ratios, distances between the answers) when its last solver is done
//! ([`Event::Problem`]); [`Report`] holds the whole run, with a summary per solver and the
//! Dolan-More performance profile ([`Report::profile`], [`profile_svg`]).

use crate::plan::TermOut;
use crate::planner::{plan_with, PlanOptions, Progress};
use crate::scenario::solver::build_solver;
use crate::scenario::Scenario;
use crate::study::regress::Tolerances;
use backends::Solver;
use nlp_core::Problem;
use serde::{Deserialize, Serialize};

/// Schema name of the JSON report.
pub const COMPARE_SCHEMA: &str = "bimanual-compare/1";

/// What to compare.
#[derive(Clone, Debug, PartialEq)]
pub struct CompareOptions {
    /// The solvers, by name (each with its `[solver.NAME]` section of the scenario).
    pub solvers: Vec<String>,
    /// Only these problems (all when empty); the sequence is planned whole all the same.
    pub problems: Vec<String>,
    /// Starts of each bounce problem per solver: 1, the problem's own; more, the same
    /// perturbed copies for every solver (`backends::solve_multistart`), the best verified
    /// optimum kept.
    pub starts: usize,
    /// Each solver plans the sequence itself instead (`--own-sequences`): its answers make the
    /// later problems' starts, a bounce problem is solved from the scenario's `bounce_starts`,
    /// and once two solvers' answers differ their later rows are of different problems.
    pub own_sequences: bool,
}

/// One (problem, solver) row.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Row {
    /// The problem.
    pub problem: String,
    /// `final` or `bounce`.
    pub kind: String,
    /// Variables.
    pub n: usize,
    /// Rows.
    pub m: usize,
    /// The solver.
    pub solver: String,
    /// Status after the model's recheck, or `not-run`.
    pub status: String,
    /// Whether it is a verified local optimum: a success after the model's recheck with the
    /// model's KKT residual at most [`Tolerances::kkt`] (1e-6), the rule of `regress` and of
    /// the bounce search.
    pub solved: bool,
    /// The model's objective at the answer.
    pub objective: Option<f64>,
    /// The model's largest violation.
    pub max_violation: Option<f64>,
    /// The model's KKT residual, where the solver gives multipliers.
    pub kkt_residual: Option<f64>,
    /// Iterations, where counted.
    pub iterations: Option<usize>,
    /// Model evaluations (all kinds).
    pub evaluations: Option<u64>,
    /// Wall time of the solve (s; of all starts with several).
    pub time_s: Option<f64>,
    /// Each cost term's value at the answer.
    pub terms: Vec<TermOut>,
    /// The answer (rad).
    pub x: Vec<f64>,
    /// Why there is no result (not available, does not take the problem, options refused).
    pub error: Option<String>,
    /// Time over the fastest solver's that solved the problem (solved rows only).
    pub time_ratio: Option<f64>,
    /// The largest joint difference (rad) from the best answer of the problem.
    pub dx_best: Option<f64>,
    /// Whether it reached the problem's best objective (within the tolerance of
    /// [`Tolerances::slack`]).
    pub reached_best: bool,
}

/// The largest joint difference between two solvers' answers of a problem.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Distance {
    /// One solver.
    pub a: String,
    /// The other.
    pub b: String,
    /// `max_j |x_a[j] - x_b[j]|` (rad).
    pub max_joint_diff: f64,
}

/// One problem's summary.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ProblemSummary {
    /// The problem.
    pub problem: String,
    /// The least objective of a solved row.
    pub best_objective: Option<f64>,
    /// The solvers that reached it (within the tolerance).
    pub best_by: Vec<String>,
    /// The fastest solver that solved it.
    pub fastest: Option<String>,
    /// Its time (s).
    pub fastest_time_s: Option<f64>,
    /// Between every two solved rows.
    pub distances: Vec<Distance>,
}

/// One solver's summary over the problems.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SolverSummary {
    /// The solver.
    pub solver: String,
    /// Problems compared.
    pub problems: usize,
    /// Problems solved.
    pub solved: usize,
    /// Problems where it reached the best objective.
    pub reached_best: usize,
    /// Its time summed over the problems it solved (s).
    pub time_s: f64,
    /// Geometric mean of its time ratios over the problems it solved.
    pub mean_time_ratio: Option<f64>,
}

/// The whole comparison.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Report {
    /// Always [`COMPARE_SCHEMA`].
    pub schema: String,
    /// The scenario's name.
    pub scenario: String,
    /// The solver the sequence was planned with.
    pub reference: String,
    /// The solvers compared, in order.
    pub solvers: Vec<String>,
    /// How each problem was started, in words.
    pub starts: String,
    /// Every problem of the reference sequence, in order (compared or not).
    pub sequence: Vec<String>,
    /// Every (problem, solver) row, in solve order.
    pub rows: Vec<Row>,
    /// Per problem.
    pub problems: Vec<ProblemSummary>,
    /// Per solver.
    pub summary: Vec<SolverSummary>,
    /// The Dolan-More performance profile: per solver, `(tau, fraction of the problems solved
    /// within tau times the fastest)` at each step.
    pub profile: Vec<(String, Vec<(f64, f64)>)>,
    /// Why the reference sequence is not a plan, if it is not (a problem not solved: the
    /// later problems start from its best point found).
    pub reference_incomplete: Option<String>,
}

/// What a comparison reports as it goes.
pub enum Event<'a> {
    /// A (problem, solver) row, as soon as it is known.
    Row(&'a Row),
    /// A problem's summary and its rows, once every solver is done with it.
    Problem(&'a ProblemSummary, &'a [Row]),
}

fn success_status(status: &str) -> bool {
    ["optimal", "acceptable", "feasible"].contains(&status)
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, |w: f64, d| if d > w || d.is_nan() { d } else { w })
}

/// The shortest time between two progress lines of [`LiveLine`]: at most five a second, the
/// "at most a few times a second" of issue 14.
pub const LIVE_INTERVAL: std::time::Duration = std::time::Duration::from_millis(200);

/// Progress of one solve on a terminal (issue 14): a line on stderr, rewritten in place at
/// most every [`LIVE_INTERVAL`], with the iteration, the objective and the infeasibility as
/// the solver reports them; erased when the solve ends. Silent when stderr is not a terminal.
pub struct LiveLine {
    label: String,
    on: bool,
    last: Option<std::time::Instant>,
    shown: bool,
}

impl LiveLine {
    /// A progress line labelled `label` (problem and solver), on when stderr is a terminal.
    pub fn new(label: String) -> Self {
        use std::io::IsTerminal;
        Self {
            label,
            on: std::io::stderr().is_terminal(),
            last: None,
            shown: false,
        }
    }
}

impl backends::Observer for LiveLine {
    fn iteration(&mut self, it: &backends::Iterate) -> std::ops::ControlFlow<()> {
        if self.on && self.last.is_none_or(|t| t.elapsed() >= LIVE_INTERVAL) {
            use std::io::Write;
            let mut e = std::io::stderr().lock();
            // A failed write only loses the line.
            let _ = write!(
                e,
                "\r\x1b[2K{}: iteration {} objective {:.6e} infeasibility {:.1e}",
                self.label, it.iteration, it.objective, it.inf_pr
            );
            let _ = e.flush();
            self.last = Some(std::time::Instant::now());
            self.shown = true;
        }
        std::ops::ControlFlow::Continue(())
    }
}

impl Drop for LiveLine {
    fn drop(&mut self) {
        if self.shown {
            use std::io::Write;
            let _ = write!(std::io::stderr().lock(), "\r\x1b[2K");
        }
    }
}

struct Runner<'a, 'b> {
    solvers: Vec<(String, Box<dyn Solver>)>,
    opts: &'a CompareOptions,
    spread: f64,
    tol: Tolerances,
    rows: Vec<Row>,
    problems: Vec<ProblemSummary>,
    sequence: Vec<String>,
    sink: &'b mut dyn FnMut(Event<'_>),
    inner: &'b mut dyn Progress,
}

impl Runner<'_, '_> {
    fn solve_one(
        &self,
        solver: &dyn Solver,
        kind: &str,
        p: &Problem,
        relaxed: Option<&Problem>,
    ) -> Result<backends::SolveResult, String> {
        if !solver.available().is_available() {
            return Err(solver.available().to_string());
        }
        // Through the relaxation, as the planner solves (issue 11).
        crate::planner::solve_through_relaxation(p, relaxed, &mut Vec::new(), |q, start| {
            if kind == "bounce" && self.opts.starts > 1 {
                let o = backends::MultiStartOptions {
                    starts: self.opts.starts,
                    spread: self.spread,
                    threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
                    ..backends::MultiStartOptions::default()
                };
                backends::solve_multistart(solver, q, start, &o).map(|m| {
                    let solves = m.starts.len();
                    (m.result, solves)
                })
            } else {
                let mut live = LiveLine::new(format!("{} {}", q.name(), solver.name()));
                solver.solve(q, start, &mut live).map(|r| (r, 1))
            }
        })
        .map_err(|e| e.to_string())
    }
}

impl Progress for Runner<'_, '_> {
    fn observer(&mut self, problem: &str, solver: &str) -> Option<Box<dyn backends::Observer>> {
        self.inner.observer(problem, solver)
    }
    fn start(&mut self, problem: &str, n: usize, m: usize) {
        self.inner.start(problem, n, m);
    }
    fn unsolved(&mut self, u: &crate::plan::UnsolvedOut) {
        self.inner.unsolved(u);
    }
    fn done(&mut self, row: &crate::plan::ProblemOut) {
        self.inner.done(row);
    }
    fn problem(&mut self, kind: &str, p: &Problem, relaxed: Option<&Problem>) {
        self.inner.problem(kind, p, relaxed);
        if !self.sequence.iter().any(|n| n == p.name()) {
            self.sequence.push(p.name().to_string());
        }
        if !self.opts.problems.is_empty() && !self.opts.problems.iter().any(|n| n == p.name()) {
            return;
        }
        let first = self.rows.len();
        for (name, s) in &self.solvers {
            let outcome = self.solve_one(s.as_ref(), kind, p, relaxed);
            let row = match outcome {
                Ok(r) => Row {
                    problem: p.name().to_string(),
                    kind: kind.to_string(),
                    n: p.n(),
                    m: p.m(),
                    solver: name.clone(),
                    status: r.status.short().to_string(),
                    solved: r.status.is_success()
                        && r.kkt_residual().is_some_and(|k| k <= self.tol.kkt),
                    objective: Some(r.objective()),
                    max_violation: Some(r.max_violation()),
                    kkt_residual: r.kkt_residual(),
                    iterations: r.iterations,
                    evaluations: Some(r.evals.calls()),
                    time_s: Some(r.time_total.as_secs_f64()),
                    terms: r
                        .report
                        .as_ref()
                        .map(|rep| {
                            rep.terms
                                .iter()
                                .map(|t| TermOut {
                                    name: t.name.clone(),
                                    value: t.value,
                                })
                                .collect()
                        })
                        .unwrap_or_default(),
                    x: r.x.clone(),
                    error: None,
                    time_ratio: None,
                    dx_best: None,
                    reached_best: false,
                },
                Err(e) => Row {
                    problem: p.name().to_string(),
                    kind: kind.to_string(),
                    n: p.n(),
                    m: p.m(),
                    solver: name.clone(),
                    status: "not-run".into(),
                    solved: false,
                    objective: None,
                    max_violation: None,
                    kkt_residual: None,
                    iterations: None,
                    evaluations: None,
                    time_s: None,
                    terms: Vec::new(),
                    x: Vec::new(),
                    error: Some(e),
                    time_ratio: None,
                    dx_best: None,
                    reached_best: false,
                },
            };
            (self.sink)(Event::Row(&row));
            self.rows.push(row);
        }
        let summary = summarise(&mut self.rows[first..], &self.tol);
        (self.sink)(Event::Problem(&summary, &self.rows[first..]));
        self.problems.push(summary);
    }
}

/// Fills the problem-level fields of one problem's rows and returns its summary.
fn summarise(rows: &mut [Row], tol: &Tolerances) -> ProblemSummary {
    let solved: Vec<usize> = (0..rows.len()).filter(|&i| rows[i].solved).collect();
    let best = solved
        .iter()
        .filter_map(|&i| rows[i].objective)
        .fold(None, |b: Option<f64>, f| Some(b.map_or(f, |b| b.min(f))));
    let fastest = solved
        .iter()
        .filter_map(|&i| rows[i].time_s.map(|t| (i, t)))
        .fold(None, |b: Option<(usize, f64)>, (i, t)| match b {
            Some((_, bt)) if bt <= t => b,
            _ => Some((i, t)),
        });
    let best_row = solved
        .iter()
        .copied()
        .find(|&i| rows[i].objective == best && best.is_some());
    let best_x = best_row.map(|i| rows[i].x.clone());
    let mut best_by = Vec::new();
    for &i in &solved {
        let r = &mut rows[i];
        if let (Some(b), Some(f)) = (best, r.objective) {
            r.reached_best = f <= b + tol.slack(b);
            if r.reached_best {
                best_by.push(r.solver.clone());
            }
        }
        if let (Some((_, t0)), Some(t)) = (fastest, r.time_s) {
            r.time_ratio = Some(if t0 > 0.0 { t / t0 } else { 1.0 });
        }
        if let Some(bx) = &best_x {
            r.dx_best = Some(max_diff(&r.x, bx));
        }
    }
    let mut distances = Vec::new();
    for (k, &i) in solved.iter().enumerate() {
        for &j in &solved[k + 1..] {
            distances.push(Distance {
                a: rows[i].solver.clone(),
                b: rows[j].solver.clone(),
                max_joint_diff: max_diff(&rows[i].x, &rows[j].x),
            });
        }
    }
    ProblemSummary {
        problem: rows.first().map(|r| r.problem.clone()).unwrap_or_default(),
        best_objective: best,
        best_by,
        fastest: fastest.map(|(i, _)| rows[i].solver.clone()),
        fastest_time_s: fastest.map(|(_, t)| t),
        distances,
    }
}

/// The Dolan-More performance profile of the rows (Dolan and More, *Benchmarking optimization
/// software with performance profiles*, Math. Program. 91, 2002): for solver `s`,
/// `rho_s(tau)` is the fraction of the problems on which `s` solved the problem within `tau`
/// times the time of the fastest solver on it (a problem it did not solve counts as never).
/// Returned as the steps `(tau, rho)` per solver, from `tau = 1`.
pub fn profile(rows: &[Row], solvers: &[String]) -> Vec<(String, Vec<(f64, f64)>)> {
    let mut problems: Vec<&str> = Vec::new();
    for r in rows {
        if !problems.contains(&r.problem.as_str()) {
            problems.push(&r.problem);
        }
    }
    let np = problems.len().max(1) as f64;
    solvers
        .iter()
        .map(|s| {
            let mut ratios: Vec<f64> = rows
                .iter()
                .filter(|r| &r.solver == s && r.solved)
                .filter_map(|r| r.time_ratio)
                .collect();
            ratios.sort_by(f64::total_cmp);
            let mut steps = vec![(1.0, 0.0)];
            for (k, &t) in ratios.iter().enumerate() {
                let rho = (k + 1) as f64 / np;
                match steps.last_mut() {
                    Some(last) if last.0 == t.max(1.0) => last.1 = rho,
                    _ => steps.push((t.max(1.0), rho)),
                }
            }
            (s.clone(), steps)
        })
        .collect()
}

/// Runs the comparison of `opts` on `sc`: plans the sequence with the scenario's solver and
/// compares on every problem it meets; `sink` receives each row and each problem's summary
/// as soon as they are known; `inner` the planner's own progress.
pub fn run(
    sc: &Scenario,
    opts: &CompareOptions,
    inner: &mut dyn Progress,
    sink: &mut dyn FnMut(Event<'_>),
) -> Result<Report, crate::scenario::solver::SetupError> {
    let reference = build_solver(&sc.solver, None)?;
    let mut solvers = Vec::new();
    for name in &opts.solvers {
        // A solver unknown by name is an error at once; its options are checked here too.
        let s = build_solver(&sc.solver, Some(name))?;
        solvers.push((name.clone(), s));
    }
    if opts.own_sequences {
        return Ok(own_sequences(sc, opts, solvers, inner, sink));
    }
    let mut runner = Runner {
        solvers,
        opts,
        spread: sc.settings.start_spread,
        tol: Tolerances::default(),
        rows: Vec::new(),
        problems: Vec::new(),
        sequence: Vec::new(),
        sink,
        inner,
    };
    let planned = plan_with(
        sc,
        reference.as_ref(),
        &mut runner,
        &PlanOptions { keep_going: true },
    );
    let reference_incomplete = planned
        .error
        .as_ref()
        .map(|e| e.to_string())
        .or_else(|| planned.plan.incomplete.as_ref().map(|i| i.reason.clone()));
    let rows = runner.rows;
    let summary = summaries(&rows, &opts.solvers);
    let starts = if opts.starts > 1 {
        format!(
            "every solver solves each problem from the same start: the problem's own, made from the answers of the reference solver `{}` before it; each bounce problem from the same {} starts (its own and perturbed copies), the best verified optimum kept",
            reference.name(),
            opts.starts
        )
    } else {
        format!(
            "every solver solves each problem once from the same start: the problem's own, made from the answers of the reference solver `{}` before it",
            reference.name()
        )
    };
    Ok(Report {
        schema: COMPARE_SCHEMA.into(),
        scenario: sc.name.clone(),
        reference: reference.name().to_string(),
        solvers: opts.solvers.clone(),
        starts,
        profile: profile(&rows, &opts.solvers),
        sequence: runner.sequence,
        rows,
        problems: runner.problems,
        summary,
        reference_incomplete,
    })
}

/// Per solver: problems, solved, best reached, time, geometric mean of the time ratios.
fn summaries(rows: &[Row], solvers: &[String]) -> Vec<SolverSummary> {
    solvers
        .iter()
        .map(|s| {
            let mine: Vec<&Row> = rows.iter().filter(|r| &r.solver == s).collect();
            let solved: Vec<&&Row> = mine.iter().filter(|r| r.solved).collect();
            let logs: Vec<f64> = solved
                .iter()
                .filter_map(|r| r.time_ratio)
                .map(f64::ln)
                .collect();
            SolverSummary {
                solver: s.clone(),
                problems: mine.len(),
                solved: solved.len(),
                reached_best: mine.iter().filter(|r| r.reached_best).count(),
                time_s: solved.iter().filter_map(|r| r.time_s).sum(),
                mean_time_ratio: (!logs.is_empty())
                    .then(|| (logs.iter().sum::<f64>() / logs.len() as f64).exp()),
            }
        })
        .collect()
}

/// Collects the rows of each solver's own sequence ([`CompareOptions::own_sequences`]).
struct OwnRunner<'a, 'b> {
    solver: String,
    tol: Tolerances,
    rows: &'a mut Vec<Row>,
    sink: &'a mut dyn FnMut(Event<'_>),
    inner: &'b mut dyn Progress,
}

impl Progress for OwnRunner<'_, '_> {
    fn observer(&mut self, problem: &str, solver: &str) -> Option<Box<dyn backends::Observer>> {
        self.inner.observer(problem, solver)
    }
    fn start(&mut self, problem: &str, n: usize, m: usize) {
        self.inner.start(problem, n, m);
    }
    fn unsolved(&mut self, u: &crate::plan::UnsolvedOut) {
        self.inner.unsolved(u);
    }
    fn problem(&mut self, kind: &str, p: &Problem, relaxed: Option<&Problem>) {
        self.inner.problem(kind, p, relaxed);
    }
    fn done(&mut self, r: &crate::plan::ProblemOut) {
        self.inner.done(r);
        let e = r
            .evaluations
            .map(|e| e.f.calls + e.grad.calls + e.g.calls + e.jac.calls + e.hess.calls);
        let row = Row {
            problem: r.name.clone(),
            kind: r.kind.clone(),
            n: r.n,
            m: r.m,
            solver: self.solver.clone(),
            status: r.status.clone(),
            solved: success_status(&r.status) && r.kkt_residual.is_some_and(|k| k <= self.tol.kkt),
            objective: Some(r.objective),
            max_violation: Some(r.max_violation),
            kkt_residual: r.kkt_residual,
            iterations: r.iterations,
            evaluations: e,
            time_s: Some(r.time_s),
            terms: r.terms.clone(),
            x: r.x.clone(),
            error: None,
            time_ratio: None,
            dx_best: None,
            reached_best: false,
        };
        (self.sink)(Event::Row(&row));
        self.rows.push(row);
    }
}

/// [`run`] with every solver planning its own sequence; the problems' summaries come once
/// every sequence is planned.
fn own_sequences(
    sc: &Scenario,
    opts: &CompareOptions,
    solvers: Vec<(String, Box<dyn Solver>)>,
    inner: &mut dyn Progress,
    sink: &mut dyn FnMut(Event<'_>),
) -> Report {
    let tol = Tolerances::default();
    let mut rows: Vec<Row> = Vec::new();
    let mut incomplete = Vec::new();
    for (name, s) in &solvers {
        let mut r = OwnRunner {
            solver: name.clone(),
            tol: tol.clone(),
            rows: &mut rows,
            sink: &mut *sink,
            inner: &mut *inner,
        };
        let planned = plan_with(sc, s.as_ref(), &mut r, &PlanOptions { keep_going: true });
        if let Some(why) = planned
            .error
            .map(|e| e.to_string())
            .or_else(|| planned.plan.incomplete.map(|i| i.reason))
        {
            incomplete.push(format!("{name}: {why}"));
        }
    }
    let mut sequence: Vec<String> = Vec::new();
    for r in &rows {
        if !sequence.contains(&r.problem) {
            sequence.push(r.problem.clone());
        }
    }
    rows.retain(|r| opts.problems.is_empty() || opts.problems.contains(&r.problem));
    // Grouped by problem, in sequence order, each problem's rows in solver order.
    let mut grouped: Vec<Row> = Vec::new();
    let mut problems = Vec::new();
    for name in &sequence {
        let first = grouped.len();
        grouped.extend(rows.iter().filter(|r| &r.problem == name).cloned());
        if grouped.len() == first {
            continue;
        }
        let summary = summarise(&mut grouped[first..], &tol);
        sink(Event::Problem(&summary, &grouped[first..]));
        problems.push(summary);
    }
    Report {
        schema: COMPARE_SCHEMA.into(),
        scenario: sc.name.clone(),
        reference: String::new(),
        solvers: opts.solvers.clone(),
        starts: format!(
            "each solver plans the sequence itself: its own answers make the later problems' starts, each bounce problem from the scenario's {} start(s); once two solvers' answers differ, their later rows are of different problems",
            sc.settings.bounce_starts
        ),
        profile: profile(&grouped, &opts.solvers),
        summary: summaries(&grouped, &opts.solvers),
        sequence,
        rows: grouped,
        problems,
        reference_incomplete: (!incomplete.is_empty()).then(|| incomplete.join("; ")),
    }
}

/// The header of [`row_line`].
pub fn row_header() -> String {
    format!(
        "{:<8} {:<12} {:<14} {:>16} {:>9} {:>9} {:>6} {:>7} {:>9}",
        "problem", "solver", "status", "objective", "max_viol", "kkt", "iter", "evals", "time_s"
    )
}

/// A row's line, printed as soon as it is known.
pub fn row_line(r: &Row) -> String {
    let f = |v: Option<f64>, p: usize| v.map_or_else(|| "-".to_string(), |v| format!("{v:.p$e}"));
    format!(
        "{:<8} {:<12} {:<14} {:>16} {:>9} {:>9} {:>6} {:>7} {:>9}",
        r.problem,
        r.solver,
        r.status,
        r.objective
            .map_or_else(|| "-".to_string(), |v| format!("{v:.10}")),
        f(r.max_violation, 1),
        f(r.kkt_residual, 1),
        r.iterations.map_or("-".into(), |i| i.to_string()),
        r.evaluations.map_or("-".into(), |i| i.to_string()),
        r.time_s.map_or("-".into(), |t| format!("{t:.3}")),
    )
}

/// A problem's summary lines: the best objective and who reached it, the fastest, each
/// solver's time ratio and distance from the best answer, and the terms where the objective
/// has several or the solvers' terms differ.
pub fn problem_lines(s: &ProblemSummary, rows: &[Row]) -> Vec<String> {
    let mut out = Vec::new();
    match s.best_objective {
        Some(b) => out.push(format!(
            "  {}: best {b:.10} by {}; fastest {} ({:.3} s)",
            s.problem,
            s.best_by.join(", "),
            s.fastest.as_deref().unwrap_or("-"),
            s.fastest_time_s.unwrap_or(f64::NAN)
        )),
        None => out.push(format!("  {}: no solver solved it", s.problem)),
    }
    let parts: Vec<String> = rows
        .iter()
        .filter(|r| r.solved)
        .map(|r| {
            format!(
                "{} x{:.2} |dx| {:.1e}{}",
                r.solver,
                r.time_ratio.unwrap_or(f64::NAN),
                r.dx_best.unwrap_or(f64::NAN),
                if r.reached_best {
                    ""
                } else {
                    " (not the best)"
                }
            )
        })
        .collect();
    if !parts.is_empty() {
        out.push(format!(
            "    time / fastest and largest joint difference from the best answer (rad): {}",
            parts.join("; ")
        ));
    }
    let several = rows.iter().any(|r| r.terms.len() > 1);
    if several {
        for r in rows.iter().filter(|r| !r.terms.is_empty()) {
            let t: Vec<String> = r
                .terms
                .iter()
                .map(|t| format!("{} {:.8}", t.name, t.value))
                .collect();
            out.push(format!("    terms {}: {}", r.solver, t.join(", ")));
        }
    }
    for r in rows
        .iter()
        .filter(|r| !r.solved && success_status(&r.status))
    {
        out.push(format!(
            "    {}: {} but not verified: KKT residual {} above {:.0e}, so not counted as solved",
            r.solver,
            r.status,
            r.kkt_residual
                .map_or_else(|| "unknown".to_string(), |k| format!("{k:.1e}")),
            Tolerances::default().kkt
        ));
    }
    for r in rows.iter().filter(|r| r.error.is_some()) {
        out.push(format!(
            "    {}: not run: {}",
            r.solver,
            r.error.as_deref().unwrap_or("")
        ));
    }
    out
}

/// The summary lines: per solver, problems solved, best reached, total time and the geometric
/// mean of its time ratios.
pub fn summary_lines(rep: &Report) -> Vec<String> {
    let mut out = vec![format!(
        "{:<12} {:>8} {:>12} {:>10} {:>16}",
        "solver", "solved", "reached best", "time_s", "mean time ratio"
    )];
    for s in &rep.summary {
        out.push(format!(
            "{:<12} {:>8} {:>12} {:>10.3} {:>16}",
            s.solver,
            format!("{}/{}", s.solved, s.problems),
            format!("{}/{}", s.reached_best, s.problems),
            s.time_s,
            s.mean_time_ratio
                .map_or_else(|| "-".to_string(), |m| format!("{m:.2}"))
        ));
    }
    out
}

/// The rows as CSV: one line per (problem, solver), the terms as `name=value` joined by `;`.
pub fn csv(rep: &Report) -> String {
    let mut s = String::from(
        "problem,kind,n,m,solver,status,solved,objective,max_violation,kkt_residual,iterations,evaluations,time_s,time_ratio,dx_best,reached_best,terms,error\n",
    );
    let o = |v: Option<f64>| v.map_or_else(String::new, |v| format!("{v:e}"));
    let q = |t: &str| format!("\"{}\"", t.replace('"', "\"\""));
    for r in &rep.rows {
        let terms: Vec<String> = r
            .terms
            .iter()
            .map(|t| format!("{}={:e}", t.name, t.value))
            .collect();
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            r.problem,
            r.kind,
            r.n,
            r.m,
            r.solver,
            r.status,
            r.solved,
            o(r.objective),
            o(r.max_violation),
            o(r.kkt_residual),
            r.iterations.map_or_else(String::new, |i| i.to_string()),
            r.evaluations.map_or_else(String::new, |i| i.to_string()),
            o(r.time_s),
            o(r.time_ratio),
            o(r.dx_best),
            r.reached_best,
            q(&terms.join(";")),
            q(r.error.as_deref().unwrap_or("")),
        ));
    }
    s
}

/// The performance profile as an SVG document: `rho_s(tau)` against `log2 tau`, one step line
/// per solver.
pub fn profile_svg(rep: &Report) -> Result<String, String> {
    use plotters::prelude::*;
    let font = "sans-serif";
    let tau_max = rep
        .profile
        .iter()
        .flat_map(|(_, s)| s.iter().map(|p| p.0))
        .fold(2.0_f64, f64::max);
    let x_max = tau_max.log2() * 1.1;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (800, 500)).into_drawing_area();
        let e = |e: &dyn std::fmt::Display| e.to_string();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!(
                    "{}: performance profile ({} problems)",
                    rep.scenario,
                    rep.problems.len()
                ),
                (font, 20),
            )
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..x_max, 0.0..1.05)
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc("log2(tau): time within tau times the fastest")
            .y_desc("fraction of problems solved")
            .label_style((font, 13))
            .axis_desc_style((font, 15))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|x| e(&x))?;
        for (k, (name, steps)) in rep.profile.iter().enumerate() {
            let colour = Palette99::pick(k).to_rgba();
            let mut pts = Vec::new();
            for (i, &(tau, rho)) in steps.iter().enumerate() {
                let x = tau.log2();
                if i > 0 {
                    pts.push((x, steps[i - 1].1));
                }
                pts.push((x, rho));
            }
            if let Some(&(_, rho)) = steps.last() {
                pts.push((x_max, rho));
            }
            chart
                .draw_series(LineSeries::new(pts, colour.stroke_width(2)))
                .map_err(|x| e(&x))?
                .label(name.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .label_font((font, 14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::LowerRight)
            .draw()
            .map_err(|x| e(&x))?;
        root.present().map_err(|x| e(&x))?;
    }
    Ok(svg)
}
