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

/// The worst entry of one derivative matrix.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WorstEntry {
    /// Row of the entry (output for the Jacobian, input for the Hessian).
    pub row: usize,
    /// Column of the entry (an input).
    pub col: usize,
    /// What automatic differentiation gave.
    pub ad: f64,
    /// What central differences gave.
    pub fd: f64,
    /// `|ad - fd| / (1 + |fd|)`.
    pub error: f64,
}

impl WorstEntry {
    fn offer(&mut self, row: usize, col: usize, ad: f64, fd: f64) {
        let error = (ad - fd).abs() / (1.0 + fd.abs());
        // NaN compares false: make a NaN entry the worst.
        if error > self.error || error.is_nan() && !self.error.is_nan() {
            *self = Self {
                row,
                col,
                ad,
                fd,
                error,
            };
        }
    }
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
    /// Whether both are within the tolerances.
    pub passed: bool,
}

/// Compares the AD Jacobian and weighted Hessian of a block at `x` with central differences.
///
/// `r` is the number of outputs; `w` the Hessian weights (one per output).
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
/// assert!(c.passed, "{c:?}");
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

    let mut xp = x.to_vec();
    let mut plus = vec![0.0; r];
    let mut minus = vec![0.0; r];
    let mut jp = vec![0.0; r * k];
    let mut jm = vec![0.0; r * k];
    let mut jw = WorstEntry::default();
    let mut hw = WorstEntry::default();
    for i in 0..k {
        let h = opts.step * x[i].abs().max(1.0);
        xp[i] = x[i] + h;
        values(f, &xp, &mut plus);
        jacobian(f, &xp, &mut vals, &mut jp);
        xp[i] = x[i] - h;
        values(f, &xp, &mut minus);
        jacobian(f, &xp, &mut vals, &mut jm);
        xp[i] = x[i];
        let step = (x[i] + h) - (x[i] - h);
        for j in 0..r {
            jw.offer(j, i, jac[j * k + i], (plus[j] - minus[j]) / step);
        }
        // Column i of the weighted Hessian: d/dx_i of sum_j w_j grad out_j.
        for c in 0..k {
            let gp: f64 = (0..r).map(|j| w[j] * jp[j * k + c]).sum();
            let gm: f64 = (0..r).map(|j| w[j] * jm[j * k + c]).sum();
            hw.offer(c, i, hess[c * k + i], (gp - gm) / step);
        }
    }
    let passed = jw.error <= opts.tol_jacobian && hw.error <= opts.tol_hessian;
    DerivativeCheck {
        jacobian: jw,
        hessian: hw,
        passed,
    }
}
