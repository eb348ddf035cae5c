//! The task as the scenario defines it (issue 25): `check` re-derives from the scenario and the
//! robot everything that defines the task, and judges the plan by that; what the plan records
//! of the task is a claim compared with it, never the rule.
//!
//! Walking the scenario's movements beside the plan's, [`derive`] keeps the task's own state:
//! where each object is (its declared shape, at its declared centre or at the `to` of the last
//! movement that carried it; where the hand left it once placed) and which hand holds it, with
//! the object's pose in that hand's frame 7 fixed at the grasp (from the declared shape and the
//! hand's frame at the end of the grasp, as the plan's trajectory puts it). From that state and
//! the movement's kind it derives, and writes into the movement that `check` judges:
//!
//! * the scene during the movement (what no hand holds) and every exemption: the object the
//!   hand grasps (`grasped`), the support it places on (`support`), what the idle hand has just
//!   placed (`placed`), what the hand releases (`released`);
//! * what each hand holds, as the scenario declares it (its shape and size; the planner's
//!   covering spheres of the plan are kept only for the report's model clearance);
//! * every segment's target: the grasp pose of the object's grip
//!   ([`crate::scenario::semantics::grasp_pose`]) at the object's place or at the movement's
//!   `to`, and the closed hand at a grasp, the home posture at the end of a `return_home`.
//!
//! The table is the robot's (`check` ignores `table_height`), the settings (resolution,
//! timing, the contact schedule's `target_clearance`) are the scenario's, validated with their
//! bounds when it was read. Every difference between the plan's claims and these is a
//! [`ViolationKind::Task`] violation.

#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::validate::{Carried, Mov, Seg, Target};
use super::{Violation, ViolationKind, POSITION_TOLERANCE};
use crate::plan::{MovementOut, Plan};
use crate::scenario::semantics::grasp_pose;
use crate::scenario::{Grip, MovementKind, Scenario, SceneObject};
use robot_model::{Arm, Frame, PreparedSolid, N_JOINTS};

/// How closely a recorded number of the task (a target, a held object's pose in the hand, an
/// object's place, a setting) must equal the one derived from the scenario: rounding only.
pub const CLAIM_TOLERANCE: f64 = 1e-6;

/// How far (rad) a posture the task fixes (the closed hand of a grasp, the home posture) may be
/// from the plan's.
pub const POSTURE_TOLERANCE: f64 = 1e-9;

fn other(a: Arm) -> Arm {
    match a {
        Arm::Left => Arm::Right,
        Arm::Right => Arm::Left,
    }
}

/// How a hand holds an object: the grip and the object's pose in the hand's frame 7.
#[derive(Clone, Debug)]
struct Held {
    arm: Arm,
    grip: Grip,
    local: PreparedSolid,
}

/// An object as the task has it.
#[derive(Clone, Debug)]
struct Obj {
    /// The declared object, its centre where the task puts it (the last `to`).
    decl: SceneObject,
    holds: Vec<Held>,
    /// Where the hand left it when it was placed (the plan's trajectory), else `None`.
    placed: Option<PreparedSolid>,
    /// The hand that placed it, until that hand moves again.
    placed_by: Option<Arm>,
}

impl Obj {
    /// The object where it stands now (placed, or as declared at its centre).
    fn standing(&self) -> PreparedSolid {
        self.placed
            .clone()
            .unwrap_or_else(|| self.decl.shape.prepared())
    }
}

/// `solid` (in W) in the frame `f`.
fn to_local(f: &Frame<f64>, solid: &PreparedSolid) -> PreparedSolid {
    let dot = |a: &[f64; 3], b: &[f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let local = |v: [f64; 3]| [dot(&f.x, &v), dot(&f.y, &v), dot(&f.z, &v)];
    let c = local(std::array::from_fn(|k| solid.centre[k] - f.p[k]));
    let r = &solid.rotation;
    let cols: [[f64; 3]; 3] = std::array::from_fn(|j| local([r[0][j], r[1][j], r[2][j]]));
    PreparedSolid {
        kind: solid.kind,
        centre: c,
        rotation: std::array::from_fn(|i| [cols[0][i], cols[1][i], cols[2][i]]),
    }
}

fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt()
}

