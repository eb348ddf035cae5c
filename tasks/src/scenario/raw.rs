//! The scenario file as written (serde) and its conversion, value by value, into the
//! validated types of [`super`].

use super::{Face, Goal, Grip, MovementKind, MovementSpec, Roles, SceneObject};
use crate::scenario::settings::PlannerSettings;
use robot_model::{Arm, Robot, Solid, SolidKind};
use serde::Deserialize;

/// The file as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawScenario {
    pub(super) name: String,
    #[serde(default = "default_robot")]
    pub(super) robot: String,
    #[serde(default)]
    pub(super) settings: RawSettings,
    /// `name`, the legacy `options` (of the named solver) and one section per solver name:
    /// read by [`super::solver_spec`].
    #[serde(default)]
    pub(super) solver: toml::Table,
    #[serde(default)]
    pub(super) objects: Vec<RawObject>,
    #[serde(default)]
    pub(super) movements: Vec<RawMovement>,
    #[serde(default)]
    pub(super) start: RawStart,
    #[serde(default)]
    pub(super) costs: crate::terms::costs::load::RawCosts,
    #[serde(default)]
    pub(super) rows: crate::terms::costs::load::RawRows,
    #[serde(default)]
    pub(super) parameters: std::collections::BTreeMap<String, f64>,
}

/// Start postures in degrees (11 joints each); the home postures when absent.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawStart {
    pub(super) right_deg: Option<Vec<f64>>,
    pub(super) left_deg: Option<Vec<f64>>,
}

pub(super) fn default_robot() -> String {
    "builtin:aros".into()
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(super) struct RawSettings {
    pub(super) td: f64,
    pub(super) tb: f64,
    pub(super) n_t: usize,
    pub(super) pose_mode: String,
    pub(super) delta_pos: f64,
    pub(super) delta_or: f64,
    pub(super) obstacle_clearance: f64,
    pub(super) target_clearance: Vec<[f64; 2]>,
    pub(super) limit_margin_deg: f64,
    pub(super) sample_margin: f64,
    pub(super) screening: bool,
    pub(super) working_set: bool,
    pub(super) bounce_starts: usize,
    pub(super) start_spread: f64,
    pub(super) costs_final: Option<Vec<String>>,
    pub(super) costs_bounce: Option<Vec<String>>,
}

impl Default for RawSettings {
    fn default() -> Self {
        let d = PlannerSettings::default();
        Self {
            td: d.timing.td,
            tb: d.timing.tb,
            n_t: d.n_t,
            pose_mode: "equality".into(),
            delta_pos: d.delta_pos,
            delta_or: d.delta_or,
            obstacle_clearance: d.obstacle_clearance,
            target_clearance: d.target_clearance.iter().map(|&(a, b)| [a, b]).collect(),
            limit_margin_deg: d.limit_margin.to_degrees(),
            sample_margin: d.sample_margin,
            screening: d.screening,
            working_set: d.working_set,
            bounce_starts: d.bounce_starts,
            start_spread: d.start_spread,
            costs_final: None,
            costs_bounce: None,
        }
    }
}

pub(super) fn default_solver() -> String {
    "sqp".into()
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawObject {
    pub(super) name: String,
    pub(super) shape: String,
    pub(super) centre: Vec<f64>,
    #[serde(default)]
    pub(super) diameter: Option<f64>,
    #[serde(default)]
    pub(super) height: Option<f64>,
    #[serde(default)]
    pub(super) size: Option<[f64; 3]>,
    #[serde(default)]
    pub(super) semi_axes: Option<[f64; 3]>,
    #[serde(default)]
    pub(super) orientation_deg: [f64; 3],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawGrip {
    #[serde(default)]
    pub(super) offset: Option<f64>,
    pub(super) x7: String,
    /// A box grip's face (`+x`, `-y`, ...).
    #[serde(default)]
    pub(super) face: Option<String>,
    /// A box grip's depth (mm).
    #[serde(default)]
    pub(super) depth: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawMovement {
    pub(super) name: String,
    pub(super) arm: String,
    pub(super) kind: String,
    #[serde(default)]
    pub(super) object: Option<String>,
    #[serde(default)]
    pub(super) grip: Option<RawGrip>,
    #[serde(default)]
    pub(super) to: Option<Vec<f64>>,
    #[serde(default)]
    pub(super) approach: Option<f64>,
    #[serde(default)]
    pub(super) support: Option<String>,
    #[serde(default)]
    pub(super) roles: Option<RawRoles>,
    /// A reach of both hands (issue 16): the right hand's goal.
    #[serde(default)]
    pub(super) right: Option<RawGoal>,
    /// A reach of both hands: the left hand's goal.
    #[serde(default)]
    pub(super) left: Option<RawGoal>,
}

/// One hand's goal in a reach of both hands: `{ object = "...", grip = { ... } }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawGoal {
    #[serde(default)]
    pub(super) object: Option<String>,
    #[serde(default)]
    pub(super) grip: Option<RawGrip>,
}

/// The roles of the two hands in a movement of both arms (issue 16).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRoles {
    #[serde(default)]
    pub(super) lead: Option<String>,
    #[serde(default)]
    pub(super) lead_weight: Option<f64>,
    #[serde(default)]
    pub(super) synchrony: Option<f64>,
}

pub(super) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, column)
}

