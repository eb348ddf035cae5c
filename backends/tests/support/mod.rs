//! Small models shared by the integration tests.

#![allow(dead_code)]

use backends::{Availability, Solver, SolverError};
use nlp_core::{Block, Class, IndexSet, Model, Problem, Scalar};

/// HS071's objective: x0 x3 (x0 + x1 + x2) + x2.
pub struct Hs071Obj;
impl Block for Hs071Obj {
    fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        out[0] = x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2];
    }
}

/// HS071's rows: product >= 25, sum of squares == 40.
pub struct Hs071Cons;
impl Block for Hs071Cons {
    fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        out[0] = x[0] * x[1] * x[2] * x[3];
        out[1] = x.iter().map(|&v| v * v).sum();
    }
}

/// The optimum of HS071.
pub const HS071_F: f64 = 17.014_017_3;

/// Hock–Schittkowski 71, family `c`.
pub fn hs071() -> Problem {
    let mut m = Model::new("hs071");
    let x = m
        .variables("x", 4)
        .bounds(1.0, 5.0)
        .start(&[1.0, 5.0, 5.0, 1.0])
        .add()
        .expect("variables");
    m.objective("f", Hs071Obj)
        .reads(&[x.all()])
        .add()
        .expect("objective");
    m.constraints(
        "c",
        IndexSet::named("row", &["product", "sphere"]),
        Hs071Cons,
    )
    .block_dims(0)
    .reads(&[x.all()])
    .bounds_with(|i| {
        if i[0] == 0 {
            (25.0, f64::INFINITY)
        } else {
            (40.0, 40.0)
        }
    })
    .add()
    .expect("constraints");
    m.compile().expect("compile")
}

/// x0^2 + x1^2 + x0 x1 - x0 - 3 x1.
pub struct QpObj;
impl Block for QpObj {
    fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        out[0] = x[0] * x[0] + x[1] * x[1] + x[0] * x[1] - x[0] - x[1] * 3.0;
    }
}

/// Rows: x0 + x1 (>= 2), x0 - x1 (== 0.5), x0 + 2 x1 (in [-5, 5]).
pub struct QpRows;
impl Block for QpRows {
    fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        out[0] = x[0] + x[1];
        out[1] = x[0] - x[1];
        out[2] = x[0] + x[1] * 2.0;
    }
}

/// x0^2 + x1^2 (<= 9): a nonlinear family.
pub struct Disc;
impl Block for Disc {
    fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        out[0] = x[0] * x[0] + x[1] * x[1];
    }
}

/// The optimum of [`qp`]: x = (1.25, 0.75), f = -0.4375.
pub const QP_X: [f64; 2] = [1.25, 0.75];
/// Its objective.
pub const QP_F: f64 = -0.4375;

/// A convex QP with an equality, an active inequality, a two-sided row and bounds (one of
/// them infinite); with `collision`, also a nonlinear family of that name.
pub fn qp(collision: bool) -> Problem {
    let mut m = Model::new("qp");
    let x = m
        .variables("x", 2)
        .lower(&[0.0, f64::NEG_INFINITY])
        .upper(&[10.0, 10.0])
        .start(&[3.0, 1.0])
        .add()
        .expect("variables");
    m.objective("f", QpObj)
        .reads(&[x.all()])
        .class(Class::Quadratic)
        .add()
        .expect("objective");
    m.constraints(
        "lin",
        IndexSet::named("row", &["sum", "diff", "two"]),
        QpRows,
    )
    .block_dims(0)
    .reads(&[x.all()])
    .class(Class::Linear)
    .bounds_with(|i| match i[0] {
        0 => (2.0, f64::INFINITY),
        1 => (0.5, 0.5),
        _ => (-5.0, 5.0),
    })
    .add()
    .expect("constraints");
    if collision {
        m.constraints("collision", IndexSet::scalar(), Disc)
            .reads(&[x.all()])
            .upper(9.0)
            .add()
            .expect("collision");
    }
    m.compile().expect("compile")
}

/// How a user function misbehaves in [`faulty`].
#[derive(Clone, Copy)]
pub enum Fault {
    /// Panics when x0 > 1.5.
    PanicPast,
    /// Returns NaN everywhere.
    NanEverywhere,
    /// Panics everywhere.
    PanicEverywhere,
}

/// The row `x0 + x1 >= 1`, misbehaving as told.
pub struct Faulty(pub Fault);
impl Block for Faulty {
    fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        match self.0 {
            Fault::PanicPast if x[0].value() > 1.5 => panic!("boom at x0 = {}", x[0].value()),
            Fault::NanEverywhere => out[0] = x[0] * f64::NAN,
            Fault::PanicEverywhere => panic!("boom"),
            _ => out[0] = x[0] + x[1],
        }
    }
}

/// (x0 - 3)^2 + (x1 - 3)^2.
pub struct Far;
impl Block for Far {
    fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        let (a, b) = (x[0] - 3.0, x[1] - 3.0);
        out[0] = a * a + b * b;
    }
}

/// min (x0-3)^2 + (x1-3)^2 subject to the faulty family `wobbly`, from (1, 1).
pub fn faulty(fault: Fault) -> Problem {
    let mut m = Model::new("faulty");
    let x = m
        .variables("x", 2)
        .bounds(-10.0, 10.0)
        .start(&[1.0, 1.0])
        .add()
        .expect("variables");
    m.objective("f", Far)
        .reads(&[x.all()])
        .add()
        .expect("objective");
    m.constraints("wobbly", IndexSet::scalar(), Faulty(fault))
        .reads(&[x.all()])
        .lower(1.0)
        .add()
        .expect("family");
    m.compile().expect("compile")
}

/// The solver of that name when its backend is compiled in; `None` when it is compiled out,
/// after checking that it says so and refuses to solve. A backend compiled in without its
/// library fails the test: the library is part of the project's setup.
pub fn solver(name: &str) -> Option<Box<dyn Solver>> {
    let s = backends::solver_by_name(name).expect("known solver name");
    match s.available() {
        Availability::Available => Some(s),
        Availability::CompiledOut { how_to_enable } => {
            assert!(how_to_enable.contains("feature"), "{how_to_enable}");
            let p = qp(false);
            let err = s
                .solve(&p, &backends::Start::of(&p), &mut backends::NoObserver)
                .expect_err("a compiled-out backend must refuse to solve");
            assert!(matches!(err, SolverError::NotAvailable { .. }), "{err}");
            eprintln!("{name} is compiled out: {err}");
            None
        }
        missing @ Availability::LibraryMissing { .. } => {
            panic!("{name}: {missing} (run scripts/setup.sh)")
        }
    }
}
