//! `sqp`: a dense sequential quadratic programming backend in pure Rust, for problems with few
//! variables and many rows of which few are active (the planner's bounce and final posture
//! problems: 7 to 9 variables, hundreds to tens of thousands of rows).
//!
//! The algorithm (Nocedal and Wright, *Numerical Optimization*, 2nd ed., ch. 18: algorithm 18.3
//! with the l1 merit function of section 18.3 and second-order corrections of section 18.3):
//!
//! 1. At `x_k`, evaluate `f`, `grad f`, every row and its gradient (the Jacobian, densified),
//!    and the Hessian of the Lagrangian with the multipliers of the previous subproblem
//!    (exact, by the model's dual numbers). Where it is not positive definite, its eigenvalues
//!    are replaced by their absolute values, floored at `1e-8 max(1, |H|)`.
//! 2. Solve the QP `min 1/2 d^T B d + grad f^T d` subject to the rows and bounds linearised at
//!    `x_k`, by the dual active-set method of Goldfarb and Idnani (`sqp/qp.rs`): it adds only the
//!    rows it needs, so thousands of inactive rows cost one pass each. Where the linearisation
//!    is inconsistent, the elastic QP of Powell (as in Kraft's SLSQP) relaxes the violated rows
//!    by a fraction `xi` of their violation, with `1/2 rho xi^2` added to the objective.
//! 3. The QP's multipliers are the new estimates; `x_k` is a KKT point when the model's residual
//!    with them (stationarity, complementarity, the largest violation) is below the tolerances:
//!    the solve stops there, returning `x_k` and those multipliers.
//! 4. Otherwise a backtracking (Armijo) line search on `f + nu * sum violations`, `nu` at least
//!    1.5 times the largest multiplier and large enough for descent, tries `x_k + d`, then once a
//!    second-order correction (the QP again with the rows evaluated at `x_k + d`, against the
//!    Maratos effect), then `x_k + alpha d` for halving `alpha`.
//!
//! The stopping rule is stated in the model's own terms, so that a success here is a success
//! of the recheck by construction: the largest violation at most a tenth of `feasibility_tol`
//! (the recheck's own bound), and stationarity and complementarity at most
//! `tol * max(1, |grad f|_inf)`, unscaled. Iterates stay inside the variable bounds.
//!
//! The Jacobian is stored dense (`m x n`), so [`Sqp`] takes problems of at most
//! [`MAX_VARIABLES`] variables; [`crate::Solver::supports`] says so for larger ones.

mod dense;
mod qp;

use std::ops::ControlFlow;

use nlp_core::{EvalError, Multipliers, Problem};

use crate::result::{finish, RawOutcome, SolveClock};
use crate::solver::{check_positive, SettingsError};
use crate::Unsupported;
use crate::{Availability, Iterate, Observer, SolveResult, Solver, SolverError, Start, Status};
use dense::{positive_definite, Square};
use qp::{QpError, QpRows, Side};

/// The most variables [`Sqp`] takes (its Jacobian and Hessian are dense).
pub const MAX_VARIABLES: usize = 200;

/// Settings of [`Sqp`].
#[derive(Clone, Debug, PartialEq)]
pub struct SqpSettings {
    /// Stationarity and complementarity tolerance, relative to `max(1, |grad f|_inf)` (default
    /// 1e-8).
    pub tol: f64,
    /// The recheck's bound on the violation (default 1e-6); the solve itself stops only at a
    /// tenth of it.
    pub feasibility_tol: f64,
    /// Iteration limit (default 500).
    pub max_iter: usize,
    /// The solve also stops, [`Status::Acceptable`], after `acceptable_iter` consecutive
    /// iterates whose stationarity and complementarity are at most `acceptable_tol *
    /// max(1, |grad f|_inf)` with the violation within the stopping bound (defaults 1e-6 and
    /// 15, Ipopt's).
    pub acceptable_tol: f64,
    /// See `acceptable_tol`.
    pub acceptable_iter: usize,
    /// Limit on the constraint additions and drops of one QP (default 50 (n + 10)).
    pub max_qp_steps: Option<usize>,
}

