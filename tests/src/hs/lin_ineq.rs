//! Problems with linear inequality constraints (and possibly bounds).

use super::{family, model, problem, HsProblem, Kind, GE};
use crate::hs_source;
use nlp_core::{Class, ModelError};

const LI: Kind = Kind::LinearInequalities;

block!(
    /// `0.01 x1^2 + x2^2 - 100`.
    Hs21Obj(x, o) {
        o[0] = x[0] * x[0] * 0.01 + x[1] * x[1] - 100.0;
    }
);
block!(
    /// `10 x1 - x2 - 10`.
    Hs21Lin(x, o) {
        o[0] = x[0] * 10.0 - x[1] - 10.0;
    }
);

/// HS21: `min 0.01 x1^2 + x2^2 - 100` s.t. `10 x1 - x2 - 10 >= 0`, `2 <= x1 <= 50`,
/// `-50 <= x2 <= 50`; start (-1, -1); `f* = -99.96` at (2, 0). A convex QP.
///
/// Source: Hock & Schittkowski (1981), problem 21.
pub fn hs021() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model(
        "hs021",
        &[2.0, -50.0],
        &[50.0, 50.0],
        &[-1.0, -1.0],
        Hs21Obj,
        Class::Quadratic,
    )?;
    family(&mut m, &x, "lin", Hs21Lin, Class::Linear, &[GE])?;
    Ok(problem(
        "hs021",
        LI,
        m,
        -99.96,
        Some(&[2.0, 0.0]),
        hs_source!("21"),
    ))
}

block!(
    /// `((x1 - 3)^2 - 9) x2^3 / (27 sqrt(3))`.
    Hs24Obj(x, o) {
        o[0] = ((x[0] - 3.0).powi(2) - 9.0) * x[1].powi(3) / (27.0 * 3f64.sqrt());
    }
);
block!(
    /// `x1 / sqrt(3) - x2`, `x1 + sqrt(3) x2`, `-x1 - sqrt(3) x2 + 6`.
    Hs24Lin(x, o) {
        let r3 = 3f64.sqrt();
        o[0] = x[0] / r3 - x[1];
        o[1] = x[0] + x[1] * r3;
        o[2] = -x[0] - x[1] * r3 + 6.0;
    }
);

/// HS24: `min ((x1 - 3)^2 - 9) x2^3 / (27 sqrt(3))` s.t. `x1 / sqrt(3) - x2 >= 0`,
/// `x1 + sqrt(3) x2 >= 0`, `6 - x1 - sqrt(3) x2 >= 0`, `x1, x2 >= 0`; start (1, 0.5);
/// `f* = -1` at (3, sqrt(3)).
///
/// Source: Hock & Schittkowski (1981), problem 24.
pub fn hs024() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model(
        "hs024",
        &[0.0, 0.0],
        &[],
        &[1.0, 0.5],
        Hs24Obj,
        Class::Nonlinear,
    )?;
    family(&mut m, &x, "lin", Hs24Lin, Class::Linear, &[GE, GE, GE])?;
    Ok(problem(
        "hs024",
        LI,
        m,
        -1.0,
        Some(&[3.0, 3f64.sqrt()]),
        hs_source!("24"),
    ))
}

block!(
    /// `9 - 8 x1 - 6 x2 - 4 x3 + 2 x1^2 + 2 x2^2 + x3^2 + 2 x1 x2 + 2 x1 x3`.
    Hs35Obj(x, o) {
        o[0] = S::cst(9.0) - x[0] * 8.0 - x[1] * 6.0 - x[2] * 4.0
            + x[0] * x[0] * 2.0
            + x[1] * x[1] * 2.0
            + x[2] * x[2]
            + x[0] * x[1] * 2.0
            + x[0] * x[2] * 2.0;
    }
);
block!(
    /// `3 - x1 - x2 - 2 x3`.
    Hs35Lin(x, o) {
        o[0] = S::cst(3.0) - x[0] - x[1] - x[2] * 2.0;
    }
);