/// Whether two held solids (in one frame) are the same object in the same pose: the same kind
/// and size, centres within [`CLAIM_TOLERANCE`] mm, the axes that fix the orientation within
/// [`CLAIM_TOLERANCE`] (a cylinder's only its axis, the sign aside).
fn same_solid(a: &PreparedSolid, b: &PreparedSolid) -> Result<(), String> {
    let (ha, hb) = (a.kind.half_extents(), b.kind.half_extents());
    if a.kind.name() != b.kind.name() || (0..3).any(|i| !((ha[i] - hb[i]).abs() <= CLAIM_TOLERANCE))
    {
        return Err(format!(
            "a {} of half-extents {:?} mm, the scenario's is a {} of half-extents {:?} mm",
            a.kind.name(),
            ha,
            b.kind.name(),
            hb
        ));
    }
    let d = dist(&a.centre, &b.centre);
    if !(d <= CLAIM_TOLERANCE) {
        return Err(format!(
            "its centre in the hand is {d:.6} mm from where the grasp put the scenario's object"
        ));
    }
    let axes = robot_model::convex::orientation_axes(a)
        .into_iter()
        .zip(robot_model::convex::orientation_axes(b));
    for (u, v) in axes {
        let (p, m) = (dist(&u, &v), dist(&u, &v.map(|x| -x)));
        if !(p.min(m) <= CLAIM_TOLERANCE) {
            return Err(
                "its orientation in the hand is not where the grasp put the scenario's object"
                    .into(),
            );
        }
    }
    Ok(())
}

/// What movement `k` of the plan is, as the scenario defines it, written into `mov` (see the
/// module's documentation), and the state after it.
struct Walk<'a> {
    sc: &'a Scenario,
    objs: Vec<Obj>,
    out: Vec<Violation>,
}

impl Walk<'_> {
    fn fault(&mut self, movement: usize, what: String, amount: f64) {
        self.out.push(Violation {
            movement,
            time: 0.0,
            kind: ViolationKind::Task,
            what,
            amount,
            samples: 1,
        });
    }

    fn find(&self, name: &str) -> Option<usize> {
        self.objs.iter().position(|o| o.decl.name == name)
    }

    fn held_by(&self, arm: Arm) -> Option<(usize, &Held)> {
        self.objs
            .iter()
            .enumerate()
            .find_map(|(i, o)| o.holds.iter().find(|h| h.arm == arm).map(|h| (i, h)))
    }

    fn holders(&self, i: usize) -> Vec<Arm> {
        self.objs[i].holds.iter().map(|h| h.arm).collect()
    }

    /// The target of holding object `i` with `grip` at `centre`, and the flexion `theta_9`
    /// that closes the hand on it.
    fn target(&self, i: usize, centre: [f64; 3], grip: Grip) -> Result<(Target, f64), String> {
        let g = grasp_pose(&self.sc.robot.hand, &self.objs[i].decl, centre, grip)
            .map_err(|e| e.to_string())?;
        let t = Target {
            x_tar: g.x_tar,
            z_tar: g.z_tar,
            d_ho: g.d_ho,
            approach: g.approach,
        };
        Ok((t, g.theta9))
    }

    /// The derived carried object: object `i` as `arm` holds it, with the plan's covering
    /// spheres where the plan names the same object (for the model clearance only).
    fn carried(&self, i: usize, arm: Arm, claim: Option<&Carried>) -> Option<Carried> {
        let h = self.objs[i].holds.iter().find(|h| h.arm == arm)?;
        let name = self.objs[i].decl.name.clone();
        let (local, radius) = match claim {
            Some(c) if c.name == name => (c.local.clone(), c.radius),
            _ => (Vec::new(), 0.0),
        };
        Some(Carried {
            name,
            local,
            radius,
            solid: h.local.clone(),
        })
    }
}

/// Compares a claimed carried object with the derived one and returns the derived.
fn judge_carried(
    w: &mut Walk<'_>,
    ix: usize,
    field: &str,
    claim: Option<&Carried>,
    derived: Option<Carried>,
) -> Option<Carried> {
    match (claim, &derived) {
        (None, None) => {}
        (Some(c), None) => w.fault(
            ix,
            format!("{field}: the plan has the hand carry `{}`, but by the scenario it holds nothing during this movement", c.name),
            0.0,
        ),
        (None, Some(d)) => w.fault(
            ix,
            format!("{field}: the plan has the hand carry nothing, but by the scenario it holds `{}`", d.name),
            0.0,
        ),
        (Some(c), Some(d)) if c.name != d.name => w.fault(
            ix,
            format!("{field}: the plan has the hand carry `{}`, but by the scenario it holds `{}`", c.name, d.name),
            0.0,
        ),
        (Some(c), Some(d)) => {
            if let Err(why) = same_solid(&c.solid, &d.solid) {
                w.fault(
                    ix,
                    format!("{field}: the held `{}` is not the scenario's object as the hand grasped it: the plan's is {why}", c.name),
                    0.0,
                );
            }
        }
    }
    derived
}

