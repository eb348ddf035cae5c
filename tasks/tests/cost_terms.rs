//! Cost terms in the scenario (issue 13): expressions (parsing, errors with their column,
//! values against the built-in terms they restate, exact derivatives), weights, a term
//! registered from outside `tasks`, and the lower bound of the bounce search.
#![allow(clippy::unwrap_used)]

use nlp_core::{CheckOptions, Model};
use robot_model::Robot;
use std::sync::Arc;
use tasks::planner::problems::{bounce_posture, final_posture, PoseTarget};
use tasks::scenario::settings::PlannerSettings;
use tasks::scenario::{Scenario, ScenarioError};
use tasks::terms::costs::{self, Applies, CostContext, CostTerm, CostUse};
use tasks::terms::setting::ArmSetting;
use tasks::PlanError;

const TOY: &str = include_str!("../../scenarios/toy-vehicle.toml");

fn with(extra: &str) -> Result<Scenario, ScenarioError> {
    Scenario::from_str_at(&format!("{TOY}\n{extra}"), "toy-test.toml", None)
}

fn message(e: ScenarioError) -> String {
    match e {
        ScenarioError::Invalid { .. } => e.to_string(),
        e => panic!("not an Invalid error: {e}"),
    }
}

fn bounce_term(expr: &str) -> String {
    format!("[[costs.bounce]]\nname = \"t1\"\nexpr = \"{expr}\"\n")
}

fn final_term(expr: &str) -> String {
    format!("[[costs.final]]\nname = \"t1\"\nexpr = \"{expr}\"\n")
}

#[test]
fn the_lists_still_work_and_tables_add_weighted_terms() {
    let sc = with("").unwrap();
    assert_eq!(sc.costs_final.len(), 1);
    assert_eq!(sc.costs_final[0].name, "joint_displacement");
    assert_eq!(sc.costs_final[0].weight, 1.0);
    let sc = with(
        "[parameters]\nk = 2.5\n\n[[costs.bounce]]\nname = \"low elbows\"\nweight = 5.0\n\
         expr = \"mean(t, z(elbow, t) - z(shoulder, t)) / 1000 * k\"\n\n\
         [[costs.final]]\nname = \"weighted_joint_displacement\"\nweight = 0.5\n",
    )
    .unwrap();
    let names: Vec<(&str, f64)> = sc
        .costs_bounce
        .iter()
        .map(|c| (c.name.as_str(), c.weight))
        .collect();
    assert_eq!(names, [("joint_displacement", 1.0), ("low_elbows", 5.0)]);
    assert!(sc.costs_bounce[1].expr.is_some());
    assert_eq!(sc.costs_final[1].name, "weighted_joint_displacement");
    assert_eq!(sc.parameters["k"], 2.5);
    // The elbow height difference can be negative: no lower bound for the bounce search.
    assert!(!costs::all_nonnegative(&sc.costs_bounce));
    assert!(costs::all_nonnegative(&sc.costs_final));
}

