//! The run's summary (`<scene>.summary.json`): status, figures of merit with their
//! definitions, the robot as loaded, and the scene as resolved (all defaults filled in).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::metrics::Metrics;
use crate::robot::RobotModel;
use crate::sample::Status;
use crate::scene::Scene;

/// What the robot model resolved to, for the record.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RobotFigures {
    /// Total mass (kg).
    pub mass: f64,
    /// Wheel radius R (m).
    pub wheel_radius: f64,
    /// Half track a (m).
    pub half_track: f64,
    /// COM relative to Q in the chassis frame (m).
    pub com_offset: [f64; 3],
    /// Yaw inertia about Q (kg·m²).
    pub yaw_inertia_about_q: f64,
    /// Wheel spin inertia I_wy (kg·m²).
    pub wheel_spin_inertia: f64,
    /// Static normal loads right, left, caster (N).
    pub static_normal_loads: [f64; 3],
    /// Warnings raised loading the URDF.
    pub warnings: Vec<String>,
}

impl RobotFigures {
    /// The figures of a model.
    pub fn new(model: &RobotModel, gravity: f64) -> Self {
        let d = model.com_offset();
        RobotFigures {
            mass: model.mass(),
            wheel_radius: model.wheel_radius(),
            half_track: model.half_track(),
            com_offset: [d.x, d.y, d.z],
            yaw_inertia_about_q: model.yaw_inertia_about_q(),
            wheel_spin_inertia: model.wheels[0].spin_inertia,
            static_normal_loads: model.static_normal_loads(gravity),
            warnings: model.warnings.clone(),
        }
    }
}

/// The summary of one run, as written and as read back (by a sweep keeping a run, a merge):
/// [`Summary::read`].
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Summary {
    /// Scene name.
    pub scene_name: String,
    /// How the run ended.
    #[serde(flatten)]
    pub status: Status,
    /// Physics steps taken.
    pub steps: usize,
    /// How the figures below are defined.
    pub definitions: Definitions,
    /// Figures of merit.
    pub metrics: Metrics,
    /// The robot as loaded.
    pub robot: RobotFigures,
    /// The scene with every default filled in.
    pub scene: Scene,
}

/// Definitions of the summary's figures, written into the file beside them.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Definitions {
    /// RMSE.
    pub rmse_position: String,
    /// RMSE after the start-up transient.
    pub rmse_after_transient: String,
    /// Slip.
    pub slipping: String,
    /// Energy.
    pub energy: String,
    /// Torque variation.
    pub torque_variation: String,
}

impl Summary {
    /// Assembles a summary.
    pub fn new(
        scene: &Scene,
        model: &RobotModel,
        status: Status,
        steps: usize,
        metrics: Metrics,
    ) -> Self {
        Summary {
            scene_name: scene.name.clone(),
            status,
            steps,
            definitions: Definitions {
                rmse_position: "sqrt(mean over every physics step of (x_ref-x)^2 + (y_ref-y)^2), Q's world-frame position error, over the whole run (start-up transient included; see metrics.duration)".into(),
                rmse_after_transient: format!(
                    "as rmse_position, over the physics steps from t = {} s on (null for a shorter run)",
                    crate::metrics::transient_of(scene)
                ),
                slipping: scene.physics.slip_criterion().describe(),
                energy: "positive mechanical work of both motors, integral of sum_i max(tau_i * spin_rate_i, 0) dt".into(),
                torque_variation: "total variation of each wheel's applied torque, sum over physics steps k of |tau_k - tau_(k-1)|".into(),
            },
            metrics,
            robot: RobotFigures::new(model, scene.physics.gravity),
            scene: scene.clone(),
        }
    }

    /// The summary in the file `path`, if it is a regular file within
    /// [`crate::input::DOCUMENT_LIMIT`] that reads as a summary of this version.
    pub fn read(path: &Path) -> Option<Summary> {
        serde_json::from_str(&crate::input::read_document(path).ok()?).ok()
    }

    /// Writes the summary as pretty JSON, atomically (a partial file never stands).
    pub fn write(&self, path: &Path) -> anyhow::Result<()> {
        crate::output::write_atomically(path, serde_json::to_string_pretty(self)?)?;
        Ok(())
    }
}

/// A length (m) for a person to read, in a unit that fits it: `1.542 m`, `12.3 mm`, `4.2 µm`,
/// four significant figures at most (a small robot's RMSE read `0.0000 m` at a fixed m).
pub fn length(metres: f64) -> String {
    if !metres.is_finite() {
        return format!("{metres} m");
    }
    let (value, unit) = match metres.abs() {
        a if a >= 1.0 || a == 0.0 => (metres, "m"),
        a if a >= 1e-3 => (metres * 1e3, "mm"),
        _ => (metres * 1e6, "µm"),
    };
    let decimals = match value.abs() {
        a if a >= 100.0 => 1,
        a if a >= 10.0 => 2,
        _ => 3,
    };
    format!("{value:.decimals$} {unit}")
}

#[cfg(test)]
mod length_tests {
    use super::length;

    #[test]
    fn a_length_reads_in_a_unit_that_fits_it() {
        assert_eq!(length(1.542442979), "1.542 m");
        assert_eq!(length(123.456), "123.5 m");
        assert_eq!(length(0.0123456), "12.35 mm");
        assert_eq!(length(0.00000421), "4.210 µm");
        assert_eq!(length(0.0), "0.000 m");
        assert_eq!(length(f64::NAN), "NaN m");
    }
}
