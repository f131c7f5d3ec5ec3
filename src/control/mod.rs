//! The controller: backstepping position loop → velocity loop → torque limiter → τ_R, τ_L.
//!
//! It reads only the typed [`Measurement`] and the [`Reference`]; it never touches Rapier.

pub mod backstepping;
pub mod fractional;
pub mod limiter;
pub mod velocity;

use serde::{Deserialize, Serialize};

use crate::measurement::Measurement;
use crate::measurement::Side;
use crate::normal_force::NormalForces;
use crate::param::{self, ParamError};
use crate::setup::RunSetup;
use crate::slip::WheelParams;
use crate::trajectory::Reference;
use backstepping::{CommandLimits, CommandShaper, Gains, TrackingError, VelocityCommand};
use limiter::{LimiterMode, LimiterParams, TorqueBounds, WheelLimitInput};
use velocity::{FopidGains, PaperGains, Plant, SmcGains, VelocityLaw, VelocityLoop, WheelEffort};

/// The controller's parameters (`[controller]`): one flat table in the scene, each group owned
/// by the part of the controller that uses it.
///
/// NOTE: the groups are `#[serde(flatten)]`ed; serde then reports a bad value inside one by
/// the table's path only, so [`ControllerParams::locate_error`] finds its key.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerParams {
    /// Control rate (Hz); must divide the physics rate. 0 means every physics step.
    pub rate: f64,
    /// Backstepping gains k1, k2, k3.
    #[serde(flatten)]
    pub gains: Gains,
    /// Command limits v_max, a_max, omega_max, alpha_max.
    #[serde(flatten)]
    pub limits: CommandLimits,
    /// Velocity-loop law.
    pub velocity_law: VelocityLaw,
    /// Add the COM-offset terms (−m d ω² to F₁, m d v ω to τ₂) that the paper drops by
    /// assuming the COM at Q (eq. 16–17). Our robot's COM is 4.35 cm behind the axle: without
    /// them the paper law holds a steady 2.8 cm offset on the 10 m circle.
    pub com_compensation: bool,
    /// Gains of the `paper` law, k_a and k_b.
    #[serde(flatten)]
    pub paper: PaperGains,
    /// Parameters of the `smc` law.
    #[serde(flatten)]
    pub smc: SmcGains,
    /// Parameters of the `fopid` law.
    #[serde(flatten)]
    pub fopid: FopidGains,
}

impl Default for ControllerParams {
    fn default() -> Self {
        ControllerParams {
            rate: 0.0,
            gains: Gains::default(),
            limits: CommandLimits::default(),
            velocity_law: VelocityLaw::Paper,
            com_compensation: true,
            paper: PaperGains::default(),
            smc: SmcGains::default(),
            fopid: FopidGains::default(),
        }
    }
}

impl ControllerParams {
    /// Checks the values; keys relative to `[controller]`.
    pub fn validate(&self) -> Result<(), ParamError> {
        param::non_negative("rate", self.rate, "(Hz; 0 = physics rate)")?;
        self.gains.validate()?;
        self.paper.validate()?;
        self.smc.validate()?;
        self.fopid.validate()?;
        self.limits.validate()
    }

    /// The key and message of a deserialization error inside a flattened group of `table`
    /// (the `[controller]` table), if there is one.
    pub fn locate_error(table: &toml::Table) -> Option<ParamError> {
        fn probe<T: serde::de::DeserializeOwned>(table: &toml::Table) -> Option<ParamError> {
            serde_path_to_error::deserialize::<_, T>(toml::Value::Table(table.clone()))
                .err()
                .map(|e| ParamError::new(e.path().to_string(), e.inner().message()))
        }
        probe::<Gains>(table)
            .or_else(|| probe::<CommandLimits>(table))
            .or_else(|| probe::<PaperGains>(table))
            .or_else(|| probe::<SmcGains>(table))
            .or_else(|| probe::<FopidGains>(table))
    }
}

