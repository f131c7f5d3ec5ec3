//! The analytic models run in lockstep with the physics, fed the same torques:
//!
//! - the twin: the slip model integrated open loop from the scene's initial state;
//! - the slip predictor: the slip model re-synchronised to the measured physics state every
//!   step, predicting the next step's slip;
//! - the no-slip predictor: the traction the rolling model needs (its constraint forces,
//!   eq. 18's λ) against μ_s N, with its margin;
//! - the paper's criterion, eq. (31)–(35) as printed: slip when |τ| > [`paper_limit`].

use std::sync::Arc;

use nalgebra::{Vector2, Vector5};

use super::slip::SlipModel;
use super::{AnalyticParams, Params, State};
use crate::ground::{Friction, Ground};
use crate::measurement::Measurement;
use crate::normal_force::{NormalForces, loads_on_terrain, pull_on_robot};
use crate::robot::{LoadModel, WheelModel, in_body_frame};
use crate::setup::RunSetup;
use crate::slip::SlipCriterion;
use crate::slip::{WheelParams, paper_limit};

/// What the analytic side says at one step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AnalyticSample {
    /// The open-loop twin's state.
    pub twin: State,
    /// Twin slip velocity per wheel (s_x, s_y) (m/s).
    pub twin_slip: [(f64, f64); 2],
    /// Whether the twin's wheels slip ([`SlipCriterion::exceeds`]).
    pub twin_slipping: [bool; 2],
    /// Twin slip ratio per wheel, κ.
    pub twin_slip_ratio: [f64; 2],
    /// Predicted slip ratio per wheel.
    pub predicted_slip_ratio: [f64; 2],
    /// Twin traction per wheel (F_x, F_y) in the robot frame (N).
    pub twin_traction: [(f64, f64); 2],
    /// Twin normal loads (N).
    pub twin_normal: [f64; 2],
    /// Slip velocity per wheel predicted for this instant from the previous step's measured
    /// state (m/s).
    pub predicted_slip: [(f64, f64); 2],
    /// Traction per wheel of that prediction (N).
    pub predicted_traction: [(f64, f64); 2],
    /// Whether the slip predictor predicts slip (|s| above the threshold).
    pub predicted_slipping: [bool; 2],
    /// Traction the no-slip model needs at each wheel now, |λ_i| (N).
    pub required_traction: [f64; 2],
    /// No-slip predictor's margin μ_s N − |λ_i| (N): negative predicts slip.
    pub no_slip_margin: [f64; 2],
    /// Whether the no-slip predictor predicts slip (margin < 0).
    pub no_slip_predicts_slip: [bool; 2],
    /// The paper's torque limit, eq. (33)–(35) as printed (N·m).
    pub paper_limit: [f64; 2],
    /// Whether the paper's criterion predicts slip: |applied torque| > the paper's limit.
    pub paper_predicts_slip: [bool; 2],
}

/// The analytic side of a run.
#[derive(Debug, Clone)]
pub struct AnalyticModels {
    model: SlipModel,
    /// Its friction under each wheel, and where gravity is split along and into it under each
    /// model's robot.
    ground: Arc<Ground>,
    loads: LoadModel,
    predictor_normals: NormalForces,
    slip: SlipCriterion,
    wheels: [WheelModel; 2],
    twin: State,
    twin_accel: (f64, f64),
    pending: Option<(State, [Vector2<f64>; 2])>,
}

/// The planar state the physics measured, in the analytic models' coordinates. Its lateral
/// velocity w is the wheels' measured contact slip s_y (their mean), not Q's: in the planar
/// model both are the same, but Rapier lets the chassis creep sideways over wheels whose
/// contacts stand still (the sideslip artefact), and the predictor must not read that as slip.
pub fn measured_state(m: &Measurement) -> State {
    State {
        x: m.x,
        y: m.y,
        theta: m.theta,
        velocity: Vector5::new(
            m.v,
            (m.wheels[0].slip_lat + m.wheels[1].slip_lat) / 2.0,
            m.omega,
            m.wheels[0].spin_rate,
            m.wheels[1].spin_rate,
        ),
    }
}

impl AnalyticModels {
    /// The analytic side of `setup` (its robot, tyres, normal loads, ground and definition of
    /// slip), the twin starting at its initial state with its initial slip: the predictor takes its
    /// normal loads as `params.normal_force` says (`paper_normal_force` N for "paper").
    pub fn new(setup: &RunSetup, params: &AnalyticParams, paper_normal_force: f64) -> Self {
        let (robot, initial, loads) = (setup.model, &setup.initial, setup.loads);
        let planar = Params {
            plane_gravity: setup
                .ground
                .terrain()
                .gravity_at(initial.x, initial.y, initial.theta)
                .0,
            ..Params::new(robot)
        };
        let spin = super::rolling::rolling_spin(&planar, initial.v, initial.omega);
        let slip = setup.initial_slip;
        let spin = [0, 1].map(|i| spin[i] + slip.wheel[i] / planar.wheel_radius);
        let start = State {
            x: initial.x,
            y: initial.y,
            theta: initial.theta,
            velocity: Vector5::new(initial.v, slip.lateral, initial.omega, spin[0], spin[1]),
        };
        AnalyticModels {
            model: SlipModel::new(planar).with_tyre(setup.tyre),
            ground: setup.ground.clone(),
            loads,
            predictor_normals: NormalForces::new(
                params.normal_force,
                paper_normal_force,
                loads,
                setup.ground.clone(),
            ),
            slip: setup.slip,
            wheels: robot.wheels.clone(),
            twin: start,
            // Under a tyre law the twin starts in its steady state, accelerating as it does.
            twin_accel: if setup.tyre.is_some() {
                let (u, w, r, d) = (initial.v, slip.lateral, initial.omega, planar.com_offset);
                (-r * (w + d * r), r * u)
            } else {
                (0.0, 0.0)
            },
            pending: None,
        }
    }

