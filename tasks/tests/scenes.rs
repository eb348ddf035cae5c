//! Issue 24, item 5: scenes refused for what they are, when the scenario is read and before
//! anything is solved (`tasks::scenario::scene`): objects overlapping (each other, the table,
//! the torso), a destination or a hand-over point inside an object, an object carried into
//! another, into its support or onto an object it does not name as its support, a grasp out of
//! the arm's reach, a grip the hand cannot make. Each refusal names the movement, the
//! object(s), the amount and what to change, and `bimanual plan` exits 1 having written
//! nothing; the amounts are computed here again from the geometry. The shipped scenes pass.
#![allow(clippy::unwrap_used)]

mod common;

use common::{root, run, scratch, stderr};
use robot_model::{Arm, Robot};
use std::time::Instant;
use tasks::scenario::{Scenario, ScenarioError};

/// A scene of the toy vehicle's parts (the column to grasp, the base plate on the table, a
/// nut) with `objects` added, the left hand's grasp of the column, then `movements`.
fn scene(objects: &str, movements: &str) -> String {
    format!(
        r#"
name = "scene"
[settings]
n_t = 20
[[objects]]
name = "column"
shape = "cylinder"
centre = [725.0, 750.0]
diameter = 90.0
height = 340.0

[[objects]]
name = "base"
shape = "box"
centre = [550.0, 25.0]
size = [500.0, 500.0, 30.0]
{objects}
[[movements]]
name = "reach"
arm = "left"
kind = "reach_to_grasp"
object = "column"
grip = {{ offset = -60.0, x7 = "down" }}
{movements}"#
    )
}

/// A box of the nut's size (100 x 87 x 40 mm) centred at `c` (`[x, y]` on the table).
fn nut(name: &str, c: &[f64]) -> String {
    let c: Vec<String> = c.iter().map(|v| format!("{v:.1}")).collect();
    format!(
        "[[objects]]\nname = \"{name}\"\nshape = \"box\"\ncentre = [{}]\nsize = [100.0, 87.0, 40.0]\n",
        c.join(", ")
    )
}

/// A one-arm transport of the column to `to` by the left hand.
fn carry(to: [f64; 3]) -> String {
    format!(
        "[[movements]]\nname = \"carry\"\narm = \"left\"\nkind = \"transport\"\nobject = \"column\"\nto = [{:.1}, {:.1}, {:.1}]\n",
        to[0], to[1], to[2]
    )
}

fn refused(text: &str) -> (String, String) {
    match Scenario::from_str_at(text, "s.toml", None) {
        Err(ScenarioError::Invalid { field, message, .. }) => (field, message),
        Err(e) => panic!("not an Invalid error: {e}"),
        Ok(_) => panic!("accepted:\n{text}"),
    }
}

