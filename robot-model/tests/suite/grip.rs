//! The grip equation: round trip, errors, and agreement with the finger chains.

use crate::max_diff;
use robot_model::{Arm, GripError, Robot};

#[test]
fn theta_from_aperture_and_back() {
    let hand = Robot::aros().hand;
    let [lo, hi] = hand.grip_range();
    assert_eq!(lo, 0.0);
    assert!(
        (hi.to_degrees() - 127.1).abs() < 0.05,
        "{}",
        hi.to_degrees()
    );
    // theta is well conditioned away from the flat end of the range.
    for i in 0..=95 {
        let theta = lo + (hi - lo) * i as f64 / 100.0;
        let d = hand.aperture_from_theta(theta);
        if d <= 0.0 {
            continue; // fingertips crossed: no object
        }
        let back = hand.grip_theta_from_diameter(d).unwrap();
        assert!((back - theta).abs() < 1e-8, "theta {theta}: got {back}");
    }
    let (dmin, dmax) = (1.0, hand.aperture_from_theta(lo));
    for i in 0..=100 {
        let d = dmin + (dmax - dmin) * i as f64 / 100.0;
        let theta = hand.grip_theta_from_diameter(d).unwrap();
        assert!((hand.aperture_from_theta(theta) - d).abs() < 1e-8);
    }
}

#[test]
fn grip_errors_are_clear() {
    let hand = Robot::aros().hand;
    match hand.grip_theta_from_diameter(300.0) {
        Err(GripError::TooWide {
            d_obj,
            max_aperture,
        }) => {
            assert_eq!(d_obj, 300.0);
            assert!((max_aperture - 285.73).abs() < 0.01, "{max_aperture}");
        }
        other => panic!("{other:?}"),
    }
    for bad in [f64::NAN, 0.0, -3.0, f64::INFINITY] {
        assert!(matches!(
            hand.grip_theta_from_diameter(bad),
            Err(GripError::InvalidDiameter { .. })
        ));
    }
    // A hand whose flexion stops at 60 degrees cannot close on a 50 mm object.
    let mut stiff = hand.clone();
    stiff.flexion_limits[1] = 60f64.to_radians();
    match stiff.grip_theta_from_diameter(50.0) {
        Err(GripError::TooNarrow { min_aperture, .. }) => {
            let want = stiff.aperture_from_theta(60f64.to_radians());
            assert!((min_aperture - want).abs() < 1e-12);
            assert!(min_aperture > 50.0);
        }
        other => panic!("{other:?}"),
    }
    let msg = hand
        .grip_theta_from_diameter(300.0)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("wider than the hand opens"), "{msg}");
}

/// The grip equation and d_HO are the fingertips' coordinates in the hand frame: finger 3
/// (r = 0) at (0, -aperture / 2, d_HO), fingers 1, 2 at (-+Aw, aperture / 2, d_HO) when the
/// spread is zero.
#[test]
fn grip_equation_agrees_with_the_finger_chains() {
    let robot = Robot::aros();
    let right = robot.arm(Arm::Right);
    let hand = &robot.hand;
    let theta = hand.grip_theta_from_diameter(90.0).unwrap();
    let mut t = right.home();
    t[7] = 0.0;
    t[8..].fill(theta);
    let pose = right.forward(&t);
    let f7 = pose.frames[7];
    let local = |p: [f64; 3]| -> [f64; 3] {
        let d = [p[0] - f7.p[0], p[1] - f7.p[1], p[2] - f7.p[2]];
        let dot = |a: [f64; 3]| a[0] * d[0] + a[1] * d[1] + a[2] * d[2];
        [dot(f7.x), dot(f7.y), dot(f7.z)]
    };
    let dho = hand.d_ho(theta);
    assert!(max_diff(local(pose.fingertip(2)), [0.0, -45.0, dho]) < 1e-9);
    assert!(max_diff(local(pose.fingertip(0)), [-25.0, 45.0, dho]) < 1e-9);
    assert!(max_diff(local(pose.fingertip(1)), [25.0, 45.0, dho]) < 1e-9);
}
