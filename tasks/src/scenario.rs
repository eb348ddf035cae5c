//! Scenario files (TOML): the robot, the scene's objects, the movements, the planner settings
//! and the solver. The format is documented in the README; `scenarios/toy-vehicle.toml` is the
//! paper's task.

use crate::families::PoseMode;
use crate::problems::PlannerSettings;
use crate::trajectory::Timing;
use robot_model::{Arm, Ellipsoid, Robot};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// What is wrong with a scenario.
#[derive(Debug, Error)]
pub enum ScenarioError {
    /// The file cannot be read.
    #[error("cannot read scenario `{path}`: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// TOML syntax or a field of the wrong type, with its place.
    #[error("{path}:{line}:{column}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What the parser says.
        message: String,
    },
    /// A value that is not acceptable, named by its path in the file.
    #[error("{path}: `{field}`: {message}")]
    Invalid {
        /// The file.
        path: String,
        /// e.g. `movements[2].object`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The robot file is wrong.
    #[error("{path}: robot: {source}")]
    Robot {
        /// The scenario file.
        path: String,
        /// The robot model's error.
        source: robot_model::ModelError,
    },
}

/// The file as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    name: String,
    #[serde(default = "default_robot")]
    robot: String,
    #[serde(default)]
    settings: RawSettings,
    #[serde(default)]
    solver: RawSolver,
    #[serde(default)]
    objects: Vec<RawObject>,
    #[serde(default)]
    movements: Vec<RawMovement>,
    #[serde(default)]
    start: RawStart,
}

/// Start postures in degrees (11 joints each); the home postures when absent.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStart {
    right_deg: Option<Vec<f64>>,
    left_deg: Option<Vec<f64>>,
}

