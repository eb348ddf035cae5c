//! The constraint functions of section 2.3 (torso, table, obstacle, arm against arm), generic
//! over the scalar, and the rotation from the paper's Euler angles.
//!
//! Every row is written `h <= 0` is collision-free, as in the paper.

use crate::frame::{sub, Vec3};
use autodiff::Scalar;

/// The rotation `Rz(phi) Ry(psi) Rx(gamma)` of the Euler angles (rad), as rows: `r[i][j]`.
///
/// Its third column is the paper's `z_tar` (see [`z_axis_from_euler`]).
///
/// ```
/// let r = robot_model::euler_rotation(0.3f64, -0.2, 1.1);
/// let z = robot_model::z_axis_from_euler(0.3f64, -0.2, 1.1);
/// for i in 0..3 { assert!((r[i][2] - z[i]).abs() < 1e-15); }
/// ```
pub fn euler_rotation<S: Scalar>(phi: S, psi: S, gamma: S) -> [[S; 3]; 3] {
    let (sf, cf) = phi.sin_cos();
    let (sp, cp) = psi.sin_cos();
    let (sg, cg) = gamma.sin_cos();
    [
        [cf * cp, cf * sp * sg - sf * cg, sf * sg + cf * sp * cg],
        [sf * cp, cf * cg + sf * sp * sg, sp * sf * cg - cf * sg],
        [-sp, cp * sg, cp * cg],
    ]
}

/// The paper's `z_tar = (s_phi s_gamma + c_phi s_psi c_gamma, -c_phi s_gamma + s_psi s_phi
/// c_gamma, c_psi c_gamma)`, the third column of [`euler_rotation`].
pub fn z_axis_from_euler<S: Scalar>(phi: S, psi: S, gamma: S) -> Vec3<S> {
    let (sf, cf) = phi.sin_cos();
    let (sp, cp) = psi.sin_cos();
    let (sg, cg) = gamma.sin_cos();
    [sf * sg + cf * sp * cg, sp * sf * cg - cf * sg, cp * cg]
}

/// An obstacle: an ellipsoid with centre (mm), semi-axes `r_x, r_y, r_z` (mm) along its own
/// axes, and orientation given by the Euler angles `(phi, psi, gamma)` (rad) of
/// [`euler_rotation`].
#[derive(Clone, Debug, PartialEq)]
pub struct Ellipsoid {
    /// Centre `C_l` in W (mm).
    pub centre: [f64; 3],
    /// Semi-axes `(r_x, r_y, r_z)` (mm).
    pub semi_axes: [f64; 3],
    /// Euler angles `(phi, psi, gamma)` (rad).
    pub euler: [f64; 3],
}

impl Ellipsoid {
    /// An upright ellipsoid (no rotation).
    pub fn upright(centre: [f64; 3], semi_axes: [f64; 3]) -> Self {
        Self {
            centre,
            semi_axes,
            euler: [0.0; 3],
        }
    }

    /// The rotation `R_l` of the ellipsoid's axes in W (rows).
    pub fn rotation(&self) -> [[f64; 3]; 3] {
        let [phi, psi, gamma] = self.euler;
        euler_rotation(phi, psi, gamma)
    }

    /// A copy with the rotation computed once, for evaluating many rows.
    pub fn prepared(&self) -> PreparedEllipsoid {
        PreparedEllipsoid {
            centre: self.centre,
            semi_axes: self.semi_axes,
            rotation: self.rotation(),
        }
    }

    /// The obstacle row of section 2.3 for a sphere of centre `p` and radius `radius` with
    /// clearance `clearance` (mm):
    /// `1 - (P - C)^T R A R^T (P - C)` with `A = (diag(r_x, r_y, r_z) + (radius + clearance)
    /// I)^-2`: the sphere's centre must lie outside the ellipsoid inflated by
    /// `radius + clearance` along each axis.
    ///
    /// The paper prints `R^T A R`; `R A R^T` is the reading that is right for a rotated
    /// obstacle (the same for an upright one). The row is a surrogate, not a distance, and not
    /// conservative: where it is zero the true clearance can be well under `clearance` (use
    /// [`Ellipsoid::exact_clearance`] to check).
    ///
    /// ```
    /// use robot_model::Ellipsoid;
    /// let column = Ellipsoid::upright([500.0, 0.0, -430.0], [45.0, 45.0, 170.0]);
    /// // A sphere of radius 50 touching the column's side with 5 mm to spare: the row is 0.
    /// let h = column.row(&[600.0f64, 0.0, -430.0], 50.0, 5.0);
    /// assert!(h.abs() < 1e-12);
    /// ```
    pub fn row<S: Scalar>(&self, p: &Vec3<S>, radius: f64, clearance: f64) -> S {
        self.prepared().row(p, radius, clearance)
    }

