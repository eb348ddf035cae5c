//! The plan viewer (issue 15): one self-contained HTML file that shows a plan in 3D and
//! animates it in a browser, from `file://`, with no network access.
//!
//! Everything is computed here, in Rust, with the robot model: at every sample of the plan
//! (`movements[].times`, `right`, `left`) both arms' frame origins 0..7, the finger frame
//! origins k,8..k,11, the palm's axes, the 15 sphere centres, the pose and spheres of every
//! object in a hand, and the smallest clearance of the moving arm with the sphere and the
//! obstacle it is between (the rules of [`crate::verify`], at the plan's samples); per movement
//! the bounce postures (ghosts), the targets and the objects' poses. The page receives this as
//! JSON data ([`ViewData`]) and only draws it: it does no kinematics. Between two samples of a
//! movement it interpolates the drawn positions linearly (display only); the clearance shown is
//! the nearest sample's.
//!
//! The page is [`render_html`]: the data, the viewer script `tasks/assets/view.js` (this
//! project's), its style `tasks/assets/view.css`, and the vendored three.js bundle
//! `tasks/assets/three.bundle.min.js` (npm `three` [`THREE_VERSION`] with its OrbitControls,
//! bundled by esbuild with `scripts/vendor-three.sh`; MIT licence in
//! `tasks/assets/three.LICENSE`), all inlined.
//!
//! Object shapes: `plan.json` records each object as declared (`scene[].shape`,
//! `half_extents`: issue 11), and objects are drawn as such. With the scenario
//! ([`Shapes::from_scenario_file`]; `bimanual plan` passes it, `bimanual view --scenario`) the
//! declared shapes are also checked against the plan's.

use crate::motion::kin::SPHERE_NAMES;
use crate::plan::Plan;
use crate::verify::{parse_plan, Carried, Geometry, MalformedPlan};
use robot_model::{Arm, ArmModel, Frame, Robot, N_JOINTS};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The vendored three.js bundle (three.js and OrbitControls as the global `THREE`).
pub const THREE_BUNDLE: &str = include_str!("../../assets/three.bundle.min.js");
/// three.js's licence, kept beside the bundle.
pub const THREE_LICENSE: &str = include_str!("../../assets/three.LICENSE");
/// The npm version of three.js in [`THREE_BUNDLE`] (pinned in `scripts/vendor-three.sh`).
pub const THREE_VERSION: &str = "0.187.0";
/// The viewer script.
const VIEW_JS: &str = include_str!("../../assets/view.js");
/// The viewer's style.
const VIEW_CSS: &str = include_str!("../../assets/view.css");
/// The schema of the page's data.
pub const VIEW_SCHEMA: &str = "bimanual-view/1";
/// The file name `bimanual view` writes beside the plan, and `bimanual plan` into its folder.
pub use crate::plan::file::VIEW_FILE;

/// Why a view could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    /// The plan cannot be drawn (a field of the wrong length, a non-finite number, ...).
    #[error("plan file `{path}`: {source}")]
    Malformed {
        /// The plan file (or what names the plan).
        path: String,
        /// What is wrong.
        source: MalformedPlan,
    },
    /// The scenario file cannot be read or does not match the plan.
    #[error("scenario `{path}`: {message}")]
    Scenario {
        /// The scenario file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// Writing the page failed.
    #[error("cannot write `{path}`: {source}")]
    Io {
        /// The page.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
}

/// A declared object shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ShapeKind {
    /// A cylinder along the object's z axis.
    Cylinder,
    /// A box.
    Box,
    /// An ellipsoid.
    Ellipsoid,
}

/// The declared shapes of objects, by name, with the semi-axes of their ellipsoid.
#[derive(Clone, Debug, Default)]
pub struct Shapes {
    /// Where they come from (the scenario file), for messages and the page.
    pub source: Option<PathBuf>,
    by_name: BTreeMap<String, (ShapeKind, [f64; 3])>,
}

#[derive(Deserialize)]
struct RawScenarioObjects {
    #[serde(default)]
    objects: Vec<RawObject>,
}

#[derive(Deserialize)]
struct RawObject {
    name: String,
    shape: String,
    diameter: Option<f64>,
    height: Option<f64>,
    size: Option<[f64; 3]>,
    semi_axes: Option<[f64; 3]>,
}

