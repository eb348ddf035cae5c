//! The check values of aros-facts.md, the paper's closed forms, the left arm through T.

use crate::{max_diff, rad, Rng};
use robot_model::{Arm, Robot};

const RIGHT_CHECK: [f64; 7] = [-137.5, -77.94, 106.59, -95.42, -43.28, -64.0, 47.97];
const LEFT_CHECK: [f64; 7] = [137.5, -77.94, -106.59, -95.42, 43.28, -64.0, 132.03];

fn with_hand(arm: [f64; 7]) -> [f64; 11] {
    let mut t = [0.0; 11];
    t[..7].copy_from_slice(&rad(arm));
    t
}

#[test]
fn right_arm_check_values_of_the_facts() {
    let robot = Robot::aros();
    let pose = robot.arm(Arm::Right).forward(&with_hand(RIGHT_CHECK));
    let tol = 1e-3;
    assert!(max_diff(pose.shoulder(), [0.0, -340.0, 0.0]) < 1e-12);
    let e = pose.elbow();
    assert!(max_diff(e, [-281.192, -421.485, -257.665]) < tol, "E {e:?}");
    let w = pose.wrist();
    assert!(max_diff(w, [1.725, -518.065, -482.401]) < tol, "W {w:?}");
    let h = pose.palm();
    assert!(max_diff(h, [221.926, -345.122, -483.783]) < tol, "H {h:?}");
    let z = pose.z7();
    // The facts print z7 to 5 decimals.
    assert!(max_diff(z, [0.78643, 0.61765, -0.00493]) < 1e-5, "z7 {z:?}");
}

#[test]
fn left_arm_check_value_of_the_facts() {
    let robot = Robot::aros();
    let pose = robot.arm(Arm::Left).forward(&with_hand(LEFT_CHECK));
    assert!(max_diff(pose.shoulder(), [0.0, 440.0, 0.0]) < 1e-12);
    let e = pose.elbow();
    assert!(
        max_diff(e, [-281.192, 521.485, -257.665]) < 1e-3,
        "E^L {e:?}"
    );
}

#[test]
fn home_postures_are_the_scene_values_in_radians() {
    let robot = Robot::aros();
    let home = robot.arm(Arm::Right).home();
    assert!((home[0] - (-137.5f64).to_radians()).abs() < 1e-15);
    assert!((home[10] - 69.96f64.to_radians()).abs() < 1e-15);
    let lo = robot.arm(Arm::Left).lower();
    let up = robot.arm(Arm::Left).upper();
    assert!((lo[6] - 90f64.to_radians()).abs() < 1e-15);
    assert!((up[6] - 330f64.to_radians()).abs() < 1e-15);
    assert!((up[8] - 140f64.to_radians()).abs() < 1e-15);
    assert!((up[7] - 180f64.to_radians()).abs() < 1e-15);
}

/// The paper's closed forms of section 2.1 (right arm), written out independently of the DH
/// product. (The printed H has `- c1 s2 Lh` where `Lu` is meant; here H = W + Lh z7.)
struct Closed {
    e: [f64; 3],
    w: [f64; 3],
    h: [f64; 3],
    x7: [f64; 3],
    y7: [f64; 3],
    z7: [f64; 3],
}

