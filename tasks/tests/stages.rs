//! Issue 23: each problem is solved through named stages, each with its own record in the plan
//! (`problems[].stages`) and in `plan --timings`. The toy-vehicle task is planned and every
//! problem's stages are checked: which ran, in which order, how they ended, that their times
//! add up to the problem's, and that they survive the plan file.
#![allow(clippy::unwrap_used)]

mod common;

use std::path::PathBuf;
use std::sync::OnceLock;
use tasks::plan::{Plan, ProblemOut, StageOut};
use tasks::planner::{plan, Quiet};
use tasks::scenario::solver::build_solver;
use tasks::scenario::Scenario;

/// The stage names the plan file documents.
const NAMES: [&str; 6] = [
    "turns",
    "relaxation",
    "exact",
    "fallback",
    "screening",
    "margins",
];

/// How the stage `margins` may end.
const MARGINS_OUTCOMES: [&str; 6] = [
    "settled",
    "solve limit",
    "no progress",
    "not raised",
    "unsolved",
    "re-solve failed",
];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn scenario() -> Scenario {
    Scenario::from_file(root().join("scenarios/toy-vehicle.toml")).unwrap()
}

/// The toy-vehicle plan, made once for all tests of this binary.
fn the_plan() -> &'static Plan {
    static PLAN: OnceLock<Plan> = OnceLock::new();
    PLAN.get_or_init(|| {
        let sc = scenario();
        let s = build_solver(&sc.solver, None).unwrap();
        plan(&sc, s.as_ref(), &mut Quiet).unwrap()
    })
}

fn problems(p: &Plan) -> impl Iterator<Item = &ProblemOut> {
    p.movements.iter().flat_map(|m| &m.problems)
}

fn names(r: &ProblemOut) -> Vec<&str> {
    r.stages.iter().map(|s| s.stage.as_str()).collect()
}

fn stage<'r>(r: &'r ProblemOut, name: &str) -> Option<&'r StageOut> {
    r.stages.iter().find(|s| s.stage == name)
}

/// The sum of the times of the stages the problem's `time_s` counts (the plan's documented
/// rule): all but `turns`, and but the `relaxation` and `exact` phases a `fallback` replaced.
fn counted_time(r: &ProblemOut) -> f64 {
    let fallback = stage(r, "fallback").is_some();
    r.stages
        .iter()
        .filter(|s| match s.stage.as_str() {
            "turns" => false,
            "relaxation" | "exact" => !fallback,
            _ => true,
        })
        .map(|s| s.time_s)
        .sum()
}

/// Checks the records every problem's stages keep, whatever the settings.
fn check_stages(r: &ProblemOut) {
    let n = &r.name;
    assert!(!r.stages.is_empty(), "{n}: no stages");
    for s in &r.stages {
        assert!(NAMES.contains(&s.stage.as_str()), "{n}: stage {s:?}");
        assert!(s.time_s >= 0.0 && s.time_s.is_finite(), "{n}: {s:?}");
        assert!(!s.outcome.is_empty(), "{n}: {s:?}");
        if s.stage == "margins" {
            assert!(MARGINS_OUTCOMES.contains(&s.outcome.as_str()), "{n}: {s:?}");
        } else {
            assert!(
                ["solved", "failed", "error"].contains(&s.outcome.as_str()),
                "{n}: {s:?}"
            );
            assert!(s.solves >= 1, "{n}: {s:?}");
        }
    }
    // No stage twice, and `margins` last where it ran.
    let mut seen = names(r);
    seen.sort_unstable();
    seen.dedup();
    assert_eq!(seen.len(), r.stages.len(), "{n}: {:?}", names(r));
    if let Some(k) = names(r).iter().position(|s| *s == "margins") {
        assert_eq!(k + 1, r.stages.len(), "{n}: {:?}", names(r));
    }
    // Their times add up to the problem's.
    let sum = counted_time(r);
    assert!(
        (sum - r.time_s).abs() <= 0.05 * r.time_s + 0.01,
        "{n}: stages {sum} s, problem {} s: {:?}",
        r.time_s,
        r.stages
    );
}

