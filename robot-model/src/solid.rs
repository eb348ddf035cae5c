//! The scene's objects as the shapes they are declared as (cylinder, box, ellipsoid), with the
//! exact signed distance from a point to each, generic over the scalar (issue 11).
//!
//! A planner row written with [`PreparedSolid::row`] is `radius + clearance - sd(p)`, where `sd`
//! is the exact Euclidean signed distance from the sphere's centre `p` to the declared solid:
//! wherever the row holds (`<= 0`) the sphere is at least `clearance` from the solid itself. The
//! feasible set is exactly the complement of the solid grown by `radius + clearance` (a rounded
//! cylinder or box, an offset ellipsoid); there is no gap between the representation and the
//! shape to document, and checking ([`PreparedSolid::signed_distance`]) uses the same function.
//!
//! Smoothness. Outside a convex solid the distance is continuously differentiable; its second
//! derivatives jump across the borders between the regions closest to a face, an edge (a
//! cylinder's rim, a box's edge) and a corner. Inside, the distance of a box or a cylinder is the
//! largest of the distances to its faces (a kink where two are equal); an ellipsoid's is smooth
//! except on its medial axis, where a surrogate with the right sign takes over
//! ([`ellipsoid_signed_distance`]). The planner only needs the inside values to push a start
//! out of an object.
//!
//! Branches are taken on the real part of the scalar ([`Scalar::value`]), so a dual number gets
//! the derivatives of the branch its value lies in, which are the one-sided derivatives of a
//! continuously differentiable function: exact.

use crate::distance::point_ellipsoid;
use crate::frame::Vec3;
use crate::geometry::euler_rotation;
use autodiff::Scalar;

/// What a solid is, with its dimensions (mm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SolidKind {
    /// A right circular cylinder along the solid's local z, of `radius` and half-height
    /// `half_height`.
    Cylinder {
        /// Radius (mm).
        radius: f64,
        /// Half the height (mm).
        half_height: f64,
    },
    /// A box with half-sizes along the solid's local axes.
    Box {
        /// Half-sizes (mm).
        half: [f64; 3],
    },
    /// An ellipsoid with semi-axes along the solid's local axes.
    Ellipsoid {
        /// Semi-axes (mm).
        semi_axes: [f64; 3],
    },
}

impl SolidKind {
    /// The shape's name as the scenario and the plan file write it.
    pub fn name(&self) -> &'static str {
        match self {
            SolidKind::Cylinder { .. } => "cylinder",
            SolidKind::Box { .. } => "box",
            SolidKind::Ellipsoid { .. } => "ellipsoid",
        }
    }

    /// Half-extents along the local axes: the half-sizes of the smallest box that holds it.
    pub fn half_extents(&self) -> [f64; 3] {
        match *self {
            SolidKind::Cylinder {
                radius,
                half_height,
            } => [radius, radius, half_height],
            SolidKind::Box { half } => half,
            SolidKind::Ellipsoid { semi_axes } => semi_axes,
        }
    }

    /// The kind named `name` with the half-extents `half` (mm), as [`SolidKind::name`] and
    /// [`SolidKind::half_extents`] give them; `None` for an unknown name, or for a cylinder
    /// whose first two half-extents differ (it must be circular).
    pub fn from_name(name: &str, half: [f64; 3]) -> Option<Self> {
        match name {
            "cylinder" if half[0] == half[1] => Some(SolidKind::Cylinder {
                radius: half[0],
                half_height: half[2],
            }),
            "box" => Some(SolidKind::Box { half }),
            "ellipsoid" => Some(SolidKind::Ellipsoid { semi_axes: half }),
            _ => None,
        }
    }

    /// The radius of the smallest sphere about the centre that holds the solid (mm): a bound
    /// for screening pairs that cannot come close.
    pub fn bounding_radius(&self) -> f64 {
        match *self {
            SolidKind::Ellipsoid { semi_axes } => semi_axes.iter().fold(0.0, |a, &b| a.max(b)),
            other => {
                let h = other.half_extents();
                (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt()
            }
        }
    }
}

