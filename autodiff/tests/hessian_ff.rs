//! The forward-over-forward Hessian driver against the `Dual2SVec64` one (issue 6): the same
//! weighted Hessian to 1e-12, symmetric, for every width.

use autodiff::{hessian_weighted, hessian_weighted_ff, BlockFn, Scalar};

/// A dense nonlinear map coupling all inputs.
struct Dense;

impl BlockFn for Dense {
    fn eval<S: Scalar>(&self, x: &[S], out: &mut [S]) {
        for (j, o) in out.iter_mut().enumerate() {
            let mut s = S::cst(0.0);
            for (i, &xi) in x.iter().enumerate() {
                let c = 1.0 + ((i * 7 + j * 3) % 5) as f64 * 0.1;
                s += (xi * c).sin() * x[(i + j + 1) % x.len()];
            }
            *o = s + x[j % x.len()].exp() * 0.5 + (x[0] * x[x.len() - 1]).sqrt();
        }
    }
}

#[test]
fn forward_over_forward_equals_dual2() {
    for k in 1..=20 {
        let x: Vec<f64> = (0..k).map(|i| 0.3 + 0.17 * i as f64).collect();
        let w = [0.7, -1.3, 0.4, 0.0];
        let (mut a, mut b) = (vec![0.0; k * k], vec![0.0; k * k]);
        hessian_weighted(&Dense, &x, &w, &mut a);
        hessian_weighted_ff(&Dense, &x, &w, &mut b);
        for r in 0..k {
            for c in 0..k {
                let (u, v) = (a[r * k + c], b[r * k + c]);
                assert!(
                    (u - v).abs() <= 1e-12 * (1.0 + u.abs()),
                    "k = {k}, ({r}, {c}): {u} against {v}"
                );
                assert_eq!(b[r * k + c], b[c * k + r]);
            }
        }
    }
}
