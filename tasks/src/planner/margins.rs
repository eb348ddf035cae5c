//! The margins between samples (issue 11, section 3): the bounce problems' rows hold at the
//! samples; these margins, derived from the motion of every sphere on a fine grid (exact
//! distances at the grid points, a bound for convex sets between them), make them hold
//! between samples too. [`sample_margins`] serves one arm's rows, [`arms_margins`] the rows
//! between two moving arms; the planner raises them in a fixed point (`Planner::solve_bounce`,
//! `joint_bounce`) until an answer needs no more.

use super::problems::{bounce_kin, held_floor, GIVEN_TOLERANCE};
use crate::motion::kin::{ArmKin, Layout};
use crate::motion::trajectory::{bounce_range, joint_at};
use crate::scenario::semantics::TargetClearance;
use crate::scenario::settings::PlannerSettings;
use crate::terms::setting::ArmSetting;
use robot_model::{Robot, N_JOINTS};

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

/// What [`sample_margins`] and [`arms_margins`] gather row by row: each row's margins into
/// its family's table, and the least slack between samples with where it is.
struct Gather {
    n_t: usize,
    /// One row's margins per sample, reused.
    col: Vec<f64>,
    /// The least slack, its family, interval and row.
    worst: (f64, (&'static str, usize, usize)),
}

impl Gather {
    fn new(n_t: usize) -> Self {
        Self {
            n_t,
            col: vec![0.0; n_t + 1],
            worst: (f64::INFINITY, ("-", 0, 0)),
        }
    }

    /// A table of `rows` rows' margins per sample, all 0.
    fn table(&self, rows: usize) -> Vec<Vec<f64>> {
        vec![vec![0.0; rows]; self.n_t + 1]
    }

    /// Row `r` of `family` along `path`: its margins into column `r` of `table`.
    fn row(&mut self, family: &'static str, table: &mut [Vec<f64>], r: usize, path: &RowPath) {
        let w = row_between(self.n_t, MARGIN_SUBSTEPS, path, &mut self.col);
        if w.0 < self.worst.0 {
            self.worst = (w.0, (family, w.1, r));
        }
        for (i, v) in self.col.iter_mut().enumerate() {
            table[i][r] = *v;
            *v = 0.0;
        }
    }

    /// A row that keeps the same distance `reach` everywhere, its grid steps' chord, bow and
    /// rolling radius from `step`.
    fn uniform(
        &mut self,
        family: &'static str,
        table: &mut [Vec<f64>],
        r: usize,
        d: &[f64],
        reach: f64,
        step: &dyn Fn(usize) -> (f64, f64, f64),
    ) {
        let path = RowPath {
            d,
            reach: &|_| reach,
            at: &|_| reach,
            row: &|_| reach,
            step,
            pointwise: None,
        };
        self.row(family, table, r, &path);
    }

    fn done(self, need: SampleMargins) -> BetweenSamples {
        BetweenSamples {
            need,
            slack: self.worst.0,
            worst: self.worst.1,
        }
    }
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
    let n_t = settings.n_t;
    let motion = arms.map(|a| {
        let (kin, mo) = bounce_motion(a.setting, a.thetaf, a.free_hand, settings, a.x);
        (mo, kin.radii())
    });
    let n = robot_model::N_SPHERES;
    let (mr, rr) = &motion[0];
    let (ml, rl) = &motion[1];
    let mut g = Gather::new(n_t);
    let mut need = SampleMargins {
        other: g.table(n * n),
        ..SampleMargins::default()
    };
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
            let step = |j: usize| {
                let (u, v) = (rel[j], rel[j + 1]);
                (
                    norm([v[0] - u[0], v[1] - u[1], v[2] - u[2]]),
                    mr.bow[j][a] + ml.bow[j][b],
                    0.0,
                )
            };
            g.uniform("arms", &mut need.other, a * n + b, &d, reach, &step);
        }
    }
    g.done(need)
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
    let mut g = Gather::new(n_t);
    let mut need = SampleMargins::default();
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
    need.torso = g.table(ns);
    need.table = g.table(ns);
    for k in 0..ns {
        let r = radii[k];
        let d = d_of(&|c| robot_model::rest::torso_clearance(t, *c, 0.0), k);
        let step = |j: usize| (mo.chord_xy[j][k], mo.bow_xy[j][k], torso_round);
        g.uniform("torso", &mut need.torso, k, &d, r, &step);
        // The table: a half-space; the bound is how far the distance itself bends below its
        // chord (the sphere's z, or a held object's lowest point: `held_table_row`, whose
        // other spheres' rows are constants).
        let held = kin.lowest_held().filter(|_| k >= n15);
        let floor = held_floor(robot, setting);
        if held.is_some() && k > n15 {
            continue;
        }
        let (d, reach): (Vec<f64>, f64) = match held {
            Some(o) => (
                // The exact lowest point (the row's smoothing only adds to it).
                p.iter()
                    .map(|c| ArmKin::held_lowest(o, c, 0.0) - floor)
                    .collect(),
                0.0,
            ),
            None => (d_of(&|c| c[2] - robot.table_height, k), r),
        };
        let bows = half_space_bows(&d, s);
        let step = |j: usize| (0.0, bows[j], f64::INFINITY);
        g.uniform("table", &mut need.table, k, &d, reach, &step);
    }
    if !setting.obstacles.is_empty() {
        need.obstacles = g.table(setting.obstacles.len() * ns);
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
            let step = |j: usize| (mo.chord[j][k], mo.bow[j][k], round);
            g.uniform(
                "obstacles",
                &mut need.obstacles,
                l * ns + k,
                &d,
                reach,
                &step,
            );
        }
    }
    let no = setting.other.spheres.len();
    if no > 0 {
        need.other = g.table(ns * no);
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
            let step = |i: usize| (mo.chord[i][k], mo.bow[i][k], 0.0);
            g.uniform("other_arm", &mut need.other, k * no + j, &d, reach, &step);
        }
    }
    if let Some(tc) = target {
        need.target = g.table(ns);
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
            let path = RowPath {
                d: &d,
                reach: &reach,
                at: &|j| r + eps(j).min(0.0),
                row: &|i| r + eps(i * s),
                step: &|j| (mo.chord[j][k], mo.bow[j][k], round),
                pointwise: Some(if tc.schedule.release { 0 } else { n_t - 1 }),
            };
            g.row("target_clearance", &mut need.target, k, &path);
        }
    }
    g.done(need)
}

