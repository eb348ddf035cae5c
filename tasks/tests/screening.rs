//! Screening of the bounce problems (issue 6): the screened answer satisfies every row of the
//! full problem, and the plan describes the full problem.

use tasks::problems::PairSet;
use tasks::scenario::Scenario;
use tasks::sequence::{plan, Quiet};
use tasks::solver_setup::build_solver;

fn first_movement(screening: bool) -> tasks::plan::ProblemOut {
    let mut sc = Scenario::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenarios/toy-vehicle.toml"
    ))
    .expect("the toy-vehicle scenario");
    sc.movements.truncate(1);
    sc.settings.n_t = 6;
    sc.settings.screening = screening;
    let solver = build_solver(&sc.solver, None).expect("ipopt");
    let p = plan(&sc, solver.as_ref(), &mut Quiet).expect("a plan");
    p.movements[0]
        .problems
        .iter()
        .find(|r| r.kind == "bounce")
        .expect("a bounce problem")
        .clone()
}

#[test]
fn screened_bounce_problem_satisfies_every_row() {
    let full = first_movement(false);
    let screened = first_movement(true);
    assert_eq!(screened.status, "optimal");
    assert_eq!((screened.n, screened.m), (full.n, full.m));
    assert!(screened.max_violation <= 1e-6, "{}", screened.max_violation);
    let names: Vec<_> = screened.families.iter().map(|f| f.name.as_str()).collect();
    let full_names: Vec<_> = full.families.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, full_names);
    for f in &screened.families {
        assert!(
            f.worst_violation <= 1e-6,
            "{}: {}",
            f.name,
            f.worst_violation
        );
    }
}

#[test]
fn pair_sets_merge() {
    let mut a = PairSet {
        obstacles: vec![(0, 1), (1, 2)],
        other: vec![(3, 4)],
    };
    let b = PairSet {
        obstacles: vec![(0, 0), (1, 2)],
        other: vec![],
    };
    assert!(a.union(&b));
    assert_eq!(a.obstacles, vec![(0, 0), (0, 1), (1, 2)]);
    assert!(!a.union(&b));
    assert_eq!(a.len(), 4);
    assert!(!a.is_empty());
}
