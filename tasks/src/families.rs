//! The constraint families of section 2.3 as blocks of the modelling language.
//!
//! Every family is evaluated per block: in a final posture problem (Pa) the whole family is one
//! block; in a bounce posture problem (Pb) there is one block per time sample `i`, and the
//! block computes the arm's spheres once for all its rows. Rows are `h <= 0` as in the paper.

use crate::kin::ArmKin;
use autodiff::Scalar;
use nlp_core::Block;
use robot_model::frame::{add, dot, scale, sub};
use robot_model::{table_row, PreparedEllipsoid, Torso, Vec3};
use std::sync::Arc;

/// The sample of a block: its first index (the time step) in a Pb, 0 in a Pa.
#[inline]
fn step(index: &[usize]) -> usize {
    index.first().copied().unwrap_or(0)
}

/// Torso: rows `k` (one per sphere).
pub struct TorsoRows {
    /// The arm.
    pub kin: Arc<ArmKin>,
    /// The torso's elliptic cylinder.
    pub torso: Torso,
    /// Extra clearance (mm) added to every sphere's radius.
    pub margin: f64,
}

impl Block for TorsoRows {
    fn eval<S: Scalar>(&self, index: &[usize], x: &[S], out: &mut [S]) {
        let q = self.kin.posture(step(index), x);
        let p = self.kin.spheres(&q);
        for ((o, c), r) in out.iter_mut().zip(&p).zip(self.kin.radii()) {
            *o = self.torso.row(c, r + self.margin);
        }
    }
}

/// Table: rows `k`.
pub struct TableRows {
    /// The arm.
    pub kin: Arc<ArmKin>,
    /// Height of the table top in W (mm).
    pub height: f64,
    /// Extra clearance (mm) added to every sphere's radius.
    pub margin: f64,
}

impl Block for TableRows {
    fn eval<S: Scalar>(&self, index: &[usize], x: &[S], out: &mut [S]) {
        let q = self.kin.posture(step(index), x);
        let p = self.kin.spheres(&q);
        for ((o, c), r) in out.iter_mut().zip(&p).zip(self.kin.radii()) {
            *o = table_row(c, r + self.margin, self.height);
        }
    }
}

/// Obstacles: rows `(l, k)`, object `l` against sphere `k`, with a clearance (mm).
pub struct ObstacleRows {
    /// The arm.
    pub kin: Arc<ArmKin>,
    /// The obstacles.
    pub obstacles: Vec<PreparedEllipsoid>,
    /// For each obstacle, the spheres that are exempt (a carried object's spheres against the
    /// object it is being placed on); their rows are written as a constant -1.
    pub exempt: Vec<Vec<bool>>,
    /// Clearance (mm).
    pub clearance: f64,
    /// With screening: only these `(object, sphere)` pairs, one row each, in this order;
    /// `None`: every pair, rows `(l, k)`.
    pub pairs: Option<Vec<(usize, usize)>>,
}

impl Block for ObstacleRows {
    fn eval<S: Scalar>(&self, index: &[usize], x: &[S], out: &mut [S]) {
        let q = self.kin.posture(step(index), x);
        let p = self.kin.spheres(&q);
        let radii = self.kin.radii();
        if let Some(pairs) = &self.pairs {
            for (o, &(l, k)) in out.iter_mut().zip(pairs) {
                *o = if self.exempt[l][k] {
                    S::cst(-1.0)
                } else {
                    self.obstacles[l].row(&p[k], radii[k], self.clearance)
                };
            }
            return;
        }
        let ns = p.len();
        for (l, e) in self.obstacles.iter().enumerate() {
            for k in 0..ns {
                out[l * ns + k] = if self.exempt[l][k] {
                    S::cst(-1.0)
                } else {
                    e.row(&p[k], radii[k], self.clearance)
                };
            }
        }
    }
}

/// The other arm, at rest: rows `(k, k')`, sphere `k` of this arm against sphere `k'` of the
/// other, `r_k + r_k' - |P_k - P_k'|`.
pub struct OtherArmRows {
    /// The moving arm.
    pub kin: Arc<ArmKin>,
    /// The other arm's sphere centres (its carried object's included).
    pub other: Vec<[f64; 3]>,
    /// Their radii.
    pub other_radii: Vec<f64>,
    /// Extra clearance (mm) between the spheres.
    pub margin: f64,
    /// With screening: only these `(sphere, other sphere)` pairs, one row each, in this order;
    /// `None`: every pair, rows `(k, k')`.
    pub pairs: Option<Vec<(usize, usize)>>,
}

impl OtherArmRows {
    #[inline]
    fn row<S: Scalar>(&self, c: &Vec3<S>, r: f64, j: usize) -> S {
        let o = &self.other[j];
        let d = [c[0] - o[0], c[1] - o[1], c[2] - o[2]];
        -(dot(d, d)).sqrt() + (r + self.other_radii[j] + self.margin)
    }
}

