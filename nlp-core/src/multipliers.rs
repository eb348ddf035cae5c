//! Multipliers estimated by the model at a point, for solvers that give none (NLopt): a
//! least-squares fit of the KKT conditions over the rows and bounds that are (nearly) active,
//! nonnegative where the sign is fixed, so that [`Problem::report`] can compute a KKT residual
//! for their answers.
//!
//! Robust and bounded (issue 25, item 12): an equality row is one free column (not two of
//! opposite signs); every column carries a small regularisation in the complementarity block,
//! so that duplicated or linearly dependent active rows (HS74's) leave every least-squares
//! subproblem of full rank; every loop has an iteration bound; a value that is not finite is
//! an error, never ignored; and a deadline (the solver's time limit) stops the fit.

use crate::problem::Problem;
use crate::report::Multipliers;
use crate::EvalError;
use std::time::Instant;

/// Rows and bounds whose slack is at most this are candidates for a nonzero multiplier. A
/// multiplier of order 1 on a row with a slack of 1e-3 already makes the complementarity 1e-3,
/// a thousand times the 1e-6 a verified optimum allows (the regress rule, README), so rows
/// farther away cannot carry a multiplier of a verified optimum; nearer ones are weighed by
/// their slack in the fit (below).
pub const CANDIDATE_SLACK: f64 = 1e-3;

/// The regularisation of each column, relative to the column's size (`max(1, |a_c|_inf)`): the
/// least weight of a multiplier in the fit. It makes every column independent of the others
/// (each has its own entry in the complementarity block), so that two copies of one active row
/// share its multiplier instead of making the fit singular; it moves the stationarity residual
/// by about `REGULARISATION^2 |u|`, some 1e-20 for multipliers of 1e4.
pub const REGULARISATION: f64 = 1e-10;

