//! The drivers against finite differences and against hand-derived derivatives, for every
//! dispatch width (static sizes, the rounded-up sizes and the chunked path above 16 inputs).

use autodiff::{check_block, hessian_weighted, jacobian, values, BlockFn, CheckOptions, Scalar};

/// A dense nonlinear map with `r` outputs coupling all `k` inputs.
struct Dense {
    r: usize,
}

impl BlockFn for Dense {
    fn eval<S: Scalar>(&self, x: &[S], out: &mut [S]) {
        for (j, o) in out.iter_mut().enumerate().take(self.r) {
            let mut s = S::cst(0.0);
            for (i, &xi) in x.iter().enumerate() {
                let c = 1.0 + ((i * 7 + j * 3) % 5) as f64 * 0.1;
                s += (xi * c).sin() * x[(i + j + 1) % x.len()];
            }
            *o = s + x[j % x.len()].exp() * 0.5;
        }
    }
}

/// A 7-joint chain of rotations in the Denavit-Hartenberg style: outputs the end point.
struct Chain;

impl BlockFn for Chain {
    fn eval<S: Scalar>(&self, q: &[S], out: &mut [S]) {
        // alpha = (90, 90, -90, 90, -90, 90, -90) deg, d = (340, 0, 390, 0, 374, 0, 280) mm:
        // the ARoS arm of aros-facts.md, used here only as a realistic chain.
        let alpha = [90.0f64, 90.0, -90.0, 90.0, -90.0, 90.0, -90.0];
        let d = [340.0, 0.0, 390.0, 0.0, 374.0, 0.0, 280.0];
        let mut r = [
            [S::cst(1.0), S::cst(0.0), S::cst(0.0)],
            [S::cst(0.0), S::cst(1.0), S::cst(0.0)],
            [S::cst(0.0), S::cst(0.0), S::cst(1.0)],
        ];
        let mut p = [S::cst(0.0); 3];
        for i in 0..7 {
            let (sa, ca) = alpha[i].to_radians().sin_cos();
            let (st, ct) = q[i].sin_cos();
            // Craig's modified DH: T = Rx(alpha) Tx(a) Rz(theta) Tz(d), a = 0.
            let local = [
                [ct, -st, S::cst(0.0)],
                [st * ca, ct * ca, S::cst(-sa)],
                [st * sa, ct * sa, S::cst(ca)],
            ];
            let off = [S::cst(0.0), S::cst(-sa * d[i]), S::cst(ca * d[i])];
            let mut nr = [[S::cst(0.0); 3]; 3];
            for a in 0..3 {
                p[a] += r[a][0] * off[0] + r[a][1] * off[1] + r[a][2] * off[2];
                for b in 0..3 {
                    nr[a][b] =
                        r[a][0] * local[0][b] + r[a][1] * local[1][b] + r[a][2] * local[2][b];
                }
            }
            r = nr;
        }
        out.copy_from_slice(&p);
    }
}

fn point(k: usize) -> Vec<f64> {
    (0..k)
        .map(|i| 0.3 + 0.17 * i as f64 - 0.05 * (i % 3) as f64)
        .collect()
}

#[test]
fn every_width_matches_finite_differences() {
    for k in 1..=20 {
        let r = 3;
        let x = point(k);
        let w = [0.7, -1.3, 0.4];
        let c = check_block(&Dense { r }, r, &x, &w, &CheckOptions::default());
        assert!(c.passed, "k = {k}: {c:?}");
    }
}

