//! Working-set solves (issue 6) against solves of the whole problem, with the real Ipopt.

use backends::{
    solve_working_set, Ipopt, IpoptSettings, NoObserver, Restart, Solver, Start, Status,
    WorkingSetOptions,
};
use nlp_core::{Block, Class, IndexSet, Model, Problem, Scalar};

/// Side `k` of a regular polygon with `N_SIDES` sides around the unit circle:
/// `cos(t_k) x + sin(t_k) y <= 1`.
struct Side;
const N_SIDES: usize = 200;
impl Block for Side {
    fn eval<S: Scalar>(&self, index: &[usize], x: &[S], out: &mut [S]) {
        let t = 2.0 * std::f64::consts::PI * index[0] as f64 / N_SIDES as f64;
        out[0] = x[0] * t.cos() + x[1] * t.sin();
    }
}

/// A ring of circles `(x - c_k)^2 + (y - c_k)^2 >= 0.01` far from the answer (nonlinear rows
/// that stay inactive).
struct Far;
impl Block for Far {
    fn eval<S: Scalar>(&self, index: &[usize], x: &[S], out: &mut [S]) {
        let c = -5.0 - index[0] as f64;
        out[0] = (x[0] - c) * (x[0] - c) + (x[1] - c) * (x[1] - c);
    }
}

struct Dist;
impl Block for Dist {
    fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        out[0] = (x[0] - 3.0) * (x[0] - 3.0) + (x[1] - 3.0) * (x[1] - 3.0);
    }
}

/// min |x - (3, 3)|^2 over the polygon, with 50 far circles: the answer is the middle of side
/// 25 (at 45 degrees), `(1, 1) / sqrt 2`, objective `2 (3 - 1/sqrt 2)^2`.
fn polygon() -> Problem {
    let mut m = Model::new("polygon");
    let x = m.variables("x", 2).bounds(-10.0, 10.0).add().expect("x");
    m.objective("dist", Dist)
        .reads(&[x.all()])
        .class(Class::Quadratic)
        .add()
        .expect("objective");
    m.constraints("side", IndexSet::range("k", 0..N_SIDES), Side)
        .reads(&[x.all()])
        .class(Class::Linear)
        .upper(1.0)
        .add()
        .expect("sides");
    m.constraints("far", IndexSet::range("c", 0..50), Far)
        .reads(&[x.all()])
        .lower(0.01)
        .add()
        .expect("far");
    m.compile().expect("compile")
}

fn optimum() -> f64 {
    2.0 * (3.0 - std::f64::consts::FRAC_1_SQRT_2).powi(2)
}

#[test]
fn working_set_finds_the_whole_problems_optimum_with_few_rows() {
    let solver = Ipopt::default();
    if !solver.available().is_available() {
        eprintln!("skipped: {}", solver.available());
        return;
    }
    let p = polygon();
    let full = solver
        .solve(&p, &Start::of(&p), &mut NoObserver)
        .expect("full solve");
    assert!(full.status.is_success(), "{:?}", full.status);
    for restart in [Restart::FromAnswer, Restart::FromStart] {
        // A radius so small that the first working set is empty: the first answer is (3, 3),
        // outside the polygon, and the violated sides come in at the next round.
        let opts = WorkingSetOptions {
            radius: 1e-3,
            add_radius: 0.05,
            restart,
            ..WorkingSetOptions::default()
        };
        let w = solve_working_set(&solver, &p, &Start::of(&p), &mut NoObserver, &opts)
            .expect("working-set solve");
        let r = &w.result;
        assert!(r.status.is_success(), "{:?}", r.status);
        assert!(w.rounds.len() >= 2, "{:?}", w.rounds);
        assert_eq!(w.rounds[0].rows, 0);
        assert!(w.rounds[0].violated > 0);
        let last = w.rounds.last().expect("a round");
        assert_eq!(last.violated, 0);
        // The sides violated at (3, 3) come in (fewer than half of them); no far circle does.
        assert!(w.working_set.len() < N_SIDES / 2, "{}", w.working_set.len());
        assert!(w.working_set.iter().all(|&r| r < N_SIDES));
        // The answer is the whole problem's, checked on the whole problem.
        assert!(
            (r.objective() - optimum()).abs() < 1e-7,
            "{}",
            r.objective()
        );
        assert!((r.objective() - full.objective()).abs() < 1e-7);
        for (a, b) in r.x.iter().zip(&full.x) {
            assert!((a - b).abs() < 1e-6, "{:?} vs {:?}", r.x, full.x);
        }
        let rep = r.report.as_ref().expect("report");
        assert_eq!(rep.families.len(), 2);
        assert!(rep.max_violation <= 1e-6);
        let kkt = rep
            .kkt
            .as_ref()
            .expect("multipliers spread to the whole problem");
        assert!(kkt.residual < 1e-6, "{kkt:?}");
        assert_eq!(r.multipliers.as_ref().map(|m| m.rows.len()), Some(p.m()));
        // The binding side carries the multiplier; the far circles none.
        let mu = &r.multipliers.as_ref().expect("multipliers").rows;
        assert!(mu[25].abs() > 1.0, "{}", mu[25]);
        assert!(mu[N_SIDES..].iter().all(|&v| v == 0.0 || v.abs() < 1e-6));
        // Evaluations of every round and of the driver are counted.
        assert!(r.evals.hess.calls > 0 && r.evals.jac.calls > 0);
        assert!(r.time_in_evaluations <= r.time_total);
    }
}

#[test]
fn a_failed_working_set_falls_back_to_the_whole_problem() {
    let solver = Ipopt::new(IpoptSettings {
        max_iter: 1,
        ..IpoptSettings::default()
    });
    if !solver.available().is_available() {
        eprintln!("skipped: {}", solver.available());
        return;
    }
    let p = polygon();
    let w = solve_working_set(
        &solver,
        &p,
        &Start::of(&p),
        &mut NoObserver,
        &WorkingSetOptions::default(),
    )
    .expect("working-set solve");
    assert_eq!(w.rounds.len(), 2, "{:?}", w.rounds);
    assert!(w.rounds[0].rows < p.m());
    assert_eq!(w.rounds[1].rows, p.m());
    assert_eq!(w.result.status, Status::MaxIterations);
    assert_eq!(w.working_set.len(), p.m());
}

#[test]
fn a_start_of_the_wrong_length_is_an_error() {
    let p = polygon();
    let e = solve_working_set(
        &Ipopt::default(),
        &p,
        &Start::point(vec![0.0; 3]),
        &mut NoObserver,
        &WorkingSetOptions::default(),
    )
    .expect_err("bad start");
    assert!(e.to_string().contains("length 3"), "{e}");
}
