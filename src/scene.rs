//! Scene files (`scenes/*.toml`): the schema, its defaults, validation and `--set key=value`
//! overrides.
//!
//! A scene is read as a TOML table, the overrides are applied to that table, and only then is
//! it deserialized (unknown keys rejected) and validated, so an override is checked exactly
//! like a value written in the file.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// A scene error: always names the file, and the key where one is at fault.
#[derive(Debug, thiserror::Error)]
#[error("{}: {}{message}", file.display(), key.as_ref().map(|k| format!("{k}: ")).unwrap_or_default())]
pub struct SceneError {
    /// The scene file.
    pub file: PathBuf,
    /// The dotted key at fault, if known.
    pub key: Option<String>,
    /// What is wrong and what was expected.
    pub message: String,
}

impl SceneError {
    fn at(file: &Path, key: impl Into<String>, message: impl Into<String>) -> Self {
        SceneError {
            file: file.to_path_buf(),
            key: Some(key.into()),
            message: message.into(),
        }
    }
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
    pub controller: ControllerSpec,
    /// The torque limiter against slip.
    #[serde(default)]
    pub limiter: LimiterSpec,
    /// Physics step and solver settings.
    #[serde(default)]
    pub physics: PhysicsSpec,
    /// What to record, and how often.
    #[serde(default)]
    pub record: RecordSpec,
    /// The analytic models beside the physics.
    #[serde(default)]
    pub analytic: AnalyticSpec,
}

/// The analytic models run beside the physics (`twmr compare` turns them on).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AnalyticSpec {
    /// Run the twin and the predictors every step.
    pub enabled: bool,
    /// Normal loads of the predictor: "measured" (contact forces) or "model" (statics plus
    /// load transfer). The twin always uses the model's.
    pub normal_force: AnalyticNormals,
}

impl Default for AnalyticSpec {
    fn default() -> Self {
        AnalyticSpec {
            enabled: false,
            normal_force: AnalyticNormals::Measured,
        }
    }
}

/// Normal-load source of the analytic predictor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AnalyticNormals {
    /// The physics' contact normal forces.
    Measured,
    /// Statics plus load transfer.
    Model,
}

/// Which URDF, and which of its joints and links play which role.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotSpec {
    /// URDF path, relative to the scene file (resolved to absolute on load).
    pub urdf: PathBuf,
    /// The joint driving the right wheel (y = −a).
    pub wheel_right_joint: String,
    /// The joint driving the left wheel (y = +a).
    pub wheel_left_joint: String,
    /// The passive caster's link.
    pub caster_link: String,
    /// Collision shape of the wheels in the physics.
    pub wheel_shape: WheelShape,
    /// Caster friction: the caster–ground pair's μ is this factor times the surface μ.
    pub caster_friction: f64,
}

impl Default for RobotSpec {
    fn default() -> Self {
        RobotSpec {
            urdf: PathBuf::from("../robots/twmr.urdf"),
            wheel_right_joint: "wheel_right_joint".into(),
            wheel_left_joint: "wheel_left_joint".into(),
            caster_link: "caster_link".into(),
            wheel_shape: WheelShape::Ball,
            caster_friction: 0.0,
        }
    }
}

/// Collision shape used for the wheels in Rapier.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WheelShape {
    /// A ball of the wheel radius: one contact point directly under the axle, rolls cleanly
    /// (Rapier's own vehicle example does this). The default.
    Ball,
    /// The URDF cylinder: touches flat ground along a segment (two contact points), which adds
    /// scrub torque when turning.
    Cylinder,
}

/// The ground: a plane of friction μ with rectangular patches of their own μ.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GroundSpec {
    /// Static friction coefficient μ_s of the ground (plain Coulomb: also μ_k).
    #[serde(alias = "mu_static")]
    pub mu: f64,
    /// Kinetic friction coefficient μ_k (≤ μ_s); absent: equal to `mu`.
    pub mu_kinetic: Option<f64>,
    /// Half the side of the square ground (m), centred on the origin.
    pub half_size: f64,
    /// Rectangles with their own μ; a later patch wins where patches overlap.
    pub patches: Vec<PatchSpec>,
}

impl Default for GroundSpec {
    fn default() -> Self {
        GroundSpec {
            mu: 0.7,
            mu_kinetic: None,
            half_size: 50.0,
            patches: Vec::new(),
        }
    }
}

