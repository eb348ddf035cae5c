//! Distances between convex bodies for checking plans in `f64` (issue 11): a held cylinder
//! against the torso, the table, the scene's solids, spheres and another held cylinder.
//!
//! Every body is a [`Convex`]: a support function (the farthest point in a direction), an
//! exact signed distance from a point, and a few points of the body for bounding an overlap.
//! [`clearance`] runs GJK (E. G. Gilbert, D. W. Johnson, S. S. Keerthi, *A fast procedure for
//! computing the distance between complex objects in three-dimensional space*, IEEE J.
//! Robotics and Automation 4(2), 1988) on the Minkowski difference `A - B`: each step gives an
//! upper bound (the distance from the origin to the hull of the support points found, which
//! lies in `A - B`) and a lower bound (the origin's distance to the supporting plane of the
//! last support point); the answer is the lower bound once the two agree within
//! [`GJK_TOLERANCE`], so a reported clearance never exceeds the true one.
//!
//! Overlap: when the hull of the support points contains the origin the bodies overlap, and
//! the reported depth is a **lower bound** of the penetration depth (the shortest translation
//! that separates them): the largest of (a) the depth `-sd_B(p)` of every sample point `p` of
//! `A` in `B`, and the same with `A` and `B` exchanged (any translation that separates them
//! moves such a point at least that far), and (b) the distance from the origin to the boundary
//! of the tetrahedron of support points that contains it (the tetrahedron lies in `A - B`).
//!
//! The closed forms that need no iteration: a sphere against anything (`sd(c) - r`, exact for
//! overlaps too: [`Convex::sd`]) and a cylinder against the table's half-space
//! ([`cylinder_above_plane`]).

use crate::distance::point_ellipsoid;
use crate::solid::{PreparedSolid, SolidKind};
use crate::Torso;

/// GJK stops when its upper and lower bounds on the distance differ by at most this (mm).
pub const GJK_TOLERANCE: f64 = 1e-9;
/// Most GJK iterations; past them the lower bound found so far is returned (still a bound).
pub const GJK_MAX_ITERATIONS: usize = 200;

