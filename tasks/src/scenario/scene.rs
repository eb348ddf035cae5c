//! The scene judged as a whole when the scenario is read, before anything is solved (issue
//! 24, item 5): a scene that no plan can serve is refused for what it is, naming the
//! movement, the object(s), the amount and what to change, where the planner would otherwise
//! solve for seconds and fail with a pose row.
//!
//! - **Objects overlap** at the start: every two objects, and each against the table top and
//!   the torso. Two objects may touch within [`TOUCHING`] (one standing on another: the base
//!   on its stand, as [`super::semantics::rests_on`] says); the table is a half-space, the
//!   torso its elliptic cylinder (the xy-distance of the object's shadow, as `check` measures a
//!   held object). GJK (`robot_model::convex::clearance`) says whether two solids overlap; the
//!   amount is the shortest separating translation found (`robot_model::convex::escape`): exact
//!   for two boxes or a box and an upright cylinder, an upper bound otherwise.
//! - **A destination** (`to` of a `transport`, `transport_place` or `hand_over`, and a
//!   `transport_place`'s approach point `approach` mm behind it): the point itself inside an
//!   object or the torso, or the object there overlapping another object of the scene at that
//!   time (where the sequence has put it), the table or the torso. A placed object may stand
//!   on its `support` (within [`TOUCHING`], as `rests_on` says); one that stands on another
//!   object which is not its `support` is refused too: the planner keeps the carried object's
//!   covering spheres away from every object but the support, so such a place cannot be
//!   reached.
//! - **Out of reach** (a necessary test): the shoulder (the origin of frame 1, which joint 1
//!   does not move) and the palm (frame 7) are at most the sum of the link offsets between
//!   them apart (`sqrt(a^2 + d^2)` per DH row, 1044 mm for ARoS: [`arm_reach`]); the grip puts
//!   the palm `d_HO` from the grasp point along z7, z7 fixed by a box's pinch and free about
//!   a cylinder's axis. A grasp (a `reach_to_grasp`'s object where it is then) or a held
//!   object's grasp point at a destination for which the palm would have to be farther from
//!   the shoulder is refused with both distances.
//!
//! A grip the hand cannot make (an aperture out of the hand's range) is refused where the grip
//! is read (`raw::grip_of`), the one place of that rule.

use super::{Grip, MovementKind, Scenario, SceneObject};
use crate::scenario::semantics::{rests_on, STANDING};
use robot_model::convex::{
    clearance, escape, lowest_point, solid_directions, Shadow, TorsoSection,
};
use robot_model::{Arm, PreparedSolid, Robot, Solid};

/// Two solids closer than this to overlapping touch (mm): an object may stand on another or on
/// the table, or lean against it. The tolerance of [`super::semantics::STANDING`], by which a
/// held object rests on its support.
pub const TOUCHING: f64 = STANDING;

/// What a solid of the scene is measured against.
#[derive(Clone, Debug, PartialEq)]
pub enum Other {
    /// Another object, by name, where it is then.
    Object(String),
    /// The table top.
    Table,
    /// The torso.
    Torso,
}

/// When a solid is measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Moment {
    /// The scene before the first movement.
    Start,
    /// At the destination `to` of movement `index` (0-based).
    To(usize),
    /// At the approach point of the `transport_place` movement `index` (0-based).
    Approach(usize),
}

/// One clearance of the scene: an object where it is at a moment, against another body.
#[derive(Clone, Debug, PartialEq)]
pub struct Gap {
    /// When.
    pub moment: Moment,
    /// The object measured (at a destination: the one carried there).
    pub object: String,
    /// Its solid there.
    pub solid: Solid,
    /// What it is measured against.
    pub other: Other,
    /// The other object's solid, for [`Other::Object`].
    pub other_solid: Option<Solid>,
    /// The clearance (mm): GJK's between two objects (minus a lower bound of the depth where
    /// they overlap), the lowest point's height above the table top, the xy-distance of the
    /// shadow from the torso's ellipse.
    pub clearance: f64,
    /// Whether GJK finds the two overlapping (or touching within its tolerance); an exact
    /// comparison for the table.
    pub overlap: bool,
    /// The `support` of the `transport_place` at this destination, if it names one.
    pub support: Option<String>,
}

