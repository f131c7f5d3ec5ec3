//! # twmr-sim
//!
//! A simulator of a three-wheeled mobile robot (two driven wheels and a caster) whose wheels
//! slip: the robot is loaded from URDF into Rapier and touches the ground through Coulomb
//! friction contacts, driven by the backstepping + sliding-mode controller and torque limiter of
//! Dinh et al., with every run recorded for the Rerun viewer.
//!
//! The data flow of one run, one module per box (see `DESIGN.md`):
//! [`scene`] → [`robot`] → [`physics`] ⇄ [`control`] (with [`trajectory`]) → [`sim`] →
//! [`metrics`] and [`record`].
#![warn(missing_docs)]

pub mod analytic;
pub mod bench;
pub mod control;
pub mod experiment;
pub mod metrics;
pub mod physics;
pub mod record;
pub mod robot;
pub mod runner;
pub mod scene;
pub mod sim;
pub mod surface;
pub mod trajectory;
