//! The pipeline that solves one problem, in named stages, each with its record in the
//! problem's `stages` (plan.json) and in `plan --timings` (issue 23):
//!
//! - a final posture problem ([`Planner::solve_final`]): `turns` (a hand that starts far from
//!   the target's orientation is turned towards it in steps), `relaxation` (the search on the
//!   smooth relaxation, [`crate::terms::setting::ArmSetting::inscribed`]), `exact` (the problem
//!   itself from the relaxation's answer), `fallback` (the problem from its own start, when the
//!   relaxation or the exact stage did not succeed);
//! - a bounce problem ([`Planner::solve_bounce`]; the joint ones in `both.rs`): the same
//!   `relaxation`, `exact` (a multistart) and `fallback`, or `screening` where the settings ask
//!   for it, then `margins`: the fixed point between samples, each round solved again from the
//!   previous answer with raised margins ([`another_round`]).
//!
//! The [`Planner`] owns the pipeline: the solver, the progress and the records of what was not
//! solved; [`solve_through_relaxation`] is the relaxation-exact-fallback core that `compare`
//! also runs.

use super::margins::{
    sample_margins, BetweenSamples, SampleMargins, MARGIN_PROGRESS, MARGIN_ROUNDS,
};
use super::problems::{
    bounce_posture_with, final_posture, screen_pairs, PoseTarget, SCREEN_DISTANCE,
};
use super::{Planner, SCREEN_FEASIBILITY};
use crate::plan::{
    EvaluationsOut, FamilyOut, ProblemOut, SearchOut, StageOut, UnsolvedOut, WorkingSetOut,
};
use crate::scenario::semantics::TargetClearance;
use crate::terms::setting::ArmSetting;
use crate::PlanError;
use backends::Start;
use nlp_core::Problem;
use robot_model::N_JOINTS;

/// The plan's line per family of `p` from the model's report at a point.
pub(super) fn families_out(rep: &nlp_core::PointReport, p: &Problem) -> Vec<FamilyOut> {
    rep.families
        .iter()
        .zip(p.families())
        .map(|(f, info)| FamilyOut {
            name: f.name.clone(),
            rows: info.rows.len(),
            worst_violation: f.worst,
            min_slack: f.min_slack,
        })
        .collect()
}

/// The plan's line per objective term from the model's report at a point.
pub(super) fn terms_out(rep: &nlp_core::PointReport) -> Vec<crate::plan::TermOut> {
    rep.terms
        .iter()
        .map(|t| crate::plan::TermOut {
            name: t.name.clone(),
            value: t.value,
        })
        .collect()
}