/// Compares a segment's claimed target with the derived one and sets the derived.
fn judge_target(w: &mut Walk<'_>, ix: usize, field: &str, seg: &mut Seg, derived: Option<Target>) {
    match (&seg.target, &derived) {
        (None, None) => {}
        (Some(_), None) => w.fault(
            ix,
            format!("{field}.target: the plan gives a target where the scenario gives none"),
            0.0,
        ),
        (None, Some(_)) => w.fault(
            ix,
            format!("{field}.target is missing: the scenario's movement ends at a grasp pose"),
            0.0,
        ),
        (Some(c), Some(d)) => {
            let dx = dist(&c.x_tar, &d.x_tar);
            let dz = dist(&c.z_tar, &d.z_tar);
            let dd = (c.d_ho - d.d_ho).abs();
            let da = match (c.approach, d.approach) {
                (None, None) => 0.0,
                (Some(a), Some(b)) => dist(&a, &b),
                _ => f64::INFINITY,
            };
            if !(dx <= CLAIM_TOLERANCE) {
                w.fault(
                    ix,
                    format!("{field}.target.x_tar is {dx:.6} mm from the grasp point that the scenario's object and grip give"),
                    dx,
                );
            }
            if !(dz <= CLAIM_TOLERANCE && dd <= CLAIM_TOLERANCE && da <= CLAIM_TOLERANCE) {
                w.fault(
                    ix,
                    format!("{field}.target: z_tar, d_ho or approach is not what the scenario's object and grip give"),
                    0.0,
                );
            }
        }
    }
    seg.target = derived;
}

fn kind_name(k: &MovementKind) -> &'static str {
    match k {
        MovementKind::ReachToGrasp { .. } | MovementKind::ReachBoth { .. } => "reach_to_grasp",
        MovementKind::Transport { .. } => "transport",
        MovementKind::TransportPlace { .. } => "transport_place",
        MovementKind::ReturnHome => "return_home",
        MovementKind::HandOver { .. } => "hand_over",
    }
}

