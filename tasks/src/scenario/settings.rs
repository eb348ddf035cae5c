//! The planner's settings as a scenario gives them (`[settings]`), their bounds, and the size
//! bounds that refuse a scenario before any solve (issue 12, item 9).

use crate::motion::trajectory::Timing;
use crate::PlanError;

/// How the target pose enters a final posture problem.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PoseMode {
    /// The paper's reading: `|h1|^2 <= delta_pos` and `|h2|^2 <= delta_or` (two rows).
    Squared,
    /// True equalities: `h1 = 0` (3 rows), `x7 . u = x7 . v = 0` for two unit vectors `u, v`
    /// orthogonal to `z_tar` (2 rows), and `x7 . z_tar >= 0` (one row, against the flipped
    /// hand). Full rank where the squared form's gradient vanishes.
    Equality,
}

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
    /// contact at tau = 1 ([`TargetClearance`](crate::scenario::semantics::TargetClearance); as printed the row is infeasible at tau = 1,
    /// where the fingers touch the object: aros-facts.md, readings).
    pub target_clearance: Vec<(f64, f64)>,
    /// Solutions keep this far inside the arm's joint limits (rad; HUMP keeps 1 degree).
    pub limit_margin: f64,
    /// A user margin (mm) added on top to the torso, table, other-arm and target rows of a
    /// bounce problem (default 0). Those rows hold at the samples only; what keeps them
    /// between samples is the margins derived from the motion ([`sample_margins`](crate::planner::margins::sample_margins), issue 11,
    /// section 3), which replaced this setting's former 0.5 mm (it covered the toy-vehicle
    /// task at N_T = 20, not a small scene at N_T = 7 or 10, which dipped 1 to 1.8 mm into the
    /// table between samples).
    pub sample_margin: f64,
    /// Screening of the bounce problems (issue 6): solve with only the obstacle and other-arm
    /// pairs that come within [`SCREEN_DISTANCE`](crate::planner::problems::SCREEN_DISTANCE) of contact along the direct movement, check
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
/// ([`robot_model::N_SPHERES`] + [`crate::terms::expr::MAX_OBJECT_SPHERES`]) against the torso, the
/// table, every object and each sphere of the idle arm and of what it holds; plus the joints
/// (9) and the target clearance (one row per sphere of the arm).
pub fn bounce_rows_bound(n_t: usize, objects: usize) -> usize {
    bounce_rows_bound_with(n_t, objects, crate::terms::expr::MAX_OBJECT_SPHERES)
}

/// [`bounce_rows_bound`] where a held object has up to `carried` spheres (a box's covering
/// has up to [`crate::scenario::semantics::BOX_SPHERES`]).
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