#[test]
fn every_problem_records_its_stages() {
    let p = the_plan();
    let mut bounce_resolved = 0;
    for r in problems(p) {
        check_stages(r);
        let n = &r.name;
        let got = names(r);
        match r.kind.as_str() {
            "final" => {
                // `turns` first where the hand starts turned far, then the relaxation, then the
                // exact problem from its answer (or, should either fail, the fallback).
                let rest: &[&str] = if got.first() == Some(&"turns") {
                    &got[1..]
                } else {
                    &got
                };
                assert_eq!(rest.first(), Some(&"relaxation"), "{n}: {got:?}");
                let exact = stage(r, "exact");
                let fallback = stage(r, "fallback");
                if let Some(f) = fallback {
                    assert_eq!(f.outcome, "solved", "{n}: {:?}", r.stages);
                    assert_eq!(got.last(), Some(&"fallback"), "{n}: {got:?}");
                } else {
                    assert_eq!(rest, ["relaxation", "exact"], "{n}: {got:?}");
                    assert_eq!(stage(r, "relaxation").unwrap().outcome, "solved", "{n}");
                    let exact = exact.unwrap();
                    assert_eq!(exact.outcome, "solved", "{n}: {exact:?}");
                    // One solve each (no multistart for final postures); the iterations are
                    // both phases'.
                    assert_eq!(
                        (stage(r, "relaxation").unwrap().solves, exact.solves),
                        (1, 1),
                        "{n}"
                    );
                    if let (Some(a), Some(b), Some(all)) = (
                        stage(r, "relaxation").unwrap().iterations,
                        exact.iterations,
                        r.iterations,
                    ) {
                        assert_eq!(a + b, all, "{n}");
                    }
                }
            }
            "bounce" => {
                // Through the relaxation, the exact problem a multistart (its solves the starts
                // the search records), then the fixed point between samples.
                let exact = stage(r, "exact").unwrap_or_else(|| panic!("{n}: {got:?}"));
                assert_eq!(got[0], "relaxation", "{n}: {got:?}");
                assert_eq!(got[1], "exact", "{n}: {got:?}");
                if stage(r, "fallback").is_none() {
                    assert_eq!(exact.outcome, "solved", "{n}: {exact:?}");
                    if let Some(search) = &r.search {
                        assert_eq!(exact.solves, search.starts, "{n}");
                    }
                }
                let margins = stage(r, "margins").unwrap_or_else(|| panic!("{n}: {got:?}"));
                if margins.solves > 0 {
                    bounce_resolved += 1;
                }
                if margins.outcome == "solve limit" {
                    assert!(margins.solves >= 1, "{n}: {margins:?}");
                }
            }
            k => panic!("{n}: kind {k}"),
        }
    }
    // The toy-vehicle task raises the margins of some bounce problem at least once.
    assert!(bounce_resolved > 0);
}

#[test]
fn stages_survive_the_plan_file() {
    let p = the_plan();
    let d = common::scratch("stages", "round-trip");
    let f = d.join("plan.json");
    tasks::files::write_json_atomic(&f, p).unwrap();
    let text = std::fs::read_to_string(&f).unwrap();
    assert!(text.contains("\"stages\""), "no stages in the file");
    let back = tasks::plan::file::read_plan(&f).unwrap();
    let stages =
        |p: &Plan| -> Vec<Vec<StageOut>> { problems(p).map(|r| r.stages.clone()).collect() };
    let (a, b) = (stages(p), stages(&back));
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().flatten().zip(b.iter().flatten()) {
        assert_eq!(
            (&x.stage, x.solves, x.iterations, &x.outcome),
            (&y.stage, y.solves, y.iterations, &y.outcome)
        );
        assert!((x.time_s - y.time_s).abs() <= 1e-12 * x.time_s.max(1.0));
    }
    assert_eq!(
        a.iter().map(Vec::len).sum::<usize>(),
        b.iter().map(Vec::len).sum::<usize>()
    );
    // A plan written before the stages were recorded still reads, with none.
    let mut old: serde_json::Value = serde_json::from_str(&text).unwrap();
    for m in old["movements"].as_array_mut().unwrap() {
        for r in m["problems"].as_array_mut().unwrap() {
            r.as_object_mut().unwrap().remove("stages");
        }
    }
    let g = d.join("old.json");
    std::fs::write(&g, serde_json::to_string(&old).unwrap()).unwrap();
    let old = tasks::plan::file::read_plan(&g).unwrap();
    assert!(problems(&old).all(|r| r.stages.is_empty()));
    std::fs::remove_dir_all(&d).unwrap();
}

/// The first movement's problems at N_T = 6, with `settings` changed.
fn movement_one(
    settings: impl FnOnce(&mut tasks::scenario::settings::PlannerSettings),
) -> Vec<ProblemOut> {
    let mut sc = scenario();
    sc.movements.truncate(1);
    sc.settings.n_t = 6;
    settings(&mut sc.settings);
    let solver = build_solver(&sc.solver, None).unwrap();
    let p = plan(&sc, solver.as_ref(), &mut Quiet).unwrap();
    p.movements[0].problems.clone()
}

#[test]
fn screening_and_working_sets_are_stages_too() {
    // Screened: the bounce problem's solves of the screened pairs are one stage, instead of
    // the relaxation and the exact problem.
    for r in movement_one(|s| s.screening = true) {
        check_stages(&r);
        if r.kind == "bounce" {
            let got = names(&r);
            assert_eq!(got[0], "screening", "{}: {got:?}", r.name);
            assert!(stage(&r, "relaxation").is_none(), "{}: {got:?}", r.name);
            assert_eq!(got.last(), Some(&"margins"), "{}: {got:?}", r.name);
            assert_eq!(r.stages[0].outcome, "solved", "{}", r.name);
        }
    }
    // Working sets: each phase's solves are its rounds.
    for r in movement_one(|s| s.working_set = true) {
        check_stages(&r);
        let w = r.working_set.unwrap();
        let last = r.stages.iter().rfind(|s| s.stage != "margins").unwrap();
        assert_eq!(last.solves, w.rounds, "{}: {:?}", r.name, r.stages);
    }
}

