//! Reports computed by the model itself: statistics, objective per term, violation per family,
//! the KKT residual, and the derivative check per family.

use crate::model::Class;
use crate::problem::{Compiled, Problem};
use crate::EvalError;
use autodiff::{CheckOptions, KinkEntry, WorstEntry};
use std::fmt;

/// Statistics of a compiled problem, like AMPL's `option show_stats 1`.
#[derive(Clone, Debug, PartialEq)]
pub struct Statistics {
    /// Variables declared, fixed ones included.
    pub variables: usize,
    /// Variables fixed (not passed to solvers).
    pub fixed: usize,
    /// Constraint rows.
    pub rows: usize,
    /// Of which equalities.
    pub equality_rows: usize,
    /// Rows per class: linear, quadratic, nonlinear.
    pub rows_by_class: [usize; 3],
    /// Per family: name, class, blocks, rows, equality rows, Jacobian nonzeros.
    pub families: Vec<FamilyStats>,
    /// Objective terms: name, class, blocks.
    pub terms: Vec<(String, Class, usize)>,
    /// Nonzeros of the Jacobian.
    pub jacobian_nonzeros: usize,
    /// Nonzeros of the lower triangle of the Hessian of the Lagrangian.
    pub hessian_nonzeros: usize,
}

/// One family's line in [`Statistics`].
#[derive(Clone, Debug, PartialEq)]
pub struct FamilyStats {
    /// Name.
    pub name: String,
    /// Class.
    pub class: Class,
    /// Blocks.
    pub blocks: usize,
    /// Rows.
    pub rows: usize,
    /// Equality rows.
    pub equality_rows: usize,
    /// Jacobian nonzeros of its rows.
    pub jacobian_nonzeros: usize,
}

impl fmt::Display for Statistics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{} variables ({} free, {} fixed); {} constraints ({} equalities; {} linear, {} quadratic, {} nonlinear)",
            self.variables,
            self.variables - self.fixed,
            self.fixed,
            self.rows,
            self.equality_rows,
            self.rows_by_class[0],
            self.rows_by_class[1],
            self.rows_by_class[2]
        )?;
        writeln!(
            f,
            "Jacobian nonzeros {}; Hessian (lower triangle) nonzeros {}",
            self.jacobian_nonzeros, self.hessian_nonzeros
        )?;
        for (name, class, blocks) in &self.terms {
            writeln!(
                f,
                "  objective term {name:<20} {class:<9} {blocks:>6} blocks"
            )?;
        }
        for fam in &self.families {
            writeln!(
                f,
                "  family {:<28} {:<9} {:>6} blocks {:>7} rows {:>6} eq {:>8} nnz",
                fam.name, fam.class, fam.blocks, fam.rows, fam.equality_rows, fam.jacobian_nonzeros
            )?;
        }
        Ok(())
    }
}

/// Multipliers in Ipopt's convention: `grad f + J^T rows - lower + upper = 0`, with `lower` and
/// `upper` (the bound multipliers) non-negative; a row multiplier is positive where the row's
/// upper bound is active and negative where its lower bound is.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Multipliers {
    /// One per row.
    pub rows: Vec<f64>,
    /// One per free variable, for its lower bound.
    pub lower: Vec<f64>,
    /// One per free variable, for its upper bound.
    pub upper: Vec<f64>,
}

/// The value of one objective term.
#[derive(Clone, Debug, PartialEq)]
pub struct TermValue {
    /// Term name.
    pub name: String,
    /// Its value.
    pub value: f64,
}

/// The worst violation of one family: `max(lower - g, g - upper, 0)` over its rows.
#[derive(Clone, Debug, PartialEq)]
pub struct FamilyViolation {
    /// Family name.
    pub name: String,
    /// The worst violation (0 when every row holds).
    pub worst: f64,
    /// The label of the worst row, when some row is violated.
    pub label: Option<String>,
    /// The smallest slack `min(g - lower, upper - g)` over the rows: how close the family is to
    /// being active (negative when violated).
    pub min_slack: f64,
}

