//! The scene's `[physics]` and `[initial]` tables.

use serde::{Deserialize, Serialize};

use crate::param::{self, ParamError};
use crate::slip::SlipCriterion;

/// Physics step, solver settings, and when a run ends early (`[physics]`).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhysicsParams {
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

impl Default for PhysicsParams {
    fn default() -> Self {
        PhysicsParams {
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

impl PhysicsParams {
    /// Checks the values; keys relative to `[physics]`.
    pub fn validate(&self) -> Result<(), ParamError> {
        param::positive("dt", self.dt, "(s)")?;
        if self.dt < 1e-5 {
            return Err(ParamError::new(
                "dt",
                format!("got {}, expected at least 1e-5 s", self.dt),
            ));
        }
        if self.dt > 0.05 {
            return Err(ParamError::new(
                "dt",
                format!(
                    "got {}, expected at most 0.05 s (contacts of a 6 cm wheel need small steps)",
                    self.dt
                ),
            ));
        }
        if self.substeps == 0 || self.substeps > 64 {
            return Err(ParamError::new(
                "substeps",
                format!("got {}, expected 1..=64", self.substeps),
            ));
        }
        param::positive("gravity", self.gravity, "(m/s²)")?;
        if !(0.0..=1.0).contains(&self.warmstart) {
            return Err(ParamError::new(
                "warmstart",
                format!("got {}, expected a coefficient in [0, 1]", self.warmstart),
            ));
        }
        param::positive("tip_angle_deg", self.tip_angle_deg, "(deg)")?;
        param::positive("lift_off_time", self.lift_off_time, "(s)")?;
        param::positive("slip_threshold", self.slip_threshold, "(m/s)")
    }

    /// What counts as slip in this run.
    pub fn slip_criterion(&self) -> SlipCriterion {
        SlipCriterion::new(self.slip_threshold)
    }
}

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
