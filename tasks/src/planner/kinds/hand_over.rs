//! `hand_over` (issue 16): both arms at once, the hand that holds the object carries it to the
//! meeting point while the other reaches for it there and grasps it; one joint final posture
//! problem and one joint bounce problem of both arms, with the receiver's contact schedule
//! against the object in the giver's hand (`target_clearance`) and the hands' synchrony.
//! Afterwards both hands hold it.

use crate::motion::kin::ArmKin;
use crate::plan::MovementOut;
use crate::planner::both::{add_synchrony, HeldTargetRows};
use crate::planner::{carried_out, carried_spheres, other, scene_of, slot, Hold, Planner, World};
use crate::scenario::semantics::TargetClearance;
use crate::scenario::{MovementKind, MovementSpec};
use crate::PlanError;
use nlp_core::{IndexSet, Model, Vars};
use robot_model::{Arm, N_SPHERES};
use std::sync::Arc;

both_arms_kind!("hand_over", MovementKind::HandOver { .. }, plan);

fn plan(
    p: &mut Planner<'_>,
    index: usize,
    mv: &MovementSpec,
    world: &mut World,
) -> Result<MovementOut, PlanError> {
    let (MovementKind::HandOver { object, to, grip }, roles) = (&mv.kind, mv.roles) else {
        return Err(super::unplanned(index, mv));
    };
    let (to, grip) = (*to, *grip);
    let sc = p.sc;
    let (settings, robot) = (&sc.settings, &sc.robot);
    let oi = world.object(object, index)?;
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
    let receiving = p.grasp_hand(&obj, grip)?;
    let hand_g = [theta_g0[7], theta_g0[8], theta_g0[9], theta_g0[10]];
    let factor = move |arm: Arm| roles.factor(arm);
    let scene_now = scene_of(world);
    let mut parts = Vec::new();
    for arm in [Arm::Right, Arm::Left] {
        let target = if arm == giver {
            p.pose_target(&obj, to, hold.grip, hand_g)?
        } else {
            p.pose_target(&obj, to, grip, receiving)?
        };
        parts.push(p.part(world, arm, &[oi], roles, target));
    }
    let (thetaf, row_a) = p.joint_final(&format!("P{index}a"), &parts)?;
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
    let (ends, way) = p.ways(&parts, &thetaf);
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
    let (xb, row_b) = p.joint_bounce(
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
    let mut out = p.both_out(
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
