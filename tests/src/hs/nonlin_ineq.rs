//! Problems with inequality constraints, at least one of them nonlinear (and possibly bounds).

use super::{family, model, problem, HsProblem, Kind, GE, INF};
use crate::hs_source;
use nlp_core::{Class, ModelError};

const NI: Kind = Kind::NonlinearInequalities;

block!(
    /// `x1 - x2`.
    Hs10Obj(x, o) {
        o[0] = x[0] - x[1];
    }
);
block!(
    /// `-3 x1^2 + 2 x1 x2 - x2^2 + 1`.
    Hs10Con(x, o) {
        o[0] = x[0] * x[0] * (-3.0) + x[0] * x[1] * 2.0 - x[1] * x[1] + 1.0;
    }
);

/// HS10: `min x1 - x2` s.t. `-3 x1^2 + 2 x1 x2 - x2^2 + 1 >= 0`; start (-10, 10); `f* = -1` at
/// (0, 1).
///
/// Source: Hock & Schittkowski (1981), problem 10.
pub fn hs010() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model("hs010", &[], &[], &[-10.0, 10.0], Hs10Obj, Class::Linear)?;
    family(&mut m, &x, "c", Hs10Con, Class::Quadratic, &[GE])?;
    Ok(problem(
        "hs010",
        NI,
        m,
        -1.0,
        Some(&[0.0, 1.0]),
        hs_source!("10"),
    ))
}

block!(
    /// `(x1 - 5)^2 + x2^2 - 25`.
    Hs11Obj(x, o) {
        o[0] = (x[0] - 5.0).powi(2) + x[1] * x[1] - 25.0;
    }
);
block!(
    /// `-x1^2 + x2`.
    Hs11Con(x, o) {
        o[0] = x[1] - x[0] * x[0];
    }
);

/// HS11: `min (x1 - 5)^2 + x2^2 - 25` s.t. `-x1^2 + x2 >= 0`; start (4.9, 0.1);
/// `f* = -8.498464223` at (1.234772825, 1.524663929).
///
/// Source: Hock & Schittkowski (1981), problem 11; digits from Schittkowski (2009).
pub fn hs011() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model("hs011", &[], &[], &[4.9, 0.1], Hs11Obj, Class::Quadratic)?;
    family(&mut m, &x, "c", Hs11Con, Class::Quadratic, &[GE])?;
    let xs = [1.234772825, 1.524663929];
    Ok(problem(
        "hs011",
        NI,
        m,
        -8.498464223,
        Some(&xs),
        hs_source!("11"),
    ))
}

block!(
    /// `0.5 x1^2 + x2^2 - x1 x2 - 7 x1 - 7 x2`.
    Hs12Obj(x, o) {
        o[0] = x[0] * x[0] * 0.5 + x[1] * x[1] - x[0] * x[1] - x[0] * 7.0 - x[1] * 7.0;
    }
);
block!(
    /// `25 - 4 x1^2 - x2^2`.
    Hs12Con(x, o) {
        o[0] = S::cst(25.0) - x[0] * x[0] * 4.0 - x[1] * x[1];
    }
);

/// HS12: `min 0.5 x1^2 + x2^2 - x1 x2 - 7 x1 - 7 x2` s.t. `25 - 4 x1^2 - x2^2 >= 0`; start
/// (0, 0); `f* = -30` at (2, 3).
///
/// Source: Hock & Schittkowski (1981), problem 12.
pub fn hs012() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model("hs012", &[], &[], &[0.0, 0.0], Hs12Obj, Class::Quadratic)?;
    family(&mut m, &x, "c", Hs12Con, Class::Quadratic, &[GE])?;
    Ok(problem(
        "hs012",
        NI,
        m,
        -30.0,
        Some(&[2.0, 3.0]),
        hs_source!("12"),
    ))
}

block!(
    /// `100 (x2 - x1^2)^2 + (1 - x1)^2`.
    Hs15Obj(x, o) {
        o[0] = (x[1] - x[0] * x[0]).powi(2) * 100.0 + (x[0] - 1.0).powi(2);
    }
);
block!(
    /// `x1 x2 - 1`, `x1 + x2^2`.
    Hs15Con(x, o) {
        o[0] = x[0] * x[1] - 1.0;
        o[1] = x[0] + x[1] * x[1];
    }
);