fn default_robot() -> String {
    "builtin:aros".into()
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct RawSettings {
    td: f64,
    tb: f64,
    n_t: usize,
    pose_mode: String,
    delta_pos: f64,
    delta_or: f64,
    obstacle_clearance: f64,
    target_clearance: Vec<[f64; 2]>,
    limit_margin_deg: f64,
    sample_margin: f64,
    screening: bool,
    costs_final: Vec<String>,
    costs_bounce: Vec<String>,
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
            costs_final: vec!["joint_displacement".into()],
            costs_bounce: vec!["joint_displacement".into()],
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSolver {
    #[serde(default = "default_solver")]
    name: String,
    #[serde(default)]
    options: toml::Table,
}

impl Default for RawSolver {
    fn default() -> Self {
        Self {
            name: default_solver(),
            options: toml::Table::new(),
        }
    }
}

fn default_solver() -> String {
    "ipopt".into()
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObject {
    name: String,
    shape: String,
    centre: Vec<f64>,
    #[serde(default)]
    diameter: Option<f64>,
    #[serde(default)]
    height: Option<f64>,
    #[serde(default)]
    size: Option<[f64; 3]>,
    #[serde(default)]
    semi_axes: Option<[f64; 3]>,
    #[serde(default)]
    orientation_deg: [f64; 3],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGrip {
    offset: f64,
    x7: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMovement {
    name: String,
    arm: String,
    kind: String,
    #[serde(default)]
    object: Option<String>,
    #[serde(default)]
    grip: Option<RawGrip>,
    #[serde(default)]
    to: Option<Vec<f64>>,
    #[serde(default)]
    approach: Option<f64>,
    #[serde(default)]
    support: Option<String>,
}

/// A scene object.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneObject {
    /// Its name.
    pub name: String,
    /// Its collision shape.
    pub shape: Ellipsoid,
    /// Diameter and height when it is a cylinder (it can then be grasped).
    pub cylinder: Option<(f64, f64)>,
}

impl SceneObject {
    /// The object's axis (its local z) in W.
    pub fn axis(&self) -> [f64; 3] {
        let r = self.shape.rotation();
        [r[0][2], r[1][2], r[2][2]]
    }
}

/// How a hand holds a cylinder: the grasp point on the axis at `offset` mm from the centre
/// (along the axis), and the hand axis x7 along the object's axis (`up`) or against it (`down`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grip {
    /// Offset of the grasp point along the axis (mm).
    pub offset: f64,
    /// x7 along (+1) or against (-1) the object's axis.
    pub x7_sign: f64,
}

/// What a movement does.
#[derive(Clone, Debug, PartialEq)]
pub enum MovementKind {
    /// Reach for `object` and grasp it with `grip` (Pa, then Pb with n_j = 9).
    ReachToGrasp {
        /// The object.
        object: String,
        /// The grip.
        grip: Grip,
    },
    /// Carry the held `object` so that its centre ends at `to` (Pa, then Pb with n_j = 7): the
    /// hand-over movement.
    Transport {
        /// The object.
        object: String,
        /// Its final centre (mm).
        to: [f64; 3],
    },
    /// Carry the held `object` to `approach` mm above `to` (Pa_1, Pb), then straight down to
    /// `to` (Pa_2, a direct movement), and release it there, standing on `support`.
    TransportPlace {
        /// The object.
        object: String,
        /// Its final centre (mm).
        to: [f64; 3],
        /// Height of the point behind the insertion point (mm).
        approach: f64,
        /// The object it is placed on.
        support: Option<String>,
    },
    /// Release what the hand holds (the other hand keeps it) and go back to the home posture
    /// (Pb with the home posture as the final one).
    ReturnHome,
}

/// One movement of the sequence.
#[derive(Clone, Debug, PartialEq)]
pub struct MovementSpec {
    /// Its name.
    pub name: String,
    /// The moving arm.
    pub arm: Arm,
    /// What it does.
    pub kind: MovementKind,
}

/// The solver and its options.
#[derive(Clone, Debug, PartialEq)]
pub struct SolverSpec {
    /// `ipopt`, `ipopt-lbfgs`, `slsqp`, ...
    pub name: String,
    /// Options by name, as written.
    pub options: toml::Table,
}

/// A validated scenario.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// Its name.
    pub name: String,
    /// Where it came from (for messages).
    pub path: String,
    /// The robot.
    pub robot: Robot,
    /// The robot file, resolved against the scenario's folder (`builtin:aros` for the shipped
    /// one).
    pub robot_source: String,
    /// Planner settings.
    pub settings: PlannerSettings,
    /// Cost terms of the final posture problems.
    pub costs_final: Vec<String>,
    /// Cost terms of the bounce posture problems.
    pub costs_bounce: Vec<String>,
    /// The solver.
    pub solver: SolverSpec,
    /// The scene at the start.
    pub objects: Vec<SceneObject>,
    /// The movements.
    pub movements: Vec<MovementSpec>,
    /// Start postures (rad) of the right and the left arm.
    pub start: [[f64; robot_model::N_JOINTS]; 2],
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, column)
}

impl Scenario {
    /// Reads and validates a scenario file. A relative robot path is relative to the file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_str_at(&text, &path.display().to_string(), path.parent())
    }

    /// Parses and validates scenario text; `path` names it in messages; `dir` resolves a
    /// relative robot file.
    pub fn from_str_at(text: &str, path: &str, dir: Option<&Path>) -> Result<Self, ScenarioError> {
        let raw: RawScenario = toml::from_str(text).map_err(|e| {
            let (line, column) = e.span().map_or((0, 0), |s| line_col(text, s.start));
            ScenarioError::Parse {
                path: path.to_string(),
                line,
                column,
                message: e.message().to_string(),
            }
        })?;
        let invalid = |field: String, message: String| ScenarioError::Invalid {
            path: path.to_string(),
            field,
            message,
        };
        let (robot, robot_source) = if raw.robot == "builtin:aros" {
            (Robot::aros(), raw.robot.clone())
        } else {
            let p = dir.map_or_else(|| PathBuf::from(&raw.robot), |d| d.join(&raw.robot));
            let robot = Robot::from_file(&p).map_err(|source| ScenarioError::Robot {
                path: path.to_string(),
                source,
            })?;
            (robot, p.display().to_string())
        };
        let s = &raw.settings;
        let pose_mode = match s.pose_mode.as_str() {
            "equality" => PoseMode::Equality,
            "squared" => PoseMode::Squared,
            other => {
                return Err(invalid(
                    "settings.pose_mode".into(),
                    format!("`{other}` is neither `equality` nor `squared`"),
                ))
            }
        };
        let settings = PlannerSettings {
            timing: Timing { td: s.td, tb: s.tb },
            n_t: s.n_t,
            pose_mode,
            delta_pos: s.delta_pos,
            delta_or: s.delta_or,
            obstacle_clearance: s.obstacle_clearance,
            target_clearance: s.target_clearance.iter().map(|p| (p[0], p[1])).collect(),
            limit_margin: s.limit_margin_deg.to_radians(),
            sample_margin: s.sample_margin,
            screening: s.screening,
        };
        settings
            .validate()
            .map_err(|e| invalid("settings".into(), e.to_string()))?;
        for (field, costs) in [
            ("costs_final", &s.costs_final),
            ("costs_bounce", &s.costs_bounce),
        ] {
            if costs.is_empty() {
                return Err(invalid(format!("settings.{field}"), "no cost term".into()));
            }
            for c in costs.iter() {
                if !crate::costs::COST_NAMES.contains(&c.as_str()) {
                    return Err(invalid(
                        format!("settings.{field}"),
                        format!(
                            "unknown cost term `{c}` (known: {})",
                            crate::costs::COST_NAMES.join(", ")
                        ),
                    ));
                }
            }
        }
        if backends::solver_by_name(&raw.solver.name).is_none() {
            return Err(invalid(
                "solver.name".into(),
                format!(
                    "unknown solver `{}` (known: {})",
                    raw.solver.name,
                    backends::SOLVER_NAMES.join(", ")
                ),
            ));
        }
        let objects = raw
            .objects
            .iter()
            .enumerate()
            .map(|(i, o)| {
                object(o, robot.table_height).map_err(|m| invalid(format!("objects[{i}]"), m))
            })
            .collect::<Result<Vec<_>, _>>()?;
        for (i, o) in objects.iter().enumerate() {
            if objects[..i].iter().any(|p| p.name == o.name) {
                return Err(invalid(
                    format!("objects[{i}].name"),
                    format!("`{}` is used twice", o.name),
                ));
            }
        }
        let movements = raw
            .movements
            .iter()
            .enumerate()
            .map(|(i, m)| {
                movement(m, &objects)
                    .map_err(|(f, msg)| invalid(format!("movements[{i}].{f}"), msg))
            })
            .collect::<Result<Vec<_>, _>>()?;
        if movements.is_empty() {
            return Err(invalid(
                "movements".into(),
                "the scenario has no movement".into(),
            ));
        }
        let mut start = [robot.arm(Arm::Right).home(), robot.arm(Arm::Left).home()];
        for (slot, arm, given) in [
            (0, Arm::Right, &raw.start.right_deg),
            (1, Arm::Left, &raw.start.left_deg),
        ] {
            if let Some(deg) = given {
                let field = format!("start.{}_deg", arm.key());
                start[slot] =
                    start_posture(&robot, arm, deg, &objects).map_err(|m| invalid(field, m))?;
            }
        }
        Ok(Scenario {
            start,
            name: raw.name,
            path: path.to_string(),
            robot,
            robot_source,
            settings,
            costs_final: s.costs_final.clone(),
            costs_bounce: s.costs_bounce.clone(),
            solver: SolverSpec {
                name: raw.solver.name,
                options: raw.solver.options,
            },
            objects,
            movements,
        })
    }
}

