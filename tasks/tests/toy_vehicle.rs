//! The paper's task end to end: the shipped scenario is planned, every movement solved, the
//! optima compared with the recorded golden file, and the plan checked on its own; the CLI's
//! exit codes and its care for existing output.
#![allow(clippy::unwrap_used)]

mod common;
use common::{plan_own, root};

use std::process::Command;
use std::sync::OnceLock;
use tasks::plan::Plan;
use tasks::scenario::Scenario;
use tasks::study::regress::{compare, Golden, Verdict};

/// The plan, made once for all tests of this binary (about a minute and a half at the test
/// profile's opt-level).
fn the_plan() -> &'static Plan {
    static PLAN: OnceLock<Plan> = OnceLock::new();
    PLAN.get_or_init(|| plan_own(the_scenario()).unwrap())
}

/// The shipped scenario, which `check` judges the plan by.
fn the_scenario() -> &'static Scenario {
    static SC: OnceLock<Scenario> = OnceLock::new();
    SC.get_or_init(|| Scenario::from_file(root().join("scenarios/toy-vehicle.toml")).unwrap())
}

#[test]
fn every_movement_kind_is_planned_and_every_problem_solved() {
    let p = the_plan();
    let kinds: Vec<&str> = p.movements.iter().map(|m| m.kind.as_str()).collect();
    assert_eq!(
        kinds,
        [
            "reach_to_grasp",
            "transport",
            "reach_to_grasp",
            "return_home",
            "transport_place"
        ]
    );
    let names: Vec<&str> = p
        .movements
        .iter()
        .flat_map(|m| m.problems.iter().map(|r| r.name.as_str()))
        .collect();
    assert_eq!(
        names,
        ["P1a", "P1b", "P2a", "P2b", "P3a", "P3b", "P4b", "P5a_1", "P5a_2", "P5b"]
    );
    for r in p.movements.iter().flat_map(|m| &m.problems) {
        assert_eq!(r.status, "optimal", "{}: {}", r.name, r.native_status);
        assert!(r.max_violation <= 1e-6, "{}: {}", r.name, r.max_violation);
    }
    // The sequence carries state: movement 2 starts where movement 1 ended, and the left arm
    // carries the column in movements 2 and (released) 4; the right hand carries it in 5.
    let m1 = &p.movements[0];
    let m2 = &p.movements[1];
    assert_eq!(m1.left.last().unwrap(), m2.left.first().unwrap());
    assert_eq!(m2.carried.as_ref().unwrap().object, "magenta_column");
    assert!(m1.carried.is_none());
    assert_eq!(p.movements[4].carried.as_ref().unwrap().arm, "right");
    // Movement 5 is two segments: the bounce movement, then the direct insertion.
    assert_eq!(p.movements[4].segments.len(), 2);
    assert!(p.movements[4].segments[1].thetab.is_none());
    // The column stands at its new place in the scene after the sequence? It is carried during
    // movement 5, so it is not in that movement's scene.
    assert!(!p.movements[4]
        .scene
        .iter()
        .any(|o| o.name == "magenta_column"));
}

