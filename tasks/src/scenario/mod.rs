//! Scenario files (TOML): the robot, the scene's objects, the movements, the planner settings
//! and the solver. The format is documented in the README; `scenarios/toy-vehicle.toml` is the
//! paper's task.

use crate::motion::trajectory::Timing;
use crate::scenario::settings::PlannerSettings;
use crate::scenario::settings::PoseMode;
use crate::terms::costs::CostUse;
use robot_model::{Arm, Robot, Solid, SolidKind};
use std::path::{Path, PathBuf};
use thiserror::Error;

mod raw;
pub mod scene;
pub mod semantics;
pub mod settings;
pub mod solver;
use raw::{line_col, movement, object, start_posture, RawScenario};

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
    #[error("{path}: robot file `{robot}`: {source}")]
    Robot {
        /// The scenario file.
        path: String,
        /// The robot file, resolved against the scenario's folder.
        robot: String,
        /// The robot model's error.
        source: robot_model::ModelError,
    },
}

fn arm_slot(arm: Arm) -> usize {
    match arm {
        Arm::Right => 0,
        Arm::Left => 1,
    }
}

/// A scene object.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneObject {
    /// Its name.
    pub name: String,
    /// Its shape as declared: the planner's rows and `check` measure the exact distance to
    /// it (issue 11).
    pub shape: Solid,
}

impl SceneObject {
    /// The object's axis (its local z) in W.
    pub fn axis(&self) -> [f64; 3] {
        self.shape.axis()
    }

    /// The half extents (mm) when it is a box (it can then be pinched, [`Grip::Box`]).
    pub fn box_half(&self) -> Option<[f64; 3]> {
        match self.shape.kind {
            SolidKind::Box { half } => Some(half),
            _ => None,
        }
    }

    /// Diameter and height when it is a cylinder (it can then be grasped).
    pub fn cylinder(&self) -> Option<(f64, f64)> {
        match self.shape.kind {
            SolidKind::Cylinder {
                radius,
                half_height,
            } => Some((2.0 * radius, 2.0 * half_height)),
            _ => None,
        }
    }
}

/// How a hand holds an object.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Grip {
    /// A side grasp of a cylinder: the grasp point on the axis at `offset` mm from the centre
    /// (along the axis), and the hand axis x7 along the object's axis (`up`, +1) or against it
    /// (`down`, -1); the hand may come from any side around the axis.
    Cylinder {
        /// Offset of the grasp point along the axis (mm).
        offset: f64,
        /// x7 along (+1) or against (-1) the object's axis.
        x7_sign: f64,
    },
    /// A pinch of a box across two of its opposite faces (issue 16, the bimanual grasp of a
    /// large object): the hand comes from outside `face`, its palm's z7 pointing into the box
    /// along the face's inward normal, its axis x7 along the box axis `x7`, and the fingers
    /// close across the third axis, on the two faces `depth` mm inside `face`'s edge. The
    /// grasp point is the face's centre moved `depth` inwards and `offset` mm along x7. The
    /// aperture is the box's size across the third axis.
    Box {
        /// The face the hand comes from, in the box's own frame.
        face: Face,
        /// The direction of x7, one of the box's axes along `face`.
        x7: Face,
        /// How far inside the face the fingers close (mm, > 0).
        depth: f64,
        /// The grasp point's offset along x7 from the face's centre (mm).
        offset: f64,
    },
}

impl Grip {
    /// The hand's aperture (mm) holding `obj` with this grip: a cylinder's diameter, a box's
    /// size across the pinch; `None` when the grip does not fit the object's shape.
    pub fn aperture(&self, obj: &SceneObject) -> Option<f64> {
        match self {
            Grip::Cylinder { .. } => obj.cylinder().map(|c| c.0),
            Grip::Box { face, x7, .. } => obj.box_half().map(|h| 2.0 * h[3 - face.axis - x7.axis]),
        }
    }