/// A start posture in degrees: 11 finite values within the arm's limits, and collision-free
/// (exact clearances of its spheres from the torso, the table and every object).
fn start_posture(
    robot: &Robot,
    arm: Arm,
    deg: &[f64],
    objects: &[SceneObject],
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
    let names = crate::kin::SPHERE_NAMES;
    let radii = model.sphere_radii();
    for (k, c) in model.sphere_centres(&q).iter().enumerate() {
        let r = radii[k];
        let torso = crate::check::torso_clearance(&robot.torso, *c, r);
        if torso < 0.0 {
            return Err(format!(
                "sphere `{}` is {:.1} mm inside the torso",
                names[k], -torso
            ));
        }
        let table = c[2] - r - robot.table_height;
        if table < 0.0 {
            return Err(format!(
                "sphere `{}` is {:.1} mm below the table top",
                names[k], -table
            ));
        }
        for o in objects {
            let d = o.shape.exact_clearance(*c, r);
            if d < 0.0 {
                return Err(format!(
                    "sphere `{}` is {:.1} mm inside object `{}`",
                    names[k], -d, o.name
                ));
            }
        }
    }
    Ok(q)
}

fn finite_positive(what: &str, v: Option<f64>) -> Result<f64, String> {
    match v {
        Some(x) if x > 0.0 && x.is_finite() => Ok(x),
        Some(x) => Err(format!("`{what}` must be positive, not {x}")),
        None => Err(format!("`{what}` is missing")),
    }
}

