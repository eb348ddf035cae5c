//! Distances between convex bodies (`robot_model::convex`, issue 11) against dense samplings of
//! both surfaces: a held cylinder against a box, a cylinder, an ellipsoid, a sphere, the torso
//! and the table.

use crate::Rng;
use robot_model::convex::{clearance, cylinder_above_plane, Ball, Convex, Shadow, TorsoSection};
use robot_model::{PreparedSolid, Robot, Solid, SolidKind};

/// Points of the surface of `s`, about `step` mm apart (at most).
fn surface(s: &PreparedSolid, step: f64) -> Vec<[f64; 3]> {
    let r = &s.rotation;
    let w = |l: [f64; 3]| -> [f64; 3] {
        std::array::from_fn(|i| s.centre[i] + r[i][0] * l[0] + r[i][1] * l[1] + r[i][2] * l[2])
    };
    let n = |len: f64| ((len / step).ceil() as usize).max(1);
    let mut out = Vec::new();
    match s.kind {
        SolidKind::Cylinder {
            radius,
            half_height,
        } => {
            let na = n(std::f64::consts::TAU * radius);
            let nz = n(2.0 * half_height);
            let nr = n(radius);
            for i in 0..na {
                let a = std::f64::consts::TAU * i as f64 / na as f64;
                for j in 0..=nz {
                    let z = -half_height + 2.0 * half_height * j as f64 / nz as f64;
                    out.push(w([radius * a.cos(), radius * a.sin(), z]));
                }
                for j in 0..nr {
                    let rho = radius * j as f64 / nr as f64;
                    for z in [-half_height, half_height] {
                        out.push(w([rho * a.cos(), rho * a.sin(), z]));
                    }
                }
            }
        }
        SolidKind::Box { half } => {
            for f in 0..3 {
                let (a, b) = ((f + 1) % 3, (f + 2) % 3);
                let (na, nb) = (n(2.0 * half[a]), n(2.0 * half[b]));
                for i in 0..=na {
                    for j in 0..=nb {
                        for sgn in [-1.0, 1.0] {
                            let mut l = [0.0; 3];
                            l[f] = sgn * half[f];
                            l[a] = -half[a] + 2.0 * half[a] * i as f64 / na as f64;
                            l[b] = -half[b] + 2.0 * half[b] * j as f64 / nb as f64;
                            out.push(w(l));
                        }
                    }
                }
            }
        }
        SolidKind::Ellipsoid { semi_axes: e } => {
            let big = e.iter().fold(0.0f64, |a, &b| a.max(b));
            let (na, nb) = (
                n(std::f64::consts::TAU * big),
                n(std::f64::consts::PI * big),
            );
            for i in 0..na {
                let a = std::f64::consts::TAU * i as f64 / na as f64;
                for j in 0..=nb {
                    let b = std::f64::consts::PI * j as f64 / nb as f64;
                    out.push(w([
                        e[0] * b.sin() * a.cos(),
                        e[1] * b.sin() * a.sin(),
                        e[2] * b.cos(),
                    ]));
                }
            }
        }
    }
    out
}