/// HS15: `min 100 (x2 - x1^2)^2 + (1 - x1)^2` s.t. `x1 x2 - 1 >= 0`, `x1 + x2^2 >= 0`,
/// `x1 <= 0.5`; start (-2, 1); `f* = 306.5` at (0.5, 2).
///
/// Source: Hock & Schittkowski (1981), problem 15.
pub fn hs015() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model(
        "hs015",
        &[],
        &[0.5, INF],
        &[-2.0, 1.0],
        Hs15Obj,
        Class::Nonlinear,
    )?;
    family(&mut m, &x, "c", Hs15Con, Class::Quadratic, &[GE, GE])?;
    Ok(problem(
        "hs015",
        NI,
        m,
        306.5,
        Some(&[0.5, 2.0]),
        hs_source!("15"),
    ))
}

block!(
    /// `0.01 x1^2 + x2^2`.
    Hs18Obj(x, o) {
        o[0] = x[0] * x[0] * 0.01 + x[1] * x[1];
    }
);
block!(
    /// `x1 x2 - 25`, `x1^2 + x2^2 - 25`.
    Hs18Con(x, o) {
        o[0] = x[0] * x[1] - 25.0;
        o[1] = x[0] * x[0] + x[1] * x[1] - 25.0;
    }
);

/// HS18: `min 0.01 x1^2 + x2^2` s.t. `x1 x2 - 25 >= 0`, `x1^2 + x2^2 - 25 >= 0`,
/// `2 <= x1 <= 50`, `0 <= x2 <= 50`; start (2, 2); `f* = 5` at `(sqrt(250), sqrt(2.5))`.
///
/// Source: Hock & Schittkowski (1981), problem 18.
pub fn hs018() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model(
        "hs018",
        &[2.0, 0.0],
        &[50.0, 50.0],
        &[2.0, 2.0],
        Hs18Obj,
        Class::Quadratic,
    )?;
    family(&mut m, &x, "c", Hs18Con, Class::Quadratic, &[GE, GE])?;
    let xs = [250f64.sqrt(), 2.5f64.sqrt()];
    Ok(problem("hs018", NI, m, 5.0, Some(&xs), hs_source!("18")))
}

block!(
    /// `(x1 - 2)^2 + (x2 - 1)^2`.
    Hs22Obj(x, o) {
        o[0] = (x[0] - 2.0).powi(2) + (x[1] - 1.0).powi(2);
    }
);
block!(
    /// `2 - x1 - x2`.
    Hs22Lin(x, o) {
        o[0] = S::cst(2.0) - x[0] - x[1];
    }
);
block!(
    /// `x2 - x1^2`.
    Hs22Con(x, o) {
        o[0] = x[1] - x[0] * x[0];
    }
);

/// HS22: `min (x1 - 2)^2 + (x2 - 1)^2` s.t. `-x1 - x2 + 2 >= 0`, `-x1^2 + x2 >= 0`; start
/// (2, 2); `f* = 1` at (1, 1).
///
/// Source: Hock & Schittkowski (1981), problem 22.
pub fn hs022() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model("hs022", &[], &[], &[2.0, 2.0], Hs22Obj, Class::Quadratic)?;
    family(&mut m, &x, "lin", Hs22Lin, Class::Linear, &[GE])?;
    family(&mut m, &x, "parabola", Hs22Con, Class::Quadratic, &[GE])?;
    Ok(problem(
        "hs022",
        NI,
        m,
        1.0,
        Some(&[1.0, 1.0]),
        hs_source!("22"),
    ))
}

block!(
    /// `x1^2 + x2^2`.
    Hs23Obj(x, o) {
        o[0] = x[0] * x[0] + x[1] * x[1];
    }
);
block!(
    /// `x1 + x2 - 1`.
    Hs23Lin(x, o) {
        o[0] = x[0] + x[1] - 1.0;
    }
);
block!(
    /// `x1^2 + x2^2 - 1`, `9 x1^2 + x2^2 - 9`, `x1^2 - x2`, `x2^2 - x1`.
    Hs23Con(x, o) {
        o[0] = x[0] * x[0] + x[1] * x[1] - 1.0;
        o[1] = x[0] * x[0] * 9.0 + x[1] * x[1] - 9.0;
        o[2] = x[0] * x[0] - x[1];
        o[3] = x[1] * x[1] - x[0];
    }
);

