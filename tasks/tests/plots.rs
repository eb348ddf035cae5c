//! The plots of a synthetic plan: the files exist, are SVG and carry their labels.
#![allow(clippy::unwrap_used)]

mod common;

use robot_model::{Arm, Robot};
use tasks::plan::{CarriedOut, MovementOut, ObjectOut, Plan, SegmentOut};
use tasks::report::plots::write_plots;

/// The left arm from home with a bounce, carrying a column, the blue column and a plate in
/// the scene, the right arm at home.
fn plan() -> Plan {
    let robot = Robot::aros();
    let theta0 = robot.arm(Arm::Left).home().to_vec();
    let off = |d: [f64; 4]| -> Vec<f64> {
        let mut v = theta0.clone();
        for j in 0..4 {
            v[j] += d[j];
        }
        v
    };
    let t = robot.table_height;
    let obj = |name: &str, centre: [f64; 3], half_extents: [f64; 3], euler: [f64; 3]| ObjectOut {
        name: name.into(),
        shape: "box".into(),
        centre,
        half_extents,
        euler,
    };
    // The synthetic plan's robot and settings, with this movement.
    Plan {
        movements: vec![MovementOut {
            index: 3,
            name: "transport".into(),
            kind: "transport_place".into(),
            arm: "left".into(),
            object: Some("magenta_column".into()),
            exempt: vec![("base".into(), "support".into())],
            scene: vec![
                obj(
                    "blue_column",
                    [430.0, -620.0, t + 170.0],
                    [45.0, 45.0, 170.0],
                    [0.0; 3],
                ),
                obj(
                    "base",
                    [550.0, 25.0, t + 15.0],
                    [250.0, 250.0, 15.0],
                    [0.0; 3],
                ),
                obj(
                    "tilted",
                    [650.0, 400.0, t + 60.0],
                    [80.0, 30.0, 60.0],
                    [0.5, 0.4, 0.3],
                ),
            ],
            carried: Some(CarriedOut {
                object: "magenta_column".into(),
                arm: "left".into(),
                local_centres: (0..5)
                    .map(|i| [-125.0 + 62.5 * i as f64, 0.0, 120.0])
                    .collect(),
                radius: 45.0,
                cylinder: Some(tasks::plan::HeldCylinderOut {
                    centre: [0.0, 0.0, 120.0],
                    axis: [1.0, 0.0, 0.0],
                    radius: 45.0,
                    half_height: 170.0,
                }),
                held_box: None,
            }),
            idle_carried: None,
            idle_posture: robot.arm(Arm::Right).home().to_vec(),
            segments: vec![SegmentOut {
                t_start: 0.0,
                td: 1.0,
                tb: 0.5,
                thetaf: off([-0.3, 0.0, 0.0, -0.3]),
                thetab: Some(off([-0.2, 0.3, 0.0, -0.1])),
                theta0: theta0.clone(),
                target: None,
            }],
            problems: vec![],
            times: vec![],
            right: vec![],
            left: vec![],
            hand_path: vec![],
            second: None,
        }],
        ..common::plan(common::GOOD, None)
    }
}

#[test]
fn the_four_plots_are_written_as_labelled_svg() {
    // TASKS_PLOT_DIR keeps the files for looking at them.
    let keep = std::env::var_os("TASKS_PLOT_DIR");
    let dir = keep
        .clone()
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| {
            std::env::temp_dir().join(format!("tasks-plots-{}", std::process::id()))
        });
    let files = write_plots(&plan(), &Robot::aros(), &dir).unwrap();
    let names: Vec<String> = files
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "movement3_hand_path.svg",
            "movement3_velocity.svg",
            "movement3_joints.svg",
            "movement3_scene.svg"
        ]
    );
    let labels: [&[&str]; 4] = [
        &[
            "x (mm)",
            "y (mm)",
            "z (mm)",
            "top view",
            "side view",
            "start",
            "end",
        ],
        &["t (s)", "hand velocity (mm/s)", "tangential hand velocity"],
        &[
            "t (s)",
            "joint angle (deg)",
            "theta1",
            "theta7",
            "spread",
            "flexion 3",
        ],
        &["x (mm)", "y (mm)", "z (mm)", "t = 0.00 s", "t = 1.00 s"],
    ];
    for (f, want) in files.iter().zip(labels) {
        let text = std::fs::read_to_string(f).unwrap();
        assert!(
            text.starts_with("<svg") || text.starts_with("<?xml"),
            "{}",
            f.display()
        );
        assert!(text.trim_end().ends_with("</svg>"));
        for w in want {
            assert!(text.contains(w), "{} lacks `{w}`", f.display());
        }
        // Something is drawn: paths or polygons.
        assert!(text.matches("<polyline").count() + text.matches("<polygon").count() >= 2);
    }
    // No temporary file is left.
    assert!(std::fs::read_dir(&dir).unwrap().count() >= 4);
    for e in std::fs::read_dir(&dir).unwrap() {
        assert!(!e.unwrap().file_name().to_string_lossy().contains(".tmp."));
    }
    if keep.is_none() {
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

#[test]
fn a_malformed_plan_gives_an_error_and_no_files() {
    let mut p = plan();
    p.movements[0].segments[0].thetab = Some(vec![0.0; 3]);
    let dir = std::env::temp_dir().join(format!("tasks-plots-bad-{}", std::process::id()));
    let e = write_plots(&p, &Robot::aros(), &dir).unwrap_err();
    assert!(e
        .to_string()
        .contains("movements[0].segments[0].thetab has 3 values"));
    assert!(!dir.join("movement3_scene.svg").exists());
}
