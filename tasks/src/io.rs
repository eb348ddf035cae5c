//! Files: atomic writes (a reader sees the old file or the new one, never a half-written one)
//! and reading a plan file with errors that name the file.

use crate::plan::{Plan, SCHEMA};
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Writes `bytes` to `path` atomically: into a new temporary file in the same directory
/// (`.NAME.tmp.PID.N`), flushed to disk (fsync), then renamed over `path`. On any error the
/// temporary file is removed and an existing file at `path` is left as it was.
pub fn write_atomic(path: impl AsRef<Path>, bytes: &[u8]) -> std::io::Result<()> {
    let path = path.as_ref();
    let name = path.file_name().ok_or_else(|| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("`{}` has no file name", path.display()),
        )
    })?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let tmp = dir.join(format!(
        ".{}.tmp.{}.{n}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        let mut file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
        return result;
    }
    // Make the rename itself durable where the platform allows it (best effort).
    if let Ok(d) = std::fs::File::open(&dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// Serialises `value` as pretty JSON (with a final newline) and writes it with
/// [`write_atomic`]. A serialisation error is an `InvalidData` error and nothing is written.
pub fn write_json_atomic<T: Serialize + ?Sized>(
    path: impl AsRef<Path>,
    value: &T,
) -> std::io::Result<()> {
    let mut bytes = serde_json::to_vec_pretty(value)
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))?;
    bytes.push(b'\n');
    write_atomic(path, &bytes)
}

/// Why a plan file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum PlanFileError {
    /// The file could not be read.
    #[error("cannot read plan file `{path}`: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// The file is not a valid plan in JSON.
    #[error("plan file `{path}`, line {line}, column {column}: {message}")]
    Json {
        /// The file.
        path: PathBuf,
        /// Line (1-based).
        line: usize,
        /// Column (1-based).
        column: usize,
        /// What serde_json says.
        message: String,
    },
    /// The file has another schema.
    #[error("plan file `{path}` has schema `{found}`, expected `{SCHEMA}`")]
    Schema {
        /// The file.
        path: PathBuf,
        /// The schema it has.
        found: String,
    },
}

/// Reads and parses a plan file, rejecting a `schema` other than [`SCHEMA`].
pub fn read_plan(path: impl AsRef<Path>) -> Result<Plan, PlanFileError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|source| PlanFileError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    // The schema first, so that a plan of another version says so rather than failing on a
    // field.
    if let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) {
        if let Some(s) = v.get("schema").and_then(|s| s.as_str()) {
            if s != SCHEMA {
                return Err(PlanFileError::Schema {
                    path: path.to_path_buf(),
                    found: s.to_string(),
                });
            }
        }
    }
    let plan: Plan = serde_json::from_str(&text).map_err(|e| PlanFileError::Json {
        path: path.to_path_buf(),
        line: e.line(),
        column: e.column(),
        message: e.to_string(),
    })?;
    if plan.schema != SCHEMA {
        return Err(PlanFileError::Schema {
            path: path.to_path_buf(),
            found: plan.schema,
        });
    }
    Ok(plan)
}

/// Prefix of the staging folder of an output set inside the output folder.
pub const STAGING_PREFIX: &str = ".bimanual-staging.";

/// Where `plan` keeps a plan that fails its own check, in the output folder: it is not part
/// of a new set, and a set that replaces the previous one removes it.
pub const FAILED_PLAN: &str = "plan.failed.json";

/// Whether `name` is a file of the planner's output set (`plan.json`,
/// `movement{k}_{kind}.svg`, and [`FAILED_PLAN`] of an earlier run): the files a new set
/// replaces or removes.
pub fn is_output_file(name: &str) -> bool {
    name == "plan.json"
        || name == FAILED_PLAN
        || (name.starts_with("movement")
            && name.ends_with(".svg")
            && name["movement".len()..]
                .split('_')
                .next()
                .is_some_and(|k| !k.is_empty() && k.bytes().all(|b| b.is_ascii_digit())))
}

/// The output set of `plan` being written (issue 12, item 7): [`OutputSet::prepare`] makes
/// the folder, removes what earlier runs left (staging folders and `.NAME.tmp.*` files) and
/// proves it writable before any solve; every file of the set is written into a staging folder
/// inside it; [`OutputSet::commit`] then removes the files of the previous set that the new one
/// lacks and moves the new files in. A run that fails before the commit leaves the previous
/// set untouched (the staging folder is removed when the set is dropped).
#[derive(Debug)]
pub struct OutputSet {
    dir: PathBuf,
    staging: PathBuf,
    committed: bool,
}

