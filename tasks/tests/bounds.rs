//! Issue 25, items 6 to 11: a hard bound on every input and output. Files are read only when
//! they are regular files of a bounded size; outputs are written only into regular files (or
//! through a symbolic link into its target); two plans into one folder leave each other alone;
//! expressions are bounded in depth, size and work, and their integers do not overflow. Every
//! refusal exits 1 with a message naming the file, the field or the limit, and nothing here
//! may hang: each command runs under a time limit.
#![allow(clippy::unwrap_used)]

mod common;

use common::{entries, exe, stderr};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Runs `bimanual` with `args`, killed (and the test failed) if it has not ended after `secs`.
fn run_within(args: &[&str], secs: u64) -> Output {
    let mut child = Command::new(exe())
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(secs) {
            let _ = child.kill();
            let o = child.wait_with_output().unwrap();
            panic!(
                "bimanual {args:?} did not end within {secs} s; stderr: {}",
                stderr(&o)
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

/// Exit code 1, no panic; the error message.
fn refused(o: &Output) -> String {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        !e.contains("panicked") && !e.contains("internal error"),
        "{e}"
    );
    e
}

fn mkfifo(p: &Path) {
    let ok = Command::new("mkfifo").arg(p).status().unwrap();
    assert!(ok.success(), "mkfifo {}", p.display());
}

fn is_fifo(p: &Path) -> bool {
    use std::os::unix::fs::FileTypeExt;
    std::fs::symlink_metadata(p)
        .map(|m| m.file_type().is_fifo())
        .unwrap_or(false)
}

/// A one-movement scenario: the left hand reaches for a column (a plan of a few seconds).
const ONE: &str = r#"
name = "one"
[[objects]]
name = "column"
shape = "cylinder"
centre = [725.0, 750.0]
diameter = 90.0
height = 340.0

[[movements]]
name = "reach"
arm = "left"
kind = "reach_to_grasp"
object = "column"
grip = { offset = -60.0, x7 = "down" }
"#;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A synthetic plan written to `d/plan.json` (for `check` and `view`).
fn plan_file(d: &Path) -> PathBuf {
    let f = d.join("plan.json");
    tasks::files::write_json_atomic(&f, &common::plan(common::GOOD, None)).unwrap();
    f
}

// Item 8: every reader of a user file refuses a device, a FIFO, a directory and a file above
// its limit, at once, naming the file and the limit.
#[test]
fn inputs_that_are_not_regular_files_or_too_large_are_refused_at_once() {
    let d = common::scratch("bounds", "inputs");
    let fifo = d.join("fifo");
    mkfifo(&fifo);
    let one = d.join("one.toml");
    std::fs::write(&one, ONE).unwrap();
    let plan = plan_file(&d);
    for bad in ["/dev/zero", s(&fifo)] {
        let kind = if bad == "/dev/zero" {
            "it is a character device, not a regular file"
        } else {
            "it is a FIFO, not a regular file"
        };
        for args in [
            vec!["plan", bad, "--out", s(&d.join("out"))],
            vec!["check", bad],
            vec!["view", bad],
            vec!["check-terms", bad],
            vec!["compare", bad],
            vec!["regress", s(&one), "--golden", bad],
            vec!["view", s(&plan), "--scenario", bad],
        ] {
            let e = refused(&run_within(&args, 60));
            assert!(e.contains(&format!("`{bad}`")), "{args:?}: {e}");
            assert!(e.contains(kind), "{args:?}: {e}");
            assert!(!e.contains("solving"), "{args:?}: {e}");
        }
    }
    // A folder.
    let e = refused(&run_within(&["check", s(&d)], 60));
    assert!(e.contains("it is a directory, not a regular file"), "{e}");
    // Above the limits (sparse files: nothing is written to disk).
    let big = |name: &str, len: u64| {
        let p = d.join(name);
        std::fs::File::create(&p).unwrap().set_len(len).unwrap();
        p
    };
    let mib = 1u64 << 20;
    let cases = [
        (
            vec![
                "check".to_string(),
                s(&big("big.json", 64 * mib + 1)).into(),
            ],
            "above the limit of 64 MiB for a plan file",
        ),
        (
            vec!["plan".into(), s(&big("big.toml", 4 * mib + 1)).into()],
            "above the limit of 4 MiB for a scenario",
        ),
        (
            vec![
                "regress".into(),
                s(&one).into(),
                "--golden".into(),
                s(&big("big-golden.json", 65 * mib)).into(),
            ],
            "its size, 65.0 MiB (68157440 bytes), is above the limit of 64 MiB for a golden file",
        ),
    ];
    for (args, what) in cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let e = refused(&run_within(&args, 60));
        assert!(e.contains(what), "{args:?}: {e}");
        assert!(e.contains("big"), "the file is named: {e}");
    }
    // A robot file that is a FIFO, named by the scenario.
    std::fs::write(
        d.join("r.toml"),
        ONE.replace("name = \"one\"\n", "name = \"one\"\nrobot = \"fifo\"\n"),
    )
    .unwrap();
    let e = refused(&run_within(&["plan", s(&d.join("r.toml"))], 60));
    assert!(
        e.contains("fifo") && e.contains("a FIFO, not a regular file"),
        "{e}"
    );
    // Through the library: the message names the kind of file; a regular file reads.
    let e = tasks::files::read_bounded(&fifo, 10, "a test file").unwrap_err();
    assert_eq!(e.to_string(), "it is a FIFO, not a regular file");
    std::fs::write(d.join("ten.txt"), "0123456789").unwrap();
    assert_eq!(
        tasks::files::read_bounded(d.join("ten.txt"), 10, "a test file").unwrap(),
        "0123456789"
    );
    let e = tasks::files::read_bounded(d.join("ten.txt"), 9, "a test file").unwrap_err();
    assert!(
        e.to_string()
            .contains("above the limit of 9 bytes for a test file"),
        "{e}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

// Item 9: an output is never renamed over a device, a FIFO or a folder; through a symbolic
// link its target is written and the link kept.
#[test]
fn outputs_go_into_regular_files_only_and_through_symbolic_links() {
    let d = common::scratch("bounds", "outputs");
    let plan = plan_file(&d);
    let fifo = d.join("fifo.html");
    mkfifo(&fifo);
    let folder = d.join("folder.html");
    std::fs::create_dir(&folder).unwrap();
    for (out, what) in [
        (&fifo, "it is a FIFO, not a regular file"),
        (&folder, "it is a directory, not a regular file"),
    ] {
        let e = refused(&run_within(&["view", s(&plan), "--out", s(out)], 60));
        assert!(e.contains(s(out)), "{e}");
        assert!(e.contains(what), "{e}");
    }
    assert!(is_fifo(&fifo), "the FIFO is still there");
    assert!(folder.is_dir() && entries(&folder).is_empty());
    // A symbolic link to a FIFO is refused too, naming the target.
    let to_fifo = d.join("to-fifo.html");
    std::os::unix::fs::symlink(&fifo, &to_fifo).unwrap();
    let e = refused(&run_within(&["view", s(&plan), "--out", s(&to_fifo)], 60));
    assert!(
        e.contains("a symbolic link to") && e.contains("a FIFO"),
        "{e}"
    );
    assert!(is_fifo(&fifo));
    // Through a link (relative, and a chain of two) the target is written; the links stay.
    std::fs::write(d.join("target.html"), "old").unwrap();
    std::os::unix::fs::symlink("target.html", d.join("link1.html")).unwrap();
    std::os::unix::fs::symlink("link1.html", d.join("link2.html")).unwrap();
    let o = run_within(&["view", s(&plan), "--out", s(&d.join("link2.html"))], 60);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    for l in ["link1.html", "link2.html"] {
        assert!(std::fs::symlink_metadata(d.join(l))
            .unwrap()
            .file_type()
            .is_symlink());
    }
    let page = std::fs::read_to_string(d.join("target.html")).unwrap();
    assert!(page.starts_with("<!doctype html>"), "{}", &page[..40]);
    // A dangling link: its target is made.
    std::os::unix::fs::symlink("new.html", d.join("dangling.html")).unwrap();
    let o = run_within(
        &["view", s(&plan), "--out", s(&d.join("dangling.html"))],
        60,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(d.join("new.html").is_file());
    // The writer every output goes through (compare --json/--csv/--profile, regress --update,
    // plan.failed.json): the same rules.
    let e = tasks::files::write_atomic(&fifo, b"x").unwrap_err();
    assert!(e.to_string().contains("a FIFO, not a regular file"), "{e}");
    assert!(is_fifo(&fifo));
    assert!(tasks::files::write_atomic(d.join("link1.html"), b"through").is_ok());
    assert_eq!(
        std::fs::read_to_string(d.join("target.html")).unwrap(),
        "through"
    );
    // No temporary file is left anywhere.
    assert!(
        entries(&d).iter().all(|n| !n.contains(".tmp.")),
        "{:?}",
        entries(&d)
    );
    std::fs::remove_dir_all(&d).unwrap();
}

// Item 9, `plan`'s output folder: a file of the set that cannot be replaced is refused before
// anything is solved.
#[test]
fn an_output_set_file_that_is_not_a_regular_file_is_refused_before_solving() {
    let d = common::scratch("bounds", "set-fifo");
    let one = d.join("one.toml");
    std::fs::write(&one, ONE).unwrap();
    let out = d.join("out");
    std::fs::create_dir(&out).unwrap();
    mkfifo(&out.join("view.html"));
    let e = refused(&run_within(&["plan", s(&one), "--out", s(&out)], 120));
    assert!(
        e.contains("cannot be written: `view.html` in it: it is a FIFO, not a regular file"),
        "{e}"
    );
    assert!(!e.contains("solving"), "{e}");
    assert!(is_fifo(&out.join("view.html")));
    std::fs::remove_dir_all(&d).unwrap();
}

// Item 10: a second plan into the folder of a first one that is still solving leaves its
// staging folder alone; both finish, and the folder holds a whole set. A staging folder of a
// process that is gone is removed.
#[test]
fn two_plans_into_one_folder_at_once_both_succeed() {
    let d = common::scratch("bounds", "two-plans");
    let one = d.join("one.toml");
    std::fs::write(&one, ONE).unwrap();
    let out = d.join("out");
    std::fs::create_dir(&out).unwrap();
    // Left by a process that is gone (no pid is above Linux's PID_MAX_LIMIT, 2^22) and by
    // one that is running (this test).
    let dead = out.join(".bimanual-staging.99999999.0");
    let live = out.join(format!(".bimanual-staging.{}.0", std::process::id()));
    std::fs::create_dir(&dead).unwrap();
    std::fs::create_dir(&live).unwrap();
    std::fs::write(out.join(".plan.json.tmp.99999999.3"), "dead").unwrap();
    let live_tmp = out.join(format!(".plan.json.tmp.{}.3", std::process::id()));
    std::fs::write(&live_tmp, "live").unwrap();
    let spawn = || {
        Command::new(exe())
            .args(["plan", s(&one), "--out", s(&out)])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let first = spawn();
    // The second starts once the first's staging folder is there.
    let mine =
        |n: &str| n.starts_with(".bimanual-staging.") && n.contains(&format!(".{}.", first.id()));
    let start = Instant::now();
    while !entries(&out).iter().any(|n| mine(n)) {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "{:?}",
            entries(&out)
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    let second = spawn();
    let (a, b) = (
        first.wait_with_output().unwrap(),
        second.wait_with_output().unwrap(),
    );
    assert_eq!(a.status.code(), Some(0), "first: {}", stderr(&a));
    assert_eq!(b.status.code(), Some(0), "second: {}", stderr(&b));
    assert!(tasks::plan::file::read_plan(out.join("plan.json")).is_ok());
    assert!(!dead.exists(), "{:?}", entries(&out));
    assert!(!out.join(".plan.json.tmp.99999999.3").exists());
    assert!(live.is_dir() && live_tmp.is_file(), "{:?}", entries(&out));
    let staging: Vec<String> = entries(&out)
        .into_iter()
        .filter(|n| n.starts_with(".bimanual-staging.") || n.contains(".tmp."))
        .collect();
    assert_eq!(
        staging.len(),
        2,
        "only this test's own are left: {staging:?}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

/// `ONE` with a final-posture cost term `expr`.
fn with_term(expr: &str) -> String {
    format!("{ONE}\n[[costs.final]]\nname = \"t1\"\nexpr = \"{expr}\"\n")
}

// Items 6, 7 and 11, through the CLI: an expression of 1,500 terms is planned and checked (it
// overflowed the stack, exit 134); one nested 100,000 deep, a sum of 10^12 steps and range
// ends beyond 64-bit integers are refused at load, naming the term, the column and the limit.
#[test]
fn expressions_are_bounded_in_plan_and_check_terms() {
    let d = common::scratch("bounds", "expressions");
    let long = d.join("long.toml");
    let terms = vec!["sq(q(1) - q0(1))"; 1500].join(" + ");
    std::fs::write(&long, with_term(&format!("({terms}) / 1500"))).unwrap();
    for args in [
        vec!["plan", s(&long), "--out", s(&d.join("out"))],
        vec!["check-terms", s(&long)],
    ] {
        let o = run_within(&args, 300);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
    }
    let cases = [
        (
            format!("{}q(1){}", "(".repeat(100_000), ")".repeat(100_000)),
            "column 33: the expression is nested more than 32 levels deep",
        ),
        (
            "sum(i = 1..1000000, sum(j = 1..1000000, q(1)))".to_string(),
            "column 1: evaluating this takes more than 10000000 steps (2.0e12)",
        ),
        (
            "sum(i = 999999999 * 999999999 * 999999999..1, q(1))".to_string(),
            "column 9: this integer expression overflows 64-bit integers",
        ),
        (
            "sum(i = -999999999 * 999999999 * 9 - 999999999 * 999999999 * 9..1, q(1))".to_string(),
            "overflows 64-bit integers",
        ),
    ];
    let bad = d.join("bad.toml");
    for (expr, what) in cases {
        std::fs::write(&bad, with_term(&expr)).unwrap();
        for cmd in ["plan", "check-terms"] {
            let e = refused(&run_within(
                &[cmd, s(&bad), "--out", s(&d.join("out"))][..if cmd == "plan" { 4 } else { 2 }],
                60,
            ));
            assert!(
                e.starts_with(&format!(
                    "error: {}: `costs.final[0].expr`: term `t1`, ",
                    s(&bad)
                )),
                "{cmd}: {e}"
            );
            assert!(e.contains(what), "{cmd}: {what} in {e}");
            assert!(!e.contains("solving"), "{e}");
        }
    }
    std::fs::remove_dir_all(&d).unwrap();
}