impl Block for OtherArmRows {
    fn eval<S: Scalar>(&self, index: &[usize], x: &[S], out: &mut [S]) {
        let q = self.kin.posture(step(index), x);
        let p = self.kin.spheres(&q);
        let radii = self.kin.radii();
        if let Some(pairs) = &self.pairs {
            for (o, &(k, j)) in out.iter_mut().zip(pairs) {
                *o = self.row(&p[k], radii[k], j);
            }
            return;
        }
        let no = self.other.len();
        for (k, c) in p.iter().enumerate() {
            for j in 0..no {
                out[k * no + j] = self.row(c, radii[k], j);
            }
        }
    }
}

/// Eq. (14): the spheres keep a clearance `eps(t_i)` from the object being grasped (an
/// ellipsoid), at the samples where the clearance schedule applies.
pub struct TargetRows {
    /// The arm.
    pub kin: Arc<ArmKin>,
    /// The object being grasped.
    pub target: PreparedEllipsoid,
    /// The clearance per sample `i` (index by the block's time step).
    pub clearance: Vec<f64>,
}

impl Block for TargetRows {
    fn eval<S: Scalar>(&self, index: &[usize], x: &[S], out: &mut [S]) {
        let i = step(index);
        let q = self.kin.posture(i, x);
        let p = self.kin.spheres(&q);
        for ((o, c), r) in out.iter_mut().zip(&p).zip(self.kin.radii()) {
            *o = self.target.row(c, r, self.clearance[i]);
        }
    }
}

/// How the target pose enters a final posture problem.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PoseMode {
    /// The paper's reading: `|h1|^2 <= delta_pos` and `|h2|^2 <= delta_or` (two rows).
    Squared,
    /// True equalities: `h1 = 0` (3 rows), `x7 . u = x7 . v = 0` for two unit vectors `u, v`
    /// orthogonal to `z_tar` (2 rows), and `x7 . z_tar >= 0` (one row, against the flipped
    /// hand). Full rank where the squared form's gradient vanishes.
    Equality,
}

/// The target pose: the hand's grasp point `H + d_HO z7` at `x_tar` and its axis `x7` along
/// `z_tar` (section 2.3, h1 and h2).
pub struct PoseRows {
    /// The arm.
    pub kin: Arc<ArmKin>,
    /// X_tar (mm).
    pub x_tar: [f64; 3],
    /// z_tar (unit).
    pub z_tar: [f64; 3],
    /// d_HO(theta_9) (mm).
    pub d_ho: f64,
    /// Rows as squares or as equalities.
    pub mode: PoseMode,
}

impl PoseRows {
    /// Two unit vectors completing `z_tar` to an orthonormal basis.
    fn basis(&self) -> ([f64; 3], [f64; 3]) {
        let z = self.z_tar;
        let a = if z[0].abs() < 0.9 {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, 1.0, 0.0]
        };
        let d = a[0] * z[0] + a[1] * z[1] + a[2] * z[2];
        let u = [a[0] - d * z[0], a[1] - d * z[1], a[2] - d * z[2]];
        let nu = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
        let u = [u[0] / nu, u[1] / nu, u[2] / nu];
        let v = [
            z[1] * u[2] - z[2] * u[1],
            z[2] * u[0] - z[0] * u[2],
            z[0] * u[1] - z[1] * u[0],
        ];
        (u, v)
    }

    /// Number of rows of the mode.
    pub fn rows(mode: PoseMode) -> usize {
        match mode {
            PoseMode::Squared => 2,
            PoseMode::Equality => 6,
        }
    }
}

fn cst3<S: Scalar>(v: [f64; 3]) -> Vec3<S> {
    [S::cst(v[0]), S::cst(v[1]), S::cst(v[2])]
}

impl Block for PoseRows {
    fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        let q = self.kin.posture(0, x);
        let frames = self.kin.model.arm_frames(&q);
        let f7 = &frames[7];
        let h1 = sub(add(f7.p, scale(f7.z, self.d_ho)), cst3(self.x_tar));
        match self.mode {
            PoseMode::Squared => {
                let h2 = sub(f7.x, cst3(self.z_tar));
                out[0] = dot(h1, h1);
                out[1] = dot(h2, h2);
            }
            PoseMode::Equality => {
                let (u, v) = self.basis();
                out[0] = h1[0];
                out[1] = h1[1];
                out[2] = h1[2];
                out[3] = dot(f7.x, cst3(u));
                out[4] = dot(f7.x, cst3(v));
                out[5] = dot(f7.x, cst3(self.z_tar));
            }
        }
    }
}

/// Eq. (12): the joints along the trajectory, rows `(i, j)`: linear in the bounce posture.
pub struct TrajectoryJoints {
    /// The arm (a bounce layout).
    pub kin: Arc<ArmKin>,
    /// Joint indices (0..11) of the rows.
    pub joints: Vec<usize>,
}

impl Block for TrajectoryJoints {
    fn eval<S: Scalar>(&self, index: &[usize], x: &[S], out: &mut [S]) {
        let q = self.kin.posture(step(index), x);
        for (o, &j) in out.iter_mut().zip(&self.joints) {
            *o = q[j];
        }
    }
}
