//! Checking a plan against the scenario it pins ([`check_plan`]): the task (the table, the
//! scene, what each hand holds, the exemptions below, every target, the settings) is
//! re-derived from the scenario and the robot by [`task::derive`] and replaces what the plan
//! says of it, every difference a [`ViolationKind::Task`] violation (issue 25). Then every
//! segment is resampled at [`REFINE`] times
//! the planner's time resolution (`REFINE * n_t` steps per segment, from the segment's own
//! `theta0`, `thetaf`, `thetab`, `td`, `tb`) and checked with exact geometry:
//!
//! * joint limits of both arms (arm and hand joints) within [`JOINT_TOLERANCE`] rad;
//! * each segment with a target ends with the grasp point `H + d_HO z7` within
//!   [`POSITION_TOLERANCE`] mm of `x_tar` and `x7` within [`ORIENTATION_TOLERANCE_DEG`] degrees
//!   of `z_tar`;
//! * no collision, [`PENETRATION_TOLERANCE`] mm allowed: every sphere of the moving arm and
//!   the cylinder it carries, and at every sample also the idle arm and the cylinder it holds
//!   (at rest at `idle_posture`; against the torso, the table and the scene, but an object it
//!   has just `placed`), against the torso (exact distance to the elliptic cylinder's boundary
//!   in the xy-plane, minus the radius), the table (`z - r - h_table`, with the
//!   robot's `table_height`), every object of the movement's scene (the exact distance to the declared
//!   cylinder, box or ellipsoid, [`robot_model::PreparedSolid::exact_clearance`]: issue 11)
//!   and the idle arm's spheres and held cylinder. A held object is its cylinder
//!   (`carried.cylinder` placed by frame 7), measured by [`robot_model::convex`]: exactly
//!   against a sphere and the table, by GJK against the torso's cross-section (its shadow),
//!   the scene's solids and another held cylinder; an overlap of two solids is reported with a
//!   lower bound of its depth. `Geometry` holds these pairs and exemptions for `check` and
//!   the 3D view; each movement also gives its smallest clearance with held objects as the
//!   planner's covering spheres (`carried.local_centres`, `model_min_clearance`).
//!
//! Exemptions (derived from the movement's kind; the plan's `movement.exempt` is compared), as
//! narrow as the contact: a `carried` object is never an
//! obstacle (it moves with the hand); a `support` object is not an obstacle of the carried
//! object's spheres (the arm's spheres are checked against it); an object the idle hand has
//! just `placed` is not an obstacle of that hand. The object a movement grasps (`grasped`: in
//! the scene, or in the idle hand for a hand-over) or releases (`released`, in the idle hand) is
//! measured as its declared solid (a held one from `idle_carried.cylinder`) against every
//! sphere of the moving arm at every sample, and may be overlapped only as the contact
//! schedule allows ([`ContactCheck`], [`crate::scenario::semantics::ContactSchedule`]): nothing at all
//! but the finger spheres, nothing before the schedule closes onto the contact, at most the
//! depth at the contact posture (the end of a grasp, the start of a release), where each finger
//! sphere's centre must be on or outside the surface. A grasped object is exempt only for the
//! hand that grasps it (the movement's `object`): in a reach of both hands (issue 16) the
//! second hand's goal is `second.object`, measured the same way against the second arm's
//! spheres (`second_contact`), and a goal of one hand stays an obstacle of the other arm.
//!
//! Collisions between samples of the planner's grid are reported as they are found: the planner
//! constrains only its samples (aros-facts.md, "Sampled time lets collisions through").

// The checks are written `!(value <= tolerance)` on purpose: a NaN (a corrupted or edited
// plan) must fail them, which `value > tolerance` would not.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::motion::kin::SPHERE_NAMES;
use crate::plan::Plan;
use crate::scenario::semantics::{
    ContactSchedule, FIRST_FINGER_SPHERE, HELD_TOGETHER, HELD_TOGETHER_AXIS,
};
use crate::scenario::Scenario;
use robot_model::convex::{clearance as convex_clearance, Ball, Convex, Shadow, TorsoSection};
use robot_model::distance::point_ellipsoid;
use robot_model::rest::torso_clearance;
pub use robot_model::rest::PENETRATION_TOLERANCE;
use robot_model::{Arm, PreparedSolid, Robot, Torso, N_JOINTS};
use serde::Serialize;
use std::fmt;

/// Refinement of the planner's time resolution: a segment is checked at `REFINE * n_t` steps.
pub const REFINE: usize = 10;
/// Tolerance on the joint limits (rad).
pub const JOINT_TOLERANCE: f64 = 1e-9;
/// Tolerance on the grasp point's distance from `x_tar` (mm).
pub const POSITION_TOLERANCE: f64 = 1.0;
/// Tolerance on the angle between `x7` and `z_tar` (degrees).
pub const ORIENTATION_TOLERANCE_DEG: f64 = 2.0;
/// The 3D view's display rule (not `check`'s): it leaves out a grasped object where the last
/// segment's normalised time exceeds this.
pub const GRASP_TAU: f64 = 0.8;
/// Largest difference allowed between a recorded sample time and the segments' (s).
pub const SAMPLE_TIME_TOLERANCE: f64 = 1e-9;
/// Largest difference allowed between a recorded joint sample and the segments' (rad).
pub const SAMPLE_JOINT_TOLERANCE: f64 = 1e-9;
/// Largest distance allowed between a recorded `hand_path` point and the segments' (mm).
pub const SAMPLE_HAND_TOLERANCE: f64 = 1e-6;

mod validate;

pub use validate::MalformedPlan;
pub mod task;

/// Why the scenario of a plan cannot be had (issue 25).
#[derive(Debug, thiserror::Error)]
pub enum ScenarioPinError {
    /// The plan names no scenario.
    #[error("plan `{plan}` does not pin the scenario it was made from (no `scenario_file` / `scenario_sha256`): check derives the task from the scenario; plan it again")]
    Missing {
        /// The plan file.
        plan: std::path::PathBuf,
    },
    /// The scenario cannot be read or is not valid.
    #[error("plan `{plan}`: scenario `{scenario}`: {message}")]
    Scenario {
        /// The plan file.
        plan: std::path::PathBuf,
        /// The scenario file.
        scenario: std::path::PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The scenario is not the one the plan was made from.
    #[error("plan `{plan}` was made from the scenario of SHA-256 {recorded}, but `{scenario}` has SHA-256 {found}: the plan is not checked against another scenario")]
    Hash {
        /// The plan file.
        plan: std::path::PathBuf,
        /// The scenario file.
        scenario: std::path::PathBuf,
        /// The hash the plan records.
        recorded: String,
        /// The hash of the file found.
        found: String,
    },
}

/// The scenario a plan was made from: `given`, else the plan's `scenario_file` resolved
/// against the folder of the plan file `plan_path`; its text must have the plan's
/// `scenario_sha256` (and its robot the plan's `robot_sha256`, which [`check_plan`] compares).
pub fn plan_scenario(
    plan: &Plan,
    plan_path: &std::path::Path,
    given: Option<&std::path::Path>,
) -> Result<Scenario, ScenarioPinError> {
    if plan.scenario_sha256.is_empty() || (plan.scenario_file.is_empty() && given.is_none()) {
        return Err(ScenarioPinError::Missing {
            plan: plan_path.to_path_buf(),
        });
    }
    let file = match given {
        Some(g) => g.to_path_buf(),
        None => {
            let dir = match plan_path.parent() {
                Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
                _ => std::path::PathBuf::from("."),
            };
            dir.join(&plan.scenario_file)
        }
    };
    let fail = |message: String| ScenarioPinError::Scenario {
        plan: plan_path.to_path_buf(),
        scenario: file.clone(),
        message,
    };
    let text = crate::files::read_bounded(&file, crate::files::SCENARIO_FILE_LIMIT, "a scenario")
        .map_err(|e| fail(format!("cannot read it: {e}")))?;
    let found = crate::files::sha256_hex(text.as_bytes());
    if found != plan.scenario_sha256 {
        return Err(ScenarioPinError::Hash {
            plan: plan_path.to_path_buf(),
            scenario: file,
            recorded: plan.scenario_sha256.clone(),
            found,
        });
    }
    Scenario::from_str_at(&text, &file.display().to_string(), file.parent())
        .map_err(|e| fail(e.to_string()))
}
pub(crate) use validate::{parse_plan, Carried, Mov};

/// What a violation is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum ViolationKind {
    /// A joint beyond its limit; amount in rad.
    JointLimit,
    /// The grasp point off the target; amount: the distance (mm).
    TargetPosition,
    /// `x7` off `z_tar`; amount: the angle (degrees).
    TargetOrientation,
    /// Two bodies overlapping; amount: the penetration depth (mm).
    Collision,
    /// A recorded sample time differs from the segments'; amount: the difference (s).
    SampleTime,
    /// A recorded joint sample (`right`, `left`) differs from the segments'; amount (rad).
    SampleJoint,
    /// A recorded `hand_path` point differs from the segments'; amount: the distance (mm).
    SampleHandPath,
    /// The sequence does not hold together (continuity, holding, statuses, scenes); amount:
    /// the difference where there is one (rad or mm, as the text says), else 0.
    Sequence,
    /// What the plan says of the task differs from what the scenario and the robot define
    /// (issue 25): a kind, an object, a target, a held object, an exemption, the scene, a
    /// setting; `check` judges by the scenario's. Amount: the difference where there is one.
    Task,
}

