//! The plan file (`plan.json`): everything a plan says, enough to check it on its own and to
//! draw it. Schema `bimanual-plan/1`; lengths in mm, angles in rad, times in s.
//!
//! A movement is one or two *segments*, each the trajectory law of eqs. (3) to (5) from a start
//! to a final posture with an optional bounce posture (a segment without one is a direct
//! movement). The samples (`times`, `joints`, `hand_path`) are the segments evaluated at the
//! planner's resolution; `bimanual check` resamples the segments itself.

pub mod file;

use serde::{Deserialize, Serialize};

/// The schema name written in every plan.
pub const SCHEMA: &str = "bimanual-plan/1";

/// A whole plan.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Plan {
    /// Always [`SCHEMA`].
    pub schema: String,
    /// The scenario's name.
    pub scenario: String,
    /// The scenario file the plan was made from, relative to the plan file's folder (or
    /// absolute): `bimanual check` re-derives the task from it (issue 25), never from what the
    /// plan says of itself.
    #[serde(default)]
    pub scenario_file: String,
    /// SHA-256 of the scenario file's text (hex): `bimanual check` refuses a scenario whose text
    /// has another hash (and a plan without one).
    #[serde(default)]
    pub scenario_sha256: String,
    /// The robot description the plan was made with: `builtin:aros` for the shipped one, else
    /// its file, relative to the plan file's folder (or absolute).
    pub robot: String,
    /// SHA-256 of the robot description's text (hex; of the shipped `aros.toml` for
    /// `builtin:aros`): `bimanual check` refuses a robot whose text has another hash.
    pub robot_sha256: String,
    /// Table top height in W (mm).
    pub table_height: f64,
    /// The solver's name.
    pub solver: String,
    /// The planner settings used.
    pub settings: SettingsOut,
    /// The scene before the first movement.
    pub scene: Vec<ObjectOut>,
    /// The movements in order.
    pub movements: Vec<MovementOut>,
    /// Present only when the run did not make a plan (issue 14): a problem was not solved.
    /// Such a file is not a plan (`bimanual check` refuses it); it records what is known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub incomplete: Option<IncompleteOut>,
}

/// What a run that did not make a plan knows ([`Plan::incomplete`]).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct IncompleteOut {
    /// `stopped`: the run stopped at the first problem not solved, `movements` holds the
    /// movements finished before it and `unfinished` the problems of the movement it stopped
    /// in; `kept_going` (`plan --keep-going`): the rest of the sequence was planned from the
    /// best point found of each problem not solved, so `movements` is the whole sequence but
    /// not a plan.
    pub mode: String,
    /// Why the run did not make a plan: the first problem not solved, or the error that
    /// stopped it.
    pub reason: String,
    /// Every problem not solved, in solve order.
    pub unsolved: Vec<UnsolvedOut>,
    /// `stopped`: the problems of the unfinished movement, the last one the problem not
    /// solved; empty when kept going.
    #[serde(default)]
    pub unfinished: Vec<ProblemOut>,
}

/// A problem not solved ([`IncompleteOut::unsolved`]).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct UnsolvedOut {
    /// The problem.
    pub problem: String,
    /// How its solve ended (status after the recheck; the solver's own status).
    pub status: String,
    /// The worst violated row (its label) at the best point found, or its family.
    pub worst_row: String,
    /// By how much it is violated.
    pub violation: f64,
}

/// Planner settings as written in the plan.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SettingsOut {
    /// Duration of one (sub-)movement T_d (s).
    pub td: f64,
    /// Bounce time t_b.
    pub tb: f64,
    /// Time steps N_T per (sub-)movement.
    pub n_t: usize,
    /// `equality` or `squared`.
    pub pose_mode: String,
    /// Obstacle clearance (mm).
    pub obstacle_clearance: f64,
    /// Target clearance schedule `(tau_end, clearance mm)`.
    pub target_clearance: Vec<(f64, f64)>,
    /// Margin inside the arm joint limits (rad).
    pub limit_margin: f64,
    /// Extra clearance of the sampled rows of bounce problems (mm).
    pub sample_margin: f64,
}