    /// The signed clearance between this ellipsoid and a sphere (centre `p`, radius `radius`,
    /// mm): the Euclidean distance from `p` to the ellipsoid's surface minus `radius`. It is
    /// negative when the sphere penetrates; when the centre is inside the ellipsoid it is
    /// `-(depth of the centre below the surface) - radius`. Exact to about 1e-9 mm (see
    /// [`crate::distance::point_ellipsoid`]); for checking plans afterwards, in `f64`.
    ///
    /// ```
    /// use robot_model::Ellipsoid;
    /// let ball = Ellipsoid::upright([0.0; 3], [100.0, 100.0, 100.0]);
    /// assert!((ball.exact_clearance([200.0, 0.0, 0.0], 30.0) - 70.0).abs() < 1e-9);
    /// ```
    pub fn exact_clearance(&self, p: [f64; 3], radius: f64) -> f64 {
        self.prepared().exact_clearance(p, radius)
    }
}

/// An [`Ellipsoid`] with its rotation computed.
#[derive(Clone, Debug, PartialEq)]
pub struct PreparedEllipsoid {
    /// Centre (mm).
    pub centre: [f64; 3],
    /// Semi-axes (mm).
    pub semi_axes: [f64; 3],
    /// Rotation (rows) of the ellipsoid's axes in W.
    pub rotation: [[f64; 3]; 3],
}

impl PreparedEllipsoid {
    /// `p - C` in the ellipsoid's axes: `R^T (p - C)`.
    #[inline]
    pub fn local<S: Scalar>(&self, p: &Vec3<S>) -> Vec3<S> {
        crate::frame::to_local(&self.centre, &self.rotation, p)
    }

    /// Same as [`Ellipsoid::row`].
    #[inline]
    pub fn row<S: Scalar>(&self, p: &Vec3<S>, radius: f64, clearance: f64) -> S {
        let q = self.local(p);
        let mut h = S::one();
        for i in 0..3 {
            let u = q[i] * (1.0 / (self.semi_axes[i] + radius + clearance));
            h -= u * u;
        }
        h
    }

    /// Same as [`Ellipsoid::exact_clearance`].
    pub fn exact_clearance(&self, p: [f64; 3], radius: f64) -> f64 {
        let q = self.local(&p);
        crate::distance::point_ellipsoid(self.semi_axes, q).signed_distance - radius
    }
}

/// The torso: an elliptic cylinder with a vertical axis through `(x0, y0)` and semi-axes
/// `(sigma_x, sigma_y)` (mm).
#[derive(Clone, Debug, PartialEq)]
pub struct Torso {
    /// `(x0, y0)` in W (mm).
    pub centre: [f64; 2],
    /// `(sigma_x, sigma_y)` (mm).
    pub semi_axes: [f64; 2],
}

impl Torso {
    /// The torso row `1 - ((x - x0) / (sigma_x + radius))^2 - ((y - y0) / (sigma_y +
    /// radius))^2` for a sphere of centre `p` and radius `radius` (mm).
    ///
    /// The paper's row has no sphere radius (it keeps the centre, not the sphere, out of the
    /// cylinder); here the semi-axes are inflated by the radius, as the obstacle rows are.
    /// `radius = 0` gives the paper's row as printed.
    ///
    /// ```
    /// let torso = &robot_model::Robot::aros().torso;
    /// assert!(torso.row(&[0.0f64, 50.0, 0.0], 10.0) > 0.0); // inside: violated
    /// assert!(torso.row(&[200.0f64, 50.0, 0.0], 10.0) < 0.0); // in front: satisfied
    /// ```
    pub fn row<S: Scalar>(&self, p: &Vec3<S>, radius: f64) -> S {
        let u = (p[0] - self.centre[0]) * (1.0 / (self.semi_axes[0] + radius));
        let v = (p[1] - self.centre[1]) * (1.0 / (self.semi_axes[1] + radius));
        S::one() - u * u - v * v
    }
}

/// The table row `radius + h_table - z` of a sphere of centre `p` and radius `radius` (mm)
/// above a table whose top is at `z = h_table` in W.
///
/// ```
/// assert_eq!(robot_model::table_row(&[0.0f64, 0.0, -500.0], 50.0, -600.0), -50.0);
/// ```
pub fn table_row<S: Scalar>(p: &Vec3<S>, radius: f64, h_table: f64) -> S {
    -p[2] + (radius + h_table)
}

/// The arm-against-arm row of the paper, `r1 + r2 - |P1 - P2|` (mm): a true (signed) distance
/// between the spheres, negated. Its gradient is undefined when the centres coincide; see
/// [`sphere_pair_row_squared`] for a smooth variant.
///
/// ```
/// let h = robot_model::sphere_pair_row(&[0.0f64, 0.0, 0.0], 10.0, &[30.0, 40.0, 0.0], 20.0);
/// assert_eq!(h, -20.0);
/// ```
pub fn sphere_pair_row<S: Scalar>(p1: &Vec3<S>, r1: f64, p2: &Vec3<S>, r2: f64) -> S {
    let d = sub(*p1, *p2);
    -(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() + (r1 + r2)
}

/// The smooth variant `(r1 + r2)^2 - |P1 - P2|^2` (mm^2) of [`sphere_pair_row`]: the same
/// feasible set, a polynomial in the centres.
pub fn sphere_pair_row_squared<S: Scalar>(p1: &Vec3<S>, r1: f64, p2: &Vec3<S>, r2: f64) -> S {
    let d = sub(*p1, *p2);
    -(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) + (r1 + r2) * (r1 + r2)
}
