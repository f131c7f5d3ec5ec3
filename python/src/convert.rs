//! The port between Python's values and the crate's: an action from its kind code and values,
//! and what a run wrote as the tuple the Python side unpacks.

use std::path::PathBuf;

use pyo3::prelude::*;

use twmr_sim::Action;

/// The action of kind `kind` with values `(a, b)`: 0 built in, 1 (v, ω), 2 torques
/// (right, left), 3 torques through the limiter.
pub fn action(kind: u8, a: f64, b: f64) -> PyResult<Action> {
    Ok(match kind {
        0 => Action::Builtin,
        1 => Action::Velocity { v: a, omega: b },
        2 => Action::Torque([a, b]),
        3 => Action::LimitedTorque([a, b]),
        _ => {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "action kind {kind}: expected 0 (builtin), 1 (velocity), 2 (torque) or 3 (limited torque)"
            )));
        }
    })
}

/// What a run wrote: its summary (JSON) and the paths of its CSV, recording, comparison and
/// ROS 2 bag.
pub type Written = (
    String,
    Option<PathBuf>,
    Option<PathBuf>,
    Option<PathBuf>,
    Option<PathBuf>,
);

/// [`Written`] of a run's report.
pub fn written(report: twmr_sim::RunReport) -> Written {
    let summary = serde_json::to_string(&report.summary).unwrap_or_default();
    let compare = report.comparison.map(|(_, path)| path);
    (
        summary,
        report.csv_path,
        report.rrd_path,
        compare,
        report.mcap_path,
    )
}
