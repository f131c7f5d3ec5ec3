//! Writing output files so that a file under its final name is always complete, and an earlier
//! run's results stay until the new ones replace them.
//!
//! Each output is written to a fresh temporary file in the output directory, created
//! exclusively (`.NAME.XXXXXX.partial`: never an existing file or a planted symlink), and
//! renamed over `NAME` once finished; a temporary file that is never committed is removed when
//! dropped. A run commits its files together ([`commit_run`]): the earlier summary goes first,
//! the new summary last, so a summary on disk always vouches for the files beside it.

use std::path::{Path, PathBuf};

use anyhow::Context;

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
            .prefix(&format!(".{name}."))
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
}
