//! Problems with bounds on the variables only.

use super::{problem, HsProblem, Kind, INF};
use crate::hs_source;
use nlp_core::{Class, Model, ModelError};

block!(
    /// Rosenbrock: `100 (x2 - x1^2)^2 + (1 - x1)^2`.
    Rosenbrock(x, o) {
        o[0] = (x[1] - x[0] * x[0]).powi(2) * 100.0 + (x[0] - 1.0).powi(2);
    }
);

fn rosenbrock(name: &str, x2_lower: f64) -> Result<Model, ModelError> {
    let mut m = Model::new(name);
    let x = m
        .variables("x", 2)
        .lower(&[-INF, x2_lower])
        .start(&[-2.0, 1.0])
        .add()?;
    m.objective("f", Rosenbrock)
        .reads(&[x.all()])
        .class(Class::Nonlinear)
        .add()?;
    Ok(m)
}

/// HS1: Rosenbrock's function with `x2 >= -1.5`; start (-2, 1); `f* = 0` at (1, 1).
///
/// Source: Hock & Schittkowski (1981), problem 1.
pub fn hs001() -> Result<HsProblem, ModelError> {
    let m = rosenbrock("hs001", -1.5)?;
    Ok(problem(
        "hs001",
        Kind::Bounds,
        m,
        0.0,
        Some(&[1.0, 1.0]),
        hs_source!("1"),
    ))
}

/// HS2: Rosenbrock's function with `x2 >= 1.5`; start (-2, 1);
/// `f* = 0.0504261879` at (1.224370749, 1.5).
///
/// Source: Hock & Schittkowski (1981), problem 2; digits from Schittkowski (2009).
pub fn hs002() -> Result<HsProblem, ModelError> {
    let m = rosenbrock("hs002", 1.5)?;
    Ok(problem(
        "hs002",
        Kind::Bounds,
        m,
        0.0504261879,
        Some(&[1.224370749, 1.5]),
        hs_source!("2"),
    ))
}

block!(
    /// `x2 + 1e-5 (x2 - x1)^2`.
    Hs3Obj(x, o) {
        o[0] = x[1] + (x[1] - x[0]).powi(2) * 1e-5;
    }
);

/// HS3: `min x2 + 1e-5 (x2 - x1)^2` with `x2 >= 0`; start (10, 1); `f* = 0` at (0, 0).
///
/// Source: Hock & Schittkowski (1981), problem 3.
pub fn hs003() -> Result<HsProblem, ModelError> {
    let mut m = Model::new("hs003");
    let x = m
        .variables("x", 2)
        .lower(&[-INF, 0.0])
        .start(&[10.0, 1.0])
        .add()?;
    m.objective("f", Hs3Obj)
        .reads(&[x.all()])
        .class(Class::Quadratic)
        .add()?;
    Ok(problem(
        "hs003",
        Kind::Bounds,
        m,
        0.0,
        Some(&[0.0, 0.0]),
        hs_source!("3"),
    ))
}

block!(
    /// `(x1 + 1)^3 / 3 + x2`.
    Hs4Obj(x, o) {
        o[0] = (x[0] + 1.0).powi(3) / 3.0 + x[1];
    }
);

/// HS4: `min (x1 + 1)^3 / 3 + x2` with `x1 >= 1`, `x2 >= 0`; start (1.125, 0.125);
/// `f* = 8/3` at (1, 0).
///
/// Source: Hock & Schittkowski (1981), problem 4.
pub fn hs004() -> Result<HsProblem, ModelError> {
    let mut m = Model::new("hs004");
    let x = m
        .variables("x", 2)
        .lower(&[1.0, 0.0])
        .start(&[1.125, 0.125])
        .add()?;
    m.objective("f", Hs4Obj)
        .reads(&[x.all()])
        .class(Class::Nonlinear)
        .add()?;
    Ok(problem(
        "hs004",
        Kind::Bounds,
        m,
        8.0 / 3.0,
        Some(&[1.0, 0.0]),
        hs_source!("4"),
    ))
}

