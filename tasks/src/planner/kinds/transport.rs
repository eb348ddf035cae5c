//! `transport` of one arm: the held object carried so that its centre ends at `to` (Pa at the
//! new place, Pb with the hand's joints fixed, n_j = 7).

use super::one_arm::OneArm;
use crate::planner::{bounce_segment, slot, with_arm, Planner, World};
use crate::scenario::MovementKind;
use crate::terms::setting::ArmSetting;
use crate::PlanError;

one_arm_kind!("transport", MovementKind::Transport { .. }, problems);

fn problems(p: &mut Planner<'_>, m: &mut OneArm<'_>, world: &mut World) -> Result<(), PlanError> {
    let MovementKind::Transport { object, to } = &m.mv.kind else {
        return Err(super::unplanned(m.index, m.mv));
    };
    let sc = p.sc;
    let settings = &sc.settings;
    let (td, tb) = (settings.timing.td, settings.timing.tb);
    let (index, arm, theta0) = (m.index, m.arm, m.theta0);
    m.object = Some(object.clone());
    let oi = world.object(object, index)?;
    let hold = world.held(oi, arm, index)?;
    let obj = world.objects[oi].object.clone();
    let hand = [theta0[7], theta0[8], theta0[9], theta0[10]];
    let target = p.pose_target(&obj, *to, hold.grip, hand)?;
    let setting = p.setting(world, arm, &[oi], &sc.costs_final);
    let (xa, row) = p.solve_final(&format!("P{index}a"), &setting, &target)?;
    m.problems.push(row);
    let thetaf = with_arm(&xa, &theta0);
    let setting_b = ArmSetting {
        costs: sc.costs_bounce.clone(),
        ..setting
    };
    let (xb, row) = p.solve_bounce(&format!("P{index}b"), &setting_b, &thetaf, false, None)?;
    m.problems.push(row);
    m.segments
        .push(bounce_segment(&theta0, &thetaf, &xb, td, tb, Some(&target)));
    m.exempt.push((obj.name.clone(), "carried".into()));
    world.objects[oi].object.shape.centre = *to;
    world.posture[slot(arm)] = thetaf;
    Ok(())
}
