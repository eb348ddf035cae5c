//! Scenario files: the shipped one, and each kind of bad input with the message it must give.
#![allow(clippy::unwrap_used)]

use tasks::planner::{plan, Quiet};
use tasks::scenario::{MovementKind, Scenario, ScenarioError};
use tasks::PlanError;

const TOY: &str = include_str!("../../scenarios/toy-vehicle.toml");

fn parse(text: &str) -> Result<Scenario, ScenarioError> {
    Scenario::from_str_at(text, "test.toml", None)
}

/// A one-movement scenario: the left hand reaches for `column` standing at `(x, y)`.
fn one_reach(x: f64, y: f64, extra: &str) -> String {
    format!(
        r#"
name = "one"
{extra}
[[objects]]
name = "column"
shape = "cylinder"
centre = [{x}, {y}]
diameter = 90.0
height = 340.0

[[movements]]
name = "reach"
arm = "left"
kind = "reach_to_grasp"
object = "column"
grip = {{ offset = -60.0, x7 = "down" }}
"#
    )
}

#[test]
fn the_toy_vehicle_scenario_parses() {
    let sc = parse(TOY).unwrap();
    assert_eq!(sc.name, "toy-vehicle");
    assert_eq!(sc.objects.len(), 9);
    assert_eq!(sc.movements.len(), 5);
    assert!(matches!(
        sc.movements[4].kind,
        MovementKind::TransportPlace { .. }
    ));
    // Objects given by [x, y] stand on the table: a column's centre is 170 mm above it.
    let blue = &sc.objects[0];
    assert_eq!(blue.shape.centre, [430.0, -620.0, -430.0]);
    assert_eq!(blue.shape.kind.half_extents(), [45.0, 45.0, 170.0]);
    assert_eq!(blue.cylinder(), Some((90.0, 340.0)));
    assert_eq!(sc.settings.n_t, 20);
}

#[test]
fn malformed_toml_gives_line_and_column() {
    let text = "name = \"x\"\n[settings]\nn_t = \"twenty\"\n";
    match parse(text).unwrap_err() {
        ScenarioError::Parse { line, column, .. } => assert_eq!((line, column), (3, 7)),
        e => panic!("{e}"),
    }
    let text = "name = \"x\"\n[settings]\nnt = 3\n";
    let e = parse(text).unwrap_err();
    assert!(matches!(e, ScenarioError::Parse { line: 3, .. }), "{e}");
    assert!(e.to_string().contains("nt"), "{e}");
    let e = parse("name = \"x\"\nobjects = [\n").unwrap_err();
    assert!(matches!(e, ScenarioError::Parse { .. }), "{e}");
}

fn invalid_field(e: ScenarioError) -> String {
    match e {
        ScenarioError::Invalid { field, .. } => field,
        e => panic!("not an Invalid error: {e}"),
    }
}

#[test]
fn unknown_names_are_named() {
    let text = one_reach(700.0, 700.0, "").replace("object = \"column\"", "object = \"colum\"");
    let e = parse(&text).unwrap_err();
    assert!(e.to_string().contains("unknown object `colum`"), "{e}");
    assert_eq!(invalid_field(e), "movements[0].object");
    let text = one_reach(700.0, 700.0, "").replace("arm = \"left\"", "arm = \"middle\"");
    assert_eq!(invalid_field(parse(&text).unwrap_err()), "movements[0].arm");
    let text = one_reach(700.0, 700.0, "").replace("reach_to_grasp", "juggle");
    assert_eq!(
        invalid_field(parse(&text).unwrap_err()),
        "movements[0].kind"
    );
    let text = one_reach(700.0, 700.0, "[solver]\nname = \"cplex\"\n");
    assert_eq!(invalid_field(parse(&text).unwrap_err()), "solver.name");
    let text = one_reach(700.0, 700.0, "[settings]\ncosts_final = [\"elegance\"]\n");
    let e = parse(&text).unwrap_err();
    assert!(e.to_string().contains("elegance"), "{e}");
    let text = one_reach(700.0, 700.0, "[settings]\ntb = 1.5\n");
    let e = parse(&text).unwrap_err();
    assert!(e.to_string().contains("tb"), "{e}");
    let text = one_reach(700.0, 700.0, "").replace("diameter = 90.0", "diameter = -90.0");
    assert_eq!(
        invalid_field(parse(&text).unwrap_err()),
        "objects[0].diameter"
    );
}

