//! The callbacks that connect NLopt's C interface (declared in `sys.rs`) to a [`Problem`], and
//! one solve.
//!
//! Every `unsafe` block of the NLopt backend is in this file or `sys.rs`.

use std::any::Any;
use std::ffi::{c_double, c_int, c_uint, c_void};
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

use nlp_core::{EvalError, Problem};

use super::sys::*;
use super::{map_status, NloptSettings};
use crate::result::{finish, RawOutcome, SolveClock};
use crate::{Iterate, Observer, SolveResult, SolverError, Start};

/// One side of a constraint row as NLopt sees it: `sign * (g[row] - bound)`, `<= 0` or `= 0`.
#[derive(Clone, Copy)]
struct Side {
    row: usize,
    sign: f64,
    bound: f64,
}

/// State shared with the callbacks through NLopt's data pointer.
struct Context<'a> {
    p: &'a Problem,
    obs: &'a mut dyn Observer,
    opt: NloptOpt,
    n: usize,
    ineq: Vec<Side>,
    eq: Vec<Side>,
    /// Constraint values and dense Jacobian (m x n, row-major) at `cache_x`.
    g: Vec<f64>,
    jac: Vec<f64>,
    jac_vals: Vec<f64>,
    cache_x: Option<Vec<f64>>,
    jac_ok: bool,
    /// Objective evaluations so far.
    evaluations: usize,
    /// The last objective evaluation, not yet shown to the observer, and its point.
    pending: Option<(Iterate, Vec<f64>)>,
    eval_error: Option<EvalError>,
    panic: Option<Box<dyn Any + Send>>,
    /// When the solve started, and its time limit: the callbacks force-stop NLopt once it is
    /// passed.
    started: Instant,
    time_limit: Duration,
    /// Set when the callbacks stopped NLopt for the time limit.
    timed_out: bool,
}

impl Context<'_> {
    fn stop(&mut self) {
        // SAFETY: `opt` is the live optimizer of this solve; force_stop may be called from a
        // callback.
        unsafe { nlopt_force_stop(self.opt) };
    }

    /// Force-stops NLopt once the time limit is passed.
    fn check_time(&mut self) {
        if !self.timed_out && self.started.elapsed() > self.time_limit {
            self.timed_out = true;
            self.stop();
        }
    }

    /// Shows the pending iterate to the observer; stops NLopt if asked to.
    fn flush(&mut self) {
        if let Some((it, _)) = self.pending.take() {
            if self.obs.iteration(&it).is_break() {
                self.stop();
            }
        }
    }

    /// Fills the constraint (and, if `with_jac`, Jacobian) cache at x.
    fn constraints_at(&mut self, x: &[f64], with_jac: bool) -> Result<(), EvalError> {
        if self.cache_x.as_deref() != Some(x) {
            self.cache_x = None;
            self.jac_ok = false;
            self.p.constraints(x, &mut self.g)?;
            self.cache_x = Some(x.to_vec());
        }
        if with_jac && !self.jac_ok {
            self.p.jacobian_values(x, &mut self.jac_vals)?;
            self.jac.iter_mut().for_each(|v| *v = 0.0);
            let (rows, cols) = self.p.jacobian_structure();
            for ((&r, &c), &v) in rows.iter().zip(cols).zip(&self.jac_vals) {
                self.jac[r * self.n + c] += v;
            }
            self.jac_ok = true;
        }
        Ok(())
    }

    /// Writes the values (and gradients) of `sides` at x; updates the pending iterate's
    /// violation when it is at the same point.
    fn write_sides(
        &mut self,
        equality: bool,
        x: &[f64],
        result: &mut [f64],
        grad: Option<&mut [f64]>,
    ) -> Result<(), EvalError> {
        self.constraints_at(x, grad.is_some())?;
        let sides = if equality { &self.eq } else { &self.ineq };
        let mut worst = 0.0_f64;
        for (k, s) in sides.iter().enumerate() {
            let v = s.sign * (self.g[s.row] - s.bound);
            result[k] = v;
            worst = worst.max(if equality { v.abs() } else { v.max(0.0) });
        }
        if let Some(grad) = grad {
            for (k, s) in sides.iter().enumerate() {
                let src = &self.jac[s.row * self.n..(s.row + 1) * self.n];
                for (dst, &d) in grad[k * self.n..(k + 1) * self.n].iter_mut().zip(src) {
                    *dst = s.sign * d;
                }
            }
        }
        if let Some((it, px)) = &mut self.pending {
            if px.as_slice() == x {
                it.inf_pr = if it.inf_pr.is_nan() {
                    worst
                } else {
                    it.inf_pr.max(worst)
                };
            }
        }
        Ok(())
    }

    /// Records an evaluation error and stops NLopt.
    fn fail(&mut self, e: EvalError) {
        self.eval_error.get_or_insert(e);
        self.stop();
    }
}

