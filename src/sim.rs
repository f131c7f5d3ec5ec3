//! The fixed-step loop that wires the boxes together: measure → (control, at its rate) →
//! motor limits → step, yielding one [`Sample`] per physics step. Whoever observes the run
//! (metrics, the slip comparison, the CSV, the recording) is fed those samples by the caller.
//!
//! Deterministic: no clocks, no randomness, no parallelism inside a run. The same scene gives
//! bit-identical samples on one machine.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::analytic::AnalyticModels;
use crate::artefacts::Artefacts;
use crate::control::{BuiltinController, Command};
use crate::ground::Ground;
use crate::law::{Action, ControlInput, Controller};
use crate::measurement::Measurement;
use crate::measurement::Side;
use crate::physics::{PhysicsParams, World};
use crate::robot::RobotModel;
use crate::sample::{Sample, Status};
use crate::scene::Scene;
use crate::sensors::Sensors;
use crate::setup::RunSetup;
use crate::slip::SlipCriterion;
use crate::trajectory::Trajectory;

/// A run of one scene, stepped by [`Simulation::step`] or driven by [`Simulation::run`].
pub struct Simulation {
    world: World,
    controller: BuiltinController,
    law: Law,
    trajectory: Trajectory,
    analytic: Option<AnalyticModels>,
    sensors: Option<Sensors>,
    physics: PhysicsParams,
    slip: SlipCriterion,
    ground: Arc<Ground>,
    steps_per_control: usize,
    control_dt: f64,
    total_steps: usize,
    step: usize,
    command: Option<Command>,
    pending_torque: Option<[f64; 2]>,
    /// What [`Self::observe`] read of the current instant, for the next step to reuse.
    observed: Option<(Measurement, crate::trajectory::Reference)>,
    reference_theta: Option<f64>,
    lift_off: [f64; 2],
    status: Option<Status>,
}

