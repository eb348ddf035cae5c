//! A dense, strictly convex quadratic program solved by the dual active-set method of Goldfarb
//! and Idnani ("A numerically stable dual method for solving strictly convex quadratic
//! programs", Math. Programming 27, 1983):
//!
//! ```text
//! min 1/2 d^T G d + c^T d   s.t.  lo_i <= a_i^T d <= hi_i (rows),  xlo_j <= d_j <= xhi_j
//! ```
//!
//! with `G` positive definite. The method starts at the unconstrained minimum and adds, one at
//! a time, the most violated constraint, dropping active ones whose multiplier would change
//! sign; every iterate is dual feasible, so it suits a problem with thousands of rows of which
//! a few are active: each step costs one pass over the rows (to find the most violated) and
//! `O(n^2)` for the factorisation update. The factorisation is the one of the paper:
//! `J = L^{-T} Q` with `G = L L^T`, and `J^T N = [R; 0]` for the active normals `N`, kept by
//! Givens rotations as constraints come and go.

use super::dense::{cholesky, Square};

/// The rows and bounds of a QP: `m` dense rows of length `n` (row-major), their two sides (an
/// equality where `lo == hi`; infinite sides are absent), and the bounds on `d`.
pub(crate) struct QpRows<'a> {
    pub n: usize,
    pub a: &'a [f64],
    pub lo: &'a [f64],
    pub hi: &'a [f64],
    pub xlo: &'a [f64],
    pub xhi: &'a [f64],
}

/// One side of a row (`row < m`) or of a bound (`row = m + j`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Side {
    pub row: usize,
    pub upper: bool,
}

/// The QP's answer: `d` and the multiplier of every active side, non-negative for an inequality
/// (in the sense `G d + c = sum u_k n_k` with `n_k` the side's inward normal: `a_i` for a lower
/// side, `-a_i` for an upper one); for an equality row, `upper` is `false` and `u` has either
/// sign with `n = a_i`.
#[derive(Clone, Debug)]
pub(crate) struct QpSolution {
    pub d: Vec<f64>,
    pub active: Vec<(Side, f64)>,
}

/// Why a QP has no answer.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum QpError {
    /// `G` is not positive definite.
    NotPositiveDefinite,
    /// The constraints cannot all hold (a row or bound that no step can satisfy).
    Infeasible,
    /// More steps than the limit (cycling through degenerate constraints).
    TooManySteps,
}

impl QpRows<'_> {
    fn m(&self) -> usize {
        self.lo.len()
    }

    fn is_equality(&self, s: Side) -> bool {
        if s.row < self.m() {
            self.lo[s.row] == self.hi[s.row]
        } else {
            let j = s.row - self.m();
            self.xlo[j] == self.xhi[j]
        }
    }

    /// The side's inward normal into `out` (for an equality, `a_i` or `e_j` times `sign`).
    fn normal(&self, s: Side, sign: f64, out: &mut [f64]) {
        let n = self.n;
        let flip = if s.upper { -1.0 } else { 1.0 } * sign;
        if s.row < self.m() {
            for (o, &v) in out.iter_mut().zip(&self.a[s.row * n..(s.row + 1) * n]) {
                *o = flip * v;
            }
        } else {
            out.fill(0.0);
            out[s.row - self.m()] = flip;
        }
    }

    /// `n^T d - b` for the side (non-negative where it holds), with `sign` for equalities.
    fn slack(&self, s: Side, sign: f64, ad: f64) -> f64 {
        let (lo, hi) = if s.row < self.m() {
            (self.lo[s.row], self.hi[s.row])
        } else {
            let j = s.row - self.m();
            (self.xlo[j], self.xhi[j])
        };
        if s.upper {
            hi - ad
        } else {
            sign * (ad - lo)
        }
    }
}

