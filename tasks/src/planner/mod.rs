//! The sequence planner: movements one after another, each arm starting where its previous
//! movement ended, the idle arm at rest in the other-arm rows, and held objects moving with
//! their hands, so that the scene changes along the sequence.

use crate::plan::{
    CarriedOut, HeldBoxOut, HeldCylinderOut, IncompleteOut, MovementOut, ObjectOut, Plan,
    ProblemOut, SegmentOut, SettingsOut, TargetOut, UnsolvedOut, SCHEMA,
};
use crate::planner::problems::PoseTarget;
use crate::scenario::semantics::{rests_on, BOX_SPHERES};
use crate::scenario::{Grip, MovementSpec, Scenario, SceneObject};
use crate::terms::setting::{ArmSetting, Obstacle, OtherArm};
use crate::PlanError;
use backends::Solver;
use nlp_core::Problem;
use robot_model::{Arm, CarriedObject, Frame, HeldShape, N_JOINTS};

mod both;
pub use pipeline::solve_through_relaxation;
use pipeline::{another_round, StageEffort};
pub mod families;
mod kinds;
pub mod margins;
mod pipeline;
pub mod problems;
pub mod toy_vehicle;

/// The most spheres a carried cylinder is covered with (issue 11: the count in 1..=this with the
/// smallest largest excess, [`CarriedObject::covering`]; the cap is the expression
/// vocabulary's `object1..object5`). aros-facts.md's model, "the carried column as 5 spheres
/// of radius 45 on its axis", lies inside the column (12.6 mm short of its surface between two
/// spheres); the covering contains it.
const CARRIED_SPHERES: usize = crate::terms::expr::MAX_OBJECT_SPHERES;

/// A screened solution is accepted when no row of the full problem is violated by more than
/// this (the backends' default feasibility tolerance of their recheck).
const SCREEN_FEASIBILITY: f64 = 1e-6;

/// Who holds an object.
#[derive(Clone, Debug)]
struct Hold {
    arm: Arm,
    grip: Grip,
    spheres: CarriedObject,
}

#[derive(Clone, Debug)]
struct ObjectState {
    object: SceneObject,
    holds: Vec<Hold>,
    /// The arm that placed it, while that arm has not moved since (its fingers touch it).
    placed_by: Option<Arm>,
}

/// The state of the world between movements.
#[derive(Clone, Debug)]
struct World {
    posture: [[f64; N_JOINTS]; 2],
    objects: Vec<ObjectState>,
}

fn slot(arm: Arm) -> usize {
    match arm {
        Arm::Right => 0,
        Arm::Left => 1,
    }
}

fn other(arm: Arm) -> Arm {
    match arm {
        Arm::Right => Arm::Left,
        Arm::Left => Arm::Right,
    }
}

/// Receives progress while a plan is made.
pub trait Progress {
    /// A problem is about to be solved.
    fn start(&mut self, _problem: &str, _n: usize, _m: usize) {}
    /// The problem itself, before the planner's solver solves it (for running other solvers on
    /// the same problem), with the relaxation the planner solves it through
    /// ([`solve_through_relaxation`]).
    fn problem(&mut self, _kind: &str, _p: &Problem, _relaxed: Option<&Problem>) {}
    /// A problem was not solved (called just before [`Progress::done`]): how, and its worst
    /// row at the best point found.
    fn unsolved(&mut self, _u: &UnsolvedOut) {}
    /// A problem was solved (or not: its row's status says).
    fn done(&mut self, _row: &ProblemOut) {}
    /// An observer of the planner's solve of `problem` by `solver` about to start (progress
    /// inside a long solve, issue 14), if any; not asked for multistart solves.
    fn observer(&mut self, _problem: &str, _solver: &str) -> Option<Box<dyn backends::Observer>> {
        None
    }
}

/// Progress that says nothing.
pub struct Quiet;
impl Progress for Quiet {}

fn object_out(o: &SceneObject) -> ObjectOut {
    ObjectOut {
        name: o.name.clone(),
        shape: o.shape.kind.name().to_string(),
        centre: o.shape.centre,
        half_extents: o.shape.kind.half_extents(),
        euler: o.shape.euler,
    }
}