/// A convex body for [`clearance`].
pub trait Convex {
    /// A point of the body farthest in direction `d` (not necessarily unit; any point for a
    /// zero `d`).
    fn support(&self, d: [f64; 3]) -> [f64; 3];
    /// The exact signed distance from `p` to the body (mm, negative inside).
    fn sd(&self, p: [f64; 3]) -> f64;
    /// Points of the body (on or inside it) whose depth in the other body bounds an overlap
    /// from below; the denser, the tighter.
    fn samples(&self) -> Vec<[f64; 3]>;
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

impl PreparedSolid {
    fn to_world(&self, l: [f64; 3]) -> [f64; 3] {
        let r = &self.rotation;
        std::array::from_fn(|i| self.centre[i] + r[i][0] * l[0] + r[i][1] * l[1] + r[i][2] * l[2])
    }
}

/// Sample counts of a cylinder's surface: around, along (display and bounding choices).
const AROUND: usize = 24;
const ALONG: usize = 9;

impl Convex for PreparedSolid {
    fn support(&self, d: [f64; 3]) -> [f64; 3] {
        let r = &self.rotation;
        let l: [f64; 3] = std::array::from_fn(|j| r[0][j] * d[0] + r[1][j] * d[1] + r[2][j] * d[2]);
        let s = match self.kind {
            SolidKind::Cylinder {
                radius,
                half_height,
            } => {
                let rho = l[0].hypot(l[1]);
                let (x, y) = if rho > 0.0 {
                    (radius * l[0] / rho, radius * l[1] / rho)
                } else {
                    (0.0, 0.0)
                };
                [x, y, half_height.copysign(l[2])]
            }
            SolidKind::Box { half } => std::array::from_fn(|i| half[i].copysign(l[i])),
            SolidKind::Ellipsoid { semi_axes: e } => {
                let n = (0..3).map(|i| (e[i] * l[i]).powi(2)).sum::<f64>().sqrt();
                if n > 0.0 {
                    std::array::from_fn(|i| e[i] * e[i] * l[i] / n)
                } else {
                    [0.0; 3]
                }
            }
        };
        self.to_world(s)
    }
    fn sd(&self, p: [f64; 3]) -> f64 {
        self.signed_distance(p)
    }
    fn samples(&self) -> Vec<[f64; 3]> {
        let mut out = vec![self.centre];
        match self.kind {
            SolidKind::Cylinder {
                radius,
                half_height,
            } => {
                for j in 0..ALONG {
                    let z = half_height * (2.0 * j as f64 / (ALONG - 1) as f64 - 1.0);
                    out.push(self.to_world([0.0, 0.0, z]));
                    for i in 0..AROUND {
                        let a = std::f64::consts::TAU * i as f64 / AROUND as f64;
                        for f in [0.5, 1.0] {
                            out.push(self.to_world([
                                f * radius * a.cos(),
                                f * radius * a.sin(),
                                z,
                            ]));
                        }
                    }
                }
            }
            SolidKind::Box { half } => {
                let v = [-1.0, -0.5, 0.0, 0.5, 1.0];
                for a in v {
                    for b in v {
                        for c in v {
                            out.push(self.to_world([a * half[0], b * half[1], c * half[2]]));
                        }
                    }
                }
            }
            SolidKind::Ellipsoid { semi_axes: e } => {
                for i in 0..AROUND {
                    for j in 1..ALONG - 1 {
                        let a = std::f64::consts::TAU * i as f64 / AROUND as f64;
                        let b = std::f64::consts::PI * j as f64 / (ALONG - 1) as f64;
                        for f in [0.5, 1.0] {
                            out.push(self.to_world([
                                f * e[0] * b.sin() * a.cos(),
                                f * e[1] * b.sin() * a.sin(),
                                f * e[2] * b.cos(),
                            ]));
                        }
                    }
                }
                for s in [-1.0, 1.0] {
                    for i in 0..3 {
                        let mut l = [0.0; 3];
                        l[i] = s * e[i];
                        out.push(self.to_world(l));
                    }
                }
            }
        }
        out
    }
}

/// A sphere (an arm's collision sphere).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ball {
    /// Centre in W (mm).
    pub centre: [f64; 3],
    /// Radius (mm).
    pub radius: f64,
}

impl Convex for Ball {
    fn support(&self, d: [f64; 3]) -> [f64; 3] {
        let n = norm(d);
        if n > 0.0 {
            std::array::from_fn(|i| self.centre[i] + self.radius * d[i] / n)
        } else {
            self.centre
        }
    }
    fn sd(&self, p: [f64; 3]) -> f64 {
        norm(sub(p, self.centre)) - self.radius
    }
    fn samples(&self) -> Vec<[f64; 3]> {
        vec![self.centre]
    }
}

/// A body flattened onto the plane `z = 0` (its shadow along z): for the torso, an elliptic
/// cylinder along z, whose distance to a body is the distance in the xy-plane between the
/// body's shadow and the torso's ellipse.
pub struct Shadow<'a, B: Convex>(pub &'a B);

impl<B: Convex> Convex for Shadow<'_, B> {
    fn support(&self, d: [f64; 3]) -> [f64; 3] {
        let s = self.0.support([d[0], d[1], 0.0]);
        [s[0], s[1], 0.0]
    }
    /// Not the shadow's distance (unknown in closed form): `+inf`, so that only the other
    /// body's distance bounds an overlap.
    fn sd(&self, _: [f64; 3]) -> f64 {
        f64::INFINITY
    }
    fn samples(&self) -> Vec<[f64; 3]> {
        self.0
            .samples()
            .into_iter()
            .map(|p| [p[0], p[1], 0.0])
            .collect()
    }
}

/// The torso's cross-section, the ellipse in the plane `z = 0` (for [`Shadow`]).
pub struct TorsoSection<'a>(pub &'a Torso);