/// An object of the scene: a solid placed in W.
#[derive(Clone, Debug, PartialEq)]
pub struct Solid {
    /// What it is.
    pub kind: SolidKind,
    /// Its centre in W (mm).
    pub centre: [f64; 3],
    /// The Euler angles `(phi, psi, gamma)` of its axes (rad), as [`euler_rotation`].
    pub euler: [f64; 3],
}

impl Solid {
    /// An upright cylinder (axis along z).
    pub fn cylinder(centre: [f64; 3], radius: f64, half_height: f64) -> Self {
        Self {
            kind: SolidKind::Cylinder {
                radius,
                half_height,
            },
            centre,
            euler: [0.0; 3],
        }
    }

    /// An axis-aligned box.
    pub fn cuboid(centre: [f64; 3], half: [f64; 3]) -> Self {
        Self {
            kind: SolidKind::Box { half },
            centre,
            euler: [0.0; 3],
        }
    }

    /// An axis-aligned ellipsoid.
    pub fn ellipsoid(centre: [f64; 3], semi_axes: [f64; 3]) -> Self {
        Self {
            kind: SolidKind::Ellipsoid { semi_axes },
            centre,
            euler: [0.0; 3],
        }
    }

    /// The ellipsoid inscribed in it (the same half-extents and pose): a smooth inner model.
    /// The planner solves with these first, a relaxation whose rows are smooth everywhere, and
    /// then with the declared solids from that answer (issue 11).
    pub fn inscribed_ellipsoid(&self) -> Solid {
        Solid {
            kind: SolidKind::Ellipsoid {
                semi_axes: self.kind.half_extents(),
            },
            ..self.clone()
        }
    }

    /// The rotation of its axes in W (rows).
    pub fn rotation(&self) -> [[f64; 3]; 3] {
        let [phi, psi, gamma] = self.euler;
        euler_rotation(phi, psi, gamma)
    }

    /// Its local z axis in W (a cylinder's axis).
    pub fn axis(&self) -> [f64; 3] {
        let r = self.rotation();
        [r[0][2], r[1][2], r[2][2]]
    }

    /// A copy with the rotation computed once, for evaluating many rows.
    pub fn prepared(&self) -> PreparedSolid {
        PreparedSolid {
            kind: self.kind,
            centre: self.centre,
            rotation: self.rotation(),
        }
    }

    /// The exact signed distance from `p` to the solid (mm): negative inside.
    pub fn signed_distance(&self, p: [f64; 3]) -> f64 {
        self.prepared().signed_distance(p)
    }

    /// The signed clearance of a sphere of centre `p` and `radius` (mm): `sd(p) - radius`.
    pub fn exact_clearance(&self, p: [f64; 3], radius: f64) -> f64 {
        self.prepared().exact_clearance(p, radius)
    }
}

/// A [`Solid`] with its rotation computed.
#[derive(Clone, Debug, PartialEq)]
pub struct PreparedSolid {
    /// What it is.
    pub kind: SolidKind,
    /// Centre in W (mm).
    pub centre: [f64; 3],
    /// Rotation (rows) of its axes in W.
    pub rotation: [[f64; 3]; 3],
}

impl PreparedSolid {
    /// `p - C` in the solid's axes: `R^T (p - C)`.
    #[inline]
    pub fn local<S: Scalar>(&self, p: &Vec3<S>) -> Vec3<S> {
        crate::frame::to_local(&self.centre, &self.rotation, p)
    }

