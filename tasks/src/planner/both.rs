//! The joint problems of the movements of both arms at once (issue 16), which the kinds
//! [`hand_over`](super::kinds::hand_over), [`carry_both`](super::kinds::carry_both) and
//! [`reach_both`](super::kinds::reach_both) are made of: each arm's part, the joint final and
//! bounce problems with their fixed point between samples, the rows between the two arms, and
//! the movement's record.
//!
//! Both arms move during one interval `T_d` with the same time law (the paper's eqs. 3 to 5
//! with one `t_b`), so they start and stop together. The problems are the two one-arm problems
//! declared side by side in one model (`right.` and `left.` names,
//! [`nlp_core::Model::set_prefix`]), the rows between the two arms as a family of their own,
//! and, for the receiving hand, the clearance from the object in the other (moving) hand:
//! - joint Pa: both final postures, each hand's pose rows, each arm's collision rows, and the
//!   arm-against-arm rows at the final postures;
//! - joint Pb: both bounce postures (7 joints for the giver, 9 for the receiver), each arm's
//!   rows at every sample, the arm-against-arm rows at every sample between the two moving
//!   arms, and the receiving hand's contact schedule against the cylinder held by the giver,
//!   at the giver's posture of the same sample.
//!
//! The roles of the hands are cost weights ([`crate::scenario::Roles`]): symmetric (each arm's
//! terms with their weights), a leading hand whose terms weigh `lead_weight` times more, and
//! the weight of [`ArrivalSynchrony`], which asks both hands to be equally far along their way
//! at every sample.

use super::{
    another_round, bounce_segment, carried_out, other, with_arm, Planner, StageEffort, World,
};
use crate::motion::kin::ArmKin;
use crate::motion::trajectory::sample_postures;
use crate::plan::{MovementOut, ObjectOut, ProblemOut, SecondArmOut, SegmentOut};
use crate::planner::families::solid_row;
use crate::planner::margins::{sample_margins, SampleMargins};
use crate::planner::problems::{add_bounce_arm_with, add_final_arm, PoseTarget};
use crate::scenario::semantics::TargetClearance;
use crate::scenario::{MovementSpec, Roles};
use crate::terms::costs::CostUse;
use crate::terms::setting::{ArmSetting, OtherArm};
use crate::PlanError;
use autodiff::Scalar;
use nlp_core::{Block, IndexSet, Model, Problem, Vars};
use robot_model::{frame::dot, Arm, PreparedSolid, Vec3, N_JOINTS, N_SPHERES};
use std::sync::Arc;

/// Scales every cost term's weight by `factor` (the leading hand's).
fn scaled(costs: &[CostUse], factor: f64) -> Vec<CostUse> {
    costs
        .iter()
        .map(|c| CostUse {
            weight: c.weight * factor,
            ..c.clone()
        })
        .collect()
}

/// The rows between the two arms' spheres (`r_a + r_b + margin - |P_a - P_b| <= 0`, mm), at the
/// final postures or at every sample of the joint bounce problem. The block reads the right
/// arm's variables, then the left arm's.
struct ArmsRows {
    right: Arc<ArmKin>,
    left: Arc<ArmKin>,
    n_right: usize,
    /// The spheres of each arm that take part (the arm-hand's 15; a held object is measured
    /// by the target rows of the hand that grasps it, or by each arm's own rows).
    spheres: usize,
    margin: f64,
    /// The between-samples margins (mm), `[i][a * spheres + b]` ([`crate::planner::margins::arms_margins`]);
    /// empty: none.
    between: Vec<Vec<f64>>,
}

impl ArmsRows {
    /// Rows `rows` (positions `a * spheres + b`) of sample `i` from both arms' spheres.
    fn write<S: Scalar>(
        &self,
        i: usize,
        x: &[S],
        rows: impl Iterator<Item = usize>,
        out: &mut [S],
    ) {
        let (xr, xl) = x.split_at(self.n_right);
        let pr = self.right.spheres(&self.right.posture(i, xr));
        let pl = self.left.spheres(&self.left.posture(i, xl));
        let (rr, rl) = (self.right.radii(), self.left.radii());
        let n = self.spheres;
        for r in rows {
            let (a, b) = (r / n, r % n);
            let d = [
                pr[a][0] - pl[b][0],
                pr[a][1] - pl[b][1],
                pr[a][2] - pl[b][2],
            ];
            let between = crate::planner::margins::margin_at(&self.between, i, r);
            out[r] = -(dot(d, d)).sqrt() + (rr[a] + rl[b] + self.margin + between);
        }
    }
}