#[test]
fn errors_name_the_file_the_term_and_the_column() {
    let cases = [
        (
            bounce_term("z(elbo, t)"),
            "column 3",
            "unknown point `elbo`",
        ),
        (
            bounce_term("z(elbow, t) +"),
            "column 14",
            "expected a value",
        ),
        (
            final_term("z(elbow, t)"),
            "column 10",
            "needs the trajectory",
        ),
        (
            final_term("mean(t, z(elbow))"),
            "column 6",
            "runs over the samples",
        ),
        (
            final_term("vel(q(1), 1)"),
            "column 1",
            "needs the trajectory",
        ),
        // At t = n_t = 20 the term reads sample 21.
        (
            bounce_term("sum(t, z(palm, t + 1))"),
            "column 16",
            "sample 21 is out of range",
        ),
        // jerk reads t + 2; at t = n_t that is outside.
        (
            bounce_term("sum(t, jerk(q(1, t), t))"),
            "column 18",
            "sample 21 is out of range",
        ),
        (bounce_term("q(12)"), "column 3", "joint 12 is out of range"),
        (
            bounce_term("q(1.5)"),
            "column 3",
            "must be an integer expression",
        ),
        (bounce_term("elbow"), "column 1", "must be a number"),
        (
            bounce_term("z(elbow) * nope"),
            "column 12",
            "unknown name `nope`",
        ),
        (
            bounce_term("dist(palm, blue_colum)"),
            "column 12",
            "unknown name `blue_colum`",
        ),
        (
            bounce_term("frob(1)"),
            "column 1",
            "unknown function `frob`",
        ),
        (bounce_term("elbow + 1"), "column 1", "cannot combine"),
    ];
    for (extra, col, what) in cases {
        let m = message(with(&extra).unwrap_err());
        assert!(m.starts_with("toy-test.toml: `costs."), "{m}");
        assert!(m.contains("term `t1`"), "{m}");
        assert!(m.contains(col), "{col} in {m}");
        assert!(m.contains(what), "{what} in {m}");
    }
    let m = message(
        with("[[costs.bounce]]\nname = \"jd\"\nweight = -1.0\nexpr = \"1\"\n").unwrap_err(),
    );
    assert!(m.contains("weight must be finite and >= 0"), "{m}");
    let m = message(with("[[costs.final]]\nname = \"hand_path\"\n").unwrap_err());
    assert!(m.contains("does not apply to final posture"), "{m}");
    let m = message(with("[[costs.bounce]]\nname = \"joint_displacement\"\n").unwrap_err());
    assert!(m.contains("given twice"), "{m}");
    let m = message(with("[parameters]\nelbow = 3.0\n").unwrap_err());
    assert!(m.contains("parameters.elbow"), "{m}");
}

fn movement1() -> (Robot, ArmSetting, PoseTarget) {
    let robot = Robot::aros();
    let (s, target, _) = tasks::planner::toy_vehicle::movement1(&robot).unwrap();
    (robot, s, target)
}

fn thetaf(s: &ArmSetting, target: &PoseTarget) -> [f64; 11] {
    let mut f = s.theta0;
    f[..7].iter_mut().for_each(|v| *v += 0.2);
    f[7..].copy_from_slice(&target.hand);
    f
}

fn terms_at(p: &nlp_core::Problem, x: &[f64]) -> Vec<(String, f64)> {
    p.report(x, None)
        .unwrap()
        .terms
        .iter()
        .map(|t| (t.name.clone(), t.value))
        .collect()
}

#[test]
fn expressions_restate_the_built_in_terms() {
    let (robot, mut s, target) = movement1();
    let settings = PlannerSettings {
        n_t: 8,
        ..PlannerSettings::default()
    };
    // Pa: the joint displacement written out, and the built-in with weight 3.
    let sc = with(&final_term("sum(j = 1..7, (q(j) - q0(j))^2)")).unwrap();
    s.costs = sc.costs_final.clone();
    s.costs[0].weight = 3.0;
    let pa = final_posture("P1a", &robot, &s, &target, &settings)
        .unwrap()
        .compile()
        .unwrap();
    let x: Vec<f64> = pa.start().iter().map(|v| v * 0.7 + 0.2).collect();
    let t = terms_at(&pa, &x);
    assert_eq!(t[0].0, "joint_displacement");
    assert_eq!(t[1].0, "t1");
    assert!(t[1].1 > 0.1);
    assert!((t[0].1 - 3.0 * t[1].1).abs() < 1e-12 * t[0].1, "{t:?}");
    // Pb: the hand path (mm -> m) written out, against the built-in.
    let sc = with(&bounce_term("sum(t, dist(palm(t), palm(t - 1))) / 1000")).unwrap();
    let sb = ArmSetting {
        costs: vec![CostUse::named("hand_path"), sc.costs_bounce[1].clone()],
        ..s.clone()
    };
    let pb = bounce_posture(
        "P1b",
        &robot,
        &sb,
        &thetaf(&s, &target),
        true,
        None,
        &settings,
    )
    .unwrap()
    .compile()
    .unwrap();
    let xb: Vec<f64> = pb.start().iter().map(|v| v - 0.15).collect();
    let t = terms_at(&pb, &xb);
    assert_eq!((t[0].0.as_str(), t[1].0.as_str()), ("hand_path", "t1"));
    assert!(t[0].1 > 0.1);
    assert!((t[0].1 - t[1].1).abs() < 1e-12, "{t:?}");
}

