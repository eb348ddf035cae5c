//! The small dense linear algebra the SQP backend needs: row-major square matrices, a Cholesky
//! factorisation and a symmetric eigen-decomposition (cyclic Jacobi), written out because the
//! problems it serves have a handful of variables (the bounce problems have 9).

/// A square row-major matrix of order `n`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Square {
    pub n: usize,
    pub a: Vec<f64>,
}

impl Square {
    pub fn zeros(n: usize) -> Self {
        Square {
            n,
            a: vec![0.0; n * n],
        }
    }

    pub fn identity(n: usize) -> Self {
        let mut s = Self::zeros(n);
        for i in 0..n {
            s.a[i * n + i] = 1.0;
        }
        s
    }

    #[inline]
    pub fn at(&self, i: usize, j: usize) -> f64 {
        self.a[i * self.n + j]
    }

    #[inline]
    pub fn set(&mut self, i: usize, j: usize, v: f64) {
        self.a[i * self.n + j] = v;
    }

    /// `y = A x`.
    #[cfg(test)]
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        for i in 0..self.n {
            y[i] = (0..self.n).map(|j| self.at(i, j) * x[j]).sum();
        }
    }

    /// `x^T A x`.
    pub fn quad(&self, x: &[f64]) -> f64 {
        (0..self.n)
            .map(|i| x[i] * (0..self.n).map(|j| self.at(i, j) * x[j]).sum::<f64>())
            .sum()
    }

    /// The largest absolute entry.
    pub fn max_abs(&self) -> f64 {
        self.a.iter().fold(0.0, |m, v| m.max(v.abs()))
    }
}

/// The lower Cholesky factor `L` of a symmetric positive definite `A = L L^T`; `None` when a
/// pivot is not positive (or not finite).
pub(crate) fn cholesky(a: &Square) -> Option<Square> {
    let n = a.n;
    let mut l = Square::zeros(n);
    for j in 0..n {
        let mut d = a.at(j, j);
        for k in 0..j {
            d -= l.at(j, k) * l.at(j, k);
        }
        if !(d > 0.0 && d.is_finite()) {
            return None;
        }
        let d = d.sqrt();
        l.set(j, j, d);
        for i in j + 1..n {
            let mut s = a.at(i, j);
            for k in 0..j {
                s -= l.at(i, k) * l.at(j, k);
            }
            l.set(i, j, s / d);
        }
    }
    Some(l)
}

/// The eigenvalues and eigenvectors (the columns of the second matrix) of a symmetric matrix,
/// by cyclic Jacobi rotations: `A = V diag(w) V^T`.
pub(crate) fn sym_eigen(a: &Square) -> (Vec<f64>, Square) {
    let n = a.n;
    let mut m = a.clone();
    let mut v = Square::identity(n);
    for _sweep in 0..100 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| m.at(i, j).powi(2))
            .sum();
        let diag: f64 = (0..n).map(|i| m.at(i, i).powi(2)).sum();
        if off <= 1e-30 * diag.max(f64::MIN_POSITIVE) {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                let apq = m.at(p, q);
                if apq == 0.0 {
                    continue;
                }
                let theta = (m.at(q, q) - m.at(p, p)) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let (mkp, mkq) = (m.at(k, p), m.at(k, q));
                    m.set(k, p, c * mkp - s * mkq);
                    m.set(k, q, s * mkp + c * mkq);
                }
                for k in 0..n {
                    let (mpk, mqk) = (m.at(p, k), m.at(q, k));
                    m.set(p, k, c * mpk - s * mqk);
                    m.set(q, k, s * mpk + c * mqk);
                }
                for k in 0..n {
                    let (vkp, vkq) = (v.at(k, p), v.at(k, q));
                    v.set(k, p, c * vkp - s * vkq);
                    v.set(k, q, s * vkp + c * vkq);
                }
            }
        }
    }
    ((0..n).map(|i| m.at(i, i)).collect(), v)
}

/// A positive definite matrix near the symmetric `a`: its eigenvalues replaced by
/// `max(|w|, floor)`. Returns the matrix and how many eigenvalues were below `floor`.
pub(crate) fn positive_definite(a: &Square, floor: f64) -> (Square, usize) {
    if cholesky(a).is_some_and(|l| (0..a.n).all(|i| l.at(i, i).powi(2) >= floor)) {
        return (a.clone(), 0);
    }
    let (w, v) = sym_eigen(a);
    let n = a.n;
    let mut out = Square::zeros(n);
    let mut changed = 0;
    for (k, &wk) in w.iter().enumerate() {
        let wk2 = if wk < floor {
            changed += 1;
            wk.abs().max(floor)
        } else {
            wk
        };
        for i in 0..n {
            let vik = v.at(i, k) * wk2;
            for j in 0..n {
                out.a[i * n + j] += vik * v.at(j, k);
            }
        }
    }
    (out, changed)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sym(n: usize, seed: u64) -> Square {
        let mut s = seed;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let mut a = Square::zeros(n);
        for i in 0..n {
            for j in 0..=i {
                let v = next();
                a.set(i, j, v);
                a.set(j, i, v);
            }
        }
        a
    }

    #[test]
    fn cholesky_reproduces_a_positive_definite_matrix_and_refuses_an_indefinite_one() {
        let mut a = sym(6, 3);
        for i in 0..6 {
            a.set(i, i, a.at(i, i) + 6.0);
        }
        let l = cholesky(&a).expect("positive definite");
        for i in 0..6 {
            for j in 0..6 {
                let v: f64 = (0..6).map(|k| l.at(i, k) * l.at(j, k)).sum();
                assert!((v - a.at(i, j)).abs() < 1e-12);
            }
        }
        let mut b = Square::identity(3);
        b.set(1, 1, -1.0);
        assert!(cholesky(&b).is_none());
    }

    #[test]
    fn eigen_decomposition_reconstructs_the_matrix() {
        for n in [1, 2, 5, 9] {
            let a = sym(n, n as u64);
            let (w, v) = sym_eigen(&a);
            for i in 0..n {
                for j in 0..n {
                    let r: f64 = (0..n).map(|k| v.at(i, k) * w[k] * v.at(j, k)).sum();
                    assert!(
                        (r - a.at(i, j)).abs() < 1e-10,
                        "n {n}: {r} vs {}",
                        a.at(i, j)
                    );
                }
            }
        }
    }

    #[test]
    fn an_indefinite_matrix_is_made_positive_definite_by_its_eigenvalues() {
        let a = sym(7, 11);
        let (p, changed) = positive_definite(&a, 1e-6);
        assert!(changed > 0);
        let (w, _) = sym_eigen(&p);
        assert!(w.iter().all(|&x| x >= 1e-6 * 0.999), "{w:?}");
        // A positive definite matrix is left alone.
        let mut b = a.clone();
        for i in 0..7 {
            b.set(i, i, b.at(i, i) + 10.0);
        }
        assert_eq!(positive_definite(&b, 1e-6), (b.clone(), 0));
    }
}
