//! Problems with linear equality constraints (and possibly bounds).

use super::{problem, HsProblem, Kind};
use crate::hs_source;
use nlp_core::{Class, IndexSet, Model, ModelError};

/// A model with variables `x` (start `start`, bounds `lo..hi`), objective `obj` of class
/// `class`, and one linear family `lin` of `rows.len()` equality rows `h_i(x) = rows[i]`.
fn model<O: nlp_core::Block, H: nlp_core::Block>(
    name: &str,
    start: &[f64],
    (lo, hi): (f64, f64),
    obj: O,
    class: Class,
    lin: H,
    rows: &'static [f64],
) -> Result<Model, ModelError> {
    let mut m = Model::new(name);
    let x = m
        .variables("x", start.len())
        .bounds(lo, hi)
        .start(start)
        .add()?;
    m.objective("f", obj).reads(&[x.all()]).class(class).add()?;
    m.constraints("lin", IndexSet::range("row", 0..rows.len()), lin)
        .block_dims(0)
        .reads(&[x.all()])
        .bounds_with(move |i| (rows[i[0]], rows[i[0]]))
        .class(Class::Linear)
        .add()?;
    Ok(m)
}

const FREE: (f64, f64) = (f64::NEG_INFINITY, f64::INFINITY);

block!(
    /// `(x1 + x2)^2 + (x2 + x3)^2`.
    Hs28Obj(x, o) {
        o[0] = (x[0] + x[1]).powi(2) + (x[1] + x[2]).powi(2);
    }
);
block!(
    /// `x1 + 2 x2 + 3 x3`.
    Hs28Lin(x, o) {
        o[0] = x[0] + x[1] * 2.0 + x[2] * 3.0;
    }
);

/// HS28: `min (x1 + x2)^2 + (x2 + x3)^2` s.t. `x1 + 2 x2 + 3 x3 - 1 = 0`; start (-4, 1, 1);
/// `f* = 0` at (0.5, -0.5, 0.5). A convex QP.
///
/// Source: Hock & Schittkowski (1981), problem 28.
pub fn hs028() -> Result<HsProblem, ModelError> {
    let m = model(
        "hs028",
        &[-4.0, 1.0, 1.0],
        FREE,
        Hs28Obj,
        Class::Quadratic,
        Hs28Lin,
        &[1.0],
    )?;
    Ok(problem(
        "hs028",
        Kind::LinearEqualities,
        m,
        0.0,
        Some(&[0.5, -0.5, 0.5]),
        hs_source!("28"),
    ))
}

block!(
    /// `(x1 - 1)^2 + (x2 - x3)^2 + (x4 - x5)^2`.
    Hs48Obj(x, o) {
        o[0] = (x[0] - 1.0).powi(2) + (x[1] - x[2]).powi(2) + (x[3] - x[4]).powi(2);
    }
);
block!(
    /// `x1 + x2 + x3 + x4 + x5`, `x3 - 2 (x4 + x5)`.
    Hs48Lin(x, o) {
        o[0] = x[0] + x[1] + x[2] + x[3] + x[4];
        o[1] = x[2] - (x[3] + x[4]) * 2.0;
    }
);

/// HS48: `min (x1 - 1)^2 + (x2 - x3)^2 + (x4 - x5)^2` s.t. `x1 + ... + x5 = 5`,
/// `x3 - 2 (x4 + x5) = -3`; start (3, 5, -3, 2, -2); `f* = 0` at (1, 1, 1, 1, 1). A convex QP.
///
/// Source: Hock & Schittkowski (1981), problem 48.
pub fn hs048() -> Result<HsProblem, ModelError> {
    let m = model(
        "hs048",
        &[3.0, 5.0, -3.0, 2.0, -2.0],
        FREE,
        Hs48Obj,
        Class::Quadratic,
        Hs48Lin,
        &[5.0, -3.0],
    )?;
    Ok(problem(
        "hs048",
        Kind::LinearEqualities,
        m,
        0.0,
        Some(&[1.0; 5]),
        hs_source!("48"),
    ))
}