/// A scene object: a solid as declared (issue 11), which the planner's rows and `check`
/// measure exact distances to.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ObjectOut {
    /// Name.
    pub name: String,
    /// `cylinder` (along its local z), `box` or `ellipsoid`.
    pub shape: String,
    /// Centre in W (mm).
    pub centre: [f64; 3],
    /// Half-extents along its local axes (mm): a cylinder's `[radius, radius, height / 2]`,
    /// a box's half-sizes, an ellipsoid's semi-axes.
    pub half_extents: [f64; 3],
    /// Euler angles (phi, psi, gamma) (rad).
    pub euler: [f64; 3],
}

/// An object held in a hand during a movement: spheres fixed in the hand frame 7.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CarriedOut {
    /// The object's name.
    pub object: String,
    /// `left` or `right`.
    pub arm: String,
    /// Sphere centres in frame 7 (mm).
    pub local_centres: Vec<[f64; 3]>,
    /// Sphere radius (mm).
    pub radius: f64,
    /// The object itself, the cylinder the spheres model, in frame 7 (issue 11): what `check`
    /// measures a grasp or a release against. Absent for a box.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cylinder: Option<HeldCylinderOut>,
    /// The object itself when it is a box (issue 16), in frame 7.
    #[serde(default, rename = "box", skip_serializing_if = "Option::is_none")]
    pub held_box: Option<HeldBoxOut>,
}

/// A held box in the hand frame 7.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct HeldBoxOut {
    /// Its centre in frame 7 (mm).
    pub centre: [f64; 3],
    /// Its local x, y and z axes in frame 7 (unit, right-handed).
    pub axes: [[f64; 3]; 3],
    /// Its half extents along them (mm).
    pub half: [f64; 3],
}

/// A held cylinder in the hand frame 7.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct HeldCylinderOut {
    /// Its centre in frame 7 (mm).
    pub centre: [f64; 3],
    /// Its axis in frame 7 (unit).
    pub axis: [f64; 3],
    /// Its radius (mm).
    pub radius: f64,
    /// Half its height (mm).
    pub half_height: f64,
}

/// A target pose of a final posture problem.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TargetOut {
    /// Where the grasp point `H + d_HO z7` must be (mm).
    pub x_tar: [f64; 3],
    /// The direction of x7.
    pub z_tar: [f64; 3],
    /// d_HO (mm).
    pub d_ho: f64,
    /// The direction of z7 where the grip fixes it (a box's pinch, issue 16).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub approach: Option<[f64; 3]>,
}

/// One segment of a movement.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SegmentOut {
    /// Start time within the movement (s).
    pub t_start: f64,
    /// Duration (s).
    pub td: f64,
    /// Bounce time t_b.
    pub tb: f64,
    /// Start posture of the moving arm (11 joints, rad).
    pub theta0: Vec<f64>,
    /// Final posture.
    pub thetaf: Vec<f64>,
    /// Bounce posture; absent for a direct movement.
    pub thetab: Option<Vec<f64>>,
    /// The pose the final posture reaches, if it has one.
    pub target: Option<TargetOut>,
}

/// One solved problem.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ProblemOut {
    /// Name, e.g. `P1a`, `P4a_1`, `P4b`.
    pub name: String,
    /// `final` (Pa) or `bounce` (Pb).
    pub kind: String,
    /// Variables N.
    pub n: usize,
    /// Constraint rows M.
    pub m: usize,
    /// Nonzeros of the Jacobian.
    pub jacobian_nonzeros: usize,
    /// Objective at the solution, recomputed by the model.
    pub objective: f64,
    /// Status after the model's recheck.
    pub status: String,
    /// The solver's own status.
    pub native_status: String,
    /// Iterations, where the solver counts them.
    pub iterations: Option<usize>,
    /// Wall time of the solve (s).
    pub time_s: f64,
    /// Of which in model evaluations (s).
    pub time_eval_s: f64,
    /// Largest violation, recomputed by the model.
    pub max_violation: f64,
    /// The model's KKT residual of the whole problem at the answer, with the solver's
    /// multipliers (zeros for rows outside a working set); `null` where the solver gives no
    /// multipliers (NLopt) or in plans written before it was recorded.
    #[serde(default)]
    pub kkt_residual: Option<f64>,
    /// Per family: name, rows, worst violation, smallest slack.
    pub families: Vec<FamilyOut>,
    /// Per term of the objective: its name and its value (weight included) at the answer,
    /// from the model's report; they add up to `objective` (empty in plans written before
    /// they were recorded).
    #[serde(default)]
    pub terms: Vec<TermOut>,
    /// The answer: the problem's variables at the point returned (rad; the arm joints of a
    /// final posture, those of the bounce posture; empty in plans written before it was
    /// recorded).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub x: Vec<f64>,
    /// With `working_set = true`: the solves and the rows of the last working set.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub working_set: Option<WorkingSetOut>,
    /// With several starts (bounce problems, `bounce_starts > 1`): how the answer was chosen.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub search: Option<SearchOut>,
    /// Model evaluations of the solve, by kind (absent in plans written before they were
    /// recorded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub evaluations: Option<EvaluationsOut>,
    /// The stages the problem was solved through, in the order they ran ([`StageOut`]); a
    /// stage that did not run is absent (empty in plans written before they were recorded).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub stages: Vec<StageOut>,
}