impl Shapes {
    /// No declared shape: every object is drawn as the plan's ellipsoid.
    pub fn none() -> Self {
        Self::default()
    }

    /// The shapes of a scenario file's `[[objects]]` (only `name`, `shape` and the sizes are
    /// read; the rest of the file is `bimanual plan`'s business).
    pub fn from_scenario_file(path: &Path) -> Result<Self, ViewError> {
        let err = |message: String| ViewError::Scenario {
            path: path.to_path_buf(),
            message,
        };
        let text =
            crate::files::read_bounded(path, crate::files::SCENARIO_FILE_LIMIT, "a scenario")
                .map_err(|e| err(e.to_string()))?;
        let raw: RawScenarioObjects = toml::from_str(&text).map_err(|e| err(e.to_string()))?;
        let mut by_name = BTreeMap::new();
        for (i, o) in raw.objects.iter().enumerate() {
            let bad = |what: &str| err(format!("objects[{i}] (`{}`): {what}", o.name));
            // The semi-axes of the planner's ellipsoid (tasks/src/scenario/raw.rs, `object`).
            let (kind, semi) = match (o.shape.as_str(), o.diameter, o.height, o.size, o.semi_axes) {
                ("cylinder", Some(d), Some(h), _, _) => {
                    (ShapeKind::Cylinder, [d / 2.0, d / 2.0, h / 2.0])
                }
                ("box", _, _, Some(s), _) => (ShapeKind::Box, [s[0] / 2.0, s[1] / 2.0, s[2] / 2.0]),
                ("ellipsoid", _, _, _, Some(s)) => (ShapeKind::Ellipsoid, s),
                ("cylinder" | "box" | "ellipsoid", ..) => return Err(bad("a size is missing")),
                (other, ..) => return Err(bad(&format!("unknown shape `{other}`"))),
            };
            by_name.insert(o.name.clone(), (kind, semi));
        }
        Ok(Self {
            source: Some(path.to_path_buf()),
            by_name,
        })
    }
}

/// Positions are rounded to 1 / POSITION_SCALE mm in the page (0.01 mm).
const POSITION_SCALE: f64 = 100.0;
/// Directions (unit vectors) are rounded to 1 / DIRECTION_SCALE.
const DIRECTION_SCALE: f64 = 1e5;

fn rp(v: [f64; 3]) -> [f64; 3] {
    v.map(|x| (x * POSITION_SCALE).round() / POSITION_SCALE)
}

fn rd(v: [f64; 3]) -> [f64; 3] {
    v.map(|x| (x * DIRECTION_SCALE).round() / DIRECTION_SCALE)
}

/// The data written into the page (schema [`VIEW_SCHEMA`]); mm, s.
#[derive(Clone, Debug, Serialize)]
pub struct ViewData {
    /// Always [`VIEW_SCHEMA`].
    pub schema: &'static str,
    /// The scenario's name.
    pub scenario: String,
    /// What names the plan (its file).
    pub plan_file: String,
    /// The plan's robot and solver.
    pub robot: String,
    /// The plan's solver.
    pub solver: String,
    /// N_T of the plan.
    pub n_t: usize,
    /// The three.js version of the page.
    pub three_version: &'static str,
    /// Where the object shapes come from: the scenario file, or `null` (the plan's
    /// ellipsoids).
    pub shapes_from: Option<String>,
    /// The whole sequence's duration (s): the movements' durations summed.
    pub duration: f64,
    /// The table top: height and extent drawn (x, y ranges).
    pub table: TableView,
    /// The torso's elliptic cylinder.
    pub torso: TorsoView,
    /// Names of the 15 spheres of an arm.
    pub sphere_names: Vec<&'static str>,
    /// Sphere radii of the right and the left arm.
    pub radii: [Vec<f64>; 2],
    /// Every object that appears in the plan.
    pub objects: Vec<ObjectView>,
    /// The movements.
    pub movements: Vec<MovementView>,
    /// Every sample of every movement, in order.
    pub frames: Vec<FrameView>,
}

/// The table as drawn.
#[derive(Clone, Debug, Serialize)]
pub struct TableView {
    /// Its top's z (mm), the plan's `table_height`.
    pub height: f64,
    /// x range drawn.
    pub x: [f64; 2],
    /// y range drawn.
    pub y: [f64; 2],
}