impl Block for ArmsRows {
    fn eval<S: Scalar>(&self, index: &[usize], x: &[S], out: &mut [S]) {
        let i = index.first().copied().unwrap_or(0);
        self.write(i, x, 0..self.spheres * self.spheres, out);
    }

    /// Only the pairs wanted: a working set, or the Hessian of the rows with a multiplier.
    fn eval_rows<S: Scalar>(&self, index: &[usize], x: &[S], wanted: &[usize], out: &mut [S]) {
        let i = index.first().copied().unwrap_or(0);
        self.write(i, x, wanted.iter().copied(), out);
    }
}

/// The receiving hand's clearance from the cylinder held by the other hand, at the other
/// hand's posture of the same sample: the sphere's centre is taken into the holder's frame 7,
/// where the cylinder is fixed, and measured as the one-arm target rows measure it
/// ([`crate::planner::families::TargetRows`]).
pub(super) struct HeldTargetRows {
    pub(super) receiver: Arc<ArmKin>,
    pub(super) holder: Arc<ArmKin>,
    /// Whether the receiver's variables come first (the right arm's always do).
    pub(super) receiver_first: bool,
    pub(super) n_first: usize,
    /// The held cylinder in the holder's frame 7.
    pub(super) local: PreparedSolid,
    /// Clearance per sample and sphere (mm), [`crate::scenario::semantics::ContactSchedule`].
    pub(super) clearance: Vec<Vec<f64>>,
    pub(super) relaxed: bool,
}

impl Block for HeldTargetRows {
    fn eval<S: Scalar>(&self, index: &[usize], x: &[S], out: &mut [S]) {
        let i = index.first().copied().unwrap_or(0);
        let (a, b) = x.split_at(self.n_first);
        let (xr, xh) = if self.receiver_first { (a, b) } else { (b, a) };
        let p = self.receiver.spheres(&self.receiver.posture(i, xr));
        let f7 = self
            .holder
            .model
            .forward(&self.holder.posture(i, xh))
            .frames[7];
        let radii = self.receiver.radii();
        for (k, o) in out.iter_mut().enumerate() {
            let d: Vec3<S> = [p[k][0] - f7.p[0], p[k][1] - f7.p[1], p[k][2] - f7.p[2]];
            let local = [dot(d, f7.x), dot(d, f7.y), dot(d, f7.z)];
            *o = solid_row(
                &self.local,
                self.relaxed,
                &local,
                radii[k],
                self.clearance[i][k],
            );
        }
    }
}

/// `arrival_synchrony`: the mean over the samples of `(s_R - s_L)^2`, where `s` is the
/// fraction of its way that a hand's palm point still has to go (`|H(t_i) - H(t_f)| /
/// |H(t_0) - H(t_f)|`, 1 at the start, 0 at the end). Zero when both hands are equally far
/// along their ways at every sample; the joint bounce problem's coupling term (issue 16).
struct ArrivalSynchrony {
    right: Arc<ArmKin>,
    left: Arc<ArmKin>,
    n_right: usize,
    n_t: usize,
    /// `H(t_f)` and `|H(t_0) - H(t_f)|` of each arm (right, left).
    end: [[f64; 3]; 2],
    way: [f64; 2],
    weight: f64,
}

impl Block for ArrivalSynchrony {
    fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        let (xr, xl) = x.split_at(self.n_right);
        let mut sum = S::cst(0.0);
        for i in 1..self.n_t {
            let s = |kin: &ArmKin, xs: &[S], a: usize| -> S {
                let h = kin.model.forward(&kin.posture(i, xs)).palm();
                let e = self.end[a];
                let d = [h[0] - e[0], h[1] - e[1], h[2] - e[2]];
                // A smooth norm (0.01 mm under the root): differentiable where a hand is
                // at its end point.
                (dot(d, d) + 1e-4).sqrt() * (1.0 / self.way[a])
            };
            let diff = s(&self.right, xr, 0) - s(&self.left, xl, 1);
            sum += diff * diff;
        }
        out[0] = sum * (self.weight / (self.n_t.max(2) - 1) as f64);
    }
}

