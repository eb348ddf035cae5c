//! Spheres for an object carried in the hand (after HUMP's `model_spheres`, here a covering).

use crate::error::ObjectError;
use crate::frame::{Frame, Vec3};
use autodiff::Scalar;

/// An object held in the hand, modelled by spheres of one radius whose centres are fixed in
/// the hand frame 7 (the palm's frame): a set that **contains** the declared object (issue
/// 11), so that a row that keeps the spheres clear keeps the object clear. The object is a
/// cylinder or a box ([`HeldShape`]).
///
/// A cylinder of radius `r` and half-height `h` is covered by `n` spheres on its axis: sphere
/// `i` covers the slab of thickness `2h/n` about its centre (centres `2h/n` apart, the outer
/// ones `h/n` inside the caps), and the slab's rim is at `sqrt(r^2 + (h/n)^2)` from the centre,
/// the radius of every sphere. The largest distance from a point of the spheres to the
/// cylinder ([`CarriedObject::largest_excess`]) is `R - r` beside the side (in the plane of a
/// centre) or `R - h/n` beyond a cap (on the axis), whichever is larger; between them the
/// spheres stay within both. [`CarriedObject::covering`] chooses `n` for the smallest largest
/// excess: a column of diameter 90 and height 340 is 4 spheres of radius 61.9 (centres 85 mm
/// apart), at most 19.4 mm beyond its caps and 16.9 mm beyond its side.
///
/// A box of half extents `h` is covered by a grid of `n_x x n_y x n_z` spheres, one at the
/// centre of each cell (of half extents `h_a / n_a`), of the cells' half diagonal as radius
/// ([`CarriedObject::box_covering`]): at most `R - min_a h_a / n_a` beyond a face.
#[derive(Clone, Debug, PartialEq)]
pub struct CarriedObject {
    /// The object's centre in the hand frame 7 (mm): the grip offset. For a grasp on the
    /// object's centre this is `(0, 0, d_HO)`.
    pub centre: [f64; 3],
    /// The unit direction of the object's axis in frame 7 (a box's local z).
    pub axis: [f64; 3],
    /// Radius of every sphere (mm).
    pub radius: f64,
    /// Number of spheres (1 puts one at the centre).
    pub count: usize,
    /// What the object is.
    pub shape: HeldShape,
}