fn ball_surface(b: &Ball, step: f64) -> Vec<[f64; 3]> {
    let s = Solid::ellipsoid(b.centre, [b.radius; 3]).prepared();
    surface(&s, step)
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The smallest distance between two point sets.
fn sampled(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    let mut m = f64::INFINITY;
    for p in a {
        for q in b {
            m = m.min(dist(*p, *q));
        }
    }
    m
}

fn random_solid(rng: &mut Rng, kind: usize, centre: [f64; 3]) -> Solid {
    let kind = match kind {
        0 => SolidKind::Cylinder {
            radius: rng.uniform(20.0, 70.0),
            half_height: rng.uniform(20.0, 170.0),
        },
        1 => SolidKind::Box {
            half: std::array::from_fn(|_| rng.uniform(15.0, 120.0)),
        },
        _ => SolidKind::Ellipsoid {
            semi_axes: std::array::from_fn(|_| rng.uniform(15.0, 120.0)),
        },
    };
    Solid {
        kind,
        centre,
        euler: std::array::from_fn(|_| rng.uniform(-3.0, 3.0)),
    }
}

/// The held column (diameter 90, height 340) at a random pose.
fn column(rng: &mut Rng) -> PreparedSolid {
    Solid {
        kind: SolidKind::Cylinder {
            radius: 45.0,
            half_height: 170.0,
        },
        centre: [0.0; 3],
        euler: std::array::from_fn(|_| rng.uniform(-3.0, 3.0)),
    }
    .prepared()
}

/// Moves `b` along the line of the centres until GJK finds it `gap` mm from `a` (bisection on
/// the offset), so that the cases are near contact, where sampling is the sharpest judge.
fn placed(a: &PreparedSolid, b: &Solid, dir: [f64; 3], gap: f64) -> PreparedSolid {
    let at = |s: f64| {
        let mut c = b.clone();
        c.centre = std::array::from_fn(|i| a.centre[i] + s * dir[i]);
        c.prepared()
    };
    let (mut lo, mut hi) = (0.0, 2000.0);
    for _ in 0..80 {
        let m = 0.5 * (lo + hi);
        if clearance(a, &at(m)).clearance < gap {
            lo = m;
        } else {
            hi = m;
        }
    }
    at(hi)
}

fn unit(rng: &mut Rng) -> [f64; 3] {
    loop {
        let v: [f64; 3] = std::array::from_fn(|_| rng.uniform(-1.0, 1.0));
        let n = dist(v, [0.0; 3]);
        if n > 0.1 && n <= 1.0 {
            return v.map(|x| x / n);
        }
    }
}

#[test]
fn held_cylinder_distances_match_a_dense_sampling_of_both_surfaces() {
    let mut rng = Rng::new(11);
    let step = 1.5;
    for case in 0..9 {
        let a = column(&mut rng);
        let b = random_solid(&mut rng, case % 3, [0.0; 3]);
        let gap = rng.uniform(0.5, 40.0);
        let b = placed(&a, &b, unit(&mut rng), gap);
        let s = clearance(&a, &b);
        assert!(!s.overlap);
        // Points of both surfaces: the nearest pair is no nearer than the distance, and with
        // points 1.5 mm apart at most 1.5 mm farther (half a step on each surface).
        let (pa, pb) = (surface(&a, step), surface(&b, step));
        // The pairs near the nearest points (the nearest pair of samples is there; a subset
        // only makes the sampled distance larger, never smaller than the true one).
        let near = |v: &[[f64; 3]], c: [f64; 3]| -> Vec<[f64; 3]> {
            v.iter().copied().filter(|p| dist(*p, c) <= 40.0).collect()
        };
        let d = sampled(&near(&pa, s.a), &near(&pb, s.b));
        assert!(
            s.clearance <= d + 1e-9,
            "case {case}: {} > {d}",
            s.clearance
        );
        assert!(
            d - s.clearance <= step,
            "case {case}: {} far below {d}",
            s.clearance
        );
        // The exact point distances to each body: the distance is their minimum over the other
        // body's surface (within the sampling), and the witness points are on the bodies.
        let ea = pb
            .iter()
            .map(|q| a.signed_distance(*q))
            .fold(f64::INFINITY, f64::min);
        let eb = pa
            .iter()
            .map(|p| b.signed_distance(*p))
            .fold(f64::INFINITY, f64::min);
        for e in [ea, eb] {
            assert!(
                s.clearance <= e + 1e-9 && e - s.clearance <= step,
                "case {case}"
            );
        }
        assert!((dist(s.a, s.b) - s.clearance).abs() < 1e-6, "case {case}");
        assert!(
            a.signed_distance(s.a).abs() < 1e-6 && b.signed_distance(s.b).abs() < 1e-6,
            "case {case}"
        );
        // A sphere: the closed form, sd(c) - r.
        let ball = Ball {
            centre: std::array::from_fn(|i| s.b[i] + 7.0 * (s.b[i] - s.a[i]) / dist(s.a, s.b)),
            radius: 7.0,
        };
        let sb = clearance(&a, &ball);
        assert!(
            (sb.clearance - (a.signed_distance(ball.centre) - 7.0)).abs() < 1e-6,
            "case {case}"
        );
        let d = sampled(&near(&pa, sb.a), &ball_surface(&ball, 0.5));
        assert!(
            sb.clearance <= d + 1e-9 && d - sb.clearance <= step,
            "case {case}"
        );
    }
}

#[test]
fn overlaps_report_a_lower_bound_of_the_depth() {
    let mut rng = Rng::new(12);
    for case in 0..9 {
        let a = column(&mut rng);
        let b = random_solid(&mut rng, case % 3, [0.0; 3]);
        let depth = rng.uniform(1.0, 10.0);
        let dir = unit(&mut rng);
        // Touching, then moved `depth` mm towards the column along the line of the centres.
        let touching = placed(&a, &b, dir, 0.0);
        let mut deep = touching.clone();
        for i in 0..3 {
            deep.centre[i] -= depth * dir[i];
        }
        let s = clearance(&a, &deep);
        assert!(s.overlap && s.clearance < 0.0, "case {case}: {s:?}");
        // The penetration depth is at most the overlap of the supports in any direction,
        // h_A(u) + h_B(-u), and at most `depth` (moving B back by it separates them).
        let mut upper = depth;
        for _ in 0..2000 {
            let u = unit(&mut rng);
            let h = |c: &dyn Convex, d: [f64; 3]| {
                let p = c.support(d);
                p[0] * d[0] + p[1] * d[1] + p[2] * d[2]
            };
            upper = upper.min(h(&a, u) + h(&deep, u.map(|x| -x)));
        }
        assert!(
            -s.clearance <= upper + 1e-6,
            "case {case}: {} > {upper}",
            -s.clearance
        );
    }
}

#[test]
fn the_table_and_the_torso_against_a_held_cylinder() {
    let mut rng = Rng::new(13);
    let robot = Robot::aros();
    let torso = &robot.torso;
    for case in 0..10 {
        let a = column(&mut rng);
        let pa = surface(&a, 1.0);
        // The table: the lowest point of the surface, in closed form.
        let r = &a.rotation;
        let axis = [r[0][2], r[1][2], r[2][2]];
        let c = cylinder_above_plane(a.centre, axis, 45.0, 170.0, -600.0);
        let low = pa.iter().map(|p| p[2]).fold(f64::INFINITY, f64::min);
        assert!(
            c <= low + 600.0 + 1e-9 && low + 600.0 - c <= 0.05,
            "case {case}"
        );
        // The torso, an elliptic cylinder along z: the distance in the xy-plane between the
        // column's shadow and the ellipse.
        let mut moved = a.clone();
        let dir = unit(&mut rng);
        let xy = [dir[0], dir[1], 0.0];
        let n = dist(xy, [0.0; 3]).max(1e-3);
        let off = rng.uniform(300.0, 500.0);
        moved.centre = [
            torso.centre[0] + off * xy[0] / n,
            torso.centre[1] + off * xy[1] / n,
            rng.uniform(-200.0, 200.0),
        ];
        let s = clearance(&Shadow(&moved), &TorsoSection(torso));
        let section = TorsoSection(torso);
        let e = surface(&moved, 1.5)
            .iter()
            .map(|p| section.sd([p[0], p[1], 0.0]))
            .fold(f64::INFINITY, f64::min);
        if e > 0.0 {
            assert!(!s.overlap, "case {case}");
            assert!(
                s.clearance <= e + 1e-9 && e - s.clearance <= 1.5,
                "case {case}: {s:?} {e}"
            );
        } else {
            assert!(s.overlap && s.clearance <= 0.0, "case {case}");
            assert!(-s.clearance <= -e + 1e-9 + 1.5, "case {case}");
        }
    }
}

/// The shortest way out of an overlap (`convex::escape`, issue 24): exact for two boxes, an
/// upper bound of the penetration depth that separates them for any two solids, and no depth
/// for solids that touch.
#[test]
fn escape_finds_the_shortest_way_out_of_an_overlap() {
    use robot_model::convex::{escape, solid_directions};
    // The toy vehicle's nut (100 x 87 x 40) standing on the table inside the base plate
    // (500 x 500 x 30, on the table too): 30 mm up (and 75 mm along -x) gets it out.
    let base = Solid::cuboid([550.0, 25.0, -585.0], [250.0, 250.0, 15.0]).prepared();
    let nut = Solid::cuboid([775.0, 220.0, -580.0], [50.0, 43.5, 20.0]).prepared();
    let e = escape(&nut, &base, &solid_directions(&nut, &base), false);
    assert!((e.depth - 30.0).abs() < 1e-9, "{e:?}");
    assert!((e.direction[2] - 1.0).abs() < 1e-12, "{e:?}");
    let mut rng = Rng::new(24);
    for case in 0..12 {
        let a = random_solid(&mut rng, case % 3, [0.0; 3]).prepared();
        let b = random_solid(&mut rng, (case / 3) % 3, [0.0; 3]);
        let dir = unit(&mut rng);
        let touching = placed(&a, &b, dir, 0.0);
        // Touching: nothing to get out of (within the scene's tolerance of 0.001 mm).
        let e = escape(&touching, &a, &solid_directions(&touching, &a), false);
        assert!(e.depth <= 1e-3, "case {case}: touching, depth {}", e.depth);
        let depth = rng.uniform(1.0, 30.0);
        let mut deep = touching.clone();
        for i in 0..3 {
            deep.centre[i] -= depth * dir[i];
        }
        let s = clearance(&deep, &a);
        let e = escape(&deep, &a, &solid_directions(&deep, &a), false);
        // Between GJK's lower bound and the move that made the overlap.
        assert!(
            e.depth >= -s.clearance - 1e-6 && e.depth <= depth + 1e-6,
            "case {case}: {} not in [{}, {depth}]",
            e.depth,
            -s.clearance
        );
        // Its move separates them: a hair further and GJK finds them apart.
        let mut out = deep.clone();
        for i in 0..3 {
            out.centre[i] += (e.depth + 1e-3) * e.direction[i];
        }
        let after = clearance(&out, &a);
        assert!(
            !after.overlap && after.clearance > 0.0,
            "case {case}: {after:?}"
        );
    }
    // In the plane: a box's shadow 20 mm into the torso's ellipse from the front.
    let robot = Robot::aros();
    let t = &robot.torso;
    let front = t.centre[0] + t.semi_axes[0];
    let b = Solid::cuboid([front + 30.0, t.centre[1], -500.0], [50.0, 40.0, 20.0]).prepared();
    let e = escape(&Shadow(&b), &TorsoSection(t), &[], true);
    assert!((e.depth - 20.0).abs() < 1e-6, "{e:?}");
    assert!(
        (e.direction[0] - 1.0).abs() < 1e-9 && e.direction[2] == 0.0,
        "{e:?}"
    );
}