/// Both hands hold one object (issue 16): the object's centre and the axes that fix its
/// orientation ([`robot_model::convex::orientation_axes`]: a cylinder's axis, a box's z and
/// x) as the right hand holds it and as the left hand holds it agree at every sample, within
/// [`HELD_TOGETHER`] mm and [`HELD_TOGETHER_AXIS`] (the chord between two unit axes), as
/// `check` measures them. Rows: `|c_R - c_L|^2 - b^2 <= 0` and, per axis,
/// `|a_R - a_L|^2 - b_a^2 <= 0`, each divided by its bound squared, with the bounds `b`,
/// `b_a` kept inside those by the sample margin.
pub(super) struct HeldTogetherRows {
    pub(super) right: Arc<ArmKin>,
    pub(super) left: Arc<ArmKin>,
    pub(super) n_right: usize,
    /// The object's centre and its orientation's axes in each hand's frame 7 (right, left).
    pub(super) centre: [[f64; 3]; 2],
    pub(super) axes: [Vec<[f64; 3]>; 2],
    /// The rows' bounds on the distance (mm) and the chord: [`HELD_TOGETHER`] and
    /// [`HELD_TOGETHER_AXIS`] less the sample margin's share, so that the motion between two
    /// samples keeps within them (`check` measures them at ten times the resolution).
    pub(super) bound: f64,
    pub(super) axis_bound: f64,
}

impl Block for HeldTogetherRows {
    fn eval<S: Scalar>(&self, index: &[usize], x: &[S], out: &mut [S]) {
        let i = index.first().copied().unwrap_or(0);
        let (xr, xl) = x.split_at(self.n_right);
        let fr = self.right.model.forward(&self.right.posture(i, xr)).frames[7];
        let fl = self.left.model.forward(&self.left.posture(i, xl)).frames[7];
        let (cr, cl) = (fr.apply_f64(self.centre[0]), fl.apply_f64(self.centre[1]));
        let dc = [cr[0] - cl[0], cr[1] - cl[1], cr[2] - cl[2]];
        let (b, c) = (self.bound * self.bound, self.axis_bound * self.axis_bound);
        out[0] = (dot(dc, dc) - b) * (1.0 / b);
        for (o, (u, v)) in out[1..]
            .iter_mut()
            .zip(self.axes[0].iter().zip(&self.axes[1]))
        {
            let (ar, al) = (fr.rotate_f64(*u), fl.rotate_f64(*v));
            let da = [ar[0] - al[0], ar[1] - al[1], ar[2] - al[2]];
            *o = (dot(da, da) - c) * (1.0 / c);
        }
    }
}

/// One arm of a movement of both arms.
pub(super) struct Part {
    pub(super) arm: Arm,
    pub(super) setting: ArmSetting,
    pub(super) target: PoseTarget,
}

/// What a movement of both arms adds to its joint bounce problem beyond each arm's part and
/// the `arms` rows: called with the model, both arms' variables and kinematics (right, left)
/// and whether it is the relaxation.
type Extra<'e> = dyn Fn(&mut Model, &[(Vars, Arc<ArmKin>)], bool) -> Result<(), PlanError> + 'e;

