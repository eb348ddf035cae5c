//! Issue 16: grips on boxes. A hand pinches the toy vehicle's base (a plate of 500 x 500 x 30
//! mm on a stand) across its thickness from one side and lifts it off the stand; `check`
//! passes the plan and refuses one whose hand is turned off the grip; an independent
//! computation follows the held plate along the lift; bad grips name their field. Both hands
//! pinch the base on opposite sides at once and carry it together
//! (`scenarios/toy-vehicle-base.toml`).
#![allow(clippy::unwrap_used)]

mod common;
use common::{joints as arr, plan_own, root};

use robot_model::{convex, Arm, PreparedSolid, SolidKind};
use std::sync::OnceLock;
use tasks::motion::trajectory::sample_postures;
use tasks::plan::Plan;
use tasks::planner::Quiet;
use tasks::scenario::{Scenario, ScenarioError};
use tasks::verify::check_plan;

/// The base on its stand, with two of the toy vehicle's parts near it; `movements` follow.
fn scene(movements: &str) -> String {
    format!(
        r#"
name = "boxes"
[settings]
n_t = 12
target_clearance = [[0.8, 50.0]]
limit_margin_deg = 1.0
costs_final = ["joint_displacement"]
costs_bounce = ["joint_displacement"]
[solver]
name = "sqp"
[solver.options]
tol = 1e-8
max_iter = 3000

[[objects]]
name = "stand"
shape = "box"
centre = [550.0, 25.0]
size = [300.0, 300.0, 198.0]

[[objects]]
name = "base"
shape = "box"
centre = [550.0, 25.0, -387.0]
size = [500.0, 500.0, 30.0]

[[objects]]
name = "red_column"
shape = "cylinder"
centre = [855.0, -595.0]
diameter = 90.0
height = 340.0

[[objects]]
name = "nut2"
shape = "box"
centre = [775.0, 220.0]
size = [100.0, 87.0, 40.0]
{movements}"#
    )
}

const LIFT: &str = r#"
[[movements]]
name = "pinch the base's right edge"
arm = "right"
kind = "reach_to_grasp"
object = "base"
grip = { face = "-y", x7 = "-x", depth = 40.0, offset = 0.0 }

[[movements]]
name = "lift it off the stand"
arm = "right"
kind = "transport"
object = "base"
to = [500.0, 25.0, -300.0]
"#;

fn plan_of(text: &str) -> Plan {
    plan_own(&Scenario::from_str_at(text, "boxes.toml", None).unwrap()).unwrap()
}

fn the_plan() -> &'static Plan {
    static PLAN: OnceLock<Plan> = OnceLock::new();
    PLAN.get_or_init(|| plan_of(&scene(LIFT)))
}