impl Gap {
    /// Whether `other` is the support of the placement.
    pub fn against_support(&self) -> bool {
        matches!(&self.other, Other::Object(o) if Some(o) == self.support.as_ref())
    }
}

/// What the sequence has done to the scene before a movement: where each object is and which
/// hands hold it with which grip (the planner's world, without postures).
#[derive(Clone, Debug)]
struct State {
    objects: Vec<SceneObject>,
    holds: Vec<Vec<(Arm, Grip)>>,
}

impl State {
    fn find(&self, name: &str) -> Option<usize> {
        self.objects.iter().position(|o| o.name == name)
    }
    fn grip(&self, i: usize, arm: Arm) -> Option<Grip> {
        self.holds[i].iter().find(|h| h.0 == arm).map(|h| h.1)
    }
    /// The state after movement `mv`, as the planner's kinds change it. Where the movement
    /// does not fit the state (an object nobody holds carried), the planner refuses it when it
    /// gets there; here the state just goes on.
    fn after(&mut self, arm: Option<Arm>, kind: &MovementKind) {
        match kind {
            MovementKind::ReachToGrasp { object, grip } => {
                if let (Some(i), Some(a)) = (self.find(object), arm) {
                    self.holds[i].push((a, *grip));
                }
            }
            MovementKind::ReachBoth { right, left } => {
                for (a, g) in [(Arm::Right, right), (Arm::Left, left)] {
                    if let Some(i) = self.find(&g.object) {
                        self.holds[i].push((a, g.grip));
                    }
                }
            }
            MovementKind::Transport { object, to } => {
                if let Some(i) = self.find(object) {
                    self.objects[i].shape.centre = *to;
                }
            }
            MovementKind::TransportPlace { object, to, .. } => {
                if let Some(i) = self.find(object) {
                    self.objects[i].shape.centre = *to;
                    self.holds[i].clear();
                }
            }
            MovementKind::HandOver { object, to, grip } => {
                if let Some(i) = self.find(object) {
                    self.objects[i].shape.centre = *to;
                    if let [(giver, _)] = self.holds[i].as_slice() {
                        let receiver = other_arm(*giver);
                        self.holds[i].push((receiver, *grip));
                    }
                }
            }
            MovementKind::ReturnHome => {
                if let Some(a) = arm {
                    for h in &mut self.holds {
                        if h.len() > 1 {
                            h.retain(|x| x.0 != a);
                        }
                    }
                }
            }
        }
    }
}

fn other_arm(arm: Arm) -> Arm {
    match arm {
        Arm::Right => Arm::Left,
        Arm::Left => Arm::Right,
    }
}

/// The states before each movement, in order.
fn states(sc: &Scenario) -> Vec<State> {
    let mut s = State {
        objects: sc.objects.clone(),
        holds: vec![Vec::new(); sc.objects.len()],
    };
    let mut out = Vec::with_capacity(sc.movements.len());
    for m in &sc.movements {
        out.push(s.clone());
        s.after(m.arm, &m.kind);
    }
    out
}

/// A movement's destinations: (object, where its centre goes, the moment, the support).
fn destinations(
    index: usize,
    kind: &MovementKind,
) -> Vec<(String, [f64; 3], Moment, Option<String>)> {
    match kind {
        MovementKind::Transport { object, to } | MovementKind::HandOver { object, to, .. } => {
            vec![(object.clone(), *to, Moment::To(index), None)]
        }
        MovementKind::TransportPlace {
            object,
            to,
            support,
            ..
        } => vec![(object.clone(), *to, Moment::To(index), support.clone())],
        _ => vec![],
    }
}

/// The approach point of a `transport_place` (its object's centre `approach` mm behind `to`
/// along the object's axis, as the planner's Pa_1 targets it).
fn approach_point(obj: &SceneObject, to: [f64; 3], approach: f64) -> [f64; 3] {
    let axis = obj.axis();
    std::array::from_fn(|k| to[k] + approach * axis[k])
}

/// The clearance of `solid` above the table top (mm; negative: how far it is inside).
fn above_table(solid: &PreparedSolid, table: f64) -> f64 {
    lowest_point(solid)[2] - table
}

