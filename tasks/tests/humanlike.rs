//! Human-likeness measures on synthetic movements.
#![allow(clippy::unwrap_used)]

mod common;

use common::plan;
use robot_model::Robot;
use tasks::report::humanlike::{humanlike, normalised_jerk, peaks};

#[test]
fn a_direct_movement_is_bell_shaped_and_synchronous() {
    let h = humanlike(&plan([-0.3, 0.0, 0.0, -0.3], None), &Robot::aros()).unwrap();
    println!("{}", h[0]);
    assert_eq!(h[0].peaks, 1);
    // Joint space is symmetric in time; the hand speed nearly so.
    assert!(
        (h[0].main_peak_tau - 0.5).abs() < 0.03,
        "{}",
        h[0].main_peak_tau
    );
    assert_eq!(h[0].moving_joints, 2);
    assert!(h[0].start_spread < 1e-3 && h[0].stop_spread < 1e-3);
    assert!(h[0].normalised_jerk.is_finite() && h[0].normalised_jerk > 10.0);
    assert!(serde_json::to_string(&h[0])
        .unwrap()
        .contains("normalised_jerk"));
}

#[test]
fn a_strong_bounce_is_biphasic_and_less_synchronous() {
    let p = plan([-0.3, 0.0, 0.0, -0.3], Some([-0.6, 0.5, 0.0, -0.6]));
    let h = humanlike(&p, &Robot::aros()).unwrap();
    println!("{}", h[0]);
    assert_eq!(h[0].peaks, 2);
    assert!(h[0].peak_taus[0] < 0.5 && h[0].peak_taus[1] > 0.5);
    assert_eq!(h[0].moving_joints, 3);
    // A bounce of one joint only: it starts earlier than the joints moving directly.
    let p = plan([-0.3, 0.0, 0.0, -0.3], Some([0.0, 0.5, 0.0, 0.0]));
    let h = humanlike(&p, &Robot::aros()).unwrap();
    println!("{}", h[0]);
    assert!(h[0].start_spread > 0.02, "{}", h[0].start_spread);
}

#[test]
fn the_normalised_jerk_of_minimum_jerk_matches_its_closed_form() {
    // x(t) = 10t^3 - 15t^4 + 6t^5 over unit time and length: integral of jerk^2 = 720, so the
    // normalised jerk is sqrt(0.5 * 720) = sqrt(360).
    let n = 2000;
    let dt = 1.0 / n as f64;
    let x: Vec<[f64; 3]> = (0..=n)
        .map(|i| [tasks::motion::trajectory::direct(i as f64 * dt), 0.0, 0.0])
        .collect();
    let nj = normalised_jerk(&x, dt);
    assert!((nj - 360f64.sqrt()).abs() < 0.005 * 360f64.sqrt(), "{nj}");
    // Scale invariant: ten times longer and twice slower.
    let y: Vec<[f64; 3]> = x.iter().map(|p| [0.0, 10.0 * p[0], 0.0]).collect();
    let nj2 = normalised_jerk(&y, 2.0 * dt);
    assert!((nj2 - nj).abs() < 1e-9 * nj);
}

#[test]
fn peaks_are_local_maxima_above_a_tenth_of_the_maximum() {
    let v = [0.0, 0.05, 0.01, 1.0, 0.5, 0.8, 0.8, 0.2, 0.0];
    assert_eq!(peaks(&v, 0.1), vec![3, 5]);
    assert!(peaks(&[0.0; 5], 0.1).is_empty());
}