/// First-order optimality at a point with multipliers (unscaled, infinity norms).
#[derive(Clone, Debug, PartialEq)]
pub struct KktReport {
    /// `|grad f + J^T lambda - z_L + z_U|_inf`.
    pub stationarity: f64,
    /// Largest product of a multiplier and the slack of its bound.
    pub complementarity: f64,
    /// Largest multiplier of the wrong sign (or pushing towards an infinite bound).
    pub sign: f64,
    /// The label of the variable where stationarity is worst.
    pub worst_variable: String,
    /// `max(stationarity, complementarity, sign, primal violation)`.
    pub residual: f64,
}

/// Everything the model says about a point.
#[derive(Clone, Debug, PartialEq)]
pub struct PointReport {
    /// f(x), recomputed.
    pub objective: f64,
    /// Each term's value.
    pub terms: Vec<TermValue>,
    /// Each family's worst violation.
    pub families: Vec<FamilyViolation>,
    /// Worst violation of a variable bound.
    pub bound_violation: f64,
    /// The largest of all violations.
    pub max_violation: f64,
    /// With multipliers: the KKT residual.
    pub kkt: Option<KktReport>,
}

impl PointReport {
    /// The family with the largest violation, if any is violated.
    pub fn worst_family(&self) -> Option<&FamilyViolation> {
        self.families
            .iter()
            .filter(|f| f.worst > 0.0)
            .max_by(|a, b| a.worst.total_cmp(&b.worst))
    }
}

impl fmt::Display for PointReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "objective {:.10e}", self.objective)?;
        for t in &self.terms {
            writeln!(f, "  term {:<24} {:.10e}", t.name, t.value)?;
        }
        writeln!(
            f,
            "variable bounds: worst violation {:.3e}",
            self.bound_violation
        )?;
        for fam in &self.families {
            write!(
                f,
                "  family {:<24} worst violation {:.3e} min slack {:.3e}",
                fam.name, fam.worst, fam.min_slack
            )?;
            match &fam.label {
                Some(l) => writeln!(f, " at {l}")?,
                None => writeln!(f)?,
            }
        }
        if let Some(k) = &self.kkt {
            writeln!(
                f,
                "KKT residual {:.3e} (stationarity {:.3e} at {}, complementarity {:.3e}, sign {:.3e})",
                k.residual, k.stationarity, k.worst_variable, k.complementarity, k.sign
            )?;
        }
        Ok(())
    }
}

/// The derivative check of one family or objective term.
#[derive(Clone, Debug, PartialEq)]
pub struct FamilyCheck {
    /// Family or term name.
    pub name: String,
    /// Blocks checked.
    pub blocks: usize,
    /// Worst Jacobian entry, with the block label.
    pub jacobian: (WorstEntry, String),
    /// Worst Hessian entry, with the block label.
    pub hessian: (WorstEntry, String),
    /// For a family declared linear: the largest Hessian entry found (should be 0).
    pub curvature_if_linear: f64,
    /// Entries within tolerance only at a tenth of the step ([`autodiff::Difference::CentralFine`])
    /// or, for the Hessian, output by output ([`autodiff::check_block`]).
    pub refined: usize,
    /// Entries within tolerance only by one-sided differences, at a kink
    /// ([`autodiff::Difference::OneSided`]).
    pub one_sided: usize,
    /// The kink whose central difference was farthest off, with its block label.
    pub worst_kink: Option<(KinkEntry, String)>,
    /// Within tolerance, and no curvature in a linear family.
    pub passed: bool,
}

/// `a` is worse than `b`: larger, or NaN where `b` is not.
fn worse(a: f64, b: f64) -> bool {
    a > b || (a.is_nan() && !b.is_nan())
}