/// The clearances of the scene that [`screen`] and the robustness generator judge: at the
/// start every two objects (the later one measured against the earlier), each object against
/// the table top and the torso; at each destination (and approach point) the object carried
/// there against every other object where the sequence has put it then, the table and the
/// torso. Two objects whose bounding spheres are at least `within` mm apart are left out
/// (their clearance is at least that), so that a crowded scene costs little.
pub fn gaps(sc: &Scenario, within: f64) -> Vec<Gap> {
    let robot = &sc.robot;
    let torso = TorsoSection(&robot.torso);
    let mut out = Vec::new();
    let measure = |out: &mut Vec<Gap>,
                   moment: Moment,
                   obj: &SceneObject,
                   others: &mut dyn Iterator<Item = &SceneObject>,
                   support: &Option<String>| {
        let s = obj.shape.prepared();
        let r = obj.shape.kind.bounding_radius();
        for o in others {
            let apart = dist(obj.shape.centre, o.shape.centre) - r - o.shape.kind.bounding_radius();
            if apart >= within {
                continue;
            }
            let sep = clearance(&s, &o.shape.prepared());
            out.push(Gap {
                moment,
                object: obj.name.clone(),
                solid: obj.shape.clone(),
                other: Other::Object(o.name.clone()),
                other_solid: Some(o.shape.clone()),
                clearance: sep.clearance,
                overlap: sep.overlap,
                support: support.clone(),
            });
        }
        out.push(Gap {
            moment,
            object: obj.name.clone(),
            solid: obj.shape.clone(),
            other: Other::Table,
            other_solid: None,
            clearance: above_table(&s, robot.table_height),
            overlap: above_table(&s, robot.table_height) < 0.0,
            support: support.clone(),
        });
        let torso_sep = clearance(&Shadow(&s), &torso);
        out.push(Gap {
            moment,
            object: obj.name.clone(),
            solid: obj.shape.clone(),
            other: Other::Torso,
            other_solid: None,
            clearance: torso_sep.clearance,
            overlap: torso_sep.overlap,
            support: support.clone(),
        });
    };
    for (j, o) in sc.objects.iter().enumerate() {
        measure(
            &mut out,
            Moment::Start,
            o,
            &mut sc.objects[..j].iter(),
            &None,
        );
    }
    for (k, (m, st)) in sc.movements.iter().zip(states(sc)).enumerate() {
        for (object, to, moment, support) in destinations(k, &m.kind) {
            let Some(i) = st.find(&object) else { continue };
            let mut at = st.objects[i].clone();
            at.shape.centre = to;
            let list: Vec<&SceneObject> = st.objects.iter().filter(|o| o.name != object).collect();
            measure(&mut out, moment, &at, &mut list.iter().copied(), &support);
            if let MovementKind::TransportPlace { approach, .. } = &m.kind {
                let mut behind = st.objects[i].clone();
                behind.shape.centre = approach_point(&behind, to, *approach);
                measure(
                    &mut out,
                    Moment::Approach(k),
                    &behind,
                    &mut list.iter().copied(),
                    &None,
                );
            }
        }
    }
    out
}

/// A refusal: the field and the message, as [`super::ScenarioError::Invalid`] gives them.
pub type Refusal = (String, String);

fn fmt_point(p: [f64; 3]) -> String {
    format!("[{:.1}, {:.1}, {:.1}]", p[0], p[1], p[2])
}

/// A direction in words: `up (+z)`, `+x`, or its components.
fn fmt_direction(u: [f64; 3]) -> String {
    let names = ["x", "y", "z"];
    for (k, name) in names.iter().enumerate() {
        for sign in [1.0, -1.0] {
            if (u[k] - sign).abs() < 1e-9 {
                let s = if sign > 0.0 { '+' } else { '-' };
                return match (k, sign > 0.0) {
                    (2, true) => "up (+z)".into(),
                    (2, false) => "down (-z)".into(),
                    _ => format!("along {s}{name}"),
                };
            }
        }
    }
    format!("along ({:.3}, {:.3}, {:.3})", u[0], u[1], u[2])
}

/// How far `a` is inside `b` (both overlapping) and which way out: the shortest separating
/// translation found (`robot_model::convex::escape`).
fn way_out(a: &Solid, b: &Solid) -> (f64, [f64; 3]) {
    let (pa, pb) = (a.prepared(), b.prepared());
    let e = escape(&pa, &pb, &solid_directions(&pa, &pb), false);
    (e.depth, e.direction)
}

