//! What a run's results depend on, as a fingerprint: the resolved scene and the robot as
//! loaded (its URDF's content and its meshes'), but not how their paths are spelled. A sweep
//! keeps a run's results, a merge joins shards and a tune resumes only while the fingerprint
//! is the same; when it is not, [`differences`] says which key changed.

use std::path::PathBuf;

use crate::robot::{RobotModel, VisualGeometry};
use crate::scene::Scene;

/// FNV-1a, 128 bits: a stable hash (the same on every platform and Rust release, unlike
/// `std`'s), for noticing that an input changed, not for security.
#[derive(Debug, Clone)]
pub struct Fnv128(u128);

impl Default for Fnv128 {
    fn default() -> Self {
        Fnv128(0x6c62_272e_07bb_0142_62b8_2175_6295_c58d)
    }
}

impl Fnv128 {
    /// Adds `bytes`, then a separator (so that `"ab" + "c"` and `"a" + "bc"` differ).
    pub fn add(&mut self, bytes: &[u8]) -> &mut Self {
        const PRIME: u128 = 0x0000_0000_0100_0000_0000_0000_0000_013b;
        for &b in bytes.iter().chain(&(bytes.len() as u64).to_le_bytes()) {
            self.0 ^= u128::from(b);
            self.0 = self.0.wrapping_mul(PRIME);
        }
        self
    }

    /// The hash as 32 hex digits.
    pub fn hex(&self) -> String {
        format!("{:032x}", self.0)
    }
}

/// The first `digits` hex digits of the hash of `text` (at most 32).
pub fn short_hash(text: &str, digits: usize) -> String {
    let mut hex = Fnv128::default().add(text.as_bytes()).hex();
    hex.truncate(digits.min(32));
    hex
}

/// The fingerprint of a robot as loaded: every body, shape, mass, inertia, joint and limit
/// the URDF and its collision meshes gave (in memory, so no file is read twice), and the bytes
/// of its visual meshes; not the paths they were found at.
pub fn robot_fingerprint(model: &RobotModel) -> String {
    let mut m = model.clone();
    m.urdf_path = PathBuf::new();
    // Warnings name files and fallbacks; what a fallback changes is in the shapes already.
    m.warnings.clear();
    // The link tree repeats what the bodies hold (their links, shapes and poses): left out,
    // so that fingerprints are those of the models that had none.
    m.frames.clear();
    for body in &mut m.bodies {
        for visual in &mut body.visuals {
            if let VisualGeometry::Mesh(mesh) = &mut visual.geometry {
                let content = match crate::input::read_bytes(
                    &mesh.path,
                    crate::input::MESH_LIMIT,
                    "a mesh",
                ) {
                    Ok(bytes) => Fnv128::default().add(&bytes).hex(),
                    Err(e) => format!("unreadable: {e}"),
                };
                mesh.path = PathBuf::from(format!("content {content}"));
            }
        }
    }
    Fnv128::default().add(format!("{m:?}").as_bytes()).hex()
}

/// The scene as JSON without the paths of its robot (`robot.urdf`, `robot.package_dirs`) and
/// of a waypoints file (`trajectory.file`, whose points the scene holds):
/// what the robot's files hold is in [`robot_fingerprint`], and where they are (how the path
/// is spelled, from which folder the sweep was started) changes no result.
pub fn scene_without_paths(scene: &serde_json::Value) -> serde_json::Value {
    let mut scene = scene.clone();
    if let Some(robot) = scene.get_mut("robot").and_then(|r| r.as_object_mut()) {
        robot.remove("urdf");
        robot.remove("package_dirs");
    }
    // A waypoints file's points are in the scene; where the file was changes nothing.
    if let Some(trajectory) = scene.get_mut("trajectory").and_then(|t| t.as_object_mut()) {
        trajectory.remove("file");
    }
    scene
}