/// Why the model could not estimate the multipliers at a point.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EstimateError {
    /// The model could not be evaluated at the point.
    #[error(transparent)]
    Eval(#[from] EvalError),
    /// A value of the fit came out NaN or infinite (the gradient, the Jacobian or a step).
    #[error("the multiplier estimate is not finite ({0})")]
    NotFinite(&'static str),
    /// The deadline passed during the fit.
    #[error("the multiplier estimate ran past the time limit")]
    Deadline,
}

/// A column of the fit: which multiplier it is and its sign.
#[derive(Clone, Copy)]
enum Col {
    /// Equality row `i`: a free multiplier.
    Eq(usize),
    /// Inequality row `i`, multiplier `sign * u`, `u >= 0` (`+1` at the upper side, `-1` at
    /// the lower side).
    Row(usize, f64),
    /// The lower bound of variable `j`.
    Lower(usize),
    /// The upper bound of variable `j`.
    Upper(usize),
}

impl Problem {
    /// Multipliers at `x` in Ipopt's sign convention (see [`Multipliers`]), estimated by the
    /// model: among the rows and bounds within [`CANDIDATE_SLACK`] of a side (equalities
    /// always), the multipliers of the right sign (free for equalities) that minimise
    /// `|grad f + J^T lambda - z_L + z_U|^2 + sum (w_i lambda_i)^2` with `w_i` the larger of the
    /// slack and [`REGULARISATION`] (stationarity and complementarity together), by Lawson and
    /// Hanson's nonnegative least squares with free variables (*Solving Least Squares
    /// Problems*, 1974, ch. 23), bounded. Every other multiplier is zero. Pass them to
    /// [`Problem::report`] for the KKT residual of a point found by a solver without
    /// multipliers.
    pub fn estimate_multipliers(&self, x: &[f64]) -> Result<Multipliers, EstimateError> {
        self.estimate_multipliers_until(x, None)
    }

    /// [`Problem::estimate_multipliers`], stopped with [`EstimateError::Deadline`] once
    /// `deadline` has passed.
    pub fn estimate_multipliers_until(
        &self,
        x: &[f64],
        deadline: Option<Instant>,
    ) -> Result<Multipliers, EstimateError> {
        let (n, m) = (self.n(), self.m());
        if x.len() != n {
            return Err(EvalError::Length {
                what: "x",
                expected: n,
                got: x.len(),
            }
            .into());
        }
        let mut grad = vec![0.0; n];
        self.gradient(x, &mut grad)?;
        let mut g = vec![0.0; m];
        let mut jv = vec![0.0; self.jacobian_structure().0.len()];
        self.constraints_and_jacobian(x, &mut g, &mut jv)?;
        if grad.iter().chain(&g).chain(&jv).any(|v| !v.is_finite()) {
            return Err(EstimateError::NotFinite(
                "the gradient, the rows or the Jacobian",
            ));
        }
        // The candidates, with their slacks.
        let (lo, hi) = (self.g_lower(), self.g_upper());
        let mut cols: Vec<(Col, f64)> = Vec::new();
        for i in 0..m {
            if lo[i] == hi[i] {
                cols.push((Col::Eq(i), 0.0));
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
        // Each row's columns, in order (a row has one or two).
        let mut first_col = vec![usize::MAX; m];
        for (c, (col, _)) in cols.iter().enumerate() {
            if let Col::Eq(i) | Col::Row(i, _) = *col {
                if first_col[i] == usize::MAX {
                    first_col[i] = c;
                }
            }
        }
        // A: (n + k) x k, column-major; the first n rows are stationarity, the next k the
        // weighted complementarity.
        let rows = n + k;
        let mut a = vec![0.0; rows * k];
        let (jr, jc) = self.jacobian_structure();
        for ((&i, &j), &v) in jr.iter().zip(jc).zip(&jv) {
            if first_col[i] == usize::MAX {
                continue;
            }
            for (c, (col, _)) in cols.iter().enumerate().skip(first_col[i]) {
                match *col {
                    Col::Eq(r) if r == i => a[c * rows + j] += v,
                    Col::Row(r, sign) if r == i => a[c * rows + j] += sign * v,
                    _ => break,
                }
            }
        }
        let mut free = vec![false; k];
        for (c, &(col, slack)) in cols.iter().enumerate() {
            match col {
                Col::Lower(j) => a[c * rows + j] = -1.0,
                Col::Upper(j) => a[c * rows + j] = 1.0,
                Col::Eq(_) => free[c] = true,
                Col::Row(..) => {}
            }
            let size = a[c * rows..c * rows + n]
                .iter()
                .fold(1.0f64, |s, v| s.max(v.abs()));
            a[c * rows + n + c] = slack.max(REGULARISATION * size);
        }
        let mut b = vec![0.0; rows];
        for j in 0..n {
            b[j] = -grad[j];
        }
        let u = nnls(&a, rows, k, &b, &free, deadline)?;
        for (&(col, _), &v) in cols.iter().zip(&u) {
            match col {
                Col::Eq(i) => mult.rows[i] += v,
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

/// Least squares `min |A u - b|` with `u_c >= 0` for every column not `free`: Lawson and
/// Hanson's active-set algorithm NNLS (1974, ch. 23), the free columns in the passive set from
/// the start. Bounded: at most `3 k + 3` outer iterations (their own bound is `3 k`), each with
/// at most `k + 1` inner ones (each inner one moves at least one column out of the passive
/// set), and the deadline checked at every outer one; at the bound, the current `u` (feasible,
/// perhaps not the least residual) is returned. Any value that is not finite is an error.
fn nnls(
    a: &[f64],
    rows: usize,
    k: usize,
    b: &[f64],
    free: &[bool],
    deadline: Option<Instant>,
) -> Result<Vec<f64>, EstimateError> {
    let finite = |v: &[f64], what| {
        if v.iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err(EstimateError::NotFinite(what))
        }
    };
    finite(a, "the fit's matrix")?;
    finite(b, "the gradient")?;
    let mut u = vec![0.0; k];
    let mut passive: Vec<bool> = free.to_vec();
    let scale = a.iter().fold(0.0f64, |s, v| s.max(v.abs())).max(1.0)
        * b.iter().fold(0.0f64, |s, v| s.max(v.abs())).max(1.0);
    // Round-off bound on the dual vector: a few units in the last place of its entries.
    let tol = 10.0 * f64::EPSILON * scale * rows as f64;
    let set_of = |passive: &[bool]| -> Vec<usize> { (0..k).filter(|&c| passive[c]).collect() };
    if passive.iter().any(|&p| p) {
        let set = set_of(&passive);
        let z = least_squares(a, rows, &set, b);
        finite(&z, "a least-squares step")?;
        for (&c, &v) in set.iter().zip(&z) {
            u[c] = v;
        }
    }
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
    for _ in 0..3 * k + 3 {
        if deadline.is_some_and(|d| Instant::now() >= d) {
            return Err(EstimateError::Deadline);
        }
        let r = residual(&u);
        finite(&r, "the residual")?;
        let best = (0..k)
            .filter(|&c| !passive[c])
            .map(|c| (c, dot_col(a, rows, c, &r)))
            .max_by(|x, y| x.1.total_cmp(&y.1));
        let Some((t, w)) = best else { break };
        if !w.is_finite() {
            return Err(EstimateError::NotFinite("the dual vector"));
        }
        if w <= tol {
            break;
        }
        passive[t] = true;
        for _ in 0..=k {
            let set = set_of(&passive);
            let z = least_squares(a, rows, &set, b);
            finite(&z, "a least-squares step")?;
            if set.iter().zip(&z).all(|(&c, &v)| free[c] || v > 0.0) {
                for (&c, &v) in set.iter().zip(&z) {
                    u[c] = v;
                }
                break;
            }
            // Step from u towards z until the first constrained column reaches 0; that column
            // (and any other at 0) leaves the passive set.
            let mut alpha = 1.0f64;
            let mut leaving = None;
            for (&c, &v) in set.iter().zip(&z) {
                if !free[c] && v <= 0.0 {
                    let d = u[c] - v;
                    let step = if d > 0.0 { u[c] / d } else { 0.0 };
                    if !step.is_finite() {
                        return Err(EstimateError::NotFinite("a step length"));
                    }
                    if leaving.is_none() || step < alpha {
                        alpha = step;
                        leaving = Some(c);
                    }
                }
            }
            for (&c, &v) in set.iter().zip(&z) {
                u[c] += alpha * (v - u[c]);
                if !free[c] && (u[c] <= tol || Some(c) == leaving) {
                    u[c] = 0.0;
                    passive[c] = false;
                }
            }
            finite(&u, "the multipliers")?;
        }
    }
    finite(&u, "the multipliers")?;
    Ok(u)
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
        let u = nnls(&a, 2, 2, &[1.0, -1.0], &[false, false], None).unwrap();
        assert!((u[0] - 1.0).abs() < 1e-14 && u[1] == 0.0, "{u:?}");
        // Two identical columns: one carries the fit.
        let a = [1.0, 1.0, 1.0, 1.0];
        let u = nnls(&a, 2, 2, &[2.0, 2.0], &[false, false], None).unwrap();
        assert!((u[0] + u[1] - 2.0).abs() < 1e-12, "{u:?}");
        // A free column takes either sign.
        let a = [1.0, 0.0, 0.0, 1.0];
        let u = nnls(&a, 2, 2, &[-3.0, 2.0], &[true, false], None).unwrap();
        assert!(
            (u[0] + 3.0).abs() < 1e-14 && (u[1] - 2.0).abs() < 1e-14,
            "{u:?}"
        );
        // Not finite: an error, not a loop.
        let a = [f64::NAN, 0.0, 0.0, 1.0];
        assert!(nnls(&a, 2, 2, &[1.0, 1.0], &[false, false], None).is_err());
        // A deadline in the past.
        let past = Some(Instant::now());
        let a = [1.0, 0.0, 0.0, 1.0];
        assert_eq!(
            nnls(&a, 2, 2, &[1.0, 1.0], &[false, false], past),
            Err(EstimateError::Deadline)
        );
    }

    struct Sq;
    impl crate::Block for Sq {
        fn eval<S: crate::Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
            out[0] = x[0] * x[0] + x[1] * x[1];
        }
    }
    struct Sum2;
    impl crate::Block for Sum2 {
        fn eval<S: crate::Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
            out[0] = x[0] + x[1] - 1.0;
            out[1] = x[0] + x[1] - 1.0;
            out[2] = x[0] * 2.0 + x[1] * 2.0 - 2.0;
        }
    }

    // Issue 25, item 12: duplicated and dependent equality rows (and a bound active at the
    // same time) share their multiplier; the fit is finite and verifies the optimum.
    #[test]
    fn duplicated_active_rows_share_their_multiplier() {
        use crate::{Class, IndexSet, Model};
        let mut m = Model::new("dup");
        let x = m.variables("x", 2).bounds(0.0, 0.5).add().expect("vars");
        m.objective("f", Sq)
            .reads(&[x.all()])
            .class(Class::Quadratic)
            .add()
            .expect("objective");
        m.constraints("eq", IndexSet::range("row", 0..3), Sum2)
            .block_dims(0)
            .reads(&[x.all()])
            .class(Class::Linear)
            .bounds(0.0, 0.0)
            .add()
            .expect("family");
        let p = m.compile().expect("compile");
        let at = [0.5, 0.5];
        let mult = p.estimate_multipliers(&at).expect("estimate");
        assert!(mult.rows.iter().all(|v| v.is_finite()), "{mult:?}");
        let report = p.report(&at, Some(&mult)).expect("report");
        let kkt = report.kkt.expect("kkt").residual;
        assert!(kkt < 1e-9, "KKT residual {kkt:e}, {mult:?}");
    }
}