/// A start posture in degrees: 11 finite values within the arm's limits (collisions are
/// checked by [`super::Scenario::from_str_at`] for both arms, given or home).
pub(super) fn start_posture(
    robot: &Robot,
    arm: Arm,
    deg: &[f64],
) -> Result<[f64; robot_model::N_JOINTS], String> {
    let n = robot_model::N_JOINTS;
    if deg.len() != n {
        return Err(format!("has {} values, expected {n}", deg.len()));
    }
    let model = robot.arm(arm);
    let (lo, hi) = (model.lower(), model.upper());
    let mut q = [0.0; robot_model::N_JOINTS];
    for j in 0..n {
        let v = deg[j].to_radians();
        if !(v >= lo[j] - 1e-12 && v <= hi[j] + 1e-12) {
            return Err(format!(
                "joint {} is {} deg, outside its limits [{:.2}, {:.2}] deg",
                j + 1,
                deg[j],
                lo[j].to_degrees(),
                hi[j].to_degrees()
            ));
        }
        q[j] = v;
    }
    Ok(q)
}

/// Half-width of the workspace (mm): objects and targets lie within this distance of W's origin
/// in x and y, and at most this far above the table top. An arm reaches about 1.55 m from W's
/// origin (the shoulder offset L1 = 340 mm, then Lu + Ll + Lh = 1044 mm and the 170 mm fingers,
/// `robot-model/data/aros.toml`); the rest is room for the objects' own size. A choice of this
/// project (issue 12, item 9).
pub const WORKSPACE_HALF_WIDTH: f64 = 2000.0;

/// A point of the scene (an object's centre, a transport's `to`) must be above the table top
/// (an object under it would be inside or below the table) and within
/// [`WORKSPACE_HALF_WIDTH`] of W's origin.
pub(super) fn in_workspace(p: [f64; 3], table: f64) -> Result<(), String> {
    // Finite by the caller; `<=` also refuses a NaN table height.
    if p[2] <= table || table.is_nan() {
        return Err(format!(
            "is at z = {} mm, {:.1} mm under the table top (z = {table} mm): objects stand on or above the table",
            p[2],
            table - p[2]
        ));
    }
    let w = WORKSPACE_HALF_WIDTH;
    if !(p[0].abs() <= w && p[1].abs() <= w && p[2] - table <= w) {
        return Err(format!(
            "[{}, {}, {}] mm is outside the workspace (|x|, |y| <= {w} mm, at most {w} mm above the table top at z = {table} mm)",
            p[0], p[1], p[2]
        ));
    }
    Ok(())
}

