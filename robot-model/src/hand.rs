//! The BarrettHand: the finger chains (rows k,8 to k,11 of Table 1) and the grip equation of
//! section 2.2.

use crate::error::GripError;
use crate::frame::{DhLink, Frame};
use autodiff::Scalar;

/// The hand's parameters (the same for both hands). Angles in radians, lengths in mm.
///
/// Joint order (the paper's text, which works, not Table 1's labels): `theta_8` is the spread,
/// `theta_9`, `theta_10`, `theta_11` the proximal flexions of fingers 1, 2, 3. Finger `k`
/// (`k = 1, 2, 3`) is the chain, from the palm frame 7:
///
/// | row  | alpha | a         | d  | theta                       |
/// |------|-------|-----------|----|-----------------------------|
/// | k,8  | 0     | `r_k Aw`  | 0  | `r_k theta_8 - 90 deg j_k`  |
/// | k,9  | 90    | `A1`      | 0  | `phi2 + theta_{8+k}`        |
/// | k,10 | 0     | `A2`      | 0  | `phi3 + theta_{8+k} / 3`    |
/// | k,11 | -90   | `A3`      | `D3` | 0                         |
///
/// The distal joint is coupled to the proximal one (`phi3 + theta / 3`); frame k,11's origin is
/// the fingertip.
#[derive(Clone, Debug, PartialEq)]
pub struct Hand {
    /// Finger base offset `Aw` (mm).
    pub aw: f64,
    /// `A1` (mm): spread axis to flexion axis.
    pub a1: f64,
    /// `A2` (mm): the proximal phalanx.
    pub a2: f64,
    /// `A3` (mm): the distal phalanx.
    pub a3: f64,
    /// `D3` (mm): the fingertip's offset.
    pub d3: f64,
    /// `phi2` (rad).
    pub phi2: f64,
    /// `phi3` (rad).
    pub phi3: f64,
    /// `r = (-1, 1, 0)`.
    pub r: [f64; 3],
    /// `j = (-1, -1, 1)`.
    pub j: [f64; 3],
    /// Spread limits `[min, max]` (rad).
    pub spread_limits: [f64; 2],
    /// Limits of each proximal flexion `[min, max]` (rad).
    pub flexion_limits: [f64; 2],
}

/// Newton-Raphson settings of [`Hand::grip_theta_from_diameter`].
const GRIP_MAX_ITER: usize = 60;
const GRIP_TOL: f64 = 1e-10;

impl Hand {
    /// The frames k,8, k,9, k,10, k,11 of finger `k` (0-based: 0, 1, 2) in the parent of
    /// `palm` (W), given the spread `theta8` and the finger's flexion `flex` (radians).
    #[inline]
    pub fn finger_frames<S: Scalar>(
        &self,
        palm: &Frame<S>,
        k: usize,
        theta8: S,
        flex: S,
    ) -> [Frame<S>; 4] {
        let [f8, f9, f10] = self.finger_base(palm, k, theta8, flex);
        let f11 = f10.then_dh(&self.link(k, 3), S::one(), S::zero());
        [f8, f9, f10, f11]
    }

    /// The three points of finger `k` (0-based) that carry spheres: the origins of frames k,9
    /// (first phalanx point), k,10 (second phalanx point) and k,11 (fingertip).
    #[inline]
    pub fn finger_points<S: Scalar>(
        &self,
        palm: &Frame<S>,
        k: usize,
        theta8: S,
        flex: S,
    ) -> [[S; 3]; 3] {
        let [_, f9, f10] = self.finger_base(palm, k, theta8, flex);
        // Origin of k,11: f10.p + A3 x10 + D3 z11, with z11 = -y10 for alpha = -90 degrees.
        let tip = f10.apply_f64([self.a3, self.d3, 0.0]);
        [f9.p, f10.p, tip]
    }

    /// Frames k,8..k,10 (the ones with joint angles).
    #[inline]
    fn finger_base<S: Scalar>(
        &self,
        palm: &Frame<S>,
        k: usize,
        theta8: S,
        flex: S,
    ) -> [Frame<S>; 3] {
        let rk = self.r[k];
        let offset = -std::f64::consts::FRAC_PI_2 * self.j[k];
        let (s8, c8) = if rk == 0.0 {
            // Finger 3 does not spread: a constant angle.
            let (s, c) = offset.sin_cos();
            (S::cst(s), S::cst(c))
        } else {
            (theta8 * rk + offset).sin_cos()
        };
        let f8 = palm.then_dh(&self.link(k, 0), c8, s8);
        let (s9, c9) = (flex + self.phi2).sin_cos();
        let f9 = f8.then_dh(&self.link(k, 1), c9, s9);
        let (s10, c10) = (flex * (1.0 / 3.0) + self.phi3).sin_cos();
        let f10 = f9.then_dh(&self.link(k, 2), c10, s10);
        [f8, f9, f10]
    }

    /// DH link `row` (0 = k,8 .. 3 = k,11) of finger `k` (0-based).
    #[inline]
    pub fn link(&self, k: usize, row: usize) -> DhLink {
        use std::f64::consts::FRAC_PI_2;
        match row {
            0 => DhLink::with_cos_sin(0.0, 1.0, 0.0, self.r[k] * self.aw, 0.0),
            1 => DhLink::with_cos_sin(FRAC_PI_2, 0.0, 1.0, self.a1, 0.0),
            2 => DhLink::with_cos_sin(0.0, 1.0, 0.0, self.a2, 0.0),
            _ => DhLink::with_cos_sin(-FRAC_PI_2, 0.0, -1.0, self.a3, self.d3),
        }
    }

