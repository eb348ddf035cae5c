//! The robustness benchmark (issue 24): variants of the shipped scenarios as a new user would
//! write them (objects moved on the table, the hand-over point moved, an extra box or cylinder,
//! `td` or `n_t` changed), each planned by `bimanual plan` in a child process under a time
//! limit, and the outcomes sorted into categories. It measures the planner; it changes nothing
//! in it.
//!
//! The generator is deterministic: a variant depends only on the seed, its index and the
//! shipped scenario it comes from (compiled in, so the benchmark does not depend on where it
//! runs). A drawn variant is rejected and drawn again when the scenario's own validation
//! refuses it (the start postures colliding with a moved object, an object off the table's
//! bounds, and the scene's screening, `crate::scenario::scene`: objects overlapping, a
//! destination inside an object, a grasp out of reach), and, on the clearances that screening
//! measures, when two objects come closer than [`MIN_GAP_MM`] (exact GJK clearances of the
//! declared solids, `robot_model::convex`, as `check` measures them) or when a carried object
//! at a movement's `to` would do so; the redraws are counted. So a variant is never refused for
//! what its scene is.

use crate::plan::Plan;
use crate::scenario::Scenario;
use robot_model::convex::clearance;
use serde::{Deserialize, Serialize};
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The schema of `robustness.json`.
pub const SCHEMA: &str = "bimanual-robustness/1";

/// The shipped scenarios the variants come from: family name (the file's stem) and text.
pub const FAMILIES: [(&str, &str); 3] = [
    (
        "toy-vehicle",
        include_str!("../../../scenarios/toy-vehicle.toml"),
    ),
    (
        "toy-vehicle-both",
        include_str!("../../../scenarios/toy-vehicle-both.toml"),
    ),
    (
        "toy-vehicle-base",
        include_str!("../../../scenarios/toy-vehicle-base.toml"),
    ),
];

/// How far an object (or a group of objects touching each other) is moved in x and in y, at
/// most (mm); its z is kept.
pub const OBJECT_SHIFT_MM: f64 = 150.0;
/// How far the `to` point of a `transport` or `hand_over` is moved, at most (mm, Euclidean).
pub const TO_SHIFT_MM: f64 = 100.0;
/// The least clearance between two objects that are apart in the shipped scenario, and
/// between a carried object at its `to` and the other objects (mm).
pub const MIN_GAP_MM: f64 = 10.0;
/// Objects closer than this in the shipped scenario (a plate on its stand, a nut on the base)
/// form a group moved as one (mm).
pub const TOUCH_MM: f64 = 1.0;
/// The chance of an extra object.
pub const EXTRA_PROBABILITY: f64 = 1.0 / 3.0;
/// The chance of another `td`, and of another `n_t`.
pub const TIMING_PROBABILITY: f64 = 0.15;
/// The `n_t` values a variant may get.
pub const N_T_CHOICES: [i64; 4] = [10, 15, 25, 30];
/// The range of `td` a variant may get (s).
pub const TD_RANGE: [f64; 2] = [0.7, 2.0];
/// Draws of one variant before giving up.
pub const MAX_DRAWS: usize = 1000;

/// A small deterministic generator: splitmix64 (Steele, Lea and Flood 2014).
#[derive(Clone, Debug)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator from its seed.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[a, b)`.
    pub fn uniform(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.unit()
    }

    /// Uniform in `0..n`.
    pub fn below(&mut self, n: usize) -> usize {
        (self.unit() * n as f64) as usize % n.max(1)
    }
}

/// One variant scenario.
#[derive(Clone, Debug, Serialize)]
pub struct Variant {
    /// Its name (`v007-toy-vehicle`), also its file's stem.
    pub name: String,
    /// The shipped scenario it comes from.
    pub family: String,
    /// Its index in the benchmark.
    pub index: usize,
    /// The seed of its own generator (from the benchmark's seed and the index).
    pub seed: u64,
    /// Draws rejected before this one.
    pub redraws: usize,
    /// Why draws were rejected (one line each, the first few).
    pub rejected: Vec<String>,
    /// What differs from the shipped scenario, in words.
    pub changes: Vec<String>,
    /// The scenario file's text (a header comment, then the TOML).
    #[serde(skip)]
    pub text: String,
}

/// The names of the families, for messages.
pub fn family_names() -> Vec<&'static str> {
    FAMILIES.iter().map(|f| f.0).collect()
}

fn family_text(family: &str) -> Result<&'static str, String> {
    FAMILIES
        .iter()
        .find(|f| f.0 == family)
        .map(|f| f.1)
        .ok_or_else(|| {
            format!(
                "unknown family `{family}` (families: {})",
                family_names().join(", ")
            )
        })
}

/// The seed of variant `index` of a benchmark seeded `seed`.
pub fn variant_seed(seed: u64, index: usize) -> u64 {
    let mut g = SplitMix64::new(seed ^ 0xA24B_AED4_963E_E407);
    let base = g.next_u64();
    SplitMix64::new(base ^ (index as u64).wrapping_mul(0x9FB2_1C65_1E98_DF25)).next_u64()
}

