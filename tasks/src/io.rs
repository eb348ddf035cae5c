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
