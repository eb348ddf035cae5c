//! `reach_to_grasp` of one arm: the final posture at the grasp (Pa), then the bounce posture
//! with the hand free (n_j = 9) and the contact schedule closing onto the object (Pb);
//! afterwards the hand holds the object.

use super::one_arm::OneArm;
use crate::planner::{bounce_segment, carried_spheres, slot, with_arm, Hold, Planner, World};
use crate::scenario::semantics::TargetClearance;
use crate::scenario::MovementKind;
use crate::terms::setting::ArmSetting;
use crate::PlanError;

one_arm_kind!(
    "reach_to_grasp",
    MovementKind::ReachToGrasp { .. },
    problems
);

fn problems(p: &mut Planner<'_>, m: &mut OneArm<'_>, world: &mut World) -> Result<(), PlanError> {
    let MovementKind::ReachToGrasp { object, grip } = &m.mv.kind else {
        return Err(super::unplanned(m.index, m.mv));
    };
    let sc = p.sc;
    let (robot, settings) = (&sc.robot, &sc.settings);
    let (td, tb) = (settings.timing.td, settings.timing.tb);
    let (index, arm, theta0) = (m.index, m.arm, m.theta0);
    m.object = Some(object.clone());
    let oi = world.object(object, index)?;
    let obj = world.objects[oi].object.clone();
    let hand = p.grasp_hand(&obj, *grip)?;
    let target = p.pose_target(&obj, obj.shape.centre, *grip, hand)?;
    let setting = p.setting(world, arm, &[oi], &sc.costs_final);
    let (xa, row) = p.solve_final(&format!("P{index}a"), &setting, &target)?;
    m.problems.push(row);
    let mut thetaf = with_arm(&xa, &theta0);
    thetaf[7..].copy_from_slice(&target.hand);
    let setting_b = ArmSetting {
        costs: sc.costs_bounce.clone(),
        ..setting
    };
    let tc = TargetClearance::grasp(obj.shape.clone(), settings);
    let (xb, row) = p.solve_bounce(&format!("P{index}b"), &setting_b, &thetaf, true, Some(&tc))?;
    m.problems.push(row);
    m.segments
        .push(bounce_segment(&theta0, &thetaf, &xb, td, tb, Some(&target)));
    m.exempt.push((obj.name.clone(), "grasped".into()));
    let frame7 = robot.arm(arm).forward(&thetaf).frames[7];
    let spheres = carried_spheres(&obj, obj.shape.centre, &frame7)?;
    world.objects[oi].holds.push(Hold {
        arm,
        grip: *grip,
        spheres,
    });
    world.posture[slot(arm)] = thetaf;
    Ok(())
}