/// Runs a callback body with the context, catching panics; on error or panic, force-stops.
fn guarded(data: *mut c_void, body: impl FnOnce(&mut Context<'_>) -> Result<(), EvalError>) {
    // SAFETY: `data` is the `&mut Context` that `solve` registered; it outlives
    // nlopt_optimize, and NLopt calls back on the calling thread one callback at a time.
    let ctx = unsafe { &mut *(data as *mut Context<'_>) };
    match catch_unwind(AssertUnwindSafe(|| body(&mut *ctx))) {
        Ok(Ok(())) => {}
        Ok(Err(e)) => ctx.fail(e),
        Err(payload) => {
            ctx.panic.get_or_insert(payload);
            ctx.stop();
        }
    }
}

extern "C" fn objective(
    n: c_uint,
    x: *const c_double,
    grad: *mut c_double,
    data: *mut c_void,
) -> c_double {
    let mut value = f64::NAN;
    guarded(data, |ctx| {
        ctx.check_time();
        ctx.flush();
        // SAFETY: NLopt passes x of length n, and grad of length n or null.
        let x = unsafe { std::slice::from_raw_parts(x, n as usize) };
        value = ctx.p.objective(x)?;
        if !grad.is_null() {
            // SAFETY: non-null grad has length n and is ours to write.
            let grad = unsafe { std::slice::from_raw_parts_mut(grad, n as usize) };
            ctx.p.gradient(x, grad)?;
        }
        let constrained = !(ctx.ineq.is_empty() && ctx.eq.is_empty());
        let it = Iterate {
            iteration: ctx.evaluations,
            objective: value,
            inf_pr: if constrained { f64::NAN } else { 0.0 },
            inf_du: None,
            restoration: false,
        };
        ctx.evaluations += 1;
        ctx.pending = Some((it, x.to_vec()));
        if !constrained {
            ctx.flush();
        }
        Ok(())
    });
    value
}

fn mconstraint(
    equality: bool,
    m: c_uint,
    result: *mut c_double,
    n: c_uint,
    x: *const c_double,
    grad: *mut c_double,
    data: *mut c_void,
) {
    guarded(data, |ctx| {
        let (m, n) = (m as usize, n as usize);
        // SAFETY: NLopt passes result of length m, x of length n, grad of length m*n or null.
        let (result, x) = unsafe {
            (
                std::slice::from_raw_parts_mut(result, m),
                std::slice::from_raw_parts(x, n),
            )
        };
        let grad = if grad.is_null() {
            None
        } else {
            // SAFETY: non-null grad has length m*n and is ours to write.
            Some(unsafe { std::slice::from_raw_parts_mut(grad, m * n) })
        };
        ctx.check_time();
        ctx.write_sides(equality, x, result, grad)
    })
}

extern "C" fn inequalities(
    m: c_uint,
    result: *mut c_double,
    n: c_uint,
    x: *const c_double,
    grad: *mut c_double,
    data: *mut c_void,
) {
    mconstraint(false, m, result, n, x, grad, data)
}

extern "C" fn equalities(
    m: c_uint,
    result: *mut c_double,
    n: c_uint,
    x: *const c_double,
    grad: *mut c_double,
    data: *mut c_void,
) {
    mconstraint(true, m, result, n, x, grad, data)
}

/// Splits the rows into NLopt's equalities and one-sided inequalities.
fn sides(p: &Problem) -> (Vec<Side>, Vec<Side>) {
    let (mut ineq, mut eq) = (Vec::new(), Vec::new());
    for (row, (&lo, &up)) in p.g_lower().iter().zip(p.g_upper()).enumerate() {
        if lo == up {
            eq.push(Side {
                row,
                sign: 1.0,
                bound: lo,
            });
            continue;
        }
        if up.is_finite() {
            ineq.push(Side {
                row,
                sign: 1.0,
                bound: up,
            });
        }
        if lo.is_finite() {
            ineq.push(Side {
                row,
                sign: -1.0,
                bound: lo,
            });
        }
    }
    (ineq, eq)
}

/// One NLopt solve.
pub(super) fn solve(
    s: &NloptSettings,
    p: &Problem,
    start: &Start,
    obs: &mut dyn Observer,
) -> Result<SolveResult, SolverError> {
    let name = s.algorithm.name();
    let (n, m) = (p.n(), p.m());
    let too_large = |what, value| SolverError::TooLarge {
        solver: name.into(),
        what,
        value,
    };
    let n_u = c_uint::try_from(n).map_err(|_| too_large("n", n))?;
    let (ineq, eq) = sides(p);
    let n_ineq = c_uint::try_from(ineq.len()).map_err(|_| too_large("inequalities", ineq.len()))?;
    let n_eq = c_uint::try_from(eq.len()).map_err(|_| too_large("equalities", eq.len()))?;

    // The time limit covers the model's recheck too (issue 25, item 12).
    let clock = SolveClock::start(p).with_limit(s.maxtime);
    let clock_start = Instant::now();
    let (lb, ub) = (p.x_lower().to_vec(), p.x_upper().to_vec());
    let mut x: Vec<f64> = start
        .x
        .iter()
        .zip(lb.iter().zip(&ub))
        .map(|(&v, (&l, &u))| v.max(l).min(u))
        .collect();
    let mut ctx = Context {
        p,
        obs,
        opt: std::ptr::null_mut(),
        n,
        ineq,
        eq,
        g: vec![0.0; m],
        jac: vec![0.0; m * n],
        jac_vals: vec![0.0; p.jacobian_structure().0.len()],
        cache_x: None,
        jac_ok: false,
        evaluations: 0,
        pending: None,
        eval_error: None,
        panic: None,
        started: clock_start,
        time_limit: Duration::from_secs_f64(s.maxtime),
        timed_out: false,
    };
    // SAFETY: any algorithm code and dimension are accepted; null on failure.
    let raw = unsafe { nlopt_create(s.algorithm.code(), n_u) };
    if raw.is_null() {
        return Err(SolverError::Native {
            solver: name.into(),
            message: "nlopt_create returned null".into(),
        });
    }
    let h = Handle(raw);
    ctx.opt = h.0;
    let data: *mut c_void = (&mut ctx as *mut Context<'_>).cast();
    let ineq_tol = vec![s.constraint_tol; ctx.ineq.len()];
    let eq_tol = vec![s.constraint_tol; ctx.eq.len()];
    // SAFETY (all calls in this block): `h.0` is a valid optimizer; the arrays have the lengths
    // NLopt reads (n for bounds, m for tolerances) and are copied by the calls; `data` points to
    // `ctx`, which outlives nlopt_optimize, the only place the callbacks run.
    unsafe {
        h.check(
            "objective",
            String::new(),
            nlopt_set_min_objective(h.0, objective, data),
        )?;
        h.check(
            "lower bounds",
            format!("{lb:?}"),
            nlopt_set_lower_bounds(h.0, lb.as_ptr()),
        )?;
        h.check(
            "upper bounds",
            format!("{ub:?}"),
            nlopt_set_upper_bounds(h.0, ub.as_ptr()),
        )?;
        if n_ineq > 0 {
            let code = nlopt_add_inequality_mconstraint(
                h.0,
                n_ineq,
                inequalities,
                data,
                ineq_tol.as_ptr(),
            );
            h.check("inequality constraints", format!("{n_ineq} rows"), code)?;
        }
        if n_eq > 0 {
            let code = nlopt_add_equality_mconstraint(h.0, n_eq, equalities, data, eq_tol.as_ptr());
            h.check("equality constraints", format!("{n_eq} rows"), code)?;
        }
        h.check(
            "xtol_rel",
            s.xtol_rel.to_string(),
            nlopt_set_xtol_rel(h.0, s.xtol_rel),
        )?;
        h.check(
            "ftol_rel",
            s.ftol_rel.to_string(),
            nlopt_set_ftol_rel(h.0, s.ftol_rel),
        )?;
        if let Some(t) = s.xtol_abs {
            h.check("xtol_abs", t.to_string(), nlopt_set_xtol_abs1(h.0, t))?;
        }
        if let Some(t) = s.ftol_abs {
            h.check("ftol_abs", t.to_string(), nlopt_set_ftol_abs(h.0, t))?;
        }
        h.check(
            "maxeval",
            s.maxeval.to_string(),
            nlopt_set_maxeval(h.0, s.maxeval as c_int),
        )?;
        h.check(
            "maxtime",
            s.maxtime.to_string(),
            nlopt_set_maxtime(h.0, s.maxtime),
        )?;
    }
    let mut f = f64::NAN;
    // SAFETY: x has length n; f is a valid out-pointer; callbacks get `data` as set above.
    let code = unsafe { nlopt_optimize(h.0, x.as_mut_ptr(), &mut f) };
    let errmsg = if code < 0 { h.errmsg() } else { String::new() };
    drop(h);
    ctx.opt = std::ptr::null_mut();
    if let Some(payload) = ctx.panic.take() {
        resume_unwind(payload);
    }
    // The last evaluation, shown without a chance to stop (the solve is over).
    if let Some((it, _)) = ctx.pending.take() {
        let _ = ctx.obs.iteration(&it);
    }
    let (mut status, code_name) = map_status(code);
    if code == -5 && ctx.eval_error.is_none() {
        status = if ctx.timed_out {
            crate::Status::MaxTime
        } else {
            crate::Status::Stopped
        };
    }
    let native_status = if errmsg.is_empty() {
        format!(
            "{code} {code_name}{}",
            if ctx.timed_out {
                " (time limit, stopped by the model's callbacks)"
            } else {
                ""
            }
        )
    } else {
        format!("{code} {code_name}: {errmsg}")
    };
    let raw = RawOutcome {
        status,
        native_status,
        x,
        multipliers: None,
        iterations: None,
        eval_error: ctx.eval_error,
    };
    Ok(finish(name, p, clock, raw, s.feasibility_tol))
}
