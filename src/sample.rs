//! One step of a run as everyone downstream of the loop sees it: the [`Sample`] that
//! [`crate::sim::Simulation::step`] yields and the runner hands to every observer (metrics, the
//! slip comparison, the CSV, the recording), and the [`Status`] a run ends with.

use serde::{Deserialize, Serialize};

use crate::artefacts::Artefacts;
use crate::measurement::{BodyPoses, Measurement};
use crate::trajectory::Reference;

// What a sample carries from the controller and the analytic side: observers of the run reach
// them through here, not through the boxes that make them.
pub use crate::analytic::AnalyticSample;
pub use crate::control::Command;

/// How a run ended. Written into the summary as `"status": NAME` with the `"reason"` beside
/// it, and read back from there (a sweep keeping a run, a merge).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "status", content = "reason")]
pub enum Status {
    /// Ran for the whole duration.
    Completed,
    /// The chassis tilted past the limit, or a wheel lost the ground for too long.
    TippedOver(String),
    /// The state became non-finite or left the ground.
    Diverged(String),
    /// Stopped by the user (Ctrl-C, SIGTERM, SIGHUP).
    Interrupted,
    /// Ended early because its recording could not be written (the reason names the file and
    /// the OS error); the run's other outputs were written.
    RecordingFailed(String),
}

impl Status {
    /// Short name: `completed`, `tipped_over`, `diverged`, `interrupted`, `recording_failed`.
    pub fn name(&self) -> &'static str {
        match self {
            Status::Completed => "completed",
            Status::TippedOver(_) => "tipped_over",
            Status::Diverged(_) => "diverged",
            Status::Interrupted => "interrupted",
            Status::RecordingFailed(_) => "recording_failed",
        }
    }

    /// Whether the run went on to its end: neither interrupted nor cut short by its
    /// recording (it may still have tipped over or diverged, which is its result).
    pub fn finished(&self) -> bool {
        !matches!(self, Status::Interrupted | Status::RecordingFailed(_))
    }
}

impl std::fmt::Display for Status {
    /// The short name, as the tables write it.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Everything known at one physics step.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Step index.
    pub step: usize,
    /// Simulated time (s).
    pub t: f64,
    /// The reference at t.
    pub reference: Reference,
    /// The physics' measurement at t.
    pub measurement: Measurement,
    /// The latest controller update (held between updates).
    pub command: Command,
    /// Torque the motors apply `[right, left]` (N·m), after their torque–speed limits.
    pub applied_torque: [f64; 2],
    /// Whether each wheel slips ([`crate::slip::SlipCriterion::is_slipping`]).
    pub slipping: [bool; 2],
    /// Whether each wheel's friction is at its cone ([`crate::slip::is_saturated`]).
    pub friction_saturated: [bool; 2],
    /// The contact solver's artefacts at this step.
    pub artefacts: Artefacts,
    /// The analytic models' view of the same instant, when they run.
    pub analytic: Option<AnalyticSample>,
    /// The sensors' readings and odometry, when `sensors.enabled`.
    pub sensors: Option<crate::sensors::SensorSample>,
    /// The bodies' world poses, for drawing.
    pub body_poses: BodyPoses,
    /// Whether this is the run's last sample.
    pub last: bool,
}

impl Sample {
    /// World-frame position error of Q (m): (x_r − x, y_r − y).
    pub fn position_error(&self) -> (f64, f64) {
        (
            self.reference.x - self.measurement.x,
            self.reference.y - self.measurement.y,
        )
    }
}
