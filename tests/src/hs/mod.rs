//! A catalogue of Hock–Schittkowski test problems written in the modelling language of
//! `nlp-core`, each with its published optimum and its source.
//!
//! Problem `k` of
//!
//! - [`HS1981`]: W. Hock and K. Schittkowski, *Test Examples for Nonlinear Programming Codes*,
//!   Lecture Notes in Economics and Mathematical Systems 187, Springer, 1981;
//! - [`S2009`]: K. Schittkowski, *An Updated Set of 306 Test Problems for Nonlinear Programming
//!   with Validated Optimal Solutions – User's Guide*, Research Report, University of Bayreuth,
//!   2009 (the digits of the optima),
//!
//! is the function `hsNNN` here. Variables are named `x` (the book's `x1` is `x[0]`), start at the
//! book's start point, and every constraint is written as in the book (`g(x) >= 0` or
//! `g(x) = 0`), linear rows in families of class [`nlp_core::Class::Linear`] and the others in
//! separate families, so that the QPs run on Clarabel as well.

use nlp_core::{Model, ModelError};

/// Declares a unit struct implementing [`nlp_core::Block`] whose `eval` is the given body, with
/// the inputs named `$x`, the outputs `$out` and the number type `S`.
macro_rules! block {
    ($(#[$m:meta])* $name:ident($x:ident, $out:ident) $body:block) => {
        $(#[$m])*
        struct $name;
        impl nlp_core::Block for $name {
            fn eval<S: nlp_core::Scalar>(&self, _: &[usize], $x: &[S], $out: &mut [S]) $body
        }
    };
}

pub mod bounds;
pub mod lin_eq;
pub mod lin_ineq;
pub mod mixed;
pub mod nonlin_eq;
pub mod nonlin_ineq;

/// The book: Hock and Schittkowski (1981).
pub const HS1981: &str = "W. Hock, K. Schittkowski, Test Examples for Nonlinear Programming \
     Codes, Lecture Notes in Economics and Mathematical Systems 187, Springer, 1981";

/// The updated collection: Schittkowski (2009).
pub const S2009: &str = "K. Schittkowski, An Updated Set of 306 Test Problems for Nonlinear \
     Programming with Validated Optimal Solutions - User's Guide, University of Bayreuth, 2009";

/// What kind of constraints a problem has (bounds on the variables may come with any kind).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kind {
    /// Only bounds on the variables.
    Bounds,
    /// Linear equalities only.
    LinearEqualities,
    /// Equalities, at least one nonlinear.
    NonlinearEqualities,
    /// Linear inequalities only.
    LinearInequalities,
    /// Inequalities, at least one nonlinear.
    NonlinearInequalities,
    /// Equalities and inequalities together.
    Mixed,
}

impl std::fmt::Display for Kind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Kind::Bounds => "bounds only",
            Kind::LinearEqualities => "linear equalities",
            Kind::NonlinearEqualities => "nonlinear equalities",
            Kind::LinearInequalities => "linear inequalities",
            Kind::NonlinearInequalities => "nonlinear inequalities",
            Kind::Mixed => "equalities and inequalities",
        })
    }
}

/// One Hock–Schittkowski problem: the model and what the literature says about its optimum.
pub struct HsProblem {
    /// `hs001` ... `hs100`.
    pub name: &'static str,
    /// The kind of constraints.
    pub kind: Kind,
    /// The model, at the book's start point.
    pub model: Model,
    /// The published optimal objective value.
    pub published_optimum_f: f64,
    /// The published optimal point, to the printed digits.
    pub published_x: Option<Vec<f64>>,
    /// The largest violation that the printed digits of `published_x` leave (1e-6 where the
    /// point is printed to enough digits; more where only 7 significant digits are printed and
    /// an active nonlinear constraint amplifies the rounding).
    pub published_x_violation: f64,
    /// Where the problem and its optimum come from.
    pub source: &'static str,
}

/// A function that builds one problem.
pub type Builder = fn() -> Result<HsProblem, ModelError>;

