//! The velocity loop: (v_d, ω_d) and their derivatives → traction force F₁ and yaw moment τ₂,
//! then the torque split onto the two wheels.

use super::backstepping::VelocityCommand;

/// Plant parameters the velocity loop uses, all from the [`crate::robot::RobotModel`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plant {
    /// Translational inertia m + 2 I_w / R² (kg) (eq. 17 corrected, wheel inertia included).
    pub mass: f64,
    /// Yaw inertia about Q, I_Q + 2 I_w a² / R² (kg·m²).
    pub yaw_inertia: f64,
    /// Wheel radius R (m).
    pub wheel_radius: f64,
    /// Half track a (m).
    pub half_track: f64,
    /// m·d: robot mass times the COM's offset ahead of Q along the heading (kg·m); 0 turns the
    /// COM-offset terms off (the paper's assumption, eq. 16–17: V̂ = 0).
    pub mass_times_com_offset: f64,
}

/// The velocity-dependent forces of the model with the COM a distance d ahead of Q
/// (eq. 16's V̂(q, q̇)η, which the paper sets to zero by putting the COM at Q):
///   m (v̇ − d ω²) = F₁,   I_Q ω̇ + m d v ω = τ₂.
/// A robot with its COM behind the axle (d < 0) needs τ₂ = m d v ω to turn steadily; returns
/// (−m d ω², m d v ω), the terms a computed-torque law adds to F₁ and τ₂.
pub fn com_offset_terms(plant: &Plant, v: f64, omega: f64) -> (f64, f64) {
    let md = plant.mass_times_com_offset;
    (-md * omega * omega, md * v * omega)
}

/// The law of the velocity loop.
#[derive(Debug, Clone)]
pub enum VelocityLoop {
    /// Paper eq. (28)–(29): F₁ = m v̇_d + k_a E_v, τ₂ = I ω̇_d + k_b E_ω. Computed-torque
    /// control with proportional feedback (no sliding surface; DESIGN.md item 5).
    Paper {
        /// N per m/s.
        k_a: f64,
        /// N·m per rad/s.
        k_b: f64,
    },
    /// Sliding mode: s = E + λ ∫E; F₁ = m (v̇_d + λ E_v) + K_v sat(s_v/φ), likewise τ₂.
    /// With K above the bound of the unmodelled force (per unit inertia), s reaches the
    /// boundary layer |s| ≤ φ in finite time; sat(·) instead of sign(·) avoids chattering.
    Smc {
        /// Surface slope λ (1/s).
        lambda: f64,
        /// Switching gain of the v loop (N).
        gain_v: f64,
        /// Switching gain of the ω loop (N·m).
        gain_omega: f64,
        /// Boundary-layer width φ.
        boundary: f64,
        /// ∫E_v dt (m).
        integral_v: f64,
        /// ∫E_ω dt (rad).
        integral_omega: f64,
    },
}

/// Output of the velocity loop.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WheelEffort {
    /// E_v = v_d − v (m/s).
    pub e_v: f64,
    /// E_ω = ω_d − ω (rad/s).
    pub e_omega: f64,
    /// Traction force F₁ (N).
    pub force: f64,
    /// Yaw moment τ₂ (N·m).
    pub moment: f64,
    /// Wheel torques `[right, left]` (N·m).
    pub torque: [f64; 2],
}

fn sat(x: f64) -> f64 {
    x.clamp(-1.0, 1.0)
}

impl VelocityLoop {
    /// One update of the loop with the measured (v, ω), over a control period `dt`.
    pub fn update(
        &mut self,
        plant: &Plant,
        command: &VelocityCommand,
        measured_v: f64,
        measured_omega: f64,
        dt: f64,
    ) -> WheelEffort {
        let e_v = command.v - measured_v;
        let e_omega = command.omega - measured_omega;
        let (bias_force, bias_moment) = com_offset_terms(plant, measured_v, measured_omega);
        let (force, moment) = match self {
            VelocityLoop::Paper { k_a, k_b } => (
                plant.mass * command.v_dot + *k_a * e_v,
                plant.yaw_inertia * command.omega_dot + *k_b * e_omega,
            ),
            VelocityLoop::Smc {
                lambda,
                gain_v,
                gain_omega,
                boundary,
                integral_v,
                integral_omega,
            } => {
                *integral_v += e_v * dt;
                *integral_omega += e_omega * dt;
                let s_v = e_v + *lambda * *integral_v;
                let s_w = e_omega + *lambda * *integral_omega;
                (
                    plant.mass * (command.v_dot + *lambda * e_v) + *gain_v * sat(s_v / *boundary),
                    plant.yaw_inertia * (command.omega_dot + *lambda * e_omega)
                        + *gain_omega * sat(s_w / *boundary),
                )
            }
        };
        let force = force + bias_force;
        let moment = moment + bias_moment;
        WheelEffort {
            e_v,
            e_omega,
            force,
            moment,
            torque: split_torque(plant, force, moment),
        }
    }
}

/// The torque split, eq. (30) corrected (DESIGN.md item 3) to agree with eq. (2)
/// (v_R = v + aω): τ_R = (R/2)(F₁ + τ₂/a), τ_L = (R/2)(F₁ − τ₂/a). Then the wheels' forces sum
/// to F₁ and their moment about Q is a(τ_R − τ_L)/R = τ₂.
pub fn split_torque(plant: &Plant, force: f64, moment: f64) -> [f64; 2] {
    let r = plant.wheel_radius;
    let a = plant.half_track;
    [
        r / 2.0 * (force + moment / a),
        r / 2.0 * (force - moment / a),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn torque_split_reproduces_force_and_moment() {
        let p = Plant {
            mass: 10.0,
            yaw_inertia: 0.2,
            wheel_radius: 0.0635,
            half_track: 0.1,
            mass_times_com_offset: 0.0,
        };
        let [tr, tl] = split_torque(&p, 12.0, -0.7);
        assert!(((tr + tl) / p.wheel_radius - 12.0).abs() < 1e-12);
        assert!((p.half_track * (tr - tl) / p.wheel_radius + 0.7).abs() < 1e-12);
    }
}
