//! Spheres for an object carried in the hand (after HUMP's `model_spheres`, here a covering).

use crate::error::ObjectError;
use crate::frame::{Frame, Vec3};
use autodiff::Scalar;

/// An object held in the hand, modelled by spheres of one radius whose centres lie evenly on a
/// segment fixed in the hand frame 7 (the palm's frame): a set that **contains** the declared
/// cylinder (issue 11), so that a row that keeps the spheres clear keeps the cylinder clear.
///
/// `n` spheres cover a cylinder of radius `r` and half-height `h`: sphere `i` covers the slab
/// of thickness `2h/n` about its centre (centres `2h/n` apart, the outer ones `h/n` inside the
/// caps), and the slab's rim is at `sqrt(r^2 + (h/n)^2)` from the centre, the radius of every
/// sphere. The largest distance from a point of the spheres to the cylinder
/// ([`CarriedObject::largest_excess`]) is `R - r` beside the side (in the plane of a centre)
/// or `R - h/n` beyond a cap (on the axis), whichever is larger; between them the spheres stay
/// within both. [`CarriedObject::covering`] chooses `n` for the smallest largest excess: a
/// column of diameter 90 and height 340 is 4 spheres of radius 61.9 (centres 85 mm apart), at
/// most 19.4 mm beyond its caps and 16.9 mm beyond its side.
#[derive(Clone, Debug, PartialEq)]
pub struct CarriedObject {
    /// The object's centre in the hand frame 7 (mm): the grip offset. For a grasp on the
    /// object's centre this is `(0, 0, d_HO)`.
    pub centre: [f64; 3],
    /// The unit direction of the object's axis in frame 7.
    pub axis: [f64; 3],
    /// Distance from the centre to the outermost sphere centres along the axis (mm).
    pub half_span: f64,
    /// Radius of every sphere (mm).
    pub radius: f64,
    /// Number of spheres (1 puts one at the centre).
    pub count: usize,
    /// The declared cylinder's radius (mm).
    pub cylinder_radius: f64,
    /// Half the declared cylinder's height (mm): the object itself is the cylinder of
    /// `cylinder_radius` and this half-height about `centre` along `axis`
    /// ([`CarriedObject::solid`]).
    pub half_height: f64,
}

impl CarriedObject {
    /// A cylinder of `diameter` and `height` (mm), covered by `count` spheres of radius
    /// `sqrt(r^2 + (h/count)^2)` on its axis, `2h/count` apart (`r`, `h` the radius and the
    /// half-height). `centre` and `axis` are in frame 7; `axis` is normalised.
    ///
    /// ```
    /// use robot_model::CarriedObject;
    /// // A column grasped from the side with x7 along its axis, its centre 60 mm from the palm
    /// // centre along x7 and d_HO along z7.
    /// let column = CarriedObject::cylinder(90.0, 340.0, 4, [60.0, 0.0, 120.0], [1.0, 0.0, 0.0])
    ///     .unwrap();
    /// assert_eq!(column.half_span, 127.5);
    /// assert!((column.radius - 61.897).abs() < 1e-3);
    /// assert!((column.largest_excess() - 19.397).abs() < 1e-3);
    /// ```
    pub fn cylinder(
        diameter: f64,
        height: f64,
        count: usize,
        centre: [f64; 3],
        axis: [f64; 3],
    ) -> Result<Self, ObjectError> {
        for (field, value) in [("diameter", diameter), ("height", height)] {
            if !(value > 0.0 && value.is_finite()) {
                return Err(ObjectError::NotPositive { field, value });
            }
        }
        if count == 0 {
            return Err(ObjectError::NoSpheres);
        }
        let length = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
        if !(length > 0.0 && length.is_finite()) {
            return Err(ObjectError::BadAxis { length });
        }
        let (r, h) = (0.5 * diameter, 0.5 * height);
        let slab = h / count as f64;
        Ok(Self {
            centre,
            axis: [axis[0] / length, axis[1] / length, axis[2] / length],
            half_span: h - slab,
            radius: r.hypot(slab),
            count,
            cylinder_radius: r,
            half_height: h,
        })
    }

    /// The covering of [`CarriedObject::cylinder`] with the count in `1..=max_count` whose
    /// [`CarriedObject::largest_excess`] is smallest (the fewest spheres among equals).
    pub fn covering(
        diameter: f64,
        height: f64,
        max_count: usize,
        centre: [f64; 3],
        axis: [f64; 3],
    ) -> Result<Self, ObjectError> {
        let mut best = Self::cylinder(diameter, height, 1, centre, axis)?;
        for n in 2..=max_count {
            let c = Self::cylinder(diameter, height, n, centre, axis)?;
            if c.largest_excess() < best.largest_excess() - 1e-12 {
                best = c;
            }
        }
        Ok(best)
    }

    /// The largest distance from a point of the spheres to the declared cylinder (mm): how
    /// much larger the planner's model is than the object.
    pub fn largest_excess(&self) -> f64 {
        let slab = self.half_height / self.count as f64;
        (self.radius - self.cylinder_radius).max(self.radius - slab)
    }

    /// The declared cylinder in W, given the hand frame 7: what the object is, which the
    /// spheres contain.
    pub fn solid(&self, palm: &Frame<f64>) -> crate::PreparedSolid {
        held_cylinder(
            palm,
            self.centre,
            self.axis,
            self.cylinder_radius,
            self.half_height,
        )
    }

    /// The sphere centres in the hand frame 7 (mm).
    pub fn local_centres(&self) -> Vec<[f64; 3]> {
        (0..self.count)
            .map(|i| {
                let s = if self.count == 1 {
                    0.0
                } else {
                    self.half_span * (2.0 * i as f64 / (self.count - 1) as f64 - 1.0)
                };
                std::array::from_fn(|j| self.centre[j] + s * self.axis[j])
            })
            .collect()
    }

    /// The sphere centres in W, given the hand frame 7 (`pose.frames[7]` of
    /// [`crate::ArmPose`]).
    pub fn sphere_centres<S: Scalar>(&self, palm: &Frame<S>) -> Vec<Vec3<S>> {
        self.local_centres()
            .into_iter()
            .map(|q| palm.apply_f64(q))
            .collect()
    }
}

/// The cylinder of `radius` and `half_height` about `centre` along `axis` (both in the hand
/// frame 7), placed in W by `palm` (frame 7).
pub fn held_cylinder(
    palm: &Frame<f64>,
    centre: [f64; 3],
    axis: [f64; 3],
    radius: f64,
    half_height: f64,
) -> crate::PreparedSolid {
    let c = palm.apply_f64(centre);
    let rot = |v: [f64; 3]| -> [f64; 3] {
        std::array::from_fn(|i| palm.x[i] * v[0] + palm.y[i] * v[1] + palm.z[i] * v[2])
    };
    let z = rot(axis);
    // Any two unit vectors completing the axis: a cylinder is symmetric about it.
    let (x, y) = crate::frame::complete_basis(z);
    crate::PreparedSolid {
        kind: crate::SolidKind::Cylinder {
            radius,
            half_height,
        },
        centre: c,
        rotation: std::array::from_fn(|i| [x[i], y[i], z[i]]),
    }
}