#[test]
fn a_hand_pinches_the_base_from_its_side_and_lifts_it_off_its_stand() {
    let p = the_plan();
    for m in &p.movements {
        for pr in &m.problems {
            assert_eq!(pr.status, "optimal", "{} {}", m.name, pr.name);
        }
    }
    // The pinch fixes z7 as well as x7: two more pose rows (8 in the equality form).
    let p1a = &p.movements[0].problems[0];
    assert_eq!(p1a.name, "P1a");
    let pose = p1a.families.iter().find(|f| f.name == "pose").unwrap();
    assert_eq!(pose.rows, 8);
    // The lift starts from the stand: the lift-off row against the stand's top.
    let p2b = &p.movements[1].problems[1];
    assert!(p2b.families.iter().any(|f| f.name == "lift_off"), "{p2b:?}");
    let lift = Scenario::from_str_at(&scene(LIFT), "boxes.toml", None).unwrap();
    let report = check_plan(p, &lift).unwrap();
    assert!(report.passed(), "{report}");

    // Independently: at the end of the reach, the hand's z7 points into the base (+y) and x7
    // along -x, within 2 degrees, and the grasp point is 40 mm inside the right edge.
    let sc = Scenario::from_str_at(&scene(LIFT), "boxes.toml", None).unwrap();
    let right = sc.robot.arm(Arm::Right);
    let seg = &p.movements[0].segments[0];
    let f7 = right.forward(&arr(&seg.thetaf)).frames[7];
    let deg = |a: [f64; 3], b: [f64; 3]| {
        (a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees()
    };
    assert!(deg(f7.z, [0.0, 1.0, 0.0]) < 2.0, "{:?}", f7.z);
    assert!(deg(f7.x, [-1.0, 0.0, 0.0]) < 2.0, "{:?}", f7.x);
    let d_ho = seg.target.as_ref().unwrap().d_ho;
    let g: [f64; 3] = std::array::from_fn(|i| f7.p[i] + d_ho * f7.z[i]);
    for (got, want) in g.iter().zip([550.0, -185.0, -387.0]) {
        assert!((got - want).abs() < 1.0, "{g:?}");
    }

    // Along the lift at 40 times the planning resolution: the plate, placed by the hand as
    // the plan records it, never enters the stand (exact distance of two boxes, GJK) and
    // ends 87 mm above the stand's top with its centre at `to`.
    let mv = &p.movements[1];
    let held = mv.carried.as_ref().unwrap().held_box.as_ref().unwrap();
    let stand = PreparedSolid {
        kind: SolidKind::Box {
            half: [150.0, 150.0, 99.0],
        },
        centre: [550.0, 25.0, -501.0],
        rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
    };
    let seg = &mv.segments[0];
    let taus: Vec<f64> = (0..=480).map(|i| i as f64 / 480.0).collect();
    let q0 = arr(&seg.theta0);
    let qs = sample_postures(
        &q0,
        &arr(&seg.thetaf),
        &seg.thetab.as_deref().map_or(q0, arr),
        seg.tb,
        &taus,
    );
    let mut least = f64::INFINITY;
    let mut plate_at_end = None;
    for q in &qs {
        let f7 = right.forward(q).frames[7];
        let cols: [[f64; 3]; 3] = std::array::from_fn(|j| f7.rotate_f64(held.axes[j]));
        let plate = PreparedSolid {
            kind: SolidKind::Box { half: held.half },
            centre: f7.apply_f64(held.centre),
            rotation: std::array::from_fn(|i| [cols[0][i], cols[1][i], cols[2][i]]),
        };
        least = least.min(convex::clearance(&plate, &stand).clearance);
        plate_at_end = Some(plate);
    }
    assert!(
        least >= -1e-6,
        "the plate enters the stand by {} mm",
        -least
    );
    let end = plate_at_end.unwrap();
    for (got, want) in end.centre.iter().zip([500.0, 25.0, -300.0]) {
        assert!((got - want).abs() < 1.0, "{:?}", end.centre);
    }
    let low = convex::lowest_point(&end)[2];
    assert!((low - (-402.0 + 87.0)).abs() < 1.0, "{low}");
}

#[test]
fn check_refuses_a_hand_turned_off_the_pinch() {
    let mut p = the_plan().clone();
    // The forearm's roll turned by 10 degrees at the end of the reach (and the lift's start).
    let m = &mut p.movements[0];
    m.segments[0].thetaf[4] += 10f64.to_radians();
    let lift = Scenario::from_str_at(&scene(LIFT), "boxes.toml", None).unwrap();
    let report = check_plan(&p, &lift).unwrap();
    assert!(!report.passed());
    let text = report.to_string();
    assert!(text.contains(" off "), "{text}");
}

fn invalid(text: &str) -> (String, String) {
    match Scenario::from_str_at(text, "boxes.toml", None).unwrap_err() {
        ScenarioError::Invalid { field, message, .. } => (field, message),
        e => panic!("{e}"),
    }
}

#[test]
fn bad_box_grips_name_their_field() {
    let reach = |grip: &str, object: &str| {
        scene(&format!(
            "[[movements]]\nname = \"r\"\narm = \"right\"\nkind = \"reach_to_grasp\"\nobject = \"{object}\"\ngrip = {grip}\n"
        ))
    };
    let cases = [
        (
            r#"{ face = "-w", x7 = "-x" }"#,
            "base",
            "movements[0].grip.face",
            "`-w` is not one of +x, -x, +y, -y, +z, -z",
        ),
        (
            r#"{ x7 = "-x" }"#,
            "base",
            "movements[0].grip.face",
            "missing: `base` is a box (`+x` .. `-z`)",
        ),
        (
            r#"{ face = "-y", x7 = "+y" }"#,
            "base",
            "movements[0].grip.x7",
            "`+y` is across the face `-y`: x7 lies along the face",
        ),
        (
            r#"{ face = "-y", x7 = "-x", depth = 600.0 }"#,
            "base",
            "movements[0].grip.depth",
            "must be in (0, 500] mm (the box's size across the face), not 600",
        ),
        (
            r#"{ face = "-y", x7 = "-x", offset = 260.0 }"#,
            "base",
            "movements[0].grip.offset",
            "260 mm leaves the face (its half length along x7 is 250 mm)",
        ),
        (
            r#"{ face = "-y", x7 = "+z" }"#,
            "base",
            "movements[0].object",
            "movement `r` cannot grasp object `base`: its size across the pinch 500 mm is wider than the hand opens (285.7 mm)",
        ),
        (
            r#"{ face = "-y", x7 = "up", offset = 0.0 }"#,
            "red_column",
            "movements[0].grip",
            "`red_column` is a cylinder: its grip has `offset` and `x7`, not `face` or `depth`",
        ),
        (
            r#"{ x7 = "up" }"#,
            "red_column",
            "movements[0].grip.offset",
            "missing",
        ),
    ];
    for (grip, object, field, message) in cases {
        let (f, m) = invalid(&reach(grip, object));
        assert_eq!((f.as_str(), m.as_str()), (field, message), "{grip}");
    }
}

/// `scenarios/toy-vehicle-base.toml`: both hands pinch the base's opposite edges at once and
/// carry it together.
fn base_plan() -> &'static (Scenario, Plan) {
    static PLAN: OnceLock<(Scenario, Plan)> = OnceLock::new();
    PLAN.get_or_init(|| {
        let path = root().join("scenarios/toy-vehicle-base.toml");
        let text = std::fs::read_to_string(&path).unwrap();
        let sc = Scenario::from_str_at(&text, "toy-vehicle-base.toml", None).unwrap();
        let p = plan_of(&text);
        (sc, p)
    })
}

