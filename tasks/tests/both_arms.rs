//! Issue 16: movements of both arms at once. The toy-vehicle task with its hand-over made by
//! both arms moving to meet (`scenarios/toy-vehicle-both.toml`) is planned, checked by
//! `check` (both arms against everything and each other at ten times the resolution) and
//! compared with its golden file; `check` is shown to measure the second arm where it moves;
//! the roles of the hands change the answer; bad input names its field.
#![allow(clippy::unwrap_used)]

mod common;
use common::{joints as arr, plan_own, root};

use std::sync::OnceLock;
use tasks::motion::trajectory::sample_postures;
use tasks::plan::Plan;
use tasks::scenario::Scenario;
use tasks::study::regress::compare;
use tasks::verify::check_plan;

fn scenario_text() -> String {
    std::fs::read_to_string(root().join("scenarios/toy-vehicle-both.toml")).unwrap()
}

fn plan_text(text: &str) -> Result<Plan, String> {
    let sc = Scenario::from_str_at(text, "both.toml", Some(&root().join("scenarios")))
        .map_err(|e| e.to_string())?;
    plan_own(&sc).map_err(|e| e.to_string())
}

/// The scenario of `text`, which `check` judges its plan by.
fn scenario(text: &str) -> Scenario {
    Scenario::from_str_at(text, "both.toml", Some(&root().join("scenarios"))).unwrap()
}

fn the_plan() -> &'static Plan {
    static PLAN: OnceLock<Plan> = OnceLock::new();
    PLAN.get_or_init(|| plan_text(&scenario_text()).unwrap())
}

/// The postures of a segment at the normalised times `taus`.
fn along(seg: &tasks::plan::SegmentOut, taus: &[f64]) -> Vec<[f64; 11]> {
    let q0 = arr(&seg.theta0);
    sample_postures(
        &q0,
        &arr(&seg.thetaf),
        &seg.thetab.as_deref().map_or(q0, arr),
        seg.tb,
        taus,
    )
}

