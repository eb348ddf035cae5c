//! Cost terms: each is an objective term of the modelling language, chosen by name in the
//! scenario. The objective of a problem is the sum of the terms it lists.
//!
//! | name | problems | term |
//! |---|---|---|
//! | `joint_displacement` | Pa, Pb | `sum_k (theta_0,k - theta_k)^2` (rad^2), the paper's eqs. (6) and (11) |
//! | `weighted_joint_displacement` | Pa, Pb | `sum_k w_k (theta_0,k - theta_k)^2`, shoulder joints heavier |
//! | `hand_path` | Pb | `sum_i |H(t_i) - H(t_(i-1))|` (m): length of the sampled hand path |

use crate::kin::ArmKin;
use autodiff::Scalar;
use nlp_core::Block;
use std::sync::Arc;

/// Names of the cost terms this crate offers.
pub const COST_NAMES: [&str; 3] = [
    "joint_displacement",
    "weighted_joint_displacement",
    "hand_path",
];

/// Default weights of `weighted_joint_displacement`, per arm joint (then spread and flexion):
/// a choice of this project (the paper has none): moving the shoulder (joints 1, 2) moves the
/// whole arm and costs twice as much as the elbow and the upper-arm rotation, which cost twice as
/// much as the wrist; the hand joints cost as the wrist.
pub const DEFAULT_WEIGHTS: [f64; 9] = [4.0, 4.0, 2.0, 2.0, 1.0, 1.0, 1.0, 1.0, 1.0];

/// `sum_k w_k (x_k - x0_k)^2`.
pub struct JointDisplacement {
    /// Reference (start) values of the variables.
    pub x0: Vec<f64>,
    /// Weights, one per variable.
    pub weights: Vec<f64>,
}

impl Block for JointDisplacement {
    fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        let mut s = S::cst(0.0);
        for ((&xi, &x0), &w) in x.iter().zip(&self.x0).zip(&self.weights) {
            let d = xi - x0;
            s += d * d * w;
        }
        out[0] = s;
    }
}

/// One segment `|H(t_i) - H(t_(i-1))|` of the hand's path (in metres, so that its size is
/// comparable with the joint displacement in rad^2); the term sums the blocks `i = 1..=n_t`.
pub struct HandPathSegment {
    /// The arm (a bounce layout).
    pub kin: Arc<ArmKin>,
}

impl Block for HandPathSegment {
    fn eval<S: Scalar>(&self, index: &[usize], x: &[S], out: &mut [S]) {
        let i = index[0];
        let a = self.kin.model.arm_frames(&self.kin.posture(i - 1, x))[7].p;
        let b = self.kin.model.arm_frames(&self.kin.posture(i, x))[7].p;
        let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        // A tiny offset keeps the square root differentiable where the hand stands still.
        out[0] = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] + 1e-6).sqrt() * 1e-3;
    }
}