#[test]
fn expression_terms_have_exact_derivatives() {
    let (robot, mut s, target) = movement1();
    let settings = PlannerSettings {
        n_t: 6,
        ..PlannerSettings::default()
    };
    let final_exprs = [
        "sum(j = 1..7, abs(q(j) - qf(j) + 0.1)) + exp(q(2) / 3) + log(3 + sin(q(3)) * cos(q(4)))",
        "dist(palm, blue_column) / 1000 + sqrt(norm2(elbow - wrist)) / 100 + (z(tip1) / 1000)^3",
        "sum(p in [elbow, wrist, f2_tip, palm_low], sq(z(p) - z(shoulder)) / 1e5) + 2^(q(1))",
    ];
    for expr in final_exprs {
        let sc = with(&final_term(expr)).unwrap();
        s.costs = sc.costs_final[1..].to_vec();
        let pa = final_posture("P1a", &robot, &s, &target, &settings)
            .unwrap()
            .compile()
            .unwrap();
        let x: Vec<f64> = pa.start().iter().map(|v| v * 0.8 + 0.1).collect();
        for c in pa.check_derivatives(&x, &CheckOptions::default()).unwrap() {
            assert!(c.passed, "{expr}: {c:?}");
        }
    }
    let bounce_exprs = [
        "mean(t, z(elbow, t) - z(shoulder, t)) / 1000",
        "sum(t = 1..n_t - 1, norm2(acc(palm(t), t)) / 1e8) + sum(t, sq(vel(q(2, t), t)))",
        "sum(t = 1..n_t - 2, sq(jerk(x(f1_tip, t), t) / 1e5)) + sum(t = 3..3, norm(vel(wrist(t), t))) * dt",
        "mean(t, sum(p in [elbow, palm], 1 / dist(p(t), green_column))) * 1000 + q(8) * q(9)",
    ];
    let tf = thetaf(&s, &target);
    for expr in bounce_exprs {
        let sc = with(&bounce_term(expr)).unwrap();
        s.costs = sc.costs_bounce[1..].to_vec();
        let pb = bounce_posture("P1b", &robot, &s, &tf, true, None, &settings)
            .unwrap()
            .compile()
            .unwrap();
        let x: Vec<f64> = pb.start().iter().map(|v| v - 0.15).collect();
        let checks = pb.check_derivatives(&x, &CheckOptions::default()).unwrap();
        let term = checks.iter().find(|c| c.name == "t1").unwrap();
        assert!(term.passed, "{expr}: {term:?}");
        for c in checks {
            assert!(c.passed, "{expr}: {c:?}");
        }
    }
}

#[test]
fn a_non_finite_value_at_the_start_names_the_column_and_the_problem() {
    let (robot, mut s, target) = movement1();
    let sc = with(&final_term(
        "q(1)^2 + log(z(elbow) + 100000) + sqrt(z(palm) - 5000)",
    ))
    .unwrap();
    s.costs = sc.costs_final.clone();
    let e = final_posture("P1a", &robot, &s, &target, &PlannerSettings::default())
        .err()
        .unwrap();
    assert!(matches!(e, PlanError::CostExpr { column: 35, .. }), "{e}");
    let m = e.to_string();
    assert!(
        m.starts_with("toy-test.toml: costs.final[0] `t1`, column 35"),
        "{m}"
    );
    assert!(m.contains("P1a") && m.contains("not finite"), "{m}");
    // An object held by the hand is not in the problem's scene.
    let sc = with(&final_term("dist(palm, magenta_column)")).unwrap();
    s.costs = sc.costs_final.clone();
    let e = final_posture("P1a", &robot, &s, &target, &PlannerSettings::default())
        .err()
        .unwrap();
    assert!(matches!(e, PlanError::CostExpr { column: 12, .. }), "{e}");
    // A carried object's sphere when the hand carries nothing.
    let sc = with(&final_term("z(object1)")).unwrap();
    s.costs = sc.costs_final.clone();
    let e = final_posture("P1a", &robot, &s, &target, &PlannerSettings::default())
        .err()
        .unwrap();
    assert!(e.to_string().contains("carries nothing"), "{e}");
}