fn closed_forms(t: &[f64]) -> Closed {
    let (l1, lu, ll, lh) = (340.0, 390.0, 374.0, 280.0);
    let c: Vec<f64> = t.iter().map(|v| v.cos()).collect();
    let s: Vec<f64> = t.iter().map(|v| v.sin()).collect();
    let (c1, c2, c3, c4, c5, c6, c7) = (c[0], c[1], c[2], c[3], c[4], c[5], c[6]);
    let (s1, s2, s3, s4, s5, s6, s7) = (s[0], s[1], s[2], s[3], s[4], s[5], s[6]);
    let b1 = c1 * c2 * c3 - s1 * s3;
    let b2 = s1 * c2 * c3 + c1 * s3;
    let b3 = c1 * c2 * s3 + s1 * c3;
    let b4 = s1 * c2 * s3 - c1 * c3;
    let b5 = s2 * c3 * s4 - c2 * c4;
    let b6 = -s2 * c3 * c4 - c2 * s4;
    let d1 = b1 * c4 - c1 * s2 * s4;
    let d2 = -b1 * s4 - c1 * s2 * c4;
    let d3 = b2 * c4 - s1 * s2 * s4;
    let d4 = -b2 * s4 - s1 * s2 * c4;
    let d5 = b6 * c5 + s2 * s3 * s5;
    let d6 = b6 * s5 - s2 * s3 * c5;
    let e = [-c1 * s2 * lu, -c2 * lu - l1, -s1 * s2 * lu];
    let w = [d2 * ll + e[0], b5 * ll + e[1], d4 * ll + e[2]];
    let z7 = [
        -(d1 * c5 - b3 * s5) * s6 + d2 * c6,
        -d5 * s6 + b5 * c6,
        -(d3 * c5 - b4 * s5) * s6 + d4 * c6,
    ];
    let x7 = [
        ((d1 * c5 - b3 * s5) * c6 + d2 * s6) * c7 - (d1 * s5 + b3 * c5) * s7,
        (d5 * c6 + b5 * s6) * c7 - d6 * s7,
        ((d3 * c5 - b4 * s5) * c6 + d4 * s6) * c7 - (d3 * s5 + b4 * c5) * s7,
    ];
    let y7 = [
        -((d1 * c5 - b3 * s5) * c6 + d2 * s6) * s7 - (d1 * s5 + b3 * c5) * c7,
        -(d5 * c6 + b5 * s6) * s7 - d6 * c7,
        -((d3 * c5 - b4 * s5) * c6 + d4 * s6) * s7 - (d3 * s5 + b4 * c5) * c7,
    ];
    let h = std::array::from_fn(|i| w[i] + lh * z7[i]);
    Closed {
        e,
        w,
        h,
        x7,
        y7,
        z7,
    }
}

#[test]
fn closed_forms_of_the_paper_match_the_dh_product() {
    let robot = Robot::aros();
    let right = robot.arm(Arm::Right);
    let mut rng = Rng::new(7);
    for _ in 0..200 {
        let t = rng.posture(right);
        let pose = right.forward(&t);
        let cf = closed_forms(&t);
        assert!(max_diff(pose.elbow(), cf.e) < 1e-9);
        assert!(max_diff(pose.wrist(), cf.w) < 1e-9);
        assert!(max_diff(pose.palm(), cf.h) < 1e-9);
        assert!(max_diff(pose.x7(), cf.x7) < 1e-12);
        assert!(max_diff(pose.y7(), cf.y7) < 1e-12);
        assert!(max_diff(pose.z7(), cf.z7) < 1e-12);
    }
}

#[test]
fn left_arm_is_the_right_chain_premultiplied_by_t() {
    let robot = Robot::aros();
    let (right, left) = (robot.arm(Arm::Right), robot.arm(Arm::Left));
    let t_of = |p: [f64; 3]| [p[0], 100.0 - p[1], -p[2]];
    let r_of = |v: [f64; 3]| [v[0], -v[1], -v[2]];
    let mut rng = Rng::new(11);
    for _ in 0..100 {
        // Any angles: the chains are the same, only the base differs.
        let t: [f64; 11] = std::array::from_fn(|_| rng.uniform(-3.0, 3.0));
        let pr = right.forward(&t);
        let pl = left.forward(&t);
        for i in 0..8 {
            assert!(max_diff(pl.frames[i].p, t_of(pr.frames[i].p)) < 1e-9);
            assert!(max_diff(pl.frames[i].x, r_of(pr.frames[i].x)) < 1e-12);
            assert!(max_diff(pl.frames[i].z, r_of(pr.frames[i].z)) < 1e-12);
        }
        for k in 0..15 {
            assert!(max_diff(pl.spheres[k], t_of(pr.spheres[k])) < 1e-9);
        }
    }
}

