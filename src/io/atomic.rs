//! Whole-or-nothing file output: write a temporary file next to the target, then rename it over
//! the target. A rename within one folder is atomic on the platforms we target, so a reader (or a
//! user after a crash or Ctrl-C) sees either the old file, or no file, or the complete new one.

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use super::IoError;

/// Distinguishes temporary names of concurrent writes from one process (e.g. threads writing
/// frames); the pid alone would only separate processes.
static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// The folder `path` would be written into (`.` for a bare file name).
fn output_folder(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Checks that the folder `path` would be written into exists, so that a command can refuse a
/// mistyped output before it spends minutes on the work: [`IoError::MissingDirectory`] if not.
pub fn check_output_folder(path: impl AsRef<Path>) -> Result<(), IoError> {
    let path = path.as_ref();
    let dir = output_folder(path);
    if dir.is_dir() {
        Ok(())
    } else {
        Err(IoError::MissingDirectory {
            path: path.to_path_buf(),
            dir,
        })
    }
}

/// Writes `path` atomically: `write` fills a buffered writer on a temporary file in the same
/// folder (named `.<name>.tmp-<pid>-<n>`), which is flushed, synced and renamed onto `path` only
/// if `write` succeeds. On any error the temporary file is removed and `path` is left as it was.
///
/// A missing parent folder gives [`IoError::MissingDirectory`]; other failures give
/// [`IoError::Write`] naming `path` (not the temporary name, which would confuse a user).
///
/// `write` returns `std::io::Result` so that any encoder can be used; wrap other error types
/// with [`std::io::Error::other`].
pub fn write_atomic<F>(path: impl AsRef<Path>, write: F) -> Result<(), IoError>
where
    F: FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
{
    let path = path.as_ref();
    let write_err = |cause: std::io::Error| IoError::Write {
        path: path.to_path_buf(),
        cause,
    };
    let Some(name) = path.file_name() else {
        return Err(write_err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "not a file name",
        )));
    };
    check_output_folder(path)?;
    let dir = output_folder(path);

    let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    let mut temp_name = std::ffi::OsString::from(".");
    temp_name.push(name);
    temp_name.push(format!(".tmp-{}-{n}", std::process::id()));
    let temp = dir.join(temp_name);

    // create_new: never clobber a file we did not create (e.g. a stale temp of another process).
    let file = OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&temp)
        .map_err(write_err)?;

    let result = (|| {
        let mut out = BufWriter::new(file);
        write(&mut out)?;
        out.flush()?;
        let file = out.into_inner().map_err(|e| e.into_error())?;
        // Without the sync a power loss after the rename could leave an empty file under the
        // final name on some file systems, which is exactly what the temp file is meant to avoid.
        file.sync_all()?;
        drop(file);
        std::fs::rename(&temp, path)
    })();

    if let Err(e) = result {
        // Best effort: the original error is what matters to the user.
        let _ = std::fs::remove_file(&temp);
        return Err(write_err(e));
    }
    Ok(())
}

/// Writes `bytes` to `path` atomically; see [`write_atomic`].
pub fn write_bytes_atomic(path: impl AsRef<Path>, bytes: &[u8]) -> Result<(), IoError> {
    write_atomic(path, |w| w.write_all(bytes))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A fresh empty folder under the system temp dir, removed on drop.
    pub(crate) struct TempDir(pub PathBuf);

    impl TempDir {
        pub(crate) fn new(tag: &str) -> Self {
            static N: AtomicU64 = AtomicU64::new(0);
            let dir = std::env::temp_dir().join(format!(
                "closeup-io-test-{tag}-{}-{}",
                std::process::id(),
                N.fetch_add(1, Ordering::Relaxed)
            ));
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir).unwrap();
            TempDir(dir)
        }

        pub(crate) fn join(&self, name: &str) -> PathBuf {
            self.0.join(name)
        }

        pub(crate) fn entries(&self) -> Vec<String> {
            let mut v: Vec<String> = std::fs::read_dir(&self.0)
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect();
            v.sort();
            v
        }
    }

    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    #[test]
    fn writes_and_replaces() {
        let dir = TempDir::new("atomic");
        let p = dir.join("out.txt");
        write_bytes_atomic(&p, b"first").unwrap();
        write_bytes_atomic(&p, b"second").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"second");
        assert_eq!(dir.entries(), vec!["out.txt"]);
    }

    #[test]
    fn failed_write_leaves_old_file_and_no_temp() {
        let dir = TempDir::new("atomic-fail");
        let p = dir.join("out.txt");
        write_bytes_atomic(&p, b"old").unwrap();
        let err = write_atomic(&p, |w| {
            w.write_all(b"partial")?;
            Err(std::io::Error::other("encoder exploded"))
        })
        .unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.contains("out.txt") && msg.contains("encoder exploded"),
            "{msg}"
        );
        assert_eq!(std::fs::read(&p).unwrap(), b"old");
        assert_eq!(dir.entries(), vec!["out.txt"]);
    }

    #[test]
    fn missing_folder_is_named() {
        let dir = TempDir::new("atomic-missing");
        let p = dir.join("nope").join("out.png");
        let err = write_bytes_atomic(&p, b"x").unwrap_err();
        assert!(matches!(err, IoError::MissingDirectory { .. }));
        let msg = err.to_string();
        assert!(msg.contains("out.png") && msg.contains("nope") && msg.contains("does not exist"));
        assert!(!msg.contains('\n'));
    }

    #[test]
    fn target_is_a_directory() {
        let dir = TempDir::new("atomic-dir");
        std::fs::create_dir(dir.join("sub")).unwrap();
        let err = write_bytes_atomic(dir.join("sub"), b"x").unwrap_err();
        assert!(matches!(err, IoError::Write { .. }), "{err}");
        assert_eq!(dir.entries(), vec!["sub"]);
    }
}