    /// The exact signed distance from `p` (W, mm) to the solid, generic over the scalar:
    /// positive outside, negative inside.
    ///
    /// ```
    /// use robot_model::Solid;
    /// let column = Solid::cylinder([0.0; 3], 45.0, 170.0).prepared();
    /// // Beyond the rim: the distance to the rim's circle, not to an inscribed ellipsoid.
    /// let d = column.sd(&[55.0f64, 0.0, 180.0]);
    /// assert!((d - (10.0f64 * 10.0 + 10.0 * 10.0).sqrt()).abs() < 1e-12);
    /// ```
    #[inline]
    pub fn sd<S: Scalar>(&self, p: &Vec3<S>) -> S {
        let q = self.local(p);
        match self.kind {
            SolidKind::Cylinder {
                radius,
                half_height,
            } => cylinder_signed_distance(radius, half_height, &q),
            SolidKind::Box { half } => box_signed_distance(half, &q),
            SolidKind::Ellipsoid { semi_axes } => ellipsoid_signed_distance(&semi_axes, &q),
        }
    }

    /// The same in `f64`, exact everywhere: for an ellipsoid also on its medial axis, where
    /// [`PreparedSolid::sd`] falls back to a surrogate ([`point_ellipsoid`]).
    pub fn signed_distance(&self, p: [f64; 3]) -> f64 {
        match self.kind {
            SolidKind::Ellipsoid { semi_axes } => {
                point_ellipsoid(semi_axes, self.local(&p)).signed_distance
            }
            _ => self.sd(&p),
        }
    }

    /// The collision row of a sphere of centre `p` and `radius` with `clearance` (mm):
    /// `radius + clearance - sd(p)`, `<= 0` exactly when the sphere is at least `clearance`
    /// from the solid.
    #[inline]
    pub fn row<S: Scalar>(&self, p: &Vec3<S>, radius: f64, clearance: f64) -> S {
        -self.sd(p) + (radius + clearance)
    }

    /// The former model's row, a smooth relaxation of [`PreparedSolid::row`]: the ellipsoid
    /// inscribed in the solid (its half-extents as semi-axes) inflated by `radius + clearance`
    /// along each axis, `1 - sum (q_i / (h_i + radius + clearance))^2` (dimensionless, `<= 0`
    /// outside). Its feasible set contains the exact row's (the inflated ellipsoid lies inside
    /// the solid grown by `radius + clearance`); the planner solves with it first to find its
    /// way without the kinks of the exact distances, then with [`PreparedSolid::row`] from that
    /// answer.
    #[inline]
    pub fn relaxed_row<S: Scalar>(&self, p: &Vec3<S>, radius: f64, clearance: f64) -> S {
        let q = self.local(p);
        let h = self.kind.half_extents();
        let mut out = S::one();
        for i in 0..3 {
            let u = q[i] * (1.0 / (h[i] + radius + clearance));
            out -= u * u;
        }
        out
    }

    /// The signed clearance of a sphere (`sd(p) - radius`, mm), in `f64`.
    pub fn exact_clearance(&self, p: [f64; 3], radius: f64) -> f64 {
        self.signed_distance(p) - radius
    }

    /// The point of the solid's surface nearest to `p` (W, mm), for drawing.
    pub fn closest_point(&self, p: [f64; 3]) -> [f64; 3] {
        let q = self.local(&p);
        let local = match self.kind {
            SolidKind::Ellipsoid { semi_axes } => point_ellipsoid(semi_axes, q).point,
            SolidKind::Box { half } => {
                let d: [f64; 3] = std::array::from_fn(|i| q[i].abs() - half[i]);
                let mut x: [f64; 3] = std::array::from_fn(|i| q[i].clamp(-half[i], half[i]));
                if d.iter().all(|&v| v <= 0.0) {
                    // Inside: onto the nearest face.
                    let i = (0..3).fold(0, |m, i| if d[i] > d[m] { i } else { m });
                    x[i] = half[i].copysign(q[i]);
                }
                x
            }
            SolidKind::Cylinder {
                radius,
                half_height,
            } => {
                let rho = q[0].hypot(q[1]);
                let (u, v) = (rho - radius, q[2].abs() - half_height);
                let radial = |r: f64| {
                    if rho > 0.0 {
                        [q[0] * r / rho, q[1] * r / rho]
                    } else {
                        [r, 0.0]
                    }
                };
                if u <= 0.0 && v <= 0.0 && u >= v {
                    let [a, b] = radial(radius);
                    [a, b, q[2]]
                } else if u <= 0.0 && v <= 0.0 {
                    [q[0], q[1], half_height.copysign(q[2])]
                } else {
                    let [a, b] = radial(rho.min(radius));
                    [a, b, q[2].clamp(-half_height, half_height)]
                }
            }
        };
        let r = &self.rotation;
        std::array::from_fn(|i| {
            self.centre[i] + r[i][0] * local[0] + r[i][1] * local[1] + r[i][2] * local[2]
        })
    }
}

