//! The paper's problems written in the modelling language: the final posture problem Pa
//! (eqs. 6 to 10) and the bounce posture problem Pb (eqs. 11 to 15).

use crate::costs::{add_terms, CostContext, CostUse};
use crate::error::PlanError;
use crate::expr::ProblemKind;
use crate::families::{
    CollisionRows, HeldLowestPoint, LiftOffRows, ObstacleRows, OtherArmRows, PoseMode, PoseRows,
    TableRows, TargetRows, TorsoRows, TrajectoryJoints,
};
use crate::kin::{ArmKin, Layout};
use crate::trajectory::{bounce, direct, samples, Timing};
use nlp_core::{Class, IndexSet, Model, Sel, Vars};
use robot_model::{ArmModel, CarriedObject, Robot, Solid, N_JOINTS};
use std::sync::Arc;

/// Settings of the planner shared by every problem.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannerSettings {
    /// Duration and bounce time.
    pub timing: Timing,
    /// Number of time steps N_T: samples t_i = i T_d / N_T, i = 1..=N_T, carry the constraints.
    pub n_t: usize,
    /// Pose rows as squared norms (the paper) or equalities.
    pub pose_mode: PoseMode,
    /// Bound of `|h1|^2` (mm^2) in squared mode (HUMP's 1 mm^2, aros-facts.md).
    pub delta_pos: f64,
    /// Bound of `|h2|^2` in squared mode (the paper's delta = 1e-3).
    pub delta_or: f64,
    /// Clearance of the obstacle rows (mm; HUMP's 5, aros-facts.md).
    pub obstacle_clearance: f64,
    /// The approach clearance schedule eps(t) of eq. (14): `(tau_end, clearance)` pieces in
    /// increasing `tau_end < 1`; after the last piece the clearance closes continuously onto the
    /// contact at tau = 1 ([`TargetClearance`]; as printed the row is infeasible at tau = 1,
    /// where the fingers touch the object: aros-facts.md, readings).
    pub target_clearance: Vec<(f64, f64)>,
    /// Solutions keep this far inside the arm's joint limits (rad; HUMP keeps 1 degree).
    pub limit_margin: f64,
    /// A user margin (mm) added on top to the torso, table, other-arm and target rows of a
    /// bounce problem (default 0). Those rows hold at the samples only; what keeps them
    /// between samples is the margins derived from the motion ([`sample_margins`], issue 11,
    /// section 3), which replaced this setting's former 0.5 mm (it covered the toy-vehicle
    /// task at N_T = 20, not a small scene at N_T = 7 or 10, which dipped 1 to 1.8 mm into the
    /// table between samples).
    pub sample_margin: f64,
    /// Screening of the bounce problems (issue 6): solve with only the obstacle and other-arm
    /// pairs that come within [`SCREEN_DISTANCE`] of contact along the direct movement, check
    /// every row at the solution, and solve again with the pairs near the solution added while
    /// any row is violated. The answer satisfies every row; the optimum may differ from the
    /// unscreened one by the solver's tolerance. Off by default.
    pub screening: bool,
    /// Solve every problem by working sets ([`backends::working_set`]): first with the rows
    /// that can become active within a short step of the start, then with the rows violated or
    /// nearly active at each answer added, until the answer satisfies every row. Off by
    /// default.
    pub working_set: bool,
    /// Starts of each bounce problem ([`backends::solve_multistart`]): its own start and
    /// `bounce_starts - 1` perturbed copies, the best verified local optimum kept. These
    /// problems have several local optima, and which one a solver reaches from one start is
    /// chaotic (BENCHMARKS.md). Every cost term is non-negative, so a first start verified at
    /// objective 0 ends the search. Default 8; 1 solves from the problem's start only.
    pub bounce_starts: usize,
    /// Half-width of the perturbation of each variable of the other starts (rad; default 0.3:
    /// on the toy-vehicle task it reaches every bounce optimum that Ipopt's path reaches, and
    /// better ones, within 8 starts; see BENCHMARKS.md).
    pub start_spread: f64,
}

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