impl ViolationKind {
    /// Unit of the amount.
    pub fn unit(self) -> &'static str {
        match self {
            ViolationKind::JointLimit | ViolationKind::SampleJoint => "rad",
            ViolationKind::TargetOrientation => "deg",
            ViolationKind::SampleTime => "s",
            ViolationKind::Sequence | ViolationKind::Task => "",
            _ => "mm",
        }
    }
}

/// One violation, aggregated over the samples where it occurs: the worst one is kept.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Violation {
    /// The movement's `index` in the plan.
    pub movement: usize,
    /// Time of the worst sample within the movement (s).
    pub time: f64,
    /// What kind.
    pub kind: ViolationKind,
    /// What is violated, e.g. ``sphere `left.wrist` into `blue_column` ``.
    pub what: String,
    /// By how much, at the worst sample, in [`ViolationKind::unit`].
    pub amount: f64,
    /// Number of samples where it occurs.
    pub samples: usize,
}

/// The smallest clearance of a movement and where it is.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MinClearance {
    /// Clearance (mm), negative for a penetration.
    pub clearance: f64,
    /// Time within the movement (s).
    pub time: f64,
    /// The body: a sphere, e.g. `left.f1_tip`, a held object's cylinder (`magenta_column`) or,
    /// in `model_min_clearance`, one of its covering spheres (`magenta_column#3`).
    pub sphere: String,
    /// The obstacle: `torso`, `table`, a scene object, or an idle arm sphere (`right.elbow`).
    pub obstacle: String,
}

/// The result of one movement.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MovementCheck {
    /// The movement's `index`.
    pub index: usize,
    /// Its name.
    pub name: String,
    /// The moving arm.
    pub arm: String,
    /// Samples checked.
    pub samples: usize,
    /// The smallest clearance over all non-exempt pairs, against the declared shapes: a held
    /// object as its cylinder (issue 11).
    pub min_clearance: Option<MinClearance>,
    /// The same with a held object as the planner models it, the spheres that contain its
    /// cylinder (`carried.local_centres`, `carried.radius`): at most `min_clearance`.
    pub model_min_clearance: Option<MinClearance>,
    /// The largest grasp point error over the segments with a target (mm).
    pub position_error: Option<f64>,
    /// The largest angle between `x7` and `z_tar` (degrees).
    pub orientation_error_deg: Option<f64>,
    /// The smallest distance of a joint of either arm inside its limits (rad, negative beyond).
    pub joint_margin: f64,
    /// The grasp or release of the movement, if any.
    pub contact: Option<ContactCheck>,
    /// In a reach of both hands, the second hand's grasp.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub second_contact: Option<ContactCheck>,
}

/// The contact of a grasp or a release (issue 11): the only place where spheres may overlap an
/// object, by no more than [`crate::scenario::semantics::ContactSchedule::allowed_overlap`] (finger
/// spheres only, the most at the contact itself, where each sphere's centre must be on or
/// outside the object's surface).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ContactCheck {
    /// The object grasped or released.
    pub object: String,
    /// `grasp` (contact at the end of the last segment) or `release` (at the start of the
    /// first).
    pub kind: &'static str,
    /// The spheres that overlap the object at the contact, with the depth (mm).
    pub touching: Vec<(String, f64)>,
    /// The smallest margin over the movement of any sphere against the object beyond what the
    /// schedule allows it (mm: clearance plus the allowed overlap; negative fails).
    pub min_margin: Option<MinClearance>,
}

/// What [`check_plan`] found.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CheckReport {
    /// Steps per segment as a multiple of `n_t` ([`REFINE`]).
    pub refine: usize,
    /// Per movement.
    pub movements: Vec<MovementCheck>,
    /// Every violation, in the order found.
    pub violations: Vec<Violation>,
}

impl CheckReport {
    /// No violation.
    pub fn passed(&self) -> bool {
        self.violations.is_empty()
    }
}

struct Recorder {
    movement: usize,
    violations: Vec<Violation>,
}

impl Recorder {
    fn record(&mut self, time: f64, kind: ViolationKind, what: String, amount: f64) {
        if let Some(v) = self
            .violations
            .iter_mut()
            .find(|v| v.kind == kind && v.what == what)
        {
            v.samples += 1;
            if amount > v.amount {
                v.amount = amount;
                v.time = time;
            }
        } else {
            self.violations.push(Violation {
                movement: self.movement,
                time,
                kind,
                what,
                amount,
                samples: 1,
            });
        }
    }
}

const JOINT_NAMES: [&str; N_JOINTS] = [
    "theta_1",
    "theta_2",
    "theta_3",
    "theta_4",
    "theta_5",
    "theta_6",
    "theta_7",
    "spread",
    "flexion_1",
    "flexion_2",
    "flexion_3",
];

/// Checks a plan against the scenario it was made from (see the module's documentation): the
/// plan must pin `sc` (`scenario_sha256`) and its robot (`robot_sha256`); the task is the
/// scenario's ([`task::derive`]), the robot `sc.robot`. Never panics: a plan with wrong vector
/// lengths, non-finite numbers or unknown names, or of another scenario, is a [`MalformedPlan`].
pub fn check_plan(plan: &Plan, sc: &Scenario) -> Result<CheckReport, MalformedPlan> {
    if plan.scenario_sha256.is_empty() {
        return Err(MalformedPlan {
            field: "scenario_sha256".into(),
            problem: "is missing: the plan does not pin the scenario it was made from, and check derives the task from it".into(),
        });
    }
    if plan.scenario_sha256 != sc.sha256 {
        return Err(MalformedPlan {
            field: "scenario_sha256".into(),
            problem: format!(
                "is {}, but the scenario `{}` has SHA-256 {}: the plan is not checked against another scenario",
                plan.scenario_sha256, sc.path, sc.sha256
            ),
        });
    }
    if plan.robot_sha256 != sc.robot_sha256 {
        return Err(MalformedPlan {
            field: "robot_sha256".into(),
            problem: format!(
                "is {}, but the scenario's robot `{}` has SHA-256 {}",
                plan.robot_sha256, sc.robot_source, sc.robot_sha256
            ),
        });
    }
    let mut movs = parse_plan(plan)?;
    let task = task::derive(plan, &mut movs, sc);
    let s = &sc.settings;
    let rules = Rules {
        robot: &sc.robot,
        table: sc.robot.table_height,
        n_t: s.n_t,
        target_clearance: &s.target_clearance,
        start: Some(&sc.start),
    };
    judge(plan, &movs, &rules, task)
}