/// HS23: `min x1^2 + x2^2` s.t. `x1 + x2 - 1 >= 0`, `x1^2 + x2^2 - 1 >= 0`,
/// `9 x1^2 + x2^2 - 9 >= 0`, `x1^2 - x2 >= 0`, `x2^2 - x1 >= 0`, `-50 <= xi <= 50`; start
/// (3, 1); `f* = 2` at (1, 1).
///
/// Source: Hock & Schittkowski (1981), problem 23.
pub fn hs023() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model(
        "hs023",
        &[-50.0; 2],
        &[50.0; 2],
        &[3.0, 1.0],
        Hs23Obj,
        Class::Quadratic,
    )?;
    family(&mut m, &x, "lin", Hs23Lin, Class::Linear, &[GE])?;
    family(&mut m, &x, "c", Hs23Con, Class::Quadratic, &[GE; 4])?;
    Ok(problem(
        "hs023",
        NI,
        m,
        2.0,
        Some(&[1.0, 1.0]),
        hs_source!("23"),
    ))
}

block!(
    /// `-x1 x2 x3`.
    Hs29Obj(x, o) {
        o[0] = -(x[0] * x[1] * x[2]);
    }
);
block!(
    /// `48 - x1^2 - 2 x2^2 - 4 x3^2`.
    Hs29Con(x, o) {
        o[0] = S::cst(48.0) - x[0] * x[0] - x[1] * x[1] * 2.0 - x[2] * x[2] * 4.0;
    }
);

/// HS29: `min -x1 x2 x3` s.t. `-x1^2 - 2 x2^2 - 4 x3^2 + 48 >= 0`; start (1, 1, 1);
/// `f* = -16 sqrt(2)` at `(4, 2 sqrt(2), 2)` (and at the sign changes of two coordinates).
///
/// Source: Hock & Schittkowski (1981), problem 29.
pub fn hs029() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model("hs029", &[], &[], &[1.0; 3], Hs29Obj, Class::Nonlinear)?;
    family(&mut m, &x, "c", Hs29Con, Class::Quadratic, &[GE])?;
    let xs = [4.0, 2.0 * 2f64.sqrt(), 2.0];
    Ok(problem(
        "hs029",
        NI,
        m,
        -16.0 * 2f64.sqrt(),
        Some(&xs),
        hs_source!("29"),
    ))
}

block!(
    /// `-x1`.
    Hs34Obj(x, o) {
        o[0] = -x[0];
    }
);
block!(
    /// `x2 - exp(x1)`, `x3 - exp(x2)`.
    Hs34Con(x, o) {
        o[0] = x[1] - x[0].exp();
        o[1] = x[2] - x[1].exp();
    }
);

/// HS34: `min -x1` s.t. `x2 - exp(x1) >= 0`, `x3 - exp(x2) >= 0`, `0 <= x1 <= 100`,
/// `0 <= x2 <= 100`, `0 <= x3 <= 10`; start (0, 1.05, 2.9); `f* = -ln(ln 10)` at
/// `(ln(ln 10), ln 10, 10)`.
///
/// Source: Hock & Schittkowski (1981), problem 34.
pub fn hs034() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model(
        "hs034",
        &[0.0; 3],
        &[100.0, 100.0, 10.0],
        &[0.0, 1.05, 2.9],
        Hs34Obj,
        Class::Linear,
    )?;
    family(&mut m, &x, "c", Hs34Con, Class::Nonlinear, &[GE, GE])?;
    let l10 = 10f64.ln();
    Ok(problem(
        "hs034",
        NI,
        m,
        -l10.ln(),
        Some(&[l10.ln(), l10, 10.0]),
        hs_source!("34"),
    ))
}

