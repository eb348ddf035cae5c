//! The plan checker and the plan file functions on synthetic plans.
#![allow(clippy::unwrap_used)]

mod common;

use common::{entries, plan, GOOD};
use robot_model::{Arm, Robot};
use tasks::files::{write_atomic, write_json_atomic};
use tasks::plan::file::{read_plan, PlanFileError};
use tasks::plan::ObjectOut;
use tasks::verify::{check_stated, ViolationKind};

fn scratch(name: &str) -> std::path::PathBuf {
    common::scratch("check", name)
}

#[test]
fn a_known_good_movement_passes() {
    let robot = Robot::aros();
    let report = check_stated(&plan(GOOD, None), &robot).unwrap();
    println!("{report}");
    assert!(report.passed(), "{report}");
    let m = &report.movements[0];
    assert_eq!(m.samples, 201);
    assert!(m.position_error.unwrap() < 1e-9);
    assert!(m.orientation_error_deg.unwrap() < 1e-6);
    assert!(m.min_clearance.as_ref().unwrap().clearance > 0.0);
    assert!(report.to_string().contains("PASSED"));
}

#[test]
fn a_joint_beyond_its_limit_is_rejected() {
    let robot = Robot::aros();
    let mut p = plan(GOOD, None);
    // Left theta_4 has the upper limit 10 degrees; home is -95.
    p.movements[0].segments[0].thetaf[3] = 0.3;
    let report = check_stated(&p, &robot).unwrap();
    assert!(!report.passed());
    let v = report
        .violations
        .iter()
        .find(|v| v.kind == ViolationKind::JointLimit)
        .unwrap();
    assert!(v.what.contains("theta_4"), "{}", v.what);
    assert!((v.amount - (0.3 - 10f64.to_radians())).abs() < 1e-6);
    assert!((v.time - 1.0).abs() < 1e-12);
}

#[test]
fn an_obstacle_across_the_hand_path_is_rejected() {
    let robot = Robot::aros();
    let mut p = plan(GOOD, None);
    let left = robot.arm(Arm::Left);
    let seg = &p.movements[0].segments[0];
    let mid: Vec<f64> = (0..11)
        .map(|j| seg.theta0[j] + 0.5 * (seg.thetaf[j] - seg.theta0[j]))
        .collect();
    let h = left.forward(&<[f64; 11]>::try_from(mid).unwrap()).palm();
    let box_ = ObjectOut {
        name: "box_in_the_way".into(),
        shape: "box".into(),
        centre: h,
        half_extents: [30.0, 30.0, 30.0],
        euler: [0.0; 3],
    };
    p.movements[0].scene.push(box_.clone());
    // The plan's own scene has it too (check compares the two).
    p.scene.push(box_.clone());
    let report = check_stated(&p, &robot).unwrap();
    println!("{report}");
    assert!(!report.passed());
    assert!(report
        .violations
        .iter()
        .all(|v| v.kind == ViolationKind::Collision && v.what.contains("box_in_the_way")));
    let m = report.movements[0].min_clearance.as_ref().unwrap();
    assert_eq!(m.obstacle, "box_in_the_way");
    assert!(m.clearance < -5.0);
    // Exempt as the grasped object, it still collides before tau = 0.8.
    p.movements[0].exempt = vec![("box_in_the_way".into(), "grasped".into())];
    assert!(!check_stated(&p, &robot).unwrap().passed());
    // As the carried object itself, it is not an obstacle at all.
    p.movements[0].exempt = vec![("box_in_the_way".into(), "carried".into())];
    assert!(check_stated(&p, &robot).unwrap().passed());
}