/// The groups of a scene: indices of objects closer than [`TOUCH_MM`] to each other share a
/// group (union of the touching pairs).
pub fn touching_groups(sc: &Scenario) -> Vec<usize> {
    let n = sc.objects.len();
    let mut group: Vec<usize> = (0..n).collect();
    fn root(g: &mut [usize], mut i: usize) -> usize {
        while g[i] != i {
            i = g[i];
        }
        i
    }
    let solids: Vec<_> = sc.objects.iter().map(|o| o.shape.prepared()).collect();
    for i in 0..n {
        for j in i + 1..n {
            if clearance(&solids[i], &solids[j]).clearance <= TOUCH_MM {
                let (a, b) = (root(&mut group, i), root(&mut group, j));
                group[a.max(b)] = a.min(b);
            }
        }
    }
    (0..n).map(|i| root(&mut group, i)).collect()
}

/// Why a scene is not one a user would have written, `None` when none is: on the clearances
/// the scenario's own screening measures ([`crate::scenario::scene::gaps`], where the sequence
/// has put each object), two objects apart in the shipped scene (different `groups`, by name)
/// closer than [`MIN_GAP_MM`], an object closer than that to the torso, or an object carried
/// to a movement's `to` (or a placement's approach point) closer than that to another object
/// (but its support), to the table (but where it is placed on a support) or to the torso.
/// What the screening refuses outright (objects overlapping, a destination inside an object,
/// a grasp out of reach) the generator has already redrawn: it validates each draw first.
pub fn scene_problem(sc: &Scenario, groups: &[(String, usize)]) -> Option<String> {
    use crate::scenario::scene::{gaps, Moment, Other};
    let group_of = |name: &str| groups.iter().find(|g| g.0 == name).map(|g| g.1);
    for g in gaps(sc, MIN_GAP_MM) {
        let c = g.clearance;
        if c >= MIN_GAP_MM {
            continue;
        }
        let a = &g.object;
        match (&g.moment, &g.other) {
            // Objects stand on the table.
            (Moment::Start, Other::Table) => continue,
            (Moment::Start, Other::Object(b)) => {
                if let (Some(ga), Some(gb)) = (group_of(a), group_of(b)) {
                    if ga == gb {
                        continue;
                    }
                }
                return Some(format!(
                    "objects `{a}` and `{b}` {c:.1} mm apart (less than {MIN_GAP_MM} mm)"
                ));
            }
            (Moment::Start, Other::Torso) => {
                return Some(format!("object `{a}` {c:.1} mm from the torso"))
            }
            (_, Other::Object(_)) if g.against_support() => continue,
            // A placed object stands on its support, above the table.
            (_, Other::Table) if g.support.is_some() => continue,
            (m, other) => {
                let at = match m {
                    Moment::Approach(k) => format!("its approach point (movement {})", k + 1),
                    Moment::To(k) => format!("its `to` (movement {})", k + 1),
                    Moment::Start => "its place".to_string(),
                };
                let what = match other {
                    Other::Object(b) => format!("from `{b}`"),
                    Other::Table => "above the table".to_string(),
                    Other::Torso => "from the torso".to_string(),
                };
                return Some(format!("`{a}` carried to {at} is {c:.1} mm {what}"));
            }
        }
    }
    None
}

fn round1(v: f64) -> f64 {
    (v * 10.0).round() / 10.0
}

fn arr_f64(v: &toml::Value) -> Option<Vec<f64>> {
    v.as_array()?
        .iter()
        .map(|x| x.as_float().or_else(|| x.as_integer().map(|i| i as f64)))
        .collect()
}

fn float_array(v: &[f64]) -> toml::Value {
    toml::Value::Array(v.iter().map(|x| toml::Value::Float(*x)).collect())
}

