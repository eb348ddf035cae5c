//! Between samples (issue 11, section 3): the margins that make the bounce rows, which hold at
//! the samples only, keep their clearance at every instant ([`tasks::planner::margins::sample_margins`],
//! `docs/geometry.md`, "Between samples"); the joint-limit rows that hold between samples
//! exactly, the given last sample, and the straight descent of a place checked and planned
//! like a bounce problem (issue 24).
#![allow(clippy::unwrap_used)]

mod common;

use backends::Start;
use robot_model::{Arm, Robot, Solid, N_JOINTS};
use tasks::motion::kin::{ArmKin, Layout};
use tasks::motion::trajectory::{bounce, direct, joint_at, sample_postures, samples};
use tasks::planner::margins::{
    between_bound, between_margin, joint_limit_bounds, sphere_motion, BetweenSamples,
    SampleMargins, WorstPair, MARGIN_SUBSTEPS,
};
use tasks::planner::problems::bounce_posture;
use tasks::planner::{plan, Quiet};
use tasks::scenario::settings::PlannerSettings;
use tasks::scenario::solver::build_solver;
use tasks::scenario::Scenario;
use tasks::verify::check_plan;
use tasks::PlanError;

/// Reference points per step of the planner's grid (`MARGIN_SUBSTEPS` per interval).
const REF: usize = 20;

/// The left arm from home to home + `delta` through home + `bounce` (rad), planned at `n_t`:
/// its kinematics, its bounce variables (n_j = 9) and its sphere centres at `per_interval`
/// points per interval.
fn movement(n_t: usize, per_interval: usize) -> (ArmKin, Vec<f64>, Vec<Vec<[f64; 3]>>) {
    let robot = Robot::aros();
    let left = robot.arm(Arm::Left).clone();
    let theta0 = left.home();
    let delta = [-0.6, 0.3, 0.2, -0.5, 0.4, 0.3, -0.2, 0.3, 0.4, 0.4, 0.4];
    let bounce = [-0.4, 0.6, -0.3, 0.4, -0.2, 0.5, 0.3, 0.5, 0.9, 0.0, 0.0];
    let thetaf: [f64; N_JOINTS] = std::array::from_fn(|j| theta0[j] + delta[j]);
    let mut thetab: [f64; N_JOINTS] = std::array::from_fn(|j| theta0[j] + bounce[j]);
    // n_j = 9: the three flexions share theta_9's bounce.
    thetab[9] = thetab[8];
    thetab[10] = thetab[8];
    let kin = ArmKin {
        model: left,
        carried: None,
        layout: Layout::Bounce {
            theta0,
            thetaf,
            free_hand: true,
            direct: vec![],
            bounce: vec![],
        },
    };
    let mut x = thetab[..7].to_vec();
    x.extend([thetab[7], thetab[8]]);
    let nf = n_t * per_interval;
    let taus: Vec<f64> = (0..=nf).map(|j| j as f64 / nf as f64).collect();
    let fine = sample_postures(&theta0, &thetaf, &thetab, 0.5, &taus)
        .iter()
        .map(|q| kin.spheres(q))
        .collect();
    (kin, x, fine)
}

/// A distance function of a point (mm).
type Distance<'a> = dyn Fn(&[f64; 3]) -> f64 + 'a;

fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The largest deviation of `path` from the chord of its ends.
fn deviation(path: &[[f64; 3]]) -> f64 {
    let (a, b) = (path[0], path[path.len() - 1]);
    let n = (path.len() - 1) as f64;
    path.iter()
        .enumerate()
        .map(|(j, p)| {
            let s = j as f64 / n;
            let l: [f64; 3] = std::array::from_fn(|c| a[c] + s * (b[c] - a[c]));
            dist(p, &l)
        })
        .fold(0.0, f64::max)
}

