//! Analytic models of the robot, run beside the physics with the same torques: the rolling
//! (no-slip) model, the slip model, and the slip predictor. Parameters come from the same
//! [`RobotModel`] and scene as the physics; nothing is re-typed. Equations: `docs/model.md`.
//!
//! Generalised velocities in the robot frame at Q: forward u, lateral w, yaw rate r, and the
//! wheel spin rates γ̇_R, γ̇_L. With the COM a distance d ahead of Q (on the heading), the kinetic
//! energy T = ½m(u² + (w + d r)²) + ½I_c r² + ½I_w(γ̇_R² + γ̇_L²) gives the constant mass matrix
//! of [`Params::mass_matrix`], and the rotating frame the velocity-product forces
//! (m r (w + d r), −m r u, −m d r u) on (u, w, r).

pub mod beside;
pub mod rolling;
pub mod slip;

use nalgebra::{Matrix5, Vector5};

use crate::robot::RobotModel;

/// Parameters of the planar models, all from the [`RobotModel`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// Total mass m (kg).
    pub mass: f64,
    /// COM offset ahead of Q along the heading d (m).
    pub com_offset: f64,
    /// COM height above the ground h (m), for load transfer.
    pub com_height: f64,
    /// Yaw inertia about the COM I_c (kg·m²), wheels included.
    pub yaw_inertia_com: f64,
    /// Wheel spin inertia I_w (kg·m²).
    pub wheel_inertia: f64,
    /// Wheel radius R (m).
    pub wheel_radius: f64,
    /// Half track a (m).
    pub half_track: f64,
    /// Caster contact x relative to Q along the heading (m, negative behind).
    pub caster_x: f64,
    /// Gravity (m/s²).
    pub gravity: f64,
}

impl Params {
    /// The parameters of a robot under gravity g.
    pub fn new(model: &RobotModel, gravity: f64) -> Self {
        let d = model.com_offset();
        let forward = model.forward_in_chassis.into_inner();
        let com_height = model.q_height() + d.z;
        let mass = model.mass();
        let inertia = model.inertia_in_chassis();
        Params {
            mass,
            com_offset: d.dot(&forward),
            com_height,
            yaw_inertia_com: inertia[(2, 2)],
            wheel_inertia: (model.wheels[0].spin_inertia + model.wheels[1].spin_inertia) / 2.0,
            wheel_radius: model.wheel_radius(),
            half_track: model.half_track(),
            caster_x: (model.caster.contact_in_chassis - model.q_in_chassis).dot(&forward),
            gravity,
        }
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
    /// motor torques on the wheels.
    pub fn free_forces(&self, v: &Vector5<f64>, torque: [f64; 2]) -> Vector5<f64> {
        let (m, d) = (self.mass, self.com_offset);
        let (u, w, r) = (v[0], v[1], v[2]);
        Vector5::new(
            m * r * (w + d * r),
            -m * r * u,
            -m * d * r * u,
            torque[0],
            torque[1],
        )
    }

    /// Static normal loads `[right, left, caster]` (N) plus load transfer from the body-frame
    /// COM acceleration (a_x, a_y): pitch moves load between the axle and the caster, roll
    /// between the wheels.
    pub fn normal_loads(&self, a_x: f64, a_y: f64) -> [f64; 3] {
        let (m, g, d, h, xc) = (
            self.mass,
            self.gravity,
            self.com_offset,
            self.com_height,
            self.caster_x,
        );
        // Moments about the axle line (wheels at x = 0): caster carries N_c with
        // N_c·(−xc) = m g (−d) + m a_x h  (braking, a_x < 0, unloads the caster).
        let caster = (m * (g * (-d) + a_x * h) / (-xc)).max(0.0);
        let axle = (m * g - caster).max(0.0);
        // Roll: moments about the COM, a (N_R − N_L) = m a_y h — turning left (a_y > 0) loads
        // the outer, right wheel.
        let diff = m * a_y * h / self.half_track;
        [
            ((axle + diff) / 2.0).max(0.0),
            ((axle - diff) / 2.0).max(0.0),
            caster,
        ]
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

    /// Slip ratio of wheel i, κ = s_x / max(|R γ̇_i|, |u_i|, ε) (the physics' definition).
    pub fn slip_ratio(&self, p: &Params, i: usize) -> f64 {
        let y_i = if i == 0 { -p.half_track } else { p.half_track };
        let v = &self.velocity;
        let rolling = p.wheel_radius * v[3 + i];
        let ground = v[0] - v[2] * y_i;
        let (sx, _) = self.slip(p, i);
        (sx / rolling
            .abs()
            .max(ground.abs())
            .max(crate::physics::SLIP_RATIO_EPSILON))
        .clamp(-1.0, 1.0)
    }

    /// Contact-point slip of wheel i (0 = right at y = −a, 1 = left): (s_x, s_y) with
    /// s_x = R γ̇_i − (u − r y_i), s_y = w.
    pub fn slip(&self, p: &Params, i: usize) -> (f64, f64) {
        let y_i = if i == 0 { -p.half_track } else { p.half_track };
        let v = &self.velocity;
        (p.wheel_radius * v[3 + i] - (v[0] - v[2] * y_i), v[1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> Params {
        Params {
            mass: 10.2,
            com_offset: -0.0435,
            com_height: 0.0915,
            yaw_inertia_com: 0.11,
            wheel_inertia: 0.002,
            wheel_radius: 0.0635,
            half_track: 0.1,
            caster_x: -0.22,
            gravity: 9.81,
        }
    }

    #[test]
    fn load_transfer_moves_load_outward_in_a_turn_and_forward_under_braking() {
        let p = params();
        let weight = p.mass * p.gravity;
        let rest = p.normal_loads(0.0, 0.0);
        assert!((rest.iter().sum::<f64>() - weight).abs() < 1e-9);
        assert!((rest[0] - rest[1]).abs() < 1e-12);
        // Turning left (a_y > 0): the outer, right wheel gains a·(N_R − N_L) = m a_y h.
        let turn = p.normal_loads(0.0, 2.0);
        assert!((turn.iter().sum::<f64>() - weight).abs() < 1e-9);
        let expected = p.mass * 2.0 * p.com_height / p.half_track;
        assert!((turn[0] - turn[1] - expected).abs() < 1e-9, "{turn:?}");
        // Braking (a_x < 0) unloads the rear caster onto the wheels.
        let brake = p.normal_loads(-2.0, 0.0);
        assert!(brake[2] < rest[2] && brake[0] > rest[0]);
    }
}
