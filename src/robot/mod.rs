//! The robot: its URDF read once into a [`RobotModel`] (geometry, masses, inertias, drive
//! joints) shared by every consumer — the Rapier world, the controller's feed-forward, the
//! torque limiter, the analytic models and the recording's geometry.

mod caster;
mod caster_chain;
mod error;
mod hull;
mod links;
mod loads;
mod mesh;
mod model;
mod names;
mod resolve;
mod spec;
mod urdf;
mod xacro;

pub use caster::{
    AXLE_TILT_LIMIT_DEG, DEFAULT_ROLLING_RESISTANCE, DEFAULT_SWIVEL_DAMPING,
    DEFAULT_SWIVEL_FRICTION, MIN_TRAIL, SWIVEL_TILT_LIMIT_DEG, SwivelCasterModel, wrap_angle,
};
pub use error::{RobotError, UrdfProblem};
pub use hull::{HULL_VERTEX_LIMIT, POINT_BUDGET};
pub use links::VISUAL_MESH_BUDGET;
pub use loads::{LoadModel, in_body_frame};
pub use mesh::MeshFormat;
pub use model::{
    BodyModel, CHASSIS, CasterModel, ColliderModel, LinkFrame, MeshFile, RobotModel, Shape,
    VisualGeometry, VisualModel, WheelModel,
};
pub use spec::{RobotSpec, WheelShape};
pub use xacro::{EXPAND_TIMEOUT, XACRO_PROGRAM_VAR};
