//! Derivative drivers: values, dense Jacobians and weighted Hessians of one block.
//!
//! Every dual-number width a driver can choose compiles the block's code once more (in the
//! crate that defines the block), so the widths are few (issue 13, item 5): exact widths up to
//! [`EXACT_WIDTHS`] inputs (the planner's blocks read 7 or 9), one width of
//! [`MAX_STATIC_INPUTS`] for 10 to 16 inputs, and chunks above. Per block type that is 21
//! instantiations on the model's path ([`jacobian`], [`hessian_weighted_ff`]), against 41
//! before (12 Jacobian widths, 16 forward-over-forward rows, 13 `Dual2` widths for the check).

use crate::BlockFn;
use num_dual::{Dual2SVec64, DualSVec64, HyperDualSVec64};

/// Up to this many inputs a block is differentiated in a single forward pass; above it the
/// inputs are seeded in chunks.
pub const MAX_STATIC_INPUTS: usize = 16;

/// Up to this many inputs (the planner's bounce problems read 9: 7 arm joints and 2 hand
/// joints) the dual width is the number of inputs; from `EXACT_WIDTHS + 1` to
/// [`MAX_STATIC_INPUTS`] it is [`MAX_STATIC_INPUTS`], the unused directions seeded with zero.
pub const EXACT_WIDTHS: usize = 9;

/// Width of one chunk of the cross Hessian for blocks with more than [`MAX_STATIC_INPUTS`] inputs.
const HESS_CHUNK: usize = 8;

/// Evaluates the block in `f64`. `out` is zeroed first.
pub fn values<F: BlockFn + ?Sized>(f: &F, x: &[f64], out: &mut [f64]) {
    out.fill(0.0);
    f.eval(x, out);
}

/// Values and the dense Jacobian of a block.
///
/// `vals` has the block's `r` outputs, `jac` is `r x k` in row-major order (`jac[j * k + i]` is
/// `d out_j / d x_i`), where `k = x.len()`. Both are overwritten.
pub fn jacobian<F: BlockFn + ?Sized>(f: &F, x: &[f64], vals: &mut [f64], jac: &mut [f64]) {
    let k = x.len();
    debug_assert_eq!(jac.len(), vals.len() * k);
    jac.fill(0.0);
    macro_rules! pass {
        ($n:literal) => {
            jac_pass::<F, $n>(f, x, 0, vals, jac)
        };
    }
    match k {
        0 => values(f, x, vals),
        1 => pass!(1),
        2 => pass!(2),
        3 => pass!(3),
        4 => pass!(4),
        5 => pass!(5),
        6 => pass!(6),
        7 => pass!(7),
        8 => pass!(8),
        9 => pass!(9),
        _ => {
            let mut start = 0;
            while start < k {
                jac_pass::<F, MAX_STATIC_INPUTS>(f, x, start, vals, jac);
                start += MAX_STATIC_INPUTS;
            }
        }
    }
}

/// One forward pass seeding inputs `start..start + N` (those that exist).
fn jac_pass<F: BlockFn + ?Sized, const N: usize>(
    f: &F,
    x: &[f64],
    start: usize,
    vals: &mut [f64],
    jac: &mut [f64],
) {
    let k = x.len();
    let xs: Vec<DualSVec64<N>> = x
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            let d = DualSVec64::<N>::from_re(v);
            if i >= start && i < start + N {
                d.derivative(i - start)
            } else {
                d
            }
        })
        .collect();
    let mut out = vec![DualSVec64::<N>::from_re(0.0); vals.len()];
    f.eval(&xs, &mut out);
    for (j, o) in out.iter().enumerate() {
        vals[j] = o.re;
        if let Some(eps) = &o.eps.0 {
            for c in 0..N.min(k - start) {
                jac[j * k + start + c] = eps[c];
            }
        }
    }
}

/// The weighted Hessian `h = sum_j w[j] * d2 out_j / dx2` of a block, dense `k x k`, row-major
/// and symmetric, in one `Dual2SVec64` pass (cross blocks of `HyperDualSVec64<8, 8>` above
/// [`MAX_STATIC_INPUTS`] inputs). `w` has one weight per output. `h` is overwritten.
///
/// The reference for [`hessian_weighted_ff`], which the model uses; nothing on the model's
/// path calls it, so a block is compiled at these widths only where this is called.
pub fn hessian_weighted<F: BlockFn + ?Sized>(f: &F, x: &[f64], w: &[f64], h: &mut [f64]) {
    let k = x.len();
    debug_assert_eq!(h.len(), k * k);
    h.fill(0.0);
    macro_rules! pass {
        ($n:literal) => {
            hess_pass::<F, $n>(f, x, w, h)
        };
    }
    match k {
        0 => {}
        1 => pass!(1),
        2 => pass!(2),
        3 => pass!(3),
        4 => pass!(4),
        5 => pass!(5),
        6 => pass!(6),
        7 => pass!(7),
        8 => pass!(8),
        9 => pass!(9),
        10..=16 => pass!(16),
        _ => hess_chunked(f, x, w, h),
    }
}

