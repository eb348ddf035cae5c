//! Issue 16: movements of both arms at once. The toy-vehicle task with its hand-over made by
//! both arms moving to meet (`scenarios/toy-vehicle-both.toml`) is planned, checked by
//! `check` (both arms against everything and each other at ten times the resolution) and
//! compared with its golden file; `check` is shown to measure the second arm where it moves;
//! the roles of the hands change the answer; bad input names its field.
#![allow(clippy::unwrap_used)]

use std::path::PathBuf;
use std::sync::OnceLock;
use tasks::check::check_plan;
use tasks::plan::Plan;
use tasks::regress::compare;
use tasks::scenario::Scenario;
use tasks::sequence::{plan, Quiet};
use tasks::solver_setup::build_solver;
use tasks::trajectory::sample_postures;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn scenario_text() -> String {
    std::fs::read_to_string(root().join("scenarios/toy-vehicle-both.toml")).unwrap()
}

fn plan_text(text: &str) -> Result<Plan, String> {
    let sc = Scenario::from_str_at(text, "both.toml", Some(&root().join("scenarios")))
        .map_err(|e| e.to_string())?;
    let s = build_solver(&sc.solver, None).unwrap();
    plan(&sc, s.as_ref(), &mut Quiet).map_err(|e| e.to_string())
}

fn the_plan() -> &'static Plan {
    static PLAN: OnceLock<Plan> = OnceLock::new();
    PLAN.get_or_init(|| plan_text(&scenario_text()).unwrap())
}

fn arr(v: &[f64]) -> [f64; 11] {
    std::array::from_fn(|j| v[j])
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
    let robot = Scenario::from_str_at(&scenario_text(), "both.toml", None)
        .unwrap()
        .robot;
    let report = check_plan(p, &robot).unwrap();
    assert!(report.passed(), "{report}");
    // An independent measure of the arms' gap while both move: clear at the planner's
    // samples (its rows) and at ten times the resolution.
    let n_t = p.settings.n_t;
    assert!(arms_gap(p, 1, n_t) >= -1e-6);
    assert!(arms_gap(p, 1, 10 * n_t) >= -1e-6);
    // The optima as recorded.
    let golden =
        tasks::io::read_golden(root().join("scenarios/toy-vehicle-both.golden.json")).unwrap();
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
    assert!(worst <= tasks::sequence::HELD_TOGETHER, "{worst}");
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
    let report = check_plan(&bad, &robot).unwrap();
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
    let robot = Scenario::from_str_at(&scenario_text(), "both.toml", None)
        .unwrap()
        .robot;
    assert!(arms_gap(&p, 1, 200) < -10.0, "{}", arms_gap(&p, 1, 200));
    let report = check_plan(&p, &robot).unwrap();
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
            "kind = \"reach_to_grasp\"\nobject",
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