fn accepted(text: &str) -> Scenario {
    Scenario::from_str_at(text, "s.toml", None).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// `bimanual plan` on `text`: exit 1, the message on stderr (returned), nothing written, and
/// the time it took (printed: the refusal's cost, before any solve).
fn plan_refuses(name: &str, text: &str) -> String {
    let d = scratch("scenes", name);
    let f = d.join(format!("{name}.toml"));
    std::fs::write(&f, text).unwrap();
    let out = d.join("out");
    let t = Instant::now();
    let o = run(&["plan", f.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let ms = t.elapsed().as_secs_f64() * 1e3;
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.starts_with("error: ") && err.contains(&format!("{name}.toml: `")),
        "{err}"
    );
    assert!(!out.exists(), "{name}: the refused plan wrote {out:?}");
    eprintln!("{name}: refused in {ms:.0} ms (the whole `bimanual plan` process)");
    std::fs::remove_dir_all(&d).unwrap();
    err
}

/// The table top and the base plate's top (mm).
fn tops() -> (f64, f64) {
    let t = Robot::aros().table_height;
    (t, t + 30.0)
}

#[test]
fn the_shipped_scenes_pass_and_nut2_stands_on_the_base_plate() {
    for entry in std::fs::read_dir(root().join("scenarios")).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "toml") {
            let sc = Scenario::from_file(&p).unwrap_or_else(|e| panic!("{e}"));
            if let (Some(nut2), Some(base)) = (
                sc.objects.iter().find(|o| o.name == "nut2"),
                sc.objects.iter().find(|o| o.name == "base"),
            ) {
                // On the plate where the plate lies on the table; on the table under its edge
                // where the plate is on its stand (toy-vehicle-base): never inside it.
                let c =
                    robot_model::convex::clearance(&nut2.shape.prepared(), &base.shape.prepared());
                assert!(c.clearance > -1e-3, "{p:?}: nut2 {c:?}");
            }
        }
    }
    // The shipped toy-vehicle scene as it was, nut2 standing on the table 30 mm into the
    // plate: refused, with the way out.
    let toy = std::fs::read_to_string(root().join("scenarios/toy-vehicle.toml")).unwrap();
    let old = toy.replace("centre = [775.0, 220.0, -550.0]", "centre = [775.0, 220.0]");
    assert_ne!(old, toy);
    let (f, m) = refused(&old);
    let (table, plate) = tops();
    let depth = plate - table;
    assert_eq!(f, "objects[5].centre");
    assert!(
        m.starts_with(&format!(
            "object `nut2` overlaps object `base` by {depth:.1} mm: move `nut2` {depth:.1} mm up (+z) to separate them; raised by {depth:.1} mm (its centre at z = {:.1} mm) it stands on `base`",
            table + 20.0 + depth
        )),
        "{m}"
    );
    plan_refuses("old-toy-vehicle", &old);
}

#[test]
fn overlapping_objects_are_refused_naming_both_and_the_depth() {
    let (table, plate) = tops();
    // A nut standing on the table 30 mm inside the plate's +x edge (x = 800): 30 mm up (or
    // 80 mm along +x) gets it out.
    let text = scene(&nut("nut", &[770.0, 100.0]), "");
    let (f, m) = refused(&text);
    assert_eq!(f, "objects[2].centre");
    let depth = plate - table;
    assert!(
        m.starts_with(&format!(
            "object `nut` overlaps object `base` by {depth:.1} mm: move `nut` {depth:.1} mm up (+z)"
        )),
        "{m}"
    );
    assert!(m.contains("objects may touch, within 0.001 mm"), "{m}");
    assert!(plan_refuses("overlap", &text).contains("overlaps object `base`"));
    // Sideways: two nuts on the table, the second 12 mm into the first along y.
    let text = scene(
        &(nut("a", &[650.0, -505.0]) + &nut("b", &[650.0, -505.0 + 87.0 - 12.0])),
        "",
    );
    let (f, m) = refused(&text);
    assert_eq!(f, "objects[3].centre");
    assert!(
        m.starts_with("object `b` overlaps object `a` by 12.0 mm: move `b` 12.0 mm along +y"),
        "{m}"
    );
    // Touching is fine: a nut standing on the plate, another against the first's side, a
    // third on the table against the plate's edge.
    let on = nut("on", &[700.0, 100.0, plate + 20.0]);
    let side = nut("side", &[700.0, 187.0, plate + 20.0]);
    let edge = nut("edge", &[850.0, -100.0]);
    accepted(&scene(&(on + &side + &edge), ""));
    // Into the table (a box given by its centre, 15 mm too low) and the torso.
    let text = scene(&nut("low", &[650.0, -505.0, table + 5.0]), "");
    let (f, m) = refused(&text);
    assert_eq!(f, "objects[2].centre");
    assert!(
        m.starts_with(&format!(
            "object `low` reaches 15.0 mm into the table top (z = {table} mm): raise it by 15.0 mm (its centre at z = {:.1} mm), or give `centre = [x, y]`",
            table + 20.0
        )),
        "{m}"
    );
    plan_refuses("into-table", &text);
    let robot = Robot::aros();
    let front = robot.torso.centre[0] + robot.torso.semi_axes[0];
    let text = scene(&nut("chest", &[front + 40.0, robot.torso.centre[1]]), "");
    let (f, m) = refused(&text);
    assert_eq!(f, "objects[2].centre");
    assert!(
        m.starts_with("object `chest` is 10.0 mm inside the torso") && m.contains("along +x"),
        "{m}"
    );
}