/// A scene object; errors are `(field, message)`, the field within the object
/// (`diameter`, `centre`).
pub(super) fn object(o: &RawObject, table: f64) -> Result<SceneObject, (String, String)> {
    let err = |f: &str, m: String| (f.to_string(), m);
    let positive = |f: &str, v: Option<f64>| match v {
        Some(x) if x > 0.0 && x.is_finite() => Ok(x),
        Some(x) => Err(err(f, format!("must be positive (mm), not {x}"))),
        None => Err(err(f, "is missing".into())),
    };
    let kind = match o.shape.as_str() {
        "cylinder" => {
            let d = positive("diameter", o.diameter)?;
            let h = positive("height", o.height)?;
            SolidKind::Cylinder {
                radius: d / 2.0,
                half_height: h / 2.0,
            }
        }
        "box" => {
            let s = o.size.ok_or_else(|| err("size", "is missing".into()))?;
            for (k, v) in s.into_iter().enumerate() {
                positive(&format!("size[{k}]"), Some(v))?;
            }
            SolidKind::Box {
                half: [s[0] / 2.0, s[1] / 2.0, s[2] / 2.0],
            }
        }
        "ellipsoid" => {
            let s = o
                .semi_axes
                .ok_or_else(|| err("semi_axes", "is missing".into()))?;
            for (k, v) in s.into_iter().enumerate() {
                positive(&format!("semi_axes[{k}]"), Some(v))?;
            }
            SolidKind::Ellipsoid { semi_axes: s }
        }
        other => {
            return Err(err(
                "shape",
                format!("`{other}` is not one of cylinder, box, ellipsoid"),
            ))
        }
    };
    let semi = kind.half_extents();
    let centre = match o.centre.as_slice() {
        // On the table top: the centre is half the height above it.
        [x, y] => [*x, *y, table + semi[2]],
        [x, y, z] => [*x, *y, *z],
        v => {
            return Err(err(
                "centre",
                format!(
                    "has {} values: give [x, y] (on the table) or [x, y, z]",
                    v.len()
                ),
            ))
        }
    };
    if centre.iter().any(|v| !v.is_finite()) {
        return Err(err("centre", "must be finite".into()));
    }
    if o.orientation_deg.iter().any(|v| !v.is_finite()) {
        return Err(err("orientation_deg", "must be finite".into()));
    }
    in_workspace(centre, table).map_err(|m| err("centre", m))?;
    Ok(SceneObject {
        name: o.name.clone(),
        shape: Solid {
            kind,
            centre,
            euler: o.orientation_deg.map(f64::to_radians),
        },
    })
}

