//! [`Class::Auto`]: the class of a term or family measured from exact second derivatives.

use crate::model::{Class, Model};
use crate::problem::{Compiled, Problem};
use crate::ModelError;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Points at which a class is measured: the start and this many pseudo-random points near it.
/// Two differing Hessians prove a class nonlinear, so two points beyond the start leave a
/// quadratic term only one coincidence to be mistaken for (a choice of this project).
const EXTRA_POINTS: usize = 2;

/// The relative distance at which two Hessian entries count as different: far above the
/// round-off of forward-mode second derivatives of a quadratic (exact up to a few ulps) and far
/// below any real curvature change between points 10 % apart (a choice of this project).
const SAME_HESSIAN: f64 = 1e-10;

/// Deterministic pseudo-random numbers in [-1, 1] (xorshift64).
struct Xorshift(u64);

impl Xorshift {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

impl Problem {
    /// The class of each objective term and each family as measured from exact second
    /// derivatives, whatever was declared: at the start and at [`EXTRA_POINTS`] points near it
    /// (each free variable moved by up to 10 % of `max(1, |x|)`, kept within its bounds), every
    /// block's weighted Hessian (pseudo-random weights in [0.5, 1.5] per row) is computed:
    /// zero everywhere is [`Class::Linear`], the same nonzero matrix everywhere is
    /// [`Class::Quadratic`], anything else (or a block that fails to evaluate) is
    /// [`Class::Nonlinear`]. Names are those of the terms, then of the families (the members of
    /// a group share their block, hence their class).
    ///
    /// A sample cannot see everything: a function that is linear around the start and curved
    /// elsewhere (`max`, `abs`, branches) is measured by what the points see.
    pub fn measured_classes(&self) -> Vec<(String, Class)> {
        let points = self.class_points();
        let mut out = Vec::new();
        for t in &self.terms {
            out.push((t.entry.name.clone(), measure(t, &points)));
        }
        for f in &self.families {
            let class = measure(f, &points);
            for m in &f.entry.members {
                out.push((m.name.clone(), class));
            }
        }
        out
    }

    /// Full points at which classes are measured: the start and [`EXTRA_POINTS`] near it.
    fn class_points(&self) -> Vec<Vec<f64>> {
        let mut rng = Xorshift(0x9e37_79b9_7f4a_7c15);
        let start = self.start().to_vec();
        let mut points = vec![self.full_point(&start)];
        for _ in 0..EXTRA_POINTS {
            let x: Vec<f64> = start
                .iter()
                .enumerate()
                .map(|(j, &v)| {
                    (v + 0.1 * rng.next() * v.abs().max(1.0))
                        .clamp(self.x_lower()[j], self.x_upper()[j])
                })
                .collect();
            points.push(self.full_point(&x));
        }
        points
    }
}

/// The measured class of one compiled entry at the given full points.
fn measure(c: &Compiled, points: &[Vec<f64>]) -> Class {
    measure_where(c, points).0
}

/// [`measure`], with the plan and the point at which the class found was first seen (`None`
/// for a linear entry).
fn measure_where(c: &Compiled, points: &[Vec<f64>]) -> (Class, Option<(usize, usize)>) {
    let mut rng = Xorshift(0x2545_f491_4f6c_dd1d);
    let w: Vec<f64> = (0..c.rows_per_block)
        .map(|_| 1.0 + 0.5 * rng.next())
        .collect();
    let (mut class, mut seen) = (Class::Linear, None);
    for (b, p) in c.plans.iter().enumerate() {
        let k = p.inputs.len();
        let mut first: Option<Vec<f64>> = None;
        for (at, full) in points.iter().enumerate() {
            let local: Vec<f64> = p.inputs.iter().map(|&v| full[v]).collect();
            let mut h = vec![0.0; k * k];
            let ok = catch_unwind(AssertUnwindSafe(|| {
                c.entry.block.hessian(&p.index, None, &local, &w, &mut h)
            }))
            .is_ok();
            if !ok || h.iter().any(|v| !v.is_finite()) {
                return (Class::Nonlinear, Some((b, at)));
            }
            if class == Class::Linear && h.iter().any(|&v| v != 0.0) {
                (class, seen) = (Class::Quadratic, Some((b, at)));
            }
            match &first {
                None => first = Some(h),
                Some(h0) => {
                    let same = h0
                        .iter()
                        .zip(&h)
                        .all(|(a, b)| (a - b).abs() <= SAME_HESSIAN * a.abs().max(b.abs()));
                    if !same {
                        return (Class::Nonlinear, Some((b, at)));
                    }
                }
            }
        }
    }
    (class, seen)
}

impl Problem {
    /// Refuses a term or family declared [`Class::Linear`] or [`Class::Quadratic`] whose
    /// measured class ([`Problem::measured_classes`]) is higher: a backend would drop the
    /// curvature of a "linear" family (no Hessian) or take a "quadratic" one for a constant
    /// matrix (Clarabel). Declared [`Class::Nonlinear`] is never refused (it only costs
    /// work). Called by [`Model::compile`].
    pub(crate) fn check_declared_classes(&self) -> Result<(), ModelError> {
        let declared_low = |c: &Compiled| c.entry.class < Class::Nonlinear;
        let entries = self
            .terms
            .iter()
            .map(|t| ("objective term", t))
            .chain(self.families.iter().map(|f| ("constraint family", f)));
        let mut points: Option<Vec<Vec<f64>>> = None;
        for (kind, c) in entries.filter(|(_, c)| declared_low(c)) {
            let points = points.get_or_insert_with(|| self.class_points());
            let (measured, seen) = measure_where(c, points);
            if measured > c.entry.class {
                let (b, at) = seen.unwrap_or((0, 0));
                return Err(ModelError::WrongClass {
                    kind,
                    name: c
                        .entry
                        .members
                        .first()
                        .map_or(c.entry.name.clone(), |m| m.name.clone()),
                    declared: c.entry.class,
                    measured,
                    block: c.block_label(b),
                    at: if at == 0 {
                        "the start"
                    } else {
                        "a point near the start"
                    },
                });
            }
        }
        Ok(())
    }
}

impl Model {
    /// Replaces every [`Class::Auto`] of the model by its measured class
    /// ([`Problem::measured_classes`]), from a probe compilation in which they count as
    /// nonlinear.
    pub(crate) fn resolve_auto_classes(&mut self) -> Result<(), ModelError> {
        let is_auto = |c: Class| c == Class::Auto;
        if !self
            .terms
            .iter()
            .chain(&self.families)
            .any(|e| is_auto(e.class))
        {
            return Ok(());
        }
        let mut probe = Model {
            name: self.name.clone(),
            groups: self.groups.clone(),
            n_full: self.n_full,
            terms: self.terms.clone(),
            families: self.families.clone(),
            prefix: String::new(),
        };
        for e in probe.terms.iter_mut().chain(probe.families.iter_mut()) {
            if is_auto(e.class) {
                e.class = Class::Nonlinear;
            }
        }
        let p = probe.compile_declared()?;
        let points = p.class_points();
        for (e, c) in self
            .terms
            .iter_mut()
            .chain(self.families.iter_mut())
            .zip(p.terms.iter().chain(p.families.iter()))
        {
            if is_auto(e.class) {
                e.class = measure(c, &points);
            }
        }
        Ok(())
    }
}