/// A term written outside `tasks`: the squared height of the elbow above the table, in m^2.
struct ElbowHeight;

struct ElbowHeightBlock {
    kin: Arc<tasks::motion::kin::ArmKin>,
    table: f64,
    weight: f64,
}

impl nlp_core::Block for ElbowHeightBlock {
    fn eval<S: nlp_core::Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        let e = self.kin.model.forward(&self.kin.posture(0, x)).elbow();
        let h = (e[2] - self.table) * 1e-3;
        out[0] = h * h * self.weight;
    }
}

impl CostTerm for ElbowHeight {
    fn name(&self) -> &str {
        "elbow_height_test"
    }
    fn applies_to(&self) -> Applies {
        Applies::Final
    }
    fn nonnegative(&self) -> bool {
        true
    }
    fn add(
        &self,
        m: &mut Model,
        term: &str,
        weight: f64,
        ctx: &CostContext,
    ) -> Result<(), PlanError> {
        m.objective(
            term,
            ElbowHeightBlock {
                kin: ctx.kin.clone(),
                table: -600.0,
                weight,
            },
        )
        .reads(&[ctx.x])
        .add()?;
        Ok(())
    }
}

#[test]
fn a_term_registered_outside_tasks_is_chosen_by_name() {
    let m = message(with("[[costs.final]]\nname = \"elbow_height_test2\"\n").unwrap_err());
    assert!(m.contains("unknown cost term `elbow_height_test2`"), "{m}");
    costs::register(ElbowHeight).unwrap();
    assert!(costs::register(ElbowHeight).is_err());
    assert!(costs::names().contains(&"elbow_height_test".to_string()));
    let sc = with("[[costs.final]]\nname = \"elbow_height_test\"\nweight = 2.0\n").unwrap();
    assert!(costs::all_nonnegative(&sc.costs_final));
    let m = message(with("[[costs.bounce]]\nname = \"elbow_height_test\"\n").unwrap_err());
    assert!(m.contains("does not apply to bounce posture"), "{m}");
    let (robot, mut s, target) = movement1();
    s.costs = sc.costs_final.clone();
    let pa = final_posture("P1a", &robot, &s, &target, &PlannerSettings::default())
        .unwrap()
        .compile()
        .unwrap();
    let x = pa.start().to_vec();
    let t = terms_at(&pa, &x);
    assert_eq!(t[1].0, "elbow_height_test");
    let mut q = s.theta0;
    q[..7].copy_from_slice(&x);
    let e = robot.arm(robot_model::Arm::Left).forward(&q).elbow();
    let want = 2.0 * ((e[2] + 600.0) * 1e-3).powi(2);
    assert!((t[1].1 - want).abs() < 1e-12, "{t:?} {want}");
    for c in pa.check_derivatives(&x, &CheckOptions::default()).unwrap() {
        assert!(c.passed, "{c:?}");
    }
}

#[test]
fn nonnegativity_is_proved_only_for_squares_norms_and_their_sums() {
    for (expr, nonneg) in [
        ("sum(t, sq(z(elbow, t) - z(shoulder, t)))", true),
        (
            "mean(t, norm2(vel(palm(t), t))) * 2 + abs(q(1)) + exp(q(2))",
            true,
        ),
        ("(q(1) - 1)^2 / (1 + q(2)^2)", true),
        ("mean(t, z(elbow, t))", false),
        ("sq(q(1)) - 1", false),
        ("q(1)^3", false),
    ] {
        let sc = with(&bounce_term(expr)).unwrap();
        assert_eq!(costs::all_nonnegative(&sc.costs_bounce), nonneg, "{expr}");
    }
}

// Expression rows (`[[rows.final]]`, `[[rows.bounce]]`).