/// The table as TOML in the shipped files' order (the top-level values, `settings`, ...,
/// `objects`, `movements`), where `toml` alone would sort the keys.
fn ordered_toml(t: &toml::Table) -> Result<String, String> {
    const ORDER: [&str; 7] = [
        "settings",
        "parameters",
        "costs",
        "rows",
        "start",
        "solver",
        "objects",
    ];
    let section = |k: &str| t[k].is_table() || k == "objects" || k == "movements";
    // The plain values first (`name`, `robot`), then the sections in the shipped order.
    let mut keys: Vec<&String> = t.keys().filter(|k| !section(k)).collect();
    for k in ORDER.iter().chain(&["movements"]) {
        if let Some((key, _)) = t.get_key_value(*k) {
            keys.push(key);
        }
    }
    for k in t.keys() {
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let mut out = String::new();
    let mut scalars = toml::Table::new();
    for k in &keys {
        let v = &t[k.as_str()];
        if v.is_table() || (v.is_array() && (*k == "objects" || *k == "movements")) {
            if !scalars.is_empty() {
                out.push_str(&toml::to_string(&scalars).map_err(|e| e.to_string())?);
                out.push('\n');
                scalars.clear();
            }
            let mut one = toml::Table::new();
            one.insert((*k).clone(), v.clone());
            out.push_str(&toml::to_string(&one).map_err(|e| e.to_string())?);
            out.push('\n');
        } else {
            scalars.insert((*k).clone(), v.clone());
        }
    }
    if !scalars.is_empty() {
        out.push_str(&toml::to_string(&scalars).map_err(|e| e.to_string())?);
    }
    Ok(out)
}

/// Draws one candidate from the shipped table: the changed table and the changes in words.
fn draw(
    base: &toml::Table,
    sc: &Scenario,
    groups: &[usize],
    g: &mut SplitMix64,
) -> Result<(toml::Table, Vec<String>), String> {
    let mut t = base.clone();
    let mut changes = Vec::new();
    // One shift per group of touching objects.
    let shifts: Vec<[f64; 2]> = (0..groups.len())
        .map(|_| {
            [
                round1(g.uniform(-OBJECT_SHIFT_MM, OBJECT_SHIFT_MM)),
                round1(g.uniform(-OBJECT_SHIFT_MM, OBJECT_SHIFT_MM)),
            ]
        })
        .collect();
    let shift_of = |name: &str| {
        sc.objects
            .iter()
            .position(|o| o.name == name)
            .map(|i| shifts[groups[i]])
    };
    let objects = t
        .get_mut("objects")
        .and_then(|o| o.as_array_mut())
        .ok_or("the scenario has no objects")?;
    for o in objects.iter_mut() {
        let o = o.as_table_mut().ok_or("an object is not a table")?;
        let name = o
            .get("name")
            .and_then(|n| n.as_str())
            .ok_or("an object without a name")?
            .to_string();
        let d = shift_of(&name).ok_or("an object of the file is not the scenario's")?;
        let mut c = o
            .get("centre")
            .and_then(arr_f64)
            .ok_or("an object without a centre")?;
        c[0] = round1(c[0] + d[0]);
        c[1] = round1(c[1] + d[1]);
        o.insert("centre".into(), float_array(&c));
        changes.push(format!(
            "object `{name}` moved by ({:+.1}, {:+.1}) mm to ({:.1}, {:.1})",
            d[0], d[1], c[0], c[1]
        ));
    }
    // The movements' `to`: a transport's or a hand-over's moved by up to TO_SHIFT_MM, a
    // placement's with its support (the hole is in the support).
    let movements = t
        .get_mut("movements")
        .and_then(|m| m.as_array_mut())
        .ok_or("the scenario has no movements")?;
    for (k, m) in movements.iter_mut().enumerate() {
        let m = m.as_table_mut().ok_or("a movement is not a table")?;
        let kind = m
            .get("kind")
            .and_then(|v| v.as_str())
            .unwrap_or("")
            .to_string();
        let Some(mut to) = m.get("to").and_then(arr_f64) else {
            continue;
        };
        let d: [f64; 3] = if kind == "transport_place" {
            let support = m.get("support").and_then(|s| s.as_str()).unwrap_or("");
            let s = shift_of(support).unwrap_or([0.0, 0.0]);
            [s[0], s[1], 0.0]
        } else {
            // A direction uniform on the sphere, a length uniform in [0, TO_SHIFT_MM].
            let z = g.uniform(-1.0, 1.0);
            let phi = g.uniform(0.0, std::f64::consts::TAU);
            let r = (1.0 - z * z).sqrt();
            let len = g.uniform(0.0, TO_SHIFT_MM);
            let d = [r * phi.cos() * len, r * phi.sin() * len, z * len];
            // Rounded down in length so that the bound still holds.
            d.map(|x| (x * 10.0).trunc() / 10.0)
        };
        for i in 0..3 {
            to[i] = round1(to[i] + d[i]);
        }
        m.insert("to".into(), float_array(&to));
        changes.push(format!(
            "`to` of movement {} ({kind}) moved by ({:+.1}, {:+.1}, {:+.1}) mm to ({:.1}, {:.1}, {:.1}){}",
            k + 1,
            d[0],
            d[1],
            d[2],
            to[0],
            to[1],
            to[2],
            if kind == "transport_place" {
                " with its support"
            } else {
                ""
            }
        ));
    }
    // An extra box or cylinder, shaped like one of the scene's parts (no larger than a
    // column), somewhere on the table among the objects.
    if g.unit() < EXTRA_PROBABILITY {
        let parts: Vec<&toml::Table> = base
            .get("objects")
            .and_then(|o| o.as_array())
            .into_iter()
            .flatten()
            .filter_map(|o| o.as_table())
            .filter(|o| {
                let size = o.get("size").and_then(arr_f64);
                let small_box = size.is_some_and(|s| s.iter().all(|&x| x <= 200.0));
                let column = o.get("shape").and_then(|s| s.as_str()) == Some("cylinder");
                (small_box || column) && o.get("orientation_deg").is_none()
            })
            .collect();
        if !parts.is_empty() {
            let part = parts[g.below(parts.len())];
            let scale = g.uniform(0.8, 1.2);
            let xs: Vec<f64> = sc.objects.iter().map(|o| o.shape.centre[0]).collect();
            let ys: Vec<f64> = sc.objects.iter().map(|o| o.shape.centre[1]).collect();
            let lo = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let x = round1(g.uniform(lo(&xs), hi(&xs)));
            let y = round1(g.uniform(lo(&ys), hi(&ys)));
            let shape = part.get("shape").and_then(|s| s.as_str()).unwrap_or("box");
            let mut o = toml::Table::new();
            let name = format!("extra_{shape}");
            o.insert("name".into(), toml::Value::String(name.clone()));
            o.insert("shape".into(), toml::Value::String(shape.into()));
            o.insert("centre".into(), float_array(&[x, y]));
            let what = if shape == "cylinder" {
                let d = round1(
                    part.get("diameter")
                        .and_then(|v| v.as_float())
                        .unwrap_or(90.0)
                        * scale,
                );
                let h = round1(
                    part.get("height")
                        .and_then(|v| v.as_float())
                        .unwrap_or(340.0)
                        * scale,
                );
                o.insert("diameter".into(), toml::Value::Float(d));
                o.insert("height".into(), toml::Value::Float(h));
                format!("diameter {d} mm, height {h} mm")
            } else {
                let s: Vec<f64> = part
                    .get("size")
                    .and_then(arr_f64)
                    .unwrap_or_else(|| vec![100.0, 87.0, 40.0])
                    .iter()
                    .map(|v| round1(v * scale))
                    .collect();
                o.insert("size".into(), float_array(&s));
                format!("size {} x {} x {} mm", s[0], s[1], s[2])
            };
            t.get_mut("objects")
                .and_then(|o| o.as_array_mut())
                .ok_or("the scenario has no objects")?
                .push(toml::Value::Table(o));
            changes.push(format!(
                "extra object `{name}` ({shape}, {what}) at ({x:.1}, {y:.1})"
            ));
        }
    }
    // Another T_d or N_T now and then.
    let settings = t
        .entry("settings")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()))
        .as_table_mut()
        .ok_or("`settings` is not a table")?;
    if g.unit() < TIMING_PROBABILITY {
        let old = settings.get("td").and_then(|v| v.as_float()).unwrap_or(1.0);
        let mut td = round1(g.uniform(TD_RANGE[0], TD_RANGE[1]));
        if (td - old).abs() < 1e-9 {
            td = round1(td + 0.1);
        }
        settings.insert("td".into(), toml::Value::Float(td));
        changes.push(format!("td {old} s -> {td} s"));
    }
    if g.unit() < TIMING_PROBABILITY {
        let old = settings
            .get("n_t")
            .and_then(|v| v.as_integer())
            .unwrap_or(20);
        let n_t = N_T_CHOICES[g.below(N_T_CHOICES.len())];
        settings.insert("n_t".into(), toml::Value::Integer(n_t));
        changes.push(format!("n_t {old} -> {n_t}"));
    }
    Ok((t, changes))
}

