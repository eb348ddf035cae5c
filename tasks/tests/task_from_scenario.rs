//! Issue 25, items 1 to 5: `check` derives the task from the scenario the plan pins, never from
//! what the plan says of itself. Each tampered plan fails `check_plan` (the scenario's rules)
//! where the plan's own words (`check_stated`, what `check` used to judge by) let it pass.
#![allow(clippy::unwrap_used)]

mod common;

use common::{root, run, stderr, stdout};
use std::sync::OnceLock;
use tasks::plan::Plan;
use tasks::scenario::Scenario;
use tasks::verify::{check_plan, check_stated, CheckReport, ViolationKind};

fn the_scenario() -> &'static Scenario {
    static SC: OnceLock<Scenario> = OnceLock::new();
    SC.get_or_init(|| Scenario::from_file(root().join("scenarios/toy-vehicle.toml")).unwrap())
}

fn the_plan() -> &'static Plan {
    static PLAN: OnceLock<Plan> = OnceLock::new();
    PLAN.get_or_init(|| common::plan_own(the_scenario()).unwrap())
}

fn has(r: &CheckReport, kind: ViolationKind, what: &[&str]) -> bool {
    r.violations
        .iter()
        .any(|v| v.kind == kind && what.iter().all(|w| v.what.contains(w)))
}

/// The plan with movement 2 (the transport of the column, which starts standing on the table)
/// swung so that the held column goes into the table: the first of a few bounce postures that
/// does, by `check_plan`.
fn column_into_the_table() -> Plan {
    let sc = the_scenario();
    for j in [1, 3, 0, 2] {
        for d in [0.4, -0.4, 0.8, -0.8] {
            let mut p = the_plan().clone();
            let seg = &mut p.movements[1].segments[0];
            seg.thetab.as_mut().unwrap()[j] += d;
            let r = check_plan(&p, sc).unwrap();
            if has(
                &r,
                ViolationKind::Collision,
                &["held object `magenta_column` into `table`"],
            ) {
                return p;
            }
        }
    }
    panic!("no bounce posture of movement 2 drives the column into the table");
}

#[test]
fn the_shipped_plan_passes_against_its_scenario() {
    let r = check_plan(the_plan(), the_scenario()).unwrap();
    assert!(r.passed(), "{r}");
}

// Item 1: the table is the robot's.
#[test]
fn a_plan_that_moves_the_table_away_is_judged_by_the_robots_table() {
    let mut p = column_into_the_table();
    p.table_height = -3000.0;
    let r = check_plan(&p, the_scenario()).unwrap();
    assert!(
        has(
            &r,
            ViolationKind::Collision,
            &["held object `magenta_column` into `table`"]
        ),
        "{r}"
    );
    assert!(
        has(&r, ViolationKind::Task, &["table_height", "-3000"]),
        "{r}"
    );
    // By its own words the column is 2.4 m above the table.
    let stated = check_stated(&p, &the_scenario().robot).unwrap();
    assert!(
        !has(&stated, ViolationKind::Collision, &["into `table`"]),
        "{stated}"
    );
}

// Item 2: the held object is the scenario's.
#[test]
fn a_shrunk_held_object_is_measured_as_the_scenarios() {
    let mut p = column_into_the_table();
    for m in &mut p.movements {
        for c in [m.carried.as_mut(), m.idle_carried.as_mut()]
            .into_iter()
            .flatten()
        {
            if let Some(cyl) = c.cylinder.as_mut() {
                cyl.radius = 0.01;
                cyl.half_height = 0.01;
            }
        }
    }
    let r = check_plan(&p, the_scenario()).unwrap();
    assert!(
        has(
            &r,
            ViolationKind::Collision,
            &["held object `magenta_column` into `table`"]
        ),
        "{r}"
    );
    assert!(
        has(
            &r,
            ViolationKind::Task,
            &[
                "movements[1].carried",
                "magenta_column",
                "not the scenario's object"
            ]
        ),
        "{r}"
    );
    let stated = check_stated(&p, &the_scenario().robot).unwrap();
    assert!(
        !has(
            &stated,
            ViolationKind::Collision,
            &["held object `magenta_column` into `table`"]
        ),
        "{stated}"
    );
}

// Item 3: an exemption is the scenario's, not the plan's.
#[test]
fn an_exemption_the_scenario_does_not_give_exempts_nothing() {
    // `wheel1` moved (in the scenario and the plan alike) to where the left hand passes in
    // mid-movement 1.
    let mut sc = the_scenario().clone();
    let mut p = the_plan().clone();
    let m = &p.movements[0];
    let mid = m.hand_path[m.hand_path.len() / 2];
    for o in sc.objects.iter_mut().filter(|o| o.name == "wheel1") {
        o.shape.centre = mid;
    }
    for o in p
        .scene
        .iter_mut()
        .chain(p.movements.iter_mut().flat_map(|m| m.scene.iter_mut()))
        .filter(|o| o.name == "wheel1")
    {
        o.centre = mid;
    }
    let r = check_plan(&p, &sc).unwrap();
    assert!(has(&r, ViolationKind::Collision, &["into `wheel1`"]), "{r}");
    // The plan exempts it as carried: nothing carries it.
    p.movements[0]
        .exempt
        .push(("wheel1".into(), "carried".into()));
    let r = check_plan(&p, &sc).unwrap();
    assert!(
        r.violations.iter().any(|v| v.movement == 1
            && v.kind == ViolationKind::Collision
            && v.what.contains("into `wheel1`")),
        "{r}"
    );
    assert!(
        has(
            &r,
            ViolationKind::Task,
            &["movements[0].exempt", "[wheel1, carried]"]
        ),
        "{r}"
    );
    let stated = check_stated(&p, &sc.robot).unwrap();
    assert!(
        !stated
            .violations
            .iter()
            .any(|v| v.movement == 1 && v.what.contains("into `wheel1`")),
        "{stated}"
    );
}