/// The torso as drawn.
#[derive(Clone, Debug, Serialize)]
pub struct TorsoView {
    /// Axis (x, y).
    pub centre: [f64; 2],
    /// Semi-axes.
    pub semi_axes: [f64; 2],
    /// z range drawn (the model has no height: from below the table top to above the
    /// shoulders).
    pub z: [f64; 2],
}

/// An object.
#[derive(Clone, Debug, Serialize)]
pub struct ObjectView {
    /// Its name.
    pub name: String,
    /// The shape drawn.
    pub shape: ShapeKind,
    /// The semi-axes of its ellipsoid (the shape's half sizes).
    pub semi_axes: [f64; 3],
    /// Its colour (`#rrggbb`).
    pub colour: String,
    /// The most spheres it has when held (0 if never held).
    pub spheres: usize,
    /// Their radius.
    pub sphere_radius: f64,
}

/// A pose: centre and the columns of the rotation (the object's x, y, z axes in W).
#[derive(Clone, Debug, Serialize)]
pub struct Pose {
    /// Centre (mm).
    pub c: [f64; 3],
    /// x, y, z axes.
    pub r: [[f64; 3]; 3],
}

/// An object placed during a movement.
#[derive(Clone, Debug, Serialize)]
pub struct Placed {
    /// Index in [`ViewData::objects`].
    pub object: usize,
    /// Its pose.
    pub pose: Pose,
    /// Its exemption in the movement, if any (`grasped`, `support`).
    pub exempt: Option<String>,
}

/// A target of a segment.
#[derive(Clone, Debug, Serialize)]
pub struct TargetView {
    /// The segment (0-based).
    pub segment: usize,
    /// `x_tar` (mm).
    pub x_tar: [f64; 3],
    /// `z_tar` (unit).
    pub z_tar: [f64; 3],
}

/// One problem's line in the movement list.
#[derive(Clone, Debug, Serialize)]
pub struct ProblemLine {
    /// Name.
    pub name: String,
    /// Objective.
    pub objective: f64,
    /// Status.
    pub status: String,
}

/// A movement.
#[derive(Clone, Debug, Serialize)]
pub struct MovementView {
    /// Its index in the plan (1-based).
    pub index: usize,
    /// Name.
    pub name: String,
    /// Kind.
    pub kind: String,
    /// The moving arm.
    pub arm: String,
    /// The object it is about.
    pub object: Option<String>,
    /// Start in the sequence (s).
    pub t0: f64,
    /// Duration (s).
    pub duration: f64,
    /// Its first frame in [`ViewData::frames`].
    pub first_frame: usize,
    /// Its number of frames (the plan's samples).
    pub frame_count: usize,
    /// The plan's hand path (palm point H at each sample).
    pub hand_path: Vec<[f64; 3]>,
    /// The second hand's path in a movement of both arms (issue 16); empty otherwise.
    pub second_hand_path: Vec<[f64; 3]>,
    /// The moving arm at each bounce posture.
    pub ghosts: Vec<ArmView>,
    /// The targets.
    pub targets: Vec<TargetView>,
    /// The objects standing in the scene during the movement.
    pub scene: Vec<Placed>,
    /// Its problems.
    pub problems: Vec<ProblemLine>,
    /// The smallest clearance over its samples.
    pub min_clearance: Option<ClearanceView>,
}

/// One arm at one posture.
#[derive(Clone, Debug, Serialize)]
pub struct ArmView {
    /// Origins of frames 0..7 (base, shoulder S = 1, elbow E = 3, wrist W = 5, palm H = 7).
    pub chain: [[f64; 3]; 8],
    /// Origins of the finger frames k,8..k,11 (the last one is the fingertip).
    pub fingers: [[[f64; 3]; 4]; 3],
    /// The palm's axes x7, y7, z7.
    pub palm: [[f64; 3]; 3],
    /// The 15 sphere centres.
    pub spheres: Vec<[f64; 3]>,
}

/// An object in a hand at one sample.
#[derive(Clone, Debug, Serialize)]
pub struct HeldView {
    /// Index in [`ViewData::objects`].
    pub object: usize,
    /// The hand (`left`, `right`).
    pub arm: String,
    /// Its pose (the axis is z).
    pub pose: Pose,
    /// Its sphere centres.
    pub spheres: Vec<[f64; 3]>,
}

