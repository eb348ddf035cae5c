//! Between samples (issue 11, section 3): the margins that make the bounce rows, which hold at
//! the samples only, keep their clearance at every instant ([`tasks::planner::margins::sample_margins`],
//! `docs/geometry.md`, "Between samples").
#![allow(clippy::unwrap_used)]

mod common;

use robot_model::{Arm, Robot, Solid, N_JOINTS};
use tasks::motion::kin::{ArmKin, Layout};
use tasks::motion::trajectory::sample_postures;
use tasks::planner::margins::{between_bound, between_margin, sphere_motion, MARGIN_SUBSTEPS};
use tasks::planner::{plan, Quiet};
use tasks::scenario::solver::build_solver;
use tasks::scenario::Scenario;
use tasks::verify::check_plan;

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
