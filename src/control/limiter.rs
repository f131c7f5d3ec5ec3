//! The torque limiter against wheel slip (paper sec. 3.3), in the paper's form and in two
//! consistent forms (docs/design.md#item-4).

use serde::{Deserialize, Serialize};

use crate::normal_force::NormalForceSource;
use crate::param::{self, ParamError};
use crate::slip::{WheelParams, paper_limit};

/// How the torque limiter bounds each wheel's torque (`limiter.mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LimiterMode {
    /// No limit but the motor's.
    Off,
    /// Eq. (33)–(35) as printed: τ_max = μ N (m_w R² + 2 I_wy) / (m_w R).
    Paper,
    /// Consistent with eq. (31): τ_max = μ N (m_w R² + I_wy) / (m_w R).
    Wheel,
    /// Physically derived for a wheel that drives the robot: |τ − I_w γ̈_d| ≤ μ N R.
    Traction,
    /// Traction-aware command shaping: the `traction` bounds, and the position loop's command
    /// shaped to stay inside the wheels' friction circle, |v ω| and |v̇| within
    /// margin · μ (N_R + N_L) / m (keeping the commanded curvature ω/v). The bounds alone limit
    /// only the longitudinal force, so in a turn they change nothing.
    Ellipse,
}

/// The torque limiter's parameters (`[limiter]`).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LimiterParams {
    /// Limiter law.
    pub mode: LimiterMode,
    /// Source of each wheel's N.
    pub normal_force: NormalForceSource,
    /// N used by `normal_force = "paper"` (N): Table 1's N_r.
    pub paper_normal_force: f64,
    /// The μ_s the limiter assumes; absent: the true μ of the surface under each wheel.
    pub mu: Option<f64>,
    /// `ellipse`: the share of the friction circle the command may use, in (0, 1].
    pub margin: f64,
}

impl Default for LimiterParams {
    fn default() -> Self {
        LimiterParams {
            mode: LimiterMode::Off,
            normal_force: NormalForceSource::Static,
            paper_normal_force: 98.1,
            mu: None,
            margin: 0.8,
        }
    }
}

impl LimiterParams {
    /// Checks the values; keys relative to `[limiter]`.
    pub fn validate(&self) -> Result<(), ParamError> {
        param::positive("paper_normal_force", self.paper_normal_force, "(N)")?;
        if let Some(mu) = self.mu {
            param::non_negative("mu", mu, "(friction coefficient)")?;
        }
        if !(self.margin > 0.0 && self.margin <= 1.0) {
            return Err(ParamError::new(
                "margin",
                format!(
                    "is {}, expected a share of the friction circle in (0, 1]",
                    self.margin
                ),
            ));
        }
        Ok(())
    }
}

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

/// The admissible torque interval of one wheel, `[lower, upper]` (N·m).
pub type TorqueBounds = [f64; 2];

/// The bounds the limiter puts on one wheel's torque.
pub fn bounds(mode: LimiterMode, wheel: &WheelParams, input: &WheelLimitInput) -> TorqueBounds {
    let (m_w, r, i_w) = (wheel.mass, wheel.radius, wheel.spin_inertia);
    let traction = input.mu * input.normal_force;
    match mode {
        LimiterMode::Off => [f64::NEG_INFINITY, f64::INFINITY],
        LimiterMode::Paper => {
            let t = paper_limit(wheel, input.mu, input.normal_force);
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
        LimiterMode::Traction | LimiterMode::Ellipse => {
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
        // docs/design.md#item-11: μ = 0.7, N = 98.1 N, m_w = 1 kg, R = 0.0635 m, I_wy = ½ m_w R².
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
        assert_eq!(paper_limit(&w, 0.7, 98.1), hi);
        // Eq. (31)'s isolated wheel (I_wy once, not twice) allows less. The `traction` bound
        // is checked against the slip model in tests/analytic.rs.
        let [_, wheel] = bounds(LimiterMode::Wheel, &w, &input);
        assert!(wheel < hi);
    }
}
