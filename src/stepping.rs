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

use crate::batch::BatchSimulation;
use crate::law::Action;
use crate::measurement::Measurement;
use crate::metrics::Metrics;
use crate::robot::RobotModel;
use crate::runner::{RunOptions, RunReport, SceneRun, Stop, load_robot};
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
    recording: Recording,
}

/// Where a [`Sim`]'s outputs stand.
enum Recording {
    /// None asked for.
    Off,
    /// Being written; a failure of a file is kept for the end.
    On(Box<SceneRun>, Option<Stop>),
    /// Written (or failed) when the run ended.
    Done(Box<anyhow::Result<RunReport>>),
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
            metrics: Metrics::of_scene(&scene),
            scene,
            model,
            sim,
            observation,
            last: None,
            recording: Recording::Off,
        })
    }

    /// Writes what `twmr run` writes for this run (the `.rrd`, the CSV, the summary and, with
    /// `analytic.enabled`, the comparison; `options.rrd` and `options.csv` say which) into
    /// `options.out_dir`, committed when the run ends ([`Self::finish`] ends it early, as an
    /// interrupted run). Only before the first step: after [`Self::new`] or [`Self::reset`].
    /// A run stepped with [`Action::Builtin`] throughout writes `twmr run`'s files byte for
    /// byte.
    pub fn record(&mut self, options: &RunOptions) -> anyhow::Result<()> {
        if self.sim.steps_taken() > 0 {
            anyhow::bail!(
                "Sim::record after {} steps: a recording starts before the first step (after new or reset)",
                self.sim.steps_taken()
            );
        }
        let run = SceneRun::open(&self.scene, &self.model, self.sim.ground(), options)?;
        self.recording = Recording::On(Box::new(run), None);
        Ok(())
    }

    /// Ends the recording now: a run still going is written as interrupted. Returns the
    /// report of what was written (`None` without a recording).
    pub fn finish(&mut self) -> Option<anyhow::Result<RunReport>> {
        self.end_recording(Status::Interrupted);
        match std::mem::replace(&mut self.recording, Recording::Off) {
            Recording::Done(report) => Some(*report),
            _ => None,
        }
    }

    fn end_recording(&mut self, status: Status) {
        if let Recording::On(..) = self.recording {
            let Recording::On(run, stop) = std::mem::replace(&mut self.recording, Recording::Off)
            else {
                unreachable!("matched above")
            };
            let result = stop.map_or(Ok(status), Err);
            let report = run.finish(result, self.sim.steps_taken());
            self.recording = Recording::Done(Box::new(report));
        }
    }

    /// Starts the scene again from its initial state (the same as a new `Sim`: bit for bit).
    pub fn reset(&mut self) -> &Observation {
        self.end_recording(Status::Interrupted);
        self.sim = Simulation::new(&self.scene, &self.model);
        self.metrics = Metrics::of_scene(&self.scene);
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
            if let Recording::On(run, stop @ None) = &mut self.recording
                && let Err(e) = run.add(&sample)
            {
                *stop = Some(e);
            }
            self.last = Some(sample);
            self.sim.advance();
            self.observation = observe(&mut self.sim);
            if let Some(status) = self.sim.status().cloned() {
                self.end_recording(status);
            }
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

/// Many scenes stepped from outside at once, their robots in one world
/// ([`crate::batch`]): vectorised stepping, one [`Action`] per run and one [`Observation`]
/// back. A run that has ended keeps its last observation and ignores its actions.
///
/// ```no_run
/// use twmr_sim::{Action, Scene, stepping::SimBatch};
///
/// let scenes = (1..=8)
///     .map(|i| Scene::load("scenes/circle.toml".as_ref(), &[format!("ground.mu={}", 0.1 * i as f64)]))
///     .collect::<Result<Vec<_>, _>>()?;
/// let mut batch = SimBatch::new(scenes)?;
/// while !batch.finished() {
///     let actions: Vec<Action> = batch
///         .observations()
///         .iter()
///         .map(|o| Action::Velocity { v: o.reference.v, omega: o.reference.omega })
///         .collect();
///     batch.step(&actions);
/// }
/// # Ok::<(), anyhow::Error>(())
/// ```
pub struct SimBatch {
    scenes: Vec<Scene>,
    models: Vec<RobotModel>,
    batch: BatchSimulation,
    metrics: Vec<Metrics>,
    observations: Vec<Observation>,
    last: Vec<Option<Sample>>,
}

impl SimBatch {
    /// The loaded `scenes` in one world, reset (each robot read from its scene's URDF). They
    /// must step alike: one dt, substeps, solver settings and gravity.
    pub fn new(scenes: Vec<Scene>) -> anyhow::Result<SimBatch> {
        let models = (scenes.iter())
            .map(load_robot)
            .collect::<anyhow::Result<Vec<_>>>()?;
        let mut sims = SimBatch {
            batch: Self::build(&scenes, &models)?,
            metrics: Vec::new(),
            observations: Vec::new(),
            last: Vec::new(),
            scenes,
            models,
        };
        sims.start();
        Ok(sims)
    }

    fn build(scenes: &[Scene], models: &[RobotModel]) -> anyhow::Result<BatchSimulation> {
        let runs: Vec<(&Scene, &RobotModel)> = scenes.iter().zip(models).collect();
        Ok(BatchSimulation::new(&runs)?)
    }

    fn start(&mut self) {
        let n = self.scenes.len();
        self.metrics = (self.scenes.iter()).map(Metrics::of_scene).collect();
        self.last = vec![None; n];
        self.observations = (0..n)
            .map(|k| {
                let (measurement, reference) = self.batch.observe(k).expect("a new run goes on");
                Observation {
                    t: measurement.t,
                    measurement,
                    reference,
                }
            })
            .collect();
    }

    /// Starts every run again from its initial state (the same as a new `SimBatch`).
    pub fn reset(&mut self) -> &[Observation] {
        self.batch = Self::build(&self.scenes, &self.models).expect("built once already");
        self.start();
        &self.observations
    }

    /// Starts run `k` again from its initial state while the others go on (as a vector
    /// environment resets one episode); returns its observation.
    pub fn reset_run(&mut self, k: usize) -> &Observation {
        self.batch.restart(k, &self.scenes[k], &self.models[k]);
        self.metrics[k] = Metrics::of_scene(&self.scenes[k]);
        self.last[k] = None;
        let (measurement, reference) = self.batch.observe(k).expect("a restarted run goes on");
        self.observations[k] = Observation {
            t: measurement.t,
            measurement,
            reference,
        };
        &self.observations[k]
    }

    /// Starts run `k` again from the initial state of another `scene` while the others go on
    /// (a vector environment's reset with a new episode's values, e.g. its μ). The scene may
    /// change anything but what shapes the shared world: its `[robot]`, `[physics]`,
    /// `ground.half_size` and `ground.slope` must be those of the run it replaces (the error
    /// names the first that differs).
    pub fn reset_run_with(&mut self, k: usize, scene: Scene) -> anyhow::Result<&Observation> {
        let old = &self.scenes[k];
        let shaping: [(&str, String, String); 4] = [
            ("robot", json(&scene.robot), json(&old.robot)),
            ("physics", json(&scene.physics), json(&old.physics)),
            (
                "ground.half_size",
                scene.ground.half_size.to_string(),
                old.ground.half_size.to_string(),
            ),
            (
                "ground.slope",
                json(&scene.ground.slope),
                json(&old.ground.slope),
            ),
        ];
        if let Some((key, new, was)) = shaping.into_iter().find(|(_, a, b)| a != b) {
            anyhow::bail!(
                "run {k} cannot restart with scene {}: its {key} differs from the run's ({new} against {was}); a restart may change anything but [robot], [physics], ground.half_size and ground.slope",
                scene.name
            );
        }
        let model = load_robot(&scene)?;
        self.scenes[k] = scene;
        self.models[k] = model;
        Ok(self.reset_run(k))
    }

    /// Applies `actions[k]` to run `k` over one physics step (every run at once) and returns
    /// the observations after it. `actions` has one action per run.
    pub fn step(&mut self, actions: &[Action]) -> &[Observation] {
        assert_eq!(
            actions.len(),
            self.scenes.len(),
            "SimBatch::step: one action per run"
        );
        for (k, action) in actions.iter().enumerate() {
            self.batch.set_action(k, *action);
        }
        let never = std::sync::atomic::AtomicBool::new(false);
        let (metrics, last) = (&mut self.metrics, &mut self.last);
        self.batch.step(&never, |k, sample| {
            metrics[k].add(&sample);
            last[k] = Some(sample);
            std::ops::ControlFlow::Continue(())
        });
        for k in 0..self.scenes.len() {
            let observed = self.batch.observe(k).or_else(|| {
                let s = self.last[k].as_ref()?;
                Some((s.measurement, s.reference))
            });
            if let Some((measurement, reference)) = observed {
                self.observations[k] = Observation {
                    t: measurement.t,
                    measurement,
                    reference,
                };
            }
        }
        &self.observations
    }

    /// Every run's current observation.
    pub fn observations(&self) -> &[Observation] {
        &self.observations
    }

    /// Number of runs.
    pub fn len(&self) -> usize {
        self.scenes.len()
    }

    /// Whether the batch has no runs (never: [`Self::new`] refuses).
    pub fn is_empty(&self) -> bool {
        self.scenes.is_empty()
    }

    /// Whether every run has ended.
    pub fn finished(&self) -> bool {
        self.batch.finished()
    }

    /// How run `k` ended, or `None` while it goes on.
    pub fn status(&self, k: usize) -> Option<&Status> {
        self.batch.sim(k).status()
    }

    /// The figures of merit of run `k`'s steps so far.
    pub fn metrics(&self, k: usize) -> &Metrics {
        &self.metrics[k]
    }

    /// The full sample of run `k`'s last step.
    pub fn last_sample(&self, k: usize) -> Option<&Sample> {
        self.last[k].as_ref()
    }

    /// The summary of run `k`'s steps so far, as `twmr run` writes it.
    pub fn summary(&self, k: usize) -> Summary {
        let status = self.status(k).cloned().unwrap_or(Status::Interrupted);
        let steps = self.batch.sim(k).steps_taken();
        Summary::new(
            &self.scenes[k],
            &self.models[k],
            status,
            steps,
            self.metrics[k].clone(),
        )
    }
}

/// A scene table as compact JSON, to compare the tables of two scenes.
fn json<T: serde::Serialize>(table: &T) -> String {
    serde_json::to_string(table).unwrap_or_default()
}