fn bounce_row(expr: &str, bounds: &str) -> String {
    format!("[[rows.bounce]]\nname = \"r1\"\nexpr = \"{expr}\"\n{bounds}\n")
}

fn final_row(expr: &str, bounds: &str) -> String {
    format!("[[rows.final]]\nname = \"r1\"\nexpr = \"{expr}\"\n{bounds}\n")
}

#[test]
fn row_errors_name_the_file_the_row_and_the_column() {
    let cases = [
        (
            bounce_row("z(elbo, t)", "max = 0.0"),
            "`rows.bounce[0].expr`",
            "column 3",
            "unknown point `elbo`",
        ),
        (
            final_row("z(wrist, t)", "max = 0.0"),
            "`rows.final[0].expr`",
            "column 10",
            "needs the trajectory",
        ),
        // The free sample runs over 1..n_t: at t = n_t = 20 the row reads sample 21.
        (
            bounce_row("z(palm, t + 1) - 100", "min = 0.0"),
            "`rows.bounce[0].expr`",
            "column 9",
            "sample 21 is out of range",
        ),
        (
            bounce_row("sq(acc(q(1, t), t))", "max = 1.0"),
            "`rows.bounce[0].expr`",
            "column 13",
            "sample 21 is out of range",
        ),
        (
            final_row("elbow", "max = 0.0"),
            "`rows.final[0].expr`",
            "column 1",
            "a row must be a number",
        ),
        (
            final_row("z(elbow)", ""),
            "`rows.final[0]`",
            "row `r1`",
            "needs `min`, `max` or both",
        ),
        (
            final_row("z(elbow)", "min = 2.0\nmax = 1.0"),
            "`rows.final[0].min`",
            "row `r1`",
            "is above max",
        ),
        (
            final_row("z(elbow)", "max = nan"),
            "`rows.final[0].max`",
            "row `r1`",
            "must be finite",
        ),
    ];
    for (extra, field, col, what) in cases {
        let m = message(with(&extra).unwrap_err());
        assert!(m.starts_with(&format!("toy-test.toml: {field}")), "{m}");
        assert!(m.contains("row `r1`"), "{m}");
        assert!(m.contains(col), "{col} in {m}");
        assert!(m.contains(what), "{what} in {m}");
    }
    let m = message(
        with("[[rows.final]]\nname = \"joint displacement\"\nexpr = \"q(1)\"\nmax = 1.0\n")
            .unwrap_err(),
    );
    assert!(
        m.contains("rows.final[0].name") && m.contains("given twice"),
        "{m}"
    );
    // A free `t` makes one row per sample; a row without it is one row.
    let sc = with(&format!(
        "{}{}",
        bounce_row("z(wrist, t) - z(elbow, t)", "min = -1000.0"),
        "[[rows.bounce]]\nname = \"r2\"\nexpr = \"sum(t, q(1, t)) / n_t\"\nmax = 10.0\n"
    ))
    .unwrap();
    let rows: Vec<(&str, bool)> = sc
        .costs_bounce
        .iter()
        .filter(|c| c.row.is_some())
        .map(|c| (c.name.as_str(), c.expr.as_ref().unwrap().per_sample()))
        .collect();
    assert_eq!(rows, [("r1", true), ("r2", false)]);
    // Rows add nothing to the objective: the bounce search keeps its lower bound 0.
    assert!(costs::all_nonnegative(&sc.costs_bounce));
    // The README's examples.
    let sc = with(
        "[[rows.final]]\nname = \"high elbow\"\nexpr = \"z(elbow)\"\nmin = -350.0\n\n\
         [[rows.bounce]]\nname = \"palm speed\"\nexpr = \"norm(vel(palm(t), t))\"\nmax = 1500.0\n",
    )
    .unwrap();
    let last = |c: &[CostUse]| {
        let r = c.last().unwrap();
        (
            r.name.clone(),
            r.row.unwrap(),
            r.expr.as_ref().unwrap().per_sample(),
        )
    };
    let inf = f64::INFINITY;
    assert_eq!(
        last(&sc.costs_final),
        (
            "high_elbow".into(),
            costs::RowBounds {
                lower: -350.0,
                upper: inf
            },
            false
        )
    );
    assert_eq!(
        last(&sc.costs_bounce),
        (
            "palm_speed".into(),
            costs::RowBounds {
                lower: -inf,
                upper: 1500.0
            },
            true
        )
    );
}

