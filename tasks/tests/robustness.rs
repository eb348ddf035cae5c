//! The robustness benchmark (issue 24): the generator of variants (deterministic, valid scenes,
//! within its bounds), the categorisation of a run's outputs (on prepared outputs, named so),
//! the runner's time limit, and the CLI end to end on the real planner.
#![allow(clippy::unwrap_used)]

mod common;

use common::{exe, root, scratch, stderr, stdout};
use std::path::Path;
use std::time::Duration;
use tasks::plan::{IncompleteOut, UnsolvedOut};
use tasks::scenario::{MovementKind, Scenario};
use tasks::study::robustness::{
    categorise, generate_all, run_one, scene_problem, touching_groups, Category, Exit, FAMILIES,
    MIN_GAP_MM, N_T_CHOICES, OBJECT_SHIFT_MM, TD_RANGE, TO_SHIFT_MM,
};

fn shipped(family: &str) -> (Scenario, toml::Table) {
    let path = root().join(format!("scenarios/{family}.toml"));
    let text = std::fs::read_to_string(&path).unwrap();
    (
        Scenario::from_file(&path).unwrap(),
        toml::from_str(&text).unwrap(),
    )
}

fn to_of(kind: &MovementKind) -> Option<[f64; 3]> {
    match kind {
        MovementKind::Transport { to, .. }
        | MovementKind::HandOver { to, .. }
        | MovementKind::TransportPlace { to, .. } => Some(*to),
        _ => None,
    }
}

#[test]
fn the_generator_is_deterministic_and_the_seed_matters() {
    let a = generate_all(6, 1, None).unwrap();
    let b = generate_all(6, 1, None).unwrap();
    let c = generate_all(6, 2, None).unwrap();
    assert_eq!(a.len(), 6);
    for ((x, y), z) in a.iter().zip(&b).zip(&c) {
        assert_eq!(x.text, y.text, "{}: same seed, other text", x.name);
        assert_eq!(x.name, z.name);
        assert_ne!(x.text, z.text, "{}: another seed, the same text", x.name);
    }
    // The families are taken in turn; --only keeps to one.
    let fams: Vec<&str> = a.iter().map(|v| v.family.as_str()).collect();
    assert_eq!(&fams[..3], &[FAMILIES[0].0, FAMILIES[1].0, FAMILIES[2].0]);
    let only = generate_all(3, 1, Some("toy-vehicle-base")).unwrap();
    assert!(only.iter().all(|v| v.family == "toy-vehicle-base"));
    let e = generate_all(3, 1, Some("toy-truck")).unwrap_err();
    assert!(
        e.contains("unknown family `toy-truck`") && e.contains("toy-vehicle-both"),
        "{e}"
    );
}

#[test]
fn the_shipped_scenes_pass_the_generators_scene_test() {
    for (family, _) in FAMILIES {
        let (sc, _) = shipped(family);
        let groups: Vec<(String, usize)> = sc
            .objects
            .iter()
            .zip(touching_groups(&sc))
            .map(|(o, g)| (o.name.clone(), g))
            .collect();
        assert_eq!(scene_problem(&sc, &groups), None, "{family}");
    }
}

