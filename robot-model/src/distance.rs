//! The exact distance from a point to an ellipsoid's surface (in `f64`), for checking plans.
//!
//! The closest point `x` on `sum (x_i / e_i)^2 = 1` to `y` satisfies the Lagrange condition
//! `x_i = e_i^2 y_i / (t + e_i^2)`. With `y` reflected into the first octant, the global
//! minimiser has the largest root `t > -e_min^2` of
//! `F(t) = sum (e_i y_i / (t + e_i^2))^2 - 1`, which is decreasing there and found by bisection
//! (as in D. Eberly, "Distance from a point to an ellipse, an ellipsoid, or a hyperellipsoid",
//! 2013). When `y` lies on the plane of the smallest axis and `F(-e_min^2) <= 0`, the closest
//! point leaves that plane (`t = -e_min^2`), the degenerate case handled explicitly.

/// The closest point and signed distance of [`point_ellipsoid`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// The closest point on the surface, in the ellipsoid's frame.
    pub point: [f64; 3],
    /// The distance to it, negative when the query point is inside.
    pub signed_distance: f64,
}

/// The point of the surface of the axis-aligned ellipsoid with semi-axes `e` (positive),
/// centred at the origin, closest to `y`, and the signed distance.
///
/// ```
/// use robot_model::distance::point_ellipsoid;
/// let s = point_ellipsoid([30.0, 20.0, 10.0], [0.0, 0.0, 15.0]);
/// assert!((s.signed_distance - 5.0).abs() < 1e-12);
/// let c = point_ellipsoid([30.0, 20.0, 10.0], [0.0; 3]); // the centre: depth 10
/// assert!((c.signed_distance + 10.0).abs() < 1e-12);
/// ```
pub fn point_ellipsoid(e: [f64; 3], y: [f64; 3]) -> SurfacePoint {
    let a = [y[0].abs(), y[1].abs(), y[2].abs()];
    let inside = (0..3).map(|i| (a[i] / e[i]).powi(2)).sum::<f64>() < 1.0;
    // The smallest axis, preferring one with a non-zero coordinate among ties.
    let mut m = 0;
    for i in 1..3 {
        if e[i] < e[m] || (e[i] == e[m] && a[m] == 0.0 && a[i] > 0.0) {
            m = i;
        }
    }
    let f = |t: f64| -> f64 {
        (0..3)
            .filter(|&i| a[i] > 0.0)
            .map(|i| (e[i] * a[i] / (t + e[i] * e[i])).powi(2))
            .sum::<f64>()
            - 1.0
    };
    let lo = -e[m] * e[m];
    let mut x = [0.0; 3];
    if a[m] == 0.0 && f(lo) <= 0.0 {
        // Degenerate: t = -e_m^2; the other coordinates follow, x_m fills the rest.
        let mut rest = 1.0;
        for i in 0..3 {
            if i != m && a[i] > 0.0 && e[i] != e[m] {
                x[i] = e[i] * e[i] * a[i] / (e[i] * e[i] - e[m] * e[m]);
                rest -= (x[i] / e[i]).powi(2);
            }
        }
        x[m] = e[m] * rest.max(0.0).sqrt();
    } else {
        // F(lo) > 0 (or +inf) and F(hi) <= 0 with hi = |(e_i y_i)|.
        let hi = (0..3).map(|i| (e[i] * a[i]).powi(2)).sum::<f64>().sqrt();
        let t = bisect_decreasing(f, lo, hi);
        for i in 0..3 {
            if a[i] > 0.0 {
                x[i] = e[i] * e[i] * a[i] / (t + e[i] * e[i]);
            }
        }
    }
    let dist = (0..3).map(|i| (x[i] - a[i]).powi(2)).sum::<f64>().sqrt();
    let point = std::array::from_fn(|i| x[i].copysign(y[i]));
    SurfacePoint {
        point,
        signed_distance: if inside { -dist } else { dist },
    }
}

/// The root of a function decreasing on `[lo, hi]`, positive at `lo` and not positive at `hi`,
/// by bisection until the interval cannot be halved in `f64`.
pub fn bisect_decreasing(f: impl Fn(f64) -> f64, lo: f64, hi: f64) -> f64 {
    let (mut t_lo, mut t_hi) = (lo, hi);
    for _ in 0..400 {
        let mid = 0.5 * (t_lo + t_hi);
        if mid <= t_lo || mid >= t_hi {
            break;
        }
        if f(mid) > 0.0 {
            t_lo = mid;
        } else {
            t_hi = mid;
        }
    }
    0.5 * (t_lo + t_hi)
}
