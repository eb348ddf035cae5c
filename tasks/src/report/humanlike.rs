//! Measures of human-likeness of each movement, from the moving hand's path: the plan's
//! segments resampled on a uniform time grid of [`SAMPLES_PER_SEGMENT`] steps per segment, the
//! palm point H by the robot's forward kinematics.
//!
//! * Tangential velocity `|dH/dt|` (mm/s) by central differences.
//! * Peaks: the local maxima of the speed above [`PEAK_FRACTION`] of its maximum (1: bell-shaped,
//!   2: biphasic, as with a bounce posture). Main peak: the time of the maximum, normalised by
//!   the movement's duration.
//! * Normalised jerk: `sqrt(0.5 * integral |d^3H/dt^3|^2 dt * T^5 / L^2)` with `T` the
//!   duration and `L` the hand's path length: the dimensionless jerk of Teulings et al. (1997),
//!   also in Hogan & Sternad (2009). The third derivative is taken by finite differences
//!   (central inside, one-sided at the ends), the integral by the trapezoidal rule. For the
//!   minimum-jerk profile `10t^3 - 15t^4 + 6t^5` over unit time and length the integral is 720
//!   and the normalised jerk `sqrt(360) = 18.97`.
//! * Joint synchrony: for each of the 7 arm joints that moves at all (total variation
//!   `S_j = integral |dtheta_j/dt| dt` of at least [`MOVING_JOINT`] rad), the times at which its
//!   cumulative variation reaches 5% and 95% of `S_j` are its start and stop; `start_spread` and
//!   `stop_spread` are the ranges (max - min) of those times over the moving joints, normalised by
//!   the duration. 0 means all joints start (stop) together; a pure direct movement of the
//!   trajectory law gives 0.
//! * Grip aperture (pre-shape, issue 11): the distance from the thumb's tip (finger 3) to the
//!   midpoint of the tips of fingers 1 and 2 (the frame k,11 origins), over time: its largest
//!   value and when, and its value at the end. In human reach-to-grasp the aperture opens to a
//!   maximum wider than the object during the approach and closes onto it at the end
//!   (Jeannerod 1984; the maximum at about 60 to 80 % of the movement time).

use crate::plan::Plan;
use crate::verify::{parse_plan, MalformedPlan, Mov};
use robot_model::Robot;
use serde::Serialize;
use std::fmt;

/// Time steps per segment of the resampled hand path.
pub const SAMPLES_PER_SEGMENT: usize = 1000;
/// A local maximum of the speed counts as a peak above this fraction of the maximum speed.
pub const PEAK_FRACTION: f64 = 0.1;
/// A joint with less total variation than this (rad) does not count for the synchrony.
pub const MOVING_JOINT: f64 = 1e-3;

/// The moving hand's path on a uniform grid.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HandProfile {
    /// Times within the movement (s), from 0.
    pub times: Vec<f64>,
    /// Palm point H (mm).
    pub positions: Vec<[f64; 3]>,
    /// Tangential speed (mm/s).
    pub speeds: Vec<f64>,
    /// The moving arm's 11 joints (rad).
    pub joints: Vec<[f64; 11]>,
    /// Grip aperture (mm): thumb tip to the midpoint of the other two fingertips.
    pub apertures: Vec<f64>,
}

/// The human-likeness measures of one movement (see the module's documentation).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HumanLikeness {
    /// The movement's `index`.
    pub index: usize,
    /// Its name.
    pub name: String,
    /// Duration T (s).
    pub duration: f64,
    /// Hand path length L (mm).
    pub path_length: f64,
    /// Largest tangential speed (mm/s).
    pub peak_speed: f64,
    /// Number of speed peaks.
    pub peaks: usize,
    /// Normalised times of the peaks.
    pub peak_taus: Vec<f64>,
    /// Normalised time of the largest peak.
    pub main_peak_tau: f64,
    /// Normalised jerk (dimensionless).
    pub normalised_jerk: f64,
    /// Arm joints that move.
    pub moving_joints: usize,
    /// Spread of the joints' start times (normalised).
    pub start_spread: f64,
    /// Spread of the joints' stop times (normalised).
    pub stop_spread: f64,
    /// Grip aperture at the start, its largest value and at the end (mm).
    pub aperture: [f64; 3],
    /// Normalised time of the largest aperture.
    pub max_aperture_tau: f64,
    /// A movement of both arms (issue 16): the second hand and the synchrony of the two.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub second: Option<SecondHand>,
}

