//! Analytic models of the robot, run beside the physics with the same torques: the rolling
//! (no-slip) model, the slip model, and the slip predictor. Parameters come from the same
//! [`RobotModel`] and scene as the physics; nothing is re-typed. Equations: `docs/model.md`.
//!
//! Generalised velocities in the robot frame at Q: forward u, lateral w, yaw rate r, and the
//! wheel spin rates γ̇_R, γ̇_L. With the COM a distance d ahead of Q (on the heading), the kinetic
//! energy T = ½m(u² + (w + d r)²) + ½I_c r² + ½I_w(γ̇_R² + γ̇_L²) gives the constant mass matrix
//! of [`Params::mass_matrix`], and the rotating frame the velocity-product forces
//! (m r (w + d r), −m r u, −m d r u) on (u, w, r).

mod lockstep;
pub mod rolling;
pub mod slip;
pub mod steady;

pub use lockstep::{AnalyticModels, AnalyticSample, measured_state};

use nalgebra::{Matrix5, Vector5};
use serde::{Deserialize, Serialize};

use crate::measurement::Side;
use crate::normal_force::NormalForceSource;
use crate::param::ParamError;
use crate::robot::RobotModel;
use crate::slip::SlipCriterion;

/// The analytic models beside the physics (`[analytic]`; `twmr compare` turns them on).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AnalyticParams {
    /// Run the twin and the predictors every step.
    pub enabled: bool,
    /// Normal loads of the predictor: "measured" (contact forces), "model" (statics plus load
    /// transfer), "static", or "paper" (`limiter.paper_normal_force`). The twin always uses the
    /// model's.
    pub normal_force: NormalForceSource,
}

impl Default for AnalyticParams {
    fn default() -> Self {
        AnalyticParams {
            enabled: false,
            normal_force: NormalForceSource::Measured,
        }
    }
}

impl AnalyticParams {
    /// Nothing to range-check today; here so every table validates the same way.
    pub fn validate(&self) -> Result<(), ParamError> {
        Ok(())
    }
}

/// Parameters of the planar models, all from the [`RobotModel`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// Total mass m (kg).
    pub mass: f64,
    /// COM offset ahead of Q along the heading d (m).
    pub com_offset: f64,
    /// Yaw inertia about the COM I_c (kg·m²), wheels included.
    pub yaw_inertia_com: f64,
    /// Wheel spin inertia I_w (kg·m²), the mean of the two wheels'.
    pub wheel_inertia: f64,
    /// Wheel radius R (m).
    pub wheel_radius: f64,
    /// Half track a (m).
    pub half_track: f64,
    /// Gravity along the ground plane, world (x, y) (m/s²): −g sin α towards downhill on a
    /// slope, 0 on level ground.
    pub plane_gravity: [f64; 2],
}

impl Params {
    /// The parameters of a robot.
    pub fn new(model: &RobotModel) -> Self {
        let d = model.com_offset();
        let forward = model.forward_in_chassis.into_inner();
        let inertia = model.inertia_in_chassis();
        Params {
            mass: model.mass(),
            com_offset: d.dot(&forward),
            yaw_inertia_com: inertia[(2, 2)],
            wheel_inertia: (model.wheels[0].spin_inertia + model.wheels[1].spin_inertia) / 2.0,
            wheel_radius: model.wheel_radius(),
            half_track: model.half_track(),
            plane_gravity: [0.0, 0.0],
        }
    }

    /// y of wheel i in the robot frame: −a on the right, +a on the left.
    pub fn wheel_y(&self, wheel: usize) -> f64 {
        Side::of(wheel).y_sign() * self.half_track
    }

    /// The mass matrix of (u, w, r, γ̇_R, γ̇_L).
    pub fn mass_matrix(&self) -> Matrix5<f64> {
        let (m, d) = (self.mass, self.com_offset);
        let mut mm = Matrix5::zeros();
        mm[(0, 0)] = m;
        mm[(1, 1)] = m;
        mm[(1, 2)] = m * d;
        mm[(2, 1)] = m * d;
        mm[(2, 2)] = self.yaw_inertia_com + m * d * d;
        mm[(3, 3)] = self.wheel_inertia;
        mm[(4, 4)] = self.wheel_inertia;
        mm
    }

    /// Velocity-product (Coriolis/centripetal) generalised forces at velocity `v`, plus the
    /// motor torques on the wheels and, on a slope, gravity along the ground at heading `theta`:
    /// m g_p at the COM, a distance d ahead of Q, gives (F_u, F_w, d F_w) in the body frame.
    pub fn free_forces(&self, theta: f64, v: &Vector5<f64>, torque: [f64; 2]) -> Vector5<f64> {
        let (m, d) = (self.mass, self.com_offset);
        let (u, w, r) = (v[0], v[1], v[2]);
        let [gx, gy] = self.plane_gravity;
        // Level ground (the common case) needs no trigonometry per step.
        let (gravity_u, gravity_w) = if gx == 0.0 && gy == 0.0 {
            (0.0, 0.0)
        } else {
            let (sin, cos) = theta.sin_cos();
            (m * (gx * cos + gy * sin), m * (-gx * sin + gy * cos))
        };
        Vector5::new(
            m * r * (w + d * r) + gravity_u,
            -m * r * u + gravity_w,
            -m * d * r * u + d * gravity_w,
            torque[0],
            torque[1],
        )
    }
}

/// The planar state of the analytic models.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct State {
    /// Q, world (m).
    pub x: f64,
    /// Q, world (m).
    pub y: f64,
    /// Heading (rad).
    pub theta: f64,
    /// (u, w, r, γ̇_R, γ̇_L).
    pub velocity: Vector5<f64>,
}

impl State {
    /// Forward speed u (m/s).
    pub fn u(&self) -> f64 {
        self.velocity[0]
    }

    /// Yaw rate r (rad/s).
    pub fn r(&self) -> f64 {
        self.velocity[2]
    }

    /// Integrates the pose over `dt` with the (new) body velocity (semi-implicit Euler, exact
    /// for constant u, w, r over the step up to O(dt²)).
    pub fn advance_pose(&mut self, dt: f64) {
        let (u, w, r) = (self.velocity[0], self.velocity[1], self.velocity[2]);
        let mid = self.theta + 0.5 * r * dt;
        let (s, c) = mid.sin_cos();
        self.x += (u * c - w * s) * dt;
        self.y += (u * s + w * c) * dt;
        self.theta += r * dt;
    }

    /// Slip ratio of wheel i ([`SlipCriterion::slip_ratio`], the physics' definition).
    pub fn slip_ratio(&self, p: &Params, i: usize, criterion: &SlipCriterion) -> f64 {
        let v = &self.velocity;
        let rolling = p.wheel_radius * v[3 + i];
        let ground = v[0] - v[2] * p.wheel_y(i);
        let (sx, _) = self.slip(p, i);
        criterion.slip_ratio(sx, rolling, ground)
    }

    /// Contact-point slip of wheel i (0 = right at y = −a, 1 = left): (s_x, s_y) with
    /// s_x = R γ̇_i − (u − r y_i), s_y = w.
    pub fn slip(&self, p: &Params, i: usize) -> (f64, f64) {
        let v = &self.velocity;
        (
            p.wheel_radius * v[3 + i] - (v[0] - v[2] * p.wheel_y(i)),
            v[1],
        )
    }
}
