//! A finite-difference checker for the derivative drivers.

use crate::{hessian_weighted_ff, jacobian, values, BlockFn};

/// Settings of [`check_block`].
#[derive(Clone, Debug)]
pub struct CheckOptions {
    /// Relative step of the central differences: `h_i = step * max(1, |x_i|)`.
    pub step: f64,
    /// An entry fails when `|ad - fd| > tol * (1 + |fd|)`.
    pub tol_jacobian: f64,
    /// Same for the Hessian entries.
    pub tol_hessian: f64,
}

impl Default for CheckOptions {
    fn default() -> Self {
        // A central difference has truncation error O(h^2) and rounding error O(eps / h); the
        // best step is about eps^(1/3) ~ 6e-6. The tolerances leave room for third derivatives of
        // order one hundred, as a chain of rotations has in millimetres.
        Self {
            step: 6e-6,
            tol_jacobian: 1e-6,
            tol_hessian: 1e-5,
        }
    }
}

/// Which differences an entry was accepted by ([`check_block`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Difference {
    /// Central differences at the step of [`CheckOptions::step`].
    #[default]
    Central,
    /// Central differences at a tenth of the step: the default step's truncation error
    /// (`h^2/6` times the third derivative) exceeded the tolerance, as where a smooth value has
    /// a large higher derivative or a kink lies within the step but not at the point.
    CentralFine,
    /// Second-order one-sided differences on one side of the point (forward or backward): the
    /// central differences straddle a kink at the point (the value is not differentiable, or
    /// for the Hessian not twice differentiable, there) and the exact derivative is that of
    /// the side the point's branch belongs to.
    OneSided,
}

/// The worst entry of one derivative matrix.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WorstEntry {
    /// Row of the entry (output for the Jacobian, input for the Hessian).
    pub row: usize,
    /// Column of the entry (an input).
    pub col: usize,
    /// What automatic differentiation gave.
    pub ad: f64,
    /// The finite difference it is compared with (the one of `difference`; for an entry that
    /// failed, or a Hessian entry checked output by output, the central difference at the
    /// default step).
    pub fd: f64,
    /// `|ad - fd| / (1 + |fd|)`; for a Hessian entry checked output by output, the largest of
    /// its outputs' errors.
    pub error: f64,
    /// Which difference `fd` is.
    pub difference: Difference,
}

impl WorstEntry {
    fn offer(&mut self, e: WorstEntry) {
        // NaN compares false: make a NaN entry the worst.
        if e.error > self.error || e.error.is_nan() && !self.error.is_nan() {
            *self = e;
        }
    }
}

/// An entry accepted only by one-sided differences ([`Difference::OneSided`]): the central and
/// both one-sided differences, to show the kink.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct KinkEntry {
    /// A Hessian entry (else a Jacobian entry).
    pub hessian: bool,
    /// The output (row of the block) whose value or gradient has the kink.
    pub output: usize,
    /// Row (output for the Jacobian, input for the Hessian).
    pub row: usize,
    /// Column (an input).
    pub col: usize,
    /// What automatic differentiation gave.
    pub ad: f64,
    /// Central differences at the default step.
    pub central: f64,
    /// Second-order forward differences `(-3 f(x) + 4 f(x + h) - f(x + 2h)) / 2h`.
    pub forward: f64,
    /// Second-order backward differences `(3 f(x) - 4 f(x - h) + f(x - 2h)) / 2h`.
    pub backward: f64,
}

/// The outcome of [`check_block`].
#[derive(Clone, Debug, PartialEq)]
pub struct DerivativeCheck {
    /// The worst Jacobian entry, against central differences of the values.
    pub jacobian: WorstEntry,
    /// The worst entry of the weighted Hessian (by [`crate::hessian_weighted_ff`], as the
    /// model computes it), against central differences of the exact gradient of
    /// `sum_j w_j out_j` (the gradient is itself checked by the Jacobian part).
    pub hessian: WorstEntry,
    /// Entries accepted at a tenth of the step ([`Difference::CentralFine`]), and Hessian
    /// entries accepted output by output without a kink.
    pub refined: usize,
    /// Entries accepted only by one-sided differences ([`Difference::OneSided`]).
    pub one_sided: usize,
    /// The one-sided entry whose central difference was farthest off, if any.
    pub worst_kink: Option<KinkEntry>,
    /// Whether every entry is within the tolerances (by one of the differences).
    pub passed: bool,
}

