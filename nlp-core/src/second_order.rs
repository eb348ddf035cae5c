//! The second-order check of a first-order point: the curvature of the Lagrangian along the
//! directions that keep every active row and bound, for solvers whose answers carry no
//! second-order guarantee (NLopt's, checked with estimated multipliers).

use crate::problem::Problem;
use crate::report::Multipliers;
use crate::EvalError;

/// A row or bound counts as active when its slack is at most this times `max(1, |bound|)`:
/// the recheck's own feasibility tolerance (1e-6, `backends`' `feasibility_tol`), so that a
/// side the recheck would call violated one step further out is kept.
pub const ACTIVE_SLACK: f64 = 1e-6;

/// What [`Problem::second_order`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct SecondOrder {
    /// Active rows and bounds (equalities included).
    pub active: usize,
    /// The dimension of the directions that keep them all (the null space of their gradients).
    pub free_directions: usize,
    /// The smallest eigenvalue of the reduced Hessian `Z^T (hess f + sum lambda_i hess g_i) Z`
    /// (`Z` an orthonormal basis of those directions); `+inf` when there are none.
    pub min_curvature: f64,
    /// `max(1, largest |entry|)` of the Hessian of the Lagrangian: the scale of
    /// `min_curvature`.
    pub scale: f64,
    /// The variable with the largest component of the direction of least curvature.
    pub worst_variable: String,
}