/// The smallest gap (mm) between the right arm's and the left arm's spheres over movement `m`
/// sampled `n` times per segment, both arms moving along their segments.
fn arms_gap(p: &Plan, m: usize, n: usize) -> f64 {
    let robot = Scenario::from_str_at(&scenario_text(), "both.toml", None)
        .unwrap()
        .robot;
    let mv = &p.movements[m];
    let second = mv.second.as_ref().unwrap();
    let taus: Vec<f64> = (0..=n).map(|i| i as f64 / n as f64).collect();
    let along = |seg: &tasks::plan::SegmentOut| along(seg, &taus);
    let (first, other) = (along(&mv.segments[0]), along(&second.segments[0]));
    let (a, b) = if mv.arm == "right" {
        (&robot.right, &robot.left)
    } else {
        (&robot.left, &robot.right)
    };
    let mut gap = f64::INFINITY;
    for (qa, qb) in first.iter().zip(&other) {
        let (pa, pb) = (a.forward(qa), b.forward(qb));
        for k in 0..15 {
            for j in 0..15 {
                let d = (0..3)
                    .map(|i| (pa.spheres[k][i] - pb.spheres[j][i]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                gap = gap.min(d - pa.radii[k] - pb.radii[j]);
            }
        }
    }
    gap
}

#[test]
fn the_hand_over_of_both_arms_is_planned_checked_and_as_recorded() {
    let p = the_plan();
    let kinds: Vec<&str> = p.movements.iter().map(|m| m.kind.as_str()).collect();
    assert_eq!(
        kinds,
        [
            "reach_to_grasp",
            "hand_over",
            "transport",
            "return_home",
            "transport_place"
        ]
    );
    for r in p.movements.iter().flat_map(|m| &m.problems) {
        assert_eq!(r.status, "optimal", "{}: {}", r.name, r.native_status);
        assert!(r.max_violation <= 1e-6, "{}: {}", r.name, r.max_violation);
    }
    let m2 = &p.movements[1];
    let second = m2.second.as_ref().unwrap();
    assert_eq!((m2.arm.as_str(), second.arm.as_str()), ("right", "left"));
    // One interval for both arms: they start and stop together.
    let (a, b) = (&m2.segments[0], &second.segments[0]);
    assert_eq!((a.t_start, a.td, a.tb), (b.t_start, b.td, b.tb));
    // Both arms move, and the left one starts where movement 1 left it.
    let moved = |s: &tasks::plan::SegmentOut| {
        (0..7)
            .map(|j| (s.thetaf[j] - s.theta0[j]).abs())
            .fold(0.0, f64::max)
    };
    assert!(
        moved(a) > 0.3 && moved(b) > 0.1,
        "{} {}",
        moved(a),
        moved(b)
    );
    assert_eq!(b.theta0, p.movements[0].segments[0].thetaf);
    // The joint problems: both arms' variables, each arm's families under its name, the rows
    // between the arms and the receiving hand's clearance from the moving object.
    let (pa, pb) = (&m2.problems[0], &m2.problems[1]);
    assert_eq!((pa.name.as_str(), pa.n), ("P2a", 14));
    assert_eq!((pb.name.as_str(), pb.n), ("P2b", 16));
    let families = |r: &tasks::plan::ProblemOut| -> Vec<String> {
        r.families.iter().map(|f| f.name.clone()).collect()
    };
    for f in ["right.pose", "left.pose", "arms"] {
        assert!(
            families(pa).iter().any(|n| n == f),
            "{f}: {:?}",
            families(pa)
        );
    }
    for f in [
        "right.obstacles",
        "left.obstacles",
        "left.table",
        "arms",
        "target_clearance",
        "left.lift_off",
    ] {
        let names = families(pb);
        assert!(
            names
                .iter()
                .any(|n| n == f || n.starts_with(&format!("{f}."))),
            "{f}: {names:?}"
        );
    }
    let terms: Vec<&str> = pb.terms.iter().map(|t| t.name.as_str()).collect();
    assert_eq!(
        terms,
        [
            "right.joint_displacement",
            "left.joint_displacement",
            "arrival_synchrony"
        ]
    );
    // check at 10x: both arms against everything and each other.
    let report = check_plan(p, &scenario(&scenario_text())).unwrap();
    assert!(report.passed(), "{report}");
    // An independent measure of the arms' gap while both move: clear at the planner's
    // samples (its rows) and at ten times the resolution.
    let n_t = p.settings.n_t;
    assert!(arms_gap(p, 1, n_t) >= -1e-6);
    assert!(arms_gap(p, 1, 10 * n_t) >= -1e-6);
    // The optima as recorded.
    let golden =
        tasks::study::regress::read_golden(root().join("scenarios/toy-vehicle-both.golden.json"))
            .unwrap();
    let r = compare(&golden, p);
    assert!(r.passed(), "{r}");
    assert_eq!(r.rows.len(), 10);
}

/// Both hands carry the column they both hold: one interval, both arms moving, each hand
/// keeping its grip, and the column, as each hand holds it, in one place at every instant
/// (the `held_together` rows; `check` measures it at ten times the resolution).
#[test]
fn both_hands_carry_the_column_together() {
    let p = the_plan();
    let m3 = &p.movements[2];
    assert_eq!(m3.kind, "transport");
    let second = m3.second.as_ref().unwrap();
    let (a, b) = (&m3.segments[0], &second.segments[0]);
    assert_eq!((a.t_start, a.td), (b.t_start, b.td));
    let (held_r, held_l) = (
        m3.carried.as_ref().unwrap(),
        m3.idle_carried.as_ref().unwrap(),
    );
    assert_eq!(
        (held_r.object.as_str(), held_l.object.as_str()),
        ("magenta_column", "magenta_column")
    );
    let pb = &m3.problems[1];
    assert_eq!(pb.n, 14);
    let held = pb
        .families
        .iter()
        .find(|f| f.name == "held_together")
        .unwrap();
    assert!(held.worst_violation <= 1e-6, "{held:?}");
    // An independent measure: the column's centre from each hand's frame 7 at 10x.
    let robot = Scenario::from_str_at(&scenario_text(), "both.toml", None)
        .unwrap()
        .robot;
    let n = 10 * p.settings.n_t;
    let taus: Vec<f64> = (0..=n).map(|i| i as f64 / n as f64).collect();
    let along = |seg: &tasks::plan::SegmentOut| along(seg, &taus);
    let (qr, ql) = (along(a), along(b));
    let (cr, cl) = (
        held_r.cylinder.as_ref().unwrap().centre,
        held_l.cylinder.as_ref().unwrap().centre,
    );
    let mut worst: f64 = 0.0;
    for (x, y) in qr.iter().zip(&ql) {
        let (fr, fl) = (
            robot.right.forward(x).frames[7],
            robot.left.forward(y).frames[7],
        );
        let (u, v) = (fr.apply_f64(cr), fl.apply_f64(cl));
        worst = worst.max((0..3).map(|i| (u[i] - v[i]).powi(2)).sum::<f64>().sqrt());
    }
    assert!(
        worst <= tasks::scenario::semantics::HELD_TOGETHER,
        "{worst}"
    );
    // The column moved by 102 mm, and both hands by about as much.
    for h in [&m3.hand_path, &second.hand_path] {
        let (s, e) = (h[0], h[h.len() - 1]);
        let d = (0..3).map(|i| (e[i] - s[i]).powi(2)).sum::<f64>().sqrt();
        assert!((d - 102.0).abs() < 15.0, "{d}");
    }
    // A plan whose second hand lets the column drift fails the check.
    let mut bad = p.clone();
    let seg = &mut bad.movements[2].second.as_mut().unwrap().segments[0];
    let mut thetab = seg.theta0.clone();
    thetab[0] += 0.05;
    seg.thetab = Some(thetab);
    let report = check_plan(&bad, &scenario(&scenario_text())).unwrap();
    assert!(
        report
            .violations
            .iter()
            .any(|v| v.movement == 3 && v.what.contains("from where the left hand holds it")),
        "{report}"
    );
}

/// `check` takes the second arm where its segments put it at each instant: a left arm whose
/// bounce posture swings its shoulder (theta_2) 2 rad back passes through the right arm in
/// mid-movement, which a check of the left arm at its start posture would not see (both
/// arms are 77 mm apart at their ends, and farther at the start).
#[test]
fn check_measures_the_second_arm_where_it_moves() {
    let mut p = the_plan().clone();
    let seg = &mut p.movements[1].second.as_mut().unwrap().segments[0];
    let mut thetab = seg.theta0.clone();
    thetab[1] -= 2.0;
    seg.thetab = Some(thetab);
    assert!(arms_gap(&p, 1, 200) < -10.0, "{}", arms_gap(&p, 1, 200));
    let report = check_plan(&p, &scenario(&scenario_text())).unwrap();
    assert!(!report.passed());
    let between_arms = report.violations.iter().any(|v| {
        v.movement == 2
            && v.what.contains("sphere `right.")
            && v.what.contains("into `left.")
            && v.amount > 10.0
    });
    assert!(between_arms, "{report}");
}

/// The roles of the hands are cost weights: a leading left hand whose displacement weighs ten
/// times more moves less, and the right hand more, than with symmetric roles.
#[test]
fn a_leading_hand_moves_less_than_with_symmetric_roles() {
    let text = scenario_text();
    let upto2 = |roles: &str| -> String {
        let parts: Vec<&str> = text.split("[[movements]]").collect();
        let two = parts[..3].join("[[movements]]");
        two.replace("roles = { synchrony = 1.0 }", roles).replacen(
            "n_t = 20 ",
            "n_t = 10\nbounce_starts = 2\n#",
            1,
        )
    };
    let term = |p: &Plan, name: &str| {
        p.movements[1].problems[1]
            .terms
            .iter()
            .find(|t| t.name == name)
            .unwrap()
            .value
    };
    let sym = plan_text(&upto2("roles = { synchrony = 0.0 }")).unwrap();
    let lead = plan_text(&upto2("roles = { lead = \"left\", lead_weight = 10.0 }")).unwrap();
    // The leading hand's term carries the factor: its displacement is term / 10.
    let (sym_l, lead_l) = (
        term(&sym, "left.joint_displacement"),
        term(&lead, "left.joint_displacement") / 10.0,
    );
    let (sym_r, lead_r) = (
        term(&sym, "right.joint_displacement"),
        term(&lead, "right.joint_displacement"),
    );
    assert!(lead_l < sym_l, "left: {lead_l} vs {sym_l}");
    assert!(lead_r >= sym_r - 1e-9, "right: {lead_r} vs {sym_r}");
    assert!(sym.movements[1].problems[1]
        .terms
        .iter()
        .all(|t| t.name != "arrival_synchrony"));
}

#[test]
fn bad_movements_of_both_arms_name_the_field() {
    let text = scenario_text();
    let cases = [
        (
            "kind = \"hand_over\"\nobject",
            "kind = \"transport_place\"\nobject",
            "kind",
        ),
        (
            "roles = { synchrony = 1.0 }",
            "roles = { lead = \"middle\" }",
            "roles.lead",
        ),
        (
            "roles = { synchrony = 1.0 }",
            "roles = { lead = \"left\", lead_weight = 0.0 }",
            "roles.lead_weight",
        ),
        (
            "roles = { synchrony = 1.0 }",
            "roles = { lead_weight = 2.0 }",
            "roles.lead_weight",
        ),
        (
            "roles = { synchrony = 1.0 }",
            "roles = { synchrony = -1.0 }",
            "roles.synchrony",
        ),
        ("arm = \"both\"", "arm = \"both hands\"", "arm"),
    ];
    for (from, to, field) in cases {
        assert!(text.contains(from), "{from}");
        let bad = text.replacen(from, to, 1);
        let e = Scenario::from_str_at(&bad, "both.toml", None)
            .unwrap_err()
            .to_string();
        assert!(e.contains(field) && e.contains("movements[1]"), "{to}: {e}");
    }
    // Roles belong to a movement of both arms.
    let bad = text.replacen(
        "kind = \"return_home\"",
        "kind = \"return_home\"\nroles = { synchrony = 1.0 }",
        1,
    );
    let e = Scenario::from_str_at(&bad, "both.toml", None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("roles") && e.contains("movements[3]"), "{e}");
    // A hand-over needs a hand that holds the object: here nobody holds it yet.
    let parts: Vec<&str> = text.split("[[movements]]").collect();
    let no_holder = [parts[0], parts[2]].join("[[movements]]");
    let e = plan_text(&no_holder).unwrap_err();
    assert!(
        e.contains("movement 1") && e.contains("no hand holds"),
        "{e}"
    );
    // A transport of both arms needs the object in both hands: here only the left holds it.
    let one_hand = [parts[0], parts[1], parts[3]].join("[[movements]]");
    let e = plan_text(&one_hand).unwrap_err();
    assert!(
        e.contains("movement 2") && e.contains("the left hand only"),
        "{e}"
    );
}

/// The toy-vehicle scene and settings with `movements` instead of the task's, at the reduced
/// resolution of the tests of roles (n_t = 10, two starts of the bounce search).
fn scene_with(movements: &str) -> String {
    let text = scenario_text();
    let head = text.split("[[movements]]").next().unwrap();
    let head = head.replacen("n_t = 20 ", "n_t = 10\nbounce_starts = 2\n#", 1);
    format!("{head}{movements}")
}

const REACH_TWO: &str = r#"
[[movements]]
name = "both hands reach"
arm = "both"
kind = "reach_to_grasp"
right = { object = "blue_column", grip = { offset = 0.0, x7 = "up" } }
left = { object = "magenta_column", grip = { offset = -60.0, x7 = "down" } }
roles = { synchrony = 1.0 }
"#;

/// Both hands reach for two columns at once: one joint Pa (7 + 7 variables) and one joint Pb
/// with both hands free (9 + 9), each hand's contact schedule against its own column; `check`
/// passes, and afterwards each hand holds its column (the right one carries it next, the left
/// one holding its own). A left hand that misses its column fails the check, which names it.
#[test]
fn both_hands_reach_for_two_columns_at_once() {
    let text = scene_with(&format!(
        "{REACH_TWO}
[[movements]]
name = \"lift the blue column (right)\"
arm = \"right\"
kind = \"transport\"
object = \"blue_column\"
to = [430.0, -620.0, -330.0]
"
    ));
    let p = plan_text(&text).unwrap();
    for r in p.movements.iter().flat_map(|m| &m.problems) {
        assert_eq!(r.status, "optimal", "{}: {}", r.name, r.native_status);
    }
    let m1 = &p.movements[0];
    assert_eq!(
        (m1.kind.as_str(), m1.arm.as_str()),
        ("reach_to_grasp", "right")
    );
    let second = m1.second.as_ref().unwrap();
    assert_eq!(second.arm, "left");
    assert_eq!(m1.object.as_deref(), Some("blue_column"));
    assert_eq!(second.object.as_deref(), Some("magenta_column"));
    let (pa, pb) = (&m1.problems[0], &m1.problems[1]);
    assert_eq!((pa.name.as_str(), pa.n), ("P1a", 14));
    assert_eq!((pb.name.as_str(), pb.n), ("P1b", 18));
    let names: Vec<&str> = pb.families.iter().map(|f| f.name.as_str()).collect();
    for f in ["right.target_clearance", "left.target_clearance", "arms"] {
        assert!(
            names
                .iter()
                .any(|n| *n == f || n.starts_with(&format!("{f}."))),
            "{f}: {names:?}"
        );
    }
    let (a, b) = (&m1.segments[0], &second.segments[0]);
    assert_eq!((a.t_start, a.td, a.tb), (b.t_start, b.td, b.tb));
    // Afterwards each hand holds its column.
    let m2 = &p.movements[1];
    assert_eq!(
        m2.carried.as_ref().map(|c| c.object.as_str()),
        Some("blue_column")
    );
    assert_eq!(
        m2.idle_carried.as_ref().map(|c| c.object.as_str()),
        Some("magenta_column")
    );
    let sc = scenario(&text);
    let report = check_plan(&p, &sc).unwrap();
    assert!(report.passed(), "{report}");
    let c = &report.movements[0];
    assert_eq!(c.contact.as_ref().unwrap().object, "blue_column");
    assert_eq!(c.second_contact.as_ref().unwrap().object, "magenta_column");
    assert!(!c.second_contact.as_ref().unwrap().touching.is_empty());
    // A grasped column is exempt for its own hand only: the plan that records the blue
    // column as the left hand's goal too is told that the scenario's is the magenta one.
    let mut other_goal = p.clone();
    other_goal.movements[0].second.as_mut().unwrap().object = Some("blue_column".into());
    let report = check_plan(&other_goal, &sc).unwrap();
    assert!(
        report.violations.iter().any(|v| v.movement == 1
            && v.kind == tasks::verify::ViolationKind::Task
            && v.what.contains("second.object")
            && v.what.contains("magenta_column")),
        "{report}"
    );
    // A left hand that ends 0.1 rad of its wrist away misses its column.
    let mut bad = p.clone();
    bad.movements[0].second.as_mut().unwrap().segments[0].thetaf[5] += 0.1;
    let report = check_plan(&bad, &sc).unwrap();
    assert!(
        report.violations.iter().any(|v| v.movement == 1
            && v.kind == tasks::verify::ViolationKind::TargetPosition
            && v.what
                .contains("left arm's segment 1 grasp point off x_tar")),
        "{report}"
    );
}

/// Both hands grasp one column (the left 60 mm below its centre, x7 down; the right 90 mm
/// above it, x7 up: the toy-vehicle task's two grips) and then carry it together. The column
/// stands where the task's hands meet, its centre at the hand-over point (400, 150, -250) (on
/// a stand the scene leaves out): at its own place (725, 750) it is beyond the right hand's
/// reach, and standing on the table near the middle (at (400, 150), (450, 50), (500, -50),
/// ... without the base) the right hand's one-arm reach with this grip fails in its P1b as
/// the joint one does.
#[test]
fn both_hands_grasp_one_column_and_carry_it() {
    let text = scene_with(
        r#"
[[movements]]
name = "both hands grasp the column"
arm = "both"
kind = "reach_to_grasp"
right = { object = "magenta_column", grip = { offset = 90.0, x7 = "up" } }
left = { object = "magenta_column", grip = { offset = -60.0, x7 = "down" } }

[[movements]]
name = "carry it together"
arm = "both"
kind = "transport"
object = "magenta_column"
to = [420.0, 50.0, -250.0]
"#,
    );
    let text = text.replacen(
        "centre = [725.0, 750.0]",
        "centre = [400.0, 150.0, -250.0]",
        1,
    );
    let p = plan_text(&text).unwrap();
    for r in p.movements.iter().flat_map(|m| &m.problems) {
        assert_eq!(r.status, "optimal", "{}: {}", r.name, r.native_status);
    }
    let m1 = &p.movements[0];
    assert_eq!(m1.object.as_deref(), Some("magenta_column"));
    assert_eq!(
        m1.second.as_ref().unwrap().object.as_deref(),
        Some("magenta_column")
    );
    assert_eq!(m1.problems[1].n, 18);
    let m2 = &p.movements[1];
    assert_eq!(
        (
            m2.carried.as_ref().map(|c| c.object.as_str()),
            m2.idle_carried.as_ref().map(|c| c.object.as_str())
        ),
        (Some("magenta_column"), Some("magenta_column"))
    );
    let report = check_plan(&p, &scenario(&text)).unwrap();
    assert!(report.passed(), "{report}");
    let c = &report.movements[0];
    for contact in [&c.contact, &c.second_contact] {
        assert_eq!(contact.as_ref().unwrap().object, "magenta_column");
    }
}

#[test]
fn bad_reaches_of_both_hands_name_the_field() {
    let cases: [(&str, &str, &str); 9] = [
        (
            "left = { object = \"magenta_column\", grip = { offset = -60.0, x7 = \"down\" } }\n",
            "",
            "movements[0].left",
        ),
        ("object = \"blue_column\"", "object = \"violet_column\"", "movements[0].right.object"),
        ("grip = { offset = 0.0, x7 = \"up\" }", "grip = { offset = 0.0, x7 = \"sideways\" }", "movements[0].right.grip.x7"),
        ("right = { object = \"blue_column\", grip = { offset = 0.0, x7 = \"up\" } }", "right = { object = \"blue_column\" }", "movements[0].right.grip"),
        (
            "left = { object = \"magenta_column\", grip = { offset = -60.0, x7 = \"down\" } }",
            "left = { object = \"base\", grip = { face = \"+z\", x7 = \"+x\", offset = 0.0 } }",
            "movements[0].left.object",
        ),
        ("kind = \"reach_to_grasp\"", "kind = \"reach_to_grasp\"\nobject = \"blue_column\"", "movements[0].object"),
        ("kind = \"reach_to_grasp\"", "kind = \"reach_to_grasp\"\ngrip = { offset = 0.0, x7 = \"up\" }", "movements[0].grip"),
        ("kind = \"reach_to_grasp\"", "kind = \"hand_over\"\nobject = \"blue_column\"\nto = [400.0, 150.0, -250.0]\ngrip = { offset = 0.0, x7 = \"up\" }", "movements[0].right"),
        ("arm = \"both\"", "arm = \"right\"", "movements[0].right"),
    ];
    // Without `roles`, which a movement of one arm refuses first.
    let text = scene_with(&REACH_TWO.replace("roles = { synchrony = 1.0 }\n", ""));
    for (from, to, field) in cases {
        assert!(text.contains(from), "{from}");
        let bad = text.replacen(from, to, 1);
        let e = Scenario::from_str_at(&bad, "both.toml", None)
            .unwrap_err()
            .to_string();
        assert!(e.contains(field), "{to}: {e}");
    }
    // At plan time: a goal that a hand holds already, a hand that holds something.
    let grasp = |arm: &str, object: &str, grip: &str| {
        format!("\n[[movements]]\nname = \"grasp\"\narm = \"{arm}\"\nkind = \"reach_to_grasp\"\nobject = \"{object}\"\ngrip = {grip}\n")
    };
    let reach = |right: &str, left: &str| {
        format!("\n[[movements]]\nname = \"both hands reach\"\narm = \"both\"\nkind = \"reach_to_grasp\"\nright = {{ object = \"{right}\", grip = {{ offset = 0.0, x7 = \"up\" }} }}\nleft = {{ object = \"{left}\", grip = {{ offset = -60.0, x7 = \"down\" }} }}\n")
    };
    let left_magenta = grasp(
        "left",
        "magenta_column",
        "{ offset = -60.0, x7 = \"down\" }",
    );
    let cases = [
        (
            format!("{left_magenta}{}", reach("blue_column", "magenta_column")),
            "the left hand cannot reach for `magenta_column`: the left hand holds it already",
        ),
        (
            format!("{left_magenta}{}", reach("magenta_column", "green_column")),
            "the right hand cannot reach for `magenta_column`: the left hand holds it",
        ),
        (
            format!("{left_magenta}{}", reach("blue_column", "green_column")),
            "the left hand cannot reach for `green_column`: the left hand holds `magenta_column`",
        ),
    ];
    for (movements, message) in cases {
        let e = plan_text(&scene_with(&movements)).unwrap_err();
        assert!(
            e.contains("movement 2 (`both hands reach`)") && e.contains(message),
            "{e}"
        );
    }
}

/// The margins between samples of the rows between two moving arms (`arms` in the joint bounce
/// problem): along the hand-over's trajectories (the hands meet), the least slack the bound
/// guarantees is a lower bound of the true least gap between the two arms' spheres, sampled 20
/// times finer than the planner's grid; where the bound finds no dip, no margin is asked, and
/// rows that ask for more than it guarantees get a margin that covers the dip.
#[test]
fn the_margins_between_two_moving_arms_bound_their_gap() {
    use tasks::planner::margins::{arms_margins, MovingArm};
    use tasks::scenario::settings::PlannerSettings;
    use tasks::terms::setting::{ArmSetting, OtherArm};
    let p = the_plan();
    let sc = Scenario::from_str_at(&scenario_text(), "both.toml", None).unwrap();
    let robot = &sc.robot;
    let m2 = &p.movements[1];
    let second = m2.second.as_ref().unwrap();
    let (sr, sl) = (&m2.segments[0], &second.segments[0]);
    let setting = |arm: robot_model::Arm, seg: &tasks::plan::SegmentOut| ArmSetting {
        arm: robot.arm(arm).clone(),
        theta0: arr(&seg.theta0),
        carried: None,
        obstacles: Vec::new(),
        other: OtherArm::default(),
        costs: Vec::new(),
        relaxed: false,
    };
    let (set_r, set_l) = (
        setting(robot_model::Arm::Right, sr),
        setting(robot_model::Arm::Left, sl),
    );
    let (fr, fl) = (arr(&sr.thetaf), arr(&sl.thetaf));
    // The receiving (right) hand has a bounce posture of its own (9 variables), the giver 7.
    let br = sr.thetab.as_ref().unwrap();
    let bl = sl.thetab.as_ref().unwrap();
    let xr: Vec<f64> = br[..7].iter().chain(&br[7..9]).copied().collect();
    let xl: Vec<f64> = bl[..7].to_vec();
    let settings = PlannerSettings {
        n_t: sc.settings.n_t,
        ..PlannerSettings::default()
    };
    let arms = |set: &PlannerSettings| {
        arms_margins(
            [
                MovingArm {
                    setting: &set_r,
                    thetaf: &fr,
                    free_hand: true,
                    x: Some(&xr),
                },
                MovingArm {
                    setting: &set_l,
                    thetaf: &fl,
                    free_hand: false,
                    x: Some(&xl),
                },
            ],
            set,
        )
    };
    let b = arms(&settings);
    // The true least gap over the intervals the bound judges (the first and last are judged
    // at the grid points only), 400 points per interval.
    let n_t = settings.n_t;
    let per = 400;
    let taus: Vec<f64> = (per..=(n_t - 1) * per)
        .map(|i| i as f64 / (n_t * per) as f64)
        .collect();
    let (qr, ql) = (along(sr, &taus), along(sl, &taus));
    let mut gap = f64::INFINITY;
    for (a, c) in qr.iter().zip(&ql) {
        let (pa, pb) = (robot.right.forward(a), robot.left.forward(c));
        for k in 0..15 {
            for j in 0..15 {
                let d = (0..3)
                    .map(|i| (pa.spheres[k][i] - pb.spheres[j][i]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                gap = gap.min(d - pa.radii[k] - pb.radii[j]);
            }
        }
    }
    let slack = b.slack + settings.sample_margin;
    assert!(
        slack <= gap + 1e-9,
        "bound {slack} above the true gap {gap}"
    );
    // The arms stay about 80 mm apart: no row dips, no margin is asked.
    assert!(b.slack > 0.0, "{}", b.slack);
    assert!(b.need.other.iter().flatten().all(|&v| v == 0.0));
    // Rows asking for more than the bound guarantees (a user margin just below the least
    // slack): the dip is found, and the margin asked at the interval's samples covers it.
    let ask = slack + 1.0;
    let tight = PlannerSettings {
        sample_margin: ask,
        ..settings.clone()
    };
    let t = arms(&tight);
    assert!(
        (t.slack - (slack - ask)).abs() < 1e-9,
        "{} {}",
        t.slack,
        slack - ask
    );
    let (_, i, r) = t.worst;
    assert_eq!(t.worst.0, "arms");
    let asked = t.need.other[i][r].max(t.need.other[i + 1][r]);
    assert!(asked >= 1.0, "margin {asked} at interval {i}, pair {r}");
}