impl Convex for TorsoSection<'_> {
    fn support(&self, d: [f64; 3]) -> [f64; 3] {
        let (c, e) = (self.0.centre, self.0.semi_axes);
        let n = ((e[0] * d[0]).powi(2) + (e[1] * d[1]).powi(2)).sqrt();
        if n > 0.0 {
            [
                c[0] + e[0] * e[0] * d[0] / n,
                c[1] + e[1] * e[1] * d[1] / n,
                0.0,
            ]
        } else {
            [c[0], c[1], 0.0]
        }
    }
    fn sd(&self, p: [f64; 3]) -> f64 {
        let (c, e) = (self.0.centre, self.0.semi_axes);
        // A third axis far longer than the others with a zero third coordinate: the
        // root-find works on the ellipse only (as `tasks::check::torso_clearance`).
        point_ellipsoid([e[0], e[1], 1e12], [p[0] - c[0], p[1] - c[1], 0.0]).signed_distance
    }
    fn samples(&self) -> Vec<[f64; 3]> {
        let (c, e) = (self.0.centre, self.0.semi_axes);
        let mut out = vec![[c[0], c[1], 0.0]];
        for i in 0..4 * AROUND {
            let a = std::f64::consts::TAU * i as f64 / (4 * AROUND) as f64;
            out.push([c[0] + e[0] * a.cos(), c[1] + e[1] * a.sin(), 0.0]);
        }
        out
    }
}

/// The clearance between two convex bodies and where it is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Separation {
    /// The distance (mm, a lower bound within [`GJK_TOLERANCE`]) when they are apart; minus a
    /// lower bound of the penetration depth when they overlap.
    pub clearance: f64,
    /// The point of `A` nearest to `B` (apart), or the deepest sample point (overlap).
    pub a: [f64; 3],
    /// The point of `B` nearest to `A` (apart), or the same point as `a` (overlap).
    pub b: [f64; 3],
    /// Whether they overlap.
    pub overlap: bool,
}

/// A vertex of the simplex: the support point of `A - B` and the points of `A` and `B`.
#[derive(Clone, Copy)]
struct Vertex {
    w: [f64; 3],
    a: [f64; 3],
    b: [f64; 3],
}

/// The point of the hull of `s` (1 to 4 vertices) nearest to the origin: its barycentric
/// weights on the smallest subset that holds it, or `None` when the origin is inside a
/// tetrahedron of `s`. Every subset is tried (at most 15): the nearest point of a hull lies in
/// the relative interior of one face, where its weights on that face are all positive.
/// Barycentric weights `(vertex, weight)` of a point of the hull.
type Weights = Vec<(usize, f64)>;

fn nearest(s: &[Vertex]) -> Option<(Weights, [f64; 3])> {
    let n = s.len();
    let mut best: Option<(Weights, [f64; 3], f64)> = None;
    for mask in 1u32..(1 << n) {
        let idx: Vec<usize> = (0..n).filter(|i| mask & (1 << i) != 0).collect();
        let k = idx.len();
        // Weights l with sum 1 and (w_i - w_0) . (sum l_j w_j) = 0, i = 1..k: a (k-1)x(k-1)
        // system in l_1..l_{k-1}, l_0 = 1 - sum.
        let w0 = s[idx[0]].w;
        let e: Vec<[f64; 3]> = idx[1..].iter().map(|&i| sub(s[i].w, w0)).collect();
        let m = k - 1;
        let mut a = [[0.0; 4]; 3];
        for r in 0..m {
            for c in 0..m {
                a[r][c] = dot(e[r], e[c]);
            }
            a[r][3] = -dot(e[r], w0);
        }
        let Some(l) = solve(&mut a, m) else { continue };
        let l0 = 1.0 - l[..m].iter().sum::<f64>();
        if (l0 <= 0.0 || l[..m].iter().any(|&v| v <= 0.0)) && k > 1 {
            continue;
        }
        let mut weights = vec![(idx[0], l0)];
        weights.extend(idx[1..].iter().zip(&l[..m]).map(|(&i, &v)| (i, v)));
        let p: [f64; 3] =
            std::array::from_fn(|d| weights.iter().map(|&(i, v)| v * s[i].w[d]).sum());
        if k == 4 {
            // The origin itself, inside the tetrahedron.
            return None;
        }
        let d = dot(p, p);
        if best.as_ref().is_none_or(|b| d < b.2) {
            best = Some((weights, p, d));
        }
    }
    best.map(|(w, p, _)| (w, p))
}

