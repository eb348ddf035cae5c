//! The sequence planner: movements one after another, each arm starting where its previous
//! movement ended, the idle arm at rest in the other-arm rows, and held objects moving with
//! their hands, so that the scene changes along the sequence.

use crate::plan::{
    CarriedOut, EvaluationsOut, FamilyOut, HeldBoxOut, HeldCylinderOut, IncompleteOut, MovementOut,
    ObjectOut, Plan, ProblemOut, SearchOut, SegmentOut, SettingsOut, StageOut, TargetOut,
    UnsolvedOut, WorkingSetOut, SCHEMA,
};
use crate::planner::margins::{
    sample_margins, BetweenSamples, SampleMargins, MARGIN_PROGRESS, MARGIN_ROUNDS,
};
use crate::planner::problems::{
    bounce_posture_with, final_posture, screen_pairs, PoseTarget, SCREEN_DISTANCE,
};
use crate::scenario::semantics::{rests_on, TargetClearance, BOX_SPHERES};
use crate::scenario::{Grip, MovementSpec, Scenario, SceneObject};
use crate::terms::setting::{ArmSetting, Obstacle, OtherArm};
use crate::PlanError;
use backends::{Solver, Start};
use nlp_core::Problem;
use robot_model::{Arm, CarriedObject, Frame, HeldShape, N_JOINTS};

mod both;
pub mod families;
mod kinds;
pub mod margins;
pub mod problems;
pub mod toy_vehicle;

/// The most spheres a carried cylinder is covered with (issue 11: the count in 1..=this with the
/// smallest largest excess, [`CarriedObject::covering`]; the cap is the expression
/// vocabulary's `object1..object5`). aros-facts.md's model, "the carried column as 5 spheres
/// of radius 45 on its axis", lies inside the column (12.6 mm short of its surface between two
/// spheres); the covering contains it.
const CARRIED_SPHERES: usize = crate::terms::expr::MAX_OBJECT_SPHERES;

/// A screened solution is accepted when no row of the full problem is violated by more than
/// this (the backends' default feasibility tolerance of their recheck).
const SCREEN_FEASIBILITY: f64 = 1e-6;

/// Who holds an object.
#[derive(Clone, Debug)]
struct Hold {
    arm: Arm,
    grip: Grip,
    spheres: CarriedObject,
}

#[derive(Clone, Debug)]
struct ObjectState {
    object: SceneObject,
    holds: Vec<Hold>,
    /// The arm that placed it, while that arm has not moved since (its fingers touch it).
    placed_by: Option<Arm>,
}

/// The state of the world between movements.
#[derive(Clone, Debug)]
struct World {
    posture: [[f64; N_JOINTS]; 2],
    objects: Vec<ObjectState>,
}

fn slot(arm: Arm) -> usize {
    match arm {
        Arm::Right => 0,
        Arm::Left => 1,
    }
}

fn other(arm: Arm) -> Arm {
    match arm {
        Arm::Right => Arm::Left,
        Arm::Left => Arm::Right,
    }
}

/// Receives progress while a plan is made.
pub trait Progress {
    /// A problem is about to be solved.
    fn start(&mut self, _problem: &str, _n: usize, _m: usize) {}
    /// The problem itself, before the planner's solver solves it (for running other solvers on
    /// the same problem), with the relaxation the planner solves it through
    /// ([`solve_through_relaxation`]).
    fn problem(&mut self, _kind: &str, _p: &Problem, _relaxed: Option<&Problem>) {}
    /// A problem was not solved (called just before [`Progress::done`]): how, and its worst
    /// row at the best point found.
    fn unsolved(&mut self, _u: &UnsolvedOut) {}
    /// A problem was solved (or not: its row's status says).
    fn done(&mut self, _row: &ProblemOut) {}
    /// An observer of the planner's solve of `problem` by `solver` about to start (progress
    /// inside a long solve, issue 14), if any; not asked for multistart solves.
    fn observer(&mut self, _problem: &str, _solver: &str) -> Option<Box<dyn backends::Observer>> {
        None
    }
}

/// Progress that says nothing.
pub struct Quiet;
impl Progress for Quiet {}

