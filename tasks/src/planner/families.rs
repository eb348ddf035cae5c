//! The constraint families of section 2.3 as blocks of the modelling language.
//!
//! Every family is evaluated per block: in a final posture problem (Pa) the whole family is one
//! block; in a bounce posture problem (Pb) there is one block per time sample `i`, and the
//! block computes the arm's spheres once for all its rows. The torso, table, obstacle and
//! other-arm rows are the members of one group ([`CollisionRows`]), so their spheres are
//! computed once for all four. Rows are `h <= 0` as in the paper.

use crate::motion::kin::ArmKin;
use crate::planner::margins::margin_at;
use crate::scenario::settings::PoseMode;
use autodiff::Scalar;
use nlp_core::Block;
use robot_model::frame::{add, dot, scale, sub};
use robot_model::{table_row, PreparedSolid, Torso, Vec3};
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
    /// The between-samples margin (mm) per sample and sphere, `[step][k]`
    /// ([`crate::planner::margins::SampleMargins`]); empty: none.
    pub between: Vec<Vec<f64>>,
    /// The paper's row (the semi-axes inflated by the radius, smooth, a relaxation: the
    /// inflated ellipse lies inside the offset one) instead of the exact distance.
    pub relaxed: bool,
}

/// Table: rows `k`.
pub struct TableRows {
    /// The arm.
    pub kin: Arc<ArmKin>,
    /// Height of the table top in W (mm).
    pub height: f64,
    /// The height (mm) the held object's lowest point keeps above: the table top, or the top
    /// of the support it rests on at the start ([`crate::terms::setting::Obstacle::carried_rests`]).
    pub held_floor: f64,
    /// Extra clearance (mm) added to every sphere's radius.
    pub margin: f64,
    /// The between-samples margin (mm), `[step][k]`; empty: none.
    pub between: Vec<Vec<f64>>,
}

/// Obstacles: rows `(l, k)`, object `l` against sphere `k`, with a clearance (mm).
pub struct ObstacleRows {
    /// The arm.
    pub kin: Arc<ArmKin>,
    /// The obstacles, as declared: each row is the exact distance (issue 11).
    pub obstacles: Vec<PreparedSolid>,
    /// For each obstacle, the spheres that are exempt (a carried object's spheres against the
    /// object it is being placed on); their rows are written as a constant -1.
    pub exempt: Vec<Vec<bool>>,
    /// Clearance (mm).
    pub clearance: f64,
    /// The between-samples margin (mm), `[step][l * n_s + k]`; empty: none.
    pub between: Vec<Vec<f64>>,
    /// With screening: only these `(object, sphere)` pairs, one row each, in this order;
    /// `None`: every pair, rows `(l, k)`.
    pub pairs: Option<Vec<(usize, usize)>>,
    /// The relaxation's rows ([`robot_model::PreparedSolid::relaxed_row`]) instead of the
    /// exact distances.
    pub relaxed: bool,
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
    /// The between-samples margin (mm), `[step][k * n_o + j]`; empty: none.
    pub between: Vec<Vec<f64>>,
    /// With screening: only these `(sphere, other sphere)` pairs, one row each, in this order;
    /// `None`: every pair, rows `(k, k')`.
    pub pairs: Option<Vec<(usize, usize)>>,
}

/// Rows computed one at a time from the sphere centres of one sample: the members of the
/// `collisions` group ([`CollisionRows`]).
trait SphereRows {
    /// Rows per block.
    fn len(&self, spheres: usize) -> usize;
    /// Row `i` of the block of sample `step` from the sphere centres `p`.
    fn row<S: Scalar>(&self, p: &[Vec3<S>], step: usize, i: usize) -> S;
    /// Every row.
    fn write<S: Scalar>(&self, p: &[Vec3<S>], step: usize, out: &mut [S]) {
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.row(p, step, i);
        }
    }
}

impl SphereRows for TorsoRows {
    fn len(&self, spheres: usize) -> usize {
        spheres
    }
    #[inline]
    fn row<S: Scalar>(&self, p: &[Vec3<S>], step: usize, k: usize) -> S {
        let r = self.kin.radii()[k] + self.margin + margin_at(&self.between, step, k);
        if self.relaxed {
            return self.torso.row(&p[k], r);
        }
        // The exact distance in the xy-plane from the sphere's centre to the torso's ellipse
        // (issue 11: the inflated ellipse of the paper's row lets a sphere in by up to 3.5 mm).
        let (t, q) = (&self.torso, &p[k]);
        let xy = [q[0] - t.centre[0], q[1] - t.centre[1]];
        let sd = robot_model::solid::ellipsoid_signed_distance(&t.semi_axes, &xy);
        (-sd + r) * (1.0 / OBSTACLE_ROW_SCALE)
    }
}

