//! Euler angles, the rows, and the exact distance against brute-force sampling.

use crate::{max_diff, Rng};
use robot_model::distance::point_ellipsoid;
use robot_model::{
    euler_rotation, sphere_pair_row, sphere_pair_row_squared, z_axis_from_euler, Ellipsoid, Robot,
};

#[test]
fn euler_rotation_is_rz_ry_rx_and_its_z_is_z_tar() {
    let mut rng = Rng::new(1);
    for _ in 0..50 {
        let (phi, psi, gamma) = (
            rng.uniform(-3.0, 3.0),
            rng.uniform(-3.0, 3.0),
            rng.uniform(-3.0, 3.0),
        );
        let r = euler_rotation(phi, psi, gamma);
        let mul = |a: [[f64; 3]; 3], b: [[f64; 3]; 3]| -> [[f64; 3]; 3] {
            std::array::from_fn(|i| {
                std::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum())
            })
        };
        let (c, s) = (phi.cos(), phi.sin());
        let rz = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
        let (c, s) = (psi.cos(), psi.sin());
        let ry = [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]];
        let (c, s) = (gamma.cos(), gamma.sin());
        let rx = [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]];
        let want = mul(mul(rz, ry), rx);
        for i in 0..3 {
            assert!(max_diff(r[i], want[i]) < 1e-14);
        }
        // The paper's z_tar, as printed.
        let (sf, cf, sp, cp, sg, cg) = (
            phi.sin(),
            phi.cos(),
            psi.sin(),
            psi.cos(),
            gamma.sin(),
            gamma.cos(),
        );
        let z_tar = [sf * sg + cf * sp * cg, -cf * sg + sp * sf * cg, cp * cg];
        assert!(max_diff(z_axis_from_euler(phi, psi, gamma), z_tar) < 1e-15);
        assert!(max_diff([r[0][2], r[1][2], r[2][2]], z_tar) < 1e-14);
    }
}

#[test]
fn obstacle_row_uses_r_a_r_transpose() {
    // A long ellipsoid turned 90 degrees about z: its long axis (x) now along W's y.
    let e = Ellipsoid {
        centre: [0.0; 3],
        semi_axes: [200.0, 20.0, 20.0],
        euler: [std::f64::consts::FRAC_PI_2, 0.0, 0.0],
    };
    // On the inflated surface along W's y: row 0; along W's x the point is far outside.
    assert!(e.row(&[0.0f64, 210.0, 0.0], 5.0, 5.0).abs() < 1e-12);
    assert!(e.row(&[0.0f64, 100.0, 0.0], 5.0, 5.0) > 0.0);
    assert!(e.row(&[100.0f64, 0.0, 0.0], 5.0, 5.0) < 0.0);
}

#[test]
fn torso_table_and_pair_rows() {
    let robot = Robot::aros();
    let t = &robot.torso;
    // On the inflated ellipse: zero.
    assert!(t.row(&[78.0f64 + 10.0, 50.0, 123.0], 10.0).abs() < 1e-12);
    assert!(t.row(&[0.0f64, 50.0 + 253.0 + 10.0, 0.0], 10.0).abs() < 1e-12);
    assert!(robot_model::table_row(&[0.0f64, 0.0, -595.0], 5.0, robot.table_height).abs() < 1e-12);
    let (p, q) = ([1.0f64, 2.0, 3.0], [4.0, 6.0, 3.0]);
    assert!((sphere_pair_row(&p, 2.0, &q, 1.0) - (-2.0)).abs() < 1e-12);
    assert!((sphere_pair_row_squared(&p, 2.0, &q, 1.0) - (9.0 - 25.0)).abs() < 1e-12);
}

/// Brute force: the closest of a dense grid of surface points.
fn sampled_distance(e: &Ellipsoid, p: [f64; 3], n: usize) -> f64 {
    let r = e.rotation();
    let mut best = f64::INFINITY;
    for i in 0..=n {
        let v = std::f64::consts::PI * i as f64 / n as f64;
        for j in 0..2 * n {
            let u = std::f64::consts::PI * j as f64 / n as f64;
            let l = [
                e.semi_axes[0] * u.cos() * v.sin(),
                e.semi_axes[1] * u.sin() * v.sin(),
                e.semi_axes[2] * v.cos(),
            ];
            let w: [f64; 3] =
                std::array::from_fn(|a| e.centre[a] + (0..3).map(|b| r[a][b] * l[b]).sum::<f64>());
            let d = ((w[0] - p[0]).powi(2) + (w[1] - p[1]).powi(2) + (w[2] - p[2]).powi(2)).sqrt();
            best = best.min(d);
        }
    }
    best
}

