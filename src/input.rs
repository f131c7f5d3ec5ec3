//! Reading input files that may come from anyone: a scene, an experiment or tune file, a URDF,
//! a mesh or a CSV table is read only if it is a regular file, and never past a size cap.
//!
//! A device (`/dev/zero`), a FIFO (which would block the open until a writer comes) or a
//! directory is refused before a byte is read; a file larger than its cap is refused with its
//! size, instead of growing the process until the allocator gives up.

use std::io::Read;
use std::path::Path;

/// Largest text file read as a document (scene, experiment, tune file, URDF, sweep.json).
pub const DOCUMENT_LIMIT: u64 = 16 << 20;
/// Largest mesh file read (STL, OBJ, glTF, GLB).
pub const MESH_LIMIT: u64 = 256 << 20;
/// Largest CSV table read (`twmr plot`, a tune's evaluation log).
pub const TABLE_LIMIT: u64 = 1 << 30;

/// Why an input file was not read.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// The file cannot be opened or read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// Not a regular file.
    #[error("cannot read {path}: it is {kind}, expected a regular file")]
    NotAFile {
        /// The file.
        path: String,
        /// What it is instead ("a directory", "a device", ...).
        kind: &'static str,
    },
    /// Larger than its cap.
    #[error("cannot read {path}: larger than {limit} bytes (the cap for {what})")]
    TooLarge {
        /// The file.
        path: String,
        /// The cap, bytes.
        limit: u64,
        /// What kind of input the cap is for.
        what: &'static str,
    },
    /// Not UTF-8 text.
    #[error("cannot read {path}: not UTF-8 text")]
    NotText {
        /// The file.
        path: String,
    },
}