/// Checks a plan against the task as the plan itself states it: its `table_height`,
/// settings, scenes, exemptions, held objects and targets, with `robot`. This is not a verdict
/// on a plan (`bimanual check` and `bimanual plan` use [`check_plan`], which replaces every
/// one of those by the scenario's): it measures a plan's geometry where no scenario exists,
/// e.g. a plan written by hand to test the measures themselves.
pub fn check_stated(plan: &Plan, robot: &Robot) -> Result<CheckReport, MalformedPlan> {
    let movs = parse_plan(plan)?;
    let rules = Rules {
        robot,
        table: plan.table_height,
        n_t: plan.settings.n_t,
        target_clearance: &plan.settings.target_clearance,
        start: None,
    };
    judge(plan, &movs, &rules, Vec::new())
}

/// What a plan is judged by.
struct Rules<'a> {
    robot: &'a Robot,
    /// The table top's height (mm).
    table: f64,
    /// The planning resolution.
    n_t: usize,
    /// The contact schedule's approach clearances.
    target_clearance: &'a [(f64, f64)],
    /// The arms' start postures, where known.
    start: Option<&'a [[f64; N_JOINTS]; 2]>,
}

fn judge(
    plan: &Plan,
    movs: &[Mov],
    rules: &Rules<'_>,
    violations: Vec<Violation>,
) -> Result<CheckReport, MalformedPlan> {
    let n = REFINE * rules.n_t;
    let mut report = CheckReport {
        refine: REFINE,
        movements: Vec::new(),
        violations,
    };
    report
        .violations
        .extend(check_sequence(plan, movs, rules.start)?);
    for (k, mov) in movs.iter().enumerate() {
        let (res, v) = check_movement(mov, rules.robot, rules.table, n, rules.target_clearance);
        report.movements.push(res);
        report.violations.extend(v);
        report.violations.extend(check_samples(
            k,
            &plan.movements[k],
            mov,
            rules.robot,
            rules.n_t,
        )?);
    }
    Ok(report)
}

/// The recorded samples of movement `k` (`times`, `right`, `left`, `hand_path`) against the
/// segments evaluated at the planner's resolution, as the planner writes them (issue 12,
/// item 3): a sample count that differs is a [`MalformedPlan`]; values beyond
/// [`SAMPLE_TIME_TOLERANCE`], [`SAMPLE_JOINT_TOLERANCE`], [`SAMPLE_HAND_TOLERANCE`] are
/// violations naming the movement, the sample and the joint (the worst per array, with the
/// number of samples that differ).
fn check_samples(
    k: usize,
    m: &crate::plan::MovementOut,
    mov: &Mov,
    robot: &Robot,
    n_t: usize,
) -> Result<Vec<Violation>, MalformedPlan> {
    let model = robot.arm(mov.arm);
    let (mut times, mut postures) = (Vec::new(), Vec::new());
    for (s, seg) in mov.segs.iter().enumerate() {
        for i in (if s == 0 { 0 } else { 1 })..=n_t {
            let tau = i as f64 / n_t as f64;
            times.push(seg.t_start + tau * seg.td);
            postures.push(seg.posture(tau));
        }
    }
    let expected = times.len();
    let f = format!("movements[{k}]");
    let count = |field: &str, len: usize| {
        if len == expected {
            Ok(())
        } else {
            Err(MalformedPlan {
                field: format!("{f}.{field}"),
                problem: format!("has {len} samples, expected {expected} (from the segments)"),
            })
        }
    };
    count("times", m.times.len())?;
    count("right", m.right.len())?;
    count("left", m.left.len())?;
    count("hand_path", m.hand_path.len())?;
    let mut out = Vec::new();
    // (sample, joint or axis, recorded, expected, difference) of the worst; samples that differ.
    let mut push = |kind: ViolationKind,
                    what: &dyn Fn(usize, usize, f64, f64) -> String,
                    diffs: Vec<(usize, usize, f64, f64, f64)>,
                    tol: f64| {
        let bad: Vec<_> = diffs.into_iter().filter(|d| !(d.4 <= tol)).collect();
        let mut per_sample: Vec<usize> = bad.iter().map(|d| d.0).collect();
        per_sample.dedup();
        if let Some(w) = bad
            .iter()
            .max_by(|a, b| a.4.partial_cmp(&b.4).unwrap_or(std::cmp::Ordering::Greater))
        {
            out.push(Violation {
                movement: mov.index,
                time: times[w.0] - times[0],
                kind,
                what: what(w.0, w.1, w.2, w.3),
                amount: w.4,
                samples: per_sample.len(),
            });
        }
    };
    let diffs: Vec<_> = (0..expected)
        .map(|i| (i, 0, m.times[i], times[i], (m.times[i] - times[i]).abs()))
        .collect();
    push(
        ViolationKind::SampleTime,
        &|i, _, r, e| {
            format!(
                "{f}.times[{i}] is {r}, the segments give {e} (tolerance {SAMPLE_TIME_TOLERANCE} s)"
            )
        },
        diffs,
        SAMPLE_TIME_TOLERANCE,
    );
    for (side, arm, rows) in [
        ("right", Arm::Right, &m.right),
        ("left", Arm::Left, &m.left),
    ] {
        let mut diffs = Vec::new();
        for (i, row) in rows.iter().enumerate() {
            if row.len() != N_JOINTS {
                return Err(MalformedPlan {
                    field: format!("{f}.{side}[{i}]"),
                    problem: format!("has {} values, expected {N_JOINTS}", row.len()),
                });
            }
            let want = if arm == mov.arm {
                postures[i]
            } else {
                mov.idle_at(times[i])
            };
            for j in 0..N_JOINTS {
                diffs.push((i, j, row[j], want[j], (row[j] - want[j]).abs()));
            }
        }
        push(
            ViolationKind::SampleJoint,
            &|i, j, r, e| {
                format!(
                    "{f}.{side}[{i}][{j}] ({side} {}) is {r:.9} rad, the segments give {e:.9} \
                     (tolerance {SAMPLE_JOINT_TOLERANCE} rad)",
                    JOINT_NAMES[j]
                )
            },
            diffs,
            SAMPLE_JOINT_TOLERANCE,
        );
    }
    // The moving hand's palm path, and in a movement of both arms the second hand's.
    let mut paths = vec![(
        "hand_path",
        "the moving hand's palm point from the segments",
        model,
        postures,
        &m.hand_path,
    )];
    if let Some(sec) = &m.second {
        count("second.hand_path", sec.hand_path.len())?;
        let other = if mov.arm == Arm::Left {
            Arm::Right
        } else {
            Arm::Left
        };
        paths.push((
            "second.hand_path",
            "the second hand's palm point from its segments",
            robot.arm(other),
            times.iter().map(|&t| mov.idle_at(t)).collect(),
            &sec.hand_path,
        ));
    }
    for (field, whose, model, qs, recorded) in paths {
        let diffs: Vec<_> = (0..expected)
            .map(|i| {
                let h = model.forward(&qs[i]).frames[7].p;
                let r = recorded[i];
                let d = (0..3).map(|a| (r[a] - h[a]).powi(2)).sum::<f64>().sqrt();
                (i, 0, 0.0, 0.0, d)
            })
            .collect();
        push(
            ViolationKind::SampleHandPath,
            &|i, _, _, _| {
                format!("{f}.{field}[{i}] is off {whose} (tolerance {SAMPLE_HAND_TOLERANCE} mm)")
            },
            diffs,
            SAMPLE_HAND_TOLERANCE,
        );
    }
    Ok(out)
}

/// Statuses a solved problem may have.
const SUCCESS: [&str; 3] = ["optimal", "acceptable", "feasible"];

