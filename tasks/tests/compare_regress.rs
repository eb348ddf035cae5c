//! Issue 14 through the CLI: `compare` on two solvers with its JSON, CSV and performance
//! profile; `regress` reporting every problem when one is made unsolvable and one changed;
//! `plan` writing what it knows when a problem is not solved, and `--keep-going`. Small
//! settings (N_T = 6 or 4, one start per bounce problem, the first movements only) keep it
//! quick.
#![allow(clippy::unwrap_used)]

mod common;
use common::{both as text, root, run as bimanual};

use std::path::{Path, PathBuf};

/// A fresh folder for one test.
fn dir(name: &str) -> PathBuf {
    common::scratch("compare", name)
}

/// The toy-vehicle scenario with N_T = `n_t`, one start per bounce problem, its first
/// `movements` movements, and `edit` applied to the text.
fn scenario(n_t: usize, movements: usize, edit: impl Fn(String) -> String) -> String {
    let text = std::fs::read_to_string(root().join("scenarios/toy-vehicle.toml")).unwrap();
    assert!(text.contains("n_t = 20 "));
    let text = text.replacen(
        "n_t = 20 ",
        &format!("n_t = {n_t}\nbounce_starts = 1\n#"),
        1,
    );
    let parts: Vec<&str> = text.split("[[movements]]").collect();
    assert!(parts.len() > movements);
    edit(parts[..=movements].join("[[movements]]"))
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The hand-over point of movement 2 moved 550 mm to the left and 100 mm back: P2a is another
/// problem (worse), and the right hand cannot reach the column there (P3a is not solved).
/// (700 mm up was unreachable for the right hand until the planner solved through the
/// relaxation of issue 11.)
fn unreachable_hand_over(t: String) -> String {
    assert!(t.contains("to = [400.0, 150.0, -250.0]"));
    t.replace("to = [400.0, 150.0, -250.0]", "to = [300.0, 700.0, -250.0]")
}

#[test]
fn regress_reports_every_problem_when_one_is_unsolvable_and_one_changed() {
    let d = dir("regress14");
    let ok = d.join("ok.toml");
    std::fs::write(&ok, scenario(6, 3, |t| t)).unwrap();
    let golden = d.join("ok.golden.json");
    let rec = bimanual(&["regress", s(&ok), "--golden", s(&golden), "--update"]);
    assert!(rec.status.success(), "{}", text(&rec));
    let g: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&golden).unwrap()).unwrap();
    assert_eq!(g["schema"], "bimanual-golden/2");
    let prov = &g["provenance"];
    for k in [
        "scenario_hash",
        "robot_hash",
        "solver",
        "solver_version",
        "settings",
    ] {
        assert!(!prov[k].is_null(), "{k}: {prov}");
    }
    assert_eq!(prov["settings"]["n_t"], 6);
    let names: Vec<&str> = g["problems"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["P1a", "P1b", "P2a", "P2b", "P3a", "P3b"]);

    let bad = d.join("bad.toml");
    std::fs::write(&bad, scenario(6, 3, unreachable_hand_over)).unwrap();
    let out = bimanual(&["regress", s(&bad), "--golden", s(&golden)]);
    let all = text(&out);
    assert_eq!(out.status.code(), Some(1), "{all}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = |name: &str| {
        stdout
            .lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("no line for {name}: {all}"))
            .to_string()
    };
    // Every problem is reported, each with its verdict.
    assert!(line("P1a").ends_with("unchanged"), "{all}");
    assert!(line("P2a").ends_with("REGRESSED"), "{all}");
    assert!(line("P3a").ends_with("UNSOLVED"), "{all}");
    // Inherited: the inputs of the problems after P2a come from its answer.
    assert!(line("P2b").contains("after P2a"), "{all}");
    assert!(line("P3b").contains("after P2a"), "{all}");
    assert!(!line("P2a").contains("after"), "{all}");
    // The unsolved problem's worst row; the provenance says the scenario changed.
    assert!(
        all.contains("worst row at the best point found: pose["),
        "{all}"
    );
    assert!(all.contains("provenance: scenario file"), "{all}");
    assert!(all.contains("6 problems:"), "{all}");
    assert!(all.contains("1 unsolved"), "{all}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn plan_writes_what_it_knows_and_keep_going_plans_the_rest() {
    let d = dir("plan14");
    let bad = d.join("bad.toml");
    std::fs::write(&bad, scenario(6, 3, unreachable_hand_over)).unwrap();
    let out = d.join("out");
    let read = |f: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(f).unwrap()).unwrap()
    };
    let run = bimanual(&["plan", s(&bad), "--out", s(&out)]);
    assert_eq!(run.status.code(), Some(1), "{}", text(&run));
    assert!(text(&run).contains("P3a"), "{}", text(&run));
    // What is known goes beside the output set, which it does not replace.
    let failed = out.join("plan.failed.json");
    assert!(!out.join("plan.json").exists());
    let p = read(&failed);
    let inc = &p["incomplete"];
    assert_eq!(inc["mode"], "stopped", "{inc}");
    assert_eq!(p["movements"].as_array().unwrap().len(), 2);
    assert_eq!(inc["unsolved"][0]["problem"], "P3a");
    assert_eq!(inc["unfinished"][0]["name"], "P3a");
    assert!(inc["unsolved"][0]["violation"].as_f64().unwrap() > 1e-6);
    // The problems already solved are in the table, with their answers.
    assert_eq!(p["movements"][0]["problems"][0]["name"], "P1a");
    assert_eq!(
        p["movements"][0]["problems"][0]["x"]
            .as_array()
            .unwrap()
            .len(),
        7
    );
    // No plan is claimed valid.
    let check = bimanual(&["check", s(&failed)]);
    assert_eq!(check.status.code(), Some(1), "{}", text(&check));
    assert!(text(&check).contains("not a plan"), "{}", text(&check));

    let run = bimanual(&["plan", s(&bad), "--out", s(&out), "--keep-going"]);
    assert_eq!(run.status.code(), Some(1), "{}", text(&run));
    let p = read(&failed);
    assert_eq!(p["incomplete"]["mode"], "kept_going");
    assert_eq!(p["movements"].as_array().unwrap().len(), 3);
    assert_eq!(p["movements"][2]["problems"][1]["name"], "P3b");
    assert!(text(&run).contains("not a plan"), "{}", text(&run));
    let check = bimanual(&["check", s(&failed)]);
    assert_eq!(check.status.code(), Some(1), "{}", text(&check));
    assert!(text(&check).contains("not a plan"), "{}", text(&check));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn compare_on_two_solvers_reports_every_row_and_writes_json_csv_and_profile() {
    let d = dir("compare14");
    let sc = d.join("one.toml");
    // N_T = 6: at 4 and 5 the margins between samples (issue 11, section 3) leave Ipopt's
    // answer to P1b at a KKT residual of 2e-6 to 5e-6, not verified.
    std::fs::write(&sc, scenario(6, 1, |t| t)).unwrap();
    let (json, csv, svg) = (d.join("c.json"), d.join("c.csv"), d.join("c.svg"));
    let out = bimanual(&[
        "compare",
        s(&sc),
        "--solvers",
        "sqp,ipopt",
        "--json",
        s(&json),
        "--csv",
        s(&csv),
        "--profile",
        s(&svg),
    ]);
    let all = text(&out);
    assert!(out.status.success(), "{all}");
    assert!(all.contains("from the same start"), "{all}");
    let rep: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(rep["schema"], "bimanual-compare/1");
    let rows = rep["rows"].as_array().unwrap();
    let pairs: Vec<(String, String)> = rows
        .iter()
        .map(|r| {
            (
                r["problem"].as_str().unwrap().to_string(),
                r["solver"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    let want: Vec<(String, String)> = [
        ("P1a", "sqp"),
        ("P1a", "ipopt"),
        ("P1b", "sqp"),
        ("P1b", "ipopt"),
    ]
    .iter()
    .map(|(a, b)| (a.to_string(), b.to_string()))
    .collect();
    assert_eq!(pairs, want);
    for r in rows {
        assert_eq!(r["solved"], true, "{r}");
        assert!(!r["terms"].as_array().unwrap().is_empty(), "{r}");
        assert!(r["time_ratio"].as_f64().unwrap() >= 1.0, "{r}");
        assert!(r["dx_best"].as_f64().unwrap() >= 0.0, "{r}");
    }
    // The distance is from the best answer: zero for the row that has it.
    for p in ["P1a", "P1b"] {
        assert!(
            rows.iter()
                .any(|r| r["problem"] == p && r["dx_best"].as_f64() == Some(0.0)),
            "{p}"
        );
    }
    // Each row is printed as it is known, then the problem's summary.
    let stdout = String::from_utf8_lossy(&out.stdout);
    let at = |s: &str| stdout.find(s).unwrap_or_else(|| panic!("{s}: {all}"));
    assert!(at("P1a      ipopt") < at("  P1a: best") && at("  P1a: best") < at("P1b      sqp"));
    let probs = rep["problems"].as_array().unwrap();
    assert_eq!(probs.len(), 2);
    assert_eq!(probs[0]["distances"][0]["a"], "sqp");
    assert!(!probs[0]["best_by"].as_array().unwrap().is_empty());
    let summary = rep["summary"].as_array().unwrap();
    assert_eq!(summary.len(), 2);
    assert!(summary.iter().all(|s| s["solved"] == 2), "{rep}");
    // The profile reaches 1 for each solver (both solved everything).
    for (name, steps) in rep["profile"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (&p[0], &p[1]))
    {
        let last = steps.as_array().unwrap().last().unwrap();
        assert_eq!(last[1].as_f64(), Some(1.0), "{name}: {steps}");
    }
    let csv = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(csv.lines().count(), 5, "{csv}");
    assert!(
        csv.lines().nth(1).unwrap().starts_with("P1a,final,7,"),
        "{csv}"
    );
    let svg = std::fs::read_to_string(&svg).unwrap();
    assert!(
        svg.starts_with("<svg") && svg.contains("performance profile"),
        "{svg}"
    );
    assert!(svg.contains("ipopt") && svg.contains("sqp"), "{svg}");

    // Each solver runs with its own section of the scenario: one Ipopt iteration is not
    // enough, and the row says so.
    let limited = d.join("limited.toml");
    std::fs::write(
        &limited,
        scenario(4, 1, |t| {
            t.replace(
                "[solver.options]",
                "[solver.ipopt]\nmax_iter = 1\n[solver.sqp]",
            )
        }),
    )
    .unwrap();
    let out = bimanual(&[
        "compare",
        s(&limited),
        "--solvers",
        "ipopt,sqp",
        "--problems",
        "P1a",
        "--json",
        s(&json),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    let rep: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let rows = rep["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2, "{rep}");
    assert_eq!(rows[0]["status"], "max-iterations", "{rep}");
    assert_eq!(rows[0]["solved"], false);
    assert_eq!(rows[1]["solved"], true);
    assert_eq!(rep["summary"][0]["solved"], 0);
    // Several starts of each bounce problem, the same for every solver; or each solver
    // planning its own sequence.
    let out = bimanual(&[
        "compare",
        s(&sc),
        "--solvers",
        "sqp",
        "--problems",
        "P1b",
        "--starts",
        "2",
        "--json",
        s(&json),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    let rep: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert!(
        rep["starts"].as_str().unwrap().contains("same 2 starts"),
        "{rep}"
    );
    assert_eq!(rep["rows"].as_array().unwrap().len(), 1, "{rep}");
    let out = bimanual(&[
        "compare",
        s(&sc),
        "--solvers",
        "sqp,ipopt",
        "--own-sequences",
        "--json",
        s(&json),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    assert!(text(&out).contains("each solver plans the sequence itself"));
    let rep: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let pairs: Vec<(&str, &str)> = rep["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            (
                r["problem"].as_str().unwrap(),
                r["solver"].as_str().unwrap(),
            )
        })
        .collect();
    assert_eq!(
        pairs,
        [
            ("P1a", "sqp"),
            ("P1a", "ipopt"),
            ("P1b", "sqp"),
            ("P1b", "ipopt")
        ],
        "{rep}"
    );
    assert_eq!(rep["problems"].as_array().unwrap().len(), 2, "{rep}");
    // A problem the sequence does not have is an error naming those it has.
    let out = bimanual(&[
        "compare",
        s(&limited),
        "--solvers",
        "sqp",
        "--problems",
        "P9z",
    ]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    assert!(
        text(&out)
            .contains("no problem P9z in the sequence of `toy-vehicle` (its problems: P1a, P1b)"),
        "{}",
        text(&out)
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn provenance_differences_are_named_and_another_solver_is_a_failure() {
    use tasks::scenario::Scenario;
    use tasks::study::regress::{Comparer, Golden, Provenance, Tolerances};
    let text = scenario(6, 1, |t| t);
    let sc = Scenario::from_str_at(&text, "a.toml", None).unwrap();
    let other = text.replace("bounce_starts = 1", "bounce_starts = 2");
    let sc2 = Scenario::from_str_at(&other, "b.toml", None).unwrap();
    let a = Provenance::of(&sc, &text, "sqp");
    // Comments and spacing do not change the scenario's fingerprint; content does.
    let commented = format!("# a comment\n{text}");
    assert_eq!(a, Provenance::of(&sc, &commented, "sqp"));
    let b = Provenance::of(&sc2, &other, "sqp");
    let d = a.differences(&b);
    assert!(d.iter().any(|l| l.starts_with("scenario file")), "{d:?}");
    assert!(
        d.iter()
            .any(|l| l == "setting `bounce_starts`: recorded 1, now 2"),
        "{d:?}"
    );
    assert_eq!(d.len(), 2, "{d:?}");
    let plan = tasks::plan::Plan {
        schema: tasks::plan::SCHEMA.into(),
        scenario: sc.name.clone(),
        scenario_file: String::new(),
        scenario_sha256: String::new(),
        robot: "builtin:aros".into(),
        robot_sha256: String::new(),
        table_height: 0.0,
        solver: "sqp".into(),
        settings: tasks::plan::SettingsOut {
            td: 1.0,
            tb: 0.5,
            n_t: 6,
            pose_mode: "equality".into(),
            obstacle_clearance: 5.0,
            target_clearance: vec![],
            limit_margin: 0.0,
            sample_margin: 0.0,
        },
        scene: vec![],
        movements: vec![],
        incomplete: None,
    };
    let g = Golden::of(&plan, Tolerances::default()).with_provenance(a);
    let c = Comparer::new(&g, &sc.name, "sqp", Some(&b));
    assert_eq!(c.provenance(), d.as_slice());
    let r = c.finish();
    assert!(r.passed(), "{r}");
    // Another solver than the record's is a failure, not only a difference.
    let c = Comparer::new(
        &g,
        &sc.name,
        "ipopt",
        Some(&Provenance::of(&sc, &text, "ipopt")),
    );
    assert!(c.provenance().iter().any(|l| l.starts_with("solver:")));
    let r = c.finish();
    assert!(!r.passed(), "{r}");
    assert!(
        r.failures[0].contains("`ipopt` against a record made with `sqp`"),
        "{r}"
    );
}

/// Issue 13, item 6: every term and family of every problem, exact derivatives against central
/// differences at the problem's start, with an expression term among them.
#[test]
fn check_terms_checks_every_term_and_family_of_every_problem() {
    let d = dir("terms13");
    let sc = d.join("terms.toml");
    std::fs::write(
        &sc,
        scenario(4, 1, |t| {
            format!(
                "{t}\n[[costs.bounce]]\nname = \"low elbows\"\nweight = 0.5\nexpr = \"mean(t, z(elbow, t) - z(shoulder, t)) / 1000\"\n"
            )
        }),
    )
    .unwrap();
    let out = bimanual(&["check-terms", s(&sc)]);
    let all = text(&out);
    assert!(out.status.success(), "{all}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = stdout
        .lines()
        .filter(|l| l.starts_with("P1a ") || l.starts_with("P1b "))
        .collect();
    for (p, name) in [
        ("P1a", "joint_displacement"),
        ("P1a", "pose"),
        ("P1b", "joint_displacement"),
        ("P1b", "low_elbows"),
        ("P1b", "collisions"),
        ("P1b", "target_clearance"),
    ] {
        assert!(
            lines
                .iter()
                .any(|l| l.split_whitespace().take(2).eq([p, name])),
            "{p} {name}: {all}"
        );
    }
    assert!(lines.iter().all(|l| l.ends_with(" ok")), "{all}");
    assert!(
        all.contains("every term and family of 2 problem(s) passes"),
        "{all}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

/// The finding of 2026-12-16: `check-terms` on the whole toy-vehicle scenario (N_T = 20, every
/// start, every movement) passes for every problem. P2a starts at the column's grasp posture,
/// where the carried column's covering spheres lie exactly on the plane of nut2's face
/// (x = 725 mm: the column's centre, nut2's centre less its half-size 50 mm), the border
/// between the regions nearest to nut2's edge and to its corners: the exact distance is
/// continuously differentiable there but its second derivative jumps, so central
/// differences straddle a kink; the check says so (one-sided differences agree with the exact
/// derivative) instead of failing. About 7 s in the dev profile on the 2-core machine.
#[test]
fn check_terms_passes_on_the_whole_toy_vehicle_scenario() {
    let sc = root().join("scenarios/toy-vehicle.toml");
    let out = bimanual(&["check-terms", s(&sc)]);
    let all = text(&out);
    assert!(out.status.success(), "{all}");
    assert!(
        all.contains("every term and family of 10 problem(s) passes"),
        "{all}"
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let rows: Vec<&str> = stdout.lines().filter(|l| l.starts_with('P')).collect();
    for p in [
        "P1a", "P1b", "P2a", "P2b", "P3a", "P3b", "P4b", "P5a_1", "P5a_2", "P5b",
    ] {
        let mine: Vec<&&str> = rows
            .iter()
            .filter(|l| l.split_whitespace().next() == Some(p))
            .collect();
        assert!(mine.len() >= 3, "{p}: {all}");
        assert!(
            mine.iter()
                .all(|l| l.ends_with(" ok") || l.contains(" ok at a kink (")),
            "{p}: {all}"
        );
    }
    // The kink of P2a is reported as one, with the differences on each side.
    let p2a = rows
        .iter()
        .find(|l| l.split_whitespace().take(2).eq(["P2a", "collisions"]))
        .unwrap();
    assert!(p2a.contains("ok at a kink ("), "{all}");
    assert!(
        all.contains("entries at a kink: central differences straddle it, one-sided ones agree"),
        "{all}"
    );
}
