//! Bodies at rest, measured exactly: the named spheres of an arm at a posture with what it
//! holds, and the deepest penetration of such spheres into the torso, the table, declared
//! solids or other spheres. What the scenario's start, the planner's world between movements
//! and `check` all measure (issue 23: one place, no stage depending on another for it).

use crate::distance::point_ellipsoid;
use crate::{PreparedSolid, Torso, N_JOINTS, SPHERE_NAMES};

/// A clearance below `-PENETRATION_TOLERANCE` (mm) is a collision.
pub const PENETRATION_TOLERANCE: f64 = 1e-6;

/// Signed clearance of a sphere from the torso's elliptic cylinder (mm): the exact distance in
/// the xy-plane from the centre to the ellipse (the root-find of
/// [`crate::distance::point_ellipsoid`] on the cross-section), minus the radius.
pub fn torso_clearance(torso: &Torso, p: [f64; 3], radius: f64) -> f64 {
    let [sx, sy] = torso.semi_axes;
    // A third axis far longer than the others with a zero third coordinate: the root-find then
    // works on the ellipse of the cross-section only.
    let y = [p[0] - torso.centre[0], p[1] - torso.centre[1], 0.0];
    point_ellipsoid([sx, sy, 1e12], y).signed_distance - radius
}

/// A sphere of a body at rest (an arm's or a held object's): its name, centre and radius (mm).
#[derive(Clone, Debug, PartialEq)]
pub struct NamedSphere {
    /// e.g. `right.f1_tip` or `magenta_column#3`.
    pub name: String,
    /// Centre in W (mm).
    pub centre: [f64; 3],
    /// Radius (mm).
    pub radius: f64,
}

/// A penetration found by [`deepest_penetration`].
#[derive(Clone, Debug, PartialEq)]
pub struct Penetration {
    /// The sphere.
    pub sphere: String,
    /// `the torso`, `the table top`, ``object `x` `` or ``sphere `left.wrist` ``.
    pub obstacle: String,
    /// Depth (mm), positive.
    pub depth: f64,
}

/// The spheres of `arm` at `q` (named `side.sphere`), then those of the objects it holds
/// (`object#k`, frame 7 applied to their local centres).
pub fn rest_spheres(
    model: &crate::ArmModel,
    q: &[f64; N_JOINTS],
    held: &[(String, Vec<[f64; 3]>, f64)],
) -> Vec<NamedSphere> {
    let side = model.arm.key();
    let pose = model.forward(q);
    let mut out: Vec<NamedSphere> = (0..crate::N_SPHERES)
        .map(|k| NamedSphere {
            name: format!("{side}.{}", SPHERE_NAMES[k]),
            centre: pose.spheres[k],
            radius: pose.radii[k],
        })
        .collect();
    for (name, local, radius) in held {
        for (i, p) in local.iter().enumerate() {
            out.push(NamedSphere {
                name: format!("{name}#{}", i + 1),
                centre: pose.frames[7].apply_f64(*p),
                radius: *radius,
            });
        }
    }
    out
}

/// The deepest penetration beyond [`PENETRATION_TOLERANCE`] of `spheres` into the torso, the
/// table top at `table` (but a held object's, named `object#k`), the `objects` (exact clearance from the declared solid) and the `others`
/// (sphere against sphere); `None` when they are free of collision.
pub fn deepest_penetration(
    torso: &Torso,
    table: f64,
    spheres: &[NamedSphere],
    objects: &[(String, crate::Solid)],
    others: &[NamedSphere],
) -> Option<Penetration> {
    let mut worst: Option<Penetration> = None;
    let mut see = |sphere: &str, obstacle: String, c: f64| {
        if c < -PENETRATION_TOLERANCE && worst.as_ref().is_none_or(|w| -c > w.depth) {
            worst = Some(Penetration {
                sphere: sphere.to_string(),
                obstacle,
                depth: -c,
            });
        }
    };
    for s in spheres {
        let (p, r) = (s.centre, s.radius);
        see(&s.name, "the torso".into(), torso_clearance(torso, p, r));
        // A held object's spheres (`object#k`) contain its cylinder, whose lowest point is
        // measured against the table by the caller (`cylinder_above_plane`).
        if !s.name.contains('#') {
            see(&s.name, "the table top".into(), p[2] - r - table);
        }
        for (name, e) in objects {
            see(&s.name, format!("object `{name}`"), e.exact_clearance(p, r));
        }
        for o in others {
            let d = (0..3)
                .map(|i| (p[i] - o.centre[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            see(&s.name, format!("sphere `{}`", o.name), d - r - o.radius);
        }
    }
    worst
}

/// The height (mm) of a held object's lowest point above the plane `z = height`: negative
/// below (its depth).
pub fn held_above_plane(solid: &PreparedSolid, height: f64) -> f64 {
    crate::convex::lowest_point(solid)[2] - height
}
