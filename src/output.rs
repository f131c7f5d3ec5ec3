//! Writing output files so that a file under its final name is always complete: each output is
//! written as `NAME.partial` and renamed over `NAME` once finished. Every output of a run (the
//! recording, the CSV, the summary, the comparison, the sweep table) goes through here.

use std::ffi::OsString;
use std::path::{Path, PathBuf};

use anyhow::Context;

/// An output being written: its final path and the `.partial` path it is written under.
#[derive(Debug, Clone)]
pub struct PartialFile {
    path: PathBuf,
    partial: PathBuf,
}

impl PartialFile {
    /// The output `path`, to be written under `path.partial` first.
    pub fn new(path: &Path) -> Self {
        let mut name = OsString::from(path.as_os_str());
        name.push(".partial");
        PartialFile {
            path: path.to_path_buf(),
            partial: PathBuf::from(name),
        }
    }

    /// The final path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Where to write until the file is complete.
    pub fn partial(&self) -> &Path {
        &self.partial
    }

    /// The file is complete: rename it to its final path.
    pub fn commit(self) -> anyhow::Result<PathBuf> {
        std::fs::rename(&self.partial, &self.path)
            .with_context(|| format!("cannot write {}", self.path.display()))?;
        Ok(self.path)
    }
}

/// Writes `contents` to `path` atomically (via [`PartialFile`]).
pub fn write_atomically(path: &Path, contents: impl AsRef<[u8]>) -> anyhow::Result<PathBuf> {
    let file = PartialFile::new(path);
    std::fs::write(file.partial(), contents)
        .with_context(|| format!("cannot write {}", file.partial().display()))?;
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