impl Default for SqpSettings {
    fn default() -> Self {
        SqpSettings {
            tol: 1e-8,
            feasibility_tol: 1e-6,
            max_iter: 500,
            acceptable_tol: 1e-6,
            acceptable_iter: 15,
            max_qp_steps: None,
        }
    }
}

impl SqpSettings {
    /// Checks every setting, naming the one at fault.
    pub fn validate(&self) -> Result<(), SettingsError> {
        check_positive("tol", self.tol)?;
        check_positive("feasibility_tol", self.feasibility_tol)?;
        check_positive("acceptable_tol", self.acceptable_tol)?;
        if self.max_iter == 0 {
            return Err(SettingsError {
                name: "max_iter",
                value: "0".into(),
                requirement: "must be at least 1",
            });
        }
        if self.max_qp_steps == Some(0) {
            return Err(SettingsError {
                name: "max_qp_steps",
                value: "0".into(),
                requirement: "must be at least 1",
            });
        }
        Ok(())
    }
}

/// The SQP backend (see the module documentation).
#[derive(Clone, Debug, Default)]
pub struct Sqp {
    /// Its settings.
    pub settings: SqpSettings,
}

impl Sqp {
    /// With the given settings.
    pub fn new(settings: SqpSettings) -> Self {
        Sqp { settings }
    }
}

impl Solver for Sqp {
    fn name(&self) -> &str {
        "sqp"
    }

    fn available(&self) -> Availability {
        Availability::Available
    }

    fn supports(&self, p: &Problem) -> Result<(), Unsupported> {
        if p.n() > MAX_VARIABLES {
            return Err(Unsupported {
                solver: "sqp".into(),
                reason: format!(
                    "{} variables: the dense SQP takes at most {MAX_VARIABLES}",
                    p.n()
                ),
            });
        }
        Ok(())
    }

    fn feasibility_tol(&self) -> f64 {
        self.settings.feasibility_tol
    }

    fn solve(
        &self,
        p: &Problem,
        start: &Start,
        obs: &mut dyn Observer,
    ) -> Result<SolveResult, SolverError> {
        crate::solver::precheck(self, p, start)?;
        self.settings.validate()?;
        let clock = SolveClock::start(p);
        let raw = Run::new(p, &self.settings).solve(start, obs);
        Ok(finish("sqp", p, clock, raw, self.settings.feasibility_tol))
    }
}

/// The model's values at one point.
struct Point {
    x: Vec<f64>,
    f: f64,
    g: Vec<f64>,
}

/// The first-order data at a point: the objective's gradient and the dense Jacobian.
struct Slope {
    grad: Vec<f64>,
    jac: Vec<f64>,
}

/// Multiplier estimates in Ipopt's convention.
#[derive(Clone)]
struct Duals {
    rows: Vec<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
}

/// One solve's state.
struct Run<'a> {
    p: &'a Problem,
    s: &'a SqpSettings,
    n: usize,
    m: usize,
    jac_vals: Vec<f64>,
    eval_error: Option<EvalError>,
    qp_steps: usize,
}

/// What a subproblem gives: the step, the multipliers, and the fraction `xi` of the violation
/// that the elastic QP left (0 for the plain QP).
struct Step {
    d: Vec<f64>,
    duals: Duals,
    xi: f64,
}

impl<'a> Run<'a> {
    fn new(p: &'a Problem, s: &'a SqpSettings) -> Self {
        Run {
            p,
            s,
            n: p.n(),
            m: p.m(),
            jac_vals: vec![0.0; p.jacobian_structure().0.len()],
            eval_error: None,
            qp_steps: s.max_qp_steps.unwrap_or(50 * (p.n() + 10)),
        }
    }

    fn note(&mut self, e: EvalError) {
        self.eval_error.get_or_insert(e);
    }