/// Solves the QP (see the module documentation). `max_steps` bounds the additions and drops.
pub(crate) fn solve(
    g: &Square,
    c: &[f64],
    rows: &QpRows<'_>,
    max_steps: usize,
) -> Result<QpSolution, QpError> {
    let n = rows.n;
    let m = rows.m();
    let l = cholesky(g).ok_or(QpError::NotPositiveDefinite)?;
    // J = L^{-T}: solve L^T J = I column by column (J is upper triangular).
    let mut j = Square::zeros(n);
    for col in 0..n {
        for i in (0..=col).rev() {
            let mut s = if i == col { 1.0 } else { 0.0 };
            for k in i + 1..=col {
                s -= l.at(k, i) * j.at(k, col);
            }
            j.set(i, col, s / l.at(i, i));
        }
    }
    // Unconstrained minimum d = -G^{-1} c = -J J^T c.
    let mut d = vec![0.0; n];
    {
        let jtc: Vec<f64> = (0..n)
            .map(|k| (0..n).map(|i| j.at(i, k) * c[i]).sum())
            .collect();
        for (i, di) in d.iter_mut().enumerate() {
            *di = -(0..n).map(|k| j.at(i, k) * jtc[k]).sum::<f64>();
        }
    }
    let row_norm: Vec<f64> = (0..m)
        .map(|i| {
            rows.a[i * n..(i + 1) * n]
                .iter()
                .map(|v| v * v)
                .sum::<f64>()
                .sqrt()
                .max(f64::MIN_POSITIVE)
        })
        .collect();
    let mut r = Square::zeros(n);
    // Active sides: (side, sign for equalities, multiplier).
    let mut active: Vec<(Side, f64, f64)> = Vec::new();
    let mut steps = 0usize;
    let (mut np, mut dv, mut z, mut rv) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut ad = vec![0.0; m];
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();

    // Equalities first, then the most violated inequality, until none is violated.
    let equalities: Vec<Side> = (0..m + n)
        .map(|row| Side { row, upper: false })
        .filter(|&s| rows.is_equality(s))
        .collect();
    let mut next_eq = 0;
    loop {
        // Choose the side to add.
        let (p, sign) = if next_eq < equalities.len() {
            let s = equalities[next_eq];
            next_eq += 1;
            let adp = if s.row < m {
                dot(&rows.a[s.row * n..(s.row + 1) * n], &d)
            } else {
                d[s.row - m]
            };
            let sl = rows.slack(s, 1.0, adp);
            (s, if sl > 0.0 { -1.0 } else { 1.0 })
        } else {
            // A row whose sides are farther than |a_i| |d| from 0 cannot be violated at d
            // (Cauchy-Schwarz): most of a problem's rows, skipped without a product.
            let dnorm = dot(&d, &d).sqrt();
            for (i, v) in ad.iter_mut().enumerate() {
                let reach = row_norm[i] * dnorm;
                *v = if rows.lo[i] < -reach && rows.hi[i] > reach {
                    0.0
                } else {
                    dot(&rows.a[i * n..(i + 1) * n], &d)
                };
            }
            let scale = 1.0 + d.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let mut worst: Option<(Side, f64)> = None;
            let mut consider = |s: Side, viol: f64| {
                if viol > 1e-11 * scale && worst.is_none_or(|(_, w)| viol > w) {
                    worst = Some((s, viol));
                }
            };
            for i in 0..m {
                if rows.lo[i] == rows.hi[i] {
                    continue;
                }
                if rows.lo[i] > f64::NEG_INFINITY {
                    consider(
                        Side {
                            row: i,
                            upper: false,
                        },
                        (rows.lo[i] - ad[i]) / row_norm[i],
                    );
                }
                if rows.hi[i] < f64::INFINITY {
                    consider(
                        Side {
                            row: i,
                            upper: true,
                        },
                        (ad[i] - rows.hi[i]) / row_norm[i],
                    );
                }
            }
            for k in 0..n {
                if rows.xlo[k] == rows.xhi[k] {
                    continue;
                }
                consider(
                    Side {
                        row: m + k,
                        upper: false,
                    },
                    rows.xlo[k] - d[k],
                );
                consider(
                    Side {
                        row: m + k,
                        upper: true,
                    },
                    d[k] - rows.xhi[k],
                );
            }
            match worst {
                None => break,
                Some((s, _)) => (s, 1.0),
            }
        };
        let is_eq = rows.is_equality(p);
        rows.normal(p, sign, &mut np);
        let mut u_p = 0.0;
        loop {
            steps += 1;
            if steps > max_steps {
                return Err(QpError::TooManySteps);
            }
            let q = active.len();
            // dv = J^T n_p; z = J[:, q..] dv[q..]; rv = R^{-1} dv[..q].
            for k in 0..n {
                dv[k] = (0..n).map(|i| j.at(i, k) * np[i]).sum();
            }
            for (i, zi) in z.iter_mut().enumerate() {
                *zi = (q..n).map(|k| j.at(i, k) * dv[k]).sum();
            }
            for i in (0..q).rev() {
                let s: f64 = (i + 1..q).map(|k| r.at(i, k) * rv[k]).sum();
                rv[i] = (dv[i] - s) / r.at(i, i);
            }
            // Partial step: the first active inequality whose multiplier reaches zero.
            let mut t1 = f64::INFINITY;
            let mut drop = None;
            for (k, &(s, _, u)) in active.iter().enumerate() {
                if !rows.is_equality(s) && rv[k] > 0.0 {
                    let t = u / rv[k];
                    if t < t1 {
                        t1 = t;
                        drop = Some(k);
                    }
                }
            }
            // Full step: the primal step that makes the side hold.
            let ztn = dot(&z, &np);
            let dnorm2 = dot(&dv, &dv);
            let adp = if p.row < m {
                dot(&rows.a[p.row * n..(p.row + 1) * n], &d)
            } else {
                d[p.row - m]
            };
            let slack = rows.slack(p, sign, adp);
            let t2 = if ztn > 1e-12 * dnorm2 {
                -slack / ztn
            } else {
                f64::INFINITY
            };
            let t = t1.min(t2);
            if t == f64::INFINITY {
                if is_eq && slack.abs() <= 1e-10 * (1.0 + adp.abs()) {
                    // A dependent equality that already holds.
                    break;
                }
                return Err(QpError::Infeasible);
            }
            if t2 < f64::INFINITY {
                for i in 0..n {
                    d[i] += t * z[i];
                }
            }
            for k in 0..q {
                active[k].2 -= t * rv[k];
            }
            u_p += t;
            if t2 <= t1 {
                add(&mut j, &mut r, &mut dv, q);
                active.push((p, sign, u_p));
                break;
            }
            let k = drop.expect("t1 finite names a side");
            remove(&mut j, &mut r, k, q);
            active.remove(k);
        }
    }
    let active = active
        .into_iter()
        .map(|(s, sign, u)| (s, if rows.is_equality(s) { sign * u } else { u }))
        .collect();
    Ok(QpSolution { d, active })
}