block!(
    /// `x1^2 + x2^2 + 2 x3^2 + x4^2 - 5 x1 - 5 x2 - 21 x3 + 7 x4`.
    Hs43Obj(x, o) {
        o[0] = x[0] * x[0] + x[1] * x[1] + x[2] * x[2] * 2.0 + x[3] * x[3] - x[0] * 5.0
            - x[1] * 5.0
            - x[2] * 21.0
            + x[3] * 7.0;
    }
);
block!(
    /// The three rows of Rosen and Suzuki.
    Hs43Con(x, o) {
        let sq = |v: S| v * v;
        o[0] = S::cst(8.0) - sq(x[0]) - sq(x[1]) - sq(x[2]) - sq(x[3]) - x[0] + x[1] - x[2]
            + x[3];
        o[1] = S::cst(10.0) - sq(x[0]) - sq(x[1]) * 2.0 - sq(x[2]) - sq(x[3]) * 2.0 + x[0] + x[3];
        o[2] = S::cst(5.0) - sq(x[0]) * 2.0 - sq(x[1]) - sq(x[2]) - x[0] * 2.0 + x[1] + x[3];
    }
);

/// HS43 (Rosen–Suzuki): `min x1^2 + x2^2 + 2 x3^2 + x4^2 - 5 x1 - 5 x2 - 21 x3 + 7 x4` s.t.
/// `8 - x1^2 - x2^2 - x3^2 - x4^2 - x1 + x2 - x3 + x4 >= 0`,
/// `10 - x1^2 - 2 x2^2 - x3^2 - 2 x4^2 + x1 + x4 >= 0`,
/// `5 - 2 x1^2 - x2^2 - x3^2 - 2 x1 + x2 + x4 >= 0`; start (0, 0, 0, 0); `f* = -44` at
/// (0, 1, 2, -1).
///
/// Source: Hock & Schittkowski (1981), problem 43.
pub fn hs043() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model("hs043", &[], &[], &[0.0; 4], Hs43Obj, Class::Quadratic)?;
    family(&mut m, &x, "c", Hs43Con, Class::Quadratic, &[GE; 3])?;
    Ok(problem(
        "hs043",
        NI,
        m,
        -44.0,
        Some(&[0.0, 1.0, 2.0, -1.0]),
        hs_source!("43"),
    ))
}

block!(
    /// `(x1 - x2)^2 + (x1 + x2 - 10)^2 / 9 + (x3 - 5)^2`.
    Hs65Obj(x, o) {
        o[0] = (x[0] - x[1]).powi(2) + (x[0] + x[1] - 10.0).powi(2) / 9.0 + (x[2] - 5.0).powi(2);
    }
);
block!(
    /// `48 - x1^2 - x2^2 - x3^2`.
    Hs65Con(x, o) {
        o[0] = S::cst(48.0) - x[0] * x[0] - x[1] * x[1] - x[2] * x[2];
    }
);

/// HS65: `min (x1 - x2)^2 + (x1 + x2 - 10)^2 / 9 + (x3 - 5)^2` s.t.
/// `48 - x1^2 - x2^2 - x3^2 >= 0`, `-4.5 <= x1, x2 <= 4.5`, `-5 <= x3 <= 5`; start (-5, 5, 0);
/// `f* = 0.9535288567` at (3.650462, 3.650462, 4.620418).
///
/// Source: Hock & Schittkowski (1981), problem 65; digits from Schittkowski (2009).
pub fn hs065() -> Result<HsProblem, ModelError> {
    let (mut m, x) = model(
        "hs065",
        &[-4.5, -4.5, -5.0],
        &[4.5, 4.5, 5.0],
        &[-5.0, 5.0, 0.0],
        Hs65Obj,
        Class::Quadratic,
    )?;
    family(&mut m, &x, "ball", Hs65Con, Class::Quadratic, &[GE])?;
    let xs = [3.650462, 3.650462, 4.620418];
    let mut p = problem("hs065", NI, m, 0.9535288567, Some(&xs), hs_source!("65"));
    p.published_x_violation = 1e-5;
    Ok(p)
}

