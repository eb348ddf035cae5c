//! `return_home`: the hand lets go of what it holds together with the other hand (which keeps
//! it) and goes back to the home posture (Pb with home as the final posture, the contact
//! schedule mirrored: the hand opens, then leaves).

use super::one_arm::OneArm;
use crate::planner::{bounce_segment, carried_out, other, slot, Planner, World};
use crate::scenario::semantics::TargetClearance;
use crate::scenario::MovementKind;
use crate::PlanError;

one_arm_kind!("return_home", MovementKind::ReturnHome, problems);

fn problems(p: &mut Planner<'_>, m: &mut OneArm<'_>, world: &mut World) -> Result<(), PlanError> {
    let sc = p.sc;
    let (robot, settings) = (&sc.robot, &sc.settings);
    let (td, tb) = (settings.timing.td, settings.timing.tb);
    let (index, arm, theta0) = (m.index, m.arm, m.theta0);
    // Release what this hand holds together with the other hand.
    let mut released = Vec::new();
    for i in world.held_by(arm) {
        if world.objects[i].holds.len() < 2 {
            return Err(PlanError::WouldDrop {
                movement: index,
                object: world.objects[i].object.name.clone(),
                arm: arm.key(),
            });
        }
        world.objects[i].holds.retain(|h| h.arm != arm);
        released.push(i);
    }
    m.object = released
        .first()
        .map(|&i| world.objects[i].object.name.clone());
    let setting = p.setting(world, arm, &released, &sc.costs_bounce);
    let thetaf = robot.arm(arm).home();
    // The released object, where it is now (in the other hand).
    let tc = released.first().map(|&i| {
        let o = &world.objects[i];
        TargetClearance::release(o.object.shape.clone(), settings)
    });
    for &i in &released {
        m.exempt
            .push((world.objects[i].object.name.clone(), "released".into()));
    }
    // During the movement the hand holds nothing; the other hand holds what it let go.
    m.carried = None;
    // (Nothing released: the other hand keeps what it holds, as in any movement.)
    if let Some(&i) = released.first() {
        m.idle_carried = world
            .hold(i, other(arm))
            .map(|h| carried_out(&world.objects[i].object.name, h));
    }
    let (xb, row) = p.solve_bounce(&format!("P{index}b"), &setting, &thetaf, true, tc.as_ref())?;
    m.problems.push(row);
    m.segments
        .push(bounce_segment(&theta0, &thetaf, &xb, td, tb, None));
    world.posture[slot(arm)] = thetaf;
    Ok(())
}
