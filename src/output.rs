//! Writing output files so that a file under its final name is always complete, and an earlier
//! run's results stay until the new ones replace them.
//!
//! Each output is written to a fresh temporary file in the output directory, created
//! exclusively (`.NAME.PID.XXXXXX.partial`: never an existing file or a planted symlink), and
//! renamed over `NAME` once finished; a temporary file that is never committed is removed when
//! dropped. A run commits its files together ([`commit_run`]) while it holds its name in the
//! folder ([`RunLock`]): the earlier summary goes first, the new summary last, so a summary on
//! disk always vouches for the files beside it.
//!
//! Two kinds of output path are told apart:
//!
//! - A file inside an output folder (`<out>/NAME.csv`, a sweep's `table.csv`): the name is the
//!   program's own, so whatever stands there (an earlier result, a symbolic link planted by
//!   someone sharing the folder) is replaced by the rename, never followed. Following a planted
//!   link would let anyone who can write the folder redirect a run's writes to any file the
//!   user may write; replacing it keeps every write inside the folder.
//! - A file the user names (`twmr plot --out FILE`, `twmr bench --csv FILE`): see
//!   [`write_output_file`]. The user chose that path, so a link there is the user's and is
//!   written through, and a device is written into rather than replaced.
//!
//! The PID in a temporary file's name lets a later run remove what a killed run left behind
//! ([`remove_dead_partials`]) without touching a live writer's files.

use std::path::{Path, PathBuf};

use anyhow::Context;

mod lock;
mod target;

pub use lock::{RunBusy, RunLock};
pub use target::{OutputTarget, output_target, write_output_file};

/// An output being written: its final path and the temporary file it is written to.
#[derive(Debug)]
pub struct PartialFile {
    path: PathBuf,
    temp: tempfile::NamedTempFile,
}

impl PartialFile {
    /// Creates the temporary file of the output `path`, beside it.
    pub fn new(path: &Path) -> anyhow::Result<Self> {
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mut builder = tempfile::Builder::new();
        // Outputs get the usual mode of a new file (0o666 less the umask), not a temporary
        // file's 0o600: results on a shared machine stay readable by the group.
        #[cfg(unix)]
        builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
        let temp = builder
            .prefix(&format!(".{name}.{}.", std::process::id()))
            .suffix(".partial")
            .tempfile_in(dir)
            .with_context(|| format!("cannot create a temporary file for {}", path.display()))?;
        Ok(PartialFile {
            path: path.to_path_buf(),
            temp,
        })
    }

    /// The final path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Where to write until the file is complete.
    pub fn partial(&self) -> &Path {
        self.temp.path()
    }

    /// The file is complete: rename it over its final path.
    pub fn commit(self) -> anyhow::Result<PathBuf> {
        let path = self.path;
        self.temp
            .persist(&path)
            .map_err(|e| e.error)
            .with_context(|| format!("cannot write {}", path.display()))?;
        Ok(path)
    }
}

/// Writes `contents` to `path` atomically (via [`PartialFile`]).
pub fn write_atomically(path: &Path, contents: impl AsRef<[u8]>) -> anyhow::Result<PathBuf> {
    let file = PartialFile::new(path)?;
    std::fs::write(file.partial(), contents)
        .with_context(|| format!("cannot write {}", file.path().display()))?;
    file.commit()
}

/// The PID in the name of a temporary file of [`PartialFile`] (`.NAME.PID.XXXXXX.partial`),
/// or `None` if `name` is not one.
fn writer_of(name: &str) -> Option<i32> {
    let stem = name.strip_prefix('.')?.strip_suffix(".partial")?;
    let mut parts = stem.rsplitn(3, '.');
    let random = parts.next()?;
    let pid = parts.next()?;
    parts.next().filter(|output| !output.is_empty())?;
    if random.is_empty() || !random.chars().all(|c| c.is_ascii_alphanumeric()) {
        return None;
    }
    // Digits only: `+12` or `-1` parse as numbers, and `kill(-1, 0)` asks about every process.
    if pid.is_empty() || !pid.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    pid.parse::<i32>().ok().filter(|p| *p > 0)
}

/// Whether no process `pid` exists (on this machine's PID namespace): `kill(pid, 0)` fails
/// with ESRCH. A process of another user (EPERM) is alive.
fn is_dead(pid: i32) -> bool {
    #[cfg(unix)]
    {
        // SAFETY: signal 0 sends nothing; it only asks whether `pid` (> 0) exists.
        let result = unsafe { libc::kill(pid, 0) };
        result == -1 && std::io::Error::last_os_error().raw_os_error() == Some(libc::ESRCH)
    }
    #[cfg(not(unix))]
    {
        let _ = pid;
        false
    }
}