#[test]
fn optima_match_the_golden_file() {
    // Read as `bimanual regress` reads it: validated (issue 12, item 10).
    let golden: Golden =
        tasks::study::regress::read_golden(root().join("scenarios/toy-vehicle.golden.json"))
            .unwrap();
    let r = compare(&golden, the_plan());
    assert!(r.passed(), "{r}");
    assert_eq!(r.rows.len(), 10);
    // The rule of issue 10: a worse optimum regresses, a better one is an improvement.
    let mut better_record = golden.clone();
    better_record.problems[1].objective *= 1.0 - 1e-5;
    let r = compare(&better_record, the_plan());
    assert!(!r.passed(), "{r}");
    assert!(r.failures[0].contains("worse"), "{r}");
    let mut worse_record = golden.clone();
    worse_record.problems[1].objective *= 1.0 + 1e-5;
    let r = compare(&worse_record, the_plan());
    assert!(r.passed(), "{r}");
    assert_eq!(r.improvements.len(), 1, "{r}");
    assert_eq!(r.rows[1].verdict, Verdict::Improved);
    // Infeasible, not a verified local optimum, unknown multipliers, another successful
    // status, not solved: each a regression even at the recorded objective.
    type Tamper = fn(&mut tasks::plan::ProblemOut);
    let cases: [(Tamper, &str, Verdict); 5] = [
        (
            |p| p.max_violation = 1e-4,
            "not feasible",
            Verdict::Regressed,
        ),
        (
            |p| p.kkt_residual = Some(1e-3),
            "KKT residual",
            Verdict::Regressed,
        ),
        (
            |p| p.kkt_residual = None,
            "no multipliers",
            Verdict::Regressed,
        ),
        (
            |p| p.status = "acceptable".into(),
            "status",
            Verdict::Regressed,
        ),
        (
            |p| p.status = "max-iterations".into(),
            "not solved",
            Verdict::Unsolved,
        ),
    ];
    for (tamper, what, verdict) in cases {
        let mut plan = the_plan().clone();
        tamper(&mut plan.movements[0].problems[1]);
        let r = compare(&golden, &plan);
        assert!(!r.passed(), "{what}: {r}");
        assert!(r.failures.iter().any(|f| f.contains(what)), "{what}: {r}");
        assert_eq!(r.rows[1].verdict, verdict, "{what}: {r}");
    }
    // Issue 14: the record holds every answer and term; every problem is reported, whatever
    // happens to the others.
    assert!(golden
        .problems
        .iter()
        .all(|g| g.x.len() == g.n && !g.terms.is_empty()));
    assert!(golden.provenance.is_some());
    // An answer moved at the same optimum: changed (not a regression), and every later
    // problem inherits it (its inputs come from that answer); a bounce answer moves nothing.
    let mut moved = the_plan().clone();
    moved.movements[0].problems[0].x[0] += 1e-2;
    let r = compare(&golden, &moved);
    assert!(r.passed(), "{r}");
    assert_eq!(r.rows[0].verdict, Verdict::Changed, "{r}");
    assert_eq!(r.rows[0].inherited, None);
    assert!(
        r.rows[1..]
            .iter()
            .all(|w| w.inherited.as_deref() == Some("P1a")),
        "{r}"
    );
    assert!(
        r.rows[1..].iter().all(|w| w.verdict == Verdict::Unchanged),
        "{r}"
    );
    let mut bounce = the_plan().clone();
    bounce.movements[0].problems[1].x[0] += 1e-2;
    let r = compare(&golden, &bounce);
    assert_eq!(r.rows[1].verdict, Verdict::Changed, "{r}");
    assert!(r.rows.iter().all(|w| w.inherited.is_none()), "{r}");
    // A term moved while the objective did not (two terms trading): changed.
    let mut terms = the_plan().clone();
    terms.movements[0].problems[0].terms[0].value += 1e-3;
    let r = compare(&golden, &terms);
    assert_eq!(r.rows[0].verdict, Verdict::Changed, "{r}");
    assert!(r.rows[0].terms[0].moved, "{r}");
    // An unsolved problem: reported with its worst row, a regression; the rest still compared.
    let mut unsolved = the_plan().clone();
    unsolved.movements[1].problems[0].status = "infeasible".into();
    unsolved.incomplete = Some(tasks::plan::IncompleteOut {
        mode: "kept_going".into(),
        reason: "test".into(),
        unsolved: vec![tasks::plan::UnsolvedOut {
            problem: "P2a".into(),
            status: "infeasible; 2 Infeasible_Problem_Detected".into(),
            worst_row: "pose[h=x]".into(),
            violation: 4.7,
        }],
        unfinished: vec![],
    });
    let r = compare(&golden, &unsolved);
    assert!(!r.passed(), "{r}");
    assert_eq!(r.rows.len(), 10, "{r}");
    assert_eq!(r.rows[2].verdict, Verdict::Unsolved, "{r}");
    assert_eq!(r.rows[2].worst_row, Some(("pose[h=x]".into(), 4.7)), "{r}");
    assert!(
        r.rows[3..]
            .iter()
            .all(|w| w.inherited.as_deref() == Some("P2a")),
        "{r}"
    );
    assert!(
        r.failures.iter().any(|f| f.contains("P2a: not solved")),
        "{r}"
    );
    assert!(format!("{r}").contains("1 unsolved"), "{r}");
    // A zero optimum prints an absolute change, never a relative one.
    let zero = r
        .rows
        .iter()
        .find(|w| w.golden == 0.0)
        .expect("P2b's optimum is 0");
    assert!(zero
        .change(golden.tolerances.objective_abs)
        .ends_with("abs"));
}

