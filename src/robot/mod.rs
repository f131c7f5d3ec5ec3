//! The robot: its URDF read once into a [`RobotModel`] (geometry, masses, inertias, drive
//! joints) shared by every consumer — the Rapier world, the controller's feed-forward, the
//! torque limiter, the analytic models and the recording's geometry.

mod loads;
mod model;
mod spec;
mod urdf;

pub use loads::LoadModel;
pub use model::{
    BodyModel, CHASSIS, CasterModel, ColliderModel, RobotModel, Shape, Side, VisualModel,
    WheelModel,
};
pub use spec::{RobotSpec, WheelShape};
pub use urdf::{RobotError, UrdfProblem};