/// Largest difference (rad) between a posture where it must equal another: a movement's start
/// and the arm's previous end, the idle posture and the other arm's last posture.
pub const CONTINUITY_TOLERANCE: f64 = 1e-9;

/// The sequence as a whole (issue 12, item 4): at least one movement, indices 1, 2, ... in
/// order, every problem solved, each arm starting at the scenario's start posture and each
/// movement where that arm's previous one ended, the idle posture the other arm's last
/// posture, segments one after another. What each movement does to the objects, and so the
/// scene and what each hand holds, is the scenario's ([`task::derive`]).
fn check_sequence(
    plan: &Plan,
    movs: &[Mov],
    start: Option<&[[f64; N_JOINTS]; 2]>,
) -> Result<Vec<Violation>, MalformedPlan> {
    if plan.movements.is_empty() {
        return Err(MalformedPlan {
            field: "movements".into(),
            problem: "is empty: a plan has at least one movement".into(),
        });
    }
    for (k, m) in plan.movements.iter().enumerate() {
        if m.index != k + 1 {
            return Err(MalformedPlan {
                field: format!("movements[{k}].index"),
                problem: format!(
                    "is {}, expected {} (indices in order from 1)",
                    m.index,
                    k + 1
                ),
            });
        }
    }
    let mut out = Vec::new();
    let mut fault = |movement: usize, what: String, amount: f64| {
        out.push(Violation {
            movement,
            time: 0.0,
            kind: ViolationKind::Sequence,
            what,
            amount,
            samples: 1,
        })
    };
    // A run that did not make a plan wrote what it knew (issue 14): it is not a plan.
    if let Some(inc) = &plan.incomplete {
        fault(
            plan.movements.last().map_or(0, |m| m.index),
            format!(
                "the file is not a plan: the run that wrote it {} ({})",
                if inc.mode == "kept_going" {
                    "kept going past problems not solved"
                } else {
                    "stopped at a problem not solved"
                },
                inc.reason
            ),
            0.0,
        );
    }
    let worst = |a: &[f64; N_JOINTS], b: &[f64; N_JOINTS]| {
        (0..N_JOINTS)
            .map(|j| (j, (a[j] - b[j]).abs()))
            .fold((0, 0.0), |w, d| if !(d.1 <= w.1) { d } else { w })
    };
    let slot = |a: Arm| usize::from(a == Arm::Left);
    let whence = |a: Arm, j: usize| {
        if j == 0 {
            format!("the {} arm's start posture in the scenario", a.key())
        } else {
            format!("where the {} arm's movement {j} ended", a.key())
        }
    };
    // The scenario's start postures (movement 0).
    let mut posture: [Option<([f64; N_JOINTS], usize)>; 2] = match start {
        Some(s) => [Some((s[0], 0)), Some((s[1], 0))],
        None => [None, None],
    };
    for (k, (m, mov)) in plan.movements.iter().zip(movs).enumerate() {
        let f = format!("movements[{k}]");
        let (a, b) = (
            mov.arm,
            if mov.arm == Arm::Left {
                Arm::Right
            } else {
                Arm::Left
            },
        );
        let ix = mov.index;
        if m.problems.is_empty() {
            fault(
                ix,
                format!("{f}.problems is empty: every movement is made by solved problems"),
                0.0,
            );
        }
        for (p, r) in m.problems.iter().enumerate() {
            if !SUCCESS.contains(&r.status.as_str()) {
                fault(
                    ix,
                    format!(
                        "{f}.problems[{p}] (`{}`) has status `{}`, not a success ({})",
                        r.name,
                        r.status,
                        SUCCESS.join(", ")
                    ),
                    0.0,
                );
            }
        }
        // Continuity.
        if let Some((q, j)) = posture[slot(a)] {
            let (joint, d) = worst(&mov.segs[0].theta0, &q);
            if !(d <= CONTINUITY_TOLERANCE) {
                fault(
                    ix,
                    format!(
                        "{f}.segments[0].theta0 is not {}: {} differs by {d:.3e} rad",
                        whence(a, j),
                        JOINT_NAMES[joint]
                    ),
                    d,
                );
            }
        }
        match posture[slot(b)] {
            Some((q, j)) => {
                let (joint, d) = worst(&mov.idle, &q);
                if !(d <= CONTINUITY_TOLERANCE) {
                    fault(
                        ix,
                        format!(
                            "{f}.idle_posture is not {}: {} differs by {d:.3e} rad",
                            whence(b, j),
                            JOINT_NAMES[joint]
                        ),
                        d,
                    );
                }
            }
            None => posture[slot(b)] = Some((mov.idle, 0)),
        }
        if let Some(sec) = &mov.second {
            let (joint, d) = worst(&sec[0].theta0, &mov.idle);
            if !(d <= CONTINUITY_TOLERANCE) {
                fault(
                    ix,
                    format!(
                        "{f}.second.segments[0].theta0 is not the {} arm's idle_posture: {} differs by {d:.3e} rad",
                        b.key(), JOINT_NAMES[joint]
                    ),
                    d,
                );
            }
            if let Some(last) = mov.segs.last() {
                let end = |v: &[crate::verify::validate::Seg]| {
                    v.iter().map(|s| s.t_start + s.td).fold(0.0, f64::max)
                };
                if !((end(sec) - (last.t_start + last.td).max(end(&mov.segs))).abs()
                    <= SAMPLE_TIME_TOLERANCE)
                {
                    fault(
                        ix,
                        format!("{f}.second.segments end at {} s, the movement's at {} s: both arms start and stop together", end(sec), end(&mov.segs)),
                        0.0,
                    );
                }
            }
        }
        if mov.segs[0].t_start != 0.0 {
            fault(
                ix,
                format!(
                    "{f}.segments[0].t_start is {}, expected 0",
                    mov.segs[0].t_start
                ),
                0.0,
            );
        }
        for s in 1..mov.segs.len() {
            let (p, q) = (&mov.segs[s - 1], &mov.segs[s]);
            let (joint, d) = worst(&q.theta0, &p.thetaf);
            if !(d <= CONTINUITY_TOLERANCE) {
                fault(
                    ix,
                    format!("{f}.segments[{s}].theta0 is not segment {}'s thetaf: {} differs by {d:.3e} rad", s - 1, JOINT_NAMES[joint]),
                    d,
                );
            }
            if !((q.t_start - (p.t_start + p.td)).abs() <= SAMPLE_TIME_TOLERANCE) {
                fault(
                    ix,
                    format!(
                        "{f}.segments[{s}].t_start is {}, expected the end of segment {}, {}",
                        q.t_start,
                        s - 1,
                        p.t_start + p.td
                    ),
                    0.0,
                );
            }
        }
        let end = mov.segs[mov.segs.len() - 1].thetaf;
        posture[slot(a)] = Some((end, ix));
        if let Some(sec) = &mov.second {
            posture[slot(b)] = Some((sec[sec.len() - 1].thetaf, ix));
        }
    }
    Ok(out)
}

fn check_joints(
    rec: &mut Recorder,
    model: &robot_model::ArmModel,
    side: &str,
    q: &[f64; N_JOINTS],
    t: f64,
    margin: &mut f64,
) {
    let (lo, hi) = (model.lower(), model.upper());
    for j in 0..N_JOINTS {
        let m = (q[j] - lo[j]).min(hi[j] - q[j]);
        *margin = margin.min(m);
        if q[j] < lo[j] - JOINT_TOLERANCE {
            let what = format!(
                "{side} {} below its lower limit {:.6} rad",
                JOINT_NAMES[j], lo[j]
            );
            rec.record(t, ViolationKind::JointLimit, what, lo[j] - q[j]);
        } else if q[j] > hi[j] + JOINT_TOLERANCE {
            let what = format!(
                "{side} {} above its upper limit {:.6} rad",
                JOINT_NAMES[j], hi[j]
            );
            rec.record(t, ViolationKind::JointLimit, what, q[j] - hi[j]);
        }
    }
}

