//! The analytic models run in lockstep with the physics, fed the same torques:
//!
//! - `twin`: the slip model integrated open loop from the physics' initial state;
//! - `predict`: the slip model re-synchronised to the measured physics state every step,
//!   predicting the next step's slip;
//! - the no-slip predictor: the traction the rolling model needs (its constraint forces,
//!   eq. 18's λ) against μ_s N, with its margin;
//! - the paper's criterion, eq. (31)–(35) as printed: slip when |τ| > μ_s N (m_w R² + 2 I_wy)/(m_w R).

use nalgebra::{Vector2, Vector5};

use super::slip::{Friction, SlipModel};
use super::{Params, State};
use crate::physics::Measurement;
use crate::robot::RobotModel;
use crate::surface::SurfaceMap;

/// What the analytic side says at one step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AnalyticSample {
    /// The open-loop twin's state.
    pub twin: State,
    /// Twin slip velocity per wheel (s_x, s_y) (m/s).
    pub twin_slip: [(f64, f64); 2],
    /// Twin slip ratio per wheel, κ = s_x / max(|R γ̇|, |u_i|, ε).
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
    /// Whether that prediction slips (|s| above the threshold).
    pub predicted_slipping: [bool; 2],
    /// Traction the no-slip model needs at each wheel now, |λ_i| (N).
    pub required_traction: [f64; 2],
    /// μ_s N − |λ_i| (N): negative means the no-slip predictor predicts slip.
    pub margin: [f64; 2],
    /// The paper's torque limit, eq. (33)–(35) as printed (N·m).
    pub paper_limit: [f64; 2],
}

impl AnalyticSample {
    /// The no-slip predictor's verdict.
    pub fn nominal_predicts_slip(&self, wheel: usize) -> bool {
        self.margin[wheel] < 0.0
    }
}

/// The analytic side of a run.
#[derive(Debug, Clone)]
pub struct Beside {
    model: SlipModel,
    surface: SurfaceMap,
    twin: Option<State>,
    twin_accel: (f64, f64),
    measured_normals: bool,
    threshold: f64,
    wheel_mass: f64,
    wheels: [crate::robot::WheelModel; 2],
    pending: Option<(State, [Vector2<f64>; 2])>,
}

/// The planar state the physics measured, in the analytic models' coordinates.
pub fn measured_state(m: &Measurement) -> State {
    State {
        x: m.x,
        y: m.y,
        theta: m.theta,
        velocity: Vector5::new(
            m.v,
            m.lateral,
            m.omega,
            m.wheels[0].spin_rate,
            m.wheels[1].spin_rate,
        ),
    }
}

impl Beside {
    /// The analytic side for a robot on a surface; `measured_normals` feeds the predictor the
    /// contact normal forces instead of the model's loads; `threshold` is the slip speed that
    /// counts as slipping (m/s).
    pub fn new(
        robot: &RobotModel,
        surface: &SurfaceMap,
        gravity: f64,
        measured_normals: bool,
        threshold: f64,
    ) -> Self {
        Beside {
            model: SlipModel::new(Params::new(robot, gravity)),
            surface: surface.clone(),
            twin: None,
            twin_accel: (0.0, 0.0),
            measured_normals,
            threshold,
            wheel_mass: (robot.wheels[0].mass + robot.wheels[1].mass) / 2.0,
            wheels: robot.wheels.clone(),
            pending: None,
        }
    }

    fn friction(&self, s: &State) -> [Friction; 2] {
        let a = self.model.params().half_track;
        let (sn, cs) = s.theta.sin_cos();
        [-a, a].map(|y| {
            let (mu_s, mu_k) = self.surface.friction_at(s.x - sn * y, s.y + cs * y);
            Friction {
                mu_static: mu_s,
                mu_kinetic: mu_k,
            }
        })
    }

    /// One step: the sample for the physics' current measurement `m`, then both models
    /// advanced over `dt` under the torque `command` sent to the motors. Each model applies
    /// the motors' torque–speed limits at its own wheel speeds, as the physics does at its.
    pub fn step(&mut self, m: &Measurement, command: [f64; 2], dt: f64) -> AnalyticSample {
        let p = *self.model.params();
        let measured = measured_state(m);
        let twin = *self.twin.get_or_insert(measured);
        let motor =
            |s: &State| [0, 1].map(|i| self.wheels[i].motor_torque(command[i], s.velocity[3 + i]));
        let torque = motor(&twin);
        let applied = motor(&measured);
        let loads = p.normal_loads(self.twin_accel.0, self.twin_accel.1);
        let twin_normal = [loads[0], loads[1]];
        let twin_step = self
            .model
            .step(&twin, torque, twin_normal, self.friction(&twin), dt);

        // Before the first physics step no contact has been solved: no normal force to measure.
        let contact_known = m.wheels.iter().any(|w| w.in_contact);
        let normal = if self.measured_normals && contact_known {
            [
                m.wheels[0].normal_force.max(0.0),
                m.wheels[1].normal_force.max(0.0),
            ]
        } else {
            // Statics plus the centripetal load transfer u·r.
            let l = p.normal_loads(0.0, m.v * m.omega);
            [l[0], l[1]]
        };
        let friction = self.friction(&measured);
        let keep = [0, 1].map(|i| {
            let (sx, sy) = measured.slip(&p, i);
            sx.hypot(sy) < self.threshold
        });
        let predict_step = self
            .model
            .step_keeping(&measured, applied, normal, friction, dt, keep);
        let required = predict_step.stick_traction.map(|f| f.norm());
        let margin = [0, 1].map(|i| friction[i].mu_static * normal[i] - required[i]);
        let (m_w, r) = (self.wheel_mass, p.wheel_radius);
        let paper_limit = [0, 1].map(|i| {
            friction[i].mu_static * normal[i] * (m_w * r * r + 2.0 * p.wheel_inertia) / (m_w * r)
        });

        let (predicted_slip, predicted_traction) = match self.pending {
            Some((state, traction)) => (
                [state.slip(&p, 0), state.slip(&p, 1)],
                traction.map(|t| (t.x, t.y)),
            ),
            None => ([(0.0, 0.0); 2], [(0.0, 0.0); 2]),
        };
        let predicted_slipping = predicted_slip.map(|(x, y)| x.hypot(y) > self.threshold);
        let predicted_slip_ratio = match self.pending {
            Some((state, _)) => [state.slip_ratio(&p, 0), state.slip_ratio(&p, 1)],
            None => [0.0; 2],
        };
        self.pending = Some((predict_step.state, predict_step.traction));

        let sample = AnalyticSample {
            twin,
            twin_slip: [twin.slip(&p, 0), twin.slip(&p, 1)],
            twin_slip_ratio: [twin.slip_ratio(&p, 0), twin.slip_ratio(&p, 1)],
            predicted_slip_ratio,
            twin_traction: twin_step.traction.map(|t| (t.x, t.y)),
            twin_normal,
            predicted_slip,
            predicted_traction,
            predicted_slipping,
            required_traction: required,
            margin,
            paper_limit,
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
        self.twin = Some(twin_step.state);
        sample
    }
}