impl Planner<'_> {
    /// The part of `arm` in a movement of both arms: its setting without the objects `skip`
    /// and without the other arm (the rows between the two are the joint family `arms`), its
    /// final posture's costs scaled by its role, and its pose target.
    pub(super) fn part(
        &self,
        world: &World,
        arm: Arm,
        skip: &[usize],
        roles: Roles,
        target: PoseTarget,
    ) -> Part {
        let costs = scaled(&self.sc.costs_final, roles.factor(arm));
        let mut setting = self.setting(world, arm, skip, &costs);
        setting.other = OtherArm::default();
        Part {
            arm,
            setting,
            target,
        }
    }

    /// The joint final posture problem of `parts` (right, left), solved through its
    /// relaxation: both final postures (11 joints each; a receiving hand's joints from its
    /// target).
    pub(super) fn joint_final(
        &mut self,
        name: &str,
        parts: &[Part],
    ) -> Result<([[f64; N_JOINTS]; 2], ProblemOut), PlanError> {
        let (robot, settings) = (&self.sc.robot, &self.sc.settings);
        let far = parts
            .iter()
            .any(|p| crate::planner::problems::orientation_far(&p.setting, &p.target));
        let relaxed_settings = crate::planner::problems::relaxation_settings(settings, far);
        let build = |relaxed: bool| -> Result<Problem, PlanError> {
            let mut m = Model::new(name);
            let mut vars: Vec<(Vars, Arc<ArmKin>)> = Vec::new();
            for p in parts {
                m.set_prefix(&format!("{}.", p.arm.key()));
                let (s, ps) = if relaxed {
                    (p.setting.inscribed(), &relaxed_settings)
                } else {
                    (p.setting.clone(), settings)
                };
                vars.push(add_final_arm(&mut m, name, robot, &s, &p.target, ps)?);
            }
            m.set_prefix("");
            add_arms_rows(&mut m, &vars, IndexSet::scalar(), 0.0, Vec::new())?;
            Ok(m.compile()?)
        };
        let (p, q) = (build(false)?, build(true)?);
        let (x, row) = self.solve(name, "final", &p, Some(&q), Vec::new())?;
        let thetaf = std::array::from_fn(|k| {
            let part = &parts[k];
            let mut q = with_arm(&x[k * 7..(k + 1) * 7], &part.setting.theta0);
            q[7..].copy_from_slice(&part.target.hand);
            q
        });
        Ok((thetaf, row))
    }

    /// The joint bounce problem of `parts` (right, left) towards `thetaf`, `free` giving each
    /// arm's hand a bounce posture, `targets` each hand's static target with its contact
    /// schedule (a reach of both hands; none where a hand grasps nothing in the scene), with
    /// the rows and terms of `extra`; solved through its relaxation. Returns each arm's bounce
    /// variables.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn joint_bounce(
        &mut self,
        name: &str,
        parts: &[Part],
        thetaf: &[[f64; N_JOINTS]; 2],
        free: [bool; 2],
        factor: &dyn Fn(Arm) -> f64,
        targets: [Option<&TargetClearance>; 2],
        extra: &Extra<'_>,
    ) -> Result<([Vec<f64>; 2], ProblemOut), PlanError> {
        let sc = self.sc;
        let (robot, settings) = (&sc.robot, &sc.settings);
        let setting = |k: usize, relaxed: bool| ArmSetting {
            costs: scaled(&sc.costs_bounce, factor(parts[k].arm)),
            relaxed,
            ..parts[k].setting.clone()
        };
        let n_first = if free[0] { 9 } else { 7 };
        // Between samples (issue 11, section 3), each arm's rows against the torso, the table,
        // the obstacles and its own target, and the rows between the two moving arms (the
        // third entry, `arms_margins`): the margins of the direct movements first, raised while
        // an answer needs more (as `Planner::solve_bounce` does for one arm). The rows against
        // the object in the other hand (`target_clearance` of a hand-over, `held_together`)
        // have none; `check` judges them.
        let settings_b: [ArmSetting; 2] = std::array::from_fn(|k| setting(k, false));
        let margins_at = |x: Option<&[f64]>| -> [crate::planner::margins::BetweenSamples; 3] {
            let xk = |k: usize| x.map(|x| if k == 0 { &x[..n_first] } else { &x[n_first..] });
            let arm = |k: usize| {
                sample_margins(
                    robot,
                    &settings_b[k],
                    &thetaf[k],
                    free[k],
                    targets[k],
                    settings,
                    xk(k),
                )
            };
            let moving = |k: usize| crate::planner::margins::MovingArm {
                setting: &settings_b[k],
                thetaf: &thetaf[k],
                free_hand: free[k],
                x: xk(k),
            };
            [
                arm(0),
                arm(1),
                crate::planner::margins::arms_margins([moving(0), moving(1)], settings),
            ]
        };
        let build = |relaxed: bool, margins: &[SampleMargins; 3]| -> Result<Problem, PlanError> {
            let mut m = Model::new(name);
            let mut vars: Vec<(Vars, Arc<ArmKin>)> = Vec::new();
            for (k, p) in parts.iter().enumerate() {
                m.set_prefix(&format!("{}.", p.arm.key()));
                vars.push(add_bounce_arm_with(
                    &mut m,
                    name,
                    robot,
                    &setting(k, relaxed),
                    &thetaf[k],
                    free[k],
                    targets[k],
                    settings,
                    None,
                    Some(&margins[k]),
                )?);
            }
            m.set_prefix("");
            add_arms_rows(
                &mut m,
                &vars,
                IndexSet::range("i", 1..=settings.n_t),
                settings.sample_margin,
                margins[2].other.clone(),
            )?;
            extra(&mut m, &vars, relaxed)?;
            Ok(m.compile()?)
        };
        let mut margins = margins_at(None).map(|b| b.need);
        let (p, q) = (build(false, &margins)?, build(true, &margins)?);
        // The row is reported once, at the end, with the stage `margins` (as `solve_bounce`
        // does); a first search that fails reports its own.
        let was = std::mem::replace(&mut self.screened, true);
        let first = self.solve(name, "bounce", &p, Some(&q), Vec::new());
        self.screened = was;
        let (mut x, mut row) = match first {
            Ok(v) => v,
            Err(e) => {
                if let Some(r) = self.current.last().filter(|r| r.name == name).cloned() {
                    self.progress.done(&r);
                }
                return Err(e);
            }
        };
        // The stage `margins` (none when the first search did not solve the problem).
        let first_stages = row.stages.clone();
        let mut effort = StageEffort::default();
        let mut stopped = None;
        let (mut solves, mut last_slack) = (1, f64::NEG_INFINITY);
        while self.unsolved.last().is_none_or(|u| u.problem != name) {
            if let Err(why) =
                another_round(&margins_at(Some(&x)), &mut margins, solves, &mut last_slack)
            {
                stopped = Some(why);
                break;
            }
            solves += 1;
            let p = build(false, &margins)?;
            // An answer the raised margins cannot be solved from is kept as it is.
            let Some(next) = self.resolve_from(name, &p, &x, &row, &mut effort) else {
                stopped = Some("re-solve failed");
                break;
            };
            (x, row) = next;
        }
        row.stages = first_stages;
        if let Some(why) = stopped {
            row.stages.push(effort.done("margins", why));
        }
        if let Some(last) = self.current.last_mut().filter(|r| r.name == name) {
            *last = row.clone();
        }
        self.progress.done(&row);
        Ok(([x[..n_first].to_vec(), x[n_first..].to_vec()], row))
    }

    /// The movement's record: both arms' segments and samples, the first arm's in the
    /// movement's own fields and the other's in `second` ([`SecondArmOut`]).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn both_out(
        &self,
        index: usize,
        mv: &MovementSpec,
        kind: &str,
        first: Arm,
        parts: &[Part],
        thetaf: &[[f64; N_JOINTS]; 2],
        xb: &[Vec<f64>; 2],
        world: &World,
        scene_now: Vec<ObjectOut>,
        object: &str,
        exempt: Vec<(String, String)>,
        problems: Vec<ProblemOut>,
    ) -> MovementOut {
        let (robot, settings) = (&self.sc.robot, &self.sc.settings);
        let (td, tb, n_t) = (settings.timing.td, settings.timing.tb, settings.n_t);
        let segs: Vec<SegmentOut> = (0..2)
            .map(|k| {
                bounce_segment(
                    &parts[k].setting.theta0,
                    &thetaf[k],
                    &xb[k],
                    td,
                    tb,
                    Some(&parts[k].target),
                )
            })
            .collect();
        let taus: Vec<f64> = (0..=n_t).map(|i| i as f64 / n_t as f64).collect();
        let samples: Vec<Vec<[f64; N_JOINTS]>> = segs
            .iter()
            .map(|seg| {
                let q0: [f64; N_JOINTS] = std::array::from_fn(|j| seg.theta0[j]);
                let qf: [f64; N_JOINTS] = std::array::from_fn(|j| seg.thetaf[j]);
                let qb: [f64; N_JOINTS] = seg
                    .thetab
                    .as_ref()
                    .map_or(q0, |b| std::array::from_fn(|j| b[j]));
                sample_postures(&q0, &qf, &qb, seg.tb, &taus)
            })
            .collect();
        let path = |k: usize| -> Vec<[f64; 3]> {
            samples[k]
                .iter()
                .map(|q| robot.arm(parts[k].arm).forward(q).frames[7].p)
                .collect()
        };
        let (f, o) = if first == Arm::Right { (0, 1) } else { (1, 0) };
        let held = |arm: Arm| {
            world.find(object).and_then(|i| {
                world
                    .hold(i, arm)
                    .map(|h| carried_out(&world.objects[i].object.name, h))
            })
        };
        let to_vec = |v: &Vec<[f64; N_JOINTS]>| v.iter().map(|q| q.to_vec()).collect::<Vec<_>>();
        MovementOut {
            index,
            name: mv.name.clone(),
            kind: kind.into(),
            arm: first.key().to_string(),
            object: Some(object.to_string()),
            exempt,
            scene: scene_now,
            carried: held(first),
            idle_carried: held(other(first)),
            idle_posture: parts[o].setting.theta0.to_vec(),
            segments: vec![segs[f].clone()],
            problems,
            times: taus.iter().map(|t| t * td).collect(),
            hand_path: path(f),
            second: Some(SecondArmOut {
                arm: other(first).key().to_string(),
                segments: vec![segs[o].clone()],
                hand_path: path(o),
                object: None,
            }),
            right: to_vec(&samples[0]),
            left: to_vec(&samples[1]),
        }
    }

    /// Each hand's palm point at its end and the length of its straight way (right, left).
    pub(super) fn ways(
        &self,
        parts: &[Part],
        thetaf: &[[f64; N_JOINTS]; 2],
    ) -> ([[f64; 3]; 2], [f64; 2]) {
        let robot = &self.sc.robot;
        let palm = |k: usize, q: &[f64; N_JOINTS]| robot.arm(parts[k].arm).forward(q).palm();
        let ends = [palm(0, &thetaf[0]), palm(1, &thetaf[1])];
        let way = std::array::from_fn(|k| {
            let a = palm(k, &parts[k].setting.theta0);
            let b = ends[k];
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2))
                .sqrt()
                .max(1.0)
        });
        (ends, way)
    }
}

