//! Compilation: laying out the free variables and rows, and deriving the sparsity of the
//! Jacobian and of the Hessian from which variables each block reads.

use crate::model::{Class, Entry, Model, Reads};
use crate::problem::{group_label, jacobian_pattern, BlockPlan, Compiled, FamilyInfo, Problem};
use crate::stats::Counters;
use crate::ModelError;
use std::collections::HashMap;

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
            block: b,
            row_off: if row_off == usize::MAX {
                0
            } else {
                row_off + b * rpb
            },
            rows: None,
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
        let (jac_rows, jac_cols) = jacobian_pattern(&cfams);
        debug_assert_eq!(jac_rows.len(), jac_next);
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
        })
    }
}