impl Problem {
    /// Statistics of the problem.
    pub fn statistics(&self) -> Statistics {
        let mut rows_by_class = [0; 3];
        let mut families = Vec::new();
        let mut nnz_of = vec![0; self.info.len()];
        for c in &self.families {
            for p in &c.plans {
                for &(_, r) in &p.emit {
                    nnz_of[self.family_of_row(r)] += p.free.len();
                }
            }
        }
        for (info, nnz) in self.families().iter().zip(nnz_of) {
            rows_by_class[info.class as usize] += info.rows.len();
            families.push(FamilyStats {
                name: info.name.clone(),
                class: info.class,
                blocks: info.blocks,
                rows: info.rows.len(),
                equality_rows: info.equality_rows,
                jacobian_nonzeros: nnz,
            });
        }
        Statistics {
            variables: self.template.len(),
            fixed: self.template.len() - self.n(),
            rows: self.m(),
            equality_rows: families.iter().map(|f| f.equality_rows).sum(),
            rows_by_class,
            families,
            terms: self
                .terms
                .iter()
                .map(|t| (t.entry.name.clone(), t.entry.class, t.plans.len()))
                .collect(),
            jacobian_nonzeros: self.jacobian_structure().0.len(),
            hessian_nonzeros: self.hessian_structure().0.len(),
        }
    }

    /// Recomputes, at `x`, the objective per term, the worst violation per family and of the
    /// variable bounds, and (with multipliers) the KKT residual.
    pub fn report(&self, x: &[f64], mult: Option<&Multipliers>) -> Result<PointReport, EvalError> {
        let tv = self.objective_terms(x)?;
        let terms: Vec<TermValue> = self
            .terms
            .iter()
            .zip(&tv)
            .map(|(t, &value)| TermValue {
                name: t.entry.name.clone(),
                value,
            })
            .collect();
        let mut g = vec![0.0; self.m()];
        self.constraints(x, &mut g)?;
        let mut families = Vec::new();
        for info in self.families() {
            let mut worst = 0.0;
            let mut at = None;
            let mut min_slack = f64::INFINITY;
            for r in info.rows.clone() {
                let (lo, hi) = (self.g_lower()[r], self.g_upper()[r]);
                let v = (lo - g[r]).max(g[r] - hi).max(0.0);
                min_slack = min_slack.min((g[r] - lo).min(hi - g[r]));
                if v > worst {
                    worst = v;
                    at = Some(r);
                }
            }
            families.push(FamilyViolation {
                name: info.name.clone(),
                worst,
                label: at.map(|r| self.row_label(r)),
                min_slack,
            });
        }
        let bound_violation = x
            .iter()
            .zip(self.x_lower().iter().zip(self.x_upper()))
            .map(|(&v, (&lo, &hi))| (lo - v).max(v - hi).max(0.0))
            .fold(0.0, f64::max);
        let max_violation = families
            .iter()
            .map(|f| f.worst)
            .fold(bound_violation, f64::max);
        let kkt = match mult {
            Some(m) => Some(self.kkt(x, &g, m, max_violation)?),
            None => None,
        };
        Ok(PointReport {
            objective: tv.iter().sum(),
            terms,
            families,
            bound_violation,
            max_violation,
            kkt,
        })
    }

    fn kkt(
        &self,
        x: &[f64],
        g: &[f64],
        m: &Multipliers,
        primal: f64,
    ) -> Result<KktReport, EvalError> {
        let n = self.n();
        let len = |what, v: &[f64], want| {
            if v.len() == want {
                Ok(())
            } else {
                Err(EvalError::Length {
                    what,
                    expected: want,
                    got: v.len(),
                })
            }
        };
        len("row multipliers", &m.rows, self.m())?;
        len("lower bound multipliers", &m.lower, n)?;
        len("upper bound multipliers", &m.upper, n)?;
        let mut r = vec![0.0; n];
        self.gradient(x, &mut r)?;
        let mut jv = vec![0.0; self.jacobian_structure().0.len()];
        self.jacobian_values(x, &mut jv)?;
        let (jr, jc) = self.jacobian_structure();
        for ((&i, &j), &v) in jr.iter().zip(jc).zip(&jv) {
            r[j] += v * m.rows[i];
        }
        let (mut comp, mut sign) = (0.0f64, 0.0f64);
        for j in 0..n {
            r[j] += m.upper[j] - m.lower[j];
            for (z, slack) in [
                (m.lower[j], x[j] - self.x_lower()[j]),
                (m.upper[j], self.x_upper()[j] - x[j]),
            ] {
                sign = sign.max(-z);
                if slack.is_infinite() {
                    sign = sign.max(z.abs());
                } else if z > 0.0 {
                    comp = comp.max(z * slack.abs());
                }
            }
        }
        for i in 0..self.m() {
            let (lo, hi, l) = (self.g_lower()[i], self.g_upper()[i], m.rows[i]);
            if lo == hi {
                continue;
            }
            let slack = if l > 0.0 { hi - g[i] } else { g[i] - lo };
            if slack.is_infinite() {
                sign = sign.max(l.abs());
            } else {
                comp = comp.max(l.abs() * slack.abs());
            }
        }
        let (wj, stat) = r
            .iter()
            .enumerate()
            .map(|(j, v)| (j, v.abs()))
            .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
        Ok(KktReport {
            stationarity: stat,
            complementarity: comp,
            sign,
            worst_variable: self.var_label(wj),
            residual: stat.max(comp).max(sign).max(primal),
        })
    }

