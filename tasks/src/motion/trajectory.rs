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

/// Uniform grid points per span of [`bounce_range`] (a planning interval and a half), besides
/// the points that crowd towards an end of the movement and the refinement of every local
/// extremum on them. A choice of this project.
pub const RANGE_GRID: usize = 32;

/// Points of [`bounce_range`]'s grid that crowd towards an end of the movement (`tau = 0` or
/// 1), at `2^-k` of the first grid step, `k = 1..=RANGE_CROWD`: the quotient it maximises
/// varies fastest there, where `b` vanishes (its numerator and `b` are computed without
/// cancellation there: [`sup_quotient`]).
const RANGE_CROWD: usize = 40;

/// Golden-section steps of [`bounce_range`]'s refinement of a local extremum: the bracket of
/// two grid steps shrinks by `0.618^80`, to rounding.
const RANGE_REFINE: usize = 80;

/// The bounce postures of one joint for which its path keeps within `[lo, hi]` on the span
/// `[s0, s1]` of the normalised time (`0 <= s0 < s1 <= 1`), as the range of
/// `c = thetab - theta0` (rad): the joint follows eq. (3), `theta(tau) = theta0 + a g(tau) +
/// c b(tau)` with `a = thetaf - theta0`, `g` = [`direct`], `b` = [`bounce`] (`tb`), and `b > 0`
/// inside the movement, so `theta(tau) >= lo` for every `tau` of the span if and only if `c >=
/// sup (lo - theta0 - a g) / b` over it, and `theta <= hi` if and only if `c <= inf (hi -
/// theta0 - a g) / b`. The extrema are searched on a grid ([`RANGE_GRID`] points, crowded
/// towards `tau = 0` and 1) and every local one is refined by golden sections; at `tau = 0`
/// and 1, where `b` vanishes, the quotient's limit is exact (`+-inf` when the end posture is
/// outside `[lo, hi]`, else the limit of `-a g / b`, resp. `a (1 - g) / b`). With both end
/// postures within `[lo, hi]` the range holds 0 (the direct movement stays between them: the
/// quotient is at most 0 below and at least 0 above, and the range is clamped so against
/// rounding). README, "Between samples"; `tasks/tests/between_samples.rs` checks it against a
/// fine sampling.
pub fn bounce_range(
    theta0: f64,
    thetaf: f64,
    tb: f64,
    lo: f64,
    hi: f64,
    span: [f64; 2],
) -> [f64; 2] {
    let a = thetaf - theta0;
    // sup (k - a' g) / b and -sup ((theta0 - hi) + a g) / b = inf (hi - theta0 - a g) / b.
    let mut low = sup_quotient(lo - theta0, a, tb, span);
    let mut high = -sup_quotient(theta0 - hi, -a, tb, span);
    if lo <= theta0.min(thetaf) {
        low = low.min(0.0);
    }
    if hi >= theta0.max(thetaf) {
        high = high.max(0.0);
    }
    [low, high]
}

/// `sup (k - a g(tau)) / b(tau)` over `span` (see [`bounce_range`]). Near `tau = 1` the
/// numerator is computed as `(k - a) + a g(1 - tau)` (the profile is symmetric, `g(tau) +
/// g(1 - tau) = 1`) and `b` as `sin^2(pi (1 - tau^v))` from `1 - tau` itself, so that neither
/// cancels where both vanish.
fn sup_quotient(k: f64, a: f64, tb: f64, span: [f64; 2]) -> f64 {
    use std::f64::consts::PI;
    let v = -std::f64::consts::LN_2 / tb.ln();
    // A point as (tau, 1 - tau), each exact where it is small.
    let f = |tau: f64, s: f64| {
        if tau <= 0.5 {
            let b = (PI * tau.powf(v)).sin();
            (k - a * direct(tau)) / (b * b)
        } else {
            let b = (PI * -(v * (-s).ln_1p()).exp_m1()).sin();
            ((k - a) + a * direct(s)) / (b * b)
        }
    };
    let mut best = f64::NEG_INFINITY;
    // The limits at the movement's ends. At tau -> 0, g ~ 10 tau^3 and b ~ pi^2 tau^(2v);
    // at tau -> 1, 1 - g ~ 10 (1 - tau)^3 and b ~ (pi v)^2 (1 - tau)^2.
    let sign = |n: f64| {
        if n > 0.0 {
            f64::INFINITY
        } else {
            f64::NEG_INFINITY
        }
    };
    if span[0] <= 0.0 {
        best = best.max(if k != 0.0 {
            sign(k)
        } else if a == 0.0 || 2.0 * v < 3.0 {
            0.0
        } else if 2.0 * v == 3.0 {
            -a * 10.0 / (PI * PI)
        } else {
            sign(-a)
        });
    }
    if span[1] >= 1.0 {
        let n = k - a;
        best = best.max(if n != 0.0 { sign(n) } else { 0.0 });
    }
    if best == f64::INFINITY {
        return best;
    }
    // The grid inside the movement: uniform, crowded towards an end it reaches.
    let step = (span[1] - span[0]) / RANGE_GRID as f64;
    let mut pts: Vec<(f64, f64)> = Vec::with_capacity(RANGE_GRID + 2 * RANGE_CROWD + 1);
    if span[0] <= 0.0 {
        pts.extend((1..=RANGE_CROWD).rev().map(|c| {
            let t = span[0] + step * 0.5f64.powi(c as i32);
            (t, 1.0 - t)
        }));
    }
    pts.extend((0..=RANGE_GRID).map(|j| {
        let t = span[0] + step * j as f64;
        (t, 1.0 - t)
    }));
    if span[1] >= 1.0 {
        pts.extend((1..=RANGE_CROWD).map(|c| {
            let s = step * 0.5f64.powi(c as i32);
            (1.0 - s, s)
        }));
    }
    pts.retain(|&(t, s)| t > 0.0 && s > 0.0);
    pts.sort_by(|p, q| p.0.total_cmp(&q.0).then(q.1.total_cmp(&p.1)));
    pts.dedup_by(|p, q| p.0 == q.0);
    let vals: Vec<f64> = pts.iter().map(|&(t, s)| f(t, s)).collect();
    for (j, &y) in vals.iter().enumerate() {
        best = best.max(y);
        let left = j == 0 || vals[j - 1] <= y;
        let right = j + 1 == vals.len() || vals[j + 1] <= y;
        if !(left && right) {
            continue;
        }
        // A local maximum on the grid: golden sections in the bracket of its neighbours.
        let (mut x0, mut x1) = (
            pts[j.saturating_sub(1)].0,
            pts[(j + 1).min(pts.len() - 1)].0,
        );
        let at = |t: f64| f(t, 1.0 - t);
        let r = (5f64.sqrt() - 1.0) / 2.0;
        let (mut c, mut d) = (x1 - r * (x1 - x0), x0 + r * (x1 - x0));
        let (mut fc, mut fd) = (at(c), at(d));
        for _ in 0..RANGE_REFINE {
            if fc >= fd {
                x1 = d;
                d = c;
                fd = fc;
                c = x1 - r * (x1 - x0);
                fc = at(c);
            } else {
                x0 = c;
                c = d;
                fc = fd;
                d = x0 + r * (x1 - x0);
                fd = at(d);
            }
        }
        best = best.max(fc).max(fd);
    }
    best
}