#[test]
fn bounce_problems_are_verified_optima_from_several_starts() {
    for r in the_plan().movements.iter().flat_map(|m| &m.problems) {
        let kkt = r
            .kkt_residual
            .expect("the default solver gives multipliers");
        assert!(kkt <= 1e-6, "{}: KKT residual {kkt}", r.name);
        if r.kind == "bounce" {
            let s = r.search.as_ref().expect("bounce problems are searched");
            // A zero optimum ends the search at the first start; otherwise every start ran.
            if s.at_lower_bound {
                assert_eq!((s.starts, s.chosen), (1, 0), "{}", r.name);
                assert!(r.objective <= 1e-12, "{}", r.name);
            } else {
                assert_eq!(s.starts, 8, "{}", r.name);
                let best = s
                    .objectives
                    .iter()
                    .flatten()
                    .fold(f64::INFINITY, |a, &b| a.min(b));
                assert_eq!(s.objectives[s.chosen], Some(best), "{}", r.name);
                // The search's answer, or that answer solved again with the larger margins
                // between samples that it needed (issue 11, section 3): a smaller feasible
                // set, so no lower.
                assert!(
                    r.objective >= best - 1e-9 * best.max(1.0),
                    "{}: {} below the search's {best}",
                    r.name,
                    r.objective
                );
            }
        } else {
            assert!(r.search.is_none(), "{}", r.name);
        }
    }
}