/// HS35 (Beale): `min 9 - 8 x1 - 6 x2 - 4 x3 + 2 x1^2 + 2 x2^2 + x3^2 + 2 x1 x2 + 2 x1 x3`
/// s.t. `3 - x1 - x2 - 2 x3 >= 0`, `xi >= 0`; start (0.5, 0.5, 0.5); `f* = 1/9` at
/// (4/3, 7/9, 4/9). A convex QP.
///
/// Source: Hock & Schittkowski (1981), problem 35.
pub fn hs035() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model(
        "hs035",
        &[0.0; 3],
        &[],
        &[0.5; 3],
        Hs35Obj,
        Class::Quadratic,
    )?;
    family(&mut m, &x, "lin", Hs35Lin, Class::Linear, &[GE])?;
    let xs = [4.0 / 3.0, 7.0 / 9.0, 4.0 / 9.0];
    Ok(problem(
        "hs035",
        LI,
        m,
        1.0 / 9.0,
        Some(&xs),
        hs_source!("35"),
    ))
}

block!(
    /// `-x1 x2 x3`.
    Hs36Obj(x, o) {
        o[0] = -(x[0] * x[1] * x[2]);
    }
);
block!(
    /// `72 - x1 - 2 x2 - 2 x3`.
    Hs36Lin(x, o) {
        o[0] = S::cst(72.0) - x[0] - x[1] * 2.0 - x[2] * 2.0;
    }
);

/// HS36: `min -x1 x2 x3` s.t. `72 - x1 - 2 x2 - 2 x3 >= 0`, `0 <= x1 <= 20`, `0 <= x2 <= 11`,
/// `0 <= x3 <= 42`; start (10, 10, 10); `f* = -3300` at (20, 11, 15).
///
/// Source: Hock & Schittkowski (1981), problem 36.
pub fn hs036() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model(
        "hs036",
        &[0.0; 3],
        &[20.0, 11.0, 42.0],
        &[10.0; 3],
        Hs36Obj,
        Class::Nonlinear,
    )?;
    family(&mut m, &x, "lin", Hs36Lin, Class::Linear, &[GE])?;
    Ok(problem(
        "hs036",
        LI,
        m,
        -3300.0,
        Some(&[20.0, 11.0, 15.0]),
        hs_source!("36"),
    ))
}

block!(
    /// `72 - x1 - 2 x2 - 2 x3`, `x1 + 2 x2 + 2 x3`.
    Hs37Lin(x, o) {
        o[0] = S::cst(72.0) - x[0] - x[1] * 2.0 - x[2] * 2.0;
        o[1] = x[0] + x[1] * 2.0 + x[2] * 2.0;
    }
);

/// HS37: `min -x1 x2 x3` s.t. `72 - x1 - 2 x2 - 2 x3 >= 0`, `x1 + 2 x2 + 2 x3 >= 0`,
/// `0 <= xi <= 42`; start (10, 10, 10); `f* = -3456` at (24, 12, 12).
///
/// Source: Hock & Schittkowski (1981), problem 37.
pub fn hs037() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model(
        "hs037",
        &[0.0; 3],
        &[42.0; 3],
        &[10.0; 3],
        Hs36Obj,
        Class::Nonlinear,
    )?;
    family(&mut m, &x, "lin", Hs37Lin, Class::Linear, &[GE, GE])?;
    Ok(problem(
        "hs037",
        LI,
        m,
        -3456.0,
        Some(&[24.0, 12.0, 12.0]),
        hs_source!("37"),
    ))
}

block!(
    /// `x1 - x2 - x3 - x1 x3 + x1 x4 + x2 x3 - x2 x4`.
    Hs44Obj(x, o) {
        o[0] = x[0] - x[1] - x[2] - x[0] * x[2] + x[0] * x[3] + x[1] * x[2] - x[1] * x[3];
    }
);
block!(
    /// The six rows of HS44.
    Hs44Lin(x, o) {
        o[0] = S::cst(8.0) - x[0] - x[1] * 2.0;
        o[1] = S::cst(12.0) - x[0] * 4.0 - x[1];
        o[2] = S::cst(12.0) - x[0] * 3.0 - x[1] * 4.0;
        o[3] = S::cst(8.0) - x[2] * 2.0 - x[3];
        o[4] = S::cst(8.0) - x[2] - x[3] * 2.0;
        o[5] = S::cst(5.0) - x[2] - x[3];
    }
);