/// Every variant parses and validates, and differs from its shipped scenario only as the
/// generator says: objects moved in x/y by at most 150 mm (z kept; touching ones together), a
/// transport's or hand-over's `to` by at most 100 mm, a placement's with its support, at most
/// one extra object, `td` and `n_t` within their choices; everything else the same. No two
/// objects apart in the shipped scene come closer than the least gap.
#[test]
fn variants_validate_do_not_overlap_and_stay_within_the_bounds() {
    let variants = generate_all(30, 7, None).unwrap();
    let mut extras = 0;
    let mut timing = 0;
    let mut redraws = 0;
    for v in &variants {
        let sc = Scenario::from_str_at(&v.text, &v.name, None)
            .unwrap_or_else(|e| panic!("{}: {e}", v.name));
        let (orig, orig_table) = shipped(&v.family);
        let groups = touching_groups(&orig);
        redraws += v.redraws;
        assert!(v.text.starts_with("# Robustness benchmark variant"));
        assert!(v.text.contains(&format!("its generator's seed {}", v.seed)));
        for c in &v.changes {
            assert!(v.text.contains(&format!("# - {c}\n")), "{}: {c}", v.name);
        }
        // Objects: the shipped ones moved, and the extra one.
        let shift = |name: &str| {
            let a = orig.objects.iter().find(|o| o.name == name).unwrap();
            let b = sc.objects.iter().find(|o| o.name == name).unwrap();
            assert_eq!(a.shape.kind, b.shape.kind, "{}: {name}", v.name);
            assert_eq!(a.shape.euler, b.shape.euler);
            [
                b.shape.centre[0] - a.shape.centre[0],
                b.shape.centre[1] - a.shape.centre[1],
                b.shape.centre[2] - a.shape.centre[2],
            ]
        };
        for (i, o) in orig.objects.iter().enumerate() {
            let d = shift(&o.name);
            assert!(
                d[0].abs() <= OBJECT_SHIFT_MM + 1e-9 && d[1].abs() <= OBJECT_SHIFT_MM + 1e-9,
                "{}: {} moved by {d:?}",
                v.name,
                o.name
            );
            assert!(d[2].abs() < 1e-9, "{}: {} z moved", v.name, o.name);
            for (j, p) in orig.objects.iter().enumerate() {
                if groups[i] == groups[j] {
                    let e = shift(&p.name);
                    assert!((d[0] - e[0]).abs() < 1e-6 && (d[1] - e[1]).abs() < 1e-6);
                }
            }
        }
        let extra: Vec<_> = sc
            .objects
            .iter()
            .filter(|o| !orig.objects.iter().any(|p| p.name == o.name))
            .collect();
        assert!(extra.len() <= 1, "{}", v.name);
        extras += extra.len();
        for e in &extra {
            let h = e.shape.kind.half_extents();
            assert!(h.iter().all(|x| *x <= 250.0), "{}: {:?}", v.name, e.shape);
        }
        // No overlap, measured here on its own: every pair apart in the shipped scene at least
        // the least gap apart.
        let group = |name: &str| {
            orig.objects
                .iter()
                .position(|o| o.name == name)
                .map(|i| groups[i])
        };
        for (i, a) in sc.objects.iter().enumerate() {
            for b in &sc.objects[i + 1..] {
                if group(&a.name).is_some() && group(&a.name) == group(&b.name) {
                    continue;
                }
                let c = robot_model::convex::clearance(&a.shape.prepared(), &b.shape.prepared());
                assert!(
                    c.clearance >= MIN_GAP_MM - 1e-6,
                    "{}: {} and {} {:.2} mm apart",
                    v.name,
                    a.name,
                    b.name,
                    c.clearance
                );
            }
        }
        let torso = robot_model::convex::TorsoSection(&sc.robot.torso);
        for o in &sc.objects {
            let s = o.shape.prepared();
            let c = robot_model::convex::clearance(&robot_model::convex::Shadow(&s), &torso);
            assert!(
                c.clearance >= MIN_GAP_MM - 1e-6,
                "{}: {} by the torso",
                v.name,
                o.name
            );
        }
        // Movements: the same, but `to`.
        assert_eq!(sc.movements.len(), orig.movements.len());
        for (m, o) in sc.movements.iter().zip(&orig.movements) {
            assert_eq!(m.name, o.name);
            let (Some(a), Some(b)) = (to_of(&o.kind), to_of(&m.kind)) else {
                assert_eq!(m.kind, o.kind, "{}: {}", v.name, m.name);
                continue;
            };
            let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            if let MovementKind::TransportPlace { support, .. } = &o.kind {
                let s = shift(support.as_deref().unwrap());
                assert!((d[0] - s[0]).abs() < 1e-6 && (d[1] - s[1]).abs() < 1e-6 && d[2] == 0.0);
            } else {
                let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                assert!(len <= TO_SHIFT_MM + 1e-9, "{}: `to` moved {len} mm", v.name);
            }
        }
        // Settings: td and n_t only.
        let (a, b) = (&orig.settings, &sc.settings);
        if a.n_t != b.n_t || a.timing.td != b.timing.td {
            timing += 1;
        }
        assert!(b.n_t == a.n_t || N_T_CHOICES.contains(&(b.n_t as i64)));
        assert!(
            b.timing.td == a.timing.td
                || (TD_RANGE[0] - 1e-9..=TD_RANGE[1] + 0.1 + 1e-9).contains(&b.timing.td)
        );
        // Everything else as shipped (the TOML itself, less what the generator changes).
        let mut t: toml::Table = toml::from_str(&v.text).unwrap();
        let mut u = orig_table.clone();
        for x in [&mut t, &mut u] {
            for k in ["name", "objects", "movements"] {
                x.remove(k);
            }
            let s = x["settings"].as_table_mut().unwrap();
            s.remove("td");
            s.remove("n_t");
        }
        assert_eq!(t, u, "{}", v.name);
    }
    // About a third have an extra object, a few another td or n_t, some draws were rejected.
    assert!((4..=18).contains(&extras), "{extras} extra objects in 30");
    assert!((1..=18).contains(&timing), "{timing} timing changes in 30");
    assert!(redraws > 0);
}

