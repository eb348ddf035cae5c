//! The joint trajectory of the paper's eqs. (3) to (5): a direct minimum-jerk movement from the
//! start to the final posture, plus a back-and-forth movement to the bounce posture and back.

use autodiff::Scalar;

/// Timing of one movement: duration `td` (s) and the normalised time `tb` in (0, 1) at which
/// the bounce posture is applied. The paper uses `td = 1`, `tb = 0.5` (section 3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timing {
    /// Movement duration T_d (s).
    pub td: f64,
    /// Bounce time t_b in (0, 1).
    pub tb: f64,
}

impl Default for Timing {
    fn default() -> Self {
        Self { td: 1.0, tb: 0.5 }
    }
}

/// The minimum-jerk profile `10 tau^3 - 15 tau^4 + 6 tau^5` of eq. (4).
pub fn direct(tau: f64) -> f64 {
    tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau))
}

/// The back-and-forth profile `sin^2(pi tau^v)`, `v = -ln 2 / ln t_b`, of eq. (5): 0 at both
/// ends, 1 at `tau = t_b`.
///
/// ```
/// let b = tasks::motion::trajectory::bounce(0.5, 0.5);
/// assert!((b - 1.0).abs() < 1e-15);
/// assert!(tasks::motion::trajectory::bounce(1.0, 0.5).abs() < 1e-15);
/// ```
pub fn bounce(tau: f64, tb: f64) -> f64 {
    // Exactly 0 at both ends (sin^2(pi) is 1.5e-32 in floating point), so that a movement ends
    // exactly at its final posture.
    if tau <= 0.0 || tau >= 1.0 {
        return 0.0;
    }
    let v = -std::f64::consts::LN_2 / tb.ln();
    let s = (std::f64::consts::PI * tau.powf(v)).sin();
    s * s
}

/// Velocity profiles (derivatives in tau) of [`direct`] and [`bounce`], for the reports.
pub fn direct_rate(tau: f64) -> f64 {
    30.0 * tau * tau * (1.0 - tau) * (1.0 - tau)
}

/// `d/dtau sin^2(pi tau^v) = pi v tau^(v-1) sin(2 pi tau^v)`.
pub fn bounce_rate(tau: f64, tb: f64) -> f64 {
    if tau <= 0.0 {
        return 0.0;
    }
    let v = -std::f64::consts::LN_2 / tb.ln();
    std::f64::consts::PI * v * tau.powf(v - 1.0) * (2.0 * std::f64::consts::PI * tau.powf(v)).sin()
}

/// One joint's angle at `tau`: `theta0 + (thetaf - theta0) direct(tau) + (thetab - theta0)
/// bounce(tau)`, generic in the bounce posture.
#[inline]
pub fn joint_at<S: Scalar>(theta0: f64, thetaf: f64, thetab: S, g: f64, b: f64) -> S {
    (thetab - theta0) * b + (theta0 + (thetaf - theta0) * g)
}

/// The normalised sample times `tau_i = i / n_t`, `i = 0..=n_t`.
pub fn samples(n_t: usize) -> Vec<f64> {
    (0..=n_t).map(|i| i as f64 / n_t as f64).collect()
}

/// The whole trajectory (plain numbers) sampled at `taus`: one 11-vector per sample.
pub fn sample_postures(
    theta0: &[f64; 11],
    thetaf: &[f64; 11],
    thetab: &[f64; 11],
    tb: f64,
    taus: &[f64],
) -> Vec<[f64; 11]> {
    taus.iter()
        .map(|&t| {
            let (g, b) = (direct(t), bounce(t, tb));
            std::array::from_fn(|j| joint_at(theta0[j], thetaf[j], thetab[j], g, b))
        })
        .collect()
}
