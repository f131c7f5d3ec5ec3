//! Reference trajectories with analytic derivatives.
//!
//! Every trajectory is a planar curve p(t) = (x(t), y(t)) with closed-form derivatives up to
//! the third. From them (paper eq. 20): v_r = |ṗ|, θ_r = atan2(ẏ, ẋ),
//! ω_r = (ẋÿ − ẏẍ)/v_r², v̇_r = (ẋẍ + ẏÿ)/v_r, and
//! ω̇_r = (ẋ y⃛ − ẏ x⃛)/v_r² − 2 ω_r v̇_r / v_r.

use serde::{Deserialize, Serialize};

use crate::param::{self, ParamError};

mod waypoints;
pub use waypoints::{MAX_CONTROL_POINTS, WaypointSpline, WaypointsSpec};

/// A reference trajectory with analytic derivatives (`[trajectory]` in a scene).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, tag = "type", rename_all = "snake_case")]
pub enum TrajectorySpec {
    /// x = cx + r cos(ωt + φ), y = cy + r sin(ωt + φ).
    Circle {
        /// Centre (m).
        center: [f64; 2],
        /// m.
        radius: f64,
        /// rad/s (> 0 counter-clockwise).
        omega: f64,
        /// rad.
        #[serde(default)]
        phase: f64,
    },
    /// x = (r0 + g t) cos(ωt), y = (r0 + g t) sin(ωt) (paper eq. 36–37).
    Spiral {
        /// Initial radius (m).
        r0: f64,
        /// Radius growth rate (m/s).
        growth: f64,
        /// rad/s.
        omega: f64,
    },
    /// x = cx + ax cos(ωx t), y = cy + ay sin(ωy t): the paper's figure-eight with ωy = 2ωx.
    Lissajous {
        /// Centre (m).
        center: [f64; 2],
        /// (ax, ay) (m).
        amplitude: [f64; 2],
        /// (ωx, ωy) (rad/s).
        omega: [f64; 2],
    },
    /// A straight line from `start` along `heading` at `speed`, stepping to `speed_after` at
    /// `step_time` (the position stays continuous; the speed steps).
    Line {
        /// Start point (m).
        start: [f64; 2],
        /// rad.
        heading: f64,
        /// m/s.
        speed: f64,
        /// m/s after `step_time`; absent: `speed` throughout.
        #[serde(default)]
        speed_after: Option<f64>,
        /// s.
        #[serde(default)]
        step_time: f64,
    },
    /// Your own path: points, inline or from a CSV file, timed or timed by a speed profile,
    /// smoothed by a quintic B-spline ([`WaypointSpline`]).
    Waypoints(WaypointsSpec),
}

impl TrajectorySpec {
    /// The key of `[trajectory]` (its table) that does not deserialize, with its value and
    /// what was expected: serde reports an error inside a tagged enum at the table only
    /// (`invalid length 1, expected an array of length 2`), without the key.
    pub fn locate_error(table: &toml::Table) -> Option<ParamError> {
        let pairs: &[(&str, &str)] = match table.get("type").and_then(|t| t.as_str())? {
            "circle" => &[("center", "[x, y] (m)")],
            "lissajous" => &[
                ("center", "[x, y] (m)"),
                ("amplitude", "[ax, ay] (m)"),
                ("omega", "[ωx, ωy] (rad/s)"),
            ],
            "line" => &[("start", "[x, y] (m)")],
            _ => return None,
        };
        pairs.iter().find_map(|&(key, meaning)| {
            let value = table.get(key)?;
            let pair = value
                .as_array()
                .is_some_and(|a| a.len() == 2 && a.iter().all(|v| v.is_float() || v.is_integer()));
            (!pair).then(|| {
                ParamError::new(
                    key,
                    format!(
                        "got {}, expected two numbers {}",
                        crate::input::shorten(&value.to_string(), 80),
                        meaning
                    ),
                )
            })
        })
    }

    /// Checks the values; keys relative to `[trajectory]`.
    pub fn validate(&self) -> Result<(), ParamError> {
        use param::{finite, non_negative, positive};
        match self {
            TrajectorySpec::Circle {
                center,
                radius,
                omega,
                phase,
            } => {
                finite("center", center[0])?;
                finite("center", center[1])?;
                positive("radius", *radius, "(m)")?;
                finite("omega", *omega)?;
                if *omega == 0.0 {
                    return Err(ParamError::new(
                        "omega",
                        "got 0, expected a non-zero angular rate (rad/s)",
                    ));
                }
                finite("phase", *phase)?;
            }
            TrajectorySpec::Spiral { r0, growth, omega } => {
                positive("r0", *r0, "(m)")?;
                non_negative("growth", *growth, "(m/s)")?;
                positive("omega", *omega, "(rad/s)")?;
            }
            TrajectorySpec::Lissajous {
                center,
                amplitude,
                omega,
            } => {
                for j in 0..2 {
                    finite("center", center[j])?;
                    positive("amplitude", amplitude[j], "(m)")?;
                    positive("omega", omega[j], "(rad/s)")?;
                }
            }
            TrajectorySpec::Line {
                start,
                heading,
                speed,
                speed_after,
                step_time,
            } => {
                finite("start", start[0])?;
                finite("start", start[1])?;
                finite("heading", *heading)?;
                positive("speed", *speed, "(m/s)")?;
                if let Some(v) = speed_after {
                    positive("speed_after", *v, "(m/s)")?;
                }
                non_negative("step_time", *step_time, "(s)")?;
            }
            TrajectorySpec::Waypoints(w) => w.validate()?,
        }
        Ok(())
    }
}