/// Derives the task of every movement from the scenario `sc` into `movs` (the plan's movements
/// as parsed) and returns every claim of the plan that differs from it.
pub(crate) fn derive(plan: &Plan, movs: &mut [Mov], sc: &Scenario) -> Vec<Violation> {
    let mut w = Walk {
        sc,
        objs: sc
            .objects
            .iter()
            .map(|o| Obj {
                decl: o.clone(),
                holds: Vec::new(),
                placed: None,
                placed_by: None,
            })
            .collect(),
        out: Vec::new(),
    };
    let robot = &sc.robot;
    let s = &sc.settings;
    // The plan's own words about the scenario, the robot and the settings.
    if plan.scenario != sc.name {
        w.fault(
            0,
            format!(
                "scenario: the plan names `{}`, the scenario is `{}`",
                plan.scenario, sc.name
            ),
            0.0,
        );
    }
    if !((plan.table_height - robot.table_height).abs() <= CLAIM_TOLERANCE) {
        w.fault(
            0,
            format!("table_height: the plan says {} mm, the robot's table top is at {} mm (check uses the robot's)", plan.table_height, robot.table_height),
            (plan.table_height - robot.table_height).abs(),
        );
    }
    let ps = &plan.settings;
    let num = |name: &str, a: f64, b: f64, w: &mut Walk<'_>| {
        if !((a - b).abs() <= CLAIM_TOLERANCE * b.abs().max(1.0)) {
            w.fault(
                0,
                format!("settings.{name}: the plan says {a}, the scenario {b}"),
                (a - b).abs(),
            );
        }
    };
    num("td", ps.td, s.timing.td, &mut w);
    num("tb", ps.tb, s.timing.tb, &mut w);
    num("n_t", ps.n_t as f64, s.n_t as f64, &mut w);
    num(
        "obstacle_clearance",
        ps.obstacle_clearance,
        s.obstacle_clearance,
        &mut w,
    );
    num("limit_margin", ps.limit_margin, s.limit_margin, &mut w);
    num("sample_margin", ps.sample_margin, s.sample_margin, &mut w);
    if ps.target_clearance.len() != s.target_clearance.len()
        || ps
            .target_clearance
            .iter()
            .zip(&s.target_clearance)
            .any(|(a, b)| {
                !((a.0 - b.0).abs() <= CLAIM_TOLERANCE && (a.1 - b.1).abs() <= CLAIM_TOLERANCE)
            })
    {
        w.fault(
            0,
            format!("settings.target_clearance: the plan says {:?}, the scenario {:?} (check uses the scenario's)", ps.target_clearance, s.target_clearance),
            0.0,
        );
    }
    // The scene before the first movement.
    let names: Vec<&str> = sc.objects.iter().map(|o| o.name.as_str()).collect();
    for o in &plan.scene {
        match sc.objects.iter().find(|d| d.name == o.name) {
            None => w.fault(
                0,
                format!(
                    "scene: `{}` is not an object of the scenario ({})",
                    o.name,
                    names.join(", ")
                ),
                0.0,
            ),
            Some(d) => {
                let off = dist(&o.centre, &d.shape.centre);
                let h = d.shape.kind.half_extents();
                if !(off <= CLAIM_TOLERANCE)
                    || o.shape != d.shape.kind.name()
                    || (0..3).any(|i| {
                        !((o.half_extents[i] - h[i]).abs() <= CLAIM_TOLERANCE
                            && (o.euler[i] - d.shape.euler[i]).abs() <= CLAIM_TOLERANCE)
                    })
                {
                    w.fault(0, format!("scene: `{}` is not the scenario's (centre {off:.6} mm off, or another shape, size or angles)", o.name), off);
                }
            }
        }
    }
    for d in &sc.objects {
        if !plan.scene.iter().any(|o| o.name == d.name) {
            w.fault(
                0,
                format!("scene lacks the scenario's object `{}`", d.name),
                0.0,
            );
        }
    }
    if movs.len() > sc.movements.len() {
        w.fault(
            movs.len(),
            format!(
                "movements: the plan has {} movements, the scenario {}",
                movs.len(),
                sc.movements.len()
            ),
            0.0,
        );
    } else if movs.len() < sc.movements.len() && plan.incomplete.is_none() {
        w.fault(
            movs.len(),
            format!(
                "movements: the plan has {} of the scenario's {} movements",
                movs.len(),
                sc.movements.len()
            ),
            0.0,
        );
    }
    for (k, (mov, (m, spec))) in movs
        .iter_mut()
        .zip(plan.movements.iter().zip(&sc.movements))
        .enumerate()
    {
        if !movement(&mut w, k, mov, m, spec) {
            let ix = mov.index;
            w.fault(ix, format!("movements[{k}] and after are not judged against the scenario: the plan's movement is not the scenario's"), 0.0);
            break;
        }
    }
    w.out
}

