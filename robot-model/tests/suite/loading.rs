//! Loading the description: the shipped file, and each kind of error naming its field.

use robot_model::{Arm, ModelError, Robot, AROS_TOML};

fn load(text: &str) -> Result<Robot, ModelError> {
    Robot::from_toml_str(text)
}

#[test]
fn the_shipped_file_loads_and_from_file_agrees() {
    let a = load(AROS_TOML).unwrap();
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/aros.toml");
    let b = Robot::from_file(path).unwrap();
    assert_eq!(a, b);
    assert_eq!(a, Robot::aros());
    assert_eq!(a.table_height, -600.0);
    assert_eq!(a.torso.semi_axes, [78.0, 253.0]);
    assert_eq!(a.arm(Arm::Left).base[1], [0.0, -1.0, 0.0, 100.0]);
    assert!((a.hand.phi3 - 50f64.to_radians()).abs() < 1e-15);
}

#[test]
fn a_missing_row_is_named() {
    let text = AROS_TOML.replacen(
        "    { alpha = 90.0, a = 0.0, d = 0.0 },    # 2                             [T1]\n",
        "",
        1,
    );
    assert_ne!(text, AROS_TOML);
    assert_eq!(
        load(&text),
        Err(ModelError::WrongRowCount {
            what: "right.dh".into(),
            expected: 7,
            got: 6
        })
    );
}

#[test]
fn a_limit_with_min_above_max_is_named() {
    let text = AROS_TOML.replacen("[-95.0, 45.0],", "[50.0, 45.0],", 1);
    assert_eq!(
        load(&text),
        Err(ModelError::InvalidLimit {
            field: "right.limits".into(),
            joint: 2,
            min: 50.0,
            max: 45.0
        })
    );
    let text = AROS_TOML.replace(
        "flexion_limits = [0.0, 140.0]",
        "flexion_limits = [150.0, 140.0]",
    );
    assert!(
        matches!(load(&text), Err(ModelError::InvalidLimit { field, .. }) if field == "hand.flexion_limits")
    );
}

#[test]
fn a_negative_radius_is_named() {
    let text = AROS_TOML.replace("finger_tip = 5.0", "finger_tip = -5.0");
    assert_eq!(
        load(&text),
        Err(ModelError::NegativeRadius {
            field: "spheres.finger_tip".into(),
            value: -5.0
        })
    );
}

#[test]
fn a_missing_field_is_named_with_its_place() {
    let text = AROS_TOML.replace("height = -600.0", "");
    match load(&text) {
        Err(ModelError::MissingField { field, line, .. }) => {
            assert_eq!(field, "height");
            assert!(line > 100, "line {line}");
        }
        other => panic!("{other:?}"),
    }
    let text = AROS_TOML.replace("d3 = 9.5 ", "");
    assert!(matches!(load(&text), Err(ModelError::MissingField { field, .. }) if field == "d3"));
}

#[test]
fn syntax_and_unknown_keys_give_a_location() {
    let text = AROS_TOML.replace("aw = 25.0", "aw = = 25.0");
    match load(&text) {
        Err(ModelError::Parse { line, column, .. }) => {
            let want = AROS_TOML
                .lines()
                .position(|l| l.starts_with("aw = 25.0"))
                .unwrap()
                + 1;
            assert_eq!(line, want);
            assert!(column > 1);
        }
        other => panic!("{other:?}"),
    }
    let text = AROS_TOML.replace("[table]\n", "[table]\nheigth = 1.0\n");
    assert!(
        matches!(load(&text), Err(ModelError::Parse { message, .. }) if message.contains("heigth"))
    );
}

#[test]
fn other_validation_errors() {
    let text = AROS_TOML.replace("semi_axes = [78.0, 253.0]", "semi_axes = [0.0, 253.0]");
    assert!(
        matches!(load(&text), Err(ModelError::OutOfRange { field, .. }) if field == "torso.semi_axes[0]")
    );
    let text = AROS_TOML.replace("[0.0, -1.0, 0.0, 100.0]", "[0.0, 1.0, 0.0, 100.0]");
    assert!(matches!(
        load(&text),
        Err(ModelError::NotARotation { arm: Arm::Left, .. })
    ));
    let text = AROS_TOML.replace("home = [-137.5,", "home = [-160.0,");
    assert!(matches!(
        load(&text),
        Err(ModelError::HomeOutOfLimit {
            arm: Arm::Right,
            joint: 1,
            ..
        })
    ));
    let text = AROS_TOML.replace(
        "hand_fractions = [0.45, 0.75]",
        "hand_fractions = [0.45, 1.75]",
    );
    assert!(matches!(load(&text), Err(ModelError::OutOfRange { .. })));
    assert!(matches!(
        Robot::from_file("/nonexistent/aros.toml"),
        Err(ModelError::Io { .. })
    ));
    assert!(matches!(load(""), Err(ModelError::MissingField { .. })));
    assert!(matches!(load("garbage"), Err(ModelError::Parse { .. })));
}