fn way_out_of_torso(a: &Solid, robot: &Robot) -> (f64, [f64; 3]) {
    let pa = a.prepared();
    let c = robot.torso.centre;
    let between = [pa.centre[0] - c[0], pa.centre[1] - c[1], 0.0];
    let e = escape(&Shadow(&pa), &TorsoSection(&robot.torso), &[between], true);
    (e.depth, e.direction)
}

/// The movement as messages name it: ``movement 2 (`carry it`)``.
fn movement_name(sc: &Scenario, k: usize) -> String {
    format!("movement {} (`{}`)", k + 1, sc.movements[k].name)
}

/// The refusal of one gap that the scene cannot have, if it is one.
fn refusal(sc: &Scenario, g: &Gap) -> Option<Refusal> {
    let robot = &sc.robot;
    let name = &g.object;
    let index_of = |n: &str| sc.objects.iter().position(|o| o.name == n).unwrap_or(0);
    let (field, place) = match g.moment {
        Moment::Start => (
            format!("objects[{}].centre", index_of(name)),
            format!("object `{name}`"),
        ),
        Moment::To(k) => (
            format!("movements[{k}].to"),
            format!(
                "{}: object `{name}` at its destination `to` {}",
                movement_name(sc, k),
                fmt_point(g.solid.centre)
            ),
        ),
        Moment::Approach(k) => (
            format!("movements[{k}].approach"),
            format!(
                "{}: object `{name}` at its approach point {} (`approach` mm behind `to`)",
                movement_name(sc, k),
                fmt_point(g.solid.centre)
            ),
        ),
    };
    let move_what = match g.moment {
        Moment::Start => format!("move `{name}`"),
        Moment::To(_) => "move `to`".to_string(),
        Moment::Approach(_) => "move the approach point (by `approach` or `to`)".to_string(),
    };
    let tolerance = format!("objects may touch, within {TOUCHING} mm");
    match &g.other {
        Other::Object(b) => {
            let other = g.other_solid.as_ref()?;
            // Where GJK finds them apart they are (its clearance is a lower bound); where it
            // finds them overlapping, the shortest way out found says by how much.
            if g.overlap {
                let (depth, dir) = way_out(&g.solid, other);
                if depth > TOUCHING {
                    if g.against_support() {
                        // A placed object stands on its support; it may not sink into it.
                        let top = super::semantics::solid_top(other);
                        let low = lowest_point(&g.solid.prepared())[2];
                        return Some((
                            field,
                            format!(
                                "{place} goes {depth:.1} mm into its support `{b}` (the shortest way out is {depth:.1} mm {}): to stand on `{b}`, whose top is at z = {top:.1} mm, raise `to` by {:.1} mm",
                                fmt_direction(dir),
                                top - low
                            ),
                        ));
                    }
                    // At the start either may move: the one that goes up or sideways (moving
                    // the other down would put it into what it stands on).
                    let (field, place, move_what, moved_centre, dir, b) =
                        if g.moment == Moment::Start && dir[2] < -1e-9 {
                            (
                                format!("objects[{}].centre", index_of(b)),
                                format!("object `{b}`"),
                                format!("move `{b}`"),
                                other.centre,
                                dir.map(|x| -x),
                                name,
                            )
                        } else {
                            (field, place, move_what, g.solid.centre, dir, b)
                        };
                    let hint = if dir[2] > 1.0 - 1e-9 {
                        let what = if g.moment == Moment::Start {
                            "its centre"
                        } else {
                            "`to`"
                        };
                        format!(
                            "; raised by {depth:.1} mm ({what} at z = {:.1} mm) it stands on `{b}`",
                            moved_centre[2] + depth
                        )
                    } else {
                        String::new()
                    };
                    return Some((
                        field,
                        format!(
                            "{place} overlaps object `{b}` by {depth:.1} mm: {move_what} {depth:.1} mm {} to separate them{hint} ({tolerance})",
                            fmt_direction(dir)
                        ),
                    ));
                }
            }
            // A placed object standing on an object that is not its support.
            if let (Moment::To(k), MovementKind::TransportPlace { support, .. }) =
                (g.moment, &sc.movements[g.moment_index()?].kind)
            {
                if support.as_deref() != Some(b.as_str()) && rests_on(&g.solid.prepared(), other) {
                    return Some((
                        format!("movements[{k}].support"),
                        format!(
                            "{place} stands on object `{b}`, which is not its `support` ({}): give `support = \"{b}\"` (the planner keeps the carried object away from every object but its support)",
                            support.as_deref().map_or("none given".to_string(), |s| format!("`{s}`"))
                        ),
                    ));
                }
            }
            None
        }
        Other::Table => {
            if g.clearance >= -TOUCHING {
                return None;
            }
            let depth = -g.clearance;
            let hint = match g.moment {
                Moment::Start => format!(
                    "raise it by {depth:.1} mm (its centre at z = {:.1} mm), or give `centre = [x, y]` to stand it on the table",
                    g.solid.centre[2] + depth
                ),
                Moment::To(_) => format!(
                    "raise `to` by {depth:.1} mm (z = {:.1} mm)",
                    g.solid.centre[2] + depth
                ),
                Moment::Approach(_) => move_what.clone(),
            };
            Some((
                field,
                format!(
                    "{place} reaches {depth:.1} mm into the table top (z = {} mm): {hint}",
                    robot.table_height
                ),
            ))
        }
        Other::Torso => {
            if !g.overlap {
                return None;
            }
            let (depth, dir) = way_out_of_torso(&g.solid, robot);
            if depth <= TOUCHING {
                return None;
            }
            let t = &robot.torso;
            Some((
                field,
                format!(
                    "{place} is {depth:.1} mm inside the torso (the elliptic cylinder of semi-axes {} x {} mm about ({}, {}), measured in the xy-plane): {move_what} {depth:.1} mm {} to clear it",
                    t.semi_axes[0],
                    t.semi_axes[1],
                    t.centre[0],
                    t.centre[1],
                    fmt_direction(dir)
                ),
            ))
        }
    }
}

