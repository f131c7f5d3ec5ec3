//! The robot's initial state (`[initial]`): where the physics places the bodies and where the
//! analytic twin starts.

use serde::{Deserialize, Serialize};

use crate::param::{self, ParamError};

/// Initial pose and velocity of Q (`[initial]`); the wheels start rolling without slip.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InitialState {
    /// m.
    pub x: f64,
    /// m.
    pub y: f64,
    /// Heading (rad).
    pub theta: f64,
    /// Forward speed (m/s).
    pub v: f64,
    /// Yaw rate (rad/s).
    pub omega: f64,
}

impl InitialState {
    /// Every value finite; keys relative to `[initial]`.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (k, v) in [
            ("x", self.x),
            ("y", self.y),
            ("theta", self.theta),
            ("v", self.v),
            ("omega", self.omega),
        ] {
            param::finite(k, v)?;
        }
        Ok(())
    }
}

/// The slip the robot starts with, the same for the physics and the analytic twin: none for
/// rigid tyres; under a tyre law, the slip of the steady state of the initial motion (the
/// tyres pre-deflected, so that the run has no start-up transient of its own).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct InitialSlip {
    /// Q's velocity along the axle, to the left (m/s): the lateral slip w.
    pub lateral: f64,
    /// Each wheel's longitudinal slip s_x = R γ̇ − u_i, `[right, left]` (m/s).
    pub wheel: [f64; 2],
    /// The tyre force each wheel carries in that steady state, robot frame (forward, left) (N).
    pub forces: [[f64; 2]; 2],
}