    /// The aperture at flexion `theta` (rad): twice the left side of the grip equation,
    /// `2 (A3 cos(4/3 theta + phi2 + phi3) - D3 sin(4/3 theta + phi2 + phi3)
    /// + A2 cos(theta + phi2) + A1)`, in mm.
    ///
    /// ```
    /// let hand = &robot_model::Robot::aros().hand;
    /// let open = hand.aperture_from_theta(0.0f64);
    /// assert!((open - 285.73).abs() < 0.01, "{open}");
    /// ```
    pub fn aperture_from_theta<S: Scalar>(&self, theta: S) -> S {
        let b = theta * (4.0 / 3.0) + (self.phi2 + self.phi3);
        let (sb, cb) = b.sin_cos();
        (cb * self.a3 - sb * self.d3 + (theta + self.phi2).cos() * self.a2 + self.a1) * 2.0
    }

    /// `d_HO(theta)`, the distance along z7 from the palm H to the grasped object's centre
    /// (section 2.3): `A3 sin(4/3 theta + phi2 + phi3) + D3 cos(4/3 theta + phi2 + phi3)
    /// + A2 sin(theta + phi2)`, in mm.
    pub fn d_ho<S: Scalar>(&self, theta: S) -> S {
        let b = theta * (4.0 / 3.0) + (self.phi2 + self.phi3);
        let (sb, cb) = b.sin_cos();
        sb * self.a3 + cb * self.d3 + (theta + self.phi2).sin() * self.a2
    }

    /// `d aperture / d theta` in f64.
    fn aperture_slope(&self, theta: f64) -> f64 {
        let b = theta * (4.0 / 3.0) + self.phi2 + self.phi3;
        2.0 * (-(4.0 / 3.0) * (self.a3 * b.sin() + self.d3 * b.cos())
            - self.a2 * (theta + self.phi2).sin())
    }

    /// The flexion range on which the aperture decreases monotonically: from the lower flexion
    /// limit to the upper one, or to the flexion of narrowest aperture if that comes first (with
    /// the ARoS numbers the aperture has a minimum near 125 degrees).
    pub fn grip_range(&self) -> [f64; 2] {
        let [lo, up] = self.flexion_limits;
        if self.aperture_slope(up) < 0.0 || self.aperture_slope(lo) >= 0.0 {
            return [lo, up];
        }
        // First sign change of the slope (it is negative at lo, non-negative at up).
        let n = 64;
        let mut a = lo;
        let mut b = up;
        for i in 1..=n {
            let t = lo + (up - lo) * i as f64 / n as f64;
            if self.aperture_slope(t) >= 0.0 {
                b = t;
                break;
            }
            a = t;
        }
        for _ in 0..100 {
            let m = 0.5 * (a + b);
            if self.aperture_slope(m) < 0.0 {
                a = m;
            } else {
                b = m;
            }
        }
        [lo, a]
    }

    /// The flexion `theta_9` (rad) at which the hand's aperture equals `d_obj` (mm): the grip
    /// equation of section 2.2, solved by Newton-Raphson, safeguarded by bisection inside
    /// [`Hand::grip_range`] (to 1e-10 mm on the half-aperture).
    ///
    /// With the ARoS numbers the aperture falls from 285.7 mm (no flexion) through zero to
    /// -50.9 mm (fingertips crossed) at 127.1 degrees, so every diameter in (0, 285.7] has a
    /// solution; 90 mm gives 58.1 degrees. Near the far end of the range the aperture is flat
    /// and `theta` is ill-conditioned.
    ///
    /// ```
    /// let hand = &robot_model::Robot::aros().hand;
    /// let theta = hand.grip_theta_from_diameter(90.0).unwrap();
    /// assert!((hand.aperture_from_theta(theta) - 90.0).abs() < 1e-8);
    /// assert!(hand.grip_theta_from_diameter(400.0).is_err());
    /// ```
    pub fn grip_theta_from_diameter(&self, d_obj: f64) -> Result<f64, GripError> {
        if !(d_obj > 0.0 && d_obj.is_finite()) {
            return Err(GripError::InvalidDiameter { d_obj });
        }
        let [lo, hi] = self.grip_range();
        let max_aperture = self.aperture_from_theta(lo);
        let min_aperture = self.aperture_from_theta(hi);
        if d_obj > max_aperture {
            return Err(GripError::TooWide {
                d_obj,
                max_aperture,
            });
        }
        if d_obj < min_aperture {
            return Err(GripError::TooNarrow {
                d_obj,
                min_aperture,
            });
        }
        // f(theta) = (aperture - d_obj) / 2 decreases on [a, b]: f(a) >= 0 >= f(b).
        let f = |t: f64| 0.5 * (self.aperture_from_theta(t) - d_obj);
        let (mut a, mut b) = (lo, hi);
        let mut t = 0.5 * (a + b);
        let mut residual = f(t);
        for it in 1..=GRIP_MAX_ITER {
            if residual.abs() <= GRIP_TOL {
                return Ok(t);
            }
            if residual > 0.0 {
                a = t;
            } else {
                b = t;
            }
            let slope = 0.5 * self.aperture_slope(t);
            let newton = t - residual / slope;
            t = if slope < 0.0 && newton > a && newton < b {
                newton
            } else {
                0.5 * (a + b)
            };
            residual = f(t);
            if it == GRIP_MAX_ITER && residual.abs() <= GRIP_TOL {
                return Ok(t);
            }
        }
        Err(GripError::NotConverged {
            d_obj,
            iterations: GRIP_MAX_ITER,
            residual: residual.abs(),
        })
    }
}