/// A rectangle of the ground with its own friction.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PatchSpec {
    /// Lower corner (x, y) (m).
    pub min: [f64; 2],
    /// Upper corner (x, y) (m).
    pub max: [f64; 2],
    /// Static friction coefficient μ_s.
    #[serde(alias = "mu_static")]
    pub mu: f64,
    /// Kinetic friction coefficient μ_k (≤ μ_s); absent: equal to `mu`.
    #[serde(default)]
    pub mu_kinetic: Option<f64>,
}

/// Initial state of Q.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InitialState {
    /// m.
    pub x: f64,
    /// m.
    pub y: f64,
    /// Heading (rad).
    pub theta: f64,
    /// Forward speed (m/s); the wheels start rolling without slip.
    pub v: f64,
    /// Yaw rate (rad/s).
    pub omega: f64,
}

impl Default for InitialState {
    fn default() -> Self {
        InitialState {
            x: 0.0,
            y: 0.0,
            theta: 0.0,
            v: 0.0,
            omega: 0.0,
        }
    }
}

/// A reference trajectory with analytic derivatives (see [`crate::trajectory`]).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, tag = "type", rename_all = "snake_case")]
pub enum TrajectorySpec {
    /// x = cx + r cos(ωt + φ), y = cy + r sin(ωt + φ).
    Circle {
        /// Centre (m).
        center: [f64; 2],
        /// m.
        radius: f64,
        /// rad/s (> 0 counter-clockwise).
        omega: f64,
        /// rad.
        #[serde(default)]
        phase: f64,
    },
    /// x = (r0 + g t) cos(ωt), y = (r0 + g t) sin(ωt) (paper eq. 36–37).
    Spiral {
        /// Initial radius (m).
        r0: f64,
        /// Radius growth rate (m/s).
        growth: f64,
        /// rad/s.
        omega: f64,
    },
    /// x = cx + ax cos(ωx t), y = cy + ay sin(ωy t): the paper's figure-eight with ωy = 2ωx.
    Lissajous {
        /// Centre (m).
        center: [f64; 2],
        /// (ax, ay) (m).
        amplitude: [f64; 2],
        /// (ωx, ωy) (rad/s).
        omega: [f64; 2],
    },
    /// A straight line from `start` along `heading` at `speed`, stepping to `speed_after` at
    /// `step_time` (the position stays continuous; the speed steps).
    Line {
        /// Start point (m).
        start: [f64; 2],
        /// rad.
        heading: f64,
        /// m/s.
        speed: f64,
        /// m/s after `step_time`; absent: `speed` throughout.
        #[serde(default)]
        speed_after: Option<f64>,
        /// s.
        #[serde(default)]
        step_time: f64,
    },
}

/// Which velocity-loop law turns (v_d, ω_d) into (F₁, τ₂).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VelocityLaw {
    /// The paper's law (sec. 3.2): computed torque with proportional feedback,
    /// F₁ = m v̇_d + k_a E_v, τ₂ = I ω̇_d + k_b E_ω.
    Paper,
    /// A true sliding-mode law: surface s = E + λ∫E, switching gain with a boundary layer.
    Smc,
}

/// Gains and limits of the controller.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerSpec {
    /// Control rate (Hz); must divide the physics rate. 0 means every physics step.
    pub rate: f64,
    /// Backstepping gain on x_e (1/s).
    pub k1: f64,
    /// Backstepping gain on y_e (1/m²·…, eq. 27).
    pub k2: f64,
    /// Backstepping gain on sin θ_e (1/m).
    pub k3: f64,
    /// |v_d| limit (m/s).
    pub v_max: f64,
    /// |v̇_d| limit (m/s²).
    pub a_max: f64,
    /// |ω_d| limit (rad/s).
    pub omega_max: f64,
    /// |ω̇_d| limit (rad/s²).
    pub alpha_max: f64,
    /// Velocity-loop law.
    pub velocity_law: VelocityLaw,
    /// Add the COM-offset terms (−m d ω² to F₁, m d v ω to τ₂) that the paper drops by
    /// assuming the COM at Q (eq. 16–17). Our robot's COM is 4.35 cm behind the axle: without
    /// them the paper law holds a steady 2.7 cm offset on the 10 m circle.
    pub com_compensation: bool,
    /// Paper law: gain on E_v (N per m/s).
    pub k_a: f64,
    /// Paper law: gain on E_ω (N·m per rad/s).
    pub k_b: f64,
    /// SMC: surface slope λ (1/s) for both loops.
    pub smc_lambda: f64,
    /// SMC: switching gain of the v loop (N).
    pub smc_gain_v: f64,
    /// SMC: switching gain of the ω loop (N·m).
    pub smc_gain_omega: f64,
    /// SMC: boundary-layer width φ (in units of the surface: m/s and rad/s).
    pub smc_boundary: f64,
}

