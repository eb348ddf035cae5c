//! The toy-vehicle scene of aros-facts.md (HUMP's 2016 V-REP layout converted to W, objects
//! standing on the table top, nut2 on the base plate) and the paper's movement 1 in the
//! layout known to be feasible.
//!
//! Objects are the cylinders and boxes they are (issue 11): the planner's rows measure the exact
//! distance to them ([`robot_model::Solid`]).

use crate::planner::problems::PoseTarget;
use crate::terms::setting::{ArmSetting, Obstacle, OtherArm};
use crate::PlanError;
use robot_model::{Arm, Robot, Solid};

/// Column half-extents (mm): diameter 90, height 340 (aros-facts.md, scene table).
pub const COLUMN: [f64; 3] = [45.0, 45.0, 170.0];

/// The scene's objects: name and solid. Centres and sizes from aros-facts.md; heights put each
/// object on the table top at `table_height`, nut2 on the base plate.
pub fn objects(table_height: f64) -> Vec<(&'static str, Solid)> {
    let t = table_height;
    let cylinder = |x: f64, y: f64, r: f64, h: f64| Solid::cylinder([x, y, t + h], r, h);
    let cuboid = |x: f64, y: f64, s: [f64; 3]| Solid::cuboid([x, y, t + s[2]], s);
    vec![
        ("blue_column", cylinder(430.0, -620.0, 45.0, 170.0)),
        ("green_column", cylinder(880.0, 405.0, 45.0, 170.0)),
        ("red_column", cylinder(855.0, -595.0, 45.0, 170.0)),
        ("magenta_column", cylinder(725.0, 750.0, 45.0, 170.0)),
        // nuts 100 x 87 x 40, wheels diameter 140 lying flat (40 thick), the base a 500 x 500
        // x 30 plate.
        ("nut1", cuboid(650.0, -505.0, [50.0, 43.5, 20.0])),
        // nut2 on the base plate, as in scenarios/toy-vehicle.toml (issue 24): on the table
        // it would stand 30 mm into the plate.
        (
            "nut2",
            Solid::cuboid([775.0, 220.0, t + 30.0 + 20.0], [50.0, 43.5, 20.0]),
        ),
        ("wheel1", cylinder(505.0, 545.0, 70.0, 20.0)),
        ("wheel2", cylinder(905.0, -55.0, 70.0, 20.0)),
        ("base", cuboid(550.0, 25.0, [250.0, 250.0, 15.0])),
    ]
}

/// Movement 1: the left hand reaches for and grasps the magenta column from the side (x7 down
/// its axis, the hand 60 mm below its centre: aros-facts.md, "a layout known to be feasible"),
/// the right arm at home. Returns the arm's setting, the target pose and the column.
pub fn movement1(robot: &Robot) -> Result<(ArmSetting, PoseTarget, Solid), PlanError> {
    let left = robot.arm(Arm::Left).clone();
    let right = robot.arm(Arm::Right);
    let mut column = None;
    let mut obstacles = Vec::new();
    for (name, e) in objects(robot.table_height) {
        if name == "magenta_column" {
            column = Some(e);
        } else {
            obstacles.push(Obstacle {
                name: name.to_string(),
                shape: e,
                exempt_carried: false,
                carried_rests: false,
            });
        }
    }
    let column = column.ok_or_else(|| PlanError::Setting {
        field: "magenta_column".into(),
        value: "missing".into(),
        expected: "an object of the toy-vehicle scene".into(),
    })?;
    let theta9 = robot.hand.grip_theta_from_diameter(2.0 * COLUMN[0])?;
    let target = PoseTarget {
        x_tar: [column.centre[0], column.centre[1], column.centre[2] - 60.0],
        z_tar: [0.0, 0.0, -1.0],
        d_ho: robot.hand.d_ho(theta9),
        hand: [0.0, theta9, theta9, theta9],
        approach: None,
    };
    let setting = ArmSetting {
        theta0: left.home(),
        arm: left,
        carried: None,
        obstacles,
        other: OtherArm {
            spheres: right.sphere_centres(&right.home()).to_vec(),
            radii: right.sphere_radii().to_vec(),
        },
        costs: vec!["joint_displacement".into()],
        relaxed: false,
    };
    Ok((setting, target, column))
}
