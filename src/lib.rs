//! # twmr-sim
//!
//! A simulator of a three-wheeled mobile robot (two driven wheels and a caster) whose wheels
//! slip: the robot is loaded from URDF into Rapier and touches the ground through Coulomb
//! friction contacts, driven by the backstepping + sliding-mode controller and torque limiter of
//! Dinh et al., with the paper's analytic slip model run beside the physics and every run
//! recorded for the Rerun viewer.
//!
//! The data flow of one run, one module per box (see `docs/design.md#data-flow`):
//! [`scene`] → [`robot`], [`surface`], [`trajectory`] → [`physics`] ⇄ [`control`] (and
//! [`analytic`] beside them) → [`sim`] → [`sample::Sample`]s → [`metrics`] and [`record`] →
//! [`summary`]; [`runner`] does one run with its outputs, [`experiment`] many.
//!
//! The ports between the boxes live in modules of their own, so that no consumer imports its
//! producer: [`measurement`] (what the physics measures), [`sample`] (one step as every
//! observer sees it), [`slip`] (what counts as slip), [`normal_force`] (the assumed N).
#![warn(missing_docs)]

// Ports and shared rules: these import none of the boxes below.
pub mod artefacts;
pub mod initial;
pub mod input;
pub mod load;
pub mod measurement;
pub mod normal_force;
pub mod output;
mod overrides;
pub mod param;
pub mod slip;

// The boxes of the data flow.
pub mod analytic;
pub mod control;
pub mod physics;
pub mod robot;
pub mod surface;
pub mod terrain;
pub mod trajectory;

// The loop and its observers.
pub mod metrics;
pub mod record;
pub mod sample;
pub mod sim;
pub mod summary;

// Scenes, runs and experiments.
pub mod bench;
pub mod experiment;
pub mod plot;
pub mod runner;
pub mod scene;
pub mod tune;