    /// f and g at `x`; `None` (the error noted) where the model cannot evaluate them.
    fn point(&mut self, x: Vec<f64>) -> Option<Point> {
        let f = match self.p.objective(&x) {
            Ok(f) => f,
            Err(e) => {
                self.note(e);
                return None;
            }
        };
        let mut g = vec![0.0; self.m];
        if let Err(e) = self.p.constraints(&x, &mut g) {
            self.note(e);
            return None;
        }
        Some(Point { x, f, g })
    }

    /// grad f and the dense Jacobian at `pt` (its rows are recomputed with the Jacobian).
    fn slope(&mut self, pt: &mut Point) -> Result<Slope, EvalError> {
        let mut grad = vec![0.0; self.n];
        self.p.gradient(&pt.x, &mut grad)?;
        self.p
            .constraints_and_jacobian(&pt.x, &mut pt.g, &mut self.jac_vals)?;
        let (rows, cols) = self.p.jacobian_structure();
        let mut jac = vec![0.0; self.m * self.n];
        for ((&i, &j), &v) in rows.iter().zip(cols).zip(&self.jac_vals) {
            jac[i * self.n + j] = v;
        }
        Ok(Slope { grad, jac })
    }

    /// The Hessian of the Lagrangian at `x`, dense and made positive definite.
    fn hessian(&self, x: &[f64], duals: &Duals) -> Result<Square, EvalError> {
        let (hr, hc) = self.p.hessian_structure();
        let mut vals = vec![0.0; hr.len()];
        self.p.hessian_values(x, 1.0, &duals.rows, &mut vals)?;
        let mut h = Square::zeros(self.n);
        for ((&i, &j), &v) in hr.iter().zip(hc).zip(&vals) {
            h.set(i, j, h.at(i, j) + v);
            if i != j {
                h.set(j, i, h.at(j, i) + v);
            }
        }
        let floor = 1e-8 * h.max_abs().max(1.0);
        Ok(positive_definite(&h, floor).0)
    }

    /// The sum and the largest of the row violations at `g`.
    fn violation(&self, g: &[f64]) -> (f64, f64) {
        let (lo, hi) = (self.p.g_lower(), self.p.g_upper());
        g.iter()
            .zip(lo.iter().zip(hi))
            .map(|(&v, (&l, &h))| (l - v).max(v - h).max(0.0))
            .fold((0.0, 0.0), |(s, m), v| (s + v, f64::max(m, v)))
    }

    /// The subproblem at `pt` (plain, then elastic where the plain one is infeasible).
    fn subproblem(&self, pt: &Point, sl: &Slope, b: &Square) -> Result<Step, QpError> {
        let (n, m) = (self.n, self.m);
        let (gl, gu) = (self.p.g_lower(), self.p.g_upper());
        let lo: Vec<f64> = (0..m).map(|i| gl[i] - pt.g[i]).collect();
        let hi: Vec<f64> = (0..m).map(|i| gu[i] - pt.g[i]).collect();
        let xlo: Vec<f64> = (0..n).map(|j| self.p.x_lower()[j] - pt.x[j]).collect();
        let xhi: Vec<f64> = (0..n).map(|j| self.p.x_upper()[j] - pt.x[j]).collect();
        let rows = QpRows {
            n,
            a: &sl.jac,
            lo: &lo,
            hi: &hi,
            xlo: &xlo,
            xhi: &xhi,
        };
        match qp::solve(b, &sl.grad, &rows, self.qp_steps) {
            Ok(sol) => Ok(Step {
                duals: self.duals(&sol.active, n),
                d: sol.d,
                xi: 0.0,
            }),
            Err(QpError::Infeasible) | Err(QpError::TooManySteps) => {
                self.elastic(b, sl, &lo, &hi, &xlo, &xhi)
            }
            Err(e) => Err(e),
        }
    }