block!(
    /// `sin(x1 + x2) + (x1 - x2)^2 - 1.5 x1 + 2.5 x2 + 1`.
    Hs5Obj(x, o) {
        o[0] = (x[0] + x[1]).sin() + (x[0] - x[1]).powi(2) - x[0] * 1.5 + x[1] * 2.5 + 1.0;
    }
);

/// HS5: `min sin(x1 + x2) + (x1 - x2)^2 - 1.5 x1 + 2.5 x2 + 1` with `-1.5 <= x1 <= 4`,
/// `-3 <= x2 <= 3`; start (0, 0); `f* = -sqrt(3)/2 - pi/3` at `(1/2 - pi/3, -1/2 - pi/3)`.
///
/// Source: Hock & Schittkowski (1981), problem 5.
pub fn hs005() -> Result<HsProblem, ModelError> {
    let mut m = Model::new("hs005");
    let x = m
        .variables("x", 2)
        .lower(&[-1.5, -3.0])
        .upper(&[4.0, 3.0])
        .start(&[0.0, 0.0])
        .add()?;
    m.objective("f", Hs5Obj)
        .reads(&[x.all()])
        .class(Class::Nonlinear)
        .add()?;
    let t = std::f64::consts::FRAC_PI_3;
    Ok(problem(
        "hs005",
        Kind::Bounds,
        m,
        -(3.0f64.sqrt()) / 2.0 - t,
        Some(&[0.5 - t, -0.5 - t]),
        hs_source!("5"),
    ))
}

block!(
    /// Colville's function.
    Hs38Obj(x, o) {
        o[0] = (x[1] - x[0] * x[0]).powi(2) * 100.0
            + (x[0] - 1.0).powi(2)
            + (x[3] - x[2] * x[2]).powi(2) * 90.0
            + (x[2] - 1.0).powi(2)
            + ((x[1] - 1.0).powi(2) + (x[3] - 1.0).powi(2)) * 10.1
            + (x[1] - 1.0) * (x[3] - 1.0) * 19.8;
    }
);

/// HS38 (Colville): `min 100 (x2 - x1^2)^2 + (1 - x1)^2 + 90 (x4 - x3^2)^2 + (1 - x3)^2 +
/// 10.1 ((x2 - 1)^2 + (x4 - 1)^2) + 19.8 (x2 - 1)(x4 - 1)` with `-10 <= xi <= 10`;
/// start (-3, -1, -3, -1); `f* = 0` at (1, 1, 1, 1).
///
/// Source: Hock & Schittkowski (1981), problem 38.
pub fn hs038() -> Result<HsProblem, ModelError> {
    let mut m = Model::new("hs038");
    let x = m
        .variables("x", 4)
        .bounds(-10.0, 10.0)
        .start(&[-3.0, -1.0, -3.0, -1.0])
        .add()?;
    m.objective("f", Hs38Obj)
        .reads(&[x.all()])
        .class(Class::Nonlinear)
        .add()?;
    Ok(problem(
        "hs038",
        Kind::Bounds,
        m,
        0.0,
        Some(&[1.0; 4]),
        hs_source!("38"),
    ))
}

block!(
    /// `2 - x1 x2 x3 x4 x5 / 120`.
    Hs45Obj(x, o) {
        o[0] = S::cst(2.0) - x[0] * x[1] * x[2] * x[3] * x[4] / 120.0;
    }
);

/// HS45: `min 2 - x1 x2 x3 x4 x5 / 120` with `0 <= xi <= i`; start (2, 2, 2, 2, 2);
/// `f* = 1` at (1, 2, 3, 4, 5).
///
/// Source: Hock & Schittkowski (1981), problem 45.
pub fn hs045() -> Result<HsProblem, ModelError> {
    let mut m = Model::new("hs045");
    let x = m
        .variables("x", 5)
        .lower(&[0.0; 5])
        .upper(&[1.0, 2.0, 3.0, 4.0, 5.0])
        .start(&[2.0; 5])
        .add()?;
    m.objective("f", Hs45Obj)
        .reads(&[x.all()])
        .class(Class::Nonlinear)
        .add()?;
    Ok(problem(
        "hs045",
        Kind::Bounds,
        m,
        1.0,
        Some(&[1.0, 2.0, 3.0, 4.0, 5.0]),
        hs_source!("45"),
    ))
}
