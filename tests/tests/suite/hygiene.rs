//! Issue 17, solver hygiene: no false success, no hang, Ipopt's tolerances consistent with the
//! recheck, row classes measured. Each test runs real solvers on catalogue problems with the
//! backends' default settings (`backends::solver_by_name`), as a user would.

use std::time::{Duration, Instant};

use backends::{
    compare, solver_by_name, Algorithm, Ipopt, IpoptSettings, Nlopt, NloptSettings, NoObserver,
    Solver, SolverError, Start, Status,
};
use nlp_core::{Class, ModelError};
use nlp_tests::run::{f_error, FEAS_TOL, F_TOL};
use nlp_tests::CATALOGUE;

use crate::checks::{build, clarabel_should_take, compile};

/// A backend by name with its default settings.
fn default_solver(name: &str) -> Box<dyn Solver> {
    solver_by_name(name).unwrap_or_else(|| panic!("no solver `{name}`"))
}

/// Ipopt with its defaults ends hs100 optimal at the published optimum, and the model's
/// violation is within the recheck's tolerance, indeed within the tenth of it handed to Ipopt
/// as `constr_viol_tol`. With Ipopt's own `bound_relax_factor` (1e-8) a row `<= 127` ended
/// 1.27e-6 above its bound (issue 17); a factor that can do that is refused now.
#[test]
fn ipopt_ends_hs100_optimal_without_a_violation_above_the_recheck_tolerance() {
    let (hs, p) = compile("hs100");
    let ipopt = default_solver("ipopt");
    let r = ipopt
        .solve(&p, &Start::of(&p), &mut NoObserver)
        .expect("solves");
    assert_eq!(r.status, Status::Optimal, "{}", r.status);
    let tol = ipopt.feasibility_tol();
    assert_eq!(tol, FEAS_TOL);
    assert!(
        r.max_violation() <= 0.1 * tol,
        "violation {:.3e} above the tenth of the recheck's {tol:.0e} given to Ipopt",
        r.max_violation()
    );
    let err = f_error(r.objective(), hs.published_optimum_f);
    assert!(err <= F_TOL, "f = {}, error {err:.2e}", r.objective());
    // A relaxation that moves some bound by more than a tenth of the recheck's tolerance is
    // refused, typed or by name (this transcription writes hs100's rows as `... >= 0`, so
    // its largest finite bound is 1 and Ipopt's own 1e-8 would be allowed; 1e-6 is not).
    let relaxed = IpoptSettings::builder()
        .bound_relax_factor(1e-6)
        .build()
        .expect("valid alone");
    match Ipopt::new(relaxed).solve(&p, &Start::of(&p), &mut NoObserver) {
        Err(SolverError::Settings(why)) => assert_eq!(why.name, "bound_relax_factor"),
        other => panic!(
            "bound_relax_factor 1e-6 on hs100: {:?}",
            other.map(|r| r.status)
        ),
    }
    let by_name = IpoptSettings::builder()
        .option_num("bound_relax_factor", 1e-8)
        .build()
        .expect("valid alone");
    match Ipopt::new(by_name).solve(&p, &Start::of(&p), &mut NoObserver) {
        Err(SolverError::InvalidOption { name, .. }) => assert_eq!(name, "bound_relax_factor"),
        other => panic!("bound_relax_factor by name: {:?}", other.map(|r| r.status)),
    }
}

/// SLSQP with its defaults stops on hs100 (`NLOPT_FTOL_REACHED`) at a point that is not a
/// verified optimum: the model's KKT residual with its estimated multipliers is above
/// tolerance, so the status is `not-verified`, not a success.
#[test]
fn slsqp_on_hs100_is_not_verified() {
    let (_, p) = compile("hs100");
    let r = default_solver("slsqp")
        .solve(&p, &Start::of(&p), &mut NoObserver)
        .expect("solves");
    assert!(!r.status.is_success(), "{}", r.status);
    match &r.status {
        Status::NotVerified {
            kkt_residual,
            tolerance,
            ..
        } => assert!(kkt_residual > tolerance),
        other => panic!("expected not-verified, got {other} ({})", r.native_status),
    }
    assert!(
        r.native_status.contains("FTOL_REACHED"),
        "{}",
        r.native_status
    );
    assert!(r.status.to_string().contains("not a verified optimum"));
}

/// `compare` shows a not-verified result as such, with the reason under the table, never as
/// a success.
#[test]
fn compare_shows_not_verified() {
    let (_, p) = compile("hs100");
    let slsqp = default_solver("slsqp");
    let ipopt = default_solver("ipopt");
    let table = compare(&p, &[ipopt.as_ref(), slsqp.as_ref()]);
    let text = table.to_string();
    let line = text
        .lines()
        .find(|l| l.starts_with("slsqp "))
        .unwrap_or_else(|| panic!("no slsqp line:\n{text}"));
    assert!(line.contains("not-verified"), "{text}");
    assert!(
        text.lines().any(|l| l
            .trim_start()
            .starts_with("slsqp: stopped, not a verified optimum")),
        "{text}"
    );
    let ipopt_line = text
        .lines()
        .find(|l| l.starts_with("ipopt "))
        .expect("ipopt");
    assert!(ipopt_line.contains("optimal"), "{text}");
}