impl SphereRows for TableRows {
    fn len(&self, spheres: usize) -> usize {
        spheres
    }
    #[inline]
    fn row<S: Scalar>(&self, p: &[Vec3<S>], step: usize, k: usize) -> S {
        let n = robot_model::N_SPHERES;
        let margin = self.margin + margin_at(&self.between, step, k);
        if let Some(o) = self.kin.lowest_held().filter(|_| k >= n) {
            // A held object against the table (or the support it rests on): its lowest point
            // (issue 11), read from its spheres' centres; one row (the first sphere's), the
            // others constant.
            if k > n {
                return S::cst(-1.0);
            }
            return held_table_row(p, o, margin, self.held_floor);
        }
        table_row(&p[k], self.kin.radii()[k] + margin, self.height)
    }
}

/// Smoothing of the held object's table row (dimensionless, on the z components of its
/// axes): the row uses `sqrt(a_z^2 + e^2)` for `|a_z|` (and, for a cylinder,
/// `sqrt(1 - a_z^2 + e^2)` for `sqrt(1 - a_z^2)`), each at most `e` larger, so that the row is
/// smooth where an axis is upright or level and takes the lowest point at most
/// `e` [`robot_model::CarriedObject::lowest_slack`] lower than it is (0.215 mm for the column
/// of 340 by 90 mm, 0.515 mm for the base of 500 x 500 x 30 mm): conservative. A choice of
/// this project.
pub const HELD_TABLE_SMOOTHING: f64 = 1e-3;

/// The table row of the held object `o` (mm, `<= 0` clear) at the sphere centres `p` of a
/// posture (the arm's, then `o`'s): its lowest point ([`ArmKin::held_lowest`], smoothed by
/// [`HELD_TABLE_SMOOTHING`]) at least `margin` above `height`.
pub fn held_table_row<S: Scalar>(
    p: &[Vec3<S>],
    o: &robot_model::CarriedObject,
    margin: f64,
    height: f64,
) -> S {
    -ArmKin::held_lowest(o, p, HELD_TABLE_SMOOTHING) + (height + margin)
}

impl SphereRows for ObstacleRows {
    fn len(&self, spheres: usize) -> usize {
        self.pairs
            .as_ref()
            .map_or(self.obstacles.len() * spheres, |p| p.len())
    }
    #[inline]
    fn row<S: Scalar>(&self, p: &[Vec3<S>], step: usize, i: usize) -> S {
        let (l, k) = match &self.pairs {
            Some(pairs) => pairs[i],
            None => (i / p.len(), i % p.len()),
        };
        if self.exempt[l][k] {
            S::cst(-1.0)
        } else {
            solid_row(
                &self.obstacles[l],
                self.relaxed,
                &p[k],
                self.kin.radii()[k],
                self.clearance + margin_at(&self.between, step, l * p.len() + k),
            )
        }
    }
}

impl SphereRows for OtherArmRows {
    fn len(&self, spheres: usize) -> usize {
        self.pairs
            .as_ref()
            .map_or(spheres * self.other.len(), |p| p.len())
    }
    #[inline]
    fn row<S: Scalar>(&self, p: &[Vec3<S>], step: usize, i: usize) -> S {
        let (k, j) = match &self.pairs {
            Some(pairs) => pairs[i],
            None => (i / self.other.len(), i % self.other.len()),
        };
        let (c, o) = (&p[k], &self.other[j]);
        let d = [c[0] - o[0], c[1] - o[1], c[2] - o[2]];
        let between = margin_at(&self.between, step, k * self.other.len() + j);
        -(dot(d, d)).sqrt() + (self.kin.radii()[k] + self.other_radii[j] + self.margin + between)
    }
}

/// The torso, table, obstacle and other-arm rows of one sample computed together, from one
/// evaluation of the arm's spheres (issue 6): the block of the `collisions` group, whose
/// members are the families `torso`, `table`, `obstacles` and `other_arm`, in that order (the
/// last two where the problem has them). The rows and their order are those of the four
/// families declared apart. A working set ([`nlp_core::Problem::restrict`]) computes only the
/// rows it carries ([`Block::eval_rows`]).
pub struct CollisionRows {
    /// The torso rows.
    pub torso: TorsoRows,
    /// The table rows.
    pub table: TableRows,
    /// The obstacle rows.
    pub obstacles: Option<ObstacleRows>,
    /// The other arm's rows.
    pub other: Option<OtherArmRows>,
}