/// Spheres of an arm at `q` with what it carries: (name, centre, radius, is_carried).
fn arm_spheres(
    model: &robot_model::ArmModel,
    q: &[f64; N_JOINTS],
    carried: Option<&Carried>,
) -> Vec<(String, [f64; 3], f64, bool)> {
    let side = model.arm.key();
    let pose = model.forward(q);
    let mut out: Vec<_> = (0..robot_model::N_SPHERES)
        .map(|k| {
            let name = format!("{side}.{}", SPHERE_NAMES[k]);
            (name, pose.spheres[k], pose.radii[k], false)
        })
        .collect();
    if let Some(c) = carried {
        for (i, p) in c.local.iter().enumerate() {
            let name = format!("{}#{}", c.name, i + 1);
            out.push((name, pose.frames[7].apply_f64(*p), c.radius, true));
        }
    }
    out
}

/// The object a movement grasps or releases: name, solid during the movement, release.
fn contact_object(
    mov: &Mov,
    robot: &Robot,
    idle_arm: Arm,
    idle: &[f64; N_JOINTS],
) -> Option<(String, PreparedSolid, bool)> {
    if let Some((name, solid)) = grasped_in_scene(mov, mov.object.as_deref()) {
        return Some((name, solid, false));
    }
    let c = mov.idle_carried.as_ref()?;
    let release = match mov.idle_carried_reason.as_deref() {
        Some("grasped") => false,
        Some("released") => true,
        _ => return None,
    };
    let palm = robot.arm(idle_arm).forward(idle).frames[7];
    Some((c.name.clone(), c.placed(&palm), release))
}

/// The scene object named `object` that the movement grasps (exempt as `grasped`), as its
/// declared solid.
fn grasped_in_scene(mov: &Mov, object: Option<&str>) -> Option<(String, PreparedSolid)> {
    let object = object?;
    mov.scene
        .iter()
        .find(|(name, _, reason)| name == object && reason.as_deref() == Some("grasped"))
        .map(|(name, e, _)| (name.clone(), e.clone()))
}

/// A body that moves with an arm at a sample: one of its spheres, or the cylinder it holds.
enum Body<'a> {
    Sphere {
        name: String,
        centre: [f64; 3],
        radius: f64,
        carried: bool,
    },
    Held {
        name: &'a str,
        solid: PreparedSolid,
        /// In the planner's model, where the spheres stand for it elsewhere: its lowest point
        /// against the table, the planner's row for it (`families::held_table_row`).
        table_only: bool,
    },
}

/// The clearance of one pair of bodies at a sample and its two nearest points (mm).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Pair {
    /// The moving body: `left.f1_tip`, `magenta_column#2` (a sphere of the planner's model of
    /// a held object) or `magenta_column` (the held cylinder itself).
    pub body: String,
    /// The obstacle: `torso`, `table`, a scene object, an idle arm sphere (`right.elbow`), a
    /// held object's sphere or its cylinder.
    pub obstacle: String,
    /// Clearance (mm), negative for an overlap (then a lower bound of the depth where both are
    /// solids: [`robot_model::convex`]).
    pub clearance: f64,
    /// The body's point nearest to the obstacle.
    pub a: [f64; 3],
    /// The obstacle's point nearest to the body.
    pub b: [f64; 3],
}

/// What the bodies of a movement are measured against, with the exemptions: the one source of
/// [`check_plan`]'s clearances and of the 3D view's ([`crate::report::view`]).
///
/// Two representations of a held object: `declared` measures its cylinder itself (the plan's
/// `carried.cylinder`, placed by frame 7), else the planner's model, the spheres of
/// `carried.local_centres` that contain it.
pub(crate) struct Geometry<'a> {
    mov: &'a Mov,
    robot: &'a Robot,
    table: f64,
    scene: Vec<(&'a str, PreparedSolid, Option<&'a str>)>,
    /// The idle arm's bodies, the declared ones (its held cylinder) and the model's (spheres).
    idle: [Vec<Body<'a>>; 2],
    /// The idle hand's object is the one this movement grasps or releases: it is measured
    /// against its contact schedule, not as an obstacle.
    idle_object_exempt: bool,
    /// Both hands hold the same object.
    shared_object: bool,
}

fn torso_pair(torso: &Torso, body: &str, p: [f64; 3], r: f64) -> Pair {
    let y = [p[0] - torso.centre[0], p[1] - torso.centre[1], 0.0];
    let sp = point_ellipsoid([torso.semi_axes[0], torso.semi_axes[1], 1e12], y);
    let b = [
        torso.centre[0] + sp.point[0],
        torso.centre[1] + sp.point[1],
        p[2],
    ];
    sphere_pair(body, "torso", p, r, torso_clearance(torso, p, r), b)
}

/// A pair of a sphere of centre `p` and radius `r`, its clearance `c` and the obstacle's
/// nearest point `b`.
fn sphere_pair(body: &str, obstacle: &str, p: [f64; 3], r: f64, c: f64, b: [f64; 3]) -> Pair {
    let d: [f64; 3] = std::array::from_fn(|i| b[i] - p[i]);
    let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let a = if l > 1e-12 {
        std::array::from_fn(|i| p[i] + r * d[i] / l)
    } else {
        p
    };
    Pair {
        body: body.to_string(),
        obstacle: obstacle.to_string(),
        clearance: c,
        a,
        b,
    }
}

fn solid_pair(body: &str, obstacle: &str, a: &dyn Convex, b: &dyn Convex) -> Pair {
    let s = convex_clearance(a, b);
    Pair {
        body: body.to_string(),
        obstacle: obstacle.to_string(),
        clearance: s.clearance,
        a: s.a,
        b: s.b,
    }
}

/// The held object's pair with the table top at `table` (exact, closed form: its lowest
/// point).
fn held_table_pair(body: &str, solid: &PreparedSolid, table: f64) -> Pair {
    let a = robot_model::convex::lowest_point(solid);
    Pair {
        body: body.to_string(),
        obstacle: "table".into(),
        clearance: a[2] - table,
        a,
        b: [a[0], a[1], table],
    }
}

impl<'a> Geometry<'a> {
    pub(crate) fn new(mov: &'a Mov, robot: &'a Robot, table: f64) -> Self {
        Self::at(mov, robot, table, &mov.idle)
    }

    /// [`Geometry::new`] with the idle arm at `q_idle`: in a movement of both arms, the second
    /// arm's posture at the sample (issue 16).
    pub(crate) fn at(mov: &'a Mov, robot: &'a Robot, table: f64, q_idle: &[f64; N_JOINTS]) -> Self {
        let idle_arm = match mov.arm {
            Arm::Left => Arm::Right,
            Arm::Right => Arm::Left,
        };
        let model = robot.arm(idle_arm);
        let idle = [true, false]
            .map(|declared| bodies(model, q_idle, mov.idle_carried.as_ref(), declared));
        let idle_object_exempt = contact_object(mov, robot, idle_arm, q_idle)
            .is_some_and(|c| mov.idle_carried.as_ref().map(|h| &h.name) == Some(&c.0));
        // Both hands hold one object (a transport of both arms): each hand touches it, as a
        // hand touches what it carries, so its pairs with either arm are not measured here
        // (its two copies agree within the held_together rows, checked apart).
        let shared_object = match (&mov.carried, &mov.idle_carried) {
            (Some(a), Some(b)) => a.name == b.name,
            _ => false,
        };
        Self {
            mov,
            robot,
            table,
            scene: mov
                .scene
                .iter()
                .map(|(name, e, r)| (name.as_str(), e.clone(), r.as_deref()))
                .collect(),
            idle,
            idle_object_exempt,
            shared_object,
        }
    }