/// The rows of family `name` of `p` at `x`.
fn family_rows(p: &nlp_core::Problem, x: &[f64], name: &str) -> Vec<f64> {
    let mut g = vec![0.0; p.m()];
    p.constraints(x, &mut g).unwrap();
    let f = p.families().iter().find(|f| f.name == name).unwrap();
    f.rows.clone().map(|r| g[r]).collect()
}

#[test]
fn expression_rows_are_families_with_exact_derivatives() {
    let (robot, mut s, target) = movement1();
    let settings = PlannerSettings {
        n_t: 6,
        ..PlannerSettings::default()
    };
    let sc = with(&final_row(
        "z(wrist) - z(elbow) + dist(palm, blue_column) / 10",
        "max = 500.0",
    ))
    .unwrap();
    s.costs = sc.costs_final.clone();
    let pa = final_posture("P1a", &robot, &s, &target, &settings)
        .unwrap()
        .compile()
        .unwrap();
    let x: Vec<f64> = pa.start().iter().map(|v| v * 0.8 + 0.1).collect();
    let g = family_rows(&pa, &x, "r1");
    let mut q = s.theta0;
    q[..7].copy_from_slice(&x);
    let arm = robot.arm(robot_model::Arm::Left).forward(&q);
    let blue = sc.objects.iter().find(|o| o.name == "blue_column").unwrap();
    let d = arm.palm();
    let c = blue.shape.centre;
    let dist =
        ((d[0] - c[0]).powi(2) + (d[1] - c[1]).powi(2) + (d[2] - c[2]).powi(2) + 1e-6).sqrt();
    let want = arm.wrist()[2] - arm.elbow()[2] + dist / 10.0;
    assert_eq!(g.len(), 1);
    assert!(
        (g[0] - want).abs() < 1e-9 * want.abs().max(1.0),
        "{g:?} {want}"
    );
    for c in pa.check_derivatives(&x, &CheckOptions::default()).unwrap() {
        assert!(c.passed, "{c:?}");
    }
    // Pb: one row per sample, the free sample inside a difference.
    let sc = with(&bounce_row(
        "norm2(vel(palm(t), t)) / 1e6 + z(elbow, t) / 100",
        "max = 1e4",
    ))
    .unwrap();
    s.costs = sc.costs_bounce.clone();
    let pb = bounce_posture(
        "P1b",
        &robot,
        &s,
        &thetaf(&s, &target),
        true,
        None,
        &settings,
    )
    .unwrap()
    .compile()
    .unwrap();
    let x: Vec<f64> = pb.start().iter().map(|v| v - 0.15).collect();
    assert_eq!(family_rows(&pb, &x, "r1").len(), 6);
    let checks = pb.check_derivatives(&x, &CheckOptions::default()).unwrap();
    assert!(checks.iter().any(|c| c.name == "r1"));
    for c in checks {
        assert!(c.passed, "{c:?}");
    }
}

/// A one-movement scenario (the left hand reaches for the toy vehicle's magenta column) with
/// N_T = 6 and one start, plus `extra`.
fn one_reach(extra: &str) -> Scenario {
    let text = TOY.replacen("n_t = 20 ", "n_t = 6\nbounce_starts = 1\n#", 1);
    let parts: Vec<&str> = text.split("[[movements]]").collect();
    let text = format!("{}\n{extra}", parts[..=1].join("[[movements]]"));
    Scenario::from_str_at(&text, "one.toml", None).unwrap()
}

