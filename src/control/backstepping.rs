//! The backstepping position controller (paper sec. 3.1, Kanayama 1990) and the shaping of its
//! output to what the robot can do.

use serde::{Deserialize, Serialize};

use crate::param::{self, ParamError};
use crate::trajectory::{Reference, wrap_angle};

/// Gains of Kanayama's law, eq. (27) (keys `controller.k1`, `k2`, `k3`). Defaults from
/// docs/design.md#item-9: they converge in the corrected analytic closed loop on all three paths.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Gains {
    /// On x_e (1/s): v = v_r cos θ_e + k1 x_e.
    pub k1: f64,
    /// On y_e (rad/m², multiplied by v_r in ω): ω = ω_r + v_r (k2 y_e + k3 sin θ_e).
    pub k2: f64,
    /// On sin θ_e (rad/m, multiplied by v_r in ω).
    pub k3: f64,
}

impl Default for Gains {
    fn default() -> Self {
        Gains {
            k1: 1.0,
            k2: 1.0,
            k3: 2.0,
        }
    }
}

impl Gains {
    /// Each gain finite and ≥ 0.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (k, v) in [("k1", self.k1), ("k2", self.k2), ("k3", self.k3)] {
            param::non_negative(k, v, "(gain)")?;
        }
        Ok(())
    }
}

/// Tracking error in the robot frame, eq. (21)–(22).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TrackingError {
    /// Along the robot's heading (m).
    pub x_e: f64,
    /// Across it (m).
    pub y_e: f64,
    /// θ_r − θ, wrapped to (−π, π] (rad).
    pub theta_e: f64,
}

impl TrackingError {
    /// Eq. (21): the world error rotated into the robot frame.
    pub fn new(reference: &Reference, x: f64, y: f64, theta: f64) -> Self {
        let (s, c) = theta.sin_cos();
        let dx = reference.x - x;
        let dy = reference.y - y;
        TrackingError {
            x_e: c * dx + s * dy,
            y_e: -s * dx + c * dy,
            theta_e: wrap_angle(reference.theta - theta),
        }
    }

    /// Euclidean position error √(x_e² + y_e²) (m).
    pub fn distance(&self) -> f64 {
        self.x_e.hypot(self.y_e)
    }
}

/// Eq. (27): v = v_r cos θ_e + k1 x_e, ω = ω_r + v_r (k2 y_e + k3 sin θ_e).
pub fn kanayama(gains: &Gains, reference: &Reference, error: &TrackingError) -> (f64, f64) {
    let v = reference.v * error.theta_e.cos() + gains.k1 * error.x_e;
    let omega =
        reference.omega + reference.v * (gains.k2 * error.y_e + gains.k3 * error.theta_e.sin());
    (v, omega)
}

/// Limits of the velocity command (keys `controller.v_max`, `a_max`, `omega_max`,
/// `alpha_max`): what the motors and the tip-over limit allow.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CommandLimits {
    /// |v_d| (m/s).
    pub v_max: f64,
    /// |v̇_d| (m/s²). This robot tips forward above ≈ 4.37 m/s² of braking.
    pub a_max: f64,
    /// |ω_d| (rad/s).
    pub omega_max: f64,
    /// |ω̇_d| (rad/s²).
    pub alpha_max: f64,
}

impl Default for CommandLimits {
    fn default() -> Self {
        CommandLimits {
            v_max: 1.5,
            a_max: 1.0,
            omega_max: 1.5,
            alpha_max: 3.0,
        }
    }
}

impl CommandLimits {
    /// Each limit finite and > 0.
    pub fn validate(&self) -> Result<(), ParamError> {
        param::positive("v_max", self.v_max, "(m/s)")?;
        param::positive("a_max", self.a_max, "(m/s²)")?;
        param::positive("omega_max", self.omega_max, "(rad/s)")?;
        param::positive("alpha_max", self.alpha_max, "(rad/s²)")
    }
}

/// A desired velocity with its time derivative.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct VelocityCommand {
    /// v_d (m/s).
    pub v: f64,
    /// ω_d (rad/s).
    pub omega: f64,
    /// v̇_d (m/s²).
    pub v_dot: f64,
    /// ω̇_d (rad/s²).
    pub omega_dot: f64,
}

/// Saturates (v, ω) and rate-limits them, so that the command stays within what the motors and
/// the tip-over limit allow (a rear caster and a COM behind the axle tip this robot forward
/// above ≈ 4.37 m/s² of braking).
///
/// v̇_d and ω̇_d are the slopes the rate limiter applied over the last control period: the
/// exact derivative of the command the velocity loop receives (piecewise linear in time),
/// bounded by `a_max` and `alpha_max`.
#[derive(Debug, Clone)]
pub struct CommandShaper {
    limits: CommandLimits,
    previous: Option<(f64, f64)>,
}