fn object_out(o: &SceneObject) -> ObjectOut {
    ObjectOut {
        name: o.name.clone(),
        shape: o.shape.kind.name().to_string(),
        centre: o.shape.centre,
        half_extents: o.shape.kind.half_extents(),
        euler: o.shape.euler,
    }
}

fn carried_out(name: &str, h: &Hold) -> CarriedOut {
    CarriedOut {
        object: name.to_string(),
        arm: h.arm.key().to_string(),
        local_centres: h.spheres.local_centres(),
        radius: h.spheres.radius,
        cylinder: match h.spheres.shape {
            HeldShape::Cylinder {
                radius,
                half_height,
                ..
            } => Some(HeldCylinderOut {
                centre: h.spheres.centre,
                axis: h.spheres.axis,
                radius,
                half_height,
            }),
            HeldShape::Box { .. } => None,
        },
        held_box: match h.spheres.shape {
            HeldShape::Box { half, .. } => Some(HeldBoxOut {
                centre: h.spheres.centre,
                axes: h.spheres.local_axes(),
                half,
            }),
            HeldShape::Cylinder { .. } => None,
        },
    }
}

struct Planner<'a> {
    sc: &'a Scenario,
    solver: &'a dyn Solver,
    progress: &'a mut dyn Progress,
    /// Go on from the best point found of a problem not solved (issue 14).
    keep_going: bool,
    /// Every problem not solved so far, and the first one's message.
    unsolved: Vec<UnsolvedOut>,
    first_unsolved: Option<String>,
    /// The rows of the movement being planned, for the record of a run that stops in it.
    current: Vec<ProblemOut>,
    /// Inside a screened bounce problem or the between-samples rounds of one: the solves of
    /// its parts are not reported as done (the whole problem's row is).
    screened: bool,
}

impl World {
    fn find(&self, name: &str) -> Option<usize> {
        self.objects.iter().position(|o| o.object.name == name)
    }
    /// The object named `name`, or the error of movement `movement` naming one the scene lacks.
    fn object(&self, name: &str, movement: usize) -> Result<usize, PlanError> {
        self.find(name).ok_or_else(|| PlanError::UnknownObject {
            movement,
            object: name.to_string(),
        })
    }
    fn held_by(&self, arm: Arm) -> Vec<usize> {
        (0..self.objects.len())
            .filter(|&i| self.objects[i].holds.iter().any(|h| h.arm == arm))
            .collect()
    }
    fn hold(&self, i: usize, arm: Arm) -> Option<&Hold> {
        self.objects[i].holds.iter().find(|h| h.arm == arm)
    }
    /// How `arm` holds object `i`, or the error of movement `movement` carrying what it does
    /// not hold.
    fn held(&self, i: usize, arm: Arm, movement: usize) -> Result<Hold, PlanError> {
        self.hold(i, arm)
            .cloned()
            .ok_or_else(|| PlanError::NotHeld {
                movement,
                object: self.objects[i].object.name.clone(),
                arm: arm.key(),
            })
    }
}

