//! The velocity loop: (v_d, ω_d) and their derivatives → traction force F₁ and yaw moment τ₂,
//! then the torque split onto the two wheels.

use serde::{Deserialize, Serialize};

use super::backstepping::VelocityCommand;
use super::fractional::GrunwaldLetnikov;
use crate::param::{self, ParamError};

/// Which velocity-loop law turns (v_d, ω_d) into (F₁, τ₂) (`controller.velocity_law`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VelocityLaw {
    /// The paper's law (sec. 3.2): computed torque with proportional feedback,
    /// F₁ = m v̇_d + k_a E_v, τ₂ = I ω̇_d + k_b E_ω (docs/design.md#item-5: no sliding surface).
    Paper,
    /// A true sliding-mode law: surface s = E + λ∫E, switching gain with a boundary layer.
    Smc,
    /// The paper's baseline, fractional-order PID (Podlubny's PI^λD^μ) on the velocity errors:
    /// F₁ = m v̇_d + K_p E_v + K_i I^λ E_v + K_d D^μ E_v, likewise τ₂ (Grünwald–Letnikov,
    /// [`super::fractional`]). The paper gives no parameters; ours are in [`FopidGains`].
    Fopid,
}

/// Gains of the `paper` law (keys `controller.k_a`, `k_b`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PaperGains {
    /// Gain on E_v (N per m/s).
    pub k_a: f64,
    /// Gain on E_ω (N·m per rad/s).
    pub k_b: f64,
}

impl Default for PaperGains {
    fn default() -> Self {
        PaperGains {
            k_a: 50.0,
            k_b: 1.5,
        }
    }
}

/// Parameters of the `smc` law (keys `controller.smc_lambda`, `smc_gain_v`, `smc_gain_omega`,
/// `smc_boundary`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SmcGains {
    /// Surface slope λ (1/s) for both loops.
    pub smc_lambda: f64,
    /// Switching gain of the v loop (N): above the bound of the unmodelled force.
    pub smc_gain_v: f64,
    /// Switching gain of the ω loop (N·m).
    pub smc_gain_omega: f64,
    /// Boundary-layer width φ (in units of the surface: m/s and rad/s), against chattering.
    pub smc_boundary: f64,
    /// Anti-windup: hold the integral of E while the torques are limited (conditional
    /// integration), so that a long saturation (a traction limit on ice) does not wind the
    /// surface up into an overshoot once it ends.
    pub smc_anti_windup: bool,
}

impl Default for SmcGains {
    fn default() -> Self {
        SmcGains {
            smc_lambda: 5.0,
            smc_gain_v: 5.0,
            smc_gain_omega: 0.5,
            smc_boundary: 0.05,
            smc_anti_windup: true,
        }
    }
}

impl PaperGains {
    /// Each gain finite and ≥ 0.
    pub fn validate(&self) -> Result<(), ParamError> {
        param::non_negative("k_a", self.k_a, "(gain)")?;
        param::non_negative("k_b", self.k_b, "(gain)")
    }
}

impl SmcGains {
    /// Gains finite and ≥ 0, the boundary layer > 0.
    pub fn validate(&self) -> Result<(), ParamError> {
        param::non_negative("smc_lambda", self.smc_lambda, "(gain)")?;
        param::non_negative("smc_gain_v", self.smc_gain_v, "(gain)")?;
        param::non_negative("smc_gain_omega", self.smc_gain_omega, "(gain)")?;
        param::positive("smc_boundary", self.smc_boundary, "")
    }
}

