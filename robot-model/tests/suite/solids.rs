//! The declared solids (issue 11): exact signed distances, checked against an independent
//! computation (the nearest of many points on the surface), derivatives against finite
//! differences in every region, and the cases an inscribed ellipsoid gets wrong.

use crate::Rng;
use autodiff::{check_block, BlockFn, CheckOptions, Scalar};
use robot_model::distance::point_ellipsoid;
use robot_model::{Ellipsoid, PreparedSolid, Solid, SolidKind};

/// The distance from `p` to the nearest of a dense sample of the surface of `s` (local frame),
/// an upper bound on the true distance that converges to it: the independent reference.
fn brute_force_distance(kind: SolidKind, p: [f64; 3]) -> f64 {
    let n = 400;
    let mut best = f64::INFINITY;
    let mut consider = |q: [f64; 3]| {
        let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
        best = best.min(d);
    };
    match kind {
        SolidKind::Cylinder {
            radius,
            half_height,
        } => {
            for i in 0..n {
                let a = std::f64::consts::TAU * i as f64 / n as f64;
                for j in 0..=n {
                    let z = -half_height + 2.0 * half_height * j as f64 / n as f64;
                    consider([radius * a.cos(), radius * a.sin(), z]);
                    let r = radius * j as f64 / n as f64;
                    consider([r * a.cos(), r * a.sin(), half_height]);
                    consider([r * a.cos(), r * a.sin(), -half_height]);
                }
            }
        }
        SolidKind::Box { half } => {
            for f in 0..3 {
                let (a, b) = ((f + 1) % 3, (f + 2) % 3);
                for sign in [-1.0, 1.0] {
                    for i in 0..=n {
                        for j in 0..=n {
                            let mut q = [0.0; 3];
                            q[f] = sign * half[f];
                            q[a] = -half[a] + 2.0 * half[a] * i as f64 / n as f64;
                            q[b] = -half[b] + 2.0 * half[b] * j as f64 / n as f64;
                            consider(q);
                        }
                    }
                }
            }
        }
        SolidKind::Ellipsoid { semi_axes: e } => {
            for i in 0..=n {
                let th = std::f64::consts::PI * i as f64 / n as f64;
                for j in 0..(2 * n) {
                    let ph = std::f64::consts::PI * j as f64 / n as f64;
                    consider([
                        e[0] * th.sin() * ph.cos(),
                        e[1] * th.sin() * ph.sin(),
                        e[2] * th.cos(),
                    ]);
                }
            }
        }
    }
    best
}

fn inside(kind: SolidKind, p: [f64; 3]) -> bool {
    match kind {
        SolidKind::Cylinder {
            radius,
            half_height,
        } => p[0].hypot(p[1]) < radius && p[2].abs() < half_height,
        SolidKind::Box { half } => (0..3).all(|i| p[i].abs() < half[i]),
        SolidKind::Ellipsoid { semi_axes: e } => {
            (0..3).map(|i| (p[i] / e[i]).powi(2)).sum::<f64>() < 1.0
        }
    }
}

const KINDS: [SolidKind; 3] = [
    SolidKind::Cylinder {
        radius: 45.0,
        half_height: 170.0,
    },
    SolidKind::Box {
        half: [50.0, 43.5, 20.0],
    },
    SolidKind::Ellipsoid {
        semi_axes: [60.0, 80.0, 150.0],
    },
];

#[test]
fn signed_distances_agree_with_a_dense_sample_of_the_surface() {
    let mut rng = Rng::new(41);
    for kind in KINDS {
        let s = Solid {
            kind,
            centre: [0.0; 3],
            euler: [0.0; 3],
        }
        .prepared();
        let reach = kind.bounding_radius() + 60.0;
        for _ in 0..40 {
            let p = [
                rng.uniform(-reach, reach),
                rng.uniform(-reach, reach),
                rng.uniform(-reach, reach),
            ];
            let d = s.signed_distance(p);
            let reference = brute_force_distance(kind, p);
            let signed = if inside(kind, p) {
                -reference
            } else {
                reference
            };
            // The sample's spacing is at most 2 pi 170 / 400 < 2.7 mm, so the nearest sample
            // point is within 1.4 mm of the nearest surface point: the error of the reference
            // is below 1.4^2 / (2 d) + rounding, well under 0.1 mm more than a few mm away.
            let slack = if reference > 5.0 { 0.25 } else { 1.5 };
            // The sample's nearest point is never nearer than the true nearest point.
            if inside(kind, p) {
                assert!(
                    d >= signed - 1e-9,
                    "{kind:?} at {p:?}: {d} below the sampled {signed}"
                );
            } else {
                assert!(
                    d <= signed + 1e-9,
                    "{kind:?} at {p:?}: {d} above the sampled {signed}"
                );
            }
            assert!(
                (d - signed).abs() <= slack,
                "{kind:?} at {p:?}: {d} against the sampled {signed}"
            );
        }
    }
}