fn write_json(p: &Path, v: &impl serde::Serialize) {
    std::fs::write(p, serde_json::to_vec(v).unwrap()).unwrap();
}

/// The categorisation alone, on outputs prepared here (a synthetic plan written as the planner
/// would): these say nothing of the planner, only of how its outputs are read.
#[test]
fn categorise_on_prepared_outputs_not_the_planner() {
    let d = scratch("robustness", "categorise");
    let dir = |n: &str| {
        let p = d.join(n);
        std::fs::create_dir_all(&p).unwrap();
        p
    };
    let plan = common::plan(common::GOOD, None);
    // Success: exit 0 and a plan.
    let ok = dir("ok");
    write_json(&ok.join("plan.json"), &plan);
    let o = categorise(Exit::Code(0), &ok, "", "");
    assert_eq!(o.category, Category::Success);
    assert_eq!(o.problems, 1);
    // Exit 0 without a plan does not fit: other.
    assert_eq!(
        categorise(Exit::Code(0), &dir("empty0"), "", "").category,
        Category::Other
    );
    // Unsolved bounce and final posture problems: plan.failed.json marked incomplete.
    for (problem, kind, cat) in [
        ("P2b", "bounce", Category::UnsolvedBounce),
        ("P1a", "final", Category::UnsolvedFinal),
    ] {
        let mut p = plan.clone();
        let mut row = common::solved(problem, kind);
        row.status = "infeasible".into();
        row.time_s = 2.5;
        p.incomplete = Some(IncompleteOut {
            mode: "stopped".into(),
            reason: format!("problem `{problem}` was not solved"),
            unsolved: vec![UnsolvedOut {
                problem: problem.into(),
                status: "infeasible".into(),
                worst_row: "torso[elbow]".into(),
                violation: 3.5,
            }],
            unfinished: vec![row],
        });
        let u = dir(problem);
        write_json(&u.join("plan.failed.json"), &p);
        let o = categorise(Exit::Code(1), &u, "", "error: no plan: ...");
        assert_eq!(o.category, cat);
        let f = o.first_unsolved.unwrap();
        assert_eq!((f.problem.as_str(), f.kind.as_str()), (problem, kind));
        assert_eq!(f.worst_row, "torso[elbow]");
        assert_eq!(f.violation, 3.5);
        assert_eq!(o.problems, 2);
        assert!((o.problems_time_s.unwrap() - 2.5).abs() < 1e-12);
    }
    // A plan that fails its check: plan.failed.json without `incomplete`.
    let fc = dir("fails-check");
    write_json(&fc.join("plan.failed.json"), &plan);
    let o = categorise(
        Exit::Code(1),
        &fc,
        "PASSED and FAILED as words\nFAILED: 2 violation(s)\n  movement 2 at t = 0.5000 s: Collision: right.palm in torso by 1.5 mm (3 samples)\n  movement 3 ...\n",
        "error: the plan fails its check",
    );
    assert_eq!(o.category, Category::FailsCheck);
    assert_eq!(
        o.detail.unwrap(),
        "FAILED: 2 violation(s); first: movement 2 at t = 0.5000 s: Collision: right.palm in torso by 1.5 mm (3 samples)"
    );
    // Exit 1 with nothing written: the scenario was refused before solving.
    let o = categorise(
        Exit::Code(1),
        &dir("scenario"),
        "",
        "error: v.toml: `movements[0].object`: unknown object",
    );
    assert_eq!(o.category, Category::ScenarioError);
    assert!(o.detail.unwrap().contains("unknown object"));
    assert_eq!(
        categorise(Exit::TimedOut, &dir("t"), "", "").category,
        Category::Timeout
    );
    assert_eq!(
        categorise(Exit::Code(2), &dir("usage"), "", "").category,
        Category::Other
    );
    assert_eq!(
        categorise(Exit::Signal, &dir("sig"), "", "").category,
        Category::Other
    );
}

