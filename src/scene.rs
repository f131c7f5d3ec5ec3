//! Scene files (`scenes/*.toml`): the aggregate of every module's parameters, loading,
//! `--set key=value` overrides, and the key prefixes of error messages. Each table's type, its
//! defaults and its range checks live with the module that uses it.
//!
//! A scene is read as a TOML table, the overrides are applied to that table, and only then is
//! it deserialized (unknown keys rejected) and validated, so an override is checked exactly
//! like a value written in the file.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::analytic::AnalyticParams;
use crate::control::ControllerParams;
use crate::control::limiter::LimiterParams;
use crate::ground::GroundSpec;
use crate::initial::InitialState;
use crate::input::shorten;
use crate::param::{self, ParamError};
use crate::physics::PhysicsParams;
use crate::record::RecordParams;
use crate::robot::RobotSpec;
use crate::trajectory::TrajectorySpec;

/// A scene error: always names the file, and the key where one is at fault. A key is shown
/// cut to [`SHOWN_KEY`] characters, the message to [`SHOWN_MESSAGE`]: the error stays a
/// readable line whatever was typed.
#[derive(Debug, thiserror::Error)]
#[error(
    "{}: {}{}",
    file.display(),
    key.as_ref().map(|k| format!("{}: ", shorten(k, SHOWN_KEY))).unwrap_or_default(),
    shorten(message, SHOWN_MESSAGE)
)]
pub struct SceneError {
    /// The scene file.
    pub file: PathBuf,
    /// The dotted key at fault, if known.
    pub key: Option<String>,
    /// What is wrong and what was expected.
    pub message: String,
}

/// The longest key shown in an error, in characters.
const SHOWN_KEY: usize = 80;
/// The longest message shown in an error, in characters (a list of expected keys fits).
const SHOWN_MESSAGE: usize = 1500;
/// The longest value echoed in an error, in characters.
const SHOWN_VALUE: usize = 80;

impl SceneError {
    fn at(file: &Path, key: impl Into<String>, message: impl Into<String>) -> Self {
        SceneError {
            file: file.to_path_buf(),
            key: Some(key.into()),
            message: message.into(),
        }
    }
}

/// A `--set` override that cannot be applied.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OverrideError {
    /// Not of the form `key=value`.
    #[error("expected key=value, got `{0}`")]
    NotKeyValue(String),
    /// A control character (a newline, say) in the override.
    #[error(
        "got `{0}`, expected key=value without control characters (write \\n inside a TOML string)"
    )]
    ControlCharacter(String),
    /// A key below a value that is not a table.
    #[error("`{table}` is not a table, cannot set `{key}`")]
    NotATable {
        /// The part of the key that holds a value.
        table: String,
        /// The whole key.
        key: String,
    },
}

/// A whole scene: what to simulate, for how long, and what to record.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// The file the scene was read from (not a key of the file).
    #[serde(skip)]
    pub file: PathBuf,
    /// Name used for output files; defaults to the scene file's stem.
    #[serde(default)]
    pub name: String,
    /// Simulated duration (s).
    pub duration: f64,
    /// The robot and how its joints map to wheels and caster.
    #[serde(default)]
    pub robot: RobotSpec,
    /// The ground and its friction patches.
    #[serde(default)]
    pub ground: GroundSpec,
    /// Initial pose and velocity of the robot (of Q).
    #[serde(default)]
    pub initial: InitialState,
    /// The reference trajectory.
    pub trajectory: TrajectorySpec,
    /// Backstepping and velocity-loop gains and limits.
    #[serde(default)]
    pub controller: ControllerParams,
    /// The torque limiter against slip.
    #[serde(default)]
    pub limiter: LimiterParams,
    /// Physics step and solver settings.
    #[serde(default)]
    pub physics: PhysicsParams,
    /// What to record, and how often.
    #[serde(default)]
    pub record: RecordParams,
    /// The analytic models beside the physics.
    #[serde(default)]
    pub analytic: AnalyticParams,
}