impl OutputSet {
    /// Makes `dir` (and its parents), cleans leftovers of earlier runs, and creates the staging
    /// folder: an error here means the folder cannot take the output.
    pub fn prepare(dir: impl AsRef<Path>) -> std::io::Result<Self> {
        let dir = dir.as_ref().to_path_buf();
        std::fs::create_dir_all(&dir)?;
        for e in std::fs::read_dir(&dir)?.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            let path = e.path();
            if name.starts_with(STAGING_PREFIX) && path.is_dir() {
                let _ = std::fs::remove_dir_all(&path);
            } else if name.starts_with('.') && name.contains(".tmp.") && path.is_file() {
                let _ = std::fs::remove_file(&path);
            }
        }
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let staging = dir.join(format!("{STAGING_PREFIX}{}.{n}", std::process::id()));
        std::fs::create_dir(&staging)?;
        // Creating a folder may succeed where writing a file does not (quota, full disk).
        write_atomic(staging.join(".probe"), b"probe")?;
        std::fs::remove_file(staging.join(".probe"))?;
        Ok(Self {
            dir,
            staging,
            committed: false,
        })
    }

    /// Where the files of the set are written.
    pub fn staging(&self) -> &Path {
        &self.staging
    }

    /// Replaces the previous set by the staged one: files of the previous set that the new one
    /// lacks are removed, then each staged file is renamed into the folder. Returns the new
    /// set's paths in the folder.
    pub fn commit(mut self) -> std::io::Result<Vec<PathBuf>> {
        let mut names: Vec<std::ffi::OsString> = std::fs::read_dir(&self.staging)?
            .map(|e| e.map(|e| e.file_name()))
            .collect::<Result<_, _>>()?;
        names.sort();
        for e in std::fs::read_dir(&self.dir)?.flatten() {
            let name = e.file_name();
            if is_output_file(&name.to_string_lossy()) && !names.contains(&name) {
                std::fs::remove_file(e.path())?;
            }
        }
        // plan.json last: a reader that finds the new plan finds its plots.
        names.sort_by_key(|n| n == "plan.json");
        let mut out = Vec::new();
        for name in names {
            let to = self.dir.join(&name);
            std::fs::rename(self.staging.join(&name), &to)?;
            out.push(to);
        }
        if let Ok(d) = std::fs::File::open(&self.dir) {
            let _ = d.sync_all();
        }
        self.committed = true;
        let _ = std::fs::remove_dir_all(&self.staging);
        Ok(out)
    }
}

impl Drop for OutputSet {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
    }
}

/// SHA-256 of `bytes`, as 64 lowercase hex digits.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The robot file `robot` (as the scenario resolved it) named relative to the folder `dir`
/// where the plan is written (issue 12, item 5), so that `check` finds it from the plan file
/// wherever it runs; absolute when no relative path exists (another drive). `builtin:aros`
/// stays as it is.
pub fn robot_path_from(robot: &str, dir: &Path) -> String {
    if robot == "builtin:aros" {
        return robot.to_string();
    }
    let (Ok(file), Ok(dir)) = (std::fs::canonicalize(robot), std::fs::canonicalize(dir)) else {
        return std::path::absolute(robot)
            .map_or_else(|_| robot.to_string(), |p| p.display().to_string());
    };
    let (f, d): (Vec<_>, Vec<_>) = (file.components().collect(), dir.components().collect());
    let common = f.iter().zip(&d).take_while(|(a, b)| a == b).count();
    if common == 0 {
        return file.display().to_string();
    }
    let mut rel = PathBuf::new();
    for _ in common..d.len() {
        rel.push("..");
    }
    for c in &f[common..] {
        rel.push(c);
    }
    rel.display().to_string()
}

