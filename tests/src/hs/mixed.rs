//! Problems with equality and inequality constraints together (and possibly bounds).

use super::{family, model, problem, HsProblem, Kind, EQ, GE};
use crate::hs_source;
use nlp_core::{Class, ModelError};

const MX: Kind = Kind::Mixed;

block!(
    /// `(x1 - 2)^2 + (x2 - 1)^2`.
    Hs14Obj(x, o) {
        o[0] = (x[0] - 2.0).powi(2) + (x[1] - 1.0).powi(2);
    }
);
block!(
    /// `x1 - 2 x2 + 1`.
    Hs14Lin(x, o) {
        o[0] = x[0] - x[1] * 2.0 + 1.0;
    }
);
block!(
    /// `-x1^2 / 4 - x2^2 + 1`.
    Hs14Con(x, o) {
        o[0] = S::cst(1.0) - x[0] * x[0] / 4.0 - x[1] * x[1];
    }
);

/// HS14: `min (x1 - 2)^2 + (x2 - 1)^2` s.t. `x1 - 2 x2 + 1 = 0`, `-x1^2/4 - x2^2 + 1 >= 0`;
/// start (2, 2); `f* = 9 - 23 sqrt(7) / 8` at `((sqrt(7) - 1) / 2, (sqrt(7) + 1) / 4)`.
///
/// Source: Hock & Schittkowski (1981), problem 14.
pub fn hs014() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model("hs014", &[], &[], &[2.0, 2.0], Hs14Obj, Class::Quadratic)?;
    family(&mut m, &x, "lin", Hs14Lin, Class::Linear, &[EQ])?;
    family(&mut m, &x, "ellipse", Hs14Con, Class::Quadratic, &[GE])?;
    let r7 = 7f64.sqrt();
    let xs = [(r7 - 1.0) / 2.0, (r7 + 1.0) / 4.0];
    Ok(problem(
        "hs014",
        MX,
        m,
        9.0 - 23.0 * r7 / 8.0,
        Some(&xs),
        hs_source!("14"),
    ))
}

block!(
    /// `(x1 + 3 x2 + x3)^2 + 4 (x1 - x2)^2`.
    Hs32Obj(x, o) {
        o[0] = (x[0] + x[1] * 3.0 + x[2]).powi(2) + (x[0] - x[1]).powi(2) * 4.0;
    }
);
block!(
    /// `1 - x1 - x2 - x3`.
    Hs32Lin(x, o) {
        o[0] = S::cst(1.0) - x[0] - x[1] - x[2];
    }
);
block!(
    /// `6 x2 + 4 x3 - x1^3 - 3`.
    Hs32Con(x, o) {
        o[0] = x[1] * 6.0 + x[2] * 4.0 - x[0].powi(3) - 3.0;
    }
);

/// HS32: `min (x1 + 3 x2 + x3)^2 + 4 (x1 - x2)^2` s.t. `6 x2 + 4 x3 - x1^3 - 3 >= 0`,
/// `1 - x1 - x2 - x3 = 0`, `xi >= 0`; start (0.1, 0.7, 0.2); `f* = 1` at (0, 0, 1).
///
/// Source: Hock & Schittkowski (1981), problem 32.
pub fn hs032() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model(
        "hs032",
        &[0.0; 3],
        &[],
        &[0.1, 0.7, 0.2],
        Hs32Obj,
        Class::Quadratic,
    )?;
    family(&mut m, &x, "lin", Hs32Lin, Class::Linear, &[EQ])?;
    family(&mut m, &x, "c", Hs32Con, Class::Nonlinear, &[GE])?;
    Ok(problem(
        "hs032",
        MX,
        m,
        1.0,
        Some(&[0.0, 0.0, 1.0]),
        hs_source!("32"),
    ))
}

block!(
    /// `x1 x4 (x1 + x2 + x3) + x3`.
    Hs71Obj(x, o) {
        o[0] = x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2];
    }
);
block!(
    /// `x1 x2 x3 x4`.
    Hs71Product(x, o) {
        o[0] = x[0] * x[1] * x[2] * x[3];
    }
);
block!(
    /// `x1^2 + x2^2 + x3^2 + x4^2`.
    Hs71Sphere(x, o) {
        o[0] = x.iter().map(|&v| v * v).sum();
    }
);

/// HS71: `min x1 x4 (x1 + x2 + x3) + x3` s.t. `x1 x2 x3 x4 >= 25`,
/// `x1^2 + x2^2 + x3^2 + x4^2 = 40`, `1 <= xi <= 5`; start (1, 5, 5, 1);
/// `f* = 17.0140173` at (1, 4.742999637, 3.821149984, 1.379408291).
///
/// Source: Hock & Schittkowski (1981), problem 71; digits from Schittkowski (2009).
pub fn hs071() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model(
        "hs071",
        &[1.0; 4],
        &[5.0; 4],
        &[1.0, 5.0, 5.0, 1.0],
        Hs71Obj,
        Class::Nonlinear,
    )?;
    family(
        &mut m,
        &x,
        "product",
        Hs71Product,
        Class::Nonlinear,
        &[(25.0, f64::INFINITY)],
    )?;
    family(
        &mut m,
        &x,
        "sphere",
        Hs71Sphere,
        Class::Quadratic,
        &[(40.0, 40.0)],
    )?;
    let xs = [1.0, 4.742999637, 3.821149984, 1.379408291];
    Ok(problem(
        "hs071",
        MX,
        m,
        17.0140173,
        Some(&xs),
        hs_source!("71"),
    ))
}

