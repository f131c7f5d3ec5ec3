//! One writer per run name and folder: an advisory lock on `<out>/.NAME.lock`, held from a
//! run's first output to its commit, so that two runs of one scene into one folder cannot
//! commit a summary beside the other's CSV.

use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

/// Another process holds the run's name in the folder.
#[derive(Debug, thiserror::Error)]
#[error(
    "{}: run `{name}` is being written by another process{}; wait for it to end, or give another --out or name",
    dir.display(),
    holder.map(|p| format!(" (pid {p})")).unwrap_or_default()
)]
pub struct RunBusy {
    /// The output folder.
    pub dir: PathBuf,
    /// The run's name.
    pub name: String,
    /// The holder's PID, as it wrote it in the lock file (none if it has not yet).
    pub holder: Option<u32>,
}

/// The run name `name` held in the folder `dir` until dropped. Dropping it removes the lock
/// file (while still holding the lock), so a finished run leaves no trace; a killed run's lock
/// is released by the kernel, and its file is taken over by the next run.
#[derive(Debug)]
pub struct RunLock {
    file: std::fs::File,
    path: PathBuf,
}

/// Attempts at taking a lock whose file another run removes meanwhile.
const ATTEMPTS: usize = 8;

impl RunLock {
    /// Takes the name `name` in `dir`, or fails at once with [`RunBusy`] if another process
    /// holds it (refusing rather than waiting: a sweep's parallel runs have distinct names, so
    /// a clash is two commands writing the same results, which the user should hear of).
    pub fn acquire(dir: &Path, name: &str) -> anyhow::Result<RunLock> {
        let path = dir.join(format!(".{name}.lock"));
        let cannot = |e: std::io::Error| anyhow::anyhow!("cannot lock {}: {e}", path.display());
        for _ in 0..ATTEMPTS {
            let mut options = std::fs::OpenOptions::new();
            options.read(true).write(true).create(true).truncate(false);
            // A planted link or FIFO under the lock's name is refused, not followed or waited on.
            #[cfg(unix)]
            {
                use std::os::unix::fs::OpenOptionsExt;
                options
                    .custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK | libc::O_CLOEXEC)
                    .mode(0o666);
            }
            let mut file = options.open(&path).map_err(cannot)?;
            let meta = file.metadata().map_err(cannot)?;
            if !meta.is_file() {
                anyhow::bail!(
                    "cannot lock {}: it is {}, expected a regular file",
                    path.display(),
                    crate::input::kind_of(&meta.file_type())
                );
            }
            match file.try_lock() {
                Ok(()) => {}
                Err(std::fs::TryLockError::WouldBlock) => {
                    let mut text = String::new();
                    let _ = (&file).take(32).read_to_string(&mut text);
                    return Err(RunBusy {
                        dir: dir.to_path_buf(),
                        name: name.to_string(),
                        holder: text.trim().parse().ok(),
                    }
                    .into());
                }
                Err(std::fs::TryLockError::Error(e)) => return Err(cannot(e)),
            }
            // The holder before us removes the file when it is done: a lock on a file no
            // longer under its name guards nothing, so take the one that is there now.
            if !same_file(&meta, &path) {
                continue;
            }
            file.set_len(0).map_err(cannot)?;
            file.rewind().map_err(cannot)?;
            write!(file, "{}", std::process::id()).map_err(cannot)?;
            return Ok(RunLock { file, path });
        }
        anyhow::bail!(
            "cannot lock {}: it was replaced {ATTEMPTS} times while being taken",
            path.display()
        )
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// Whether `path` is still the file `meta` describes.
fn same_file(meta: &std::fs::Metadata, path: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        std::fs::symlink_metadata(path)
            .is_ok_and(|m| m.dev() == meta.dev() && m.ino() == meta.ino())
    }
    #[cfg(not(unix))]
    {
        let _ = (meta, path);
        true
    }
}

impl Drop for RunLock {
    fn drop(&mut self) {
        if let Ok(meta) = self.file.metadata()
            && same_file(&meta, &self.path)
        {
            let _ = std::fs::remove_file(&self.path);
        }
        // Closing the file releases the lock.
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_holder_of_a_run_name_is_refused_with_the_first_ones_pid() {
        let dir = tempfile::tempdir().unwrap();
        let first = RunLock::acquire(dir.path(), "circle").unwrap();
        let e = RunLock::acquire(dir.path(), "circle").unwrap_err();
        let busy = e.downcast_ref::<RunBusy>().expect("a RunBusy error");
        assert_eq!(busy.holder, Some(std::process::id()), "{e}");
        assert!(e.to_string().contains("run `circle`"), "{e}");
        // Another name in the same folder is free.
        let other = RunLock::acquire(dir.path(), "square").unwrap();
        drop(first);
        assert!(!dir.path().join(".circle.lock").exists());
        let again = RunLock::acquire(dir.path(), "circle").unwrap();
        drop((again, other));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[cfg(unix)]
    #[test]
    fn a_planted_link_under_the_lock_name_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let outside = dir.path().join("outside");
        std::fs::write(&outside, "keep").unwrap();
        std::os::unix::fs::symlink(&outside, dir.path().join(".circle.lock")).unwrap();
        let e = RunLock::acquire(dir.path(), "circle").unwrap_err();
        assert!(e.to_string().contains("cannot lock"), "{e}");
        assert_eq!(std::fs::read_to_string(&outside).unwrap(), "keep");
    }
}