#[test]
fn frames_are_orthonormal_and_spheres_match_forward() {
    let robot = Robot::aros();
    let mut rng = Rng::new(5);
    for arm in Arm::BOTH {
        let model = robot.arm(arm);
        for _ in 0..50 {
            let t = rng.posture(model);
            let pose = model.forward(&t);
            let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
            let all = pose.frames.iter().chain(pose.fingers.iter().flatten());
            for f in all {
                assert!((dot(f.x, f.x) - 1.0).abs() < 1e-12);
                assert!(dot(f.x, f.y).abs() < 1e-12 && dot(f.y, f.z).abs() < 1e-12);
                let cross = [
                    f.x[1] * f.y[2] - f.x[2] * f.y[1],
                    f.x[2] * f.y[0] - f.x[0] * f.y[2],
                    f.x[0] * f.y[1] - f.x[1] * f.y[0],
                ];
                assert!(max_diff(cross, f.z) < 1e-12, "right-handed");
            }
            let c = model.sphere_centres(&t);
            for k in 0..15 {
                assert!(max_diff(c[k], pose.spheres[k]) < 1e-12, "sphere {k}");
            }
            // Sphere placement of the facts.
            let (s, e, w, h) = (pose.shoulder(), pose.elbow(), pose.wrist(), pose.palm());
            let mid = |a: [f64; 3], b: [f64; 3], f: f64| {
                std::array::from_fn(|i| a[i] + f * (b[i] - a[i]))
            };
            assert!(max_diff(c[0], mid(s, e, 0.5)) < 1e-12);
            assert!(max_diff(c[2], mid(e, w, 0.5)) < 1e-12);
            assert!(max_diff(c[4], mid(w, h, 0.45)) < 1e-12);
            assert!(max_diff(c[5], mid(w, h, 0.75)) < 1e-12);
            for k in 0..3 {
                assert_eq!(c[6 + k], pose.fingers[k][1].p);
                assert_eq!(c[9 + k], pose.fingers[k][2].p);
                assert!(max_diff(c[12 + k], pose.fingertip(k)) < 1e-9);
            }
        }
    }
}

#[test]
fn sphere_radii_follow_the_facts() {
    let r = Robot::aros().arm(Arm::Right).sphere_radii();
    let want = [
        75.0, 70.0, 65.0, 60.0, 55.5, 52.5, 25.0, 25.0, 25.0, 20.0, 20.0, 20.0, 5.0, 5.0, 5.0,
    ];
    for k in 0..15 {
        assert!(
            (r[k] - want[k]).abs() < 1e-12,
            "sphere {k}: {} vs {}",
            r[k],
            want[k]
        );
    }
}

#[test]
fn carried_column_spheres_follow_the_hand() {
    use robot_model::CarriedObject;
    let robot = Robot::aros();
    let right = robot.arm(Arm::Right);
    let d_ho = robot
        .hand
        .d_ho(robot.hand.grip_theta_from_diameter(90.0).unwrap());
    let column =
        CarriedObject::covering(90.0, 340.0, 5, [-90.0, 0.0, d_ho], [1.0, 0.0, 0.0]).unwrap();
    // 4 spheres cover the column with the smallest largest excess (19.4 mm beyond a cap;
    // 3 give 27.3 mm beside the side, 5 give 22.4 mm beyond a cap).
    assert_eq!(column.count, 4);
    assert!((column.radius - 45f64.hypot(42.5)).abs() < 1e-12);
    assert!(matches!(
        column.shape,
        robot_model::HeldShape::Cylinder { radius, .. } if radius == 45.0
    ));
    let pose = right.forward(&right.home());
    let c = column.sphere_centres(&pose.frames[7]);
    assert_eq!(c.len(), 4);
    // The centres are 42.5 and 127.5 mm either side of the column's centre,
    // H - 90 x7 + d_HO z7, along x7.
    let (h, x7, z7) = (pose.palm(), pose.x7(), pose.z7());
    let centre: [f64; 3] = std::array::from_fn(|i| h[i] - 90.0 * x7[i] + d_ho * z7[i]);
    for (k, s) in [-127.5, -42.5, 42.5, 127.5].into_iter().enumerate() {
        let want: [f64; 3] = std::array::from_fn(|i| centre[i] + s * x7[i]);
        assert!(max_diff(c[k], want) < 1e-9);
    }
    // The spheres contain the cylinder: every point of a dense sample of its surface is in
    // one of them; and no point of the spheres is farther from it than the largest excess.
    let solid = column.solid(&pose.frames[7]);
    let e = column.largest_excess();
    for i in 0..=68 {
        for j in 0..36 {
            let a = std::f64::consts::TAU * j as f64 / 36.0;
            let z = -170.0 + 5.0 * i as f64;
            for rho in [0.0, 22.5, 45.0] {
                let local = [-90.0 + z, rho * a.cos(), d_ho + rho * a.sin()];
                let p = pose.frames[7].apply_f64(local);
                assert!(c
                    .iter()
                    .any(|q| max_diff_norm(*q, p) <= column.radius + 1e-9));
            }
            for q in &c {
                let dir = [
                    a.cos() * (z / 170.0 * 3.0).sin(),
                    a.sin(),
                    (z / 170.0 * 3.0).cos(),
                ];
                let n = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
                let p: [f64; 3] = std::array::from_fn(|k| q[k] + column.radius * dir[k] / n);
                assert!(solid.signed_distance(p) <= e + 1e-9);
            }
        }
    }
    assert!(CarriedObject::cylinder(90.0, 340.0, 0, [0.0; 3], [1.0, 0.0, 0.0]).is_err());
    assert!(CarriedObject::cylinder(-1.0, 340.0, 5, [0.0; 3], [1.0, 0.0, 0.0]).is_err());
    assert!(CarriedObject::cylinder(90.0, 340.0, 5, [0.0; 3], [0.0; 3]).is_err());
}

