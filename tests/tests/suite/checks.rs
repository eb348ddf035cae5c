//! The checks behind the generated tests, one function per kind of test.

use backends::Solver;
use nlp_core::{Class, Problem};
use nlp_tests::known::known_failure;
use nlp_tests::run::{self, f_error, suite_solver, FEAS_TOL, F_TOL};
use nlp_tests::{by_name, HsProblem};

/// Builds catalogue problem `name`.
pub fn build(name: &str) -> HsProblem {
    let b = by_name(name).unwrap_or_else(|| panic!("{name} is not in the catalogue"));
    b().unwrap_or_else(|e| panic!("{name}: model error: {e}"))
}

/// Builds and compiles `name`; the second value is a fresh copy of the catalogue entry (its
/// model uncompiled), for the published data.
pub fn compile(name: &str) -> (HsProblem, Problem) {
    let p = build(name)
        .model
        .compile()
        .unwrap_or_else(|e| panic!("{name}: compile: {e}"));
    (build(name), p)
}

/// The model at the published optimum reproduces the published objective to [`F_TOL`] and is
/// feasible to the allowance of the printed digits.
pub fn transcription(name: &str) {
    let (hs, p) = compile(name);
    assert_eq!(hs.name, name);
    assert_eq!(p.name(), name, "model name");
    let Some(x) = hs.published_x.as_ref() else {
        // Only a problem whose listed solution is known not to be exact has none (HS116): its
        // model must still evaluate at the start, and its source must say so.
        assert!(
            hs.source.contains("listed solution"),
            "{name}: no published point, and the source does not say why: {}",
            hs.source
        );
        let r = p.report(p.start(), None).expect("evaluates at the start");
        assert!(
            r.objective.is_finite(),
            "{name}: f(start) = {}",
            r.objective
        );
        return;
    };
    assert_eq!(x.len(), p.n(), "{name}: published point length");
    let r = p.report(x, None).expect("evaluates at the published point");
    let err = f_error(r.objective, hs.published_optimum_f);
    assert!(
        err <= F_TOL,
        "{name}: f(published x) = {:.12e}, published f* = {:.12e}, relative error {err:.2e}",
        r.objective,
        hs.published_optimum_f
    );
    assert!(
        r.max_violation <= hs.published_x_violation,
        "{name}: the published point violates the model by {:.3e} (allowed {:.1e}):\n{r}",
        r.max_violation,
        hs.published_x_violation
    );
    // An allowance above 1e-6 must be needed: it documents the printed digits, nothing else.
    if hs.published_x_violation > FEAS_TOL {
        assert!(
            r.max_violation > FEAS_TOL,
            "{name}: the published point is feasible to {:.1e}; drop the larger allowance",
            r.max_violation
        );
    }
}

/// `check_derivatives` passes at the start point and at a pseudo-random point near it.
pub fn derivatives(name: &str) {
    let (_, p) = compile(name);
    let start = p.start().to_vec();
    let seed = name
        .bytes()
        .fold(7u64, |h, b| h.wrapping_mul(31).wrapping_add(b as u64));
    let near = run::nearby_point(&p, &start, seed);
    assert_ne!(start, near);
    for (what, x) in [("start", &start), ("nearby point", &near)] {
        if let Err(e) = run::check_derivatives(&p, x) {
            panic!("{name}: derivative check at the {what} {x:?} fails:\n{e}");
        }
    }
}

/// Terms and families declared linear or quadratic have a constant Hessian: the same at the
/// start point and at a point near it (linear ones are covered by `check_derivatives`, which
/// flags curvature in a linear family).
pub fn declared_classes(name: &str) {
    let (_, p) = compile(name);
    let a = p.start().to_vec();
    let b = run::nearby_point(&p, &a, 12345);
    let nnz = p.hessian_structure().0.len();
    let hess = |x: &[f64], obj: f64, lambda: &[f64]| {
        let mut h = vec![0.0; nnz];
        p.hessian_values(x, obj, lambda, &mut h).expect("hessian");
        h
    };
    let same = |ha: &[f64], hb: &[f64]| {
        ha.iter()
            .zip(hb)
            .all(|(u, v)| (u - v).abs() <= 1e-9 * (1.0 + u.abs()))
    };
    let zero = vec![0.0; p.m()];
    if p.objective_class() <= Class::Quadratic {
        assert!(
            same(&hess(&a, 1.0, &zero), &hess(&b, 1.0, &zero)),
            "{name}: the objective is declared {} but its Hessian is not constant",
            p.objective_class()
        );
    }
    for fam in p.families() {
        if fam.class == Class::Quadratic {
            let mut l = zero.clone();
            l[fam.rows.clone()].fill(1.0);
            assert!(
                same(&hess(&a, 0.0, &l), &hess(&b, 0.0, &l)),
                "{name}: family `{}` is declared quadratic but its Hessian is not constant",
                fam.name
            );
        }
    }
}

