//! A modelling language for nonlinear programs, in the spirit of AMPL.
//!
//! A [`Model`] holds named groups of variables (with bounds, start values and fixed entries), an
//! objective that is a sum of named terms, and named constraint families declared over index
//! sets. Each term and family is a [`Block`]: a function written once, generic over the number
//! type, that `autodiff` differentiates exactly with dual numbers. [`Model::compile`] gives a
//! [`Problem`] that any solver backend can consume: bounds, start point, f, grad f, g, the sparse
//! Jacobian and the lower triangle of the Hessian of the Lagrangian, whose structure comes from
//! which variables each block reads (never probed at a point).
//!
//! HS071 (Hock and Schittkowski, problem 71):
//!
//! ```
//! use nlp_core::{Block, Class, IndexSet, Model, Scalar};
//!
//! /// x0 x3 (x0 + x1 + x2) + x2
//! struct Obj;
//! impl Block for Obj {
//!     fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
//!         out[0] = x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2];
//!     }
//! }
//! /// Row 0: x0 x1 x2 x3 >= 25; row 1: sum of squares == 40.
//! struct Cons;
//! impl Block for Cons {
//!     fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
//!         out[0] = x[0] * x[1] * x[2] * x[3];
//!         out[1] = x.iter().map(|&v| v * v).sum();
//!     }
//! }
//!
//! let mut m = Model::new("hs071");
//! let x = m.variables("x", 4).bounds(1.0, 5.0).start(&[1.0, 5.0, 5.0, 1.0]).add()?;
//! m.objective("f", Obj).reads(&[x.all()]).add()?;
//! m.constraints("c", IndexSet::named("row", &["product", "sphere"]), Cons)
//!     .block_dims(0) // one block computes both rows
//!     .reads(&[x.all()])
//!     .bounds_with(|i| if i[0] == 0 { (25.0, f64::INFINITY) } else { (40.0, 40.0) })
//!     .add()?;
//! let p = m.compile()?;
//! assert_eq!((p.n(), p.m()), (4, 2));
//! assert_eq!(p.jacobian_structure().0.len(), 8);
//! assert_eq!(p.hessian_structure().0.len(), 10);
//! let best = [1.0, 4.74299963, 3.82114998, 1.37940829];
//! let r = p.report(&best, None)?;
//! assert!((r.objective - 17.0140173).abs() < 1e-6);
//! assert!(r.max_violation < 1e-6);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Parameters are the fields of a block: [`Problem::block_mut`] changes them in place, and the
//! next solve uses them without rebuilding anything.

mod block;
mod classify;
mod compile;
mod error;
mod eval;
mod index;
mod model;
mod multipliers;
mod problem;
mod report;
mod second_order;
mod stats;
mod vars;

pub use autodiff::{CheckOptions, Difference, KinkEntry, Scalar, WorstEntry};
pub use block::Block;
pub use error::{EvalError, ModelError};
pub use index::{Dim, IndexRange, IndexSet};
pub use model::{Class, FamilyBuilder, GroupBuilder, Model, TermBuilder, VarsBuilder};
pub use multipliers::{EstimateError, CANDIDATE_SLACK, REGULARISATION};
pub use problem::{FamilyInfo, Problem};
pub use report::{
    FamilyCheck, FamilyStats, FamilyViolation, KktReport, Multipliers, PointReport, Statistics,
    TermValue,
};
pub use second_order::{SecondOrder, ACTIVE_SLACK};
pub use stats::{EvalCount, EvalStats};
pub use vars::{Sel, Vars};