#[test]
fn start_postures_outside_the_limits_or_in_collision_are_refused() {
    // Joint 1 of the left arm is limited to [-90, 150] degrees.
    let outside = "[start]\nleft_deg = [170, -78, -106, -95, 43, -64, 132, 0, 70, 70, 70]\n";
    let e = parse(&one_reach(700.0, 700.0, outside)).unwrap_err();
    assert!(e.to_string().contains("joint 1 is 170 deg"), "{e}");
    assert_eq!(invalid_field(e), "start.left_deg");
    let short = "[start]\nright_deg = [0, 0, 0]\n";
    assert!(parse(&one_reach(700.0, 700.0, short))
        .unwrap_err()
        .to_string()
        .contains("3 values"));
    // The home posture with a column standing where the left hand rests.
    let robot = robot_model::Robot::aros();
    let left = robot.arm(robot_model::Arm::Left);
    let palm = left.forward(&left.home()).frames[7].p;
    let home: Vec<String> = left
        .home()
        .iter()
        .map(|v| format!("{}", v.to_degrees()))
        .collect();
    let start = format!("[start]\nleft_deg = [{}]\n", home.join(", "));
    let text = one_reach(palm[0], palm[1], &start);
    let e = parse(&text).unwrap_err();
    assert!(e.to_string().contains("inside object `column`"), "{e}");
}

#[test]
fn a_target_out_of_reach_is_refused_when_the_scenario_is_read() {
    // 1.5 m in front of the robot: beyond the arm's 1044 mm reach from the shoulder. Issue
    // 24: refused before any solve, with both distances (`tasks/tests/scenes.rs` checks the
    // numbers), where P1a used to end unsolved on a pose row.
    let e = parse(&one_reach(1500.0, 440.0, "")).unwrap_err();
    assert_eq!(invalid_field(e), "movements[0].object");
    let m = parse(&one_reach(1500.0, 440.0, ""))
        .unwrap_err()
        .to_string();
    assert!(
        m.contains("the left arm cannot reach object `column` where it is")
            && m.contains("beyond the arm's reach of 1044.0 mm from shoulder to palm"),
        "{m}"
    );
}

#[test]
fn a_solver_failure_is_an_error() {
    let sc = parse(&one_reach(
        725.0,
        750.0,
        "[solver]\nname = \"ipopt\"\n[solver.options]\nmax_iter = 2\n",
    ))
    .unwrap();
    let s = tasks::scenario::solver::build_solver(&sc.solver, None).unwrap();
    let e = plan(&sc, s.as_ref(), &mut Quiet).unwrap_err();
    assert!(
        matches!(&e, PlanError::Unsolved { status, .. } if status.contains("iteration")),
        "{e}"
    );
}

/// A solver's success that the model cannot verify (SLSQP stopped on the bounce problem by a
/// loose `xtol_rel`, `NLOPT_XTOL_REACHED` at a feasible point whose KKT residual with the
/// model's estimated multipliers is far above tolerance) is refused like an infeasible one:
/// the plan stops at that problem, naming the status (issue 17). With `xtol_rel` 1e-8 the same
/// plan is solved.
#[test]
fn a_not_verified_result_is_refused_like_an_infeasible_one() {
    let sc = parse(&one_reach(
        725.0,
        750.0,
        "[solver]\nname = \"slsqp\"\n[solver.slsqp]\nftol_rel = 1e-6\nxtol_rel = 1e-3\n",
    ))
    .unwrap();
    let s = tasks::scenario::solver::build_solver(&sc.solver, None).unwrap();
    match plan(&sc, s.as_ref(), &mut Quiet).unwrap_err() {
        PlanError::Unsolved {
            problem, status, ..
        } => {
            assert_eq!(problem, "P1b");
            assert!(status.contains("not a verified optimum"), "{status}");
            assert!(status.contains("XTOL_REACHED"), "{status}");
        }
        e => panic!("{e}"),
    }
    let tight = "[solver]\nname = \"slsqp\"\n[solver.slsqp]\nftol_rel = 1e-6\nxtol_rel = 1e-8\n";
    let sc = parse(&one_reach(725.0, 750.0, tight)).unwrap();
    let s = tasks::scenario::solver::build_solver(&sc.solver, None).unwrap();
    plan(&sc, s.as_ref(), &mut Quiet).unwrap();
}

#[test]
fn the_speed_settings_are_read_and_off_by_default() {
    let sc = parse(&one_reach(600.0, 300.0, "")).unwrap();
    assert!(!sc.settings.working_set && !sc.settings.screening);
    let on = "[settings]\nworking_set = true\nscreening = true\n";
    let sc = parse(&one_reach(600.0, 300.0, on)).unwrap();
    assert!(sc.settings.working_set && sc.settings.screening);
    let bad = "[settings]\nworking_set = \"yes\"\n";
    let e = parse(&one_reach(600.0, 300.0, bad))
        .unwrap_err()
        .to_string();
    // The message points at the value: line 4 of the text is `working_set = "yes"`.
    assert!(e.contains("test.toml:4:15") && e.contains("boolean"), "{e}");
}
