//! # twmr-sim
//!
//! A simulator of a three-wheeled mobile robot (two driven wheels and a caster) whose wheels
//! slip: the robot is loaded from URDF into Rapier and touches the ground through Coulomb
//! friction contacts, driven by the backstepping + sliding-mode controller and torque limiter of
//! Dinh et al., with the paper's analytic slip model run beside the physics and every run
//! recorded for the Rerun viewer.
//!
//! The data flow of one run, one module per box (see `docs/design.md#data-flow`):
//! [`scene`] → [`robot`], [`ground`], [`trajectory`] → [`physics`] ⇄ [`control`] (and
//! [`analytic`] beside them) → [`sim`] → [`sample::Sample`]s → [`metrics`] and the recording →
//! [`summary`]; [`runner`] does one run with its outputs, [`experiment`] many.
//!
//! The ports between the boxes live in modules of their own, so that no consumer imports its
//! producer: [`measurement`] (what the physics measures), [`sample`] (one step as every
//! observer sees it), [`slip`] (what counts as slip), [`setup`] (what a run's boxes are built
//! from, once).
#![warn(missing_docs)]

// The public surface is what a user of the library may touch: the modules below marked `pub`
// and the types re-exported at the end. The rest is the library's own.

// The ports between the boxes, and the rules they share.
mod artefacts;
mod initial;
pub mod law;
pub mod measurement;
mod normal_force;
mod overrides;
mod param;
pub mod sample;
pub mod setup;
pub mod slip;

// The boxes of the data flow.
pub mod analytic;
pub mod control;
pub mod ground;
pub mod physics;
pub mod robot;
pub mod sensors;
pub mod trajectory;
pub mod tyre;

// The loop and its observers.
pub mod batch;
pub mod metrics;
mod record;
pub mod sim;
pub mod stepping;
pub mod summary;

// Scenes, runs and studies.
pub mod bench;
pub mod experiment;
pub mod plot;
pub mod runner;
pub mod scene;
pub mod tune;

// Reading untrusted files and writing outputs, for the command line and tools.
pub mod input;
pub mod load;
pub mod output;

// The types of a scene's tables and of a sample whose modules are the library's own.
pub use artefacts::Artefacts;
pub use initial::InitialState;
pub use normal_force::NormalForceSource;
pub use param::ParamError;
pub use record::RecordParams;

// The CSV's columns, each with its unit and meaning (what the recording's time series are too).
pub use record::columns::{Column, columns, columns_with};

// Where a run starts and what it ends with.
pub use law::{Action, ControlInput, Controller};
pub use robot::RobotModel;
pub use runner::{LawFactory, RunOptions, RunReport, run_scene, run_scene_with};
pub use sample::{Sample, Status};
pub use scene::Scene;
pub use sim::Simulation;