    /// Where the hand holds `obj` with this grip when the object's centre is at `centre` (its
    /// orientation as declared): the one place of this geometry, for the planner's pose
    /// target and the scene's reach test ([`scene`]). `None` when the grip does not fit the
    /// object's shape.
    pub fn target(&self, obj: &SceneObject, centre: [f64; 3]) -> Option<GripTarget> {
        match *self {
            Grip::Cylinder { offset, x7_sign } => {
                obj.cylinder()?;
                let axis = obj.axis();
                Some(GripTarget {
                    x_tar: std::array::from_fn(|k| centre[k] + offset * axis[k]),
                    z_tar: axis.map(|a| a * x7_sign),
                    approach: None,
                })
            }
            Grip::Box {
                face,
                x7,
                depth,
                offset,
            } => {
                let half = obj.box_half()?;
                let r = obj.shape.rotation();
                let world = |v: [f64; 3]| -> [f64; 3] {
                    std::array::from_fn(|i| r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2])
                };
                let (n, a) = (face.unit(), x7.unit());
                // The face's centre, `depth` inwards, `offset` along x7 (the box's frame).
                let local: [f64; 3] =
                    std::array::from_fn(|k| n[k] * (half[face.axis] - depth) + a[k] * offset);
                let p = world(local);
                Some(GripTarget {
                    x_tar: std::array::from_fn(|k| centre[k] + p[k]),
                    z_tar: world(a),
                    approach: Some(world(n).map(|v| -v)),
                })
            }
        }
    }
}

/// Where a grip puts the hand ([`Grip::target`]): the grasp point and the hand's axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GripTarget {
    /// X_tar: the grasp point `H + d_HO z7` (mm).
    pub x_tar: [f64; 3],
    /// z_tar: the direction of the hand axis x7 (unit).
    pub z_tar: [f64; 3],
    /// The direction of z7 (unit, orthogonal to `z_tar`) where the grip fixes it (a box's
    /// pinch comes from outside one face); `None`: a cylinder's side grasp, free about the
    /// axis.
    pub approach: Option<[f64; 3]>,
}

/// One of a box's six faces (or axis directions), in its own frame: the axis (0 = x, 1 = y,
/// 2 = z) and the side (+1 or -1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Face {
    /// The box axis.
    pub axis: usize,
    /// Its sign: +1 or -1.
    pub sign: f64,
}

impl Face {
    /// The unit vector in the box's frame.
    pub fn unit(&self) -> [f64; 3] {
        let mut v = [0.0; 3];
        v[self.axis] = self.sign;
        v
    }

    /// How the scenario writes it: `+x`, `-y`, ...
    pub fn key(&self) -> String {
        format!(
            "{}{}",
            if self.sign > 0.0 { '+' } else { '-' },
            ["x", "y", "z"][self.axis]
        )
    }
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
    /// Both arms at once (issue 16): the hand holding `object` carries it so that its centre
    /// ends at `to` while the other hand reaches for it there and grasps it with `grip`; one
    /// joint final posture problem and one joint bounce problem of both arms
    /// (`tasks::planner::both`). (A [`MovementKind::Transport`] of both arms carries an object
    /// both hands hold.)
    HandOver {
        /// The object.
        object: String,
        /// Where the hands meet: the object's final centre (mm).
        to: [f64; 3],
        /// The receiving hand's grip.
        grip: Grip,
    },
    /// Both hands reach and grasp at once (issue 16), each its own goal: two objects, or one
    /// object with both hands (a bimanual grasp, which a [`MovementKind::Transport`] of both
    /// arms then carries); one joint final posture problem and one joint bounce problem with
    /// both hands free (`tasks::planner::both`).
    ReachBoth {
        /// The right hand's goal.
        right: Goal,
        /// The left hand's goal.
        left: Goal,
    },
}

/// One hand's goal in a reach of both hands: the object and the grip on it.
#[derive(Clone, Debug, PartialEq)]
pub struct Goal {
    /// The object, by name.
    pub object: String,
    /// The grip.
    pub grip: Grip,
}

impl MovementKind {
    /// The grips the movement grasps with.
    pub fn grips(&self) -> Vec<Grip> {
        match self {
            MovementKind::ReachToGrasp { grip, .. } | MovementKind::HandOver { grip, .. } => {
                vec![*grip]
            }
            MovementKind::ReachBoth { right, left } => vec![right.grip, left.grip],
            MovementKind::Transport { .. }
            | MovementKind::TransportPlace { .. }
            | MovementKind::ReturnHome => vec![],
        }
    }
}

/// The roles of the two hands in a movement of both arms (issue 16): symmetric (the default:
/// both arms' cost terms with their weights), or a leading hand whose terms weigh
/// `lead_weight` times more, and the weight of the arrival synchrony term (0: none).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Roles {
    /// The leading hand, if any.
    pub lead: Option<Arm>,
    /// Factor on the leading hand's cost terms (> 0; 1 without a lead).
    pub lead_weight: f64,
    /// Weight of `arrival_synchrony` in the joint bounce problem (>= 0).
    pub synchrony: f64,
}

impl Roles {
    /// The factor on `arm`'s cost terms: `lead_weight` for the leading hand, else 1.
    pub fn factor(&self, arm: Arm) -> f64 {
        if self.lead == Some(arm) {
            self.lead_weight
        } else {
            1.0
        }
    }
}