impl Default for PlannerSettings {
    fn default() -> Self {
        Self {
            timing: Timing::default(),
            n_t: 20,
            pose_mode: PoseMode::Equality,
            delta_pos: 1.0,
            delta_or: 1e-3,
            obstacle_clearance: 5.0,
            target_clearance: vec![(0.8, 50.0)],
            limit_margin: 1f64.to_radians(),
            sample_margin: 0.0,
            screening: false,
            working_set: false,
            bounce_starts: 8,
            start_spread: 0.3,
        }
    }
}

/// Bounds of the number of time steps N_T (issue 12, item 9). Below 2 the trajectory has no
/// inner sample. Above [`N_T_MAX`] the bounce problems grow beyond what the planner solves in
/// minutes on the project's 2-core machine: P1b takes 1.6 s at N_T = 100 (BENCHMARKS.md,
/// "Scaling of movement 1's bounce problem"), about linear in N_T, so N_T = 1000 is about 16 s
/// per bounce problem and a few minutes for the toy-vehicle task; `bimanual check` resamples at
/// ten times N_T. A choice of this project.
pub const N_T_MIN: usize = 2;
/// See [`N_T_MIN`].
pub const N_T_MAX: usize = 1000;
/// Range of the movement duration T_d (s). The paper's movements last 1 s (section 3); the
/// hand's speed grows as 1/T_d and its jerk as 1/T_d^3, so 0.1 s (ten times the paper's
/// speeds) to 60 s covers every human-like movement and keeps the measures finite. A choice
/// of this project.
pub const TD_RANGE: (f64, f64) = (0.1, 60.0);
/// Largest number of starts of a bounce problem (each start is a whole solve). A choice of
/// this project.
pub const BOUNCE_STARTS_MAX: usize = 1000;
/// Largest margin inside the joint limits (rad): 0.2 rad (11.5 degrees) of ranges that are 140
/// to 330 degrees wide (`robot-model/data/aros.toml`). A choice of this project.
pub const LIMIT_MARGIN_MAX: f64 = 0.2;
/// Largest user sample margin (mm), far beyond the dips between samples that the derived
/// margins cover (a few mm at coarse N_T; [`PlannerSettings::sample_margin`]). A choice of
/// this project.
pub const SAMPLE_MARGIN_MAX: f64 = 100.0;
/// Largest obstacle and target clearance (mm): about the arm's reach (Lu + Ll + Lh = 1044 mm,
/// `robot-model/data/aros.toml`); a larger clearance keeps every obstacle out of reach. A
/// choice of this project.
pub const CLEARANCE_MAX: f64 = 1000.0;

/// Memory the planner takes per row of its largest bounce problem (bytes), measured: the peak
/// resident size of `bimanual plan scenarios/toy-vehicle.toml` (default settings, 2-core
/// machine) is 22.7 MB at N_T = 20 and 89.1 MB at N_T = 200 (`/usr/bin/time -f %M`, issue 12),
/// 0.37 MB more per step of N_T, whose largest bounce problem (P2b) has 507 rows per step:
/// 730 bytes per row, rounded up.
pub const BYTES_PER_ROW: f64 = 750.0;
/// Memory the planner takes besides its rows (bytes): the same measurement's intercept
/// (15 MB), rounded up.
pub const BYTES_BASE: f64 = 20e6;
/// The most memory a plan may be estimated to need (bytes): 4 GiB, a sixth of the project's
/// 24 GiB machines, which builds and other users share. A choice of this project.
pub const MEMORY_BOUND: f64 = 4.0 * 1024.0 * 1024.0 * 1024.0;

/// An upper bound of the rows of a bounce problem with `n_t` steps in a scene of `objects`
/// objects: at each step, each sphere of the moving arm and of what it carries
/// ([`robot_model::N_SPHERES`] + [`crate::expr::MAX_OBJECT_SPHERES`]) against the torso, the
/// table, every object and each sphere of the idle arm and of what it holds; plus the joints
/// (9) and the target clearance (one row per sphere of the arm).
pub fn bounce_rows_bound(n_t: usize, objects: usize) -> usize {
    bounce_rows_bound_with(n_t, objects, crate::expr::MAX_OBJECT_SPHERES)
}

/// [`bounce_rows_bound`] where a held object has up to `carried` spheres (a box's covering
/// has up to [`crate::sequence::BOX_SPHERES`]).
pub fn bounce_rows_bound_with(n_t: usize, objects: usize, carried: usize) -> usize {
    let spheres = robot_model::N_SPHERES + carried;
    n_t * (spheres * (2 + objects + spheres) + 9 + robot_model::N_SPHERES)
}