impl Simulation {
    /// The setup of a run of `scene` with the robot `model` (loaded once from the scene's
    /// URDF): its ground, start, tyres, loads and definition of slip, built once; under a tyre
    /// law it starts in the steady state of its initial motion
    /// ([`crate::analytic::steady::initial_slip`]).
    pub fn setup<'a>(scene: &Scene, model: &'a RobotModel) -> RunSetup<'a> {
        let setup = RunSetup::new(
            model,
            Ground::new(&scene.ground, scene.physics.gravity),
            scene.initial.clone(),
            (scene.tyre.law(), scene.physics.lateral_stiffness_per_load),
            scene.physics.slip_criterion(),
        );
        let slip = crate::analytic::steady::initial_slip(&setup);
        setup.with_initial_slip(slip)
    }

    /// Sets up the world, controller and (if the scene asks) the analytic models of a scene,
    /// for the robot `model` (loaded once from the scene's URDF), from one [`RunSetup`].
    pub fn new(scene: &Scene, model: &RobotModel) -> Self {
        let setup = Self::setup(scene, model);
        let world = World::new(&setup, &scene.robot, &scene.physics);
        Self::with_world(scene, model, &setup, world)
    }

    /// The run of `scene` from `setup` ([`Self::setup`]) in `world`, built from it (in a batch,
    /// one robot of a shared world: [`crate::batch`]).
    pub(crate) fn with_world(
        scene: &Scene,
        model: &RobotModel,
        setup: &RunSetup,
        world: World,
    ) -> Self {
        let steps_per_control = scene.steps_per_control();
        let control_dt = scene.physics.dt * steps_per_control as f64;
        Simulation {
            world,
            controller: BuiltinController::new(
                setup,
                &scene.controller,
                &scene.limiter,
                control_dt,
            ),
            law: Law::Builtin,
            control_dt,
            trajectory: Trajectory::new(&scene.trajectory),
            analytic: scene.analytic.enabled.then(|| {
                AnalyticModels::new(setup, &scene.analytic, scene.limiter.paper_normal_force)
            }),
            sensors: scene.sensors.enabled.then(|| {
                Sensors::new(
                    &scene.sensors,
                    model.wheel_radius(),
                    model.half_track(),
                    scene.physics.dt,
                )
            }),
            physics: scene.physics.clone(),
            slip: setup.slip,
            ground: setup.ground.clone(),
            steps_per_control,
            total_steps: scene.total_steps(),
            step: 0,
            command: None,
            pending_torque: None,
            observed: None,
            reference_theta: None,
            lift_off: [0.0; 2],
            status: None,
        }
    }

    /// The same run with the law `controller` deciding at every control update in place of
    /// the built-in controller (which it may still call through its [`Action`]s).
    pub fn with_controller(mut self, controller: Box<dyn Controller>) -> Self {
        self.set_controller(controller);
        self
    }

    /// [`Self::with_controller`] in place.
    pub fn set_controller(&mut self, controller: Box<dyn Controller>) {
        self.law = Law::User(controller);
    }

    /// Holds `action` from the next control update on, in place of the built-in controller
    /// or a law set by [`Self::with_controller`] (the stepping API's way in).
    pub fn set_action(&mut self, action: Action) {
        self.law = Law::Held(action);
    }

    /// Steps the physics with the torque the last sample decided, if it has not been applied:
    /// what [`Self::step`] does first. After it, [`Self::observe`] reads the next instant.
    pub fn advance(&mut self) {
        if let Some(torque) = self.pending_torque.take() {
            self.world.step(torque);
            self.step += 1;
            self.observed = None;
        }
    }

    /// The robot's world (in a batch, lent the shared Rapier world around each use).
    pub(crate) fn world_mut(&mut self) -> &mut World {
        &mut self.world
    }

    /// In a batch, what [`Self::advance`] does before the shared physics step: applies the
    /// torque the last sample decided. Whether there was one (the run goes on).
    pub(crate) fn apply_pending(&mut self) -> bool {
        match self.pending_torque {
            Some(torque) => {
                self.world.apply(torque);
                true
            }
            None => false,
        }
    }

    /// In a batch, what [`Self::advance`] does after the shared physics step.
    pub(crate) fn stepped(&mut self) {
        if self.status.is_none() && self.pending_torque.take().is_some() {
            self.step += 1;
            self.observed = None;
        }
    }

    /// The measurement and the reference of the world's current instant, as the next
    /// [`Self::step`] will see them (which then reuses them rather than measuring again).
    pub fn observe(&mut self) -> (Measurement, crate::trajectory::Reference) {
        if let Some(observed) = self.observed {
            return observed;
        }
        let measurement = self.world.measure();
        let reference = self.trajectory.sample(measurement.t, self.reference_theta);
        self.observed = Some((measurement, reference));
        (measurement, reference)
    }

    /// Physics steps taken so far.
    pub fn steps_taken(&self) -> usize {
        self.step
    }

    /// Number of physics steps of the whole run.
    pub fn total_steps(&self) -> usize {
        self.total_steps
    }

    /// The ground of the run, as the world, the analytic models and the checks see it.
    pub fn ground(&self) -> &Ground {
        &self.ground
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
        self.advance();
        self.sample_now()
    }

    /// Measures, controls (when due) and checks the world's current instant: [`Self::step`]
    /// after its physics step. `None` once the run has ended.
    pub(crate) fn sample_now(&mut self) -> Option<Sample> {
        if self.status.is_some() {
            return None;
        }
        let (measurement, reference) = self.observe();
        self.observed = None;
        let t = measurement.t;
        self.reference_theta = Some(reference.theta);
        // A non-finite state ends the run before it reaches the controller.
        let finite = measurement.is_finite();
        let sensors = self.sensors.as_mut().map(|s| s.update(&measurement));
        if (self.step.is_multiple_of(self.steps_per_control) || self.command.is_none()) && finite {
            // Through the sensors, the controller reads their odometry, not the truth.
            let seen = match &sensors {
                Some(s) => Sensors::estimate(&measurement, s),
                None => measurement,
            };
            self.command = Some(self.decide(&seen, &reference));
        }
        let command = self.command.unwrap_or_default();
        let applied_torque = self.world.motor_torque(command.torque);
        let slipping = measurement.wheels.map(|w| {
            self.slip
                .is_slipping(w.in_contact, (w.slip_long, w.slip_lat))
        });
        let dt = self.physics.dt;
        let analytic = self
            .analytic
            .as_mut()
            .map(|a| a.step(&measurement, command.torque, dt));
        let end = if !finite {
            Some(Status::Diverged(format!(
                "non-finite state at t = {:.3} s",
                measurement.t
            )))
        } else {
            self.check(&measurement)
                .or_else(|| (self.step >= self.total_steps).then_some(Status::Completed))
        };
        let last = end.is_some();
        match end {
            Some(status) => self.status = Some(status),
            None => self.pending_torque = Some(applied_torque),
        }
        Some(Sample {
            step: self.step,
            t,
            reference,
            measurement,
            command,
            applied_torque,
            slipping,
            friction_saturated: measurement.wheels.map(|w| {
                w.in_contact
                    && crate::slip::is_saturated(
                        w.friction_long.hypot(w.friction_lat),
                        w.surface_mu,
                        w.normal_force,
                    )
            }),
            artefacts: Artefacts::of(&measurement, slipping),
            analytic,
            sensors,
            body_poses: self.world.body_poses(),
            last,
        })
    }

    /// The command of one control update, from the law in charge.
    fn decide(
        &mut self,
        measurement: &Measurement,
        reference: &crate::trajectory::Reference,
    ) -> Command {
        let action = match &mut self.law {
            Law::Builtin => Action::Builtin,
            Law::Held(action) => *action,
            Law::User(law) => law.update(&ControlInput {
                t: measurement.t,
                dt: self.control_dt,
                measurement,
                reference,
            }),
        };
        match action {
            Action::Builtin => self.controller.update(measurement, reference),
            Action::Velocity { v, omega } => {
                (self.controller).track_velocity(measurement, reference, (v, omega))
            }
            Action::Torque(torque) => {
                BuiltinController::torque_command(measurement, reference, torque)
            }
            Action::LimitedTorque(torque) => {
                (self.controller).limit_torque(measurement, reference, torque)
            }
        }
    }

    /// Ends the run early.
    pub fn interrupt(&mut self) {
        if self.status.is_none() {
            self.status = Some(Status::Interrupted);
        }
    }

    /// Whether the robot left the ground or tipped over.
    fn check(&mut self, m: &Measurement) -> Option<Status> {
        let p = &self.physics;
        if !self.ground.terrain().holds(m.x, m.y, m.z) {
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
                    Side::of(i).name(),
                    self.lift_off[i],
                    m.t
                )));
            }
        }
        None
    }

    /// Runs to the end. `on_sample` sees every sample (the last one with `last` set);
    /// `interrupt` stops the run when set.
    pub fn run<E>(
        &mut self,
        interrupt: &AtomicBool,
        mut on_sample: impl FnMut(&Sample) -> Result<(), E>,
    ) -> Result<Status, E> {
        while let Some(mut sample) = self.step() {
            if interrupt.load(Ordering::Relaxed) {
                self.interrupt();
            }
            sample.last = self.status.is_some();
            on_sample(&sample)?;
        }
        Ok(self.status.clone().unwrap_or(Status::Completed))
    }
}

/// Who decides at a control update.
enum Law {
    /// The built-in controller.
    Builtin,
    /// An action set from outside, held until replaced (the stepping API).
    Held(Action),
    /// A user's law.
    User(Box<dyn Controller>),
}