    /// The pairs of `body` against the torso, the table and the scene; `idle` says it is the
    /// idle arm's (at rest; an object it has just placed touches its fingers), else the
    /// moving arm's (the grasped object is measured against its contact schedule; a carried
    /// object is not an obstacle of the support it is placed on).
    fn fixed_pairs(&self, body: &Body, idle: bool, f: &mut dyn FnMut(Pair)) {
        let torso = &self.robot.torso;
        // A grasped object is not an obstacle of the hand that grasps it: the moving arm's
        // (the movement's `object`) or, in a reach of both hands, the second arm's.
        let grasps = |oname: &str| {
            let own = if idle {
                &self.mov.second_object
            } else {
                &self.mov.object
            };
            own.as_deref() == Some(oname)
        };
        let exempt = |oname: &str, reason: Option<&str>, carried: bool| match reason {
            Some("placed") => idle,
            Some("grasped") => grasps(oname),
            Some("support") => !idle && carried,
            _ => false,
        };
        match body {
            Body::Sphere {
                name,
                centre: p,
                radius: r,
                carried,
            } => {
                f(torso_pair(torso, name, *p, *r));
                if !*carried {
                    f(sphere_pair(
                        name,
                        "table",
                        *p,
                        *r,
                        p[2] - r - self.table,
                        [p[0], p[1], self.table],
                    ));
                }
                for (oname, e, reason) in &self.scene {
                    if !exempt(oname, *reason, *carried) {
                        let c = e.exact_clearance(*p, *r);
                        f(sphere_pair(name, oname, *p, *r, c, e.closest_point(*p)));
                    }
                }
            }
            Body::Held {
                name,
                solid,
                table_only: true,
            } => f(held_table_pair(name, solid, self.table)),
            Body::Held { name, solid, .. } => {
                let mut t = solid_pair(name, "torso", &Shadow(solid), &TorsoSection(torso));
                t.a[2] = solid.centre[2];
                t.b[2] = solid.centre[2];
                f(t);
                f(held_table_pair(name, solid, self.table));
                for (oname, e, reason) in &self.scene {
                    if !exempt(oname, *reason, true) {
                        f(solid_pair(name, oname, solid, e));
                    }
                }
            }
        }
    }

    /// The pairs of the idle arm and what it holds, at rest (the same at every sample).
    pub(crate) fn idle_pairs(&self, declared: bool, f: &mut dyn FnMut(Pair)) {
        for b in &self.idle[usize::from(!declared)] {
            self.fixed_pairs(b, true, f);
        }
    }

    /// The pairs of the moving arm and what it carries at posture `q`: against the torso, the
    /// table, the scene and the idle arm with what it holds.
    pub(crate) fn moving_pairs(
        &self,
        q: &[f64; N_JOINTS],
        declared: bool,
        f: &mut dyn FnMut(Pair),
    ) {
        let model = self.robot.arm(self.mov.arm);
        for body in bodies(model, q, self.mov.carried.as_ref(), declared) {
            self.fixed_pairs(&body, false, f);
            if matches!(
                body,
                Body::Held {
                    table_only: true,
                    ..
                }
            ) {
                continue;
            }
            for other in &self.idle[usize::from(!declared)] {
                if matches!(
                    other,
                    Body::Held {
                        table_only: true,
                        ..
                    }
                ) {
                    continue;
                }
                let held_other = !matches!(other, Body::Sphere { carried: false, .. });
                if held_other && self.idle_object_exempt {
                    continue;
                }
                let held_self = !matches!(body, Body::Sphere { carried: false, .. });
                if self.shared_object && (held_self || held_other) {
                    continue;
                }
                f(match (&body, other) {
                    (
                        Body::Sphere {
                            name,
                            centre: p,
                            radius: r,
                            ..
                        },
                        Body::Sphere {
                            name: on,
                            centre: op,
                            radius: or,
                            ..
                        },
                    ) => {
                        let d = ((p[0] - op[0]).powi(2)
                            + (p[1] - op[1]).powi(2)
                            + (p[2] - op[2]).powi(2))
                        .sqrt();
                        let l = d.max(1e-12);
                        let b = std::array::from_fn(|i| op[i] + or * (p[i] - op[i]) / l);
                        sphere_pair(name, on, *p, *r, d - r - or, b)
                    }
                    (
                        Body::Sphere {
                            name,
                            centre: p,
                            radius: r,
                            ..
                        },
                        Body::Held {
                            name: on, solid, ..
                        },
                    ) => {
                        let c = solid.exact_clearance(*p, *r);
                        sphere_pair(name, on, *p, *r, c, solid.closest_point(*p))
                    }
                    (
                        Body::Held { name, solid, .. },
                        Body::Sphere {
                            name: on,
                            centre,
                            radius,
                            ..
                        },
                    ) => solid_pair(
                        name,
                        on,
                        solid,
                        &Ball {
                            centre: *centre,
                            radius: *radius,
                        },
                    ),
                    (
                        Body::Held { name, solid, .. },
                        Body::Held {
                            name: on,
                            solid: os,
                            ..
                        },
                    ) => solid_pair(name, on, solid, os),
                });
            }
        }
    }
}

/// The bodies of an arm at `q`: its 15 spheres, then what it holds, as its cylinder
/// (`declared`) or as the planner's spheres.
fn bodies<'c>(
    model: &robot_model::ArmModel,
    q: &[f64; N_JOINTS],
    carried: Option<&'c Carried>,
    declared: bool,
) -> Vec<Body<'c>> {
    let side = model.arm.key();
    let pose = model.forward(q);
    let mut out: Vec<Body> = (0..robot_model::N_SPHERES)
        .map(|k| Body::Sphere {
            name: format!("{side}.{}", SPHERE_NAMES[k]),
            centre: pose.spheres[k],
            radius: pose.radii[k],
            carried: false,
        })
        .collect();
    if let Some(c) = carried {
        out.push(Body::Held {
            name: &c.name,
            solid: c.placed(&pose.frames[7]),
            table_only: !declared,
        });
        if !declared {
            for (i, p) in c.local.iter().enumerate() {
                out.push(Body::Sphere {
                    name: format!("{}#{}", c.name, i + 1),
                    centre: pose.frames[7].apply_f64(*p),
                    radius: c.radius,
                    carried: true,
                });
            }
        }
    }
    out
}

