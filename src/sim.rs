//! The fixed-step loop that wires the boxes together: measure → (control, at its rate) →
//! motor limits → step, yielding one [`Sample`] per physics step.
//!
//! Deterministic: no clocks, no randomness, no parallelism inside a run. The same scene gives
//! bit-identical samples on one machine.

use std::sync::atomic::{AtomicBool, Ordering};

use serde::Serialize;

use crate::analytic::beside::{AnalyticSample, Beside};
use crate::control::{Command, Controller};
use crate::metrics::Metrics;
use crate::physics::{Measurement, World};
use crate::robot::RobotModel;
use crate::scene::Scene;
use crate::trajectory::{Reference, Trajectory};

/// How a run ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "status", content = "reason")]
pub enum Status {
    /// Ran for the whole duration.
    Completed,
    /// The chassis tilted past the limit, or a wheel lost the ground for too long.
    TippedOver(String),
    /// The state became non-finite or left the ground.
    Diverged(String),
    /// Stopped by the user (Ctrl-C).
    Interrupted,
}

impl Status {
    /// Short name: `completed`, `tipped_over`, `diverged`, `interrupted`.
    pub fn name(&self) -> &'static str {
        match self {
            Status::Completed => "completed",
            Status::TippedOver(_) => "tipped_over",
            Status::Diverged(_) => "diverged",
            Status::Interrupted => "interrupted",
        }
    }
}

/// Everything known at one physics step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Step index.
    pub step: usize,
    /// Simulated time (s).
    pub t: f64,
    /// The reference at t.
    pub reference: Reference,
    /// The physics' measurement at t.
    pub measurement: Measurement,
    /// The latest controller update (held between updates).
    pub command: Command,
    /// Torque the motors apply `[right, left]` (N·m), after their torque–speed limits.
    pub applied_torque: [f64; 2],
    /// Whether each wheel slips: in contact and |slip velocity| above the threshold.
    pub slipping: [bool; 2],
    /// The analytic models' view of the same instant, when they run.
    pub analytic: Option<AnalyticSample>,
}

impl Sample {
    /// World-frame position error of Q (m): (x_r − x, y_r − y).
    pub fn position_error(&self) -> (f64, f64) {
        (
            self.reference.x - self.measurement.x,
            self.reference.y - self.measurement.y,
        )
    }
}

/// A run of one scene, stepped by [`Simulation::step`] or driven by [`Simulation::run`].
pub struct Simulation {
    scene: Scene,
    world: World,
    controller: Controller,
    trajectory: Trajectory,
    steps_per_control: usize,
    total_steps: usize,
    step: usize,
    command: Option<Command>,
    pending_torque: Option<[f64; 2]>,
    reference_theta: Option<f64>,
    lift_off: [f64; 2],
    metrics: Metrics,
    status: Option<Status>,
    analytic: Option<Beside>,
}

impl Simulation {
    /// Sets up the world and controller of a scene.
    pub fn new(scene: &Scene, model: &RobotModel) -> Self {
        let steps_per_control = scene.steps_per_control();
        let control_dt = scene.physics.dt * steps_per_control as f64;
        Simulation {
            world: World::new(model, scene),
            controller: Controller::new(model, scene, control_dt),
            trajectory: Trajectory::new(&scene.trajectory),
            steps_per_control,
            total_steps: scene.total_steps(),
            step: 0,
            command: None,
            pending_torque: None,
            reference_theta: None,
            lift_off: [0.0; 2],
            metrics: Metrics::new(scene.physics.dt),
            status: None,
            analytic: None,
            scene: scene.clone(),
        }
        .with_analytic(scene.analytic.enabled, model)
    }

    fn with_analytic(mut self, enabled: bool, model: &RobotModel) -> Self {
        if enabled {
            self.analytic = Some(Beside::new(
                model,
                self.world.surface(),
                self.scene.physics.gravity,
                self.scene.analytic.normal_force == crate::scene::AnalyticNormals::Measured,
                self.scene.physics.slip_threshold,
            ));
        }
        self
    }

    /// The physics world.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The metrics so far.
    pub fn metrics(&self) -> &Metrics {
        &self.metrics
    }

    /// Physics steps taken so far.
    pub fn steps_taken(&self) -> usize {
        self.step
    }

    /// Number of physics steps of the whole run.
    pub fn total_steps(&self) -> usize {
        self.total_steps
    }

