//! Evaluation of a compiled problem: f, grad f, g, the Jacobian and the Hessian of the
//! Lagrangian, each user block guarded against panics and non-finite results.

use crate::model::Class;
use crate::problem::{Compiled, Problem};
use crate::stats::Counter;
use crate::EvalError;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::Instant;

/// Runs a user block, turning a panic into an error.
fn guarded<T>(
    family: &str,
    label: impl Fn() -> String,
    f: impl FnOnce() -> T,
) -> Result<T, EvalError> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|p| EvalError::Panicked {
        family: family.to_string(),
        label: label(),
        message: p
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "(non-string panic payload)".to_string()),
    })
}

fn non_finite(c: &Compiled, b: usize, what: &'static str, local: &[f64]) -> EvalError {
    EvalError::NonFinite {
        family: c.entry.name.clone(),
        label: c.block_label(b),
        what,
        point: local.to_vec(),
    }
}

fn check_len(what: &'static str, expected: usize, got: usize) -> Result<(), EvalError> {
    if expected == got {
        Ok(())
    } else {
        Err(EvalError::Length {
            what,
            expected,
            got,
        })
    }
}

impl Problem {
    fn full_checked(&self, x: &[f64]) -> Result<Vec<f64>, EvalError> {
        check_len("x", self.n(), x.len())?;
        Ok(self.full_point(x))
    }

    /// Evaluates block `b` of `c` in f64 into `out`, with `local` as scratch for its inputs.
    pub(crate) fn block_values(
        c: &Compiled,
        b: usize,
        full: &[f64],
        local: &mut Vec<f64>,
        out: &mut [f64],
    ) -> Result<(), EvalError> {
        let p = &c.plans[b];
        local.clear();
        local.extend(p.inputs.iter().map(|&v| full[v]));
        out.fill(0.0);
        guarded(
            &c.entry.name,
            || c.block_label(b),
            || {
                c.entry
                    .block
                    .values(&p.index, p.wanted.as_deref(), local, out)
            },
        )?;
        if out.iter().any(|v| !v.is_finite()) {
            return Err(non_finite(c, b, "value", local));
        }
        Ok(())
    }

    /// Objective terms one by one (the objective is their sum).
    pub fn objective_terms(&self, x: &[f64]) -> Result<Vec<f64>, EvalError> {
        let full = self.full_checked(x)?;
        let mut local = Vec::new();
        let mut out = [0.0];
        let mut vals = Vec::with_capacity(self.terms.len());
        for t in &self.terms {
            let mut s = 0.0;
            for b in 0..t.plans.len() {
                Self::block_values(t, b, &full, &mut local, &mut out)?;
                s += out[0];
            }
            vals.push(s);
        }
        Ok(vals)
    }

    /// The objective f(x).
    pub fn objective(&self, x: &[f64]) -> Result<f64, EvalError> {
        let t0 = Instant::now();
        let r = self.objective_terms(x).map(|v| v.iter().sum());
        self.counters.add(Counter::F, t0);
        r
    }

    /// The gradient of the objective.
    pub fn gradient(&self, x: &[f64], grad: &mut [f64]) -> Result<(), EvalError> {
        let t0 = Instant::now();
        let r = self.gradient_inner(x, grad);
        self.counters.add(Counter::Grad, t0);
        r
    }

    fn gradient_inner(&self, x: &[f64], grad: &mut [f64]) -> Result<(), EvalError> {
        check_len("gradient", self.n(), grad.len())?;
        let full = self.full_checked(x)?;
        grad.fill(0.0);
        let (mut local, mut jac, mut val) = (Vec::new(), Vec::new(), [0.0]);
        for t in &self.terms {
            for (b, p) in t.plans.iter().enumerate() {
                local.clear();
                local.extend(p.inputs.iter().map(|&v| full[v]));
                jac.clear();
                jac.resize(local.len(), 0.0);
                guarded(
                    &t.entry.name,
                    || t.block_label(b),
                    || {
                        t.entry
                            .block
                            .jacobian(&p.index, None, &local, &mut val, &mut jac)
                    },
                )?;
                for &(pos, f) in &p.free {
                    if !jac[pos].is_finite() {
                        return Err(non_finite(t, b, "gradient", &local));
                    }
                    grad[f] += jac[pos];
                }
            }
        }
        Ok(())
    }

    /// The constraint rows g(x).
    pub fn constraints(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        let t0 = Instant::now();
        let r = self.constraints_inner(x, g);
        self.counters.add(Counter::G, t0);
        r
    }

    fn constraints_inner(&self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        check_len("g", self.m(), g.len())?;
        let full = self.full_checked(x)?;
        let (mut local, mut out) = (Vec::new(), Vec::new());
        for c in &self.families {
            let r = c.rows_per_block;
            out.resize(r, 0.0);
            for (b, p) in c.plans.iter().enumerate() {
                Self::block_values(c, b, &full, &mut local, &mut out)?;
                for &(l, row) in &p.emit {
                    g[row] = out[l];
                }
            }
        }
        Ok(())
    }

    /// The values of the Jacobian's nonzeros, in the order of [`Problem::jacobian_structure`].
    pub fn jacobian_values(&self, x: &[f64], vals: &mut [f64]) -> Result<(), EvalError> {
        let t0 = Instant::now();
        let r = self.jacobian_inner(x, vals, None);
        self.counters.add(Counter::Jac, t0);
        r
    }