impl Default for Roles {
    /// Symmetric, without the synchrony term.
    fn default() -> Self {
        Self {
            lead: None,
            lead_weight: 1.0,
            synchrony: 0.0,
        }
    }
}

/// One movement of the sequence.
#[derive(Clone, Debug, PartialEq)]
pub struct MovementSpec {
    /// Its name.
    pub name: String,
    /// The moving arm; `None`: both arms (`arm = "both"`).
    pub arm: Option<Arm>,
    /// What it does.
    pub kind: MovementKind,
    /// The roles of the hands in a movement of both arms (symmetric for one arm).
    pub roles: Roles,
}

/// The solver and the options of each solver (issue 12, item 8).
#[derive(Clone, Debug, PartialEq)]
pub struct SolverSpec {
    /// `ipopt`, `ipopt-lbfgs`, `slsqp`, ...
    pub name: String,
    /// The options of the named solver, as written (its section, or the legacy
    /// `[solver.options]`).
    pub options: toml::Table,
    /// Options per solver name (`[solver.ipopt]`, `[solver.sqp]`, ...), the named solver's
    /// included; a solver without a section runs with its defaults.
    pub sections: std::collections::BTreeMap<String, toml::Table>,
}

/// Reads the `[solver]` table: `name`, the legacy `[solver.options]` (the named solver's),
/// and a section per solver name; each section is checked by building its solver. Errors are
/// (field, message).
fn solver_spec(t: &toml::Table) -> Result<SolverSpec, (String, String)> {
    let known = backends::SOLVER_NAMES.join(", ");
    let mut name = raw::default_solver();
    let mut legacy = None;
    let mut sections = std::collections::BTreeMap::new();
    for (k, v) in t {
        match (k.as_str(), v) {
            ("name", toml::Value::String(s)) => name = s.clone(),
            ("name", _) => return Err(("solver.name".into(), "expects a string".into())),
            ("options", toml::Value::Table(o)) => legacy = Some(o.clone()),
            (n, toml::Value::Table(o)) if backends::SOLVER_NAMES.contains(&n) => {
                sections.insert(n.to_string(), o.clone());
            }
            (n, _) if n == "options" || backends::SOLVER_NAMES.contains(&n) => {
                return Err((format!("solver.{n}"), "expects a table of options".into()))
            }
            (n, _) => {
                return Err((
                    format!("solver.{n}"),
                    format!(
                        "unknown key: expected `name`, `options` or a solver's section ({known})"
                    ),
                ))
            }
        }
    }
    if backends::solver_by_name(&name).is_none() {
        return Err((
            "solver.name".into(),
            format!("unknown solver `{name}` (known: {known})"),
        ));
    }
    if let Some(o) = legacy {
        if sections.contains_key(&name) {
            return Err((
                "solver.options".into(),
                format!("`[solver.options]` and `[solver.{name}]` both give the options of `{name}`: keep one"),
            ));
        }
        sections.insert(name.clone(), o);
    }
    let mut spec = SolverSpec {
        options: sections.get(&name).cloned().unwrap_or_default(),
        name,
        sections,
    };
    let names: Vec<String> = spec.sections.keys().cloned().collect();
    for n in names {
        let solver = match crate::scenario::solver::build_solver(&spec, Some(&n)) {
            Ok(s) => s,
            Err(e) => {
                let field = match &e {
                    crate::scenario::solver::SetupError::Option { option, .. } => {
                        format!("solver.{n}.{option}")
                    }
                    _ => format!("solver.{n}"),
                };
                return Err((field, e.to_string()));
            }
        };
        // Ipopt knows its options only when a solve starts: one tiny solve tells, so that a
        // wrong option is an error of this file, not an unsolved problem (issue 12, item 10).
        if n.starts_with("ipopt") && solver.available().is_available() {
            if let Err((option, message)) = crate::scenario::solver::probe_options(solver.as_ref())
            {
                // Refused as a set: find the option that is refused on its own.
                let option = option.or_else(|| {
                    spec.sections[&n].iter().find_map(|(k, v)| {
                        let mut one = spec.clone();
                        one.sections
                            .insert(n.clone(), toml::Table::from_iter([(k.clone(), v.clone())]));
                        let s = crate::scenario::solver::build_solver(&one, Some(&n)).ok()?;
                        crate::scenario::solver::probe_options(s.as_ref())
                            .is_err()
                            .then(|| k.clone())
                    })
                });
                let field =
                    option.map_or_else(|| format!("solver.{n}"), |o| format!("solver.{n}.{o}"));
                return Err((field, message));
            }
        }
    }
    spec.options = spec.sections.get(&spec.name).cloned().unwrap_or_default();
    Ok(spec)
}