/// The second hand of a movement of both arms, and how the two hands move together.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SecondHand {
    /// `left` or `right`.
    pub arm: String,
    /// Its path length (mm).
    pub path_length: f64,
    /// Its largest tangential speed (mm/s).
    pub peak_speed: f64,
    /// Normalised time of its largest speed.
    pub main_peak_tau: f64,
    /// Its number of speed peaks.
    pub peaks: usize,
    /// Its normalised jerk.
    pub normalised_jerk: f64,
    /// The second hand's start, main peak and stop less the first hand's, normalised by the
    /// duration; a hand starts (stops) when it has gone 5 % (95 %) of its path.
    pub start_lag: f64,
    /// See `start_lag`.
    pub peak_lag: f64,
    /// See `start_lag`.
    pub stop_lag: f64,
    /// Correlation of the two speed profiles (1: the same shape).
    pub speed_correlation: f64,
}

/// Normalised times at which a hand has gone 5 % and 95 % of its path.
fn path_start_stop(p: &HandProfile) -> (f64, f64) {
    let n = p.times.len() - 1;
    let dur = p.times[n].max(1e-12);
    let mut cum = vec![0.0; n + 1];
    for i in 1..=n {
        cum[i] = cum[i - 1] + dist(p.positions[i - 1], p.positions[i]);
    }
    let total = cum[n];
    let when = |f: f64| {
        let i = cum.iter().position(|&c| c >= f * total).unwrap_or(n);
        p.times[i] / dur
    };
    (when(0.05), when(0.95))
}

fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len()).max(1) as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma).powi(2);
        sbb += (y - mb).powi(2);
    }
    sab / (saa * sbb).sqrt().max(1e-300)
}

/// The second hand's measures against the first's.
fn second_hand(
    first: &HumanLikeness,
    p1: &HandProfile,
    mov: &Mov,
    robot: &Robot,
) -> Option<SecondHand> {
    let view = mov.second_view()?;
    let p2 = profile(&view, robot, SAMPLES_PER_SEGMENT);
    let m2 = measure(&view, &p2);
    let (s1, e1) = path_start_stop(p1);
    let (s2, e2) = path_start_stop(&p2);
    Some(SecondHand {
        arm: view.arm.key().to_string(),
        path_length: m2.path_length,
        peak_speed: m2.peak_speed,
        main_peak_tau: m2.main_peak_tau,
        peaks: m2.peaks,
        normalised_jerk: m2.normalised_jerk,
        start_lag: s2 - s1,
        peak_lag: m2.main_peak_tau - first.main_peak_tau,
        stop_lag: e2 - e1,
        speed_correlation: correlation(&p1.speeds, &p2.speeds),
    })
}

/// Resamples movement `mov` on a uniform grid.
pub(crate) fn profile(mov: &Mov, robot: &Robot, per_segment: usize) -> HandProfile {
    let model = robot.arm(mov.arm);
    let (t0, dur) = mov.span();
    let n = (per_segment * mov.segs.len()).max(2);
    let dt = dur / n as f64;
    let times: Vec<f64> = (0..=n).map(|i| i as f64 * dt).collect();
    let joints: Vec<[f64; 11]> = times.iter().map(|&t| mov.posture_at(t0 + t)).collect();
    let poses: Vec<_> = joints.iter().map(|q| model.forward(q)).collect();
    let positions: Vec<[f64; 3]> = poses.iter().map(|p| p.palm()).collect();
    let apertures = poses
        .iter()
        .map(|p| {
            let (a, b) = (p.fingertip(0), p.fingertip(1));
            dist(p.fingertip(2), std::array::from_fn(|i| 0.5 * (a[i] + b[i])))
        })
        .collect();
    let speeds = (0..=n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n));
            let d = dist(positions[a], positions[b]);
            d / ((b - a) as f64 * dt)
        })
        .collect();
    HandProfile {
        times,
        positions,
        speeds,
        joints,
        apertures,
    }
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The hand profile of every movement of a plan, [`SAMPLES_PER_SEGMENT`] steps per segment.
pub fn hand_profiles(plan: &Plan, robot: &Robot) -> Result<Vec<HandProfile>, MalformedPlan> {
    Ok(parse_plan(plan)?
        .iter()
        .map(|m| profile(m, robot, SAMPLES_PER_SEGMENT))
        .collect())
}