    /// The friction under each wheel of a planar state.
    fn friction(&self, s: &State) -> [Friction; 2] {
        let p = self.model.params();
        let (sn, cs) = s.theta.sin_cos();
        [0, 1].map(|i| {
            let y = p.wheel_y(i);
            self.ground
                .friction()
                .friction_at(s.x - sn * y, s.y + cs * y)
        })
    }

    /// One step: the sample for the physics' current measurement `m`, then both models
    /// advanced over `dt` under the torque `command` sent to the motors. Each model applies
    /// the motors' torque–speed limits at its own wheel speeds, as the physics does at its.
    pub fn step(&mut self, m: &Measurement, command: [f64; 2], dt: f64) -> AnalyticSample {
        let p = *self.model.params();
        let slip = self.slip;
        let measured = measured_state(m);
        let twin = self.twin;
        let motor =
            |s: &State| [0, 1].map(|i| self.wheels[i].motor_torque(command[i], s.velocity[3 + i]));
        let torque = motor(&twin);
        let applied = motor(&measured);
        // Gravity along the ground under each robot (parry3d's normal there).
        let along = pull_on_robot(&self.loads, &self.ground, (twin.x, twin.y, twin.theta));
        let (a_x, a_y) = self.twin_accel;
        let pose = (twin.x, twin.y, twin.theta);
        let loads = loads_on_terrain(&self.loads, &self.ground, pose, twin.velocity[0]);
        let loads = loads.at_on_slope(a_x, a_y, in_body_frame(along, twin.theta));
        let twin_normal = [loads[0], loads[1]];
        self.model.set_plane_gravity(along);
        let twin_step = self
            .model
            .step(&twin, torque, twin_normal, self.friction(&twin), dt);
        let measured_pose = (measured.x, measured.y, measured.theta);
        self.model
            .set_plane_gravity(pull_on_robot(&self.loads, &self.ground, measured_pose));

        let normal = self.predictor_normals.resolve(m);
        let friction = self.friction(&measured);
        // Residual contact velocities below the slip threshold are kept, not zeroed
        // (`SlipModel::step_keeping`).
        let keep = [0, 1].map(|i| !slip.exceeds(measured.slip(&p, i)));
        let predict_step = self
            .model
            .step_keeping(&measured, applied, normal, friction, dt, keep);
        let required = predict_step.stick_traction.map(|f| f.norm());
        let no_slip_margin = [0, 1].map(|i| friction[i].mu_static * normal[i] - required[i]);
        let paper_limit = [0, 1].map(|i| {
            paper_limit(
                &WheelParams::from(&self.wheels[i]),
                friction[i].mu_static,
                normal[i],
            )
        });

        let (predicted_slip, predicted_traction, predicted_slip_ratio) = match self.pending {
            Some((state, traction)) => (
                [state.slip(&p, 0), state.slip(&p, 1)],
                traction.map(|t| (t.x, t.y)),
                [0, 1].map(|i| state.slip_ratio(&p, i, &slip)),
            ),
            None => ([(0.0, 0.0); 2], [(0.0, 0.0); 2], [0.0; 2]),
        };
        self.pending = Some((predict_step.state, predict_step.traction));

        let twin_slip = [twin.slip(&p, 0), twin.slip(&p, 1)];
        let sample = AnalyticSample {
            twin,
            twin_slip,
            twin_slipping: twin_slip.map(|s| slip.exceeds(s)),
            twin_slip_ratio: [0, 1].map(|i| twin.slip_ratio(&p, i, &slip)),
            predicted_slip_ratio,
            twin_traction: twin_step.traction.map(|t| (t.x, t.y)),
            twin_normal,
            predicted_slip,
            predicted_traction,
            predicted_slipping: predicted_slip.map(|s| slip.exceeds(s)),
            required_traction: required,
            no_slip_margin,
            no_slip_predicts_slip: no_slip_margin.map(|margin| margin < 0.0),
            paper_limit,
            paper_predicts_slip: [0, 1].map(|i| applied[i].abs() > paper_limit[i]),
        };
        // COM acceleration of the twin in its body frame, for the next step's load transfer.
        let (v0, v1) = (twin.velocity, twin_step.state.velocity);
        let du = (v1[0] - v0[0]) / dt;
        let dw = (v1[1] - v0[1]) / dt;
        let dr = (v1[2] - v0[2]) / dt;
        let (d, r_now) = (p.com_offset, v1[2]);
        self.twin_accel = (
            du - r_now * (v1[1] + d * r_now),
            dw + d * dr + r_now * v1[0],
        );
        self.twin = twin_step.state;
        sample
    }
}
