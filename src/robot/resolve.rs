//! Where a URDF mesh path points, kept inside the folders the user gave: a URDF is untrusted
//! input, and a mesh path must not make the simulator read (or embed in a recording) any file
//! outside them.

use std::path::{Component, Path, PathBuf};

/// Finds the files of URDF mesh paths, strictly inside the folders the user gave.
///
/// - `package://NAME/REST`: NAME is one plain path component (not empty, `.` or `..`); the
///   package is a directory of the scene's `robot.package_dirs`, then of `ROS_PACKAGE_PATH`,
///   that is named NAME or holds a directory NAME. REST, after following `..` and symbolic
///   links, must name a regular file inside that package: a path or a link that leaves it is
///   refused.
/// - `file://PATH`, an absolute path, or a relative path (taken from the URDF's folder): after
///   following `..` and symbolic links, it must name a regular file inside an *allowed root*:
///   the URDF's folder or one of the package directories (as listed, so every package they
///   hold). Anything else is refused.
///
/// What the file holds is checked by [`super::mesh`] from its bytes, not from its name.
#[derive(Debug, Clone)]
pub(super) struct MeshResolver {
    /// The URDF's folder, canonical.
    urdf_dir: Option<PathBuf>,
    /// The package directories as listed (scene first, then `ROS_PACKAGE_PATH`).
    package_dirs: Vec<PathBuf>,
}

impl MeshResolver {
    pub(super) fn new(urdf: &Path, package_dirs: &[PathBuf]) -> Self {
        let mut dirs = package_dirs.to_vec();
        if let Ok(ros) = std::env::var("ROS_PACKAGE_PATH") {
            dirs.extend(ros.split(':').filter(|d| !d.is_empty()).map(PathBuf::from));
        }
        let urdf_dir = urdf.parent().unwrap_or(Path::new("."));
        let urdf_dir = if urdf_dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            urdf_dir
        };
        MeshResolver {
            urdf_dir: urdf_dir.canonicalize().ok(),
            package_dirs: dirs,
        }
    }

    /// The canonical path of the regular file `filename` names, or why there is none (a
    /// sentence fragment following the file name: "is not found: …", "leaves …").
    pub(super) fn resolve(&self, filename: &str) -> Result<PathBuf, String> {
        if let Some(rest) = filename.strip_prefix("package://") {
            return self.resolve_package(rest);
        }
        let path = Path::new(filename.strip_prefix("file://").unwrap_or(filename));
        let Some(urdf_dir) = &self.urdf_dir else {
            return Err(not_found());
        };
        let path = urdf_dir
            .join(path)
            .canonicalize()
            .map_err(|_| not_found())?;
        let roots = std::iter::once(urdf_dir.clone()).chain(
            self.package_dirs
                .iter()
                .filter_map(|d| d.canonicalize().ok()),
        );
        for root in roots {
            if path.starts_with(&root) {
                return regular_file(path);
            }
        }
        Err(format!(
            "resolves to {}, outside the URDF's folder and the package directories: expected a \
             mesh inside one of them (robot.package_dirs)",
            path.display()
        ))
    }

    /// `NAME/REST` inside the package NAME.
    fn resolve_package(&self, name_and_rest: &str) -> Result<PathBuf, String> {
        let (name, rest) = name_and_rest.split_once('/').unwrap_or((name_and_rest, ""));
        let mut components = Path::new(name).components();
        let plain = matches!(
            (components.next(), components.next()),
            (Some(Component::Normal(_)), None)
        );
        if !plain || name.contains('\\') {
            return Err(format!(
                "names package {name:?}: expected a package name (one plain path component, \
                 not empty, `.` or `..`)"
            ));
        }
        if rest.is_empty() {
            return Err("names no file: expected package://NAME/PATH".into());
        }
        let mut escape = None;
        for dir in &self.package_dirs {
            let named = dir.file_name().is_some_and(|n| n == name);
            let candidates = named
                .then(|| dir.clone())
                .into_iter()
                .chain([dir.join(name)]);
            for package in candidates {
                let Ok(package) = package.canonicalize() else {
                    continue;
                };
                let Ok(path) = package.join(rest).canonicalize() else {
                    continue;
                };
                if path.starts_with(&package) {
                    return regular_file(path);
                }
                escape.get_or_insert(format!(
                    "resolves to {}, outside package `{name}` ({}): expected a file inside \
                     the package",
                    path.display(),
                    package.display()
                ));
            }
        }
        Err(escape.unwrap_or_else(not_found))
    }
}

