//! Problems with equality constraints, at least one of them nonlinear (and possibly bounds).

use super::{family, model, problem, HsProblem, Kind, EQ};
use crate::hs_source;
use nlp_core::{Class, ModelError};
use std::f64::consts::SQRT_2;

const NE: Kind = Kind::NonlinearEqualities;

block!(
    /// `(1 - x1)^2`.
    Hs6Obj(x, o) {
        o[0] = (x[0] - 1.0).powi(2);
    }
);
block!(
    /// `10 (x2 - x1^2)`.
    Hs6Con(x, o) {
        o[0] = (x[1] - x[0] * x[0]) * 10.0;
    }
);

/// HS6: `min (1 - x1)^2` s.t. `10 (x2 - x1^2) = 0`; start (-1.2, 1); `f* = 0` at (1, 1).
///
/// Source: Hock & Schittkowski (1981), problem 6.
pub fn hs006() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model("hs006", &[], &[], &[-1.2, 1.0], Hs6Obj, Class::Quadratic)?;
    family(&mut m, &x, "c", Hs6Con, Class::Quadratic, &[EQ])?;
    Ok(problem(
        "hs006",
        NE,
        m,
        0.0,
        Some(&[1.0, 1.0]),
        hs_source!("6"),
    ))
}

block!(
    /// `ln(1 + x1^2) - x2`.
    Hs7Obj(x, o) {
        o[0] = (x[0] * x[0] + 1.0).ln() - x[1];
    }
);
block!(
    /// `(1 + x1^2)^2 + x2^2 - 4`.
    Hs7Con(x, o) {
        o[0] = (x[0] * x[0] + 1.0).powi(2) + x[1] * x[1] - 4.0;
    }
);

/// HS7: `min ln(1 + x1^2) - x2` s.t. `(1 + x1^2)^2 + x2^2 - 4 = 0`; start (2, 2);
/// `f* = -sqrt(3)` at (0, sqrt(3)).
///
/// Source: Hock & Schittkowski (1981), problem 7.
pub fn hs007() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model("hs007", &[], &[], &[2.0, 2.0], Hs7Obj, Class::Nonlinear)?;
    family(&mut m, &x, "c", Hs7Con, Class::Nonlinear, &[EQ])?;
    let r3 = 3.0f64.sqrt();
    Ok(problem(
        "hs007",
        NE,
        m,
        -r3,
        Some(&[0.0, r3]),
        hs_source!("7"),
    ))
}

block!(
    /// `(x1 - x2)^2 + (x2 - x3)^4`.
    Hs26Obj(x, o) {
        o[0] = (x[0] - x[1]).powi(2) + (x[1] - x[2]).powi(4);
    }
);
block!(
    /// `(1 + x2^2) x1 + x3^4 - 3`.
    Hs26Con(x, o) {
        o[0] = (x[1] * x[1] + 1.0) * x[0] + x[2].powi(4) - 3.0;
    }
);

/// HS26: `min (x1 - x2)^2 + (x2 - x3)^4` s.t. `(1 + x2^2) x1 + x3^4 - 3 = 0`; start
/// (-2.6, 2, 2); `f* = 0` at (1, 1, 1).
///
/// Source: Hock & Schittkowski (1981), problem 26.
pub fn hs026() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model(
        "hs026",
        &[],
        &[],
        &[-2.6, 2.0, 2.0],
        Hs26Obj,
        Class::Nonlinear,
    )?;
    family(&mut m, &x, "c", Hs26Con, Class::Nonlinear, &[EQ])?;
    Ok(problem(
        "hs026",
        NE,
        m,
        0.0,
        Some(&[1.0; 3]),
        hs_source!("26"),
    ))
}

block!(
    /// `0.01 (x1 - 1)^2 + (x2 - x1^2)^2`.
    Hs27Obj(x, o) {
        o[0] = (x[0] - 1.0).powi(2) * 0.01 + (x[1] - x[0] * x[0]).powi(2);
    }
);
block!(
    /// `x1 + x3^2 + 1`.
    Hs27Con(x, o) {
        o[0] = x[0] + x[2] * x[2] + 1.0;
    }
);

/// HS27: `min 0.01 (x1 - 1)^2 + (x2 - x1^2)^2` s.t. `x1 + x3^2 + 1 = 0`; start (2, 2, 2);
/// `f* = 0.04` at (-1, 1, 0).
///
/// Source: Hock & Schittkowski (1981), problem 27.
pub fn hs027() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model("hs027", &[], &[], &[2.0; 3], Hs27Obj, Class::Nonlinear)?;
    family(&mut m, &x, "c", Hs27Con, Class::Quadratic, &[EQ])?;
    Ok(problem(
        "hs027",
        NE,
        m,
        0.04,
        Some(&[-1.0, 1.0, 0.0]),
        hs_source!("27"),
    ))
}

