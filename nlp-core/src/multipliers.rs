//! Multipliers estimated by the model at a point, for solvers that give none (NLopt): a
//! nonnegative least-squares fit of the KKT conditions over the rows and bounds that are
//! (nearly) active, so that [`Problem::report`] can compute a KKT residual for their answers.

use crate::problem::Problem;
use crate::report::Multipliers;
use crate::EvalError;

/// Rows and bounds whose slack is at most this are candidates for a nonzero multiplier. A
/// multiplier of order 1 on a row with a slack of 1e-3 already makes the complementarity 1e-3,
/// a thousand times the 1e-6 a verified optimum allows (the regress rule, README), so rows
/// farther away cannot carry a multiplier of a verified optimum; nearer ones are weighed by
/// their slack in the fit (below).
pub const CANDIDATE_SLACK: f64 = 1e-3;

/// A column of the fit: which multiplier it is and its sign (the fitted value is `>= 0`).
#[derive(Clone, Copy)]
enum Col {
    /// Row `i`, multiplier `sign * u` (`+1` at the upper side, `-1` at the lower side).
    Row(usize, f64),
    /// The lower bound of variable `j`.
    Lower(usize),
    /// The upper bound of variable `j`.
    Upper(usize),
}

impl Problem {
    /// Multipliers at `x` in Ipopt's sign convention (see [`Multipliers`]), estimated by the
    /// model: among the rows and bounds within [`CANDIDATE_SLACK`] of a side (equalities
    /// always), the multipliers of the right sign that minimise
    /// `|grad f + J^T lambda - z_L + z_U|^2 + sum (slack_i lambda_i)^2` (stationarity and
    /// complementarity together), by Lawson and Hanson's nonnegative least squares (*Solving
    /// Least Squares Problems*, 1974, ch. 23). Every other multiplier is zero. Pass them to
    /// [`Problem::report`] for the KKT residual of a point found by a solver without
    /// multipliers.
    pub fn estimate_multipliers(&self, x: &[f64]) -> Result<Multipliers, EvalError> {
        let (n, m) = (self.n(), self.m());
        if x.len() != n {
            return Err(EvalError::Length {
                what: "x",
                expected: n,
                got: x.len(),
            });
        }
        let mut grad = vec![0.0; n];
        self.gradient(x, &mut grad)?;
        let mut g = vec![0.0; m];
        let mut jv = vec![0.0; self.jacobian_structure().0.len()];
        self.constraints_and_jacobian(x, &mut g, &mut jv)?;
        // Dense Jacobian rows of the candidates only.
        let (lo, hi) = (self.g_lower(), self.g_upper());
        let mut cols: Vec<(Col, f64)> = Vec::new();
        for i in 0..m {
            if lo[i] == hi[i] {
                cols.push((Col::Row(i, 1.0), 0.0));
                cols.push((Col::Row(i, -1.0), 0.0));
                continue;
            }
            if hi[i].is_finite() && hi[i] - g[i] <= CANDIDATE_SLACK {
                cols.push((Col::Row(i, 1.0), (hi[i] - g[i]).max(0.0)));
            }
            if lo[i].is_finite() && g[i] - lo[i] <= CANDIDATE_SLACK {
                cols.push((Col::Row(i, -1.0), (g[i] - lo[i]).max(0.0)));
            }
        }
        let (xl, xu) = (self.x_lower(), self.x_upper());
        for j in 0..n {
            if xl[j].is_finite() && x[j] - xl[j] <= CANDIDATE_SLACK {
                cols.push((Col::Lower(j), (x[j] - xl[j]).max(0.0)));
            }
            if xu[j].is_finite() && xu[j] - x[j] <= CANDIDATE_SLACK {
                cols.push((Col::Upper(j), (xu[j] - x[j]).max(0.0)));
            }
        }
        let k = cols.len();
        let mut mult = Multipliers {
            rows: vec![0.0; m],
            lower: vec![0.0; n],
            upper: vec![0.0; n],
        };
        if k == 0 {
            return Ok(mult);
        }
        let mut row_of = vec![usize::MAX; m];
        for (c, (col, _)) in cols.iter().enumerate() {
            if let Col::Row(i, _) = *col {
                if row_of[i] == usize::MAX {
                    row_of[i] = c;
                }
            }
        }
        // A: (n + k) x k, column-major; the first n rows are stationarity, the next k the
        // slack-weighted complementarity.
        let rows = n + k;
        let mut a = vec![0.0; rows * k];
        let (jr, jc) = self.jacobian_structure();
        for ((&i, &j), &v) in jr.iter().zip(jc).zip(&jv) {
            if row_of[i] == usize::MAX {
                continue;
            }
            for (c, (col, _)) in cols.iter().enumerate().skip(row_of[i]) {
                match *col {
                    Col::Row(r, sign) if r == i => a[c * rows + j] += sign * v,
                    Col::Row(r, _) if r != i => break,
                    _ => break,
                }
            }
        }
        for (c, &(col, slack)) in cols.iter().enumerate() {
            match col {
                Col::Lower(j) => a[c * rows + j] = -1.0,
                Col::Upper(j) => a[c * rows + j] = 1.0,
                Col::Row(..) => {}
            }
            a[c * rows + n + c] = slack;
        }
        let mut b = vec![0.0; rows];
        for j in 0..n {
            b[j] = -grad[j];
        }
        let u = nnls(&a, rows, k, &b);
        for (&(col, _), &v) in cols.iter().zip(&u) {
            match col {
                Col::Row(i, sign) => mult.rows[i] += sign * v,
                Col::Lower(j) => mult.lower[j] = v,
                Col::Upper(j) => mult.upper[j] = v,
            }
        }
        Ok(mult)
    }
}

