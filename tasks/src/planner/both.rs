//! Movements of both arms at once (issue 16): the hand-over in which the hand that holds the
//! object carries it to the meeting point while the other hand reaches for it there; the
//! carry of an object both hands hold; the reach in which both hands grasp at once, each its
//! own goal (two objects, or one with both hands), each hand's contact schedule against its
//! own object in the joint bounce problem.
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
    another_round, bounce_segment, carried_out, carried_spheres, object_out, other, slot, with_arm,
    Hold, Planner, StageEffort, World,
};
use crate::motion::kin::ArmKin;
use crate::motion::trajectory::sample_postures;
use crate::plan::{MovementOut, ObjectOut, ProblemOut, SecondArmOut, SegmentOut};
use crate::planner::families::solid_row;
use crate::planner::problems::{add_bounce_arm_with, add_final_arm, sample_margins, SampleMargins};
use crate::scenario::semantics::{TargetClearance, HELD_TOGETHER, HELD_TOGETHER_AXIS};
use crate::scenario::{Goal, Grip, MovementSpec, Roles};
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
    /// The between-samples margins (mm), `[i][a * spheres + b]` ([`crate::planner::problems::arms_margins`]);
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
            let between = crate::planner::problems::margin_at(&self.between, i, r);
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
struct HeldTargetRows {
    receiver: Arc<ArmKin>,
    holder: Arc<ArmKin>,
    /// Whether the receiver's variables come first (the right arm's always do).
    receiver_first: bool,
    n_first: usize,
    /// The held cylinder in the holder's frame 7.
    local: PreparedSolid,
    /// Clearance per sample and sphere (mm), [`crate::scenario::semantics::ContactSchedule`].
    clearance: Vec<Vec<f64>>,
    relaxed: bool,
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
struct HeldTogetherRows {
    right: Arc<ArmKin>,
    left: Arc<ArmKin>,
    n_right: usize,
    /// The object's centre and its orientation's axes in each hand's frame 7 (right, left).
    centre: [[f64; 3]; 2],
    axes: [Vec<[f64; 3]>; 2],
    /// The rows' bounds on the distance (mm) and the chord: [`HELD_TOGETHER`] and
    /// [`HELD_TOGETHER_AXIS`] less the sample margin's share, so that the motion between two
    /// samples keeps within them (`check` measures them at ten times the resolution).
    bound: f64,
    axis_bound: f64,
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
struct Part {
    arm: Arm,
    setting: ArmSetting,
    target: crate::planner::problems::PoseTarget,
}

/// What a movement of both arms adds to its joint bounce problem beyond each arm's part and
/// the `arms` rows: called with the model, both arms' variables and kinematics (right, left)
/// and whether it is the relaxation.
type Extra<'e> = dyn Fn(&mut Model, &[(Vars, Arc<ArmKin>)], bool) -> Result<(), PlanError> + 'e;

impl Planner<'_> {
    /// The joint final posture problem of `parts` (right, left), solved through its
    /// relaxation: both final postures (11 joints each; a receiving hand's joints from its
    /// target).
    fn joint_final(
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
    fn joint_bounce(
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
        let margins_at = |x: Option<&[f64]>| -> [crate::planner::problems::BetweenSamples; 3] {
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
            let moving = |k: usize| crate::planner::problems::MovingArm {
                setting: &settings_b[k],
                thetaf: &thetaf[k],
                free_hand: free[k],
                x: xk(k),
            };
            [
                arm(0),
                arm(1),
                crate::planner::problems::arms_margins([moving(0), moving(1)], settings),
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
        let (mut x, mut row) = self.solve(name, "bounce", &p, Some(&q), Vec::new())?;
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
        Ok(([x[..n_first].to_vec(), x[n_first..].to_vec()], row))
    }

    /// The movement's record: both arms' segments and samples, the first arm's in the
    /// movement's own fields and the other's in `second` ([`SecondArmOut`]).
    #[allow(clippy::too_many_arguments)]
    fn both_out(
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

    /// A hand-over of both arms at once (issue 16).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn hand_over_both(
        &mut self,
        index: usize,
        mv: &MovementSpec,
        world: &mut World,
        object: &str,
        to: [f64; 3],
        grip: Grip,
        roles: Roles,
    ) -> Result<MovementOut, PlanError> {
        let sc = self.sc;
        let (settings, robot) = (&sc.settings, &sc.robot);
        let oi = world.find(object).ok_or_else(|| PlanError::UnknownObject {
            movement: index,
            object: object.to_string(),
        })?;
        let holders: Vec<Arm> = world.objects[oi].holds.iter().map(|h| h.arm).collect();
        let giver = match holders.as_slice() {
            [a] => *a,
            [] => {
                return Err(PlanError::HandOver {
                    movement: index,
                    message: format!("no hand holds `{object}`: a hand-over needs one"),
                })
            }
            _ => {
                return Err(PlanError::HandOver {
                    movement: index,
                    message: format!("both hands already hold `{object}`"),
                })
            }
        };
        let receiver = other(giver);
        if let Some(&i) = world.held_by(receiver).first() {
            return Err(PlanError::HandOver {
                movement: index,
                message: format!(
                    "the {} hand, which is to receive `{object}`, holds `{}`",
                    receiver.key(),
                    world.objects[i].object.name
                ),
            });
        }
        let obj = world.objects[oi].object.clone();
        let hold = world.held(oi, giver, index)?;
        let theta_g0 = world.posture[slot(giver)];
        let theta9 = robot
            .hand
            .grip_theta_from_diameter(grip.aperture(&obj).ok_or_else(|| {
                PlanError::NotGraspable {
                    object: obj.name.clone(),
                }
            })?)?;
        let hand_g = [theta_g0[7], theta_g0[8], theta_g0[9], theta_g0[10]];
        let factor = move |arm: Arm| roles.factor(arm);
        let scene_now = scene_of(world);
        // Each arm's setting without the other arm (its rows are the joint family `arms`).
        let mut parts = Vec::new();
        for arm in [Arm::Right, Arm::Left] {
            let mut setting =
                self.setting(world, arm, &[oi], &scaled(&sc.costs_final, factor(arm)));
            setting.other = OtherArm::default();
            let target = if arm == giver {
                self.pose_target(&obj, to, hold.grip, hand_g)?
            } else {
                self.pose_target(&obj, to, grip, [0.0, theta9, theta9, theta9])?
            };
            parts.push(Part {
                arm,
                setting,
                target,
            });
        }
        let (thetaf, row_a) = self.joint_final(&format!("P{index}a"), &parts)?;
        // The object in the giver's hand: in its frame 7 (for the rows), and where it is at the
        // end (for the receiver's contact clearances).
        let local_cylinder = hold.spheres.local_solid();
        let gi = if giver == Arm::Right { 0 } else { 1 };
        let ri = 1 - gi;
        let end_frame = robot.arm(giver).forward(&thetaf[gi]).frames[7];
        let world_cylinder = hold.spheres.solid(&end_frame);
        let schedule = TargetClearance::grasp(obj.shape.clone(), settings).schedule;
        let rmodel = robot.arm(receiver);
        let contact: Vec<f64> = rmodel
            .sphere_centres(&thetaf[ri])
            .iter()
            .zip(rmodel.sphere_radii())
            .map(|(p, r)| world_cylinder.exact_clearance(*p, r))
            .collect();
        let n_t = settings.n_t;
        let clearance: Vec<Vec<f64>> = crate::motion::trajectory::samples(n_t)
            .iter()
            .map(|&t| {
                (0..N_SPHERES)
                    .map(|k| schedule.clearance(t, k, contact[k]) + settings.sample_margin)
                    .collect()
            })
            .collect();
        let (ends, way) = self.ways(&parts, &thetaf);
        let extra = |m: &mut Model, vars: &[(Vars, Arc<ArmKin>)], relaxed: bool| {
            if n_t > 1 {
                let sphere_names: Vec<&str> = crate::motion::kin::SPHERE_NAMES.to_vec();
                m.constraints(
                    "target_clearance",
                    IndexSet::range("i", 1..n_t).times_named("k", &sphere_names),
                    HeldTargetRows {
                        receiver: vars[ri].1.clone(),
                        holder: vars[gi].1.clone(),
                        receiver_first: ri == 0,
                        n_first: vars[0].1.n_vars(),
                        local: local_cylinder.clone(),
                        clearance: clearance.clone(),
                        relaxed,
                    },
                )
                .block_dims(1)
                .reads(&[vars[0].0.all(), vars[1].0.all()])
                .upper(0.0)
                .add()?;
            }
            add_synchrony(m, vars, n_t, ends, way, roles.synchrony)
        };
        let free = [receiver == Arm::Right, receiver == Arm::Left];
        let (xb, row_b) = self.joint_bounce(
            &format!("P{index}b"),
            &parts,
            &thetaf,
            free,
            &factor,
            [None, None],
            &extra,
        )?;
        // The world after: both hands hold the object at the meeting point.
        let frame7_r = robot.arm(receiver).forward(&thetaf[ri]).frames[7];
        let spheres = carried_spheres(&obj, to, &frame7_r)?;
        world.objects[oi].object.shape.centre = to;
        world.objects[oi].holds.push(Hold {
            arm: receiver,
            grip,
            spheres,
        });
        world.posture[slot(Arm::Right)] = thetaf[0];
        world.posture[slot(Arm::Left)] = thetaf[1];
        // The receiver's data in the movement's own fields (as a one-arm grasp of an object
        // in the other hand), the giver's in `second`; the receiver carries nothing during it.
        let mut out = self.both_out(
            index,
            mv,
            "hand_over",
            receiver,
            &parts,
            &thetaf,
            &xb,
            world,
            scene_now,
            &obj.name,
            vec![(obj.name.clone(), "grasped".into())],
            vec![row_a, row_b],
        );
        out.carried = None;
        out.idle_carried = Some(carried_out(&obj.name, &hold));
        Ok(out)
    }

    /// Both hands carry the object they both hold so that its centre ends at `to` (issue 16):
    /// each hand keeps its grip, and the object's pose as each hand holds it agrees at every
    /// sample ([`HeldTogetherRows`]).
    pub(super) fn transport_both(
        &mut self,
        index: usize,
        mv: &MovementSpec,
        world: &mut World,
        object: &str,
        to: [f64; 3],
        roles: Roles,
    ) -> Result<MovementOut, PlanError> {
        let sc = self.sc;
        let oi = world.find(object).ok_or_else(|| PlanError::UnknownObject {
            movement: index,
            object: object.to_string(),
        })?;
        if world.objects[oi].holds.len() != 2 {
            return Err(PlanError::HandOver {
                movement: index,
                message: format!(
                    "a transport of both arms carries an object both hands hold; `{object}` is held by {}",
                    match world.objects[oi].holds.as_slice() {
                        [] => "no hand".to_string(),
                        [h] => format!("the {} hand only", h.arm.key()),
                        _ => "both".to_string(),
                    }
                ),
            });
        }
        let obj = world.objects[oi].object.clone();
        let factor = move |arm: Arm| roles.factor(arm);
        let scene_now = scene_of(world);
        let mut parts = Vec::new();
        let mut holds = Vec::new();
        for arm in [Arm::Right, Arm::Left] {
            let hold = world.held(oi, arm, index)?;
            let q0 = world.posture[slot(arm)];
            let mut setting =
                self.setting(world, arm, &[oi], &scaled(&sc.costs_final, factor(arm)));
            setting.other = OtherArm::default();
            // The object in the collision rows once: with the right hand.
            if arm == Arm::Left {
                setting.carried = None;
            }
            let target = self.pose_target(&obj, to, hold.grip, [q0[7], q0[8], q0[9], q0[10]])?;
            parts.push(Part {
                arm,
                setting,
                target,
            });
            holds.push(hold);
        }
        let (thetaf, row_a) = self.joint_final(&format!("P{index}a"), &parts)?;
        let (ends, way) = self.ways(&parts, &thetaf);
        let n_t = sc.settings.n_t;
        // The rows keep the sample margin inside the give (at least half of it).
        let share = (1.0 - sc.settings.sample_margin / HELD_TOGETHER).max(0.5);
        // The axes that fix the object's orientation, in each hand's frame 7 (one for a
        // cylinder, two for a box).
        let axes: [Vec<[f64; 3]>; 2] = std::array::from_fn(|k| {
            robot_model::convex::orientation_axes(&holds[k].spheres.local_solid())
        });
        let rows: Vec<&str> = ["centre", "axis", "x_axis"][..1 + axes[0].len()].to_vec();
        let extra = |m: &mut Model, vars: &[(Vars, Arc<ArmKin>)], _relaxed: bool| {
            if n_t > 1 {
                m.constraints(
                    "held_together",
                    IndexSet::range("i", 1..n_t).times_named("h", &rows),
                    HeldTogetherRows {
                        right: vars[0].1.clone(),
                        left: vars[1].1.clone(),
                        n_right: vars[0].1.n_vars(),
                        centre: [holds[0].spheres.centre, holds[1].spheres.centre],
                        axes: axes.clone(),
                        bound: HELD_TOGETHER * share,
                        axis_bound: HELD_TOGETHER_AXIS * share,
                    },
                )
                .block_dims(1)
                .reads(&[vars[0].0.all(), vars[1].0.all()])
                .upper(0.0)
                .add()?;
            }
            add_synchrony(m, vars, n_t, ends, way, roles.synchrony)
        };
        let (xb, row_b) = self.joint_bounce(
            &format!("P{index}b"),
            &parts,
            &thetaf,
            [false, false],
            &factor,
            [None, None],
            &extra,
        )?;
        world.objects[oi].object.shape.centre = to;
        world.posture[slot(Arm::Right)] = thetaf[0];
        world.posture[slot(Arm::Left)] = thetaf[1];
        Ok(self.both_out(
            index,
            mv,
            "transport",
            Arm::Right,
            &parts,
            &thetaf,
            &xb,
            world,
            scene_now,
            &obj.name,
            vec![(obj.name.clone(), "carried".into())],
            vec![row_a, row_b],
        ))
    }

    /// Both hands reach and grasp at once, each its own goal (issue 16): two objects, or one
    /// object with both hands. Each arm's part has its own pose target; each arm's obstacles
    /// leave out only the object its own hand grasps (the other hand's goal stays an obstacle
    /// of this arm), which its contact schedule measures instead, in the joint bounce problem
    /// with both hands free (9 + 9 variables). Afterwards each hand holds its object.
    pub(super) fn reach_both(
        &mut self,
        index: usize,
        mv: &MovementSpec,
        world: &mut World,
        goals: [&Goal; 2],
        roles: Roles,
    ) -> Result<MovementOut, PlanError> {
        let sc = self.sc;
        let (settings, robot) = (&sc.settings, &sc.robot);
        let arms = [Arm::Right, Arm::Left];
        let mut ois = [0; 2];
        for (k, (arm, goal)) in arms.into_iter().zip(goals).enumerate() {
            let object = &goal.object;
            let fail = |message: String| PlanError::ReachBoth {
                movement: index,
                name: mv.name.clone(),
                hand: arm.key(),
                object: object.clone(),
                message,
            };
            let oi = world.find(object).ok_or_else(|| PlanError::UnknownObject {
                movement: index,
                object: object.clone(),
            })?;
            let holds = &world.objects[oi].holds;
            if holds.iter().any(|h| h.arm == arm) {
                return Err(fail(format!("the {} hand holds it already", arm.key())));
            }
            if holds.iter().any(|h| h.arm == other(arm)) {
                return Err(fail(format!(
                    "the {} hand holds it (a hand-over is `kind = \"hand_over\"`)",
                    other(arm).key()
                )));
            }
            ois[k] = oi;
        }
        // Then the hands: each reaches empty.
        for (arm, goal) in arms.into_iter().zip(goals) {
            if let Some(&i) = world.held_by(arm).first() {
                return Err(PlanError::ReachBoth {
                    movement: index,
                    name: mv.name.clone(),
                    hand: arm.key(),
                    object: goal.object.clone(),
                    message: format!(
                        "the {} hand holds `{}`: a hand that reaches is empty",
                        arm.key(),
                        world.objects[i].object.name
                    ),
                });
            }
        }
        let objs = ois.map(|i| world.objects[i].object.clone());
        let factor = move |arm: Arm| roles.factor(arm);
        let scene_now = scene_of(world);
        // Each arm's setting without the other arm (its rows are the joint family `arms`) and
        // without its own goal, which the arm's target rows measure.
        let mut parts = Vec::new();
        for (k, arm) in arms.into_iter().enumerate() {
            let mut setting =
                self.setting(world, arm, &[ois[k]], &scaled(&sc.costs_final, factor(arm)));
            setting.other = OtherArm::default();
            let (obj, grip) = (&objs[k], goals[k].grip);
            let theta9 = robot
                .hand
                .grip_theta_from_diameter(grip.aperture(obj).ok_or_else(|| {
                    PlanError::NotGraspable {
                        object: obj.name.clone(),
                    }
                })?)?;
            let target =
                self.pose_target(obj, obj.shape.centre, grip, [0.0, theta9, theta9, theta9])?;
            parts.push(Part {
                arm,
                setting,
                target,
            });
        }
        let (thetaf, row_a) = self.joint_final(&format!("P{index}a"), &parts)?;
        let (ends, way) = self.ways(&parts, &thetaf);
        let n_t = settings.n_t;
        let targets = objs
            .clone()
            .map(|o| TargetClearance::grasp(o.shape.clone(), settings));
        let extra = |m: &mut Model, vars: &[(Vars, Arc<ArmKin>)], _relaxed: bool| {
            add_synchrony(m, vars, n_t, ends, way, roles.synchrony)
        };
        let (xb, row_b) = self.joint_bounce(
            &format!("P{index}b"),
            &parts,
            &thetaf,
            [true, true],
            &factor,
            [Some(&targets[0]), Some(&targets[1])],
            &extra,
        )?;
        // The world after: each hand holds its object where it stands.
        for (k, arm) in arms.into_iter().enumerate() {
            let obj = &objs[k];
            let frame7 = robot.arm(arm).forward(&thetaf[k]).frames[7];
            let spheres = carried_spheres(obj, obj.shape.centre, &frame7)?;
            world.objects[ois[k]].holds.push(Hold {
                arm,
                grip: goals[k].grip,
                spheres,
            });
        }
        world.posture[slot(Arm::Right)] = thetaf[0];
        world.posture[slot(Arm::Left)] = thetaf[1];
        let mut exempt = vec![(objs[0].name.clone(), "grasped".to_string())];
        if objs[1].name != objs[0].name {
            exempt.push((objs[1].name.clone(), "grasped".into()));
        }
        // The right hand's data in the movement's own fields, the left's in `second`, with
        // the object it grasps; neither hand carries anything during the reach.
        let mut out = self.both_out(
            index,
            mv,
            "reach_to_grasp",
            Arm::Right,
            &parts,
            &thetaf,
            &xb,
            world,
            scene_now,
            &objs[0].name,
            exempt,
            vec![row_a, row_b],
        );
        out.carried = None;
        out.idle_carried = None;
        if let Some(second) = out.second.as_mut() {
            second.object = Some(objs[1].name.clone());
        }
        Ok(out)
    }

    /// Each hand's palm point at its end and the length of its straight way (right, left).
    fn ways(&self, parts: &[Part], thetaf: &[[f64; N_JOINTS]; 2]) -> ([[f64; 3]; 2], [f64; 2]) {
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

/// The objects nobody holds, as the plan file records them.
fn scene_of(world: &World) -> Vec<ObjectOut> {
    world
        .objects
        .iter()
        .filter(|o| o.holds.is_empty())
        .map(|o| object_out(&o.object))
        .collect()
}

/// The term `arrival_synchrony` with weight `weight`, if positive.
fn add_synchrony(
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