/// The smallest clearance at one sample.
#[derive(Clone, Debug, Serialize)]
pub struct ClearanceView {
    /// Clearance (mm), negative for a penetration.
    pub value: f64,
    /// The sphere (`left.f1_tip`, `magenta_column#2`).
    pub sphere: String,
    /// The obstacle (`torso`, `table`, an object, `right.elbow`).
    pub obstacle: String,
    /// The point of the sphere's surface towards the obstacle.
    pub a: [f64; 3],
    /// The obstacle's closest point.
    pub b: [f64; 3],
    /// Time of the sample in the sequence (s).
    pub t: f64,
}

/// One sample.
#[derive(Clone, Debug, Serialize)]
pub struct FrameView {
    /// Time in the sequence (s).
    pub t: f64,
    /// The movement (0-based position in [`ViewData::movements`]).
    pub m: usize,
    /// The right and the left arm.
    pub arms: [ArmView; 2],
    /// Objects in a hand.
    pub held: Vec<HeldView>,
    /// The moving arm's smallest clearance.
    pub clearance: Option<ClearanceView>,
}

fn bad(field: String, problem: impl Into<String>) -> MalformedPlan {
    MalformedPlan {
        field,
        problem: problem.into(),
    }
}

fn posture(field: &str, v: &[f64]) -> Result<[f64; N_JOINTS], MalformedPlan> {
    if v.len() != N_JOINTS {
        return Err(bad(
            field.to_string(),
            format!("has {} values, expected {N_JOINTS}", v.len()),
        ));
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(bad(format!("{field}[{i}]"), "is not a finite number"));
    }
    Ok(std::array::from_fn(|j| v[j]))
}

fn arm_view(model: &ArmModel, q: &[f64; N_JOINTS]) -> ArmView {
    let pose = model.forward(q);
    let f7 = &pose.frames[7];
    ArmView {
        chain: std::array::from_fn(|i| rp(pose.frames[i].p)),
        fingers: std::array::from_fn(|k| std::array::from_fn(|j| rp(pose.fingers[k][j].p))),
        palm: [rd(f7.x), rd(f7.y), rd(f7.z)],
        spheres: pose.spheres.iter().map(|s| rp(*s)).collect(),
    }
}

fn columns(r: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    std::array::from_fn(|j| rd([r[0][j], r[1][j], r[2][j]]))
}

/// The pose of a held object in frame 7: its declared solid's centre and axes (the plan's
/// `carried.cylinder` or `carried.box`).
fn held_local(c: &Carried) -> ([f64; 3], [[f64; 3]; 3]) {
    let r = &c.solid.rotation;
    (
        c.solid.centre,
        std::array::from_fn(|j| [r[0][j], r[1][j], r[2][j]]),
    )
}

fn held_view(object: usize, arm: Arm, f7: &Frame<f64>, c: &Carried) -> HeldView {
    let (centre, axes) = held_local(c);
    HeldView {
        object,
        arm: arm.key().to_string(),
        pose: Pose {
            c: rp(f7.apply_f64(centre)),
            r: axes.map(|a| rd(f7.rotate_f64(a))),
        },
        spheres: c.local.iter().map(|p| rp(f7.apply_f64(*p))).collect(),
    }
}

/// Colours for object names that name one (the toy-vehicle's columns), else a palette of muted
/// tones; none has the hue of the moving arm (`#00a0d8` in `view.js`) with its saturation.
fn colour_of(name: &str, i: usize) -> String {
    const NAMED: [(&str, &str); 12] = [
        ("magenta", "#c83cc8"),
        ("red", "#d62728"),
        ("green", "#2ca02c"),
        ("blue", "#2a4fd0"),
        ("yellow", "#d8c81e"),
        ("cyan", "#17cfc0"),
        ("purple", "#7e4fb8"),
        ("pink", "#e87fb8"),
        ("brown", "#7a4b3a"),
        ("black", "#333333"),
        ("white", "#eeeeee"),
        ("grey", "#8f8f8f"),
    ];
    const PALETTE: [&str; 6] = [
        "#8aa6a3", "#9b8fb5", "#a3b18a", "#7d8fa3", "#b58fa0", "#95a5b5",
    ];
    let lower = name.to_lowercase();
    NAMED
        .iter()
        .find(|(w, _)| lower.contains(w))
        .map_or(PALETTE[i % PALETTE.len()], |(_, c)| c)
        .to_string()
}

