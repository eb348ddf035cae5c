//! What every movement of one arm shares: the scene and holdings as they are during it, the
//! exemption of what the idle hand has just placed, and, once the kind has solved its
//! problems, the samples at the planning resolution and the movement's record.

use super::super::{carried_out, other, scene_of, slot, Planner, World};
use crate::motion::trajectory::sample_postures;
use crate::plan::{CarriedOut, MovementOut, ProblemOut, SegmentOut};
use crate::scenario::MovementSpec;
use crate::PlanError;
use robot_model::{Arm, N_JOINTS};

/// A movement of one arm while its kind plans it: what the kind reads (`index`, `mv`, `arm`,
/// `theta0`) and what it writes (the problems solved, the segments, the exemptions, the
/// object it is about, and what the hands hold during it where the kind changes that).
pub(in crate::planner) struct OneArm<'m> {
    /// The movement's index in the sequence (1-based).
    pub index: usize,
    /// The movement.
    pub mv: &'m MovementSpec,
    /// The moving arm.
    pub arm: Arm,
    /// Its posture at the start.
    pub theta0: [f64; N_JOINTS],
    /// The problems solved, in order.
    pub problems: Vec<ProblemOut>,
    /// The segments of the trajectory, in order.
    pub segments: Vec<SegmentOut>,
    /// Objects exempt from the collision checks, and why.
    pub exempt: Vec<(String, String)>,
    /// The object the movement is about.
    pub object: Option<String>,
    /// What the moving hand holds during the movement.
    pub carried: Option<CarriedOut>,
    /// What the idle hand holds during the movement.
    pub idle_carried: Option<CarriedOut>,
}

/// How a kind of one arm solves its problems.
pub(in crate::planner) type ProblemsFn =
    fn(&mut Planner<'_>, &mut OneArm<'_>, &mut World) -> Result<(), PlanError>;

/// Plans movement `index` of one arm with the kind `kind` whose problems `problems` solves.
pub(in crate::planner) fn movement(
    planner: &mut Planner<'_>,
    index: usize,
    mv: &MovementSpec,
    world: &mut World,
    kind: &str,
    problems: ProblemsFn,
) -> Result<MovementOut, PlanError> {
    let Some(arm) = mv.arm else {
        return Err(super::unplanned(index, mv));
    };
    let held_by = |world: &World, arm: Arm| {
        world.held_by(arm).into_iter().find_map(|i| {
            world
                .hold(i, arm)
                .map(|h| carried_out(&world.objects[i].object.name, h))
        })
    };
    // Scene and holdings as they are during the movement (for the plan file).
    let scene_now = scene_of(world);
    let mut m = OneArm {
        index,
        mv,
        arm,
        theta0: world.posture[slot(arm)],
        problems: Vec::new(),
        segments: Vec::new(),
        exempt: Vec::new(),
        object: None,
        carried: held_by(world, arm),
        idle_carried: held_by(world, other(arm)),
    };
    // An object the idle hand has just placed touches its fingers.
    for o in &world.objects {
        if o.placed_by == Some(other(arm)) {
            m.exempt.push((o.object.name.clone(), "placed".into()));
        }
    }
    for o in &mut world.objects {
        if o.placed_by == Some(arm) {
            o.placed_by = None;
        }
    }
    problems(planner, &mut m, world)?;
    let settings = &planner.sc.settings;
    // Samples at the planning resolution.
    let idle_posture = world.posture[slot(other(arm))];
    let (mut times, mut moving) = (Vec::new(), Vec::new());
    for (si, seg) in m.segments.iter().enumerate() {
        let taus: Vec<f64> = (0..=settings.n_t)
            .skip(if si == 0 { 0 } else { 1 })
            .map(|i| i as f64 / settings.n_t as f64)
            .collect();
        let q0: [f64; N_JOINTS] = std::array::from_fn(|j| seg.theta0[j]);
        let qf: [f64; N_JOINTS] = std::array::from_fn(|j| seg.thetaf[j]);
        let qb: [f64; N_JOINTS] = seg
            .thetab
            .as_ref()
            .map_or(q0, |b| std::array::from_fn(|j| b[j]));
        times.extend(taus.iter().map(|t| seg.t_start + t * seg.td));
        moving.extend(sample_postures(&q0, &qf, &qb, seg.tb, &taus));
    }
    let model = planner.sc.robot.arm(arm);
    let hand_path = moving
        .iter()
        .map(|q| model.forward(q).frames[7].p)
        .collect();
    let idle: Vec<Vec<f64>> = vec![idle_posture.to_vec(); times.len()];
    let moving: Vec<Vec<f64>> = moving.iter().map(|q| q.to_vec()).collect();
    let (right, left) = match arm {
        Arm::Right => (moving, idle),
        Arm::Left => (idle, moving),
    };
    Ok(MovementOut {
        index,
        name: mv.name.clone(),
        kind: kind.to_string(),
        arm: arm.key().to_string(),
        object: m.object,
        exempt: m.exempt,
        scene: scene_now,
        carried: m.carried,
        idle_carried: m.idle_carried,
        idle_posture: idle_posture.to_vec(),
        segments: m.segments,
        problems: m.problems,
        times,
        right,
        left,
        hand_path,
        second: None,
    })
}