/// Variant `index` of family `family` for the benchmark seeded `seed`: drawn until it is a
/// valid scene (see the module's documentation).
pub fn generate(family: &str, seed: u64, index: usize) -> Result<Variant, String> {
    let text = family_text(family)?;
    let path = format!("scenarios/{family}.toml");
    let sc = Scenario::from_str_at(text, &path, None).map_err(|e| e.to_string())?;
    let base: toml::Table = toml::from_str(text).map_err(|e| e.to_string())?;
    let groups = touching_groups(&sc);
    let named: Vec<(String, usize)> = sc
        .objects
        .iter()
        .zip(&groups)
        .map(|(o, g)| (o.name.clone(), *g))
        .collect();
    let vseed = variant_seed(seed, index);
    let mut g = SplitMix64::new(vseed);
    let name = format!("v{index:03}-{family}");
    let mut rejected = Vec::new();
    for draws in 0..MAX_DRAWS {
        let (mut table, changes) = draw(&base, &sc, &groups, &mut g)?;
        table.insert("name".into(), toml::Value::String(name.clone()));
        let body = ordered_toml(&table)?;
        let mut header = format!(
            "# Robustness benchmark variant `{name}` (issue 24), made by `bimanual robustness`:\n\
             # from scenarios/{family}.toml, benchmark seed {seed}, variant {index} (its generator's seed {vseed}),\n\
             # drawn {} time(s) ({draws} rejected); `name` is the variant's. Changes:\n",
            draws + 1
        );
        for c in &changes {
            header.push_str(&format!("# - {c}\n"));
        }
        let text = format!("{header}\n{body}");
        let why = match Scenario::from_str_at(&text, &format!("{name}.toml"), None) {
            Err(e) => Some(e.to_string()),
            Ok(v) => scene_problem(&v, &named),
        };
        match why {
            Some(w) => {
                if rejected.len() < 10 {
                    rejected.push(w);
                }
            }
            None => {
                return Ok(Variant {
                    name,
                    family: family.to_string(),
                    index,
                    seed: vseed,
                    redraws: draws,
                    rejected,
                    changes,
                    text,
                })
            }
        }
    }
    Err(format!(
        "variant {index} of `{family}`: no valid scene in {MAX_DRAWS} draws (last: {})",
        rejected.last().map_or("", String::as_str)
    ))
}

/// The benchmark's variants: `n` of them, the families (all, or `only`) taken in turn.
pub fn generate_all(n: usize, seed: u64, only: Option<&str>) -> Result<Vec<Variant>, String> {
    let families: Vec<&str> = match only {
        Some(f) => vec![FAMILIES
            .iter()
            .find(|x| x.0 == f)
            .map(|x| x.0)
            .ok_or_else(|| family_text(f).err().unwrap_or_default())?],
        None => family_names(),
    };
    (0..n)
        .map(|i| generate(families[i % families.len()], seed, i))
        .collect()
}