/// Every problem of the catalogue, by name.
pub const CATALOGUE: &[(&str, Builder)] = &[
    ("hs001", bounds::hs001),
    ("hs002", bounds::hs002),
    ("hs003", bounds::hs003),
    ("hs004", bounds::hs004),
    ("hs005", bounds::hs005),
    ("hs038", bounds::hs038),
    ("hs045", bounds::hs045),
    ("hs028", lin_eq::hs028),
    ("hs048", lin_eq::hs048),
    ("hs049", lin_eq::hs049),
    ("hs050", lin_eq::hs050),
    ("hs051", lin_eq::hs051),
    ("hs052", lin_eq::hs052),
    ("hs053", lin_eq::hs053),
    ("hs006", nonlin_eq::hs006),
    ("hs007", nonlin_eq::hs007),
    ("hs026", nonlin_eq::hs026),
    ("hs027", nonlin_eq::hs027),
    ("hs039", nonlin_eq::hs039),
    ("hs040", nonlin_eq::hs040),
    ("hs042", nonlin_eq::hs042),
    ("hs046", nonlin_eq::hs046),
    ("hs047", nonlin_eq::hs047),
    ("hs061", nonlin_eq::hs061),
    ("hs063", nonlin_eq::hs063),
    ("hs077", nonlin_eq::hs077),
    ("hs078", nonlin_eq::hs078),
    ("hs079", nonlin_eq::hs079),
    ("hs021", lin_ineq::hs021),
    ("hs024", lin_ineq::hs024),
    ("hs035", lin_ineq::hs035),
    ("hs036", lin_ineq::hs036),
    ("hs037", lin_ineq::hs037),
    ("hs044", lin_ineq::hs044),
    ("hs076", lin_ineq::hs076),
    ("hs010", nonlin_ineq::hs010),
    ("hs011", nonlin_ineq::hs011),
    ("hs012", nonlin_ineq::hs012),
    ("hs015", nonlin_ineq::hs015),
    ("hs018", nonlin_ineq::hs018),
    ("hs022", nonlin_ineq::hs022),
    ("hs023", nonlin_ineq::hs023),
    ("hs029", nonlin_ineq::hs029),
    ("hs034", nonlin_ineq::hs034),
    ("hs043", nonlin_ineq::hs043),
    ("hs065", nonlin_ineq::hs065),
    ("hs100", nonlin_ineq::hs100),
    ("hs108", nonlin_ineq::hs108),
    ("hs116", nonlin_ineq::hs116),
    ("hs014", mixed::hs014),
    ("hs032", mixed::hs032),
    ("hs071", mixed::hs071),
    ("hs073", mixed::hs073),
    ("hs074", mixed::hs074),
];

/// The builder of problem `name`, if the catalogue has it.
pub fn by_name(name: &str) -> Option<Builder> {
    CATALOGUE.iter().find(|(n, _)| *n == name).map(|(_, b)| *b)
}

/// The source line of a problem: the book's problem number and the report's digits.
#[macro_export]
#[doc(hidden)]
macro_rules! hs_source {
    ($k:literal) => {
        concat!(
            "Hock & Schittkowski (1981), problem ",
            $k,
            "; optimum digits: Schittkowski (2009), problem ",
            $k
        )
    };
}

/// Assembles an [`HsProblem`] with the default violation allowance for its published point.
pub(crate) fn problem(
    name: &'static str,
    kind: Kind,
    model: Model,
    f: f64,
    x: Option<&[f64]>,
    source: &'static str,
) -> HsProblem {
    HsProblem {
        name,
        kind,
        model,
        published_optimum_f: f,
        published_x: x.map(<[f64]>::to_vec),
        published_x_violation: 1e-6,
        source,
    }
}

/// `+inf`, for bounds.
pub(crate) const INF: f64 = f64::INFINITY;

/// `g(x) = 0`.
pub(crate) const EQ: (f64, f64) = (0.0, 0.0);
/// `g(x) >= 0`.
pub(crate) const GE: (f64, f64) = (0.0, f64::INFINITY);

/// A model with one variable group `x` (`lower`, `upper`, `start`; an empty bound slice means
/// unbounded) and the objective `f` of class `class`.
pub(crate) fn model<B: nlp_core::Block>(
    name: &str,
    lower: &[f64],
    upper: &[f64],
    start: &[f64],
    obj: B,
    class: nlp_core::Class,
) -> Result<(Model, nlp_core::Vars), ModelError> {
    let mut m = Model::new(name);
    let mut v = m.variables("x", start.len()).start(start);
    if !lower.is_empty() {
        v = v.lower(lower);
    }
    if !upper.is_empty() {
        v = v.upper(upper);
    }
    let x = v.add()?;
    m.objective("f", obj).reads(&[x.all()]).class(class).add()?;
    Ok((m, x))
}

/// Adds family `name`: one block reading every `x`, with one row per entry of `bounds`.
pub(crate) fn family<B: nlp_core::Block>(
    m: &mut Model,
    x: &nlp_core::Vars,
    name: &str,
    block: B,
    class: nlp_core::Class,
    bounds: &'static [(f64, f64)],
) -> Result<(), ModelError> {
    m.constraints(
        name,
        nlp_core::IndexSet::range("row", 0..bounds.len()),
        block,
    )
    .block_dims(0)
    .reads(&[x.all()])
    .bounds_with(move |i| bounds[i[0]])
    .class(class)
    .add()
}
