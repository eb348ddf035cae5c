//! The paper's problems written in the modelling language: the final posture problem Pa
//! (eqs. 6 to 10) and the bounce posture problem Pb (eqs. 11 to 15).

use crate::error::PlanError;
use crate::motion::kin::{ArmKin, Layout};
use crate::motion::trajectory::{bounce, direct, samples};
use crate::planner::families::{
    CollisionRows, HeldLowestPoint, LiftOffRows, ObstacleRows, OtherArmRows, PoseRows, TableRows,
    TargetRows, TorsoRows, TrajectoryJoints,
};
use crate::scenario::semantics::{solid_top, TargetClearance, STANDING};
use crate::scenario::settings::{PlannerSettings, PoseMode};
use crate::terms::costs::{add_terms, CostContext};
use crate::terms::expr::ProblemKind;
use crate::terms::setting::ArmSetting;
use nlp_core::{Class, IndexSet, Model, Sel, Vars};
use robot_model::{Robot, N_JOINTS};
use std::sync::Arc;

/// Screening keeps a pair whose gap (a lower bound on the distance between the sphere and the
/// obstacle's surface, or between the two spheres, less the clearance) is below this at some
/// sample (mm).
pub const SCREEN_DISTANCE: f64 = 100.0;

/// The obstacle and other-arm pairs a screened bounce problem carries.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct PairSet {
    /// `(obstacle, sphere)` pairs, in increasing order.
    pub obstacles: Vec<(usize, usize)>,
    /// `(sphere, other arm's sphere)` pairs, in increasing order.
    pub other: Vec<(usize, usize)>,
}

impl PairSet {
    /// Adds the pairs of `more`; says whether any was new.
    pub fn union(&mut self, more: &PairSet) -> bool {
        let n = self.obstacles.len() + self.other.len();
        for (a, b) in [
            (&mut self.obstacles, &more.obstacles),
            (&mut self.other, &more.other),
        ] {
            a.extend(b.iter().copied());
            a.sort_unstable();
            a.dedup();
        }
        self.obstacles.len() + self.other.len() > n
    }

    /// Number of pairs.
    pub fn len(&self) -> usize {
        self.obstacles.len() + self.other.len()
    }

    /// Whether there is none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The height above which the carried object's lowest point keeps ([`TableRows::held_floor`]):
/// the table top, or the top of the obstacle it rests on at the start.
pub fn held_floor(robot: &Robot, setting: &ArmSetting) -> f64 {
    setting
        .obstacles
        .iter()
        .filter(|o| o.carried_rests)
        .map(|o| solid_top(&o.shape))
        .fold(robot.table_height, f64::max)
}

/// The target of a final posture problem.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseTarget {
    /// X_tar: where the grasp point `H + d_HO z7` must be (mm).
    pub x_tar: [f64; 3],
    /// z_tar: the direction of the hand axis x7 (unit).
    pub z_tar: [f64; 3],
    /// d_HO(theta_9) (mm).
    pub d_ho: f64,
    /// The hand joints at the final posture: spread, three flexions (rad).
    pub hand: [f64; 4],
    /// The direction of z7 (unit, orthogonal to `z_tar`) where the grip fixes it: a box's
    /// pinch ([`crate::scenario::Grip::Box`]) comes from outside one face. `None`: a
    /// cylinder's side grasp, free about the axis.
    pub approach: Option<[f64; 3]>,
}

fn sphere_set(kin: &ArmKin) -> Vec<String> {
    kin.sphere_names()
}

fn names(v: &[String]) -> Vec<&str> {
    v.iter().map(|s| s.as_str()).collect()
}

/// Adds the collision families (torso, table, obstacles, other arm) over `blocks` x spheres,
/// as one group: a block computes the arm's spheres once for the rows of all four (issue 6).
fn add_collisions(
    m: &mut Model,
    robot: &Robot,
    kin: &Arc<ArmKin>,
    setting: &ArmSetting,
    settings: &PlannerSettings,
    blocks: IndexSet,
    x: Sel,
    margin: f64,
    pairs: Option<&PairSet>,
    between: &SampleMargins,
) -> Result<(), PlanError> {
    let spheres = sphere_set(kin);
    let sp = names(&spheres);
    let per_sphere = IndexSet::named("k", &sp);
    let ns = spheres.len();
    let obj_names: Vec<&str> = setting.obstacles.iter().map(|o| o.name.as_str()).collect();
    let obstacles = (!setting.obstacles.is_empty()
        && !pairs.is_some_and(|p| p.obstacles.is_empty()))
    .then(|| {
        let n15 = robot_model::N_SPHERES;
        let exempt = setting
            .obstacles
            .iter()
            .map(|o| (0..ns).map(|k| o.carried_exempt() && k >= n15).collect())
            .collect();
        let (rows, obstacle_pairs) = match pairs {
            None => (
                IndexSet::named("object", &obj_names).times_named("k", &sp),
                None,
            ),
            Some(ps) => {
                let labels: Vec<String> = ps
                    .obstacles
                    .iter()
                    .map(|&(l, k)| format!("{}/{}", obj_names[l], sp[k]))
                    .collect();
                (
                    IndexSet::named("pair", &names(&labels)),
                    Some(ps.obstacles.clone()),
                )
            }
        };
        let block = ObstacleRows {
            kin: kin.clone(),
            obstacles: setting
                .obstacles
                .iter()
                .map(|o| o.shape.prepared())
                .collect(),
            exempt,
            clearance: settings.obstacle_clearance,
            between: between.obstacles.clone(),
            pairs: obstacle_pairs,
            relaxed: setting.relaxed,
        };
        (block, rows)
    });
    let other = (!setting.other.spheres.is_empty() && !pairs.is_some_and(|p| p.other.is_empty()))
        .then(|| {
            let (rows, other_pairs) = match pairs {
                None => (
                    IndexSet::named("k", &sp).times("j", 0..setting.other.spheres.len()),
                    None,
                ),
                Some(ps) => {
                    let labels: Vec<String> = ps
                        .other
                        .iter()
                        .map(|&(k, j)| format!("{}/{}", sp[k], j))
                        .collect();
                    (
                        IndexSet::named("pair", &names(&labels)),
                        Some(ps.other.clone()),
                    )
                }
            };
            let block = OtherArmRows {
                kin: kin.clone(),
                other: setting.other.spheres.clone(),
                other_radii: setting.other.radii.clone(),
                margin,
                between: between.other.clone(),
                pairs: other_pairs,
            };
            (block, rows)
        });
    let mut members = vec![("torso", per_sphere.clone()), ("table", per_sphere)];
    members.extend(obstacles.as_ref().map(|(_, r)| ("obstacles", r.clone())));
    members.extend(other.as_ref().map(|(_, r)| ("other_arm", r.clone())));
    let block = CollisionRows {
        torso: TorsoRows {
            kin: kin.clone(),
            torso: robot.torso.clone(),
            margin,
            between: between.torso.clone(),
            relaxed: setting.relaxed,
        },
        table: TableRows {
            kin: kin.clone(),
            height: robot.table_height,
            held_floor: held_floor(robot, setting),
            margin,
            between: between.table.clone(),
        },
        obstacles: obstacles.map(|(b, _)| b),
        other: other.map(|(b, _)| b),
    };
    let mut g = m.constraint_group("collisions", blocks, block).reads(&[x]);
    for (name, rows) in members {
        g = g.member(name, rows, f64::NEG_INFINITY, 0.0);
    }
    g.add()?;
    Ok(())
}