#[test]
fn the_margin_bounds_the_distance_between_samples_on_a_fine_sampling() {
    let s = MARGIN_SUBSTEPS;
    for n_t in [4, 7, 20] {
        let (kin, x, fine) = movement(n_t, s * REF);
        let mo = sphere_motion(&kin, &x, n_t, 0.5, s);
        let ns = fine[0].len();
        assert_eq!(mo.chord.len(), n_t * s);
        let mut cases = 0;
        for j in 0..n_t * s {
            for k in 0..ns {
                let path: Vec<[f64; 3]> = (0..=REF).map(|m| fine[j * REF + m][k]).collect();
                let (a, b) = (path[0], path[REF]);
                assert!((dist(&a, &b) - mo.chord[j][k]).abs() < 1e-9);
                // The bow bounds the deviation from the chord, in 3D and below it along z.
                let dev = deviation(&path);
                assert!(
                    dev <= mo.bow[j][k] + 1e-9,
                    "n_t {n_t}, step {j}, sphere {k}: deviation {dev} above the bow {}",
                    mo.bow[j][k]
                );
                let low_z = path.iter().map(|p| p[2]).fold(f64::INFINITY, f64::min);
                assert!(low_z >= a[2].min(b[2]) - mo.bow_z[j][k] - 1e-9);
                // Sets where a straight pass is worst: a point near the chord's middle, a box
                // whose corner is there. The least distance on the reference sampling is at
                // least the bound from the step's ends.
                let off = [3.0, -2.0, 4.0];
                let mid: [f64; 3] = std::array::from_fn(|c| 0.5 * (a[c] + b[c]) + off[c]);
                let half = [30.0, 20.0, 25.0];
                let boxed = Solid {
                    kind: robot_model::SolidKind::Box { half },
                    centre: std::array::from_fn(|c| mid[c] + half[c] + 2.0),
                    euler: [0.0; 3],
                }
                .prepared();
                let ball = move |p: &[f64; 3]| dist(p, &mid);
                let corner = |p: &[f64; 3]| boxed.signed_distance(*p);
                let sets: [&Distance<'_>; 2] = [&ball, &corner];
                for d in sets {
                    let ends = d(&a).min(d(&b));
                    let low = path.iter().map(d).fold(f64::INFINITY, f64::min);
                    let g = between_bound(ends, mo.chord[j][k], mo.bow[j][k], 0.0);
                    assert!(
                        low >= g - 1e-9,
                        "n_t {n_t}, step {j}, sphere {k}: {low} mm between the grid points, \
                         the bound gives {g} mm from {ends} mm at them"
                    );
                    // The margin is the bound's inverse.
                    if g > 0.0 {
                        let back = g + between_margin(g, mo.chord[j][k], mo.bow[j][k], 0.0);
                        assert!((back - ends).abs() < 1e-9 * ends.max(1.0));
                    }
                    cases += 1;
                }
            }
        }
        assert!(cases > 0);
    }
}

#[test]
fn the_curvature_alone_does_not_bound_a_pass_by_a_point_or_a_corner() {
    // Over a whole planning interval at N_T = 7: a sphere whose chord passes a point keeps
    // from it much less than the samples' distance less (dt^2 / 8) max |P''| (the margin of a
    // half-space), and the chord's term of `between_margin` covers it.
    let n_t = 7;
    let per = 400;
    let (_, _, fine) = movement(n_t, per);
    let ns = fine[0].len();
    let mut short = 0;
    for i in 0..n_t {
        for k in 0..ns {
            let path: Vec<[f64; 3]> = (0..=per).map(|m| fine[i * per + m][k]).collect();
            let (a, b) = (path[0], path[per]);
            let chord = dist(&a, &b);
            let dt = 1.0 / per as f64;
            let acc = (1..per)
                .map(|m| {
                    let d2: [f64; 3] =
                        std::array::from_fn(|c| path[m + 1][c] - 2.0 * path[m][c] + path[m - 1][c]);
                    dist(&d2, &[0.0; 3]) / (dt * dt)
                })
                .fold(0.0, f64::max);
            // (dt^2 / 8) max |P''| with dt = 1 interval: the deviation bound of the interval.
            let bow = acc / 8.0 * (1.0 + 1e-3);
            assert!(deviation(&path) <= bow);
            let mid: [f64; 3] = std::array::from_fn(|c| 0.5 * (a[c] + b[c]) + 1.0);
            let ends = dist(&a, &mid).min(dist(&b, &mid));
            let low = path
                .iter()
                .map(|p| dist(p, &mid))
                .fold(f64::INFINITY, f64::min);
            if chord > 20.0 && low < ends - bow - 1.0 {
                short += 1;
            }
            assert!(low >= between_bound(ends, chord, bow, 0.0) - 1e-9);
        }
    }
    assert!(
        short > 0,
        "no interval where the curvature alone falls short"
    );
}

/// A small scene (one cylinder, one box, one ellipsoid; a grasp and a transport) at a coarse
/// N_T with the default settings (no user margin).
fn small_scene(n_t: usize) -> String {
    format!(
        r#"
name = "small"
robot = "builtin:aros"
[settings]
n_t = {n_t}
[solver]
name = "sqp"
[[objects]]
name = "magenta_column"
shape = "cylinder"
centre = [725.0, 750.0]
diameter = 90.0
height = 340.0
[[objects]]
name = "nut1"
shape = "box"
centre = [650.0, -505.0]
size = [100.0, 87.0, 40.0]
[[objects]]
name = "ball"
shape = "ellipsoid"
centre = [900.0, 0.0]
semi_axes = [60.0, 60.0, 60.0]
[[movements]]
name = "reach and grasp the column (left)"
arm = "left"
kind = "reach_to_grasp"
object = "magenta_column"
grip = {{ offset = -60.0, x7 = "down" }}
[[movements]]
name = "carry it (left)"
arm = "left"
kind = "transport"
object = "magenta_column"
to = [600.0, 600.0, -350.0]
"#
    )
}

#[test]
fn a_coarse_plan_that_dipped_between_samples_passes_the_check() {
    // Before the derived margins this scene's plan at N_T = 7 dipped 1.8 mm into the table
    // between samples even with a user margin of 2 mm, and `plan` refused it (its check at
    // ten times the resolution); N_T = 10 dipped about 1 mm with 0.5 mm.
    let dir = common::scratch("between_samples", "small");
    for n_t in [7, 10] {
        let file = dir.join(format!("small{n_t}.toml"));
        std::fs::write(&file, small_scene(n_t)).unwrap();
        let sc = Scenario::from_file(&file).unwrap();
        assert_eq!(sc.settings.sample_margin, 0.0, "no user margin on top");
        let s = build_solver(&sc.solver, None).unwrap();
        let p = plan(&sc, s.as_ref(), &mut Quiet).unwrap();
        let report = check_plan(&p, &sc).unwrap();
        println!("{report}");
        assert!(report.passed(), "N_T = {n_t}: {report}");
        // Nothing closer than check's tolerance (the column stands on the table at the start
        // of the transport: 0).
        for m in &report.movements {
            let c = m.min_clearance.as_ref().unwrap().clearance;
            assert!(c >= -tasks::verify::PENETRATION_TOLERANCE, "{c}");
        }
    }
}

/// Fine reference points per movement for the joint paths (issue 24).
const JOINT_REF: usize = 20_000;

/// A bounce layout of the left arm from `theta0` to `thetaf`, sampled at `n_t`, with `tb`.
fn bounce_layout(theta0: [f64; N_JOINTS], thetaf: [f64; N_JOINTS], n_t: usize, tb: f64) -> ArmKin {
    let taus = samples(n_t);
    ArmKin {
        model: Robot::aros().arm(Arm::Left).clone(),
        carried: None,
        layout: Layout::Bounce {
            theta0,
            thetaf,
            free_hand: true,
            direct: taus.iter().map(|&t| direct(t)).collect(),
            bounce: taus.iter().map(|&t| bounce(t, tb)).collect(),
        },
    }
}

/// The least and largest value of joint `j` on the path through `c = thetab - theta0`, on
/// [`JOINT_REF`] points inside the movement.
fn joint_extremes(theta0: f64, thetaf: f64, c: f64, tb: f64) -> (f64, f64) {
    (1..JOINT_REF)
        .map(|k| k as f64 / JOINT_REF as f64)
        .map(|t| joint_at(theta0, thetaf, theta0 + c, direct(t), bounce(t, tb)))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), q| {
            (lo.min(q), hi.max(q))
        })
}