block!(
    /// `(x1 - x2)^2 + (x3 - 1)^2 + (x4 - 1)^4 + (x5 - 1)^6`.
    Hs49Obj(x, o) {
        o[0] = (x[0] - x[1]).powi(2)
            + (x[2] - 1.0).powi(2)
            + (x[3] - 1.0).powi(4)
            + (x[4] - 1.0).powi(6);
    }
);
block!(
    /// `x1 + x2 + x3 + 4 x4`, `x3 + 5 x5`.
    Hs49Lin(x, o) {
        o[0] = x[0] + x[1] + x[2] + x[3] * 4.0;
        o[1] = x[2] + x[4] * 5.0;
    }
);

/// HS49: `min (x1 - x2)^2 + (x3 - 1)^2 + (x4 - 1)^4 + (x5 - 1)^6` s.t.
/// `x1 + x2 + x3 + 4 x4 = 7`, `x3 + 5 x5 = 6`; start (10, 7, 2, -3, 0.8);
/// `f* = 0` at (1, 1, 1, 1, 1).
///
/// Source: Hock & Schittkowski (1981), problem 49.
pub fn hs049() -> Result<HsProblem, ModelError> {
    let m = model(
        "hs049",
        &[10.0, 7.0, 2.0, -3.0, 0.8],
        FREE,
        Hs49Obj,
        Class::Nonlinear,
        Hs49Lin,
        &[7.0, 6.0],
    )?;
    Ok(problem(
        "hs049",
        Kind::LinearEqualities,
        m,
        0.0,
        Some(&[1.0; 5]),
        hs_source!("49"),
    ))
}

block!(
    /// `(x1 - x2)^2 + (x2 - x3)^2 + (x3 - x4)^4 + (x4 - x5)^2`.
    Hs50Obj(x, o) {
        o[0] = (x[0] - x[1]).powi(2)
            + (x[1] - x[2]).powi(2)
            + (x[2] - x[3]).powi(4)
            + (x[3] - x[4]).powi(2);
    }
);
block!(
    /// `x1 + 2 x2 + 3 x3`, `x2 + 2 x3 + 3 x4`, `x3 + 2 x4 + 3 x5`.
    Hs50Lin(x, o) {
        for i in 0..3 {
            o[i] = x[i] + x[i + 1] * 2.0 + x[i + 2] * 3.0;
        }
    }
);

/// HS50: `min (x1 - x2)^2 + (x2 - x3)^2 + (x3 - x4)^4 + (x4 - x5)^2` s.t.
/// `x_i + 2 x_{i+1} + 3 x_{i+2} = 6` (i = 1, 2, 3); start (35, -31, 11, 5, -5);
/// `f* = 0` at (1, 1, 1, 1, 1).
///
/// Source: Hock & Schittkowski (1981), problem 50.
pub fn hs050() -> Result<HsProblem, ModelError> {
    let m = model(
        "hs050",
        &[35.0, -31.0, 11.0, 5.0, -5.0],
        FREE,
        Hs50Obj,
        Class::Nonlinear,
        Hs50Lin,
        &[6.0, 6.0, 6.0],
    )?;
    Ok(problem(
        "hs050",
        Kind::LinearEqualities,
        m,
        0.0,
        Some(&[1.0; 5]),
        hs_source!("50"),
    ))
}

block!(
    /// `(x1 - x2)^2 + (x2 + x3 - 2)^2 + (x4 - 1)^2 + (x5 - 1)^2`.
    Hs51Obj(x, o) {
        o[0] = (x[0] - x[1]).powi(2)
            + (x[1] + x[2] - 2.0).powi(2)
            + (x[3] - 1.0).powi(2)
            + (x[4] - 1.0).powi(2);
    }
);
block!(
    /// `x1 + 3 x2`, `x3 + x4 - 2 x5`, `x2 - x5`.
    Hs51Lin(x, o) {
        o[0] = x[0] + x[1] * 3.0;
        o[1] = x[2] + x[3] - x[4] * 2.0;
        o[2] = x[1] - x[4];
    }
);