#[test]
fn a_destination_or_a_hand_over_point_inside_an_object_is_refused() {
    let (table, _) = tops();
    // The hand-over point (where the column's centre goes) inside a nut standing on the table.
    let text = scene(
        &nut("nut", &[400.0, 400.0]),
        &carry([400.0, 400.0, table + 25.0]),
    );
    let (f, m) = refused(&text);
    assert_eq!(f, "movements[1].to");
    assert_eq!(
        m,
        format!(
            "movement 2 (`carry`): the destination `to` [400.0, 400.0, {:.1}], where the centre of `column` is to be, lies 15.0 mm inside object `nut`: move `to` out of `nut`",
            table + 25.0
        )
    );
    plan_refuses("to-inside", &text);
    // The same with both arms: the hand-over point of a `hand_over`.
    let hand_over = format!(
        "[[movements]]\nname = \"meet\"\narm = \"both\"\nkind = \"hand_over\"\nobject = \"column\"\nto = [400.0, 400.0, {:.1}]\ngrip = {{ offset = 90.0, x7 = \"up\" }}\n",
        table + 25.0
    );
    let (f, m) = refused(&scene(&nut("nut", &[400.0, 400.0]), &hand_over));
    assert_eq!(f, "movements[1].to");
    assert!(
        m.starts_with("movement 2 (`meet`): the hand-over point `to`")
            && m.contains("inside object `nut`"),
        "{m}"
    );
    // The column carried where its lower part would be 40 mm inside the nut (its centre
    // outside): the whole solid counts.
    let to = [400.0, 400.0, table + 40.0 - 40.0 + 170.0];
    let text = scene(&nut("nut", &[400.0, 400.0]), &carry(to));
    let (f, m) = refused(&text);
    assert_eq!(f, "movements[1].to");
    assert!(
        m.starts_with(&format!(
            "movement 2 (`carry`): object `column` at its destination `to` [400.0, 400.0, {:.1}] overlaps object `nut` by 40.0 mm: move `to` 40.0 mm up (+z) to separate them",
            to[2]
        )),
        "{m}"
    );
    plan_refuses("to-overlaps", &text);
    // Into the table, and into the torso.
    let low = [400.0, 400.0, table + 150.0];
    let (f, m) = refused(&scene("", &carry(low)));
    assert_eq!(f, "movements[1].to");
    assert!(m.contains("reaches 20.0 mm into the table top"), "{m}");
    let robot = Robot::aros();
    let t = &robot.torso;
    let (f, m) = refused(&scene(
        "",
        &carry([t.centre[0] + t.semi_axes[0] + 35.0, t.centre[1], -300.0]),
    ));
    assert_eq!(f, "movements[1].to");
    assert!(m.contains("is 10.0 mm inside the torso"), "{m}");
    // Beside the nut on the table, 1 mm apart: accepted.
    let beside = [400.0 + 50.0 + 45.0 + 1.0, 400.0, table + 170.0];
    accepted(&scene(&nut("nut", &[400.0, 400.0]), &carry(beside)));
}

/// A place on the plate: the column carried there and placed, standing on `support`.
fn place(to: [f64; 3], support: Option<&str>) -> String {
    let support = support.map_or(String::new(), |s| format!("support = \"{s}\"\n"));
    format!(
        "[[movements]]\nname = \"hand it over\"\narm = \"left\"\nkind = \"transport\"\nobject = \"column\"\nto = [400.0, 150.0, -250.0]\n\
         [[movements]]\nname = \"take it\"\narm = \"right\"\nkind = \"reach_to_grasp\"\nobject = \"column\"\ngrip = {{ offset = 90.0, x7 = \"up\" }}\n\
         [[movements]]\nname = \"let go\"\narm = \"left\"\nkind = \"return_home\"\n\
         [[movements]]\nname = \"plug it\"\narm = \"right\"\nkind = \"transport_place\"\nobject = \"column\"\nto = [{:.1}, {:.1}, {:.1}]\napproach = 100.0\n{support}",
        to[0], to[1], to[2]
    )
}