/// The bytes of the regular file `path`, at most `limit` of them (`what` names the kind of
/// input in the error).
pub fn read_bytes(path: &Path, limit: u64, what: &'static str) -> Result<Vec<u8>, InputError> {
    let shown = || path.display().to_string();
    let io = |source| InputError::Io {
        path: shown(),
        source,
    };
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    // Opening a FIFO for reading blocks until a writer appears: open without blocking, then
    // look at what was opened (no window between a check and the open).
    #[cfg(unix)]
    std::os::unix::fs::OpenOptionsExt::custom_flags(&mut options, libc::O_NONBLOCK);
    let file = options.open(path).map_err(io)?;
    let meta = file.metadata().map_err(io)?;
    if !meta.is_file() {
        return Err(InputError::NotAFile {
            path: shown(),
            kind: kind_of(&meta.file_type()),
        });
    }
    let too_large = || InputError::TooLarge {
        path: shown(),
        limit,
        what,
    };
    if meta.len() > limit {
        return Err(too_large());
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    // The file may grow while it is read: never past the cap.
    file.take(limit + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > limit {
        return Err(too_large());
    }
    Ok(bytes)
}

/// The text of the regular file `path`, at most `limit` bytes of UTF-8.
pub fn read_text(path: &Path, limit: u64, what: &'static str) -> Result<String, InputError> {
    String::from_utf8(read_bytes(path, limit, what)?).map_err(|_| InputError::NotText {
        path: path.display().to_string(),
    })
}

/// A document (scene, experiment or tune file, URDF), capped at [`DOCUMENT_LIMIT`].
pub fn read_document(path: &Path) -> Result<String, InputError> {
    read_text(path, DOCUMENT_LIMIT, "a document")
}

/// The index of the column `name` of a CSV `header`: a heading that is `name`, or `name`
/// before its ` [unit]` (twmr's tables head their columns `x [m]`).
pub fn column_index(header: &csv::StringRecord, name: &str) -> Option<usize> {
    header
        .iter()
        .position(|h| h == name || h.split(" [").next() == Some(name))
}

/// What a non-regular file is, for an error.
pub fn kind_of(file_type: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if file_type.is_char_device() || file_type.is_block_device() {
            return "a device";
        }
        if file_type.is_fifo() {
            return "a FIFO";
        }
        if file_type.is_socket() {
            return "a socket";
        }
    }
    if file_type.is_dir() {
        "a directory"
    } else if file_type.is_symlink() {
        "a symbolic link"
    } else {
        "not a regular file"
    }
}

/// Checks that `name` can be one file or folder name inside an output folder: not empty, not
/// `.` or `..`, no separator or control character, not hidden (a leading `.`), at most
/// `max_len` bytes. The error says what was expected.
pub fn check_file_name(name: &str, max_len: usize) -> Result<(), String> {
    if name.is_empty()
        || name.starts_with('.')
        || name.len() > max_len
        || name.contains(|c: char| c == '/' || c == '\\' || c.is_control())
    {
        return Err(format!(
            "got {}, expected a file-name-safe name (no '/', '\\', leading '.' or control \
             character) of 1 to {max_len} bytes",
            shorten(&format!("{name:?}"), 80)
        ));
    }
    Ok(())
}

/// Longest error line the command line prints (and Python raises), in characters: a value
/// echoed whole somewhere (a 100 KB `--set`) is cut here at the latest.
pub const ERROR_LINE_LIMIT: usize = 2000;

/// The one line that reports `e`: its whole chain (`{:#}`), cut to [`ERROR_LINE_LIMIT`].
pub fn error_line(e: &anyhow::Error) -> String {
    shorten(&format!("{e:#}"), ERROR_LINE_LIMIT)
}

/// `text` cut to at most `max` characters, with an ellipsis and the full length where cut: a
/// value echoed in an error stays one readable line.
pub fn shorten(text: &str, max: usize) -> String {
    let count = text.chars().count();
    if count <= max {
        return text.to_string();
    }
    let head: String = text.chars().take(max).collect();
    format!("{head}… ({count} characters)")
}

/// Deepest element nesting an XML input (a URDF) may have (a robot's is a handful): the XML parser recurses,
/// and a file nested 100 000 deep would overflow the stack.
pub(crate) const MAX_XML_DEPTH: usize = 256;

/// The deepest element nesting of an XML text (comments, declarations and CDATA skipped
/// roughly: enough to bound the parser's recursion).
pub(crate) fn xml_depth(text: &str) -> usize {
    let bytes = text.as_bytes();
    let (mut depth, mut deepest) = (0usize, 0usize);
    let mut i = 0;
    while let Some(offset) = bytes[i..].iter().position(|b| *b == b'<') {
        let start = i + offset;
        let end = bytes[start..]
            .iter()
            .position(|b| *b == b'>')
            .map_or(bytes.len(), |e| start + e);
        match bytes.get(start + 1) {
            Some(b'/') => depth = depth.saturating_sub(1),
            Some(b'?') | Some(b'!') => {}
            _ if end > 0 && bytes.get(end - 1) == Some(&b'/') => {}
            _ => {
                depth += 1;
                deepest = deepest.max(depth);
            }
        }
        i = end.min(bytes.len());
        if i >= bytes.len() {
            break;
        }
    }
    deepest
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_fifos_and_directories_are_refused_and_large_files_are_capped() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("a.toml");
        std::fs::write(&file, "x = 1").unwrap();
        assert_eq!(read_document(&file).unwrap(), "x = 1");
        assert!(matches!(
            read_text(&file, 4, "a test"),
            Err(InputError::TooLarge { limit: 4, .. })
        ));
        assert!(matches!(
            read_document(dir.path()),
            Err(InputError::NotAFile { .. } | InputError::Io { .. })
        ));
        #[cfg(unix)]
        {
            let e = read_document(Path::new("/dev/zero")).unwrap_err();
            assert!(
                matches!(
                    e,
                    InputError::NotAFile {
                        kind: "a device",
                        ..
                    }
                ),
                "{e}"
            );
            let fifo = dir.path().join("fifo");
            let status = std::process::Command::new("mkfifo").arg(&fifo).status();
            if status.is_ok_and(|s| s.success()) {
                // Would block for ever in a plain open.
                let e = read_document(&fifo).unwrap_err();
                assert!(
                    matches!(e, InputError::NotAFile { kind: "a FIFO", .. }),
                    "{e}"
                );
            }
        }
        std::fs::write(&file, [0xff, 0xfe]).unwrap();
        assert!(matches!(
            read_document(&file),
            Err(InputError::NotText { .. })
        ));
    }

    #[test]
    fn names_that_leave_their_folder_or_hide_are_refused() {
        for bad in [
            "", ".", "..", "../x", "/etc", "a/b", "a\\b", ".hidden", "a\nb",
        ] {
            assert!(check_file_name(bad, 200).is_err(), "{bad:?} accepted");
        }
        assert!(check_file_name(&"x".repeat(201), 200).is_err());
        for good in ["circle", "mu_0.2", "a b", "x.y"] {
            assert!(check_file_name(good, 200).is_ok(), "{good:?} refused");
        }
        let long = shorten(&"y".repeat(100_000), 50);
        assert!(long.chars().count() < 80, "{long}");
    }
}
