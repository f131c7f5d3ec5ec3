//! The Rapier world: the ground and its friction map, the robot from its
//! [`crate::robot::RobotModel`], wheel actuation through ideal motors, stepping, and the
//! [`crate::measurement::Measurement`] of each step.
//!
//! Rapier speaks glam f32; everything leaving this module is nalgebra/f64 or plain `f64`
//! (`convert`).

mod convert;
mod friction;
mod measure;
mod params;
mod world;

pub use friction::STICTION_SPEED;
pub use params::{InitialState, PhysicsParams};
pub use world::World;
