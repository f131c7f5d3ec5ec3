//! The outputs of a run as it goes: the Rerun recording and the per-sample CSV table, both made
//! from one column table. The recorder only writes what it is given; it computes no physics.

pub mod columns;
pub mod csv_log;
pub mod rerun;
pub mod ros_bag;

pub use csv_log::CsvRecorder;
pub use rerun::{RecordingSetup, RerunRecorder, RerunSinks, RrdTarget};
pub use ros_bag::McapRecorder;

use serde::{Deserialize, Serialize};

use crate::param::{self, ParamError};

/// What to record, and how often (`[record]`).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RecordParams {
    /// Sample rate of the recording and the CSV (Hz); must divide the physics rate.
    pub rate: f64,
    /// Scale of the contact-force arrows (m per N).
    pub force_arrow_scale: f64,
}

impl Default for RecordParams {
    fn default() -> Self {
        RecordParams {
            rate: 50.0,
            force_arrow_scale: 0.005,
        }
    }
}

impl RecordParams {
    /// Checks the values; keys relative to `[record]`.
    pub fn validate(&self) -> Result<(), ParamError> {
        param::positive("rate", self.rate, "(Hz)")?;
        param::non_negative("force_arrow_scale", self.force_arrow_scale, "(m/N)")
    }
}