/// Solves `p` through its relaxation `relaxed` (issue 11: the rows of the inscribed ellipsoids,
/// [`ArmSetting::inscribed`]): `search(problem, start)` (one start, several, working sets) runs
/// on the relaxation from its own start, then on `p` itself from the relaxation's answer; the
/// result is `p`'s, its time, evaluations and iterations both phases'. Without a relaxation,
/// or should it or the second phase not succeed, `search` runs on `p` from its own start.
///
/// `search` returns its answer and the solver calls it made. Each phase that ran is appended
/// to `stages` as a stage of that name ([`StageOut`]): `relaxation`, `exact` (the search on
/// `p` from the relaxation's answer, or without a relaxation from its own start), `fallback`
/// (the search on `p` from its own start after a relaxation or exact phase that did not
/// succeed). Each one's time is its result's `time_total` (that of a search that could not run
/// is measured around it), so that the result's time is the sum of `relaxation` and `exact`,
/// or that of `fallback` alone.
pub fn solve_through_relaxation<F>(
    p: &Problem,
    relaxed: Option<&Problem>,
    stages: &mut Vec<StageOut>,
    mut search: F,
) -> Result<backends::SolveResult, backends::SolverError>
where
    F: FnMut(&Problem, &Start) -> Result<(backends::SolveResult, usize), backends::SolverError>,
{
    let mut phase = |stage: &str, q: &Problem, start: &Start, stages: &mut Vec<StageOut>| {
        let started = std::time::Instant::now();
        let r = search(q, start);
        stages.push(match &r {
            Ok((r, solves)) => StageOut {
                stage: stage.to_string(),
                time_s: r.time_total.as_secs_f64(),
                solves: *solves,
                iterations: r.iterations,
                outcome: solved_or_failed(r.status.is_success()).to_string(),
            },
            Err(_) => StageOut {
                stage: stage.to_string(),
                time_s: started.elapsed().as_secs_f64(),
                solves: 1,
                iterations: None,
                outcome: "error".to_string(),
            },
        });
        r.map(|(r, _)| r)
    };
    if let Some(q) = relaxed {
        if let Ok(r1) = phase("relaxation", q, &Start::of(q), stages) {
            if r1.status.is_success() {
                let r2 = phase("exact", p, &Start::point(r1.x.clone()), stages);
                if let Ok(mut r2) = r2 {
                    if r2.status.is_success() {
                        r2.time_total += r1.time_total;
                        r2.time_in_evaluations += r1.time_in_evaluations;
                        r2.evals = r2.evals.plus(&r1.evals);
                        r2.iterations = match (r1.iterations, r2.iterations) {
                            (Some(a), Some(b)) => Some(a + b),
                            (a, b) => a.or(b),
                        };
                        return Ok(r2);
                    }
                }
            }
        }
        return phase("fallback", p, &Start::of(p), stages);
    }
    phase("exact", p, &Start::of(p), stages)
}

/// A stage's outcome for a solve that did (`solved`) or did not (`failed`) succeed.
pub(super) fn solved_or_failed(success: bool) -> &'static str {
    if success {
        "solved"
    } else {
        "failed"
    }
}

/// A stage's record in the making: the time, solver calls and iterations of its solves.
#[derive(Clone, Debug, Default)]
pub(super) struct StageEffort {
    time_s: f64,
    solves: usize,
    iterations: Option<usize>,
}

impl StageEffort {
    /// Adds one solve's time, calls and iterations.
    pub(super) fn add(&mut self, time_s: f64, solves: usize, iterations: Option<usize>) {
        self.time_s += time_s;
        self.solves += solves;
        self.iterations = match (self.iterations, iterations) {
            (Some(a), Some(b)) => Some(a + b),
            (a, b) => a.or(b),
        };
    }
    /// Adds a solve that could not run, started at `started`.
    pub(super) fn add_error(&mut self, started: std::time::Instant) {
        self.add(started.elapsed().as_secs_f64(), 1, None);
    }
    /// Adds the solves of every one of `stages`.
    pub(super) fn add_stages(&mut self, stages: &[StageOut]) {
        for s in stages {
            self.add(s.time_s, s.solves, s.iterations);
        }
    }
    /// The stage `stage` that ended with `outcome`.
    pub(super) fn done(self, stage: &str, outcome: &str) -> StageOut {
        StageOut {
            stage: stage.to_string(),
            time_s: self.time_s,
            solves: self.solves,
            iterations: self.iterations,
            outcome: outcome.to_string(),
        }
    }
}