/// The smallest clearance of the moving arm and what it carries at posture `q` (a held object
/// as its cylinder), by [`crate::verify`]'s pairs and exemptions (`check::Geometry`): the
/// object being grasped or released is left out (`check` measures it against its contact
/// schedule), so are a support for the held object and the idle hand's object in a hand-over.
fn clearance(geometry: &Geometry, q: &[f64; N_JOINTS], t: f64) -> Option<ClearanceView> {
    let mut best: Option<ClearanceView> = None;
    geometry.moving_pairs(q, true, &mut |p| {
        if best.as_ref().is_none_or(|x| p.clearance < x.value) {
            best = Some(ClearanceView {
                value: p.clearance,
                sphere: p.body,
                obstacle: p.obstacle,
                a: rp(p.a),
                b: rp(p.b),
                t,
            });
        }
    });
    best
}

fn other(arm: Arm) -> Arm {
    match arm {
        Arm::Left => Arm::Right,
        Arm::Right => Arm::Left,
    }
}

/// Computes the page's data for `plan`, drawn with `robot` (the plan's) and the declared
/// `shapes`; `plan_file` names the plan in the page and in errors.
pub fn view_data(
    plan: &Plan,
    robot: &Robot,
    shapes: &Shapes,
    plan_file: &str,
) -> Result<ViewData, ViewError> {
    let malformed = |source: MalformedPlan| ViewError::Malformed {
        path: plan_file.to_string(),
        source,
    };
    if plan.movements.is_empty() {
        return Err(malformed(bad(
            "movements".into(),
            "is empty: nothing to show",
        )));
    }
    let movs = parse_plan(plan).map_err(malformed)?;
    // Every object of the plan, in order of appearance, with the semi-axes of its ellipsoid.
    let mut objects: Vec<ObjectView> = Vec::new();
    let mut index: BTreeMap<String, usize> = BTreeMap::new();
    let all_scenes = std::iter::once(&plan.scene).chain(plan.movements.iter().map(|m| &m.scene));
    for o in all_scenes.flatten() {
        if !index.contains_key(&o.name) {
            index.insert(o.name.clone(), objects.len());
            objects.push(ObjectView {
                name: o.name.clone(),
                shape: match o.shape.as_str() {
                    "cylinder" => ShapeKind::Cylinder,
                    "box" => ShapeKind::Box,
                    _ => ShapeKind::Ellipsoid,
                },
                semi_axes: o.half_extents,
                colour: colour_of(&o.name, objects.len()),
                spheres: 0,
                sphere_radius: 0.0,
            });
        }
    }
    for mov in &movs {
        for c in mov.carried.iter().chain(mov.idle_carried.iter()) {
            let k = *index.entry(c.name.clone()).or_insert_with(|| {
                // Held throughout the plan: its solid as the plan records it (`cylinder`,
                // `box`).
                let (shape, semi_axes) = match c.solid.kind {
                    robot_model::SolidKind::Box { half } => (ShapeKind::Box, half),
                    kind => (ShapeKind::Cylinder, kind.half_extents()),
                };
                objects.push(ObjectView {
                    name: c.name.clone(),
                    shape,
                    semi_axes,
                    colour: colour_of(&c.name, objects.len()),
                    spheres: 0,
                    sphere_radius: 0.0,
                });
                objects.len() - 1
            });
            objects[k].spheres = objects[k].spheres.max(c.local.len());
            objects[k].sphere_radius = c.radius;
        }
    }
    for o in objects.iter_mut() {
        if let Some((kind, semi)) = shapes.by_name.get(&o.name) {
            let close = (0..3).all(|i| (semi[i] - o.semi_axes[i]).abs() <= 1e-6 * semi[i].max(1.0));
            if !close {
                return Err(ViewError::Scenario {
                    path: shapes.source.clone().unwrap_or_default(),
                    message: format!(
                        "does not match the plan `{plan_file}`: object `{}` has semi-axes {:?} \
                         there and {:?} in the plan",
                        o.name, semi, o.semi_axes
                    ),
                });
            }
            o.shape = *kind;
        }
    }

    let mut frames = Vec::new();
    let mut movements = Vec::new();
    let mut t_seq = 0.0;
    for (k, (mov, raw)) in movs.iter().zip(&plan.movements).enumerate() {
        let f = format!("movements[{k}]");
        let n = raw.times.len();
        if n == 0 {
            return Err(malformed(bad(format!("{f}.times"), "is empty")));
        }
        for (field, len) in [
            ("right", raw.right.len()),
            ("left", raw.left.len()),
            ("hand_path", raw.hand_path.len()),
        ] {
            if len != n {
                return Err(malformed(bad(
                    format!("{f}.{field}"),
                    format!("has {len} samples, `times` has {n}"),
                )));
            }
        }
        let (_, span) = mov.span();
        let mut prev = f64::NEG_INFINITY;
        for (i, &t) in raw.times.iter().enumerate() {
            if !t.is_finite() || t < prev {
                return Err(malformed(bad(
                    format!("{f}.times[{i}]"),
                    "is not finite or is before the previous sample",
                )));
            }
            prev = t;
        }
        for (i, p) in raw.hand_path.iter().enumerate() {
            if p.iter().any(|x| !x.is_finite()) {
                return Err(malformed(bad(
                    format!("{f}.hand_path[{i}]"),
                    "is not finite",
                )));
            }
        }
        let duration = span.max(raw.times[n - 1]);
        let first_frame = frames.len();
        let mut min_clearance: Option<ClearanceView> = None;
        let mut geometry = Geometry::new(mov, robot, plan.table_height);
        for i in 0..n {
            let right = posture(&format!("{f}.right[{i}]"), &raw.right[i]).map_err(malformed)?;
            let left = posture(&format!("{f}.left[{i}]"), &raw.left[i]).map_err(malformed)?;
            let t = raw.times[i];
            let (q, q_other) = if mov.arm == Arm::Right {
                (right, left)
            } else {
                (left, right)
            };
            // In a movement of both arms the other arm moves too (issue 16).
            if mov.second.is_some() {
                geometry = Geometry::at(mov, robot, plan.table_height, &q_other);
            }
            let c = clearance(&geometry, &q, t_seq + t);
            if let Some(c) = &c {
                if min_clearance.as_ref().is_none_or(|m| c.value < m.value) {
                    min_clearance = Some(c.clone());
                }
            }
            let rpose = robot.right.forward(&right);
            let lpose = robot.left.forward(&left);
            let mut held = Vec::new();
            for (c, arm) in [(&mov.carried, mov.arm), (&mov.idle_carried, other(mov.arm))] {
                if let Some(c) = c {
                    let f7 = if arm == Arm::Right {
                        &rpose.frames[7]
                    } else {
                        &lpose.frames[7]
                    };
                    held.push(held_view(index[&c.name], arm, f7, c));
                }
            }
            frames.push(FrameView {
                t: t_seq + t,
                m: k,
                arms: [arm_view(&robot.right, &right), arm_view(&robot.left, &left)],
                held,
                clearance: c,
            });
        }
        let model = robot.arm(mov.arm);
        movements.push(MovementView {
            index: raw.index,
            name: raw.name.clone(),
            kind: raw.kind.clone(),
            arm: mov.arm.key().to_string(),
            object: raw.object.clone(),
            t0: t_seq,
            duration,
            first_frame,
            frame_count: n,
            hand_path: raw.hand_path.iter().map(|p| rp(*p)).collect(),
            second_hand_path: raw
                .second
                .as_ref()
                .map_or(Vec::new(), |s| s.hand_path.iter().map(|p| rp(*p)).collect()),
            // Both arms' bounce postures in a movement of both arms.
            ghosts: mov
                .segs
                .iter()
                .map(|g| (g, model))
                .chain(
                    mov.second
                        .iter()
                        .flatten()
                        .map(|g| (g, robot.arm(other(mov.arm)))),
                )
                .filter_map(|(g, model)| g.thetab.as_ref().map(|b| arm_view(model, b)))
                .collect(),
            targets: mov
                .segs
                .iter()
                .enumerate()
                .filter_map(|(s, g)| {
                    g.target.as_ref().map(|tg| TargetView {
                        segment: s,
                        x_tar: rp(tg.x_tar),
                        z_tar: rd(tg.z_tar),
                    })
                })
                .collect(),
            scene: mov
                .scene
                .iter()
                .map(|(name, e, reason)| Placed {
                    object: index[name],
                    pose: Pose {
                        c: rp(e.centre),
                        r: columns(e.rotation),
                    },
                    exempt: reason.clone(),
                })
                .collect(),
            problems: raw
                .problems
                .iter()
                .map(|p| ProblemLine {
                    name: p.name.clone(),
                    objective: p.objective,
                    status: p.status.clone(),
                })
                .collect(),
            min_clearance,
        });
        t_seq += duration;
    }

    // The table: around everything on it and everything the hands reach, in front of the
    // torso; the torso from 300 mm below the table top to 120 mm above the shoulders (display
    // choices: the model gives neither).
    let torso = &robot.torso;
    let front = torso.centre[0] + torso.semi_axes[0] + 30.0;
    let (mut x, mut y) = (
        [f64::INFINITY, f64::NEG_INFINITY],
        [f64::INFINITY, f64::NEG_INFINITY],
    );
    let mut grow = |p: [f64; 3], r: f64| {
        x = [x[0].min(p[0] - r), x[1].max(p[0] + r)];
        y = [y[0].min(p[1] - r), y[1].max(p[1] + r)];
    };
    for m in &movements {
        for pl in &m.scene {
            let s = objects[pl.object].semi_axes;
            grow(pl.pose.c, s[0].max(s[1]).max(s[2]));
        }
        m.hand_path.iter().for_each(|p| grow(*p, 0.0));
    }
    if !x[0].is_finite() {
        x = [front, front + 600.0];
        y = [-400.0, 400.0];
    }
    let table = TableView {
        height: plan.table_height,
        x: [(x[0] - 150.0).max(front), (x[1] + 150.0).max(front + 300.0)],
        y: [y[0] - 150.0, y[1] + 150.0],
    };
    let shoulder = Arm::BOTH
        .iter()
        .map(|&a| {
            let m = robot.arm(a);
            m.forward(&m.home()).shoulder()[2]
        })
        .fold(f64::NEG_INFINITY, f64::max);
    Ok(ViewData {
        schema: VIEW_SCHEMA,
        scenario: plan.scenario.clone(),
        plan_file: plan_file.to_string(),
        robot: plan.robot.clone(),
        solver: plan.solver.clone(),
        n_t: plan.settings.n_t,
        three_version: THREE_VERSION,
        shapes_from: shapes.source.as_ref().map(|p| p.display().to_string()),
        duration: t_seq,
        table,
        torso: TorsoView {
            centre: torso.centre,
            semi_axes: torso.semi_axes,
            z: [plan.table_height - 300.0, shoulder + 120.0],
        },
        sphere_names: SPHERE_NAMES.to_vec(),
        radii: [
            robot.right.sphere_radii().to_vec(),
            robot.left.sphere_radii().to_vec(),
        ],
        objects,
        movements,
        frames,
    })
}