/// How a plan of a variant ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, PartialOrd, Ord)]
pub enum Category {
    /// Exit 0: planned, and the plan passes its own check.
    #[serde(rename = "success")]
    Success,
    /// A final posture problem (Pa) was not solved.
    #[serde(rename = "unsolved final posture")]
    UnsolvedFinal,
    /// A bounce posture problem (Pb) was not solved.
    #[serde(rename = "unsolved bounce posture")]
    UnsolvedBounce,
    /// Every problem solved, but the plan fails its check.
    #[serde(rename = "fails check")]
    FailsCheck,
    /// Killed at the time limit.
    #[serde(rename = "timeout")]
    Timeout,
    /// Exit 1 before anything was solved: the scenario (or the scene at rest) refused.
    #[serde(rename = "scenario error")]
    ScenarioError,
    /// Anything else (another exit code, a signal, outputs that do not fit).
    #[serde(rename = "other")]
    Other,
}

impl Category {
    /// Every category, in the summary's order.
    pub const ALL: [Category; 7] = [
        Category::Success,
        Category::UnsolvedFinal,
        Category::UnsolvedBounce,
        Category::FailsCheck,
        Category::Timeout,
        Category::ScenarioError,
        Category::Other,
    ];

    /// Its name as written in the outputs.
    pub fn label(self) -> &'static str {
        match self {
            Category::Success => "success",
            Category::UnsolvedFinal => "unsolved final posture",
            Category::UnsolvedBounce => "unsolved bounce posture",
            Category::FailsCheck => "fails check",
            Category::Timeout => "timeout",
            Category::ScenarioError => "scenario error",
            Category::Other => "other",
        }
    }
}

/// The first problem not solved of a run.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Unsolved {
    /// The problem (`P2b`).
    pub problem: String,
    /// `final` or `bounce`.
    pub kind: String,
    /// Its status.
    pub status: String,
    /// The worst violated row at the best point found.
    pub worst_row: String,
    /// By how much.
    pub violation: f64,
}

/// What a run's outputs say.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Outcome {
    /// Its category.
    pub category: Category,
    /// The first problem not solved, if one was not.
    pub first_unsolved: Option<Unsolved>,
    /// The sum of the problems' `time_s` in the plan (or the failed plan) written.
    pub problems_time_s: Option<f64>,
    /// Problems solved (in the plan or the failed plan).
    pub problems: usize,
    /// A line that says more: the error on stderr, the check's first violation.
    pub detail: Option<String>,
}

/// How the child process ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Exit {
    /// With this exit code.
    Code(i32),
    /// Killed by a signal (not by the runner).
    Signal,
    /// Killed by the runner at the time limit.
    TimedOut,
}

fn read_plan_json(path: &Path) -> Option<Plan> {
    let text = std::fs::read_to_string(path).ok()?;
    serde_json::from_str(&text).ok()
}

fn problems_time(p: &Plan) -> (f64, usize) {
    let mut t = 0.0;
    let mut n = 0;
    for m in &p.movements {
        for r in &m.problems {
            t += r.time_s;
            n += 1;
        }
    }
    if let Some(inc) = &p.incomplete {
        for r in &inc.unfinished {
            t += r.time_s;
            n += 1;
        }
    }
    (t, n)
}

/// The category of a run of `bimanual plan` from how it ended and what it left in its output
/// folder `run_dir` (cleared before the run), its stdout and its stderr. Tested on prepared
/// outputs (`tasks/tests/robustness.rs`); the runner calls it on the planner's own.
pub fn categorise(exit: Exit, run_dir: &Path, stdout: &str, stderr: &str) -> Outcome {
    let plan = read_plan_json(&run_dir.join("plan.json"));
    let failed = read_plan_json(&run_dir.join(crate::plan::file::FAILED_PLAN));
    let failed_exists = run_dir.join(crate::plan::file::FAILED_PLAN).exists();
    let error_line = stderr
        .lines()
        .rev()
        .find(|l| l.starts_with("error:"))
        .map(|l| l.trim_start_matches("error:").trim().to_string());
    let times = plan.as_ref().or(failed.as_ref()).map(problems_time);
    let mut out = Outcome {
        category: Category::Other,
        first_unsolved: None,
        problems_time_s: times.map(|t| t.0),
        problems: times.map_or(0, |t| t.1),
        detail: error_line.clone(),
    };
    match exit {
        Exit::TimedOut => out.category = Category::Timeout,
        Exit::Signal => out.detail = Some("killed by a signal".into()),
        Exit::Code(0) if plan.is_some() && !failed_exists => out.category = Category::Success,
        Exit::Code(1) => match (&failed, failed_exists, plan.is_some()) {
            (Some(f), _, _) => {
                if let Some(inc) = &f.incomplete {
                    if let Some(u) = inc.unsolved.first() {
                        let kind = f
                            .movements
                            .iter()
                            .flat_map(|m| &m.problems)
                            .chain(&inc.unfinished)
                            .find(|r| r.name == u.problem)
                            .map(|r| r.kind.clone())
                            .unwrap_or_else(|| {
                                if u.problem.ends_with('a') {
                                    "final".into()
                                } else {
                                    "bounce".into()
                                }
                            });
                        out.category = if kind == "final" {
                            Category::UnsolvedFinal
                        } else {
                            Category::UnsolvedBounce
                        };
                        out.first_unsolved = Some(Unsolved {
                            problem: u.problem.clone(),
                            kind,
                            status: u.status.clone(),
                            worst_row: u.worst_row.clone(),
                            violation: u.violation,
                        });
                    } else {
                        out.detail = Some(format!("incomplete: {}", inc.reason));
                    }
                } else {
                    out.category = Category::FailsCheck;
                    // The check's report: `FAILED: N violation(s)`, then one line each.
                    let mut lines = stdout.lines().skip_while(|l| !l.starts_with("FAILED:"));
                    let first = lines.next().map(|head| match lines.next() {
                        Some(v) => format!("{head}; first: {}", v.trim()),
                        None => head.to_string(),
                    });
                    out.detail = first.or(error_line);
                }
            }
            (None, false, false) => out.category = Category::ScenarioError,
            _ => {}
        },
        Exit::Code(_) => {}
    }
    out
}