#[test]
fn a_target_not_reached_is_rejected() {
    let robot = Robot::aros();
    let mut p = plan(GOOD, None);
    p.movements[0].segments[0].target.as_mut().unwrap().x_tar[2] += 1.5;
    let report = check_stated(&p, &robot).unwrap();
    assert_eq!(report.violations.len(), 1, "{report}");
    assert_eq!(report.violations[0].kind, ViolationKind::TargetPosition);
    assert!((report.violations[0].amount - 1.5).abs() < 1e-9);

    let mut p = plan(GOOD, None);
    let t = p.movements[0].segments[0].target.as_mut().unwrap();
    // 3 degrees off about an axis orthogonal to z_tar.
    let z = t.z_tar;
    let a = if z[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let d: f64 = (0..3).map(|i| a[i] * z[i]).sum();
    let u: Vec<f64> = (0..3).map(|i| a[i] - d * z[i]).collect();
    let nu = u.iter().map(|x| x * x).sum::<f64>().sqrt();
    let th = 3f64.to_radians();
    t.z_tar = std::array::from_fn(|i| th.cos() * z[i] + th.sin() * u[i] / nu);
    let report = check_stated(&p, &robot).unwrap();
    assert_eq!(report.violations.len(), 1, "{report}");
    assert_eq!(report.violations[0].kind, ViolationKind::TargetOrientation);
    assert!((report.violations[0].amount - 3.0).abs() < 1e-6);
}

#[test]
fn a_malformed_plan_is_an_error_naming_the_field() {
    let robot = Robot::aros();
    let mut p = plan(GOOD, None);
    p.movements[0].segments[0].thetaf.truncate(9);
    let e = check_stated(&p, &robot).unwrap_err();
    assert_eq!(
        e.to_string(),
        "movements[0].segments[0].thetaf has 9 values, expected 11"
    );
    let mut p = plan(GOOD, None);
    p.movements[0].segments[0].theta0[4] = f64::NAN;
    let e = check_stated(&p, &robot).unwrap_err();
    assert_eq!(e.field, "movements[0].segments[0].theta0[4]");
    let mut p = plan(GOOD, None);
    p.movements[0].idle_posture.clear();
    assert_eq!(
        check_stated(&p, &robot).unwrap_err().field,
        "movements[0].idle_posture"
    );
    let mut p = plan(GOOD, None);
    p.movements[0].arm = "middle".into();
    assert_eq!(
        check_stated(&p, &robot).unwrap_err().field,
        "movements[0].arm"
    );
    let mut p = plan(GOOD, None);
    p.movements[0].segments[0].tb = 1.0;
    assert_eq!(
        check_stated(&p, &robot).unwrap_err().field,
        "movements[0].segments[0].tb"
    );
    let mut p = plan(GOOD, None);
    p.settings.n_t = 0;
    assert!(check_stated(&p, &robot).is_err());
}

struct Unserialisable;

impl serde::Serialize for Unserialisable {
    fn serialize<S: serde::Serializer>(&self, _: S) -> Result<S::Ok, S::Error> {
        Err(serde::ser::Error::custom("cannot serialise this"))
    }
}

#[test]
fn atomic_writes_keep_the_old_file_on_failure_and_leave_no_temp_file() {
    let d = scratch("atomic");
    let f = d.join("plan.json");
    write_atomic(&f, b"old").unwrap();
    write_atomic(&f, b"new content").unwrap();
    assert_eq!(std::fs::read(&f).unwrap(), b"new content");
    // A serialisation error: nothing written.
    let e = write_json_atomic(&f, &Unserialisable).unwrap_err();
    assert_eq!(e.kind(), std::io::ErrorKind::InvalidData);
    assert_eq!(std::fs::read(&f).unwrap(), b"new content");
    // The rename fails (the target is a non-empty directory): it is intact, no temp file left.
    let sub = d.join("sub");
    std::fs::create_dir(&sub).unwrap();
    std::fs::write(sub.join("keep"), b"x").unwrap();
    assert!(write_atomic(&sub, b"data").is_err());
    assert_eq!(std::fs::read(sub.join("keep")).unwrap(), b"x");
    // A directory that does not exist.
    assert!(write_atomic(d.join("missing/plan.json"), b"data").is_err());
    assert_eq!(entries(&d), vec!["plan.json", "sub"]);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn plan_files_round_trip_and_errors_name_the_file() {
    let d = scratch("read");
    let f = d.join("plan.json");
    let p = plan(GOOD, Some([0.1, 0.0, 0.0, 0.0]));
    write_json_atomic(&f, &p).unwrap();
    assert_eq!(read_plan(&f).unwrap(), p);
    // A wrong schema.
    let mut other = p.clone();
    other.schema = "bimanual-plan/0".into();
    write_json_atomic(&f, &other).unwrap();
    let e = read_plan(&f).unwrap_err();
    assert!(matches!(e, PlanFileError::Schema { .. }));
    assert!(e.to_string().contains("bimanual-plan/0"));
    // Broken JSON: the line and column.
    std::fs::write(&f, "{\n  \"schema\": \"bimanual-plan/1\",\n  oops\n}").unwrap();
    match read_plan(&f).unwrap_err() {
        PlanFileError::Json { path, line, .. } => {
            assert_eq!(path, f);
            assert_eq!(line, 3);
        }
        e => panic!("{e}"),
    }
    let e = read_plan(d.join("none.json")).unwrap_err();
    assert!(e.to_string().contains("none.json"));
    std::fs::remove_dir_all(&d).unwrap();
}

/// Issue 11: a held column whose cylinder touches an obstacle between two of the spheres of
/// the former inner model (5 spheres of radius 45 on its axis, 62.5 mm apart, 12.6 mm short of
/// the surface midway): the former rows and the former check accept it, the covering rows and
/// the check of the cylinder itself reject it.
mod held_column_between_the_old_spheres {
    use nlp_core::Block;
    use robot_model::{Arm, CarriedObject, Robot, Solid};
    use std::sync::Arc;
    use tasks::motion::kin::{ArmKin, Layout};
    use tasks::plan::{CarriedOut, HeldCylinderOut, ObjectOut};
    use tasks::planner::families::{CollisionRows, ObstacleRows, TableRows, TorsoRows};
    use tasks::verify::{check_stated, ViolationKind};

    /// The former model of the column: 5 spheres of radius 45, the outer ones flush with the
    /// ends (half-span 125).
    fn old_column(centre: [f64; 3]) -> CarriedObject {
        CarriedObject {
            centre,
            axis: [1.0, 0.0, 0.0],
            radius: 45.0,
            count: 5,
            shape: robot_model::HeldShape::Cylinder {
                radius: 45.0,
                half_height: 170.0,
                half_span: 125.0,
            },
        }
    }

    const LOCAL: [f64; 3] = [-90.0, 0.0, 100.0];

    /// A ball of radius 6 whose nearest point is 1 mm inside the column's side, midway between
    /// the old spheres at 0 and 62.5 mm along the axis (x7), beside it along y7.
    fn ball(robot: &Robot) -> Solid {
        let f7 = robot.arm(Arm::Right).forward(&robot.right.home()).frames[7];
        let c = f7.apply_f64([LOCAL[0] + 31.25, 50.0, LOCAL[2]]);
        Solid::ellipsoid(c, [6.0; 3])
    }

    fn rows(robot: &Robot, carried: CarriedObject) -> Vec<f64> {
        let home = robot.right.home();
        let kin = Arc::new(ArmKin {
            model: robot.right.clone(),
            carried: Some(carried),
            layout: Layout::Final {
                hand: [home[7], home[8], home[9], home[10]],
            },
        });
        let ns = kin.radii().len();
        let block = CollisionRows {
            torso: TorsoRows {
                kin: kin.clone(),
                torso: robot.torso.clone(),
                margin: 0.0,
                between: vec![],
                relaxed: false,
            },
            table: TableRows {
                kin: kin.clone(),
                height: robot.table_height,
                held_floor: robot.table_height,
                margin: 0.0,
                between: vec![],
            },
            obstacles: Some(ObstacleRows {
                kin,
                obstacles: vec![ball(robot).prepared()],
                exempt: vec![vec![false; ns]],
                clearance: 5.0,
                between: vec![],
                pairs: None,
                relaxed: false,
            }),
            other: None,
        };
        let mut out = vec![0.0; 3 * ns];
        block.eval(&[], &home[..7], &mut out);
        // The obstacle rows of the object (after the torso's and the table's rows, and the
        // arm's 15).
        out[2 * ns + robot_model::N_SPHERES..].to_vec()
    }

    #[test]
    fn the_rows_of_the_covering_reject_it() {
        let robot = Robot::aros();
        let old = rows(&robot, old_column(LOCAL));
        assert_eq!(old.len(), 5);
        assert!(old.iter().all(|&r| r < 0.0), "the old rows hold: {old:?}");
        let cover = CarriedObject::covering(90.0, 340.0, 5, LOCAL, [1.0, 0.0, 0.0]).unwrap();
        let new = rows(&robot, cover);
        assert!(
            new.iter().any(|&r| r > 0.0),
            "a covering row fails: {new:?}"
        );
    }

    #[test]
    fn the_check_of_the_cylinder_rejects_it() {
        let robot = Robot::aros();
        let mut p = super::plan(super::GOOD, None);
        let old = old_column(LOCAL);
        let b = ball(&robot);
        let obj = ObjectOut {
            name: "ball".into(),
            shape: "ellipsoid".into(),
            centre: b.centre,
            half_extents: [6.0; 3],
            euler: [0.0; 3],
        };
        p.scene.push(obj.clone());
        p.movements[0].scene.push(obj);
        p.movements[0].idle_carried = Some(CarriedOut {
            object: "column".into(),
            arm: "right".into(),
            local_centres: old.local_centres(),
            radius: old.radius,
            cylinder: Some(HeldCylinderOut {
                centre: LOCAL,
                axis: old.axis,
                radius: 45.0,
                half_height: 170.0,
            }),
            held_box: None,
        });
        // The former check measured these spheres: all clear of the ball by more than 7 mm.
        let f7 = robot.arm(Arm::Right).forward(&robot.right.home()).frames[7];
        for c in old.sphere_centres(&f7) {
            assert!(b.exact_clearance(c, 45.0) > 7.0);
        }
        let report = check_stated(&p, &robot).unwrap();
        println!("{report}");
        let v = report
            .violations
            .iter()
            .find(|v| v.kind == ViolationKind::Collision && v.what.contains("`ball`"))
            .expect("the held cylinder into the ball");
        assert!(v.what.contains("held object `column`"), "{}", v.what);
        // The depth reported is a lower bound of the true 1 mm, and not far below it.
        assert!(v.amount <= 1.0 + 1e-9 && v.amount > 0.5, "{}", v.amount);
        // No sphere collides with the ball: only the cylinder does.
        assert!(!report
            .violations
            .iter()
            .any(|v| v.what.contains("`ball`") && v.what.starts_with("sphere")));
    }
}