    /// The elastic subproblem in `(d, xi)`: each violated row must lose the fraction `1 - xi`
    /// of its violation, `xi` in [0, 1], with `1/2 rho xi^2` added to the objective.
    fn elastic(
        &self,
        b: &Square,
        sl: &Slope,
        lo: &[f64],
        hi: &[f64],
        xlo: &[f64],
        xhi: &[f64],
    ) -> Result<Step, QpError> {
        let (n, m) = (self.n, self.m);
        let n1 = n + 1;
        let mut a = vec![0.0; m * n1];
        let (mut lo1, mut hi1) = (lo.to_vec(), hi.to_vec());
        for i in 0..m {
            a[i * n1..i * n1 + n].copy_from_slice(&sl.jac[i * n..(i + 1) * n]);
            // At d = 0 the row's value is 0: lo > 0 is a violated lower side, hi < 0 an upper.
            let coef = if lo[i] == hi[i] {
                lo[i]
            } else if lo[i] > 0.0 {
                hi1[i] = hi[i] + lo[i];
                lo[i]
            } else if hi[i] < 0.0 {
                lo1[i] = lo[i] + hi[i];
                hi[i]
            } else {
                0.0
            };
            a[i * n1 + n] = coef;
        }
        let mut g1 = Square::zeros(n1);
        for i in 0..n {
            for j in 0..n {
                g1.set(i, j, b.at(i, j));
            }
        }
        let rho = 1e2 * b.max_abs().max(1.0);
        g1.set(n, n, rho);
        let mut c1 = sl.grad.clone();
        c1.push(0.0);
        let (mut xlo1, mut xhi1) = (xlo.to_vec(), xhi.to_vec());
        xlo1.push(0.0);
        xhi1.push(1.0);
        let rows = QpRows {
            n: n1,
            a: &a,
            lo: &lo1,
            hi: &hi1,
            xlo: &xlo1,
            xhi: &xhi1,
        };
        let sol = qp::solve(&g1, &c1, &rows, self.qp_steps)?;
        let xi = sol.d[n];
        let mut d = sol.d;
        d.truncate(n);
        let active: Vec<(Side, f64)> = sol
            .active
            .into_iter()
            .filter(|(s, _)| s.row != m + n)
            .collect();
        Ok(Step {
            duals: self.duals(&active, n),
            d,
            xi,
        })
    }

    /// Ipopt-convention multipliers from the QP's active sides (`n` variables in the QP's
    /// bound numbering).
    fn duals(&self, active: &[(Side, f64)], n: usize) -> Duals {
        let m = self.m;
        let mut out = Duals {
            rows: vec![0.0; m],
            lower: vec![0.0; self.n],
            upper: vec![0.0; self.n],
        };
        for &(s, u) in active {
            if s.row < m {
                out.rows[s.row] += if s.upper { u } else { -u };
            } else {
                let j = s.row - m;
                debug_assert!(j < n);
                match (s.upper, u >= 0.0) {
                    (true, _) => out.upper[j] += u,
                    (false, true) => out.lower[j] += u,
                    (false, false) => out.upper[j] -= u,
                }
            }
        }
        out
    }

    /// The KKT residual at `pt` with `duals`: (stationarity, complementarity).
    fn kkt(&self, pt: &Point, sl: &Slope, duals: &Duals) -> (f64, f64) {
        let (n, m) = (self.n, self.m);
        let mut r = sl.grad.clone();
        for i in 0..m {
            let l = duals.rows[i];
            if l != 0.0 {
                for j in 0..n {
                    r[j] += sl.jac[i * n + j] * l;
                }
            }
        }
        let (xl, xu) = (self.p.x_lower(), self.p.x_upper());
        let mut comp = 0.0f64;
        for j in 0..n {
            r[j] += duals.upper[j] - duals.lower[j];
            if duals.lower[j] != 0.0 {
                comp = comp.max(duals.lower[j] * (pt.x[j] - xl[j]).abs());
            }
            if duals.upper[j] != 0.0 {
                comp = comp.max(duals.upper[j] * (xu[j] - pt.x[j]).abs());
            }
        }
        let (gl, gu) = (self.p.g_lower(), self.p.g_upper());
        for i in 0..m {
            let l = duals.rows[i];
            if l != 0.0 && gl[i] != gu[i] {
                let slack = if l > 0.0 {
                    gu[i] - pt.g[i]
                } else {
                    pt.g[i] - gl[i]
                };
                comp = comp.max(l.abs() * slack.abs());
            }
        }
        (r.iter().fold(0.0, |a, v| a.max(v.abs())), comp)
    }