/// One variant's record in `robustness.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Record {
    /// The variant's name.
    pub name: String,
    /// Its family.
    pub family: String,
    /// Its scenario file (relative to the output folder).
    pub file: String,
    /// Its generator's seed.
    pub seed: u64,
    /// Draws rejected before it.
    pub redraws: usize,
    /// What it changes.
    pub changes: Vec<String>,
    /// `success` or `failure`.
    pub status: String,
    /// Its category.
    pub category: Category,
    /// The exit code of `bimanual plan` (null when killed).
    pub exit_code: Option<i32>,
    /// The first problem not solved.
    pub first_unsolved: Option<Unsolved>,
    /// Wall time of the child process (s).
    pub wall_s: f64,
    /// The sum of the problems' times (s), where a plan or a failed plan was written.
    pub problems_time_s: Option<f64>,
    /// Problems in the plan or the failed plan.
    pub problems: usize,
    /// More about the outcome.
    pub detail: Option<String>,
}

/// How the benchmark runs.
#[derive(Clone, Debug)]
pub struct Options {
    /// Variants.
    pub variants: usize,
    /// The seed.
    pub seed: u64,
    /// The output folder.
    pub out: PathBuf,
    /// The time limit of one plan.
    pub timeout: Duration,
    /// Plans at once.
    pub jobs: usize,
    /// Only this family.
    pub only: Option<String>,
    /// The program and its first arguments; the runner adds `VARIANT --out RUN_DIR`
    /// (`bimanual plan` for the benchmark).
    pub command: Vec<OsString>,
}

/// Summary of one family.
#[derive(Clone, Debug, Serialize)]
pub struct FamilySummary {
    /// The family.
    pub family: String,
    /// Its variants.
    pub variants: usize,
    /// Those planned and passing their check.
    pub success: usize,
}

/// The benchmark's summary.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// Variants run.
    pub variants: usize,
    /// Successes.
    pub success: usize,
    /// Per family.
    pub families: Vec<FamilySummary>,
    /// Per category (every category, 0 included).
    pub categories: Vec<(String, usize)>,
    /// Median wall time of a plan (s).
    pub median_wall_s: f64,
    /// Largest wall time of a plan (s).
    pub max_wall_s: f64,
    /// Median wall time of the successful plans (s), null without one.
    pub median_success_wall_s: Option<f64>,
    /// Draws rejected in all.
    pub redraws: usize,
}

/// The settings written in `robustness.json`.
#[derive(Clone, Debug, Serialize)]
pub struct SettingsOut {
    /// Variants.
    pub variants: usize,
    /// The seed.
    pub seed: u64,
    /// The time limit of one plan (s).
    pub timeout_s: f64,
    /// Plans at once.
    pub jobs: usize,
    /// The families taken in turn.
    pub families: Vec<String>,
    /// The command each variant is planned with (`VARIANT --out RUN_DIR` added).
    pub command: Vec<String>,
    /// The generator's bounds.
    pub object_shift_mm: f64,
    /// How far a `to` moves, at most (mm).
    pub to_shift_mm: f64,
    /// The least clearance between objects (mm).
    pub min_gap_mm: f64,
    /// The chance of an extra object.
    pub extra_probability: f64,
    /// The chance of another td, and of another n_t.
    pub timing_probability: f64,
}

/// `robustness.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// [`SCHEMA`].
    pub schema: String,
    /// How it ran.
    pub settings: SettingsOut,
    /// One record per variant, in index order.
    pub variants: Vec<Record>,
    /// The summary.
    pub summary: Summary,
}