/// `sqrt(a^2 + b^2)` for non-negative `a`, `b` not both zero, or the one that is positive.
#[inline]
fn hypot_pos<S: Scalar>(a: Option<S>, b: Option<S>) -> S {
    match (a, b) {
        (Some(a), Some(b)) => (a * a + b * b).sqrt(),
        (Some(a), None) | (None, Some(a)) => a,
        (None, None) => S::zero(),
    }
}

/// Signed distance from `q` (the cylinder's axes, mm) to a cylinder of `radius` and
/// `half_height` along z.
///
/// With `u = |q_xy| - radius` and `v = |q_z| - half_height`: outside, `u` (beside the side),
/// `v` (above or below a cap) or `sqrt(u^2 + v^2)` (beyond the rim); inside, `max(u, v)`.
pub fn cylinder_signed_distance<S: Scalar>(radius: f64, half_height: f64, q: &Vec3<S>) -> S {
    // |q_xy| is not differentiable on the axis; a sphere centre exactly on it is deep inside,
    // where only the value matters. 1e-18 mm^2 changes nothing else.
    let rho = (q[0] * q[0] + q[1] * q[1] + 1e-18).sqrt();
    let u = rho - radius;
    let z = if q[2].value() < 0.0 { -q[2] } else { q[2] };
    let v = z - half_height;
    let (pu, pv) = (u.value() > 0.0, v.value() > 0.0);
    if !pu && !pv {
        // Inside: the nearer of the side and the cap.
        if u.value() >= v.value() {
            u
        } else {
            v
        }
    } else {
        hypot_pos(pu.then_some(u), pv.then_some(v))
    }
}

/// Signed distance from `q` (the box's axes, mm) to a box of half-sizes `half`.
///
/// With `d_i = |q_i| - half_i`: outside, the norm of the positive `d_i` (a face, an edge or a
/// corner); inside, `max d_i`.
pub fn box_signed_distance<S: Scalar>(half: [f64; 3], q: &Vec3<S>) -> S {
    let d: [S; 3] = std::array::from_fn(|i| {
        let a = if q[i].value() < 0.0 { -q[i] } else { q[i] };
        a - half[i]
    });
    let mut count = 0;
    let mut one = S::zero();
    let mut squares = S::zero();
    for v in &d {
        if v.value() > 0.0 {
            count += 1;
            one = *v;
            squares += *v * *v;
        }
    }
    match count {
        0 => {
            let mut m = d[0];
            for v in &d[1..] {
                if v.value() > m.value() {
                    m = *v;
                }
            }
            m
        }
        1 => one,
        _ => squares.sqrt(),
    }
}

