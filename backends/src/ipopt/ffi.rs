//! The callbacks that connect Ipopt's C interface (declared in `sys.rs`) to a [`Problem`],
//! and one solve under the process-wide lock.
//!
//! Every `unsafe` block of the Ipopt backend is in this file or `sys.rs`.

use std::any::Any;
use std::ops::ControlFlow;
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use nlp_core::{EvalError, Multipliers, Problem};

use super::sys::*;
use super::{map_status, Hessian, IpoptSettings, MuStrategy, OptionValue, CONSTR_VIOL_SHARE};
use crate::result::{finish, RawOutcome, SolveClock};
use crate::{Iterate, Observer, SolveResult, SolverError, Start, Status};

/// Serialises every Ipopt solve in the process: Debian's MUMPS is not thread-safe.
static IPOPT_LOCK: Mutex<()> = Mutex::new(());

/// State shared with the callbacks through Ipopt's `user_data` pointer.
struct Context<'a> {
    p: &'a Problem,
    obs: &'a mut dyn Observer,
    n: usize,
    m: usize,
    limited_memory: bool,
    /// The first model evaluation error.
    eval_error: Option<EvalError>,
    /// Stop at the next intermediate callback (a user function panicked).
    abort: bool,
    /// A panic caught in a callback outside the model (the observer, or this crate), resumed
    /// once Ipopt has returned.
    panic: Option<Box<dyn Any + Send>>,
    /// The last iteration number Ipopt reported.
    iterations: usize,
    /// When the solve started, its wall-clock limit and its limit on objective evaluations:
    /// the intermediate callback stops Ipopt once one is passed.
    started: Instant,
    time_limit: Duration,
    max_evaluations: usize,
    /// Objective evaluations so far.
    evaluations: usize,
    /// The limit that stopped the solve, if one did.
    limit: Option<Status>,
}

impl Context<'_> {
    fn record(&mut self, e: EvalError) {
        if matches!(e, EvalError::Panicked { .. }) {
            self.abort = true;
        }
        self.eval_error.get_or_insert(e);
    }
}

/// A `&[f64]` view of a callback argument; empty for a null pointer or zero length.
///
/// # Safety
/// When non-null, `ptr` must point to `len` initialised values that stay valid and unaliased
/// by writers for the returned lifetime.
unsafe fn view<'a>(ptr: *const Number, len: usize) -> &'a [Number] {
    if ptr.is_null() || len == 0 {
        &[]
    } else {
        // SAFETY: guaranteed by the caller.
        unsafe { std::slice::from_raw_parts(ptr, len) }
    }
}

/// A `&mut [f64]` view of a callback output; empty for a null pointer or zero length.
///
/// # Safety
/// When non-null, `ptr` must point to `len` values writable for the returned lifetime.
unsafe fn view_mut<'a, T>(ptr: *mut T, len: usize) -> &'a mut [T] {
    if ptr.is_null() || len == 0 {
        &mut []
    } else {
        // SAFETY: guaranteed by the caller.
        unsafe { std::slice::from_raw_parts_mut(ptr, len) }
    }
}