#[test]
fn the_joint_limit_rows_keep_every_joint_within_its_limits_between_samples_exactly() {
    // Issue 24: the rows of eq. (12) at the samples, with the bounds of `joint_limit_bounds`,
    // hold exactly when the whole path of each joint keeps within the row's limits. Each
    // joint's rows bound c = thetab - theta0 to [c_lo, c_hi]; on a sampling a thousand times
    // finer than the rows' the path at c_lo (c_hi) keeps within the limits and touches the
    // lower (upper) one: sound, and not conservative.
    let robot = Robot::aros();
    let arm = robot.arm(Arm::Left);
    let (lo, hi) = (arm.lower(), arm.upper());
    let margin = 1f64.to_radians();
    let home = arm.home();
    // Moves from home, each end within the rows' limits; the last ends a joint on its row's
    // limit (a final posture problem's answer on its bound), the flexions close or open.
    let delta = [-0.6, 0.3, 0.2, -0.5, 0.4, 0.3, -0.2, 0.3, -0.2, 0.4, 0.6];
    let thetaf_a: [f64; N_JOINTS] = std::array::from_fn(|j| home[j] + delta[j]);
    let mut thetaf_b = thetaf_a;
    thetaf_b[3] = lo[3] + margin;
    thetaf_b[6] = hi[6] - margin;
    thetaf_b[9] = lo[9];
    let joints: Vec<usize> = (0..N_JOINTS).collect();
    let mut dipped = 0;
    for (thetaf, tb, n_t) in [
        (thetaf_a, 0.5, 7),
        (thetaf_a, 0.3, 20),
        (thetaf_b, 0.5, 20),
        (thetaf_b, 0.7, 4),
    ] {
        let kin = bounce_layout(home, thetaf, n_t, tb);
        let Layout::Bounce {
            direct: g,
            bounce: b,
            ..
        } = &kin.layout
        else {
            unreachable!()
        };
        let bounds = joint_limit_bounds(&kin, &joints, margin, tb, n_t);
        for (r, &j) in joints.iter().enumerate() {
            let mg = if j < 7 { margin } else { 0.0 };
            let (lo_r, hi_r) = (lo[j] + mg, hi[j] - mg);
            let (t0, tf) = (home[j], thetaf[j]);
            // The last sample's row is the given posture: the row's own bounds.
            assert_eq!(bounds[n_t][r], (lo_r, hi_r));
            let base = |i: usize| joint_at(t0, tf, t0, g[i], b[i]);
            let c_lo = (1..n_t)
                .map(|i| (bounds[i][r].0 - base(i)) / b[i])
                .fold(f64::NEG_INFINITY, f64::max);
            let c_hi = (1..n_t)
                .map(|i| (bounds[i][r].1 - base(i)) / b[i])
                .fold(f64::INFINITY, f64::min);
            assert!(c_lo <= 0.0 && c_hi >= 0.0, "joint {j}: [{c_lo}, {c_hi}]");
            for (c, side) in [(c_lo, 0), (c_hi, 1)] {
                if !c.is_finite() {
                    continue;
                }
                let (low, high) = joint_extremes(t0, tf, c, tb);
                assert!(
                    low >= lo_r - 1e-12 && high <= hi_r + 1e-12,
                    "n_t {n_t}, tb {tb}, joint {j}, c {c}: the path reaches [{low}, {high}] \
                     beyond [{lo_r}, {hi_r}]"
                );
                let touch = if side == 0 { low - lo_r } else { hi_r - high };
                assert!(
                    touch <= 1e-7,
                    "n_t {n_t}, tb {tb}, joint {j}: the path keeps {touch} rad from its limit \
                     at the rows' bound c = {c}: conservative"
                );
                // The samples alone let the path through: at the bound that the rows of
                // the samples would give by themselves, it goes beyond the limit.
                let own = if side == 0 {
                    (1..n_t)
                        .map(|i| (lo_r - base(i)) / b[i])
                        .fold(f64::NEG_INFINITY, f64::max)
                } else {
                    (1..n_t)
                        .map(|i| (hi_r - base(i)) / b[i])
                        .fold(f64::INFINITY, f64::min)
                };
                let (low, high) = joint_extremes(t0, tf, own, tb);
                if low < lo_r - 1e-4 || high > hi_r + 1e-4 {
                    dipped += 1;
                }
            }
        }
    }
    assert!(
        dipped > 0,
        "no case where the samples alone let a joint through"
    );
}

