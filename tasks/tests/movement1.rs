//! Movement 1 of the paper (the left hand reaches for the magenta column) as Pa and Pb, solved
//! with Ipopt, against the independent implementation quoted in aros-facts.md.
#![allow(clippy::unwrap_used)]

use backends::{solver_by_name, NoObserver, Start, Status};
use robot_model::{Arm, Ellipsoid, Robot};
use tasks::families::PoseMode;
use tasks::problems::{
    bounce_posture, final_posture, ArmSetting, Obstacle, OtherArm, PlannerSettings, PoseTarget,
};

/// The toy-vehicle scene of aros-facts.md, objects standing on the table (z = -600), as
/// ellipsoids inscribed in their boxes and cylinders; the magenta column is the target.
fn scene(robot: &Robot) -> (Vec<Obstacle>, Ellipsoid) {
    let t = robot.table_height;
    let col = [45.0, 45.0, 170.0];
    let objs = [
        ("blue_column", [430.0, -620.0, t + 170.0], col),
        ("green_column", [880.0, 405.0, t + 170.0], col),
        ("red_column", [855.0, -595.0, t + 170.0], col),
        ("nut1", [650.0, -505.0, t + 20.0], [50.0, 43.5, 20.0]),
        ("nut2", [775.0, 220.0, t + 20.0], [50.0, 43.5, 20.0]),
        ("wheel1", [505.0, 545.0, t + 20.0], [70.0, 70.0, 20.0]),
        ("wheel2", [905.0, -55.0, t + 20.0], [70.0, 70.0, 20.0]),
        ("base", [550.0, 25.0, t + 15.0], [250.0, 250.0, 15.0]),
    ];
    let obstacles = objs
        .iter()
        .map(|(n, c, s)| Obstacle {
            name: n.to_string(),
            shape: Ellipsoid::upright(*c, *s),
            exempt_carried: false,
        })
        .collect();
    (
        obstacles,
        Ellipsoid::upright([725.0, 750.0, t + 170.0], col),
    )
}

fn setting(robot: &Robot) -> (ArmSetting, PoseTarget, Ellipsoid) {
    let left = robot.arm(Arm::Left).clone();
    let right = robot.arm(Arm::Right);
    let (obstacles, magenta) = scene(robot);
    let other = OtherArm {
        spheres: right.sphere_centres(&right.home()).to_vec(),
        radii: right.sphere_radii().to_vec(),
    };
    let theta9 = robot.hand.grip_theta_from_diameter(90.0).unwrap();
    let target = PoseTarget {
        // Side grasp, x7 down the column's axis, the hand 60 mm below its centre
        // (aros-facts.md, "a layout known to be feasible").
        x_tar: [
            magenta.centre[0],
            magenta.centre[1],
            magenta.centre[2] - 60.0,
        ],
        z_tar: [0.0, 0.0, -1.0],
        d_ho: robot.hand.d_ho(theta9),
        hand: [0.0, theta9, theta9, theta9],
    };
    let s = ArmSetting {
        theta0: left.home(),
        arm: left,
        carried: None,
        obstacles,
        other,
        costs: vec!["joint_displacement".into()],
    };
    (s, target, magenta)
}

#[test]
fn p1a_with_equalities_matches_the_independent_implementation() {
    let robot = Robot::aros();
    let (s, target, _) = setting(&robot);
    let settings = PlannerSettings::default();
    assert_eq!(settings.pose_mode, PoseMode::Equality);
    let p = final_posture("P1a", &robot, &s, &target, &settings)
        .unwrap()
        .compile()
        .unwrap();
    // 7 joints; pose 6 rows, torso 15, table 15, 8 obstacles x 15, other arm 15 x 15.
    assert_eq!((p.n(), p.m()), (7, 6 + 15 + 15 + 120 + 225));
    let r = solver_by_name("ipopt")
        .unwrap()
        .solve(&p, &Start::of(&p), &mut NoObserver)
        .unwrap();
    assert_eq!(r.status, Status::Optimal, "{}", r.native_status);
    assert!(r.max_violation() < 1e-6);
    // aros-facts.md: "true equalities converge to ... P1a 1.6646 (rad^2) in that layout"
    // (CasADi 3.8 + Ipopt 3.14, same scene). Four digits published.
    assert!((r.objective() - 1.6646).abs() < 5e-5, "{}", r.objective());
    assert!(r.kkt_residual().unwrap() < 1e-6);
}

#[test]
fn p1b_is_feasible_with_the_target_clearance_active() {
    let robot = Robot::aros();
    let (s, target, magenta) = setting(&robot);
    let settings = PlannerSettings {
        n_t: 10,
        ..PlannerSettings::default()
    };
    let ipopt = solver_by_name("ipopt").unwrap();
    let pa = final_posture("P1a", &robot, &s, &target, &settings)
        .unwrap()
        .compile()
        .unwrap();
    let ra = ipopt.solve(&pa, &Start::of(&pa), &mut NoObserver).unwrap();
    let mut thetaf = s.theta0;
    thetaf[..7].copy_from_slice(&ra.x);
    thetaf[7..].copy_from_slice(&target.hand);
    let pb = bounce_posture("P1b", &robot, &s, &thetaf, true, Some(&magenta), &settings)
        .unwrap()
        .compile()
        .unwrap();
    assert_eq!(pb.n(), 9);
    let rb = ipopt.solve(&pb, &Start::of(&pb), &mut NoObserver).unwrap();
    assert_eq!(rb.status, Status::Optimal, "{}", rb.native_status);
    assert!(rb.max_violation() < 1e-6);
    let rep = rb.report.as_ref().unwrap();
    // The target clearance rows are active: without a bounce the fingers would hit the column.
    let tc = rep
        .families
        .iter()
        .find(|f| f.name == "target_clearance")
        .unwrap();
    assert!(tc.min_slack < 1e-3, "{rep}");
    assert!(rb.objective() > 1e-3 && rb.objective() < ra.objective());
}