/// A validated scenario.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// Its name.
    pub name: String,
    /// Where it came from (for messages; the plan names it as its scenario file).
    pub path: String,
    /// SHA-256 of the scenario's text ([`crate::files::sha256_hex`]): the plan pins it.
    pub sha256: String,
    /// The robot.
    pub robot: Robot,
    /// The robot file, resolved against the scenario's folder (`builtin:aros` for the shipped
    /// one).
    pub robot_source: String,
    /// SHA-256 of the robot description's text ([`crate::files::sha256_hex`]).
    pub robot_sha256: String,
    /// Planner settings.
    pub settings: PlannerSettings,
    /// Cost terms of the final posture problems, with their weights, then their extra rows
    /// (`[[rows.final]]`, [`CostUse::row`]).
    pub costs_final: Vec<CostUse>,
    /// Cost terms of the bounce posture problems, then their extra rows (`[[rows.bounce]]`).
    pub costs_bounce: Vec<CostUse>,
    /// `[parameters]`: the named constants of the cost expressions.
    pub parameters: std::collections::BTreeMap<String, f64>,
    /// The solver.
    pub solver: SolverSpec,
    /// The scene at the start.
    pub objects: Vec<SceneObject>,
    /// The movements.
    pub movements: Vec<MovementSpec>,
    /// Start postures (rad) of the right and the left arm.
    pub start: [[f64; robot_model::N_JOINTS]; 2],
}