impl CollisionRows {
    /// The row `i` of the block (all members' rows, in order).
    #[inline]
    fn row<S: Scalar>(&self, p: &[Vec3<S>], step: usize, mut i: usize) -> S {
        let ns = p.len();
        if i < ns {
            return self.torso.row(p, step, i);
        }
        i -= ns;
        if i < ns {
            return self.table.row(p, step, i);
        }
        i -= ns;
        if let Some(o) = &self.obstacles {
            let n = o.len(ns);
            if i < n {
                return o.row(p, step, i);
            }
            i -= n;
        }
        match &self.other {
            Some(o) => o.row(p, step, i),
            None => S::zero(),
        }
    }

    fn spheres<S: Scalar>(&self, index: &[usize], x: &[S]) -> Vec<Vec3<S>> {
        let kin = &self.torso.kin;
        kin.spheres(&kin.posture(step(index), x))
    }
}

impl Block for CollisionRows {
    fn eval<S: Scalar>(&self, index: &[usize], x: &[S], out: &mut [S]) {
        let p = self.spheres(index, x);
        let (ns, i) = (p.len(), step(index));
        let (torso, rest) = out.split_at_mut(ns);
        self.torso.write(&p, i, torso);
        let (table, mut rest) = rest.split_at_mut(ns);
        self.table.write(&p, i, table);
        if let Some(o) = &self.obstacles {
            let (rows, more) = rest.split_at_mut(o.len(ns));
            o.write(&p, i, rows);
            rest = more;
        }
        if let Some(o) = &self.other {
            o.write(&p, i, rest);
        }
    }

    fn eval_rows<S: Scalar>(&self, index: &[usize], x: &[S], wanted: &[usize], out: &mut [S]) {
        let p = self.spheres(index, x);
        for &i in wanted {
            out[i] = self.row(&p, step(index), i);
        }
    }
}

/// Eq. (14) with the contact (issue 11): sphere `k` keeps the clearance `eps_k(tau_i)` from
/// the object being grasped or released (its declared solid, exact distance), at every sample
/// that carries a row ([`crate::scenario::semantics::ContactSchedule::clearance`]).
pub struct TargetRows {
    /// The arm.
    pub kin: Arc<ArmKin>,
    /// The object being grasped or released.
    pub target: PreparedSolid,
    /// The clearance per sample `i` (indexed by the block's time step) and sphere `k` (mm).
    pub clearance: Vec<Vec<f64>>,
    /// The relaxation's rows instead of the exact distances.
    pub relaxed: bool,
}

impl TargetRows {
    #[inline]
    fn row<S: Scalar>(&self, p: &Vec3<S>, radius: f64, clearance: f64) -> S {
        solid_row(&self.target, self.relaxed, p, radius, clearance)
    }
}

/// The row of a sphere against a solid, as obstacle and target rows write it: the exact
/// distance scaled by [`OBSTACLE_ROW_SCALE`], or the relaxation's smooth row.
#[inline]
pub fn solid_row<S: Scalar>(
    solid: &PreparedSolid,
    relaxed: bool,
    p: &Vec3<S>,
    radius: f64,
    clearance: f64,
) -> S {
    if relaxed {
        solid.relaxed_row(p, radius, clearance)
    } else {
        solid.row(p, radius, clearance) * (1.0 / OBSTACLE_ROW_SCALE)
    }
}

impl Block for TargetRows {
    fn eval<S: Scalar>(&self, index: &[usize], x: &[S], out: &mut [S]) {
        let i = step(index);
        let q = self.kin.posture(i, x);
        let p = self.kin.spheres(&q);
        for (k, ((o, c), r)) in out.iter_mut().zip(&p).zip(self.kin.radii()).enumerate() {
            *o = self.row(c, r, self.clearance[i][k]);
        }
    }

    fn eval_rows<S: Scalar>(&self, index: &[usize], x: &[S], wanted: &[usize], out: &mut [S]) {
        let i = step(index);
        let p = self.kin.spheres(&self.kin.posture(i, x));
        let radii = self.kin.radii();
        for &k in wanted {
            out[k] = self.row(&p[k], radii[k], self.clearance[i][k]);
        }
    }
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
    /// z7's direction where the grip fixes it (a box's pinch): one more row as a square
    /// (`|z7 - a|^2 <= delta_or`), two as equalities (`z7 . (z_tar x a) = 0`, `z7 . a >= 0`).
    pub approach: Option<[f64; 3]>,
    /// Rows as squares or as equalities.
    pub mode: PoseMode,
}