impl Gap {
    /// The movement of a destination's gap (0-based).
    fn moment_index(&self) -> Option<usize> {
        match self.moment {
            Moment::Start => None,
            Moment::To(k) | Moment::Approach(k) => Some(k),
        }
    }
}

/// The distance from the shoulder to the palm that an arm reaches at most (mm): the sum of
/// the offsets between the origins of frames 1 (the shoulder, which joint 1 does not move)
/// to 7 (the palm), `sqrt(a_{i-1}^2 + d_i^2)` for each DH row after the first. 390 + 374 +
/// 280 = 1044 mm for ARoS.
pub fn arm_reach(robot: &Robot, arm: Arm) -> f64 {
    robot.arm(arm).dh[1..].iter().map(|l| l.a.hypot(l.d)).sum()
}

/// The shoulder of `arm` in W (the origin of frame 1).
pub fn shoulder(robot: &Robot, arm: Arm) -> [f64; 3] {
    robot.arm(arm).arm_frames(&[0.0f64; 7])[1].p
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// A grasp the arm cannot reach: the grasp point, its distance from the shoulder, the least
/// distance of the palm from the shoulder that the grip allows there, the arm's reach and
/// `d_HO`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReachMiss {
    /// The grasp point (mm).
    pub grasp: [f64; 3],
    /// The shoulder (mm).
    pub shoulder: [f64; 3],
    /// The grasp point's distance from the shoulder (mm).
    pub grasp_distance: f64,
    /// The least distance from the shoulder at which the palm can hold the grip (mm).
    pub palm_distance: f64,
    /// The arm's reach from the shoulder to the palm ([`arm_reach`], mm).
    pub reach: f64,
    /// The palm's distance from the grasp point with this grip (mm).
    pub d_ho: f64,
}

/// Whether `arm` can reach the grip `grip` on `obj` with the object's centre at `centre`, by
/// the necessary test of the module's documentation; `None` where it may (or where the grip
/// does not fit the object: the grip's own check says so).
pub fn reach_miss(
    robot: &Robot,
    arm: Arm,
    obj: &SceneObject,
    grip: Grip,
    centre: [f64; 3],
) -> Option<ReachMiss> {
    let target = grip.target(obj, centre)?;
    let theta9 = robot
        .hand
        .grip_theta_from_diameter(grip.aperture(obj)?)
        .ok()?;
    let d_ho: f64 = robot.hand.d_ho(theta9);
    let s = shoulder(robot, arm);
    let v: [f64; 3] = std::array::from_fn(|k| target.x_tar[k] - s[k]);
    let palm_distance = match target.approach {
        // z7 fixed: the palm is at X - d_HO z7.
        Some(a) => dist(std::array::from_fn(|k| target.x_tar[k] - d_ho * a[k]), s),
        // z7 anywhere across the axis: the palm on the circle of radius d_HO about X in the
        // plane across it; the nearest point of that circle to the shoulder.
        None => {
            let t = target.z_tar;
            let along = v[0] * t[0] + v[1] * t[1] + v[2] * t[2];
            let across = (0..3)
                .map(|k| (v[k] - along * t[k]).powi(2))
                .sum::<f64>()
                .sqrt();
            along.hypot(across - d_ho.abs())
        }
    };
    let reach = arm_reach(robot, arm);
    (palm_distance > reach + 1e-6).then_some(ReachMiss {
        grasp: target.x_tar,
        shoulder: s,
        grasp_distance: dist(target.x_tar, s),
        palm_distance,
        reach,
        d_ho,
    })
}

