//! Integration tests of the backends on small models: HS071, a convex QP, faulty models, threads.

mod support;

use std::sync::Arc;

use backends::{
    compare, Hessian, Ipopt, IpoptSettings, NoObserver, Recorder, Solver, SolverError, Start,
    Status,
};
use nlp_core::{Block, Class, IndexSet, Model, Scalar};
use support::{faulty, hs071, qp, solver, Fault, HS071_F, QP_F, QP_X};

fn solve(s: &dyn Solver, p: &nlp_core::Problem) -> backends::SolveResult {
    s.solve(p, &Start::of(p), &mut NoObserver)
        .unwrap_or_else(|e| panic!("{}: {e}", s.name()))
}

#[test]
fn hs071_on_ipopt_exact_and_lbfgs() {
    let p = hs071();
    for name in ["ipopt", "ipopt-lbfgs"] {
        let Some(s) = solver(name) else { return };
        let r = solve(&*s, &p);
        assert_eq!(
            r.status,
            Status::Optimal,
            "{name}: {} {}",
            r.status,
            r.native_status
        );
        assert!(
            (r.objective() - HS071_F).abs() < 1e-6,
            "{name}: f = {}",
            r.objective()
        );
        assert!(r.max_violation() < 1e-6, "{name}");
        assert!(
            r.native_status.starts_with("0 Solve_Succeeded"),
            "{}",
            r.native_status
        );
        let kkt = r.kkt_residual().expect("Ipopt gives multipliers");
        assert!(kkt < 1e-6, "{name}: KKT residual {kkt}");
        assert!(r.iterations.expect("Ipopt counts iterations") > 0);
        assert!(r.evals.f.calls > 0 && r.evals.jac.calls > 0);
        if name == "ipopt" {
            assert!(r.evals.hess.calls > 0);
        } else {
            assert_eq!(
                r.evals.hess.calls, 0,
                "limited-memory must not evaluate Hessians"
            );
        }
        assert_eq!(r.time_total, r.time_in_solver + r.time_in_evaluations);
    }
}

#[test]
fn hs071_on_slsqp() {
    let Some(s) = solver("slsqp") else { return };
    let p = hs071();
    let r = solve(&*s, &p);
    assert!(r.status.is_success(), "{} ({})", r.status, r.native_status);
    assert!(
        (r.objective() - HS071_F).abs() < 1e-5,
        "f = {}",
        r.objective()
    );
    assert!(r.max_violation() < 1e-6);
    assert_eq!(r.iterations, None);
    assert!(r.multipliers.is_none());
    assert!(r.evals.f.calls > 0 && r.evals.g.calls > 0);
}

#[test]
fn mma_refuses_equalities_naming_the_family() {
    let Some(s) = solver("mma") else { return };
    let p = hs071();
    let why = s.supports(&p).expect_err("HS071 has an equality row");
    assert!(why.to_string().contains("family `c`"), "{why}");
    assert!(matches!(
        s.solve(&p, &Start::of(&p), &mut NoObserver),
        Err(SolverError::Unsupported(_))
    ));
}

#[test]
fn qp_on_clarabel_ipopt_and_slsqp_agree() {
    let p = qp(false);
    let mut seen = 0;
    for name in ["clarabel", "ipopt", "slsqp"] {
        let Some(s) = solver(name) else { continue };
        s.supports(&p).expect("a convex QP suits every backend");
        let r = solve(&*s, &p);
        assert_eq!(
            r.status,
            Status::Optimal,
            "{name}: {} ({})",
            r.status,
            r.native_status
        );
        assert!(
            (r.objective() - QP_F).abs() < 1e-6,
            "{name}: f = {}",
            r.objective()
        );
        for (a, b) in r.x.iter().zip(QP_X) {
            assert!((a - b).abs() < 1e-5, "{name}: x = {:?}", r.x);
        }
        if name != "slsqp" {
            let kkt = r.kkt_residual().expect("multipliers");
            assert!(kkt < 1e-6, "{name}: KKT residual {kkt}");
        }
        seen += 1;
    }
    assert!(seen > 0 || !cfg!(feature = "clarabel"));
}

#[test]
fn clarabel_explains_what_it_refuses() {
    let Some(s) = solver("clarabel") else { return };
    let why = s.supports(&qp(true)).expect_err("nonlinear family");
    assert_eq!(
        why.to_string(),
        "Clarabel: family `collision` is nonlinear (Clarabel takes only linear constraints)"
    );
    let why = s.supports(&hs071()).expect_err("nonlinear objective");
    assert!(why.to_string().contains("objective is nonlinear"), "{why}");
    let p = qp(true);
    let err = s
        .solve(&p, &Start::of(&p), &mut NoObserver)
        .expect_err("refused");
    assert!(err.to_string().contains("collision"), "{err}");
}