/// Adds the scenario's cost terms (`setting.costs`) through the registry of
/// [`crate::terms::costs`]: no term is named here.
fn add_costs(
    m: &mut Model,
    kin: &Arc<ArmKin>,
    setting: &ArmSetting,
    x: Sel,
    problem: &str,
    start: &[f64],
    thetaf: Option<&[f64; N_JOINTS]>,
    settings: &PlannerSettings,
) -> Result<(), PlanError> {
    let x0 = kin.vars_of(&setting.theta0);
    let ctx = CostContext {
        problem,
        kind: if thetaf.is_some() {
            ProblemKind::Bounce
        } else {
            ProblemKind::Final
        },
        kin,
        setting,
        x,
        x0: &x0,
        start,
        thetaf: thetaf.copied().unwrap_or(setting.theta0),
        n_t: settings.n_t,
        dt: settings.timing.td / settings.n_t as f64,
    };
    add_terms(m, &setting.costs, &ctx)
}

/// Whether the hand at the start posture is turned far (more than 60 degrees) from `target`'s
/// orientation: x7 from `z_tar`, or z7 from the approach a box's pinch fixes. From there the
/// equality pose rows are degenerate to first order (at 90 degrees no step turns x7 towards
/// `z_tar` in their linearization, and the SQP stops at its first step), so the planner
/// solves the relaxation with the squared rows, whose gradients do not vanish there, and the
/// problem itself from its answer (issue 16: a box's side pinch, x7 level where the home
/// posture holds it upright). A choice of this project.
pub fn orientation_far(setting: &ArmSetting, target: &PoseTarget) -> bool {
    let f7 = setting.arm.forward(&setting.theta0).frames[7];
    let cos = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    cos(f7.x, target.z_tar) < 0.5 || target.approach.is_some_and(|a| cos(f7.z, a) < 0.5)
}

/// The largest turn (radians) between two targets of [`turn_in_steps`]: 30 degrees, a third of
/// the right angle at which the equality pose rows lose rank. A choice of this project.
pub const TURN_STEP: f64 = std::f64::consts::PI / 6.0;

/// Targets that lead the hand from its pose at the start posture to `target` in turns of at
/// most [`TURN_STEP`] (the grasp point moved along the straight line in proportion), each with
/// z7 fixed, the last one `target` itself (with the z7 nearest the start's where `target`
/// leaves it free). The planner solves them one after the other without the obstacles and
/// starts the final posture problem's relaxation from the answer, where the hand is turned
/// far from the target at the start ([`orientation_far`]).
pub fn turn_in_steps(setting: &ArmSetting, target: &PoseTarget) -> Vec<PoseTarget> {
    use robot_model::frame::cross;
    let f7 = setting.arm.forward(&setting.theta0).frames[7];
    let unit = |v: [f64; 3]| {
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        v.map(|c| c / n)
    };
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let x_t = target.z_tar;
    let z_t = match target.approach {
        Some(a) => a,
        None => {
            // The start's z7 turned into the plane across x7.
            let z = f7.z;
            let p: [f64; 3] = std::array::from_fn(|i| z[i] - dot(z, x_t) * x_t[i]);
            if dot(p, p) > 1e-12 {
                unit(p)
            } else {
                robot_model::frame::complete_basis(x_t).0
            }
        }
    };
    let s = [f7.x, f7.y, f7.z];
    let t = [x_t, cross(z_t, x_t), z_t];
    // M = T S': the turn that takes the start's axes onto the target's.
    let m: [[f64; 3]; 3] =
        std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| t[k][i] * s[k][j]).sum()));
    let (axis, angle) = rotation_axis_angle(&m);
    let steps = ((angle / TURN_STEP).ceil() as usize).max(1);
    let g0: [f64; 3] = std::array::from_fn(|i| f7.p[i] + target.d_ho * f7.z[i]);
    (1..=steps)
        .map(|k| {
            let f = k as f64 / steps as f64;
            let r = rotation_about(axis, f * angle);
            let turn = |v: [f64; 3]| -> [f64; 3] {
                std::array::from_fn(|i| (0..3).map(|j| r[i][j] * v[j]).sum())
            };
            PoseTarget {
                x_tar: std::array::from_fn(|i| g0[i] + f * (target.x_tar[i] - g0[i])),
                z_tar: if k == steps { x_t } else { unit(turn(s[0])) },
                approach: Some(if k == steps { z_t } else { unit(turn(s[2])) }),
                ..*target
            }
        })
        .collect()
}

/// The axis (unit) and angle (radians, in `[0, pi]`) of the rotation matrix `m`.
fn rotation_axis_angle(m: &[[f64; 3]; 3]) -> ([f64; 3], f64) {
    let tr = m[0][0] + m[1][1] + m[2][2];
    let angle = ((tr - 1.0) / 2.0).clamp(-1.0, 1.0).acos();
    let w = [m[2][1] - m[1][2], m[0][2] - m[2][0], m[1][0] - m[0][1]];
    let n = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
    if n > 1e-6 {
        return (w.map(|v| v / n), angle);
    }
    if angle < 1e-6 {
        return ([0.0, 0.0, 1.0], 0.0);
    }
    // A half turn: the axis from the largest column of (M + I) / 2.
    let b: [[f64; 3]; 3] = std::array::from_fn(|i| {
        std::array::from_fn(|j| 0.5 * (m[i][j] + if i == j { 1.0 } else { 0.0 }))
    });
    let j = (0..3)
        .max_by(|&a, &c| b[a][a].total_cmp(&b[c][c]))
        .unwrap_or(0);
    let c = [b[0][j], b[1][j], b[2][j]];
    let l = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt().max(1e-300);
    (c.map(|v| v / l), angle)
}

/// The rotation by `angle` about the unit `axis` (Rodrigues).
fn rotation_about(axis: [f64; 3], angle: f64) -> [[f64; 3]; 3] {
    let (s, c) = angle.sin_cos();
    let [x, y, z] = axis;
    let v = 1.0 - c;
    [
        [c + x * x * v, x * y * v - z * s, x * z * v + y * s],
        [y * x * v + z * s, c + y * y * v, y * z * v - x * s],
        [z * x * v - y * s, z * y * v + x * s, c + z * z * v],
    ]
}

/// The settings of the relaxation of a final posture problem: the squared pose rows where the
/// start is turned far from the target ([`orientation_far`]), else `settings` as they are.
pub fn relaxation_settings(settings: &PlannerSettings, far: bool) -> PlannerSettings {
    if far {
        PlannerSettings {
            pose_mode: PoseMode::Squared,
            ..settings.clone()
        }
    } else {
        settings.clone()
    }
}