#[test]
fn both_hands_pinch_the_base_on_opposite_sides_and_carry_it_together() {
    let (sc, p) = base_plan();
    let sizes: Vec<(String, usize)> = p
        .movements
        .iter()
        .flat_map(|m| m.problems.iter().map(|q| (q.name.clone(), q.n)))
        .collect();
    let want: Vec<(String, usize)> = [("P1a", 14), ("P1b", 18), ("P2a", 14), ("P2b", 14)]
        .iter()
        .map(|(a, n)| (a.to_string(), *n))
        .collect();
    assert_eq!(sizes, want);
    for m in &p.movements {
        for pr in &m.problems {
            assert_eq!(pr.status, "optimal", "{} {}", m.name, pr.name);
        }
    }
    // The plate held by both hands: its centre and both its z and x axes agree at every
    // sample (a cylinder's rows have one axis).
    let p2b = &p.movements[1].problems[1];
    let held = p2b
        .families
        .iter()
        .find(|f| f.name == "held_together")
        .unwrap();
    assert_eq!(held.rows, 3 * (sc.settings.n_t - 1));
    let report = check_plan(p, sc).unwrap();
    assert!(report.passed(), "{report}");
    // The optima as recorded (no worse than the golden file).
    let golden =
        tasks::study::regress::read_golden(root().join("scenarios/toy-vehicle-base.golden.json"))
            .unwrap();
    let r = tasks::study::regress::compare(&golden, p);
    assert!(r.passed(), "{r}");
    assert_eq!(r.rows.len(), 4);

    // Independently, at the end of the reach: each hand's z7 points into the base from its
    // side (+y for the right hand, -y for the left), x7 along the edge, within 2 degrees.
    let reach = &p.movements[0];
    let second = reach.second.as_ref().unwrap();
    assert_eq!((reach.arm.as_str(), second.arm.as_str()), ("right", "left"));
    let deg = |a: [f64; 3], b: [f64; 3]| {
        (a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees()
    };
    for (arm, seg, z7, x7) in [
        (
            Arm::Right,
            &reach.segments[0],
            [0.0, 1.0, 0.0],
            [-1.0, 0.0, 0.0],
        ),
        (
            Arm::Left,
            &second.segments[0],
            [0.0, -1.0, 0.0],
            [1.0, 0.0, 0.0],
        ),
    ] {
        let f7 = sc.robot.arm(arm).forward(&arr(&seg.thetaf)).frames[7];
        assert!(
            deg(f7.z, z7) < 2.0 && deg(f7.x, x7) < 2.0,
            "{arm:?}: {f7:?}"
        );
    }

    // Along the carry at 40 times the planning resolution: the plate as the right hand holds
    // it and as the left hand holds it stays one plate (centres within 2 mm, axes within 2
    // degrees), never enters the stand, and ends with its centre at `to`.
    let carry = &p.movements[1];
    let second = carry.second.as_ref().unwrap();
    let held_r = carry.carried.as_ref().unwrap().held_box.as_ref().unwrap();
    let held_l = carry
        .idle_carried
        .as_ref()
        .unwrap()
        .held_box
        .as_ref()
        .unwrap();
    let stand = sc
        .objects
        .iter()
        .find(|o| o.name == "stand")
        .unwrap()
        .shape
        .prepared();
    let taus: Vec<f64> = (0..=480).map(|i| i as f64 / 480.0).collect();
    let along = |seg: &tasks::plan::SegmentOut| {
        let q0 = arr(&seg.theta0);
        sample_postures(
            &q0,
            &arr(&seg.thetaf),
            &seg.thetab.as_deref().map_or(q0, arr),
            seg.tb,
            &taus,
        )
    };
    let plate = |f7: &robot_model::Frame<f64>, h: &tasks::plan::HeldBoxOut| {
        let cols: [[f64; 3]; 3] = std::array::from_fn(|j| f7.rotate_f64(h.axes[j]));
        PreparedSolid {
            kind: SolidKind::Box { half: h.half },
            centre: f7.apply_f64(h.centre),
            rotation: std::array::from_fn(|i| [cols[0][i], cols[1][i], cols[2][i]]),
        }
    };
    let (qr, ql) = (along(&carry.segments[0]), along(&second.segments[0]));
    let (mut apart, mut turned, mut least) = (0.0f64, 0.0f64, f64::INFINITY);
    let mut last = None;
    for (a, b) in qr.iter().zip(&ql) {
        let pr = plate(&sc.robot.arm(Arm::Right).forward(a).frames[7], held_r);
        let pl = plate(&sc.robot.arm(Arm::Left).forward(b).frames[7], held_l);
        let d = (0..3)
            .map(|i| (pr.centre[i] - pl.centre[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        apart = apart.max(d);
        for j in [0, 2] {
            let (u, v) = (
                [pr.rotation[0][j], pr.rotation[1][j], pr.rotation[2][j]],
                [pl.rotation[0][j], pl.rotation[1][j], pl.rotation[2][j]],
            );
            turned = turned.max(deg(u, v));
        }
        least = least.min(convex::clearance(&pr, &stand).clearance);
        last = Some(pr);
    }
    assert!(
        apart <= 2.0 + 1e-6,
        "the two hands' plates {apart} mm apart"
    );
    assert!(
        turned <= 2.0 + 1e-6,
        "the two hands' plates {turned} degrees apart"
    );
    assert!(
        least >= -1e-6,
        "the plate enters the stand by {} mm",
        -least
    );
    let to = [500.0, 25.0, -300.0];
    let end = last.unwrap();
    for (got, want) in end.centre.iter().zip(to) {
        assert!((got - want).abs() < 1.0, "{:?}", end.centre);
    }
}

/// The exact derivatives of every term and family of the box scene's problems (the pinch's
/// pose rows with z7, the held plate's table row against the stand's top, its covering
/// spheres, the lift-off row) against central differences, at each problem's start.
#[test]
fn the_box_rows_have_exact_derivatives() {
    let sc = Scenario::from_str_at(&scene(LIFT), "boxes.toml", None).unwrap();
    let (checks, error) =
        tasks::study::check_terms::check_terms(&sc, &mut Quiet, &mut |_| {}).unwrap();
    assert!(error.is_none(), "{error:?}");
    assert_eq!(checks.len(), 4);
    for c in &checks {
        assert!(c.passed(), "{}: {}", c.problem, c.lines().join("\n"));
        let families = c.checks.as_ref().unwrap();
        assert!(!families.is_empty());
    }
    // The rows this issue added are among those checked.
    let names: Vec<String> = checks
        .iter()
        .flat_map(|c| c.checks.as_ref().unwrap().iter().map(|f| f.name.clone()))
        .collect();
    for want in ["pose", "lift_off", "target_clearance"] {
        assert!(names.iter().any(|n| n == want), "{want} in {names:?}");
    }
}