pub(super) fn movement(
    m: &RawMovement,
    objects: &[SceneObject],
    robot: &Robot,
) -> Result<MovementSpec, (String, String)> {
    let err = |f: &str, msg: String| (f.to_string(), msg);
    let arm = match m.arm.as_str() {
        "left" => Some(Arm::Left),
        "right" => Some(Arm::Right),
        "both" => None,
        other => {
            return Err(err(
                "arm",
                format!("`{other}` is not `left`, `right` or `both`"),
            ))
        }
    };
    if arm.is_some() && m.roles.is_some() {
        return Err(err(
            "roles",
            "applies to a movement of both arms (`arm = \"both\"`) only".into(),
        ));
    }
    if arm.is_none()
        && !matches!(
            m.kind.as_str(),
            "hand_over" | "transport" | "reach_to_grasp"
        )
    {
        return Err(err(
            "kind",
            format!(
                "`{}` with `arm = \"both\"`: the movements of both arms at once are `reach_to_grasp`, `hand_over` and `transport`",
                m.kind
            ),
        ));
    }
    // Per-hand goals belong to a reach of both hands only.
    let reach_both = arm.is_none() && m.kind == "reach_to_grasp";
    for (field, goal) in [("right", &m.right), ("left", &m.left)] {
        if goal.is_some() && !reach_both {
            return Err(err(
                field,
                "is a hand's goal: it applies to a `reach_to_grasp` with `arm = \"both\"` only"
                    .into(),
            ));
        }
    }
    let roles = roles(m.roles.as_ref())?;
    let object = || -> Result<String, (String, String)> {
        let name = m
            .object
            .clone()
            .ok_or_else(|| err("object", "missing".into()))?;
        match objects.iter().find(|o| o.name == name) {
            None => Err(err("object", format!("unknown object `{name}`"))),
            Some(o) if o.cylinder().is_none() && o.box_half().is_none() => Err(err(
                "object",
                format!("`{name}` is neither a cylinder nor a box: no grip holds it"),
            )),
            Some(_) => Ok(name),
        }
    };
    let to = || -> Result<[f64; 3], (String, String)> {
        match m.to.as_deref() {
            Some([x, y, z]) if [x, y, z].iter().all(|v| v.is_finite()) => {
                in_workspace([*x, *y, *z], robot.table_height).map_err(|e| err("to", e))?;
                Ok([*x, *y, *z])
            }
            Some(v) => Err(err("to", format!("needs [x, y, z], finite; got {v:?}"))),
            None => Err(err("to", "missing".into())),
        }
    };
    let grip = |missing: &str, name: &str| -> Result<Grip, (String, String)> {
        let g = m.grip.as_ref().ok_or_else(|| err("grip", missing.into()))?;
        let obj = objects
            .iter()
            .find(|o| o.name == name)
            .ok_or_else(|| err("object", format!("unknown object `{name}`")))?;
        grip_of(g, "grip", obj, robot, &m.name)
    };
    let kind = match m.kind.as_str() {
        "reach_to_grasp" if reach_both => {
            for (field, given) in [("object", m.object.is_some()), ("grip", m.grip.is_some())] {
                if given {
                    return Err(err(
                        field,
                        format!("a reach of both hands gives each hand's goal in `right` and `left` (`{{ object = ..., grip = ... }}`), not one `{field}`"),
                    ));
                }
            }
            let goal = |side: &str, g: &Option<RawGoal>| -> Result<Goal, (String, String)> {
                let g = g.as_ref().ok_or_else(|| {
                    err(
                        side,
                        format!("missing: a reach of both hands gives each hand's goal (`{side} = {{ object = ..., grip = ... }}`)"),
                    )
                })?;
                let f = |sub: &str| format!("{side}.{sub}");
                let name = g
                    .object
                    .clone()
                    .ok_or_else(|| err(&f("object"), "missing".into()))?;
                let obj = objects
                    .iter()
                    .find(|o| o.name == name)
                    .ok_or_else(|| err(&f("object"), format!("unknown object `{name}`")))?;
                let raw_grip = g
                    .grip
                    .as_ref()
                    .ok_or_else(|| err(&f("grip"), "missing".into()))?;
                // `grip_of` names the object itself where the grip cannot hold it.
                let grip = grip_of(raw_grip, &f("grip"), obj, robot, &m.name).map_err(|(fld, msg)| {
                    if fld == "object" {
                        (f("object"), msg)
                    } else {
                        (fld, msg)
                    }
                })?;
                Ok(Goal { object: name, grip })
            };
            MovementKind::ReachBoth {
                right: goal("right", &m.right)?,
                left: goal("left", &m.left)?,
            }
        }
        "reach_to_grasp" => {
            let name = object()?;
            let grip = grip("missing", &name)?;
            MovementKind::ReachToGrasp {
                object: name,
                grip,
            }
        }
        "transport" => MovementKind::Transport {
            object: object()?,
            to: to()?,
        },
        "transport_place" => {
            let approach = m.approach.unwrap_or(100.0);
            if !(approach > 0.0 && approach.is_finite()) {
                return Err(err("approach", format!("must be positive, not {approach}")));
            }
            if let Some(s) = &m.support {
                if !objects.iter().any(|o| &o.name == s) {
                    return Err(err("support", format!("unknown object `{s}`")));
                }
            }
            MovementKind::TransportPlace {
                object: object()?,
                to: to()?,
                approach,
                support: m.support.clone(),
            }
        }
        "return_home" => MovementKind::ReturnHome,
        "hand_over" if arm.is_none() => {
            let object = object()?;
            MovementKind::HandOver {
                grip: grip("missing (the receiving hand's grip)", &object)?,
                object,
                to: to()?,
            }
        }
        other => {
            return Err(err(
                "kind",
                format!(
                "`{other}` is not one of reach_to_grasp, transport, transport_place, return_home (one arm), reach_to_grasp, hand_over, transport (both arms)"
            ),
            ))
        }
    };
    Ok(MovementSpec {
        name: m.name.clone(),
        arm,
        kind,
        roles,
    })
}