/// Signed distance from `q` (the ellipsoid's axes, mm) to the ellipsoid `sum (x_i / e_i)^2 = 1`
/// (`e` and `q` of length 2 for an ellipse, as the torso's cross-section, or 3).
///
/// The closest point is `x_i = e_i^2 q_i / (t + e_i^2)` where `t` is the root of
/// `F(t) = sum (e_i q_i / (t + e_i^2))^2 - 1` above `-e_min^2` ([`crate::distance`] finds it by
/// bisection in `f64`), and then `sd = t sqrt(sum (q_i / (t + e_i^2))^2)`: positive outside
/// (`t > 0`), negative inside. For derivatives, `t` is refined by two Newton steps in the
/// scalar type from the `f64` root: the first gives the implicit function's first derivatives,
/// the second its second derivatives, exactly (the Newton map is stationary at the root).
///
/// Inside, where the closest point is not unique (on the medial axis: the plane of the smallest
/// axis, near the centre) or `t` is within 1e-9 of `-e_min^2`, the scaled algebraic distance
/// `e_min (sqrt(sum (q_i / e_i)^2) - 1)` is returned instead: negative, with a gradient
/// pointing outwards, not a distance.
pub fn ellipsoid_signed_distance<S: Scalar>(e: &[f64], q: &[S]) -> S {
    let n = e.len();
    let mut yb = [0.0; 3];
    for (y, v) in yb.iter_mut().zip(q.iter().take(n)) {
        *y = v.value();
    }
    let y = &yb[..n];
    let e_min = e.iter().fold(f64::INFINITY, |a, &b| a.min(b));
    let surrogate = || {
        let s = (0..n).fold(S::zero(), |acc, i| {
            let u = q[i] * (1.0 / e[i]);
            acc + u * u
        });
        (s.sqrt() - 1.0) * e_min
    };
    let Some(t) = ellipsoid_root(e, y) else {
        return surrogate();
    };
    if t <= -e_min * e_min + 1e-9 {
        return surrogate();
    }
    // F and dF/dt in the scalar type at a constant t, then Newton steps.
    let newton = |t: S| {
        let mut f = S::zero();
        let mut df = S::zero();
        for i in 0..n {
            let w = t + e[i] * e[i];
            let g = q[i] * e[i] / w;
            f += g * g;
            df -= g * g * 2.0 / w;
        }
        t - (f - 1.0) / df
    };
    let t1 = newton(S::cst(t));
    let ts = newton(t1);
    let s = (0..n).fold(S::zero(), |acc, i| {
        let u = q[i] / (ts + e[i] * e[i]);
        acc + u * u
    });
    ts * s.sqrt()
}