/// The memory (bytes) the planner is estimated to need for `n_t` steps and `objects` objects,
/// a held object having up to `carried` spheres: [`BYTES_BASE`] + [`BYTES_PER_ROW`] per row of
/// [`bounce_rows_bound_with`].
pub fn memory_estimate(n_t: usize, objects: usize, carried: usize) -> f64 {
    BYTES_BASE + BYTES_PER_ROW * bounce_rows_bound_with(n_t, objects, carried) as f64
}

impl PlannerSettings {
    /// Checks the settings, naming the field at fault as the scenario file names it
    /// (`n_t`, `limit_margin_deg`, `target_clearance[0][1]`) with its value in the file's
    /// unit and the range it must be in: a [`PlanError::Setting`].
    pub fn validate(&self) -> Result<(), PlanError> {
        let bad = |field: &str, value: String, expected: String| PlanError::Setting {
            field: field.to_string(),
            value,
            expected,
        };
        // 1e-300 as `1e-300`, not as 300 digits.
        let num = |v: f64| {
            if v != 0.0 && v.is_finite() && !(1e-4..1e6).contains(&v.abs()) {
                format!("{v:e}")
            } else {
                format!("{v}")
            }
        };
        let within = |field: &str, v: f64, lo: f64, hi: f64, unit: &str| {
            if v >= lo && v <= hi {
                Ok(())
            } else {
                Err(bad(
                    field,
                    format!("{}{unit}", num(v)),
                    format!("{lo}{unit} to {hi}{unit}"),
                ))
            }
        };
        let (lo, hi) = TD_RANGE;
        within("td", self.timing.td, lo, hi, " s")?;
        if !(self.timing.tb > 0.0 && self.timing.tb < 1.0) {
            return Err(bad(
                "tb",
                num(self.timing.tb),
                "a fraction of T_d strictly between 0 and 1".into(),
            ));
        }
        if !(N_T_MIN..=N_T_MAX).contains(&self.n_t) {
            return Err(bad(
                "n_t",
                self.n_t.to_string(),
                format!("{N_T_MIN} to {N_T_MAX}"),
            ));
        }
        for (f, v, unit) in [
            ("delta_pos", self.delta_pos, " mm^2"),
            ("delta_or", self.delta_or, ""),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(bad(
                    f,
                    format!("{}{unit}", num(v)),
                    "a positive number".into(),
                ));
            }
        }
        within(
            "obstacle_clearance",
            self.obstacle_clearance,
            0.0,
            CLEARANCE_MAX,
            " mm",
        )?;
        if !(self.sample_margin >= 0.0 && self.sample_margin < SAMPLE_MARGIN_MAX) {
            return Err(bad(
                "sample_margin",
                format!("{} mm", num(self.sample_margin)),
                format!("0 mm to less than {SAMPLE_MARGIN_MAX} mm"),
            ));
        }
        if !(1..=BOUNCE_STARTS_MAX).contains(&self.bounce_starts) {
            return Err(bad(
                "bounce_starts",
                self.bounce_starts.to_string(),
                format!("1 to {BOUNCE_STARTS_MAX}"),
            ));
        }
        within(
            "start_spread",
            self.start_spread,
            0.0,
            std::f64::consts::PI,
            " rad",
        )?;
        // The file gives this one in degrees.
        if !(self.limit_margin >= 0.0 && self.limit_margin < LIMIT_MARGIN_MAX) {
            return Err(bad(
                "limit_margin_deg",
                format!("{} deg", num(self.limit_margin.to_degrees())),
                format!(
                    "0 deg to less than {:.2} deg ({LIMIT_MARGIN_MAX} rad)",
                    LIMIT_MARGIN_MAX.to_degrees()
                ),
            ));
        }
        let mut last = 0.0;
        for (k, &(t, c)) in self.target_clearance.iter().enumerate() {
            if !(t > last && t < 1.0) {
                return Err(bad(
                    &format!("target_clearance[{k}][0]"),
                    num(t),
                    format!("a tau_end above the previous piece's ({last}) and below 1 (the contact is at 1)"),
                ));
            }
            if !(0.0..=CLEARANCE_MAX).contains(&c) {
                return Err(bad(
                    &format!("target_clearance[{k}][1]"),
                    format!("{} mm", num(c)),
                    format!("0 mm to {CLEARANCE_MAX} mm"),
                ));
            }
            last = t;
        }
        Ok(())
    }
}