/// Pa: the final posture of the 7 arm joints that reaches `target`, free of collisions, closest
/// to the start posture (by the chosen costs).
pub fn final_posture(
    name: &str,
    robot: &Robot,
    setting: &ArmSetting,
    target: &PoseTarget,
    settings: &PlannerSettings,
) -> Result<Model, PlanError> {
    settings.validate()?;
    let mut m = Model::new(name);
    add_final_arm(&mut m, name, robot, setting, target, settings)?;
    Ok(m)
}

/// Declares one arm's part of a final posture problem in `m`: its variables `theta`, its cost
/// terms, pose rows and collision rows (those of the other arm as `setting.other` gives them).
/// A bimanual problem declares both arms' parts under the prefixes `right.` and `left.`
/// ([`nlp_core::Model::set_prefix`]). Returns the variables and the arm's kinematics.
pub fn add_final_arm(
    m: &mut Model,
    name: &str,
    robot: &Robot,
    setting: &ArmSetting,
    target: &PoseTarget,
    settings: &PlannerSettings,
) -> Result<(Vars, Arc<ArmKin>), PlanError> {
    let kin = Arc::new(ArmKin {
        model: setting.arm.clone(),
        carried: setting.carried.clone(),
        layout: Layout::Final { hand: target.hand },
    });
    let (lo, hi) = kin.var_bounds(settings.limit_margin);
    let start = kin.start_within(&setting.theta0, &lo, &hi);
    let theta = m
        .variables("theta", 7)
        .lower(&lo)
        .upper(&hi)
        .start(&start)
        .add()?;
    add_costs(m, &kin, setting, theta.all(), name, &start, None, settings)?;
    let pose = PoseRows {
        kin: kin.clone(),
        x_tar: target.x_tar,
        z_tar: target.z_tar,
        d_ho: target.d_ho,
        approach: target.approach,
        mode: settings.pose_mode,
    };
    match settings.pose_mode {
        PoseMode::Squared => {
            let (dp, dor) = (settings.delta_pos, settings.delta_or);
            let rows: &[&str] = if target.approach.is_some() {
                &["position", "orientation", "approach"]
            } else {
                &["position", "orientation"]
            };
            m.constraints("pose", IndexSet::named("h", rows), pose)
                .block_dims(0)
                .reads(&[theta.all()])
                .bounds_with(move |i| (f64::NEG_INFINITY, if i[0] == 0 { dp } else { dor }))
                .add()?;
        }
        PoseMode::Equality => {
            let rows: &[&str] = if target.approach.is_some() {
                &[
                    "x",
                    "y",
                    "z",
                    "axis_u",
                    "axis_v",
                    "axis_dir",
                    "approach_w",
                    "approach_dir",
                ]
            } else {
                &["x", "y", "z", "axis_u", "axis_v", "axis_dir"]
            };
            m.constraints("pose", IndexSet::named("h", rows), pose)
                .block_dims(0)
                .reads(&[theta.all()])
                .bounds_with(|i| {
                    if i[0] == 5 || i[0] == 7 {
                        (0.0, f64::INFINITY)
                    } else {
                        (0.0, 0.0)
                    }
                })
                .add()?;
        }
    }
    add_collisions(
        m,
        robot,
        &kin,
        setting,
        settings,
        IndexSet::scalar(),
        theta.all(),
        0.0,
        None,
        &SampleMargins::default(),
    )?;
    Ok((theta, kin))
}

/// Pb: the bounce posture that makes the movement from `theta0` to `thetaf` free of collisions
/// at every sample, closest to the start posture. `target` gives the clearance rows of eq. (14)
/// (the object being grasped or released); `free_hand` gives the hand joints a bounce posture
/// (n_j = 9).
pub fn bounce_posture(
    name: &str,
    robot: &Robot,
    setting: &ArmSetting,
    thetaf: &[f64; N_JOINTS],
    free_hand: bool,
    target: Option<&TargetClearance>,
    settings: &PlannerSettings,
) -> Result<Model, PlanError> {
    bounce_posture_with(
        name, robot, setting, thetaf, free_hand, target, settings, None, None,
    )
}

fn bounce_kin(
    setting: &ArmSetting,
    thetaf: &[f64; N_JOINTS],
    free_hand: bool,
    settings: &PlannerSettings,
) -> ArmKin {
    let taus = samples(settings.n_t);
    let tb = settings.timing.tb;
    ArmKin {
        model: setting.arm.clone(),
        carried: setting.carried.clone(),
        layout: Layout::Bounce {
            theta0: setting.theta0,
            thetaf: *thetaf,
            free_hand,
            direct: taus.iter().map(|&t| direct(t)).collect(),
            bounce: taus.iter().map(|&t| bounce(t, tb)).collect(),
        },
    }
}

/// The obstacle and other-arm pairs of a bounce problem whose gap is below `distance` (mm) at
/// some sample `i = 1..=n_t` of the movement with bounce variables `x` (the problem's start,
/// `kin.vars_of(theta0)`, is the direct movement). The gap to an obstacle is a lower bound:
/// the distance between the centres less the solid's bounding radius, the sphere's radius and the
/// clearance; the gap to another sphere is the distance less both radii and the margin.
/// Exempt pairs are left out (their rows are constants).
pub fn screen_pairs(
    setting: &ArmSetting,
    thetaf: &[f64; N_JOINTS],
    free_hand: bool,
    settings: &PlannerSettings,
    x: &[f64],
    distance: f64,
) -> PairSet {
    let kin = bounce_kin(setting, thetaf, free_hand, settings);
    let radii = kin.radii();
    let n15 = robot_model::N_SPHERES;
    let no = setting.other.spheres.len();
    let nl = setting.obstacles.len();
    let mut near_obs = vec![false; nl * radii.len()];
    let mut near_other = vec![false; radii.len() * no];
    let dist = |a: &[f64; 3], b: &[f64; 3]| {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    };
    for i in 1..=settings.n_t {
        let q = kin.posture(i, x);
        let p = kin.spheres(&q);
        for (l, o) in setting.obstacles.iter().enumerate() {
            let reach = o.shape.kind.bounding_radius();
            for (k, c) in p.iter().enumerate() {
                if o.carried_exempt() && k >= n15 {
                    continue;
                }
                let gap = dist(c, &o.shape.centre) - reach - radii[k] - settings.obstacle_clearance;
                if gap < distance {
                    near_obs[l * radii.len() + k] = true;
                }
            }
        }
        for (k, c) in p.iter().enumerate() {
            for (j, o) in setting.other.spheres.iter().enumerate() {
                let gap = dist(c, o) - radii[k] - setting.other.radii[j] - settings.sample_margin;
                if gap < distance {
                    near_other[k * no + j] = true;
                }
            }
        }
    }
    let ns = radii.len();
    PairSet {
        obstacles: (0..nl * ns)
            .filter(|&f| near_obs[f])
            .map(|f| (f / ns, f % ns))
            .collect(),
        other: (0..ns * no)
            .filter(|&f| near_other[f])
            .map(|f| (f / no, f % no))
            .collect(),
    }
}