/// Whether an error is within a tolerance (false for NaN).
fn within(error: f64, tol: f64) -> bool {
    error <= tol
}

/// `|ad - fd| / (1 + |fd|)`.
fn rel(ad: f64, fd: f64) -> f64 {
    (ad - fd).abs() / (1.0 + fd.abs())
}

/// Values (`r` of them) and the Jacobian (`r x k`) of `f` at `x` with input `i` moved by `t`,
/// with the step actually taken (as represented).
fn at_shift<F: BlockFn + ?Sized>(f: &F, x: &[f64], i: usize, t: f64, r: usize) -> Shifted {
    let mut xp = x.to_vec();
    xp[i] = x[i] + t;
    let mut vals = vec![0.0; r];
    let mut jac = vec![0.0; r * x.len()];
    values(f, &xp, &mut vals);
    let mut scratch = vec![0.0; r];
    jacobian(f, &xp, &mut scratch, &mut jac);
    Shifted {
        step: xp[i] - x[i],
        vals,
        jac,
    }
}

struct Shifted {
    step: f64,
    vals: Vec<f64>,
    jac: Vec<f64>,
}

/// The second look's shifts, as multiples of the step: `+-1/10`, `+-1/5`, `+-2` (with `+-1`
/// from the first look). A choice of this project: a tenth of the step cuts the truncation
/// error of central differences a hundredfold and raises their rounding error tenfold, to
/// about `2e-16 / 6e-7 ~ 4e-10` of the values' size, far below the tolerances; the doubled
/// steps give the second-order one-sided differences.
const SHIFTS: [f64; 6] = [0.1, -0.1, 0.2, -0.2, 2.0, -2.0];

/// One function of input `i` along the line (a value, or a gradient entry): at 0, `+-h`, and
/// at [`SHIFTS`] (where the second look has them).
struct Line {
    v0: f64,
    plus: (f64, f64),
    minus: (f64, f64),
    more: Option<[(f64, f64); 6]>,
}

impl Line {
    fn central(&self) -> f64 {
        (self.plus.1 - self.minus.1) / (self.plus.0 - self.minus.0)
    }

    /// Central differences at a tenth of the step, where the second look has them.
    fn fine(&self) -> Option<f64> {
        let m = self.more.as_ref()?;
        Some((m[0].1 - m[1].1) / (m[0].0 - m[1].0))
    }

    /// Second-order one-sided differences: forward and backward at the step, then at a tenth.
    fn one_sided(&self) -> Option<[f64; 4]> {
        let m = self.more.as_ref()?;
        let v0 = self.v0;
        let fw = |(t1, v1): (f64, f64), v2: f64| (-3.0 * v0 + 4.0 * v1 - v2) / (2.0 * t1);
        Some([
            fw(self.plus, m[4].1),
            fw(self.minus, m[5].1),
            fw(m[0], m[2].1),
            fw(m[1], m[3].1),
        ])
    }

    /// The difference `ad` is accepted by, if one: central at the step, at a tenth of it, then
    /// one-sided (with `one_sided`).
    fn judge(&self, ad: f64, tol: f64, one_sided: bool) -> Judged {
        let central = self.central();
        let e0 = rel(ad, central);
        let mut j = Judged {
            difference: Difference::Central,
            fd: central,
            error: e0,
            accepted: e0 <= tol,
            central,
            sides: [f64::NAN; 2],
        };
        if j.accepted {
            return j;
        }
        if let Some(d) = self.fine() {
            if rel(ad, d) <= tol {
                return Judged {
                    difference: Difference::CentralFine,
                    fd: d,
                    error: rel(ad, d),
                    accepted: true,
                    ..j
                };
            }
        }
        if let (true, Some(d)) = (one_sided, self.one_sided()) {
            j.sides = [d[0], d[1]];
            let best =
                d.into_iter()
                    .map(|v| (rel(ad, v), v))
                    .fold(
                        (f64::INFINITY, f64::NAN),
                        |a, b| if b.0 < a.0 { b } else { a },
                    );
            if best.0 <= tol {
                return Judged {
                    difference: Difference::OneSided,
                    fd: best.1,
                    error: best.0,
                    accepted: true,
                    ..j
                };
            }
        }
        j
    }
}

/// What [`Line::judge`] found.
struct Judged {
    difference: Difference,
    fd: f64,
    error: f64,
    accepted: bool,
    central: f64,
    /// Forward and backward differences at the step (NaN where not computed).
    sides: [f64; 2],
}