fn carried_out(name: &str, h: &Hold) -> CarriedOut {
    CarriedOut {
        object: name.to_string(),
        arm: h.arm.key().to_string(),
        local_centres: h.spheres.local_centres(),
        radius: h.spheres.radius,
        cylinder: match h.spheres.shape {
            HeldShape::Cylinder {
                radius,
                half_height,
                ..
            } => Some(HeldCylinderOut {
                centre: h.spheres.centre,
                axis: h.spheres.axis,
                radius,
                half_height,
            }),
            HeldShape::Box { .. } => None,
        },
        held_box: match h.spheres.shape {
            HeldShape::Box { half, .. } => Some(HeldBoxOut {
                centre: h.spheres.centre,
                axes: h.spheres.local_axes(),
                half,
            }),
            HeldShape::Cylinder { .. } => None,
        },
    }
}

struct Planner<'a> {
    sc: &'a Scenario,
    solver: &'a dyn Solver,
    progress: &'a mut dyn Progress,
    /// Go on from the best point found of a problem not solved (issue 14).
    keep_going: bool,
    /// Every problem not solved so far, and the first one's message.
    unsolved: Vec<UnsolvedOut>,
    first_unsolved: Option<String>,
    /// The rows of the movement being planned, for the record of a run that stops in it.
    current: Vec<ProblemOut>,
    /// Inside a screened bounce problem or the between-samples rounds of one: the solves of
    /// its parts are not reported as done (the whole problem's row is).
    screened: bool,
}

impl World {
    fn find(&self, name: &str) -> Option<usize> {
        self.objects.iter().position(|o| o.object.name == name)
    }
    /// The object named `name`, or the error of movement `movement` naming one the scene lacks.
    fn object(&self, name: &str, movement: usize) -> Result<usize, PlanError> {
        self.find(name).ok_or_else(|| PlanError::UnknownObject {
            movement,
            object: name.to_string(),
        })
    }
    fn held_by(&self, arm: Arm) -> Vec<usize> {
        (0..self.objects.len())
            .filter(|&i| self.objects[i].holds.iter().any(|h| h.arm == arm))
            .collect()
    }
    fn hold(&self, i: usize, arm: Arm) -> Option<&Hold> {
        self.objects[i].holds.iter().find(|h| h.arm == arm)
    }
    /// How `arm` holds object `i`, or the error of movement `movement` carrying what it does
    /// not hold.
    fn held(&self, i: usize, arm: Arm, movement: usize) -> Result<Hold, PlanError> {
        self.hold(i, arm)
            .cloned()
            .ok_or_else(|| PlanError::NotHeld {
                movement,
                object: self.objects[i].object.name.clone(),
                arm: arm.key(),
            })
    }
}

impl Planner<'_> {
    /// The setting of the moving arm in `world`: obstacles (objects nobody holds, minus
    /// `skip`), the idle arm with what it holds (minus `skip`), what the moving arm holds.
    fn setting(
        &self,
        world: &World,
        arm: Arm,
        skip: &[usize],
        costs: &[crate::terms::costs::CostUse],
    ) -> ArmSetting {
        let robot = &self.sc.robot;
        // What the moving arm holds, where it is now: an object it rests on is its support.
        let held_now = world.held_by(arm).into_iter().find_map(|i| {
            world.hold(i, arm).map(|h| {
                let f7 = robot.arm(arm).forward(&world.posture[slot(arm)]).frames[7];
                h.spheres.solid(&f7)
            })
        });
        let obstacles = world
            .objects
            .iter()
            .enumerate()
            .filter(|(i, o)| o.holds.is_empty() && !skip.contains(i))
            .map(|(_, o)| Obstacle {
                name: o.object.name.clone(),
                shape: o.object.shape.clone(),
                exempt_carried: false,
                carried_rests: held_now
                    .as_ref()
                    .is_some_and(|h| rests_on(h, &o.object.shape)),
            })
            .collect();
        let idle = other(arm);
        let idle_model = robot.arm(idle);
        let q = world.posture[slot(idle)];
        let mut spheres: Vec<[f64; 3]> = idle_model.sphere_centres(&q).to_vec();
        let mut radii = idle_model.sphere_radii().to_vec();
        let frame7 = idle_model.forward(&q).frames[7];
        for i in world.held_by(idle) {
            if skip.contains(&i) {
                continue;
            }
            if let Some(h) = world.hold(i, idle) {
                spheres.extend(h.spheres.sphere_centres(&frame7));
                radii.extend(std::iter::repeat_n(h.spheres.radius, h.spheres.count));
            }
        }
        let carried = world
            .held_by(arm)
            .into_iter()
            .find_map(|i| world.hold(i, arm).map(|h| h.spheres.clone()));
        ArmSetting {
            arm: robot.arm(arm).clone(),
            theta0: world.posture[slot(arm)],
            carried,
            obstacles,
            other: OtherArm { spheres, radii },
            costs: costs.to_vec(),
            relaxed: false,
        }
    }

    /// The pose the hand must reach to hold `obj` with `grip` when the object's centre is at
    /// `centre` (its orientation as declared).
    fn pose_target(
        &self,
        obj: &SceneObject,
        centre: [f64; 3],
        grip: Grip,
        hand: [f64; 4],
    ) -> Result<PoseTarget, PlanError> {
        let not_graspable = || PlanError::NotGraspable {
            object: obj.name.clone(),
        };
        let aperture = grip.aperture(obj).ok_or_else(not_graspable)?;
        let at = grip.target(obj, centre).ok_or_else(not_graspable)?;
        let theta9 = self.sc.robot.hand.grip_theta_from_diameter(aperture)?;
        Ok(PoseTarget {
            x_tar: at.x_tar,
            z_tar: at.z_tar,
            d_ho: self.sc.robot.hand.d_ho(theta9),
            hand,
            approach: at.approach,
        })
    }
}

