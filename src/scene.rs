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
use crate::sensors::SensorParams;
use crate::trajectory::TrajectorySpec;
use crate::tyre::TyreParams;

/// A scene error: always names the file, and the key (with its line in the file, unless an
/// override gave the value) where one is at fault. See [`crate::load::FileError`].
pub type SceneError = crate::load::FileError;

pub use crate::overrides::{Override, OverrideError, Overrides, apply_override};

/// The longest value echoed in an error, in characters.
const SHOWN_VALUE: usize = 80;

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
    /// The start-up transient (s) that `rmse_after_transient` leaves out; absent: 20 s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transient: Option<f64>,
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
    /// The tyres' law of slip, shared by the physics and the analytic models.
    #[serde(default)]
    pub tyre: TyreParams,
    /// What to record, and how often.
    #[serde(default)]
    pub record: RecordParams,
    /// The analytic models beside the physics.
    #[serde(default)]
    pub analytic: AnalyticParams,
    /// What a real robot measures; off: the controller reads the truth.
    #[serde(default, skip_serializing_if = "SensorParams::is_default")]
    pub sensors: SensorParams,
}

impl Scene {
    /// Reads, overrides, deserializes and validates a scene file. The robot URDF path is
    /// resolved relative to the scene file.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Scene, SceneError> {
        let text = crate::input::read_document(path)
            .map_err(|e| SceneError::new(path, format!("scene: {e}")))?;
        Self::from_str_with_overrides(&text, path, overrides)
    }

    /// As [`Scene::load`], from the file's text.
    pub fn from_str_with_overrides(
        text: &str,
        path: &Path,
        overrides: &[String],
    ) -> Result<Scene, SceneError> {
        let mut table: toml::Table = text
            .parse()
            .map_err(|e| SceneError::new(path, crate::load::syntax_message(text, &e)))?;
        // Each override in turn, parsed then applied: the first bad one is reported.
        let mut parsed = Overrides::default();
        for o in overrides {
            let one = Overrides::parse(std::slice::from_ref(o))
                .map_err(|(key, e)| SceneError::at(path, key, e.to_string()))?;
            one.apply_to(&mut table)
                .map_err(|(key, e)| SceneError::at(path, key, e.to_string()))?;
            parsed.0.extend(one.0);
        }
        // A value of the file is at fault on its line; one an override gave is not.
        let on_its_line = |e: SceneError| match &e.key {
            Some(key) if !parsed.touches(key) => {
                let line = crate::load::line_of_key(text, key);
                e.on_line(line)
            }
            _ => e,
        };
        let mut scene = Self::from_table(table, path, overrides).map_err(on_its_line)?;
        scene.file = path.to_path_buf();
        if scene.name.is_empty() {
            scene.name = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "scene".into());
        }
        scene.resolve_robot_paths(true, true);
        scene.read_ground_files(true).map_err(on_its_line)?;
        if let TrajectorySpec::Waypoints(w) = &scene.trajectory
            && w.file.is_some()
            && !w.points.is_empty()
        {
            return Err(on_its_line(SceneError::at(
                path,
                "trajectory.file",
                "got both `points` and `file`, expected one of them",
            )));
        }
        scene.read_trajectory_file(true).map_err(on_its_line)?;
        scene.validate(path).map_err(on_its_line)?;
        Ok(scene)
    }

    /// This scene with `overrides` applied, checked exactly as a scene file with them would
    /// be: what a tune does to each candidate, without reading the file again. Paths an
    /// override gives (`robot.urdf`) are relative to the scene file, as in the file.
    pub fn apply(&self, overrides: &Overrides) -> Result<Scene, SceneError> {
        let file = &self.file;
        let mut table = toml::Table::try_from(self)
            .map_err(|e| SceneError::new(file, format!("cannot write the scene as TOML: {e}")))?;
        overrides
            .apply_to(&mut table)
            .map_err(|(key, e)| SceneError::at(file, key, e.to_string()))?;
        let mut scene = Self::from_table(table, file, &overrides.assignments())?;
        scene.file = file.clone();
        if scene.name.is_empty() {
            scene.name.clone_from(&self.name);
        }
        let urdf = overrides.touches("robot.urdf");
        let package_dirs = overrides.touches("robot.package_dirs");
        if !urdf {
            scene.robot.urdf.clone_from(&self.robot.urdf);
        }
        if !package_dirs {
            scene
                .robot
                .package_dirs
                .clone_from(&self.robot.package_dirs);
        }
        scene.resolve_robot_paths(urdf, package_dirs);
        let map_file = overrides.touches("ground.height_map.file");
        if let (Some(map), Some(before), false) = (
            scene.ground.height_map.as_mut(),
            self.ground.height_map.as_ref(),
            map_file,
        ) {
            map.file.clone_from(&before.file);
            map.grid.clone_from(&before.grid);
        }
        scene.read_ground_files(map_file)?;
        let path_file = overrides.touches("trajectory.file");
        if path_file && let TrajectorySpec::Waypoints(w) = &mut scene.trajectory {
            w.points.clear();
        }
        scene.read_trajectory_file(path_file)?;
        scene.validate(file)?;
        Ok(scene)
    }

    /// The number at the dotted `key` of the scene as resolved (defaults filled in), if the
    /// key names a finite number: a tuned parameter's default.
    pub fn number_at(&self, key: &str) -> Option<f64> {
        let value = toml::Value::try_from(self).ok()?;
        let number = match key.split('.').try_fold(&value, |v, k| v.get(k))? {
            toml::Value::Float(v) => *v,
            toml::Value::Integer(v) => *v as f64,
            _ => return None,
        };
        number.is_finite().then_some(number)
    }

    /// Deserializes a scene table; an error names the key at fault (inside the controller's
    /// and trajectory's flattened groups too), with the long values of `overrides` it echoes
    /// cut.
    fn from_table(
        table: toml::Table,
        path: &Path,
        overrides: &[String],
    ) -> Result<Scene, SceneError> {
        serde_path_to_error::deserialize(toml::Value::Table(table.clone())).map_err(|e| {
            let key = e.path().to_string();
            // A bad value inside the controller's flattened groups is reported at the
            // table; find its key.
            if key == "controller"
                && let Some(toml::Value::Table(t)) = table.get("controller")
                && let Some(inner) = ControllerParams::locate_error(t)
            {
                return SceneError::at(path, format!("controller.{}", inner.key), inner.message);
            }
            if key == "trajectory"
                && let Some(toml::Value::Table(t)) = table.get("trajectory")
                && let Some(inner) = crate::trajectory::TrajectorySpec::locate_error(t)
            {
                let inner = inner.within("trajectory");
                return SceneError::at(path, inner.key, inner.message);
            }
            let message = with_values_cut(e.inner().message(), overrides);
            if key == "." {
                SceneError::new(path, message)
            } else {
                SceneError::at(path, key, message)
            }
        })
    }

    /// Reads the height map's samples (its path, if `relative` and relative as written, taken
    /// from the scene file's folder) unless they are read already.
    fn read_ground_files(&mut self, relative: bool) -> Result<(), SceneError> {
        let base = self.file.parent().unwrap_or(Path::new(".")).to_path_buf();
        let Some(map) = self.ground.height_map.as_mut() else {
            return Ok(());
        };
        if relative && map.file.is_relative() {
            map.file = base.join(&map.file);
        }
        if map.grid.is_none() {
            let grid = crate::ground::HeightGrid::read(&map.file)
                .map_err(|e| SceneError::at(&self.file, "ground.height_map.file", e))?;
            map.grid = Some(std::sync::Arc::new(grid));
        }
        Ok(())
    }

    /// Reads the points of a waypoints trajectory's file (its path, if `relative` and
    /// relative as written, taken from the scene file's folder) unless they are read already.
    fn read_trajectory_file(&mut self, relative: bool) -> Result<(), SceneError> {
        let base = self.file.parent().unwrap_or(Path::new(".")).to_path_buf();
        if let TrajectorySpec::Waypoints(w) = &mut self.trajectory {
            w.read_file(relative.then_some(base.as_path()))
                .map_err(|e| SceneError::at(&self.file, "trajectory.file", e))?;
        }
        Ok(())
    }

    /// Makes the robot's relative paths (as written) relative to the scene file's folder.
    fn resolve_robot_paths(&mut self, urdf: bool, package_dirs: bool) {
        let base = self.file.parent().unwrap_or(Path::new(".")).to_path_buf();
        if urdf && self.robot.urdf.is_relative() {
            self.robot.urdf = base.join(&self.robot.urdf);
        }
        if package_dirs {
            for dir in &mut self.robot.package_dirs {
                if dir.is_relative() {
                    *dir = base.join(&*dir);
                }
            }
        }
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
        if let Some(t) = self.transient {
            param::non_negative("transient", t, "(s)").map_err(at)?;
        }
        let tables: [(&str, Result<(), ParamError>); 11] = [
            ("ground", self.ground.validate()),
            ("robot", self.robot.validate()),
            ("initial", self.initial.validate()),
            ("trajectory", self.trajectory.validate()),
            ("controller", self.controller.validate()),
            ("limiter", self.limiter.validate()),
            ("physics", self.physics.validate()),
            ("tyre", self.tyre.validate()),
            ("record", self.record.validate()),
            ("analytic", self.analytic.validate()),
            ("sensors", self.sensors.validate()),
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Every shipped scene, with overrides applied to the loaded scene, is the scene loaded
    /// with them from its file: what a tune's candidates rely on.
    #[test]
    fn applying_overrides_to_a_scene_is_loading_it_with_them() {
        let json = |s: &Scene| serde_json::to_string(s).unwrap();
        let mut files: Vec<PathBuf> = ["scenes", "scenes/examples"]
            .iter()
            .flat_map(|d| std::fs::read_dir(d).unwrap())
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
        files.sort();
        assert!(files.len() > 10);
        for file in &files {
            let scene = Scene::load(file, &[]).unwrap();
            assert_eq!(
                json(&scene.apply(&Overrides::default()).unwrap()),
                json(&scene)
            );
            let set = ["controller.k1=2.5".to_string(), "duration=3".to_string()];
            let mut overrides = Overrides::default();
            overrides.push("controller.k1", toml::Value::Float(2.5));
            overrides.push("duration", toml::Value::Integer(3));
            let applied = scene.apply(&overrides).unwrap();
            assert_eq!(
                json(&applied),
                json(&Scene::load(file, &set).unwrap()),
                "{file:?}"
            );
            assert_eq!(applied.number_at("controller.k1"), Some(2.5));
            assert_eq!(applied.number_at("robot"), None);
        }
        let scene = Scene::load(Path::new("scenes/circle.toml"), &[]).unwrap();
        let mut bad = Overrides::default();
        bad.push("controller.k1", toml::Value::Float(-1.0));
        let e = scene.apply(&bad).unwrap_err();
        assert_eq!(e.key.as_deref(), Some("controller.k1"), "{e}");
    }
}