#[test]
fn a_bounce_posture_pulled_past_a_flexion_limit_keeps_the_whole_path_within_it() {
    // A bounce problem whose cost pulls the flexions' bounce posture far below their lower
    // limit (0): the joint-limit rows bind, and before issue 24 the flexion went below the
    // limit between the samples where its rows held (0.0033 rad in the robustness
    // benchmark's seed 1). Its answer keeps the whole path within the limit, touching it.
    let robot = Robot::aros();
    let (mut s, _, _) = tasks::planner::toy_vehicle::movement1(&robot).unwrap();
    let sc = Scenario::from_str_at(
        &format!(
            "{}\n[[costs.bounce]]\nname = \"open\"\nexpr = \"10 * sq(q(9) + 1)\"\n",
            include_str!("../../scenarios/toy-vehicle.toml")
        ),
        "open.toml",
        None,
    )
    .unwrap();
    s.costs = sc.costs_bounce.clone();
    // The arm alone above the table: only the joint limits bind.
    s.obstacles.clear();
    // The arm stays at home; the fingers end less closed than they start.
    let mut thetaf = s.theta0;
    thetaf[8..].fill(s.theta0[8] - 0.3);
    let tb = 0.5;
    for n_t in [8, 20] {
        let settings = PlannerSettings {
            n_t,
            ..PlannerSettings::default()
        };
        let p = bounce_posture("P1b", &robot, &s, &thetaf, true, None, &settings)
            .unwrap()
            .compile()
            .unwrap();
        let solver = build_solver(&sc.solver, None).unwrap();
        let r = solver
            .solve(&p, &Start::of(&p), &mut backends::NoObserver)
            .unwrap();
        assert!(r.status.is_success(), "{} {}", r.status, r.native_status);
        let lo = s.arm.lower()[8];
        for j in 8..N_JOINTS {
            let (low, _) = joint_extremes(s.theta0[j], thetaf[j], r.x[8] - s.theta0[j], tb);
            assert!(
                low >= lo - 1e-9,
                "N_T = {n_t}: flexion {j} goes to {low} rad, below its limit {lo}"
            );
            assert!(
                low <= lo + 1e-6,
                "N_T = {n_t}: the limit does not bind: {low}"
            );
        }
    }
}

