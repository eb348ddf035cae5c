//! Derivatives through the chain and the rows against central finite differences.

use crate::Rng;
use autodiff::{check_block, BlockFn, CheckOptions, Scalar};
use robot_model::{sphere_pair_row, table_row, Arm, ArmModel, Ellipsoid, Robot};

/// theta (11) -> the 45 coordinates of the sphere centres.
struct Spheres<'a>(&'a ArmModel);

impl BlockFn for Spheres<'_> {
    fn eval<S: Scalar>(&self, x: &[S], out: &mut [S]) {
        let theta: [S; 11] = std::array::from_fn(|i| x[i]);
        let c = self.0.sphere_centres(&theta);
        for k in 0..15 {
            out[3 * k..3 * k + 3].copy_from_slice(&c[k]);
        }
    }
}

/// theta (11) -> palm, x7, y7, z7 and the three fingertips from `forward`.
struct Pose<'a>(&'a ArmModel);

impl BlockFn for Pose<'_> {
    fn eval<S: Scalar>(&self, x: &[S], out: &mut [S]) {
        let theta: [S; 11] = std::array::from_fn(|i| x[i]);
        let p = self.0.forward(&theta);
        let v = [
            p.palm(),
            p.x7(),
            p.y7(),
            p.z7(),
            p.fingertip(0),
            p.fingertip(1),
            p.fingertip(2),
        ];
        for (i, a) in v.iter().enumerate() {
            out[3 * i..3 * i + 3].copy_from_slice(a);
        }
    }
}

/// (theta^R, theta^L) (22) -> torso, table and obstacle rows of all 30 spheres, and the
/// 225 arm-against-arm rows.
struct Rows<'a> {
    robot: &'a Robot,
    obstacle: Ellipsoid,
}

const N_ROWS: usize = 30 * 3 + 225;

impl BlockFn for Rows<'_> {
    fn eval<S: Scalar>(&self, x: &[S], out: &mut [S]) {
        let tr: [S; 11] = std::array::from_fn(|i| x[i]);
        let tl: [S; 11] = std::array::from_fn(|i| x[11 + i]);
        let cr = self.robot.arm(Arm::Right).sphere_centres(&tr);
        let cl = self.robot.arm(Arm::Left).sphere_centres(&tl);
        let r = self.robot.arm(Arm::Right).sphere_radii();
        let mut n = 0;
        for c in cr.iter().chain(cl.iter()).zip(r.iter().chain(r.iter())) {
            let (p, rad) = c;
            out[n] = self.robot.torso.row(p, *rad);
            out[n + 1] = table_row(p, *rad, self.robot.table_height);
            out[n + 2] = self.obstacle.row(p, *rad, 5.0);
            n += 3;
        }
        for i in 0..15 {
            for j in 0..15 {
                out[n] = sphere_pair_row(&cr[i], r[i], &cl[j], r[j]);
                n += 1;
            }
        }
    }
}

fn assert_checks<F: BlockFn>(f: &F, r: usize, x: &[f64], seed: u64) {
    let mut rng = Rng::new(seed);
    let w: Vec<f64> = (0..r).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let c = check_block(f, r, x, &w, &CheckOptions::default());
    assert!(c.passed, "{c:?}");
    // The check can fail: a derivative off by a little is caught.
    assert!(c.jacobian.error < 1e-7, "{c:?}");
}

#[test]
fn sphere_centres_derivatives_match_finite_differences() {
    let robot = Robot::aros();
    let mut rng = Rng::new(3);
    for arm in Arm::BOTH {
        let model = robot.arm(arm);
        for s in 0..3 {
            let x = rng.posture(model);
            assert_checks(&Spheres(model), 45, &x, s);
        }
    }
}

#[test]
fn forward_derivatives_match_finite_differences() {
    let robot = Robot::aros();
    let model = robot.arm(Arm::Right);
    let mut rng = Rng::new(4);
    for s in 0..3 {
        let x = rng.posture(model);
        assert_checks(&Pose(model), 21, &x, 10 + s);
    }
}

#[test]
fn constraint_row_derivatives_match_finite_differences() {
    let robot = Robot::aros();
    let rows = Rows {
        robot: &robot,
        obstacle: Ellipsoid {
            centre: [500.0, -200.0, -450.0],
            semi_axes: [60.0, 80.0, 150.0],
            euler: [0.4, -0.3, 0.8],
        },
    };
    let mut rng = Rng::new(9);
    let mut x = rng.posture(robot.arm(Arm::Right)).to_vec();
    x.extend_from_slice(&rng.posture(robot.arm(Arm::Left)));
    assert_checks(&rows, N_ROWS, &x, 21);
}

/// The checker itself is able to fail: a block whose "derivative" is wrong.
#[test]
fn a_wrong_derivative_is_caught() {
    struct Wrong;
    impl BlockFn for Wrong {
        fn eval<S: Scalar>(&self, x: &[S], out: &mut [S]) {
            // Value of sin, derivative of nothing: a constant plus the real part.
            out[0] = S::cst(x[0].value().sin());
        }
    }
    let c = check_block(&Wrong, 1, &[0.3], &[1.0], &CheckOptions::default());
    assert!(!c.passed);
}