block!(
    /// `(x1 - 10)^2 + 5 (x2 - 12)^2 + x3^4 + 3 (x4 - 11)^2 + 10 x5^6 + 7 x6^2 + x7^4 -
    /// 4 x6 x7 - 10 x6 - 8 x7`.
    Hs100Obj(x, o) {
        o[0] = (x[0] - 10.0).powi(2)
            + (x[1] - 12.0).powi(2) * 5.0
            + x[2].powi(4)
            + (x[3] - 11.0).powi(2) * 3.0
            + x[4].powi(6) * 10.0
            + x[5] * x[5] * 7.0
            + x[6].powi(4)
            - x[5] * x[6] * 4.0
            - x[5] * 10.0
            - x[6] * 8.0;
    }
);
block!(
    /// The four rows of HS100.
    Hs100Con(x, o) {
        let sq = |v: S| v * v;
        o[0] = S::cst(127.0) - sq(x[0]) * 2.0 - x[1].powi(4) * 3.0 - x[2] - sq(x[3]) * 4.0
            - x[4] * 5.0;
        o[1] = S::cst(282.0) - x[0] * 7.0 - x[1] * 3.0 - sq(x[2]) * 10.0 - x[3] + x[4];
        o[2] = S::cst(196.0) - x[0] * 23.0 - sq(x[1]) - sq(x[5]) * 6.0 + x[6] * 8.0;
        o[3] = sq(x[0]) * (-4.0) - sq(x[1]) + x[0] * x[1] * 3.0 - sq(x[2]) * 2.0 - x[5] * 5.0
            + x[6] * 11.0;
    }
);

/// HS100: `min (x1 - 10)^2 + 5 (x2 - 12)^2 + x3^4 + 3 (x4 - 11)^2 + 10 x5^6 + 7 x6^2 + x7^4 -
/// 4 x6 x7 - 10 x6 - 8 x7` s.t. `127 - 2 x1^2 - 3 x2^4 - x3 - 4 x4^2 - 5 x5 >= 0`,
/// `282 - 7 x1 - 3 x2 - 10 x3^2 - x4 + x5 >= 0`, `196 - 23 x1 - x2^2 - 6 x6^2 + 8 x7 >= 0`,
/// `-4 x1^2 - x2^2 + 3 x1 x2 - 2 x3^2 - 5 x6 + 11 x7 >= 0`; start (1, 2, 0, 4, 0, 1, 1);
/// `f* = 680.6300573` at (2.330499, 1.951372, -0.4775414, 4.365726, -0.6244870, 1.038131,
/// 1.594227).
///
/// Source: Hock & Schittkowski (1981), problem 100; digits from Schittkowski (2009).
pub fn hs100() -> Result<HsProblem, ModelError> {
    let start = [1.0, 2.0, 0.0, 4.0, 0.0, 1.0, 1.0];
    let (mut m, x) = model("hs100", &[], &[], &start, Hs100Obj, Class::Nonlinear)?;
    family(&mut m, &x, "c", Hs100Con, Class::Nonlinear, &[GE; 4])?;
    let xs = [
        2.330499, 1.951372, -0.4775414, 4.365726, -0.6244870, 1.038131, 1.594227,
    ];
    Ok(problem(
        "hs100",
        NI,
        m,
        680.6300573,
        Some(&xs),
        hs_source!("100"),
    ))
}

block!(
    /// `-0.5 (x1 x4 - x2 x3 + x3 x9 - x5 x9 + x5 x8 - x6 x7)`.
    Hs108Obj(x, o) {
        o[0] = (x[0] * x[3] - x[1] * x[2] + x[2] * x[8] - x[4] * x[8] + x[4] * x[7]
            - x[5] * x[6])
            * (-0.5);
    }
);
block!(
    /// The thirteen rows of HS108.
    Hs108Con(x, o) {
        let sq = |v: S| v * v;
        let one = S::cst(1.0);
        o[0] = one - sq(x[2]) - sq(x[3]);
        o[1] = one - sq(x[8]);
        o[2] = one - sq(x[4]) - sq(x[5]);
        o[3] = one - sq(x[0]) - sq(x[1] - x[8]);
        o[4] = one - sq(x[0] - x[4]) - sq(x[1] - x[5]);
        o[5] = one - sq(x[0] - x[6]) - sq(x[1] - x[7]);
        o[6] = one - sq(x[2] - x[4]) - sq(x[3] - x[5]);
        o[7] = one - sq(x[2] - x[6]) - sq(x[3] - x[7]);
        o[8] = one - sq(x[6]) - sq(x[7] - x[8]);
        o[9] = x[0] * x[3] - x[1] * x[2];
        o[10] = x[2] * x[8];
        o[11] = -(x[4] * x[8]);
        o[12] = x[4] * x[7] - x[5] * x[6];
    }
);

