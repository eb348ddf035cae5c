//! The dense SQP backend and the multi-start search on small models with known answers.
#![allow(clippy::unwrap_used)]

mod support;

use backends::{
    solve_multistart, MultiStartOptions, NoObserver, Recorder, Solver, Sqp, SqpSettings, Start,
    Status,
};
use nlp_core::{Block, Class, IndexSet, Model, Problem, Scalar};

#[test]
fn hs071_is_solved_with_multipliers_that_the_model_verifies() {
    let p = support::hs071();
    let r = Sqp::default()
        .solve(&p, &Start::of(&p), &mut NoObserver)
        .unwrap();
    assert_eq!(r.status, Status::Optimal, "{}", r.native_status);
    assert!((r.objective() - support::HS071_F).abs() < 1e-6);
    // The model's own KKT residual with the returned multipliers, not the solver's claim.
    assert!(r.kkt_residual().unwrap() < 1e-7, "{:?}", r.kkt_residual());
    assert!(r.max_violation() < 1e-7);
}

#[test]
fn the_observer_sees_every_iteration_and_can_stop() {
    let p = support::hs071();
    let mut rec = Recorder::default();
    let r = Sqp::default().solve(&p, &Start::of(&p), &mut rec).unwrap();
    assert_eq!(rec.iterates.len(), r.iterations.unwrap() + 1);
    struct StopAt(usize);
    impl backends::Observer for StopAt {
        fn iteration(&mut self, it: &backends::Iterate) -> std::ops::ControlFlow<()> {
            if it.iteration >= self.0 {
                std::ops::ControlFlow::Break(())
            } else {
                std::ops::ControlFlow::Continue(())
            }
        }
    }
    let r = Sqp::default()
        .solve(&p, &Start::of(&p), &mut StopAt(1))
        .unwrap();
    assert_eq!(r.status, Status::Stopped);
}

#[test]
fn bad_settings_and_large_problems_are_refused_by_name() {
    let bad = Sqp::new(SqpSettings {
        tol: -1.0,
        ..SqpSettings::default()
    });
    let p = support::hs071();
    let e = bad.solve(&p, &Start::of(&p), &mut NoObserver).unwrap_err();
    assert!(e.to_string().contains("tol"), "{e}");
    let mut m = Model::new("big");
    let x = m
        .variables("x", backends::sqp::MAX_VARIABLES + 1)
        .add()
        .unwrap();
    m.objective("f", Sum).reads(&[x.all()]).add().unwrap();
    let big = m.compile().unwrap();
    let u = Sqp::default().supports(&big).unwrap_err();
    assert!(u.to_string().contains("variables"), "{u}");
}

struct Sum;
impl Block for Sum {
    fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        out[0] = x.iter().fold(S::cst(0.0), |a, &b| a + b * b);
    }
}

/// `(x^2 - 1)^2 + 0.3 x` on [-2, 2], with the row `x <= 1.9`: local minima near x = 0.96
/// (f = 0.28) and x = -1.04 (f = -0.31).
struct TwoWells;
impl Block for TwoWells {
    fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        let q = x[0] * x[0] - 1.0;
        out[0] = q * q + x[0] * 0.3;
    }
}

struct Identity;
impl Block for Identity {
    fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        out[0] = x[0];
    }
}

fn two_wells(start: f64) -> Problem {
    let mut m = Model::new("two wells");
    let x = m
        .variables("x", 1)
        .bounds(-2.0, 2.0)
        .start(&[start])
        .add()
        .unwrap();
    m.objective("f", TwoWells).reads(&[x.all()]).add().unwrap();
    m.constraints("cap", IndexSet::scalar(), Identity)
        .reads(&[x.all()])
        .class(Class::Linear)
        .upper(1.9)
        .add()
        .unwrap();
    m.compile().unwrap()
}

#[test]
fn several_starts_find_the_better_well_and_keep_the_first_on_ties() {
    let p = two_wells(0.9);
    let sqp = Sqp::default();
    let one = sqp.solve(&p, &Start::of(&p), &mut NoObserver).unwrap();
    assert!(one.x[0] > 0.0, "from 0.9 the right well: {:?}", one.x);
    let opts = MultiStartOptions {
        starts: 10,
        spread: 3.0,
        threads: 2,
        ..MultiStartOptions::default()
    };
    let ms = solve_multistart(&sqp, &p, &Start::of(&p), &opts).unwrap();
    assert_eq!(ms.starts.len(), 10);
    assert!(ms.result.x[0] < 0.0, "{:?}", ms.starts);
    assert!(ms.result.objective() < one.objective() - 0.5);
    assert!(ms.starts[ms.chosen].verified);
    // The chosen start is the first of the best.
    let best = ms.starts.iter().filter(|s| s.verified).map(|s| s.objective);
    let best = best.fold(f64::INFINITY, f64::min);
    let first = ms
        .starts
        .iter()
        .find(|s| s.verified && s.objective <= best + 1e-9)
        .unwrap();
    assert_eq!(first.index, ms.chosen);
    // The same starts and the same answer on one thread.
    let serial = solve_multistart(
        &sqp,
        &p,
        &Start::of(&p),
        &MultiStartOptions {
            threads: 1,
            ..opts.clone()
        },
    )
    .unwrap();
    assert_eq!(serial.chosen, ms.chosen);
    assert_eq!(serial.result.x, ms.result.x);
}

#[test]
fn a_first_start_at_the_lower_bound_ends_the_search() {
    let mut m = Model::new("bowl");
    let x = m.variables("x", 2).start(&[0.0, 0.0]).add().unwrap();
    m.objective("f", Sum).reads(&[x.all()]).add().unwrap();
    let p = m.compile().unwrap();
    let opts = MultiStartOptions {
        starts: 5,
        lower_bound: Some(0.0),
        ..MultiStartOptions::default()
    };
    let ms = solve_multistart(&Sqp::default(), &p, &Start::of(&p), &opts).unwrap();
    assert!(ms.at_lower_bound);
    assert_eq!(ms.starts.len(), 1);
    assert_eq!(ms.result.iterations, Some(0));
    // Without the bound every start runs.
    let ms = solve_multistart(
        &Sqp::default(),
        &p,
        &Start::of(&p),
        &MultiStartOptions {
            lower_bound: None,
            ..opts
        },
    )
    .unwrap();
    assert!(!ms.at_lower_bound);
    assert_eq!(ms.starts.len(), 5);
    let bad = MultiStartOptions {
        starts: 0,
        ..MultiStartOptions::default()
    };
    let e = solve_multistart(&Sqp::default(), &p, &Start::of(&p), &bad).unwrap_err();
    assert!(e.to_string().contains("starts"), "{e}");
}