/// The first segment of a movement: from `theta0` to `thetaf` through the bounce posture of the
/// solution `xb` of its Pb.
fn bounce_segment(
    theta0: &[f64; N_JOINTS],
    thetaf: &[f64; N_JOINTS],
    xb: &[f64],
    td: f64,
    tb: f64,
    target: Option<&PoseTarget>,
) -> SegmentOut {
    SegmentOut {
        t_start: 0.0,
        td,
        tb,
        theta0: theta0.to_vec(),
        thetaf: thetaf.to_vec(),
        thetab: Some(bounce_full(xb, theta0).to_vec()),
        target: target.map(target_out),
    }
}

fn target_out(t: &PoseTarget) -> TargetOut {
    TargetOut {
        x_tar: t.x_tar,
        z_tar: t.z_tar,
        d_ho: t.d_ho,
        approach: t.approach,
    }
}

/// The object's covering spheres in the hand frame 7 of posture `frame7`, for an object whose
/// centre in W is given (its orientation as declared).
fn carried_spheres(
    obj: &SceneObject,
    centre: [f64; 3],
    frame7: &Frame<f64>,
) -> Result<CarriedObject, PlanError> {
    let to_local = |v: [f64; 3]| -> [f64; 3] {
        let dot = |a: &[f64; 3], b: &[f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        [dot(&frame7.x, &v), dot(&frame7.y, &v), dot(&frame7.z, &v)]
    };
    let local = to_local(std::array::from_fn(|k| centre[k] - frame7.p[k]));
    let r = obj.shape.rotation();
    let column = |j: usize| -> [f64; 3] { [r[0][j], r[1][j], r[2][j]] };
    if let Some((d, h)) = obj.cylinder() {
        let axis = obj.axis();
        return Ok(CarriedObject::covering(
            d,
            h,
            CARRIED_SPHERES,
            local,
            to_local(axis),
        )?);
    }
    let half = obj.box_half().ok_or_else(|| PlanError::NotGraspable {
        object: obj.name.clone(),
    })?;
    Ok(CarriedObject::box_covering(
        half,
        BOX_SPHERES,
        local,
        to_local(column(2)),
        to_local(column(0)),
    )?)
}

fn with_arm(q7: &[f64], hand_from: &[f64; N_JOINTS]) -> [f64; N_JOINTS] {
    let mut q = *hand_from;
    q[..7].copy_from_slice(&q7[..7]);
    q
}

/// The full bounce posture from the variables of a bounce problem.
fn bounce_full(x: &[f64], theta0: &[f64; N_JOINTS]) -> [f64; N_JOINTS] {
    let mut q = *theta0;
    q[..7].copy_from_slice(&x[..7]);
    if x.len() == 9 {
        q[7] = x[7];
        q[8] = x[8];
        q[9] = x[8];
        q[10] = x[8];
    }
    q
}

/// Plans the scenario's sequence with `solver`.
pub fn plan(
    sc: &Scenario,
    solver: &dyn Solver,
    progress: &mut dyn Progress,
) -> Result<Plan, PlanError> {
    let run = plan_with(sc, solver, progress, &PlanOptions::default());
    match run.error {
        Some(e) => Err(e),
        None => Ok(run.plan),
    }
}

/// How [`plan_with`] goes on after a problem that is not solved.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PlanOptions {
    /// Plan the rest of the sequence from the best point found of each problem not solved
    /// (`plan --keep-going`, `regress`, `compare`); the result is then not a plan
    /// ([`Plan::incomplete`] says so). Otherwise the run stops at the first one.
    pub keep_going: bool,
}

