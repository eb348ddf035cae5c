//! Cost of one block's value, Jacobian and weighted Hessian against plain f64.
//!
//! The block is a 7-joint chain of rotations in the Denavit-Hartenberg style (the ARoS arm's
//! lengths from aros-facts.md) giving the end point, read with 9 inputs (7 joints and two hand
//! joints that scale the last link), as a reach-to-grasp bounce problem reads them.
//!
//! Run: `cargo bench -p autodiff --bench block`.
#![allow(missing_docs)]

use autodiff::{hessian_weighted, hessian_weighted_ff, jacobian, values, BlockFn, Scalar};
use criterion::{black_box, criterion_group, criterion_main, Criterion};

struct Chain;

impl BlockFn for Chain {
    fn eval<S: Scalar>(&self, q: &[S], out: &mut [S]) {
        let alpha = [90.0f64, 90.0, -90.0, 90.0, -90.0, 90.0, -90.0];
        let d = [340.0, 0.0, 390.0, 0.0, 374.0, 0.0, 280.0];
        let z = S::cst(0.0);
        let mut r = [
            [S::cst(1.0), z, z],
            [z, S::cst(1.0), z],
            [z, z, S::cst(1.0)],
        ];
        let mut p = [z; 3];
        for i in 0..7 {
            let (sa, ca) = alpha[i].to_radians().sin_cos();
            let (st, ct) = q[i].sin_cos();
            let local = [
                [ct, -st, z],
                [st * ca, ct * ca, S::cst(-sa)],
                [st * sa, ct * sa, S::cst(ca)],
            ];
            let dd = if i == 6 {
                (q[7] + q[8]).cos() * d[i]
            } else {
                S::cst(d[i])
            };
            let off = [z, dd * -sa, dd * ca];
            let mut nr = [[z; 3]; 3];
            for a in 0..3 {
                p[a] += r[a][1] * off[1] + r[a][2] * off[2];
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

fn bench(c: &mut Criterion) {
    let q = [-2.4, -1.36, 1.86, -1.66, -0.75, -1.12, 0.84, 0.1, 0.2];
    let w = [1.0, -0.5, 0.25];
    let mut g = c.benchmark_group("dh_chain_9_inputs_3_outputs");
    g.bench_function("value_f64", |b| {
        let mut out = [0.0; 3];
        b.iter(|| {
            values(&Chain, black_box(&q), &mut out);
            black_box(out)
        })
    });
    g.bench_function("jacobian_dualvec9", |b| {
        let (mut v, mut j) = ([0.0; 3], [0.0; 27]);
        b.iter(|| {
            jacobian(&Chain, black_box(&q), &mut v, &mut j);
            black_box(j)
        })
    });
    g.bench_function("hessian_dual2vec9", |b| {
        let mut h = [0.0; 81];
        b.iter(|| {
            hessian_weighted(&Chain, black_box(&q), &w, &mut h);
            black_box(h)
        })
    });
    g.bench_function("hessian_hyperdual_1x9_rows", |b| {
        let mut h = [0.0; 81];
        b.iter(|| {
            hessian_weighted_ff(&Chain, black_box(&q), &w, &mut h);
            black_box(h)
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = bench
}
criterion_main!(benches);