/// The clearance rows of eq. (14) between the moving arm and the object it grasps (rows
/// while the hand approaches and closes on it) or releases (while it opens and leaves), with
/// the contact written into the schedule (issue 11).
///
/// With `u = tau` for a grasp and `u = 1 - tau` for a release (so that the contact is at
/// `u = 1`), the settings' pieces give the approach clearance `eps_a(u)` up to their last end
/// `u_0`; sphere `k`, whose clearance from the object at the contact posture is `c_k` (the
/// final posture of a grasp, the start of a release), keeps at every sample
///
/// `eps_k(u) = eps_a(u) w(u) + min(c_k, 0) (1 - w(u))`,
///
/// with `w = 1` up to `u_0` and `w(u) = ((1 - u) / (1 - u_0))^3` after. The schedule is
/// continuous, equals the approach clearance until `u_0` and the contact at `u = 1`, and
/// approaches the contact to third order, faster than the movement itself, whose bounce term
/// leaves the contact posture quadratically (the joints' velocity vanishes at the ends): the
/// hand opens on the way and closes onto the surface at the end. A sphere away from the object at the contact (`c_k >= 0`) is
/// never inside it; a finger sphere in contact overlaps it by at most `-c_k`, and by less the
/// farther from the contact. Only finger spheres may be in contact: for the others
/// `min(c_k, 0)` is replaced by 0, so a palm inside the object makes the problem infeasible.
#[derive(Clone, Debug, PartialEq)]
pub struct TargetClearance {
    /// The object, as declared, where it is during the movement.
    pub shape: Solid,
    /// The clearance it keeps over time.
    pub schedule: ContactSchedule,
}

/// The schedule of [`TargetClearance`], apart from the object: what the planner's rows and
/// `check` apply.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactSchedule {
    /// The approach schedule `(u_from, u_to, clearance mm)`: contiguous pieces from `u = 0`.
    pub pieces: Vec<(f64, f64, f64)>,
    /// The contact is at the start (a release) rather than at the end (a grasp).
    pub release: bool,
}

/// The first sphere of the fingers in an arm's sphere list (spheres 7 to 15 of
/// aros-facts.md's list, 0-based 6 to 14): the spheres that may touch a grasped object.
pub const FIRST_FINGER_SPHERE: usize = 6;

impl TargetClearance {
    /// For a grasp: the settings' schedule from tau = 0, then the closing onto the object.
    pub fn grasp(shape: Solid, settings: &PlannerSettings) -> Self {
        Self {
            shape,
            schedule: ContactSchedule::new(&settings.target_clearance, false),
        }
    }

    /// For a release: the grasp schedule mirrored in time (the hand opens, then leaves).
    pub fn release(shape: Solid, settings: &PlannerSettings) -> Self {
        Self {
            shape,
            schedule: ContactSchedule::new(&settings.target_clearance, true),
        }
    }
}

impl ContactSchedule {
    /// From the settings' `(tau_end, clearance)` pieces (`target_clearance`).
    pub fn new(target_clearance: &[(f64, f64)], release: bool) -> Self {
        let mut from = 0.0;
        let pieces = target_clearance
            .iter()
            .map(|&(to, c)| {
                let p = (from, to, c);
                from = to;
                p
            })
            .collect();
        Self { pieces, release }
    }

    /// `u` of `tau`: the time towards the contact.
    fn u(&self, tau: f64) -> f64 {
        if self.release {
            1.0 - tau
        } else {
            tau
        }
    }

    /// The approach clearance and the ramp weight `(eps_a(u), w(u))` at `tau`.
    pub fn approach(&self, tau: f64) -> (f64, f64) {
        let u = self.u(tau);
        let Some(&(_, u0, last)) = self.pieces.last() else {
            // No schedule: nothing but the contact.
            return (0.0, 0.0);
        };
        if let Some(&(_, _, c)) = self
            .pieces
            .iter()
            .find(|(a, b, _)| u >= *a - 1e-12 && u <= *b + 1e-12)
        {
            return (c, 1.0);
        }
        let s = ((1.0 - u) / (1.0 - u0)).clamp(0.0, 1.0);
        (last, s * s * s)
    }