fn object(o: &RawObject, table: f64) -> Result<SceneObject, String> {
    let (semi, cylinder) = match o.shape.as_str() {
        "cylinder" => {
            let d = finite_positive("diameter", o.diameter)?;
            let h = finite_positive("height", o.height)?;
            ([d / 2.0, d / 2.0, h / 2.0], Some((d, h)))
        }
        "box" => {
            let s = o.size.ok_or("`size` is missing")?;
            for v in s {
                finite_positive("size", Some(v))?;
            }
            ([s[0] / 2.0, s[1] / 2.0, s[2] / 2.0], None)
        }
        "ellipsoid" => {
            let s = o.semi_axes.ok_or("`semi_axes` is missing")?;
            for v in s {
                finite_positive("semi_axes", Some(v))?;
            }
            (s, None)
        }
        other => {
            return Err(format!(
                "shape `{other}` is not one of cylinder, box, ellipsoid"
            ))
        }
    };
    let centre = match o.centre.as_slice() {
        // On the table top: the centre is half the height above it.
        [x, y] => [*x, *y, table + semi[2]],
        [x, y, z] => [*x, *y, *z],
        v => {
            return Err(format!(
                "`centre` has {} values: give [x, y] (on the table) or [x, y, z]",
                v.len()
            ))
        }
    };
    if centre
        .iter()
        .chain(&o.orientation_deg)
        .any(|v| !v.is_finite())
    {
        return Err("`centre` and `orientation_deg` must be finite".into());
    }
    Ok(SceneObject {
        name: o.name.clone(),
        shape: Ellipsoid {
            centre,
            semi_axes: semi,
            euler: o.orientation_deg.map(f64::to_radians),
        },
        cylinder,
    })
}

fn movement(m: &RawMovement, objects: &[SceneObject]) -> Result<MovementSpec, (String, String)> {
    let err = |f: &str, msg: String| (f.to_string(), msg);
    let arm = match m.arm.as_str() {
        "left" => Arm::Left,
        "right" => Arm::Right,
        other => {
            return Err(err(
                "arm",
                format!("`{other}` is neither `left` nor `right`"),
            ))
        }
    };
    let object = || -> Result<String, (String, String)> {
        let name = m
            .object
            .clone()
            .ok_or_else(|| err("object", "missing".into()))?;
        match objects.iter().find(|o| o.name == name) {
            None => Err(err("object", format!("unknown object `{name}`"))),
            Some(o) if o.cylinder.is_none() => Err(err(
                "object",
                format!("`{name}` is not a cylinder: the grip needs a diameter"),
            )),
            Some(_) => Ok(name),
        }
    };
    let to = || -> Result<[f64; 3], (String, String)> {
        match m.to.as_deref() {
            Some([x, y, z]) if [x, y, z].iter().all(|v| v.is_finite()) => Ok([*x, *y, *z]),
            Some(v) => Err(err("to", format!("needs [x, y, z], finite; got {v:?}"))),
            None => Err(err("to", "missing".into())),
        }
    };
    let kind = match m.kind.as_str() {
        "reach_to_grasp" => {
            let g = m
                .grip
                .as_ref()
                .ok_or_else(|| err("grip", "missing".into()))?;
            let x7_sign = match g.x7.as_str() {
                "up" => 1.0,
                "down" => -1.0,
                other => {
                    return Err(err(
                        "grip.x7",
                        format!("`{other}` is neither `up` nor `down`"),
                    ))
                }
            };
            if !g.offset.is_finite() {
                return Err(err("grip.offset", "must be finite".into()));
            }
            MovementKind::ReachToGrasp {
                object: object()?,
                grip: Grip {
                    offset: g.offset,
                    x7_sign,
                },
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
        other => {
            return Err(err(
                "kind",
                format!(
                "`{other}` is not one of reach_to_grasp, transport, transport_place, return_home"
            ),
            ))
        }
    };
    Ok(MovementSpec {
        name: m.name.clone(),
        arm,
        kind,
    })
}