/// MMA on hs108 did not return in 580 s with no limit (issue 17). With a time limit of 2 s,
/// or an evaluation limit of 300, it returns within a few seconds with a limit status.
#[test]
fn mma_on_hs108_returns_with_a_limit_status() {
    let (_, p) = compile("hs108");
    for (what, settings, status) in [
        (
            "time limit 2 s",
            NloptSettings {
                algorithm: Algorithm::Mma,
                maxtime: 2.0,
                ..NloptSettings::default()
            },
            Status::MaxTime,
        ),
        (
            "evaluation limit 300",
            NloptSettings {
                algorithm: Algorithm::Mma,
                maxeval: 300,
                ..NloptSettings::default()
            },
            Status::MaxIterations,
        ),
    ] {
        let mma = Nlopt::with_settings(settings);
        let started = Instant::now();
        let r = mma
            .solve(&p, &Start::of(&p), &mut NoObserver)
            .expect("runs");
        let took = started.elapsed();
        assert!(took < Duration::from_secs(10), "{what}: took {took:?}");
        assert_eq!(
            r.status, status,
            "{what}: {} ({})",
            r.status, r.native_status
        );
    }
}

/// `Class::Auto` finds the declared class of every term and family of the catalogue that is
/// declared linear or quadratic, never a higher one for any, and Clarabel then takes exactly
/// the problems it takes as declared.
#[test]
fn auto_classes_agree_with_the_declared_ones() {
    let clarabel = default_solver("clarabel");
    let mut lower = Vec::new();
    for (name, _) in CATALOGUE {
        let declared = compile(name).1;
        let mut hs = build(name);
        for entry in hs.model.entry_names() {
            hs.model.set_class(&entry, Class::Auto).expect("known name");
        }
        let auto = hs.model.compile().unwrap_or_else(|e| panic!("{name}: {e}"));
        let obj = (declared.objective_class(), auto.objective_class());
        assert!(
            obj.1 <= obj.0,
            "{name}: objective declared {} measured {}",
            obj.0,
            obj.1
        );
        if obj.0 <= Class::Quadratic {
            assert_eq!(obj.1, obj.0, "{name}: objective");
        } else if obj.1 < obj.0 {
            lower.push(format!("{name} objective: {}", obj.1));
        }
        for (d, a) in declared.families().iter().zip(auto.families()) {
            assert_eq!(d.name, a.name);
            assert!(
                a.class <= d.class,
                "{name}: `{}` declared {} measured {}",
                d.name,
                d.class,
                a.class
            );
            if d.class <= Class::Quadratic {
                assert_eq!(a.class, d.class, "{name}: family `{}`", d.name);
            } else if a.class < d.class {
                lower.push(format!("{name} `{}`: {}", d.name, a.class));
            }
        }
        if clarabel_should_take(&declared) {
            assert!(
                clarabel_should_take(&auto),
                "{name}: Clarabel takes it as declared, not with measured classes"
            );
            assert_eq!(
                clarabel.supports(&declared).is_ok(),
                clarabel.supports(&auto).is_ok(),
                "{name}"
            );
        }
    }
    eprintln!("declared nonlinear, measured lower: {lower:?}");
}

/// A term or family declared with a class below its measured one is refused when the model is
/// compiled, naming it, the classes and the block.
#[test]
fn a_wrongly_declared_class_is_refused() {
    for (name, entry, declared, measured) in [
        // hs071: the product row is quartic, the sphere row quadratic, the objective cubic.
        ("hs071", "product", Class::Linear, Class::Nonlinear),
        ("hs071", "sphere", Class::Linear, Class::Quadratic),
        ("hs071", "f", Class::Quadratic, Class::Nonlinear),
        // hs035's objective is quadratic.
        ("hs035", "f", Class::Linear, Class::Quadratic),
    ] {
        let mut hs = build(name);
        hs.model.set_class(entry, declared).expect("known name");
        match hs.model.compile() {
            Err(ModelError::WrongClass {
                name: got,
                declared: d,
                measured: m,
                block,
                ..
            }) => {
                assert_eq!((got.as_str(), d, m), (entry, declared, measured), "{name}");
                assert!(block.starts_with(entry), "{name}: block `{block}`");
            }
            Err(e) => panic!("{name}: {entry} declared {declared}: other error {e}"),
            Ok(_) => panic!("{name}: {entry} declared {declared} was accepted"),
        }
    }
    let mut hs = build("hs071");
    assert!(matches!(
        hs.model.set_class("nowhere", Class::Auto),
        Err(ModelError::UnknownName { .. })
    ));
}

