//! xacro files (`.xacro`, or XML with `<xacro:` elements): expanded into URDF by the `xacro`
//! program when there is one (`pip install xacro`, or a ROS install; `$TWMR_XACRO` names
//! another), refused with a one-line hint when there is none.
//!
//! The program runs on the file with the scene's `robot.xacro_args` as `NAME:=VALUE`
//! arguments (no shell), for at most [`EXPAND_TIMEOUT`], its output capped like any document.

use std::collections::BTreeMap;
use std::io::Read;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::input::DOCUMENT_LIMIT;

/// Longest an expansion may take.
pub const EXPAND_TIMEOUT: Duration = Duration::from_secs(60);

/// The environment variable naming the xacro program (default: `xacro` on the PATH).
pub const XACRO_PROGRAM_VAR: &str = "TWMR_XACRO";

/// Whether `text`, read from `path`, is xacro rather than URDF.
pub(super) fn is_xacro(path: &Path, text: &str) -> bool {
    path.extension().is_some_and(|e| e == "xacro") || text.contains("<xacro:")
}

/// Whether `name` can be a xacro argument: a letter or `_`, then letters, digits and `_`.
pub fn is_argument_name(name: &str) -> bool {
    let mut chars = name.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// The URDF that the xacro file `path` expands to, or why not (one line).
pub(super) fn expand(path: &Path, args: &BTreeMap<String, String>) -> Result<String, String> {
    let program = std::env::var_os(XACRO_PROGRAM_VAR).unwrap_or_else(|| "xacro".into());
    let shown = path.display();
    let mut command = Command::new(&program);
    // Its own process group, so that a timeout ends a wrapper script and the xacro it runs.
    #[cfg(unix)]
    std::os::unix::process::CommandExt::process_group(&mut command, 0);
    let mut child = command
        .arg(path)
        .args(args.iter().map(|(k, v)| format!("{k}:={v}")))
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| {
            if e.kind() == std::io::ErrorKind::NotFound {
                format!(
                    "it is a xacro file and no `{}` program was found: `pip install xacro` to \
                     have it expanded, or expand it yourself (`xacro {shown} > robot.urdf`) and \
                     name the URDF",
                    program.to_string_lossy()
                )
            } else {
                format!(
                    "it is a xacro file and `{}` could not be started: {e}",
                    program.to_string_lossy()
                )
            }
        })?;
    // Both pipes are drained to their end while the program runs, so that neither fills and
    // stalls it, and it never meets a closed pipe: what is past the cap is read and dropped.
    let drain_keeping = |pipe: Option<Box<dyn Read + Send>>, limit: u64| {
        std::thread::spawn(move || {
            let mut kept = Vec::new();
            if let Some(mut p) = pipe {
                let _ = (&mut p).take(limit + 1).read_to_end(&mut kept);
                let _ = std::io::copy(&mut p, &mut std::io::sink());
            }
            kept
        })
    };
    let stdout = drain_keeping(
        child.stdout.take().map(|p| Box::new(p) as _),
        DOCUMENT_LIMIT,
    );
    let stderr = drain_keeping(child.stderr.take().map(|p| Box::new(p) as _), 64 << 10);
    let start = Instant::now();
    let status = loop {
        match child.try_wait() {
            Ok(Some(status)) => break status,
            Ok(None) if start.elapsed() < EXPAND_TIMEOUT => {
                std::thread::sleep(Duration::from_millis(10))
            }
            Ok(None) => {
                kill_group(&mut child);
                let _ = child.wait();
                return Err(format!(
                    "xacro did not finish expanding it in {} s",
                    EXPAND_TIMEOUT.as_secs()
                ));
            }
            Err(e) => return Err(format!("cannot wait for xacro: {e}")),
        }
    };
    let out = stdout.join().unwrap_or_default();
    let err = stderr.join().unwrap_or_default();
    if out.len() as u64 > DOCUMENT_LIMIT {
        return Err(format!(
            "xacro expanded it to more than {DOCUMENT_LIMIT} bytes (the cap for a document)"
        ));
    }
    if !status.success() {
        let message = String::from_utf8_lossy(&err);
        let first = message
            .lines()
            .map(str::trim)
            .find(|l| !l.is_empty())
            .unwrap_or("no message");
        return Err(format!(
            "xacro failed to expand it ({status}): {}",
            crate::input::shorten(first, 300)
        ));
    }
    String::from_utf8(out).map_err(|_| "xacro expanded it to text that is not UTF-8".to_string())
}

/// Ends `child` and every process of its group (it leads its own).
fn kill_group(child: &mut std::process::Child) {
    #[cfg(unix)]
    if let Ok(pid) = i32::try_from(child.id()) {
        // SAFETY: kill(2) with a negative pid signals the process group; no memory is touched.
        unsafe {
            libc::kill(-pid, libc::SIGKILL);
        }
    }
    let _ = child.kill();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn argument_names_are_identifiers() {
        for good in ["namespace", "_x", "use_sim_time2"] {
            assert!(is_argument_name(good), "{good}");
        }
        for bad in ["", "-o", "2x", "a b", "a:=b", "ns-1"] {
            assert!(!is_argument_name(bad), "{bad}");
        }
    }

    #[test]
    fn xacro_is_told_by_its_extension_or_its_elements() {
        assert!(is_xacro(Path::new("r.urdf.xacro"), "<robot/>"));
        assert!(is_xacro(
            Path::new("r.urdf"),
            "<robot><xacro:property name=\"a\" value=\"1\"/></robot>"
        ));
        // A URDF that declares the namespace but uses no xacro element is URDF.
        assert!(!is_xacro(
            Path::new("r.urdf"),
            "<robot xmlns:xacro=\"http://ros.org/wiki/xacro\"/>"
        ));
    }
}