/// The bounds of a bounce problem's joint-limit rows (eq. 12, the family `joint_limits`) that
/// make them hold between the samples too (issue 24), `[i][r]` for sample `i = 0..=n_t` (0
/// unused) and the row's joint `joints[r]`. Each joint follows eq. (3) in time, `theta(tau) =
/// theta0 + a g(tau) + c b(tau)`, linear in its bounce posture `c = thetab - theta0`, so its
/// whole path keeps within its limits on a stretch of time exactly when `c` is within the
/// range of [`bounce_range`] there. The row of sample `i` answers for the stretch around it
/// (half an interval to each side; the first free sample's back to the start, the last's on
/// to the end, since the end samples' rows are constants): its bound is the value the sample
/// takes at the end of that range, `theta0 + a g_i + c_lo b_i` (and `c_hi` above), where that
/// is inside the row's own bound, and the row's own bound elsewhere. Every row holds exactly
/// when the path keeps within the limits at every instant, so no margin rounds are needed
/// (the bounds do not depend on the bounce posture) and the optimum is the true one of the
/// path's rule, not a conservative one.
///
/// The limits of the path are the row's (an arm joint `limit_margin` inside its limits, a hand
/// joint at them), widened to an end posture that lies beyond them (a start posture within the
/// margin of a limit: the path has to leave it); where a row's own bound and the path's
/// conflict (only then), the path's win: they keep it within the joint's true limits.
pub fn joint_limit_bounds(
    kin: &ArmKin,
    joints: &[usize],
    limit_margin: f64,
    tb: f64,
    n_t: usize,
) -> Vec<Vec<(f64, f64)>> {
    let (lo, hi) = (kin.model.lower(), kin.model.upper());
    let row = |j: usize| {
        let mg = if j < 7 { limit_margin } else { 0.0 };
        (lo[j] + mg, hi[j] - mg)
    };
    let Layout::Bounce {
        theta0,
        thetaf,
        direct,
        bounce,
        ..
    } = &kin.layout
    else {
        return vec![joints.iter().map(|&j| row(j)).collect(); n_t + 1];
    };
    let dt = 1.0 / n_t as f64;
    (0..=n_t)
        .map(|i| {
            joints
                .iter()
                .map(|&j| {
                    let (lo_r, hi_r) = row(j);
                    let (g, b) = (direct[i], bounce[i]);
                    if i >= n_t {
                        // The given final posture: its rows are constants ([`GIVEN_TOLERANCE`]).
                        let tf = thetaf[j];
                        let l = if tf < lo_r && lo_r - tf <= GIVEN_TOLERANCE {
                            tf
                        } else {
                            lo_r
                        };
                        let h = if tf > hi_r && tf - hi_r <= GIVEN_TOLERANCE {
                            tf
                        } else {
                            hi_r
                        };
                        return (l, h);
                    }
                    if i == 0 || !(b > 0.0) {
                        return (lo_r, hi_r);
                    }
                    let (t0, tf) = (theta0[j], thetaf[j]);
                    let lo_p = lo_r.min(t0).min(tf);
                    let hi_p = hi_r.max(t0).max(tf);
                    let tau = i as f64 * dt;
                    let span = [
                        if i == 1 { 0.0 } else { tau - dt / 2.0 },
                        if i + 1 == n_t { 1.0 } else { tau + dt / 2.0 },
                    ];
                    let [c_lo, c_hi] = bounce_range(t0, tf, tb, lo_p, hi_p, span);
                    // The sample's value at c, as the row computes it (eq. 3).
                    let at = |c: f64| joint_at(t0, tf, t0 + c, g, b);
                    let (p_lo, p_hi) = (
                        if c_lo.is_finite() {
                            at(c_lo)
                        } else {
                            f64::NEG_INFINITY
                        },
                        if c_hi.is_finite() {
                            at(c_hi)
                        } else {
                            f64::INFINITY
                        },
                    );
                    let (l, h) = (lo_r.max(p_lo), hi_r.min(p_hi));
                    if l <= h {
                        (l, h)
                    } else {
                        (p_lo, p_hi)
                    }
                })
                .collect()
        })
        .collect()
}