/// Whether the objective's Hessian at the start has a negative 1x1 or 2x2 principal minor
/// (`P_jj < 0` or `P_ii P_jj < P_ij^2`): a proof that it is not positive semidefinite,
/// independent of Clarabel's own Cholesky test.
pub fn negative_principal_minor(p: &Problem) -> bool {
    let n = p.n();
    let (hr, hc) = p.hessian_structure();
    let mut hv = vec![0.0; hr.len()];
    p.hessian_values(p.start(), 1.0, &vec![0.0; p.m()], &mut hv)
        .expect("Hessian at the start");
    let mut a = vec![0.0; n * n];
    for ((&r, &c), &v) in hr.iter().zip(hc).zip(&hv) {
        a[r * n + c] += v;
        if r != c {
            a[c * n + r] += v;
        }
    }
    (0..n).any(|i| {
        a[i * n + i] < 0.0
            || (0..i).any(|j| a[i * n + i] * a[j * n + j] < a[i * n + j] * a[i * n + j] - 1e-12)
    })
}

/// Whether Clarabel should take `p` by the declared classes: objective at most quadratic,
/// every family linear (a nonconvex quadratic objective is refused all the same).
pub fn clarabel_should_take(p: &Problem) -> bool {
    p.objective_class() <= Class::Quadratic && p.families().iter().all(|f| f.class == Class::Linear)
}

/// Solves `name` with `solver` (suite settings) and checks the published optimum is reached:
/// success status, `|f - f*| <= 1e-6 max(1, |f*|)` and the model's violation <= 1e-6. A listed
/// known failure must still fail the same way. A solver that does not take the problem must
/// say why, naming the objective or the family.
pub fn solve_on(name: &str, solver_name: &str) {
    let solver: Box<dyn Solver> = suite_solver(solver_name).expect("a suite solver");
    let availability = solver.available();
    if !availability.is_available() {
        eprintln!("skipped: {solver_name} is not available in this build: {availability}");
        return;
    }
    let (hs, p) = compile(name);
    match solver.supports(&p) {
        Err(u) => {
            if let Some(k) = known_failure(name, solver_name) {
                panic!(
                    "{name}: {solver_name} now refuses the problem ({u}); it was a known \
                     failure ({}): update KNOWN_FAILURES and this check",
                    k.reason
                );
            }
            assert_eq!(
                solver_name, "clarabel",
                "{name}: {solver_name} refuses the problem: {u}"
            );
            // By class it may take the problem: then only a nonconvex objective is a reason.
            let nonconvex = u.to_string().contains("not convex");
            if nonconvex {
                assert!(
                    negative_principal_minor(&p),
                    "{name}: Clarabel calls the objective nonconvex, but every 1x1 and 2x2 \
                     principal minor of its Hessian is nonnegative: {u}"
                );
            }
            assert!(
                !clarabel_should_take(&p) || nonconvex,
                "{name}: Clarabel refuses a problem with a quadratic objective and linear \
                 families: {u}"
            );
            let named = if p.objective_class() > Class::Quadratic || nonconvex {
                "objective".to_string()
            } else {
                let fam = p.families().iter().find(|f| f.class != Class::Linear);
                format!("`{}`", fam.expect("a nonlinear family").name)
            };
            assert!(
                u.to_string().contains(&named),
                "{name}: Clarabel's refusal does not name the {named}: {u}"
            );
            return;
        }
        Ok(()) => {
            if solver_name == "clarabel" {
                assert!(
                    clarabel_should_take(&p),
                    "{name}: Clarabel accepts a problem with a nonlinear objective or family"
                );
            }
        }
    }
    let o = run::solve(hs, solver.as_ref()).unwrap_or_else(|e| panic!("{name}: {e}"));
    match known_failure(name, solver_name) {
        None => assert!(
            o.passes(),
            "{name}: {o}\n(needs a success status, relative objective error <= {F_TOL:.0e} and \
             violation <= {FEAS_TOL:.0e}; x = {:?})",
            o.x
        ),
        Some(k) => {
            assert!(
                !o.passes(),
                "{name} on {solver_name} now passes ({o}): remove it from KNOWN_FAILURES \
                 (it was: {})",
                k.reason
            );
            assert_eq!(
                o.status.short(),
                k.status,
                "{name} on {solver_name} fails differently now: {o}; recorded: {}",
                k.reason
            );
            assert!(
                k.same_f(o.f),
                "{name} on {solver_name} ends at another objective: {o}; recorded f = {}",
                k.f
            );
        }
    }
}