    /// The rows g(x) and the Jacobian's nonzeros from the same passes.
    pub fn constraints_and_jacobian(
        &self,
        x: &[f64],
        g: &mut [f64],
        vals: &mut [f64],
    ) -> Result<(), EvalError> {
        let t0 = Instant::now();
        let r =
            check_len("g", self.m(), g.len()).and_then(|_| self.jacobian_inner(x, vals, Some(g)));
        self.counters.add(Counter::Jac, t0);
        r
    }

    fn jacobian_inner(
        &self,
        x: &[f64],
        vals: &mut [f64],
        mut g: Option<&mut [f64]>,
    ) -> Result<(), EvalError> {
        check_len("Jacobian values", self.jac_rows.len(), vals.len())?;
        let full = self.full_checked(x)?;
        let (mut local, mut jac, mut out) = (Vec::new(), Vec::new(), Vec::new());
        for c in &self.families {
            let r = c.rows_per_block;
            for (b, p) in c.plans.iter().enumerate() {
                let k = p.inputs.len();
                local.clear();
                local.extend(p.inputs.iter().map(|&v| full[v]));
                jac.clear();
                jac.resize(r * k, 0.0);
                out.clear();
                out.resize(r, 0.0);
                guarded(
                    &c.entry.name,
                    || c.block_label(b),
                    || {
                        let wanted = p.wanted.as_deref();
                        c.entry
                            .block
                            .jacobian(&p.index, wanted, &local, &mut out, &mut jac)
                    },
                )?;
                for (j, &(row, _)) in p.emit.iter().enumerate() {
                    for (q, &(pos, _)) in p.free.iter().enumerate() {
                        let v = jac[row * k + pos];
                        if !v.is_finite() {
                            return Err(non_finite(c, b, "Jacobian", &local));
                        }
                        vals[p.jac_at[j] + q] = v;
                    }
                }
                if let Some(g) = g.as_deref_mut() {
                    if out.iter().any(|v| !v.is_finite()) {
                        return Err(non_finite(c, b, "value", &local));
                    }
                    for &(l, row) in &p.emit {
                        g[row] = out[l];
                    }
                }
            }
        }
        Ok(())
    }

    /// The lower triangle of `obj_factor * hess f + sum_i lambda_i hess g_i`, in the order of
    /// [`Problem::hessian_structure`]. Families declared linear contribute nothing.
    pub fn hessian_values(
        &self,
        x: &[f64],
        obj_factor: f64,
        lambda: &[f64],
        vals: &mut [f64],
    ) -> Result<(), EvalError> {
        let t0 = Instant::now();
        let r = self.hessian_inner(x, obj_factor, lambda, vals);
        self.counters.add(Counter::Hess, t0);
        r
    }

    fn hessian_inner(
        &self,
        x: &[f64],
        obj_factor: f64,
        lambda: &[f64],
        vals: &mut [f64],
    ) -> Result<(), EvalError> {
        check_len("multipliers", self.m(), lambda.len())?;
        check_len("Hessian values", self.hess_rows.len(), vals.len())?;
        let full = self.full_checked(x)?;
        vals.fill(0.0);
        let (mut local, mut h, mut spread) = (Vec::new(), Vec::new(), Vec::new());
        let mut nonzero: Vec<usize> = Vec::new();
        let one = [obj_factor];
        let entries = self
            .terms
            .iter()
            .map(|t| (t, true))
            .chain(self.families.iter().map(|f| (f, false)));
        for (c, is_term) in entries {
            if c.entry.class == Class::Linear {
                continue;
            }
            let r = c.rows_per_block;
            for (b, p) in c.plans.iter().enumerate() {
                let w: &[f64] = if is_term {
                    &one
                } else {
                    spread.clear();
                    spread.resize(r, 0.0);
                    for &(l, row) in &p.emit {
                        spread[l] = lambda[row];
                    }
                    &spread
                };
                if w.iter().all(|&v| v == 0.0) || p.free.is_empty() {
                    continue;
                }
                let k = p.inputs.len();
                local.clear();
                local.extend(p.inputs.iter().map(|&v| full[v]));
                h.clear();
                h.resize(k * k, 0.0);
                // Only the rows with a nonzero weight contribute: a block that computes rows
                // one by one ([`crate::Block::eval_rows`]) evaluates just those (the same sum,
                // the other rows' terms being exact zeros); most collision rows are inactive.
                nonzero.clear();
                nonzero.extend((0..w.len()).filter(|&l| w[l] != 0.0));
                let wanted = if nonzero.len() < w.len() {
                    Some(nonzero.as_slice())
                } else {
                    p.wanted.as_deref()
                };
                guarded(
                    &c.entry.name,
                    || c.block_label(b),
                    || c.entry.block.hessian(&p.index, wanted, &local, w, &mut h),
                )?;
                let mut id = 0;
                for a in 0..p.free.len() {
                    for q in 0..=a {
                        let v = h[p.free[a].0 * k + p.free[q].0];
                        if !v.is_finite() {
                            return Err(non_finite(c, b, "Hessian", &local));
                        }
                        vals[p.hess_map[id]] += v;
                        id += 1;
                    }
                }
            }
        }
        Ok(())
    }

    /// The type name of the block of term or family `name`.
    pub fn block_type(&self, name: &str) -> Option<&'static str> {
        self.terms
            .iter()
            .chain(self.families.iter())
            .find(|c| c.entry.name == name)
            .map(|c| c.entry.block.type_name())
    }
}