/// `text` safe inside an HTML element's text: `&`, `<`, `>`, `"` escaped.
fn html_escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// JSON safe inside a `<script>` element: `<`, `>` and `&` only occur inside strings in
/// JSON, where `\u003c` and friends mean the same.
fn script_json(json: &str) -> String {
    json.replace('<', "\\u003c")
        .replace('>', "\\u003e")
        .replace('&', "\\u0026")
}

/// The page: one HTML file with the data, the viewer, its style and three.js inlined.
pub fn render_html(data: &ViewData) -> String {
    let json = serde_json::to_string(data).expect("view data serialise (plain structs)");
    let title = html_escape(&format!("{} — bimanual plan view", data.scenario));
    // The first script records every error (script errors, failed promises, console.error)
    // into the state element, before three.js and the viewer load.
    format!(
        r#"<!doctype html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta name="generator" content="bimanual view ({schema}), three.js {three}">
<title>{title}</title>
<style>
{css}
</style>
</head>
<body>
<pre id="view-state" hidden>{{"ready":false,"errors":[]}}</pre>
<script>
window.__viewErrors = [];
(function () {{
  function note(msg) {{
    window.__viewErrors.push(String(msg));
    var el = document.getElementById("view-state");
    if (el && !window.__viewReady) el.textContent = JSON.stringify({{ ready: false, errors: window.__viewErrors }});
  }}
  window.__viewNote = note;
  window.addEventListener("error", function (e) {{ note(e.message || e); }});
  window.addEventListener("unhandledrejection", function (e) {{ note("unhandled rejection: " + e.reason); }});
  var ce = console.error;
  console.error = function () {{ note(Array.prototype.map.call(arguments, String).join(" ")); return ce.apply(console, arguments); }};
}})();
</script>
<div id="app">
  <div id="viewport"><div id="overlay"></div></div>
  <aside id="panel">
    <h1 id="title"></h1>
    <div id="subtitle" class="muted"></div>
    <div class="row">
      <button id="play" type="button" title="play / pause (space)">Play</button>
      <button id="reset" type="button" title="reset the camera">Reset view</button>
      <label>speed <select id="speed">
        <option value="0.1">0.1×</option><option value="0.25">0.25×</option>
        <option value="0.5">0.5×</option><option value="1" selected>1×</option>
        <option value="2">2×</option><option value="4">4×</option>
      </select></label>
    </div>
    <input id="time" type="range" min="0" max="1" step="0.001" value="0" aria-label="time">
    <div id="clock" class="mono"></div>
    <div id="clearance" class="mono"></div>
    <div class="row toggles">
      <label><input type="checkbox" id="show-spheres" checked> spheres</label>
      <label><input type="checkbox" id="show-ellipsoids"> ellipsoids</label>
      <label><input type="checkbox" id="show-paths" checked> hand paths</label>
      <label><input type="checkbox" id="show-ghosts" checked> bounce ghost</label>
      <label><input type="checkbox" id="show-targets" checked> targets</label>
    </div>
    <h2>Movements</h2>
    <ol id="movements"></ol>
    <div id="legend"></div>
    <p class="muted">Keys: space play/pause · ←/→ previous/next sample · ↑/↓ previous/next
    movement. Drag to orbit, wheel to zoom, right-drag to pan. URL: <span class="mono">#t=1.5</span>
    or <span class="mono">#m=3</span> opens at a time or a movement.</p>
    <p id="notes" class="muted"></p>
  </aside>
</div>
<script id="plan-data" type="application/json">{json}</script>
<script>
{three_js}
</script>
<script>
{view_js}
</script>
</body>
</html>
"#,
        schema = VIEW_SCHEMA,
        three = THREE_VERSION,
        css = VIEW_CSS,
        json = script_json(&json),
        three_js = THREE_BUNDLE,
        view_js = VIEW_JS,
    )
}