/// The reference at one instant.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Reference {
    /// m.
    pub x: f64,
    /// m.
    pub y: f64,
    /// Heading (rad), continuous in time (not wrapped).
    pub theta: f64,
    /// m/s.
    pub v: f64,
    /// rad/s.
    pub omega: f64,
    /// m/s².
    pub v_dot: f64,
    /// rad/s².
    pub omega_dot: f64,
}

/// A reference trajectory.
#[derive(Debug, Clone)]
pub struct Trajectory {
    spec: TrajectorySpec,
    /// The smoothed path of `waypoints`, made once.
    spline: Option<std::sync::Arc<WaypointSpline>>,
}

/// Position and its first three time derivatives, each (x, y).
type Jet = [[f64; 2]; 4];

impl Trajectory {
    /// The trajectory of a scene.
    pub fn new(spec: &TrajectorySpec) -> Self {
        let spline = match spec {
            TrajectorySpec::Waypoints(w) => Some(std::sync::Arc::new(WaypointSpline::new(w))),
            _ => None,
        };
        Trajectory {
            spec: spec.clone(),
            spline,
        }
    }

    fn jet(&self, t: f64) -> Jet {
        match self.spec {
            TrajectorySpec::Circle {
                center,
                radius,
                omega,
                phase,
            } => {
                let a = omega * t + phase;
                let (s, c) = a.sin_cos();
                let r = radius;
                let w = omega;
                [
                    [center[0] + r * c, center[1] + r * s],
                    [-r * w * s, r * w * c],
                    [-r * w * w * c, -r * w * w * s],
                    [r * w * w * w * s, -r * w * w * w * c],
                ]
            }
            TrajectorySpec::Spiral { r0, growth, omega } => {
                // x = ρ cos(ωt), y = ρ sin(ωt), ρ = r0 + g t, ρ' = g, ρ'' = 0.
                let rho = r0 + growth * t;
                let g = growth;
                let w = omega;
                let (s, c) = (w * t).sin_cos();
                [
                    [rho * c, rho * s],
                    [g * c - rho * w * s, g * s + rho * w * c],
                    [
                        -2.0 * g * w * s - rho * w * w * c,
                        2.0 * g * w * c - rho * w * w * s,
                    ],
                    [
                        -3.0 * g * w * w * c + rho * w * w * w * s,
                        -3.0 * g * w * w * s - rho * w * w * w * c,
                    ],
                ]
            }
            TrajectorySpec::Lissajous {
                center,
                amplitude,
                omega,
            } => {
                let [ax, ay] = amplitude;
                let [wx, wy] = omega;
                let (sx, cx) = (wx * t).sin_cos();
                let (sy, cy) = (wy * t).sin_cos();
                [
                    [center[0] + ax * cx, center[1] + ay * sy],
                    [-ax * wx * sx, ay * wy * cy],
                    [-ax * wx * wx * cx, -ay * wy * wy * sy],
                    [ax * wx * wx * wx * sx, -ay * wy * wy * wy * cy],
                ]
            }
            TrajectorySpec::Line {
                start,
                heading,
                speed,
                speed_after,
                step_time,
            } => {
                let (s, c) = heading.sin_cos();
                let (distance, v) = match speed_after {
                    Some(after) if t > step_time => {
                        (speed * step_time + after * (t - step_time), after)
                    }
                    _ => (speed * t, speed),
                };
                [
                    [start[0] + distance * c, start[1] + distance * s],
                    [v * c, v * s],
                    [0.0, 0.0],
                    [0.0, 0.0],
                ]
            }
            TrajectorySpec::Waypoints(_) => self
                .spline
                .as_ref()
                .map_or([[0.0; 2]; 4], |spline| spline.jet(t)),
        }
    }