#[test]
fn ipopt_rejects_bad_options_by_name() {
    if solver("ipopt").is_none() {
        return;
    }
    let p = hs071();
    let bad = [
        IpoptSettings::builder().option_str("no_such_option", "yes"),
        IpoptSettings::builder().option_int("tol", 3), // a number option given as integer
        IpoptSettings::builder().option_str("mu_strategy", "sideways"),
    ];
    for (b, name) in bad
        .into_iter()
        .zip(["no_such_option", "tol", "mu_strategy"])
    {
        let s = Ipopt::new(b.build().expect("valid typed settings"));
        match s.solve(&p, &Start::of(&p), &mut NoObserver) {
            Err(e @ SolverError::InvalidOption { .. }) => {
                assert!(e.to_string().contains(&format!("`{name}`")), "{e}")
            }
            other => panic!("{name}: expected InvalidOption, got {other:?}"),
        }
    }
    // A valid option by name works.
    let s = Ipopt::new(
        IpoptSettings::builder()
            .option_str("linear_solver", "mumps")
            .option_num("bound_push", 1e-3)
            .build()
            .expect("settings"),
    );
    assert_eq!(solve(&s, &p).status, Status::Optimal);
}

#[test]
fn ipopt_warm_start_takes_fewer_iterations() {
    let Some(s) = solver("ipopt") else { return };
    let p = hs071();
    let cold = solve(&*s, &p);
    let warm_settings = IpoptSettings::builder()
        .option_num("warm_start_bound_push", 1e-9)
        .option_num("warm_start_mult_bound_push", 1e-9)
        .option_num("mu_init", 1e-9)
        .build()
        .expect("settings");
    let start = Start::warm(
        cold.x.clone(),
        cold.multipliers.clone().expect("multipliers"),
    );
    let warm = Ipopt::new(warm_settings)
        .solve(&p, &start, &mut NoObserver)
        .expect("warm solve");
    assert_eq!(warm.status, Status::Optimal, "{}", warm.native_status);
    assert!(
        (warm.objective() - cold.objective()).abs() < 1e-7,
        "warm {} vs cold {}",
        warm.objective(),
        cold.objective()
    );
    assert!(
        warm.iterations < cold.iterations,
        "warm {:?} vs cold {:?}",
        warm.iterations,
        cold.iterations
    );
}

#[test]
fn observers_see_iterations_and_can_stop() {
    for (name, p) in [
        ("ipopt", hs071()),
        ("slsqp", hs071()),
        ("clarabel", qp(false)),
    ] {
        let Some(s) = solver(name) else { continue };
        let mut all = Recorder::default();
        let full = s.solve(&p, &Start::of(&p), &mut all).expect("solve");
        assert!(full.status.is_success(), "{name}: {}", full.status);
        assert!(
            all.iterates.len() >= 3,
            "{name}: {} iterates",
            all.iterates.len()
        );
        assert!(
            all.iterates.iter().all(|it| it.objective.is_finite()),
            "{name}"
        );
        let mut three = Recorder {
            stop_after: Some(3),
            ..Recorder::default()
        };
        let r = s.solve(&p, &Start::of(&p), &mut three).expect("solve");
        assert_eq!(
            r.status,
            Status::Stopped,
            "{name}: {} ({})",
            r.status,
            r.native_status
        );
        assert!(
            three.iterates.len() <= 4,
            "{name}: {}",
            three.iterates.len()
        );
    }
    let Some(s) = solver("slsqp") else { return };
    let mut rec = Recorder::default();
    s.solve(&hs071(), &Start::of(&hs071()), &mut rec)
        .expect("solve");
    let last = rec.iterates.last().expect("iterates");
    assert!(last.inf_pr < 1e-6, "SLSQP's last violation {}", last.inf_pr);
    assert_eq!(last.inf_du, None);
}

/// The thread test: many solves from many threads at once must not crash (Debian's
/// MUMPS is not thread-safe; the Ipopt backend serialises solves).
#[test]
fn many_threads_solve_at_once() {
    let names: Vec<&str> = ["ipopt", "ipopt-lbfgs", "slsqp", "clarabel"]
        .into_iter()
        .filter(|n| solver(n).is_some())
        .collect();
    if names.is_empty() {
        return;
    }
    let shared = Arc::new(hs071());
    let handles: Vec<_> = (0..12)
        .map(|t| {
            let shared = Arc::clone(&shared);
            let names = names.clone();
            std::thread::spawn(move || {
                let name = names[t % names.len()];
                let s = backends::solver_by_name(name).expect("name");
                for k in 0..4 {
                    // Half the solves share one Problem, half build their own.
                    let own = if name == "clarabel" {
                        qp(false)
                    } else {
                        hs071()
                    };
                    let p = if k % 2 == 0 && name != "clarabel" {
                        &*shared
                    } else {
                        &own
                    };
                    let r = s.solve(p, &Start::of(p), &mut NoObserver).expect("solve");
                    assert!(r.status.is_success(), "{name} thread {t}: {}", r.status);
                    let want = if name == "clarabel" { QP_F } else { HS071_F };
                    assert!(
                        (r.objective() - want).abs() < 1e-5,
                        "{name}: {}",
                        r.objective()
                    );
                }
            })
        })
        .collect();
    for h in handles {
        h.join().expect("no thread may panic");
    }
}