block!(
    /// `-x1`.
    Hs39Obj(x, o) {
        o[0] = -x[0];
    }
);
block!(
    /// `x2 - x1^3 - x3^2`, `x1^2 - x2 - x4^2`.
    Hs39Con(x, o) {
        o[0] = x[1] - x[0].powi(3) - x[2] * x[2];
        o[1] = x[0] * x[0] - x[1] - x[3] * x[3];
    }
);

/// HS39: `min -x1` s.t. `x2 - x1^3 - x3^2 = 0`, `x1^2 - x2 - x4^2 = 0`; start (2, 2, 2, 2);
/// `f* = -1` at (1, 1, 0, 0).
///
/// Source: Hock & Schittkowski (1981), problem 39.
pub fn hs039() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model("hs039", &[], &[], &[2.0; 4], Hs39Obj, Class::Linear)?;
    family(&mut m, &x, "c", Hs39Con, Class::Nonlinear, &[EQ, EQ])?;
    Ok(problem(
        "hs039",
        NE,
        m,
        -1.0,
        Some(&[1.0, 1.0, 0.0, 0.0]),
        hs_source!("39"),
    ))
}

block!(
    /// `-x1 x2 x3 x4`.
    Hs40Obj(x, o) {
        o[0] = -(x[0] * x[1] * x[2] * x[3]);
    }
);
block!(
    /// `x1^3 + x2^2 - 1`, `x1^2 x4 - x3`, `x4^2 - x2`.
    Hs40Con(x, o) {
        o[0] = x[0].powi(3) + x[1] * x[1] - 1.0;
        o[1] = x[0] * x[0] * x[3] - x[2];
        o[2] = x[3] * x[3] - x[1];
    }
);

/// HS40: `min -x1 x2 x3 x4` s.t. `x1^3 + x2^2 - 1 = 0`, `x1^2 x4 - x3 = 0`, `x4^2 - x2 = 0`;
/// start (0.8, 0.8, 0.8, 0.8); `f* = -0.25` at `(2^(-1/3), 2^(-1/2), 2^(-11/12), 2^(-1/4))`.
///
/// Source: Hock & Schittkowski (1981), problem 40.
pub fn hs040() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model("hs040", &[], &[], &[0.8; 4], Hs40Obj, Class::Nonlinear)?;
    family(&mut m, &x, "c", Hs40Con, Class::Nonlinear, &[EQ, EQ, EQ])?;
    let xs = [-1.0 / 3.0, -0.5, -11.0 / 12.0, -0.25].map(|e: f64| 2f64.powf(e));
    Ok(problem("hs040", NE, m, -0.25, Some(&xs), hs_source!("40")))
}

block!(
    /// `(x1 - 1)^2 + (x2 - 2)^2 + (x3 - 3)^2 + (x4 - 4)^2`.
    Hs42Obj(x, o) {
        o[0] = (x[0] - 1.0).powi(2)
            + (x[1] - 2.0).powi(2)
            + (x[2] - 3.0).powi(2)
            + (x[3] - 4.0).powi(2);
    }
);
block!(
    /// `x1 - 2`.
    Hs42Lin(x, o) {
        o[0] = x[0] - 2.0;
    }
);
block!(
    /// `x3^2 + x4^2 - 2`.
    Hs42Con(x, o) {
        o[0] = x[2] * x[2] + x[3] * x[3] - 2.0;
    }
);

/// HS42: `min (x1 - 1)^2 + (x2 - 2)^2 + (x3 - 3)^2 + (x4 - 4)^2` s.t. `x1 - 2 = 0`,
/// `x3^2 + x4^2 - 2 = 0`; start (1, 1, 1, 1); `f* = 28 - 10 sqrt(2)` at
/// `(2, 2, 0.6 sqrt(2), 0.8 sqrt(2))`.
///
/// Source: Hock & Schittkowski (1981), problem 42.
pub fn hs042() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model("hs042", &[], &[], &[1.0; 4], Hs42Obj, Class::Quadratic)?;
    family(&mut m, &x, "lin", Hs42Lin, Class::Linear, &[EQ])?;
    family(&mut m, &x, "circle", Hs42Con, Class::Quadratic, &[EQ])?;
    let xs = [2.0, 2.0, 0.6 * SQRT_2, 0.8 * SQRT_2];
    Ok(problem(
        "hs042",
        NE,
        m,
        28.0 - 10.0 * SQRT_2,
        Some(&xs),
        hs_source!("42"),
    ))
}

