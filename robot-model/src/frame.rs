//! Rigid transforms as four `Copy` vectors, and the modified Denavit-Hartenberg step.
//!
//! A [`Frame`] holds its axes and origin as plain `[S; 3]` arrays: a product with one DH link
//! touches only what changes, which with dual numbers is several times faster than 4x4 matrix
//! products.

use autodiff::Scalar;

/// A point or direction in millimetres (or unitless for a direction).
pub type Vec3<S> = [S; 3];

/// `a + b`.
#[inline]
pub fn add<S: Scalar>(a: Vec3<S>, b: Vec3<S>) -> Vec3<S> {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `a - b`.
#[inline]
pub fn sub<S: Scalar>(a: Vec3<S>, b: Vec3<S>) -> Vec3<S> {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `a * k` with a constant `k`.
#[inline]
pub fn scale<S: Scalar>(a: Vec3<S>, k: f64) -> Vec3<S> {
    [a[0] * k, a[1] * k, a[2] * k]
}

/// `a + (b - a) * t`, the point at fraction `t` from `a` to `b`.
#[inline]
pub fn lerp<S: Scalar>(a: Vec3<S>, b: Vec3<S>, t: f64) -> Vec3<S> {
    add(a, scale(sub(b, a), t))
}

/// `a . b`.
#[inline]
pub fn dot<S: Scalar>(a: Vec3<S>, b: Vec3<S>) -> S {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `R^T (p - c)`: the point `p` (W) in the axes of a body with centre `c` and rotation `r`
/// (rows), e.g. an obstacle's.
#[inline]
pub fn to_local<S: Scalar>(centre: &[f64; 3], r: &[[f64; 3]; 3], p: &Vec3<S>) -> Vec3<S> {
    let d = [p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]];
    std::array::from_fn(|j| d[0] * r[0][j] + d[1] * r[1][j] + d[2] * r[2][j])
}

/// The cross product `a x b`.
pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Two unit vectors `u, v` that complete the unit vector `z` to a right-handed orthonormal
/// basis `(u, v, z)`.
pub fn complete_basis(z: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let a = if z[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let d = a[0] * z[0] + a[1] * z[1] + a[2] * z[2];
    let u = [a[0] - d * z[0], a[1] - d * z[1], a[2] - d * z[2]];
    let n = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
    let u = [u[0] / n, u[1] / n, u[2] / n];
    let v = [
        z[1] * u[2] - z[2] * u[1],
        z[2] * u[0] - z[0] * u[2],
        z[0] * u[1] - z[1] * u[0],
    ];
    (u, v)
}

/// The constant vector `v` as scalars.
#[inline]
pub fn cst3<S: Scalar>(v: [f64; 3]) -> Vec3<S> {
    [S::cst(v[0]), S::cst(v[1]), S::cst(v[2])]
}

/// The real parts of `v`.
#[inline]
pub fn value3<S: Scalar>(v: Vec3<S>) -> [f64; 3] {
    [v[0].value(), v[1].value(), v[2].value()]
}

/// A rigid transform: the axes `x`, `y`, `z` of a frame and its origin `p`, expressed in a
/// parent frame (here always W, the world frame). As a 3x4 matrix it is `[x y z p]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame<S> {
    /// The frame's x axis (first column of the rotation).
    pub x: Vec3<S>,
    /// The frame's y axis (second column).
    pub y: Vec3<S>,
    /// The frame's z axis (third column).
    pub z: Vec3<S>,
    /// The frame's origin.
    pub p: Vec3<S>,
}

impl<S: Scalar> Frame<S> {
    /// The constant transform given as three rows `[r0 r1 r2 t]` of a 3x4 matrix.
    pub fn from_rows(rows: &[[f64; 4]; 3]) -> Self {
        let col = |j: usize| [S::cst(rows[0][j]), S::cst(rows[1][j]), S::cst(rows[2][j])];
        Self {
            x: col(0),
            y: col(1),
            z: col(2),
            p: col(3),
        }
    }

    /// A point given in this frame, expressed in the parent frame: `p + R q`.
    #[inline]
    pub fn apply(&self, q: Vec3<S>) -> Vec3<S> {
        let mut out = self.p;
        for i in 0..3 {
            out[i] += self.x[i] * q[0] + self.y[i] * q[1] + self.z[i] * q[2];
        }
        out
    }

    /// A constant point given in this frame, expressed in the parent frame.
    #[inline]
    pub fn apply_f64(&self, q: [f64; 3]) -> Vec3<S> {
        let mut out = self.p;
        for i in 0..3 {
            out[i] += self.x[i] * q[0] + self.y[i] * q[1] + self.z[i] * q[2];
        }
        out
    }

    /// A constant direction given in this frame, expressed in the parent frame: `R v`.
    #[inline]
    pub fn rotate_f64(&self, v: [f64; 3]) -> Vec3<S> {
        let mut out = [S::zero(); 3];
        for i in 0..3 {
            out[i] = self.x[i] * v[0] + self.y[i] * v[1] + self.z[i] * v[2];
        }
        out
    }

    /// The frame after one more modified (Craig) DH link: `self * RotX(alpha) TransX(a)
    /// RotZ(theta) TransZ(d)`, the matrix `i-1_T_i` of Table 1.
    ///
    /// Only `cos theta` and `sin theta` are scalars; the link's constants multiply from the
    /// right (`S * f64`), which is cheap with dual numbers.
    #[inline]
    pub fn then_dh(&self, link: &DhLink, cos_theta: S, sin_theta: S) -> Self {
        let (ca, sa) = (link.cos_alpha, link.sin_alpha);
        // Columns of R * RotX(alpha): x stays, u = R (0, ca, sa), z' = R (0, -sa, ca). Twists of
        // 0 and +-90 degrees (all of Table 1) skip the products with 0 and 1.
        let neg = |v: Vec3<S>| [-v[0], -v[1], -v[2]];
        let (u, z) = if sa == 0.0 && ca == 1.0 {
            (self.y, self.z)
        } else if ca == 0.0 && sa == 1.0 {
            (self.z, neg(self.y))
        } else if ca == 0.0 && sa == -1.0 {
            (neg(self.z), self.y)
        } else {
            (
                std::array::from_fn(|i| self.y[i] * ca + self.z[i] * sa),
                std::array::from_fn(|i| self.z[i] * ca - self.y[i] * sa),
            )
        };
        let mut x = [S::zero(); 3];
        let mut y = [S::zero(); 3];
        let mut p = self.p;
        for i in 0..3 {
            x[i] = self.x[i] * cos_theta + u[i] * sin_theta;
            y[i] = u[i] * cos_theta - self.x[i] * sin_theta;
        }
        if link.a != 0.0 {
            for i in 0..3 {
                p[i] += self.x[i] * link.a;
            }
        }
        if link.d != 0.0 {
            for i in 0..3 {
                p[i] += z[i] * link.d;
            }
        }
        Self { x, y, z, p }
    }

    /// The real parts, as an `f64` frame.
    pub fn value(&self) -> Frame<f64> {
        Frame {
            x: value3(self.x),
            y: value3(self.y),
            z: value3(self.z),
            p: value3(self.p),
        }
    }
}

/// One row of a modified DH table: the constants `alpha_{i-1}`, `a_{i-1}`, `d_i` (the joint
/// angle comes at evaluation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DhLink {
    /// `alpha_{i-1}` in radians.
    pub alpha: f64,
    /// `cos alpha`, exactly 0 or +-1 when `alpha` is a multiple of 90 degrees.
    pub cos_alpha: f64,
    /// `sin alpha`, likewise exact.
    pub sin_alpha: f64,
    /// `a_{i-1}` in millimetres.
    pub a: f64,
    /// `d_i` in millimetres.
    pub d: f64,
}

impl DhLink {
    /// A link with its twist's cosine and sine given (no trigonometry).
    pub const fn with_cos_sin(alpha: f64, cos_alpha: f64, sin_alpha: f64, a: f64, d: f64) -> Self {
        Self {
            alpha,
            cos_alpha,
            sin_alpha,
            a,
            d,
        }
    }

    /// A link from `alpha` (radians), `a` and `d` (mm). Cosines and sines within 1e-12 of 0 or
    /// +-1 are snapped, so that 90-degree twists leave exact zeros.
    pub fn new(alpha: f64, a: f64, d: f64) -> Self {
        if alpha == 0.0 {
            return Self::with_cos_sin(alpha, 1.0, 0.0, a, d);
        }
        let snap = |v: f64| {
            if v.abs() < 1e-12 {
                0.0
            } else if (v.abs() - 1.0).abs() < 1e-12 {
                v.signum()
            } else {
                v
            }
        };
        Self {
            alpha,
            cos_alpha: snap(alpha.cos()),
            sin_alpha: snap(alpha.sin()),
            a,
            d,
        }
    }
}
