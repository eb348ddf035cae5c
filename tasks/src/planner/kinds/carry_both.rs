//! `transport` of both arms (issue 16): both hands carry the object they both hold so that its
//! centre ends at `to`; each hand keeps its grip, and the object's pose as each hand holds it
//! agrees at every sample (`held_together`, [`HeldTogetherRows`]).

use crate::motion::kin::ArmKin;
use crate::plan::MovementOut;
use crate::planner::both::{add_synchrony, HeldTogetherRows};
use crate::planner::{scene_of, slot, Planner, World};
use crate::scenario::semantics::{HELD_TOGETHER, HELD_TOGETHER_AXIS};
use crate::scenario::{MovementKind, MovementSpec};
use crate::PlanError;
use nlp_core::{IndexSet, Model, Vars};
use robot_model::Arm;
use std::sync::Arc;

both_arms_kind!("transport", MovementKind::Transport { .. }, plan);

fn plan(
    p: &mut Planner<'_>,
    index: usize,
    mv: &MovementSpec,
    world: &mut World,
) -> Result<MovementOut, PlanError> {
    let (MovementKind::Transport { object, to }, roles) = (&mv.kind, mv.roles) else {
        return Err(super::unplanned(index, mv));
    };
    let to = *to;
    let sc = p.sc;
    let oi = world.object(object, index)?;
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
        let target = p.pose_target(&obj, to, hold.grip, [q0[7], q0[8], q0[9], q0[10]])?;
        let mut part = p.part(world, arm, &[oi], roles, target);
        // The object in the collision rows once: with the right hand.
        if arm == Arm::Left {
            part.setting.carried = None;
        }
        parts.push(part);
        holds.push(hold);
    }
    let (thetaf, row_a) = p.joint_final(&format!("P{index}a"), &parts)?;
    let (ends, way) = p.ways(&parts, &thetaf);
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
    let (xb, row_b) = p.joint_bounce(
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
    Ok(p.both_out(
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
