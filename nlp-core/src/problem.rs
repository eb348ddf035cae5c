//! The compiled problem that backends consume: dimensions, bounds, f, grad f, g, the sparse
//! Jacobian and the lower triangle of the Hessian of the Lagrangian.

use crate::block::Block;
use crate::index::labelled;
use crate::model::{Class, Entry};
use crate::stats::{Counters, EvalStats};
use crate::vars::VarGroup;
use crate::ModelError;
use std::ops::Range;
use std::sync::Arc;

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
#[derive(Clone)]
pub(crate) struct BlockPlan {
    /// The block's number in its entry's block index set (for labels).
    pub block: usize,
    /// Values of the block's index tuple.
    pub index: Vec<usize>,
    /// The rows the block emits: (row of the block's output, problem row), in the order of
    /// its Jacobian entries. All of its rows for a compiled family; only the kept ones in a
    /// restricted problem ([`Problem::restrict`]), which still computes every row. Empty for
    /// an objective term.
    pub emit: Vec<(usize, usize)>,
    /// The block rows of `emit`, increasing, when they are not all of the block's rows.
    pub wanted: Option<Vec<usize>>,
    /// Full-vector indices of the variables the block reads, in its order.
    pub inputs: Vec<usize>,
    /// (position among the inputs, free index) of the inputs that are not fixed.
    pub free: Vec<(usize, usize)>,
    /// Position in the Jacobian's values of the first entry of each emitted row (its entries
    /// are the free inputs, in order). Entries are sorted by row, so the values' order depends
    /// only on the rows, not on how families share blocks.
    pub jac_at: Vec<usize>,
    /// Hessian entry of each pair (a >= b) of free inputs, in the order a = 0.., b = 0..=a.
    pub hess_map: Vec<usize>,
}

/// A term or family with its layout.
#[derive(Clone)]
pub(crate) struct Compiled {
    pub entry: Entry,
    pub rows_per_block: usize,
    pub plans: Vec<BlockPlan>,
}

impl Compiled {
    /// The label of plan `b`'s block.
    pub fn block_label(&self, b: usize) -> String {
        labelled(
            &self.entry.name,
            &self.entry.blocks.label(self.plans[b].block),
        )
    }
}

/// The labels of one family's rows in the compiled problem: rows `rows` are the tuples of
/// `index`, in order.
#[derive(Clone, Debug)]
pub(crate) struct RowLabels {
    pub name: String,
    pub rows: Range<usize>,
    pub index: crate::IndexSet,
}