/// Runs `command VARIANT --out RUN_DIR`, killing it past `timeout`; stdout and stderr go to
/// `RUN_DIR.stdout.txt` and `RUN_DIR.stderr.txt`. The run folder is removed first.
pub fn run_one(
    command: &[OsString],
    variant: &Path,
    run_dir: &Path,
    timeout: Duration,
) -> std::io::Result<(Exit, f64, String, String)> {
    let (program, args) = command
        .split_first()
        .ok_or_else(|| std::io::Error::other("no command to run"))?;
    if run_dir.exists() {
        std::fs::remove_dir_all(run_dir)?;
    }
    let log = |ext: &str| {
        let mut p = run_dir.as_os_str().to_owned();
        p.push(ext);
        PathBuf::from(p)
    };
    let (out_path, err_path) = (log(".stdout.txt"), log(".stderr.txt"));
    let start = Instant::now();
    let mut child = std::process::Command::new(program)
        .args(args)
        .arg(variant)
        .arg("--out")
        .arg(run_dir)
        .stdin(std::process::Stdio::null())
        .stdout(std::fs::File::create(&out_path)?)
        .stderr(std::fs::File::create(&err_path)?)
        .spawn()?;
    let exit = loop {
        if let Some(s) = child.try_wait()? {
            break s.code().map_or(Exit::Signal, Exit::Code);
        }
        if start.elapsed() > timeout {
            // Its own process only (the planner runs threads, no children).
            let _ = child.kill();
            let _ = child.wait();
            break Exit::TimedOut;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let wall = start.elapsed().as_secs_f64();
    let read = |p: &Path| std::fs::read_to_string(p).unwrap_or_default();
    Ok((exit, wall, read(&out_path), read(&err_path)))
}

fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

/// The summary of the records.
pub fn summarise(records: &[Record]) -> Summary {
    let mut families: Vec<FamilySummary> = Vec::new();
    for r in records {
        if !families.iter().any(|f| f.family == r.family) {
            families.push(FamilySummary {
                family: r.family.clone(),
                variants: 0,
                success: 0,
            });
        }
        if let Some(f) = families.iter_mut().find(|f| f.family == r.family) {
            f.variants += 1;
            f.success += usize::from(r.category == Category::Success);
        }
    }
    let categories = Category::ALL
        .iter()
        .map(|c| {
            (
                c.label().to_string(),
                records.iter().filter(|r| r.category == *c).count(),
            )
        })
        .collect();
    let mut walls: Vec<f64> = records.iter().map(|r| r.wall_s).collect();
    let mut ok: Vec<f64> = records
        .iter()
        .filter(|r| r.category == Category::Success)
        .map(|r| r.wall_s)
        .collect();
    Summary {
        variants: records.len(),
        success: records
            .iter()
            .filter(|r| r.category == Category::Success)
            .count(),
        families,
        categories,
        median_wall_s: median(&mut walls).unwrap_or(0.0),
        max_wall_s: walls.iter().copied().fold(0.0, f64::max),
        median_success_wall_s: median(&mut ok),
        redraws: records.iter().map(|r| r.redraws).sum(),
    }
}

/// The summary as printed: success per family, failures per category, times.
pub fn summary_lines(s: &Summary) -> Vec<String> {
    let mut out = vec![format!(
        "robustness: {} of {} variants plan and pass check",
        s.success, s.variants
    )];
    out.push(format!("{:<20} {:>8}", "family", "success"));
    for f in &s.families {
        out.push(format!(
            "{:<20} {:>8}",
            f.family,
            format!("{} of {}", f.success, f.variants)
        ));
    }
    out.push(format!("{:<26} {:>5}", "category", "count"));
    for (c, n) in &s.categories {
        out.push(format!("{c:<26} {n:>5}"));
    }
    out.push(format!(
        "plan wall time: median {:.1} s, max {:.1} s{}; {} draw(s) rejected",
        s.median_wall_s,
        s.max_wall_s,
        s.median_success_wall_s
            .map_or(String::new(), |m| format!(", median of successes {m:.1} s")),
        s.redraws
    ));
    out
}

/// One record as a line of progress.
pub fn record_line(r: &Record) -> String {
    let extra = match (&r.first_unsolved, &r.detail) {
        (Some(u), _) => format!(
            " {} ({}; worst row {} by {:.3e})",
            u.problem, u.status, u.worst_row, u.violation
        ),
        (None, Some(d)) if r.category != Category::Success => format!(" {d}"),
        _ => String::new(),
    };
    format!(
        "{:<24} {:<24} {:>7.1} s{extra}",
        r.name,
        r.category.label(),
        r.wall_s
    )
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// `robustness.csv`: one line per variant.
pub fn csv(records: &[Record]) -> String {
    let mut out = String::from(
        "name,family,category,exit_code,wall_s,problems_time_s,problems,first_unsolved,kind,worst_row,violation,redraws,changes,detail\n",
    );
    for r in records {
        let u = r.first_unsolved.as_ref();
        let fields = [
            r.name.clone(),
            r.family.clone(),
            r.category.label().to_string(),
            r.exit_code.map_or(String::new(), |c| c.to_string()),
            format!("{:.3}", r.wall_s),
            r.problems_time_s
                .map_or(String::new(), |t| format!("{t:.3}")),
            r.problems.to_string(),
            u.map_or(String::new(), |u| u.problem.clone()),
            u.map_or(String::new(), |u| u.kind.clone()),
            u.map_or(String::new(), |u| u.worst_row.clone()),
            u.map_or(String::new(), |u| format!("{:.3e}", u.violation)),
            r.redraws.to_string(),
            r.changes.join("; "),
            r.detail.clone().unwrap_or_default(),
        ];
        let line: Vec<String> = fields.iter().map(|f| csv_field(f)).collect();
        out.push_str(&line.join(","));
        out.push('\n');
    }
    out
}

/// Writes the variants into `OUT/variants`, plans each (`opts.jobs` at once) into
/// `OUT/runs/NAME`, calls `progress` with each record as it is known, and writes
/// `OUT/robustness.json` and `OUT/robustness.csv`.
pub fn run(opts: &Options, progress: &mut dyn FnMut(&Record)) -> anyhow::Result<Report> {
    use anyhow::Context;
    if opts.variants == 0 {
        anyhow::bail!("--variants: must be at least 1");
    }
    if opts.jobs == 0 {
        anyhow::bail!("--jobs: must be at least 1");
    }
    if opts.timeout.is_zero() {
        anyhow::bail!("--timeout: must be more than 0 s");
    }
    if let Some(f) = &opts.only {
        family_text(f).map_err(|e| anyhow::anyhow!("--only: {e}"))?;
    }
    let vdir = opts.out.join("variants");
    let rdir = opts.out.join("runs");
    for d in [&vdir, &rdir] {
        std::fs::create_dir_all(d)
            .with_context(|| format!("--out: output folder `{}` cannot be written", d.display()))?;
    }
    crate::files::write_atomic(opts.out.join(".robustness-probe"), b"")
        .and_then(|()| std::fs::remove_file(opts.out.join(".robustness-probe")))
        .with_context(|| {
            format!(
                "--out: output folder `{}` cannot be written",
                opts.out.display()
            )
        })?;
    let variants = generate_all(opts.variants, opts.seed, opts.only.as_deref())
        .map_err(|e| anyhow::anyhow!("generating the variants: {e}"))?;
    for v in &variants {
        let f = vdir.join(format!("{}.toml", v.name));
        crate::files::write_atomic(&f, v.text.as_bytes())
            .with_context(|| format!("cannot write {}", f.display()))?;
    }
    let next = std::sync::atomic::AtomicUsize::new(0);
    let (tx, rx) = std::sync::mpsc::channel::<(usize, std::io::Result<Record>)>();
    let mut records: Vec<Option<Record>> = vec![None; variants.len()];
    let mut first_error = None;
    std::thread::scope(|s| {
        for _ in 0..opts.jobs.min(variants.len()) {
            let tx = tx.clone();
            let (next, variants, vdir, rdir) = (&next, &variants, &vdir, &rdir);
            s.spawn(move || loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(v) = variants.get(i) else { break };
                let file = vdir.join(format!("{}.toml", v.name));
                let run_dir = rdir.join(&v.name);
                let r = run_one(&opts.command, &file, &run_dir, opts.timeout).map(
                    |(exit, wall, stdout, stderr)| {
                        let o = categorise(exit, &run_dir, &stdout, &stderr);
                        Record {
                            name: v.name.clone(),
                            family: v.family.clone(),
                            file: format!("variants/{}.toml", v.name),
                            seed: v.seed,
                            redraws: v.redraws,
                            changes: v.changes.clone(),
                            status: if o.category == Category::Success {
                                "success".into()
                            } else {
                                "failure".into()
                            },
                            category: o.category,
                            exit_code: match exit {
                                Exit::Code(c) => Some(c),
                                _ => None,
                            },
                            first_unsolved: o.first_unsolved,
                            wall_s: wall,
                            problems_time_s: o.problems_time_s,
                            problems: o.problems,
                            detail: o.detail,
                        }
                    },
                );
                if tx.send((i, r)).is_err() {
                    break;
                }
            });
        }
        drop(tx);
        for (i, r) in rx {
            match r {
                Ok(r) => {
                    progress(&r);
                    records[i] = Some(r);
                }
                Err(e) => {
                    first_error.get_or_insert(format!("running {}: {e}", variants[i].name));
                }
            }
        }
    });
    if let Some(e) = first_error {
        anyhow::bail!("{e}");
    }
    let records: Vec<Record> = records.into_iter().flatten().collect();
    let families = match &opts.only {
        Some(f) => vec![f.clone()],
        None => family_names().iter().map(|s| s.to_string()).collect(),
    };
    let report = Report {
        schema: SCHEMA.into(),
        settings: SettingsOut {
            variants: opts.variants,
            seed: opts.seed,
            timeout_s: opts.timeout.as_secs_f64(),
            jobs: opts.jobs,
            families,
            command: opts
                .command
                .iter()
                .map(|c| c.to_string_lossy().into_owned())
                .collect(),
            object_shift_mm: OBJECT_SHIFT_MM,
            to_shift_mm: TO_SHIFT_MM,
            min_gap_mm: MIN_GAP_MM,
            extra_probability: EXTRA_PROBABILITY,
            timing_probability: TIMING_PROBABILITY,
        },
        summary: summarise(&records),
        variants: records,
    };
    let json = opts.out.join("robustness.json");
    crate::files::write_json_atomic(&json, &report)
        .with_context(|| format!("cannot write {}", json.display()))?;
    let csv_file = opts.out.join("robustness.csv");
    crate::files::write_atomic(&csv_file, csv(&report.variants).as_bytes())
        .with_context(|| format!("cannot write {}", csv_file.display()))?;
    Ok(report)
}
