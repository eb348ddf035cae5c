//! Screening of the bounce problems and working-set solves (issue 6): the answer satisfies
//! every row of the full problem, and the plan describes the full problem.

use tasks::planner::problems::PairSet;
use tasks::planner::{plan, Quiet};
use tasks::scenario::solver::build_solver;
use tasks::scenario::Scenario;

fn first_movement(screening: bool) -> tasks::plan::ProblemOut {
    movement_one(|s| s.screening = screening)
        .into_iter()
        .find(|r| r.kind == "bounce")
        .expect("a bounce problem")
}

/// The problems of the first movement at N_T = 6, with `settings` changed.
fn movement_one(
    settings: impl FnOnce(&mut tasks::scenario::settings::PlannerSettings),
) -> Vec<tasks::plan::ProblemOut> {
    let mut sc = Scenario::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenarios/toy-vehicle.toml"
    ))
    .expect("the toy-vehicle scenario");
    sc.movements.truncate(1);
    sc.settings.n_t = 6;
    settings(&mut sc.settings);
    let solver = build_solver(&sc.solver, None).expect("ipopt");
    let p = plan(&sc, solver.as_ref(), &mut Quiet).expect("a plan");
    p.movements[0].problems.clone()
}

#[test]
fn working_set_answers_satisfy_every_row_of_the_whole_problems() {
    let full = movement_one(|_| {});
    let ws = movement_one(|s| s.working_set = true);
    assert_eq!(ws.len(), full.len());
    for (w, f) in ws.iter().zip(&full) {
        assert_eq!(w.status, "optimal", "{}", w.name);
        assert_eq!((w.n, w.m), (f.n, f.m), "{}", w.name);
        assert!(f.working_set.is_none());
        let set = w.working_set.expect("working-set record");
        assert!(set.rounds >= 1);
        assert!(set.rows < w.m, "{}: {} of {}", w.name, set.rows, w.m);
        assert!(w.max_violation <= 1e-6, "{}: {}", w.name, w.max_violation);
        // Every solve records its evaluations by kind; they add up to its evaluation time.
        for r in [w, f] {
            let e = r.evaluations.expect("evaluations");
            assert!(e.f.calls > 0 && e.g.calls > 0 && e.jac.calls > 0 && e.hess.calls > 0);
            let sum = e.f.time_s + e.grad.time_s + e.g.time_s + e.jac.time_s + e.hess.time_s;
            // Several starts on several threads add their evaluation times up.
            let threads = match r.search {
                Some(_) => std::thread::available_parallelism().map_or(1, |n| n.get()),
                None => 1,
            };
            assert!(
                sum <= r.time_s * threads as f64,
                "{}: {sum} > {} x {threads}",
                r.name,
                r.time_s
            );
            assert!(
                (sum - r.time_eval_s).abs() <= 1e-6 + 1e-9 * r.time_eval_s,
                "{}: {sum} vs {}",
                r.name,
                r.time_eval_s
            );
        }
        for fam in &w.families {
            assert!(fam.worst_violation <= 1e-6, "{}", fam.name);
        }
    }
    // The final posture problem reaches the same optimum as the whole problem.
    let (wa, fa) = (&ws[0], &full[0]);
    assert_eq!(wa.kind, "final");
    let rel = (wa.objective - fa.objective).abs() / fa.objective;
    assert!(rel < 1e-6, "{} vs {}", wa.objective, fa.objective);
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