#[test]
fn a_placed_object_stands_on_its_support_and_not_in_it() {
    let (_, plate) = tops();
    let on = [500.0, -125.0, plate + 170.0];
    // Standing on its support: the shipped task's place.
    accepted(&scene("", &place(on, Some("base"))));
    // 12 mm into it: refused, with the height that stands on it.
    let sunk = [on[0], on[1], on[2] - 12.0];
    let text = scene("", &place(sunk, Some("base")));
    let (f, m) = refused(&text);
    assert_eq!(f, "movements[4].to");
    assert!(
        m.starts_with(&format!(
            "movement 5 (`plug it`): object `column` at its destination `to` [500.0, -125.0, {:.1}] goes 12.0 mm into its support `base`",
            sunk[2]
        )) && m.ends_with(&format!(
            "to stand on `base`, whose top is at z = {plate:.1} mm, raise `to` by 12.0 mm"
        )),
        "{m}"
    );
    plan_refuses("sunk", &text);
    // Standing on the plate without naming it: the planner would keep the column's covering
    // spheres away from it, which no place on it allows.
    let text = scene("", &place(on, None));
    let (f, m) = refused(&text);
    assert_eq!(f, "movements[4].support");
    assert!(
        m.contains("stands on object `base`, which is not its `support` (none given): give `support = \"base\"`"),
        "{m}"
    );
    plan_refuses("no-support", &text);
    // Its approach point inside a nut standing on the plate: refused at `approach`.
    let over = nut("cap", &[on[0], on[1], plate + 20.0 + 340.0 + 60.0]);
    let text = scene(&over, &place(on, Some("base")));
    let (f, m) = refused(&text);
    assert_eq!(f, "movements[4].approach");
    assert!(
        m.contains("at its approach point") && m.contains("overlaps object `cap`"),
        "{m}"
    );
}