/// Everything the controller decided at one update.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Command {
    /// The reference it tracked.
    pub reference: Reference,
    /// Tracking error in the robot frame.
    pub error: TrackingError,
    /// The backstepping output before saturation, (v, ω).
    pub raw: (f64, f64),
    /// The saturated, rate-limited velocity command.
    pub velocity: VelocityCommand,
    /// The velocity loop's output (force, moment, unlimited torques).
    pub effort: WheelEffort,
    /// The limiter's bounds per wheel `[right, left]`.
    pub bounds: [TorqueBounds; 2],
    /// Torque sent to the motors `[right, left]` (N·m).
    pub torque: [f64; 2],
}

/// The built-in closed-loop controller of a scene: backstepping, velocity loop, limiter.
#[derive(Debug, Clone)]
pub struct BuiltinController {
    gains: Gains,
    shaper: CommandShaper,
    velocity_loop: VelocityLoop,
    plant: Plant,
    limiter_mode: LimiterMode,
    normal_forces: NormalForces,
    assumed_mu: Option<f64>,
    /// `ellipse`: the share of the friction circle the command may use.
    margin: f64,
    wheels: [WheelParams; 2],
    dt: f64,
}

impl BuiltinController {
    /// The controller of `setup`'s robot with `params` and `limiter`, its normal loads from
    /// the setup's load model, updated every `dt` seconds.
    pub fn new(
        setup: &RunSetup,
        params: &ControllerParams,
        limiter: &LimiterParams,
        dt: f64,
    ) -> Self {
        let (model, loads) = (setup.model, setup.loads);
        BuiltinController {
            gains: params.gains,
            shaper: CommandShaper::new(params.limits),
            velocity_loop: VelocityLoop::new(
                params.velocity_law,
                params.paper,
                params.smc,
                params.fopid,
            ),
            plant: Plant {
                effective_mass: model.effective_mass(),
                effective_yaw_inertia: model.effective_yaw_inertia(),
                wheel_radius: model.wheel_radius(),
                half_track: model.half_track(),
                mass_times_com_offset: if params.com_compensation {
                    model.mass() * model.com_offset().dot(&model.forward_in_chassis)
                } else {
                    0.0
                },
            },
            limiter_mode: limiter.mode,
            normal_forces: NormalForces::new(
                limiter.normal_force,
                limiter.paper_normal_force,
                loads,
                setup.ground.clone(),
            ),
            assumed_mu: limiter.mu,
            margin: limiter.margin,
            wheels: model.wheels.each_ref().map(WheelParams::from),
            dt,
        }
    }

    /// One control update from the measurement and the reference at the same instant.
    pub fn update(&mut self, measurement: &Measurement, reference: &Reference) -> Command {
        self.update_from(measurement, reference, None)
    }

    /// One control update with the body-velocity command `velocity` (v, ω) in place of the
    /// backstepping output: the command limits, velocity loop and limiter as in [`Self::update`].
    pub fn track_velocity(
        &mut self,
        measurement: &Measurement,
        reference: &Reference,
        velocity: (f64, f64),
    ) -> Command {
        self.update_from(measurement, reference, Some(velocity))
    }

    /// The command of wheel torques chosen outside the controller (NaN where a stage of the
    /// built-in controller did not run).
    pub fn torque_command(
        measurement: &Measurement,
        reference: &Reference,
        torque: [f64; 2],
    ) -> Command {
        let m = measurement;
        let nan = f64::NAN;
        Command {
            reference: *reference,
            error: TrackingError::new(reference, m.x, m.y, m.theta),
            raw: (nan, nan),
            velocity: VelocityCommand {
                v: nan,
                omega: nan,
                v_dot: nan,
                omega_dot: nan,
            },
            effort: WheelEffort {
                e_v: nan,
                e_omega: nan,
                force: nan,
                moment: nan,
                torque,
            },
            bounds: [[f64::NEG_INFINITY, f64::INFINITY]; 2],
            torque,
        }
    }