/// Parameters of the `fopid` law (keys `controller.fopid_*`). Of our choosing (the paper
/// gives none): K_p as the paper law's k_a, k_b; K_i = K_p/2 per s^λ and K_d = K_p/100
/// s^μ; half orders; one second of memory. On the paper circle they converge like the paper
/// law (tested).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FopidGains {
    /// Proportional gain on E_v (N per m/s).
    pub fopid_kp_v: f64,
    /// Integral gain on E_v (N per m/s per s^λ).
    pub fopid_ki_v: f64,
    /// Derivative gain on E_v (N per m/s per s^−μ).
    pub fopid_kd_v: f64,
    /// Proportional gain on E_ω (N·m per rad/s).
    pub fopid_kp_omega: f64,
    /// Integral gain on E_ω.
    pub fopid_ki_omega: f64,
    /// Derivative gain on E_ω.
    pub fopid_kd_omega: f64,
    /// Order λ of the integral, in (0, 2).
    pub fopid_lambda: f64,
    /// Order μ of the derivative, in (0, 2).
    pub fopid_mu: f64,
    /// Memory of the fractional operators (s): the Grünwald–Letnikov sums reach this far back.
    pub fopid_memory: f64,
}

impl Default for FopidGains {
    fn default() -> Self {
        FopidGains {
            fopid_kp_v: 50.0,
            fopid_ki_v: 25.0,
            fopid_kd_v: 0.5,
            fopid_kp_omega: 1.5,
            fopid_ki_omega: 0.75,
            fopid_kd_omega: 0.015,
            fopid_lambda: 0.5,
            fopid_mu: 0.5,
            fopid_memory: 1.0,
        }
    }
}

impl FopidGains {
    /// Gains finite and ≥ 0, orders in (0, 2), memory > 0 and at most 60 s.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (key, v) in [
            ("fopid_kp_v", self.fopid_kp_v),
            ("fopid_ki_v", self.fopid_ki_v),
            ("fopid_kd_v", self.fopid_kd_v),
            ("fopid_kp_omega", self.fopid_kp_omega),
            ("fopid_ki_omega", self.fopid_ki_omega),
            ("fopid_kd_omega", self.fopid_kd_omega),
        ] {
            param::non_negative(key, v, "(gain)")?;
        }
        for (key, v) in [
            ("fopid_lambda", self.fopid_lambda),
            ("fopid_mu", self.fopid_mu),
        ] {
            if !(v > 0.0 && v < 2.0) {
                return Err(ParamError::new(
                    key,
                    format!("is {v}, expected a fractional order in (0, 2)"),
                ));
            }
        }
        if !(self.fopid_memory > 0.0 && self.fopid_memory <= 60.0) {
            return Err(ParamError::new(
                "fopid_memory",
                format!("is {}, expected a memory in (0, 60] s", self.fopid_memory),
            ));
        }
        Ok(())
    }
}

/// The fractional operators of the `fopid` law, per loop: I^λ and D^μ of E_v and of E_ω.
#[derive(Debug, Clone)]
struct FopidState {
    integral: [GrunwaldLetnikov; 2],
    derivative: [GrunwaldLetnikov; 2],
}

/// Plant parameters the velocity loop uses, all from the [`crate::robot::RobotModel`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plant {
    /// Translational inertia m + 2 I_w / R² (kg) (eq. 17 corrected, wheel inertia included).
    pub effective_mass: f64,
    /// Yaw inertia about Q, I_Q + 2 I_w a² / R² (kg·m²).
    pub effective_yaw_inertia: f64,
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

/// The velocity loop of one run: its law, gains and the sliding surfaces' integrals.
#[derive(Debug, Clone)]
pub struct VelocityLoop {
    law: VelocityLaw,
    paper: PaperGains,
    smc: SmcGains,
    fopid: FopidGains,
    /// Built at the first update, when the control period is known.
    fopid_state: Option<FopidState>,
    /// ∫E_v dt (m), for `smc`.
    integral_v: f64,
    /// ∫E_ω dt (rad), for `smc`.
    integral_omega: f64,
    /// Whether the torques of the last update were limited (for the anti-windup).
    saturated: bool,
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
    /// The loop of a law with its gains (the other laws' gains are kept but unused).
    pub fn new(law: VelocityLaw, paper: PaperGains, smc: SmcGains, fopid: FopidGains) -> Self {
        VelocityLoop {
            law,
            paper,
            smc,
            fopid,
            fopid_state: None,
            integral_v: 0.0,
            integral_omega: 0.0,
            saturated: false,
        }
    }