/// The root `t > -e_min^2` of `sum (e_i y_i / (t + e_i^2))^2 = 1`, by bisection; `None` where
/// the closest point is not given by it (the degenerate case of [`crate::distance`]).
fn ellipsoid_root(e: &[f64], y: &[f64]) -> Option<f64> {
    let n = e.len();
    let m = (0..n)
        .min_by(|&a, &b| e[a].partial_cmp(&e[b]).unwrap_or(std::cmp::Ordering::Equal))
        .unwrap_or(0);
    let f = |t: f64| -> f64 {
        (0..n)
            .filter(|&i| y[i] != 0.0)
            .map(|i| (e[i] * y[i] / (t + e[i] * e[i])).powi(2))
            .sum::<f64>()
            - 1.0
    };
    let lo = -e[m] * e[m];
    if y.iter().all(|&v| v == 0.0) || (y[m] == 0.0 && f(lo) <= 0.0) {
        return None;
    }
    let hi = (0..n).map(|i| (e[i] * y[i]).powi(2)).sum::<f64>().sqrt();
    let f_hi = f(hi);
    if f_hi.is_nan() || f_hi > 0.0 {
        return None;
    }
    Some(crate::distance::bisect_decreasing(f, lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ellipsoid_matches_the_reference_distance() {
        let e = [30.0, 20.0, 10.0];
        for y in [
            [0.0, 0.0, 15.0],
            [40.0, 5.0, -3.0],
            [10.0, 10.0, 2.0],
            [-25.0, 12.0, 8.0],
            [3.0, -2.0, 1.0],
        ] {
            let r = point_ellipsoid(e, y).signed_distance;
            let d = ellipsoid_signed_distance(&e, &y);
            assert!((d - r).abs() < 1e-9 * (1.0 + r.abs()), "{y:?}: {d} vs {r}");
        }
    }

    /// The box distance as a block of the three local coordinates.
    struct BoxSd([f64; 3]);
    impl autodiff::BlockFn for BoxSd {
        fn eval<S: Scalar>(&self, x: &[S], out: &mut [S]) {
            out[0] = box_signed_distance(self.0, &[x[0], x[1], x[2]]);
        }
    }

    /// The finding of 2026-12-16 (`check-terms` on the toy-vehicle scenario, P2a): a carried
    /// sphere at the local point (-50, 530, 22.5) of nut2 (half-sizes 50, 43.5, 20 mm) lies on
    /// the plane `|q_x| = half_x`, the border between the region nearest to an edge (`d_y`,
    /// `d_z` > 0, distance `sqrt(d_y^2 + d_z^2)`) and the one nearest to a corner (`d_x` > 0
    /// too). The distance is continuously differentiable there, and its dual gradient is exact;
    /// its second derivative in `q_x` jumps from 0 (edge, the branch the point is in) to
    /// `1 / sd` (corner). The dual derivatives are those of the edge side.
    #[test]
    fn box_distance_on_the_border_of_an_edge_and_a_corner_region_is_exact_one_sided() {
        use autodiff::{check_block, hessian_weighted, jacobian, CheckOptions};
        let half = [50.0, 43.5, 20.0];
        let q = [-50.0, 530.0, 22.5];
        let f = BoxSd(half);
        let (mut v, mut g, mut hm) = ([0.0], [0.0; 3], [0.0; 9]);
        jacobian(&f, &q, &mut v, &mut g);
        hessian_weighted(&f, &q, &[1.0], &mut hm);
        let sd = |x: f64| box_signed_distance(half, &[x, q[1], q[2]]);
        let h = 1e-3;
        // The gradient: both sides' second-order one-sided differences agree with it (a
        // continuous first derivative, here 0 along x).
        let fw = (-3.0 * sd(q[0]) + 4.0 * sd(q[0] + h) - sd(q[0] + 2.0 * h)) / (2.0 * h);
        let bw = (3.0 * sd(q[0]) - 4.0 * sd(q[0] - h) + sd(q[0] - 2.0 * h)) / (2.0 * h);
        assert!(
            g[0].abs() < 1e-12 && fw.abs() < 1e-9 && bw.abs() < 1e-9,
            "{g:?} {fw} {bw}"
        );
        // The second derivative along x: 0 on the edge side (q_x > -50), 1/sd on the corner
        // side; the dual's is the edge side's.
        let second = |t: f64| (sd(q[0] + t) - 2.0 * sd(q[0]) + sd(q[0] - t)) / (t * t);
        let edge = 2.0 * (sd(q[0] + h) - sd(q[0])) / (h * h);
        let corner = 2.0 * (sd(q[0] - h) - sd(q[0])) / (h * h);
        assert!(hm[0] == 0.0 && edge.abs() < 1e-6, "{} {edge}", hm[0]);
        assert!(
            (corner - 1.0 / v[0]).abs() < 1e-5 / v[0],
            "{corner} vs {}",
            1.0 / v[0]
        );
        // Central second differences average the two sides at any step: the kink.
        assert!((second(h) - 0.5 / v[0]).abs() < 1e-5 / v[0]);
        // The library's check says so: passed, with one-sided entries.
        let c = check_block(&f, 1, &q, &[1.0], &CheckOptions::default());
        assert!(c.passed && c.one_sided > 0, "{c:?}");
        let k = c.worst_kink.unwrap();
        assert!(k.hessian && (k.row, k.col) == (0, 0), "{k:?}");
        // A millimetre off the border on either side: plain central differences.
        for x in [-51.0, -49.0] {
            let c = check_block(&f, 1, &[x, q[1], q[2]], &[1.0], &CheckOptions::default());
            assert!(c.passed && c.one_sided == 0 && c.refined == 0, "{x}: {c:?}");
        }
    }
}