/// [`bounce_posture`] with, for a screened problem, only the obstacle and other-arm `pairs`
/// (each at every sample; their rows are labelled `obstacles[i=3,pair=blue_column/wrist]` and
/// `other_arm[i=3,pair=wrist/4]`; `None`: every pair), and with the between-samples `margins`
/// added to the rows ([`sample_margins`]; `None`: the rows hold at the samples only, with the
/// user's `sample_margin`).
#[allow(clippy::too_many_arguments)]
pub fn bounce_posture_with(
    name: &str,
    robot: &Robot,
    setting: &ArmSetting,
    thetaf: &[f64; N_JOINTS],
    free_hand: bool,
    target: Option<&TargetClearance>,
    settings: &PlannerSettings,
    pairs: Option<&PairSet>,
    margins: Option<&SampleMargins>,
) -> Result<Model, PlanError> {
    settings.validate()?;
    let mut m = Model::new(name);
    add_bounce_arm_with(
        &mut m, name, robot, setting, thetaf, free_hand, target, settings, pairs, margins,
    )?;
    Ok(m)
}

/// Declares one arm's part of a bounce posture problem in `m` (as [`add_final_arm`] does for
/// Pa): its bounce variables `theta_b`, cost terms, joint limits along the trajectory,
/// collision rows at every sample and the target rows. Returns the variables and the arm's
/// kinematics. Without margins between samples: [`add_bounce_arm_with`] adds them.
#[allow(clippy::too_many_arguments)]
pub fn add_bounce_arm(
    m: &mut Model,
    name: &str,
    robot: &Robot,
    setting: &ArmSetting,
    thetaf: &[f64; N_JOINTS],
    free_hand: bool,
    target: Option<&TargetClearance>,
    settings: &PlannerSettings,
    pairs: Option<&PairSet>,
) -> Result<(Vars, Arc<ArmKin>), PlanError> {
    add_bounce_arm_with(
        m, name, robot, setting, thetaf, free_hand, target, settings, pairs, None,
    )
}

/// [`add_bounce_arm`] with the between-samples `margins` added to the rows
/// ([`sample_margins`]; `None`: none).
#[allow(clippy::too_many_arguments)]
pub fn add_bounce_arm_with(
    m: &mut Model,
    name: &str,
    robot: &Robot,
    setting: &ArmSetting,
    thetaf: &[f64; N_JOINTS],
    free_hand: bool,
    target: Option<&TargetClearance>,
    settings: &PlannerSettings,
    pairs: Option<&PairSet>,
    margins: Option<&SampleMargins>,
) -> Result<(Vars, Arc<ArmKin>), PlanError> {
    let none = SampleMargins::default();
    let between = margins.unwrap_or(&none);
    let n_t = settings.n_t;
    let taus = samples(n_t);
    let kin = Arc::new(bounce_kin(setting, thetaf, free_hand, settings));
    let nv = kin.n_vars();
    let (lo, hi) = kin.var_bounds(settings.limit_margin);
    let start = kin.start_within(&setting.theta0, &lo, &hi);
    let theta = m
        .variables("theta_b", nv)
        .lower(&lo)
        .upper(&hi)
        .start(&start)
        .add()?;
    add_costs(
        m,
        &kin,
        setting,
        theta.all(),
        name,
        &start,
        Some(thetaf),
        settings,
    )?;
    // Eq. (12): the joints along the trajectory within the limits (a linear family).
    let joints: Vec<usize> = if free_hand {
        (0..N_JOINTS).collect()
    } else {
        (0..7).collect()
    };
    let jnames: Vec<String> = joints.iter().map(|j| format!("j{}", j + 1)).collect();
    let (jlo, jhi) = (setting.arm.lower(), setting.arm.upper());
    let margin = settings.limit_margin;
    let js = joints.clone();
    m.constraints(
        "joint_limits",
        IndexSet::range("i", 1..=n_t).times_named("joint", &names(&jnames)),
        TrajectoryJoints {
            kin: kin.clone(),
            joints: joints.clone(),
        },
    )
    .block_dims(1)
    .reads(&[theta.all()])
    .class(Class::Linear)
    .bounds_with(move |i| {
        let j = js[i[1]];
        let mg = if j < 7 { margin } else { 0.0 };
        (jlo[j] + mg, jhi[j] - mg)
    })
    .add()?;
    add_collisions(
        m,
        robot,
        &kin,
        setting,
        settings,
        IndexSet::range("i", 1..=n_t),
        theta.all(),
        settings.sample_margin,
        pairs,
        between,
    )?;
    add_lift_off(m, robot, &kin, setting, theta.all())?;
    if let Some(tc) = target {
        // The contact posture's clearances: the final posture of a grasp, the start of a
        // release (sample n_t or 0: the same for every value of the bounce variables).
        let contact_step = if tc.schedule.release { 0 } else { n_t };
        let target = tc.shape.prepared();
        let radii = kin.radii();
        let contact: Vec<f64> = kin
            .spheres(&kin.posture(contact_step, &start))
            .iter()
            .zip(&radii)
            .map(|(p, r)| target.exact_clearance(*p, *r))
            .collect();
        let clearance: Vec<Vec<f64>> = taus
            .iter()
            .enumerate()
            .map(|(i, &t)| {
                (0..radii.len())
                    .map(|k| {
                        tc.schedule.clearance(t, k, contact[k])
                            + settings.sample_margin
                            + margin_at(&between.target, i, k)
                    })
                    .collect()
            })
            .collect();
        // Every sample but the contact itself, where the rows are constants; with the sample
        // margin, as the other rows that hold at the samples only.
        let (first, last) = if tc.schedule.release {
            (1, n_t)
        } else {
            (1, n_t - 1)
        };
        if first <= last {
            let spheres = sphere_set(&kin);
            m.constraints(
                "target_clearance",
                IndexSet::range("i", first..=last).times_named("k", &names(&spheres)),
                TargetRows {
                    kin: kin.clone(),
                    target,
                    clearance,
                    relaxed: setting.relaxed,
                },
            )
            .block_dims(1)
            .reads(&[theta.all()])
            .upper(0.0)
            .add()?;
        }
    }
    Ok((theta, kin))
}

/// The family `lift_off` ([`LiftOffRows`]) when the held object stands on the table, or on
/// the support it rests on ([`held_floor`]), at the start posture.
fn add_lift_off(
    m: &mut Model,
    robot: &Robot,
    kin: &ArmKin,
    setting: &ArmSetting,
    x: Sel,
) -> Result<(), PlanError> {
    if setting.carried.as_ref().is_none_or(|o| !o.has_lowest()) {
        return Ok(());
    }
    let q0 = setting.theta0;
    let f = HeldLowestPoint { kin, theta0: q0 };
    let x0 = kin.vars_of(&q0);
    let n = x0.len();
    let (mut low, mut grad) = ([0.0], vec![0.0; n]);
    autodiff::jacobian(&f, &x0, &mut low, &mut grad);
    // The smoothed row puts the object at most HELD_TABLE_SMOOTHING times its slack lower.
    let slack = crate::planner::families::HELD_TABLE_SMOOTHING
        * setting.carried.as_ref().map_or(0.0, |o| o.lowest_slack());
    if low[0] - held_floor(robot, setting) >= STANDING + slack {
        return Ok(());
    }
    m.constraints(
        "lift_off",
        IndexSet::named("k", &["held_object"]),
        LiftOffRows {
            gradients: vec![grad],
            x0,
        },
    )
    .block_dims(0)
    .reads(&[x])
    .class(Class::Linear)
    .upper(0.0)
    .add()?;
    Ok(())
}