// Item 4: a grasp is judged against the target that the object and the grip give.
#[test]
fn a_reach_that_stops_short_fails_whatever_target_it_records() {
    let sc = the_scenario();
    let mut p = the_plan().clone();
    // Movement 1's reach ends with the elbow (theta_4) 0.3 rad more bent; the recorded target
    // is moved to where the hand then is.
    let seg = &mut p.movements[0].segments[0];
    seg.thetaf[3] -= 0.3;
    let q: [f64; 11] = std::array::from_fn(|j| seg.thetaf[j]);
    let left = sc.robot.arm(robot_model::Arm::Left);
    let pose = left.forward(&q);
    let t = seg.target.as_mut().unwrap();
    let (f7, d) = (pose.frames[7], t.d_ho);
    let off: f64 = (0..3)
        .map(|i| (f7.p[i] + d * f7.z[i] - t.x_tar[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(off > 20.0, "the hand moved {off} mm");
    t.x_tar = std::array::from_fn(|i| f7.p[i] + d * f7.z[i]);
    t.z_tar = f7.x;
    let r = check_plan(&p, sc).unwrap();
    let v = r
        .violations
        .iter()
        .find(|v| v.kind == ViolationKind::TargetPosition && v.movement == 1)
        .unwrap_or_else(|| panic!("{r}"));
    assert!((v.amount - off).abs() < 1e-6, "{} vs {off}", v.amount);
    assert!(
        has(
            &r,
            ViolationKind::Task,
            &["movements[0].segments[0].target.x_tar"]
        ),
        "{r}"
    );
    let stated = check_stated(&p, &sc.robot).unwrap();
    assert!(
        !stated
            .violations
            .iter()
            .any(|v| v.kind == ViolationKind::TargetPosition && v.movement == 1),
        "{stated}"
    );
}

// Item 5: the contact schedule is the scenario's.
#[test]
fn a_contact_schedule_the_scenario_does_not_give_allows_nothing() {
    let sc = the_scenario();
    let mut p = the_plan().clone();
    // The fingers flexed 0.4 rad beyond the grasp at the bounce posture: into the column
    // before the contact.
    let seg = &mut p.movements[0].segments[0];
    let thetaf = seg.thetaf.clone();
    let b = seg.thetab.as_mut().unwrap();
    for j in 8..11 {
        b[j] = thetaf[j] + 0.4;
    }
    let beyond = ["into `magenta_column` beyond the contact schedule"];
    assert!(has(
        &check_plan(&p, sc).unwrap(),
        ViolationKind::Collision,
        &beyond
    ));
    p.settings.target_clearance = vec![(0.8, -1000.0)];
    let r = check_plan(&p, sc).unwrap();
    assert!(has(&r, ViolationKind::Collision, &beyond), "{r}");
    assert!(
        has(&r, ViolationKind::Task, &["settings.target_clearance"]),
        "{r}"
    );
    let stated = check_stated(&p, &sc.robot).unwrap();
    assert!(!has(&stated, ViolationKind::Collision, &beyond), "{stated}");
}

// The pin: a plan names its scenario file and its hash; `check` finds it from the plan, or
// takes it from `--scenario`, and refuses another scenario or none.
#[test]
fn check_finds_the_scenario_from_the_plan_and_refuses_another() {
    let d = common::scratch("task_from_scenario", "pin");
    let sc = d.join("toy.toml");
    let text = std::fs::read_to_string(root().join("scenarios/toy-vehicle.toml")).unwrap();
    std::fs::write(&sc, &text).unwrap();
    let out = d.join("out");
    let o = run(&["plan", sc.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let plan_file = out.join("plan.json");
    let p = tasks::plan::file::read_plan(&plan_file).unwrap();
    assert_eq!(p.scenario_file, "../toy.toml");
    assert_eq!(p.scenario_sha256, tasks::files::sha256_hex(text.as_bytes()));
    let o = run(&["check", plan_file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    // The scenario moved: found with --scenario.
    let moved = d.join("moved.toml");
    std::fs::rename(&sc, &moved).unwrap();
    let o = run(&["check", plan_file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("toy.toml") && stderr(&o).contains("cannot read it"),
        "{}",
        stderr(&o)
    );
    let o = run(&[
        "check",
        plan_file.to_str().unwrap(),
        "--scenario",
        moved.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    // Edited (an object 1 mm farther): refused, both hashes named.
    let edited = text.replacen("centre = [430.0, -620.0]", "centre = [431.0, -620.0]", 1);
    assert_ne!(edited, text);
    std::fs::write(&moved, &edited).unwrap();
    let o = run(&[
        "check",
        plan_file.to_str().unwrap(),
        "--scenario",
        moved.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains(&p.scenario_sha256) && e.contains(&tasks::files::sha256_hex(edited.as_bytes())),
        "{e}"
    );
    assert!(e.contains("not checked against another scenario"), "{e}");
    // A plan without a pin is not judged.
    let mut none = p.clone();
    none.scenario_sha256.clear();
    tasks::files::write_json_atomic(&plan_file, &none).unwrap();
    let o = run(&[
        "check",
        plan_file.to_str().unwrap(),
        "--scenario",
        moved.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("does not pin the scenario"),
        "{}",
        stderr(&o)
    );
    std::fs::remove_dir_all(&d).unwrap();
}