/// Gaussian elimination with partial pivoting of the `m x m` system in `a` (right-hand side in
/// column 3); `None` when it is singular (a degenerate subset).
fn solve(a: &mut [[f64; 4]; 3], m: usize) -> Option<[f64; 3]> {
    let scale = (0..m)
        .map(|r| a[r][r].abs())
        .fold(0.0, f64::max)
        .max(1e-300);
    for c in 0..m {
        let p = (c..m).max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs()))?;
        if a[p][c].abs() <= 1e-12 * scale {
            return None;
        }
        a.swap(c, p);
        for r in 0..m {
            if r != c {
                let f = a[r][c] / a[c][c];
                for k in c..4 {
                    a[r][k] -= f * a[c][k];
                }
            }
        }
    }
    let mut x = [0.0; 3];
    for r in 0..m {
        x[r] = a[r][3] / a[r][r];
    }
    Some(x)
}

/// The clearance between the convex bodies `a` and `b` (see the module's documentation).
///
/// ```
/// use robot_model::convex::{clearance, Ball};
/// use robot_model::Solid;
/// let column = Solid::cylinder([0.0; 3], 45.0, 170.0).prepared();
/// // A box beyond the column's rim, its nearest corner 10 mm out radially and 10 mm up.
/// let cube = Solid::cuboid([55.0 + 20.0, 0.0, 180.0 + 20.0], [20.0; 3]).prepared();
/// let s = clearance(&column, &cube);
/// assert!((s.clearance - 200f64.sqrt()).abs() < 1e-6);
/// let ball = Ball { centre: [0.0, 0.0, 200.0], radius: 40.0 };
/// assert!(clearance(&column, &ball).overlap); // 10 mm into the top cap
/// ```
pub fn clearance(a: &dyn Convex, b: &dyn Convex) -> Separation {
    let vertex = |d: [f64; 3]| {
        // Support of A - B in direction d.
        let pa = a.support(d);
        let pb = b.support([-d[0], -d[1], -d[2]]);
        Vertex {
            w: sub(pa, pb),
            a: pa,
            b: pb,
        }
    };
    let first = vertex([1.0, 0.0, 0.0]);
    let mut simplex = vec![first];
    let mut v = first.w;
    let mut weights = vec![(0usize, 1.0)];
    let mut lower = 0.0f64;
    let mut inside = false;
    for _ in 0..GJK_MAX_ITERATIONS {
        let vn = norm(v);
        if vn <= GJK_TOLERANCE {
            inside = true;
            break;
        }
        let w = vertex([-v[0], -v[1], -v[2]]);
        // The plane through w normal to v supports A - B: the distance is at least v.w / |v|.
        lower = lower.max(dot(v, w.w) / vn);
        if vn - lower <= GJK_TOLERANCE.max(1e-12 * vn) {
            break;
        }
        if simplex
            .iter()
            .any(|s| norm(sub(s.w, w.w)) <= 1e-12 * (1.0 + vn))
        {
            break;
        }
        simplex.push(w);
        match nearest(&simplex) {
            None => {
                inside = true;
                break;
            }
            Some((ws, p)) => {
                simplex = ws.iter().map(|&(i, _)| simplex[i]).collect();
                weights = ws.iter().enumerate().map(|(j, &(_, l))| (j, l)).collect();
                v = p;
            }
        }
    }
    if !inside && lower > 0.0 {
        let pa: [f64; 3] =
            std::array::from_fn(|d| weights.iter().map(|&(i, l)| l * simplex[i].a[d]).sum());
        let pb: [f64; 3] =
            std::array::from_fn(|d| weights.iter().map(|&(i, l)| l * simplex[i].b[d]).sum());
        return Separation {
            clearance: lower,
            a: pa,
            b: pb,
            overlap: false,
        };
    }
    // Overlap (or touching within the tolerance): a lower bound of the depth.
    let mut depth = 0.0f64;
    let mut at = a.support(sub(b.support([0.0; 3]), a.support([0.0; 3])));
    for p in a.samples() {
        let d = -b.sd(p);
        if d > depth {
            depth = d;
            at = p;
        }
    }
    for p in b.samples() {
        let d = -a.sd(p);
        if d > depth {
            depth = d;
            at = p;
        }
    }
    if inside && simplex.len() == 4 {
        let t = depth_of_tetrahedron(&simplex);
        if t > depth {
            depth = t;
        }
    }
    Separation {
        clearance: -depth,
        a: at,
        b: at,
        overlap: true,
    }
}

