//! The plan viewer (issue 15): the page's data against the plan and the checker, the CLI's
//! errors, and the page in a real browser, headless Debian `chromium` with the network off
//! (`scripts/setup-browser.sh`, run by `scripts/test.sh`, installs it; a missing browser fails
//! these tests, it does not skip them).
//!
//! The browser tests read the state the page exposes (`<pre id="view-state">` from
//! `--dump-dom`; with `#log=1` the same JSON on the console, which headless Chromium writes to
//! its log, for the state at the moment of a screenshot): no error, one mesh per object and per
//! sphere, the sequence's duration and frame count. Two screenshots, at t = 0 and in the middle
//! of the first movement, must differ where the moving arm is and nearly nowhere else, and the
//! moving arm's colour must appear where the plan's hand position projects through the page's
//! camera. They are written to `target/tmp/view/` (and copied to `$VIEW_SCREENSHOTS` when set:
//! `VIEW_SCREENSHOTS=docs cargo test -p tasks --test view` renews `docs/view-*.png`).
#![allow(clippy::unwrap_used)]

mod common;
use common::{plan_own, root};

use serde_json::Value;
use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;
use std::time::{Duration, Instant};
use tasks::plan::Plan;
use tasks::report::view::{
    render_html, view_data, Shapes, THREE_BUNDLE, THREE_LICENSE, THREE_VERSION,
};
use tasks::scenario::Scenario;

fn out_dir(sub: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("view")
        .join(sub);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A planned scenario: the plan, its plan.json and its view.html (written by the library
/// functions `bimanual plan` uses).
struct Planned {
    plan: Plan,
    page: PathBuf,
}

fn plan_scenario(name: &str, scenario: &Path) -> Planned {
    let sc = Scenario::from_file(scenario).unwrap();
    let p = plan_own(&sc).unwrap();
    let dir = out_dir(name);
    let plan_file = dir.join("plan.json");
    tasks::files::write_json_atomic(&plan_file, &p).unwrap();
    let page = dir.join("view.html");
    let label = format!("{name}/plan.json");
    tasks::report::view::write_view(&p, &sc.robot, &label, Some(scenario), &page).unwrap();
    Planned { plan: p, page }
}

/// The paper's task (5 movements, 9 objects, N_T = 20).
fn toy() -> &'static Planned {
    static P: OnceLock<Planned> = OnceLock::new();
    P.get_or_init(|| plan_scenario("toy", &root().join("scenarios/toy-vehicle.toml")))
}

/// Another plan: 2 movements, 3 objects (one of each shape), N_T = 8.
fn small() -> &'static Planned {
    static P: OnceLock<Planned> = OnceLock::new();
    P.get_or_init(|| {
        let text = r#"
name = "small"
robot = "builtin:aros"
[settings]
n_t = 8
# A coarse N_T: before the margins between samples (issue 11, section 3) this plan needed a
# user sample_margin of 2 mm to pass `plan`'s check; now it passes with none.
[solver]
name = "sqp"
[[objects]]
name = "magenta_column"
shape = "cylinder"
centre = [725.0, 750.0]
diameter = 90.0
height = 340.0
[[objects]]
name = "nut1"
shape = "box"
centre = [650.0, -505.0]
size = [100.0, 87.0, 40.0]
[[objects]]
name = "ball"
shape = "ellipsoid"
centre = [900.0, 0.0]
semi_axes = [60.0, 60.0, 60.0]
[[movements]]
name = "reach and grasp the column (left)"
arm = "left"
kind = "reach_to_grasp"
object = "magenta_column"
grip = { offset = -60.0, x7 = "down" }
[[movements]]
name = "carry it (left)"
arm = "left"
kind = "transport"
object = "magenta_column"
to = [600.0, 600.0, -350.0]
"#;
        let file = out_dir("small").join("small.toml");
        std::fs::write(&file, text).unwrap();
        plan_scenario("small", &file)
    })
}

// ------------------------------------------------------------------------------------------
// What the plan says, computed here from plan.json's fields only.