block!(
    /// `24.55 x1 + 26.75 x2 + 39 x3 + 40.5 x4`.
    Hs73Obj(x, o) {
        o[0] = x[0] * 24.55 + x[1] * 26.75 + x[2] * 39.0 + x[3] * 40.5;
    }
);
block!(
    /// `2.3 x1 + 5.6 x2 + 11.1 x3 + 1.3 x4 - 5`.
    Hs73Lin(x, o) {
        o[0] = x[0] * 2.3 + x[1] * 5.6 + x[2] * 11.1 + x[3] * 1.3 - 5.0;
    }
);
block!(
    /// `12 x1 + 11.9 x2 + 41.8 x3 + 52.1 x4 - 21 -
    /// 1.645 sqrt(0.28 x1^2 + 0.19 x2^2 + 20.5 x3^2 + 0.62 x4^2)`.
    Hs73Con(x, o) {
        let q = x[0] * x[0] * 0.28 + x[1] * x[1] * 0.19 + x[2] * x[2] * 20.5 + x[3] * x[3] * 0.62;
        o[0] = x[0] * 12.0 + x[1] * 11.9 + x[2] * 41.8 + x[3] * 52.1 - 21.0 - q.sqrt() * 1.645;
    }
);
block!(
    /// `x1 + x2 + x3 + x4 - 1`.
    Hs73Sum(x, o) {
        o[0] = x[0] + x[1] + x[2] + x[3] - 1.0;
    }
);

/// HS73 (cattle feed): `min 24.55 x1 + 26.75 x2 + 39 x3 + 40.5 x4` s.t.
/// `2.3 x1 + 5.6 x2 + 11.1 x3 + 1.3 x4 - 5 >= 0`,
/// `12 x1 + 11.9 x2 + 41.8 x3 + 52.1 x4 - 21 - 1.645 sqrt(0.28 x1^2 + 0.19 x2^2 + 20.5 x3^2 +
/// 0.62 x4^2) >= 0`, `x1 + x2 + x3 + x4 - 1 = 0`, `xi >= 0`; start (1, 1, 1, 1);
/// `f* = 29.894378` at (0.6355216, 0, 0.3127019, 0.05177655).
///
/// Source: Hock & Schittkowski (1981), problem 73; digits from Schittkowski (2009).
pub fn hs073() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model("hs073", &[0.0; 4], &[], &[1.0; 4], Hs73Obj, Class::Linear)?;
    family(&mut m, &x, "lin", Hs73Lin, Class::Linear, &[GE])?;
    family(&mut m, &x, "chance", Hs73Con, Class::Nonlinear, &[GE])?;
    family(&mut m, &x, "sum", Hs73Sum, Class::Linear, &[EQ])?;
    let xs = [0.6355216, 0.0, 0.3127019, 0.05177655];
    Ok(problem(
        "hs073",
        MX,
        m,
        29.894378,
        Some(&xs),
        hs_source!("73"),
    ))
}

block!(
    /// `3 x1 + 1e-6 x1^3 + 2 x2 + (2e-6 / 3) x2^3`.
    Hs74Obj(x, o) {
        o[0] = x[0] * 3.0 + x[0].powi(3) * 1e-6 + x[1] * 2.0 + x[1].powi(3) * (2e-6 / 3.0);
    }
);
block!(
    /// `x4 - x3 + 0.55`, `x3 - x4 + 0.55`.
    Hs74Lin(x, o) {
        o[0] = x[3] - x[2] + 0.55;
        o[1] = x[2] - x[3] + 0.55;
    }
);
block!(
    /// `1000 sin(-x3 - 0.25) + 1000 sin(-x4 - 0.25) + 894.8 - x1`,
    /// `1000 sin(x3 - 0.25) + 1000 sin(x3 - x4 - 0.25) + 894.8 - x2`,
    /// `1000 sin(x4 - 0.25) + 1000 sin(x4 - x3 - 0.25) + 1294.8`.
    Hs74Con(x, o) {
        let s = |v: S| v.sin() * 1000.0;
        o[0] = s(-x[2] - 0.25) + s(-x[3] - 0.25) + 894.8 - x[0];
        o[1] = s(x[2] - 0.25) + s(x[2] - x[3] - 0.25) + 894.8 - x[1];
        o[2] = s(x[3] - 0.25) + s(x[3] - x[2] - 0.25) + 1294.8;
    }
);

/// HS74: `min 3 x1 + 1e-6 x1^3 + 2 x2 + (2e-6 / 3) x2^3` s.t. `x4 - x3 + 0.55 >= 0`,
/// `x3 - x4 + 0.55 >= 0`, three equalities of sines (above), `0 <= x1, x2 <= 1200`,
/// `-0.55 <= x3, x4 <= 0.55`; start (0, 0, 0, 0); `f* = 5126.4981` at
/// (679.9453, 1026.067, 0.1188764, -0.3962336). NLopt's SLSQP on it hung in the model's
/// multiplier estimate before issue 25 (item 12).
///
/// Source: Hock & Schittkowski (1981), problem 74; digits from Schittkowski (2009).
pub fn hs074() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model(
        "hs074",
        &[0.0, 0.0, -0.55, -0.55],
        &[1200.0, 1200.0, 0.55, 0.55],
        &[0.0; 4],
        Hs74Obj,
        Class::Nonlinear,
    )?;
    family(&mut m, &x, "lin", Hs74Lin, Class::Linear, &[GE, GE])?;
    family(
        &mut m,
        &x,
        "sines",
        Hs74Con,
        Class::Nonlinear,
        &[EQ, EQ, EQ],
    )?;
    let xs = [679.9453, 1026.067, 0.1188764, -0.3962336];
    let mut p = problem("hs074", MX, m, 5126.4981, Some(&xs), hs_source!("74"));
    // The sines are scaled by 1000: the printed 7 digits of x3 and x4 leave the equalities
    // violated by 2.5e-4.
    p.published_x_violation = 1e-3;
    Ok(p)
}