/// What [`plan_with`] made.
#[derive(Debug)]
pub struct PlanRun {
    /// The plan, or with [`Plan::incomplete`] set what is known: the movements finished (all
    /// of them when kept going), the problems not solved, the unfinished movement's problems.
    pub plan: Plan,
    /// The error that stopped the run, if one did (with `keep_going`, only an error other than
    /// a problem not solved stops it).
    pub error: Option<PlanError>,
}

impl PlanRun {
    /// Every problem attempted, in solve order: those of the movements, then those of the
    /// unfinished movement.
    pub fn problems(&self) -> impl Iterator<Item = &ProblemOut> {
        self.plan
            .movements
            .iter()
            .flat_map(|m| &m.problems)
            .chain(self.plan.incomplete.iter().flat_map(|i| &i.unfinished))
    }
}

/// Plans the sequence like [`plan`], and keeps what is known when a problem is not solved
/// (issue 14): the run stops there, or with [`PlanOptions::keep_going`] goes on from the
/// problem's best point found; either way the plan returned records it in
/// [`Plan::incomplete`].
pub fn plan_with(
    sc: &Scenario,
    solver: &dyn Solver,
    progress: &mut dyn Progress,
    opts: &PlanOptions,
) -> PlanRun {
    let robot = &sc.robot;
    let mut world = World {
        posture: sc.start,
        objects: sc
            .objects
            .iter()
            .map(|o| ObjectState {
                object: o.clone(),
                holds: Vec::new(),
                placed_by: None,
            })
            .collect(),
    };
    let scene0 = sc.objects.iter().map(object_out).collect();
    let mut planner = Planner {
        sc,
        solver,
        progress,
        keep_going: opts.keep_going,
        unsolved: Vec::new(),
        first_unsolved: None,
        current: Vec::new(),
        screened: false,
    };
    let mut movements = Vec::new();
    let mut error = None;
    for (mi, mv) in sc.movements.iter().enumerate() {
        planner.current.clear();
        let out = planner
            .check_rest(&world, mi + 1, mv)
            .and_then(|()| planner.movement(mi + 1, mv, &mut world));
        match out {
            Ok(out) => movements.push(out),
            Err(e) => {
                error = Some(e);
                break;
            }
        }
    }
    let incomplete = if let Some(e) = &error {
        Some(IncompleteOut {
            mode: "stopped".into(),
            reason: e.to_string(),
            unsolved: std::mem::take(&mut planner.unsolved),
            unfinished: std::mem::take(&mut planner.current),
        })
    } else if !planner.unsolved.is_empty() {
        Some(IncompleteOut {
            mode: "kept_going".into(),
            reason: planner.first_unsolved.take().unwrap_or_default(),
            unsolved: std::mem::take(&mut planner.unsolved),
            unfinished: Vec::new(),
        })
    } else {
        None
    };
    let s = &sc.settings;
    let plan = Plan {
        schema: SCHEMA.to_string(),
        scenario: sc.name.clone(),
        robot: sc.robot_source.clone(),
        robot_sha256: sc.robot_sha256.clone(),
        table_height: robot.table_height,
        solver: solver.name().to_string(),
        settings: SettingsOut {
            td: s.timing.td,
            tb: s.timing.tb,
            n_t: s.n_t,
            pose_mode: match s.pose_mode {
                crate::scenario::settings::PoseMode::Equality => "equality".into(),
                crate::scenario::settings::PoseMode::Squared => "squared".into(),
            },
            obstacle_clearance: s.obstacle_clearance,
            target_clearance: s.target_clearance.clone(),
            limit_margin: s.limit_margin,
            sample_margin: s.sample_margin,
        },
        scene: scene0,
        movements,
        incomplete,
    };
    PlanRun { plan, error }
}

