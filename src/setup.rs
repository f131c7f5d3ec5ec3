//! What one run is built from, once: the robot, the ground, the start, the normal-load model and
//! the definition of slip. [`crate::sim::Simulation::new`] builds it and hands it to the world,
//! the controller and the analytic models, so that each reads the same ground and the same
//! loads (and none keeps a copy of the map of its own).

use std::sync::Arc;

use crate::ground::Ground;
use crate::initial::InitialState;
use crate::robot::{LoadModel, RobotModel};
use crate::slip::SlipCriterion;

/// The parts of a run shared by the boxes of its loop.
#[derive(Debug, Clone)]
pub struct RunSetup<'a> {
    /// The robot, as loaded from its URDF.
    pub model: &'a RobotModel,
    /// The ground, shared read only.
    pub ground: Arc<Ground>,
    /// Where the robot starts (the physics' bodies and the analytic twin alike).
    pub initial: InitialState,
    /// Normal loads under acceleration, under the gravity into the ground at the start.
    pub loads: LoadModel,
    /// What counts as slip.
    pub slip: SlipCriterion,
}

impl<'a> RunSetup<'a> {
    /// The setup of `model` on `ground` from `initial`: the loads are the robot's under the part
    /// of gravity into the ground under the start (g cos α on a slope), with tyres of lateral
    /// stiffness `lateral_stiffness_per_load` per unit load (1/m; 0 for rigid ones).
    pub fn new(
        model: &'a RobotModel,
        ground: Ground,
        initial: InitialState,
        lateral_stiffness_per_load: f64,
        slip: SlipCriterion,
    ) -> Self {
        let into_ground = ground.terrain().gravity_at(initial.x, initial.y).1;
        let loads = model
            .load_model(into_ground)
            .with_lateral_compliance(lateral_stiffness_per_load);
        RunSetup {
            model,
            ground: Arc::new(ground),
            initial,
            loads,
            slip,
        }
    }
}