/// The message of a grasp out of reach.
fn reach_message(
    sc: &Scenario,
    k: usize,
    arm: Arm,
    object: &str,
    what: &str,
    miss: &ReachMiss,
    change: &str,
) -> String {
    let a = &sc.robot.arm(arm).dh;
    let links: Vec<String> = a[1..]
        .iter()
        .map(|l| l.a.hypot(l.d))
        .filter(|v| *v > 0.0)
        .map(|v| format!("{v:.0}"))
        .collect();
    format!(
        "{}: the {} arm cannot reach object `{object}` {what}: its grasp point {} is {:.1} mm from the {} shoulder at {}, and with this grip (the palm {:.1} mm from the grasp point) the palm would be at least {:.1} mm from the shoulder, beyond the arm's reach of {:.1} mm from shoulder to palm ({} mm, the robot's link lengths): {change} at least {:.1} mm nearer the shoulder",
        movement_name(sc, k),
        arm.key(),
        fmt_point(miss.grasp),
        miss.grasp_distance,
        arm.key(),
        fmt_point(miss.shoulder),
        miss.d_ho,
        miss.palm_distance,
        miss.reach,
        links.join(" + "),
        miss.palm_distance - miss.reach
    )
}

/// The grasps of movement `k` in state `st`, each `(arm, object, grip, centre, field, what,
/// change)`.
#[allow(clippy::type_complexity)]
fn grasps(
    sc: &Scenario,
    k: usize,
    st: &State,
) -> Vec<(Arm, usize, Grip, [f64; 3], String, &'static str, String)> {
    let m = &sc.movements[k];
    let mut out = Vec::new();
    let held = |i: usize, arm: Arm| st.grip(i, arm);
    match &m.kind {
        MovementKind::ReachToGrasp { object, grip } => {
            if let (Some(i), Some(arm)) = (st.find(object), m.arm) {
                out.push((
                    arm,
                    i,
                    *grip,
                    st.objects[i].shape.centre,
                    format!("movements[{k}].object"),
                    "where it is",
                    format!("move `{object}`"),
                ));
            }
        }
        MovementKind::ReachBoth { right, left } => {
            // A goal some hand holds already, or a hand that is not empty: the planner refuses
            // the movement for that (naming the hand), which says more than a reach would.
            let taken = |name: &str| st.find(name).is_some_and(|i| !st.holds[i].is_empty());
            let busy = |arm: Arm| st.holds.iter().any(|h| h.iter().any(|x| x.0 == arm));
            if taken(&right.object) || taken(&left.object) || busy(Arm::Right) || busy(Arm::Left) {
                return out;
            }
            for (arm, g, side) in [(Arm::Right, right, "right"), (Arm::Left, left, "left")] {
                if let Some(i) = st.find(&g.object) {
                    out.push((
                        arm,
                        i,
                        g.grip,
                        st.objects[i].shape.centre,
                        format!("movements[{k}].{side}.object"),
                        "where it is",
                        format!("move `{}`", g.object),
                    ));
                }
            }
        }
        MovementKind::Transport { object, to } => {
            if let Some(i) = st.find(object) {
                let arms: Vec<Arm> = match m.arm {
                    Some(a) => vec![a],
                    None => vec![Arm::Right, Arm::Left],
                };
                for arm in arms {
                    if let Some(g) = held(i, arm) {
                        out.push((
                            arm,
                            i,
                            g,
                            *to,
                            format!("movements[{k}].to"),
                            "at its destination `to`",
                            "bring `to`".into(),
                        ));
                    }
                }
            }
        }
        MovementKind::TransportPlace {
            object,
            to,
            approach,
            ..
        } => {
            if let (Some(i), Some(arm)) = (st.find(object), m.arm) {
                if let Some(g) = held(i, arm) {
                    out.push((
                        arm,
                        i,
                        g,
                        *to,
                        format!("movements[{k}].to"),
                        "at its destination `to`",
                        "bring `to`".into(),
                    ));
                    out.push((
                        arm,
                        i,
                        g,
                        approach_point(&st.objects[i], *to, *approach),
                        format!("movements[{k}].approach"),
                        "at its approach point (`approach` mm behind `to`)",
                        "shorten `approach` or bring `to`".into(),
                    ));
                }
            }
        }
        MovementKind::HandOver { object, to, grip } => {
            if let Some(i) = st.find(object) {
                if let [(giver, g)] = st.holds[i].as_slice() {
                    for (arm, grip) in [(*giver, *g), (other_arm(*giver), *grip)] {
                        out.push((
                            arm,
                            i,
                            grip,
                            *to,
                            format!("movements[{k}].to"),
                            "at the hand-over point `to`",
                            "bring `to`".into(),
                        ));
                    }
                }
            }
        }
        MovementKind::ReturnHome => {}
    }
    out
}

