//! The task's semantics: the rules a movement implies, written once for the planner's rows
//! and for `check` (issue 23): the contact schedule of a grasp or a release, which spheres
//! may touch, how closely two hands hold one object, when a held object stands on a support,
//! and how many spheres cover a held object.

use crate::scenario::settings::PlannerSettings;
use robot_model::Solid;

/// The clearance rows of eq. (14) between the moving arm and the object it grasps (rows
/// while the hand approaches and closes on it) or releases (while it opens and leaves), with
/// the contact written into the schedule (issue 11).
///
/// With `u = tau` for a grasp and `u = 1 - tau` for a release (so that the contact is at
/// `u = 1`), the settings' pieces give the approach clearance `eps_a(u)` up to their last end
/// `u_0`; sphere `k`, whose clearance from the object at the contact posture is `c_k` (the
/// final posture of a grasp, the start of a release), keeps at every sample
///
/// `eps_k(u) = eps_a(u) w(u) + min(c_k, 0) (1 - w(u))`,
///
/// with `w = 1` up to `u_0` and `w(u) = ((1 - u) / (1 - u_0))^3` after. The schedule is
/// continuous, equals the approach clearance until `u_0` and the contact at `u = 1`, and
/// approaches the contact to third order, faster than the movement itself, whose bounce term
/// leaves the contact posture quadratically (the joints' velocity vanishes at the ends): the
/// hand opens on the way and closes onto the surface at the end. A sphere away from the object at the contact (`c_k >= 0`) is
/// never inside it; a finger sphere in contact overlaps it by at most `-c_k`, and by less the
/// farther from the contact. Only finger spheres may be in contact: for the others
/// `min(c_k, 0)` is replaced by 0, so a palm inside the object makes the problem infeasible.
#[derive(Clone, Debug, PartialEq)]
pub struct TargetClearance {
    /// The object, as declared, where it is during the movement.
    pub shape: Solid,
    /// The clearance it keeps over time.
    pub schedule: ContactSchedule,
}

/// The schedule of [`TargetClearance`], apart from the object: what the planner's rows and
/// `check` apply.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactSchedule {
    /// The approach schedule `(u_from, u_to, clearance mm)`: contiguous pieces from `u = 0`.
    pub pieces: Vec<(f64, f64, f64)>,
    /// The contact is at the start (a release) rather than at the end (a grasp).
    pub release: bool,
}

/// The first sphere of the fingers in an arm's sphere list (spheres 7 to 15 of
/// aros-facts.md's list, 0-based 6 to 14): the spheres that may touch a grasped object.
pub const FIRST_FINGER_SPHERE: usize = 6;

impl TargetClearance {
    /// For a grasp: the settings' schedule from tau = 0, then the closing onto the object.
    pub fn grasp(shape: Solid, settings: &PlannerSettings) -> Self {
        Self {
            shape,
            schedule: ContactSchedule::new(&settings.target_clearance, false),
        }
    }

    /// For a release: the grasp schedule mirrored in time (the hand opens, then leaves).
    pub fn release(shape: Solid, settings: &PlannerSettings) -> Self {
        Self {
            shape,
            schedule: ContactSchedule::new(&settings.target_clearance, true),
        }
    }
}

impl ContactSchedule {
    /// From the settings' `(tau_end, clearance)` pieces (`target_clearance`).
    pub fn new(target_clearance: &[(f64, f64)], release: bool) -> Self {
        let mut from = 0.0;
        let pieces = target_clearance
            .iter()
            .map(|&(to, c)| {
                let p = (from, to, c);
                from = to;
                p
            })
            .collect();
        Self { pieces, release }
    }

    /// `u` of `tau`: the time towards the contact.
    fn u(&self, tau: f64) -> f64 {
        if self.release {
            1.0 - tau
        } else {
            tau
        }
    }

    /// The approach clearance and the ramp weight `(eps_a(u), w(u))` at `tau`.
    pub fn approach(&self, tau: f64) -> (f64, f64) {
        let u = self.u(tau);
        let Some(&(_, u0, last)) = self.pieces.last() else {
            // No schedule: nothing but the contact.
            return (0.0, 0.0);
        };
        if let Some(&(_, _, c)) = self
            .pieces
            .iter()
            .find(|(a, b, _)| u >= *a - 1e-12 && u <= *b + 1e-12)
        {
            return (c, 1.0);
        }
        let s = ((1.0 - u) / (1.0 - u0)).clamp(0.0, 1.0);
        (last, s * s * s)
    }

    /// The clearance `eps_k(tau)` (mm) of sphere `k` whose clearance at the contact posture is
    /// `contact` (mm).
    pub fn clearance(&self, tau: f64, k: usize, contact: f64) -> f64 {
        let (eps, w) = self.approach(tau);
        let touch = if (FIRST_FINGER_SPHERE..robot_model::N_SPHERES).contains(&k) {
            contact.min(0.0)
        } else {
            0.0
        };
        eps * w + touch * (1.0 - w)
    }