    /// How the run ended, once it has.
    pub fn status(&self) -> Option<&Status> {
        self.status.as_ref()
    }

    /// Advances the physics by one step (none on the first call), then measures, controls (when
    /// due) and checks for tip-over. Returns the sample of the world's current instant, or
    /// `None` once the run has ended.
    pub fn step(&mut self) -> Option<Sample> {
        if self.status.is_some() {
            return None;
        }
        if let Some(torque) = self.pending_torque.take() {
            self.world.step(torque);
            self.step += 1;
        }
        let measurement = self.world.measure();
        let t = measurement.t;
        let reference = self.trajectory.sample(t, self.reference_theta);
        self.reference_theta = Some(reference.theta);
        // A non-finite state ends the run before it reaches the controller.
        let diverged = Self::non_finite(&measurement);
        if (self.step.is_multiple_of(self.steps_per_control) || self.command.is_none())
            && diverged.is_none()
        {
            self.command = Some(self.controller.update(&measurement, &reference));
        }
        let command = self.command.unwrap_or_default();
        let applied_torque = self.world.motor_torque(command.torque);
        let threshold = self.scene.physics.slip_threshold;
        let slipping = [0, 1].map(|i| {
            let w = &measurement.wheels[i];
            w.in_contact && w.slip_speed() > threshold
        });
        let dt = self.scene.physics.dt;
        let analytic = self
            .analytic
            .as_mut()
            .map(|a| a.step(&measurement, command.torque, dt));
        let sample = Sample {
            step: self.step,
            t,
            reference,
            measurement,
            command,
            applied_torque,
            slipping,
            analytic,
        };
        if let Some(status) = diverged {
            self.status = Some(status);
            return Some(sample);
        }
        self.metrics.add(&sample);
        if let Some(status) = self.check(&measurement) {
            self.status = Some(status);
            return Some(sample);
        }
        if self.step >= self.total_steps {
            self.status = Some(Status::Completed);
            return Some(sample);
        }
        self.pending_torque = Some(applied_torque);
        Some(sample)
    }

    /// Ends the run early.
    pub fn interrupt(&mut self) {
        if self.status.is_none() {
            self.status = Some(Status::Interrupted);
        }
    }

    fn non_finite(m: &Measurement) -> Option<Status> {
        let finite = [m.x, m.y, m.z, m.theta, m.v, m.omega]
            .iter()
            .chain(m.wheels.iter().map(|w| &w.spin_rate))
            .all(|v| v.is_finite());
        (!finite).then(|| Status::Diverged(format!("non-finite state at t = {:.3} s", m.t)))
    }

    fn check(&mut self, m: &Measurement) -> Option<Status> {
        let p = &self.scene.physics;
        if !self.world.surface().contains(m.x, m.y) || m.z < -0.5 {
            return Some(Status::Diverged(format!(
                "left the ground at t = {:.3} s, at ({:.2}, {:.2}) m",
                m.t, m.x, m.y
            )));
        }
        if m.tilt.to_degrees() > p.tip_angle_deg {
            return Some(Status::TippedOver(format!(
                "chassis tilted {:.1}° (limit {}°) at t = {:.3} s",
                m.tilt.to_degrees(),
                p.tip_angle_deg,
                m.t
            )));
        }
        for (i, w) in m.wheels.iter().enumerate() {
            self.lift_off[i] = if w.in_contact {
                0.0
            } else {
                self.lift_off[i] + p.dt
            };
            if self.lift_off[i] > p.lift_off_time {
                return Some(Status::TippedOver(format!(
                    "{} wheel off the ground for {:.2} s at t = {:.3} s",
                    crate::robot::Side::BOTH[i].name(),
                    self.lift_off[i],
                    m.t
                )));
            }
        }
        None
    }

    /// Runs to the end. `on_sample` sees every sample, with the world at the sample's instant
    /// and whether it is the last one; `interrupt` stops the run when set.
    pub fn run<E>(
        &mut self,
        interrupt: &AtomicBool,
        mut on_sample: impl FnMut(&Sample, &World, bool) -> Result<(), E>,
    ) -> Result<Status, E> {
        while let Some(sample) = self.step() {
            if interrupt.load(Ordering::Relaxed) {
                self.interrupt();
            }
            on_sample(&sample, &self.world, self.status.is_some())?;
        }
        Ok(self.status.clone().unwrap_or(Status::Completed))
    }
}