/// A grip on `obj` as the scenario writes it at `field` (`grip`, or `right.grip` ...): a
/// cylinder's side grasp (`offset`, `x7 = "up"|"down"`) or a box's pinch (`face`, `x7` one of
/// `+x`..`-z` along the face, `depth`, `offset`), which the hand must be able to close on
/// (issue 12, item 10: the message names the movement and the object).
pub(super) fn grip_of(
    g: &RawGrip,
    field: &str,
    obj: &SceneObject,
    robot: &Robot,
    movement: &str,
) -> Result<Grip, (String, String)> {
    let err = |f: &str, msg: String| (format!("{field}{f}"), msg);
    let name = &obj.name;
    let offset = g.offset.unwrap_or(0.0);
    if !offset.is_finite() {
        return Err(err(".offset", "must be finite".into()));
    }
    let grip = if obj.cylinder().is_some() {
        if g.face.is_some() || g.depth.is_some() {
            return Err(err(
                "",
                format!(
                    "`{name}` is a cylinder: its grip has `offset` and `x7`, not `face` or `depth`"
                ),
            ));
        }
        if g.offset.is_none() {
            return Err(err(".offset", "missing".into()));
        }
        let x7_sign = match g.x7.as_str() {
            "up" => 1.0,
            "down" => -1.0,
            other => return Err(err(".x7", format!("`{other}` is neither `up` nor `down`"))),
        };
        Grip::Cylinder { offset, x7_sign }
    } else if let Some(half) = obj.box_half() {
        let face = g
            .face
            .as_deref()
            .ok_or_else(|| {
                err(
                    ".face",
                    format!("missing: `{name}` is a box (`+x` .. `-z`)"),
                )
            })
            .and_then(|f| face_of(f).map_err(|e| err(".face", e)))?;
        let x7 = face_of(&g.x7).map_err(|e| err(".x7", e))?;
        if x7.axis == face.axis {
            return Err(err(
                ".x7",
                format!(
                    "`{}` is across the face `{}`: x7 lies along the face",
                    g.x7,
                    face.key()
                ),
            ));
        }
        let thick = 2.0 * half[face.axis];
        let depth = g.depth.unwrap_or(0.5 * thick.min(80.0));
        if !(depth > 0.0 && depth <= thick) {
            return Err(err(
                ".depth",
                format!("must be in (0, {thick}] mm (the box's size across the face), not {depth}"),
            ));
        }
        if offset.abs() > half[x7.axis] {
            return Err(err(
                ".offset",
                format!(
                    "{offset} mm leaves the face (its half length along x7 is {} mm)",
                    half[x7.axis]
                ),
            ));
        }
        Grip::Box {
            face,
            x7,
            depth,
            offset,
        }
    } else {
        return Err((
            "object".into(),
            format!("`{name}` is neither a cylinder nor a box: no grip holds it"),
        ));
    };
    let aperture = grip.aperture(obj).unwrap_or(0.0);
    if let Err(e) = robot.hand.grip_theta_from_diameter(aperture) {
        let what = match grip {
            Grip::Cylinder { .. } => "diameter",
            Grip::Box { .. } => "size across the pinch",
        };
        let why = match e {
            robot_model::GripError::TooWide { max_aperture, .. } => format!(
                "its {what} {aperture} mm is wider than the hand opens ({max_aperture:.1} mm)"
            ),
            robot_model::GripError::TooNarrow { min_aperture, .. } => format!(
                "its {what} {aperture} mm is narrower than the hand closes ({min_aperture:.1} mm)"
            ),
            e => e.to_string(),
        };
        return Err((
            "object".into(),
            format!("movement `{movement}` cannot grasp object `{name}`: {why}"),
        ));
    }
    Ok(grip)
}

/// A box face or axis direction: `+x`, `-x`, `+y`, `-y`, `+z`, `-z`.
fn face_of(s: &str) -> Result<Face, String> {
    let (sign, axis) = match s.as_bytes() {
        [b'+', a] => (1.0, *a),
        [b'-', a] => (-1.0, *a),
        _ => (0.0, 0),
    };
    let axis = match axis {
        b'x' => 0,
        b'y' => 1,
        b'z' => 2,
        _ => return Err(format!("`{s}` is not one of +x, -x, +y, -y, +z, -z")),
    };
    if sign == 0.0 {
        return Err(format!("`{s}` is not one of +x, -x, +y, -y, +z, -z"));
    }
    Ok(Face { axis, sign })
}

/// The roles of the hands (`roles = { lead, lead_weight, synchrony }`), symmetric without.
fn roles(r: Option<&RawRoles>) -> Result<Roles, (String, String)> {
    let err = |f: &str, msg: String| (f.to_string(), msg);
    let lead = match r.and_then(|r| r.lead.as_deref()) {
        None | Some("none") => None,
        Some("left") => Some(Arm::Left),
        Some("right") => Some(Arm::Right),
        Some(other) => {
            return Err(err(
                "roles.lead",
                format!("`{other}` is not `left`, `right` or `none`"),
            ))
        }
    };
    let lead_weight = r.and_then(|r| r.lead_weight).unwrap_or(1.0);
    if !(lead_weight.is_finite() && lead_weight > 0.0) {
        return Err(err(
            "roles.lead_weight",
            format!("must be finite and positive, not {lead_weight}"),
        ));
    }
    if lead.is_none() && r.and_then(|r| r.lead_weight).is_some() {
        return Err(err(
            "roles.lead_weight",
            "needs `roles.lead` (the hand whose cost terms it weighs)".into(),
        ));
    }
    let synchrony = r.and_then(|r| r.synchrony).unwrap_or(0.0);
    if !(synchrony.is_finite() && synchrony >= 0.0) {
        return Err(err(
            "roles.synchrony",
            format!("must be finite and >= 0, not {synchrony}"),
        ));
    }
    Ok(Roles {
        lead,
        lead_weight,
        synchrony,
    })
}