/// The term `arrival_synchrony` with weight `weight`, if positive.
pub(super) fn add_synchrony(
    m: &mut Model,
    vars: &[(Vars, Arc<ArmKin>)],
    n_t: usize,
    end: [[f64; 3]; 2],
    way: [f64; 2],
    weight: f64,
) -> Result<(), PlanError> {
    if weight > 0.0 {
        m.objective(
            "arrival_synchrony",
            ArrivalSynchrony {
                right: vars[0].1.clone(),
                left: vars[1].1.clone(),
                n_right: vars[0].1.n_vars(),
                n_t,
                end,
                way,
                weight,
            },
        )
        .reads(&[vars[0].0.all(), vars[1].0.all()])
        .add()?;
    }
    Ok(())
}

/// The family `arms`: the rows between the right arm's spheres and the left arm's over
/// `blocks` (the final postures, or every sample).
fn add_arms_rows(
    m: &mut Model,
    vars: &[(Vars, Arc<ArmKin>)],
    blocks: IndexSet,
    margin: f64,
    between: Vec<Vec<f64>>,
) -> Result<(), PlanError> {
    let names: Vec<String> = crate::motion::kin::SPHERE_NAMES
        .iter()
        .map(|s| s.to_string())
        .collect();
    let sp: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    let dims = blocks.dims().len();
    let rows = blocks
        .product(&IndexSet::named("right", &sp))
        .product(&IndexSet::named("left", &sp));
    m.constraints(
        "arms",
        rows,
        ArmsRows {
            right: vars[0].1.clone(),
            left: vars[1].1.clone(),
            n_right: vars[0].1.n_vars(),
            spheres: N_SPHERES,
            margin,
            between,
        },
    )
    .block_dims(dims)
    .reads(&[vars[0].0.all(), vars[1].0.all()])
    .upper(0.0)
    .add()?;
    Ok(())
}