/// The distance from the origin to the boundary of the tetrahedron of `s` that contains it.
fn depth_of_tetrahedron(s: &[Vertex]) -> f64 {
    let mut d = f64::INFINITY;
    for skip in 0..4 {
        let f: Vec<[f64; 3]> = (0..4).filter(|&i| i != skip).map(|i| s[i].w).collect();
        let n = cross(sub(f[1], f[0]), sub(f[2], f[0]));
        let l = norm(n);
        if l <= 0.0 {
            return 0.0;
        }
        d = d.min(dot(n, f[0]).abs() / l);
    }
    d
}

/// The clearance of a cylinder of `radius` and `half_height` about `centre` along the unit
/// `axis` above the plane `z = height` (mm), exact: its lowest point is `half_height |a_z|`
/// below the centre along the axis and `radius sqrt(1 - a_z^2)` across; negative below (the
/// depth of the lowest point, which is the penetration depth into the half-space).
pub fn cylinder_above_plane(
    centre: [f64; 3],
    axis: [f64; 3],
    radius: f64,
    half_height: f64,
    height: f64,
) -> f64 {
    let az = axis[2].clamp(-1.0, 1.0);
    centre[2] - half_height * az.abs() - radius * (1.0 - az * az).max(0.0).sqrt() - height
}

/// The axes that fix a solid's orientation (its rotation's columns): a cylinder's axis (it is
/// symmetric about it), a box's z and x axes, an ellipsoid's z and x axes. Two hands holding
/// one object agree on these (issue 16: the planner's `held_together` rows and `check`).
pub fn orientation_axes(s: &crate::PreparedSolid) -> Vec<[f64; 3]> {
    let r = &s.rotation;
    let col = |j: usize| [r[0][j], r[1][j], r[2][j]];
    match s.kind {
        crate::SolidKind::Cylinder { .. } => vec![col(2)],
        _ => vec![col(2), col(0)],
    }
}

/// The lowest point (least z) of a solid in W, exact: a cylinder's on the rim of its lower
/// cap (across the axis downwards), a box's lowest corner, an ellipsoid's point whose normal
/// points down (`c - M e_z / sqrt(e_z' M e_z)`, `M = R diag(a^2) R'`).
pub fn lowest_point(s: &crate::PreparedSolid) -> [f64; 3] {
    let r = &s.rotation;
    let col = |j: usize| [r[0][j], r[1][j], r[2][j]];
    match s.kind {
        crate::SolidKind::Cylinder {
            radius,
            half_height,
        } => {
            let axis = col(2);
            let sign = if axis[2] > 0.0 { -1.0 } else { 1.0 };
            let down = [
                -axis[0] * axis[2],
                -axis[1] * axis[2],
                -(1.0 - axis[2] * axis[2]),
            ];
            let dn = norm(down);
            std::array::from_fn(|i| {
                s.centre[i]
                    + sign * half_height * axis[i]
                    + if dn > 1e-12 {
                        radius * down[i] / dn
                    } else {
                        0.0
                    }
            })
        }
        crate::SolidKind::Box { half } => std::array::from_fn(|i| {
            s.centre[i]
                + (0..3)
                    .map(|j| {
                        let sign = if r[2][j] > 0.0 { -1.0 } else { 1.0 };
                        sign * half[j] * r[i][j]
                    })
                    .sum::<f64>()
        }),
        crate::SolidKind::Ellipsoid { semi_axes } => {
            // M e_z = R diag(a^2) R' e_z, R' e_z = the third row of R.
            let w: [f64; 3] = std::array::from_fn(|j| semi_axes[j] * semi_axes[j] * r[2][j]);
            let m: [f64; 3] = std::array::from_fn(|i| (0..3).map(|j| r[i][j] * w[j]).sum());
            let q = m[2].max(1e-300).sqrt();
            std::array::from_fn(|i| s.centre[i] - m[i] / q)
        }
    }
}