/// Compares the AD Jacobian and weighted Hessian of a block at `x` with finite differences.
///
/// `r` is the number of outputs; `w` the Hessian weights (one per output).
///
/// Every entry is first compared with central differences at `h_i = step * max(1, |x_i|)`. An
/// entry outside the tolerance gets a second look, with the same tolerance: central
/// differences at `h_i / 10` ([`Difference::CentralFine`]: truncation error a hundred times
/// smaller, rounding error ten times larger), then second-order one-sided differences at `h_i`
/// and `h_i / 10`, forward and backward ([`Difference::OneSided`]). The latter accept an exact
/// derivative at a kink, where the value's branch (taken on its real part) gives the
/// derivative of one side and central differences, which average the two sides, cannot
/// converge; they are counted and the worst is returned ([`DerivativeCheck::worst_kink`]), so
/// that a report can say so. A wrong derivative of a smooth value agrees with none of them.
///
/// A weighted Hessian entry is a sum over the outputs, whose kinks may lie on different sides
/// and whose large entries may cancel to a small one. An entry that central differences do not
/// confirm is checked output by output: each output's exact Hessian entry against the
/// differences of its own gradient, by the same rules and tolerance relative to its own size;
/// the entry passes when every output does.
///
/// ```
/// use autodiff::{check_block, BlockFn, CheckOptions, Scalar};
/// struct Sq;
/// impl BlockFn for Sq {
///     fn eval<S: Scalar>(&self, x: &[S], out: &mut [S]) {
///         out[0] = x[0] * x[0] * x[1];
///     }
/// }
/// let c = check_block(&Sq, 1, &[1.5, -2.0], &[1.0], &CheckOptions::default());
/// assert!(c.passed && c.one_sided == 0, "{c:?}");
/// ```
pub fn check_block<F: BlockFn + ?Sized>(
    f: &F,
    r: usize,
    x: &[f64],
    w: &[f64],
    opts: &CheckOptions,
) -> DerivativeCheck {
    let k = x.len();
    let mut vals = vec![0.0; r];
    let mut jac = vec![0.0; r * k];
    jacobian(f, x, &mut vals, &mut jac);
    let mut hess = vec![0.0; k * k];
    hessian_weighted_ff(f, x, w, &mut hess);
    // The weighted gradient from a Jacobian.
    let grad = |j: &[f64], c: usize| -> f64 { (0..r).map(|o| w[o] * j[o * k + c]).sum() };
    // Each output's Hessian, computed when an entry needs it.
    let mut row_hess: Vec<Option<Vec<f64>>> = vec![None; r];

    let mut out = DerivativeCheck {
        jacobian: WorstEntry::default(),
        hessian: WorstEntry::default(),
        refined: 0,
        one_sided: 0,
        worst_kink: None,
        passed: true,
    };
    let kink = |out: &mut DerivativeCheck, k: KinkEntry| {
        out.one_sided += 1;
        if out
            .worst_kink
            .as_ref()
            .is_none_or(|w| rel(w.ad, w.central) < rel(k.ad, k.central))
        {
            out.worst_kink = Some(k);
        }
    };
    for i in 0..k {
        let h = opts.step * x[i].abs().max(1.0);
        let sp = at_shift(f, x, i, h, r);
        let sm = at_shift(f, x, i, -h, r);
        let fails = (0..r).any(|j| {
            !within(
                rel(
                    jac[j * k + i],
                    (sp.vals[j] - sm.vals[j]) / (sp.step - sm.step),
                ),
                opts.tol_jacobian,
            )
        }) || (0..k).any(|c| {
            !within(
                rel(
                    hess[c * k + i],
                    (grad(&sp.jac, c) - grad(&sm.jac, c)) / (sp.step - sm.step),
                ),
                opts.tol_hessian,
            )
        });
        // The second look, only for a column with an entry outside the tolerance.
        let more: Option<Vec<Shifted>> = fails.then(|| {
            SHIFTS
                .iter()
                .map(|&t| at_shift(f, x, i, t * h, r))
                .collect()
        });
        let line = |v: &dyn Fn(&[f64], &[f64]) -> f64, v0: f64| Line {
            v0,
            plus: (sp.step, v(&sp.vals, &sp.jac)),
            minus: (sm.step, v(&sm.vals, &sm.jac)),
            more: more
                .as_ref()
                .map(|m| std::array::from_fn(|s| (m[s].step, v(&m[s].vals, &m[s].jac)))),
        };
        for j in 0..r {
            let ad = jac[j * k + i];
            let l = line(&|v, _| v[j], vals[j]);
            let d = l.judge(ad, opts.tol_jacobian, true);
            match d.difference {
                Difference::CentralFine => out.refined += 1,
                Difference::OneSided => kink(
                    &mut out,
                    KinkEntry {
                        hessian: false,
                        output: j,
                        row: j,
                        col: i,
                        ad,
                        central: d.central,
                        forward: d.sides[0],
                        backward: d.sides[1],
                    },
                ),
                Difference::Central => {}
            }
            out.passed &= d.accepted;
            out.jacobian.offer(WorstEntry {
                row: j,
                col: i,
                ad,
                fd: d.fd,
                error: d.error,
                difference: d.difference,
            });
        }
        // Column i of the weighted Hessian: d/dx_i of sum_j w_j grad out_j.
        for c in 0..k {
            let ad = hess[c * k + i];
            let l = line(&|_, jm| grad(jm, c), grad(&jac, c));
            let d = l.judge(ad, opts.tol_hessian, false);
            if d.accepted {
                if d.difference == Difference::CentralFine {
                    out.refined += 1;
                }
                out.hessian.offer(WorstEntry {
                    row: c,
                    col: i,
                    ad,
                    fd: d.fd,
                    error: d.error,
                    difference: d.difference,
                });
                continue;
            }
            // Output by output.
            let mut worst = (0.0f64, Difference::CentralFine, true);
            let mut kinks = Vec::new();
            for j in 0..r {
                let hj = row_hess[j].get_or_insert_with(|| {
                    let mut e = vec![0.0; r];
                    e[j] = 1.0;
                    let mut hj = vec![0.0; k * k];
                    hessian_weighted_ff(f, x, &e, &mut hj);
                    hj
                });
                let adj = hj[c * k + i];
                let lj = line(&|_, jm| jm[j * k + c], jac[j * k + c]);
                let dj = lj.judge(adj, opts.tol_hessian, true);
                worst.0 = worst.0.max(dj.error);
                worst.2 &= dj.accepted;
                if dj.accepted && dj.difference == Difference::OneSided {
                    worst.1 = Difference::OneSided;
                    kinks.push(KinkEntry {
                        hessian: true,
                        output: j,
                        row: c,
                        col: i,
                        ad: adj,
                        central: dj.central,
                        forward: dj.sides[0],
                        backward: dj.sides[1],
                    });
                }
            }
            if worst.2 {
                match worst.1 {
                    Difference::OneSided => {
                        for kk in kinks {
                            kink(&mut out, kk);
                        }
                    }
                    _ => out.refined += 1,
                }
                out.hessian.offer(WorstEntry {
                    row: c,
                    col: i,
                    ad,
                    fd: d.central,
                    error: worst.0,
                    difference: worst.1,
                });
            } else {
                out.passed = false;
                out.hessian.offer(WorstEntry {
                    row: c,
                    col: i,
                    ad,
                    fd: d.central,
                    error: d.error.max(worst.0),
                    difference: Difference::Central,
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Scalar;

    /// `|x_0|`, its branch taken on the real part: at 0 the exact derivative is the right side's.
    struct Abs;
    impl BlockFn for Abs {
        fn eval<S: Scalar>(&self, x: &[S], out: &mut [S]) {
            out[0] = if x[0].value() >= 0.0 { x[0] } else { -x[0] };
        }
    }

    /// `x_0^2` for `x_0 >= 0`, else 0: continuously differentiable, the second derivative
    /// jumps at 0 (as a box's distance across the border of a face's and an edge's region).
    struct HalfSquare;
    impl BlockFn for HalfSquare {
        fn eval<S: Scalar>(&self, x: &[S], out: &mut [S]) {
            out[0] = if x[0].value() >= 0.0 {
                x[0] * x[0]
            } else {
                S::zero()
            };
        }
    }

    /// `HalfSquare` of `x_0` and of `-x_0`: at 0 their kinks lie on opposite sides, so that no
    /// one-sided difference of the weighted sum agrees with its exact Hessian.
    struct TwoSides;
    impl BlockFn for TwoSides {
        fn eval<S: Scalar>(&self, x: &[S], out: &mut [S]) {
            HalfSquare.eval(x, &mut out[..1]);
            HalfSquare.eval(&[-x[0]], &mut out[1..]);
        }
    }

    /// `sqrt(x_0^2 + 1e-6)`: smooth, but its fourth derivative at 0 is 3e9.
    struct Smoothed;
    impl BlockFn for Smoothed {
        fn eval<S: Scalar>(&self, x: &[S], out: &mut [S]) {
            out[0] = (x[0] * x[0] + 1e-6).sqrt();
        }
    }

    /// `x_0^2 + 1e-3 x_0` whose derivative misses the linear part (a constant in the dual).
    struct Wrong;
    impl BlockFn for Wrong {
        fn eval<S: Scalar>(&self, x: &[S], out: &mut [S]) {
            out[0] = x[0] * x[0] + S::cst(1e-3 * x[0].value());
        }
    }

    fn check<F: BlockFn>(f: &F, x: f64) -> DerivativeCheck {
        check_block(f, 1, &[x], &[1.0], &CheckOptions::default())
    }

    #[test]
    fn a_kink_at_the_point_is_accepted_one_sided_and_reported() {
        let c = check(&Abs, 0.0);
        assert!(c.passed, "{c:?}");
        // The derivative jumps (Jacobian) and so does the gradient (Hessian, a delta at 0).
        assert_eq!((c.one_sided, c.refined), (2, 0), "{c:?}");
        let k = c.worst_kink.unwrap();
        // The worse of the two: the Jacobian's (relative error 1; the Hessian's is just below).
        assert!(!k.hessian && k.ad == 1.0 && k.central.abs() < 1e-9, "{k:?}");
        assert!(
            (k.forward - 1.0).abs() < 1e-9 && (k.backward + 1.0).abs() < 1e-9,
            "{k:?}"
        );
        // Away from the kink, central differences as before.
        let c = check(&Abs, 0.5);
        assert!(c.passed && c.one_sided == 0 && c.refined == 0, "{c:?}");
        assert!(c.worst_kink.is_none());
    }

    #[test]
    fn a_jump_of_the_second_derivative_is_a_kink_of_the_hessian_only() {
        let c = check(&HalfSquare, 0.0);
        assert!(c.passed, "{c:?}");
        // The first derivative is continuous: central differences at a tenth of the step
        // (error h/20); the second is that of the right side, which central differences of
        // the gradient average with the left's.
        assert_eq!((c.refined, c.one_sided), (1, 1), "{c:?}");
        let k = c.worst_kink.unwrap();
        assert!(
            k.hessian && k.ad == 2.0 && (k.central - 1.0).abs() < 1e-6,
            "{k:?}"
        );
        assert!(
            (k.forward - 2.0).abs() < 1e-6 && k.backward.abs() < 1e-6,
            "{k:?}"
        );
    }

    #[test]
    fn kinks_on_both_sides_are_checked_output_by_output() {
        let c = check_block(&TwoSides, 2, &[0.0], &[1.0, 0.7], &CheckOptions::default());
        assert!(c.passed, "{c:?}");
        // Each output's Hessian agrees with its own side.
        assert_eq!(c.one_sided, 2, "{c:?}");
        // A wrong weight in the exact Hessian would not pass: the same block with the second
        // output's Hessian missing (its gradient a constant in the dual) fails.
        struct Flat;
        impl BlockFn for Flat {
            fn eval<S: Scalar>(&self, x: &[S], out: &mut [S]) {
                HalfSquare.eval(x, &mut out[..1]);
                let v = if x[0].value() <= 0.0 {
                    x[0].value() * x[0].value()
                } else {
                    0.0
                };
                out[1] = S::cst(v);
            }
        }
        let c = check_block(&Flat, 2, &[-0.3], &[1.0, 0.7], &CheckOptions::default());
        assert!(!c.passed, "{c:?}");
    }

    #[test]
    fn a_smooth_value_with_large_higher_derivatives_is_refined_not_one_sided() {
        let c = check(&Smoothed, 0.0);
        assert!(c.passed, "{c:?}");
        assert_eq!((c.refined, c.one_sided), (1, 0), "{c:?}");
        assert_eq!(c.hessian.difference, Difference::CentralFine);
    }

    #[test]
    fn a_wrong_derivative_fails_every_difference() {
        for x in [0.0, 0.7] {
            let c = check(&Wrong, x);
            assert!(!c.passed, "{c:?}");
            assert_eq!(c.jacobian.difference, Difference::Central);
            assert!(c.jacobian.error > 1e-4, "{c:?}");
        }
    }
}
