//! One module per catalogue problem, one test per check and per (problem, solver) pair.

/// For each problem: `transcription`, `derivatives`, `declared_classes`, and one test per
/// backend (`ipopt`, `ipopt_lbfgs`, `slsqp`, `clarabel`, `sqp`); plus a test that the list covers the
/// whole catalogue.
macro_rules! hs_suite {
    ($($p:ident),* $(,)?) => {
        $(
            mod $p {
                use crate::checks;

                #[test]
                fn transcription() {
                    checks::transcription(stringify!($p));
                }

                #[test]
                fn derivatives() {
                    checks::derivatives(stringify!($p));
                }

                #[test]
                fn declared_classes() {
                    checks::declared_classes(stringify!($p));
                }

                #[test]
                fn ipopt() {
                    checks::solve_on(stringify!($p), "ipopt");
                }

                #[test]
                fn ipopt_lbfgs() {
                    checks::solve_on(stringify!($p), "ipopt-lbfgs");
                }

                #[test]
                fn slsqp() {
                    checks::solve_on(stringify!($p), "slsqp");
                }

                #[test]
                fn clarabel() {
                    checks::solve_on(stringify!($p), "clarabel");
                }

                #[test]
                fn sqp() {
                    checks::solve_on(stringify!($p), "sqp");
                }
            }
        )*

        #[test]
        fn the_suite_covers_the_whole_catalogue() {
            let listed = [$(stringify!($p)),*];
            let catalogue: Vec<&str> = nlp_tests::CATALOGUE.iter().map(|(n, _)| *n).collect();
            assert_eq!(listed.to_vec(), catalogue);
        }
    };
}

hs_suite!(
    hs001, hs002, hs003, hs004, hs005, hs038, hs045, // bounds only
    hs028, hs048, hs049, hs050, hs051, hs052, hs053, // linear equalities
    hs006, hs007, hs026, hs027, hs039, hs040, hs042, hs046, hs047, hs061, hs063, hs077, hs078,
    hs079, // nonlinear equalities
    hs021, hs024, hs035, hs036, hs037, hs044, hs076, // linear inequalities
    hs010, hs011, hs012, hs015, hs018, hs022, hs023, hs029, hs034, hs043, hs065, hs100, hs108,
    hs116, // nonlinear inequalities
    hs014, hs032, hs071, hs073, hs074, // equalities and inequalities
);