/// A scenario of one reach of the left hand to a column, gripped with `grip`.
fn one_reach(grip: &str) -> String {
    format!(
        r#"
name = "one"
[[objects]]
name = "column"
shape = "cylinder"
centre = [725.0, 750.0]
diameter = 90.0
height = 340.0
[[movements]]
name = "reach"
arm = "left"
kind = "reach_to_grasp"
object = "column"
grip = {grip}
"#
    )
}

#[test]
fn turning_the_hand_first_is_a_stage() {
    // x7 up: the hand starts turned far from the target's orientation, so the final posture
    // problem is started from the steps that turn it, a stage its own time does not count.
    let sc = Scenario::from_str_at(
        &one_reach(r#"{ offset = 60.0, x7 = "up" }"#),
        "one.toml",
        None,
    )
    .unwrap();
    let s = build_solver(&sc.solver, None).unwrap();
    let p = plan(&sc, s.as_ref(), &mut Quiet).unwrap();
    let pa = &p.movements[0].problems[0];
    check_stages(pa);
    let got = names(pa);
    assert_eq!(got[..2], ["turns", "relaxation"], "{got:?}");
    let turns = &pa.stages[0];
    assert!(turns.solves >= 1, "{turns:?}");
    assert!(
        ["solved", "failed"].contains(&turns.outcome.as_str()),
        "{turns:?}"
    );
    for r in &p.movements[0].problems {
        check_stages(r);
    }
}

#[test]
fn plan_timings_prints_each_problems_stages() {
    let d = common::scratch("stages", "timings");
    let f = d.join("one.toml");
    // One reach: a final posture and a bounce problem.
    std::fs::write(&f, one_reach(r#"{ offset = -60.0, x7 = "down" }"#)).unwrap();
    let out = d.join("out");
    let o = common::run(&[
        "plan",
        f.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--timings",
    ]);
    let err = common::stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    let lines: Vec<&str> = err
        .lines()
        .filter_map(|l| l.strip_prefix("    stages: "))
        .collect();
    assert_eq!(lines.len(), 2, "{err}");
    // Each as the plan records it: `name time s (k solve(s), outcome)`.
    let plan = tasks::plan::file::read_plan(out.join("plan.json")).unwrap();
    for (line, r) in lines.iter().zip(problems(&plan)) {
        let want: Vec<String> = r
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
        assert_eq!(*line, want.join(", "), "{}", r.name);
    }
    assert!(lines[0].starts_with("relaxation ") || lines[0].starts_with("turns "));
    assert!(lines[1].contains("margins "), "{}", lines[1]);
    // Then the run's own stages, each a wall time, planning at least the problems' solves.
    let run: Vec<&str> = err
        .lines()
        .filter_map(|l| l.strip_prefix("stages of the run: "))
        .collect();
    assert_eq!(run.len(), 1, "{err}");
    let laps: Vec<(&str, f64)> = run[0]
        .split(", ")
        .map(|lap| {
            let (name, t) = lap.strip_suffix(" s").unwrap().rsplit_once(' ').unwrap();
            (name, t.parse::<f64>().unwrap())
        })
        .collect();
    let names: Vec<&str> = laps.iter().map(|l| l.0).collect();
    assert_eq!(
        names,
        [
            "planning",
            "check",
            "plots",
            "view",
            "human-likeness and commit"
        ]
    );
    let solves: f64 = problems(&plan).map(|r| r.time_s).sum();
    assert!(laps[0].1 >= solves - 1e-3, "{laps:?} against {solves}");
    assert!(laps.iter().all(|l| l.1 >= 0.0));
    std::fs::remove_dir_all(&d).unwrap();
}

/// Keeps every row the planner reports as done.
#[derive(Default)]
struct Reported(Vec<ProblemOut>);

impl tasks::planner::Progress for Reported {
    fn done(&mut self, row: &ProblemOut) {
        self.0.push(row.clone());
    }
}

#[test]
fn each_problem_is_reported_once_with_the_stages_the_plan_records() {
    // The hand-over and the carry by both arms: joint bounce problems report their row after
    // their margins between samples, as one-arm bounce problems do.
    let sc = Scenario::from_file(common::root().join("scenarios/toy-vehicle-both.toml")).unwrap();
    let s = build_solver(&sc.solver, None).unwrap();
    let mut seen = Reported::default();
    let p = plan(&sc, s.as_ref(), &mut seen).unwrap();
    let rows: Vec<&ProblemOut> = problems(&p).collect();
    assert_eq!(seen.0.len(), rows.len());
    for (done, row) in seen.0.iter().zip(rows) {
        assert_eq!(done.name, row.name);
        assert_eq!(done.stages, row.stages, "{}", row.name);
        assert_eq!(done.objective, row.objective, "{}", row.name);
        if row.kind == "bounce" {
            assert!(
                names(row).contains(&"margins"),
                "{}: {:?}",
                row.name,
                names(row)
            );
        }
    }
}