impl Planner<'_> {
    /// Solves one problem; an unsolved problem is an error naming the worst family.
    ///
    /// With `relaxed` (the same problem with the rows of the obstacles' inscribed ellipsoids,
    /// [`ArmSetting::inscribed`]), the search (multi-start, working sets) runs on the relaxation
    /// and the problem itself is then solved from its answer; the row describes the problem
    /// itself, its time both phases. Should the relaxation or the second phase fail, the
    /// problem is searched on its own.
    ///
    /// The row's stages are `stages` (those that ran before, `turns`) and the phases of
    /// [`solve_through_relaxation`].
    pub(super) fn solve(
        &mut self,
        name: &str,
        kind: &str,
        p: &Problem,
        relaxed: Option<&Problem>,
        mut stages: Vec<StageOut>,
    ) -> Result<(Vec<f64>, ProblemOut), PlanError> {
        self.progress.start(name, p.n(), p.m());
        self.progress.problem(kind, p, relaxed);
        let mut working_set = None;
        let mut search = None;
        let r = solve_through_relaxation(p, relaxed, &mut stages, |q, start| {
            self.search(kind, q, start, &mut search, &mut working_set)
        });
        let r = r.map_err(|e| PlanError::Solver {
            problem: name.to_string(),
            message: e.to_string(),
        })?;
        let row = ProblemOut {
            stages,
            ..problem_row(name, kind, p, &r, working_set, search)
        };
        self.current.push(row.clone());
        // A solver that refuses its options has solved nothing: an option error, not an
        // unsolved problem with a worst row at the start (issue 12, item 10).
        if r.native_status.contains("Invalid_Option") {
            if !self.screened {
                self.progress.done(&row);
            }
            return Err(PlanError::Solver {
                problem: name.to_string(),
                message: format!(
                    "{} refuses its options ({}): check the scenario's [solver.{}] section",
                    self.solver.name(),
                    r.native_status,
                    self.solver.name()
                ),
            });
        }
        if r.status.is_success() {
            if !self.screened {
                self.progress.done(&row);
            }
        } else {
            let (family, violation) = r
                .report
                .as_ref()
                .and_then(|rep| rep.worst_family())
                .map(|f| (f.label.clone().unwrap_or_else(|| f.name.clone()), f.worst))
                .unwrap_or_else(|| ("-".into(), r.max_violation()));
            let status = format!("{}; {}", r.status, r.native_status);
            let u = UnsolvedOut {
                problem: name.to_string(),
                status: status.clone(),
                worst_row: family.clone(),
                violation,
            };
            self.progress.unsolved(&u);
            if !self.screened {
                self.progress.done(&row);
            }
            self.unsolved.push(u);
            let e = PlanError::Unsolved {
                problem: name.to_string(),
                status,
                family,
                violation,
            };
            self.first_unsolved.get_or_insert_with(|| e.to_string());
            if !self.keep_going {
                return Err(e);
            }
        }
        Ok((r.x, row))
    }

    /// One problem from its start: multi-start for bounce problems, working sets where the
    /// settings ask for them, else one solve. Returns the answer and the solver calls made
    /// (the starts solved, the rounds, or 1).
    pub(super) fn search(
        &mut self,
        kind: &str,
        p: &Problem,
        start: &Start,
        search: &mut Option<SearchOut>,
        working_set: &mut Option<WorkingSetOut>,
    ) -> Result<(backends::SolveResult, usize), backends::SolverError> {
        let settings = &self.sc.settings;
        if kind == "bounce" && settings.bounce_starts > 1 && !settings.working_set {
            let opts = backends::MultiStartOptions {
                starts: settings.bounce_starts,
                spread: settings.start_spread,
                threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
                // 0 bounds the objective below only when every term is non-negative
                // (built-ins, provably non-negative expressions: crate::terms::costs).
                lower_bound: crate::terms::costs::all_nonnegative(&self.sc.costs_bounce)
                    .then_some(0.0),
                ..backends::MultiStartOptions::default()
            };
            backends::solve_multistart(self.solver, p, start, &opts).map(|ms| {
                *search = Some(SearchOut {
                    starts: ms.starts.len(),
                    chosen: ms.chosen,
                    at_lower_bound: ms.at_lower_bound,
                    objectives: ms
                        .starts
                        .iter()
                        .map(|s| s.verified.then_some(s.objective))
                        .collect(),
                });
                (ms.result, ms.starts.len())
            })
        } else if settings.working_set {
            backends::solve_working_set(
                self.solver,
                p,
                start,
                &mut backends::NoObserver,
                &backends::WorkingSetOptions::default(),
            )
            .map(|w| {
                let rows = w.working_set.len();
                *working_set = Some(WorkingSetOut {
                    rounds: w.rounds.len(),
                    rows,
                });
                (w.result, w.rounds.len())
            })
        } else {
            let mut obs = self
                .progress
                .observer(p.name(), self.solver.name())
                .unwrap_or_else(|| Box::new(backends::NoObserver));
            self.solver.solve(p, start, obs.as_mut()).map(|r| (r, 1))
        }
    }

    /// Builds and solves a final posture problem, through its relaxation.
    pub(super) fn solve_final(
        &mut self,
        name: &str,
        setting: &ArmSetting,
        target: &PoseTarget,
    ) -> Result<(Vec<f64>, ProblemOut), PlanError> {
        let (robot, settings) = (&self.sc.robot, &self.sc.settings);
        let p = final_posture(name, robot, setting, target, settings)?.compile()?;
        let mut stages = Vec::new();
        let turned = self.turned_start(name, setting, target, &mut stages)?;
        let relaxed = crate::planner::problems::relaxation_settings(
            settings,
            turned.is_none() && crate::planner::problems::orientation_far(setting, target),
        );
        let mut q =
            final_posture(name, robot, &setting.inscribed(), target, &relaxed)?.compile()?;
        if let Some(x) = &turned {
            q.set_start(x)?;
        }
        self.solve(name, "final", &p, Some(&q), stages)
    }

    /// Where the hand is turned far from `target` at the start ([`orientation_far`]): the
    /// posture that reaches it through [`crate::planner::problems::turn_in_steps`], each step's pose
    /// solved without the obstacles from the previous answer, as the start of the final
    /// posture problem's relaxation; `None` when the hand is not turned far or a step is not
    /// solved (the relaxation then starts where it would, with the squared pose rows).
    ///
    /// When the hand is turned far, the steps are the stage `turns`, appended to `stages`
    /// (`solved`, or `failed` or `error` at the first step not solved); its time is that of
    /// the steps' solves, which the problem's own time does not count.
    pub(super) fn turned_start(
        &self,
        name: &str,
        setting: &ArmSetting,
        target: &PoseTarget,
        stages: &mut Vec<StageOut>,
    ) -> Result<Option<Vec<f64>>, PlanError> {
        if !crate::planner::problems::orientation_far(setting, target) {
            return Ok(None);
        }
        let (robot, settings) = (&self.sc.robot, &self.sc.settings);
        let free = setting.inscribed();
        let mut x: Option<Vec<f64>> = None;
        let mut effort = StageEffort::default();
        for t in crate::planner::problems::turn_in_steps(setting, target) {
            let mut p = final_posture(name, robot, &free, &t, settings)?.compile()?;
            if let Some(x) = &x {
                p.set_start(x)?;
            }
            let started = std::time::Instant::now();
            match self
                .solver
                .solve(&p, &Start::of(&p), &mut backends::NoObserver)
            {
                Ok(r) if r.status.is_success() => {
                    effort.add(r.time_total.as_secs_f64(), 1, r.iterations);
                    x = Some(r.x);
                }
                other => {
                    let outcome = match &other {
                        Ok(r) => {
                            effort.add(r.time_total.as_secs_f64(), 1, r.iterations);
                            "failed"
                        }
                        Err(_) => {
                            effort.add_error(started);
                            "error"
                        }
                    };
                    stages.push(effort.done("turns", outcome));
                    return Ok(None);
                }
            }
        }
        stages.push(effort.done("turns", "solved"));
        Ok(x)
    }

    /// Builds and solves a bounce problem; with `settings.screening`, with only the pairs near
    /// contact along the direct movement first, then with those near each solution added,
    /// until the solution satisfies every row of the full problem. The row returned describes
    /// the full problem at the answer (its rows, families and violation); its time and
    /// evaluations add up all the solves.
    ///
    /// Between samples (issue 11, section 3): the rows carry the margins of
    /// [`sample_margins`], first those of the direct movement (the problem's start); while the
    /// answer needs more than it was given, the margins are raised to what it needs and the
    /// problem is solved again from that answer (one start; should that fail, searched
    /// anew), at most [`MARGIN_ROUNDS`] solves in all. An answer that still needs more after
    /// the last is kept as it is: its rows hold with the margins it was given, and the plan's
    /// check at ten times the resolution judges it (`bimanual plan` refuses a plan that fails).
    pub(super) fn solve_bounce(
        &mut self,
        name: &str,
        setting: &ArmSetting,
        thetaf: &[f64; N_JOINTS],
        free_hand: bool,
        target: Option<&TargetClearance>,
    ) -> Result<(Vec<f64>, ProblemOut), PlanError> {
        let (robot, settings) = (&self.sc.robot, &self.sc.settings);
        let margins_at = |x: Option<&[f64]>| {
            sample_margins(robot, setting, thetaf, free_hand, target, settings, x)
        };
        let mut margins = margins_at(None).need;
        let was = std::mem::replace(&mut self.screened, true);
        let first = self.solve_bounce_once(name, setting, thetaf, free_hand, target, &margins);
        self.screened = was;
        let (mut x, mut row) = match first {
            Ok(v) => v,
            Err(e) => {
                if let Some(r) = self.current.last().cloned() {
                    self.progress.done(&r);
                }
                return Err(e);
            }
        };
        // The stage `margins`: its solves, and why it stopped (`None` when it did not run, the
        // first search not having solved the problem).
        let first_stages = row.stages.clone();
        let mut effort = StageEffort::default();
        let mut stopped = None;
        let (mut solves, mut last_slack) = (1, f64::NEG_INFINITY);
        loop {
            if self.unsolved.last().is_some_and(|u| u.problem == name) {
                if solves > 1 {
                    stopped = Some("unsolved");
                }
                break;
            }
            if let Err(why) = another_round(
                &[margins_at(Some(&x))],
                std::slice::from_mut(&mut margins),
                solves,
                &mut last_slack,
            ) {
                stopped = Some(why);
                break;
            }
            solves += 1;
            let p = bounce_posture_with(
                name,
                robot,
                setting,
                thetaf,
                free_hand,
                target,
                settings,
                None,
                Some(&margins),
            )?
            .compile()?;
            (x, row) = match self.resolve_from(name, &p, &x, &row, &mut effort) {
                Some(next) => next,
                None => {
                    // Searched anew with the raised margins.
                    let earlier = self.current.pop().unwrap_or_else(|| row.clone());
                    let was = std::mem::replace(&mut self.screened, true);
                    let again =
                        self.solve_bounce_once(name, setting, thetaf, free_hand, target, &margins);
                    self.screened = was;
                    let (x, again) = match again {
                        Ok(v) => v,
                        Err(e) => {
                            // The new search's row, if it has one, as the problem's record.
                            if let Some(r) = self.current.last_mut().filter(|r| r.name == name) {
                                effort.add_stages(&r.stages);
                                r.stages = first_stages.clone();
                                r.stages.push(effort.done("margins", "unsolved"));
                            }
                            if let Some(r) = self.current.last().cloned() {
                                self.progress.done(&r);
                            }
                            return Err(e);
                        }
                    };
                    effort.add_stages(&again.stages);
                    let row = add_effort(again, &earlier);
                    if let Some(last) = self.current.last_mut() {
                        *last = row.clone();
                    }
                    (x, row)
                }
            };
        }
        row.stages = first_stages;
        if let Some(why) = stopped {
            row.stages.push(effort.done("margins", why));
        }
        if let Some(last) = self.current.last_mut().filter(|r| r.name == name) {
            *last = row.clone();
        }
        self.progress.done(&row);
        Ok((x, row))
    }

    /// Solves bounce problem `p` again from `x` (one start), after its margins between samples
    /// were raised. The problem's row in `self.current` (`row`) becomes the new solve's, with
    /// the effort of the earlier ones added and its search and working-set records kept.
    /// `None` when the solve fails; the earlier row then stays. The solve, failed or not, is
    /// added to `margins`, the stage it belongs to.
    pub(super) fn resolve_from(
        &mut self,
        name: &str,
        p: &Problem,
        x: &[f64],
        row: &ProblemOut,
        margins: &mut StageEffort,
    ) -> Option<(Vec<f64>, ProblemOut)> {
        let started = std::time::Instant::now();
        let r = self
            .solver
            .solve(p, &Start::point(x.to_vec()), &mut backends::NoObserver);
        match &r {
            Ok(r) => margins.add(r.time_total.as_secs_f64(), 1, r.iterations),
            Err(_) => margins.add_error(started),
        }
        let r = r.ok().filter(|r| r.status.is_success())?;
        let earlier = self.current.pop().unwrap_or_else(|| row.clone());
        let out = problem_row(
            name,
            "bounce",
            p,
            &r,
            earlier.working_set,
            earlier.search.clone(),
        );
        let next = add_effort(out, &earlier);
        self.current.push(next.clone());
        Some((r.x, next))
    }

    /// One search of a bounce problem with the between-samples `margins`: through its
    /// relaxation, or with `settings.screening`, by screened pairs.
    pub(super) fn solve_bounce_once(
        &mut self,
        name: &str,
        setting: &ArmSetting,
        thetaf: &[f64; N_JOINTS],
        free_hand: bool,
        target: Option<&TargetClearance>,
        margins: &SampleMargins,
    ) -> Result<(Vec<f64>, ProblemOut), PlanError> {
        let (robot, settings) = (&self.sc.robot, &self.sc.settings);
        let full = bounce_posture_with(
            name,
            robot,
            setting,
            thetaf,
            free_hand,
            target,
            settings,
            None,
            Some(margins),
        )?
        .compile()?;
        if !settings.screening {
            let relaxed = bounce_posture_with(
                name,
                robot,
                &setting.inscribed(),
                thetaf,
                free_hand,
                target,
                settings,
                None,
                Some(margins),
            )?
            .compile()?;
            return self.solve(name, "bounce", &full, Some(&relaxed), Vec::new());
        }
        let start = full.start().to_vec();
        let mut pairs = screen_pairs(
            setting,
            thetaf,
            free_hand,
            settings,
            &start,
            SCREEN_DISTANCE,
        );
        let (mut time, mut time_eval, mut iterations) = (0.0, 0.0, None);
        let mut evaluations: Option<EvaluationsOut> = None;
        // The stage `screening`: every screened solve, ending as the last one did.
        let mut screening = StageEffort::default();
        loop {
            let p = bounce_posture_with(
                name,
                robot,
                setting,
                thetaf,
                free_hand,
                target,
                settings,
                Some(&pairs),
                Some(margins),
            )?
            .compile()?;
            let was = std::mem::replace(&mut self.screened, true);
            let solved = self.solve(name, "bounce", &p, None, Vec::new());
            self.screened = was;
            let (x, row) = solved?;
            // The row of the whole problem replaces those of the screened solves.
            self.current.pop();
            screening.add_stages(&row.stages);
            let outcome = row
                .stages
                .last()
                .map_or_else(|| "solved".to_string(), |s| s.outcome.clone());
            time += row.time_s;
            time_eval += row.time_eval_s;
            evaluations = match (evaluations, row.evaluations) {
                (Some(a), Some(b)) => Some(a.plus(&b)),
                (a, b) => a.or(b),
            };
            iterations = match (iterations, row.iterations) {
                (Some(a), Some(b)) => Some(a + b),
                (a, b) => a.or(b),
            };
            let rep = full.report(&x, None).map_err(|e| PlanError::Solver {
                problem: name.to_string(),
                message: e.to_string(),
            })?;
            if rep.max_violation > SCREEN_FEASIBILITY {
                let near = screen_pairs(setting, thetaf, free_hand, settings, &x, SCREEN_DISTANCE);
                if pairs.union(&near) {
                    continue;
                }
                // Unreachable in practice: a violated pair is near, and a kept row violated
                // would have failed the solve.
                let (family, violation) = rep
                    .worst_family()
                    .map(|f| (f.label.clone().unwrap_or_else(|| f.name.clone()), f.worst))
                    .unwrap_or_else(|| ("-".into(), rep.max_violation));
                return Err(PlanError::Unsolved {
                    problem: name.to_string(),
                    status: "screened solution violates the full problem".into(),
                    family,
                    violation,
                });
            }
            {
                let families = families_out(&rep, &full);
                let row = ProblemOut {
                    m: full.m(),
                    jacobian_nonzeros: full.jacobian_structure().0.len(),
                    iterations,
                    time_s: time,
                    time_eval_s: time_eval,
                    evaluations,
                    max_violation: rep.max_violation,
                    families,
                    terms: terms_out(&rep),
                    stages: vec![screening.done("screening", &outcome)],
                    ..row
                };
                self.current.push(row.clone());
                if !self.screened {
                    self.progress.done(&row);
                }
                return Ok((x, row));
            }
        }
    }
}