/// Givens rotation `(c, s)` with `c a + s b = hypot(a, b)` and `-s a + c b = 0`.
fn givens(a: f64, b: f64) -> (f64, f64, f64) {
    let h = a.hypot(b);
    if h == 0.0 {
        (1.0, 0.0, 0.0)
    } else {
        (a / h, b / h, h)
    }
}

/// Rotates columns `p` and `p + 1` of `j` by `(c, s)`.
fn rotate_columns(j: &mut Square, p: usize, c: f64, s: f64) {
    for i in 0..j.n {
        let (a, b) = (j.at(i, p), j.at(i, p + 1));
        j.set(i, p, c * a + s * b);
        j.set(i, p + 1, -s * a + c * b);
    }
}

/// Adds the side whose `J^T n` is `dv` as active column `q`.
fn add(j: &mut Square, r: &mut Square, dv: &mut [f64], q: usize) {
    let n = j.n;
    for k in (q + 1..n).rev() {
        if dv[k] == 0.0 {
            continue;
        }
        let (c, s, h) = givens(dv[k - 1], dv[k]);
        dv[k - 1] = h;
        dv[k] = 0.0;
        rotate_columns(j, k - 1, c, s);
    }
    for i in 0..=q {
        r.set(i, q, dv[i]);
    }
}