block!(
    /// `(x1 - x2)^2 + (x3 - 1)^2 + (x4 - 1)^4 + (x5 - 1)^6` (HS46).
    Hs46Obj(x, o) {
        o[0] = (x[0] - x[1]).powi(2)
            + (x[2] - 1.0).powi(2)
            + (x[3] - 1.0).powi(4)
            + (x[4] - 1.0).powi(6);
    }
);
block!(
    /// `x1^2 x4 + sin(x4 - x5) - 1`, `x2 + x3^4 x4^2 - 2`.
    Hs46Con(x, o) {
        o[0] = x[0] * x[0] * x[3] + (x[3] - x[4]).sin() - 1.0;
        o[1] = x[1] + x[2].powi(4) * x[3] * x[3] - 2.0;
    }
);

/// HS46: `min (x1 - x2)^2 + (x3 - 1)^2 + (x4 - 1)^4 + (x5 - 1)^6` s.t.
/// `x1^2 x4 + sin(x4 - x5) - 1 = 0`, `x2 + x3^4 x4^2 - 2 = 0`; start
/// `(sqrt(2)/2, 1.75, 0.5, 2, 2)`; `f* = 0` at (1, 1, 1, 1, 1).
///
/// Source: Hock & Schittkowski (1981), problem 46.
pub fn hs046() -> Result<HsProblem, ModelError> {
    let start = [0.5 * SQRT_2, 1.75, 0.5, 2.0, 2.0];
    let (mut m, x) = model("hs046", &[], &[], &start, Hs46Obj, Class::Nonlinear)?;
    family(&mut m, &x, "c", Hs46Con, Class::Nonlinear, &[EQ, EQ])?;
    Ok(problem(
        "hs046",
        NE,
        m,
        0.0,
        Some(&[1.0; 5]),
        hs_source!("46"),
    ))
}

block!(
    /// `(x1 - x2)^2 + (x2 - x3)^3 + (x3 - x4)^4 + (x4 - x5)^4`.
    Hs47Obj(x, o) {
        o[0] = (x[0] - x[1]).powi(2)
            + (x[1] - x[2]).powi(3)
            + (x[2] - x[3]).powi(4)
            + (x[3] - x[4]).powi(4);
    }
);
block!(
    /// `x1 + x2^2 + x3^3 - 3`, `x2 - x3^2 + x4 - 1`, `x1 x5 - 1`.
    Hs47Con(x, o) {
        o[0] = x[0] + x[1] * x[1] + x[2].powi(3) - 3.0;
        o[1] = x[1] - x[2] * x[2] + x[3] - 1.0;
        o[2] = x[0] * x[4] - 1.0;
    }
);

/// HS47: `min (x1 - x2)^2 + (x2 - x3)^3 + (x3 - x4)^4 + (x4 - x5)^4` s.t.
/// `x1 + x2^2 + x3^3 - 3 = 0`, `x2 - x3^2 + x4 - 1 = 0`, `x1 x5 - 1 = 0`; start
/// `(2, sqrt(2), -1, 2 - sqrt(2), 0.5)`; `f* = 0` at (1, 1, 1, 1, 1).
///
/// Source: Hock & Schittkowski (1981), problem 47.
pub fn hs047() -> Result<HsProblem, ModelError> {
    let start = [2.0, SQRT_2, -1.0, 2.0 - SQRT_2, 0.5];
    let (mut m, x) = model("hs047", &[], &[], &start, Hs47Obj, Class::Nonlinear)?;
    family(&mut m, &x, "c", Hs47Con, Class::Nonlinear, &[EQ, EQ, EQ])?;
    Ok(problem(
        "hs047",
        NE,
        m,
        0.0,
        Some(&[1.0; 5]),
        hs_source!("47"),
    ))
}

block!(
    /// `4 x1^2 + 2 x2^2 + 2 x3^2 - 33 x1 + 16 x2 - 24 x3`.
    Hs61Obj(x, o) {
        o[0] = x[0] * x[0] * 4.0 + x[1] * x[1] * 2.0 + x[2] * x[2] * 2.0 - x[0] * 33.0
            + x[1] * 16.0
            - x[2] * 24.0;
    }
);
block!(
    /// `3 x1 - 2 x2^2 - 7`, `4 x1 - x3^2 - 11`.
    Hs61Con(x, o) {
        o[0] = x[0] * 3.0 - x[1] * x[1] * 2.0 - 7.0;
        o[1] = x[0] * 4.0 - x[2] * x[2] - 11.0;
    }
);