#[test]
fn ellipsoid_distance_is_the_exact_one_of_the_checker() {
    let mut rng = Rng::new(42);
    let e = [60.0, 80.0, 150.0];
    let s = Solid::ellipsoid([0.0; 3], e).prepared();
    for _ in 0..200 {
        let p = [
            rng.uniform(-200.0, 200.0),
            rng.uniform(-200.0, 200.0),
            rng.uniform(-250.0, 250.0),
        ];
        let reference = point_ellipsoid(e, p).signed_distance;
        assert!((s.signed_distance(p) - reference).abs() < 1e-9);
        // The generic version (the planner's) too, off the medial axis.
        let g: f64 = s.sd(&p);
        if reference > -50.0 {
            assert!((g - reference).abs() < 1e-8, "{p:?}: {g} vs {reference}");
        } else {
            assert!(g < 0.0);
        }
    }
}

/// The rim of a column and the corner of a box: a sphere that the inscribed ellipsoid's
/// inflated row lets through, and that the exact row and distance do not.
#[test]
fn rim_and_corner_penetrations_that_an_inscribed_ellipsoid_misses_are_caught() {
    // The column of the toy-vehicle scene: diameter 90, height 340; a sphere of radius 5
    // (a fingertip) with 5 mm clearance, its centre 3 mm beyond the rim diagonally.
    let column = Solid::cylinder([0.0; 3], 45.0, 170.0).prepared();
    let inscribed = Ellipsoid::upright([0.0; 3], [45.0, 45.0, 170.0]);
    let d = 3.0 / 2f64.sqrt();
    let p = [45.0 + d, 0.0, 170.0 + d];
    assert!(
        inscribed.row(&p, 5.0, 5.0) < 0.0,
        "the inscribed ellipsoid accepts it"
    );
    assert!(inscribed.exact_clearance(p, 5.0) > 5.0);
    assert!(column.row(&p, 5.0, 5.0) > 0.0, "the exact row refuses it");
    assert!((column.exact_clearance(p, 5.0) - (3.0 - 5.0)).abs() < 1e-12);

    // A nut (100 x 87 x 40) and a sphere of radius 20 with its centre 10 mm off the corner.
    let nut = Solid::cuboid([0.0; 3], [50.0, 43.5, 20.0]).prepared();
    let inscribed = Ellipsoid::upright([0.0; 3], [50.0, 43.5, 20.0]);
    let u = 10.0 / 3f64.sqrt();
    let p = [50.0 + u, 43.5 + u, 20.0 + u];
    assert!(
        inscribed.row(&p, 20.0, 5.0) < 0.0,
        "the inscribed ellipsoid accepts it"
    );
    assert!(nut.row(&p, 20.0, 5.0) > 0.0);
    assert!((nut.exact_clearance(p, 20.0) + 10.0).abs() < 1e-12);
}

/// `p` (3) -> the signed distance to `s`, for the derivative checker.
struct Sd(PreparedSolid);

impl BlockFn for Sd {
    fn eval<S: Scalar>(&self, x: &[S], out: &mut [S]) {
        out[0] = self.0.sd(&[x[0], x[1], x[2]]);
    }
}

#[test]
fn signed_distance_derivatives_match_finite_differences_in_every_region() {
    let opts = CheckOptions::default();
    let rotated = |kind| {
        Solid {
            kind,
            centre: [500.0, -200.0, -450.0],
            euler: [0.4, -0.3, 0.8],
        }
        .prepared()
    };
    // Points in the solids' own axes, each well inside one region: a side, a cap or face, a
    // rim or edge, a corner, inside.
    let cases: [(SolidKind, Vec<[f64; 3]>); 3] = [
        (
            KINDS[0],
            vec![
                [60.0, 20.0, 30.0],
                [10.0, -15.0, 200.0],
                [60.0, 30.0, -190.0],
                [10.0, 5.0, 40.0],
            ],
        ),
        (
            KINDS[1],
            vec![
                [70.0, 10.0, 5.0],
                [70.0, 60.0, -3.0],
                [-65.0, 55.0, 30.0],
                [10.0, 5.0, 2.0],
            ],
        ),
        (
            KINDS[2],
            vec![
                [90.0, 10.0, 30.0],
                [-20.0, 50.0, -160.0],
                [10.0, 20.0, 30.0],
            ],
        ),
    ];
    for (kind, points) in cases {
        let s = rotated(kind);
        for q in points {
            // Back to W: p = C + R q.
            let r = &s.rotation;
            let p: Vec<f64> = (0..3)
                .map(|i| s.centre[i] + r[i][0] * q[0] + r[i][1] * q[1] + r[i][2] * q[2])
                .collect();
            let c = check_block(&Sd(s.clone()), 1, &p, &[1.0], &opts);
            assert!(c.passed, "{kind:?} at {q:?}: {c:?}");
        }
    }
}