/// Why the robot of a plan cannot be had (issue 12, item 5).
#[derive(Debug, thiserror::Error)]
pub enum RobotPinError {
    /// The robot file cannot be read or is not a valid description.
    #[error("plan `{plan}`: robot file `{robot}`: {message}")]
    Robot {
        /// The plan file.
        plan: PathBuf,
        /// The robot file, resolved against the plan's folder.
        robot: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The robot description is not the one the plan was made with.
    #[error("plan `{plan}` was made with the robot of SHA-256 {recorded}, but `{robot}` has SHA-256 {found}: the plan is not checked against another robot")]
    Hash {
        /// The plan file.
        plan: PathBuf,
        /// The robot file (or `builtin:aros`).
        robot: String,
        /// The hash the plan records.
        recorded: String,
        /// The hash of the description found.
        found: String,
    },
}

/// The robot a plan was made with: `builtin:aros`, or the plan's robot file resolved against
/// the folder of the plan file `plan_path`; its text must have the SHA-256 the plan records.
pub fn plan_robot(plan: &Plan, plan_path: &Path) -> Result<robot_model::Robot, RobotPinError> {
    let (text, name, file) = if plan.robot == "builtin:aros" {
        (
            robot_model::AROS_TOML.to_string(),
            plan.robot.clone(),
            PathBuf::from(&plan.robot),
        )
    } else {
        let dir = match plan_path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let file = dir.join(&plan.robot);
        let text = std::fs::read_to_string(&file).map_err(|e| RobotPinError::Robot {
            plan: plan_path.to_path_buf(),
            robot: file.clone(),
            message: format!("cannot read it: {e}"),
        })?;
        (text, file.display().to_string(), file)
    };
    let found = sha256_hex(text.as_bytes());
    if found != plan.robot_sha256 {
        return Err(RobotPinError::Hash {
            plan: plan_path.to_path_buf(),
            robot: name,
            recorded: plan.robot_sha256.clone(),
            found,
        });
    }
    robot_model::Robot::from_toml_str(&text).map_err(|e| RobotPinError::Robot {
        plan: plan_path.to_path_buf(),
        robot: file,
        message: e.to_string(),
    })
}

/// Why a golden file cannot be used (issue 12, item 10): the file and the field at fault.
#[derive(Debug, thiserror::Error)]
#[error("golden file `{path}`: {field}{message}")]
pub struct GoldenFileError {
    /// The file.
    pub path: PathBuf,
    /// The field's path (`tolerances.kkt`, `problems[3].name`) followed by `: `, or empty.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

/// Reads a golden file and validates it: its schema, JSON with no unknown or repeated field,
/// every tolerance finite and non-negative, every problem named once with a finite objective.
pub fn read_golden(path: impl AsRef<Path>) -> Result<crate::regress::Golden, GoldenFileError> {
    use crate::regress::{Golden, GOLDEN_SCHEMA, GOLDEN_SCHEMA_V1};
    let path = path.as_ref();
    // Schema 2 (issue 14) adds provenance, answers and terms; schema 1 is still read.
    let schema_ok = |s: &str| s == GOLDEN_SCHEMA || s == GOLDEN_SCHEMA_V1;
    let err = |field: &str, message: String| GoldenFileError {
        path: path.to_path_buf(),
        field: if field.is_empty() {
            String::new()
        } else {
            format!("`{field}`: ")
        },
        message,
    };
    let text =
        std::fs::read_to_string(path).map_err(|e| err("", format!("cannot read it: {e}")))?;
    let json =
        |e: serde_json::Error| err("", format!("line {}, column {}: {e}", e.line(), e.column()));
    let v: serde_json::Value = serde_json::from_str(&text).map_err(json)?;
    if let Some(s) = v.get("schema").and_then(|s| s.as_str()) {
        if !schema_ok(s) {
            return Err(err(
                "schema",
                format!("is `{s}`, expected `{GOLDEN_SCHEMA}` (or `{GOLDEN_SCHEMA_V1}`)"),
            ));
        }
    }
    // Unknown fields: the record's types accept extra fields, a golden file must not have any.
    let known = |value: &serde_json::Value, field: &str, keys: &[&str]| {
        if let Some(o) = value.as_object() {
            if let Some(k) = o.keys().find(|k| !keys.contains(&k.as_str())) {
                return Err(err(
                    field,
                    format!("unknown field `{k}` (known: {})", keys.join(", ")),
                ));
            }
        }
        Ok(())
    };
    known(
        &v,
        "",
        &[
            "schema",
            "scenario",
            "solver",
            "provenance",
            "tolerances",
            "problems",
        ],
    )?;
    known(
        &v["tolerances"],
        "tolerances",
        &[
            "objective_rel",
            "objective_abs",
            "feasibility",
            "kkt",
            "posture",
        ],
    )?;
    if let Some(ps) = v["problems"].as_array() {
        for (i, p) in ps.iter().enumerate() {
            known(
                p,
                &format!("problems[{i}]"),
                &[
                    "name",
                    "n",
                    "m",
                    "status",
                    "objective",
                    "max_violation",
                    "kkt_residual",
                    "terms",
                    "x",
                ],
            )?;
        }
    }
    // serde_json keeps the last of a repeated key in a `Value`; the typed parse refuses it.
    let g: Golden = serde_json::from_str(&text).map_err(json)?;
    if !schema_ok(&g.schema) {
        return Err(err(
            "schema",
            format!(
                "is `{}`, expected `{GOLDEN_SCHEMA}` (or `{GOLDEN_SCHEMA_V1}`)",
                g.schema
            ),
        ));
    }
    let t = &g.tolerances;
    for (f, x) in [
        ("objective_rel", t.objective_rel),
        ("objective_abs", t.objective_abs),
        ("feasibility", t.feasibility),
        ("kkt", t.kkt),
        ("posture", t.posture),
    ] {
        if !(x >= 0.0 && x.is_finite()) {
            return Err(err(
                &format!("tolerances.{f}"),
                format!("is {x}, expected a finite number >= 0"),
            ));
        }
    }
    if g.problems.is_empty() {
        return Err(err(
            "problems",
            "is empty: a record has at least one problem".into(),
        ));
    }
    for (i, p) in g.problems.iter().enumerate() {
        if let Some(j) = g.problems[..i].iter().position(|q| q.name == p.name) {
            return Err(err(
                &format!("problems[{i}].name"),
                format!("`{}` is recorded twice (also problems[{j}])", p.name),
            ));
        }
        if !p.objective.is_finite() {
            return Err(err(
                &format!("problems[{i}].objective"),
                format!("is {}, expected a finite number", p.objective),
            ));
        }
        if !(p.max_violation >= 0.0 && p.max_violation.is_finite()) {
            return Err(err(
                &format!("problems[{i}].max_violation"),
                format!("is {}, expected a finite number >= 0", p.max_violation),
            ));
        }
    }
    Ok(g)
}
