//! Issue 12: plan integrity. Every arm at rest is checked, by the planner before solving and
//! by `check` at every sample; every start posture is checked; the CLI loses no result.
#![allow(clippy::unwrap_used)]

mod common;

use common::{entries, exe, plan as synthetic, run, stderr, GOOD};
use robot_model::{Arm, Robot};
use std::path::PathBuf;
use std::process::Command;
use tasks::planner::{plan, Quiet};
use tasks::scenario::{Scenario, ScenarioError};
use tasks::verify::ViolationKind;
use tasks::PlanError;

/// The palm point of `arm` at home.
fn home_palm(arm: Arm) -> [f64; 3] {
    let robot = Robot::aros();
    let m = robot.arm(arm);
    m.forward(&m.home()).frames[7].p
}

/// A one-movement scenario: the left hand reaches for a column at (725, 750); `extra` goes
/// before the objects, `objects` after the column.
fn one_reach(extra: &str, objects: &str) -> String {
    format!(
        r#"
name = "one"
{extra}
[[objects]]
name = "column"
shape = "cylinder"
centre = [725.0, 750.0]
diameter = 90.0
height = 340.0
{objects}
[[movements]]
name = "reach"
arm = "left"
kind = "reach_to_grasp"
object = "column"
grip = {{ offset = -60.0, x7 = "down" }}
"#
    )
}

/// An ellipsoid of semi-axes 60 mm centred at `c`.
fn blob(name: &str, c: [f64; 3]) -> String {
    format!(
        "[[objects]]\nname = \"{name}\"\nshape = \"ellipsoid\"\ncentre = [{}, {}, {}]\nsemi_axes = [60.0, 60.0, 60.0]\n",
        c[0], c[1], c[2]
    )
}

fn invalid(e: ScenarioError) -> (String, String) {
    match e {
        ScenarioError::Invalid { field, message, .. } => (field, message),
        e => panic!("not an Invalid error: {e}"),
    }
}