    /// The clearance `eps_k(tau)` (mm) of sphere `k` whose clearance at the contact posture is
    /// `contact` (mm).
    pub fn clearance(&self, tau: f64, k: usize, contact: f64) -> f64 {
        let (eps, w) = self.approach(tau);
        let touch = if (FIRST_FINGER_SPHERE..robot_model::N_SPHERES).contains(&k) {
            contact.min(0.0)
        } else {
            0.0
        };
        eps * w + touch * (1.0 - w)
    }

    /// The overlap with the object (mm, `>= 0`) that the schedule allows sphere `k` at `tau`:
    /// what `check` accepts.
    pub fn allowed_overlap(&self, tau: f64, k: usize, contact: f64) -> f64 {
        (-self.clearance(tau, k, contact)).max(0.0)
    }
}

/// An obstacle of a problem.
#[derive(Clone, Debug, PartialEq)]
pub struct Obstacle {
    /// The scene object's name (row labels use it).
    pub name: String,
    /// Its solid, as declared.
    pub shape: Solid,
    /// The carried object's spheres are exempt against it (the support an object is placed on).
    pub exempt_carried: bool,
    /// The carried object rests on it at the start (issue 16: the base lifted from its
    /// stand): its spheres are exempt against it, and its lowest point keeps above the
    /// obstacle's top instead (the table row's floor, [`held_floor`]), which keeps it clear
    /// of the whole obstacle.
    pub carried_rests: bool,
}

impl Obstacle {
    /// Whether the carried object's spheres are exempt against it.
    pub fn carried_exempt(&self) -> bool {
        self.exempt_carried || self.carried_rests
    }
}

/// The highest point of a solid (mm): exact for a box, an upper bound (its bounding box's) for
/// a cylinder or an ellipsoid that is not upright.
pub fn solid_top(s: &Solid) -> f64 {
    let r = s.rotation();
    let h = s.kind.half_extents();
    s.centre[2] + (0..3).map(|j| r[2][j].abs() * h[j]).sum::<f64>()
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

/// The other arm, at rest during this arm's movement.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OtherArm {
    /// Its sphere centres in W (mm), its carried object's included.
    pub spheres: Vec<[f64; 3]>,
    /// Their radii (mm).
    pub radii: Vec<f64>,
}

/// What one arm's problem is about.
#[derive(Clone, Debug)]
pub struct ArmSetting {
    /// The arm's model.
    pub arm: ArmModel,
    /// The start posture theta_0 (rad).
    pub theta0: [f64; N_JOINTS],
    /// What the hand holds.
    pub carried: Option<CarriedObject>,
    /// The obstacles.
    pub obstacles: Vec<Obstacle>,
    /// The other arm.
    pub other: OtherArm,
    /// Cost terms with their weights.
    pub costs: Vec<CostUse>,
    /// Rows of the obstacles and the target as the smooth relaxation
    /// ([`ArmSetting::inscribed`]) rather than exact distances to the declared solids.
    pub relaxed: bool,
}

impl ArmSetting {
    /// The smooth relaxation of the setting (issue 11): the obstacle and target rows of the
    /// ellipsoids inscribed in the declared solids ([`robot_model::PreparedSolid::relaxed_row`],
    /// the model before issue 11). Its rows are smooth everywhere and weaker than the declared
    /// solids'; the planner solves it first and then the true problem from its
    /// answer, which is already feasible and optimal when no row of a declared rim, edge or
    /// corner binds (then in 0 iterations). Solvers started at the home posture get lost in
    /// the kinks of the exact distances (P1a: 19.95 rad^2 with Ipopt, no answer with the SQP,
    /// against 1.6646 through the relaxation).
    pub fn inscribed(&self) -> Self {
        Self {
            relaxed: true,
            ..self.clone()
        }
    }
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
/// [`crate::costs`]: no term is named here.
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

/// A held object whose lowest point is closer than this to the table (or a support's top) at
/// the start stands on it (mm).
pub const STANDING: f64 = 1e-3;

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
    let slack = crate::families::HELD_TABLE_SMOOTHING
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
        crate::trajectory::sample_postures(&theta0, &thetaf, &thetab, tb, &taus)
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
        let d = d_of(&|c| crate::check::torso_clearance(t, *c, 0.0), k);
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