/// Runs a callback body with the context, catching any panic; maps the outcome to Ipopt's Bool.
fn guarded(
    user_data: UserDataPtr,
    body: impl FnOnce(&mut Context<'_>) -> Result<(), EvalError>,
) -> Bool {
    // SAFETY: `user_data` is the `&mut Context` that `solve` passed to IpoptSolve; it outlives
    // the call, and Ipopt runs callbacks on the calling thread one at a time, so this is the
    // only live reference.
    let ctx = unsafe { &mut *(user_data as *mut Context<'_>) };
    match catch_unwind(AssertUnwindSafe(|| body(&mut *ctx))) {
        Ok(Ok(())) => TRUE,
        Ok(Err(e)) => {
            ctx.record(e);
            FALSE
        }
        Err(payload) => {
            ctx.abort = true;
            ctx.panic.get_or_insert(payload);
            FALSE
        }
    }
}

extern "C" fn eval_f(
    _n: Index,
    x: *mut Number,
    _new_x: Bool,
    obj: *mut Number,
    ud: UserDataPtr,
) -> Bool {
    guarded(ud, |ctx| {
        ctx.evaluations += 1;
        // SAFETY: Ipopt passes x of length n and a valid pointer for the objective value.
        let (x, obj) = unsafe { (view(x, ctx.n), &mut *obj) };
        *obj = ctx.p.objective(x)?;
        Ok(())
    })
}

extern "C" fn eval_grad_f(
    _n: Index,
    x: *mut Number,
    _new_x: Bool,
    grad: *mut Number,
    ud: UserDataPtr,
) -> Bool {
    guarded(ud, |ctx| {
        // SAFETY: Ipopt passes x and grad_f, both of length n.
        let (x, grad) = unsafe { (view(x, ctx.n), view_mut(grad, ctx.n)) };
        ctx.p.gradient(x, grad)
    })
}

extern "C" fn eval_g(
    _n: Index,
    x: *mut Number,
    _new_x: Bool,
    _m: Index,
    g: *mut Number,
    ud: UserDataPtr,
) -> Bool {
    guarded(ud, |ctx| {
        // SAFETY: Ipopt passes x of length n and g of length m.
        let (x, g) = unsafe { (view(x, ctx.n), view_mut(g, ctx.m)) };
        ctx.p.constraints(x, g)
    })
}

extern "C" fn eval_jac_g(
    _n: Index,
    x: *mut Number,
    _new_x: Bool,
    _m: Index,
    nele: Index,
    i_row: *mut Index,
    j_col: *mut Index,
    values: *mut Number,
    ud: UserDataPtr,
) -> Bool {
    guarded(ud, |ctx| {
        let nnz = nele as usize;
        if values.is_null() {
            // SAFETY: with values null, Ipopt asks for the structure in iRow, jCol (length nele).
            let (rows, cols) = unsafe { (view_mut(i_row, nnz), view_mut(j_col, nnz)) };
            write_structure(ctx.p.jacobian_structure(), rows, cols);
            Ok(())
        } else {
            // SAFETY: with values non-null, x has length n and values length nele.
            let (x, vals) = unsafe { (view(x, ctx.n), view_mut(values, nnz)) };
            ctx.p.jacobian_values(x, vals)
        }
    })
}

extern "C" fn eval_h(
    _n: Index,
    x: *mut Number,
    _new_x: Bool,
    obj_factor: Number,
    _m: Index,
    lambda: *mut Number,
    _new_lambda: Bool,
    nele: Index,
    i_row: *mut Index,
    j_col: *mut Index,
    values: *mut Number,
    ud: UserDataPtr,
) -> Bool {
    guarded(ud, |ctx| {
        if ctx.limited_memory {
            // Ipopt 3.11 needs an eval_h even with limited-memory; nele_hess is 0.
            return Ok(());
        }
        let nnz = nele as usize;
        if values.is_null() {
            // SAFETY: with values null, Ipopt asks for the structure in iRow, jCol (length nele).
            let (rows, cols) = unsafe { (view_mut(i_row, nnz), view_mut(j_col, nnz)) };
            // Ipopt wants the lower triangle (row >= col), as the model declares it.
            write_structure(ctx.p.hessian_structure(), rows, cols);
            Ok(())
        } else {
            // SAFETY: with values non-null, x has length n, lambda length m, values nele.
            let (x, lambda, vals) =
                unsafe { (view(x, ctx.n), view(lambda, ctx.m), view_mut(values, nnz)) };
            ctx.p.hessian_values(x, obj_factor, lambda, vals)
        }
    })
}

extern "C" fn intermediate(
    alg_mod: Index,
    iter_count: Index,
    obj_value: Number,
    inf_pr: Number,
    inf_du: Number,
    _mu: Number,
    _d_norm: Number,
    _regularization_size: Number,
    _alpha_du: Number,
    _alpha_pr: Number,
    _ls_trials: Index,
    ud: UserDataPtr,
) -> Bool {
    // SAFETY: as in `guarded`: `ud` is the live, unaliased `&mut Context` of this solve.
    let ctx = unsafe { &mut *(ud as *mut Context<'_>) };
    ctx.iterations = iter_count.max(0) as usize;
    if ctx.abort {
        return FALSE;
    }
    if ctx.started.elapsed() > ctx.time_limit {
        ctx.limit = Some(Status::MaxTime);
        return FALSE;
    }
    if ctx.evaluations > ctx.max_evaluations {
        ctx.limit = Some(Status::MaxIterations);
        return FALSE;
    }
    let it = Iterate {
        iteration: ctx.iterations,
        objective: obj_value,
        inf_pr,
        inf_du: Some(inf_du),
        restoration: alg_mod == 1,
    };
    match catch_unwind(AssertUnwindSafe(|| ctx.obs.iteration(&it))) {
        Ok(ControlFlow::Continue(())) => TRUE,
        Ok(ControlFlow::Break(())) => FALSE,
        Err(payload) => {
            ctx.abort = true;
            ctx.panic.get_or_insert(payload);
            FALSE
        }
    }
}

fn write_structure((rows, cols): (&[usize], &[usize]), i_row: &mut [Index], j_col: &mut [Index]) {
    // Sizes were checked to fit an Index before the solve.
    for (dst, &src) in i_row.iter_mut().zip(rows) {
        *dst = src as Index;
    }
    for (dst, &src) in j_col.iter_mut().zip(cols) {
        *dst = src as Index;
    }
}

fn to_index(solver: &str, what: &'static str, value: usize) -> Result<Index, SolverError> {
    Index::try_from(value).map_err(|_| SolverError::TooLarge {
        solver: solver.to_string(),
        what,
        value,
    })
}

/// The typed settings as Ipopt options, before the named ones.
fn typed_options(s: &IpoptSettings, warm: bool) -> Vec<(&'static str, OptionValue)> {
    use OptionValue::{Int, Num, Str};
    let mut v = vec![
        ("sb", Str("yes".into())),
        ("print_level", Int(s.print_level.into())),
        ("tol", Num(s.tol)),
        ("acceptable_tol", Num(s.acceptable_tol)),
        ("max_iter", Int(s.max_iter as i32)),
        (
            "constr_viol_tol",
            Num(s
                .constr_viol_tol
                .unwrap_or(CONSTR_VIOL_SHARE * s.feasibility_tol)),
        ),
        // Ipopt's "acceptable" stop allows a violation of 1e-2 by default: no point the model
        // would reject should count as acceptable.
        (
            "acceptable_constr_viol_tol",
            Num(s
                .constr_viol_tol
                .unwrap_or(CONSTR_VIOL_SHARE * s.feasibility_tol)),
        ),
        // The model's bounds, unrelaxed (see `IpoptSettings::bound_relax_factor`).
        ("bound_relax_factor", Num(s.bound_relax_factor)),
        (
            "hessian_approximation",
            Str(match s.hessian {
                Hessian::Exact => "exact",
                Hessian::LimitedMemory => "limited-memory",
            }
            .into()),
        ),
        (
            "mu_strategy",
            Str(match s.mu_strategy {
                MuStrategy::Monotone => "monotone",
                MuStrategy::Adaptive => "adaptive",
            }
            .into()),
        ),
    ];
    if let Some(t) = s.max_cpu_time {
        v.push(("max_cpu_time", Num(t)));
    }
    if warm {
        v.push(("warm_start_init_point", Str("yes".into())));
    }
    v
}

/// One Ipopt solve, under the process-wide lock.
pub(super) fn solve(
    name: &str,
    settings: &IpoptSettings,
    p: &Problem,
    start: &Start,
    obs: &mut dyn Observer,
) -> Result<SolveResult, SolverError> {
    let (n, m) = (p.n(), p.m());
    let limited_memory = settings.hessian == Hessian::LimitedMemory;
    let nele_jac = to_index(name, "Jacobian entries", p.jacobian_structure().0.len())?;
    let nele_hess = if limited_memory {
        0
    } else {
        to_index(name, "Hessian entries", p.hessian_structure().0.len())?
    };
    let (n_i, m_i) = (to_index(name, "n", n)?, to_index(name, "m", m)?);

    let clock = SolveClock::start(p);
    let mut x = start.x.clone();
    let mut g = vec![0.0; m];
    let mut obj = 0.0;
    let (mut mult_g, mut mult_l, mut mult_u) = match &start.multipliers {
        Some(w) => (w.rows.clone(), w.lower.clone(), w.upper.clone()),
        None => (vec![0.0; m], vec![0.0; n], vec![0.0; n]),
    };
    let (mut xl, mut xu) = (p.x_lower().to_vec(), p.x_upper().to_vec());
    let (mut gl, mut gu) = (p.g_lower().to_vec(), p.g_upper().to_vec());
    let mut ctx = Context {
        p,
        obs,
        n,
        m,
        limited_memory,
        eval_error: None,
        abort: false,
        panic: None,
        iterations: 0,
        started: Instant::now(),
        time_limit: Duration::from_secs_f64(settings.time_limit),
        max_evaluations: settings.max_evaluations,
        evaluations: 0,
        limit: None,
    };

    let guard = IPOPT_LOCK
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    // SAFETY: the bound arrays have lengths n and m and are copied by the call; the callbacks
    // match the C typedefs of IpStdCInterface.h; index_style 0 is C indexing.
    let raw = unsafe {
        CreateIpoptProblem(
            n_i,
            xl.as_mut_ptr(),
            xu.as_mut_ptr(),
            m_i,
            gl.as_mut_ptr(),
            gu.as_mut_ptr(),
            nele_jac,
            nele_hess,
            0,
            eval_f,
            eval_g,
            eval_grad_f,
            eval_jac_g,
            eval_h,
        )
    };
    if raw.is_null() {
        return Err(SolverError::Native {
            solver: name.to_string(),
            message: "CreateIpoptProblem returned null (invalid sizes or bounds)".into(),
        });
    }
    let handle = Handle(raw);
    for (key, value) in typed_options(settings, start.multipliers.is_some()) {
        handle.set(name, key, &value)?;
    }
    for (key, value) in &settings.options {
        handle.set(name, key, value)?;
    }
    // SAFETY: valid problem; `intermediate` matches the Intermediate_CB typedef.
    unsafe { SetIntermediateCallback(handle.0, Some(intermediate)) };
    // SAFETY: x, g, mult_g, mult_x_L, mult_x_U have lengths n, m, m, n, n and live through the
    // call; user_data is `&mut ctx`, which only the callbacks use until IpoptSolve returns.
    let code = unsafe {
        IpoptSolve(
            handle.0,
            x.as_mut_ptr(),
            g.as_mut_ptr(),
            &mut obj,
            mult_g.as_mut_ptr(),
            mult_l.as_mut_ptr(),
            mult_u.as_mut_ptr(),
            (&mut ctx as *mut Context<'_>).cast(),
        )
    };
    drop(handle);
    drop(guard);

    if let Some(payload) = ctx.panic.take() {
        resume_unwind(payload);
    }
    let (mut status, code_name) = map_status(code);
    let mut native_status = format!("{code} {code_name}");
    if let (5, Some(limit)) = (code, ctx.limit.take()) {
        native_status.push_str(match limit {
            Status::MaxTime => " (time limit, stopped by the model's callback)",
            _ => " (evaluation limit, stopped by the model's callback)",
        });
        status = limit;
    }
    let raw = RawOutcome {
        status,
        native_status,
        x,
        multipliers: Some(Multipliers {
            rows: mult_g,
            lower: mult_l,
            upper: mult_u,
        }),
        iterations: Some(ctx.iterations),
        eval_error: ctx.eval_error,
    };
    Ok(finish(name, p, clock, raw, settings.feasibility_tol))
}