/// Lays out the Jacobian: entries sorted by row, each row's entries the free inputs of the
/// block that emits it; sets every plan's [`BlockPlan::jac_at`] and returns (rows, columns).
pub(crate) fn layout_jacobian(families: &mut [Compiled], m: usize) -> (Vec<usize>, Vec<usize>) {
    let mut start = vec![0; m + 1];
    for c in families.iter() {
        for p in &c.plans {
            for &(_, r) in &p.emit {
                start[r + 1] = p.free.len();
            }
        }
    }
    for r in 0..m {
        start[r + 1] += start[r];
    }
    let (mut rows, mut cols) = (vec![0; start[m]], vec![0; start[m]]);
    for c in families.iter_mut() {
        for p in &mut c.plans {
            p.jac_at = p.emit.iter().map(|&(_, r)| start[r]).collect();
            for &(_, r) in &p.emit {
                for (q, &(_, f)) in p.free.iter().enumerate() {
                    rows[start[r] + q] = r;
                    cols[start[r] + q] = f;
                }
            }
        }
    }
    (rows, cols)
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
    pub(crate) x_lower: Vec<f64>,
    pub(crate) x_upper: Vec<f64>,
    pub(crate) start: Vec<f64>,
    pub(crate) g_lower: Vec<f64>,
    pub(crate) g_upper: Vec<f64>,
    pub(crate) jac_rows: Vec<usize>,
    pub(crate) jac_cols: Vec<usize>,
    pub(crate) hess_rows: Vec<usize>,
    pub(crate) hess_cols: Vec<usize>,
    pub(crate) info: Vec<FamilyInfo>,
    pub(crate) counters: Counters,
    /// For a restricted problem, the row of the original problem each row is.
    pub(crate) row_origin: Option<Vec<usize>>,
    /// The labels of the original problem's rows, by family.
    pub(crate) labels: Arc<Vec<RowLabels>>,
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
    /// The label of row `row`, such as `table[i=3,k=7]` (of the original row, in a restricted
    /// problem).
    pub fn row_label(&self, row: usize) -> String {
        if row >= self.m() {
            return format!("row {row} (out of range)");
        }
        let o = self.origin_row(row);
        let at = self.labels.partition_point(|l| l.rows.start <= o);
        match at.checked_sub(1).map(|i| &self.labels[i]) {
            Some(l) if l.rows.contains(&o) => labelled(&l.name, &l.index.label(o - l.rows.start)),
            _ => format!("row {row} (out of range)"),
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

    fn unknown(name: &str) -> ModelError {
        ModelError::UnknownName {
            kind: "term or family",
            name: name.to_string(),
        }
    }

    fn wrong_type<B>(name: &str) -> ModelError {
        ModelError::WrongType {
            kind: "term or family",
            name: name.to_string(),
            expected: std::any::type_name::<B>(),
        }
    }

    /// Mutable access to the parameters of term or family `name`, whose block is of type `B`.
    /// Changing them does not change the structure.
    pub fn block_mut<B: Block>(&mut self, name: &str) -> Result<&mut B, ModelError> {
        let c = self
            .terms
            .iter_mut()
            .chain(self.families.iter_mut())
            .find(|c| c.entry.name == name)
            .ok_or_else(|| Self::unknown(name))?;
        let shared = ModelError::SharedBlock {
            name: name.to_string(),
        };
        let block = Arc::get_mut(&mut c.entry.block).ok_or(shared)?;
        let block = block.as_any_mut().downcast_mut::<B>();
        block.ok_or_else(|| Self::wrong_type::<B>(name))
    }

    /// Shared access to the parameters of term or family `name`.
    pub fn block<B: Block>(&self, name: &str) -> Result<&B, ModelError> {
        let c = self
            .terms
            .iter()
            .chain(self.families.iter())
            .find(|c| c.entry.name == name)
            .ok_or_else(|| Self::unknown(name))?;
        let block = c.entry.block.as_any().downcast_ref::<B>();
        block.ok_or_else(|| Self::wrong_type::<B>(name))
    }

    /// A copy of the problem that carries only the rows `keep` of this one (any order; repeats
    /// are ignored), in their original order: the working set of an active-set scheme. The
    /// variables, bounds, start, objective and the Hessian's structure are the same; the copy
    /// shares the blocks (their parameters cannot change while it exists) and evaluates only
    /// the blocks that hold a kept row (each whole, as it computes all its rows at once).
    /// Row labels stay those of the original rows; [`Problem::origin_row`] maps back.
    pub fn restrict(&self, keep: &[usize]) -> Result<Problem, ModelError> {
        let mut keep = keep.to_vec();
        keep.sort_unstable();
        keep.dedup();
        if let Some(&r) = keep.last().filter(|&&r| r >= self.m()) {
            return Err(ModelError::RowOutOfRange {
                what: format!("rows kept by a restriction of `{}`", self.name),
                row: r,
                m: self.m(),
            });
        }
        let mut new_row = vec![usize::MAX; self.m()];
        for (i, &r) in keep.iter().enumerate() {
            new_row[r] = i;
        }
        let mut families = Vec::new();
        for c in &self.families {
            let mut plans = Vec::new();
            for p in &c.plans {
                let emit: Vec<(usize, usize)> = p
                    .emit
                    .iter()
                    .filter(|&&(_, r)| new_row[r] != usize::MAX)
                    .map(|&(l, r)| (l, new_row[r]))
                    .collect();
                if emit.is_empty() {
                    continue;
                }
                let n_rows = emit.len();
                let wanted = (n_rows < c.rows_per_block).then(|| {
                    let mut w: Vec<usize> = emit.iter().map(|&(l, _)| l).collect();
                    w.sort_unstable();
                    w
                });
                plans.push(BlockPlan {
                    emit,
                    wanted,
                    jac_at: Vec::new(),
                    ..p.clone()
                });
            }
            families.push(Compiled {
                entry: c.entry.clone(),
                rows_per_block: c.rows_per_block,
                plans,
            });
        }
        let g_lower: Vec<f64> = keep.iter().map(|&r| self.g_lower[r]).collect();
        let g_upper: Vec<f64> = keep.iter().map(|&r| self.g_upper[r]).collect();
        let info = self
            .info
            .iter()
            .map(|f| {
                let rows = keep.partition_point(|&r| r < f.rows.start)
                    ..keep.partition_point(|&r| r < f.rows.end);
                FamilyInfo {
                    name: f.name.clone(),
                    class: f.class,
                    equality_rows: rows.clone().filter(|&r| g_lower[r] == g_upper[r]).count(),
                    blocks: 0,
                    rows,
                    rows_per_block: f.rows_per_block,
                }
            })
            .collect();
        let (jac_rows, jac_cols) = layout_jacobian(&mut families, keep.len());
        let mut p = Problem {
            name: self.name.clone(),
            groups: self.groups.clone(),
            terms: self.terms.clone(),
            families,
            free_to_full: self.free_to_full.clone(),
            template: self.template.clone(),
            x_lower: self.x_lower.clone(),
            x_upper: self.x_upper.clone(),
            start: self.start.clone(),
            g_lower,
            g_upper,
            jac_rows,
            jac_cols,
            hess_rows: self.hess_rows.clone(),
            hess_cols: self.hess_cols.clone(),
            info,
            counters: Counters::default(),
            row_origin: Some(keep.iter().map(|&r| self.origin_row(r)).collect()),
            labels: self.labels.clone(),
        };
        p.count_blocks();
        Ok(p)
    }

    /// Sets each family's number of blocks: the blocks that emit at least one of its rows.
    pub(crate) fn count_blocks(&mut self) {
        let mut counts = vec![0; self.info.len()];
        for c in &self.families {
            for p in &c.plans {
                let mut last = usize::MAX;
                for &(_, r) in &p.emit {
                    let f = self.family_of_row(r);
                    if f != last {
                        counts[f] += 1;
                        last = f;
                    }
                }
            }
        }
        for (f, n) in self.info.iter_mut().zip(counts) {
            f.blocks = n;
        }
    }

    /// The family (position in [`Problem::families`]) that row `row` belongs to.
    pub(crate) fn family_of_row(&self, row: usize) -> usize {
        self.info
            .partition_point(|f| f.rows.end <= row)
            .min(self.info.len().saturating_sub(1))
    }

    /// The row of the original (compiled) problem that row `row` of this one is: `row` itself
    /// unless the problem was made by [`Problem::restrict`].
    pub fn origin_row(&self, row: usize) -> usize {
        self.row_origin
            .as_ref()
            .and_then(|o| o.get(row).copied())
            .unwrap_or(row)
    }

    /// Counts and times of the evaluations since the problem was compiled.
    pub fn eval_stats(&self) -> EvalStats {
        self.counters.snapshot()
    }
}