/// The first movement of the robustness benchmark's variant `v003-toy-vehicle` (seed 1):
/// the toy-vehicle scene with every object moved and an extra box, the left hand's reach.
const V003_REACH: &str = r#"
name = "v003-reach"
robot = "builtin:aros"
[settings]
n_t = 20
[solver]
name = "sqp"
[solver.options]
max_iter = 3000
tol = 1e-8
[[objects]]
name = "blue_column"
shape = "cylinder"
centre = [423.1, -506.9]
diameter = 90.0
height = 340.0
[[objects]]
name = "green_column"
shape = "cylinder"
centre = [994.1, 479.3]
diameter = 90.0
height = 340.0
[[objects]]
name = "red_column"
shape = "cylinder"
centre = [891.2, -644.2]
diameter = 90.0
height = 340.0
[[objects]]
name = "magenta_column"
shape = "cylinder"
centre = [851.8, 740.5]
diameter = 90.0
height = 340.0
[[objects]]
name = "nut1"
shape = "box"
centre = [626.8, -566.2]
size = [100.0, 87.0, 40.0]
[[objects]]
name = "nut2"
shape = "box"
centre = [824.1, 290.9, -550.0]  # on the base plate, as the shipped scenes stand it (issue 24)
size = [100.0, 87.0, 40.0]
[[objects]]
name = "wheel1"
shape = "cylinder"
centre = [363.1, 650.7]
diameter = 140.0
height = 40.0
[[objects]]
name = "wheel2"
shape = "cylinder"
centre = [990.0, -143.8]
diameter = 140.0
height = 40.0
[[objects]]
name = "base"
shape = "box"
centre = [599.1, 95.9]
size = [500.0, 500.0, 30.0]
[[objects]]
name = "extra_box"
shape = "box"
centre = [715.1, 511.9]
size = [97.0, 84.4, 38.8]
[[movements]]
name = "reach and grasp the column (left)"
arm = "left"
kind = "reach_to_grasp"
object = "magenta_column"
grip = { offset = -60.0, x7 = "down" }
"#;

