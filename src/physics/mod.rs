//! The Rapier world: the ground and its friction map, the robot from its
//! [`crate::robot::RobotModel`], wheel actuation through ideal motors, stepping, and the
//! [`crate::measurement::Measurement`] of each step.
//!
//! Rapier speaks glam f32; everything leaving this module is nalgebra/f64 or plain `f64`
//! (`convert`), and no Rapier type is part of its interface (the test hooks `World::rapier*`
//! are hidden from it).

pub mod batch;
mod build;
mod caster;
mod compliance;
mod contact;
mod convert;
mod friction;
mod measure;
mod params;
mod sliding;
mod tyre;
mod world;

pub use crate::initial::InitialState;
pub use batch::{BatchEntry, BatchError, WorldBatch};
pub use friction::{SLIDE_SPEED, STICTION_SPEED};
pub use params::PhysicsParams;
pub use world::World;
