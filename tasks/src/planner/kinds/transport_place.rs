//! `transport_place`: the held object carried to `approach` mm behind its place along its axis
//! (Pa_1, Pb), then straight to the place (Pa_2, a direct segment) and released there,
//! standing on `support`, whose spheres the carried object is exempt against in Pa_2.

use super::one_arm::OneArm;
use crate::plan::SegmentOut;
use crate::planner::{bounce_segment, slot, target_out, with_arm, Planner, World};
use crate::scenario::MovementKind;
use crate::terms::setting::ArmSetting;
use crate::PlanError;

one_arm_kind!(
    "transport_place",
    MovementKind::TransportPlace { .. },
    problems
);

fn problems(p: &mut Planner<'_>, m: &mut OneArm<'_>, world: &mut World) -> Result<(), PlanError> {
    let MovementKind::TransportPlace {
        object,
        to,
        approach,
        support,
    } = &m.mv.kind
    else {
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
    let axis = obj.axis();
    let behind: [f64; 3] = std::array::from_fn(|k| to[k] + approach * axis[k]);
    let target1 = p.pose_target(&obj, behind, hold.grip, hand)?;
    let target2 = p.pose_target(&obj, *to, hold.grip, hand)?;
    let setting = p.setting(world, arm, &[oi], &sc.costs_final);
    // Pa_1: behind the insertion point.
    let (x1, row) = p.solve_final(&format!("P{index}a_1"), &setting, &target1)?;
    m.problems.push(row);
    let theta1 = with_arm(&x1, &theta0);
    // Pa_2: at the insertion point, from Pa_1; the carried spheres exempt against the support.
    let mut setting2 = ArmSetting {
        theta0: theta1,
        ..setting.clone()
    };
    if let Some(s) = support {
        for o in setting2.obstacles.iter_mut().filter(|o| &o.name == s) {
            o.exempt_carried = true;
        }
        m.exempt.push((s.clone(), "support".into()));
    }
    let (x2, row) = p.solve_final(&format!("P{index}a_2"), &setting2, &target2)?;
    m.problems.push(row);
    let theta2 = with_arm(&x2, &theta0);
    // Pb of the first sub-movement.
    let setting_b = ArmSetting {
        costs: sc.costs_bounce.clone(),
        ..setting
    };
    let (xb, row) = p.solve_bounce(&format!("P{index}b"), &setting_b, &theta1, false, None)?;
    m.problems.push(row);
    m.segments.push(bounce_segment(
        &theta0,
        &theta1,
        &xb,
        td,
        tb,
        Some(&target1),
    ));
    m.segments.push(SegmentOut {
        t_start: td,
        td,
        tb,
        theta0: theta1.to_vec(),
        thetaf: theta2.to_vec(),
        thetab: None,
        target: Some(target_out(&target2)),
    });
    m.exempt.push((obj.name.clone(), "carried".into()));
    let placed = &mut world.objects[oi];
    placed.object.shape.centre = *to;
    placed.holds.clear();
    placed.placed_by = Some(arm);
    world.posture[slot(arm)] = theta2;
    Ok(())
}