/// HS61: `min 4 x1^2 + 2 x2^2 + 2 x3^2 - 33 x1 + 16 x2 - 24 x3` s.t. `3 x1 - 2 x2^2 - 7 = 0`,
/// `4 x1 - x3^2 - 11 = 0`; start (0, 0, 0); `f* = -143.6461422` at
/// (5.326770157, -2.118998639, 3.210464239).
///
/// Source: Hock & Schittkowski (1981), problem 61; digits from Schittkowski (2009).
pub fn hs061() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model("hs061", &[], &[], &[0.0; 3], Hs61Obj, Class::Quadratic)?;
    family(&mut m, &x, "c", Hs61Con, Class::Quadratic, &[EQ, EQ])?;
    let xs = [5.326770157, -2.118998639, 3.210464239];
    Ok(problem(
        "hs061",
        NE,
        m,
        -143.6461422,
        Some(&xs),
        hs_source!("61"),
    ))
}

block!(
    /// `1000 - x1^2 - 2 x2^2 - x3^2 - x1 x2 - x1 x3`.
    Hs63Obj(x, o) {
        o[0] = S::cst(1000.0)
            - x[0] * x[0]
            - x[1] * x[1] * 2.0
            - x[2] * x[2]
            - x[0] * x[1]
            - x[0] * x[2];
    }
);
block!(
    /// `8 x1 + 14 x2 + 7 x3 - 56`.
    Hs63Lin(x, o) {
        o[0] = x[0] * 8.0 + x[1] * 14.0 + x[2] * 7.0 - 56.0;
    }
);
block!(
    /// `x1^2 + x2^2 + x3^2 - 25`.
    Hs63Con(x, o) {
        o[0] = x[0] * x[0] + x[1] * x[1] + x[2] * x[2] - 25.0;
    }
);

/// HS63: `min 1000 - x1^2 - 2 x2^2 - x3^2 - x1 x2 - x1 x3` s.t. `8 x1 + 14 x2 + 7 x3 - 56 = 0`,
/// `x1^2 + x2^2 + x3^2 - 25 = 0`, `xi >= 0`; start (2, 2, 2); `f* = 961.7151721` at
/// (3.512118414, 0.2169881741, 3.552174034).
///
/// Source: Hock & Schittkowski (1981), problem 63; digits from Schittkowski (2009).
pub fn hs063() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model(
        "hs063",
        &[0.0; 3],
        &[],
        &[2.0; 3],
        Hs63Obj,
        Class::Quadratic,
    )?;
    family(&mut m, &x, "lin", Hs63Lin, Class::Linear, &[EQ])?;
    family(&mut m, &x, "sphere", Hs63Con, Class::Quadratic, &[EQ])?;
    let xs = [3.512118414, 0.2169881741, 3.552174034];
    Ok(problem(
        "hs063",
        NE,
        m,
        961.7151721,
        Some(&xs),
        hs_source!("63"),
    ))
}

block!(
    /// `(x1 - 1)^2 + (x1 - x2)^2 + (x3 - 1)^2 + (x4 - 1)^4 + (x5 - 1)^6`.
    Hs77Obj(x, o) {
        o[0] = (x[0] - 1.0).powi(2)
            + (x[0] - x[1]).powi(2)
            + (x[2] - 1.0).powi(2)
            + (x[3] - 1.0).powi(4)
            + (x[4] - 1.0).powi(6);
    }
);
block!(
    /// `x1^2 x4 + sin(x4 - x5) - 2 sqrt(2)`, `x2 + x3^4 x4^2 - 8 - sqrt(2)`.
    Hs77Con(x, o) {
        o[0] = x[0] * x[0] * x[3] + (x[3] - x[4]).sin() - 2.0 * SQRT_2;
        o[1] = x[1] + x[2].powi(4) * x[3] * x[3] - 8.0 - SQRT_2;
    }
);

