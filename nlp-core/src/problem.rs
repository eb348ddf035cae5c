//! The compiled problem that backends consume: dimensions, bounds, f, grad f, g, the sparse
//! Jacobian and the lower triangle of the Hessian of the Lagrangian.

use crate::block::Block;
use crate::index::labelled;
use crate::model::{Class, Entry, Model, Reads};
use crate::stats::{Counter, Counters, EvalStats};
use crate::vars::VarGroup;
use crate::{EvalError, ModelError};
use std::collections::HashMap;
use std::ops::Range;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::Instant;

/// What a backend or a report needs to know about one constraint family.
#[derive(Clone, Debug, PartialEq)]
pub struct FamilyInfo {
    /// The family's name.
    pub name: String,
    /// Its declared class.
    pub class: Class,
    /// Its rows in the problem's constraint vector.
    pub rows: Range<usize>,
    /// Number of blocks.
    pub blocks: usize,
    /// Rows per block.
    pub rows_per_block: usize,
    /// Rows with equal lower and upper bounds.
    pub equality_rows: usize,
}

/// How one block is laid out in the problem.
pub(crate) struct BlockPlan {
    /// Values of the block's index tuple.
    pub index: Vec<usize>,
    /// Full-vector indices of the variables the block reads, in its order.
    pub inputs: Vec<usize>,
    /// (position among the inputs, free index) of the inputs that are not fixed.
    pub free: Vec<(usize, usize)>,
    /// Offset of the block's Jacobian entries (rows x free inputs, row-major).
    pub jac_off: usize,
    /// Hessian entry of each pair (a >= b) of free inputs, in the order a = 0.., b = 0..=a.
    pub hess_map: Vec<usize>,
}

/// A term or family with its layout.
pub(crate) struct Compiled {
    pub entry: Entry,
    pub row_off: usize,
    pub rows_per_block: usize,
    pub plans: Vec<BlockPlan>,
}

impl Compiled {
    pub fn block_label(&self, b: usize) -> String {
        labelled(&self.entry.name, &self.entry.blocks.label(b))
    }
}

/// A compiled model. Structure (dimensions, sparsity) is fixed; parameters (the blocks' fields),
/// start values and bounds of variables can still be changed.
pub struct Problem {
    pub(crate) name: String,
    pub(crate) groups: Vec<VarGroup>,
    pub(crate) terms: Vec<Compiled>,
    pub(crate) families: Vec<Compiled>,
    pub(crate) free_to_full: Vec<usize>,
    /// The full vector with the fixed values in place (free entries are overwritten).
    pub(crate) template: Vec<f64>,
    x_lower: Vec<f64>,
    x_upper: Vec<f64>,
    start: Vec<f64>,
    g_lower: Vec<f64>,
    g_upper: Vec<f64>,
    jac_rows: Vec<usize>,
    jac_cols: Vec<usize>,
    hess_rows: Vec<usize>,
    hess_cols: Vec<usize>,
    info: Vec<FamilyInfo>,
    pub(crate) counters: Counters,
}

fn plan_entry(
    label_of: &dyn Fn(usize) -> String,
    entry: &Entry,
    full_to_free: &[Option<usize>],
    row_off: usize,
    jac_next: &mut usize,
    hess: &mut HashMap<(usize, usize), usize>,
    hess_pairs: &mut Vec<(usize, usize)>,
) -> Result<Vec<BlockPlan>, ModelError> {
    let nb = entry.blocks.len();
    let rpb = entry.rows.len();
    let mut plans = Vec::with_capacity(nb);
    let mut seen = vec![usize::MAX; full_to_free.len()];
    for b in 0..nb {
        let index = entry.blocks.tuple(b);
        let sels = match &entry.reads {
            Reads::Same(s) => s.clone(),
            Reads::PerBlock(f) => f(&index),
        };
        let mut inputs = Vec::new();
        for s in &sels {
            if let Some((i, len)) = s.bad {
                return Err(ModelError::VariableOutOfRange {
                    what: format!("variables read by `{}`", entry.name),
                    index: i,
                    len,
                });
            }
            if s.start + s.len > full_to_free.len() {
                return Err(ModelError::VariableOutOfRange {
                    what: format!("variables read by `{}`", entry.name),
                    index: s.start + s.len,
                    len: full_to_free.len(),
                });
            }
            inputs.extend(s.start..s.start + s.len);
        }
        for &v in &inputs {
            if seen[v] == b {
                return Err(ModelError::DuplicateRead {
                    family: entry.name.clone(),
                    block: entry.blocks.label(b),
                    variable: label_of(v),
                });
            }
            seen[v] = b;
        }
        let free: Vec<(usize, usize)> = inputs
            .iter()
            .enumerate()
            .filter_map(|(p, &v)| full_to_free[v].map(|f| (p, f)))
            .collect();
        let jac_off = *jac_next;
        if row_off != usize::MAX {
            *jac_next += rpb * free.len();
        }
        let mut hess_map = Vec::new();
        if entry.class != Class::Linear {
            for a in 0..free.len() {
                for c in 0..=a {
                    let (fa, fc) = (free[a].1, free[c].1);
                    let key = (fa.max(fc), fa.min(fc));
                    let next = hess.len();
                    let id = *hess.entry(key).or_insert_with(|| {
                        hess_pairs.push(key);
                        next
                    });
                    hess_map.push(id);
                }
            }
        }
        plans.push(BlockPlan {
            index,
            inputs,
            free,
            jac_off,
            hess_map,
        });
    }
    Ok(plans)
}

