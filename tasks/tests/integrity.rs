//! Issue 12: plan integrity. Every arm at rest is checked, by the planner before solving and
//! by `check` at every sample; every start posture is checked; the CLI loses no result.
#![allow(clippy::unwrap_used)]

use robot_model::{Arm, Robot};
use std::path::PathBuf;
use std::process::{Command, Output};
use tasks::check::ViolationKind;
use tasks::scenario::{Scenario, ScenarioError};
use tasks::sequence::{plan, Quiet};
use tasks::PlanError;

fn exe() -> &'static str {
    env!("CARGO_BIN_EXE_bimanual")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tasks-integrity-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(args: &[&str]) -> Output {
    Command::new(exe()).args(args).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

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
    let d = scratch("idle");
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
    o.cylinder = None;
    o.shape = robot_model::Ellipsoid {
        centre: home_palm(Arm::Right),
        semi_axes: [60.0; 3],
        euler: [0.0; 3],
    };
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
            let s = tasks::check::rest_spheres(m, &q, &[]);
            if tasks::check::deepest_penetration(&robot.torso, robot.table_height, &s, &[], &[])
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
    let d = scratch("check-idle");
    let p = synthetic_plan();
    let mut bad = p.clone();
    bad.movements[0].scene.push(tasks::plan::ObjectOut {
        name: "blob".into(),
        centre: home_palm(Arm::Right),
        semi_axes: [60.0; 3],
        euler: [0.0; 3],
    });
    let report = tasks::check::check_plan(&bad, &Robot::aros()).unwrap();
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
    let f = d.join("under.json");
    tasks::io::write_json_atomic(&f, &under).unwrap();
    let o = run(&["check", f.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("sphere `right.") && out.contains("into `table`"),
        "{out}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

/// The left arm from home to a nearby posture, the right arm idle at home, no objects (the
/// plan of `tests/check.rs`).
fn synthetic_plan() -> tasks::plan::Plan {
    use tasks::plan::*;
    let robot = Robot::aros();
    let left = robot.arm(Arm::Left);
    let theta0 = left.home().to_vec();
    let mut thetaf = theta0.clone();
    thetaf[0] -= 0.3;
    thetaf[3] -= 0.3;
    let qf: [f64; 11] = thetaf.clone().try_into().unwrap();
    let pose = left.forward(&qf);
    let x_tar = std::array::from_fn(|i| pose.palm()[i] + 100.0 * pose.z7()[i]);
    let seg = SegmentOut {
        t_start: 0.0,
        td: 1.0,
        tb: 0.5,
        theta0,
        thetaf,
        thetab: None,
        target: Some(TargetOut {
            x_tar,
            z_tar: pose.x7(),
            d_ho: 100.0,
        }),
    };
    let idle = robot.arm(Arm::Right).home().to_vec();
    let mut m = MovementOut {
        index: 1,
        name: "reach".into(),
        kind: "return_home".into(),
        arm: "left".into(),
        object: None,
        exempt: vec![],
        scene: vec![],
        carried: None,
        idle_carried: None,
        idle_posture: idle,
        segments: vec![seg],
        problems: vec![],
        times: vec![],
        right: vec![],
        left: vec![],
        hand_path: vec![],
    };
    fill_samples(&mut m, 20);
    Plan {
        schema: SCHEMA.into(),
        scenario: "synthetic".into(),
        robot: "builtin:aros".into(),
        table_height: robot.table_height,
        solver: "none".into(),
        settings: SettingsOut {
            td: 1.0,
            tb: 0.5,
            n_t: 20,
            pose_mode: "equality".into(),
            obstacle_clearance: 5.0,
            target_clearance: vec![(0.8, 50.0)],
            limit_margin: 0.0175,
            sample_margin: 0.5,
        },
        scene: vec![],
        movements: vec![m],
    }
}

/// The samples of a one-segment movement as the planner writes them.
fn fill_samples(m: &mut tasks::plan::MovementOut, n_t: usize) {
    let robot = Robot::aros();
    let arm = if m.arm == "left" {
        Arm::Left
    } else {
        Arm::Right
    };
    let s = &m.segments[0];
    let q0: [f64; 11] = s.theta0.clone().try_into().unwrap();
    let qf: [f64; 11] = s.thetaf.clone().try_into().unwrap();
    let qb: [f64; 11] = s.thetab.clone().map_or(q0, |b| b.try_into().unwrap());
    let taus: Vec<f64> = (0..=n_t).map(|i| i as f64 / n_t as f64).collect();
    let qs = tasks::trajectory::sample_postures(&q0, &qf, &qb, s.tb, &taus);
    m.times = taus.iter().map(|t| s.t_start + t * s.td).collect();
    m.hand_path = qs
        .iter()
        .map(|q| robot.arm(arm).forward(q).frames[7].p)
        .collect();
    let moving: Vec<Vec<f64>> = qs.iter().map(|q| q.to_vec()).collect();
    let idle = vec![m.idle_posture.clone(); taus.len()];
    (m.left, m.right) = if arm == Arm::Left {
        (moving, idle)
    } else {
        (idle, moving)
    };
}

// Item 3: the recorded samples are compared with the segments.
#[test]
fn recorded_samples_that_differ_from_the_segments_are_rejected() {
    let robot = Robot::aros();
    let good = synthetic_plan();
    assert!(tasks::check::check_plan(&good, &robot).unwrap().passed());
    // The idle right arm's theta_2 at sample 5 turned 1.5 rad down in the recorded samples
    // only: the segments and the idle posture are unchanged.
    let mut bad = good.clone();
    bad.movements[0].right[5][1] -= 1.5;
    bad.movements[0].times[7] += 1e-3;
    bad.movements[0].hand_path[20][2] -= 340.0;
    let report = tasks::check::check_plan(&bad, &robot).unwrap();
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
    // Through the CLI: exit 1, the sample named.
    let d = scratch("samples");
    let f = d.join("plan.json");
    tasks::io::write_json_atomic(&f, &bad).unwrap();
    let o = run(&["check", f.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stdout).contains("movements[0].right[5][1]"));
    // A sample missing: malformed, naming the array.
    let mut short = good.clone();
    short.movements[0].left.pop();
    let e = tasks::check::check_plan(&short, &robot).unwrap_err();
    assert_eq!(e.field, "movements[0].left");
    assert_eq!(e.problem, "has 20 samples, expected 21 (from the segments)");
    std::fs::remove_dir_all(&d).unwrap();
}

/// The toy-vehicle plan, made once for this binary.
fn toy_plan() -> &'static tasks::plan::Plan {
    static PLAN: std::sync::OnceLock<tasks::plan::Plan> = std::sync::OnceLock::new();
    PLAN.get_or_init(|| {
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
        let sc = Scenario::from_file(root.join("scenarios/toy-vehicle.toml")).unwrap();
        let s = tasks::solver_setup::build_solver(&sc.solver, None).unwrap();
        plan(&sc, s.as_ref(), &mut Quiet).unwrap()
    })
}

fn sequence_faults(p: &tasks::plan::Plan) -> Vec<String> {
    tasks::check::check_plan(p, &Robot::aros())
        .unwrap()
        .violations
        .into_iter()
        .filter(|v| v.kind == ViolationKind::Sequence)
        .map(|v| v.what)
        .collect()
}

// Item 4: the sequence as a whole.
#[test]
fn check_rejects_a_sequence_that_does_not_hold_together() {
    let robot = Robot::aros();
    let good = toy_plan();
    assert!(sequence_faults(good).is_empty());
    // No movement at all.
    let mut none = good.clone();
    none.movements.clear();
    let e = tasks::check::check_plan(&none, &robot).unwrap_err();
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
    assert!(
        has(
            "movements[2].carried: the right hand carries `magenta_column`, which it never grasped"
        ),
        "{faults:#?}"
    );
    assert!(
        has("movements[1]: the left hand lets go of `magenta_column`, which no other hand holds"),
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
    let e = tasks::check::check_plan(&dup, &robot).unwrap_err();
    assert_eq!(e.field, "movements[1].index");
    // Through the CLI: exit 1 and the fault printed.
    let d = scratch("sequence");
    let f = d.join("plan.json");
    tasks::io::write_json_atomic(&f, &cut).unwrap();
    let o = run(&["check", f.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stdout).contains("which it never grasped"));
    // An unknown field in a plan is rejected, naming it.
    let mut v = serde_json::to_value(good).unwrap();
    v["movements"][0]["colour"] = serde_json::json!("blue");
    std::fs::write(&f, serde_json::to_string(&v).unwrap()).unwrap();
    let e = tasks::io::read_plan(&f).unwrap_err().to_string();
    assert!(e.contains("unknown field `colour`"), "{e}");
    std::fs::remove_dir_all(&d).unwrap();
}

fn files(d: &std::path::Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

// Item 6: a closed stdout: no panic, the files written, the command's own exit code.
#[test]
fn a_closed_stdout_loses_nothing_and_panics_nowhere() {
    use std::process::Stdio;
    let d = scratch("pipe");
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
    let written = files(&out);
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
    let d = scratch("out-file");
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
    let d = scratch("out-set");
    let f = d.join("one.toml");
    std::fs::write(&f, one_reach("", "")).unwrap();
    let out = d.join("out");
    std::fs::create_dir_all(out.join(".bimanual-staging.1.0")).unwrap();
    for (name, text) in [
        ("plan.json", "old plan"),
        ("movement1_joints.svg", "old"),
        ("movement5_scene.svg", "stale"),
        (".plan.json.tmp.1.0", "left by kill -9"),
        ("notes.txt", "the user's"),
    ] {
        std::fs::write(out.join(name), text).unwrap();
    }
    // A plan that fails while solving leaves the previous set as it was.
    let far = d.join("far.toml");
    std::fs::write(
        &far,
        one_reach("", "").replace("[725.0, 750.0]", "[1500.0, 440.0]"),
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
        files(&out),
        [
            "movement1_joints.svg",
            "movement5_scene.svg",
            "notes.txt",
            "plan.json"
        ]
    );
    // A plan that succeeds replaces the set: the stale movement 5 plot is gone, the user's
    // file is left alone.
    let o = run(&["plan", f.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let left: Vec<String> = files(&out)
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
    assert!(tasks::io::read_plan(out.join("plan.json")).is_ok());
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
        let s = tasks::solver_setup::build_solver(&toy.solver, Some(name))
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
    assert!(tasks::solver_setup::build_solver(&sc.solver, Some("slsqp")).is_ok());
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