#[test]
fn a_binding_row_holds_at_the_new_optimum_and_moves_it() {
    let solver = backends::solver_by_name("sqp").unwrap();
    let plan = |sc: &Scenario| {
        tasks::planner::plan(sc, solver.as_ref(), &mut tasks::planner::Quiet).unwrap()
    };
    let robot = Robot::aros();
    let elbow_z = |p: &tasks::plan::Plan| {
        let q: [f64; 11] = p.movements[0].segments[0]
            .thetaf
            .clone()
            .try_into()
            .unwrap();
        robot.arm(robot_model::Arm::Left).forward(&q).elbow()[2]
    };
    let free = plan(&one_reach(""));
    let (z0, f0) = (elbow_z(&free), free.movements[0].problems[0].objective);
    // The elbow held 20 mm higher than at P1a's optimum.
    let min = z0 + 20.0;
    let bound = plan(&one_reach(&format!(
        "[[rows.final]]\nname = \"high elbow\"\nexpr = \"z(elbow)\"\nmin = {min}\n"
    )));
    let p1a = &bound.movements[0].problems[0];
    assert_eq!(p1a.name, "P1a");
    let row = p1a
        .families
        .iter()
        .find(|f| f.name == "high_elbow")
        .unwrap();
    assert_eq!(row.rows, 1);
    assert!(row.worst_violation <= 1e-6, "{row:?}");
    let z1 = elbow_z(&bound);
    assert!(
        z1 >= min - 1e-6,
        "elbow at {z1} mm, below the row's min {min}"
    );
    // The row binds: the optimum moved onto it, and costs more.
    assert!(z1 <= min + 1e-3, "{z1} {min}");
    assert!(p1a.objective > f0 + 1e-3, "{} {f0}", p1a.objective);
    // The problem without the row has no such family.
    assert!(free.movements[0].problems[0]
        .families
        .iter()
        .all(|f| f.name != "high_elbow"));
}

#[test]
fn compare_gives_each_term_in_its_table_json_and_csv() {
    let d = std::env::temp_dir().join(format!("bimanual-terms-compare-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let text = TOY.replacen("n_t = 20 ", "n_t = 6\nbounce_starts = 1\n#", 1);
    let parts: Vec<&str> = text.split("[[movements]]").collect();
    let text = format!(
        "{}\n[[costs.final]]\nname = \"weighted_joint_displacement\"\nweight = 0.5\n",
        parts[..=1].join("[[movements]]")
    );
    let (sc, json, csv) = (d.join("one.toml"), d.join("c.json"), d.join("c.csv"));
    std::fs::write(&sc, text).unwrap();
    let p = |p: &std::path::Path| p.to_str().unwrap().to_string();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_bimanual"))
        .args(["compare", &p(&sc), "--solvers", "sqp", "--problems", "P1a"])
        .args(["--json", &p(&json), "--csv", &p(&csv)])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rep: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let row = &rep["rows"][0];
    assert_eq!(
        (row["problem"].as_str(), row["solver"].as_str()),
        (Some("P1a"), Some("sqp"))
    );
    let terms: Vec<(String, f64)> = row["terms"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| {
            (
                t["name"].as_str().unwrap().to_string(),
                t["value"].as_f64().unwrap(),
            )
        })
        .collect();
    let names: Vec<&str> = terms.iter().map(|t| t.0.as_str()).collect();
    assert_eq!(names, ["joint_displacement", "weighted_joint_displacement"]);
    let f = row["objective"].as_f64().unwrap();
    let sum: f64 = terms.iter().map(|t| t.1).sum();
    assert!(terms.iter().all(|t| t.1 > 0.0), "{terms:?}");
    assert!((sum - f).abs() <= 1e-12 * f, "{terms:?} {f}");
    // The table: one line of terms per solver under the problem's summary.
    let line = format!(
        "    terms sqp: joint_displacement {:.8}, weighted_joint_displacement {:.8}",
        terms[0].1, terms[1].1
    );
    assert!(stdout.contains(&line), "{line}\n in\n{stdout}");
    // The CSV: the terms column, `name=value` joined by `;`.
    let csv = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    assert!(header.contains(&"terms"), "{csv}");
    let want = format!(
        "\"joint_displacement={:e};weighted_joint_displacement={:e}\"",
        terms[0].1, terms[1].1
    );
    assert!(
        csv.lines().nth(1).unwrap().contains(&want),
        "{want} in {csv}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}