#[test]
fn chunked_path_equals_single_pass() {
    // 16 inputs go in one pass; compare with the same function padded to 20 inputs where the last
    // four do not matter: the chunked path must give the same first 16 columns.
    struct Pad;
    impl BlockFn for Pad {
        fn eval<S: Scalar>(&self, x: &[S], out: &mut [S]) {
            Dense { r: 2 }.eval(&x[..16], out);
        }
    }
    let x20 = point(20);
    let (mut v16, mut j16) = ([0.0; 2], vec![0.0; 32]);
    jacobian(&Dense { r: 2 }, &x20[..16], &mut v16, &mut j16);
    let (mut v20, mut j20) = ([0.0; 2], vec![0.0; 40]);
    jacobian(&Pad, &x20, &mut v20, &mut j20);
    assert_eq!(v16, v20);
    for j in 0..2 {
        assert_eq!(&j16[j * 16..j * 16 + 16], &j20[j * 20..j * 20 + 16]);
        assert!(j20[j * 20 + 16..j * 20 + 20].iter().all(|&v| v == 0.0));
    }
    let mut h16 = vec![0.0; 256];
    hessian_weighted(&Dense { r: 2 }, &x20[..16], &[1.0, 2.0], &mut h16);
    let mut h20 = vec![0.0; 400];
    hessian_weighted(&Pad, &x20, &[1.0, 2.0], &mut h20);
    for a in 0..16 {
        for b in 0..16 {
            let (u, v) = (h16[a * 16 + b], h20[a * 20 + b]);
            assert!(
                (u - v).abs() <= 1e-12 * (1.0 + u.abs()),
                "({a},{b}) {u} {v}"
            );
        }
    }
}

#[test]
fn hand_derived_values() {
    // g(x) = x0^2 x1 + sin(x2): grad = (2 x0 x1, x0^2, cos x2); H = [[2x1, 2x0, 0], [2x0, 0, 0], [0, 0, -sin x2]].
    struct G;
    impl BlockFn for G {
        fn eval<S: Scalar>(&self, x: &[S], out: &mut [S]) {
            out[0] = x[0] * x[0] * x[1] + x[2].sin();
        }
    }
    let x = [1.5, -2.0, 0.25];
    let (mut v, mut j) = ([0.0], [0.0; 3]);
    jacobian(&G, &x, &mut v, &mut j);
    assert_eq!(v[0], 1.5 * 1.5 * -2.0 + 0.25f64.sin());
    assert_eq!(j, [2.0 * 1.5 * -2.0, 1.5 * 1.5, 0.25f64.cos()]);
    let mut h = [0.0; 9];
    hessian_weighted(&G, &x, &[2.0], &mut h);
    let want = [
        -8.0,
        6.0,
        0.0,
        6.0,
        0.0,
        0.0,
        0.0,
        0.0,
        -2.0 * 0.25f64.sin(),
    ];
    for (a, b) in h.iter().zip(want) {
        assert!((a - b).abs() < 1e-14, "{h:?}");
    }
}

#[test]
fn dh_chain_derivatives() {
    for s in 0..5 {
        let q: Vec<f64> = (0..7)
            .map(|i| -1.2 + 0.4 * i as f64 + 0.3 * s as f64)
            .collect();
        let c = check_block(&Chain, 3, &q, &[1.0, -0.5, 0.25], &CheckOptions::default());
        assert!(c.passed, "posture {s}: {c:?}");
        let mut p = [0.0; 3];
        values(&Chain, &q, &mut p);
        // The chain's length bounds the distance from the base.
        let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        assert!(r <= 340.0 + 390.0 + 374.0 + 280.0 + 1e-9);
    }
}

#[test]
fn checker_catches_a_wrong_derivative() {
    // A function whose value disagrees with its own derivative: |x| with a kink at the point is
    // not differentiable, so the checker must flag it.
    struct Kink;
    impl BlockFn for Kink {
        fn eval<S: Scalar>(&self, x: &[S], out: &mut [S]) {
            out[0] = if x[0].value() >= 0.0 { x[0] } else { -x[0] };
            if x[0].value() == 0.0 {
                out[0] = x[0] * 0.0;
            }
        }
    }
    let c = check_block(&Kink, 1, &[0.0], &[1.0], &CheckOptions::default());
    assert!(!c.passed, "{c:?}");
    assert_eq!(c.jacobian.col, 0);
}