#[test]
fn exact_clearance_matches_brute_force_sampling() {
    let mut rng = Rng::new(17);
    let shapes = [
        Ellipsoid::upright([430.0, -620.0, -430.0], [45.0, 45.0, 170.0]),
        Ellipsoid {
            centre: [100.0, 50.0, -20.0],
            semi_axes: [120.0, 60.0, 30.0],
            euler: [0.7, -0.4, 1.2],
        },
        Ellipsoid {
            centre: [0.0; 3],
            semi_axes: [50.0, 50.0, 50.0],
            euler: [0.0; 3],
        },
    ];
    for e in &shapes {
        for case in 0..12 {
            // Outside at various distances, and inside (the last few).
            let scale = if case < 9 {
                rng.uniform(1.02, 3.0)
            } else {
                rng.uniform(0.1, 0.95)
            };
            let dir = [
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
            ];
            let n = (dir[0].powi(2) + dir[1].powi(2) + dir[2].powi(2)).sqrt();
            let r = e.rotation();
            let l: [f64; 3] = std::array::from_fn(|i| dir[i] / n * e.semi_axes[i] * scale);
            let p: [f64; 3] =
                std::array::from_fn(|a| e.centre[a] + (0..3).map(|b| r[a][b] * l[b]).sum::<f64>());
            let radius = 10.0;
            let exact = e.exact_clearance(p, radius);
            let brute = sampled_distance(e, p, 600);
            let signed = if case < 9 { brute } else { -brute };
            assert!(
                (signed - radius - exact).abs() < 0.05,
                "case {case}: exact {exact}, sampled {}",
                signed - radius
            );
            if case < 9 {
                assert!(
                    brute + 1e-9 >= exact + radius,
                    "a sample closer than the exact point"
                );
            }
        }
    }
}

#[test]
fn closest_point_is_on_the_surface_including_degenerate_cases() {
    let e = [100.0, 60.0, 30.0];
    let points = [
        [0.0, 0.0, 0.0],  // the centre: depth 30 along z
        [50.0, 0.0, 0.0], // inside, on the plane of the smallest axis
        [20.0, 10.0, 0.0],
        [0.0, 0.0, 100.0], // outside on an axis
        [300.0, -200.0, 0.0],
        [-80.0, 40.0, -25.0],
    ];
    for y in points {
        let s = point_ellipsoid(e, y);
        let on: f64 = (0..3).map(|i| (s.point[i] / e[i]).powi(2)).sum();
        assert!((on - 1.0).abs() < 1e-9, "{y:?}: {on}");
        let d = (0..3)
            .map(|i| (s.point[i] - y[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!((d - s.signed_distance.abs()).abs() < 1e-9);
        let ell = Ellipsoid::upright([0.0; 3], e);
        let brute = sampled_distance(&ell, y, 500);
        assert!(
            (brute - s.signed_distance.abs()).abs() < 0.05,
            "{y:?}: {brute} vs {}",
            s.signed_distance
        );
    }
    assert!((point_ellipsoid(e, [0.0; 3]).signed_distance + 30.0).abs() < 1e-12);
}

/// The facts' warning: where the inflated-ellipsoid row with 5 mm clearance is active (zero),
/// the exact clearance can be well under 5 mm, here even negative (the sphere dips 2.2 mm
/// into the column).
#[test]
fn the_paper_row_is_not_a_distance() {
    let column = Ellipsoid::upright([0.0; 3], [45.0, 45.0, 170.0]);
    let (radius, eps) = (60.0, 5.0);
    let a = [45.0 + radius + eps, 170.0 + radius + eps];
    let t = 50f64.to_radians();
    let p = [a[0] * t.cos(), 0.0, a[1] * t.sin()];
    assert!(column.row(&p, radius, eps).abs() < 1e-12);
    let exact = column.exact_clearance(p, radius);
    assert!(exact < -2.0 && exact > -2.5, "exact clearance {exact}");
}