impl Scene {
    /// Reads, overrides, deserializes and validates a scene file. The robot URDF path is
    /// resolved relative to the scene file.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Scene, SceneError> {
        let text = crate::input::read_document(path).map_err(|e| SceneError {
            file: path.to_path_buf(),
            key: None,
            message: format!("scene: {e}"),
        })?;
        Self::from_str_with_overrides(&text, path, overrides)
    }

    /// As [`Scene::load`], from the file's text.
    pub fn from_str_with_overrides(
        text: &str,
        path: &Path,
        overrides: &[String],
    ) -> Result<Scene, SceneError> {
        let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            let line = e
                .span()
                .map(|s| text[..s.start.min(text.len())].lines().count().max(1));
            SceneError {
                file: path.to_path_buf(),
                key: None,
                message: format!(
                    "{}TOML syntax: {}",
                    line.map(|l| format!("line {l}: ")).unwrap_or_default(),
                    e.message()
                ),
            }
        })?;
        for o in overrides {
            apply_override(&mut table, o).map_err(|e| SceneError {
                file: path.to_path_buf(),
                key: Some(shorten(o.split('=').next().unwrap_or("").trim(), SHOWN_KEY)),
                message: e.to_string(),
            })?;
        }
        let mut scene: Scene = serde_path_to_error::deserialize(toml::Value::Table(table.clone()))
            .map_err(|e| {
                let key = e.path().to_string();
                // A bad value inside the controller's flattened groups is reported at the
                // table; find its key.
                if key == "controller"
                    && let Some(toml::Value::Table(t)) = table.get("controller")
                    && let Some(inner) = ControllerParams::locate_error(t)
                {
                    return SceneError::at(
                        path,
                        format!("controller.{}", inner.key),
                        inner.message,
                    );
                }
                if key == "trajectory"
                    && let Some(toml::Value::Table(t)) = table.get("trajectory")
                    && let Some(inner) = crate::trajectory::TrajectorySpec::locate_error(t)
                {
                    let inner = inner.within("trajectory");
                    return SceneError::at(path, inner.key, inner.message);
                }
                SceneError {
                    file: path.to_path_buf(),
                    key: (key != ".").then_some(key),
                    message: with_values_cut(e.inner().message(), overrides),
                }
            })?;
        scene.file = path.to_path_buf();
        if scene.name.is_empty() {
            scene.name = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "scene".into());
        }
        let base = path.parent().unwrap_or(Path::new("."));
        if scene.robot.urdf.is_relative() {
            scene.robot.urdf = base.join(&scene.robot.urdf);
        }
        for dir in &mut scene.robot.package_dirs {
            if dir.is_relative() {
                *dir = base.join(&*dir);
            }
        }
        scene.validate(path)?;
        Ok(scene)
    }

    /// Checks every value against its physical range: each table's own `validate()`, then
    /// what spans tables (rates that must divide the physics rate).
    pub fn validate(&self, file: &Path) -> Result<(), SceneError> {
        let at = |e: ParamError| SceneError::at(file, e.key, e.message);
        // Outputs are NAME.summary.json and the like, and a sweep appends its values: leave
        // room under the usual 255-byte file-name limit.
        crate::input::check_file_name(&self.name, 200)
            .map_err(|m| SceneError::at(file, "name", m))?;
        param::positive("duration", self.duration, "(s)").map_err(at)?;
        if self.duration > 1e6 {
            return Err(SceneError::at(
                file,
                "duration",
                format!(
                    "got {}, expected at most 1e6 s",
                    param::shown(self.duration)
                ),
            ));
        }
        let tables: [(&str, Result<(), ParamError>); 9] = [
            ("ground", self.ground.validate()),
            ("robot", self.robot.validate()),
            ("initial", self.initial.validate()),
            ("trajectory", self.trajectory.validate()),
            ("controller", self.controller.validate()),
            ("limiter", self.limiter.validate()),
            ("physics", self.physics.validate()),
            ("record", self.record.validate()),
            ("analytic", self.analytic.validate()),
        ];
        for (table, result) in tables {
            result.map_err(|e| at(e.within(table)))?;
        }
        if !self.ground_contains_start() {
            return Err(SceneError::at(
                file,
                "initial",
                format!(
                    "got ({}, {}) m, expected a start on the ground (|x|, |y| ≤ ground.half_size = {} m)",
                    param::shown(self.initial.x),
                    param::shown(self.initial.y),
                    param::shown(self.ground.half_size)
                ),
            ));
        }
        // Rates must be whole multiples of the physics step.
        let physics_rate = 1.0 / self.physics.dt;
        for (key, rate) in [
            ("controller.rate", self.controller.rate),
            ("record.rate", self.record.rate),
        ] {
            if rate > 0.0 {
                let ratio = physics_rate / rate;
                if ratio < 1.0 - 1e-9 || (ratio - ratio.round()).abs() > 1e-6 {
                    return Err(SceneError::at(
                        file,
                        key,
                        format!(
                            "got {} Hz, expected the physics rate {} Hz divided by a whole number",
                            param::shown(rate),
                            param::shown(physics_rate)
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    fn ground_contains_start(&self) -> bool {
        let h = self.ground.half_size;
        self.initial.x.abs() <= h && self.initial.y.abs() <= h
    }

    /// Physics steps per control update.
    pub fn steps_per_control(&self) -> usize {
        if self.controller.rate <= 0.0 {
            1
        } else {
            ((1.0 / self.physics.dt) / self.controller.rate).round() as usize
        }
    }

    /// Physics steps per recorded sample.
    pub fn steps_per_record(&self) -> usize {
        ((1.0 / self.physics.dt) / self.record.rate)
            .round()
            .max(1.0) as usize
    }

    /// Number of physics steps of the whole run.
    pub fn total_steps(&self) -> usize {
        (self.duration / self.physics.dt).round() as usize
    }
}

/// `message` with every long key or value of `overrides` it echoes (serde's "invalid type:
/// string \"…\"", "unknown field `…`") cut to [`SHOWN_VALUE`] characters.
fn with_values_cut(message: &str, overrides: &[String]) -> String {
    let mut message = message.to_string();
    for part in overrides.iter().flat_map(|o| o.splitn(2, '=')) {
        let part = part.trim();
        if part.chars().count() > SHOWN_VALUE && message.contains(part) {
            message = message.replace(part, &shorten(part, SHOWN_VALUE));
        }
    }
    message
}

/// Applies one `key=value` override to the scene table. The value is read as a TOML value
/// (`0.2`, `true`, `"paper"`, `[1, 2]`); if it does not parse as one it is taken as a string.
pub fn apply_override(table: &mut toml::Table, assignment: &str) -> Result<(), OverrideError> {
    let shown = || shorten(&assignment.escape_debug().to_string(), SHOWN_VALUE);
    let not_key_value = || OverrideError::NotKeyValue(shown());
    if assignment.contains(|c: char| c.is_control()) {
        return Err(OverrideError::ControlCharacter(shown()));
    }
    let (key, value) = assignment.split_once('=').ok_or_else(not_key_value)?;
    let key = key.trim();
    let value = value.trim();
    if key.is_empty() {
        return Err(not_key_value());
    }
    let parsed: toml::Value = match format!("v = {value}").parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").expect("just parsed"),
        Err(_) => toml::Value::String(value.to_string()),
    };
    let parts: Vec<&str> = key.split('.').collect();
    let mut current = table;
    for (i, part) in parts.iter().enumerate() {
        if i + 1 == parts.len() {
            current.insert((*part).to_string(), parsed);
            return Ok(());
        }
        let entry = current
            .entry((*part).to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        current = match entry {
            toml::Value::Table(t) => t,
            _ => {
                return Err(OverrideError::NotATable {
                    table: shorten(&parts[..=i].join("."), SHOWN_VALUE),
                    key: shorten(key, SHOWN_VALUE),
                });
            }
        };
    }
    Ok(())
}
