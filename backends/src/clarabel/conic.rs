//! The conic form of a linear/quadratic [`Problem`] for Clarabel, the solve, and the recovery
//! of multipliers.

use std::sync::mpsc::sync_channel;
use std::sync::Mutex;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultInfo, DefaultSettings, DefaultSolution, DefaultSolver, IPSolver, SolverStatus,
    SupportedConeT,
};
use nlp_core::{EvalError, Multipliers, Problem};

use super::ClarabelSettings;
use crate::result::{finish, RawOutcome, SolveClock};
use crate::{Iterate, Observer, SolveResult, SolverError, Start, Status};

/// Where a row of `A` comes from: a constraint row or a variable bound, and the side
/// (`+1.0` for an upper side or an equality, `-1.0` for a lower side).
#[derive(Clone, Copy, Debug)]
enum Origin {
    Row(usize, f64),
    Bound(usize, f64),
}

/// One row of `A x + s = b`.
struct ConeRow {
    coefs: Vec<(usize, f64)>,
    rhs: f64,
    origin: Origin,
}

/// The data of `min 1/2 x'Px + q'x  s.t.  A x + s = b, s in K`, with the origin of each row.
struct Conic {
    p: CscMatrix<f64>,
    q: Vec<f64>,
    a: CscMatrix<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    origins: Vec<Origin>,
}

/// Builds the conic form from the model's exact derivatives at `x0`.
fn conic_form(p: &Problem, x0: &[f64]) -> Result<Conic, EvalError> {
    let (n, m) = (p.n(), p.m());
    // Objective: P from the Hessian (lower triangle -> upper), q = grad f(x0) - P x0.
    let (hr, hc) = p.hessian_structure();
    let mut hv = vec![0.0; hr.len()];
    p.hessian_values(x0, 1.0, &vec![0.0; m], &mut hv)?;
    let mut q = vec![0.0; n];
    p.gradient(x0, &mut q)?;
    for ((&r, &c), &v) in hr.iter().zip(hc).zip(&hv) {
        q[r] -= v * x0[c];
        if r != c {
            q[c] -= v * x0[r];
        }
    }
    let pm = CscMatrix::new_from_triplets(n, n, hc.to_vec(), hr.to_vec(), hv);

    // Constraints: g(x) = a x + c, c = g(x0) - a x0.
    let (jr, jc) = p.jacobian_structure();
    let mut jv = vec![0.0; jr.len()];
    let mut g0 = vec![0.0; m];
    p.constraints_and_jacobian(x0, &mut g0, &mut jv)?;
    let mut coefs: Vec<Vec<(usize, f64)>> = vec![Vec::new(); m];
    let mut offset = g0;
    for ((&r, &c), &v) in jr.iter().zip(jc).zip(&jv) {
        coefs[r].push((c, v));
        offset[r] -= v * x0[c];
    }
    let (mut zero, mut nonneg) = (Vec::new(), Vec::new());
    let neg = |cs: &[(usize, f64)]| cs.iter().map(|&(c, v)| (c, -v)).collect::<Vec<_>>();
    for (r, (&lo, &up)) in p.g_lower().iter().zip(p.g_upper()).enumerate() {
        let c = offset[r];
        if lo == up {
            zero.push(ConeRow {
                coefs: coefs[r].clone(),
                rhs: lo - c,
                origin: Origin::Row(r, 1.0),
            });
            continue;
        }
        if up.is_finite() {
            nonneg.push(ConeRow {
                coefs: coefs[r].clone(),
                rhs: up - c,
                origin: Origin::Row(r, 1.0),
            });
        }
        if lo.is_finite() {
            nonneg.push(ConeRow {
                coefs: neg(&coefs[r]),
                rhs: c - lo,
                origin: Origin::Row(r, -1.0),
            });
        }
    }
    for (j, (&lo, &up)) in p.x_lower().iter().zip(p.x_upper()).enumerate() {
        if lo == up {
            zero.push(ConeRow {
                coefs: vec![(j, 1.0)],
                rhs: lo,
                origin: Origin::Bound(j, 1.0),
            });
            continue;
        }
        if up.is_finite() {
            nonneg.push(ConeRow {
                coefs: vec![(j, 1.0)],
                rhs: up,
                origin: Origin::Bound(j, 1.0),
            });
        }
        if lo.is_finite() {
            nonneg.push(ConeRow {
                coefs: vec![(j, -1.0)],
                rhs: -lo,
                origin: Origin::Bound(j, -1.0),
            });
        }
    }
    let mut cones = Vec::new();
    if !zero.is_empty() {
        cones.push(SupportedConeT::ZeroConeT(zero.len()));
    }
    if !nonneg.is_empty() {
        cones.push(SupportedConeT::NonnegativeConeT(nonneg.len()));
    }
    let (mut ai, mut aj, mut av, mut b, mut origins) = (vec![], vec![], vec![], vec![], vec![]);
    for (k, row) in zero.into_iter().chain(nonneg).enumerate() {
        for (c, v) in row.coefs {
            ai.push(k);
            aj.push(c);
            av.push(v);
        }
        b.push(row.rhs);
        origins.push(row.origin);
    }
    let a = CscMatrix::new_from_triplets(b.len(), n, ai, aj, av);
    Ok(Conic {
        p: pm,
        q,
        a,
        b,
        cones,
        origins,
    })
}