/// One stage of a problem's solve ([`ProblemOut::stages`]).
///
/// A final posture problem (Pa) runs `turns` (only when the hand starts far from the target's
/// orientation: the steps that turn it, each solved without the obstacles), `relaxation` (the
/// search on the relaxed problem, the obstacles' inscribed ellipsoids), `exact` (the search on
/// the problem itself from the relaxation's answer) and `fallback` (the search on the problem
/// from its own start, when the relaxation or the exact phase did not succeed). A bounce problem
/// (Pb) runs `screening` instead of those three with `screening = true` (every solve of the
/// screened pairs), or `relaxation`, `exact` and `fallback` (each a multistart with
/// `bounce_starts > 1`); then `margins`, the fixed point between samples (each solve again from the
/// previous answer with raised margins, or a new search where that fails), after a first
/// search that solved the problem. A problem without a relaxation runs `exact` only.
///
/// The problem's `time_s` is the sum of its stages' but for the solves it does not count:
/// `turns`, a `relaxation` and an `exact` phase that a `fallback` replaced, and the solves of
/// `margins` that failed.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StageOut {
    /// The stage's name: `turns`, `relaxation`, `exact`, `fallback`, `screening` or `margins`.
    pub stage: String,
    /// The wall time of the stage's solves (s), measured as the problem's `time_s` measures it:
    /// the solver's own clock of each solve (of a multistart, the whole search's wall time; of
    /// working sets, all rounds'), the time of a solve that could not run from the outside; the
    /// building of the problems between them is not included.
    pub time_s: f64,
    /// The solver calls the stage made: a multistart's starts, working sets' rounds, each
    /// step of `turns`, each solve of `screening` and of `margins`.
    pub solves: usize,
    /// Iterations, where the solver counts them (of a multistart, the chosen start's), summed
    /// over the stage's solves.
    pub iterations: Option<usize>,
    /// How the stage ended: `solved`, `failed` (not solved) or `error` (a solve could not
    /// run); for `margins`, why the fixed point stopped: `settled` (every row keeps its
    /// clearance between samples), `solve limit` (its solves spent), `no progress` (the least
    /// slack gained too little), `not raised` (no margin grew), `unsolved` (a new search did
    /// not solve the problem) or `re-solve failed` (a joint problem's answer kept, the solve
    /// from it with raised margins not solved).
    pub outcome: String,
}

/// Calls and time of one kind of model evaluation.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CountOut {
    /// Calls.
    pub calls: u64,
    /// Time (s).
    pub time_s: f64,
}

/// The model evaluations of a solve ([`ProblemOut::evaluations`]): objective, its gradient,
/// the rows, the Jacobian (with or without the rows) and the Hessian of the Lagrangian.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EvaluationsOut {
    /// Objective values.
    pub f: CountOut,
    /// Objective gradients.
    pub grad: CountOut,
    /// Row values.
    pub g: CountOut,
    /// Jacobians.
    pub jac: CountOut,
    /// Hessians.
    pub hess: CountOut,
}

impl EvaluationsOut {
    /// Both solves' evaluations together.
    pub fn plus(&self, o: &EvaluationsOut) -> EvaluationsOut {
        let s = |a: CountOut, b: CountOut| CountOut {
            calls: a.calls + b.calls,
            time_s: a.time_s + b.time_s,
        };
        EvaluationsOut {
            f: s(self.f, o.f),
            grad: s(self.grad, o.grad),
            g: s(self.g, o.g),
            jac: s(self.jac, o.jac),
            hess: s(self.hess, o.hess),
        }
    }
}

