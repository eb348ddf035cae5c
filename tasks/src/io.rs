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

/// Whether `name` is a file of the planner's output set (`plan.json`,
/// `movement{k}_{kind}.svg`): the files a new set replaces or removes.
pub fn is_output_file(name: &str) -> bool {
    name == "plan.json"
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