/// [`hessian_weighted`] by forward over forward: one pass per row `a` of the lower triangle, a
/// `HyperDualSVec64<1, N>` seeding input `a` in the first direction and inputs `0..N` in the
/// second (`N = a + 1` up to [`EXACT_WIDTHS`], [`MAX_STATIC_INPUTS`] above), which gives row
/// `a` of the Hessian up to its diagonal (written to both triangles). Above
/// [`MAX_STATIC_INPUTS`] inputs, cross blocks of `HyperDualSVec64<8, 8>`.
pub fn hessian_weighted_ff<F: BlockFn + ?Sized>(f: &F, x: &[f64], w: &[f64], h: &mut [f64]) {
    let k = x.len();
    debug_assert_eq!(h.len(), k * k);
    h.fill(0.0);
    if k > MAX_STATIC_INPUTS {
        return hess_chunked(f, x, w, h);
    }
    for a in 0..k {
        match a + 1 {
            1 => hess_row_pass::<F, 1>(f, x, w, a, h),
            2 => hess_row_pass::<F, 2>(f, x, w, a, h),
            3 => hess_row_pass::<F, 3>(f, x, w, a, h),
            4 => hess_row_pass::<F, 4>(f, x, w, a, h),
            5 => hess_row_pass::<F, 5>(f, x, w, a, h),
            6 => hess_row_pass::<F, 6>(f, x, w, a, h),
            7 => hess_row_pass::<F, 7>(f, x, w, a, h),
            8 => hess_row_pass::<F, 8>(f, x, w, a, h),
            9 => hess_row_pass::<F, 9>(f, x, w, a, h),
            _ => hess_row_pass::<F, MAX_STATIC_INPUTS>(f, x, w, a, h),
        }
    }
}

fn hess_row_pass<F: BlockFn + ?Sized, const N: usize>(
    f: &F,
    x: &[f64],
    w: &[f64],
    a: usize,
    h: &mut [f64],
) {
    let k = x.len();
    let xs: Vec<HyperDualSVec64<1, N>> = x
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            let d = HyperDualSVec64::<1, N>::from_re(v);
            let d = if i < N { d.derivative2(i) } else { d };
            if i == a {
                d.derivative1(0)
            } else {
                d
            }
        })
        .collect();
    let mut out = vec![HyperDualSVec64::<1, N>::from_re(0.0); w.len()];
    f.eval(&xs, &mut out);
    for (o, &wj) in out.iter().zip(w) {
        if wj == 0.0 {
            continue;
        }
        if let Some(m) = &o.eps1eps2.0 {
            for c in 0..=a {
                let v = wj * m[(0, c)];
                h[a * k + c] += v;
                if c != a {
                    h[c * k + a] += v;
                }
            }
        }
    }
}

fn hess_pass<F: BlockFn + ?Sized, const N: usize>(f: &F, x: &[f64], w: &[f64], h: &mut [f64]) {
    let k = x.len();
    let xs: Vec<Dual2SVec64<N>> = x
        .iter()
        .enumerate()
        .map(|(i, &v)| Dual2SVec64::<N>::from_re(v).derivative(i))
        .collect();
    let mut out = vec![Dual2SVec64::<N>::from_re(0.0); w.len()];
    f.eval(&xs, &mut out);
    for (o, &wj) in out.iter().zip(w) {
        if wj == 0.0 {
            continue;
        }
        if let Some(v2) = &o.v2.0 {
            for r in 0..k {
                for c in 0..k {
                    h[r * k + c] += wj * v2[(r, c)];
                }
            }
        }
    }
}

/// The weighted Hessian of a block of more than [`MAX_STATIC_INPUTS`] inputs by cross blocks
/// of [`HESS_CHUNK`] inputs (`h` zero on entry).
fn hess_chunked<F: BlockFn + ?Sized>(f: &F, x: &[f64], w: &[f64], h: &mut [f64]) {
    let chunks = x.len().div_ceil(HESS_CHUNK);
    for a in 0..chunks {
        for b in a..chunks {
            hess_cross_pass(f, x, w, a * HESS_CHUNK, b * HESS_CHUNK, h);
        }
    }
}

/// Cross Hessian of inputs `ra..ra+8` against `cb..cb+8`, written to both triangles.
fn hess_cross_pass<F: BlockFn + ?Sized>(
    f: &F,
    x: &[f64],
    w: &[f64],
    ra: usize,
    cb: usize,
    h: &mut [f64],
) {
    const C: usize = HESS_CHUNK;
    let k = x.len();
    let xs: Vec<HyperDualSVec64<C, C>> = x
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            let mut d = HyperDualSVec64::<C, C>::from_re(v);
            if i >= ra && i < ra + C {
                d = d.derivative1(i - ra);
            }
            if i >= cb && i < cb + C {
                d = d.derivative2(i - cb);
            }
            d
        })
        .collect();
    let mut out = vec![HyperDualSVec64::<C, C>::from_re(0.0); w.len()];
    f.eval(&xs, &mut out);
    for (o, &wj) in out.iter().zip(w) {
        if wj == 0.0 {
            continue;
        }
        if let Some(m) = &o.eps1eps2.0 {
            for r in 0..C.min(k - ra) {
                for c in 0..C.min(k - cb) {
                    let v = wj * m[(r, c)];
                    h[(ra + r) * k + cb + c] += v;
                    if ra != cb {
                        h[(cb + c) * k + ra + r] += v;
                    }
                }
            }
        }
    }
}
