//! The controller: backstepping position loop → velocity loop → torque limiter → τ_R, τ_L.
//!
//! It reads only the typed [`Measurement`] and the [`Reference`]; it never touches Rapier.

pub mod backstepping;
pub mod limiter;
pub mod velocity;

use crate::physics::Measurement;
use crate::robot::RobotModel;
use crate::scene::{LimiterMode, NormalForceSource, Scene, VelocityLaw};
use crate::trajectory::Reference;
use backstepping::{CommandLimits, CommandShaper, Gains, TrackingError, VelocityCommand};
use limiter::{TorqueBounds, WheelLimitInput, WheelParams};
use velocity::{Plant, VelocityLoop, WheelEffort};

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

/// The closed-loop controller of a scene.
#[derive(Debug, Clone)]
pub struct Controller {
    gains: Gains,
    shaper: CommandShaper,
    velocity_loop: VelocityLoop,
    plant: Plant,
    limiter_mode: LimiterMode,
    normal_source: NormalForceSource,
    paper_normal_force: f64,
    static_normal: [f64; 2],
    assumed_mu: Option<f64>,
    wheels: [WheelParams; 2],
    dt: f64,
}

impl Controller {
    /// The controller of `scene` for `model`, updated every `dt` seconds.
    pub fn new(model: &RobotModel, scene: &Scene, dt: f64) -> Self {
        let c = &scene.controller;
        let velocity_loop = match c.velocity_law {
            VelocityLaw::Paper => VelocityLoop::Paper {
                k_a: c.k_a,
                k_b: c.k_b,
            },
            VelocityLaw::Smc => VelocityLoop::Smc {
                lambda: c.smc_lambda,
                gain_v: c.smc_gain_v,
                gain_omega: c.smc_gain_omega,
                boundary: c.smc_boundary,
                integral_v: 0.0,
                integral_omega: 0.0,
            },
        };
        let loads = model.static_normal_loads(scene.physics.gravity);
        let wheel = |i: usize| WheelParams {
            mass: model.wheels[i].mass,
            radius: model.wheels[i].radius,
            spin_inertia: model.wheels[i].spin_inertia,
        };
        Controller {
            gains: Gains {
                k1: c.k1,
                k2: c.k2,
                k3: c.k3,
            },
            shaper: CommandShaper::new(CommandLimits {
                v_max: c.v_max,
                a_max: c.a_max,
                omega_max: c.omega_max,
                alpha_max: c.alpha_max,
            }),
            velocity_loop,
            plant: Plant {
                mass: model.effective_mass(),
                yaw_inertia: model.effective_yaw_inertia(),
                wheel_radius: model.wheel_radius(),
                half_track: model.half_track(),
                mass_times_com_offset: if c.com_compensation {
                    model.mass() * model.com_offset().dot(&model.forward_in_chassis)
                } else {
                    0.0
                },
            },
            limiter_mode: scene.limiter.mode,
            normal_source: scene.limiter.normal_force,
            paper_normal_force: scene.limiter.paper_normal_force,
            static_normal: [loads[0], loads[1]],
            assumed_mu: scene.limiter.mu,
            wheels: [wheel(0), wheel(1)],
            dt,
        }
    }

    /// One control update from the measurement and the reference at the same instant.
    pub fn update(&mut self, measurement: &Measurement, reference: &Reference) -> Command {
        let m = measurement;
        let error = TrackingError::new(reference, m.x, m.y, m.theta);
        let raw = backstepping::kanayama(&self.gains, reference, &error);
        let velocity = self.shaper.shape(raw, (m.v, m.omega), self.dt);
        let effort = self
            .velocity_loop
            .update(&self.plant, &velocity, m.v, m.omega, self.dt);
        let mut bounds = [[f64::NEG_INFINITY, f64::INFINITY]; 2];
        let mut torque = effort.torque;
        // Desired wheel accelerations, right then left: v_i = v ± aω (eq. 2).
        let a = self.plant.half_track;
        let wheel_accel = [
            velocity.v_dot + a * velocity.omega_dot,
            velocity.v_dot - a * velocity.omega_dot,
        ];
        for i in 0..2 {
            // Before the first physics step no contact has been solved: fall back to statics.
            let contact_known = m.wheels.iter().any(|w| w.in_contact);
            let normal_force = match self.normal_source {
                NormalForceSource::Paper => self.paper_normal_force,
                NormalForceSource::Measured if contact_known => m.wheels[i].normal_force.max(0.0),
                NormalForceSource::Static | NormalForceSource::Measured => {
                    self.static_normal[i].max(0.0)
                }
            };
            let mu = self.assumed_mu.unwrap_or(m.wheels[i].surface_mu);
            // The wheel can only spin up as fast as the robot can accelerate on the traction
            // there is: each wheel pushes its half of the effective mass with at most μN.
            let reachable = (mu * normal_force / (self.plant.mass / 2.0)).max(0.0);
            let input = WheelLimitInput {
                mu,
                normal_force,
                spin_acceleration: wheel_accel[i].max(-reachable).min(reachable)
                    / self.wheels[i].radius,
            };
            bounds[i] = limiter::bounds(self.limiter_mode, &self.wheels[i], &input);
            // max/min, not clamp: a non-finite bound must not panic (the run then ends as
            // diverged).
            torque[i] = torque[i].max(bounds[i][0]).min(bounds[i][1]);
        }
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