fn plan_duration(p: &Plan) -> f64 {
    p.movements
        .iter()
        .map(|m| {
            let t0 = m
                .segments
                .iter()
                .map(|s| s.t_start)
                .fold(f64::INFINITY, f64::min);
            let t1 = m
                .segments
                .iter()
                .map(|s| s.t_start + s.td)
                .fold(f64::NEG_INFINITY, f64::max);
            t1 - t0
        })
        .sum()
}

fn plan_frames(p: &Plan) -> usize {
    p.movements.iter().map(|m| m.times.len()).sum()
}

/// Every object of the plan, with the most spheres it has in a hand.
fn plan_objects(p: &Plan) -> BTreeMap<String, usize> {
    let mut out = BTreeMap::new();
    for o in p
        .scene
        .iter()
        .chain(p.movements.iter().flat_map(|m| &m.scene))
    {
        out.entry(o.name.clone()).or_insert(0);
    }
    for m in &p.movements {
        for c in m.carried.iter().chain(m.idle_carried.iter()) {
            let e = out.entry(c.object.clone()).or_insert(0);
            *e = (*e).max(c.local_centres.len());
        }
    }
    out
}

// ------------------------------------------------------------------------------------------
// The data, without a browser.

#[test]
fn the_data_follows_the_plan_and_the_checker() {
    for planned in [toy(), small()] {
        let p = &planned.plan;
        let robot = robot_model::Robot::aros();
        let data = view_data(p, &robot, &Shapes::none(), "plan.json").unwrap();
        assert_eq!(data.frames.len(), plan_frames(p));
        assert!((data.duration - plan_duration(p)).abs() < 1e-9);
        // The moving arm's palm in the data is the plan's hand path, sample by sample.
        for (k, m) in p.movements.iter().enumerate() {
            let side = if m.arm == "right" { 0 } else { 1 };
            let mv = &data.movements[k];
            for (i, h) in m.hand_path.iter().enumerate() {
                let f = &data.frames[mv.first_frame + i];
                assert_eq!(f.m, k);
                let palm = f.arms[side].chain[7];
                for a in 0..3 {
                    assert!((palm[a] - h[a]).abs() <= 0.006, "movement {k} sample {i}");
                }
            }
        }
        // The clearance at the plan's samples is never below the checker's minimum over its
        // ten times finer samples (same rules, a subset of the samples), and comes near it.
        let report = tasks::verify::check_stated(p, &robot).unwrap();
        for (mv, mc) in data.movements.iter().zip(&report.movements) {
            let (Some(v), Some(c)) = (&mv.min_clearance, &mc.min_clearance) else {
                panic!("movement {}: no clearance", mv.index);
            };
            assert!(
                v.value >= c.clearance - 1e-6,
                "movement {}: {} < {}",
                mv.index,
                v.value,
                c.clearance
            );
            assert!(
                v.value <= c.clearance + 30.0,
                "movement {}: {} far above {}",
                mv.index,
                v.value,
                c.clearance
            );
        }
    }
}