/// Normalised jerk `sqrt(0.5 * integral |x'''|^2 dt * T^5 / L^2)` of a path sampled at a
/// uniform step `dt` (s); `T = (n - 1) dt`, `L` the polyline's length. Needs at least 4 samples
/// (0 otherwise or for a path of no length).
pub fn normalised_jerk(positions: &[[f64; 3]], dt: f64) -> f64 {
    let n = positions.len();
    if n < 4 || dt <= 0.0 {
        return 0.0;
    }
    let length: f64 = positions.windows(2).map(|w| dist(w[0], w[1])).sum();
    if length <= 0.0 {
        return 0.0;
    }
    let h3 = dt * dt * dt;
    let jerk2 = |i: usize| -> f64 {
        let c = |k: usize| -> f64 {
            let x = |j: usize| positions[j][k];
            if i >= 2 && i + 2 < n {
                (x(i + 2) - 2.0 * x(i + 1) + 2.0 * x(i - 1) - x(i - 2)) / (2.0 * h3)
            } else if i + 3 < n {
                (x(i + 3) - 3.0 * x(i + 2) + 3.0 * x(i + 1) - x(i)) / h3
            } else {
                (x(i) - 3.0 * x(i - 1) + 3.0 * x(i - 2) - x(i - 3)) / h3
            }
        };
        (0..3).map(|k| c(k).powi(2)).sum()
    };
    let js: Vec<f64> = (0..n).map(jerk2).collect();
    let integral: f64 = js.windows(2).map(|w| 0.5 * (w[0] + w[1]) * dt).sum();
    let t = (n - 1) as f64 * dt;
    (0.5 * integral * t.powi(5) / (length * length)).sqrt()
}

/// Indices of the local maxima of `v` above `fraction` of its maximum (a plateau counts once).
pub fn peaks(v: &[f64], fraction: f64) -> Vec<usize> {
    let max = v.iter().cloned().fold(0.0, f64::max);
    let n = v.len();
    let mut out = Vec::new();
    let mut i = 0;
    while i < n {
        // The plateau [i, j) of equal values.
        let mut j = i + 1;
        while j < n && v[j] == v[i] {
            j += 1;
        }
        let left = i == 0 || v[i - 1] < v[i];
        let right = j == n || v[j] < v[i];
        if left && right && v[i] > fraction * max && max > 0.0 {
            out.push((i + j - 1) / 2);
        }
        i = j;
    }
    out
}

