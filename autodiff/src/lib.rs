//! Forward-mode automatic differentiation for the project, on top of `num-dual`.
//!
//! A model's mathematics is written once, generic over [`Scalar`], and the drivers in this crate
//! choose the number type:
//!
//! * [`values`] evaluates in plain `f64`;
//! * [`jacobian`] computes the dense `r x k` Jacobian of a block in one forward pass with a
//!   static-size vector dual (`DualSVec64<N>`), choosing `N` at run time: the number of inputs up
//!   to [`EXACT_WIDTHS`] (9), 16 from 10 to 16 inputs, chunks of 16 inputs per pass above that
//!   (each width compiles every block once more: the widths are few, issue 13);
//! * [`hessian_weighted`] computes `sum_j w_j * d2 g_j / dx2`, the piece of the Hessian of a
//!   Lagrangian that one block contributes, with `Dual2SVec64<N>` (cross blocks of
//!   `HyperDualSVec64<8, 8>` above 16 inputs);
//! * [`hessian_weighted_ff`] computes the same by forward over forward, one
//!   `HyperDualSVec64<1, a + 1>` pass per row `a` of the lower triangle (`<1, 16>` for the rows
//!   past the 9th): about 1.5x faster than `Dual2SVec64<9>` on a 9-input chain, equal to 1e-12;
//!   `nlp-core` uses it (issue 6);
//! * [`check_block`] compares the Jacobian and [`hessian_weighted_ff`] against central finite
//!   differences (and, for an entry they do not confirm, at a tenth of the step, row by row and
//!   one-sided: an exact derivative at a kink).
//!
//! ```
//! use autodiff::{jacobian, BlockFn, Scalar};
//!
//! /// g(x) = (x0 * x1, sin(x0))
//! struct G;
//! impl BlockFn for G {
//!     fn eval<S: Scalar>(&self, x: &[S], out: &mut [S]) {
//!         out[0] = x[0] * x[1];
//!         out[1] = x[0].sin();
//!     }
//! }
//! let mut vals = [0.0; 2];
//! let mut jac = [0.0; 4];
//! jacobian(&G, &[2.0, 3.0], &mut vals, &mut jac);
//! assert_eq!(vals[0], 6.0);
//! assert_eq!(&jac[..2], &[3.0, 2.0]);
//! assert!((jac[2] - 2.0f64.cos()).abs() < 1e-15);
//! assert_eq!(jac[3], 0.0);
//! ```

mod check;
mod drivers;

pub use check::{check_block, CheckOptions, DerivativeCheck, Difference, KinkEntry, WorstEntry};
pub use drivers::{
    hessian_weighted, hessian_weighted_ff, jacobian, values, EXACT_WIDTHS, MAX_STATIC_INPUTS,
};
pub use num_dual;
pub use num_dual::{DualNum, DualStruct};

/// The number type user code is generic over: `f64` itself and every dual number of `num-dual`
/// whose primitive is `f64` and that is `Copy` (the static-size vector duals).
///
/// Constants enter as `S::from(2.0)` or on the right of an operator (`x * 2.0`, `x - 1.0`);
/// [`Scalar::value`] gives the real part as `f64`.
pub trait Scalar: DualNum<Primitive = f64> + Copy + Send + Sync {
    /// A constant of this number type.
    #[inline]
    fn cst(v: f64) -> Self {
        Self::from(v)
    }

    /// The real part, as `f64`.
    #[inline]
    fn value(&self) -> f64 {
        self.re()
    }
}

impl<T> Scalar for T where T: DualNum<Primitive = f64> + Copy + Send + Sync {}

/// A block: a function written once that reads `k` inputs and writes `r` outputs.
///
/// `out` arrives filled with zeros and has the length the caller declared; `x` has the length of
/// the inputs. The same code runs with `f64` for values and with dual numbers for derivatives.
pub trait BlockFn {
    /// Evaluates the block at `x`, writing every output into `out`.
    fn eval<S: Scalar>(&self, x: &[S], out: &mut [S]);
}

impl<B: BlockFn + ?Sized> BlockFn for &B {
    #[inline]
    fn eval<S: Scalar>(&self, x: &[S], out: &mut [S]) {
        (**self).eval(x, out)
    }
}