/// The declared shape of a held object, about [`CarriedObject::centre`] with its axis along
/// [`CarriedObject::axis`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HeldShape {
    /// A cylinder, its covering spheres on the axis.
    Cylinder {
        /// Its radius (mm).
        radius: f64,
        /// Half its height (mm).
        half_height: f64,
        /// Distance from the centre to the outermost sphere centres along the axis (mm).
        half_span: f64,
    },
    /// A box, its covering spheres on a grid.
    Box {
        /// Half extents along its local x, y, z (mm).
        half: [f64; 3],
        /// Its local x in frame 7 (unit, orthogonal to the axis, which is its local z).
        x_axis: [f64; 3],
        /// Spheres along x, y and z.
        grid: [usize; 3],
    },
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
    /// assert!(matches!(column.shape, robot_model::HeldShape::Cylinder { half_span, .. } if half_span == 127.5));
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
            radius: r.hypot(slab),
            count,
            shape: HeldShape::Cylinder {
                radius: r,
                half_height: h,
                half_span: h - slab,
            },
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

    /// A box of half extents `half` (mm) about `centre`, its local z along `axis` and its
    /// local x along `x_axis` (both in frame 7, normalised; `x_axis` is made orthogonal to
    /// `axis`), covered by `grid` spheres along x, y and z (each at least 1).
    pub fn boxed(
        half: [f64; 3],
        grid: [usize; 3],
        centre: [f64; 3],
        axis: [f64; 3],
        x_axis: [f64; 3],
    ) -> Result<Self, ObjectError> {
        for (field, value) in [
            ("half[0]", half[0]),
            ("half[1]", half[1]),
            ("half[2]", half[2]),
        ] {
            if !(value > 0.0 && value.is_finite()) {
                return Err(ObjectError::NotPositive { field, value });
            }
        }
        if grid.contains(&0) {
            return Err(ObjectError::NoSpheres);
        }
        let norm = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let length = norm(axis);
        if !(length > 0.0 && length.is_finite()) {
            return Err(ObjectError::BadAxis { length });
        }
        let z = axis.map(|v| v / length);
        let along = x_axis[0] * z[0] + x_axis[1] * z[1] + x_axis[2] * z[2];
        let x: [f64; 3] = std::array::from_fn(|k| x_axis[k] - along * z[k]);
        let lx = norm(x);
        if !(lx > 1e-9 && lx.is_finite()) {
            return Err(ObjectError::BadAxis { length: lx });
        }
        let cell: [f64; 3] = std::array::from_fn(|a| half[a] / grid[a] as f64);
        Ok(Self {
            centre,
            axis: z,
            radius: (cell[0] * cell[0] + cell[1] * cell[1] + cell[2] * cell[2]).sqrt(),
            count: grid.iter().product(),
            shape: HeldShape::Box {
                half,
                x_axis: x.map(|v| v / lx),
                grid,
            },
        })
    }

    /// The covering of [`CarriedObject::boxed`] with at most `max_count` spheres whose
    /// [`CarriedObject::largest_excess`] is smallest (the fewest spheres among equals), with at
    /// least 2 spheres along the two longest axes (so that the box's pose can be read back
    /// from the spheres' centres: [`CarriedObject::lowest`]). `max_count` is at least 4.
    ///
    /// ```
    /// use robot_model::CarriedObject;
    /// // The toy vehicle's base, 500 x 500 x 30 mm, in at most 16 spheres.
    /// let base = CarriedObject::box_covering([250.0, 250.0, 15.0], 16, [0.0, 0.0, 100.0],
    ///     [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]).unwrap();
    /// assert_eq!(base.count, 16);
    /// assert!((base.radius - 89.65).abs() < 0.01, "{}", base.radius);
    /// ```
    pub fn box_covering(
        half: [f64; 3],
        max_count: usize,
        centre: [f64; 3],
        axis: [f64; 3],
        x_axis: [f64; 3],
    ) -> Result<Self, ObjectError> {
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| half[b].total_cmp(&half[a]));
        let max_count = max_count.max(4);
        let mut best: Option<Self> = None;
        for nx in 1..=max_count {
            for ny in 1..=max_count / nx {
                for nz in 1..=max_count / (nx * ny) {
                    let grid = [nx, ny, nz];
                    if grid[order[0]] < 2 || grid[order[1]] < 2 {
                        continue;
                    }
                    let c = Self::boxed(half, grid, centre, axis, x_axis)?;
                    let better = best.as_ref().is_none_or(|b| {
                        c.largest_excess() < b.largest_excess() - 1e-12
                            || (c.largest_excess() < b.largest_excess() + 1e-12
                                && c.count < b.count)
                    });
                    if better {
                        best = Some(c);
                    }
                }
            }
        }
        best.ok_or(ObjectError::NoSpheres)
    }

    /// The largest distance from a point of the spheres to the declared object (mm): how
    /// much larger the planner's model is than the object.
    pub fn largest_excess(&self) -> f64 {
        match self.shape {
            HeldShape::Cylinder {
                radius,
                half_height,
                ..
            } => {
                let slab = half_height / self.count as f64;
                (self.radius - radius).max(self.radius - slab)
            }
            HeldShape::Box { half, grid, .. } => {
                let least = (0..3)
                    .map(|a| half[a] / grid[a] as f64)
                    .fold(f64::INFINITY, f64::min);
                self.radius - least
            }
        }
    }

    /// The box's three axes in frame 7 (x, y, z; a cylinder's x and y any two completing
    /// its axis).
    pub fn local_axes(&self) -> [[f64; 3]; 3] {
        let z = self.axis;
        let x = match self.shape {
            HeldShape::Box { x_axis, .. } => x_axis,
            HeldShape::Cylinder { .. } => crate::frame::complete_basis(z).0,
        };
        [x, crate::frame::cross(z, x), z]
    }

    /// The declared object in frame 7.
    pub fn local_solid(&self) -> crate::PreparedSolid {
        let [x, y, z] = self.local_axes();
        crate::PreparedSolid {
            kind: match self.shape {
                HeldShape::Cylinder {
                    radius,
                    half_height,
                    ..
                } => crate::SolidKind::Cylinder {
                    radius,
                    half_height,
                },
                HeldShape::Box { half, .. } => crate::SolidKind::Box { half },
            },
            centre: self.centre,
            rotation: std::array::from_fn(|i| [x[i], y[i], z[i]]),
        }
    }

    /// The declared object in W, given the hand frame 7: what the object is, which the
    /// spheres contain.
    pub fn solid(&self, palm: &Frame<f64>) -> crate::PreparedSolid {
        let local = self.local_solid();
        let rot = |v: [f64; 3]| -> [f64; 3] {
            std::array::from_fn(|i| palm.x[i] * v[0] + palm.y[i] * v[1] + palm.z[i] * v[2])
        };
        let cols: [[f64; 3]; 3] =
            std::array::from_fn(|j| rot(std::array::from_fn(|i| local.rotation[i][j])));
        crate::PreparedSolid {
            kind: local.kind,
            centre: palm.apply_f64(self.centre),
            rotation: std::array::from_fn(|i| [cols[0][i], cols[1][i], cols[2][i]]),
        }
    }

    /// The sphere centres in the hand frame 7 (mm).
    pub fn local_centres(&self) -> Vec<[f64; 3]> {
        match self.shape {
            HeldShape::Cylinder { half_span, .. } => (0..self.count)
                .map(|i| {
                    let s = if self.count == 1 {
                        0.0
                    } else {
                        half_span * (2.0 * i as f64 / (self.count - 1) as f64 - 1.0)
                    };
                    std::array::from_fn(|j| self.centre[j] + s * self.axis[j])
                })
                .collect(),
            HeldShape::Box { half, grid, .. } => {
                let axes = self.local_axes();
                let mut v = Vec::with_capacity(self.count);
                for i in 0..grid[0] {
                    for j in 0..grid[1] {
                        for k in 0..grid[2] {
                            let f: [f64; 3] = std::array::from_fn(|a| {
                                let n = [i, j, k][a];
                                half[a] * ((2 * n + 1) as f64 / grid[a] as f64 - 1.0)
                            });
                            v.push(std::array::from_fn(|c| {
                                self.centre[c]
                                    + f[0] * axes[0][c]
                                    + f[1] * axes[1][c]
                                    + f[2] * axes[2][c]
                            }));
                        }
                    }
                }
                v
            }
        }
    }

    /// Whether [`CarriedObject::lowest`] can read the object's lowest point from its spheres'
    /// centres (a cylinder of at least 2 spheres; every box covering).
    pub fn has_lowest(&self) -> bool {
        match self.shape {
            HeldShape::Cylinder { .. } => self.count >= 2,
            HeldShape::Box { grid, .. } => grid.iter().filter(|&&n| n >= 2).count() >= 2,
        }
    }

    /// How much higher (mm) [`CarriedObject::lowest`] may put the lowest point than it is, per
    /// unit of smoothing `e`: `h + r` for a cylinder, the sum of the half extents for a box.
    pub fn lowest_slack(&self) -> f64 {
        match self.shape {
            HeldShape::Cylinder {
                radius,
                half_height,
                ..
            } => radius + half_height,
            HeldShape::Box { half, .. } => half[0] + half[1] + half[2],
        }
    }

    /// The height (mm) of the object's lowest point, read from its covering spheres' centres
    /// `p` in W (this object's, in the order of [`CarriedObject::local_centres`]), smoothed
    /// by `e` >= 0 (each `|a_z|` is taken as `sqrt(a_z^2 + e^2)`, so the point is at most
    /// `e` [`CarriedObject::lowest_slack`] lower than it is; 0: exact). A cylinder's lowest
    /// point is `h |a_z| + r sqrt(1 - a_z^2)` below its centre (the axis `a` from the outer
    /// centres); a box's lowest corner is `sum_a h_a |e_a,z|` below its centre (its axes `e_a`
    /// from the grid's outer centres, the third as the cross product). Needs
    /// [`CarriedObject::has_lowest`].
    pub fn lowest<S: Scalar>(&self, p: &[Vec3<S>], e: f64) -> S {
        let e2 = e * e;
        let abs = |v: S| (v * v + e2).sqrt();
        match self.shape {
            HeldShape::Cylinder {
                radius,
                half_height,
                half_span,
            } => {
                let (za, zb) = (p[0][2], p[self.count - 1][2]);
                let az = (zb - za) * (0.5 / half_span);
                let centre = (za + zb) * 0.5;
                let across = -(az * az) + (1.0 + e2);
                // Rounding may put |a_z| a hair above 1 when unsmoothed.
                let across = if across.value() > 0.0 {
                    across.sqrt()
                } else {
                    S::cst(0.0)
                };
                centre - abs(az) * half_height - across * radius
            }
            HeldShape::Box { half, grid, .. } => {
                // Index of the centre (i, j, k) and the span between the outer centres.
                let at = |i: usize, j: usize, k: usize| (i * grid[1] + j) * grid[2] + k;
                let last = [grid[0] - 1, grid[1] - 1, grid[2] - 1];
                let ends = [at(last[0], 0, 0), at(0, last[1], 0), at(0, 0, last[2])];
                let first = p[0];
                let dir: [Option<Vec3<S>>; 3] = std::array::from_fn(|a| {
                    (grid[a] >= 2).then(|| {
                        let span = 2.0 * half[a] * (grid[a] - 1) as f64 / grid[a] as f64;
                        let q = p[ends[a]];
                        std::array::from_fn(|c| (q[c] - first[c]) * (1.0 / span))
                    })
                });
                let cross = |u: Vec3<S>, v: Vec3<S>| -> Vec3<S> {
                    [
                        u[1] * v[2] - u[2] * v[1],
                        u[2] * v[0] - u[0] * v[2],
                        u[0] * v[1] - u[1] * v[0],
                    ]
                };
                // z components of the three axes (right-handed: e_z = e_x x e_y, ...).
                let az: [S; 3] = std::array::from_fn(|a| match dir[a] {
                    Some(d) => d[2],
                    None => {
                        let (b, c) = ((a + 1) % 3, (a + 2) % 3);
                        match (dir[b], dir[c]) {
                            (Some(u), Some(v)) => cross(u, v)[2],
                            _ => S::cst(0.0),
                        }
                    }
                });
                let centre = (p[0][2] + p[self.count - 1][2]) * 0.5;
                centre - abs(az[0]) * half[0] - abs(az[1]) * half[1] - abs(az[2]) * half[2]
            }
        }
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
