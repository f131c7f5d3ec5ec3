//! What one run is built from, once: the robot, the ground, the start, the normal-load model and
//! the definition of slip. [`crate::sim::Simulation::new`] builds it and hands it to the world,
//! the controller and the analytic models, so that each reads the same ground and the same
//! loads (and none keeps a copy of the map of its own).

use std::sync::Arc;

use crate::ground::Ground;
use crate::initial::{InitialSlip, InitialState};
use crate::robot::{LoadModel, RobotModel};
use crate::slip::SlipCriterion;
use crate::tyre::TyreLaw;

/// The parts of a run shared by the boxes of its loop.
#[derive(Debug, Clone)]
pub struct RunSetup<'a> {
    /// The robot, as loaded from its URDF.
    pub model: &'a RobotModel,
    /// The ground, shared read only.
    pub ground: Arc<Ground>,
    /// Where the robot starts (the physics' bodies and the analytic twin alike).
    pub initial: InitialState,
    /// The slip it starts with (the physics and the twin alike).
    pub initial_slip: InitialSlip,
    /// The tyre law of slip; `None` for rigid tyres.
    pub tyre: Option<TyreLaw>,
    /// The lateral stiffness per unit load of rigid tyres' wheel mounts (1/m, 0 for rigid
    /// axles); 0 under a tyre law, whose cornering stiffness is the tyre's lateral compliance.
    pub lateral_stiffness_per_load: f64,
    /// Normal loads under acceleration, under the gravity into the ground at the start.
    pub loads: LoadModel,
    /// What counts as slip.
    pub slip: SlipCriterion,
}

impl<'a> RunSetup<'a> {
    /// The setup of `model` on `ground` from `initial` on tyres `tyre` (`None`: rigid, their
    /// wheels on lateral springs of `lateral_stiffness_per_load` × N, 1/m), starting without
    /// slip ([`RunSetup::with_initial_slip`] sets it): the loads are the robot's under the part
    /// of gravity into the ground under the start (g cos α on a slope).
    pub fn new(
        model: &'a RobotModel,
        ground: Ground,
        initial: InitialState,
        (tyre, lateral_stiffness_per_load): (Option<TyreLaw>, f64),
        slip: SlipCriterion,
    ) -> Self {
        let into_ground = ground
            .terrain()
            .gravity_at(initial.x, initial.y, initial.theta)
            .1;
        let lateral_stiffness_per_load = if tyre.is_some() {
            0.0
        } else {
            lateral_stiffness_per_load
        };
        let loads = model
            .load_model(into_ground)
            .with_lateral_compliance(lateral_stiffness_per_load);
        RunSetup {
            model,
            ground: Arc::new(ground),
            initial,
            initial_slip: InitialSlip::default(),
            tyre,
            lateral_stiffness_per_load,
            loads,
            slip,
        }
    }

    /// The same setup starting with `initial_slip`.
    pub fn with_initial_slip(self, initial_slip: InitialSlip) -> Self {
        RunSetup {
            initial_slip,
            ..self
        }
    }
}