impl From<&nlp_core::EvalStats> for EvaluationsOut {
    fn from(e: &nlp_core::EvalStats) -> Self {
        let c = |k: nlp_core::EvalCount| CountOut {
            calls: k.calls,
            time_s: k.nanos as f64 * 1e-9,
        };
        EvaluationsOut {
            f: c(e.f),
            grad: c(e.grad),
            g: c(e.g),
            jac: c(e.jac),
            hess: c(e.hess),
        }
    }
}

/// How a bounce problem's answer was chosen among several starts ([`ProblemOut::search`]).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SearchOut {
    /// Starts solved (1 when the first start was verified at the objective's lower bound 0).
    pub starts: usize,
    /// The number of the chosen start (0: the problem's own start).
    pub chosen: usize,
    /// Whether the first start ended at the lower bound (no other start was needed).
    pub at_lower_bound: bool,
    /// Each start's objective at its answer, `null` where it was not a verified local optimum.
    pub objectives: Vec<Option<f64>>,
}

/// How a problem solved by working sets went ([`ProblemOut::working_set`]).
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
pub struct WorkingSetOut {
    /// Solves (rounds), the fallback to the whole problem included.
    pub rounds: usize,
    /// Rows of the last working set (of the problem's `m`).
    pub rows: usize,
}

/// A term's line in [`ProblemOut`].
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct TermOut {
    /// The term's name (the scenario's, spaces as `_`).
    pub name: String,
    /// Its weighted value at the answer.
    pub value: f64,
}

/// A family's line in [`ProblemOut`].
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FamilyOut {
    /// Family name.
    pub name: String,
    /// Rows.
    pub rows: usize,
    /// Worst violation.
    pub worst_violation: f64,
    /// Smallest slack.
    pub min_slack: f64,
}

/// One movement of the sequence.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MovementOut {
    /// 1-based position in the sequence.
    pub index: usize,
    /// Name from the scenario.
    pub name: String,
    /// `reach_to_grasp`, `transport_place`, `hand_over`, `return_home`.
    pub kind: String,
    /// The moving arm, `left` or `right`.
    pub arm: String,
    /// The object the movement is about, if any.
    pub object: Option<String>,
    /// Objects that are not obstacles of this movement for the given reason
    /// (`grasped`, `carried`, `support`), by name.
    pub exempt: Vec<(String, String)>,
    /// The scene during the movement (carried objects removed, placed ones at their new place).
    pub scene: Vec<ObjectOut>,
    /// What the moving arm carries.
    pub carried: Option<CarriedOut>,
    /// What the idle arm carries.
    pub idle_carried: Option<CarriedOut>,
    /// The idle arm's posture during the movement (rad).
    pub idle_posture: Vec<f64>,
    /// The segments.
    pub segments: Vec<SegmentOut>,
    /// The problems solved.
    pub problems: Vec<ProblemOut>,
    /// Sample times within the movement (s).
    pub times: Vec<f64>,
    /// Right arm joints at each sample (11, rad).
    pub right: Vec<Vec<f64>>,
    /// Left arm joints at each sample (11, rad).
    pub left: Vec<Vec<f64>>,
    /// The moving hand's palm point H at each sample (mm).
    pub hand_path: Vec<[f64; 3]>,
    /// A movement of both arms (issue 16; `kind = "hand_over"`, `"transport"` or
    /// `"reach_to_grasp"` of a scenario's `arm = "both"`): the second moving arm. `arm`, `segments`, `hand_path` and `carried` are
    /// then the receiving arm's, and `idle_carried` and `idle_posture` (its start) the second
    /// arm's, which moves along `second.segments` during the same interval.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub second: Option<SecondArmOut>,
}

/// The second moving arm of a movement of both arms (issue 16).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SecondArmOut {
    /// `left` or `right`: the arm that is not the movement's `arm`.
    pub arm: String,
    /// Its segments, over the same times as the movement's.
    pub segments: Vec<SegmentOut>,
    /// Its palm point H at each sample (mm).
    pub hand_path: Vec<[f64; 3]>,
    /// In a reach of both hands (`kind = "reach_to_grasp"`): the object this hand grasps (the
    /// movement's `object` is the first hand's; both may name one object).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub object: Option<String>,
}