/// One round of the fixed point between samples (issue 11, section 3) after an answer whose
/// rows need `between` (one per arm of the problem): whether to solve again (`Ok`), with
/// `margins` raised to what the answer needs. It stops when every row keeps its clearance
/// between samples, when [`MARGIN_ROUNDS`] solves are spent, and when raising no longer helps:
/// the least slack gained less than [`MARGIN_PROGRESS`] since `last_slack`, or no margin grew
/// (a dip next to a given posture, which no margin moves).
///
/// `Err` says why it stops, the outcome of the stage `margins` ([`StageOut::outcome`]):
/// `settled`, `solve limit`, `no progress` or `not raised`.
pub(super) fn another_round(
    between: &[BetweenSamples],
    margins: &mut [SampleMargins],
    solves: usize,
    last_slack: &mut f64,
) -> Result<(), &'static str> {
    let slack = between
        .iter()
        .map(|b| b.slack)
        .fold(f64::INFINITY, f64::min);
    if between.iter().all(|b| b.holds()) {
        return Err("settled");
    }
    if solves == MARGIN_ROUNDS {
        return Err("solve limit");
    }
    if slack <= *last_slack + MARGIN_PROGRESS {
        return Err("no progress");
    }
    let mut raised = false;
    for (m, b) in margins.iter_mut().zip(between) {
        raised |= m.raise(&b.need);
    }
    if raised {
        *last_slack = slack;
        Ok(())
    } else {
        Err("not raised")
    }
}