/// A destination point inside an object of the scene or the torso: its refusal.
fn point_inside(sc: &Scenario, k: usize, st: &State) -> Option<Refusal> {
    for (object, to, _, _) in destinations(k, &sc.movements[k].kind) {
        for o in st.objects.iter().filter(|o| o.name != object) {
            let sd = o.shape.signed_distance(to);
            if sd < -TOUCHING {
                let what = if matches!(sc.movements[k].kind, MovementKind::HandOver { .. }) {
                    "the hand-over point"
                } else {
                    "the destination"
                };
                return Some((
                    format!("movements[{k}].to"),
                    format!(
                        "{}: {what} `to` {}, where the centre of `{object}` is to be, lies {:.1} mm inside object `{}`: move `to` out of `{}`",
                        movement_name(sc, k),
                        fmt_point(to),
                        -sd,
                        o.name,
                        o.name
                    ),
                ));
            }
        }
        let torso = robot_model::rest::torso_clearance(&sc.robot.torso, to, 0.0);
        if torso < -TOUCHING {
            return Some((
                format!("movements[{k}].to"),
                format!(
                    "{}: the destination `to` {}, where the centre of `{object}` is to be, lies {:.1} mm inside the torso: move `to` out of it",
                    movement_name(sc, k),
                    fmt_point(to),
                    -torso
                ),
            ));
        }
    }
    None
}

/// Refuses a scene that no plan can serve (the module's documentation), the first fault in
/// the order of the sequence: the scene at the start, then each movement's destination point,
/// the object there, and its grasps. Microseconds to milliseconds: no solve.
pub fn screen(sc: &Scenario) -> Result<(), Refusal> {
    let all = gaps(sc, TOUCHING);
    for g in all.iter().filter(|g| g.moment == Moment::Start) {
        if let Some(r) = refusal(sc, g) {
            return Err(r);
        }
    }
    for (k, st) in states(sc).iter().enumerate() {
        if let Some(r) = point_inside(sc, k, st) {
            return Err(r);
        }
        for g in all
            .iter()
            .filter(|g| matches!(g.moment, Moment::To(j) | Moment::Approach(j) if j == k))
        {
            if let Some(r) = refusal(sc, g) {
                return Err(r);
            }
        }
        for (arm, i, grip, centre, field, what, change) in grasps(sc, k, st) {
            let obj = &st.objects[i];
            if let Some(miss) = reach_miss(&sc.robot, arm, obj, grip, centre) {
                let mut msg = reach_message(sc, k, arm, &obj.name, what, &miss, &change);
                if matches!(sc.movements[k].kind, MovementKind::ReachToGrasp { .. })
                    && reach_miss(&sc.robot, other_arm(arm), obj, grip, centre).is_none()
                {
                    msg.push_str(&format!(
                        " (the {} arm passes this test: it could grasp it)",
                        other_arm(arm).key()
                    ));
                }
                return Err((field, msg));
            }
        }
    }
    Ok(())
}