/// The plan's line per family of `p` from the model's report at a point.
fn families_out(rep: &nlp_core::PointReport, p: &Problem) -> Vec<FamilyOut> {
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
fn terms_out(rep: &nlp_core::PointReport) -> Vec<crate::plan::TermOut> {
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
fn solved_or_failed(success: bool) -> &'static str {
    if success {
        "solved"
    } else {
        "failed"
    }
}

/// A stage's record in the making: the time, solver calls and iterations of its solves.
#[derive(Clone, Debug, Default)]
struct StageEffort {
    time_s: f64,
    solves: usize,
    iterations: Option<usize>,
}

impl StageEffort {
    /// Adds one solve's time, calls and iterations.
    fn add(&mut self, time_s: f64, solves: usize, iterations: Option<usize>) {
        self.time_s += time_s;
        self.solves += solves;
        self.iterations = match (self.iterations, iterations) {
            (Some(a), Some(b)) => Some(a + b),
            (a, b) => a.or(b),
        };
    }
    /// Adds a solve that could not run, started at `started`.
    fn add_error(&mut self, started: std::time::Instant) {
        self.add(started.elapsed().as_secs_f64(), 1, None);
    }
    /// Adds the solves of every one of `stages`.
    fn add_stages(&mut self, stages: &[StageOut]) {
        for s in stages {
            self.add(s.time_s, s.solves, s.iterations);
        }
    }
    /// The stage `stage` that ended with `outcome`.
    fn done(self, stage: &str, outcome: &str) -> StageOut {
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
    fn solve(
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
    fn search(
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
    fn solve_final(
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
    fn turned_start(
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
    fn solve_bounce(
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
    fn resolve_from(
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
    fn solve_bounce_once(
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

    /// The setting of the moving arm in `world`: obstacles (objects nobody holds, minus
    /// `skip`), the idle arm with what it holds (minus `skip`), what the moving arm holds.
    fn setting(
        &self,
        world: &World,
        arm: Arm,
        skip: &[usize],
        costs: &[crate::terms::costs::CostUse],
    ) -> ArmSetting {
        let robot = &self.sc.robot;
        // What the moving arm holds, where it is now: an object it rests on is its support.
        let held_now = world.held_by(arm).into_iter().find_map(|i| {
            world.hold(i, arm).map(|h| {
                let f7 = robot.arm(arm).forward(&world.posture[slot(arm)]).frames[7];
                h.spheres.solid(&f7)
            })
        });
        let obstacles = world
            .objects
            .iter()
            .enumerate()
            .filter(|(i, o)| o.holds.is_empty() && !skip.contains(i))
            .map(|(_, o)| Obstacle {
                name: o.object.name.clone(),
                shape: o.object.shape.clone(),
                exempt_carried: false,
                carried_rests: held_now
                    .as_ref()
                    .is_some_and(|h| rests_on(h, &o.object.shape)),
            })
            .collect();
        let idle = other(arm);
        let idle_model = robot.arm(idle);
        let q = world.posture[slot(idle)];
        let mut spheres: Vec<[f64; 3]> = idle_model.sphere_centres(&q).to_vec();
        let mut radii = idle_model.sphere_radii().to_vec();
        let frame7 = idle_model.forward(&q).frames[7];
        for i in world.held_by(idle) {
            if skip.contains(&i) {
                continue;
            }
            if let Some(h) = world.hold(i, idle) {
                spheres.extend(h.spheres.sphere_centres(&frame7));
                radii.extend(std::iter::repeat_n(h.spheres.radius, h.spheres.count));
            }
        }
        let carried = world
            .held_by(arm)
            .into_iter()
            .find_map(|i| world.hold(i, arm).map(|h| h.spheres.clone()));
        ArmSetting {
            arm: robot.arm(arm).clone(),
            theta0: world.posture[slot(arm)],
            carried,
            obstacles,
            other: OtherArm { spheres, radii },
            costs: costs.to_vec(),
            relaxed: false,
        }
    }

    /// The pose the hand must reach to hold `obj` with `grip` when the object's centre is at
    /// `centre` (its orientation as declared).
    fn pose_target(
        &self,
        obj: &SceneObject,
        centre: [f64; 3],
        grip: Grip,
        hand: [f64; 4],
    ) -> Result<PoseTarget, PlanError> {
        let not_graspable = || PlanError::NotGraspable {
            object: obj.name.clone(),
        };
        let hand_model = &self.sc.robot.hand;
        match grip {
            Grip::Cylinder { offset, x7_sign } => {
                let axis = obj.axis();
                let aperture = grip.aperture(obj).ok_or_else(not_graspable)?;
                let theta9 = hand_model.grip_theta_from_diameter(aperture)?;
                Ok(PoseTarget {
                    x_tar: std::array::from_fn(|k| centre[k] + offset * axis[k]),
                    z_tar: axis.map(|a| a * x7_sign),
                    d_ho: hand_model.d_ho(theta9),
                    hand,
                    approach: None,
                })
            }
            Grip::Box {
                face,
                x7,
                depth,
                offset,
            } => {
                let half = obj.box_half().ok_or_else(not_graspable)?;
                let aperture = grip.aperture(obj).ok_or_else(not_graspable)?;
                let theta9 = hand_model.grip_theta_from_diameter(aperture)?;
                let r = obj.shape.rotation();
                let world = |v: [f64; 3]| -> [f64; 3] {
                    std::array::from_fn(|i| r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2])
                };
                let (n, a) = (face.unit(), x7.unit());
                // The face's centre, `depth` inwards, `offset` along x7 (the box's frame).
                let local: [f64; 3] =
                    std::array::from_fn(|k| n[k] * (half[face.axis] - depth) + a[k] * offset);
                let p = world(local);
                Ok(PoseTarget {
                    x_tar: std::array::from_fn(|k| centre[k] + p[k]),
                    z_tar: world(a),
                    d_ho: hand_model.d_ho(theta9),
                    hand,
                    approach: Some(world(n).map(|v| -v)),
                })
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
fn another_round(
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
fn problem_row(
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
fn add_effort(row: ProblemOut, earlier: &ProblemOut) -> ProblemOut {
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

/// The first segment of a movement: from `theta0` to `thetaf` through the bounce posture of the
/// solution `xb` of its Pb.
fn bounce_segment(
    theta0: &[f64; N_JOINTS],
    thetaf: &[f64; N_JOINTS],
    xb: &[f64],
    td: f64,
    tb: f64,
    target: Option<&PoseTarget>,
) -> SegmentOut {
    SegmentOut {
        t_start: 0.0,
        td,
        tb,
        theta0: theta0.to_vec(),
        thetaf: thetaf.to_vec(),
        thetab: Some(bounce_full(xb, theta0).to_vec()),
        target: target.map(target_out),
    }
}

fn target_out(t: &PoseTarget) -> TargetOut {
    TargetOut {
        x_tar: t.x_tar,
        z_tar: t.z_tar,
        d_ho: t.d_ho,
        approach: t.approach,
    }
}

/// The object's covering spheres in the hand frame 7 of posture `frame7`, for an object whose
/// centre in W is given (its orientation as declared).
fn carried_spheres(
    obj: &SceneObject,
    centre: [f64; 3],
    frame7: &Frame<f64>,
) -> Result<CarriedObject, PlanError> {
    let to_local = |v: [f64; 3]| -> [f64; 3] {
        let dot = |a: &[f64; 3], b: &[f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        [dot(&frame7.x, &v), dot(&frame7.y, &v), dot(&frame7.z, &v)]
    };
    let local = to_local(std::array::from_fn(|k| centre[k] - frame7.p[k]));
    let r = obj.shape.rotation();
    let column = |j: usize| -> [f64; 3] { [r[0][j], r[1][j], r[2][j]] };
    if let Some((d, h)) = obj.cylinder() {
        let axis = obj.axis();
        return Ok(CarriedObject::covering(
            d,
            h,
            CARRIED_SPHERES,
            local,
            to_local(axis),
        )?);
    }
    let half = obj.box_half().ok_or_else(|| PlanError::NotGraspable {
        object: obj.name.clone(),
    })?;
    Ok(CarriedObject::box_covering(
        half,
        BOX_SPHERES,
        local,
        to_local(column(2)),
        to_local(column(0)),
    )?)
}

fn with_arm(q7: &[f64], hand_from: &[f64; N_JOINTS]) -> [f64; N_JOINTS] {
    let mut q = *hand_from;
    q[..7].copy_from_slice(&q7[..7]);
    q
}

/// The full bounce posture from the variables of a bounce problem.
fn bounce_full(x: &[f64], theta0: &[f64; N_JOINTS]) -> [f64; N_JOINTS] {
    let mut q = *theta0;
    q[..7].copy_from_slice(&x[..7]);
    if x.len() == 9 {
        q[7] = x[7];
        q[8] = x[8];
        q[9] = x[8];
        q[10] = x[8];
    }
    q
}

/// Plans the scenario's sequence with `solver`.
pub fn plan(
    sc: &Scenario,
    solver: &dyn Solver,
    progress: &mut dyn Progress,
) -> Result<Plan, PlanError> {
    let run = plan_with(sc, solver, progress, &PlanOptions::default());
    match run.error {
        Some(e) => Err(e),
        None => Ok(run.plan),
    }
}

/// How [`plan_with`] goes on after a problem that is not solved.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PlanOptions {
    /// Plan the rest of the sequence from the best point found of each problem not solved
    /// (`plan --keep-going`, `regress`, `compare`); the result is then not a plan
    /// ([`Plan::incomplete`] says so). Otherwise the run stops at the first one.
    pub keep_going: bool,
}

/// What [`plan_with`] made.
#[derive(Debug)]
pub struct PlanRun {
    /// The plan, or with [`Plan::incomplete`] set what is known: the movements finished (all
    /// of them when kept going), the problems not solved, the unfinished movement's problems.
    pub plan: Plan,
    /// The error that stopped the run, if one did (with `keep_going`, only an error other than
    /// a problem not solved stops it).
    pub error: Option<PlanError>,
}

impl PlanRun {
    /// Every problem attempted, in solve order: those of the movements, then those of the
    /// unfinished movement.
    pub fn problems(&self) -> impl Iterator<Item = &ProblemOut> {
        self.plan
            .movements
            .iter()
            .flat_map(|m| &m.problems)
            .chain(self.plan.incomplete.iter().flat_map(|i| &i.unfinished))
    }
}

/// Plans the sequence like [`plan`], and keeps what is known when a problem is not solved
/// (issue 14): the run stops there, or with [`PlanOptions::keep_going`] goes on from the
/// problem's best point found; either way the plan returned records it in
/// [`Plan::incomplete`].
pub fn plan_with(
    sc: &Scenario,
    solver: &dyn Solver,
    progress: &mut dyn Progress,
    opts: &PlanOptions,
) -> PlanRun {
    let robot = &sc.robot;
    let mut world = World {
        posture: sc.start,
        objects: sc
            .objects
            .iter()
            .map(|o| ObjectState {
                object: o.clone(),
                holds: Vec::new(),
                placed_by: None,
            })
            .collect(),
    };
    let scene0 = sc.objects.iter().map(object_out).collect();
    let mut planner = Planner {
        sc,
        solver,
        progress,
        keep_going: opts.keep_going,
        unsolved: Vec::new(),
        first_unsolved: None,
        current: Vec::new(),
        screened: false,
    };
    let mut movements = Vec::new();
    let mut error = None;
    for (mi, mv) in sc.movements.iter().enumerate() {
        planner.current.clear();
        let out = planner
            .check_rest(&world, mi + 1, mv)
            .and_then(|()| planner.movement(mi + 1, mv, &mut world));
        match out {
            Ok(out) => movements.push(out),
            Err(e) => {
                error = Some(e);
                break;
            }
        }
    }
    let incomplete = if let Some(e) = &error {
        Some(IncompleteOut {
            mode: "stopped".into(),
            reason: e.to_string(),
            unsolved: std::mem::take(&mut planner.unsolved),
            unfinished: std::mem::take(&mut planner.current),
        })
    } else if !planner.unsolved.is_empty() {
        Some(IncompleteOut {
            mode: "kept_going".into(),
            reason: planner.first_unsolved.take().unwrap_or_default(),
            unsolved: std::mem::take(&mut planner.unsolved),
            unfinished: Vec::new(),
        })
    } else {
        None
    };
    let s = &sc.settings;
    let plan = Plan {
        schema: SCHEMA.to_string(),
        scenario: sc.name.clone(),
        robot: sc.robot_source.clone(),
        robot_sha256: sc.robot_sha256.clone(),
        table_height: robot.table_height,
        solver: solver.name().to_string(),
        settings: SettingsOut {
            td: s.timing.td,
            tb: s.timing.tb,
            n_t: s.n_t,
            pose_mode: match s.pose_mode {
                crate::scenario::settings::PoseMode::Equality => "equality".into(),
                crate::scenario::settings::PoseMode::Squared => "squared".into(),
            },
            obstacle_clearance: s.obstacle_clearance,
            target_clearance: s.target_clearance.clone(),
            limit_margin: s.limit_margin,
            sample_margin: s.sample_margin,
        },
        scene: scene0,
        movements,
        incomplete,
    };
    PlanRun { plan, error }
}

impl Planner<'_> {
    /// Refuses a world in which an arm at rest collides before movement `index` is solved
    /// (issue 12, item 1): each arm at its posture, with what it holds, against the torso, the
    /// table and every object nobody holds (but one the arm has just placed), and against the
    /// other arm (objects both hands hold left out).
    fn check_rest(&self, world: &World, index: usize, mv: &MovementSpec) -> Result<(), PlanError> {
        let robot = &self.sc.robot;
        let spheres = |arm: Arm, shared: bool| {
            let held: Vec<(String, Vec<[f64; 3]>, f64)> = world
                .held_by(arm)
                .into_iter()
                .filter(|&i| shared || world.objects[i].holds.len() < 2)
                .filter_map(|i| {
                    world.hold(i, arm).map(|h| {
                        (
                            world.objects[i].object.name.clone(),
                            h.spheres.local_centres(),
                            h.spheres.radius,
                        )
                    })
                })
                .collect();
            robot_model::rest::rest_spheres(robot.arm(arm), &world.posture[slot(arm)], &held)
        };
        let first = mv.arm.unwrap_or(Arm::Right);
        for arm in [first, other(first)] {
            let f7 = robot.arm(arm).forward(&world.posture[slot(arm)]).frames[7];
            let held: Vec<_> = world
                .held_by(arm)
                .into_iter()
                .filter_map(|i| world.hold(i, arm).map(|h| h.spheres.solid(&f7)))
                .collect();
            // What the arm holds may rest on a support (the base on its stand): its spheres
            // are not measured against it, the arm's own are.
            let (supports, obstacles): (Vec<_>, Vec<_>) = world
                .objects
                .iter()
                .filter(|o| o.holds.is_empty() && o.placed_by != Some(arm))
                .map(|o| (o.object.name.clone(), o.object.shape.clone()))
                .partition(|(_, shape)| held.iter().any(|h| rests_on(h, shape)));
            let (torso, table) = (&robot.torso, robot.table_height);
            // What the arm holds against the table: its lowest point (exact).
            for i in world.held_by(arm) {
                if let Some(h) = world.hold(i, arm) {
                    let c = robot_model::rest::held_above_plane(&h.spheres.solid(&f7), table);
                    if c < -robot_model::rest::PENETRATION_TOLERANCE {
                        return Err(PlanError::RestCollision {
                            movement: index,
                            name: mv.name.clone(),
                            arm: arm.key(),
                            sphere: world.objects[i].object.name.clone(),
                            obstacle: "the table top".into(),
                            depth: -c,
                        });
                    }
                }
            }
            let found = robot_model::rest::deepest_penetration(
                torso,
                table,
                &robot_model::rest::rest_spheres(robot.arm(arm), &world.posture[slot(arm)], &[]),
                &supports,
                &[],
            )
            .or_else(|| {
                robot_model::rest::deepest_penetration(
                    torso,
                    table,
                    &spheres(arm, true),
                    &obstacles,
                    &[],
                )
            })
            .or_else(|| {
                robot_model::rest::deepest_penetration(
                    torso,
                    table,
                    &spheres(arm, false),
                    &[],
                    &spheres(other(arm), false),
                )
            });
            if let Some(p) = found {
                return Err(PlanError::RestCollision {
                    movement: index,
                    name: mv.name.clone(),
                    arm: arm.key(),
                    sphere: p.sphere,
                    obstacle: p.obstacle,
                    depth: p.depth,
                });
            }
        }
        Ok(())
    }

    /// Plans movement `index` with the registered kind that plans it ([`kinds`]).
    fn movement(
        &mut self,
        index: usize,
        mv: &MovementSpec,
        world: &mut World,
    ) -> Result<MovementOut, PlanError> {
        match kinds::kind_of(mv) {
            Some(kind) => (kind.plan)(self, index, mv, world),
            None => Err(kinds::unplanned(index, mv)),
        }
    }

    /// The hand joints closed on `obj` with `grip`: no spread, each flexion at the grip's
    /// aperture ([`robot_model::Hand::grip_theta_from_diameter`]).
    fn grasp_hand(&self, obj: &SceneObject, grip: Grip) -> Result<[f64; 4], PlanError> {
        let aperture = grip.aperture(obj).ok_or_else(|| PlanError::NotGraspable {
            object: obj.name.clone(),
        })?;
        let theta9 = self.sc.robot.hand.grip_theta_from_diameter(aperture)?;
        Ok([0.0, theta9, theta9, theta9])
    }
}

/// The objects nobody holds, as the plan file records them.
fn scene_of(world: &World) -> Vec<ObjectOut> {
    world
        .objects
        .iter()
        .filter(|o| o.holds.is_empty())
        .map(|o| object_out(&o.object))
        .collect()
}