/// HS51: `min (x1 - x2)^2 + (x2 + x3 - 2)^2 + (x4 - 1)^2 + (x5 - 1)^2` s.t. `x1 + 3 x2 = 4`,
/// `x3 + x4 - 2 x5 = 0`, `x2 - x5 = 0`; start (2.5, 0.5, 2, -1, 0.5); `f* = 0` at
/// (1, 1, 1, 1, 1). A convex QP.
///
/// Source: Hock & Schittkowski (1981), problem 51.
pub fn hs051() -> Result<HsProblem, ModelError> {
    let m = model(
        "hs051",
        &[2.5, 0.5, 2.0, -1.0, 0.5],
        FREE,
        Hs51Obj,
        Class::Quadratic,
        Hs51Lin,
        &[4.0, 0.0, 0.0],
    )?;
    Ok(problem(
        "hs051",
        Kind::LinearEqualities,
        m,
        0.0,
        Some(&[1.0; 5]),
        hs_source!("51"),
    ))
}

block!(
    /// `(4 x1 - x2)^2 + (x2 + x3 - 2)^2 + (x4 - 1)^2 + (x5 - 1)^2`.
    Hs52Obj(x, o) {
        o[0] = (x[0] * 4.0 - x[1]).powi(2)
            + (x[1] + x[2] - 2.0).powi(2)
            + (x[3] - 1.0).powi(2)
            + (x[4] - 1.0).powi(2);
    }
);
block!(
    /// `x1 + 3 x2`, `x3 + x4 - 2 x5`, `x2 - x5` (the rows of HS52 and HS53).
    Hs52Lin(x, o) {
        o[0] = x[0] + x[1] * 3.0;
        o[1] = x[2] + x[3] - x[4] * 2.0;
        o[2] = x[1] - x[4];
    }
);

/// HS52: `min (4 x1 - x2)^2 + (x2 + x3 - 2)^2 + (x4 - 1)^2 + (x5 - 1)^2` s.t. `x1 + 3 x2 = 0`,
/// `x3 + x4 - 2 x5 = 0`, `x2 - x5 = 0`; start (2, 2, 2, 2, 2); `f* = 1859/349` at
/// `(-33, 11, 180, -158, 11) / 349`. A convex QP.
///
/// Source: Hock & Schittkowski (1981), problem 52.
pub fn hs052() -> Result<HsProblem, ModelError> {
    let m = model(
        "hs052",
        &[2.0; 5],
        FREE,
        Hs52Obj,
        Class::Quadratic,
        Hs52Lin,
        &[0.0, 0.0, 0.0],
    )?;
    let x = [-33.0, 11.0, 180.0, -158.0, 11.0].map(|v| v / 349.0);
    Ok(problem(
        "hs052",
        Kind::LinearEqualities,
        m,
        1859.0 / 349.0,
        Some(&x),
        hs_source!("52"),
    ))
}

/// HS53: the objective of HS51 with the rows of HS52 and `-10 <= xi <= 10`; start
/// (2, 2, 2, 2, 2); `f* = 176/43` at `(-33, 11, 27, -5, 11) / 43`. A convex QP.
///
/// Source: Hock & Schittkowski (1981), problem 53.
pub fn hs053() -> Result<HsProblem, ModelError> {
    let m = model(
        "hs053",
        &[2.0; 5],
        (-10.0, 10.0),
        Hs51Obj,
        Class::Quadratic,
        Hs52Lin,
        &[0.0, 0.0, 0.0],
    )?;
    let x = [-33.0, 11.0, 27.0, -5.0, 11.0].map(|v| v / 43.0);
    Ok(problem(
        "hs053",
        Kind::LinearEqualities,
        m,
        176.0 / 43.0,
        Some(&x),
        hs_source!("53"),
    ))
}