/// HS44: `min x1 - x2 - x3 - x1 x3 + x1 x4 + x2 x3 - x2 x4` s.t. `8 - x1 - 2 x2 >= 0`,
/// `12 - 4 x1 - x2 >= 0`, `12 - 3 x1 - 4 x2 >= 0`, `8 - 2 x3 - x4 >= 0`, `8 - x3 - 2 x4 >= 0`,
/// `5 - x3 - x4 >= 0`, `xi >= 0`; start (0, 0, 0, 0); `f* = -15` at (0, 3, 0, 4). A QP with an
/// indefinite (bilinear) objective.
///
/// Source: Hock & Schittkowski (1981), problem 44.
pub fn hs044() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model(
        "hs044",
        &[0.0; 4],
        &[],
        &[0.0; 4],
        Hs44Obj,
        Class::Quadratic,
    )?;
    family(&mut m, &x, "lin", Hs44Lin, Class::Linear, &[GE; 6])?;
    Ok(problem(
        "hs044",
        LI,
        m,
        -15.0,
        Some(&[0.0, 3.0, 0.0, 4.0]),
        hs_source!("44"),
    ))
}

block!(
    /// `x1^2 + 0.5 x2^2 + x3^2 + 0.5 x4^2 - x1 x3 + x3 x4 - x1 - 3 x2 + x3 - x4`.
    Hs76Obj(x, o) {
        o[0] = x[0] * x[0] + x[1] * x[1] * 0.5 + x[2] * x[2] + x[3] * x[3] * 0.5
            - x[0] * x[2]
            + x[2] * x[3]
            - x[0]
            - x[1] * 3.0
            + x[2]
            - x[3];
    }
);
block!(
    /// `5 - x1 - 2 x2 - x3 - x4`, `4 - 3 x1 - x2 - 2 x3 + x4`, `x2 + 4 x3 - 1.5`.
    Hs76Lin(x, o) {
        o[0] = S::cst(5.0) - x[0] - x[1] * 2.0 - x[2] - x[3];
        o[1] = S::cst(4.0) - x[0] * 3.0 - x[1] - x[2] * 2.0 + x[3];
        o[2] = x[1] + x[2] * 4.0 - 1.5;
    }
);

/// HS76: `min x1^2 + 0.5 x2^2 + x3^2 + 0.5 x4^2 - x1 x3 + x3 x4 - x1 - 3 x2 + x3 - x4` s.t.
/// `5 - x1 - 2 x2 - x3 - x4 >= 0`, `4 - 3 x1 - x2 - 2 x3 + x4 >= 0`, `x2 + 4 x3 - 1.5 >= 0`,
/// `xi >= 0`; start (0.5, 0.5, 0.5, 0.5); `f* = -4.681818181` at (3/11, 23/11, 0, 6/11)
/// (printed as (0.2727273, 2.090909, -0.26e-10, 0.5454545)). A convex QP.
///
/// Source: Hock & Schittkowski (1981), problem 76; digits from Schittkowski (2009).
pub fn hs076() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model(
        "hs076",
        &[0.0; 4],
        &[],
        &[0.5; 4],
        Hs76Obj,
        Class::Quadratic,
    )?;
    family(&mut m, &x, "lin", Hs76Lin, Class::Linear, &[GE, GE, GE])?;
    let xs = [3.0 / 11.0, 23.0 / 11.0, 0.0, 6.0 / 11.0];
    Ok(problem(
        "hs076",
        LI,
        m,
        -4.681818181,
        Some(&xs),
        hs_source!("76"),
    ))
}