#[test]
fn the_robustness_variant_whose_flexions_went_below_their_limit_passes_the_check() {
    // Before issue 24's joint-limit rule this reach's P1b answer put the left flexions 0.0033
    // rad below their limit at 7 of the check's samples (t = 0.52 s); its rows held at the
    // samples.
    let dir = common::scratch("between_samples", "v003");
    let file = dir.join("v003-reach.toml");
    std::fs::write(&file, V003_REACH).unwrap();
    let sc = Scenario::from_file(&file).unwrap();
    let p = common::plan_own(&sc).unwrap();
    let report = check_plan(&p, &sc).unwrap();
    assert!(report.passed(), "{report}");
    let seg = &p.movements[0].segments[0];
    let thetab = seg.thetab.as_ref().unwrap();
    let lo = sc.robot.arm(Arm::Left).lower();
    for j in 8..N_JOINTS {
        let (low, _) = joint_extremes(seg.theta0[j], seg.thetaf[j], thetab[j] - seg.theta0[j], 0.5);
        assert!(low >= lo[j] - 1e-9, "flexion {j}: {low} below {}", lo[j]);
    }
}

/// Two movements of the right hand: it grasps the magenta column held up where the hand-over
/// of the toy-vehicle task leaves it, and plugs it into the base, with `blue_column` at
/// `blue` near the straight descent (the geometry of the robustness benchmark's
/// `v003-toy-vehicle`, seed 1, whose descent passed 1.08 mm from it).
fn descent_scene(blue: [f64; 2]) -> String {
    format!(
        r#"
name = "descent"
robot = "builtin:aros"
[settings]
n_t = 20
[solver]
name = "sqp"
[[objects]]
name = "blue_column"
shape = "cylinder"
centre = [{}, {}]
diameter = 90.0
height = 340.0
[[objects]]
name = "magenta_column"
shape = "cylinder"
centre = [406.4, 128.2, -246.3]
diameter = 90.0
height = 340.0
[[objects]]
name = "base"
shape = "box"
centre = [599.1, 95.9]
size = [500.0, 500.0, 30.0]
[[movements]]
name = "grasp the column (right)"
arm = "right"
kind = "reach_to_grasp"
object = "magenta_column"
grip = {{ offset = 90.0, x7 = "up" }}
[[movements]]
name = "plug it into the base (right)"
arm = "right"
kind = "transport_place"
object = "magenta_column"
to = [549.1, -54.1, -400.0]
approach = 100.0
support = "base"
"#,
        blue[0], blue[1]
    )
}

#[test]
fn a_final_posture_on_its_row_leaves_its_bounce_problem_solvable() {
    // Issue 24: with the blue column here, the place's Pa_1 ends with the wrist on its row
    // against the column (5 mm), above it by 3.4e-13. That posture is the last sample of the
    // first segment's bounce problem, a constant row no step can repair: every start of P2b
    // failed (`numerical-trouble`, the error naming the same row). Bounded at its value
    // (`GIVEN_TOLERANCE`), the row says what the given posture is, and P2b is solved.
    let dir = common::scratch("between_samples", "given");
    let file = dir.join("given.toml");
    std::fs::write(&file, descent_scene([423.1, -488.9])).unwrap();
    let sc = Scenario::from_file(&file).unwrap();
    let s = build_solver(&sc.solver, None).unwrap();
    let run = tasks::planner::plan_with(
        &sc,
        s.as_ref(),
        &mut Quiet,
        &tasks::planner::PlanOptions { keep_going: true },
    );
    assert!(run.error.is_none(), "{:?}", run.error);
    let rows: Vec<_> = run.problems().collect();
    let pa1 = rows.iter().find(|r| r.name == "P2a_1").unwrap();
    let pb = rows.iter().find(|r| r.name == "P2b").unwrap();
    assert!(pa1.max_violation <= 1e-6, "{}", pa1.max_violation);
    assert!(
        matches!(pb.status.as_str(), "optimal" | "acceptable" | "feasible"),
        "P2b: {} ({})",
        pb.status,
        pb.native_status
    );
}