/// The listed solution of HS116 in Schittkowski's Fortran of the collection (PROB.FOR, TP116:
/// `XEX`, 12 digits; flagged `LEX = .FALSE.`, not exact) and its objective `FEX`.
const HS116_XEX: [f64; 13] = [
    0.803770278595,
    0.899986033670,
    0.970972419495,
    0.0999995162129,
    0.190815447786,
    0.460571745738,
    574.080310673,
    74.0804261398,
    500.016155317,
    0.0999999999985,
    20.2341325935,
    77.3475459898,
    0.00673039736648,
];
/// `FEX` of TP116 (PROB.FOR); Hock & Schittkowski (1981) print it as 97.588409.
const HS116_FEX: f64 = 97.5884089805;

/// Which optimum of HS116 is right for our formulation: the listed point is feasible (to
/// 1e-6) with the listed objective, but it is not stationary: each active row is slightly
/// inside its bound. Ipopt started there ends at the catalogue's reference 97.5875096, below
/// the listed value, and the gap is what the multipliers at that optimum predict from the
/// listed point's slacks (first order: `f(listed) - f* = sum |lambda_i| slack_i`). So 97.588409
/// is the value at a point a little inside the feasible set, and 97.5875096 the local optimum
/// of the same formulation.
#[test]
fn hs116_reference_is_the_local_optimum_just_below_the_listed_point() {
    let (hs, p) = compile("hs116");
    let at = p.report(&HS116_XEX, None).expect("evaluates");
    assert!(
        (at.objective - HS116_FEX).abs() <= 1e-9 * HS116_FEX,
        "f(listed x) = {:.12}",
        at.objective
    );
    assert!(at.max_violation <= FEAS_TOL, "listed point: {at}");
    let ipopt = nlp_tests::run::suite_solver("ipopt").expect("ipopt");
    let r = ipopt
        .solve(&p, &Start::point(HS116_XEX.to_vec()), &mut NoObserver)
        .expect("solves");
    assert_eq!(r.status, Status::Optimal, "{}", r.status);
    let f = r.objective();
    assert!(
        f_error(f, hs.published_optimum_f) <= F_TOL,
        "from the listed point: f = {f:.10}, reference {}",
        hs.published_optimum_f
    );
    let gap = HS116_FEX - f;
    assert!(gap > 5e-4, "gap {gap:.3e}");
    // The first-order prediction of the gap from the listed point's slacks.
    let mult = r.multipliers.as_ref().expect("Ipopt's multipliers");
    let mut g = vec![0.0; p.m()];
    p.constraints(&HS116_XEX, &mut g).expect("rows");
    let (lo, hi) = (p.g_lower(), p.g_upper());
    let mut predicted = 0.0;
    for i in 0..p.m() {
        let slack = if mult.rows[i] < 0.0 {
            g[i] - lo[i]
        } else {
            hi[i] - g[i]
        };
        if slack.is_finite() {
            predicted += mult.rows[i].abs() * slack;
        }
    }
    for j in 0..p.n() {
        predicted += mult.lower[j] * (HS116_XEX[j] - p.x_lower()[j])
            + mult.upper[j] * (p.x_upper()[j] - HS116_XEX[j]);
    }
    let mut slacks: Vec<String> = Vec::new();
    for i in 0..p.m() {
        if mult.rows[i].abs() > 1e-3 {
            let slack = if mult.rows[i] < 0.0 {
                g[i] - lo[i]
            } else {
                hi[i] - g[i]
            };
            slacks.push(format!(
                "{} {:.2e} (lambda {:.1})",
                p.row_label(i),
                slack,
                mult.rows[i]
            ));
        }
    }
    eprintln!(
        "hs116: f(listed) = {:.10}, f* = {f:.10}, gap {gap:.4e}, predicted {predicted:.4e}; \
         active rows at the listed point: {}",
        at.objective,
        slacks.join(", ")
    );
    assert!(
        (predicted - gap).abs() <= 0.1 * gap,
        "gap {gap:.4e}, first-order prediction {predicted:.4e}"
    );
}