impl Problem {
    /// The second-order check at `x` with multipliers `mult` (Ipopt's sign convention): the
    /// rows and bounds within [`ACTIVE_SLACK`] of a side, or with a nonzero multiplier, are
    /// active; `Z` is an orthonormal basis of the directions orthogonal to their gradients;
    /// the smallest eigenvalue of `Z^T H Z` (Jacobi's method) is the least curvature of the
    /// Lagrangian along them. Those directions lie in the critical cone, so a clearly negative
    /// value proves that a first-order point is not a local minimum (Nocedal and Wright,
    /// *Numerical Optimization*, 2nd ed., theorem 12.5, the second-order necessary condition).
    /// Dense: meant for problems with few variables.
    pub fn second_order(&self, x: &[f64], mult: &Multipliers) -> Result<SecondOrder, EvalError> {
        let (n, m) = (self.n(), self.m());
        let mut g = vec![0.0; m];
        let mut jv = vec![0.0; self.jacobian_structure().0.len()];
        self.constraints_and_jacobian(x, &mut g, &mut jv)?;
        let near = |value: f64, bound: f64| {
            bound.is_finite() && (value - bound).abs() <= ACTIVE_SLACK * bound.abs().max(1.0)
        };
        let (lo, hi) = (self.g_lower(), self.g_upper());
        let row_active: Vec<bool> = (0..m)
            .map(|i| mult.rows[i] != 0.0 || near(g[i], lo[i]) || near(g[i], hi[i]))
            .collect();
        // The active gradients, dense.
        let mut rows_of: Vec<Option<usize>> = vec![None; m];
        let mut grads: Vec<Vec<f64>> = Vec::new();
        for (i, &a) in row_active.iter().enumerate() {
            if a {
                rows_of[i] = Some(grads.len());
                grads.push(vec![0.0; n]);
            }
        }
        let (jr, jc) = self.jacobian_structure();
        for ((&i, &j), &v) in jr.iter().zip(jc).zip(&jv) {
            if let Some(k) = rows_of[i] {
                grads[k][j] += v;
            }
        }
        let (xl, xu) = (self.x_lower(), self.x_upper());
        for j in 0..n {
            let at_bound = mult.lower[j] != 0.0
                || mult.upper[j] != 0.0
                || near(x[j], xl[j])
                || near(x[j], xu[j]);
            if at_bound {
                let mut e = vec![0.0; n];
                e[j] = 1.0;
                grads.push(e);
            }
        }
        let active = grads.len();
        // An orthonormal basis of the span of the active gradients, then of its complement
        // (modified Gram-Schmidt, twice: the basis is tiny and accuracy matters more).
        let mut basis: Vec<Vec<f64>> = Vec::new();
        let add = |v: &[f64], basis: &mut Vec<Vec<f64>>| -> bool {
            let norm0 = dot(v, v).sqrt();
            if norm0 == 0.0 {
                return false;
            }
            let mut w: Vec<f64> = v.iter().map(|a| a / norm0).collect();
            for _ in 0..2 {
                for b in basis.iter() {
                    let d = dot(&w, b);
                    w.iter_mut().zip(b).for_each(|(wi, bi)| *wi -= d * bi);
                }
            }
            let norm = dot(&w, &w).sqrt();
            // Dependent on the basis up to round-off.
            if norm <= 1e-8 {
                return false;
            }
            w.iter_mut().for_each(|wi| *wi /= norm);
            basis.push(w);
            true
        };
        for v in &grads {
            add(v, &mut basis);
        }
        let rank = basis.len();
        for j in 0..n {
            let mut e = vec![0.0; n];
            e[j] = 1.0;
            add(&e, &mut basis);
        }
        let z: Vec<Vec<f64>> = basis.split_off(rank);
        // The Hessian of the Lagrangian, dense and symmetric.
        let (hr, hc) = self.hessian_structure();
        let mut hv = vec![0.0; hr.len()];
        self.hessian_values(x, 1.0, &mult.rows, &mut hv)?;
        let mut h = vec![0.0; n * n];
        for ((&r, &c), &v) in hr.iter().zip(hc).zip(&hv) {
            h[r * n + c] += v;
            if r != c {
                h[c * n + r] += v;
            }
        }
        let scale = h.iter().fold(1.0f64, |s, v| s.max(v.abs()));
        let k = z.len();
        if k == 0 {
            return Ok(SecondOrder {
                active,
                free_directions: 0,
                min_curvature: f64::INFINITY,
                scale,
                worst_variable: String::new(),
            });
        }
        let hz: Vec<Vec<f64>> = z
            .iter()
            .map(|zc| (0..n).map(|r| dot(&h[r * n..(r + 1) * n], zc)).collect())
            .collect();
        let mut red = vec![0.0; k * k];
        for a in 0..k {
            for b in 0..k {
                red[a * k + b] = dot(&z[a], &hz[b]);
            }
        }
        let (values, vectors) = jacobi_eigen(&mut red, k);
        let (imin, &lmin) = values
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1))
            .expect("k > 0");
        // The direction in the variables: Z times the eigenvector.
        let dir: Vec<f64> = (0..n)
            .map(|j| (0..k).map(|a| z[a][j] * vectors[a * k + imin]).sum())
            .collect();
        let jmax = (0..n)
            .max_by(|&a, &b| dir[a].abs().total_cmp(&dir[b].abs()))
            .unwrap_or(0);
        Ok(SecondOrder {
            active,
            free_directions: k,
            min_curvature: lmin,
            scale,
            worst_variable: self.var_label(jmax),
        })
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Eigenvalues and eigenvectors (columns of the returned row-major `k x k` matrix) of the
/// symmetric `a` by the cyclic Jacobi method (Golub and Van Loan, *Matrix Computations*, 4th
/// ed., algorithm 8.5.3), until the off-diagonal part is below round-off; `a` is overwritten.
fn jacobi_eigen(a: &mut [f64], k: usize) -> (Vec<f64>, Vec<f64>) {
    let mut v = vec![0.0; k * k];
    for i in 0..k {
        v[i * k + i] = 1.0;
    }
    let norm: f64 = a.iter().map(|x| x * x).sum::<f64>().sqrt();
    for _sweep in 0..100 {
        let off: f64 = (0..k)
            .flat_map(|p| (0..k).filter(move |&q| q != p).map(move |q| (p, q)))
            .map(|(p, q)| a[p * k + q] * a[p * k + q])
            .sum::<f64>()
            .sqrt();
        if off <= f64::EPSILON * norm {
            break;
        }
        for p in 0..k {
            for q in p + 1..k {
                let apq = a[p * k + q];
                if apq == 0.0 {
                    continue;
                }
                let tau = (a[q * k + q] - a[p * k + p]) / (2.0 * apq);
                let t = tau.signum() / (tau.abs() + (1.0 + tau * tau).sqrt());
                let t = if tau == 0.0 { 1.0 } else { t };
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = t * c;
                for r in 0..k {
                    let (arp, arq) = (a[r * k + p], a[r * k + q]);
                    a[r * k + p] = c * arp - s * arq;
                    a[r * k + q] = s * arp + c * arq;
                }
                for r in 0..k {
                    let (apr, aqr) = (a[p * k + r], a[q * k + r]);
                    a[p * k + r] = c * apr - s * aqr;
                    a[q * k + r] = s * apr + c * aqr;
                }
                for r in 0..k {
                    let (vrp, vrq) = (v[r * k + p], v[r * k + q]);
                    v[r * k + p] = c * vrp - s * vrq;
                    v[r * k + q] = s * vrp + c * vrq;
                }
            }
        }
    }
    ((0..k).map(|i| a[i * k + i]).collect(), v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jacobi_finds_the_eigenvalues() {
        // [[2, 1], [1, 2]]: 1 and 3; [[0, 1], [1, 0]]: -1 and 1.
        for (mut a, want) in [
            (vec![2.0, 1.0, 1.0, 2.0], [1.0, 3.0]),
            (vec![0.0, 1.0, 1.0, 0.0], [-1.0, 1.0]),
        ] {
            let (mut vals, vecs) = jacobi_eigen(&mut a, 2);
            vals.sort_by(f64::total_cmp);
            assert!((vals[0] - want[0]).abs() < 1e-14 && (vals[1] - want[1]).abs() < 1e-14);
            let col0 = [vecs[0], vecs[2]];
            assert!((dot(&col0, &col0) - 1.0).abs() < 1e-14);
        }
    }
}
