//! The port between the loop and a control law: what a law sees at each control update
//! ([`ControlInput`]), what it may ask for ([`Action`]), and the trait a law of one's own
//! implements ([`Controller`]).
//!
//! A law decides at the scene's control rate (`controller.rate`) from the same typed
//! measurement the built-in controller reads; the loop then applies the motor limits and steps
//! the physics. Everything downstream (the recording, the CSV, the metrics, the analytic
//! models) sees a user's law exactly as it sees the built-in one.

use crate::measurement::Measurement;
use crate::trajectory::Reference;

/// What a law asks for at one control update, at the level a researcher works at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action {
    /// The built-in controller, untouched: backstepping, velocity loop, limiter.
    Builtin,
    /// A body-velocity command (v in m/s along the heading, ω in rad/s about z, REP-103) in
    /// place of the backstepping output: through the built-in command limits, velocity loop
    /// and torque limiter.
    Velocity {
        /// Forward speed of Q (m/s).
        v: f64,
        /// Yaw rate (rad/s).
        omega: f64,
    },
    /// Wheel torques `[right, left]` (N·m, positive drives forward), applied after the
    /// motors' torque–speed limits only: no command limits, no torque limiter.
    Torque([f64; 2]),
    /// Wheel torques `[right, left]` (N·m) through the scene's torque limiter (`[limiter]`,
    /// with no wheel acceleration asked for: `traction` bounds them to ±μNR), then the motors'
    /// limits. With `limiter.mode = "off"` the same as [`Action::Torque`].
    LimitedTorque([f64; 2]),
}

/// What a law sees at one control update.
#[derive(Debug, Clone, Copy)]
pub struct ControlInput<'a> {
    /// Simulated time (s).
    pub t: f64,
    /// Seconds until the next update (the control period).
    pub dt: f64,
    /// The robot as measured now (ground truth: pose and twist of Q, per-wheel contact).
    pub measurement: &'a Measurement,
    /// The reference trajectory at `t`.
    pub reference: &'a Reference,
}

/// A control law of one's own, run by the same loop as the built-in laws: `update` is called
/// at every control update with what the robot measures and the reference, and returns what
/// to apply until the next one.
pub trait Controller: Send {
    /// The action to hold until the next control update.
    fn update(&mut self, input: &ControlInput) -> Action;
}

impl<F: FnMut(&ControlInput) -> Action + Send> Controller for F {
    fn update(&mut self, input: &ControlInput) -> Action {
        self(input)
    }
}
