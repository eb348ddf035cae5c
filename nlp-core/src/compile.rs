//! Compilation: laying out the free variables and rows, and deriving the sparsity of the
//! Jacobian and of the Hessian from which variables each block reads.

use crate::model::{Class, Entry, Model, Reads};
use crate::problem::{
    group_label, layout_jacobian, BlockPlan, Compiled, FamilyInfo, Problem, RowLabels,
};
use crate::stats::Counters;
use crate::ModelError;
use std::collections::HashMap;
use std::sync::Arc;

fn plan_entry(
    label_of: &dyn Fn(usize) -> String,
    entry: &Entry,
    full_to_free: &[Option<usize>],
    member_offs: &[usize],
    hess: &mut HashMap<(usize, usize), usize>,
    hess_pairs: &mut Vec<(usize, usize)>,
) -> Result<Vec<BlockPlan>, ModelError> {
    let nb = entry.blocks.len();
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
        // The block's output rows: each member's, one after the other; member `j`'s rows of
        // block `b` are rows `off_j + b r_j ..` of the problem.
        let mut emit = Vec::new();
        let mut local = 0;
        for (m, &off) in entry.members.iter().zip(member_offs) {
            let r = m.rows.len();
            emit.extend((0..r).map(|k| (local + k, off + b * r + k)));
            local += r;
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
            block: b,
            emit,
            wanted: None,
            index,
            inputs,
            free,
            jac_at: Vec::new(),
            hess_map,
        });
    }
    Ok(plans)
}

impl Model {
    /// Compiles the model: lays out the free variables and the rows, and derives the sparsity of
    /// the Jacobian and of the Hessian from which variables each block reads.
    ///
    /// Terms and families of class [`Class::Auto`] get their measured class first
    /// ([`Problem::measured_classes`]); one declared linear or quadratic whose measured class is
    /// higher is refused ([`ModelError::WrongClass`], naming it and the block).
    pub fn compile(mut self) -> Result<Problem, ModelError> {
        self.resolve_auto_classes()?;
        let p = self.compile_declared()?;
        p.check_declared_classes()?;
        Ok(p)
    }

    /// [`Model::compile`] with the classes as declared (a [`Class::Auto`] left in counts as nonlinear).
    pub(crate) fn compile_declared(self) -> Result<Problem, ModelError> {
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
        let mut cterms = Vec::new();
        for t in terms {
            let plans = plan_entry(
                &label_of,
                &t,
                &full_to_free,
                &[],
                &mut hess,
                &mut hess_pairs,
            )?;
            cterms.push(Compiled {
                entry: t,
                rows_per_block: 1,
                plans,
            });
        }
        let mut cfams = Vec::new();
        let (mut g_lower, mut g_upper, mut info) = (Vec::new(), Vec::new(), Vec::new());
        let mut labels = Vec::new();
        for f in families {
            let mut offs = Vec::new();
            for m in &f.members {
                let row_off = g_lower.len();
                offs.push(row_off);
                g_lower.extend_from_slice(&m.lower);
                g_upper.extend_from_slice(&m.upper);
                info.push(FamilyInfo {
                    name: m.name.clone(),
                    class: f.class,
                    rows: row_off..g_lower.len(),
                    blocks: f.blocks.len(),
                    rows_per_block: m.rows.len(),
                    equality_rows: m.lower.iter().zip(&m.upper).filter(|(a, b)| a == b).count(),
                });
                labels.push(RowLabels {
                    name: m.name.clone(),
                    rows: row_off..g_lower.len(),
                    index: m.index.clone(),
                });
            }
            let plans = plan_entry(
                &label_of,
                &f,
                &full_to_free,
                &offs,
                &mut hess,
                &mut hess_pairs,
            )?;
            cfams.push(Compiled {
                rows_per_block: f.rows_per_block(),
                entry: f,
                plans,
            });
        }
        let (jac_rows, jac_cols) = layout_jacobian(&mut cfams, g_lower.len());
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
            row_origin: None,
            labels: Arc::new(labels),
        })
    }
}