/// Multipliers in Ipopt's convention from Clarabel's duals.
fn multipliers(n: usize, m: usize, origins: &[Origin], z: &[f64]) -> Multipliers {
    let mut mult = Multipliers {
        rows: vec![0.0; m],
        lower: vec![0.0; n],
        upper: vec![0.0; n],
    };
    for (&origin, &zk) in origins.iter().zip(z) {
        match origin {
            Origin::Row(r, sign) => mult.rows[r] += sign * zk,
            Origin::Bound(j, sign) if sign < 0.0 => mult.lower[j] += zk,
            Origin::Bound(j, _) if zk >= 0.0 => mult.upper[j] += zk,
            Origin::Bound(j, _) => mult.lower[j] -= zk,
        }
    }
    mult
}

/// Maps Clarabel's status to a [`Status`]; see [`crate::status`] for the table.
pub(crate) fn map_status(s: SolverStatus) -> Status {
    match s {
        SolverStatus::Solved => Status::Optimal,
        SolverStatus::AlmostSolved => Status::Acceptable,
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            Status::LocalInfeasible
        }
        SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => Status::Unbounded,
        SolverStatus::MaxIterations => Status::MaxIterations,
        SolverStatus::MaxTime => Status::MaxTime,
        SolverStatus::CallbackTerminated => Status::Stopped,
        SolverStatus::NumericalError | SolverStatus::InsufficientProgress => {
            Status::NumericalTrouble
        }
        SolverStatus::Unsolved => Status::Failed("Clarabel: unsolved".into()),
    }
}

/// Runs Clarabel on a scoped helper thread; the calling thread feeds `obs` with each iterate
/// and sends back whether to go on (Clarabel's callback must be `'static + Send`).
fn run(
    conic: &Conic,
    settings: DefaultSettings<f64>,
    obs: &mut dyn Observer,
) -> Result<DefaultSolution<f64>, String> {
    std::thread::scope(|scope| {
        let (it_tx, it_rx) = sync_channel::<Iterate>(0);
        let (go_tx, go_rx) = sync_channel::<bool>(0);
        let worker = scope.spawn(move || {
            let mut solver = DefaultSolver::new(
                &conic.p,
                &conic.q,
                &conic.a,
                &conic.b,
                &conic.cones,
                settings,
            )
            .map_err(|e| e.to_string())?;
            let go_rx = Mutex::new(go_rx);
            solver.set_termination_callback(move |info: &DefaultInfo<f64>| {
                let it = Iterate {
                    iteration: info.iterations as usize,
                    objective: info.cost_primal,
                    inf_pr: info.res_primal,
                    inf_du: Some(info.res_dual),
                    restoration: false,
                };
                if it_tx.send(it).is_err() {
                    return true;
                }
                // Terminate unless the observer said to go on (or has gone away).
                !matches!(go_rx.lock().map(|rx| rx.recv()), Ok(Ok(true)))
            });
            solver.solve();
            Ok(solver.solution)
        });
        while let Ok(it) = it_rx.recv() {
            let go_on = obs.iteration(&it).is_continue();
            if go_tx.send(go_on).is_err() {
                break;
            }
        }
        drop(go_tx);
        match worker.join() {
            Ok(r) => r,
            Err(payload) => Err(format!("Clarabel panicked: {}", panic_text(&*payload))),
        }
    })
}

fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".into())
}

/// One Clarabel solve.
pub(super) fn solve(
    s: &ClarabelSettings,
    p: &Problem,
    start: &Start,
    obs: &mut dyn Observer,
) -> Result<SolveResult, SolverError> {
    let clock = SolveClock::start(p);
    let (n, m) = (p.n(), p.m());
    let conic = match conic_form(p, &start.x) {
        Ok(c) => c,
        Err(e) => {
            let raw = RawOutcome {
                status: Status::Failed("the model could not be evaluated at the start".into()),
                native_status: "not run: evaluation error while building the conic form".into(),
                x: start.x.clone(),
                multipliers: None,
                iterations: Some(0),
                eval_error: Some(e),
            };
            return Ok(finish("clarabel", p, clock, raw, s.feasibility_tol));
        }
    };
    let settings = DefaultSettings {
        max_iter: s.max_iter,
        time_limit: s.time_limit.unwrap_or(f64::INFINITY),
        verbose: s.verbose,
        tol_gap_abs: s.tol_gap_abs,
        tol_gap_rel: s.tol_gap_rel,
        tol_feas: s.tol_feas,
        ..DefaultSettings::default()
    };
    let sol = run(&conic, settings, obs).map_err(|message| SolverError::Native {
        solver: "clarabel".into(),
        message,
    })?;
    let status = map_status(sol.status);
    let mult = status
        .is_success()
        .then(|| multipliers(n, m, &conic.origins, &sol.z));
    let x = if sol.x.iter().all(|v| v.is_finite()) && sol.x.len() == n {
        sol.x
    } else {
        start.x.clone()
    };
    let raw = RawOutcome {
        status,
        native_status: format!("{:?}", sol.status),
        x,
        multipliers: mult,
        iterations: Some(sol.iterations as usize),
        eval_error: None,
    };
    Ok(finish("clarabel", p, clock, raw, s.feasibility_tol))
}