/// Sub-steps per planning interval of the fine grid on which [`sample_margins`] follows the
/// spheres: 20, so that the grid holds every sample of `bimanual check` (10 per interval), and
/// the sub-steps are short enough that the bound between two grid points
/// ([`between_margin`]) is a fraction of a millimetre at N_T = 7. It costs `20 n_t` forward
/// kinematics and distance evaluations per computation, a few solver iterations' worth. A
/// choice of this project.
pub const MARGIN_SUBSTEPS: usize = 20;

/// Factor on the bows of [`sphere_motion`]: a second difference is `P''` at a point within
/// two grid steps, so the largest `|P''|` on a step may exceed those near it by the change of
/// `P''` over a step (added) and by terms of order `delta^2 P''''` (a few parts in a million at
/// N_T = 7, measured by `tasks/tests/between_samples.rs` against a sampling 20 times finer);
/// 1 % covers those. A choice of this project.
pub const BOW_SAFETY: f64 = 1.01;

/// Largest number of solves of a bounce problem in the between-samples fixed point
/// (`Planner::solve_bounce`): the first with the margins that the direct movement needs, then
/// one per round while the answer dips below a row's clearance between samples. A choice of
/// this project (the toy-vehicle plan settles in at most 3 at N_T = 20: README, "Between
/// samples").
pub const MARGIN_ROUNDS: usize = 6;

/// The least improvement of the least slack between samples (mm) for which the fixed point
/// solves again: a round that does not gain this much means that the dip is not one that the
/// margins move (next to a given posture). A choice of this project.
pub const MARGIN_PROGRESS: f64 = 1e-3;

/// Headroom of a raised margin: an interval that dips `d` mm below its row's clearance at a
/// sample gets `MARGIN_HEADROOM.0 * d + MARGIN_HEADROOM.1` mm at its samples, so that the next
/// answer, whose dip moves a little with it, is covered without a round for every micrometre.
/// A choice of this project.
pub const MARGIN_HEADROOM: (f64, f64) = (1.5, 0.01);

/// Margins (mm) added to the rows of a bounce problem, which hold at the samples only, so that
/// they keep their clearance between the samples too (issue 11, section 3; the derivation is
/// in `docs/geometry.md`, "Between samples"). Each table is indexed by the sample
/// `i = 0..=n_t` and by the row within the sample: sphere `k` for the torso, the table and the
/// target rows, `l * n_s + k` for obstacle `l`, `k * n_o + j` for the other arm's sphere `j`.
/// A missing entry is no margin; the fixed samples (0 and `n_t`, whose postures are given)
/// never get one.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SampleMargins {
    /// Torso rows.
    pub torso: Vec<Vec<f64>>,
    /// Table rows.
    pub table: Vec<Vec<f64>>,
    /// Obstacle rows.
    pub obstacles: Vec<Vec<f64>>,
    /// Other-arm rows.
    pub other: Vec<Vec<f64>>,
    /// Target rows (the object being grasped or released).
    pub target: Vec<Vec<f64>>,
}

/// The margin at row `r` of sample `i` of a table of [`SampleMargins`], 0 where it has none.
#[inline]
pub fn margin_at(m: &[Vec<f64>], i: usize, r: usize) -> f64 {
    m.get(i).and_then(|v| v.get(r)).copied().unwrap_or(0.0)
}

impl SampleMargins {
    fn tables(&self) -> [&Vec<Vec<f64>>; 5] {
        [
            &self.torso,
            &self.table,
            &self.obstacles,
            &self.other,
            &self.target,
        ]
    }

    /// Raises every margin to at least `need`'s; says whether any grew.
    pub fn raise(&mut self, need: &SampleMargins) -> bool {
        let mut grew = false;
        let mine = [
            &mut self.torso,
            &mut self.table,
            &mut self.obstacles,
            &mut self.other,
            &mut self.target,
        ];
        for (have, need) in mine.into_iter().zip(need.tables()) {
            have.resize(have.len().max(need.len()), Vec::new());
            for (h, n) in have.iter_mut().zip(need) {
                h.resize(h.len().max(n.len()), 0.0);
                for (a, &b) in h.iter_mut().zip(n) {
                    if b > *a {
                        *a = b;
                        grew = true;
                    }
                }
            }
        }
        grew
    }

    /// The largest margin of each family `[torso, table, obstacles, other arm, target]` (mm).
    pub fn largest(&self) -> [f64; 5] {
        self.tables()
            .map(|t| t.iter().flatten().copied().fold(0.0, f64::max))
    }
}

/// The margin (mm) that keeps a sphere centre at least `reach` from a convex set between two
/// instants: the centre moves along a path whose chord between them is `chord` long and from
/// which it deviates by at most `bow`, and the set is the Minkowski sum of a convex set and a
/// ball of radius `round` (`f64::INFINITY`: a half-space, for which `chord` is the component
/// along the normal and does not count). With the distance at both instants at least `reach +
/// margin`, it is at least `reach` at every instant between them (`docs/geometry.md`, "Between
/// samples"): `margin = sqrt((reach + bow + round)^2 + chord^2 / 4) - round - reach`, written
/// without the cancellation.
pub fn between_margin(reach: f64, chord: f64, bow: f64, round: f64) -> f64 {
    if round.is_infinite() {
        return bow;
    }
    let q = chord * chord / 4.0;
    let a = (reach + bow + round).max(0.0);
    bow + q / ((a * a + q).sqrt() + a)
}

/// The least distance from the convex set that [`between_margin`] guarantees between two
/// instants whose distances are at least `ends` (its inverse in `reach`). Where the chord can
/// reach the set (`ends + round < chord / 2`), the distance being 1-Lipschitz gives
/// `ends - chord / 2 - bow` (negative there).
pub fn between_bound(ends: f64, chord: f64, bow: f64, round: f64) -> f64 {
    if round.is_infinite() {
        return ends - bow;
    }
    let a = ends + round;
    let q = chord * chord / 4.0;
    if a < 0.0 || a * a < q {
        return ends - chord / 2.0 - bow;
    }
    (a * a - q).sqrt() - round - bow
}

/// The radius of the largest ball that rolls freely inside a solid (Blaschke's theorem: the
/// smallest radius of curvature of its boundary): `c^2 / a` for an ellipsoid of smallest
/// semi-axis `c` and largest `a`; 0 for a cylinder and a box (their rims, edges and corners).
pub fn rolling_radius(kind: &robot_model::SolidKind) -> f64 {
    match kind {
        robot_model::SolidKind::Ellipsoid { semi_axes } => {
            let lo = semi_axes.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = semi_axes.iter().copied().fold(0.0, f64::max);
            lo * lo / hi
        }
        _ => 0.0,
    }
}