/// HS77: `min (x1 - 1)^2 + (x1 - x2)^2 + (x3 - 1)^2 + (x4 - 1)^4 + (x5 - 1)^6` s.t.
/// `x1^2 x4 + sin(x4 - x5) - 2 sqrt(2) = 0`, `x2 + x3^4 x4^2 - 8 - sqrt(2) = 0`; start
/// (2, 2, 2, 2, 2); `f* = 0.24150513` at (1.166172, 1.182111, 1.380257, 1.506036, 0.6109203).
///
/// Source: Hock & Schittkowski (1981), problem 77; digits from Schittkowski (2009).
pub fn hs077() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model("hs077", &[], &[], &[2.0; 5], Hs77Obj, Class::Nonlinear)?;
    family(&mut m, &x, "c", Hs77Con, Class::Nonlinear, &[EQ, EQ])?;
    let xs = [1.166172, 1.182111, 1.380257, 1.506036, 0.6109203];
    let mut p = problem("hs077", NE, m, 0.2415051288, Some(&xs), hs_source!("77"));
    p.published_x_violation = 1e-5;
    Ok(p)
}

block!(
    /// `x1 x2 x3 x4 x5`.
    Hs78Obj(x, o) {
        o[0] = x[0] * x[1] * x[2] * x[3] * x[4];
    }
);
block!(
    /// `sum xi^2 - 10`, `x2 x3 - 5 x4 x5`, `x1^3 + x2^3 + 1`.
    Hs78Con(x, o) {
        o[0] = x.iter().map(|&v| v * v).sum::<S>() - 10.0;
        o[1] = x[1] * x[2] - x[3] * x[4] * 5.0;
        o[2] = x[0].powi(3) + x[1].powi(3) + 1.0;
    }
);

/// HS78: `min x1 x2 x3 x4 x5` s.t. `x1^2 + ... + x5^2 - 10 = 0`, `x2 x3 - 5 x4 x5 = 0`,
/// `x1^3 + x2^3 + 1 = 0`; start (-2, 1.5, 2, -1, -1); `f* = -2.91970041` at
/// (-1.717143, 1.595709, 1.827247, -0.7636413, -0.7636450).
///
/// Source: Hock & Schittkowski (1981), problem 78; digits from Schittkowski (2009).
pub fn hs078() -> Result<HsProblem, ModelError> {
    let start = [-2.0, 1.5, 2.0, -1.0, -1.0];
    let (mut m, x) = model("hs078", &[], &[], &start, Hs78Obj, Class::Nonlinear)?;
    family(&mut m, &x, "c", Hs78Con, Class::Nonlinear, &[EQ, EQ, EQ])?;
    let xs = [-1.717143, 1.595709, 1.827247, -0.7636413, -0.7636450];
    Ok(problem(
        "hs078",
        NE,
        m,
        -2.91970041,
        Some(&xs),
        hs_source!("78"),
    ))
}

block!(
    /// `(x1 - 1)^2 + (x1 - x2)^2 + (x2 - x3)^2 + (x3 - x4)^4 + (x4 - x5)^4`.
    Hs79Obj(x, o) {
        o[0] = (x[0] - 1.0).powi(2)
            + (x[0] - x[1]).powi(2)
            + (x[1] - x[2]).powi(2)
            + (x[2] - x[3]).powi(4)
            + (x[3] - x[4]).powi(4);
    }
);
block!(
    /// `x1 + x2^2 + x3^3 - 2 - 3 sqrt(2)`, `x2 - x3^2 + x4 + 2 - 2 sqrt(2)`, `x1 x5 - 2`.
    Hs79Con(x, o) {
        o[0] = x[0] + x[1] * x[1] + x[2].powi(3) - 2.0 - 3.0 * SQRT_2;
        o[1] = x[1] - x[2] * x[2] + x[3] + 2.0 - 2.0 * SQRT_2;
        o[2] = x[0] * x[4] - 2.0;
    }
);

/// HS79: `min (x1 - 1)^2 + (x1 - x2)^2 + (x2 - x3)^2 + (x3 - x4)^4 + (x4 - x5)^4` s.t.
/// `x1 + x2^2 + x3^3 - 2 - 3 sqrt(2) = 0`, `x2 - x3^2 + x4 + 2 - 2 sqrt(2) = 0`,
/// `x1 x5 - 2 = 0`; start (2, 2, 2, 2, 2); `f* = 0.0787768209` at
/// (1.191127, 1.362603, 1.472818, 1.635017, 1.679081).
///
/// Source: Hock & Schittkowski (1981), problem 79; digits from Schittkowski (2009).
pub fn hs079() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model("hs079", &[], &[], &[2.0; 5], Hs79Obj, Class::Nonlinear)?;
    family(&mut m, &x, "c", Hs79Con, Class::Nonlinear, &[EQ, EQ, EQ])?;
    let xs = [1.191127, 1.362603, 1.472818, 1.635017, 1.679081];
    let mut p = problem("hs079", NE, m, 0.0787768209, Some(&xs), hs_source!("79"));
    p.published_x_violation = 1e-5;
    Ok(p)
}