impl Default for ControllerSpec {
    fn default() -> Self {
        // DESIGN.md item 9: converges in the corrected analytic closed loop on all three paths.
        ControllerSpec {
            rate: 0.0,
            k1: 1.0,
            k2: 1.0,
            k3: 2.0,
            v_max: 1.5,
            a_max: 1.0,
            omega_max: 1.5,
            alpha_max: 3.0,
            velocity_law: VelocityLaw::Paper,
            com_compensation: true,
            k_a: 50.0,
            k_b: 1.5,
            smc_lambda: 5.0,
            smc_gain_v: 5.0,
            smc_gain_omega: 0.5,
            smc_boundary: 0.05,
        }
    }
}

/// How the torque limiter bounds each wheel's torque.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LimiterMode {
    /// No limit but the motor's.
    Off,
    /// Eq. (33)–(35) as printed: τ_max = μ N (m_w R² + 2 I_wy) / (m_w R).
    Paper,
    /// Consistent with eq. (31): τ_max = μ N (m_w R² + I_wy) / (m_w R).
    Wheel,
    /// Physically derived for a wheel that drives the robot: |τ − I_w γ̈_d| ≤ μ N R.
    Traction,
}

/// Where the limiter takes each wheel's normal force N from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NormalForceSource {
    /// The paper's constant (Table 1: N_r = 98.1 N, in fact the whole robot's weight).
    Paper,
    /// The statics of the URDF (≈ 40 N per wheel for robots/twmr.urdf).
    Static,
    /// The contact normal force measured at the previous physics step.
    Measured,
}

/// The torque limiter.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LimiterSpec {
    /// Limiter law.
    pub mode: LimiterMode,
    /// Source of N.
    pub normal_force: NormalForceSource,
    /// N used by `normal_force = "paper"` (N).
    pub paper_normal_force: f64,
    /// The μ_s the limiter assumes; absent: the true μ of the surface under each wheel.
    pub mu: Option<f64>,
}

impl Default for LimiterSpec {
    fn default() -> Self {
        LimiterSpec {
            mode: LimiterMode::Off,
            normal_force: NormalForceSource::Static,
            paper_normal_force: 98.1,
            mu: None,
        }
    }
}

/// Physics settings.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhysicsSpec {
    /// Physics step (s).
    pub dt: f64,
    /// Rapier solver substeps per step (`num_solver_iterations`).
    pub substeps: usize,
    /// Rapier's warm-start coefficient (0..1): how much of the previous step's contact impulses
    /// seeds the solver. 0 by default: with warm-starting, the two wheels' static friction and the
    /// axle joints ratchet up an internal lateral squeeze (measured at rest with 4 substeps:
    /// ±15 N per wheel at warmstart 1, ±0.04 N at 0, against μN = 28 N).
    pub warmstart: f64,
    /// Gravitational acceleration (m/s², pointing down −z).
    pub gravity: f64,
    /// Roll or pitch of the chassis beyond which the robot has tipped over (deg).
    pub tip_angle_deg: f64,
    /// A wheel without ground contact for this long means the robot has tipped over (s).
    pub lift_off_time: f64,
    /// |slip velocity| above which a wheel counts as slipping (m/s).
    pub slip_threshold: f64,
}

impl Default for PhysicsSpec {
    fn default() -> Self {
        PhysicsSpec {
            dt: 0.001,
            substeps: 4,
            warmstart: 0.0,
            gravity: 9.81,
            tip_angle_deg: 30.0,
            lift_off_time: 0.5,
            slip_threshold: 0.01,
        }
    }
}

/// Recording settings.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RecordSpec {
    /// Sample rate of the recording and the CSV (Hz).
    pub rate: f64,
    /// Scale of the contact-force arrows (m per N).
    pub force_arrow_scale: f64,
}

impl Default for RecordSpec {
    fn default() -> Self {
        RecordSpec {
            rate: 50.0,
            force_arrow_scale: 0.005,
        }
    }
}

