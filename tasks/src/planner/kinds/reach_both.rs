//! `reach_to_grasp` of both arms (issue 16): both hands reach and grasp at once, each its own
//! goal: two objects, or one object with both hands. Each arm's obstacles leave out only the
//! object its own hand grasps (the other hand's goal stays an obstacle of this arm), which its
//! contact schedule measures instead, in the joint bounce problem with both hands free
//! (9 + 9 variables). Afterwards each hand holds its object.

use crate::motion::kin::ArmKin;
use crate::plan::MovementOut;
use crate::planner::both::add_synchrony;
use crate::planner::{carried_spheres, other, scene_of, slot, Hold, Planner, World};
use crate::scenario::semantics::TargetClearance;
use crate::scenario::{MovementKind, MovementSpec};
use crate::PlanError;
use nlp_core::{Model, Vars};
use robot_model::Arm;
use std::sync::Arc;

both_arms_kind!("reach_to_grasp", MovementKind::ReachBoth { .. }, plan);

fn plan(
    p: &mut Planner<'_>,
    index: usize,
    mv: &MovementSpec,
    world: &mut World,
) -> Result<MovementOut, PlanError> {
    let (MovementKind::ReachBoth { right, left }, roles) = (&mv.kind, mv.roles) else {
        return Err(super::unplanned(index, mv));
    };
    let goals = [right, left];
    let sc = p.sc;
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
        let oi = world.object(object, index)?;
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
    // Each arm's part without its own goal, which the arm's target rows measure.
    let mut parts = Vec::new();
    for (k, arm) in arms.into_iter().enumerate() {
        let (obj, grip) = (&objs[k], goals[k].grip);
        let hand = p.grasp_hand(obj, grip)?;
        let target = p.pose_target(obj, obj.shape.centre, grip, hand)?;
        parts.push(p.part(world, arm, &[ois[k]], roles, target));
    }
    let (thetaf, row_a) = p.joint_final(&format!("P{index}a"), &parts)?;
    let (ends, way) = p.ways(&parts, &thetaf);
    let n_t = settings.n_t;
    let targets = objs
        .clone()
        .map(|o| TargetClearance::grasp(o.shape.clone(), settings));
    let extra = |m: &mut Model, vars: &[(Vars, Arc<ArmKin>)], _relaxed: bool| {
        add_synchrony(m, vars, n_t, ends, way, roles.synchrony)
    };
    let (xb, row_b) = p.joint_bounce(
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
    let mut out = p.both_out(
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