/// CCSAQ on hs108 stops at f = -0.5 (`NLOPT_XTOL_REACHED`), neither the published optimum
/// (-0.866) nor the local minimum Ipopt finds (-0.675). Decided (issue 17): it is a genuine
/// first-order KKT point (the model's residual with its estimated multipliers is ~3e-9) and it
/// passes the second-order check: the Lagrangian's Hessian on the directions that keep every
/// active row is positive semidefinite, with zero eigenvalues (the active set is degenerate:
/// vertex (x5, x6) sits at the origin, where `-x5 x9 >= 0` and `x5 x8 - x6 x7 >= 0` meet, and
/// five active rows have rank four). Minimising within balls of radius 1e-2 and 1e-3 around it
/// from 300 random starts each (scipy's SLSQP on the same formulation, outside this suite)
/// finds no feasible point below f = -0.5: a non-isolated local minimum, not a false success.
/// It stays `optimal` (a local minimum that is not the published optimum, like Ipopt's -0.675;
/// Ipopt started 1e-3 away from it may still reach -0.866: an interior-point path leaves the
/// neighbourhood).
#[test]
fn ccsaq_on_hs108_ends_at_a_degenerate_local_minimum() {
    let (_, p) = compile("hs108");
    let r = default_solver("ccsaq")
        .solve(&p, &Start::of(&p), &mut NoObserver)
        .expect("solves");
    assert!((r.objective() + 0.5).abs() < 1e-6, "f = {}", r.objective());
    assert_eq!(r.status, Status::Optimal, "{}", r.status);
    let kkt = r.kkt_residual().expect("estimated multipliers");
    assert!(kkt <= backends::VERIFY_KKT_TOL, "KKT residual {kkt:.3e}");
    let m = p.estimate_multipliers(&r.x).expect("estimates");
    let so = p.second_order(&r.x, &m).expect("second order");
    eprintln!("hs108 ccsaq: {so:?}");
    assert!(so.free_directions > 0, "{so:?}");
    let tol = backends::SECOND_ORDER_TOL * so.scale;
    assert!(so.min_curvature >= -tol, "{so:?}");
    assert!(so.min_curvature <= tol, "a flat direction: {so:?}");
}

/// The second-order check catches a saddle: `min x0^2 - x1^2` on the box [-1, 1]^2, started
/// at the stationary point (0, 0). SLSQP stops there at once (zero gradient), the estimated
/// multipliers verify first order, and the negative curvature along x1 makes it
/// `not-a-minimum`.
#[test]
fn a_saddle_point_found_without_multipliers_is_not_a_minimum() {
    struct Saddle;
    impl nlp_core::Block for Saddle {
        fn eval<S: nlp_core::Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
            out[0] = x[0] * x[0] - x[1] * x[1];
        }
    }
    let mut m = nlp_core::Model::new("saddle");
    let x = m
        .variables("x", 2)
        .bounds(-1.0, 1.0)
        .start(&[0.0, 0.0])
        .add()
        .expect("variables");
    m.objective("f", Saddle)
        .reads(&[x.all()])
        .add()
        .expect("objective");
    let p = m.compile().expect("compiles");
    let r = default_solver("slsqp")
        .solve(&p, &Start::of(&p), &mut NoObserver)
        .expect("solves");
    match &r.status {
        Status::NotMinimum {
            curvature,
            worst_variable,
            ..
        } => {
            assert!((curvature + 2.0).abs() < 1e-9, "{curvature}");
            assert_eq!(worst_variable, "x[1]");
        }
        other => panic!(
            "expected not-a-minimum, got {other} ({}) at {:?}",
            r.native_status, r.x
        ),
    }
    assert!(r
        .status
        .to_string()
        .starts_with("first-order point, not a local minimum"));
}

/// Issue 25, item 12: SLSQP on HS74 (three equalities of sines) hung after NLopt had returned,
/// in the model's multiplier estimate (a dependent column gave a step of 0/0, ignored, in a
/// loop without a bound). It returns at once now, verified at the published optimum, with the
/// defaults and with the suite's settings; a solve that did not return within a minute fails
/// the test instead of hanging it.
#[test]
fn slsqp_on_hs74_returns_verified_at_the_optimum() {
    for settings in ["defaults", "suite"] {
        let (hs, p) = compile("hs074");
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let solver = if settings == "defaults" {
                default_solver("slsqp")
            } else {
                nlp_tests::run::suite_solver("slsqp").expect("slsqp")
            };
            let _ = tx.send(solver.solve(&p, &Start::of(&p), &mut NoObserver));
        });
        let started = Instant::now();
        let r = rx
            .recv_timeout(Duration::from_secs(60))
            .unwrap_or_else(|_| panic!("{settings}: no result after 60 s"))
            .expect("solves");
        assert!(started.elapsed() < Duration::from_secs(60));
        assert_eq!(r.status, Status::Optimal, "{settings}: {}", r.status);
        let ferr = f_error(r.objective(), hs.published_optimum_f);
        assert!(ferr <= F_TOL, "{settings}: f = {}", r.objective());
        let kkt = r.kkt_residual().expect("estimated multipliers");
        assert!(
            kkt <= backends::VERIFY_KKT_TOL,
            "{settings}: KKT residual {kkt:.3e}"
        );
    }
}