/// A translation that separates two overlapping convex bodies: moving `a` by `depth` along
/// the unit `direction` leaves it touching `b` (issue 24: how far an object is inside another
/// and which way it comes out, for the scene's refusals).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Escape {
    /// How far (mm): an upper bound of the penetration depth, and the depth itself where the
    /// shortest way out is along one of the directions tried exactly (a box's face normal or
    /// a cross product of two boxes' edges, a cylinder's axis, the world's axes). At most 0
    /// when the bodies do not overlap along `direction`.
    pub depth: f64,
    /// Which way (unit).
    pub direction: [f64; 3],
}

/// How far `a` must move along the unit `u` to leave `b`: `h_B(u) + h_A(-u)`, the overlap of
/// their projections on `u` (at most 0 when `u` separates them).
fn overlap_along(a: &dyn Convex, b: &dyn Convex, u: [f64; 3]) -> f64 {
    dot(b.support(u), u) - dot(a.support([-u[0], -u[1], -u[2]]), u)
}

fn unit(v: [f64; 3]) -> Option<[f64; 3]> {
    let n = norm(v);
    (n > 1e-12 && n.is_finite()).then(|| v.map(|x| x / n))
}

/// Directions spread evenly over the unit sphere (a Fibonacci lattice), or over the unit
/// circle of the xy-plane when `planar`.
fn spread_directions(n: usize, planar: bool) -> Vec<[f64; 3]> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            if planar {
                let a = std::f64::consts::TAU * i as f64 / n as f64;
                [a.cos(), a.sin(), 0.0]
            } else {
                let z = 1.0 - (2.0 * i as f64 + 1.0) / n as f64;
                let r = (1.0 - z * z).max(0.0).sqrt();
                let a = golden * i as f64;
                [r * a.cos(), r * a.sin(), z]
            }
        })
        .collect()
}

/// The shortest translation of `a` out of `b` found among `candidates` (any length; zero ones
/// are skipped), the world's axes and an even spread of directions, refined by a pattern
/// search on the sphere (on the circle of the xy-plane when `planar`: a [`Shadow`] against
/// the [`TorsoSection`]). The penetration depth is the least over all unit `u` of
/// `h_B(u) + h_A(-u)` (the distance from the origin to the boundary of `B - A`), so the answer
/// is an upper bound of it, exact when the best direction is among the candidates, and its
/// translation does separate the bodies. Cheap: a few thousand support evaluations.
pub fn escape(a: &dyn Convex, b: &dyn Convex, candidates: &[[f64; 3]], planar: bool) -> Escape {
    let flat = |v: [f64; 3]| if planar { [v[0], v[1], 0.0] } else { v };
    let axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut dirs: Vec<[f64; 3]> = Vec::new();
    for v in candidates.iter().chain(&axes) {
        if let Some(u) = unit(flat(*v)) {
            dirs.push(u);
            dirs.push(u.map(|x| -x));
        }
    }
    let exact = dirs.len();
    dirs.extend(spread_directions(if planar { 360 } else { 512 }, planar));
    let mut best = Escape {
        depth: f64::INFINITY,
        direction: [0.0, 0.0, 1.0],
    };
    let mut scored: Vec<(f64, [f64; 3], bool)> = dirs
        .iter()
        .enumerate()
        .map(|(i, &u)| (overlap_along(a, b, u), u, i < exact))
        .filter(|(d, _, _)| d.is_finite())
        .collect();
    scored.sort_by(|x, y| x.0.total_cmp(&y.0));
    // A candidate along which they do not overlap (an object standing on another, along the
    // normal of the face it stands on): nothing to get out of.
    if let Some(&(d, u, true)) = scored.iter().find(|s| s.2) {
        if d <= 0.0 {
            return Escape {
                depth: d,
                direction: u,
            };
        }
    }
    // Refine the few best directions: a pattern search on the sphere (eight ways round, so
    // that it follows a ridge where a box's edge or corner makes one), then the normal of the
    // contact that the move found makes (GJK's nearest points once moved a hair further),
    // which is the way out itself where that move is the shortest.
    for &(d, u, _) in scored.iter().take(4) {
        let (mut d, mut u) = (d, u);
        for _ in 0..4 {
            let mut step = 0.05;
            while step > 1e-8 {
                let (t1, t2) = tangents(u, planar);
                let ways: Vec<[f64; 3]> = match (t1, t2) {
                    (Some(t1), Some(t2)) => (0..8)
                        .map(|i| {
                            let a = std::f64::consts::FRAC_PI_4 * i as f64;
                            std::array::from_fn(|k| a.cos() * t1[k] + a.sin() * t2[k])
                        })
                        .collect(),
                    (Some(t1), None) => vec![t1, t1.map(|x| -x)],
                    _ => vec![],
                };
                let mut moved = false;
                for t in ways {
                    let Some(v) = unit(flat(std::array::from_fn(|k| u[k] + step * t[k]))) else {
                        continue;
                    };
                    let dv = overlap_along(a, b, v);
                    if dv < d {
                        (d, u) = (dv, v);
                        moved = true;
                    }
                }
                if !moved {
                    step *= 0.5;
                }
            }
            let Some(v) = contact_normal(a, b, u, d, planar) else {
                break;
            };
            let dv = overlap_along(a, b, v);
            if dv < d - 1e-12 {
                (d, u) = (dv, v);
            } else {
                break;
            }
        }
        if d < best.depth {
            best = Escape {
                depth: d,
                direction: u,
            };
        }
    }
    best
}

