//! The user's functions: objective terms and constraint families are [`Block`]s.

use autodiff::{BlockFn, CheckOptions, DerivativeCheck, Scalar};
use std::any::Any;

/// A function written once, generic over the number type, evaluated block by block.
///
/// For a constraint family, one call computes all the rows of one block (the trailing index
/// dimensions) from the variables that block reads, so that work shared by those rows (one
/// forward-kinematics evaluation per time step, say) is done once. For an objective term, a block
/// writes one value; the term is the sum over its blocks.
///
/// * `index`: the values of the block's index tuple (the family's leading dimensions);
/// * `x`: the variables the block reads, in the order they were declared;
/// * `out`: the block's rows, zero on entry.
///
/// The parameters of the function are the fields of the implementing type; they can be changed
/// after compilation with [`crate::Problem::block_mut`] without rebuilding the structure.
pub trait Block: Send + Sync + 'static {
    /// Evaluates the block.
    fn eval<S: Scalar>(&self, index: &[usize], x: &[S], out: &mut [S]);

    /// Evaluates only the rows `wanted` of the block (positions in `out`, increasing); the
    /// other entries of `out` may be left as they are (zero). A restricted problem
    /// ([`crate::Problem::restrict`]) calls it for a block of which it carries only some rows.
    /// The default evaluates every row; a block whose rows are costly one by one (a
    /// sphere-obstacle pair each) implements it so that a working set pays only for its rows.
    fn eval_rows<S: Scalar>(&self, index: &[usize], x: &[S], wanted: &[usize], out: &mut [S]) {
        let _ = wanted;
        self.eval(index, x, out)
    }
}

/// A block bound to its index tuple (and the rows wanted of it), as `autodiff` wants it.
struct At<'a, B> {
    block: &'a B,
    index: &'a [usize],
    wanted: Option<&'a [usize]>,
}

impl<B: Block> BlockFn for At<'_, B> {
    #[inline]
    fn eval<S: Scalar>(&self, x: &[S], out: &mut [S]) {
        match self.wanted {
            Some(w) => self.block.eval_rows(self.index, x, w, out),
            None => self.block.eval(self.index, x, out),
        }
    }
}

fn at<'a, B>(block: &'a B, index: &'a [usize], wanted: Option<&'a [usize]>) -> At<'a, B> {
    At {
        block,
        index,
        wanted,
    }
}

/// Object-safe face of a [`Block`], so that a model can hold blocks of different types.
pub(crate) trait ErasedBlock: Send + Sync {
    fn values(&self, index: &[usize], wanted: Option<&[usize]>, x: &[f64], out: &mut [f64]);
    fn jacobian(
        &self,
        index: &[usize],
        wanted: Option<&[usize]>,
        x: &[f64],
        vals: &mut [f64],
        jac: &mut [f64],
    );
    fn hessian(
        &self,
        index: &[usize],
        wanted: Option<&[usize]>,
        x: &[f64],
        w: &[f64],
        h: &mut [f64],
    );
    fn check(
        &self,
        index: &[usize],
        x: &[f64],
        r: usize,
        w: &[f64],
        opts: &CheckOptions,
    ) -> DerivativeCheck;
    fn as_any(&self) -> &dyn Any;
    fn as_any_mut(&mut self) -> &mut dyn Any;
    fn type_name(&self) -> &'static str;
}

impl<B: Block> ErasedBlock for B {
    fn values(&self, index: &[usize], wanted: Option<&[usize]>, x: &[f64], out: &mut [f64]) {
        autodiff::values(&at(self, index, wanted), x, out)
    }
    fn jacobian(
        &self,
        index: &[usize],
        wanted: Option<&[usize]>,
        x: &[f64],
        vals: &mut [f64],
        jac: &mut [f64],
    ) {
        autodiff::jacobian(&at(self, index, wanted), x, vals, jac)
    }
    fn hessian(
        &self,
        index: &[usize],
        wanted: Option<&[usize]>,
        x: &[f64],
        w: &[f64],
        h: &mut [f64],
    ) {
        autodiff::hessian_weighted_ff(&at(self, index, wanted), x, w, h)
    }
    fn check(
        &self,
        index: &[usize],
        x: &[f64],
        r: usize,
        w: &[f64],
        opts: &CheckOptions,
    ) -> DerivativeCheck {
        autodiff::check_block(&at(self, index, None), r, x, w, opts)
    }
    fn as_any(&self) -> &dyn Any {
        self
    }
    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
    fn type_name(&self) -> &'static str {
        std::any::type_name::<B>()
    }
}
