//! The plan file on disk: reading it with errors that name the file, the output set that
//! `plan` writes (staged, then committed whole), and the robot file a plan pins.

use crate::files::{output_target, sha256_hex, write_atomic, COUNTER};
use crate::plan::{Plan, SCHEMA};
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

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
    let text = crate::files::read_bounded(path, crate::files::PLAN_FILE_LIMIT, "a plan file")
        .map_err(|source| PlanFileError::Io {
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

/// The 3D view of a plan, a file of the output set (`report::view` writes it).
pub const VIEW_FILE: &str = "view.html";

/// Whether the process `pid` may still be running, so that what it left in an output folder
/// (a staging folder, a temporary file) may still be in use (issue 25, item 10). This process
/// counts as running. On Linux a process runs while `/proc/PID` exists; where there is no
/// `/proc`, every process counts as running (leftovers are then never removed). A dead
/// process's pid taken again by another process keeps its leftovers until that one ends.
pub fn process_alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    if !Path::new("/proc/self").exists() {
        return true;
    }
    Path::new("/proc").join(pid.to_string()).exists()
}

/// The pid in a leftover's name (`.bimanual-staging.PID.N`, `.NAME.tmp.PID.N`): the second
/// last of its dot-separated parts.
fn pid_in(name: &str) -> Option<u32> {
    let mut parts = name.rsplit('.');
    parts.next()?.parse::<u64>().ok()?;
    parts.next()?.parse().ok()
}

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
/// the folder, removes what earlier runs left (staging folders and `.NAME.tmp.*` files of
/// processes that are gone: [`process_alive`]) and proves it writable before any solve; every
/// file of the set is written into a staging folder inside it (`.bimanual-staging.PID.N`);
/// [`OutputSet::commit`] then removes the files of the previous set that the new one lacks and
/// moves the new files in. A run that fails before the commit leaves the previous set
/// untouched (the staging folder is removed when the set is dropped). Two runs into one folder
/// at once (issue 25, item 10) leave each other's staging folder alone; each commits its own
/// set, and the folder holds the set of the one that commits last.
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
            // What a process that is gone left (killed: its Drop never ran); a live one's
            // staging folder and temporary files are in use.
            let gone = pid_in(&name).is_some_and(|pid| !process_alive(pid));
            let (is_dir, is_file) = e
                .file_type()
                .map_or((false, false), |t| (t.is_dir(), t.is_file()));
            if name.starts_with(STAGING_PREFIX) && is_dir {
                if gone {
                    let _ = std::fs::remove_dir_all(&path);
                }
            } else if name.starts_with('.') && name.contains(".tmp.") && is_file {
                if gone {
                    let _ = std::fs::remove_file(&path);
                }
            } else if is_output_file(&name) || name == VIEW_FILE {
                // A file of the set that cannot be replaced (a directory, a FIFO, a device, a
                // link to one) is refused now, before anything is solved.
                output_target(&path).map_err(|err| {
                    std::io::Error::new(err.kind(), format!("`{name}` in it: {err}"))
                })?;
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
        // Every destination must take its file before anything is removed or moved: a regular
        // file or nothing, or a symbolic link whose target is written (issue 25, item 9).
        let mut targets = Vec::new();
        for name in &names {
            let to = self.dir.join(name);
            let target = output_target(&to).map_err(|err| {
                std::io::Error::new(
                    err.kind(),
                    format!("`{}` in it: {err}", name.to_string_lossy()),
                )
            })?;
            targets.push(target != to);
        }
        for e in std::fs::read_dir(&self.dir)?.flatten() {
            let name = e.file_name();
            if is_output_file(&name.to_string_lossy()) && !names.contains(&name) {
                std::fs::remove_file(e.path())?;
            }
        }
        // plan.json last: a reader that finds the new plan finds its plots.
        let mut names: Vec<(std::ffi::OsString, bool)> = names.into_iter().zip(targets).collect();
        names.sort_by_key(|(n, _)| n == "plan.json");
        let mut out = Vec::new();
        for (name, linked) in names {
            let to = self.dir.join(&name);
            let from = self.staging.join(&name);
            if linked {
                // Through a symbolic link: its target is written, the link kept.
                write_atomic(&to, &std::fs::read(&from)?)?;
                std::fs::remove_file(&from)?;
            } else {
                std::fs::rename(&from, &to)?;
            }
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

/// The file `robot` (the robot file as the scenario resolved it, or the scenario file) named
/// relative to the folder `dir` where the plan is written (issue 12, item 5; issue 25), so
/// that `check` finds it from the plan file wherever it runs; absolute when no relative path
/// exists (another drive). `builtin:aros` stays as it is.
pub fn path_from(robot: &str, dir: &Path) -> String {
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
        let text =
            crate::files::read_bounded(&file, crate::files::ROBOT_FILE_LIMIT, "a robot file")
                .map_err(|e| RobotPinError::Robot {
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