impl Planner<'_> {
    /// Refuses a world in which an arm at rest collides before movement `index` is solved
    /// (issue 12, item 1): each arm at its posture, with what it holds, against the torso, the
    /// table and every object nobody holds (but one the arm has just placed), and against the
    /// other arm (objects both hands hold left out).
    fn check_rest(&self, world: &World, index: usize, mv: &MovementSpec) -> Result<(), PlanError> {
        let robot = &self.sc.robot;
        let spheres = |arm: Arm, shared: bool| {
            let held: Vec<(String, Vec<[f64; 3]>, f64)> = world
                .held_by(arm)
                .into_iter()
                .filter(|&i| shared || world.objects[i].holds.len() < 2)
                .filter_map(|i| {
                    world.hold(i, arm).map(|h| {
                        (
                            world.objects[i].object.name.clone(),
                            h.spheres.local_centres(),
                            h.spheres.radius,
                        )
                    })
                })
                .collect();
            robot_model::rest::rest_spheres(robot.arm(arm), &world.posture[slot(arm)], &held)
        };
        let first = mv.arm.unwrap_or(Arm::Right);
        for arm in [first, other(first)] {
            let f7 = robot.arm(arm).forward(&world.posture[slot(arm)]).frames[7];
            let held: Vec<_> = world
                .held_by(arm)
                .into_iter()
                .filter_map(|i| world.hold(i, arm).map(|h| h.spheres.solid(&f7)))
                .collect();
            // What the arm holds may rest on a support (the base on its stand): its spheres
            // are not measured against it, the arm's own are.
            let (supports, obstacles): (Vec<_>, Vec<_>) = world
                .objects
                .iter()
                .filter(|o| o.holds.is_empty() && o.placed_by != Some(arm))
                .map(|o| (o.object.name.clone(), o.object.shape.clone()))
                .partition(|(_, shape)| held.iter().any(|h| rests_on(h, shape)));
            let (torso, table) = (&robot.torso, robot.table_height);
            // What the arm holds against the table: its lowest point (exact).
            for i in world.held_by(arm) {
                if let Some(h) = world.hold(i, arm) {
                    let c = robot_model::rest::held_above_plane(&h.spheres.solid(&f7), table);
                    if c < -robot_model::rest::PENETRATION_TOLERANCE {
                        return Err(PlanError::RestCollision {
                            movement: index,
                            name: mv.name.clone(),
                            arm: arm.key(),
                            sphere: world.objects[i].object.name.clone(),
                            obstacle: "the table top".into(),
                            depth: -c,
                        });
                    }
                }
            }
            let found = robot_model::rest::deepest_penetration(
                torso,
                table,
                &robot_model::rest::rest_spheres(robot.arm(arm), &world.posture[slot(arm)], &[]),
                &supports,
                &[],
            )
            .or_else(|| {
                robot_model::rest::deepest_penetration(
                    torso,
                    table,
                    &spheres(arm, true),
                    &obstacles,
                    &[],
                )
            })
            .or_else(|| {
                robot_model::rest::deepest_penetration(
                    torso,
                    table,
                    &spheres(arm, false),
                    &[],
                    &spheres(other(arm), false),
                )
            });
            if let Some(p) = found {
                return Err(PlanError::RestCollision {
                    movement: index,
                    name: mv.name.clone(),
                    arm: arm.key(),
                    sphere: p.sphere,
                    obstacle: p.obstacle,
                    depth: p.depth,
                });
            }
        }
        Ok(())
    }

    /// Plans movement `index` with the registered kind that plans it ([`kinds`]).
    fn movement(
        &mut self,
        index: usize,
        mv: &MovementSpec,
        world: &mut World,
    ) -> Result<MovementOut, PlanError> {
        match kinds::kind_of(mv) {
            Some(kind) => (kind.plan)(self, index, mv, world),
            None => Err(kinds::unplanned(index, mv)),
        }
    }

    /// The hand joints closed on `obj` with `grip`: no spread, each flexion at the grip's
    /// aperture ([`robot_model::Hand::grip_theta_from_diameter`]).
    fn grasp_hand(&self, obj: &SceneObject, grip: Grip) -> Result<[f64; 4], PlanError> {
        let aperture = grip.aperture(obj).ok_or_else(|| PlanError::NotGraspable {
            object: obj.name.clone(),
        })?;
        let theta9 = self.sc.robot.hand.grip_theta_from_diameter(aperture)?;
        Ok([0.0, theta9, theta9, theta9])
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