/// The runner kills a command past its time limit (a stand-in command that only sleeps).
#[test]
fn the_runner_kills_a_command_past_its_time_limit() {
    let d = scratch("robustness", "kill");
    let cmd: Vec<std::ffi::OsString> = vec!["sh".into(), "-c".into(), "exec sleep 30".into()];
    let t = std::time::Instant::now();
    let (exit, wall, _, _) = run_one(
        &cmd,
        &d.join("v.toml"),
        &d.join("run"),
        Duration::from_millis(300),
    )
    .unwrap();
    assert_eq!(exit, Exit::TimedOut);
    assert!(wall < 5.0 && t.elapsed() < Duration::from_secs(5), "{wall}");
}

#[test]
fn robustness_refuses_bad_input_naming_the_option() {
    let d = scratch("robustness", "bad");
    let out = d.join("o");
    let out = out.to_str().unwrap();
    for (args, needle) in [
        (vec!["--variants", "0", "--out", out], "--variants"),
        (
            vec!["--variants", "1", "--out", out, "--only", "toy-truck"],
            "--only: unknown family `toy-truck`",
        ),
        (vec!["--variants", "1", "--out", "/dev/null/x"], "--out"),
        (
            vec!["--variants", "1", "--out", out, "--timeout", "0"],
            "--timeout",
        ),
        (
            vec!["--variants", "1", "--out", out, "--jobs", "0"],
            "--jobs",
        ),
    ] {
        let o = std::process::Command::new(exe())
            .arg("robustness")
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(
            e.contains(needle) && e.starts_with("error:"),
            "{args:?}: {e}"
        );
    }
}

/// End to end on the planner itself: two variants of the one-arm family, planned by
/// `bimanual plan` in child processes (two at once). Whatever their outcome, the records must
/// agree with what the planner wrote: a success is a plan that `bimanual check` passes, an
/// unsolved problem is in plan.failed.json.
#[test]
fn robustness_plans_variants_with_the_planner_and_writes_its_outputs() {
    let d = scratch("robustness", "e2e");
    let out = d.join("bench");
    let o = std::process::Command::new(exe())
        .args(["robustness", "--variants", "2", "--seed", "3", "--only"])
        .args(["toy-vehicle", "--timeout", "20", "--jobs", "2", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let text = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{}{text}", stderr(&o));
    assert!(text.contains("variants plan and pass check"), "{text}");
    assert!(text.contains("toy-vehicle") && text.contains("plan wall time"));
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("robustness.json")).unwrap()).unwrap();
    assert_eq!(report["schema"], "bimanual-robustness/1");
    assert_eq!(report["settings"]["variants"], 2);
    assert_eq!(report["settings"]["families"][0], "toy-vehicle");
    let records = report["variants"].as_array().unwrap();
    assert_eq!(records.len(), 2);
    let csv = std::fs::read_to_string(out.join("robustness.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    let labels: Vec<&str> = Category::ALL.iter().map(|c| c.label()).collect();
    let mut successes = 0;
    for r in records {
        let name = r["name"].as_str().unwrap();
        let cat = r["category"].as_str().unwrap();
        assert!(labels.contains(&cat), "{cat}");
        assert!(out.join("variants").join(format!("{name}.toml")).exists());
        let run = out.join("runs").join(name);
        assert!(r["wall_s"].as_f64().unwrap() > 0.0);
        match cat {
            "success" => {
                successes += 1;
                let c = std::process::Command::new(exe())
                    .arg("check")
                    .arg(run.join("plan.json"))
                    .output()
                    .unwrap();
                assert_eq!(c.status.code(), Some(0), "{name}: {}", stdout(&c));
                assert!(r["problems_time_s"].as_f64().unwrap() > 0.0);
            }
            "unsolved final posture" | "unsolved bounce posture" => {
                let f: serde_json::Value =
                    serde_json::from_slice(&std::fs::read(run.join("plan.failed.json")).unwrap())
                        .unwrap();
                assert_eq!(
                    f["incomplete"]["unsolved"][0]["problem"],
                    r["first_unsolved"]["problem"]
                );
            }
            "timeout" => assert!(r["wall_s"].as_f64().unwrap() >= 20.0),
            _ => {}
        }
    }
    let summary = &report["summary"];
    assert_eq!(summary["success"], successes);
    assert_eq!(summary["families"][0]["variants"], 2);
}