/// Removes active column `k` of `q`, restoring `R`'s triangle.
fn remove(j: &mut Square, r: &mut Square, k: usize, q: usize) {
    for col in k..q - 1 {
        for i in 0..=col + 1 {
            r.set(i, col, r.at(i, col + 1));
        }
    }
    for i in 0..q {
        r.set(i, q - 1, 0.0);
    }
    for col in k..q - 1 {
        let (a, b) = (r.at(col, col), r.at(col + 1, col));
        if b == 0.0 {
            continue;
        }
        let (c, s, h) = givens(a, b);
        r.set(col, col, h);
        r.set(col + 1, col, 0.0);
        for cc in col + 1..q - 1 {
            let (x, y) = (r.at(col, cc), r.at(col + 1, cc));
            r.set(col, cc, c * x + s * y);
            r.set(col + 1, cc, -s * x + c * y);
        }
        rotate_columns(j, col, c, s);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Owned {
        n: usize,
        a: Vec<f64>,
        lo: Vec<f64>,
        hi: Vec<f64>,
        xlo: Vec<f64>,
        xhi: Vec<f64>,
    }

    impl Owned {
        fn rows(&self) -> QpRows<'_> {
            QpRows {
                n: self.n,
                a: &self.a,
                lo: &self.lo,
                hi: &self.hi,
                xlo: &self.xlo,
                xhi: &self.xhi,
            }
        }
    }

    const INF: f64 = f64::INFINITY;

    fn diag(v: &[f64]) -> Square {
        let mut g = Square::zeros(v.len());
        for (i, &x) in v.iter().enumerate() {
            g.set(i, i, x);
        }
        g
    }

    /// Checks the KKT conditions of a solution: stationarity, primal feasibility, signs and
    /// complementarity.
    fn assert_kkt(g: &Square, c: &[f64], o: &Owned, s: &QpSolution) {
        let rows = o.rows();
        let n = o.n;
        let m = o.lo.len();
        let mut res = vec![0.0; n];
        g.mul_vec(&s.d, &mut res);
        for i in 0..n {
            res[i] += c[i];
        }
        let mut nv = vec![0.0; n];
        for &(side, u) in &s.active {
            rows.normal(side, 1.0, &mut nv);
            for i in 0..n {
                res[i] -= u * nv[i];
            }
            if !rows.is_equality(side) {
                assert!(u >= -1e-12, "negative multiplier {u}");
            }
            let ad = if side.row < m {
                (0..n).map(|k| o.a[side.row * n + k] * s.d[k]).sum()
            } else {
                s.d[side.row - m]
            };
            assert!(
                rows.slack(side, 1.0, ad).abs() < 1e-9,
                "active side not tight"
            );
        }
        assert!(res.iter().all(|v| v.abs() < 1e-9), "stationarity {res:?}");
        for i in 0..m {
            let ad: f64 = (0..n).map(|k| o.a[i * n + k] * s.d[k]).sum();
            assert!(
                ad >= o.lo[i] - 1e-9 && ad <= o.hi[i] + 1e-9,
                "row {i}: {ad}"
            );
        }
        for k in 0..n {
            assert!(s.d[k] >= o.xlo[k] - 1e-9 && s.d[k] <= o.xhi[k] + 1e-9);
        }
    }

    #[test]
    fn the_quadprog_textbook_example() {
        // min -(0,5,0).d + 1/2 d.d  s.t. -4 d1 - 3 d2 >= -8, 2 d1 + d2 >= 2, -2 d2 + d3 >= 0:
        // the solution is (0.4761905, 1.0476190, 2.0952381) (R's quadprog documentation).
        let g = Square::identity(3);
        let c = [0.0, -5.0, 0.0];
        let o = Owned {
            n: 3,
            a: vec![-4.0, -3.0, 0.0, 2.0, 1.0, 0.0, 0.0, -2.0, 1.0],
            lo: vec![-8.0, 2.0, 0.0],
            hi: vec![INF; 3],
            xlo: vec![-INF; 3],
            xhi: vec![INF; 3],
        };
        let s = solve(&g, &c, &o.rows(), 100).expect("solves");
        let want = [0.476190476, 1.047619048, 2.095238095];
        for i in 0..3 {
            assert!((s.d[i] - want[i]).abs() < 1e-8, "{:?}", s.d);
        }
        assert_kkt(&g, &c, &o, &s);
    }

    #[test]
    fn equalities_two_sided_rows_and_bounds() {
        // min 1/2 |d - (3, -2, 1, 4)|^2 with d1 + d2 + d3 + d4 = 2, 0 <= d1 - d2 <= 1,
        // d in [-1, 2]^4.
        let g = Square::identity(4);
        let c = [-3.0, 2.0, -1.0, -4.0];
        let o = Owned {
            n: 4,
            a: vec![1.0, 1.0, 1.0, 1.0, 1.0, -1.0, 0.0, 0.0],
            lo: vec![2.0, 0.0],
            hi: vec![2.0, 1.0],
            xlo: vec![-1.0; 4],
            xhi: vec![2.0; 4],
        };
        let s = solve(&g, &c, &o.rows(), 100).expect("solves");
        assert_kkt(&g, &c, &o, &s);
        let sum: f64 = s.d.iter().sum();
        assert!((sum - 2.0).abs() < 1e-10);
    }

    #[test]
    fn many_rows_few_active_against_a_brute_force_projection() {
        // Projection of a point onto the intersection of half-planes tangent to a circle of
        // radius 1 (the outside of each is infeasible): the answer is on the polygon.
        let k = 400;
        let mut a = Vec::new();
        for i in 0..k {
            let th = i as f64 * std::f64::consts::TAU / k as f64;
            a.extend([-th.cos(), -th.sin()]);
        }
        let o = Owned {
            n: 2,
            a,
            lo: vec![-1.0; k],
            hi: vec![INF; k],
            xlo: vec![-INF; 2],
            xhi: vec![INF; 2],
        };
        let g = diag(&[1.0, 4.0]);
        let target = [3.0, 1.0];
        let c = [-target[0], -4.0 * target[1]];
        let s = solve(&g, &c, &o.rows(), 1000).expect("solves");
        assert_kkt(&g, &c, &o, &s);
        assert!(s.active.len() <= 2);
        let r = s.d[0].hypot(s.d[1]);
        // On the polygon: between the inscribed circle and the vertices.
        let vertex = 1.0 / (std::f64::consts::PI / k as f64).cos();
        assert!((1.0 - 1e-9..=vertex + 1e-9).contains(&r), "{r}");
    }

    #[test]
    fn infeasible_and_not_convex_are_errors() {
        let g = Square::identity(1);
        let o = Owned {
            n: 1,
            a: vec![1.0, 1.0],
            lo: vec![2.0, -INF],
            hi: vec![INF, 1.0],
            xlo: vec![-INF],
            xhi: vec![INF],
        };
        assert_eq!(
            solve(&g, &[0.0], &o.rows(), 100).unwrap_err(),
            QpError::Infeasible
        );
        let mut bad = Square::identity(2);
        bad.set(1, 1, -1.0);
        let o2 = Owned {
            n: 2,
            a: vec![],
            lo: vec![],
            hi: vec![],
            xlo: vec![-INF; 2],
            xhi: vec![INF; 2],
        };
        assert_eq!(
            solve(&bad, &[0.0, 0.0], &o2.rows(), 10).unwrap_err(),
            QpError::NotPositiveDefinite
        );
    }

    #[test]
    fn a_dependent_consistent_equality_is_accepted() {
        let g = Square::identity(2);
        let o = Owned {
            n: 2,
            a: vec![1.0, 1.0, 2.0, 2.0],
            lo: vec![1.0, 2.0],
            hi: vec![1.0, 2.0],
            xlo: vec![-INF; 2],
            xhi: vec![INF; 2],
        };
        let s = solve(&g, &[0.0, 0.0], &o.rows(), 100).expect("solves");
        assert!((s.d[0] - 0.5).abs() < 1e-12 && (s.d[1] - 0.5).abs() < 1e-12);
    }
}
