//! One arm-hand: the 7-joint DH chain of Table 1, the hand on its frame 7, and the 15 spheres.

use crate::frame::{lerp, DhLink, Frame, Vec3};
use crate::hand::Hand;
use crate::Arm;
use autodiff::Scalar;

/// Number of joints of an arm-hand: 7 arm joints, the spread, 3 flexions.
pub const N_JOINTS: usize = 11;
/// Number of collision spheres of an arm-hand.
pub const N_SPHERES: usize = 15;

/// Names of the 15 spheres of an arm-hand (in the order of [`ArmModel::sphere_centres`]).
pub const SPHERE_NAMES: [&str; N_SPHERES] = [
    "upper_arm",
    "elbow",
    "forearm",
    "wrist",
    "palm_low",
    "palm_high",
    "f1_base",
    "f2_base",
    "f3_base",
    "f1_mid",
    "f2_mid",
    "f3_mid",
    "f1_tip",
    "f2_tip",
    "f3_tip",
];

/// The radii of the points the spheres sit on (mm), from which [`ArmModel::sphere_radii`] is
/// derived.
#[derive(Clone, Debug, PartialEq)]
pub struct SphereRadii {
    /// At the shoulder S.
    pub shoulder: f64,
    /// At the elbow E.
    pub elbow: f64,
    /// At the wrist W.
    pub wrist: f64,
    /// At the palm H.
    pub hand: f64,
    /// At the first phalanx point (origin of frame k,9).
    pub finger_first: f64,
    /// At the second phalanx point (origin of frame k,10).
    pub finger_second: f64,
    /// At the fingertip (origin of frame k,11).
    pub finger_tip: f64,
    /// Spheres 5 and 6 sit at `W + f (H - W)` for these two fractions.
    pub hand_fractions: [f64; 2],
}

/// One arm-hand of the robot. Angles in radians, lengths in mm.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmModel {
    /// Which arm.
    pub arm: Arm,
    /// The arm's reference frame in W (identity for the right arm, the paper's `T` for the
    /// left), rows of a 3x4 matrix.
    pub base: [[f64; 4]; 3],
    /// The 7 DH rows of Table 1.
    pub dh: [DhLink; 7],
    /// The hand.
    pub hand: Hand,
    /// Limits of the 7 arm joints `[min, max]` (rad).
    pub arm_limits: [[f64; 2]; 7],
    /// The home posture (rad), 11 joints.
    pub home: [f64; N_JOINTS],
    /// The point radii the sphere radii come from.
    pub radii: SphereRadii,
    pub(crate) sphere_radii: [f64; N_SPHERES],
}

/// Everything [`ArmModel::forward`] computes at one posture, in W.
#[derive(Clone, Debug)]
pub struct ArmPose<S> {
    /// Frames 0 (the arm's base) to 7 (the palm) in W.
    pub frames: [Frame<S>; 8],
    /// Frames k,8, k,9, k,10, k,11 of fingers 1, 2, 3 in W.
    pub fingers: [[Frame<S>; 4]; 3],
    /// The 15 sphere centres (see [`ArmModel::sphere_centres`]).
    pub spheres: [Vec3<S>; N_SPHERES],
    /// The 15 sphere radii (mm).
    pub radii: [f64; N_SPHERES],
}

impl<S: Scalar> ArmPose<S> {
    /// The shoulder S, origin of frame 1.
    pub fn shoulder(&self) -> Vec3<S> {
        self.frames[1].p
    }
    /// The elbow E, origin of frame 3.
    pub fn elbow(&self) -> Vec3<S> {
        self.frames[3].p
    }
    /// The wrist W, origin of frame 5.
    pub fn wrist(&self) -> Vec3<S> {
        self.frames[5].p
    }
    /// The palm (the paper's "tip of hand") H, origin of frame 7.
    pub fn palm(&self) -> Vec3<S> {
        self.frames[7].p
    }
    /// The hand axis x7.
    pub fn x7(&self) -> Vec3<S> {
        self.frames[7].x
    }
    /// The hand axis y7.
    pub fn y7(&self) -> Vec3<S> {
        self.frames[7].y
    }
    /// The hand axis z7 (out of the palm, towards a grasped object).
    pub fn z7(&self) -> Vec3<S> {
        self.frames[7].z
    }
    /// The fingertip of finger `k` (0-based), origin of frame k,11.
    pub fn fingertip(&self, k: usize) -> Vec3<S> {
        self.fingers[k][3].p
    }
}

impl ArmModel {
    /// Lower joint limits (rad) of the 11 joints: arm, spread, flexions.
    pub fn lower(&self) -> [f64; N_JOINTS] {
        self.limits(0)
    }

    /// Upper joint limits (rad) of the 11 joints.
    pub fn upper(&self) -> [f64; N_JOINTS] {
        self.limits(1)
    }

    fn limits(&self, side: usize) -> [f64; N_JOINTS] {
        let mut out = [0.0; N_JOINTS];
        for i in 0..7 {
            out[i] = self.arm_limits[i][side];
        }
        out[7] = self.hand.spread_limits[side];
        for i in 8..N_JOINTS {
            out[i] = self.hand.flexion_limits[side];
        }
        out
    }

