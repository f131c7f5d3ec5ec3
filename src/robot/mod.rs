//! The robot: its URDF read once into a [`RobotModel`] (geometry, masses, inertias, drive
//! joints) shared by every consumer — the Rapier world, the controller's feed-forward, the
//! torque limiter, the analytic models and the recording's geometry.

mod error;
mod links;
mod loads;
mod model;
mod spec;
mod urdf;

pub use error::{RobotError, UrdfProblem};
pub use loads::LoadModel;
pub use model::{
    BodyModel, CHASSIS, CasterModel, ColliderModel, MeshFile, RobotModel, Shape, Side,
    VisualGeometry, VisualModel, WheelModel,
};
pub use spec::{RobotSpec, WheelShape};