/// `A^T r` for column `c` of the column-major `a` (`rows` rows).
fn dot_col(a: &[f64], rows: usize, c: usize, r: &[f64]) -> f64 {
    a[c * rows..(c + 1) * rows]
        .iter()
        .zip(r)
        .map(|(x, y)| x * y)
        .sum()
}

/// Nonnegative least squares, `min |A u - b|` over `u >= 0`: Lawson and Hanson's active-set
/// algorithm NNLS (1974, ch. 23), with at most `3 k` outer iterations (their own bound).
fn nnls(a: &[f64], rows: usize, k: usize, b: &[f64]) -> Vec<f64> {
    let mut u = vec![0.0; k];
    let mut passive = vec![false; k];
    let scale = a.iter().fold(0.0f64, |s, v| s.max(v.abs())).max(1.0)
        * b.iter().fold(0.0f64, |s, v| s.max(v.abs())).max(1.0);
    // Round-off bound on the dual vector: a few units in the last place of its entries.
    let tol = 10.0 * f64::EPSILON * scale * rows as f64;
    let residual = |u: &[f64]| {
        let mut r = b.to_vec();
        for (c, &uc) in u.iter().enumerate() {
            if uc != 0.0 {
                for (ri, &av) in r.iter_mut().zip(&a[c * rows..(c + 1) * rows]) {
                    *ri -= av * uc;
                }
            }
        }
        r
    };
    for _ in 0..3 * k {
        let r = residual(&u);
        let best = (0..k)
            .filter(|&c| !passive[c])
            .map(|c| (c, dot_col(a, rows, c, &r)))
            .max_by(|x, y| x.1.total_cmp(&y.1));
        let Some((t, w)) = best else { break };
        if w <= tol {
            break;
        }
        passive[t] = true;
        loop {
            let set: Vec<usize> = (0..k).filter(|&c| passive[c]).collect();
            let z = least_squares(a, rows, &set, b);
            if set.iter().zip(&z).all(|(_, &v)| v > 0.0) {
                for (&c, &v) in set.iter().zip(&z) {
                    u[c] = v;
                }
                break;
            }
            let mut alpha = f64::INFINITY;
            for (&c, &v) in set.iter().zip(&z) {
                if v <= 0.0 {
                    alpha = alpha.min(u[c] / (u[c] - v));
                }
            }
            for (&c, &v) in set.iter().zip(&z) {
                u[c] += alpha * (v - u[c]);
                if u[c] <= tol {
                    u[c] = 0.0;
                    passive[c] = false;
                }
            }
            if !passive.iter().any(|&p| p) {
                break;
            }
        }
    }
    u
}

/// The least-squares solution of `A[:, set] z = b` by Householder QR; a column whose pivot
/// falls below round-off (a dependent column) gets `z = 0`.
fn least_squares(a: &[f64], rows: usize, set: &[usize], b: &[f64]) -> Vec<f64> {
    let p = set.len();
    let mut q: Vec<Vec<f64>> = set
        .iter()
        .map(|&c| a[c * rows..(c + 1) * rows].to_vec())
        .collect();
    let mut rhs = b.to_vec();
    let norm_a = q
        .iter()
        .flat_map(|c| c.iter())
        .fold(0.0f64, |s, v| s.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    let mut diag = vec![0.0; p];
    for j in 0..p.min(rows) {
        let col = &q[j];
        let sigma: f64 = col[j..].iter().map(|v| v * v).sum::<f64>().sqrt();
        if sigma <= 1e3 * f64::EPSILON * norm_a {
            diag[j] = 0.0;
            continue;
        }
        let alpha = if col[j] > 0.0 { -sigma } else { sigma };
        let mut v = col[j..].to_vec();
        v[0] -= alpha;
        let vv: f64 = v.iter().map(|x| x * x).sum();
        diag[j] = alpha;
        if vv == 0.0 {
            continue;
        }
        let reflect = |w: &mut [f64]| {
            let d: f64 = w[j..].iter().zip(&v).map(|(x, y)| x * y).sum::<f64>() * 2.0 / vv;
            for (x, y) in w[j..].iter_mut().zip(&v) {
                *x -= d * y;
            }
        };
        for col in q.iter_mut().skip(j + 1) {
            reflect(col);
        }
        reflect(&mut rhs);
    }
    let mut z = vec![0.0; p];
    for j in (0..p.min(rows)).rev() {
        if diag[j] == 0.0 {
            continue;
        }
        let s: f64 = (j + 1..p).map(|c| q[c][j] * z[c]).sum();
        z[j] = (rhs[j] - s) / diag[j];
    }
    z
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nnls_keeps_signs_and_fits() {
        // min |u1 e1 + u2 e2 - (1, -1)| over u >= 0: u = (1, 0).
        let a = [1.0, 0.0, 0.0, 1.0];
        let u = nnls(&a, 2, 2, &[1.0, -1.0]);
        assert!((u[0] - 1.0).abs() < 1e-14 && u[1] == 0.0, "{u:?}");
        // Two identical columns: one carries the fit.
        let a = [1.0, 1.0, 1.0, 1.0];
        let u = nnls(&a, 2, 2, &[2.0, 2.0]);
        assert!((u[0] + u[1] - 2.0).abs() < 1e-12, "{u:?}");
    }
}