fn check_movement(
    mov: &Mov,
    robot: &Robot,
    table: f64,
    n: usize,
    target_clearance: &[(f64, f64)],
) -> (MovementCheck, Vec<Violation>) {
    let model = robot.arm(mov.arm);
    let idle_arm = match mov.arm {
        Arm::Left => Arm::Right,
        Arm::Right => Arm::Left,
    };
    let idle_model = robot.arm(idle_arm);
    let mut rec = Recorder {
        movement: mov.index,
        violations: Vec::new(),
    };
    let mut margin = f64::INFINITY;
    check_joints(
        &mut rec,
        idle_model,
        idle_arm.key(),
        &mov.idle,
        0.0,
        &mut margin,
    );
    // Every pair but the contact's, with the held objects as their cylinders (`declared`) and
    // as the planner's spheres: the idle arm's at rest once, the moving arm's per sample.
    // In a movement of both arms the second arm moves: its bodies and pairs are taken anew at
    // each sample.
    let pairs_at = |q_idle: &[f64; N_JOINTS]| {
        let geometry = Geometry::at(mov, robot, table, q_idle);
        let mut idle_pairs: [Vec<Pair>; 2] = [Vec::new(), Vec::new()];
        for (k, declared) in [true, false].into_iter().enumerate() {
            geometry.idle_pairs(declared, &mut |p| idle_pairs[k].push(p));
        }
        (geometry, idle_pairs)
    };
    let (mut geometry, mut idle_pairs) = pairs_at(&mov.idle);
    // The grasp or release: the object's own solid replaces its spheres in the idle hand; the
    // contact posture fixes how deep each finger sphere may end (or start) in it. In a
    // movement of both arms the object moves with the second hand: its solid is taken at the
    // second arm's posture of each sample, the contact at the end.
    let (t_first, t_last) = mov.span();
    let contact_idle = match mov.idle_carried_reason.as_deref() {
        Some("released") => mov.idle_at(t_first),
        _ => mov.idle_at(t_first + t_last),
    };
    let contact = contact_object(mov, robot, idle_arm, &contact_idle);
    let last = mov.segs.len() - 1;
    let contact_seg = match &contact {
        Some((_, _, true)) => 0,
        _ => last,
    };
    let mut contact_check = None;
    let mut contact_depth = Vec::new();
    let mut schedule = None;
    if let Some((oname, solid, release)) = &contact {
        let seg = &mov.segs[contact_seg];
        let tau = if *release { 0.0 } else { 1.0 };
        let t = seg.t_start - mov.segs[0].t_start + tau * seg.td;
        let (depth, cc) = contact_at(
            &mut rec,
            model,
            &seg.posture(tau),
            t,
            oname,
            solid,
            *release,
        );
        contact_depth = depth;
        schedule = Some(ContactSchedule::new(target_clearance, *release));
        contact_check = Some(cc);
    }
    let t0 = mov.segs[0].t_start;
    let mut best: Option<MinClearance> = None;
    let mut best_model: Option<MinClearance> = None;
    let mut samples = 0;
    let (mut pos_err, mut ori_err): (Option<f64>, Option<f64>) = (None, None);
    for (s, seg) in mov.segs.iter().enumerate() {
        for i in 0..=n {
            if s > 0 && i == 0 {
                continue;
            }
            samples += 1;
            let tau = i as f64 / n as f64;
            let t = seg.t_start - t0 + tau * seg.td;
            let q = seg.posture(tau);
            check_joints(&mut rec, model, mov.arm.key(), &q, t, &mut margin);
            let moving_contact = if mov.second.is_some() {
                let qi = mov.idle_at(seg.t_start + tau * seg.td);
                check_joints(&mut rec, idle_model, idle_arm.key(), &qi, t, &mut margin);
                (geometry, idle_pairs) = pairs_at(&qi);
                contact_object(mov, robot, idle_arm, &qi)
            } else {
                None
            };
            let contact_now = moving_contact.as_ref().or(contact.as_ref());
            // Both hands hold one object: as each holds it, it is in one place (issue 16).
            if let (Some(_), Some(a), Some(b)) = (&mov.second, &mov.carried, &mov.idle_carried) {
                if a.name == b.name {
                    let qi = mov.idle_at(seg.t_start + tau * seg.td);
                    let fa = model.forward(&q).frames[7];
                    let fb = idle_model.forward(&qi).frames[7];
                    let (ca, cb) = (fa.apply_f64(a.solid.centre), fb.apply_f64(b.solid.centre));
                    let d = (0..3).map(|i| (ca[i] - cb[i]).powi(2)).sum::<f64>().sqrt();
                    // The axes that fix its orientation: a cylinder's axis, a box's z and x.
                    let chord = a
                        .orientation_axes()
                        .iter()
                        .zip(b.orientation_axes())
                        .map(|(u, v)| {
                            let (aa, ab) = (fa.rotate_f64(*u), fb.rotate_f64(v));
                            (0..3).map(|i| (aa[i] - ab[i]).powi(2)).sum::<f64>().sqrt()
                        })
                        .fold(0.0, f64::max);
                    let (dt, at) = (HELD_TOGETHER + 1e-6, HELD_TOGETHER_AXIS + 1e-9);
                    if !(d <= dt) {
                        let what = format!(
                            "`{}` as the {} hand holds it is {d:.3} mm from where the {} hand holds it (tolerance {HELD_TOGETHER} mm)",
                            a.name,
                            mov.arm.key(),
                            idle_arm.key()
                        );
                        rec.record(t, ViolationKind::TargetPosition, what, d);
                    }
                    if !(chord <= at) {
                        let deg = 2.0 * (chord / 2.0).min(1.0).asin().to_degrees();
                        let what = format!(
                            "`{}`'s orientation as the {} hand holds it is {deg:.3} deg from the {} hand's (tolerance 2 deg on each axis)",
                            a.name,
                            mov.arm.key(),
                            idle_arm.key()
                        );
                        rec.record(t, ViolationKind::TargetOrientation, what, deg);
                    }
                }
            }
            let spheres = arm_spheres(model, &q, mov.carried.as_ref());
            if let (Some((_, solid, _)), Some(sch), Some(cc)) =
                (contact_now, &schedule, contact_check.as_mut())
            {
                let allowed = |k: usize| match contact_depth.get(k) {
                    Some(&d) if s == contact_seg => sch.allowed_overlap(tau, k, d),
                    _ => 0.0,
                };
                contact_sample(&mut rec, cc, &spheres, solid, &allowed, t);
            }
            let see = |p: &Pair, best: &mut Option<MinClearance>| {
                if best.as_ref().is_none_or(|b| p.clearance < b.clearance) {
                    *best = Some(MinClearance {
                        clearance: p.clearance,
                        time: t,
                        sphere: p.body.clone(),
                        obstacle: p.obstacle.clone(),
                    });
                }
            };
            // The declared shapes decide; the planner's model is reported beside them.
            let mut declared = |p: Pair| {
                see(&p, &mut best);
                if p.clearance < -PENETRATION_TOLERANCE {
                    let what = format!("`{}` into `{}`", p.body, p.obstacle);
                    let what = if p.body.contains('.') || p.body.contains('#') {
                        format!("sphere {what}")
                    } else {
                        format!("held object {what} (depth: a lower bound)")
                    };
                    rec.record(t, ViolationKind::Collision, what, -p.clearance);
                }
            };
            for p in &idle_pairs[0] {
                declared(p.clone());
            }
            geometry.moving_pairs(&q, true, &mut declared);
            let mut modelled = |p: Pair| see(&p, &mut best_model);
            for p in &idle_pairs[1] {
                modelled(p.clone());
            }
            geometry.moving_pairs(&q, false, &mut modelled);
        }
    }
    // A reach of both hands: the second hand's grasp of its own object, at the same
    // resolution (its pairs with everything else are the idle arm's of each sample above).
    let second_contact = match (
        &mov.second,
        grasped_in_scene(mov, mov.second_object.as_deref()),
    ) {
        (Some(sec), Some((oname, solid))) => {
            let last = sec.len() - 1;
            let end = &sec[last];
            let (depth, mut cc) = contact_at(
                &mut rec,
                idle_model,
                &end.posture(1.0),
                end.t_start - t0 + end.td,
                &oname,
                &solid,
                false,
            );
            let sch = ContactSchedule::new(target_clearance, false);
            for (s, seg) in sec.iter().enumerate() {
                for i in 0..=n {
                    if s > 0 && i == 0 {
                        continue;
                    }
                    let tau = i as f64 / n as f64;
                    let spheres = arm_spheres(idle_model, &seg.posture(tau), None);
                    let allowed = |k: usize| match depth.get(k) {
                        Some(&d) if s == last => sch.allowed_overlap(tau, k, d),
                        _ => 0.0,
                    };
                    let t = seg.t_start - t0 + tau * seg.td;
                    contact_sample(&mut rec, &mut cc, &spheres, &solid, &allowed, t);
                }
            }
            Some(cc)
        }
        _ => None,
    };
    let second: Vec<(&validate::Seg, &robot_model::ArmModel, String)> = mov
        .second
        .iter()
        .flatten()
        .enumerate()
        .map(|(k, s)| {
            (
                s,
                idle_model,
                format!("{} arm's segment {}", idle_arm.key(), k + 1),
            )
        })
        .collect();
    let own: Vec<(&validate::Seg, &robot_model::ArmModel, String)> = mov
        .segs
        .iter()
        .enumerate()
        .map(|(k, s)| (s, model, format!("segment {}", k + 1)))
        .collect();
    for (seg, model, which) in own.into_iter().chain(second) {
        if let Some(tg) = &seg.target {
            let t = seg.t_start - t0 + seg.td;
            let pose = model.forward(&seg.posture(1.0));
            let f7 = &pose.frames[7];
            let g: [f64; 3] = std::array::from_fn(|i| f7.p[i] + tg.d_ho * f7.z[i]);
            let e = (0..3)
                .map(|i| (g[i] - tg.x_tar[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            let angle = |v: &[f64; 3], u: &[f64; 3]| {
                let c = (0..3).map(|i| v[i] * u[i]).sum::<f64>();
                let n = (0..3).map(|i| v[i] * v[i]).sum::<f64>().sqrt();
                (c / n).clamp(-1.0, 1.0).acos().to_degrees()
            };
            let a = angle(&f7.x, &tg.z_tar);
            // A box's pinch fixes z7 too (issue 16).
            if let Some(ap) = &tg.approach {
                let b = angle(&f7.z, ap);
                ori_err = Some(ori_err.map_or(b, |p| p.max(b)));
                if b.is_nan() || b > ORIENTATION_TOLERANCE_DEG {
                    let what = format!(
                        "{which} z7 off the grip's approach (tolerance {ORIENTATION_TOLERANCE_DEG} deg)"
                    );
                    rec.record(t, ViolationKind::TargetOrientation, what, b);
                }
            }
            pos_err = Some(pos_err.map_or(e, |p| p.max(e)));
            ori_err = Some(ori_err.map_or(a, |p| p.max(a)));
            if e.is_nan() || e > POSITION_TOLERANCE {
                let what =
                    format!("{which} grasp point off x_tar (tolerance {POSITION_TOLERANCE} mm)");
                rec.record(t, ViolationKind::TargetPosition, what, e);
            }
            if a.is_nan() || a > ORIENTATION_TOLERANCE_DEG {
                let what =
                    format!("{which} x7 off z_tar (tolerance {ORIENTATION_TOLERANCE_DEG} deg)");
                rec.record(t, ViolationKind::TargetOrientation, what, a);
            }
        }
    }
    let result = MovementCheck {
        index: mov.index,
        name: mov.name.clone(),
        arm: mov.arm.key().to_string(),
        samples,
        min_clearance: best,
        model_min_clearance: best_model,
        position_error: pos_err,
        orientation_error_deg: ori_err,
        joint_margin: margin,
        contact: contact_check,
        second_contact,
    };
    (result, rec.violations)
}

/// The contact posture `q` of a grasp or a release by `model`'s arm, at time `t`: each
/// sphere's depth in `solid`, with the contact's tolerance (a finger sphere's centre on or
/// outside the surface; nothing else touches) recorded as violations, and the contact's
/// record for the samples to fill.
fn contact_at(
    rec: &mut Recorder,
    model: &robot_model::ArmModel,
    q: &[f64; N_JOINTS],
    t: f64,
    oname: &str,
    solid: &PreparedSolid,
    release: bool,
) -> (Vec<f64>, ContactCheck) {
    let mut depth = Vec::new();
    let mut touching = Vec::new();
    for (k, (name, p, r, _)) in arm_spheres(model, q, None).into_iter().enumerate() {
        let c = solid.exact_clearance(p, r);
        depth.push(c);
        if c < -PENETRATION_TOLERANCE {
            touching.push((name.clone(), -c));
            let finger = (FIRST_FINGER_SPHERE..robot_model::N_SPHERES).contains(&k);
            let limit = if finger { r } else { 0.0 };
            if -c > limit + PENETRATION_TOLERANCE {
                let what = if finger {
                    format!(
                        "contact: sphere `{name}`'s centre {:.3} mm inside `{oname}`",
                        -c - r
                    )
                } else {
                    format!("contact: sphere `{name}` (not a finger) into `{oname}`")
                };
                rec.record(t, ViolationKind::Collision, what, -c - limit);
            }
        }
    }
    let check = ContactCheck {
        object: oname.to_string(),
        kind: if release { "release" } else { "grasp" },
        touching,
        min_margin: None,
    };
    (depth, check)
}

/// One sample of a grasp or a release at time `t`: every body of `spheres` against `solid`,
/// beyond the overlap `allowed(k)` that the contact schedule gives sphere `k` there.
fn contact_sample(
    rec: &mut Recorder,
    cc: &mut ContactCheck,
    spheres: &[(String, [f64; 3], f64, bool)],
    solid: &PreparedSolid,
    allowed: &dyn Fn(usize) -> f64,
    t: f64,
) {
    for (k, (name, p, r, _)) in spheres.iter().enumerate() {
        let margin = solid.exact_clearance(*p, *r) + allowed(k);
        if cc.min_margin.as_ref().is_none_or(|b| margin < b.clearance) {
            cc.min_margin = Some(MinClearance {
                clearance: margin,
                time: t,
                sphere: name.clone(),
                obstacle: cc.object.clone(),
            });
        }
        if margin < -PENETRATION_TOLERANCE {
            let what = format!(
                "sphere `{name}` into `{}` beyond the contact schedule",
                cc.object
            );
            rec.record(t, ViolationKind::Collision, what, -margin);
        }
    }
}

fn opt(v: Option<f64>, prec: usize) -> String {
    v.map_or("-".to_string(), |x| format!("{x:.prec$}"))
}

impl fmt::Display for CheckReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "plan check at {}x the planning resolution; tolerances: joints {JOINT_TOLERANCE} rad, \
             grasp point {POSITION_TOLERANCE} mm, x7 {ORIENTATION_TOLERANCE_DEG} deg, \
             penetration {PENETRATION_TOLERANCE} mm",
            self.refine
        )?;
        writeln!(
            f,
            "{:>3} {:<22} {:<5} {:>7} {:>10} {:>7} {:<22} {:<24} {:>8} {:>8} {:>9} {:>10} {:<22} {:<24}",
            "#",
            "movement",
            "arm",
            "samples",
            "min cl mm",
            "at t s",
            "body",
            "obstacle",
            "pos mm",
            "ori deg",
            "margin deg",
            "model mm",
            "model body",
            "model obstacle"
        )?;
        for m in &self.movements {
            let (c, t, s, o) = match &m.min_clearance {
                Some(b) => (
                    format!("{:.3}", b.clearance),
                    format!("{:.3}", b.time),
                    b.sphere.clone(),
                    b.obstacle.clone(),
                ),
                None => ("-".into(), "-".into(), "-".into(), "-".into()),
            };
            let (mc, ms, mo) = match &m.model_min_clearance {
                Some(b) => (
                    format!("{:.3}", b.clearance),
                    b.sphere.clone(),
                    b.obstacle.clone(),
                ),
                None => ("-".into(), "-".into(), "-".into()),
            };
            writeln!(
                f,
                "{:>3} {:<22} {:<5} {:>7} {:>10} {:>7} {:<22} {:<24} {:>8} {:>8} {:>9.3} {:>10} {:<22} {:<24}",
                m.index,
                m.name,
                m.arm,
                m.samples,
                c,
                t,
                s,
                o,
                opt(m.position_error, 4),
                opt(m.orientation_error_deg, 4),
                m.joint_margin.to_degrees(),
                mc,
                ms,
                mo
            )?;
        }
        if self.passed() {
            return writeln!(f, "PASSED: no violation");
        }
        writeln!(f, "FAILED: {} violation(s)", self.violations.len())?;
        for v in &self.violations {
            if matches!(v.kind, ViolationKind::Sequence | ViolationKind::Task) {
                writeln!(f, "  movement {}: {:?}: {}", v.movement, v.kind, v.what)?;
                continue;
            }
            writeln!(
                f,
                "  movement {} at t = {:.4} s: {:?}: {} by {:.6} {} ({} samples)",
                v.movement,
                v.time,
                v.kind,
                v.what,
                v.amount,
                v.kind.unit(),
                v.samples
            )?;
        }
        Ok(())
    }
}
