//! Tests of the catalogue as a whole and of the known-failure table.

use std::collections::HashSet;

use nlp_tests::known::KNOWN_FAILURES;
use nlp_tests::run::SOLVERS;
use nlp_tests::{Kind, CATALOGUE};

use crate::checks::{build, clarabel_should_take, compile};

#[test]
fn at_least_twenty_problems_with_unique_names_and_sources() {
    assert!(CATALOGUE.len() >= 20, "{} problems", CATALOGUE.len());
    let mut seen = HashSet::new();
    for (name, _) in CATALOGUE {
        assert!(seen.insert(*name), "{name} twice");
        let hs = build(name);
        assert_eq!(hs.name, *name);
        assert_eq!(hs.model.name(), *name);
        assert!(
            hs.source.contains("Hock & Schittkowski (1981)"),
            "{name}: {}",
            hs.source
        );
        let number = name.trim_start_matches("hs").trim_start_matches('0');
        assert!(
            hs.source.contains(&format!("problem {number}")),
            "{name}: source cites another problem: {}",
            hs.source
        );
        assert!(hs.published_optimum_f.is_finite());
    }
}

#[test]
fn every_kind_has_several_problems() {
    for kind in [
        Kind::Bounds,
        Kind::LinearEqualities,
        Kind::NonlinearEqualities,
        Kind::LinearInequalities,
        Kind::NonlinearInequalities,
        Kind::Mixed,
    ] {
        let count = CATALOGUE
            .iter()
            .filter(|(n, _)| build(n).kind == kind)
            .count();
        assert!(count >= 3, "{kind}: {count} problems");
    }
}

/// The kind agrees with the compiled problem: which rows are equalities, which families are
/// linear.
#[test]
fn kinds_agree_with_the_models() {
    for (name, _) in CATALOGUE {
        let (hs, p) = compile(name);
        let fams = p.families();
        let eq = fams.iter().any(|f| f.equality_rows > 0);
        let ineq = fams.iter().any(|f| f.equality_rows < f.rows.len());
        let linear = fams.iter().all(|f| f.class == nlp_core::Class::Linear);
        let expected = match (eq, ineq, linear) {
            (false, false, _) => Kind::Bounds,
            (true, false, true) => Kind::LinearEqualities,
            (true, false, false) => Kind::NonlinearEqualities,
            (false, true, true) => Kind::LinearInequalities,
            (false, true, false) => Kind::NonlinearInequalities,
            (true, true, _) => Kind::Mixed,
        };
        assert_eq!(hs.kind, expected, "{name}");
    }
}

#[test]
fn at_least_eight_problems_run_on_clarabel() {
    let qps: Vec<&str> = CATALOGUE
        .iter()
        .map(|(n, _)| *n)
        .filter(|n| clarabel_should_take(&compile(n).1))
        .collect();
    assert!(qps.len() >= 8, "{qps:?}");
}

#[test]
fn known_failures_name_catalogue_problems_and_suite_solvers_once() {
    let mut seen = HashSet::new();
    for k in KNOWN_FAILURES {
        assert!(nlp_tests::by_name(k.problem).is_some(), "{}", k.problem);
        assert!(SOLVERS.contains(&k.solver), "{}", k.solver);
        assert!(
            seen.insert((k.problem, k.solver)),
            "{} {} twice",
            k.problem,
            k.solver
        );
        assert!(!k.reason.is_empty());
    }
}

/// Clarabel refuses, before solving, a problem with a nonlinear objective (naming the
/// objective) and one with a quadratic objective but a nonlinear family (naming the family),
/// and `solve` returns the same refusal as an error.
#[test]
fn clarabel_refuses_nonlinear_problems_naming_the_culprit() {
    use backends::{NoObserver, SolverError, Start};
    let clarabel = nlp_tests::run::suite_solver("clarabel").expect("clarabel");
    for (name, culprit) in [
        ("hs071", "objective"),
        ("hs022", "`parabola`"),
        ("hs014", "`ellipse`"),
    ] {
        let (_, p) = compile(name);
        let why = clarabel.supports(&p).expect_err(name);
        assert!(why.to_string().contains(culprit), "{name}: {why}");
        if clarabel.available().is_available() {
            match clarabel.solve(&p, &Start::of(&p), &mut NoObserver) {
                Err(SolverError::Unsupported(u)) => assert_eq!(u, why),
                Err(e) => panic!("{name}: {e}"),
                Ok(r) => panic!("{name}: Clarabel solved a nonlinear problem: {}", r.status),
            }
        }
    }
}