/// Movement `k`: judged and derived; `false` when the plan's movement is not the scenario's
/// (another kind or arm), so that what follows cannot be derived.
fn movement(
    w: &mut Walk<'_>,
    k: usize,
    mov: &mut Mov,
    m: &MovementOut,
    spec: &crate::scenario::MovementSpec,
) -> bool {
    let f = format!("movements[{k}]");
    let ix = mov.index;
    let sc = w.sc;
    let robot = &sc.robot;
    let timing = sc.settings.timing;
    if m.name != spec.name {
        w.fault(
            ix,
            format!(
                "{f}.name is `{}`, the scenario's movement {} is `{}`",
                m.name,
                k + 1,
                spec.name
            ),
            0.0,
        );
    }
    if m.kind != kind_name(&spec.kind) {
        w.fault(
            ix,
            format!(
                "{f}.kind is `{}`, the scenario's movement `{}` is a `{}`",
                m.kind,
                spec.name,
                kind_name(&spec.kind)
            ),
            0.0,
        );
        return false;
    }
    // The arms: the plan's `arm` and `second` as the planner lays out a movement of both arms.
    let need = |w: &mut Walk<'_>, name: &str| match w.find(name) {
        Some(i) => Some(i),
        None => {
            w.fault(
                ix,
                format!("{f}: the scenario's object `{name}` is not in the scene"),
                0.0,
            );
            None
        }
    };
    let (main, second) = match (&spec.kind, spec.arm) {
        (MovementKind::HandOver { object, .. }, _) => {
            let Some(i) = need(w, object) else {
                return false;
            };
            match w.holders(i).as_slice() {
                [g] => (other(*g), Some(*g)),
                _ => {
                    w.fault(ix, format!("{f}: by the scenario, `{object}` is not in exactly one hand before the hand-over"), 0.0);
                    return false;
                }
            }
        }
        (MovementKind::ReachBoth { .. }, _) | (MovementKind::Transport { .. }, None) => {
            (Arm::Right, Some(Arm::Left))
        }
        (_, Some(a)) => (a, None),
        (_, None) => {
            w.fault(
                ix,
                format!("{f}: the scenario's movement `{}` has no arm", spec.name),
                0.0,
            );
            return false;
        }
    };
    if mov.arm != main || mov.second.is_some() != second.is_some() {
        w.fault(
            ix,
            format!(
                "{f}: the plan moves the {} arm{}, the scenario's movement moves the {} arm{}",
                mov.arm.key(),
                if mov.second.is_some() {
                    " and the other"
                } else {
                    ""
                },
                main.key(),
                if second.is_some() {
                    " and the other"
                } else {
                    ""
                }
            ),
            0.0,
        );
        return false;
    }
    // Timing: every segment at the scenario's td and tb.
    for (field, segs) in [
        ("segments", Some(&mov.segs)),
        ("second.segments", mov.second.as_ref()),
    ] {
        for (si, seg) in segs.into_iter().flatten().enumerate() {
            if !((seg.td - timing.td).abs() <= 1e-12 && (seg.tb - timing.tb).abs() <= 1e-12) {
                w.fault(
                    ix,
                    format!(
                        "{f}.{field}[{si}]: td = {} s, tb = {}, the scenario's are {} s and {}",
                        seg.td, seg.tb, timing.td, timing.tb
                    ),
                    0.0,
                );
            }
        }
    }
    let end = |segs: &[Seg]| segs[segs.len() - 1].posture(1.0);
    let end_main = end(&mov.segs);
    let end_second = mov.second.as_deref().map(end);
    let frame = |arm: Arm, q: &[f64; N_JOINTS]| robot.arm(arm).forward(q).frames[7];
    // What each hand holds during it, the exemptions, the object, the targets and the effects.
    let mut exempt: Vec<(String, String)> = Vec::new();
    let mut scene_reason: Vec<(String, String)> = Vec::new();
    let mut idle_reason: Option<String> = None;
    let object: Option<String>;
    let mut second_object = None;
    let mut carried_main: Option<(usize, Arm)> = None;
    let mut carried_idle: Option<(usize, Arm)> = None;
    let mut targets: Vec<Option<Target>> = vec![None; mov.segs.len()];
    let mut targets2: Vec<Option<Target>> = vec![None; mov.second.as_ref().map_or(0, |s| s.len())];
    // The hand joints fixed at the end (a grasp's closure), per arm.
    let mut closed: Vec<(Arm, [f64; N_JOINTS], f64)> = Vec::new();
    let mut target_fault: Option<String> = None;
    // Sets a segment's target; the closing flexion where the grip can be made.
    let mut set = |slot: &mut Option<Target>, r: Result<(Target, f64), String>| match r {
        Ok((t, theta9)) => {
            *slot = Some(t);
            Some(theta9)
        }
        Err(e) => {
            target_fault = Some(e);
            None
        }
    };
    let one_arm = second.is_none();
    if one_arm {
        // What the idle hand has just placed touches its fingers.
        for o in &w.objs {
            if o.placed_by == Some(other(main)) {
                exempt.push((o.decl.name.clone(), "placed".into()));
                scene_reason.push((o.decl.name.clone(), "placed".into()));
            }
        }
        for o in &mut w.objs {
            if o.placed_by == Some(main) {
                o.placed_by = None;
            }
        }
        carried_main = w.held_by(main).map(|(i, _)| (i, main));
        carried_idle = w.held_by(other(main)).map(|(i, _)| (i, other(main)));
    }
    // The effects, applied after the movement.
    enum Effect {
        Grasp(usize, Arm, Grip, [f64; N_JOINTS]),
        MoveTo(usize, [f64; 3]),
        Place(usize, Arm, [f64; 3], [f64; N_JOINTS]),
        Release(usize, Arm),
    }
    let mut effects = Vec::new();
    match &spec.kind {
        MovementKind::ReachToGrasp { object: o, grip } => {
            let Some(i) = need(w, o) else { return false };
            object = Some(o.clone());
            let centre = w.objs[i].decl.shape.centre;
            let theta9 = set(&mut targets[0], w.target(i, centre, *grip));
            if w.objs[i].holds.iter().any(|h| h.arm == main) {
                w.fault(
                    ix,
                    format!(
                        "{f}: by the scenario the {} hand grasps `{o}`, which it holds already",
                        main.key()
                    ),
                    0.0,
                );
                return false;
            }
            if w.objs[i].holds.iter().any(|h| h.arm == other(main)) {
                idle_reason = Some("grasped".into());
            } else {
                scene_reason.push((o.clone(), "grasped".into()));
            }
            exempt.push((o.clone(), "grasped".into()));
            if let Some(theta9) = theta9 {
                closed.push((main, end_main, theta9));
            }
            effects.push(Effect::Grasp(i, main, *grip, end_main));
        }
        MovementKind::ReachBoth { right, left } => {
            for (n, (goal, arm, q)) in [
                (right, Arm::Right, end_main),
                (left, Arm::Left, end_second.unwrap_or(end_main)),
            ]
            .into_iter()
            .enumerate()
            {
                let Some(i) = need(w, &goal.object) else {
                    return false;
                };
                if !w.objs[i].holds.is_empty() || w.held_by(arm).is_some() {
                    w.fault(ix, format!("{f}: by the scenario the {} hand reaches for `{}`, but a hand holds it or the hand is not empty", arm.key(), goal.object), 0.0);
                    return false;
                }
                let centre = w.objs[i].decl.shape.centre;
                let r = w.target(i, centre, goal.grip);
                let slot = if n == 0 {
                    &mut targets[0]
                } else {
                    &mut targets2[0]
                };
                if let Some(theta9) = set(slot, r) {
                    closed.push((arm, q, theta9));
                }
                effects.push(Effect::Grasp(i, arm, goal.grip, q));
            }
            object = Some(right.object.clone());
            second_object = Some(left.object.clone());
            exempt.push((right.object.clone(), "grasped".into()));
            if left.object != right.object {
                exempt.push((left.object.clone(), "grasped".into()));
            }
            scene_reason.push((right.object.clone(), "grasped".into()));
            scene_reason.push((left.object.clone(), "grasped".into()));
        }
        MovementKind::Transport { object: o, to } => {
            let Some(i) = need(w, o) else { return false };
            object = Some(o.clone());
            let hold = |w: &Walk<'_>, arm: Arm| {
                w.objs[i]
                    .holds
                    .iter()
                    .find(|h| h.arm == arm)
                    .map(|h| h.grip)
            };
            let Some(grip) = hold(w, main) else {
                w.fault(
                    ix,
                    format!(
                        "{f}: by the scenario the {} hand carries `{o}`, which it does not hold",
                        main.key()
                    ),
                    0.0,
                );
                return false;
            };
            set(&mut targets[0], w.target(i, *to, grip));
            if let Some(b) = second {
                let Some(grip_b) = hold(w, b) else {
                    w.fault(ix, format!("{f}: by the scenario both hands carry `{o}`, but the {} hand does not hold it", b.key()), 0.0);
                    return false;
                };
                set(&mut targets2[0], w.target(i, *to, grip_b));
                carried_main = Some((i, main));
                carried_idle = Some((i, b));
            }
            exempt.push((o.clone(), "carried".into()));
            effects.push(Effect::MoveTo(i, *to));
        }
        MovementKind::TransportPlace {
            object: o,
            to,
            approach,
            support,
        } => {
            let Some(i) = need(w, o) else { return false };
            object = Some(o.clone());
            let Some(grip) = w.objs[i]
                .holds
                .iter()
                .find(|h| h.arm == main)
                .map(|h| h.grip)
            else {
                w.fault(
                    ix,
                    format!(
                        "{f}: by the scenario the {} hand places `{o}`, which it does not hold",
                        main.key()
                    ),
                    0.0,
                );
                return false;
            };
            let axis = w.objs[i].decl.axis();
            let behind: [f64; 3] = std::array::from_fn(|c| to[c] + approach * axis[c]);
            set(&mut targets[0], w.target(i, behind, grip));
            if targets.len() > 1 {
                set(&mut targets[1], w.target(i, *to, grip));
            } else {
                w.fault(ix, format!("{f}.segments: a transport_place has two segments (the approach and the straight descent), the plan {}", mov.segs.len()), 0.0);
            }
            if let Some(sp) = support {
                exempt.push((sp.clone(), "support".into()));
                scene_reason.push((sp.clone(), "support".into()));
            }
            exempt.push((o.clone(), "carried".into()));
            effects.push(Effect::Place(i, main, *to, end_main));
        }
        MovementKind::ReturnHome => {
            let released: Vec<usize> = (0..w.objs.len())
                .filter(|&i| w.objs[i].holds.iter().any(|h| h.arm == main))
                .collect();
            for &i in &released {
                if w.objs[i].holds.len() < 2 {
                    w.fault(ix, format!("{f}: by the scenario the {} hand lets go of `{}`, which no other hand holds", main.key(), w.objs[i].decl.name), 0.0);
                }
                exempt.push((w.objs[i].decl.name.clone(), "released".into()));
                effects.push(Effect::Release(i, main));
            }
            object = released.first().map(|&i| w.objs[i].decl.name.clone());
            carried_main = None;
            if let Some(&i) = released.first() {
                carried_idle = w.objs[i]
                    .holds
                    .iter()
                    .any(|h| h.arm == other(main))
                    .then_some((i, other(main)));
                idle_reason = Some("released".into());
            }
            // The home posture at the end.
            let home = robot.arm(main).home();
            let d = (0..N_JOINTS)
                .map(|j| (home[j] - end_main[j]).abs())
                .fold(0.0, f64::max);
            if !(d <= POSTURE_TOLERANCE) {
                w.fault(ix, format!("{f}: a return_home ends at the home posture; the plan's last posture is {d:.3e} rad from it"), d);
            }
        }
        MovementKind::HandOver {
            object: o,
            to,
            grip,
        } => {
            let Some(i) = need(w, o) else { return false };
            let giver = second.unwrap_or(other(main));
            object = Some(o.clone());
            if w.held_by(main).is_some() {
                w.fault(
                    ix,
                    format!(
                        "{f}: by the scenario the {} hand receives `{o}` but is not empty",
                        main.key()
                    ),
                    0.0,
                );
                return false;
            }
            let gg = w.objs[i]
                .holds
                .iter()
                .find(|h| h.arm == giver)
                .map(|h| h.grip);
            if let Some(theta9) = set(&mut targets[0], w.target(i, *to, *grip)) {
                closed.push((main, end_main, theta9));
            }
            if let Some(gg) = gg {
                set(&mut targets2[0], w.target(i, *to, gg));
            }
            carried_idle = Some((i, giver));
            idle_reason = Some("grasped".into());
            exempt.push((o.clone(), "grasped".into()));
            effects.push(Effect::MoveTo(i, *to));
            effects.push(Effect::Grasp(i, main, *grip, end_main));
        }
    }
    if let Some(e) = target_fault {
        w.fault(
            ix,
            format!("{f}: the scenario's grip cannot be made: {e}"),
            0.0,
        );
    }
    // The hand closed on the object at the end of a grasp.
    for (arm, q, theta9) in closed {
        let want = [0.0, theta9, theta9, theta9];
        let d = (0..4)
            .map(|j| (q[7 + j] - want[j]).abs())
            .fold(0.0, f64::max);
        if !(d <= POSTURE_TOLERANCE) {
            w.fault(ix, format!("{f}: the {} hand ends {d:.3e} rad from the grip's closure on the object (spread 0, each flexion {theta9:.6} rad)", arm.key()), d);
        }
    }
    // The claims: object, exemptions, held objects, targets, the scene.
    if m.object != object {
        w.fault(
            ix,
            format!("{f}.object is {:?}, by the scenario {:?}", m.object, object),
            0.0,
        );
    }
    if mov.second_object != second_object {
        w.fault(
            ix,
            format!(
                "{f}.second.object is {:?}, by the scenario {:?}",
                mov.second_object, second_object
            ),
            0.0,
        );
    }
    let key = |v: &[(String, String)]| {
        let mut v: Vec<String> = v.iter().map(|(n, r)| format!("[{n}, {r}]")).collect();
        v.sort();
        v.dedup();
        v
    };
    let (claimed, derived) = (key(&m.exempt), key(&exempt));
    if claimed != derived {
        let extra: Vec<&String> = claimed.iter().filter(|c| !derived.contains(c)).collect();
        let missing: Vec<&String> = derived.iter().filter(|c| !claimed.contains(c)).collect();
        w.fault(
            ix,
            format!(
                "{f}.exempt: the plan exempts {} that the scenario does not{}; check applies the scenario's",
                if extra.is_empty() { "nothing".to_string() } else { extra.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", ") },
                if missing.is_empty() { String::new() } else { format!(", and lacks {}", missing.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", ")) }
            ),
            0.0,
        );
    }
    let claim_main = mov.carried.take();
    let claim_idle = mov.idle_carried.take();
    let d_main = carried_main.and_then(|(i, a)| w.carried(i, a, claim_main.as_ref()));
    let d_idle = carried_idle.and_then(|(i, a)| w.carried(i, a, claim_idle.as_ref()));
    mov.carried = judge_carried(w, ix, &format!("{f}.carried"), claim_main.as_ref(), d_main);
    mov.idle_carried = judge_carried(
        w,
        ix,
        &format!("{f}.idle_carried"),
        claim_idle.as_ref(),
        d_idle,
    );
    if mov.idle_carried_reason != idle_reason
        && !(idle_reason.is_none() && mov.idle_carried_reason.as_deref() == Some("carried"))
    {
        w.fault(
            ix,
            format!(
                "{f}.exempt: the idle hand's object is `{}` in the plan, `{}` by the scenario",
                mov.idle_carried_reason.as_deref().unwrap_or("not exempt"),
                idle_reason.as_deref().unwrap_or("not exempt")
            ),
            0.0,
        );
    }
    mov.idle_carried_reason = idle_reason;
    for (si, t) in targets.into_iter().enumerate() {
        judge_target(w, ix, &format!("{f}.segments[{si}]"), &mut mov.segs[si], t);
    }
    if let Some(sec) = mov.second.as_mut() {
        for (si, t) in targets2.into_iter().enumerate() {
            judge_target(
                w,
                ix,
                &format!("{f}.second.segments[{si}]"),
                &mut sec[si],
                t,
            );
        }
    }
    mov.object = object;
    mov.second_object = second_object;
    // The scene during the movement: what no hand holds, where it stands.
    let mut scene = Vec::new();
    for o in w.objs.iter().filter(|o| o.holds.is_empty()) {
        let reason = ["grasped", "support", "placed"].into_iter().find(|r| {
            scene_reason
                .iter()
                .any(|(n, q)| *n == o.decl.name && q == r)
        });
        scene.push((o.decl.name.clone(), o.standing(), reason.map(String::from)));
    }
    for (name, solid, _) in &scene {
        match m.scene.iter().find(|c| &c.name == name) {
            None => w.fault(
                ix,
                format!("{f}.scene lacks `{name}`, which no hand holds by the scenario"),
                0.0,
            ),
            Some(c) => {
                let off = dist(&c.centre, &solid.centre);
                let tol = if w
                    .objs
                    .iter()
                    .any(|o| &o.decl.name == name && o.placed.is_some())
                {
                    POSITION_TOLERANCE
                } else {
                    CLAIM_TOLERANCE
                };
                if !(off <= tol) {
                    w.fault(ix, format!("{f}.scene: `{name}` is {off:.3} mm from where the scenario has it (tolerance {tol} mm)"), off);
                }
                let h = solid.kind.half_extents();
                if c.shape != solid.kind.name()
                    || (0..3).any(|i| !((c.half_extents[i] - h[i]).abs() <= CLAIM_TOLERANCE))
                {
                    w.fault(
                        ix,
                        format!(
                            "{f}.scene: `{name}` has another shape or size than the scenario's"
                        ),
                        0.0,
                    );
                }
            }
        }
    }
    for c in &m.scene {
        if !scene.iter().any(|(n, _, _)| n == &c.name) {
            w.fault(
                ix,
                format!(
                    "{f}.scene has `{}`, which by the scenario {}",
                    c.name,
                    if w.find(&c.name).is_some() {
                        "a hand holds"
                    } else {
                        "does not exist"
                    }
                ),
                0.0,
            );
        }
    }
    mov.scene = scene;
    // The effects.
    for e in effects {
        match e {
            Effect::Grasp(i, arm, grip, q) => {
                let local = to_local(&frame(arm, &q), &w.objs[i].decl.shape.prepared());
                w.objs[i].holds.push(Held { arm, grip, local });
                w.objs[i].placed = None;
                w.objs[i].placed_by = None;
            }
            Effect::MoveTo(i, to) => w.objs[i].decl.shape.centre = to,
            Effect::Place(i, arm, to, q) => {
                let f7 = frame(arm, &q);
                let o = &mut w.objs[i];
                o.decl.shape.centre = to;
                if let Some(h) = o.holds.iter().find(|h| h.arm == arm) {
                    let c = Carried {
                        name: o.decl.name.clone(),
                        local: Vec::new(),
                        radius: 0.0,
                        solid: h.local.clone(),
                    };
                    o.placed = Some(c.placed(&f7));
                }
                o.holds.clear();
                o.placed_by = Some(arm);
            }
            Effect::Release(i, arm) => w.objs[i].holds.retain(|h| h.arm != arm),
        }
    }
    true
}