impl Scenario {
    /// Reads and validates a scenario file. A relative robot path is relative to the file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        let path = path.as_ref();
        let text =
            crate::files::read_bounded(path, crate::files::SCENARIO_FILE_LIMIT, "a scenario")
                .map_err(|source| ScenarioError::Io {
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
        let (robot, robot_source, robot_sha256) = if raw.robot == "builtin:aros" {
            (
                Robot::aros(),
                raw.robot.clone(),
                crate::files::sha256_hex(robot_model::AROS_TOML.as_bytes()),
            )
        } else {
            let p = dir.map_or_else(|| PathBuf::from(&raw.robot), |d| d.join(&raw.robot));
            let robot_err = |source| ScenarioError::Robot {
                path: path.to_string(),
                robot: p.display().to_string(),
                source,
            };
            let text =
                crate::files::read_bounded(&p, crate::files::ROBOT_FILE_LIMIT, "a robot file")
                    .map_err(|e| {
                        robot_err(robot_model::ModelError::Io {
                            path: p.display().to_string(),
                            message: e.to_string(),
                        })
                    })?;
            let robot = Robot::from_toml_str(&text).map_err(robot_err)?;
            (
                robot,
                p.display().to_string(),
                crate::files::sha256_hex(text.as_bytes()),
            )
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
            working_set: s.working_set,
            bounce_starts: s.bounce_starts,
            start_spread: s.start_spread,
        };
        settings.validate().map_err(|e| match e {
            crate::PlanError::Setting {
                field,
                value,
                expected,
            } => invalid(
                format!("settings.{field}"),
                format!("is {value}, expected {expected}"),
            ),
            e => invalid("settings".into(), e.to_string()),
        })?;
        let solver = solver_spec(&raw.solver).map_err(|(f, m)| invalid(f, m))?;
        let objects = raw
            .objects
            .iter()
            .enumerate()
            .map(|(i, o)| {
                object(o, robot.table_height)
                    .map_err(|(f, m)| invalid(format!("objects[{i}].{f}"), m))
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
        let (costs_final, costs_bounce) =
            cost_terms(&raw, &robot, &objects, &settings, path).map_err(|(f, m)| invalid(f, m))?;
        let movements = raw
            .movements
            .iter()
            .enumerate()
            .map(|(i, m)| {
                movement(m, &objects, &robot)
                    .map_err(|(f, msg)| invalid(format!("movements[{i}].{f}"), msg))
            })
            .collect::<Result<Vec<_>, _>>()?;
        if movements.is_empty() {
            return Err(invalid(
                "movements".into(),
                "the scenario has no movement".into(),
            ));
        }
        // The size of the problems, estimated before any is built (issue 12, item 9); a
        // held box has more spheres than a held cylinder.
        let carried = if movements
            .iter()
            .any(|m| m.kind.grips().iter().any(|g| matches!(g, Grip::Box { .. })))
        {
            crate::scenario::semantics::BOX_SPHERES
        } else {
            crate::terms::expr::MAX_OBJECT_SPHERES
        };
        let memory =
            crate::scenario::settings::memory_estimate(settings.n_t, objects.len(), carried);
        if memory > crate::scenario::settings::MEMORY_BOUND {
            let gib = |b: f64| b / (1024.0 * 1024.0 * 1024.0);
            return Err(invalid(
                "settings.n_t".into(),
                format!(
                    "is {} with {} objects: the bounce problems would have up to {} rows and need about {:.1} GiB, above the bound of {:.0} GiB (README, \"Bad input\"); lower n_t or use fewer objects",
                    settings.n_t,
                    objects.len(),
                    crate::scenario::settings::bounce_rows_bound_with(settings.n_t, objects.len(), carried),
                    gib(memory),
                    gib(crate::scenario::settings::MEMORY_BOUND)
                ),
            ));
        }
        let mut start = [robot.arm(Arm::Right).home(), robot.arm(Arm::Left).home()];
        for (slot, arm, given) in [
            (0, Arm::Right, &raw.start.right_deg),
            (1, Arm::Left, &raw.start.left_deg),
        ] {
            if let Some(deg) = given {
                let field = format!("start.{}_deg", arm.key());
                start[slot] = start_posture(&robot, arm, deg).map_err(|m| invalid(field, m))?;
            }
        }
        // Both start postures, given or home, free of collision with the torso, the table, every
        // object and the other arm (issue 12, item 2).
        let obstacles: Vec<(String, Solid)> = objects
            .iter()
            .map(|o| (o.name.clone(), o.shape.clone()))
            .collect();
        let spheres = [Arm::Right, Arm::Left]
            .map(|arm| robot_model::rest::rest_spheres(robot.arm(arm), &start[arm_slot(arm)], &[]));
        for (arm, given) in [
            (Arm::Right, raw.start.right_deg.is_some()),
            (Arm::Left, raw.start.left_deg.is_some()),
        ] {
            let k = arm_slot(arm);
            if let Some(p) = robot_model::rest::deepest_penetration(
                &robot.torso,
                robot.table_height,
                &spheres[k],
                &obstacles,
                &spheres[1 - k],
            ) {
                let (field, posture) = if given {
                    (format!("start.{}_deg", arm.key()), "start posture")
                } else {
                    ("start".to_string(), "home posture (the default start)")
                };
                return Err(invalid(
                    field,
                    format!(
                        "the {} arm's {posture}: sphere `{}` is {:.1} mm inside {}",
                        arm.key(),
                        p.sphere,
                        p.depth,
                        p.obstacle
                    ),
                ));
            }
        }
        let sc = Scenario {
            start,
            name: raw.name,
            path: path.to_string(),
            sha256: crate::files::sha256_hex(text.as_bytes()),
            robot,
            robot_source,
            robot_sha256,
            settings,
            costs_final,
            costs_bounce,
            parameters: raw.parameters,
            solver,
            objects,
            movements,
        };
        // The scene as a whole (issue 24, item 5): objects overlapping, a destination inside
        // an object, a grasp out of reach, refused before anything is solved.
        scene::screen(&sc).map_err(|(f, m)| invalid(f, m))?;
        Ok(sc)
    }
}

/// The cost terms of both kinds of problem (`crate::terms::costs::load`), then their extra rows
/// (`[[rows.*]]`), errors as `(field, message)`.
fn cost_terms(
    raw: &RawScenario,
    robot: &Robot,
    objects: &[SceneObject],
    settings: &PlannerSettings,
    path: &str,
) -> Result<(Vec<CostUse>, Vec<CostUse>), (String, String)> {
    use crate::terms::costs::load::{check_parameters, resolve, resolve_rows, LoadEnv};
    use crate::terms::expr::ProblemKind;
    check_parameters(&raw.parameters)?;
    let env = LoadEnv {
        path,
        robot,
        parameters: &raw.parameters,
        objects: objects
            .iter()
            .map(|o| (o.name.clone(), o.shape.centre))
            .collect(),
        n_t: settings.n_t,
        td: settings.timing.td,
        tb: settings.timing.tb,
    };
    let s = &raw.settings;
    let mut fin = resolve(
        &env,
        ProblemKind::Final,
        s.costs_final.as_deref(),
        &raw.costs.final_terms,
    )?;
    let mut bounce = resolve(
        &env,
        ProblemKind::Bounce,
        s.costs_bounce.as_deref(),
        &raw.costs.bounce,
    )?;
    let rows = resolve_rows(&env, ProblemKind::Final, &raw.rows.final_rows, &fin)?;
    fin.extend(rows);
    let rows = resolve_rows(&env, ProblemKind::Bounce, &raw.rows.bounce, &bounce)?;
    bounce.extend(rows);
    Ok((fin, bounce))
}