/// The row of problem `p` solved as `r`, without stage records (the caller adds them).
pub(super) fn problem_row(
    name: &str,
    kind: &str,
    p: &Problem,
    r: &backends::SolveResult,
    working_set: Option<WorkingSetOut>,
    search: Option<SearchOut>,
) -> ProblemOut {
    let families = r
        .report
        .as_ref()
        .map(|rep| families_out(rep, p))
        .unwrap_or_default();
    ProblemOut {
        name: name.to_string(),
        kind: kind.to_string(),
        n: p.n(),
        m: p.m(),
        jacobian_nonzeros: p.jacobian_structure().0.len(),
        objective: r.objective(),
        status: r.status.to_string(),
        native_status: r.native_status.clone(),
        iterations: r.iterations,
        time_s: r.time_total.as_secs_f64(),
        time_eval_s: r.time_in_evaluations.as_secs_f64(),
        max_violation: r.max_violation(),
        kkt_residual: r.kkt_residual(),
        families,
        terms: r.report.as_ref().map(terms_out).unwrap_or_default(),
        x: r.x.clone(),
        working_set,
        search,
        evaluations: Some((&r.evals).into()),
        stages: Vec::new(),
    }
}

/// `row` with the time, evaluations and iterations of `earlier` solves added, and the stage
/// records of `earlier` (the caller records the stage of `row`'s solve).
pub(super) fn add_effort(row: ProblemOut, earlier: &ProblemOut) -> ProblemOut {
    ProblemOut {
        stages: earlier.stages.clone(),
        time_s: row.time_s + earlier.time_s,
        time_eval_s: row.time_eval_s + earlier.time_eval_s,
        evaluations: match (row.evaluations, earlier.evaluations) {
            (Some(a), Some(b)) => Some(a.plus(&b)),
            (a, b) => a.or(b),
        },
        iterations: match (row.iterations, earlier.iterations) {
            (Some(a), Some(b)) => Some(a + b),
            (a, b) => a.or(b),
        },
        ..row
    }
}