/// HS108: `min -0.5 (x1 x4 - x2 x3 + x3 x9 - x5 x9 + x5 x8 - x6 x7)` (the largest hexagon of
/// diameter 1) s.t. `1 - x3^2 - x4^2 >= 0`, `1 - x9^2 >= 0`, `1 - x5^2 - x6^2 >= 0`,
/// `1 - x1^2 - (x2 - x9)^2 >= 0`, `1 - (x1 - x5)^2 - (x2 - x6)^2 >= 0`,
/// `1 - (x1 - x7)^2 - (x2 - x8)^2 >= 0`, `1 - (x3 - x5)^2 - (x4 - x6)^2 >= 0`,
/// `1 - (x3 - x7)^2 - (x4 - x8)^2 >= 0`, `1 - x7^2 - (x8 - x9)^2 >= 0`,
/// `x1 x4 - x2 x3 >= 0`, `x3 x9 >= 0`, `-x5 x9 >= 0`, `x5 x8 - x6 x7 >= 0`, `x9 >= 0`;
/// start (1, ..., 1); `f* = -0.8660254038` (`-sqrt(3)/2`) at (0.8841292, 0.4672425,
/// 0.03742076, 0.9992996, 0.8841292, 0.4672424, 0.03742076, 0.9992996, 0).
///
/// Source: Hock & Schittkowski (1981), problem 108; digits from Schittkowski (2009).
pub fn hs108() -> Result<HsProblem, ModelError> {
    let lower = [-INF, -INF, -INF, -INF, -INF, -INF, -INF, -INF, 0.0];
    let (mut m, x) = model("hs108", &lower, &[], &[1.0; 9], Hs108Obj, Class::Quadratic)?;
    family(&mut m, &x, "c", Hs108Con, Class::Quadratic, &[GE; 13])?;
    let xs = [
        0.8841292, 0.4672425, 0.03742076, 0.9992996, 0.8841292, 0.4672424, 0.03742076, 0.9992996,
        0.0,
    ];
    Ok(problem(
        "hs108",
        NI,
        m,
        -0.8660254038,
        Some(&xs),
        hs_source!("108"),
    ))
}

block!(
    /// `x11 + x12 + x13`.
    Hs116Obj(x, o) {
        o[0] = x[10] + x[11] + x[12];
    }
);
block!(
    /// The linear rows of HS116: `x3 - x2`, `x2 - x1`, `1 - 0.002 x7 + 0.002 x8`, and
    /// `x11 + x12 + x13` (between 50 and 250).
    Hs116Lin(x, o) {
        o[0] = x[2] - x[1];
        o[1] = x[1] - x[0];
        o[2] = S::cst(1.0) - x[6] * 0.002 + x[7] * 0.002;
        o[3] = x[10] + x[11] + x[12];
    }
);
block!(
    /// The bilinear rows of HS116 (the book's g6 to g15).
    Hs116Con(x, o) {
        o[0] = x[12] - x[9] * 1.262626 + x[2] * x[9] * 1.231059;
        o[1] = x[4] - x[1] * 0.03475 - x[1] * x[4] * 0.975 + x[1] * x[1] * 0.00975;
        o[2] = x[5] - x[2] * 0.03475 - x[2] * x[5] * 0.975 + x[2] * x[2] * 0.00975;
        o[3] = x[4] * x[6] - x[0] * x[7] - x[3] * x[6] + x[3] * x[7];
        o[4] = S::cst(1.0)
            - (x[1] * x[8] + x[4] * x[7] - x[0] * x[7] - x[5] * x[8]) * 0.002
            - x[4]
            - x[5];
        o[5] = x[1] * x[8] - x[2] * x[9] - x[5] * x[8] - x[1] * 500.0
            + x[5] * 500.0
            + x[1] * x[9];
        o[6] = x[1] - 0.9 - (x[1] * x[9] - x[2] * x[9]) * 0.002;
        o[7] = x[3] - x[0] * 0.03475 - x[0] * x[3] * 0.975 + x[0] * x[0] * 0.00975;
        o[8] = x[10] - x[7] * 1.262626 + x[0] * x[7] * 1.231059;
        o[9] = x[11] - x[8] * 1.262626 + x[1] * x[8] * 1.231059;
    }
);

