//! Files that are complete or absent. Every output of clutchsim (recordings, CSV, JSON, model
//! files) is written under a temporary name in its own folder, synced, and renamed into place;
//! an error or Ctrl-C deletes the temporary file, so a reader never sees half a file.

use std::fs::File;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// A file that could not be written.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// The folder to write into does not exist (bad input: exit code 2).
    #[error("cannot write {path}: the folder {folder} does not exist")]
    MissingFolder {
        /// The file asked for.
        path: PathBuf,
        /// Its folder.
        folder: PathBuf,
    },
    /// Any other IO failure.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file asked for.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

/// Distinguishes temporary files of several writes within one process.
static COUNTER: AtomicU64 = AtomicU64::new(0);

/// The temporary name `target` is written under until it is complete:
/// `.NAME.partial-PID-N`, in the same folder, so the final rename cannot cross file systems.
pub fn partial_path(target: &Path) -> PathBuf {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    target.with_file_name(format!(
        ".{name}.partial-{}-{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ))
}

/// Checks that `path`'s folder exists, so the error names the folder, not a temporary file.
pub fn ensure_folder(path: &Path) -> Result<(), WriteError> {
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => return Ok(()),
    };
    if folder.is_dir() {
        Ok(())
    } else {
        Err(WriteError::MissingFolder {
            path: path.to_owned(),
            folder: folder.to_owned(),
        })
    }
}

/// Writes `bytes` to `path`: temporary file, sync, rename. On failure nothing is left behind.
pub fn write(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    ensure_folder(path)?;
    let tmp = partial_path(path);
    let result = File::create_new(&tmp)
        .and_then(|mut f| {
            f.write_all(bytes)?;
            f.sync_all()
        })
        .and_then(|()| std::fs::rename(&tmp, path));
    result.map_err(|source| {
        discard(&tmp);
        WriteError::Io {
            path: path.to_owned(),
            source,
        }
    })
}

/// Moves a finished temporary file (written by someone else, e.g. the Rerun SDK) into place,
/// after syncing it.
pub fn commit(tmp: &Path, target: &Path) -> Result<(), WriteError> {
    let result = File::open(tmp)
        .and_then(|f| f.sync_all())
        .and_then(|()| std::fs::rename(tmp, target));
    result.map_err(|source| {
        discard(tmp);
        WriteError::Io {
            path: target.to_owned(),
            source,
        }
    })
}

/// Deletes a temporary file, if it exists.
pub fn discard(tmp: &Path) {
    // Best effort: the file may never have been created.
    let _ = std::fs::remove_file(tmp);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_write_is_complete_and_leaves_no_temporary_file() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("out.csv");
        write(&path, b"a,b\n").expect("writes");
        assert_eq!(std::fs::read(&path).expect("reads"), b"a,b\n");
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .expect("lists")
            .map(|e| e.expect("entry").file_name())
            .collect();
        assert_eq!(names, ["out.csv"]);
    }

    #[test]
    fn a_missing_folder_is_named() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("nope").join("out.csv");
        let e = write(&path, b"x").expect_err("no folder");
        assert!(matches!(e, WriteError::MissingFolder { .. }), "{e}");
        assert!(e.to_string().contains("nope does not exist"), "{e}");
    }
}