impl CommandShaper {
    /// The last command, (v, ω), if any.
    pub fn previous(&self) -> Option<(f64, f64)> {
        self.previous
    }

    /// A shaper; the first command starts from the measured velocity passed to [`Self::shape`].
    pub fn new(limits: CommandLimits) -> Self {
        CommandShaper {
            limits,
            previous: None,
        }
    }

    /// Shapes the raw command (v, ω) for a control period `dt`; `measured` (v, ω) seeds the
    /// rate limiter on the first call.
    pub fn shape(&mut self, raw: (f64, f64), measured: (f64, f64), dt: f64) -> VelocityCommand {
        self.shape_within(raw, measured, dt, f64::INFINITY)
    }

    /// As [`Self::shape`], with the acceleration limited to `a_max` below the scene's too.
    pub fn shape_within(
        &mut self,
        raw: (f64, f64),
        measured: (f64, f64),
        dt: f64,
        a_max: f64,
    ) -> VelocityCommand {
        let l = &CommandLimits {
            a_max: self.limits.a_max.min(a_max),
            ..self.limits
        };
        let target_v = raw.0.clamp(-l.v_max, l.v_max);
        let target_w = raw.1.clamp(-l.omega_max, l.omega_max);
        let (pv, pw) = self.previous.unwrap_or(measured);
        let v = pv + (target_v - pv).clamp(-l.a_max * dt, l.a_max * dt);
        let w = pw + (target_w - pw).clamp(-l.alpha_max * dt, l.alpha_max * dt);
        self.previous = Some((v, w));
        VelocityCommand {
            v,
            omega: w,
            v_dot: (v - pv) / dt,
            omega_dot: (w - pw) / dt,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_error_gives_the_reference_velocity() {
        let r = Reference {
            x: 1.0,
            y: 2.0,
            theta: 0.3,
            v: 0.8,
            omega: 0.1,
            ..Default::default()
        };
        let e = TrackingError::new(&r, 1.0, 2.0, 0.3);
        let (v, w) = kanayama(
            &Gains {
                k1: 1.0,
                k2: 1.0,
                k3: 2.0,
            },
            &r,
            &e,
        );
        assert!((v - 0.8).abs() < 1e-12 && (w - 0.1).abs() < 1e-12);
    }

    #[test]
    fn lyapunov_function_decreases_along_the_closed_loop() {
        // Eq. (24)–(25): with the kinematics (23) and the law (27), V̇ = −k1 x_e² −
        // (k3/k2) v_r sin² θ_e ≤ 0. Integrate the error dynamics and check V never grows.
        let g = Gains {
            k1: 1.0,
            k2: 1.0,
            k3: 2.0,
        };
        let (vr, wr) = (1.0, 0.1);
        let (mut xe, mut ye, mut te): (f64, f64, f64) = (2.0, -3.0, 1.0);
        let lyap = |xe: f64, ye: f64, te: f64| 0.5 * (xe * xe + ye * ye) + (1.0 - te.cos()) / g.k2;
        let mut v_prev = lyap(xe, ye, te);
        let dt = 1e-4;
        let reference = Reference {
            v: vr,
            omega: wr,
            ..Default::default()
        };
        for _ in 0..200_000 {
            let error = TrackingError {
                x_e: xe,
                y_e: ye,
                theta_e: te,
            };
            let (v, w) = kanayama(&g, &reference, &error);
            let (dx, dy, dt_) = (w * ye + vr * te.cos() - v, -w * xe + vr * te.sin(), wr - w);
            xe += dx * dt;
            ye += dy * dt;
            te += dt_ * dt;
            let v_now = lyap(xe, ye, te);
            assert!(v_now <= v_prev + 1e-9, "V grew from {v_prev} to {v_now}");
            v_prev = v_now;
        }
        assert!(v_prev < 1e-3, "V = {v_prev} after 20 s");
    }

    #[test]
    fn shaper_bounds_speed_and_acceleration() {
        let mut s = CommandShaper::new(CommandLimits {
            v_max: 1.5,
            a_max: 1.0,
            omega_max: 1.5,
            alpha_max: 3.0,
        });
        let dt = 0.001;
        let mut last = s.shape((10.0, -5.0), (0.0, 0.0), dt);
        assert!((last.v_dot - 1.0).abs() < 1e-9 && (last.omega_dot + 3.0).abs() < 1e-9);
        for _ in 0..5000 {
            last = s.shape((10.0, -5.0), (0.0, 0.0), dt);
            assert!(last.v_dot.abs() <= 1.0 + 1e-9);
        }
        assert!((last.v - 1.5).abs() < 1e-12 && (last.omega + 1.5).abs() < 1e-12);
    }
}
