//! The crate's layout (issue 23): each stage of the data flow imports only the stages it is
//! allowed to, and the allowed imports form no circle. Read from the sources themselves, so a
//! new `use crate::...` that crosses a boundary fails here, with the file and the line.
#![allow(clippy::unwrap_used)]

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The stages in order and what each may use (the README's "The planner crate's layout").
const STAGES: &[(&str, &[&str])] = &[
    ("files", &[]),
    ("plan", &["files"]),
    ("motion", &[]),
    ("error", &[]),
    ("terms", &["motion", "error"]),
    ("scenario", &["files", "motion", "terms", "error"]),
    ("verify", &["files", "plan", "motion", "scenario"]),
    (
        "planner",
        &["files", "plan", "motion", "terms", "scenario", "error"],
    ),
    ("report", &["files", "plan", "motion", "verify"]),
    (
        "study",
        &[
            "files", "plan", "motion", "error", "terms", "scenario", "verify", "planner", "report",
        ],
    ),
];

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The stage a source file belongs to: its folder under `src`, or its own name at the top.
fn stage_of(file: &Path) -> Option<String> {
    let rel = file.strip_prefix(src()).unwrap();
    let first = rel
        .components()
        .next()?
        .as_os_str()
        .to_string_lossy()
        .into_owned();
    match first.as_str() {
        "lib.rs" | "bin" => None,
        f => Some(f.trim_end_matches(".rs").to_string()),
    }
}

/// The stages a line names through `crate::...`, including those of a `use crate::{a, b}`
/// group (`crate::PlanError` is the error stage's re-export).
fn named_stages(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut group: Option<usize> = None; // line where an open `use crate::{` began
    for (i, line) in text.lines().enumerate() {
        let code = line.split("//").next().unwrap_or("");
        let mut rest = code;
        while let Some(k) = rest.find("crate::") {
            let after = &rest[k + "crate::".len()..];
            if let Some(body) = after.strip_prefix('{') {
                group = Some(i);
                rest = body;
                continue;
            }
            let name: String = after
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            out.push((i + 1, name));
            rest = &after[1.min(after.len())..];
        }
        if let Some(g) = group {
            let body = if g == i {
                code.split("crate::{").nth(1).unwrap_or("")
            } else {
                code
            };
            for item in body.split(',') {
                let name: String = item
                    .trim()
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                if !name.is_empty() {
                    out.push((i + 1, name));
                }
            }
            if code.contains('}') {
                group = None;
            }
        }
    }
    out.into_iter()
        .map(|(l, n)| (l, if n == "PlanError" { "error".into() } else { n }))
        .collect()
}

#[test]
fn each_stage_imports_only_the_stages_before_it() {
    let allowed: BTreeMap<&str, BTreeSet<&str>> = STAGES
        .iter()
        .map(|(s, deps)| (*s, deps.iter().copied().collect()))
        .collect();
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    let mut wrong = Vec::new();
    let mut seen = BTreeSet::new();
    for f in &files {
        let Some(stage) = stage_of(f) else { continue };
        let Some(ok) = allowed.get(stage.as_str()) else {
            wrong.push(format!(
                "{}: stage `{stage}` is not in the layout",
                f.display()
            ));
            continue;
        };
        seen.insert(stage.clone());
        for (line, to) in named_stages(&std::fs::read_to_string(f).unwrap()) {
            if to == stage || !allowed.contains_key(to.as_str()) {
                continue; // the stage itself, or an item of lib.rs
            }
            if !ok.contains(to.as_str()) {
                wrong.push(format!(
                    "{}:{line}: stage `{stage}` uses `{to}`, which it may not (allowed: {ok:?})",
                    f.display()
                ));
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    let listed: BTreeSet<String> = STAGES.iter().map(|(s, _)| s.to_string()).collect();
    assert_eq!(seen, listed, "every stage of the layout has its sources");
}

#[test]
fn the_allowed_imports_form_no_circle() {
    // Each stage may use only stages listed before it: then no circle is possible.
    for (i, (stage, deps)) in STAGES.iter().enumerate() {
        for d in *deps {
            let j = STAGES.iter().position(|(s, _)| s == d).unwrap();
            assert!(j < i, "`{stage}` uses `{d}`, listed after it");
        }
    }
}

#[test]
fn the_verifier_and_the_planner_do_not_know_each_other() {
    let deps = |s: &str| STAGES.iter().find(|(n, _)| *n == s).unwrap().1;
    assert!(!deps("verify").contains(&"planner"));
    assert!(!deps("planner").contains(&"verify"));
    assert!(!deps("report").contains(&"planner"));
}

#[test]
fn the_scanner_sees_grouped_and_inline_paths() {
    let text = "use crate::{plan::Plan,\n    verify::x};\nfn f() { crate::planner::go() } // crate::study\n";
    let found: Vec<String> = named_stages(text).into_iter().map(|(_, n)| n).collect();
    assert_eq!(found, ["plan", "verify", "planner"]);
}