impl Model {
    /// Compiles the model: lays out the free variables and the rows, and derives the sparsity of
    /// the Jacobian and of the Hessian from which variables each block reads.
    pub fn compile(self) -> Result<Problem, ModelError> {
        if self.terms.is_empty() {
            return Err(ModelError::NoObjective);
        }
        let mut full_to_free = Vec::with_capacity(self.n_full);
        let mut free_to_full = Vec::new();
        let mut template = Vec::with_capacity(self.n_full);
        let (mut x_lower, mut x_upper, mut start) = (Vec::new(), Vec::new(), Vec::new());
        for g in &self.groups {
            for i in 0..g.lower.len() {
                match g.fixed[i] {
                    Some(v) => {
                        full_to_free.push(None);
                        template.push(v);
                    }
                    None => {
                        full_to_free.push(Some(free_to_full.len()));
                        free_to_full.push(template.len());
                        template.push(0.0);
                        x_lower.push(g.lower[i]);
                        x_upper.push(g.upper[i]);
                        start.push(g.start[i]);
                    }
                }
            }
        }
        let Model {
            name,
            groups,
            terms,
            families,
            ..
        } = self;
        let label_of = |v: usize| group_label(&groups, v);
        let mut hess = HashMap::new();
        let mut hess_pairs = Vec::new();
        let mut jac_next = 0;
        let mut cterms = Vec::new();
        for t in terms {
            let mut dummy = 0;
            let plans = plan_entry(
                &label_of,
                &t,
                &full_to_free,
                usize::MAX,
                &mut dummy,
                &mut hess,
                &mut hess_pairs,
            )?;
            cterms.push(Compiled {
                entry: t,
                row_off: 0,
                rows_per_block: 1,
                plans,
            });
        }
        let mut cfams = Vec::new();
        let (mut g_lower, mut g_upper, mut info) = (Vec::new(), Vec::new(), Vec::new());
        for f in families {
            let row_off = g_lower.len();
            let plans = plan_entry(
                &label_of,
                &f,
                &full_to_free,
                row_off,
                &mut jac_next,
                &mut hess,
                &mut hess_pairs,
            )?;
            g_lower.extend_from_slice(&f.lower);
            g_upper.extend_from_slice(&f.upper);
            info.push(FamilyInfo {
                name: f.name.clone(),
                class: f.class,
                rows: row_off..g_lower.len(),
                blocks: f.blocks.len(),
                rows_per_block: f.rows.len(),
                equality_rows: f.lower.iter().zip(&f.upper).filter(|(a, b)| a == b).count(),
            });
            cfams.push(Compiled {
                rows_per_block: f.rows.len(),
                entry: f,
                row_off,
                plans,
            });
        }
        let (mut jac_rows, mut jac_cols) = (Vec::with_capacity(jac_next), Vec::with_capacity(jac_next));
        for c in &cfams {
            for (b, p) in c.plans.iter().enumerate() {
                for r in 0..c.rows_per_block {
                    for &(_, f) in &p.free {
                        jac_rows.push(c.row_off + b * c.rows_per_block + r);
                        jac_cols.push(f);
                    }
                }
            }
        }
        let (hess_rows, hess_cols) = hess_pairs.into_iter().unzip();
        Ok(Problem {
            name,
            groups,
            terms: cterms,
            families: cfams,
            free_to_full,
            template,
            x_lower,
            x_upper,
            start,
            g_lower,
            g_upper,
            jac_rows,
            jac_cols,
            hess_rows,
            hess_cols,
            info,
            counters: Counters::default(),
        })
    }
}

/// The label `group[i]` of entry `full` of the full variable vector.
pub(crate) fn group_label(groups: &[VarGroup], full: usize) -> String {
    let mut off = 0;
    for g in groups {
        if full < off + g.lower.len() {
            return format!("{}[{}]", g.name, full - off);
        }
        off += g.lower.len();
    }
    format!("variable {full} (out of range)")
}