    /// Tells the loop whether the torques it asked for at the last update were limited
    /// (the limiter's bounds, or the motors'): `smc` then holds its integral.
    pub fn set_saturated(&mut self, saturated: bool) {
        self.saturated = saturated;
    }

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
        let (force, moment) = match self.law {
            // Eq. (28)–(29).
            VelocityLaw::Paper => (
                plant.effective_mass * command.v_dot + self.paper.k_a * e_v,
                plant.effective_yaw_inertia * command.omega_dot + self.paper.k_b * e_omega,
            ),
            // s = E + λ ∫E; F₁ = m (v̇_d + λ E_v) + K_v sat(s_v/φ), likewise τ₂. With K above
            // the bound of the unmodelled force (per unit inertia), s reaches the boundary
            // layer |s| ≤ φ in finite time; sat(·) instead of sign(·) avoids chattering.
            VelocityLaw::Smc => {
                let SmcGains {
                    smc_lambda: lambda,
                    smc_gain_v: gain_v,
                    smc_gain_omega: gain_omega,
                    smc_boundary: boundary,
                    smc_anti_windup: anti_windup,
                } = self.smc;
                if !(anti_windup && self.saturated) {
                    self.integral_v += e_v * dt;
                    self.integral_omega += e_omega * dt;
                }
                let s_v = e_v + lambda * self.integral_v;
                let s_w = e_omega + lambda * self.integral_omega;
                (
                    plant.effective_mass * (command.v_dot + lambda * e_v)
                        + gain_v * sat(s_v / boundary),
                    plant.effective_yaw_inertia * (command.omega_dot + lambda * e_omega)
                        + gain_omega * sat(s_w / boundary),
                )
            }
            VelocityLaw::Fopid => {
                let g = self.fopid;
                let state = self.fopid_state.get_or_insert_with(|| {
                    let op = |order| GrunwaldLetnikov::new(order, dt, g.fopid_memory);
                    FopidState {
                        integral: [op(-g.fopid_lambda), op(-g.fopid_lambda)],
                        derivative: [op(g.fopid_mu), op(g.fopid_mu)],
                    }
                });
                let [iv, iw] = &mut state.integral;
                let [dv, dw] = &mut state.derivative;
                (
                    plant.effective_mass * command.v_dot
                        + g.fopid_kp_v * e_v
                        + g.fopid_ki_v * iv.push(e_v)
                        + g.fopid_kd_v * dv.push(e_v),
                    plant.effective_yaw_inertia * command.omega_dot
                        + g.fopid_kp_omega * e_omega
                        + g.fopid_ki_omega * iw.push(e_omega)
                        + g.fopid_kd_omega * dw.push(e_omega),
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

/// The torque split, eq. (30) corrected (docs/design.md#item-3) to agree with eq. (2)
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
            effective_mass: 10.0,
            effective_yaw_inertia: 0.2,
            wheel_radius: 0.0635,
            half_track: 0.1,
            mass_times_com_offset: 0.0,
        };
        let [tr, tl] = split_torque(&p, 12.0, -0.7);
        assert!(((tr + tl) / p.wheel_radius - 12.0).abs() < 1e-12);
        assert!((p.half_track * (tr - tl) / p.wheel_radius + 0.7).abs() < 1e-12);
    }
    /// The v loop on a point mass m v̇ = F₁ + d(t) with a bounded unmodelled force
    /// d = D sin(3t), D = 3 N below the switching gain K_v = 5 N: returns the largest |E_v| and
    /// |s_v| = |E_v + λ∫E_v| after the first 2 s.
    fn disturbed(law: VelocityLaw) -> (f64, f64) {
        let plant = point_mass();
        let smc = SmcGains::default();
        let mut control = VelocityLoop::new(law, PaperGains::default(), smc, FopidGains::default());
        let command = VelocityCommand {
            v: 1.0,
            omega: 0.0,
            v_dot: 0.0,
            omega_dot: 0.0,
        };
        let (dt, mut v, mut integral) = (1e-4, 0.9, 0.0);
        let (mut max_e, mut max_s) = (0.0f64, 0.0f64);
        for k in 0..100_000 {
            let t = k as f64 * dt;
            let effort = control.update(&plant, &command, v, 0.0, dt);
            integral += effort.e_v * dt;
            if t > 2.0 {
                max_e = max_e.max(effort.e_v.abs());
                max_s = max_s.max((effort.e_v + smc.smc_lambda * integral).abs());
            }
            let d = 3.0 * (3.0 * t).sin();
            v += (effort.force + d) / plant.effective_mass * dt;
        }
        (max_e, max_s)
    }

    /// A 10 kg point mass with its COM on the axle.
    fn point_mass() -> Plant {
        Plant {
            effective_mass: 10.0,
            effective_yaw_inertia: 0.5,
            wheel_radius: 0.1,
            half_track: 0.2,
            mass_times_com_offset: 0.0,
        }
    }

    /// A speed step 0 → 1 m/s on a point mass whose force is limited to 2 N (a traction limit)
    /// for the 5 s it takes: returns the overshoot of v over 1 m/s afterwards.
    fn overshoot_after_saturation(anti_windup: bool) -> f64 {
        let plant = point_mass();
        let smc = SmcGains {
            smc_anti_windup: anti_windup,
            ..SmcGains::default()
        };
        let mut control = VelocityLoop::new(
            VelocityLaw::Smc,
            PaperGains::default(),
            smc,
            FopidGains::default(),
        );
        let command = VelocityCommand {
            v: 1.0,
            omega: 0.0,
            v_dot: 0.0,
            omega_dot: 0.0,
        };
        let (dt, mut v, mut peak) = (1e-3, 0.0, 0.0f64);
        for _ in 0..20_000 {
            let effort = control.update(&plant, &command, v, 0.0, dt);
            let force = effort.force.clamp(-2.0, 2.0);
            control.set_saturated(force != effort.force);
            v += force / plant.effective_mass * dt;
            peak = peak.max(v);
        }
        peak - 1.0
    }

    #[test]
    fn anti_windup_stops_a_long_saturation_from_overshooting() {
        let (with, without) = (
            overshoot_after_saturation(true),
            overshoot_after_saturation(false),
        );
        println!(
            "overshoot after 5 s of saturation: {with:.4} m/s with anti-windup, {without:.4} without"
        );
        assert!(
            with < 0.01 && without > 0.05,
            "overshoot: {with:.4} m/s with anti-windup, {without:.4} m/s without"
        );
    }

    #[test]
    fn smc_keeps_its_surface_in_the_boundary_layer_under_a_bounded_disturbance() {
        let (smc_error, smc_surface) = disturbed(VelocityLaw::Smc);
        let (paper_error, _) = disturbed(VelocityLaw::Paper);
        let boundary = SmcGains::default().smc_boundary;
        println!(
            "max |E_v|: smc {smc_error:.5}, paper {paper_error:.5} m/s; max |s_v| smc {smc_surface:.5}"
        );
        assert!(
            smc_surface <= boundary,
            "|s_v| reached {smc_surface:.4} m/s, boundary layer {boundary}"
        );
        // The paper law's proportional feedback leaves ≈ D / k_a = 0.06 m/s (less the mass's
        // filtering at 3 rad/s).
        assert!(
            paper_error > 2.0 * smc_error && paper_error > 0.03,
            "max |E_v|: paper {paper_error:.4}, smc {smc_error:.4} m/s"
        );
    }
}