    /// Compares the exact derivatives of every family and term with central differences at `x`
    /// (all blocks; the Hessian with deterministic pseudo-random weights in [0.5, 1.5]); an
    /// entry outside the tolerance gets a second look at a tenth of the step and then with
    /// one-sided differences, for a kink at `x` ([`autodiff::check_block`]), counted in
    /// [`FamilyCheck::refined`] and [`FamilyCheck::one_sided`].
    pub fn check_derivatives(
        &self,
        x: &[f64],
        opts: &CheckOptions,
    ) -> Result<Vec<FamilyCheck>, EvalError> {
        let full = self.full_point(x);
        if x.len() != self.n() {
            return Err(EvalError::Length {
                what: "x",
                expected: self.n(),
                got: x.len(),
            });
        }
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut weight = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            0.5 + (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut out = Vec::new();
        let all: Vec<&Compiled> = self.terms.iter().chain(self.families.iter()).collect();
        for c in all {
            let mut fc = FamilyCheck {
                name: c.entry.name.clone(),
                blocks: c.plans.len(),
                jacobian: (WorstEntry::default(), String::new()),
                hessian: (WorstEntry::default(), String::new()),
                curvature_if_linear: 0.0,
                refined: 0,
                one_sided: 0,
                worst_kink: None,
                passed: true,
            };
            for (b, p) in c.plans.iter().enumerate() {
                let local: Vec<f64> = p.inputs.iter().map(|&v| full[v]).collect();
                let w: Vec<f64> = (0..c.rows_per_block).map(|_| weight()).collect();
                let label = c.block_label(b);
                let chk = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    c.entry
                        .block
                        .check(&p.index, &local, c.rows_per_block, &w, opts)
                }))
                .map_err(|_| EvalError::Panicked {
                    family: c.entry.name.clone(),
                    label: label.clone(),
                    message: "panic during the derivative check".into(),
                })?;
                if worse(chk.jacobian.error, fc.jacobian.0.error) {
                    fc.jacobian = (chk.jacobian.clone(), label.clone());
                }
                if worse(chk.hessian.error, fc.hessian.0.error) {
                    fc.hessian = (chk.hessian.clone(), label.clone());
                }
                fc.refined += chk.refined;
                fc.one_sided += chk.one_sided;
                if let Some(k) = chk.worst_kink {
                    let off = |k: &KinkEntry| (k.ad - k.central).abs() / (1.0 + k.central.abs());
                    if fc.worst_kink.as_ref().is_none_or(|(w, _)| off(w) < off(&k)) {
                        fc.worst_kink = Some((k, label.clone()));
                    }
                }
                if c.entry.class == Class::Linear {
                    let k = local.len();
                    let mut h = vec![0.0; k * k];
                    c.entry.block.hessian(&p.index, None, &local, &w, &mut h);
                    fc.curvature_if_linear =
                        h.iter().fold(fc.curvature_if_linear, |a, v| a.max(v.abs()));
                }
                fc.passed &= chk.passed;
            }
            fc.passed &= fc.curvature_if_linear == 0.0;
            out.push(fc);
        }
        Ok(out)
    }
}
