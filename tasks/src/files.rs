//! Files: bounded reads of the user's files (regular files only, of a bounded size), atomic
//! writes into regular files only (a reader sees the old file or the new one, never a
//! half-written one) and content hashes. The bottom of the crate: it uses no other stage.

use serde::Serialize;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Numbers temporary and staging names apart within one process.
pub(crate) static COUNTER: AtomicU64 = AtomicU64::new(0);

/// One mebibyte.
const MIB: u64 = 1 << 20;

/// The largest plan file read (`check`, `view`): 64 MiB. The toy-vehicle plan at N_T = 20 is
/// 160 kB and grows about linearly with N_T: some 8 MB at the largest N_T (1000).
pub const PLAN_FILE_LIMIT: u64 = 64 * MIB;
/// The largest golden file read (`regress --golden`): 64 MiB, as a plan (it records each
/// problem's answer, far less than a plan's samples: the shipped records are 5 to 9 kB).
pub const GOLDEN_FILE_LIMIT: u64 = 64 * MIB;
/// The largest scenario file read (`plan`, `compare`, `regress`, `check-terms`, `view
/// --scenario`): 4 MiB. The shipped scenarios are 3 to 5 kB.
pub const SCENARIO_FILE_LIMIT: u64 = 4 * MIB;
/// The largest robot file read (a scenario's `robot`, a plan's robot): 4 MiB. The shipped
/// `robot-model/data/aros.toml` is 5.4 kB.
pub const ROBOT_FILE_LIMIT: u64 = 4 * MIB;

/// What kind of file `t` is, in words (`a directory`, `a FIFO`, ...).
fn kind_of(t: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if t.is_dir() {
        "a directory"
    } else if t.is_symlink() {
        "a symbolic link"
    } else if t.is_file() {
        "a regular file"
    } else {
        "not a file"
    }
}

fn size_in_words(bytes: u64) -> String {
    format!("{:.1} MiB ({bytes} bytes)", bytes as f64 / MIB as f64)
}

/// Reads the user's file `path` as UTF-8 text, bounded (issue 25, item 8): anything but a
/// regular file after following symbolic links (a directory, a device such as `/dev/zero`, a
/// FIFO, a socket) is refused before it is opened, and so is a file larger than `limit` bytes
/// (`what` names the kind of file in that message: `a scenario`); a file that grows past the
/// limit while it is read is refused too. The message does not repeat the path: every caller
/// names the file (`cannot read scenario `s.toml`: it is a FIFO, not a regular file`). A
/// missing file gives the OS's own error.
pub fn read_bounded(path: impl AsRef<Path>, limit: u64, what: &str) -> std::io::Result<String> {
    let path = path.as_ref();
    let invalid = |m: String| std::io::Error::new(std::io::ErrorKind::InvalidInput, m);
    let too_large = |size: u64| {
        invalid(format!(
            "its size, {}, is above the limit of {} for {what}",
            size_in_words(size),
            if limit / MIB * MIB == limit {
                format!("{} MiB", limit / MIB)
            } else {
                format!("{limit} bytes")
            }
        ))
    };
    // The type first, without opening it: opening a FIFO would wait for a writer.
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(invalid(format!(
            "it is {}, not a regular file",
            kind_of(meta.file_type())
        )));
    }
    if meta.len() > limit {
        return Err(too_large(meta.len()));
    }
    let file = std::fs::File::open(path)?;
    // It may have been replaced between the two looks: the open file itself decides.
    let meta = file.metadata()?;
    if !meta.is_file() {
        return Err(invalid(format!(
            "it is {}, not a regular file",
            kind_of(meta.file_type())
        )));
    }
    let mut bytes = Vec::with_capacity(meta.len().min(limit) as usize);
    file.take(limit.saturating_add(1)).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(too_large(bytes.len() as u64));
    }
    String::from_utf8(bytes).map_err(|_| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "stream did not contain valid UTF-8",
        )
    })
}

/// The most symbolic links followed from one output path (Linux's own limit, `ELOOP`).
const MAX_LINKS: usize = 40;

/// The file an output at `path` is written to (issue 25, item 9): `path` itself when it does
/// not exist or is a regular file; through a symbolic link (and a chain of them), the file it
/// finally names, which must itself be absent or a regular file: the link is kept and its
/// target replaced. Anything else (a directory, a device such as `/dev/null`, a FIFO, a socket)
/// is refused, so that no output is renamed over it. The message does not repeat the path
/// (every caller names it).
pub fn output_target(path: impl AsRef<Path>) -> std::io::Result<PathBuf> {
    let mut at = path.as_ref().to_path_buf();
    for _ in 0..=MAX_LINKS {
        let meta = match std::fs::symlink_metadata(&at) {
            Ok(m) => m,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(at),
            Err(e) => return Err(e),
        };
        let t = meta.file_type();
        if t.is_file() {
            return Ok(at);
        }
        if !t.is_symlink() {
            let through = if at == path.as_ref() {
                String::new()
            } else {
                format!("a symbolic link to `{}`, which is ", at.display())
            };
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!(
                    "it is {through}{}, not a regular file: an output is written into a regular file only",
                    kind_of(t)
                ),
            ));
        }
        let link = std::fs::read_link(&at)?;
        at = match at.parent() {
            Some(d) if link.is_relative() => d.join(link),
            _ => link,
        };
    }
    Err(std::io::Error::new(
        std::io::ErrorKind::InvalidInput,
        format!("more than {MAX_LINKS} symbolic links in a chain"),
    ))
}

/// Writes `bytes` to `path` atomically: into a new temporary file in the same directory
/// (`.NAME.tmp.PID.N`), flushed to disk (fsync), then renamed over `path`. On any error the
/// temporary file is removed and an existing file at `path` is left as it was. Only a regular
/// file is replaced: a path that is a directory, a device or a FIFO is refused, and through a
/// symbolic link the link's target is written, the link kept ([`output_target`]).
pub fn write_atomic(path: impl AsRef<Path>, bytes: &[u8]) -> std::io::Result<()> {
    let path = output_target(path.as_ref())?;
    let path = path.as_path();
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

/// SHA-256 of `bytes`, as 64 lowercase hex digits.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}