    /// The home posture (rad).
    pub fn home(&self) -> [f64; N_JOINTS] {
        self.home
    }

    /// The radii of the 15 spheres (mm), in the order of [`ArmModel::sphere_centres`].
    pub fn sphere_radii(&self) -> [f64; N_SPHERES] {
        self.sphere_radii
    }

    /// Frames 0..7 of the arm in W at arm angles `theta[0..7]` (rad): `W_T_i = base * 0_iT`.
    #[inline]
    pub fn arm_frames<S: Scalar>(&self, theta: &[S]) -> [Frame<S>; 8] {
        let mut frames = [Frame::from_rows(&self.base); 8];
        for i in 0..7 {
            let (s, c) = theta[i].sin_cos();
            frames[i + 1] = frames[i].then_dh(&self.dh[i], c, s);
        }
        frames
    }

    /// All frames, points, axes and spheres at posture `theta` (rad, 11 joints).
    ///
    /// ```
    /// use robot_model::{Arm, Robot};
    /// let robot = Robot::aros();
    /// let right = robot.arm(Arm::Right);
    /// let pose = right.forward(&right.home());
    /// let e = pose.elbow();
    /// assert!((e[0] + 281.192).abs() < 1e-3 && (e[1] + 421.485).abs() < 1e-3);
    /// assert_eq!(pose.spheres[1], e);
    /// ```
    pub fn forward<S: Scalar>(&self, theta: &[S; N_JOINTS]) -> ArmPose<S> {
        let frames = self.arm_frames(theta);
        let palm = &frames[7];
        let fingers: [[Frame<S>; 4]; 3] =
            std::array::from_fn(|k| self.hand.finger_frames(palm, k, theta[7], theta[8 + k]));
        let pts = std::array::from_fn(|k| [fingers[k][1].p, fingers[k][2].p, fingers[k][3].p]);
        ArmPose {
            spheres: self.spheres_from(&frames, &pts),
            frames,
            fingers,
            radii: self.sphere_radii,
        }
    }

    /// The 15 sphere centres at posture `theta` (rad), in W:
    ///
    /// | k | centre | k | centre |
    /// |---|---|---|---|
    /// | 1 | `(S + E) / 2` | 6 | `W + 0.75 (H - W)` |
    /// | 2 | `E` | 7-9 | first phalanx points of fingers 1-3 (origins of frames k,9) |
    /// | 3 | `(E + W) / 2` | 10-12 | second phalanx points (origins of frames k,10) |
    /// | 4 | `W` | 13-15 | fingertips (origins of frames k,11) |
    /// | 5 | `W + 0.45 (H - W)` | | |
    ///
    /// (The fractions 0.45, 0.75 come from the data file.) Computes only what the spheres need:
    /// the frames are shared between them.
    ///
    /// ```
    /// use robot_model::{Arm, Robot};
    /// let robot = Robot::aros();
    /// let left = robot.arm(Arm::Left);
    /// let c = left.sphere_centres(&left.home());
    /// assert!((c[1][1] - 521.485).abs() < 1e-3); // the left elbow
    /// ```
    pub fn sphere_centres<S: Scalar>(&self, theta: &[S; N_JOINTS]) -> [Vec3<S>; N_SPHERES] {
        let frames = self.arm_frames(theta);
        let palm = &frames[7];
        let pts = std::array::from_fn(|k| self.hand.finger_points(palm, k, theta[7], theta[8 + k]));
        self.spheres_from(&frames, &pts)
    }

    #[inline]
    fn spheres_from<S: Scalar>(
        &self,
        frames: &[Frame<S>; 8],
        fingers: &[[Vec3<S>; 3]; 3],
    ) -> [Vec3<S>; N_SPHERES] {
        let (s, e, w, h) = (frames[1].p, frames[3].p, frames[5].p, frames[7].p);
        let [f1, f2] = self.radii.hand_fractions;
        let mut out = [s; N_SPHERES];
        out[0] = lerp(s, e, 0.5);
        out[1] = e;
        out[2] = lerp(e, w, 0.5);
        out[3] = w;
        out[4] = lerp(w, h, f1);
        out[5] = lerp(w, h, f2);
        for k in 0..3 {
            for j in 0..3 {
                out[6 + 3 * j + k] = fingers[k][j];
            }
        }
        out
    }
}

/// The 15 radii from the point radii: a sphere between two points has the radius interpolated
/// linearly between theirs.
pub(crate) fn sphere_radii_from(r: &SphereRadii) -> [f64; N_SPHERES] {
    let lin = |a: f64, b: f64, t: f64| a + (b - a) * t;
    let [f1, f2] = r.hand_fractions;
    let mut out = [0.0; N_SPHERES];
    out[0] = lin(r.shoulder, r.elbow, 0.5);
    out[1] = r.elbow;
    out[2] = lin(r.elbow, r.wrist, 0.5);
    out[3] = r.wrist;
    out[4] = lin(r.wrist, r.hand, f1);
    out[5] = lin(r.wrist, r.hand, f2);
    for k in 0..3 {
        out[6 + k] = r.finger_first;
        out[9 + k] = r.finger_second;
        out[12 + k] = r.finger_tip;
    }
    out
}