/// The path of every sphere centre of a bounce problem's movement with bounce variables `x`
/// on the fine grid `tau = j / (n_t MARGIN_SUBSTEPS)`, `j = 0..=n_t MARGIN_SUBSTEPS`, and per
/// step of the grid (`[j][k]`, `j` the step from grid point `j` to `j + 1`) the chord and the
/// bound `(delta^2 / 8) max |P''|` of the path's deviation from it (`P''` by second
/// differences on the grid: the largest at the step's two ends and their neighbours, plus the
/// largest change between two of them): in 3D,
/// in the xy-plane (the torso's distance) and along z, only where the path bends upwards (the
/// table: only `z'' > 0` takes it below its chord).
#[derive(Clone, Debug, PartialEq)]
pub struct SphereMotion {
    /// Sub-steps per planning interval.
    pub substeps: usize,
    /// Centres `[j][k]` on the grid (mm).
    pub centres: Vec<Vec<[f64; 3]>>,
    /// Chord (mm), 3D.
    pub chord: Vec<Vec<f64>>,
    /// Deviation bound (mm), 3D.
    pub bow: Vec<Vec<f64>>,
    /// Chord in the xy-plane.
    pub chord_xy: Vec<Vec<f64>>,
    /// Deviation bound in the xy-plane.
    pub bow_xy: Vec<Vec<f64>>,
    /// Deviation below the chord along z.
    pub bow_z: Vec<Vec<f64>>,
}