/// The robot of a plan: the shipped ARoS for `builtin:aros`, else the plan's robot file (read
/// bounded, as every user file: [`crate::files::read_bounded`]).
pub fn plan_robot(plan: &Plan) -> Result<Robot, robot_model::ModelError> {
    if plan.robot == "builtin:aros" {
        Ok(Robot::aros())
    } else {
        let text =
            crate::files::read_bounded(&plan.robot, crate::files::ROBOT_FILE_LIMIT, "a robot file")
                .map_err(|e| robot_model::ModelError::Io {
                    path: plan.robot.clone(),
                    message: e.to_string(),
                })?;
        Robot::from_toml_str(&text)
    }
}

/// Makes the page of `plan` and writes it to `out` atomically (nothing is written on an
/// error). `plan_file` names the plan; `scenario`, when given, gives the objects' declared
/// shapes.
pub fn write_view(
    plan: &Plan,
    robot: &Robot,
    plan_file: &str,
    scenario: Option<&Path>,
    out: &Path,
) -> Result<(), ViewError> {
    let shapes = match scenario {
        Some(p) => Shapes::from_scenario_file(p)?,
        None => Shapes::none(),
    };
    let data = view_data(plan, robot, &shapes, plan_file)?;
    crate::files::write_atomic(out, render_html(&data).as_bytes()).map_err(|source| ViewError::Io {
        path: out.to_path_buf(),
        source,
    })
}

/// Where `bimanual view PLAN` writes by default: `view.html` beside the plan.
pub fn default_output(plan_path: &Path) -> PathBuf {
    match plan_path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.join(VIEW_FILE),
        _ => PathBuf::from(VIEW_FILE),
    }
}