    /// The overlap with the object (mm, `>= 0`) that the schedule allows sphere `k` at `tau`:
    /// what `check` accepts.
    pub fn allowed_overlap(&self, tau: f64, k: usize, contact: f64) -> f64 {
        (-self.clearance(tau, k, contact)).max(0.0)
    }
}

/// The highest point of a solid (mm): exact for a box, an upper bound (its bounding box's) for
/// a cylinder or an ellipsoid that is not upright.
pub fn solid_top(s: &Solid) -> f64 {
    let r = s.rotation();
    let h = s.kind.half_extents();
    s.centre[2] + (0..3).map(|j| r[2][j].abs() * h[j]).sum::<f64>()
}

/// A held object whose lowest point is closer than this to the table (or a support's top) at
/// the start stands on it (mm).
pub const STANDING: f64 = 1e-3;

/// How far apart (mm) the object's centre may be as the two hands hold it: the grip's give, a
/// choice of this project (twice `check`'s 1 mm tolerance on a grasp point).
pub const HELD_TOGETHER: f64 = 2.0;

/// How far apart the object's axis may be as the two hands hold it: the chord of 2 degrees
/// (`check`'s tolerance on x7).
pub const HELD_TOGETHER_AXIS: f64 = 0.034_904_812_874_567; // 2 sin(1 deg)

/// Whether the held object `held` (in W) rests on `support`: its lowest point is at the
/// support's top, within [`STANDING`], and the two touch (issue 16: the base
/// on its stand).
pub fn rests_on(held: &robot_model::PreparedSolid, support: &robot_model::Solid) -> bool {
    let low = robot_model::convex::lowest_point(held)[2];
    let top = solid_top(support);
    (low - top).abs() <= STANDING
        && robot_model::convex::clearance(held, &support.prepared())
            .clearance
            .abs()
            <= STANDING
}

/// The most spheres of a held box's covering ([`robot_model::CarriedObject::box_covering`]): 16 cover the
/// toy vehicle's base (500 x 500 x 30 mm) at most 74.6 mm beyond a face, where 9 would be
/// 104 mm and 25 would be 57 mm; every sphere adds rows against the torso and each obstacle
/// at each sample. A choice of this project.
pub const BOX_SPHERES: usize = 16;

/// The pose a hand must reach to hold an object with a grip (issue 25, item 4): where the
/// grasp point `H + d_HO z7` is, the direction of the hand axis x7, `d_HO` at the grip's
/// closure, and the direction of z7 where the grip fixes it. The planner's target rows and
/// `check` both take it from here, from the object and the grip as the scenario declares them.
#[derive(Clone, Debug, PartialEq)]
pub struct GraspPose {
    /// Where the grasp point must be (mm).
    pub x_tar: [f64; 3],
    /// The direction of x7 (unit).
    pub z_tar: [f64; 3],
    /// `d_HO(theta_9)` at the grip's closure (mm).
    pub d_ho: f64,
    /// The flexion `theta_9` that closes the hand on the object (rad).
    pub theta9: f64,
    /// The direction of z7 (unit) for a box's pinch; `None` for a cylinder's side grasp,
    /// free about the axis.
    pub approach: Option<[f64; 3]>,
}

/// Why an object cannot be held with a grip.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GripFault {
    /// The grip is not for the object's shape.
    #[error("object `{object}` is neither a cylinder nor a box, or not the shape its grip is for: it cannot be grasped")]
    Shape {
        /// The object.
        object: String,
    },
    /// The hand cannot close on it.
    #[error("object `{object}`: {source}")]
    Hand {
        /// The object.
        object: String,
        /// The hand model's reason.
        source: robot_model::GripError,
    },
}

/// The pose that holds `obj` with `grip` when the object's centre is at `centre` (its
/// orientation as declared): for a cylinder's side grasp, the grasp point on the axis at the
/// grip's offset and x7 along (or against) the axis; for a box's pinch, the face's centre
/// moved `depth` inwards and `offset` along x7, x7 along the named box axis and z7 into the
/// face. `d_HO` is the hand's at the flexion that closes on the grip's aperture.
pub fn grasp_pose(
    hand: &robot_model::Hand,
    obj: &crate::scenario::SceneObject,
    centre: [f64; 3],
    grip: crate::scenario::Grip,
) -> Result<GraspPose, GripFault> {
    let shape = || GripFault::Shape {
        object: obj.name.clone(),
    };
    let aperture = grip.aperture(obj).ok_or_else(shape)?;
    let theta9 = hand
        .grip_theta_from_diameter(aperture)
        .map_err(|source| GripFault::Hand {
            object: obj.name.clone(),
            source,
        })?;
    let d_ho = hand.d_ho(theta9);
    let at = grip.target(obj, centre).ok_or_else(shape)?;
    Ok(GraspPose {
        x_tar: at.x_tar,
        z_tar: at.z_tar,
        d_ho,
        theta9,
        approach: at.approach,
    })
}

impl From<GripFault> for crate::error::PlanError {
    fn from(e: GripFault) -> Self {
        match e {
            GripFault::Shape { object } => crate::error::PlanError::NotGraspable { object },
            GripFault::Hand { source, .. } => crate::error::PlanError::Grip(source),
        }
    }
}