/// See [`SphereMotion`], with `substeps` grid steps per planning interval.
pub fn sphere_motion(
    kin: &ArmKin,
    x: &[f64],
    n_t: usize,
    tb: f64,
    substeps: usize,
) -> SphereMotion {
    let (theta0, thetaf, free_hand) = match &kin.layout {
        Layout::Bounce {
            theta0,
            thetaf,
            free_hand,
            ..
        } => (*theta0, *thetaf, *free_hand),
        // A final posture problem has no movement: one point.
        Layout::Final { .. } => {
            let q = kin.posture(0, x);
            (q, q, false)
        }
    };
    let nf = n_t * substeps;
    let thetab: [f64; N_JOINTS] = match &kin.layout {
        Layout::Bounce { .. } => std::array::from_fn(|j| {
            if j < 7 {
                x[j]
            } else if free_hand {
                x[if j == 7 { 7 } else { 8 }]
            } else {
                theta0[j]
            }
        }),
        Layout::Final { .. } => theta0,
    };
    let taus: Vec<f64> = (0..=nf).map(|j| j as f64 / nf as f64).collect();
    let p: Vec<Vec<[f64; 3]>> =
        crate::motion::trajectory::sample_postures(&theta0, &thetaf, &thetab, tb, &taus)
            .iter()
            .map(|q| kin.spheres(q))
            .collect();
    let ns = p[0].len();
    // Second difference at grid point j (1..nf-1) over the components `c`, the signed z one.
    let d2 = |j: usize, k: usize, c: usize| p[j + 1][k][c] - 2.0 * p[j][k][c] + p[j - 1][k][c];
    let norm = |j: usize, k: usize, c: &[usize]| -> f64 {
        c.iter().map(|&a| d2(j, k, a).powi(2)).sum::<f64>().sqrt()
    };
    let near = |j: usize| (j.max(2) - 1).max(1)..=(j + 2).min(nf.max(2) - 1);
    let (xyz, xy) = (&[0, 1, 2][..], &[0, 1][..]);
    let per_step = |f: &dyn Fn(usize, usize) -> f64| -> Vec<Vec<f64>> {
        (0..nf)
            .map(|j| (0..ns).map(|k| f(j, k)).collect())
            .collect()
    };
    let chord = |j: usize, k: usize, c: &[usize]| -> f64 {
        c.iter()
            .map(|&m| (p[j + 1][k][m] - p[j][k][m]).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    // The largest second difference near the step, plus the largest change between two
    // neighbouring ones: P'' may change that much within the step (at the grid's ends its
    // largest value is beyond the last second difference: sin^2 bends most at tau = 0).
    let bow = |j: usize, k: usize, f: &dyn Fn(usize, usize) -> f64| -> f64 {
        if nf < 2 {
            return 0.0;
        }
        let v: Vec<f64> = near(j).map(|i| f(i, k)).collect();
        let top = v.iter().copied().fold(0.0, f64::max);
        let change = v
            .windows(2)
            .map(|w| (w[1] - w[0]).abs())
            .fold(0.0, f64::max);
        BOW_SAFETY * (top + change) / 8.0
    };
    SphereMotion {
        substeps,
        chord: per_step(&|j, k| chord(j, k, xyz)),
        bow: per_step(&|j, k| bow(j, k, &|i, k| norm(i, k, xyz))),
        chord_xy: per_step(&|j, k| chord(j, k, xy)),
        bow_xy: per_step(&|j, k| bow(j, k, &|i, k| norm(i, k, xy))),
        bow_z: per_step(&|j, k| bow(j, k, &|i, k| d2(i, k, 2).max(0.0))),
        centres: p,
    }
}

/// How far a scalar path `d` on a grid of `s` steps per interval bends below its chord on each
/// step: `BOW_SAFETY (top + change) / 8` from its second differences where they are positive
/// (as [`sphere_motion`]'s bows).
fn half_space_bows(d: &[f64], _s: usize) -> Vec<f64> {
    let nf = d.len() - 1;
    if nf < 2 {
        return vec![0.0; nf];
    }
    let d2 = |j: usize| (d[j + 1] - 2.0 * d[j] + d[j - 1]).max(0.0);
    (0..nf)
        .map(|j| {
            let v: Vec<f64> = ((j.max(2) - 1).max(1)..=(j + 2).min(nf - 1))
                .map(d2)
                .collect();
            let top = v.iter().copied().fold(0.0, f64::max);
            let change = v
                .windows(2)
                .map(|w| (w[1] - w[0]).abs())
                .fold(0.0, f64::max);
            BOW_SAFETY * (top + change) / 8.0
        })
        .collect()
}

/// Rounding allowed in [`BetweenSamples::holds`] (mm): distances of about 1000 mm computed two
/// ways agree to about 1e-12 mm; `bimanual check` allows 1e-6 mm.
pub const SLACK_ROUNDING: f64 = 1e-9;

/// What [`sample_margins`] finds at a movement.
#[derive(Clone, Debug, PartialEq)]
pub struct BetweenSamples {
    /// The margins its rows need: for every interval that dips below a row's clearance
    /// between its samples, the dip below the lower of its samples that carry rows, with
    /// [`MARGIN_HEADROOM`], at those samples; 0 elsewhere.
    pub need: SampleMargins,
    /// The least slack of any row between samples (mm): the distance that the bound of
    /// [`between_bound`] guarantees between grid points less the row's clearance, the least
    /// over every interval; `>= 0`: every row keeps its clearance at every instant.
    pub slack: f64,
    /// Where the least slack is: the family, the interval `i` (from sample `i` to `i + 1`) and
    /// the row within the sample.
    pub worst: (&'static str, usize, usize),
}

impl BetweenSamples {
    /// Whether every row keeps its clearance between samples.
    pub fn holds(&self) -> bool {
        // Rounding: a finger on the surface at the contact is exactly at its clearance.
        self.slack >= -SLACK_ROUNDING
    }
}

/// One row's path between samples: its distance on the grid, the clearance it must keep there,
/// the clearance its row asks at each sample.
struct RowPath<'a> {
    /// Distance of the centre from the set at each grid point (mm).
    d: &'a [f64],
    /// The least distance to keep on grid step `j` (mm).
    reach: &'a dyn Fn(usize) -> f64,
    /// The least distance to keep at grid point `j` (mm).
    at: &'a dyn Fn(usize) -> f64,
    /// The distance the row asks at sample `i` without its margins (mm).
    row: &'a dyn Fn(usize) -> f64,
    /// Chord, bow and rolling radius of grid step `j`.
    step: &'a dyn Fn(usize) -> (f64, f64, f64),
    /// The interval judged at the grid points only besides the fixed ones (the contact's: its
    /// end is tight by construction, so no bound from the two ends can hold there).
    pointwise: Option<usize>,
}

/// Slack per interval and the margin the row needs at each sample (see [`BetweenSamples`]).
fn row_between(n_t: usize, s: usize, path: &RowPath, need: &mut [f64]) -> (f64, usize) {
    let mut worst = (f64::INFINITY, 0);
    for i in 0..n_t {
        let slack = (i * s..(i + 1) * s)
            .map(|j| {
                let reach = (path.reach)(j);
                // The intervals that end at a given posture (the start, the final posture, the
                // contact) start or end at rest and may touch there (a placed object on its
                // support, a grasp's fingers): their ends are not the planner's to move.
                if path.pointwise == Some(i) || i == 0 || i + 1 == n_t {
                    // The given posture itself is not judged: it is what it is.
                    let at = |m: usize| {
                        if m == 0 || m == n_t * s {
                            f64::INFINITY
                        } else {
                            path.d[m] - (path.at)(m)
                        }
                    };
                    return at(j).min(at(j + 1));
                }
                let (chord, bow, round) = (path.step)(j);
                between_bound(path.d[j].min(path.d[j + 1]), chord, bow, round) - reach
            })
            .fold(f64::INFINITY, f64::min);
        if slack < worst.0 {
            worst = (slack, i);
        }
        if slack >= 0.0 {
            continue;
        }
        // The row's slack at the interval's samples that carry rows; the dip below the lower.
        let ends: Vec<usize> = [i, i + 1]
            .into_iter()
            .filter(|&e| e != 0 && e != n_t)
            .collect();
        let low = ends
            .iter()
            .map(|&e| path.d[e * s] - (path.row)(e))
            .fold(f64::INFINITY, f64::min);
        let dip = low - slack;
        for e in ends {
            need[e] = need[e].max(MARGIN_HEADROOM.0 * dip + MARGIN_HEADROOM.1);
        }
    }
    worst
}

/// A bounce problem's kinematics and its spheres' motion on the grid of [`MARGIN_SUBSTEPS`]
/// at bounce variables `x` (`None`: the problem's start, the direct movement).
fn bounce_motion(
    setting: &ArmSetting,
    thetaf: &[f64; N_JOINTS],
    free_hand: bool,
    settings: &PlannerSettings,
    x: Option<&[f64]>,
) -> (ArmKin, SphereMotion) {
    let kin = bounce_kin(setting, thetaf, free_hand, settings);
    let start;
    let x = match x {
        Some(x) => x,
        None => {
            let (lo, hi) = kin.var_bounds(settings.limit_margin);
            start = kin.start_within(&setting.theta0, &lo, &hi);
            &start
        }
    };
    let mo = sphere_motion(&kin, x, settings.n_t, settings.timing.tb, MARGIN_SUBSTEPS);
    (kin, mo)
}

/// One arm of a joint bounce problem (issue 16), for [`arms_margins`]: its setting, final
/// posture, whether its hand has a bounce posture, and its bounce variables (`None`: the
/// direct movement, the problem's start).
pub struct MovingArm<'a> {
    /// The arm's setting.
    pub setting: &'a ArmSetting,
    /// Its final posture.
    pub thetaf: &'a [f64; N_JOINTS],
    /// Whether its hand joints have a bounce posture.
    pub free_hand: bool,
    /// Its bounce variables.
    pub x: Option<&'a [f64]>,
}

/// The margins the rows between two moving arms need between samples (the family `arms` of a
/// joint bounce problem, issue 16), in `need.other[i][a * 15 + b]` (the right arm's sphere
/// `a`, the left arm's `b`), and their least slack: as for one arm's rows against the other
/// arm at rest ([`sample_margins`]), with the two centres' difference as the moving point, its
/// chord on each grid step and its bow bounded by the sum of the two spheres' bows (the second
/// derivative of a difference is at most the sum of theirs), the set a point (rolling radius
/// 0) kept at `r_a + r_b + sample_margin`.
pub fn arms_margins(arms: [MovingArm<'_>; 2], settings: &PlannerSettings) -> BetweenSamples {
    let (n_t, s) = (settings.n_t, MARGIN_SUBSTEPS);
    let motion = arms.map(|a| {
        let (kin, mo) = bounce_motion(a.setting, a.thetaf, a.free_hand, settings, a.x);
        (mo, kin.radii())
    });
    let n = robot_model::N_SPHERES;
    let (mr, rr) = &motion[0];
    let (ml, rl) = &motion[1];
    let mut need = SampleMargins {
        other: vec![vec![0.0; n * n]; n_t + 1],
        ..SampleMargins::default()
    };
    let mut col = vec![0.0; n_t + 1];
    let mut worst = (f64::INFINITY, ("arms", 0, 0));
    let grid = mr.centres.len();
    for a in 0..n {
        for b in 0..n {
            let rel: Vec<[f64; 3]> = (0..grid)
                .map(|j| {
                    let (p, q) = (mr.centres[j][a], ml.centres[j][b]);
                    [p[0] - q[0], p[1] - q[1], p[2] - q[2]]
                })
                .collect();
            let norm = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            let d: Vec<f64> = rel.iter().map(|v| norm(*v)).collect();
            let reach = rr[a] + rl[b] + settings.sample_margin;
            let w = row_between(
                n_t,
                s,
                &RowPath {
                    d: &d,
                    reach: &|_| reach,
                    at: &|_| reach,
                    row: &|_| reach,
                    step: &|j| {
                        let (u, v) = (rel[j], rel[j + 1]);
                        (
                            norm([v[0] - u[0], v[1] - u[1], v[2] - u[2]]),
                            mr.bow[j][a] + ml.bow[j][b],
                            0.0,
                        )
                    },
                    pointwise: None,
                },
                &mut col,
            );
            if w.0 < worst.0 {
                worst = (w.0, ("arms", w.1, a * n + b));
            }
            for (i, v) in col.iter_mut().enumerate() {
                need.other[i][a * n + b] = *v;
                *v = 0.0;
            }
        }
    }
    BetweenSamples {
        need,
        slack: worst.0,
        worst: worst.1,
    }
}

/// The margins a bounce problem's rows need at the movement with bounce variables `x` (`None`:
/// the problem's start, the direct movement), and whether its spheres keep their rows'
/// clearance between the samples (`docs/geometry.md`, "Between samples"): the torso, table,
/// obstacle and other-arm rows their clearance (0, 0, `obstacle_clearance`, 0; the user's
/// `sample_margin` is on top), the target rows what `bimanual check` allows (no sphere into
/// the object beyond `max(0, -eps_k(tau))`). Exact distances on a grid of
/// [`MARGIN_SUBSTEPS`] sub-steps per interval, and between grid points the bound of
/// [`between_bound`]; the interval of a grasp's or release's contact on the grid points only.
pub fn sample_margins(
    robot: &Robot,
    setting: &ArmSetting,
    thetaf: &[f64; N_JOINTS],
    free_hand: bool,
    target: Option<&TargetClearance>,
    settings: &PlannerSettings,
    x: Option<&[f64]>,
) -> BetweenSamples {
    let (n_t, s) = (settings.n_t, MARGIN_SUBSTEPS);
    let (kin, mo) = bounce_motion(setting, thetaf, free_hand, settings, x);
    let radii = kin.radii();
    let ns = radii.len();
    let p = &mo.centres;
    let mut worst = (f64::INFINITY, ("-", 0, 0));
    let mut see = |family: &'static str, r: usize, w: (f64, usize)| {
        if w.0 < worst.0 {
            worst = (w.0, (family, w.1, r));
        }
    };
    let table_of = |rows: usize| vec![vec![0.0; rows]; n_t + 1];
    let mut need = SampleMargins::default();
    let mut col = vec![0.0; n_t + 1];
    let put = |t: &mut Vec<Vec<f64>>, r: usize, col: &mut Vec<f64>| {
        for (i, v) in col.iter_mut().enumerate() {
            t[i][r] = *v;
            *v = 0.0;
        }
    };
    let d_of = |f: &dyn Fn(&[f64; 3]) -> f64, k: usize| -> Vec<f64> {
        p.iter().map(|c| f(&c[k])).collect()
    };
    // Torso: the distance in the xy-plane to its ellipse, a convex set rounded by the ellipse's
    // smallest radius of curvature.
    let t = &robot.torso;
    let (a, b) = (
        t.semi_axes[0].max(t.semi_axes[1]),
        t.semi_axes[0].min(t.semi_axes[1]),
    );
    let torso_round = b * b / a;
    let n15 = robot_model::N_SPHERES;
    need.torso = table_of(ns);
    need.table = table_of(ns);
    for k in 0..ns {
        let r = radii[k];
        let d = d_of(&|c| robot_model::rest::torso_clearance(t, *c, 0.0), k);
        let w = row_between(
            n_t,
            s,
            &RowPath {
                d: &d,
                reach: &|_| r,
                at: &|_| r,
                row: &|_| r,
                step: &|j| (mo.chord_xy[j][k], mo.bow_xy[j][k], torso_round),
                pointwise: None,
            },
            &mut col,
        );
        see("torso", k, w);
        put(&mut need.torso, k, &mut col);
        // The table: a half-space; the bound is how far the distance itself bends below its
        // chord (the sphere's z, or a held object's lowest point: `held_table_row`, whose
        // other spheres' rows are constants).
        let held = kin.carried.as_ref().filter(|o| k >= n15 && o.has_lowest());
        let floor = held_floor(robot, setting);
        if held.is_some() && k > n15 {
            continue;
        }
        let (d, reach): (Vec<f64>, f64) = match held {
            Some(o) => (
                // The exact lowest point (the row's smoothing only adds to it).
                p.iter()
                    .map(|c| o.lowest(&c[n15..n15 + o.count], 0.0) - floor)
                    .collect(),
                0.0,
            ),
            None => (d_of(&|c| c[2] - robot.table_height, k), r),
        };
        let bows = half_space_bows(&d, s);
        let w = row_between(
            n_t,
            s,
            &RowPath {
                d: &d,
                reach: &|_| reach,
                at: &|_| reach,
                row: &|_| reach,
                step: &|j| (0.0, bows[j], f64::INFINITY),
                pointwise: None,
            },
            &mut col,
        );
        see("table", k, w);
        put(&mut need.table, k, &mut col);
    }
    if !setting.obstacles.is_empty() {
        need.obstacles = table_of(setting.obstacles.len() * ns);
    }
    for (l, o) in setting.obstacles.iter().enumerate() {
        let solid = o.shape.prepared();
        let round = rolling_radius(&o.shape.kind);
        for k in 0..ns {
            if o.carried_exempt() && k >= n15 {
                continue;
            }
            let reach = radii[k] + settings.obstacle_clearance;
            let d = d_of(&|c| solid.signed_distance(*c), k);
            let w = row_between(
                n_t,
                s,
                &RowPath {
                    d: &d,
                    reach: &|_| reach,
                    at: &|_| reach,
                    row: &|_| reach,
                    step: &|j| (mo.chord[j][k], mo.bow[j][k], round),
                    pointwise: None,
                },
                &mut col,
            );
            see("obstacles", l * ns + k, w);
            put(&mut need.obstacles, l * ns + k, &mut col);
        }
    }
    let no = setting.other.spheres.len();
    if no > 0 {
        need.other = table_of(ns * no);
    }
    for k in 0..ns {
        for (j, (o, ro)) in setting
            .other
            .spheres
            .iter()
            .zip(&setting.other.radii)
            .enumerate()
        {
            // Centre to centre: the other sphere is a ball around a point.
            let reach = radii[k] + ro;
            let d = d_of(
                &|c| ((c[0] - o[0]).powi(2) + (c[1] - o[1]).powi(2) + (c[2] - o[2]).powi(2)).sqrt(),
                k,
            );
            let w = row_between(
                n_t,
                s,
                &RowPath {
                    d: &d,
                    reach: &|_| reach,
                    at: &|_| reach,
                    row: &|_| reach,
                    step: &|i| (mo.chord[i][k], mo.bow[i][k], 0.0),
                    pointwise: None,
                },
                &mut col,
            );
            see("other_arm", k * no + j, w);
            put(&mut need.other, k * no + j, &mut col);
        }
    }
    if let Some(tc) = target {
        need.target = table_of(ns);
        let contact_step = if tc.schedule.release { 0 } else { n_t };
        let solid = tc.shape.prepared();
        let round = rolling_radius(&tc.shape.kind);
        let contact: Vec<f64> = p[contact_step * s]
            .iter()
            .zip(&radii)
            .map(|(c, r)| solid.exact_clearance(*c, *r))
            .collect();
        let nf = (n_t * s) as f64;
        for k in 0..ns {
            let r = radii[k];
            let eps = |j: usize| tc.schedule.clearance(j as f64 / nf, k, contact[k]);
            // What check allows on grid step j: the larger of its ends' (the schedule is
            // monotone between its pieces' ends).
            let reach = |j: usize| r + eps(j).min(0.0).max(eps(j + 1).min(0.0));
            let d = d_of(&|c| solid.signed_distance(*c), k);
            let w = row_between(
                n_t,
                s,
                &RowPath {
                    d: &d,
                    reach: &reach,
                    at: &|j| r + eps(j).min(0.0),
                    row: &|i| r + eps(i * s),
                    step: &|j| (mo.chord[j][k], mo.bow[j][k], round),
                    pointwise: Some(if tc.schedule.release { 0 } else { n_t - 1 }),
                },
                &mut col,
            );
            see("target_clearance", k, w);
            put(&mut need.target, k, &mut col);
        }
    }
    BetweenSamples {
        need,
        slack: worst.0,
        worst: worst.1,
    }
}
