//! The robot description file (TOML, degrees and millimetres) and its validation.
//!
//! The file's layout is that of `data/aros.toml`: tables `[right]` and `[left]` (`base`, 3 rows
//! of a 3x4 matrix; `dh`, 7 rows `{ alpha, a, d }`; `limits`, 7 rows `[min, max]`; `home`, 11
//! values), `[hand]`, `[spheres]`, `[torso]` and `[table]`. Angles are converted to radians here.

use crate::arm::{sphere_radii_from, ArmModel, SphereRadii, N_JOINTS};
use crate::error::ModelError;
use crate::frame::DhLink;
use crate::geometry::Torso;
use crate::hand::Hand;
use crate::robot::Robot;
use crate::Arm;
use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRobot {
    right: RawArm,
    left: RawArm,
    hand: RawHand,
    spheres: RawSpheres,
    torso: RawTorso,
    table: RawTable,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawArm {
    base: Vec<[f64; 4]>,
    dh: Vec<RawDh>,
    limits: Vec<[f64; 2]>,
    home: Vec<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDh {
    alpha: f64,
    a: f64,
    d: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawHand {
    aw: f64,
    a1: f64,
    a2: f64,
    a3: f64,
    d3: f64,
    phi2: f64,
    phi3: f64,
    r: [f64; 3],
    j: [f64; 3],
    spread_limits: [f64; 2],
    flexion_limits: [f64; 2],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpheres {
    shoulder: f64,
    elbow: f64,
    wrist: f64,
    hand: f64,
    finger_first: f64,
    finger_second: f64,
    finger_tip: f64,
    hand_fractions: [f64; 2],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTorso {
    centre: [f64; 2],
    semi_axes: [f64; 2],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTable {
    height: f64,
}

/// Parses and validates a description.
pub(crate) fn parse(text: &str) -> Result<Robot, ModelError> {
    let raw: RawRobot = toml::from_str(text).map_err(|e| parse_error(text, &e))?;
    let hand = hand(&raw.hand)?;
    let radii = spheres(&raw.spheres)?;
    let right = arm(Arm::Right, &raw.right, &hand, &radii)?;
    let left = arm(Arm::Left, &raw.left, &hand, &radii)?;
    let torso = Torso {
        centre: [
            finite("torso.centre[0]", raw.torso.centre[0])?,
            finite("torso.centre[1]", raw.torso.centre[1])?,
        ],
        semi_axes: [
            positive("torso.semi_axes[0]", raw.torso.semi_axes[0])?,
            positive("torso.semi_axes[1]", raw.torso.semi_axes[1])?,
        ],
    };
    Ok(Robot {
        right,
        left,
        hand,
        torso,
        table_height: finite("table.height", raw.table.height)?,
    })
}

/// Maps a TOML error to [`ModelError::Parse`] or [`ModelError::MissingField`], with the
/// 1-based line and column of the span.
fn parse_error(text: &str, e: &toml::de::Error) -> ModelError {
    let (line, column) = match e.span() {
        Some(span) => {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            (line, column)
        }
        None => (0, 0),
    };
    let message = e.message().to_string();
    if let Some(rest) = message.strip_prefix("missing field `") {
        if let Some(field) = rest.split('`').next() {
            return ModelError::MissingField {
                field: field.to_string(),
                line,
                column,
            };
        }
    }
    ModelError::Parse {
        line,
        column,
        message,
    }
}

fn finite(field: &str, value: f64) -> Result<f64, ModelError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ModelError::OutOfRange {
            field: field.to_string(),
            value,
            expected: "finite",
        })
    }
}

fn positive(field: &str, value: f64) -> Result<f64, ModelError> {
    if value > 0.0 && value.is_finite() {
        Ok(value)
    } else {
        Err(ModelError::OutOfRange {
            field: field.to_string(),
            value,
            expected: "positive and finite",
        })
    }
}

fn non_negative(field: &str, value: f64) -> Result<f64, ModelError> {
    if value >= 0.0 && value.is_finite() {
        Ok(value)
    } else {
        Err(ModelError::OutOfRange {
            field: field.to_string(),
            value,
            expected: "non-negative and finite",
        })
    }
}

fn radius(field: &str, value: f64) -> Result<f64, ModelError> {
    if value < 0.0 {
        return Err(ModelError::NegativeRadius {
            field: field.to_string(),
            value,
        });
    }
    finite(field, value)
}

/// A `[min, max]` pair in degrees, checked, returned in radians.
fn limit(field: &str, joint: usize, pair: [f64; 2]) -> Result<[f64; 2], ModelError> {
    let [min, max] = pair;
    if !(min <= max && min.is_finite() && max.is_finite()) {
        return Err(ModelError::InvalidLimit {
            field: field.to_string(),
            joint,
            min,
            max,
        });
    }
    Ok([min.to_radians(), max.to_radians()])
}

fn rows(what: String, expected: usize, got: usize) -> Result<(), ModelError> {
    if expected == got {
        Ok(())
    } else {
        Err(ModelError::WrongRowCount {
            what,
            expected,
            got,
        })
    }
}

fn hand(raw: &RawHand) -> Result<Hand, ModelError> {
    for (i, v) in raw.r.iter().chain(raw.j.iter()).enumerate() {
        let name = if i < 3 { "hand.r" } else { "hand.j" };
        finite(name, *v)?;
    }
    Ok(Hand {
        aw: non_negative("hand.aw", raw.aw)?,
        a1: positive("hand.a1", raw.a1)?,
        a2: positive("hand.a2", raw.a2)?,
        a3: positive("hand.a3", raw.a3)?,
        d3: non_negative("hand.d3", raw.d3)?,
        phi2: finite("hand.phi2", raw.phi2)?.to_radians(),
        phi3: finite("hand.phi3", raw.phi3)?.to_radians(),
        r: raw.r,
        j: raw.j,
        spread_limits: limit("hand.spread_limits", 8, raw.spread_limits)?,
        flexion_limits: limit("hand.flexion_limits", 9, raw.flexion_limits)?,
    })
}

fn spheres(raw: &RawSpheres) -> Result<SphereRadii, ModelError> {
    let fraction = |i: usize| -> Result<f64, ModelError> {
        let v = raw.hand_fractions[i];
        if (0.0..=1.0).contains(&v) {
            Ok(v)
        } else {
            Err(ModelError::OutOfRange {
                field: format!("spheres.hand_fractions[{i}]"),
                value: v,
                expected: "in [0, 1]",
            })
        }
    };
    Ok(SphereRadii {
        shoulder: radius("spheres.shoulder", raw.shoulder)?,
        elbow: radius("spheres.elbow", raw.elbow)?,
        wrist: radius("spheres.wrist", raw.wrist)?,
        hand: radius("spheres.hand", raw.hand)?,
        finger_first: radius("spheres.finger_first", raw.finger_first)?,
        finger_second: radius("spheres.finger_second", raw.finger_second)?,
        finger_tip: radius("spheres.finger_tip", raw.finger_tip)?,
        hand_fractions: [fraction(0)?, fraction(1)?],
    })
}

fn arm(which: Arm, raw: &RawArm, hand: &Hand, radii: &SphereRadii) -> Result<ArmModel, ModelError> {
    let name = which.key();
    rows(format!("{name}.base"), 3, raw.base.len())?;
    rows(format!("{name}.dh"), 7, raw.dh.len())?;
    rows(format!("{name}.limits"), 7, raw.limits.len())?;
    rows(format!("{name}.home"), N_JOINTS, raw.home.len())?;

    let base = [raw.base[0], raw.base[1], raw.base[2]];
    for (i, row) in base.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            finite(&format!("{name}.base[{i}][{j}]"), *v)?;
        }
    }
    check_rotation(which, &base)?;

    let mut dh = [DhLink::new(0.0, 0.0, 0.0); 7];
    for (i, row) in raw.dh.iter().enumerate() {
        let field = |f: &str| format!("{name}.dh[{i}].{f}");
        dh[i] = DhLink::new(
            finite(&field("alpha"), row.alpha)?.to_radians(),
            finite(&field("a"), row.a)?,
            finite(&field("d"), row.d)?,
        );
    }

    let mut arm_limits = [[0.0; 2]; 7];
    for (i, pair) in raw.limits.iter().enumerate() {
        arm_limits[i] = limit(&format!("{name}.limits"), i + 1, *pair)?;
    }

    let mut home = [0.0; N_JOINTS];
    for (i, deg) in raw.home.iter().enumerate() {
        let [lo, up] = match i {
            0..=6 => arm_limits[i],
            7 => hand.spread_limits,
            _ => hand.flexion_limits,
        };
        let value = finite(&format!("{name}.home[{i}]"), *deg)?.to_radians();
        // A hair of slack for the degree-to-radian rounding.
        if value < lo - 1e-12 || value > up + 1e-12 {
            return Err(ModelError::HomeOutOfLimit {
                arm: which,
                joint: i + 1,
                value: *deg,
                min: lo.to_degrees(),
                max: up.to_degrees(),
            });
        }
        home[i] = value;
    }

    Ok(ArmModel {
        arm: which,
        base,
        dh,
        hand: hand.clone(),
        arm_limits,
        home,
        radii: radii.clone(),
        sphere_radii: sphere_radii_from(radii),
    })
}

/// Checks that the 3x3 part of `base` is a proper rotation, to 1e-9.
fn check_rotation(arm: Arm, base: &[[f64; 4]; 3]) -> Result<(), ModelError> {
    let mut deviation: f64 = 0.0;
    for a in 0..3 {
        for b in 0..3 {
            let dot: f64 = (0..3).map(|i| base[i][a] * base[i][b]).sum();
            let want = if a == b { 1.0 } else { 0.0 };
            deviation = deviation.max((dot - want).abs());
        }
    }
    let r = |i: usize, j: usize| base[i][j];
    let det = r(0, 0) * (r(1, 1) * r(2, 2) - r(1, 2) * r(2, 1))
        - r(0, 1) * (r(1, 0) * r(2, 2) - r(1, 2) * r(2, 0))
        + r(0, 2) * (r(1, 0) * r(2, 1) - r(1, 1) * r(2, 0));
    deviation = deviation.max(1.0 - det);
    if deviation > 1e-9 || deviation.is_nan() {
        return Err(ModelError::NotARotation { arm, deviation });
    }
    Ok(())
}