impl Scene {
    /// Reads, overrides, deserializes and validates a scene file. The robot URDF path is
    /// resolved relative to the scene file.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|e| SceneError {
            file: path.to_path_buf(),
            key: None,
            message: format!("cannot read scene: {e}"),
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
            apply_override(&mut table, o).map_err(|message| SceneError {
                file: path.to_path_buf(),
                key: Some(o.split('=').next().unwrap_or("").trim().to_string()),
                message,
            })?;
        }
        let mut scene: Scene = serde_path_to_error::deserialize(toml::Value::Table(table))
            .map_err(|e| {
                let key = e.path().to_string();
                SceneError {
                    file: path.to_path_buf(),
                    key: (key != ".").then_some(key),
                    message: e.inner().message().to_string(),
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
        scene.validate(path)?;
        Ok(scene)
    }

    /// Checks every value against its physical range.
    pub fn validate(&self, file: &Path) -> Result<(), SceneError> {
        let positive = |key: &str, v: f64, unit: &str| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(SceneError::at(
                    file,
                    key,
                    format!("got {v}, expected a finite number > 0 {unit}"),
                ))
            }
        };
        let non_negative = |key: &str, v: f64, unit: &str| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(SceneError::at(
                    file,
                    key,
                    format!("got {v}, expected a finite number ≥ 0 {unit}"),
                ))
            }
        };
        let finite = |key: &str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(SceneError::at(
                    file,
                    key,
                    format!("got {v}, expected a finite number"),
                ))
            }
        };
        if self.name.is_empty()
            || self
                .name
                .contains(|c: char| c == '/' || c == '\\' || c.is_control())
        {
            return Err(SceneError::at(
                file,
                "name",
                format!("got {:?}, expected a file-name-safe name", self.name),
            ));
        }
        positive("duration", self.duration, "(s)")?;
        if self.duration > 1e6 {
            return Err(SceneError::at(
                file,
                "duration",
                format!("got {}, expected at most 1e6 s", self.duration),
            ));
        }
        non_negative("ground.mu", self.ground.mu, "(friction coefficient)")?;
        kinetic_at_most_static(
            file,
            "ground.mu_kinetic",
            self.ground.mu,
            self.ground.mu_kinetic,
        )?;
        positive("ground.half_size", self.ground.half_size, "(m)")?;
        if self.ground.half_size > 1e4 {
            return Err(SceneError::at(
                file,
                "ground.half_size",
                format!("got {}, expected at most 1e4 m", self.ground.half_size),
            ));
        }
        for (i, p) in self.ground.patches.iter().enumerate() {
            let key = |k: &str| format!("ground.patches[{i}].{k}");
            non_negative(&key("mu"), p.mu, "(friction coefficient)")?;
            kinetic_at_most_static(file, &key("mu_kinetic"), p.mu, p.mu_kinetic)?;
            for j in 0..2 {
                finite(&key("min"), p.min[j])?;
                finite(&key("max"), p.max[j])?;
                if p.max[j] <= p.min[j] {
                    return Err(SceneError::at(
                        file,
                        key("max"),
                        format!(
                            "got max {:?} min {:?}, expected max > min on both axes",
                            p.max, p.min
                        ),
                    ));
                }
            }
        }
        non_negative(
            "robot.caster_friction",
            self.robot.caster_friction,
            "(factor)",
        )?;
        for (k, v) in [
            ("initial.x", self.initial.x),
            ("initial.y", self.initial.y),
            ("initial.theta", self.initial.theta),
            ("initial.v", self.initial.v),
            ("initial.omega", self.initial.omega),
        ] {
            finite(k, v)?;
        }
        match &self.trajectory {
            TrajectorySpec::Circle {
                center,
                radius,
                omega,
                phase,
            } => {
                finite("trajectory.center", center[0])?;
                finite("trajectory.center", center[1])?;
                positive("trajectory.radius", *radius, "(m)")?;
                finite("trajectory.omega", *omega)?;
                if *omega == 0.0 {
                    return Err(SceneError::at(
                        file,
                        "trajectory.omega",
                        "got 0, expected a non-zero angular rate (rad/s)",
                    ));
                }
                finite("trajectory.phase", *phase)?;
            }
            TrajectorySpec::Spiral { r0, growth, omega } => {
                positive("trajectory.r0", *r0, "(m)")?;
                non_negative("trajectory.growth", *growth, "(m/s)")?;
                positive("trajectory.omega", *omega, "(rad/s)")?;
            }
            TrajectorySpec::Lissajous {
                center,
                amplitude,
                omega,
            } => {
                for j in 0..2 {
                    finite("trajectory.center", center[j])?;
                    positive("trajectory.amplitude", amplitude[j], "(m)")?;
                    positive("trajectory.omega", omega[j], "(rad/s)")?;
                }
            }
            TrajectorySpec::Line {
                start,
                heading,
                speed,
                speed_after,
                step_time,
            } => {
                finite("trajectory.start", start[0])?;
                finite("trajectory.start", start[1])?;
                finite("trajectory.heading", *heading)?;
                positive("trajectory.speed", *speed, "(m/s)")?;
                if let Some(v) = speed_after {
                    positive("trajectory.speed_after", *v, "(m/s)")?;
                }
                non_negative("trajectory.step_time", *step_time, "(s)")?;
            }
        }
        let c = &self.controller;
        non_negative("controller.rate", c.rate, "(Hz; 0 = physics rate)")?;
        for (k, v) in [
            ("controller.k1", c.k1),
            ("controller.k2", c.k2),
            ("controller.k3", c.k3),
            ("controller.k_a", c.k_a),
            ("controller.k_b", c.k_b),
            ("controller.smc_lambda", c.smc_lambda),
            ("controller.smc_gain_v", c.smc_gain_v),
            ("controller.smc_gain_omega", c.smc_gain_omega),
        ] {
            non_negative(k, v, "(gain)")?;
        }
        positive("controller.smc_boundary", c.smc_boundary, "")?;
        positive("controller.v_max", c.v_max, "(m/s)")?;
        positive("controller.a_max", c.a_max, "(m/s²)")?;
        positive("controller.omega_max", c.omega_max, "(rad/s)")?;
        positive("controller.alpha_max", c.alpha_max, "(rad/s²)")?;
        positive(
            "limiter.paper_normal_force",
            self.limiter.paper_normal_force,
            "(N)",
        )?;
        if let Some(mu) = self.limiter.mu {
            non_negative("limiter.mu", mu, "(friction coefficient)")?;
        }
        let p = &self.physics;
        positive("physics.dt", p.dt, "(s)")?;
        if p.dt < 1e-5 {
            return Err(SceneError::at(
                file,
                "physics.dt",
                format!("got {}, expected at least 1e-5 s", p.dt),
            ));
        }
        if p.dt > 0.05 {
            return Err(SceneError::at(
                file,
                "physics.dt",
                format!(
                    "got {}, expected at most 0.05 s (contacts of a 6 cm wheel need small steps)",
                    p.dt
                ),
            ));
        }
        if p.substeps == 0 || p.substeps > 64 {
            return Err(SceneError::at(
                file,
                "physics.substeps",
                format!("got {}, expected 1..=64", p.substeps),
            ));
        }
        positive("physics.gravity", p.gravity, "(m/s²)")?;
        if !(0.0..=1.0).contains(&p.warmstart) {
            return Err(SceneError::at(
                file,
                "physics.warmstart",
                format!("got {}, expected a coefficient in [0, 1]", p.warmstart),
            ));
        }
        positive("physics.tip_angle_deg", p.tip_angle_deg, "(deg)")?;
        positive("physics.lift_off_time", p.lift_off_time, "(s)")?;
        positive("physics.slip_threshold", p.slip_threshold, "(m/s)")?;
        positive("record.rate", self.record.rate, "(Hz)")?;
        non_negative(
            "record.force_arrow_scale",
            self.record.force_arrow_scale,
            "(m/N)",
        )?;
        // Rates must be whole multiples of the physics step.
        let physics_rate = 1.0 / p.dt;
        for (key, rate) in [
            ("controller.rate", c.rate),
            ("record.rate", self.record.rate),
        ] {
            if rate > 0.0 {
                let ratio = physics_rate / rate;
                if ratio < 1.0 - 1e-9 || (ratio - ratio.round()).abs() > 1e-6 {
                    return Err(SceneError::at(
                        file,
                        key,
                        format!(
                            "got {rate} Hz, expected the physics rate {physics_rate} Hz divided by a whole number"
                        ),
                    ));
                }
            }
        }
        Ok(())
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

fn kinetic_at_most_static(
    file: &Path,
    key: &str,
    mu_static: f64,
    mu_kinetic: Option<f64>,
) -> Result<(), SceneError> {
    match mu_kinetic {
        Some(k) if !(k.is_finite() && k >= 0.0 && k <= mu_static) => Err(SceneError::at(
            file,
            key,
            format!("got {k}, expected a kinetic friction coefficient in [0, μ_s = {mu_static}]"),
        )),
        _ => Ok(()),
    }
}

/// Applies one `key=value` override to the scene table. The value is read as a TOML value
/// (`0.2`, `true`, `"paper"`, `[1, 2]`); if it does not parse as one it is taken as a string.
pub fn apply_override(table: &mut toml::Table, assignment: &str) -> Result<(), String> {
    let (key, value) = assignment
        .split_once('=')
        .ok_or_else(|| format!("expected key=value, got `{assignment}`"))?;
    let key = key.trim();
    let value = value.trim();
    if key.is_empty() {
        return Err(format!("expected key=value, got `{assignment}`"));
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
                return Err(format!(
                    "`{}` is not a table, cannot set `{key}`",
                    parts[..=i].join(".")
                ));
            }
        };
    }
    Ok(())
}