fn not_found() -> String {
    "is not found (package:// through robot.package_dirs or ROS_PACKAGE_PATH, or a path \
     relative to the URDF)"
        .into()
}

/// `path` if it is a regular file (it is canonical: no link left to follow).
fn regular_file(path: PathBuf) -> Result<PathBuf, String> {
    match std::fs::metadata(&path) {
        Ok(meta) if meta.is_file() => Ok(path),
        Ok(meta) => Err(format!(
            "resolves to {}, which is {}: expected a regular file",
            path.display(),
            crate::input::kind_of(&meta.file_type())
        )),
        Err(_) => Err(not_found()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn package_paths_stay_inside_their_package_and_others_inside_the_allowed_roots() {
        let outer = tempfile::tempdir().unwrap();
        let packages = outer.path().join("packages");
        let mesh_dir = packages.join("bot").join("meshes");
        std::fs::create_dir_all(&mesh_dir).unwrap();
        std::fs::write(mesh_dir.join("a.stl"), "x").unwrap();
        let secret = outer.path().join("secret.stl");
        std::fs::write(&secret, "x").unwrap();
        std::fs::write(packages.join("loose.stl"), "x").unwrap();
        let urdf = packages.join("bot").join("bot.urdf");
        let resolver = MeshResolver::new(&urdf, std::slice::from_ref(&packages));
        let inside = resolver.resolve("package://bot/meshes/a.stl").unwrap();
        assert_eq!(inside, mesh_dir.join("a.stl").canonicalize().unwrap());
        assert_eq!(resolver.resolve("meshes/a.stl").unwrap(), inside);
        assert_eq!(
            resolver
                .resolve(&format!("file://{}", inside.display()))
                .unwrap(),
            inside
        );
        // The package name is one component: `..` would name the folder above a package dir.
        for bad in [
            "package://../secret.stl",
            "package://./loose.stl",
            "package://bot/../loose.stl",
            "package://bot/../../secret.stl",
            "package://bot//etc/passwd",
            "package://bot",
            "package:///etc/passwd",
        ] {
            let e = resolver.resolve(bad).unwrap_err();
            assert!(!e.is_empty(), "{bad}");
        }
        assert!(
            resolver
                .resolve("package://bot/../../secret.stl")
                .unwrap_err()
                .contains("outside package `bot`")
        );
        // Outside the URDF's folder and the package dirs.
        for bad in [
            format!("file://{}", secret.display()),
            secret.display().to_string(),
            "../../secret.stl".to_string(),
            "/etc/passwd".to_string(),
        ] {
            let e = resolver.resolve(&bad).unwrap_err();
            assert!(e.contains("outside the URDF's folder"), "{bad}: {e}");
        }
        // A link inside the package to a file outside it is followed, then refused.
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(&secret, mesh_dir.join("link.stl")).unwrap();
            let e = resolver
                .resolve("package://bot/meshes/link.stl")
                .unwrap_err();
            assert!(e.contains("outside package `bot`"), "{e}");
            let e = resolver.resolve("meshes/link.stl").unwrap_err();
            assert!(e.contains("outside the URDF's folder"), "{e}");
        }
        // A directory is not a mesh.
        let e = resolver.resolve("package://bot/meshes").unwrap_err();
        assert!(e.contains("a directory"), "{e}");
    }
}