/// Where a movement's rows do not hold between samples, in words: the least slack of
/// [`sample_margins`] (`between`, computed for `setting` with `free_hand`) as the sphere, what
/// it comes near, and how near. `None` when every row holds.
#[derive(Clone, Debug, PartialEq)]
pub struct WorstPair {
    /// The family (`torso`, `table`, `obstacles`, `other_arm`, `target_clearance`).
    pub family: &'static str,
    /// The interval, from sample `interval` to `interval + 1`.
    pub interval: usize,
    /// The sphere of the moving arm (`wrist`, `object1`).
    pub sphere: String,
    /// What it comes near: `torso`, `table`, an object's name, `the other arm's `elbow``.
    pub obstacle: String,
    /// The least clearance there (mm; negative: inside).
    pub clearance: f64,
    /// The clearance its row keeps (mm).
    pub keeps: f64,
}

impl WorstPair {
    /// The pair of `between`'s least slack, if it is below the rounding of
    /// [`BetweenSamples::holds`].
    pub fn of(
        between: &BetweenSamples,
        setting: &ArmSetting,
        free_hand: bool,
        settings: &PlannerSettings,
    ) -> Option<Self> {
        if between.holds() {
            return None;
        }
        let (family, interval, r) = between.worst;
        let kin = bounce_kin(setting, &setting.theta0, free_hand, settings);
        let names = kin.sphere_names();
        let ns = names.len().max(1);
        let name = |k: usize| names.get(k).cloned().unwrap_or_else(|| format!("{k}"));
        let (sphere, obstacle, keeps) = match family {
            "obstacles" => (
                name(r % ns),
                setting
                    .obstacles
                    .get(r / ns)
                    .map_or_else(|| "an obstacle".into(), |o| o.name.clone()),
                settings.obstacle_clearance,
            ),
            "other_arm" => {
                let no = setting.other.spheres.len().max(1);
                let j = r % no;
                let other = robot_model::SPHERE_NAMES
                    .get(j)
                    .map_or_else(|| format!("{j}"), |s| s.to_string());
                (name(r / no), format!("the other arm's `{other}`"), 0.0)
            }
            "target_clearance" => (name(r), "the object it grasps or releases".into(), 0.0),
            f => (name(r), f.to_string(), 0.0),
        };
        Some(Self {
            family,
            interval,
            sphere,
            obstacle,
            clearance: keeps + between.slack,
            keeps,
        })
    }
}