#[test]
fn a_descent_that_passes_an_obstacle_gets_a_bounce_posture_that_keeps_its_clearance() {
    // Issue 24: the straight descent of a place was constrained by no problem. With the
    // blue column 6 mm nearer than in the benchmark's variant, the wrist went 7.2 mm into it
    // during the descent (the plan failed its check); 18 mm nearer, the first segment's bounce
    // problem failed at every start, its last sample's wrist row (the final posture problem's
    // answer, on that row) above its bound by 3.4e-13. Now the planner checks the descent
    // with a bounce problem's rows, gives it a bounce posture (P2b_2), and the plan passes
    // its check with every sphere at least the obstacle clearance (5 mm) from the column.
    let dir = common::scratch("between_samples", "descent");
    for (k, blue) in [[429.1, -494.9], [423.1, -488.9]].into_iter().enumerate() {
        let file = dir.join(format!("descent{k}.toml"));
        std::fs::write(&file, descent_scene(blue)).unwrap();
        let sc = Scenario::from_file(&file).unwrap();
        let p = common::plan_own(&sc).unwrap();
        let report = check_plan(&p, &sc).unwrap();
        assert!(report.passed(), "blue column at {blue:?}: {report}");
        let place = &p.movements[1];
        let names: Vec<&str> = place.problems.iter().map(|r| r.name.as_str()).collect();
        assert_eq!(names, ["P2a_1", "P2a_2", "P2b", "P2b_2"], "{blue:?}");
        assert_eq!(place.segments.len(), 2);
        assert!(place.segments[1].thetab.is_some());
        let c = report.movements[1]
            .min_clearance
            .as_ref()
            .unwrap()
            .clearance;
        assert!(
            c >= sc.settings.obstacle_clearance - 1e-6,
            "blue column at {blue:?}: {c} mm"
        );
        if k == 0 {
            // The descent's bounce problem is checked like every other one.
            let (checks, error) =
                tasks::study::check_terms::check_terms(&sc, &mut Quiet, &mut |_| {}).unwrap();
            assert!(error.is_none(), "{error:?}");
            let descent = checks.iter().find(|c| c.problem == "P2b_2").unwrap();
            assert!(descent.passed(), "{}", descent.lines().join("\n"));
        }
    }
}

#[test]
fn a_descent_without_a_bounce_posture_is_named_by_its_segment_sphere_and_obstacle() {
    // What the error of a descent whose bounce problem has no answer says: the movement, the
    // segment, the sphere, the obstacle and how near, from the least slack between samples.
    let robot = Robot::aros();
    let (s, _, _) = tasks::planner::toy_vehicle::movement1(&robot).unwrap();
    let settings = PlannerSettings::default();
    let ns = robot_model::N_SPHERES;
    let l = s
        .obstacles
        .iter()
        .position(|o| o.name == "blue_column")
        .unwrap();
    let between = BetweenSamples {
        need: SampleMargins::default(),
        slack: -3.9,
        worst: ("obstacles", 9, l * ns + 3),
    };
    let w = WorstPair::of(&between, &s, true, &settings).unwrap();
    assert_eq!((w.family, w.interval), ("obstacles", 9));
    assert_eq!(
        (w.sphere.as_str(), w.obstacle.as_str()),
        ("wrist", "blue_column")
    );
    assert!((w.clearance - 1.1).abs() < 1e-12 && w.keeps == 5.0, "{w:?}");
    let held = BetweenSamples {
        slack: 1e-3,
        ..between.clone()
    };
    assert!(WorstPair::of(&held, &s, true, &settings).is_none());
    let other = BetweenSamples {
        slack: -0.5,
        worst: ("other_arm", 3, 2 * s.other.spheres.len() + 1),
        ..between
    };
    let w = WorstPair::of(&other, &s, true, &settings).unwrap();
    assert_eq!(
        (w.sphere.as_str(), w.obstacle.as_str()),
        ("forearm", "the other arm's `elbow`")
    );
    let e = PlanError::Segment {
        movement: 5,
        name: "plug it in".into(),
        segment: 2,
        what: "the straight descent from P5a_1's posture to P5a_2's".into(),
        detail: "the direct movement brings sphere `wrist` to 1.081 mm of `blue_column`".into(),
        problem: "P5b_2".into(),
        cause: "problem `P5b_2` was not solved".into(),
    };
    let m = e.to_string();
    for part in [
        "movement 5 (`plug it in`), segment 2",
        "`wrist`",
        "`blue_column`",
        "`P5b_2`",
    ] {
        assert!(m.contains(part), "{m}");
    }
}