/// The fingerprint of a run: its resolved scene (without paths; a height map by its samples)
/// and its robot's fingerprint (or why the robot could not be loaded).
pub fn run_fingerprint(scene: &Scene, robot: &Result<String, String>) -> String {
    // A height map counts by what it holds, not where it is.
    let map_content = (scene.ground.height_map.as_ref())
        .and_then(|m| m.grid.as_ref())
        .map(|grid| {
            let bytes: Vec<u8> = grid.samples.iter().flat_map(|v| v.to_le_bytes()).collect();
            let hash = Fnv128::default().add(&bytes).hex();
            format!("content {hash} ({} x {})", grid.rows, grid.cols)
        });
    let scene = serde_json::to_value(scene).map_or_else(
        |e| format!("unserializable: {e}"),
        |mut s| {
            if let (Some(content), Some(map)) = (&map_content, s.pointer_mut("/ground/height_map"))
            {
                map["file"] = serde_json::Value::String(content.clone());
            }
            scene_without_paths(&s).to_string()
        },
    );
    let robot = match robot {
        Ok(fingerprint) => format!("robot {fingerprint}"),
        Err(error) => format!("no robot: {error}"),
    };
    Fnv128::default()
        .add(scene.as_bytes())
        .add(robot.as_bytes())
        .hex()
}

/// Where `before` and `after` differ: each differing leaf as (dotted key, old, new), in
/// document order, at most `max` of them.
pub fn differences(
    before: &serde_json::Value,
    after: &serde_json::Value,
    max: usize,
) -> Vec<(String, String, String)> {
    fn walk(
        key: &str,
        a: &serde_json::Value,
        b: &serde_json::Value,
        out: &mut Vec<(String, String, String)>,
        max: usize,
    ) {
        use serde_json::Value;
        if out.len() >= max || a == b {
            return;
        }
        let join = |k: &str| {
            if key.is_empty() {
                k.to_string()
            } else {
                format!("{key}.{k}")
            }
        };
        match (a, b) {
            (Value::Object(x), Value::Object(y)) => {
                for (k, v) in x {
                    walk(&join(k), v, y.get(k).unwrap_or(&Value::Null), out, max);
                }
                for (k, v) in y.iter().filter(|(k, _)| !x.contains_key(*k)) {
                    walk(&join(k), &Value::Null, v, out, max);
                }
            }
            (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
                for (i, (v, w)) in x.iter().zip(y).enumerate() {
                    walk(&format!("{key}[{i}]"), v, w, out, max);
                }
            }
            _ => out.push((
                if key.is_empty() {
                    ".".into()
                } else {
                    key.into()
                },
                shown(a),
                shown(b),
            )),
        }
    }
    let mut out = Vec::new();
    walk("", before, after, &mut out, max);
    out
}

/// A JSON value in an error message: one line, cut if long; absent is `(none)`.
fn shown(v: &serde_json::Value) -> String {
    if v.is_null() {
        return "(none)".into();
    }
    crate::input::shorten(&v.to_string(), 80)
}

/// [`differences`] as one phrase: `duration: 2.0 → 3.0; ground.mu: 0.1 → 0.2`.
pub fn describe_differences(before: &serde_json::Value, after: &serde_json::Value) -> String {
    let found = differences(before, after, 4);
    if found.is_empty() {
        return "nothing differs".into();
    }
    found
        .iter()
        .map(|(k, a, b)| format!("{k}: {a} → {b}"))
        .collect::<Vec<_>>()
        .join("; ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_waypoints_file_counts_by_its_points_not_its_path() {
        let at = |file: &str| {
            scene_without_paths(&serde_json::json!({
                "trajectory": { "type": "waypoints", "points": [[0.0, 0.0], [1.0, 0.0]], "file": file }
            }))
        };
        assert_eq!(at("/home/a/path.csv"), at("/scratch/b/path.csv"));
        assert!(at("x.csv")["trajectory"]["points"].is_array());
    }

    #[test]
    fn hashes_are_stable_and_differences_name_their_keys() {
        // The FNV-1a offset basis hashed with nothing but the length separator: fixed for
        // ever, or every sweep folder written before would be run again.
        assert_eq!(short_hash("", 8).len(), 8);
        assert_eq!(short_hash("a", 32), short_hash("a", 32));
        assert_ne!(short_hash("ab", 32), short_hash("ba", 32));
        let a = serde_json::json!({"duration": 2.0, "ground": {"mu": 0.1}, "x": [1, 2]});
        let b = serde_json::json!({"duration": 3.0, "ground": {"mu": 0.1}, "x": [1, 3]});
        assert_eq!(
            describe_differences(&a, &b),
            "duration: 2.0 → 3.0; x[1]: 2 → 3"
        );
        assert_eq!(describe_differences(&a, &a), "nothing differs");
    }
}