fn measure(mov: &Mov, p: &HandProfile) -> HumanLikeness {
    let n = p.times.len() - 1;
    let dur = p.times[n];
    let dt = dur / n as f64;
    let pk = peaks(&p.speeds, PEAK_FRACTION);
    let imax = (0..=n)
        .max_by(|&a, &b| p.speeds[a].total_cmp(&p.speeds[b]))
        .unwrap_or(0);
    let (mut starts, mut stops) = (Vec::new(), Vec::new());
    for j in 0..7 {
        let mut cum = vec![0.0; n + 1];
        for i in 1..=n {
            cum[i] = cum[i - 1] + (p.joints[i][j] - p.joints[i - 1][j]).abs();
        }
        let total = cum[n];
        if total < MOVING_JOINT {
            continue;
        }
        let when = |f: f64| {
            let i = cum.iter().position(|&c| c >= f * total).unwrap_or(n);
            if i == 0 {
                return 0.0;
            }
            // Linear interpolation inside the step.
            let (a, b) = (cum[i - 1], cum[i]);
            let s = if b > a {
                (f * total - a) / (b - a)
            } else {
                1.0
            };
            (i as f64 - 1.0 + s) * dt / dur
        };
        starts.push(when(0.05));
        stops.push(when(0.95));
    }
    let amax = (0..=n)
        .max_by(|&a, &b| p.apertures[a].total_cmp(&p.apertures[b]))
        .unwrap_or(0);
    let spread = |v: &[f64]| {
        if v.is_empty() {
            0.0
        } else {
            v.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                - v.iter().cloned().fold(f64::INFINITY, f64::min)
        }
    };
    HumanLikeness {
        index: mov.index,
        name: mov.name.clone(),
        duration: dur,
        path_length: p.positions.windows(2).map(|w| dist(w[0], w[1])).sum(),
        peak_speed: p.speeds[imax],
        peaks: pk.len(),
        peak_taus: pk.iter().map(|&i| p.times[i] / dur).collect(),
        main_peak_tau: p.times[imax] / dur,
        normalised_jerk: normalised_jerk(&p.positions, dt),
        moving_joints: starts.len(),
        start_spread: spread(&starts),
        stop_spread: spread(&stops),
        aperture: [p.apertures[0], p.apertures[amax], p.apertures[n]],
        max_aperture_tau: p.times[amax] / dur,
        second: None,
    }
}

/// The measures of every movement of a plan.
pub fn humanlike(plan: &Plan, robot: &Robot) -> Result<Vec<HumanLikeness>, MalformedPlan> {
    Ok(parse_plan(plan)?
        .iter()
        .map(|m| {
            let p = profile(m, robot, SAMPLES_PER_SEGMENT);
            let mut h = measure(m, &p);
            h.second = second_hand(&h, &p, m, robot);
            h
        })
        .collect())
}

impl fmt::Display for HumanLikeness {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let taus: Vec<String> = self.peak_taus.iter().map(|t| format!("{t:.3}")).collect();
        writeln!(f, "movement {} ({}):", self.index, self.name)?;
        writeln!(
            f,
            "  duration {:.3} s, hand path {:.1} mm, peak speed {:.1} mm/s",
            self.duration, self.path_length, self.peak_speed
        )?;
        writeln!(
            f,
            "  speed peaks: {} ({}) at tau = [{}], main peak at tau = {:.3}",
            self.peaks,
            match self.peaks {
                1 => "bell-shaped",
                2 => "biphasic",
                _ => "multi-phasic",
            },
            taus.join(", "),
            self.main_peak_tau
        )?;
        writeln!(f, "  normalised jerk {:.2}", self.normalised_jerk)?;
        writeln!(
            f,
            "  joint synchrony ({} moving joints): start spread {:.3}, stop spread {:.3} (of T)",
            self.moving_joints, self.start_spread, self.stop_spread
        )?;
        write!(
            f,
            "  grip aperture: {:.1} mm at the start, largest {:.1} mm at tau = {:.3}, {:.1} mm at the end",
            self.aperture[0], self.aperture[1], self.max_aperture_tau, self.aperture[2]
        )?;
        if let Some(s) = &self.second {
            write!(
                f,
                "\n  second hand ({}): hand path {:.1} mm, peak speed {:.1} mm/s at tau = {:.3}, {} peak(s), normalised jerk {:.2}\n  \
                 synchrony of the hands: the {} hand starts {:+.3}, peaks {:+.3}, stops {:+.3} (of T) after the first; speed profiles correlate {:.3}",
                s.arm,
                s.path_length,
                s.peak_speed,
                s.main_peak_tau,
                s.peaks,
                s.normalised_jerk,
                s.arm,
                s.start_lag,
                s.peak_lag,
                s.stop_lag,
                s.speed_correlation
            )?;
        }
        Ok(())
    }
}