/// The shoulder (frame 1's origin) and the reach from it to the palm of `arm`, from the robot
/// model's frames: the origins of frames 1 to 7 over many random postures, the farthest
/// palm found (a lower bound of the reach), and the sum of the links.
fn shoulder_and_links(arm: Arm) -> ([f64; 3], f64) {
    let robot = Robot::aros();
    let m = robot.arm(arm);
    let f = m.arm_frames(&m.home()[..7]);
    let links: f64 = (1..7)
        .map(|i| {
            let (a, b) = (f[i].p, f[i + 1].p);
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
        })
        .sum();
    (f[1].p, links)
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The number after `prefix` in `m`, in mm.
fn mm_after(m: &str, prefix: &str) -> f64 {
    let at = m
        .find(prefix)
        .unwrap_or_else(|| panic!("no `{prefix}` in {m}"));
    m[at + prefix.len()..]
        .split(" mm")
        .next()
        .unwrap()
        .trim()
        .parse()
        .unwrap_or_else(|e| panic!("{e}: {m}"))
}

#[test]
fn a_grasp_out_of_reach_is_refused_with_the_distance_and_the_reach() {
    let robot = Robot::aros();
    let (table, _) = tops();
    let (s, reach) = shoulder_and_links(Arm::Left);
    assert!((reach - 1044.0).abs() < 1e-9, "{reach}");
    // The column 1.5 m in front of the left shoulder (on main: P1a not solved, a pose row).
    let text = scene("", "").replace("[725.0, 750.0]", "[1500.0, 440.0]");
    let (f, m) = refused(&text);
    assert_eq!(f, "movements[0].object");
    let grasp = [1500.0, 440.0, table + 170.0 - 60.0];
    assert!(
        m.starts_with(&format!(
            "movement 1 (`reach`): the left arm cannot reach object `column` where it is: its grasp point [1500.0, 440.0, {:.1}] is {:.1} mm from the left shoulder at [{:.1}, {:.1}, {:.1}]",
            grasp[2],
            dist(grasp, s),
            s[0],
            s[1],
            s[2]
        )),
        "{m}"
    );
    // The palm's least distance, here by sampling the palm's circle about the grasp point
    // (z7 across the column's axis, d_HO from the grip of its diameter).
    let d_ho = robot
        .hand
        .d_ho(robot.hand.grip_theta_from_diameter(90.0).unwrap());
    let palm = (0..36_000)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / 36_000.0;
            dist(
                [
                    grasp[0] - d_ho * a.cos(),
                    grasp[1] - d_ho * a.sin(),
                    grasp[2],
                ],
                s,
            )
        })
        .fold(f64::INFINITY, f64::min);
    assert!(
        (mm_after(&m, "the palm would be at least ") - palm).abs() < 0.06,
        "{palm}: {m}"
    );
    assert!(
        (mm_after(&m, "the palm ") - d_ho).abs() < 0.06,
        "{d_ho}: {m}"
    );
    assert!(
        m.contains(&format!(
            "beyond the arm's reach of {reach:.1} mm from shoulder to palm (390 + 374 + 280 mm, the robot's link lengths)"
        )),
        "{m}"
    );
    assert!((mm_after(&m, "at least ") - palm).abs() < 0.06, "{m}");
    assert!(
        m.ends_with(&format!(
            "move `column` at least {:.1} mm nearer the shoulder",
            palm - reach
        )),
        "{m}"
    );
    plan_refuses("far", &text);
    // A destination out of reach: the column carried 1.4 m out.
    let text = scene("", &carry([1400.0, 440.0, -250.0]));
    let (f, m) = refused(&text);
    assert_eq!(f, "movements[1].to");
    assert!(
        m.starts_with("movement 2 (`carry`): the left arm cannot reach object `column` at its destination `to`"),
        "{m}"
    );
    plan_refuses("far-to", &text);
    // A pinch (z7 fixed along the face's inward normal): the shipped base, on its stand, moved
    // 900 mm out; the right hand's palm would be d_HO short of the grasp point along +y.
    let base = std::fs::read_to_string(root().join("scenarios/toy-vehicle-base.toml")).unwrap();
    let far_base = base
        .replace(
            "centre = [550.0, 25.0]\nsize = [300.0",
            "centre = [1450.0, 25.0]\nsize = [300.0",
        )
        .replace(
            "centre = [550.0, 25.0, -387.0]",
            "centre = [1450.0, 25.0, -387.0]",
        );
    let (f, m) = refused(&far_base);
    assert_eq!(f, "movements[0].right.object");
    let (s_r, _) = shoulder_and_links(Arm::Right);
    let d_ho = robot
        .hand
        .d_ho(robot.hand.grip_theta_from_diameter(30.0).unwrap());
    // The -y face's centre, 40 mm inwards: 250 - 40 from the centre along -y.
    let grasp = [1450.0, 25.0 - 210.0, -387.0];
    let palm = dist([grasp[0], grasp[1] - d_ho, grasp[2]], s_r);
    assert!(
        m.starts_with("movement 1 (`both hands pinch the base's edges`): the right arm cannot reach object `base` where it is"),
        "{m}"
    );
    assert!(
        (mm_after(&m, "the palm would be at least ") - palm).abs() < 0.06,
        "{palm}: {m}"
    );
    // The right hand's reach for a column on the left, which the left arm passes.
    let right = scene("", "")
        .replace("arm = \"left\"", "arm = \"right\"")
        .replace("[725.0, 750.0]", "[400.0, 1300.0]");
    let (f, m) = refused(&right);
    assert_eq!(f, "movements[0].object");
    assert!(
        m.starts_with("movement 1 (`reach`): the right arm cannot reach object `column`")
            && m.ends_with("(the left arm passes this test: it could grasp it)"),
        "{m}"
    );
}

#[test]
fn a_grip_the_hand_cannot_make_is_refused_where_the_grip_is_read() {
    // A column wider than the hand opens: refused where the grip is read (the one place of
    // that rule, before the scene's test), naming the movement, the object and both sizes.
    let text = scene("", "").replace("diameter = 90.0", "diameter = 300.0");
    let (f, m) = refused(&text);
    assert_eq!(f, "movements[0].object");
    let open = Robot::aros().hand.aperture_from_theta(0.0);
    assert_eq!(
        m,
        format!("movement `reach` cannot grasp object `column`: its diameter 300 mm is wider than the hand opens ({open:.1} mm)")
    );
    plan_refuses("wide", &text);
}