/// A held box (issue 16): its grid of spheres contains it, no point of the spheres is farther
/// from it than the largest excess, and its lowest point read back from the spheres' centres
/// is the exact one (against the lowest of its 8 corners) at many hand poses.
#[test]
fn carried_box_spheres_contain_it_and_give_its_lowest_point() {
    use robot_model::CarriedObject;
    let robot = Robot::aros();
    let right = robot.arm(Arm::Right);
    // The toy vehicle's base (500 x 500 x 30 mm), its z along z7 and x along x7, and a nut.
    for (half, axis, x_axis) in [
        ([250.0, 250.0, 15.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]),
        ([50.0, 43.5, 20.0], [0.3, 0.2, 0.9], [1.0, 0.0, 0.0]),
    ] {
        let held =
            CarriedObject::box_covering(half, 16, [0.0, -240.0, 100.0], axis, x_axis).unwrap();
        assert!(held.count <= 16 && held.has_lowest());
        let e = held.largest_excess();
        let local = held.local_solid();
        // Containment: a grid over the box (faces included) is inside the spheres.
        let c = held.local_centres();
        let steps = 12;
        for i in 0..=steps {
            for j in 0..=steps {
                for k in 0..=steps {
                    let f = |n: usize, a: usize| half[a] * (2.0 * n as f64 / steps as f64 - 1.0);
                    let l = [f(i, 0), f(j, 1), f(k, 2)];
                    let r = &local.rotation;
                    let p: [f64; 3] = std::array::from_fn(|m| {
                        local.centre[m] + r[m][0] * l[0] + r[m][1] * l[1] + r[m][2] * l[2]
                    });
                    assert!(c.iter().any(|q| max_diff_norm(*q, p) <= held.radius + 1e-9));
                }
            }
        }
        // No point of the spheres is farther than the excess: their outermost points along
        // many directions.
        for q in &c {
            for t in 0..50 {
                let a = t as f64 * 0.7;
                let dir = [
                    a.cos() * (1.3 * a).sin(),
                    a.sin() * (1.3 * a).sin(),
                    (1.3 * a).cos(),
                ];
                let p: [f64; 3] = std::array::from_fn(|k| q[k] + held.radius * dir[k]);
                assert!(local.signed_distance(p) <= e + 1e-9);
            }
        }
        // The lowest point from the spheres, against the corners, at postures along a sweep.
        for s in 0..20 {
            let mut q = right.home();
            for (j, v) in q.iter_mut().enumerate().take(7) {
                *v += 0.15 * ((s * (j + 1)) as f64).sin();
            }
            let f7 = right.forward(&q).frames[7];
            let w = held.solid(&f7);
            let lowest_corner = (0..8)
                .map(|m| {
                    let sg = |b: usize| if m >> b & 1 == 1 { 1.0 } else { -1.0 };
                    w.centre[2]
                        + (0..3)
                            .map(|a| sg(a) * half[a] * w.rotation[2][a])
                            .sum::<f64>()
                })
                .fold(f64::INFINITY, f64::min);
            let p = held.sphere_centres(&f7);
            let exact = held.lowest(&p, 0.0);
            assert!(
                (exact - lowest_corner).abs() < 1e-9,
                "{exact} {lowest_corner}"
            );
            assert!((robot_model::convex::lowest_point(&w)[2] - lowest_corner).abs() < 1e-9);
            // Smoothed: never above the exact lowest point, at most e * slack below it.
            let smooth = held.lowest(&p, 1e-3);
            assert!(smooth <= exact + 1e-12 && smooth >= exact - 1e-3 * held.lowest_slack());
        }
    }
    assert!(CarriedObject::boxed(
        [1.0, 1.0, 0.0],
        [1, 1, 1],
        [0.0; 3],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0]
    )
    .is_err());
    assert!(CarriedObject::boxed(
        [1.0; 3],
        [1, 0, 1],
        [0.0; 3],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0]
    )
    .is_err());
    assert!(CarriedObject::boxed(
        [1.0; 3],
        [1, 1, 1],
        [0.0; 3],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, 2.0]
    )
    .is_err());
}

fn max_diff_norm(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}