impl PoseRows {
    /// Two unit vectors completing `z_tar` to an orthonormal basis.
    fn basis(&self) -> ([f64; 3], [f64; 3]) {
        robot_model::frame::complete_basis(self.z_tar)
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
                if let Some(a) = self.approach {
                    let h3 = sub(f7.z, cst3(a));
                    out[2] = dot(h3, h3);
                }
            }
            PoseMode::Equality => {
                let (u, v) = self.basis();
                out[0] = h1[0];
                out[1] = h1[1];
                out[2] = h1[2];
                out[3] = dot(f7.x, cst3(u));
                out[4] = dot(f7.x, cst3(v));
                out[5] = dot(f7.x, cst3(self.z_tar));
                if let Some(a) = self.approach {
                    let w = robot_model::frame::cross(self.z_tar, a);
                    out[6] = dot(f7.z, cst3(w));
                    out[7] = dot(f7.z, cst3(a));
                }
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

/// Obstacle and target rows are distances (mm) divided by this, so that their values and
/// gradients are of the order of the other rows' (issue 11).
pub const OBSTACLE_ROW_SCALE: f64 = 100.0;

/// Lift-off: a held object that stands on the table at the start of a bounce problem leaves it
/// upwards. At `t = 0` every joint is at rest (both profiles of eq. 3 have zero slope there),
/// so the height of the lowest point of a held cylinder that stands on the table is `z(t) = z(0) + z''(0) t^2 / 2 +
/// ...`, and the sphere dips into the table between the first two samples when `z''(0) < 0`,
/// which no row at the samples sees. With `t_b = 0.5` (`v = 1`) the bounce term
/// `sin^2(pi tau)` gives `theta''(0) = 2 pi^2 (theta_b - theta_0) / T_d^2` and the direct term
/// none, so `z''(0)` has the sign of `a . (theta_b - theta_0)`, `a` the gradient of the
/// lowest point's height (its table row's, smoothed) at `theta_0` (and so for every `t_b < 2^(-2/3)`, where the bounce term
/// leads at small `tau`). Row `k`: `-a_k . (theta_b - theta_0) / 100 mm <= 0`, linear in the
/// variables. A choice of this project (issue 16: a hand-over starting from a grasp on the
/// table dipped 0.0004 mm into it at `t = 5 ms`).
pub struct LiftOffRows {
    /// Per row: the gradient of the sphere's height with respect to the variables (mm/rad).
    pub gradients: Vec<Vec<f64>>,
    /// The variables at `theta_0`.
    pub x0: Vec<f64>,
}

impl Block for LiftOffRows {
    fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        for (o, a) in out.iter_mut().zip(&self.gradients) {
            let mut s = S::cst(0.0);
            for ((xi, x0), ai) in x.iter().zip(&self.x0).zip(a) {
                s += (*xi - *x0) * *ai;
            }
            *o = -s * (1.0 / OBSTACLE_ROW_SCALE);
        }
    }
}

/// The height (mm) of the lowest point of the cylinder an arm holds (its table row's,
/// [`held_table_row`]) at the 11-joint posture read as the bounce variables (7 or 9,
/// [`ArmKin::vars_of`]) with the rest of `theta0`: a [`autodiff::BlockFn`] whose Jacobian at
/// `theta_0` gives [`LiftOffRows::gradients`].
pub struct HeldLowestPoint<'a> {
    /// The arm, holding a cylinder (its covering of at least 2 spheres).
    pub kin: &'a ArmKin,
    /// The start posture (the joints that are not variables).
    pub theta0: [f64; robot_model::N_JOINTS],
}

impl autodiff::BlockFn for HeldLowestPoint<'_> {
    fn eval<S: Scalar>(&self, x: &[S], out: &mut [S]) {
        let q: [S; robot_model::N_JOINTS] = std::array::from_fn(|j| {
            if j < 7 {
                x[j]
            } else if x.len() == 9 {
                x[if j == 7 { 7 } else { 8 }]
            } else {
                S::cst(self.theta0[j])
            }
        });
        let p = self.kin.spheres(&q);
        out[0] = match self.kin.lowest_held() {
            Some(o) => ArmKin::held_lowest(o, &p, HELD_TABLE_SMOOTHING),
            None => S::cst(f64::INFINITY),
        };
    }
}
