//! The torque limiter against wheel slip (paper sec. 3.3), in the paper's form and in two
//! consistent forms (DESIGN.md item 4).

use crate::scene::LimiterMode;

/// What the limiter knows of one wheel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelLimitInput {
    /// Assumed static friction coefficient μ_s.
    pub mu: f64,
    /// Assumed normal force N (N).
    pub normal_force: f64,
    /// Desired wheel angular acceleration γ̈_d = (v̇_d ± a ω̇_d)/R (rad/s²), for `traction`,
    /// bounded by what the traction can give the robot (μN per wheel on half the mass).
    pub spin_acceleration: f64,
}

/// Wheel parameters the limiter uses, from the [`crate::robot::RobotModel`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelParams {
    /// m_w (kg).
    pub mass: f64,
    /// R (m).
    pub radius: f64,
    /// I_wy (kg·m²).
    pub spin_inertia: f64,
}

/// The admissible torque interval of one wheel, `[lower, upper]` (N·m).
pub type TorqueBounds = [f64; 2];

/// The bounds the limiter puts on one wheel's torque.
pub fn bounds(mode: LimiterMode, wheel: &WheelParams, input: &WheelLimitInput) -> TorqueBounds {
    let (m_w, r, i_w) = (wheel.mass, wheel.radius, wheel.spin_inertia);
    let traction = input.mu * input.normal_force;
    match mode {
        LimiterMode::Off => [f64::NEG_INFINITY, f64::INFINITY],
        // Eq. (33)–(35) exactly as printed: τ_max = μ_s N (m_w R² + 2 I_wy) / (m_w R).
        LimiterMode::Paper => {
            let t = traction * (m_w * r * r + 2.0 * i_w) / (m_w * r);
            [-t, t]
        }
        // Eq. (31) inverted at F_long = μ_s N: τ_max = μ_s N (m_w R² + I_wy) / (m_w R), the
        // limit of an isolated wheel pushing only its own mass.
        LimiterMode::Wheel => {
            let t = traction * (m_w * r * r + i_w) / (m_w * r);
            [-t, t]
        }
        // A wheel that drives the robot: I_w γ̈ = τ − R F, and no slip needs |F| ≤ μ_s N, so
        // τ ∈ I_w γ̈_d ± μ_s N R.
        LimiterMode::Traction => {
            let centre = i_w * input.spin_acceleration;
            let half = traction * r;
            [centre - half, centre + half]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_limit_with_table_1_numbers_is_about_8_7_newton_metres() {
        // DESIGN.md item 11: μ = 0.7, N = 98.1 N, m_w = 1 kg, R = 0.0635 m, I_wy = ½ m_w R².
        let w = WheelParams {
            mass: 1.0,
            radius: 0.0635,
            spin_inertia: 0.5 * 0.0635 * 0.0635,
        };
        let input = WheelLimitInput {
            mu: 0.7,
            normal_force: 98.1,
            spin_acceleration: 0.0,
        };
        let [lo, hi] = bounds(LimiterMode::Paper, &w, &input);
        assert!((hi - 8.72).abs() < 0.01, "paper limit {hi}");
        assert_eq!(lo, -hi);
        let [_, wheel] = bounds(LimiterMode::Wheel, &w, &input);
        assert!(wheel < hi);
        let [tlo, thi] = bounds(LimiterMode::Traction, &w, &input);
        assert!((thi - 0.7 * 98.1 * 0.0635).abs() < 1e-12 && (tlo + thi).abs() < 1e-12);
    }
}