#[test]
fn the_page_is_self_contained() {
    assert!(!THREE_BUNDLE.to_lowercase().contains("</script"));
    assert!(THREE_BUNDLE.contains(&format!("three@{THREE_VERSION}")));
    assert!(THREE_LICENSE.starts_with("The MIT License"));
    let html = std::fs::read_to_string(&toy().page).unwrap();
    assert!(html.starts_with("<!doctype html>"));
    let lower = html.to_lowercase();
    assert!(!lower.contains("<script src"), "an external script");
    assert!(!lower.contains("<link"), "an external resource");
    assert!(!lower.contains("import("), "a dynamic import");
    // The data in the page is the plan's: read it back.
    let start = html
        .find(r#"<script id="plan-data" type="application/json">"#)
        .unwrap();
    let json = &html[start..];
    let json = &json[json.find('>').unwrap() + 1..json.find("</script>").unwrap()];
    let v: Value = serde_json::from_str(json).unwrap();
    assert_eq!(
        v["frames"].as_array().unwrap().len(),
        plan_frames(&toy().plan)
    );
    assert_eq!(v["objects"][3]["name"], "magenta_column");
    assert_eq!(v["objects"][3]["shape"], "cylinder");
    assert_eq!(v["objects"][4]["shape"], "box");
}

#[test]
fn object_names_cannot_break_out_of_the_page() {
    let mut p = small().plan.clone();
    let evil = "</script><script>alert(1)</script>&<!--";
    p.scene[1].name = evil.into();
    for m in &mut p.movements {
        for o in &mut m.scene {
            if o.name == "nut1" {
                o.name = evil.into();
            }
        }
    }
    let data = view_data(&p, &robot_model::Robot::aros(), &Shapes::none(), "x").unwrap();
    let html = render_html(&data);
    assert_eq!(
        html.matches("</script>").count(),
        4,
        "only the page's own scripts end"
    );
    assert!(html.contains("\\u003c/script\\u003e"));
}

// ------------------------------------------------------------------------------------------
// The CLI.

fn bimanual(args: &[&str]) -> (i32, String, String) {
    let out = common::run(args);
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn view_writes_beside_the_plan_and_bad_input_names_the_file() {
    let dir = out_dir("cli");
    // A plan file: view.html beside it by default.
    let plan_file = dir.join("plan.json");
    tasks::files::write_json_atomic(&plan_file, &small().plan).unwrap();
    let page = dir.join("view.html");
    let _ = std::fs::remove_file(&page);
    let (code, out, err) = bimanual(&["view", plan_file.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("view.html"), "{out}");
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.contains("bimanual-view/1") && html.ends_with("</html>\n"));
    assert!(html.contains(r#""shapes_from":null"#));

    // Missing, not JSON, malformed: exit code 1, the file named, nothing written, an
    // existing page left alone.
    let out_page = dir.join("kept.html");
    std::fs::write(&out_page, "old").unwrap();
    let missing = dir.join("missing.json");
    let not_json = dir.join("not-json.json");
    std::fs::write(&not_json, "{ \"schema\": ").unwrap();
    let malformed = dir.join("malformed.json");
    let mut bad = small().plan.clone();
    bad.movements[1].left[3].truncate(9);
    tasks::files::write_json_atomic(&malformed, &bad).unwrap();
    let empty = dir.join("empty.json");
    let mut none = small().plan.clone();
    none.movements.clear();
    tasks::files::write_json_atomic(&empty, &none).unwrap();
    for (file, says) in [
        (&empty, "movements is empty"),
        (&missing, "cannot read plan file"),
        (&not_json, "line 1"),
        (&malformed, "movements[1].left[3] has 9 values, expected 11"),
    ] {
        let f = file.to_str().unwrap();
        let (code, _, err) = bimanual(&["view", f, "--out", out_page.to_str().unwrap()]);
        assert_eq!(code, 1, "{f}: {err}");
        assert!(err.contains(f), "{f}: {err}");
        assert!(err.contains(says), "{f}: {err}");
        assert_eq!(std::fs::read_to_string(&out_page).unwrap(), "old");
    }
    // `bimanual plan` writes the view with its plan, the scenario's shapes in it.
    let planned = dir.join("planned");
    let scenario = out_dir("small").join("small.toml");
    let (code, out, err) = bimanual(&[
        "plan",
        scenario.to_str().unwrap(),
        "--out",
        planned.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("view.html"), "{out}");
    let html = std::fs::read_to_string(planned.join("view.html")).unwrap();
    assert!(html.contains(r#""shapes_from":""#) && html.contains(r#""shape":"box""#));
    for e in std::fs::read_dir(&planned).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.starts_with('.'), "left behind: {name}");
    }

    // A scenario that does not match the plan.
    let other = dir.join("other.toml");
    let text = std::fs::read_to_string(out_dir("small").join("small.toml")).unwrap();
    std::fs::write(
        &other,
        text.replace("[100.0, 87.0, 40.0]", "[100.0, 87.0, 50.0]"),
    )
    .unwrap();
    let (code, _, err) = bimanual(&[
        "view",
        plan_file.to_str().unwrap(),
        "--scenario",
        other.to_str().unwrap(),
        "--out",
        out_page.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(
        err.contains("other.toml") && err.contains("`nut1`"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&out_page).unwrap(), "old");
}

// ------------------------------------------------------------------------------------------
// The browser.

fn chromium() -> PathBuf {
    if let Some(p) = std::env::var_os("CHROMIUM") {
        return PathBuf::from(p);
    }
    for c in ["/usr/bin/chromium", "/usr/bin/chromium-browser"] {
        if Path::new(c).exists() {
            return PathBuf::from(c);
        }
    }
    panic!(
        "chromium is not installed: the plan viewer's browser tests need Debian's `chromium` \
         (scripts/test.sh installs it with scripts/setup-browser.sh; or set CHROMIUM to a \
         Chromium binary)"
    );
}

/// Whether `unshare --net` works here (root, or user namespaces): the browser then runs with
/// no network at all; the proxy and resolver flags below hold it off in any case.
fn unshare_works() -> bool {
    static OK: OnceLock<bool> = OnceLock::new();
    *OK.get_or_init(|| {
        Command::new("unshare")
            .args(["--net", "true"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    })
}

/// Headless Chromium's window (the screenshot's size).
const WINDOW: (u32, u32) = (1280, 800);

struct Run {
    stdout: String,
    stderr: String,
}

/// Loads `page#hash` in a fresh headless Chromium: with `screenshot`, writes it there;
/// else dumps the DOM on stdout.
fn browse(page: &Path, hash: &str, screenshot: Option<&Path>) -> Run {
    browse_with(page, hash, screenshot, &[])
}

/// [`browse`] with more Chromium flags.
fn browse_with(page: &Path, hash: &str, screenshot: Option<&Path>, extra: &[&str]) -> Run {
    static N: AtomicUsize = AtomicUsize::new(0);
    let n = N.fetch_add(1, Ordering::Relaxed);
    let profile = out_dir("profiles").join(format!("{}-{n}", std::process::id()));
    let _ = std::fs::remove_dir_all(&profile);
    let url = format!("file://{}#{hash}", page.canonicalize().unwrap().display());
    let mut cmd = if unshare_works() {
        let mut c = Command::new("unshare");
        c.arg("--net").arg(chromium());
        c
    } else {
        Command::new(chromium())
    };
    cmd.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--use-gl=swiftshader",
        "--enable-unsafe-swiftshader",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--no-first-run",
        "--hide-scrollbars",
        "--force-device-scale-factor=1",
        "--proxy-server=http://127.0.0.1:9",
        "--proxy-bypass-list=<-loopback>",
        "--host-resolver-rules=MAP * ~NOTFOUND",
        "--enable-logging=stderr",
        "--v=0",
    ])
    .arg(format!("--window-size={},{}", WINDOW.0, WINDOW.1))
    .arg(format!("--user-data-dir={}", profile.display()))
    .args(extra);
    match screenshot {
        Some(s) => cmd.arg(format!("--screenshot={}", s.display())),
        None => cmd.arg("--dump-dom"),
    };
    let mut child = cmd
        .arg(&url)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start {}: {e}", chromium().display()));
    let mut so = child.stdout.take().unwrap();
    let mut se = child.stderr.take().unwrap();
    let ho = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = so.read_to_string(&mut s);
        s
    });
    let he = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = se.read_to_string(&mut s);
        s
    });
    let deadline = Instant::now() + Duration::from_secs(120);
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("chromium did not finish within 120 s on {url}");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let run = Run {
        stdout: ho.join().unwrap(),
        stderr: he.join().unwrap(),
    };
    let _ = std::fs::remove_dir_all(&profile);
    assert!(status.success(), "chromium failed on {url}: {}", run.stderr);
    // Errors the browser itself reports from the page: uncaught exceptions, failed loads.
    for line in run.stderr.lines().filter(|l| l.contains(":CONSOLE")) {
        assert!(
            !line.contains("Uncaught") && !line.contains("Failed to load"),
            "{url}: {line}"
        );
    }
    run
}

/// The state element of a dumped DOM.
fn dom_state(dom: &str) -> Value {
    let start = dom
        .find(r#"<pre id="view-state""#)
        .unwrap_or_else(|| panic!("no view-state element in the DOM"));
    let rest = &dom[start..];
    let text = &rest[rest.find('>').unwrap() + 1..rest.find("</pre>").unwrap()];
    let text = text
        .replace("&quot;", "\"")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&");
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("view-state {e}: {text}"))
}

/// The last state the page logged (`#log=1`): the one of the screenshot.
fn logged_state(log: &str) -> Value {
    let key = "bimanual-view-state ";
    let line = log
        .lines()
        .rfind(|l| l.contains(key))
        .unwrap_or_else(|| panic!("the page logged no state: {log}"));
    let json = &line[line.find(key).unwrap() + key.len()..line.rfind("\", source: ").unwrap()];
    serde_json::from_str(json).unwrap()
}

/// What every page must show of its plan.
fn assert_summary(p: &Plan, s: &Value) {
    assert_eq!(s["ready"], true, "{s}");
    assert_eq!(
        s["errors"].as_array().unwrap().len(),
        0,
        "errors: {}",
        s["errors"]
    );
    assert_eq!(s["three"], THREE_VERSION.split('.').nth(1).unwrap());
    assert!((s["duration"].as_f64().unwrap() - plan_duration(p)).abs() < 1e-9);
    assert_eq!(s["frames"].as_u64().unwrap() as usize, plan_frames(p));
    assert_eq!(s["movements"].as_u64().unwrap() as usize, p.movements.len());
    let objects = plan_objects(p);
    let mut shown: Vec<String> = s["object_meshes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect();
    shown.sort();
    assert_eq!(shown, objects.keys().cloned().collect::<Vec<_>>());
    let meshes = &s["meshes"];
    assert_eq!(meshes["object"].as_u64().unwrap() as usize, objects.len());
    assert_eq!(
        meshes["ellipsoid"].as_u64().unwrap() as usize,
        objects.len()
    );
    let spheres = 2 * robot_model::N_SPHERES + objects.values().sum::<usize>();
    assert_eq!(meshes["sphere"].as_u64().unwrap() as usize, spheres);
    // Nothing was fetched: everything is in the page.
    for r in s["resources"].as_array().unwrap() {
        let r = r.as_str().unwrap();
        assert!(
            r.starts_with("file:") || r.starts_with("data:") || r.starts_with("blob:"),
            "fetched {r}"
        );
    }
}

#[test]
fn the_page_loads_in_chromium_with_every_mesh() {
    for planned in [toy(), small()] {
        let run = browse(&planned.page, "t=0", None);
        let s = dom_state(&run.stdout);
        assert_summary(&planned.plan, &s);
        assert_eq!(s["time"], 0.0);
        assert_eq!(s["movement"], 1);
        assert_eq!(s["playing"], false);
    }
}

#[test]
fn playing_advances_the_time_at_the_chosen_speed() {
    // Chromium's virtual time lets the page play a while before the DOM is dumped (how long
    // depends on the machine's load); the page's time is then its speed times the clock time
    // it has played.
    let run = browse_with(
        &toy().page,
        "t=0&play=1&speed=0.5",
        None,
        &["--virtual-time-budget=2000"],
    );
    let s = dom_state(&run.stdout);
    assert_summary(&toy().plan, &s);
    assert_eq!(s["playing"], true);
    assert_eq!(s["speed"], 0.5);
    let t = s["time"].as_f64().unwrap();
    let played = s["played"].as_f64().unwrap();
    assert!(t > 0.1, "time {t}: the sequence did not advance");
    if played < 2.0 * plan_duration(&toy().plan) {
        assert!(
            (t - 0.5 * played).abs() < 0.02,
            "time {t} after {played} s at half speed"
        );
    }
    let f = s["frame_time"].as_f64().unwrap();
    assert!((f - t).abs() <= 0.05 + 1e-9, "frame at {f} for time {t}");
}

struct Image {
    w: usize,
    h: usize,
    rgb: Vec<[u8; 3]>,
}

impl Image {
    fn read(path: &Path) -> Image {
        let decoder =
            png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        let ch = match info.color_type {
            png::ColorType::Rgba => 4,
            png::ColorType::Rgb => 3,
            c => panic!("{}: colour type {c:?}", path.display()),
        };
        assert_eq!(info.bit_depth, png::BitDepth::Eight);
        let rgb = buf[..info.buffer_size()]
            .chunks(ch)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        Image {
            w: info.width as usize,
            h: info.height as usize,
            rgb,
        }
    }
    fn at(&self, x: usize, y: usize) -> [u8; 3] {
        self.rgb[y * self.w + x]
    }
}

/// Hue (degrees), saturation and value of a colour.
fn hsv(c: [u8; 3]) -> (f64, f64, f64) {
    let [r, g, b] = c.map(|v| v as f64 / 255.0);
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let d = max - min;
    let h = if d == 0.0 {
        0.0
    } else if max == r {
        60.0 * ((g - b) / d).rem_euclid(6.0)
    } else if max == g {
        60.0 * ((b - r) / d + 2.0)
    } else {
        60.0 * ((r - g) / d + 4.0)
    };
    (h, if max == 0.0 { 0.0 } else { d / max }, max)
}

fn parse_hex(c: &str) -> [u8; 3] {
    let v = u32::from_str_radix(c.trim_start_matches('#'), 16).unwrap();
    [(v >> 16) as u8, (v >> 8) as u8, v as u8]
}

/// A shaded pixel of the colour `c`: its hue within 12 degrees, saturated.
fn is_colour(px: [u8; 3], c: [u8; 3]) -> bool {
    let (h, s, v) = hsv(px);
    let (hc, _, _) = hsv(c);
    let dh = (h - hc).abs().min(360.0 - (h - hc).abs());
    dh <= 12.0 && s >= 0.45 && v >= 0.25
}

/// The pixel of world point `p` through the page's camera (matrices column-major, as
/// three.js stores them) and canvas.
fn project(s: &Value, p: [f64; 3]) -> (f64, f64) {
    let m = |k: &str| -> Vec<f64> {
        s["camera"][k]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let mul = |a: &[f64], v: [f64; 4]| -> [f64; 4] {
        std::array::from_fn(|r| (0..4).map(|c| a[c * 4 + r] * v[c]).sum())
    };
    let clip = mul(&m("projection"), mul(&m("view"), [p[0], p[1], p[2], 1.0]));
    assert!(clip[3] > 0.0, "behind the camera");
    let (x, y) = (clip[0] / clip[3], clip[1] / clip[3]);
    let c = &s["canvas"];
    let f = |k: &str| c[k].as_f64().unwrap();
    let dpr = f("dpr");
    (
        (f("left") + (x + 1.0) / 2.0 * f("width")) * dpr,
        (f("top") + (1.0 - y) / 2.0 * f("height")) * dpr,
    )
}

/// The pixels within `r` of `(x, y)` (inside the image).
fn window(img: &Image, (x, y): (f64, f64), r: i64) -> Vec<(usize, usize)> {
    let (cx, cy) = (x.round() as i64, y.round() as i64);
    let mut out = Vec::new();
    for yy in cy - r..=cy + r {
        for xx in cx - r..=cx + r {
            if xx >= 0 && yy >= 0 && (xx as usize) < img.w && (yy as usize) < img.h {
                out.push((xx as usize, yy as usize));
            }
        }
    }
    out
}

fn changed(a: [u8; 3], b: [u8; 3]) -> bool {
    (0..3)
        .map(|i| (a[i] as i32 - b[i] as i32).abs())
        .sum::<i32>()
        > 60
}

#[test]
fn screenshots_show_the_moving_arm_where_the_plan_puts_it() {
    let planned = toy();
    let p = &planned.plan;
    let m = &p.movements[0];
    let mid = m.times.len() / 2;
    let t_mid = m.times[mid];
    let dir = out_dir("shots");
    let shots = [dir.join("view-t0.png"), dir.join("view-mid.png")];
    let hashes = ["t=0&log=1".to_string(), format!("t={t_mid}&log=1")];
    let mut states = Vec::new();
    let mut images = Vec::new();
    for (shot, hash) in shots.iter().zip(&hashes) {
        let _ = std::fs::remove_file(shot);
        let run = browse(&planned.page, hash, Some(shot));
        let s = logged_state(&run.stderr);
        assert_summary(p, &s);
        let img = Image::read(shot);
        assert_eq!((img.w, img.h), (WINDOW.0 as usize, WINDOW.1 as usize));
        states.push(s);
        images.push(img);
    }
    if let Some(d) = std::env::var_os("VIEW_SCREENSHOTS") {
        let d = root().join(d);
        std::fs::create_dir_all(&d).unwrap();
        for s in &shots {
            std::fs::copy(s, d.join(s.file_name().unwrap())).unwrap();
        }
    }
    let (s0, s1) = (&states[0], &states[1]);
    assert_eq!(s1["frame_time"].as_f64().unwrap(), t_mid);
    assert_eq!(s1["frame"].as_u64().unwrap() as usize, mid);
    assert_eq!(s1["movement"], 1);
    assert_eq!(s1["moving_arm"]["arm"].as_str().unwrap(), m.arm);
    assert_eq!(s0["camera"], s1["camera"], "one camera for both");
    let colour = parse_hex(s1["moving_arm"]["colour"].as_str().unwrap());

    // The plan's hand position at both times, through the page's camera.
    let h0 = project(s0, m.hand_path[0]);
    let h1 = project(s1, m.hand_path[mid]);
    let moved = ((h1.0 - h0.0).powi(2) + (h1.1 - h0.1).powi(2)).sqrt();
    assert!(moved > 40.0, "the hand moves {moved} px only");
    let has = |img: &Image, at: (f64, f64)| {
        window(img, at, 4)
            .iter()
            .filter(|&&(x, y)| is_colour(img.at(x, y), colour))
            .count()
    };
    let (a, b) = (&images[0], &images[1]);
    assert!(
        has(b, h1) > 0,
        "no moving-arm colour at the hand {h1:?} at t = {t_mid}"
    );
    assert!(
        has(a, h0) > 0,
        "no moving-arm colour at the hand {h0:?} at t = 0"
    );
    assert_eq!(
        has(a, h1),
        0,
        "the moving arm's colour at {h1:?} already at t = 0"
    );
    assert_eq!(
        has(b, h0),
        0,
        "the moving arm's colour at {h0:?} still at t = {t_mid}"
    );

    // The screenshots differ where the arm was and is, and nearly nowhere else.
    let frac = |pts: &[(usize, usize)]| {
        pts.iter()
            .filter(|&&(x, y)| changed(a.at(x, y), b.at(x, y)))
            .count() as f64
            / pts.len().max(1) as f64
    };
    for at in [h0, h1] {
        let f = frac(&window(a, at, 10));
        assert!(f > 0.25, "only {f} of the pixels near {at:?} changed");
    }
    let all: Vec<(usize, usize)> = (0..a.h)
        .flat_map(|y| (0..a.w).map(move |x| (x, y)))
        .collect();
    let f = frac(&all);
    assert!(f > 0.002 && f < 0.08, "{f} of the image changed");
    println!(
        "screenshots: {} and {}",
        shots[0].display(),
        shots[1].display()
    );
}
