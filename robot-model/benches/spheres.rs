//! The 15 sphere centres of one arm-hand, in `f64` and with a 9-wide dual (the 9 variables of a
//! reach-to-grasp bounce posture: 7 arm joints, the spread, one common flexion).
//!
//! `cargo bench -p robot-model --bench spheres -- --warm-up-time 1 --measurement-time 3`
// criterion_group! defines an undocumented public function.
#![allow(missing_docs)]

use autodiff::num_dual::DualSVec64;
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use robot_model::{Arm, Robot};

type D9 = DualSVec64<9>;

fn seeded(theta: &[f64; 11]) -> [D9; 11] {
    std::array::from_fn(|i| {
        // The three flexions are one variable (index 8).
        D9::from_re(theta[i]).derivative(i.min(8))
    })
}

fn bench(c: &mut Criterion) {
    let robot = Robot::aros();
    let arm = robot.arm(Arm::Right);
    let theta = arm.home();
    c.bench_function("sphere_centres f64", |b| {
        b.iter(|| arm.sphere_centres(black_box(&theta)))
    });
    c.bench_function("forward f64", |b| b.iter(|| arm.forward(black_box(&theta))));
    let dual = seeded(&theta);
    c.bench_function("sphere_centres DualSVec64<9>", |b| {
        b.iter(|| arm.sphere_centres(black_box(&dual)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