/// `a` moved along `u` a hair beyond `depth` (out of `b`): the unit direction from `b`'s
/// nearest point to `a`'s, the normal of the contact that move makes.
fn contact_normal(
    a: &dyn Convex,
    b: &dyn Convex,
    u: [f64; 3],
    depth: f64,
    planar: bool,
) -> Option<[f64; 3]> {
    struct Moved<'a> {
        body: &'a dyn Convex,
        by: [f64; 3],
    }
    impl Convex for Moved<'_> {
        fn support(&self, d: [f64; 3]) -> [f64; 3] {
            let p = self.body.support(d);
            std::array::from_fn(|k| p[k] + self.by[k])
        }
        fn sd(&self, p: [f64; 3]) -> f64 {
            self.body.sd(std::array::from_fn(|k| p[k] - self.by[k]))
        }
        fn samples(&self) -> Vec<[f64; 3]> {
            self.body
                .samples()
                .into_iter()
                .map(|p| std::array::from_fn(|k| p[k] + self.by[k]))
                .collect()
        }
    }
    let hair = 1e-3 * (1.0 + depth.abs());
    let moved = Moved {
        body: a,
        by: u.map(|x| x * (depth + hair)),
    };
    let s = clearance(&moved, b);
    if s.overlap {
        return None;
    }
    let n = sub(s.a, s.b);
    unit(if planar { [n[0], n[1], 0.0] } else { n })
}

/// Two unit vectors orthogonal to the unit `u` and to each other (one, in the xy-plane, when
/// `planar`).
fn tangents(u: [f64; 3], planar: bool) -> (Option<[f64; 3]>, Option<[f64; 3]>) {
    if planar {
        return (unit([-u[1], u[0], 0.0]), None);
    }
    let helper = if u[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let t1 = unit(cross(u, helper));
    let t2 = t1.and_then(|t| unit(cross(u, t)));
    (t1, t2)
}

/// The directions along which two solids' shortest separation often lies, for [`escape`]:
/// each solid's axes, the cross products of the axes of one with those of the other (the
/// edge directions of two boxes), the line between their centres and, for a cylinder, that
/// line across its axis.
pub fn solid_directions(a: &PreparedSolid, b: &PreparedSolid) -> Vec<[f64; 3]> {
    let col = |s: &PreparedSolid, j: usize| [s.rotation[0][j], s.rotation[1][j], s.rotation[2][j]];
    let mut out = Vec::new();
    for j in 0..3 {
        out.push(col(a, j));
        out.push(col(b, j));
        for k in 0..3 {
            out.push(cross(col(a, j), col(b, k)));
        }
    }
    let between = sub(a.centre, b.centre);
    out.push(between);
    for s in [a, b] {
        if let SolidKind::Cylinder { .. } = s.kind {
            let axis = col(s, 2);
            let along = dot(between, axis);
            out.push(std::array::from_fn(|k| between[k] - along * axis[k]));
        }
    }
    out
}