/// HS116 (a three-stage membrane separation): `min x11 + x12 + x13` s.t. the linear rows
/// `x3 - x2 >= 0`, `x2 - x1 >= 0`, `1 - 0.002 x7 + 0.002 x8 >= 0`, `50 <= x11 + x12 + x13 <= 250`
/// (the book's g4 and g5 as one row) and the bilinear rows
/// `x13 - 1.262626 x10 + 1.231059 x3 x10 >= 0`,
/// `x5 - 0.03475 x2 - 0.975 x2 x5 + 0.00975 x2^2 >= 0`,
/// `x6 - 0.03475 x3 - 0.975 x3 x6 + 0.00975 x3^2 >= 0`,
/// `x5 x7 - x1 x8 - x4 x7 + x4 x8 >= 0`,
/// `1 - 0.002 (x2 x9 + x5 x8 - x1 x8 - x6 x9) - x5 - x6 >= 0`,
/// `x2 x9 - x3 x10 - x6 x9 - 500 x2 + 500 x6 + x2 x10 >= 0`,
/// `x2 - 0.9 - 0.002 (x2 x10 - x3 x10) >= 0`,
/// `x4 - 0.03475 x1 - 0.975 x1 x4 + 0.00975 x1^2 >= 0`,
/// `x11 - 1.262626 x8 + 1.231059 x1 x8 >= 0`, `x12 - 1.262626 x9 + 1.231059 x2 x9 >= 0`;
/// bounds `0.1 <= x1, x2, x3 <= 1`, `0.0001 <= x4 <= 0.1`, `0.1 <= x5, x6 <= 0.9`,
/// `0.1 <= x7, x8 <= 1000`, `500 <= x9 <= 1000`, `0.1 <= x10 <= 500`, `1 <= x11 <= 150`,
/// `0.0001 <= x12, x13 <= 150`; start (0.5, 0.8, 0.9, 0.1, 0.14, 0.5, 489, 80, 650, 450, 150,
/// 150, 150) (infeasible); `f* = 97.5875096`.
///
/// The collection lists `f* = 97.5884089805` (the book prints 97.588409) at a point that
/// Schittkowski's own Fortran of the collection (PROB.FOR, TP116: `XEX`, 12 digits) flags as
/// not exact (`LEX = .FALSE.`). That point is feasible in this formulation (which agrees term by
/// term with TP116 and with CUTEst's HS116.SIF), but its active rows are slightly inside their
/// bounds: it is not a stationary point. Ipopt started there, or at the book's start, ends at
/// 97.5875096 (feasible, multipliers verified by the model's KKT check), and the gap is what
/// the multipliers there predict from the listed point's slacks to first order
/// (`f(listed) - f* = sum |lambda_i| slack_i`): the test
/// `hygiene::hs116_reference_is_the_local_optimum_just_below_the_listed_point` checks all of
/// it and prints the numbers. The reference here is therefore 97.5875096, the local optimum of the published
/// formulation, and no published point is kept (the transcription check then evaluates the
/// start). SLSQP and `sqp` reach another stationary point from the start, 97.5910344.
///
/// Source: Hock & Schittkowski (1981), problem 116 (as in CUTEst's HS116.SIF, which also
/// merges g4 and g5 into one ranged row); Schittkowski (2009), problem 116, for the listed
/// solution and its flag.
pub fn hs116() -> Result<HsProblem, ModelError> {
    let lower = [
        0.1, 0.1, 0.1, 0.0001, 0.1, 0.1, 0.1, 0.1, 500.0, 0.1, 1.0, 0.0001, 0.0001,
    ];
    let upper = [
        1.0, 1.0, 1.0, 0.1, 0.9, 0.9, 1000.0, 1000.0, 1000.0, 500.0, 150.0, 150.0, 150.0,
    ];
    let start = [
        0.5, 0.8, 0.9, 0.1, 0.14, 0.5, 489.0, 80.0, 650.0, 450.0, 150.0, 150.0, 150.0,
    ];
    let (mut m, x) = model("hs116", &lower, &upper, &start, Hs116Obj, Class::Linear)?;
    family(
        &mut m,
        &x,
        "lin",
        Hs116Lin,
        Class::Linear,
        &[GE, GE, GE, (50.0, 250.0)],
    )?;
    family(&mut m, &x, "c", Hs116Con, Class::Quadratic, &[GE; 10])?;
    Ok(problem(
        "hs116",
        NI,
        m,
        97.5875096,
        None,
        "Hock & Schittkowski (1981), problem 116; the listed solution of Schittkowski (2009), \
         problem 116, is flagged not exact there: optimum measured (see hs116)",
    ))
}