#[test]
fn the_plan_passes_its_own_check_and_a_tampered_one_fails() {
    let dir = std::env::temp_dir().join(format!("bimanual-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("plan.json");
    tasks::files::write_json_atomic(&file, the_plan()).unwrap();
    let exe = env!("CARGO_BIN_EXE_bimanual");
    let ok = Command::new(exe).arg("check").arg(&file).output().unwrap();
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stdout)
    );
    // Put a box across the left hand's path in movement 1.
    let mut bad = the_plan().clone();
    let m = &mut bad.movements[0];
    let mid = m.hand_path[m.hand_path.len() / 2];
    m.scene.push(tasks::plan::ObjectOut {
        name: "intruder".into(),
        shape: "ellipsoid".into(),
        centre: mid,
        half_extents: [40.0, 40.0, 40.0],
        euler: [0.0; 3],
    });
    let bad_file = dir.join("bad.json");
    tasks::files::write_json_atomic(&bad_file, &bad).unwrap();
    let out = Command::new(exe)
        .arg("check")
        .arg(&bad_file)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stdout).contains("intruder"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_failing_plan_leaves_existing_output_alone() {
    let dir = std::env::temp_dir().join(format!("bimanual-out-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("plan.json"), "previous plan").unwrap();
    let scenario = dir.join("bad.toml");
    std::fs::write(&scenario, "name = \"bad\"\n[[movements]]\narm = \"left\"\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_bimanual"))
        .args([
            "plan",
            scenario.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.toml:2:1") || err.contains("bad.toml:3"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("plan.json")).unwrap(),
        "previous plan"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The centre of a cylinder of radius 45 and half-height 170 (a column) whose rim a sphere of
/// centre `p` and radius `r` overlaps by `depth` mm, diagonally beyond the rim, where the
/// column's inscribed ellipsoid leaves it clear (issue 11).
fn column_under_the_rim(p: [f64; 3], r: f64, depth: f64) -> [f64; 3] {
    let e = (r - depth) / 2f64.sqrt();
    [p[0] - (45.0 + e), p[1], p[2] - (170.0 + e)]
}

#[test]
fn a_sphere_at_a_columns_rim_is_refused_by_the_planners_rows_and_by_check() {
    use robot_model::{Arm, Robot, Solid};
    let robot = Robot::aros();
    let plan = the_plan();
    // The left arm's final posture of movement 1, its wrist sphere.
    let thetaf: [f64; 11] = std::array::from_fn(|j| plan.movements[0].segments[0].thetaf[j]);
    let pose = robot.arm(Arm::Left).forward(&thetaf);
    let (p, r) = (pose.spheres[3], pose.radii[3]);
    let c = column_under_the_rim(p, r, 2.0);
    let column = Solid::cylinder(c, 45.0, 170.0);
    // The inscribed ellipsoid would accept the sphere with room to spare.
    assert!(column.inscribed_ellipsoid().exact_clearance(p, r) > 5.0);
    assert!((column.exact_clearance(p, r) + 2.0).abs() < 1e-9);

    // The planner's row (P1a with the column added) is violated at that posture; the
    // relaxation's is not: only the exact rows see the rim.
    let (mut s, target, _) = tasks::planner::toy_vehicle::movement1(&robot).unwrap();
    s.obstacles.push(tasks::terms::setting::Obstacle {
        name: "probe".into(),
        shape: column.clone(),
        exempt_carried: false,
        carried_rests: false,
    });
    let settings = tasks::scenario::settings::PlannerSettings::default();
    let row = |setting: &tasks::terms::setting::ArmSetting| {
        let p = tasks::planner::problems::final_posture("P1a", &robot, setting, &target, &settings)
            .unwrap()
            .compile()
            .unwrap();
        let mut g = vec![0.0; p.m()];
        p.constraints(&thetaf[..7], &mut g).unwrap();
        let i = (0..p.m())
            .find(|&i| p.row_label(i) == "obstacles[object=probe,k=wrist]")
            .unwrap();
        (g[i], p.g_upper()[i])
    };
    let (exact, upper) = row(&s);
    assert!(exact > upper, "exact row {exact} <= {upper}");
    let (relaxed, upper) = row(&s.inscribed());
    assert!(relaxed <= upper, "relaxed row {relaxed} > {upper}");

    // check: the same column in the scenario's scene (and the plan's) fails the plan, naming
    // the sphere and the column (movement 2 starts at that posture: 2 mm); declared as its
    // inscribed ellipsoid it is clear there (movement 1's path crosses the probe either way).
    let with = |shape: &str, half: [f64; 3]| {
        let mut bad = plan.clone();
        let o = tasks::plan::ObjectOut {
            name: "probe".into(),
            shape: shape.into(),
            centre: c,
            half_extents: half,
            euler: [0.0; 3],
        };
        bad.scene.push(o.clone());
        for m in &mut bad.movements {
            m.scene.push(o.clone());
        }
        let mut sc = the_scenario().clone();
        sc.objects.push(tasks::scenario::SceneObject {
            name: "probe".into(),
            shape: if shape == "cylinder" {
                Solid::cylinder(c, half[0], half[2])
            } else {
                Solid::ellipsoid(c, half)
            },
        });
        tasks::verify::check_plan(&bad, &sc).unwrap()
    };
    let report = with("cylinder", [45.0, 45.0, 170.0]);
    assert!(
        report.violations.iter().any(|v| v.movement == 2
            && v.what == "sphere `left.wrist` into `probe`"
            && (v.amount - 2.0).abs() < 1e-6),
        "{report:?}"
    );
    let report = with("ellipsoid", [45.0, 45.0, 170.0]);
    assert!(
        !report
            .violations
            .iter()
            .any(|v| v.movement == 2 && v.what.contains("probe")),
        "{report:?}"
    );
}

#[test]
fn fingers_inside_the_grasped_column_fail_check_before_and_at_the_contact() {
    let plan = the_plan();
    // The shipped plan: the grasp of movement 1 passes, with the fingertips touching.
    let report = tasks::verify::check_plan(plan, the_scenario()).unwrap();
    assert!(report.passed(), "{report:?}");
    let contact = report.movements[0].contact.as_ref().unwrap();
    assert_eq!(contact.kind, "grasp");
    assert_eq!(contact.object, "magenta_column");
    assert!(contact.min_margin.as_ref().unwrap().clearance >= -1e-6);
    // Movement 4 releases the column from the left hand.
    assert_eq!(
        report.movements[3].contact.as_ref().unwrap().kind,
        "release"
    );
    // The column 5 mm wider in the scenario: the fingertips' centres end 5 mm inside it, and
    // before the contact the fingers go deeper into it than the schedule allows.
    let mut wider = the_scenario().clone();
    for o in wider
        .objects
        .iter_mut()
        .filter(|o| o.name == "magenta_column")
    {
        let robot_model::SolidKind::Cylinder {
            radius,
            half_height,
        } = o.shape.kind
        else {
            panic!("the column is a cylinder");
        };
        o.shape.kind = robot_model::SolidKind::Cylinder {
            radius: radius + 5.0,
            half_height,
        };
    }
    let report = tasks::verify::check_plan(plan, &wider).unwrap();
    let v: Vec<_> = report
        .violations
        .iter()
        .filter(|v| v.movement == 1 && v.what.contains("magenta_column"))
        .collect();
    assert!(
        v.iter().any(|v| v.what.starts_with("contact:")
            && v.what.contains("tip")
            && (v.amount - 5.0).abs() < 0.1),
        "{v:?}"
    );
    // The hand closing early: at the bounce posture the fingers flexed 0.4 rad beyond the
    // grasp, so that they enter the column well before the contact.
    let mut early = plan.clone();
    let seg = &mut early.movements[0].segments[0];
    let thetaf = seg.thetaf.clone();
    let b = seg.thetab.as_mut().unwrap();
    for j in 8..11 {
        b[j] = thetaf[j] + 0.4;
    }
    let report = tasks::verify::check_plan(&early, the_scenario()).unwrap();
    assert!(
        report.violations.iter().any(|v| v.movement == 1
            && v.what
                .contains("into `magenta_column` beyond the contact schedule")
            && v.time < 0.95
            && v.amount > 5.0),
        "{:?}",
        report.violations
    );
}

#[test]
fn the_hand_opens_wider_than_the_column_and_closes_onto_it() {
    let robot = robot_model::Robot::aros();
    let h = tasks::report::humanlike::humanlike(the_plan(), &robot).unwrap();
    // Movement 1 grasps the column (diameter 90 mm): at the end the aperture is the grip
    // equation's (the hand's own formula, independent of the plan).
    let theta9 = robot.hand.grip_theta_from_diameter(90.0).unwrap();
    let closed = robot.hand.aperture_from_theta(theta9);
    for m in [&h[0], &h[2]] {
        let [_, largest, end] = m.aperture;
        assert!((end - closed).abs() < 1e-6, "{}: {end} vs {closed}", m.name);
        // The pre-shape: wider than the column before the contact.
        assert!(largest > closed + 5.0, "{}: {largest}", m.name);
        assert!(m.max_aperture_tau < 1.0);
    }
}

#[test]
fn check_measures_the_held_column_itself_and_the_planner_covers_it() {
    let plan = the_plan();
    let report = tasks::verify::check_plan(plan, the_scenario()).unwrap();
    assert!(report.passed(), "{report}");
    // Movement 2 starts with the column standing on the table: its cylinder's lowest point,
    // not a sphere's, touches the table top.
    let m = report.movements[1].min_clearance.as_ref().unwrap();
    assert_eq!(
        (m.sphere.as_str(), m.obstacle.as_str()),
        ("magenta_column", "table")
    );
    assert!(m.clearance.abs() < 1e-6 && m.time == 0.0, "{m:?}");
    // The planner's covering spheres contain the cylinder: each is larger than the column's
    // radius, and each movement's clearance against them is at most the cylinder's.
    let c = plan.movements[1].carried.as_ref().unwrap();
    assert_eq!(c.local_centres.len(), 4);
    assert!(c.radius > c.cylinder.as_ref().unwrap().radius);
    for mv in &report.movements {
        let (a, b) = (
            mv.min_clearance.as_ref().unwrap(),
            mv.model_min_clearance.as_ref().unwrap(),
        );
        assert!(b.clearance <= a.clearance + 1e-9, "movement {}", mv.index);
    }
}
