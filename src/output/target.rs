//! Output files the user names (`twmr plot --out FILE`, `twmr bench --csv FILE`): a regular
//! file (or a new one) is replaced atomically; a symbolic link is written through, the
//! temporary file and the rename happening beside the link's target; a character device
//! (`/dev/null`, a terminal) or a pipe being read (`/dev/stdout | ...`) is written into; a
//! directory, a socket, a block device or a FIFO nobody reads is refused, at once.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;

use super::write_atomically;

/// Where the bytes of a user-named output go.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum OutputTarget {
    /// Written to a temporary file beside this path and renamed over it: the output path, or
    /// where its symbolic links lead.
    Replace(PathBuf),
    /// Written into the file as it is (a character device, or a FIFO or pipe): never renamed
    /// over, never created.
    WriteInto(PathBuf),
}

/// Where the output `path` goes; an error, naming `path` and what was expected, for a file
/// that cannot take an output. Call it before a long computation so that a bad path fails
/// first; [`write_output_file`] calls it again.
pub fn output_target(path: &Path) -> anyhow::Result<OutputTarget> {
    let shown = path.display();
    let link = match std::fs::symlink_metadata(path) {
        Ok(meta) => meta,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Ok(OutputTarget::Replace(path.to_path_buf()));
        }
        Err(e) => anyhow::bail!("cannot write {shown}: {e}"),
    };
    let is_link = link.file_type().is_symlink();
    let meta = if is_link {
        match std::fs::metadata(path) {
            Ok(meta) => meta,
            // A link to nothing yet: the output is created where it leads.
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Ok(OutputTarget::Replace(dangling_target(path)?));
            }
            Err(e) => anyhow::bail!("cannot write {shown}: {e}"),
        }
    } else {
        link
    };
    if meta.is_file() {
        let target = if is_link {
            std::fs::canonicalize(path).with_context(|| format!("cannot write {shown}"))?
        } else {
            path.to_path_buf()
        };
        return Ok(OutputTarget::Replace(target));
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let kind = meta.file_type();
        if kind.is_char_device() || kind.is_fifo() {
            return Ok(OutputTarget::WriteInto(path.to_path_buf()));
        }
        if kind.is_block_device() {
            anyhow::bail!(
                "cannot write {shown}: it is a block device, expected a file, a character device or a pipe"
            );
        }
    }
    anyhow::bail!(
        "cannot write {shown}: it is {}, expected a file, a character device or a pipe",
        crate::input::kind_of(&meta.file_type())
    )
}

/// Where the dangling link `path` leads, following its chain of links (at most 40).
fn dangling_target(path: &Path) -> anyhow::Result<PathBuf> {
    let mut current = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&current) {
            Ok(meta) if meta.file_type().is_symlink() => {
                let next = std::fs::read_link(&current)
                    .with_context(|| format!("cannot write {}", path.display()))?;
                current = match current.parent() {
                    Some(dir) if next.is_relative() => dir.join(next),
                    _ => next,
                };
            }
            _ => return Ok(current),
        }
    }
    anyhow::bail!(
        "cannot write {}: too many levels of symbolic links",
        path.display()
    )
}

/// Writes `contents` to the output file `path` the user named (see [`output_target`]); a
/// failed write (`/dev/full`, a full disk) is an error naming `path`. Returns `path`.
pub fn write_output_file(path: &Path, contents: impl AsRef<[u8]>) -> anyhow::Result<PathBuf> {
    match output_target(path)? {
        OutputTarget::Replace(target) => {
            write_atomically(&target, contents)?;
        }
        OutputTarget::WriteInto(device) => write_into(&device, contents.as_ref())
            .with_context(|| format!("cannot write {}", path.display()))?,
    }
    Ok(path.to_path_buf())
}

/// Writes `contents` into the existing non-regular file `path`, without creating, truncating
/// or renaming anything.
fn write_into(path: &Path, contents: &[u8]) -> std::io::Result<()> {
    let mut options = std::fs::OpenOptions::new();
    options.write(true);
    // Opening a FIFO for writing blocks until a reader comes: open without blocking (a FIFO
    // nobody reads fails at once with ENXIO), and never make a terminal the controlling one.
    #[cfg(unix)]
    std::os::unix::fs::OpenOptionsExt::custom_flags(
        &mut options,
        libc::O_NONBLOCK | libc::O_NOCTTY | libc::O_CLOEXEC,
    );
    let mut file = options.open(path).map_err(|e| {
        if e.raw_os_error() == Some(libc::ENXIO) {
            std::io::Error::other("it is a FIFO that nobody reads, expected a file, a character device or a pipe being read")
        } else {
            e
        }
    })?;
    if file.metadata()?.is_file() {
        // Replaced by a regular file since it was looked at: not ours to append to.
        return Err(std::io::Error::other(
            "it changed into a regular file while being opened",
        ));
    }
    #[cfg(unix)]
    {
        use std::os::fd::AsRawFd;
        // Back to blocking writes: a pipe whose reader is slower must wait, not fail.
        // SAFETY: fcntl on a file descriptor this function owns.
        unsafe {
            let fd = file.as_raw_fd();
            let flags = libc::fcntl(fd, libc::F_GETFL);
            if flags != -1 {
                libc::fcntl(fd, libc::F_SETFL, flags & !libc::O_NONBLOCK);
            }
        }
    }
    file.write_all(contents)?;
    file.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(unix)]
    #[test]
    fn a_link_is_written_through_and_a_directory_or_lonely_fifo_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let real = dir.path().join("real.svg");
        std::fs::write(&real, "old").unwrap();
        let link = dir.path().join("link.svg");
        std::os::unix::fs::symlink("real.svg", &link).unwrap();
        write_output_file(&link, "new").unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(std::fs::read_to_string(&real).unwrap(), "new");

        // A link to a file not there yet creates the file where the link leads.
        let dangling = dir.path().join("dangling.svg");
        std::os::unix::fs::symlink(dir.path().join("later.svg"), &dangling).unwrap();
        write_output_file(&dangling, "made").unwrap();
        assert!(
            std::fs::symlink_metadata(&dangling)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(
            std::fs::read_to_string(dir.path().join("later.svg")).unwrap(),
            "made"
        );

        let e = write_output_file(dir.path(), "x").unwrap_err().to_string();
        assert!(e.contains("it is a directory, expected a file"), "{e}");
        let fifo = dir.path().join("fifo");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if made.is_ok_and(|s| s.success()) {
            // Nobody reads it: a plain open would block for ever.
            let e = format!("{:#}", write_output_file(&fifo, "x").unwrap_err());
            assert!(e.contains("FIFO that nobody reads"), "{e}");
        }
        assert_eq!(
            output_target(Path::new("/dev/null")).unwrap(),
            OutputTarget::WriteInto(PathBuf::from("/dev/null"))
        );
    }
}