/// The panic test: a user function that panics or returns NaN gives an error result
/// naming the family, never an abort.
#[test]
fn panics_and_nans_become_evaluation_errors() {
    for name in ["ipopt", "ipopt-lbfgs", "slsqp"] {
        let Some(s) = solver(name) else { continue };
        for fault in [
            Fault::PanicPast,
            Fault::NanEverywhere,
            Fault::PanicEverywhere,
        ] {
            let p = faulty(fault);
            let r = s
                .solve(&p, &Start::of(&p), &mut NoObserver)
                .expect("the solve runs");
            eprintln!("{name}: {} ({}) at {:?}", r.status, r.native_status, r.x);
            match &r.status {
                Status::EvaluationError { family, .. } => assert_eq!(family, "wobbly", "{name}"),
                other => panic!(
                    "{name}: expected an evaluation error, got {other} ({})",
                    r.native_status
                ),
            }
        }
    }
}

#[test]
fn compare_prints_every_solver() {
    let p = qp(false);
    let all = backends::all_solvers();
    let refs: Vec<&dyn Solver> = all.iter().map(|b| b.as_ref()).collect();
    let table = compare(&p, &refs);
    assert_eq!(table.rows.len(), 5);
    let text = table.to_string();
    for name in [
        "ipopt",
        "ipopt-lbfgs",
        "slsqp",
        "clarabel",
        "sqp",
        "objective",
        "KKT",
    ] {
        assert!(text.contains(name), "{text}");
    }
    for row in &table.rows {
        match (
            &row.outcome,
            backends::solver_by_name(&row.solver).map(|s| s.available()),
        ) {
            (Ok(r), _) => assert!(r.status.is_success(), "{}: {}", row.solver, r.status),
            (Err(why), Some(a)) => assert!(!a.is_available(), "{}: {why}", row.solver),
            (Err(why), None) => panic!("{why}"),
        }
    }
    eprintln!("{text}");
    let _ = Hessian::Exact;
}

/// `x0^2 + s (x0 x1) + x1` over a box, declared quadratic, with a linear row.
struct Saddle(f64);
impl Block for Saddle {
    fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        out[0] = x[0] * x[0] + x[0] * x[1] * self.0 + x[1];
    }
}
struct Sum;
impl Block for Sum {
    fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        out[0] = x[0] + x[1];
    }
}

fn saddle(s: f64) -> nlp_core::Problem {
    let mut m = Model::new("saddle");
    let x = m.variables("x", 2).bounds(-1.0, 1.0).add().expect("x");
    m.objective("f", Saddle(s))
        .reads(&[x.all()])
        .class(Class::Quadratic)
        .add()
        .expect("f");
    m.constraints("sum", IndexSet::scalar(), Sum)
        .reads(&[x.all()])
        .class(Class::Linear)
        .upper(1.0)
        .add()
        .expect("sum");
    m.compile().expect("compile")
}

#[test]
fn clarabel_refuses_a_nonconvex_quadratic_and_takes_a_singular_convex_one() {
    let Some(s) = solver("clarabel") else { return };
    // Hessian [[2, 3], [3, 0]]: indefinite.
    let why = s.supports(&saddle(3.0)).expect_err("nonconvex");
    let text = why.to_string();
    assert!(
        text.contains("not convex") && text.contains("x[1]"),
        "{text}"
    );
    let p = saddle(3.0);
    assert!(matches!(
        s.solve(&p, &Start::of(&p), &mut NoObserver),
        Err(SolverError::Unsupported(_))
    ));
    // Hessian [[2, 0], [0, 0]]: positive semidefinite and singular; min x0^2 + x1 is at
    // (0, -1), f = -1.
    let p = saddle(0.0);
    s.supports(&p).expect("convex");
    let r = solve(&*s, &p);
    assert_eq!(r.status, Status::Optimal, "{}", r.native_status);
    assert!((r.objective() + 1.0).abs() < 1e-6, "{}", r.objective());
}
