//! Derivative drivers: values, dense Jacobians and weighted Hessians of one block.

use crate::BlockFn;
use num_dual::{Dual2SVec64, DualSVec64, HyperDualSVec64};

/// Up to this many inputs a block is differentiated in a single forward pass; above it the
/// inputs are seeded in chunks.
pub const MAX_STATIC_INPUTS: usize = 16;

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
        10 => pass!(10),
        11 | 12 => pass!(12),
        13..=16 => pass!(16),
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
/// and symmetric. `w` has one weight per output. `h` is overwritten.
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
        10 => pass!(10),
        11 | 12 => pass!(12),
        13..=16 => pass!(16),
        _ => {
            let chunks = k.div_ceil(HESS_CHUNK);
            for a in 0..chunks {
                for b in a..chunks {
                    hess_cross_pass(f, x, w, a * HESS_CHUNK, b * HESS_CHUNK, h);
                }
            }
        }
    }
}

/// [`hessian_weighted`] by forward over forward: `k` passes, pass `a` a
/// `HyperDualSVec64<1, a + 1>` seeding input `a` in the first direction and inputs `0..=a` in
/// the second, which gives the lower triangle of row `a` of the Hessian (written to both
/// triangles). Above [`MAX_STATIC_INPUTS`] inputs it is [`hessian_weighted`].
pub fn hessian_weighted_ff<F: BlockFn + ?Sized>(f: &F, x: &[f64], w: &[f64], h: &mut [f64]) {
    let k = x.len();
    debug_assert_eq!(h.len(), k * k);
    if k > MAX_STATIC_INPUTS {
        return hessian_weighted(f, x, w, h);
    }
    h.fill(0.0);
    for a in 0..k {
        macro_rules! row {
            ($($n:literal)*) => {
                match a + 1 {
                    $($n => hess_row_pass::<F, $n>(f, x, w, a, h),)*
                    _ => unreachable!(),
                }
            };
        }
        row!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16);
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