// Item 1: an object around the idle right hand at its home posture.
#[test]
fn an_object_around_the_idle_hand_is_refused_before_solving() {
    let text = one_reach("", &blob("blob", home_palm(Arm::Right)));
    let (field, message) = invalid(Scenario::from_str_at(&text, "idle.toml", None).unwrap_err());
    assert_eq!(field, "start");
    assert!(
        message.starts_with("the right arm's home posture (the default start): sphere `right."),
        "{message}"
    );
    assert!(message.contains("mm inside object `blob`"), "{message}");
    // The CLI: exit 1 before any solve, the file and the field named, nothing written.
    let d = common::scratch("integrity", "idle");
    let f = d.join("idle.toml");
    std::fs::write(&f, &text).unwrap();
    let out = d.join("out");
    let o = run(&["plan", f.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("idle.toml: `start`"), "{err}");
    assert!(!err.contains("solving"), "{err}");
    assert!(!out.join("plan.json").exists());
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn the_planner_itself_refuses_an_arm_at_rest_in_collision() {
    // A scenario changed after validation (as a library user may): the planner checks each arm
    // at rest before each movement, naming the arm, the sphere, the object and the depth.
    let mut sc = Scenario::from_str_at(&one_reach("", ""), "one.toml", None).unwrap();
    let mut o = sc.objects[0].clone();
    o.name = "blob".into();
    o.shape = robot_model::Solid::ellipsoid(home_palm(Arm::Right), [60.0; 3]);
    sc.objects.push(o);
    let s = backends::solver_by_name("sqp").unwrap();
    match plan(&sc, s.as_ref(), &mut Quiet).unwrap_err() {
        PlanError::RestCollision {
            movement,
            arm,
            sphere,
            obstacle,
            depth,
            ..
        } => {
            assert_eq!((movement, arm), (1, "right"));
            assert!(sphere.starts_with("right."), "{sphere}");
            assert_eq!(obstacle, "object `blob`");
            assert!(depth > 10.0, "{depth}");
        }
        e => panic!("{e}"),
    }
}

// Item 2: the default start posture is checked, and every start against the other arm.
#[test]
fn the_default_home_posture_is_checked_against_the_objects() {
    let text = one_reach("", &blob("on_the_hand", home_palm(Arm::Left)));
    let (field, message) = invalid(Scenario::from_str_at(&text, "t.toml", None).unwrap_err());
    assert_eq!(field, "start");
    assert!(
        message.starts_with("the left arm's home posture (the default start): sphere `left."),
        "{message}"
    );
    assert!(message.contains("inside object `on_the_hand`"), "{message}");
}

/// Postures of the two arms within their limits, each free of the torso and the table, whose
/// palms meet in front of the torso: found on a grid of the first four joints.
fn postures_with_the_hands_together() -> (Vec<f64>, Vec<f64>) {
    let robot = Robot::aros();
    let mid = robot.torso.centre[1];
    let near_midplane = |arm: Arm| {
        let m = robot.arm(arm);
        let (lo, hi) = (m.lower(), m.upper());
        let mut found = Vec::new();
        for t in 0..20usize.pow(4) {
            let mut q = m.home();
            for j in 0..4 {
                let step = (t / 20usize.pow(j as u32)) % 20;
                q[j] = lo[j] + (hi[j] - lo[j]) * step as f64 / 19.0;
            }
            let palm = m.forward(&q).frames[7].p;
            if (palm[1] - mid).abs() > 10.0 {
                continue;
            }
            let s = robot_model::rest::rest_spheres(m, &q, &[]);
            if robot_model::rest::deepest_penetration(
                &robot.torso,
                robot.table_height,
                &s,
                &[],
                &[],
            )
            .is_none()
            {
                found.push((q, palm));
            }
        }
        found
    };
    let (right, left) = (near_midplane(Arm::Right), near_midplane(Arm::Left));
    let deg = |q: &[f64; 11]| q.iter().map(|v| v.to_degrees()).collect::<Vec<f64>>();
    for (qr, pr) in &right {
        for (ql, pl) in &left {
            let d = ((pr[0] - pl[0]).powi(2) + (pr[2] - pl[2]).powi(2)).sqrt();
            if d < 15.0 {
                return (deg(qr), deg(ql));
            }
        }
    }
    panic!("no such postures found");
}

#[test]
fn an_explicit_start_inside_the_other_arm_is_refused() {
    let (right, left) = postures_with_the_hands_together();
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let text = one_reach(
        &format!(
            "[start]\nright_deg = [{}]\nleft_deg = [{}]\n",
            list(&right),
            list(&left)
        ),
        "",
    );
    let (field, message) = invalid(Scenario::from_str_at(&text, "t.toml", None).unwrap_err());
    // The right arm is checked first: its start, against the left arm.
    assert_eq!(field, "start.right_deg", "{message}");
    assert!(
        message.contains("sphere `left.") && message.contains("sphere `right."),
        "{message}"
    );
}

// Item 1, the check: the idle arm is checked at every sample against the scene.
#[test]
fn check_finds_the_idle_arm_inside_an_object_and_under_the_table() {
    let d = common::scratch("integrity", "check-idle");
    let p = synthetic(GOOD, None);
    let mut bad = p.clone();
    bad.movements[0].scene.push(tasks::plan::ObjectOut {
        name: "blob".into(),
        shape: "ellipsoid".into(),
        centre: home_palm(Arm::Right),
        half_extents: [60.0; 3],
        euler: [0.0; 3],
    });
    let report = tasks::verify::check_stated(&bad, &Robot::aros()).unwrap();
    let v = report
        .violations
        .iter()
        .find(|v| v.what.contains("into `blob`"))
        .unwrap_or_else(|| panic!("{report}"));
    assert!(v.what.starts_with("sphere `right."), "{}", v.what);
    assert_eq!(v.samples, report.movements[0].samples);
    // The table top raised 2 m: the idle arm is under it (as is the moving one).
    let mut under = p.clone();
    under.table_height += 2000.0;
    let out = tasks::verify::check_stated(&under, &Robot::aros())
        .unwrap()
        .to_string();
    assert!(
        out.contains("sphere `right.") && out.contains("into `table`"),
        "{out}"
    );
    // `bimanual check` judges no plan without its scenario (issue 25).
    let f = d.join("under.json");
    tasks::files::write_json_atomic(&f, &under).unwrap();
    let o = run(&["check", f.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("does not pin the scenario it was made from"),
        "{}",
        stderr(&o)
    );
    std::fs::remove_dir_all(&d).unwrap();
}

// Item 3: the recorded samples are compared with the segments.
#[test]
fn recorded_samples_that_differ_from_the_segments_are_rejected() {
    let robot = Robot::aros();
    let good = synthetic(GOOD, None);
    assert!(tasks::verify::check_stated(&good, &robot).unwrap().passed());
    // The idle right arm's theta_2 at sample 5 turned 1.5 rad down in the recorded samples
    // only: the segments and the idle posture are unchanged.
    let mut bad = good.clone();
    bad.movements[0].right[5][1] -= 1.5;
    bad.movements[0].times[7] += 1e-3;
    bad.movements[0].hand_path[20][2] -= 340.0;
    let report = tasks::verify::check_stated(&bad, &robot).unwrap();
    let find = |k: ViolationKind| {
        report
            .violations
            .iter()
            .find(|v| v.kind == k)
            .unwrap_or_else(|| panic!("{report}"))
    };
    let v = find(ViolationKind::SampleJoint);
    assert!(
        v.what
            .starts_with("movements[0].right[5][1] (right theta_2)"),
        "{}",
        v.what
    );
    assert!((v.amount - 1.5).abs() < 1e-12 && v.samples == 1, "{v:?}");
    let v = find(ViolationKind::SampleTime);
    assert!(v.what.starts_with("movements[0].times[7]"), "{}", v.what);
    let v = find(ViolationKind::SampleHandPath);
    assert!(
        v.what.starts_with("movements[0].hand_path[20]"),
        "{}",
        v.what
    );
    assert!((v.amount - 340.0).abs() < 1e-9, "{v:?}");
    assert_eq!(report.violations.len(), 3, "{report}");
    // Through the CLI, on a real plan: exit 1, the sample named.
    let d = common::scratch("integrity", "samples");
    let (sc_file, mut real) = toy_plan_file();
    real.movements[0].right[5][1] -= 1.5;
    let f = d.join("plan.json");
    tasks::files::write_json_atomic(&f, &real).unwrap();
    let o = run(&[
        "check",
        f.to_str().unwrap(),
        "--scenario",
        sc_file.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("movements[0].right[5][1]"));
    // A sample missing: malformed, naming the array.
    let mut short = good.clone();
    short.movements[0].left.pop();
    let e = tasks::verify::check_stated(&short, &robot).unwrap_err();
    assert_eq!(e.field, "movements[0].left");
    assert_eq!(e.problem, "has 20 samples, expected 21 (from the segments)");
    std::fs::remove_dir_all(&d).unwrap();
}

/// The toy-vehicle scenario and its plan, made once for this binary.
fn toy() -> &'static (Scenario, tasks::plan::Plan) {
    static PLAN: std::sync::OnceLock<(Scenario, tasks::plan::Plan)> = std::sync::OnceLock::new();
    PLAN.get_or_init(|| {
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
        let sc = Scenario::from_file(root.join("scenarios/toy-vehicle.toml")).unwrap();
        let s = tasks::scenario::solver::build_solver(&sc.solver, None).unwrap();
        let p = plan(&sc, s.as_ref(), &mut Quiet).unwrap();
        (sc, p)
    })
}

/// The toy-vehicle plan.
fn toy_plan() -> &'static tasks::plan::Plan {
    &toy().1
}

/// The shipped toy-vehicle scenario's file and its plan.
fn toy_plan_file() -> (PathBuf, tasks::plan::Plan) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    (root.join("scenarios/toy-vehicle.toml"), toy_plan().clone())
}

/// The faults of the sequence and of the task (what the plan says of the scenario's task).
fn sequence_faults(p: &tasks::plan::Plan) -> Vec<String> {
    tasks::verify::check_plan(p, &toy().0)
        .unwrap()
        .violations
        .into_iter()
        .filter(|v| matches!(v.kind, ViolationKind::Sequence | ViolationKind::Task))
        .map(|v| v.what)
        .collect()
}

// Item 4: the sequence as a whole.
#[test]
fn check_rejects_a_sequence_that_does_not_hold_together() {
    let sc = &toy().0;
    let good = toy_plan();
    assert!(sequence_faults(good).is_empty());
    // No movement at all.
    let mut none = good.clone();
    none.movements.clear();
    let e = tasks::verify::check_plan(&none, sc).unwrap_err();
    assert_eq!(
        e.to_string(),
        "movements is empty: a plan has at least one movement"
    );
    // Movements 2 and 3 deleted: the right hand carries a column it never grasped, the left
    // arm jumps from its grasp posture to the hand-over posture.
    let mut cut = good.clone();
    cut.movements.drain(1..3);
    for (k, m) in cut.movements.iter_mut().enumerate() {
        m.index = k + 1;
    }
    let faults = sequence_faults(&cut);
    let has = |s: &str| faults.iter().any(|f| f.contains(s));
    assert!(
        has("movements[1].segments[0].theta0 is not where the left arm's movement 1 ended"),
        "{faults:#?}"
    );
    // The scenario's second movement is the transport to the hand-over point: the plan's
    // is not, and what follows cannot be judged against the scenario.
    assert!(
        has("movements[1].kind is `return_home`, the scenario's movement `carry it to the hand-over point (left)` is a `transport`"),
        "{faults:#?}"
    );
    assert!(
        has("movements: the plan has 3 of the scenario's 5 movements"),
        "{faults:#?}"
    );
    // An infeasible problem.
    let mut infeasible = good.clone();
    infeasible.movements[0].problems[1].status = "infeasible".into();
    assert_eq!(
        sequence_faults(&infeasible),
        ["movements[0].problems[1] (`P1b`) has status `infeasible`, not a success (optimal, acceptable, feasible)"]
    );
    // A movement's scene emptied.
    let mut empty = good.clone();
    empty.movements[2].scene.clear();
    let faults = sequence_faults(&empty);
    assert_eq!(faults.len(), 8, "{faults:#?}");
    assert!(faults
        .iter()
        .all(|f| f.starts_with("movements[2].scene lacks `")));
    // Duplicate indices.
    let mut dup = good.clone();
    dup.movements[1].index = 1;
    let e = tasks::verify::check_plan(&dup, sc).unwrap_err();
    assert_eq!(e.field, "movements[1].index");
    // Through the CLI: exit 1 and the fault printed.
    let d = common::scratch("integrity", "sequence");
    let f = d.join("plan.json");
    tasks::files::write_json_atomic(&f, &cut).unwrap();
    let toy_file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenarios/toy-vehicle.toml");
    let o = run(&[
        "check",
        f.to_str().unwrap(),
        "--scenario",
        toy_file.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("the scenario's movement `"),
        "{}",
        common::stdout(&o)
    );
    // An unknown field in a plan is rejected, naming it.
    let mut v = serde_json::to_value(good).unwrap();
    v["movements"][0]["colour"] = serde_json::json!("blue");
    std::fs::write(&f, serde_json::to_string(&v).unwrap()).unwrap();
    let e = tasks::plan::file::read_plan(&f).unwrap_err().to_string();
    assert!(e.contains("unknown field `colour`"), "{e}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_closed_stdout_loses_nothing_and_panics_nowhere() {
    use std::process::Stdio;
    let d = common::scratch("integrity", "pipe");
    let f = d.join("one.toml");
    std::fs::write(&f, one_reach("", "")).unwrap();
    let out = d.join("out");
    let closed = |args: &[&str]| {
        let mut c = Command::new(exe())
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(c.stdout.take());
        c.wait_with_output().unwrap()
    };
    let o = closed(&["plan", f.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    let written = entries(&out);
    assert!(written.contains(&"plan.json".to_string()), "{written:?}");
    assert!(
        written.contains(&"movement1_joints.svg".to_string()),
        "{written:?}"
    );
    let plan_file = out.join("plan.json");
    let o = closed(&["check", plan_file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(!stderr(&o).contains("panicked"));
    let o = closed(&["solvers"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(!stderr(&o).contains("panicked"));
    std::fs::remove_dir_all(&d).unwrap();
}

// Item 7: the output folder is checked before solving; the output set is replaced whole.
#[test]
fn an_unwritable_output_folder_is_refused_before_solving() {
    let d = common::scratch("integrity", "out-file");
    let f = d.join("one.toml");
    std::fs::write(&f, one_reach("", "")).unwrap();
    let file = d.join("a_file");
    std::fs::write(&file, "not a folder").unwrap();
    for out in [file.to_str().unwrap(), "/dev/null"] {
        let o = run(&["plan", f.to_str().unwrap(), "--out", out]);
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        let err = stderr(&o);
        assert!(
            err.contains(&format!("output folder `{out}` cannot be written")),
            "{err}"
        );
        assert!(!err.contains("solving"), "{err}");
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "not a folder");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_new_output_set_replaces_the_old_one_whole() {
    let d = common::scratch("integrity", "out-set");
    let f = d.join("one.toml");
    std::fs::write(&f, one_reach("", "")).unwrap();
    let out = d.join("out");
    // Left by a run that was killed (no process has a pid above Linux's PID_MAX_LIMIT, 2^22).
    std::fs::create_dir_all(out.join(".bimanual-staging.99999999.0")).unwrap();
    for (name, text) in [
        ("plan.json", "old plan"),
        ("movement1_joints.svg", "old"),
        ("movement5_scene.svg", "stale"),
        (".plan.json.tmp.99999999.0", "left by kill -9"),
        ("notes.txt", "the user's"),
    ] {
        std::fs::write(out.join(name), text).unwrap();
    }
    // A plan that fails while solving leaves the previous set as it was, and what it knows in
    // plan.failed.json, marked incomplete, with the problem not solved (issue 14): here a
    // solver stopped after two iterations (a column out of reach is refused before any solve
    // since issue 24).
    let far = d.join("far.toml");
    std::fs::write(
        &far,
        one_reach("[solver]\nname = \"sqp\"\n[solver.sqp]\nmax_iter = 2\n", ""),
    )
    .unwrap();
    let o = run(&[
        "plan",
        far.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(out.join("plan.json")).unwrap(),
        "old plan"
    );
    assert_eq!(
        entries(&out),
        [
            "movement1_joints.svg",
            "movement5_scene.svg",
            "notes.txt",
            "plan.failed.json",
            "plan.json"
        ]
    );
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("plan.failed.json")).unwrap())
            .unwrap();
    assert_eq!(record["incomplete"]["mode"], "stopped", "{record}");
    assert_eq!(record["incomplete"]["unfinished"][0]["name"], "P1a");
    assert_eq!(record["movements"].as_array().map(Vec::len), Some(0));
    // A plan that succeeds replaces the set: the stale movement 5 plot is gone, the user's
    // file is left alone.
    let o = run(&["plan", f.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let left: Vec<String> = entries(&out)
        .into_iter()
        .filter(|n| n != "view.html")
        .collect();
    assert_eq!(
        left,
        [
            "movement1_hand_path.svg",
            "movement1_joints.svg",
            "movement1_scene.svg",
            "movement1_velocity.svg",
            "notes.txt",
            "plan.json"
        ]
    );
    assert!(tasks::plan::file::read_plan(out.join("plan.json")).is_ok());
    std::fs::remove_dir_all(&d).unwrap();
}

// Item 8: options per solver; `--solver` takes the chosen solver's section or its defaults.
#[test]
fn each_solver_takes_its_own_options() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let toy = Scenario::from_file(root.join("scenarios/toy-vehicle.toml")).unwrap();
    // The shipped scenario's `[solver.options]` (tol, max_iter) are sqp's: every other solver
    // runs with its defaults.
    assert_eq!(toy.solver.name, "sqp");
    assert_eq!(toy.solver.sections.keys().collect::<Vec<_>>(), ["sqp"]);
    for name in backends::SOLVER_NAMES {
        let s = tasks::scenario::solver::build_solver(&toy.solver, Some(name))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(s.name(), name);
    }
    // A section per solver, each checked when the scenario is read.
    let sections = "[solver]\nname = \"sqp\"\n[solver.sqp]\ntol = 1e-8\n[solver.slsqp]\nxtol_rel = 1e-9\n[solver.ipopt]\nmax_iter = 500\n";
    let sc = Scenario::from_str_at(&one_reach(sections, ""), "s.toml", None).unwrap();
    assert_eq!(
        sc.solver.sections.keys().collect::<Vec<_>>(),
        ["ipopt", "slsqp", "sqp"]
    );
    assert!(tasks::scenario::solver::build_solver(&sc.solver, Some("slsqp")).is_ok());
    let bad = "[solver]\nname = \"sqp\"\n[solver.slsqp]\ntol = 1e-8\n";
    let e = Scenario::from_str_at(&one_reach(bad, ""), "s.toml", None).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("s.toml: `solver.slsqp.tol`: solver `slsqp`: option `tol`"),
        "{e}"
    );
    let both = "[solver]\nname = \"sqp\"\n[solver.options]\ntol = 1e-8\n[solver.sqp]\ntol = 1e-7\n";
    let (field, _) =
        invalid(Scenario::from_str_at(&one_reach(both, ""), "s.toml", None).unwrap_err());
    assert_eq!(field, "solver.options");
    let unknown = "[solver]\nname = \"sqp\"\n[solver.cplex]\ntol = 1e-8\n";
    let (field, _) =
        invalid(Scenario::from_str_at(&one_reach(unknown, ""), "s.toml", None).unwrap_err());
    assert_eq!(field, "solver.cplex");
    // `solvers` lists every name `--solver` accepts.
    let o = run(&["solvers"]);
    assert_eq!(o.status.code(), Some(0));
    let listed: Vec<String> = String::from_utf8_lossy(&o.stdout)
        .lines()
        .map(|l| l.split_whitespace().next().unwrap_or("").to_string())
        .collect();
    assert_eq!(listed, backends::SOLVER_NAMES);
}

// Item 5: the robot a plan was made with is pinned by its hash and found from the plan file.
#[test]
fn a_plan_is_checked_only_against_the_robot_it_was_made_with() {
    let d = common::scratch("integrity", "robot");
    std::fs::create_dir_all(d.join("robots")).unwrap();
    std::fs::create_dir_all(d.join("scenarios")).unwrap();
    let robot = d.join("robots/arm.toml");
    std::fs::write(&robot, robot_model::AROS_TOML).unwrap();
    let sc = d.join("scenarios/one.toml");
    std::fs::write(&sc, one_reach("robot = \"../robots/arm.toml\"", "")).unwrap();
    let out = d.join("out");
    let o = run(&["plan", sc.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // The plan names the file from its own folder, with the hash of its text.
    let plan_file = out.join("plan.json");
    let p = tasks::plan::file::read_plan(&plan_file).unwrap();
    assert_eq!(p.robot, "../robots/arm.toml");
    assert_eq!(
        p.robot_sha256,
        tasks::files::sha256_hex(robot_model::AROS_TOML.as_bytes())
    );
    // `check` run from another folder finds it.
    let check_from = |dir: &std::path::Path| {
        Command::new(exe())
            .current_dir(dir)
            .args(["check", plan_file.to_str().unwrap()])
            .output()
            .unwrap()
    };
    let o = check_from(std::path::Path::new("/"));
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // The robot file edited (a wrist sphere 1 mm larger): refused, both hashes and both files
    // named.
    let edited = robot_model::AROS_TOML.replace("wrist = 60.0", "wrist = 61.0");
    assert_ne!(edited, robot_model::AROS_TOML);
    std::fs::write(&robot, &edited).unwrap();
    let o = check_from(&d);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(e.contains(&p.robot_sha256), "{e}");
    assert!(
        e.contains(&tasks::files::sha256_hex(edited.as_bytes())),
        "{e}"
    );
    assert!(e.contains("plan.json") && e.contains("arm.toml"), "{e}");
    assert!(e.contains("not checked against another robot"), "{e}");
    // The robot file gone: an error naming it, once.
    std::fs::remove_file(&robot).unwrap();
    let o = check_from(&d);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains("arm.toml") && e.matches("os error 2").count() == 1,
        "{e}"
    );
    // A plan of the shipped robot whose hash was changed is refused too.
    let mut q = synthetic(GOOD, None);
    q.robot_sha256 = "0".repeat(64);
    let f = d.join("builtin.json");
    tasks::files::write_json_atomic(&f, &q).unwrap();
    let o = run(&["check", f.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("`builtin:aros` has SHA-256"),
        "{}",
        stderr(&o)
    );
    std::fs::remove_dir_all(&d).unwrap();
}

/// `[settings]` followed by `settings`, then the one-reach scenario.
fn with_settings(settings: &str) -> String {
    one_reach(&format!("[settings]\n{settings}\n"), "")
}

// Item 9: bounds on sizes and values, each naming the field in the file's units.
#[test]
fn sizes_and_values_beyond_their_bounds_are_refused() {
    let field = |text: &str| invalid(Scenario::from_str_at(text, "b.toml", None).unwrap_err());
    let (f, m) = field(&with_settings("n_t = 10000"));
    assert_eq!(
        (f.as_str(), m.as_str()),
        ("settings.n_t", "is 10000, expected 2 to 1000")
    );
    // The largest N_T is accepted in a small scene.
    let sc = Scenario::from_str_at(&with_settings("n_t = 1000"), "b.toml", None).unwrap();
    assert_eq!(sc.settings.n_t, 1000);
    // ... and refused in a scene of 312 objects, for its estimated memory.
    let mut balls = String::new();
    for i in 0..8 {
        for j in 0..39 {
            balls.push_str(&format!(
                "[[objects]]\nname = \"ball{i}_{j}\"\nshape = \"ellipsoid\"\ncentre = [{}, {}, -550.0]\nsemi_axes = [10.0, 10.0, 10.0]\n",
                1200 + 100 * i,
                -1900 + 100 * j
            ));
        }
    }
    let crowded = one_reach("[settings]\nn_t = 1000\n", &balls);
    let (f, m) = field(&crowded);
    assert_eq!(f, "settings.n_t");
    let rows = tasks::scenario::settings::bounce_rows_bound(1000, 313);
    assert!(
        m.starts_with(&format!(
            "is 1000 with 313 objects: the bounce problems would have up to {rows} rows and need about"
        )) && m.contains("GiB, above the bound of 4 GiB"),
        "{m}"
    );
    // The same scene at the default N_T is fine.
    assert!(Scenario::from_str_at(&one_reach("", &balls), "b.toml", None).is_ok());
    // Durations: positive and within 0.1 s to 60 s, said in seconds.
    let (f, m) = field(&with_settings("td = 1e-300"));
    assert_eq!(
        (f.as_str(), m.as_str()),
        ("settings.td", "is 1e-300 s, expected 0.1 s to 60 s")
    );
    let (f, _) = field(&with_settings("td = -1.0"));
    assert_eq!(f, "settings.td");
    let (f, _) = field(&with_settings("tb = 1.0"));
    assert_eq!(f, "settings.tb");
    // Positions: an object 4.4 m under the table top, one 10 km away, a target out of reach.
    let (f, m) = field(&one_reach("", &blob("deep", [500.0, 0.0, -5000.0])));
    assert_eq!(f, "objects[1].centre");
    assert_eq!(
        m,
        "is at z = -5000 mm, 4400.0 mm under the table top (z = -600 mm): objects stand on or above the table"
    );
    let (f, m) = field(&one_reach("", &blob("far", [1e7, 0.0, -500.0])));
    assert_eq!(f, "objects[1].centre");
    assert!(m.contains("outside the workspace"), "{m}");
    let carry = one_reach("", "").replace(
        "grip = { offset = -60.0, x7 = \"down\" }",
        "grip = { offset = -60.0, x7 = \"down\" }\n[[movements]]\nname = \"carry\"\narm = \"left\"\nkind = \"transport\"\nobject = \"column\"\nto = [400.0, 150.0, -900.0]",
    );
    let (f, m) = field(&carry);
    assert_eq!(f, "movements[1].to");
    assert!(m.contains("under the table top"), "{m}");
    // `check` has the same bounds.
    let robot = Robot::aros();
    let mut p = synthetic(GOOD, None);
    p.settings.n_t = 100_000;
    let e = tasks::verify::check_stated(&p, &robot).unwrap_err();
    assert_eq!(e.to_string(), "settings.n_t is 100000, expected 2 to 1000");
    let mut p = synthetic(GOOD, None);
    p.movements[0].segments[0].td = 1e-300;
    let e = tasks::verify::check_stated(&p, &robot).unwrap_err();
    assert_eq!(e.field, "movements[0].segments[0].td");
}

// Item 9: `plan` checks its plan as `check` does, whatever N_T, and fails with it.
#[test]
fn plan_fails_when_its_plan_fails_the_check() {
    let d = common::scratch("integrity", "self-check");
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let toy = std::fs::read_to_string(root.join("scenarios/toy-vehicle.toml")).unwrap();
    assert!(toy.contains("\nn_t = 20 "));
    let sc = d.join("coarse.toml");
    std::fs::write(&sc, toy.replace("\nn_t = 20 ", "\nn_t = 2 ")).unwrap();
    let out = d.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("plan.json"), "the previous plan").unwrap();
    let o = run(&["plan", sc.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("error: the plan fails its check ("), "{e}");
    assert!(e.contains("N_T = 2): nothing in"), "{e}");
    // The report names the collisions of movement 1: at N_T = 2 its bounce problem has one
    // sample that moves (t = 0.5 s), and no margin there keeps the whole movement clear (the
    // margins between samples keep an answer that still dips; the check judges it).
    let report = common::stdout(&o);
    assert!(
        report.contains("movement 1 at t = ") && report.contains(": Collision: sphere `left."),
        "{report}"
    );
    // The previous set is left alone; the failed plan is kept beside it, and `check` agrees.
    assert_eq!(entries(&out), ["plan.failed.json", "plan.json"]);
    assert_eq!(
        std::fs::read_to_string(out.join("plan.json")).unwrap(),
        "the previous plan"
    );
    let failed = out.join("plan.failed.json");
    let o = run(&["check", failed.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    std::fs::remove_dir_all(&d).unwrap();
}

// A movement without any problem is not a plan's movement.
#[test]
fn check_refuses_a_movement_without_problems() {
    let mut p = toy_plan().clone();
    assert!(tasks::verify::check_plan(&p, &toy().0).unwrap().passed());
    p.movements[0].problems.clear();
    let report = tasks::verify::check_plan(&p, &toy().0).unwrap();
    assert!(!report.passed());
    let faults: Vec<&str> = report.violations.iter().map(|v| v.what.as_str()).collect();
    assert_eq!(
        faults,
        ["movements[0].problems is empty: every movement is made by solved problems"]
    );
    let d = common::scratch("integrity", "no-problems");
    let f = d.join("plan.json");
    tasks::files::write_json_atomic(&f, &p).unwrap();
    let toy_file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenarios/toy-vehicle.toml");
    let o = run(&[
        "check",
        f.to_str().unwrap(),
        "--scenario",
        toy_file.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        common::stdout(&o).contains("problems is empty"),
        "{}",
        common::stdout(&o)
    );
    std::fs::remove_dir_all(&d).unwrap();
}

// Item 10: each message once, naming the file and the field in the file's units; exit codes.
#[test]
fn messages_say_what_is_wrong_once_and_exit_codes_hold() {
    let d = common::scratch("integrity", "messages");
    let path = |name: &str| d.join(name).to_str().unwrap().to_string();
    let fails = |args: &[&str], code: i32| {
        let o = run(args);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(code), "{args:?}: {e}");
        assert!(!e.contains("panicked"), "{e}");
        e
    };
    // Missing files: the OS's reason once.
    let e = fails(&["plan", &path("none.toml")], 1);
    assert_eq!(
        e,
        format!(
            "error: cannot read scenario `{}`: No such file or directory (os error 2)\n",
            path("none.toml")
        )
    );
    let e = fails(&["check", &path("none.json")], 1);
    assert_eq!(e.matches("os error 2").count(), 1, "{e}");
    std::fs::write(d.join("r.toml"), one_reach("robot = \"nowhere.toml\"", "")).unwrap();
    let e = fails(&["plan", &path("r.toml")], 1);
    assert_eq!(e.matches("os error 2").count(), 1, "{e}");
    assert!(
        e.contains("robot file `") && e.contains("nowhere.toml"),
        "{e}"
    );
    // Settings: the field path and the file's unit (degrees where the file says degrees).
    std::fs::write(d.join("s.toml"), with_settings("limit_margin_deg = 20")).unwrap();
    let e = fails(&["plan", &path("s.toml")], 1);
    assert_eq!(
        e,
        format!(
            "error: {}: `settings.limit_margin_deg`: is 20 deg, expected 0 deg to less than 11.46 deg (0.2 rad)\n",
            path("s.toml")
        )
    );
    // An Ipopt option Ipopt does not know, and one it refuses only when the solve starts: an
    // error of the file's option, before anything is solved.
    for (option, field) in [
        ("foo_bar = 1.0", "solver.ipopt.foo_bar"),
        (
            "tol = 1e-7\nlinear_solver = \"ma57\"",
            "solver.ipopt.linear_solver",
        ),
    ] {
        let text = one_reach(
            &format!("[solver]\nname = \"ipopt\"\n[solver.ipopt]\n{option}\n"),
            "",
        );
        let (f, m) = invalid(Scenario::from_str_at(&text, "o.toml", None).unwrap_err());
        assert_eq!(f, field, "{m}");
        std::fs::write(d.join("o.toml"), &text).unwrap();
        let e = fails(&["plan", &path("o.toml"), "--out", &path("o-out")], 1);
        assert!(
            e.starts_with(&format!("error: {}: `{field}`: ", path("o.toml"))),
            "{e}"
        );
        assert!(!e.contains("not solved") && !e.contains("worst"), "{e}");
    }
    assert!(!d.join("o-out").join("plan.json").exists());
    // An object the hand cannot open around: the movement and the object named.
    let wide = one_reach("", "").replace("diameter = 90.0", "diameter = 400.0");
    let (f, m) = invalid(Scenario::from_str_at(&wide, "w.toml", None).unwrap_err());
    assert_eq!(f, "movements[0].object");
    assert_eq!(
        m,
        "movement `reach` cannot grasp object `column`: its diameter 400 mm is wider than the hand opens (285.7 mm)"
    );
    // Usage errors exit 2 (clap's), other errors 1, and no input makes a panic (101).
    fails(&["frobnicate"], 2);
    fails(&["plan"], 2);
    fails(&["plan", &path("s.toml"), "--starts", "many"], 2);
    fails(&["check", d.to_str().unwrap()], 1);
    fails(&["check", "/dev/null"], 1);
    fails(&["plan", "/dev/null"], 1);
    std::fs::write(d.join("one.toml"), one_reach("", "")).unwrap();
    fails(&["plan", &path("one.toml"), "--starts", "0"], 1);
    // Golden files: negative or repeated tolerances and repeated problems are refused, naming
    // the file and the field, before anything is solved.
    let good = serde_json::json!({
        "schema": "bimanual-golden/1", "scenario": "one", "solver": "sqp",
        "tolerances": {"objective_rel": 1e-6, "objective_abs": 1e-9, "feasibility": 1e-6, "kkt": 1e-6},
        "problems": [{"name": "P1a", "n": 7, "m": 381, "status": "optimal", "objective": 1.0},
                     {"name": "P1b", "n": 9, "m": 7960, "status": "optimal", "objective": 0.2}]
    });
    let g = d.join("golden.json");
    let golden = |v: &serde_json::Value| {
        std::fs::write(&g, serde_json::to_string_pretty(v).unwrap()).unwrap();
        tasks::study::regress::read_golden(&g)
            .map(|_| ())
            .map_err(|e| e.to_string())
    };
    assert_eq!(golden(&good), Ok(()));
    let mut neg = good.clone();
    neg["tolerances"]["kkt"] = serde_json::json!(-1e-6);
    let e = golden(&neg).unwrap_err();
    assert_eq!(
        e,
        format!(
            "golden file `{}`: `tolerances.kkt`: is -0.000001, expected a finite number >= 0",
            g.display()
        )
    );
    let mut dup = good.clone();
    dup["problems"][1]["name"] = serde_json::json!("P1a");
    let e = golden(&dup).unwrap_err();
    assert!(
        e.ends_with("`problems[1].name`: `P1a` is recorded twice (also problems[0])"),
        "{e}"
    );
    let mut unknown = good.clone();
    unknown["tolerances"]["objective"] = serde_json::json!(1.0);
    assert!(golden(&unknown)
        .unwrap_err()
        .contains("`tolerances`: unknown field `objective`"));
    // A key written twice in the file.
    let twice = serde_json::to_string_pretty(&good)
        .unwrap()
        .replace("\"kkt\": 1e-6", "\"kkt\": 1e-6, \"kkt\": 1.0");
    std::fs::write(&g, &twice).unwrap();
    let e = tasks::study::regress::read_golden(&g)
        .unwrap_err()
        .to_string();
    assert!(e.contains("duplicate field `kkt`"), "{e}");
    // Through the CLI: exit 1, before any solve.
    golden(&dup).unwrap_err();
    let o = run(&[
        "regress",
        &path("one.toml"),
        "--golden",
        g.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("recorded twice") && !stderr(&o).contains("solving"),
        "{}",
        stderr(&o)
    );
    std::fs::remove_dir_all(&d).unwrap();
}