    /// [`Self::torque_command`] through the limiter, for a command that asks for no wheel
    /// acceleration of its own.
    pub fn limit_torque(
        &self,
        measurement: &Measurement,
        reference: &Reference,
        torque: [f64; 2],
    ) -> Command {
        let m = measurement;
        let normal_force = self.normal_forces.resolve(m);
        let mut command = Self::torque_command(m, reference, torque);
        for i in 0..2 {
            let input = WheelLimitInput {
                mu: self.assumed_mu.unwrap_or(m.wheels[i].surface_mu),
                normal_force: normal_force[i],
                spin_acceleration: 0.0,
            };
            command.bounds[i] = limiter::bounds(self.limiter_mode, &self.wheels[i], &input);
            command.torque[i] = torque[i]
                .max(command.bounds[i][0])
                .min(command.bounds[i][1]);
        }
        command
    }

    fn update_from(
        &mut self,
        measurement: &Measurement,
        reference: &Reference,
        velocity: Option<(f64, f64)>,
    ) -> Command {
        let m = measurement;
        let error = TrackingError::new(reference, m.x, m.y, m.theta);
        let raw =
            velocity.unwrap_or_else(|| backstepping::kanayama(&self.gains, reference, &error));
        let normal_force = self.normal_forces.resolve(m);
        let velocity = if self.limiter_mode == LimiterMode::Ellipse {
            // The friction circle of the two wheels together, as an acceleration budget:
            // m √(v̇² + (vω)²) ≤ margin μ (N_R + N_L), with the smaller μ under the wheels.
            let mu = (0..2)
                .map(|i| self.assumed_mu.unwrap_or(m.wheels[i].surface_mu))
                .fold(f64::INFINITY, f64::min);
            let budget = (self.margin * mu * (normal_force[0] + normal_force[1])
                / self.plant.effective_mass)
                .max(0.0);
            // Centripetal first, keeping the curvature ω/v of the command; the rest of the
            // circle is left to the longitudinal acceleration.
            let centripetal = (raw.0 * raw.1).abs();
            let raw = if centripetal > budget {
                let scale = (budget / centripetal).sqrt();
                (raw.0 * scale, raw.1 * scale)
            } else {
                raw
            };
            // Outside the circle already (a start too fast for the ground), the command may
            // slow down at the whole budget: slowing is what brings it back in.
            let (pv, pw) = self.shaper.previous().unwrap_or((m.v, m.omega));
            let used = (pv * pw).abs();
            let longitudinal = if used >= budget {
                budget
            } else {
                (budget * budget - used * used).sqrt()
            };
            self.shaper
                .shape_within(raw, (m.v, m.omega), self.dt, longitudinal)
        } else {
            self.shaper.shape(raw, (m.v, m.omega), self.dt)
        };
        let effort = self
            .velocity_loop
            .update(&self.plant, &velocity, m.v, m.omega, self.dt);
        let mut bounds = [[f64::NEG_INFINITY, f64::INFINITY]; 2];
        let mut torque = effort.torque;
        for (i, side) in Side::BOTH.into_iter().enumerate() {
            // Desired wheel acceleration: v_i = v ∓ aω (eq. 2; + for the right wheel at y = −a).
            let wheel_accel =
                velocity.v_dot - side.y_sign() * self.plant.half_track * velocity.omega_dot;
            let mu = self.assumed_mu.unwrap_or(m.wheels[i].surface_mu);
            // The wheel can only spin up as fast as the robot can accelerate on the traction
            // there is: each wheel pushes its half of the effective mass with at most μN.
            let reachable = (mu * normal_force[i] / (self.plant.effective_mass / 2.0)).max(0.0);
            let input = WheelLimitInput {
                mu,
                normal_force: normal_force[i],
                spin_acceleration: wheel_accel.max(-reachable).min(reachable)
                    / self.wheels[i].radius,
            };
            bounds[i] = limiter::bounds(self.limiter_mode, &self.wheels[i], &input);
            // max/min, not clamp: a non-finite bound must not panic (the run then ends as
            // diverged).
            torque[i] = torque[i].max(bounds[i][0]).min(bounds[i][1]);
        }
        // Motor limits act in the physics; the limiter's are known here (anti-windup).
        self.velocity_loop.set_saturated(torque != effort.torque);
        Command {
            reference: *reference,
            error,
            raw,
            velocity,
            effort,
            bounds,
            torque,
        }
    }
}
