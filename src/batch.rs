//! Batched runs: the runs of many scenes stepped in lockstep, their robots in one Rapier world
//! ([`crate::physics::batch`]). Each run is its own [`Simulation`] (controller, analytic
//! models, sensors, samples) exactly as alone; only the physics step is shared.

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::law::{Action, Controller};
use crate::physics::{BatchEntry, BatchError, World, WorldBatch};
use crate::robot::RobotModel;
use crate::sample::{Sample, Status};
use crate::scene::Scene;
use crate::sim::Simulation;

/// Runs stepped together in one world.
pub struct BatchSimulation {
    world: WorldBatch,
    sims: Vec<Simulation>,
    /// Whether each run has ended and its robot left the world.
    removed: Vec<bool>,
}

impl BatchSimulation {
    /// The runs of `runs` (each a scene and its robot) in one world. They must step alike
    /// (one dt, substeps, solver settings and gravity; [`BatchError`] names the first that
    /// does not).
    pub fn new(runs: &[(&Scene, &RobotModel)]) -> Result<Self, BatchError> {
        let setups: Vec<_> = (runs.iter())
            .map(|(scene, model)| Simulation::setup(scene, model))
            .collect();
        let entries: Vec<BatchEntry> = (runs.iter().zip(&setups))
            .map(|((scene, _), setup)| BatchEntry {
                setup,
                robot: &scene.robot,
                params: &scene.physics,
            })
            .collect();
        let (world, robots) = WorldBatch::new(&entries)?;
        let sims = (runs.iter().zip(&setups).zip(robots))
            .map(|(((scene, model), setup), robot)| {
                Simulation::with_world(scene, model, setup, robot)
            })
            .collect();
        Ok(BatchSimulation {
            world,
            removed: vec![false; runs.len()],
            sims,
        })
    }

    /// Number of runs.
    pub fn len(&self) -> usize {
        self.sims.len()
    }

    /// Whether the batch has no runs (never: [`Self::new`] refuses).
    pub fn is_empty(&self) -> bool {
        self.sims.is_empty()
    }

    /// Run `k` with `controller` deciding in place of the built-in controller.
    pub fn set_controller(&mut self, k: usize, controller: Box<dyn Controller>) {
        self.sims[k].set_controller(controller);
    }

    /// Holds `action` for run `k` from its next control update on.
    pub fn set_action(&mut self, k: usize, action: Action) {
        self.sims[k].set_action(action);
    }

    /// Run `k`.
    pub fn sim(&self, k: usize) -> &Simulation {
        &self.sims[k]
    }

    /// Ends run `k` now (as interrupted), e.g. because its outputs cannot be written.
    pub fn end(&mut self, k: usize) {
        self.sims[k].interrupt();
        self.remove_if_ended(k);
    }

    /// The measurement and reference of run `k`'s current instant ([`Simulation::observe`]);
    /// `None` once its run has ended (its robot has left the world).
    pub fn observe(
        &mut self,
        k: usize,
    ) -> Option<(
        crate::measurement::Measurement,
        crate::trajectory::Reference,
    )> {
        if self.removed[k] {
            return None;
        }
        Some((self.world).lend(
            &mut self.sims[k],
            Simulation::world_mut,
            Simulation::observe,
        ))
    }

    /// The distance between neighbouring robots' origins in the shared world (m).
    pub fn spacing(&self) -> f64 {
        self.world.spacing()
    }

    /// Contacts between two robots (a check for tests: none, ever).
    #[doc(hidden)]
    pub fn robot_contacts(&self) -> usize {
        self.world.robot_contacts()
    }

    /// Starts run `k` again from the initial state of `scene` (its robot `model`) while the
    /// others go on (a vector environment's reset): its robot settles alone and takes its
    /// cell again; its controller is the built-in one until set again.
    pub fn restart(&mut self, k: usize, scene: &Scene, model: &RobotModel) {
        if !self.removed[k] {
            self.world.remove(self.sims[k].world_mut());
        }
        let setup = Simulation::setup(scene, model);
        let entry = BatchEntry {
            setup: &setup,
            robot: &scene.robot,
            params: &scene.physics,
        };
        let robot = self.world.restart(k, self.sims[k].world_mut(), &entry);
        self.sims[k] = Simulation::with_world(scene, model, &setup, robot);
        self.removed[k] = false;
    }

    /// Whether every run has ended.
    pub fn finished(&self) -> bool {
        self.removed.iter().all(|r| *r)
    }

    /// One step of every run still going, as [`Simulation::run`] takes it alone: each run's
    /// sample of the current instant goes to `on_sample(k, sample)`, by value (the last one with `last`
    /// set; `Break` ends the run), then the world steps. `interrupt` ends every run. Returns
    /// whether any run goes on.
    pub fn step(
        &mut self,
        interrupt: &AtomicBool,
        mut on_sample: impl FnMut(usize, Sample) -> ControlFlow<()>,
    ) -> bool {
        for k in 0..self.sims.len() {
            if self.removed[k] {
                continue;
            }
            let sample = (self.world).lend(&mut self.sims[k], Simulation::world_mut, |sim| {
                sim.sample_now()
            });
            if let Some(mut sample) = sample {
                let sim = &mut self.sims[k];
                if interrupt.load(Ordering::Relaxed) {
                    sim.interrupt();
                }
                sample.last = sim.status().is_some();
                if on_sample(k, sample).is_break() {
                    sim.interrupt();
                }
                if sim.status().is_none() {
                    (self.world).lend(sim, Simulation::world_mut, Simulation::apply_pending);
                }
            }
            self.remove_if_ended(k);
        }
        if self.finished() {
            return false;
        }
        let mut robots: Vec<&mut World> = self.sims.iter_mut().map(|s| s.world_mut()).collect();
        self.world.step(&mut robots);
        for sim in &mut self.sims {
            sim.stepped();
        }
        true
    }

    /// Runs every run to its end; `on_sample` as in [`Self::step`]. Returns each run's status.
    pub fn run(
        &mut self,
        interrupt: &AtomicBool,
        mut on_sample: impl FnMut(usize, Sample) -> ControlFlow<()>,
    ) -> Vec<Status> {
        while self.step(interrupt, &mut on_sample) {}
        (self.sims.iter())
            .map(|s| s.status().cloned().unwrap_or(Status::Completed))
            .collect()
    }

    fn remove_if_ended(&mut self, k: usize) {
        if !self.removed[k] && self.sims[k].status().is_some() {
            self.world.remove(self.sims[k].world_mut());
            self.removed[k] = true;
        }
    }
}
