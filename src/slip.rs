//! What counts as slip: the slip ratio κ and the "is slipping" test, written once and used by
//! the physics' measurement, the analytic models, the metrics and the recording alike
//! (`docs/design.md#slip-quantities`), and when the paper says a wheel will slip: eq. (33)'s
//! torque limit, shared by the `paper` limiter and the analytic side's paper criterion.

use crate::robot::WheelModel;

/// Slip-ratio denominator floor ε (m/s), so that a wheel at rest has κ = 0.
pub const SLIP_RATIO_EPSILON: f64 = 1e-3;

/// Fraction of the friction cone μN at which a contact counts as saturated.
pub const SATURATION: f64 = 0.99;

/// Whether a contact's friction force (magnitude `friction`, N) has reached the cone of
/// friction `mu` under the normal force `normal` (N): |F_t| ≥ 0.99 μ N. It marks the loss of
/// grip before the slip velocity has grown past the threshold.
pub fn is_saturated(friction: f64, mu: f64, normal: f64) -> bool {
    normal > 0.0 && friction >= SATURATION * mu * normal
}

/// The definition of slip of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlipCriterion {
    /// |slip velocity| above which a wheel in contact counts as slipping (m/s).
    pub threshold: f64,
    /// Floor of the slip ratio's denominator (m/s).
    pub epsilon: f64,
}

impl SlipCriterion {
    /// Slip above `threshold` m/s, with the standard ε = [`SLIP_RATIO_EPSILON`].
    pub fn new(threshold: f64) -> Self {
        SlipCriterion {
            threshold,
            epsilon: SLIP_RATIO_EPSILON,
        }
    }

    /// κ = s_x / max(|R·γ̇|, |u_i|, ε), clamped to [−1, 1]: `slip_long` = s_x (m/s),
    /// `rolling_speed` = R·γ̇ and `ground_speed` = u_i (m/s).
    pub fn slip_ratio(&self, slip_long: f64, rolling_speed: f64, ground_speed: f64) -> f64 {
        let denominator = rolling_speed
            .abs()
            .max(ground_speed.abs())
            .max(self.epsilon);
        (slip_long / denominator).clamp(-1.0, 1.0)
    }

    /// Whether a slip velocity (s_x, s_y) (m/s) is above the threshold: √(s_x² + s_y²) > it.
    pub fn exceeds(&self, slip: (f64, f64)) -> bool {
        slip.0.hypot(slip.1) > self.threshold
    }

    /// Whether a wheel slips: in contact, and its slip velocity above the threshold.
    pub fn is_slipping(&self, in_contact: bool, slip: (f64, f64)) -> bool {
        in_contact && self.exceeds(slip)
    }

    /// The definition in words, for the outputs.
    pub fn describe(&self) -> String {
        format!(
            "a wheel slips while in contact with |slip velocity| = sqrt(s_x^2 + s_y^2) > {} m/s",
            self.threshold
        )
    }
}

/// The wheel parameters of eq. (33) (the limiter's and the paper criterion's), from the [`crate::robot::RobotModel`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelParams {
    /// m_w (kg).
    pub mass: f64,
    /// R (m).
    pub radius: f64,
    /// I_wy (kg·m²).
    pub spin_inertia: f64,
}

impl From<&WheelModel> for WheelParams {
    fn from(w: &WheelModel) -> Self {
        WheelParams {
            mass: w.mass,
            radius: w.radius,
            spin_inertia: w.spin_inertia,
        }
    }
}

/// The paper's torque limit, eq. (33)–(35) exactly as printed (N·m):
/// τ_max = μ_s N (m_w R² + 2 I_wy) / (m_w R), for μ_s `mu` and N `normal_force` (N).
///
/// NOTE: the only home of eq. (33): the `paper` limiter mode and the analytic side's "paper
/// criterion" (slip when |τ| > τ_max) both call this.
pub fn paper_limit(wheel: &WheelParams, mu: f64, normal_force: f64) -> f64 {
    let (m_w, r, i_w) = (wheel.mass, wheel.radius, wheel.spin_inertia);
    mu * normal_force * (m_w * r * r + 2.0 * i_w) / (m_w * r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slip_ratio_is_zero_at_rest_and_bounded_by_one() {
        let c = SlipCriterion::new(0.01);
        assert_eq!(c.slip_ratio(0.0, 0.0, 0.0), 0.0);
        // A wheel spinning in place: s_x = R γ̇, u = 0 → κ = 1.
        assert_eq!(c.slip_ratio(0.5, 0.5, 0.0), 1.0);
        // A locked wheel dragged forward: s_x = −u → κ = −1.
        assert_eq!(c.slip_ratio(-0.5, 0.0, 0.5), -1.0);
        // 10 % traction slip.
        assert!((c.slip_ratio(0.1, 1.0, 0.9) - 0.1).abs() < 1e-12);
        assert!(c.is_slipping(true, (0.0, 0.011)));
        assert!(!c.is_slipping(false, (1.0, 0.0)));
        assert!(
            !c.is_slipping(true, (0.0, 0.01)),
            "|s| = 0.01 is not above 0.01"
        );
    }
}