/// Removes the temporary files in `dir` that a dead process left (a run killed outright, a
/// power cut): regular files named `.NAME.PID.XXXXXX.partial` whose PID is no running process.
/// A live process's files, files of another form and anything that cannot be read are left
/// alone. Returns the files removed.
///
/// NOTE: PIDs are those of this machine; a folder shared over the network with writers on
/// other machines would see their live files as dead. Such writers are not supported.
pub fn remove_dead_partials(dir: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut removed = Vec::new();
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = name.to_str().and_then(writer_of) else {
            continue;
        };
        let regular = entry.file_type().is_ok_and(|t| t.is_file());
        if regular && is_dead(pid) && std::fs::remove_file(entry.path()).is_ok() {
            removed.push(entry.path());
        }
    }
    removed
}

/// Removes `path` if it exists.
pub fn remove_stale(path: &Path) -> anyhow::Result<()> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            Err(anyhow::anyhow!("cannot replace {}: {e}", path.display()))
        }
        _ => Ok(()),
    }
}

/// Commits a run's finished outputs: removes the earlier `summary`, renames every file in
/// `files` over its final name, removes the earlier outputs in `stale` that this run did not
/// write, and renames `summary` last. Returns the final paths of `files` and of the summary.
pub fn commit_run(
    files: Vec<PartialFile>,
    summary: PartialFile,
    stale: &[PathBuf],
) -> anyhow::Result<(Vec<PathBuf>, PathBuf)> {
    remove_stale(summary.path())?;
    let written = files
        .into_iter()
        .map(PartialFile::commit)
        .collect::<anyhow::Result<Vec<_>>>()?;
    for path in stale {
        if !written.contains(path) {
            remove_stale(path)?;
        }
    }
    Ok((written, summary.commit()?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_planted_symlink_is_never_followed_and_an_uncommitted_file_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let outside = dir.path().join("outside.txt");
        std::fs::write(&outside, "keep").unwrap();
        let out = dir.path().join("run.csv");
        // The old fixed partial name, planted as a link to a file outside.
        #[cfg(unix)]
        std::os::unix::fs::symlink(&outside, dir.path().join("run.csv.partial")).unwrap();
        let file = PartialFile::new(&out).unwrap();
        std::fs::write(file.partial(), "new").unwrap();
        let temp = file.partial().to_path_buf();
        file.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&out).unwrap(), "new");
        assert_eq!(std::fs::read_to_string(&outside).unwrap(), "keep");
        assert!(!temp.exists());
        let dropped = PartialFile::new(&out).unwrap();
        let temp = dropped.partial().to_path_buf();
        drop(dropped);
        assert!(!temp.exists(), "an uncommitted temporary file stays behind");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            // Same mode as any new file (the umask applied), not a temporary file's 0o600.
            let reference = dir.path().join("reference");
            std::fs::write(&reference, "").unwrap();
            let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode();
            assert_eq!(mode(&out), mode(&reference));
        }
        assert_eq!(std::fs::read_to_string(&out).unwrap(), "new");
    }

    #[test]
    fn only_the_partial_files_of_dead_writers_are_removed() {
        let dir = tempfile::tempdir().unwrap();
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        let live = std::process::id();
        let file = |name: String| {
            let path = dir.path().join(name);
            std::fs::write(&path, "x").unwrap();
            path
        };
        let stale = file(format!(".circle.csv.{dead}.Ab3xYz.partial"));
        let kept = [
            file(format!(".circle.csv.{live}.Qw3rTy.partial")),
            // The names of earlier versions (no PID) and look-alikes are not ours to judge.
            file(".circle.csv.Ab3xYz.partial".into()),
            file(format!(".circle.csv.-{dead}.Ab3xYz.partial")),
            file(format!("circle.csv.{dead}.Ab3xYz.partial")),
        ];
        // A writer's temporary file as this process makes it is recognised as its own.
        let mine = PartialFile::new(&dir.path().join("run.csv")).unwrap();
        let name = mine.partial().file_name().unwrap().to_str().unwrap();
        assert_eq!(writer_of(name), Some(live as i32), "{name}");
        assert_eq!(remove_dead_partials(dir.path()), vec![stale.clone()]);
        assert!(!stale.exists());
        for k in kept.iter().chain([&mine.partial().to_path_buf()]) {
            assert!(k.exists(), "{} removed", k.display());
        }
    }
}