/// Runs a user block, turning a panic into an error.
fn guarded<T>(family: &str, label: impl Fn() -> String, f: impl FnOnce() -> T) -> Result<T, EvalError> {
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
        Err(EvalError::Length { what, expected, got })
    }
}

impl Problem {
    /// The model's name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Number of free variables.
    pub fn n(&self) -> usize {
        self.free_to_full.len()
    }
    /// Number of constraint rows.
    pub fn m(&self) -> usize {
        self.g_lower.len()
    }
    /// Lower bounds of the free variables.
    pub fn x_lower(&self) -> &[f64] {
        &self.x_lower
    }
    /// Upper bounds of the free variables.
    pub fn x_upper(&self) -> &[f64] {
        &self.x_upper
    }
    /// Lower bounds of the rows.
    pub fn g_lower(&self) -> &[f64] {
        &self.g_lower
    }
    /// Upper bounds of the rows.
    pub fn g_upper(&self) -> &[f64] {
        &self.g_upper
    }
    /// The start point (free variables).
    pub fn start(&self) -> &[f64] {
        &self.start
    }
    /// The constraint families, in row order.
    pub fn families(&self) -> &[FamilyInfo] {
        &self.info
    }
    /// The names of the objective terms.
    pub fn term_names(&self) -> Vec<&str> {
        self.terms.iter().map(|t| t.entry.name.as_str()).collect()
    }
    /// The highest class among the objective terms.
    pub fn objective_class(&self) -> Class {
        self.terms
            .iter()
            .map(|t| t.entry.class)
            .max()
            .unwrap_or(Class::Linear)
    }
    /// Jacobian structure: (rows, columns) of its nonzeros, in the order of
    /// [`Problem::jacobian_values`].
    pub fn jacobian_structure(&self) -> (&[usize], &[usize]) {
        (&self.jac_rows, &self.jac_cols)
    }
    /// Structure of the lower triangle (row >= column) of the Hessian of the Lagrangian.
    pub fn hessian_structure(&self) -> (&[usize], &[usize]) {
        (&self.hess_rows, &self.hess_cols)
    }
    /// The label of row `row`, such as `table[i=3,k=7]`.
    pub fn row_label(&self, row: usize) -> String {
        match self.info.iter().position(|f| f.rows.contains(&row)) {
            Some(fi) => {
                let f = &self.families[fi];
                labelled(&f.entry.name, &f.entry.index.label(row - f.row_off))
            }
            None => format!("row {row} (out of range)"),
        }
    }
    /// The label of free variable `j`, such as `theta[3]`.
    pub fn var_label(&self, j: usize) -> String {
        match self.free_to_full.get(j) {
            Some(&full) => group_label(&self.groups, full),
            None => format!("variable {j} (out of range)"),
        }
    }
    /// The full variable vector (fixed variables included, in declaration order) of a point.
    pub fn full_point(&self, x: &[f64]) -> Vec<f64> {
        let mut full = self.template.clone();
        for (j, &f) in self.free_to_full.iter().enumerate() {
            full[f] = x.get(j).copied().unwrap_or(f64::NAN);
        }
        full
    }
    /// The values of variable group `name` at the (free) point `x`.
    pub fn group_values(&self, name: &str, x: &[f64]) -> Result<Vec<f64>, ModelError> {
        let full = self.full_point(x);
        let mut off = 0;
        for g in &self.groups {
            if g.name == name {
                return Ok(full[off..off + g.lower.len()].to_vec());
            }
            off += g.lower.len();
        }
        Err(ModelError::UnknownName {
            kind: "variable group",
            name: name.to_string(),
        })
    }
    /// Changes the start values of variable group `name` (fixed entries are ignored).
    pub fn set_group_start(&mut self, name: &str, values: &[f64]) -> Result<(), ModelError> {
        let mut off = 0;
        for g in &self.groups {
            if g.name == name {
                if values.len() != g.lower.len() {
                    return Err(ModelError::DimensionMismatch {
                        what: format!("start of variable group `{name}`"),
                        expected: g.lower.len(),
                        got: values.len(),
                    });
                }
                for (i, &v) in values.iter().enumerate() {
                    if !v.is_finite() {
                        return Err(ModelError::NonFiniteValue {
                            what: format!("start of {name}[{i}]"),
                            value: v,
                        });
                    }
                    if let Some(j) = self.free_to_full.iter().position(|&f| f == off + i) {
                        self.start[j] = v;
                    }
                }
                return Ok(());
            }
            off += g.lower.len();
        }
        Err(ModelError::UnknownName {
            kind: "variable group",
            name: name.to_string(),
        })
    }
    /// Replaces the whole start point.
    pub fn set_start(&mut self, x: &[f64]) -> Result<(), ModelError> {
        if x.len() != self.n() {
            return Err(ModelError::DimensionMismatch {
                what: "start point".into(),
                expected: self.n(),
                got: x.len(),
            });
        }
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(ModelError::NonFiniteValue {
                what: format!("start of {}", self.var_label(i)),
                value: x[i],
            });
        }
        self.start.copy_from_slice(x);
        Ok(())
    }

    /// Mutable access to the parameters of term or family `name`, whose block is of type `B`.
    /// Changing them does not change the structure.
    pub fn block_mut<B: Block>(&mut self, name: &str) -> Result<&mut B, ModelError> {
        let c = self
            .terms
            .iter_mut()
            .chain(self.families.iter_mut())
            .find(|c| c.entry.name == name)
            .ok_or_else(|| ModelError::UnknownName {
                kind: "term or family",
                name: name.to_string(),
            })?;
        c.entry
            .block
            .as_any_mut()
            .downcast_mut::<B>()
            .ok_or_else(|| ModelError::WrongType {
                kind: "term or family",
                name: name.to_string(),
                expected: std::any::type_name::<B>(),
            })
    }
    /// Shared access to the parameters of term or family `name`.
    pub fn block<B: Block>(&self, name: &str) -> Result<&B, ModelError> {
        let c = self
            .terms
            .iter()
            .chain(self.families.iter())
            .find(|c| c.entry.name == name)
            .ok_or_else(|| ModelError::UnknownName {
                kind: "term or family",
                name: name.to_string(),
            })?;
        c.entry
            .block
            .as_any()
            .downcast_ref::<B>()
            .ok_or_else(|| ModelError::WrongType {
                kind: "term or family",
                name: name.to_string(),
                expected: std::any::type_name::<B>(),
            })
    }

    /// Counts and times of the evaluations since the problem was compiled.
    pub fn eval_stats(&self) -> EvalStats {
        self.counters.snapshot()
    }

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
        guarded(&c.entry.name, || c.block_label(b), || {
            c.entry.block.values(&p.index, local, out)
        })?;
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
                guarded(&t.entry.name, || t.block_label(b), || {
                    t.entry.block.jacobian(&p.index, &local, &mut val, &mut jac)
                })?;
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
        let mut local = Vec::new();
        for c in &self.families {
            let r = c.rows_per_block;
            for b in 0..c.plans.len() {
                let off = c.row_off + b * r;
                Self::block_values(c, b, &full, &mut local, &mut g[off..off + r])?;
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
        let r = check_len("g", self.m(), g.len()).and_then(|_| self.jacobian_inner(x, vals, Some(g)));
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
                guarded(&c.entry.name, || c.block_label(b), || {
                    c.entry.block.jacobian(&p.index, &local, &mut out, &mut jac)
                })?;
                let nf = p.free.len();
                for row in 0..r {
                    for (q, &(pos, _)) in p.free.iter().enumerate() {
                        let v = jac[row * k + pos];
                        if !v.is_finite() {
                            return Err(non_finite(c, b, "Jacobian", &local));
                        }
                        vals[p.jac_off + row * nf + q] = v;
                    }
                }
                if let Some(g) = g.as_deref_mut() {
                    if out.iter().any(|v| !v.is_finite()) {
                        return Err(non_finite(c, b, "value", &local));
                    }
                    g[c.row_off + b * r..c.row_off + (b + 1) * r].copy_from_slice(&out);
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
        let (mut local, mut h) = (Vec::new(), Vec::new());
        let one = [obj_factor];
        let entries = self.terms.iter().map(|t| (t, true)).chain(self.families.iter().map(|f| (f, false)));
        for (c, is_term) in entries {
            if c.entry.class == Class::Linear {
                continue;
            }
            let r = c.rows_per_block;
            for (b, p) in c.plans.iter().enumerate() {
                let w: &[f64] = if is_term {
                    &one
                } else {
                    &lambda[c.row_off + b * r..c.row_off + (b + 1) * r]
                };
                if w.iter().all(|&v| v == 0.0) || p.free.is_empty() {
                    continue;
                }
                let k = p.inputs.len();
                local.clear();
                local.extend(p.inputs.iter().map(|&v| full[v]));
                h.clear();
                h.resize(k * k, 0.0);
                guarded(&c.entry.name, || c.block_label(b), || {
                    c.entry.block.hessian(&p.index, &local, w, &mut h)
                })?;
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
