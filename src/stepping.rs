//! The stepping API: a scene as an open loop, `reset`, `step(action)`, `observation`, as the
//! engines a controls researcher knows (MuJoCo, PyBullet, Drake, Gymnasium) offer it.
//!
//! ```no_run
//! use twmr_sim::{Action, stepping::Sim};
//!
//! let mut sim = Sim::from_file("scenes/circle.toml", &["ground.mu=0.2"])?;
//! sim.reset();
//! while sim.status().is_none() {
//!     let o = sim.observation();
//!     // Drive at the reference's speed, turning at its rate.
//!     let action = Action::Velocity { v: o.reference.v, omega: o.reference.omega };
//!     sim.step(action);
//! }
//! println!("{:?}: RMSE {:.4} m", sim.status(), sim.metrics().rmse_position);
//! # Ok::<(), anyhow::Error>(())
//! ```
//!
//! One [`Sim::step`] applies the action from the current instant t over one physics step
//! (the action is the command of a control update when one is due at t; between updates, at
//! a `controller.rate` below the physics rate, the command of the last update is held) and
//! returns the observation at t + dt. The samples of the steps taken are the same as
//! [`Simulation::step`]'s (a run stepped with [`Action::Builtin`] throughout is bit-identical
//! to `twmr run`) and feed the same [`Metrics`].

use std::path::Path;

use anyhow::Context;

use crate::law::Action;
use crate::measurement::Measurement;
use crate::metrics::Metrics;
use crate::robot::RobotModel;
use crate::runner::load_robot;
use crate::sample::{Sample, Status};
use crate::scene::Scene;
use crate::sim::Simulation;
use crate::summary::Summary;
use crate::trajectory::Reference;

/// What the robot and the task look like at one instant.
#[derive(Debug, Clone, Copy)]
pub struct Observation {
    /// Simulated time (s).
    pub t: f64,
    /// The robot as measured (world frame ENU, z up, REP-103; pose of Q, the axle midpoint;
    /// body twist; per wheel `[right, left]`: spin, N, friction, slip velocity and ratio).
    pub measurement: Measurement,
    /// The reference trajectory at `t`.
    pub reference: Reference,
}

/// A scene, stepped from outside.
pub struct Sim {
    scene: Scene,
    model: RobotModel,
    sim: Simulation,
    metrics: Metrics,
    observation: Observation,
    last: Option<Sample>,
}

impl Sim {
    /// The scene in `path` with `overrides` (`KEY=VALUE`, as `--set` takes them), reset.
    pub fn from_file(path: impl AsRef<Path>, overrides: &[&str]) -> anyhow::Result<Sim> {
        let path = path.as_ref();
        let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        let scene = Scene::load(path, &overrides).with_context(|| path.display().to_string())?;
        Sim::new(scene)
    }

    /// A loaded scene, reset (its robot read from the scene's URDF).
    pub fn new(scene: Scene) -> anyhow::Result<Sim> {
        let model = load_robot(&scene)?;
        let mut sim = Simulation::new(&scene, &model);
        let observation = observe(&mut sim);
        Ok(Sim {
            metrics: Metrics::new(scene.physics.dt),
            scene,
            model,
            sim,
            observation,
            last: None,
        })
    }

    /// Starts the scene again from its initial state (the same as a new `Sim`: bit for bit).
    pub fn reset(&mut self) -> &Observation {
        self.sim = Simulation::new(&self.scene, &self.model);
        self.metrics = Metrics::new(self.scene.physics.dt);
        self.last = None;
        self.observation = observe(&mut self.sim);
        &self.observation
    }

    /// Applies `action` from now over one physics step and returns the observation after it.
    /// Once the run has ended ([`Self::status`]), it changes nothing.
    pub fn step(&mut self, action: Action) -> &Observation {
        self.sim.set_action(action);
        if let Some(sample) = self.sim.step() {
            self.metrics.add(&sample);
            self.last = Some(sample);
            self.sim.advance();
            self.observation = observe(&mut self.sim);
        }
        &self.observation
    }

    /// The current observation.
    pub fn observation(&self) -> &Observation {
        &self.observation
    }

    /// The full sample of the last step taken (command, applied torques, slip flags, the
    /// analytic models' values when `analytic.enabled`): what the CSV and the recording get.
    pub fn last_sample(&self) -> Option<&Sample> {
        self.last.as_ref()
    }

    /// How the run ended (completed at the scene's duration, tipped over, diverged), or
    /// `None` while it goes on.
    pub fn status(&self) -> Option<&Status> {
        self.sim.status()
    }

    /// The figures of merit of the steps taken so far.
    pub fn metrics(&self) -> &Metrics {
        &self.metrics
    }

    /// The summary of the steps taken so far, as `twmr run` writes it.
    pub fn summary(&self) -> Summary {
        let status = self.status().cloned().unwrap_or(Status::Interrupted);
        let steps = self.sim.steps_taken();
        Summary::new(
            &self.scene,
            &self.model,
            status,
            steps,
            self.metrics.clone(),
        )
    }

    /// The scene being run.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }
}

fn observe(sim: &mut Simulation) -> Observation {
    let (measurement, reference) = sim.observe();
    Observation {
        t: measurement.t,
        measurement,
        reference,
    }
}