    fn outcome(
        &self,
        status: Status,
        native: &str,
        x: Vec<f64>,
        duals: Option<Duals>,
        it: usize,
    ) -> RawOutcome {
        RawOutcome {
            status,
            native_status: native.to_string(),
            x,
            multipliers: duals.map(|d| Multipliers {
                rows: d.rows,
                lower: d.lower,
                upper: d.upper,
            }),
            iterations: Some(it),
            eval_error: self.eval_error.clone(),
        }
    }

    fn solve(mut self, start: &Start, obs: &mut dyn Observer) -> RawOutcome {
        let (n, m) = (self.n, self.m);
        let (xl, xu) = (self.p.x_lower().to_vec(), self.p.x_upper().to_vec());
        let x0: Vec<f64> = (0..n).map(|j| start.x[j].clamp(xl[j], xu[j])).collect();
        let mut duals = match &start.multipliers {
            Some(mu) => Duals {
                rows: mu.rows.clone(),
                lower: mu.lower.clone(),
                upper: mu.upper.clone(),
            },
            None => Duals {
                rows: vec![0.0; m],
                lower: vec![0.0; n],
                upper: vec![0.0; n],
            },
        };
        let Some(mut pt) = self.point(x0.clone()) else {
            return self.outcome(
                Status::EvaluationError {
                    family: "?".into(),
                    error: self.eval_error.clone().expect("noted"),
                },
                "evaluation failed at the start",
                x0,
                None,
                0,
            );
        };
        let mut nu = 0.0f64;
        let mut it = 0;
        let mut acceptable_run = 0;
        loop {
            let derivatives = match self.slope(&mut pt) {
                Ok(sl) => self.hessian(&pt.x, &duals).map(|b| (sl, b)),
                Err(e) => Err(e),
            };
            let (sl, b) = match derivatives {
                Ok(v) => v,
                Err(e) => {
                    self.note(e);
                    return self.outcome(
                        Status::NumericalTrouble,
                        "evaluation failed",
                        pt.x,
                        Some(duals),
                        it,
                    );
                }
            };
            let step = match self.subproblem(&pt, &sl, &b) {
                Ok(s) => s,
                Err(e) => {
                    return self.outcome(
                        Status::NumericalTrouble,
                        &format!("QP failed: {e:?}"),
                        pt.x,
                        Some(duals),
                        it,
                    );
                }
            };
            let (v_sum, v_max) = self.violation(&pt.g);
            let (stat, comp) = self.kkt(&pt, &sl, &step.duals);
            let scale = sl.grad.iter().fold(1.0f64, |a, v| a.max(v.abs()));
            let report = Iterate {
                iteration: it,
                objective: pt.f,
                inf_pr: v_max,
                inf_du: Some(stat),
                restoration: step.xi > 0.0,
            };
            if let ControlFlow::Break(()) = obs.iteration(&report) {
                return self.outcome(
                    Status::Stopped,
                    "stopped by the observer",
                    pt.x,
                    Some(step.duals),
                    it,
                );
            }
            if v_max <= 0.1 * self.s.feasibility_tol
                && stat <= self.s.tol * scale
                && comp <= self.s.tol * scale
            {
                return self.outcome(Status::Optimal, "converged", pt.x, Some(step.duals), it);
            }
            let acceptable = v_max <= 0.1 * self.s.feasibility_tol
                && stat.max(comp) <= self.s.acceptable_tol * scale;
            acceptable_run = if acceptable { acceptable_run + 1 } else { 0 };
            if acceptable_run >= self.s.acceptable_iter {
                return self.outcome(
                    Status::Acceptable,
                    "acceptable level",
                    pt.x,
                    Some(step.duals),
                    it,
                );
            }
            if it >= self.s.max_iter {
                return self.outcome(
                    Status::MaxIterations,
                    "iteration limit",
                    pt.x,
                    Some(step.duals),
                    it,
                );
            }
            it += 1;
            // Penalty: above the multipliers, and large enough for descent.
            // Powell's rule: nu follows the multipliers down as well as up (an elastic QP's
            // multipliers measure its relaxation and are left out).
            if step.xi == 0.0 {
                let lmax = step.duals.rows.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                nu = (1.1 * lmax).max(0.5 * (nu + 1.1 * lmax));
            }
            let gd: f64 = sl.grad.iter().zip(&step.d).map(|(a, b)| a * b).sum();
            let dbd = b.quad(&step.d);
            let lin = (1.0 - step.xi) * v_sum;
            // (Below the stopping bound the violation is round-off: no penalty is sized on it.)
            if lin > 0.0 && v_max > 0.1 * self.s.feasibility_tol {
                let need = (gd + 0.5 * dbd) / (0.5 * lin);
                if need > nu {
                    nu = need;
                }
            }
            let merit = |f: f64, vs: f64| f + nu * vs;
            let phi0 = merit(pt.f, v_sum);
            let dphi = gd - nu * lin;
            let dnorm = step.d.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let xnorm = pt.x.iter().fold(1.0f64, |a, v| a.max(v.abs()));
            if dnorm <= 1e-15 * xnorm {
                let status = if v_max <= self.s.feasibility_tol && stat.max(comp) <= 1e-6 * scale {
                    Status::Acceptable
                } else {
                    Status::NumericalTrouble
                };
                return self.outcome(status, "step too small", pt.x, Some(step.duals), it);
            }
            let trial_x = |alpha: f64, d: &[f64]| -> Vec<f64> {
                (0..n)
                    .map(|j| (pt.x[j] + alpha * d[j]).clamp(xl[j], xu[j]))
                    .collect()
            };
            let eta = 1e-4;
            // Decreases below round-off are not asked for: a step that changes the merit by
            // no more than that is as good as any near a solution.
            let noise = 1e-14 * phi0.abs().max(1.0);
            let phi0 = phi0 + noise;
            let mut accepted = None;
            // Full step.
            if let Some(t) = self.point(trial_x(1.0, &step.d)) {
                let vs = self.violation(&t.g).0;
                if merit(t.f, vs) <= phi0 + eta * dphi {
                    accepted = Some(t);
                } else {
                    // Second-order correction: the QP with the rows' values at x + d.
                    let mut corr = Point {
                        x: pt.x.clone(),
                        f: pt.f,
                        g: pt.g.clone(),
                    };
                    for i in 0..m {
                        let jd: f64 = (0..n).map(|j| sl.jac[i * n + j] * step.d[j]).sum();
                        corr.g[i] = t.g[i] - jd;
                    }
                    if let Ok(soc) = self.subproblem(&corr, &sl, &b) {
                        if soc.xi == 0.0 {
                            if let Some(t2) = self.point(trial_x(1.0, &soc.d)) {
                                let vs2 = self.violation(&t2.g).0;
                                if merit(t2.f, vs2) <= phi0 + eta * dphi {
                                    accepted = Some(t2);
                                }
                            }
                        }
                    }
                }
            }
            let mut alpha = 1.0;
            while accepted.is_none() {
                alpha *= 0.5;
                if alpha < 1e-12 {
                    break;
                }
                if let Some(t) = self.point(trial_x(alpha, &step.d)) {
                    let vs = self.violation(&t.g).0;
                    if merit(t.f, vs) <= phi0 + eta * alpha * dphi {
                        accepted = Some(t);
                    }
                }
            }
            match accepted {
                Some(t) => {
                    pt = t;
                    // The elastic QP's multipliers measure the relaxation, not the problem's
                    // curvature: the next Hessian keeps the last plain ones.
                    if step.xi == 0.0 {
                        duals = step.duals;
                    }
                }
                None => {
                    let status =
                        if v_max <= self.s.feasibility_tol && stat.max(comp) <= 1e-6 * scale {
                            Status::Acceptable
                        } else {
                            Status::NumericalTrouble
                        };
                    return self.outcome(status, "line search failed", pt.x, Some(step.duals), it);
                }
            }
        }
    }
}