    /// The reference at time t. `previous_theta` (the heading at the previous call, if any)
    /// keeps θ_r continuous across ±π.
    pub fn sample(&self, t: f64, previous_theta: Option<f64>) -> Reference {
        let [p, d1, d2, d3] = self.jet(t);
        let v = d1[0].hypot(d1[1]);
        let mut theta = d1[1].atan2(d1[0]);
        if let Some(prev) = previous_theta {
            // At rest (the end of a path) the heading is held: below 1e-9 m/s the direction of
            // ṗ is rounding noise.
            theta = if v > 1e-9 {
                prev + wrap_angle(theta - prev)
            } else {
                prev
            };
        }
        let (omega, v_dot, omega_dot) = if v > 1e-9 {
            let cross12 = d1[0] * d2[1] - d1[1] * d2[0];
            let dot12 = d1[0] * d2[0] + d1[1] * d2[1];
            let cross13 = d1[0] * d3[1] - d1[1] * d3[0];
            let omega = cross12 / (v * v);
            let v_dot = dot12 / v;
            (omega, v_dot, cross13 / (v * v) - 2.0 * omega * v_dot / v)
        } else {
            (0.0, 0.0, 0.0)
        };
        Reference {
            x: p[0],
            y: p[1],
            theta,
            v,
            omega,
            v_dot,
            omega_dot,
        }
    }

    /// Points along the path from t = 0 to `duration`, for drawing.
    pub fn polyline(&self, duration: f64, points: usize) -> Vec<[f64; 2]> {
        let n = points.max(2);
        (0..n)
            .map(|i| {
                let p = self.jet(duration * i as f64 / (n - 1) as f64)[0];
                [p[0], p[1]]
            })
            .collect()
    }
}

/// Wraps an angle to (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let mut a = a % std::f64::consts::TAU;
    if a > std::f64::consts::PI {
        a -= std::f64::consts::TAU;
    } else if a <= -std::f64::consts::PI {
        a += std::f64::consts::TAU;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pair_of_the_wrong_length_names_its_key_value_and_expectation() {
        let scene = |trajectory: &str| {
            crate::scene::Scene::from_str_with_overrides(
                &format!("duration = 1.0\n[trajectory]\n{trajectory}\n"),
                std::path::Path::new("s.toml"),
                &[],
            )
            .map(|_| ())
            .map_err(|e| e.to_string())
        };
        for (trajectory, must) in [
            (
                "type = \"lissajous\"\ncenter = [0.0, 0.0]\namplitude = [1.0]\nomega = [0.1, 0.2]",
                "s.toml: line 5: trajectory.amplitude: got [1.0], expected two numbers [ax, ay] (m)",
            ),
            (
                "type = \"lissajous\"\ncenter = [0.0, 0.0]\namplitude = [1.0, 2.0]\nomega = [0.1, 0.2, 0.3]",
                "trajectory.omega: got [0.1, 0.2, 0.3], expected two numbers [ωx, ωy] (rad/s)",
            ),
            (
                "type = \"circle\"\ncenter = 5\nradius = 1.0\nomega = 0.1",
                "trajectory.center: got 5, expected two numbers [x, y] (m)",
            ),
        ] {
            let e = scene(trajectory).unwrap_err();
            assert!(e.contains(must), "{e}");
        }
        assert!(
            scene("type = \"lissajous\"\ncenter = [0.0, 0.0]\namplitude = [1.0, 2.0]\nomega = [0.1, 0.2]")
                .is_ok()
        );
    }

    fn check_derivatives(spec: TrajectorySpec) {
        let traj = Trajectory::new(&spec);
        let h = 1e-5;
        for &t in &[0.3, 7.0, 41.0] {
            let r = traj.sample(t, None);
            let rp = traj.sample(t + h, Some(r.theta));
            let rm = traj.sample(t - h, Some(r.theta));
            let fd = |a: f64, b: f64| (a - b) / (2.0 * h);
            assert!((fd(rp.x, rm.x) - r.v * r.theta.cos()).abs() < 1e-6);
            assert!((fd(rp.y, rm.y) - r.v * r.theta.sin()).abs() < 1e-6);
            assert!((fd(rp.theta, rm.theta) - r.omega).abs() < 1e-6);
            assert!((fd(rp.v, rm.v) - r.v_dot).abs() < 1e-6);
            assert!((fd(rp.omega, rm.omega) - r.omega_dot).abs() < 1e-5);
        }
    }

    #[test]
    fn analytic_derivatives_match_finite_differences() {
        check_derivatives(TrajectorySpec::Circle {
            center: [0.0, 0.0],
            radius: 10.0,
            omega: 0.1,
            phase: 0.0,
        });
        check_derivatives(TrajectorySpec::Spiral {
            r0: 1.5,
            growth: 0.05,
            omega: 0.1,
        });
        check_derivatives(TrajectorySpec::Lissajous {
            center: [1.0, 0.0],
            amplitude: [10.0, 5.0],
            // The paper writes 3.14, not π (docs/design.md#item-8).
            omega: [0.059_809_523_809_523_81, 0.119_619_047_619_047_62],
        });
    }

    #[test]
    fn circle_reference_speed_is_radius_times_omega() {
        let traj = Trajectory::new(&TrajectorySpec::Circle {
            center: [0.0, 0.0],
            radius: 10.0,
            omega: 0.1,
            phase: 0.0,
        });
        let r = traj.sample(3.0, None);
        assert!((r.v - 1.0).abs() < 1e-12);
        assert!((r.omega - 0.1).abs() < 1e-12);
        assert!(r.v_dot.abs() < 1e-12 && r.omega_dot.abs() < 1e-12);
    }
}
