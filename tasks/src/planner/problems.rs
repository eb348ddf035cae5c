//! The paper's problems written in the modelling language: the final posture problem Pa
//! (eqs. 6 to 10) and the bounce posture problem Pb (eqs. 11 to 15).

use super::margins::{joint_limit_bounds, margin_at, SampleMargins};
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
use nlp_core::{Block, Class, IndexSet, Model, Sel, Vars};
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

/// How far (in the row's units) a row of a bounce problem's last sample may be above its
/// bound at the given final posture and still be bounded at its value instead (issue 24). That
/// sample's posture is given (the final posture problem's answer, accepted by its recheck
/// within the backends' feasibility tolerance, 1e-6): its rows are constants of the bounce
/// problem, and a constant above its bound by a rounding-size amount (4.3e-16 against the
/// torso, 2.7e-14 against an obstacle, where the final posture ended on its row) is a
/// violation that no step repairs, so the SQP's elastic subproblem stops at its start and
/// every start fails. Bounded at its value, the row says what the given posture is; larger
/// violations are left to fail as they are. A choice of this project.
pub const GIVEN_TOLERANCE: f64 = 1e-6;

/// Adds the collision families (torso, table, obstacles, other arm) over `blocks` x spheres,
/// as one group: a block computes the arm's spheres once for the rows of all four (issue 6).
/// `given`: the block of the sample whose posture is given (a bounce problem's last, `n_t`),
/// whose rows are bounded as [`GIVEN_TOLERANCE`] says.
#[allow(clippy::too_many_arguments)]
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
    given: Option<usize>,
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
    // The rows of the sample whose posture is given (a bounce problem's last) are constants:
    // one that the given posture violates by at most GIVEN_TOLERANCE is bounded at its value.
    let allowed = given.map(|i| {
        let x0 = kin.vars_of(&setting.theta0);
        let lens: Vec<usize> = members.iter().map(|(_, r)| r.len()).collect();
        let mut out = vec![0.0; lens.iter().sum()];
        block.eval(&[i], &x0, &mut out);
        let mut rest = &out[..];
        let per: Vec<Vec<f64>> = lens
            .iter()
            .map(|&l| {
                let (mine, more) = rest.split_at(l);
                rest = more;
                mine.iter()
                    .map(|&v| {
                        if v > 0.0 && v <= GIVEN_TOLERANCE {
                            v
                        } else {
                            0.0
                        }
                    })
                    .collect()
            })
            .collect();
        (i, per)
    });
    let mut g = m.constraint_group("collisions", blocks, block).reads(&[x]);
    for (mi, (name, rows)) in members.into_iter().enumerate() {
        g = match allowed.as_ref().map(|(i, a)| (*i, &a[mi])) {
            Some((i, a)) if a.iter().any(|&v| v > 0.0) => {
                let (a, dims) = (a.clone(), rows.dims().to_vec());
                g.member_with(name, rows, move |t| {
                    let flat = t[1..]
                        .iter()
                        .zip(&dims)
                        .fold(0, |f, (&v, d)| f * d.len() + (v - d.value(0)));
                    let up = if t[0] == i { a[flat] } else { 0.0 };
                    (f64::NEG_INFINITY, up)
                })
            }
            _ => g.member(name, rows, f64::NEG_INFINITY, 0.0),
        };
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
        None,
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

pub(super) fn bounce_kin(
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
/// added to the rows ([`sample_margins`](super::margins::sample_margins); `None`: the rows hold at the samples only, with the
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
/// ([`sample_margins`](super::margins::sample_margins); `None`: none).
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
    // Eq. (12): the joints along the trajectory within the limits (a linear family), at the
    // samples and between them (issue 24: `joint_limit_bounds`).
    let joints: Vec<usize> = if free_hand {
        (0..N_JOINTS).collect()
    } else {
        (0..7).collect()
    };
    let jnames: Vec<String> = joints.iter().map(|j| format!("j{}", j + 1)).collect();
    let limits = joint_limit_bounds(
        &kin,
        &joints,
        settings.limit_margin,
        settings.timing.tb,
        n_t,
    );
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
    .bounds_with(move |i| limits[i[0]][i[1]])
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
        Some(n_t),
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
