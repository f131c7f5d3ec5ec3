//! The tyre forces of one step, found implicitly: the force each wheel gets is the law's at the
//! slip the step ends with. The contact physics and the analytic models both step with it.
//!
//! With contact velocities v_i (wheel frame: forward, lateral) that the step would end with
//! under every other force, and the compliance K_ij by which an impulse at contact j changes
//! the velocity at contact i, the forces solve
//!
//! ```text
//! F_i = N_i g(σ_i),   σ_i = (v_i + dt Σ_j K_ij F_j) / V_i,
//! ```
//!
//! g the law's force per unit load ([`TyreLaw::force_per_load`]). An explicit force g(v/V)
//! would change the slip by N K dt ∂g/∂σ / V per step, ≈ 20 at a standing wheel (N = 35 N,
//! K ≈ 1.6 /kg, C = 15, V = 5 cm/s, dt = 1 ms): far beyond the 2 that explicit stepping stands.
//! Solved per wheel by Newton's method (backtracking on the residual), the wheels in turn
//! (Gauss–Seidel).

use nalgebra::{Matrix2, Vector2};

use super::TyreLaw;
use crate::ground::Friction;

/// One wheel's contact over the step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TyreContact {
    /// The contact point's velocity at the end of the step without tyre forces (m/s, wheel
    /// frame: forward, lateral).
    pub free_velocity: Vector2<f64>,
    /// The slip's reference speed V ([`TyreLaw::reference_speed`], m/s).
    pub reference_speed: f64,
    /// Normal load N (N); 0 for a wheel off the ground.
    pub normal: f64,
    /// The surface's friction under it.
    pub friction: Friction,
}

/// Gauss–Seidel sweeps over the two wheels, at most.
const SWEEPS: usize = 12;
/// Newton iterations per wheel and sweep, at most.
const NEWTON: usize = 20;

/// The forces (N, wheel frames) on two wheels over a step of `dt`; `compliance[i][j]` is
/// K_ij ((m/s)/(N·s), rows in wheel i's frame, columns in wheel j's).
pub fn tyre_forces(
    law: &TyreLaw,
    contacts: &[TyreContact; 2],
    compliance: &[[Matrix2<f64>; 2]; 2],
    dt: f64,
) -> [Vector2<f64>; 2] {
    let mut force = [Vector2::zeros(); 2];
    for _ in 0..SWEEPS {
        let mut change: f64 = 0.0;
        for i in 0..2 {
            let j = 1 - i;
            let c = &contacts[i];
            if c.normal <= 0.0 {
                force[i] = Vector2::zeros();
                continue;
            }
            // The velocity this wheel would end with under the other's force alone.
            let others = c.free_velocity + compliance[i][j] * force[j] * dt;
            let new = one_wheel(law, c, others, &compliance[i][i], dt, force[i]);
            change = change.max((new - force[i]).norm());
            force[i] = new;
        }
        let scale = contacts[0].normal.max(contacts[1].normal).max(1.0);
        if change <= 1e-10 * scale {
            break;
        }
    }
    force
}

/// Wheel i's force with the other's fixed: the root of h(F) = F − N g((v + dt K F)/V).
fn one_wheel(
    law: &TyreLaw,
    c: &TyreContact,
    v: Vector2<f64>,
    k: &Matrix2<f64>,
    dt: f64,
    start: Vector2<f64>,
) -> Vector2<f64> {
    let (n, speed) = (c.normal, c.reference_speed);
    let residual = |f: Vector2<f64>| {
        let sigma = (v + k * f * dt) / speed;
        f - law.force_per_load(sigma, c.friction) * n
    };
    let tolerance = 1e-9 * n.max(1.0);
    let mut f = start;
    let mut h = residual(f);
    for _ in 0..NEWTON {
        if h.norm() <= tolerance {
            return f;
        }
        // ∂h/∂F = I − (N dt / V) ∂g/∂σ K, ∂g/∂σ by central differences.
        let sigma = (v + k * f * dt) / speed;
        let step = 1e-7 * sigma.norm().max(1e-3);
        let mut dg = Matrix2::zeros();
        for axis in 0..2 {
            let mut e = Vector2::zeros();
            e[axis] = step;
            let diff = law.force_per_load(sigma + e, c.friction)
                - law.force_per_load(sigma - e, c.friction);
            dg.set_column(axis, &(diff / (2.0 * step)));
        }
        let jacobian = Matrix2::identity() - dg * k * (n * dt / speed);
        let Some(inverse) = jacobian.try_inverse() else {
            break;
        };
        let delta = -(inverse * h);
        // Backtrack until the residual falls.
        let mut t = 1.0;
        let mut accepted = false;
        for _ in 0..12 {
            let trial = f + delta * t;
            let h_trial = residual(trial);
            if h_trial.norm() < h.norm() {
                (f, h) = (trial, h_trial);
                accepted = true;
                break;
            }
            t *= 0.5;
        }
        if !accepted {
            break;
        }
    }
    if h.norm() <= 1e3 * tolerance {
        return f;
    }
    // No root (a force law with a jump, μ_k < μ_s, at the slip where it jumps): the law's
    // force at the free slip, cut to what stops the slip in the step, so that it never
    // reverses it.
    let explicit = law.force_per_load(v / speed, c.friction) * n;
    let reverses = -(v.dot(&(k * explicit)) * dt);
    if reverses > v.norm_squared() && reverses > 0.0 {
        explicit * (v.norm_squared() / reverses)
    } else {
        explicit
    }
}

#[cfg(test)]
mod tests {
    use super::super::Shape;
    use super::*;

    const DRY: Friction = Friction {
        mu_static: 0.7,
        mu_kinetic: 0.7,
    };

    fn brush() -> TyreLaw {
        TyreLaw {
            shape: Shape::Brush {
                longitudinal: 15.0,
                lateral: 15.0,
            },
            min_speed: 0.05,
        }
    }

    /// One wheel on a block of mass m: K = 1/m. Linear creep F = −(C N / V) v_end, with
    /// v_end = v + dt F / m, gives F = −C N v / (V (1 + C N dt / (m V))): the brush at a slip
    /// small enough that its cubic terms (ψ ≈ 1e-4 here) are below the tolerance.
    #[test]
    fn the_linear_creep_step_is_the_closed_form_implicit_euler_step() {
        let (m, n, speed, dt) = (10.0, 35.0, 0.05, 1e-3);
        let k = Matrix2::identity() / m;
        let none = Matrix2::zeros();
        let contact = TyreContact {
            free_velocity: Vector2::new(1e-6, -2e-6),
            reference_speed: speed,
            normal: n,
            friction: DRY,
        };
        let idle = TyreContact {
            normal: 0.0,
            ..contact
        };
        let f = tyre_forces(&brush(), &[contact, idle], &[[k, none], [none, k]], dt);
        let gain = 15.0 * n / speed;
        let closed = -contact.free_velocity * gain / (1.0 + gain * dt / m);
        assert!(
            (f[0] - closed).norm() < 1e-3 * closed.norm(),
            "{} {}",
            f[0],
            closed
        );
        assert_eq!(f[1], Vector2::zeros());
    }

    /// Two wheels on one block share its lateral velocity: the step's forces bring it to the
    /// creep velocity their sum implies, and a stiff law does not ring (the end velocity keeps
    /// the sign of the start's).
    #[test]
    fn two_wheels_on_one_body_neither_overshoot_nor_ring() {
        let (m, n, dt) = (10.0, 35.0, 1e-3);
        let k = Matrix2::identity() / m;
        let contact = TyreContact {
            // 2 mm/s: ψ ≈ 0.3, below saturation, where an explicit force would overshoot by
            // 2 N K dt C / V ≈ 2.1 (the end velocity of the wrong sign).
            free_velocity: Vector2::new(0.0, 0.002),
            reference_speed: 0.05,
            normal: n,
            friction: DRY,
        };
        let f = tyre_forces(&brush(), &[contact, contact], &[[k, k], [k, k]], dt);
        let end = contact.free_velocity + k * (f[0] + f[1]) * dt;
        assert!(end.y > 0.0 && end.y < contact.free_velocity.y, "{end}");
        // At the end velocity each force is the law's.
        let g = brush().force_per_load(end / 0.05, DRY) * n;
        assert!((f[0] - g).norm() < 1e-6 && (f[1] - g).norm() < 1e-6);
    }

    /// A sliding wheel whose slip the step would end (a block with its slip about to stop):
    /// the force stops it, it does not push it the other way.
    #[test]
    fn a_slip_that_ends_in_the_step_is_stopped_not_reversed() {
        let (m, n, dt) = (0.5, 100.0, 1e-3);
        let k = Matrix2::identity() / m;
        let none = Matrix2::zeros();
        let slow = TyreContact {
            free_velocity: Vector2::new(0.01, 0.0),
            reference_speed: 0.05,
            normal: n,
            friction: Friction {
                mu_static: 1.0,
                mu_kinetic: 0.8,
            },
        };
        let idle = TyreContact {
            normal: 0.0,
            ..slow
        };
        let f = tyre_forces(&brush(), &[slow, idle], &[[k, none], [none, k]], dt);
        let end = slow.free_velocity + k * f[0] * dt;
        assert!(end.x >= 0.0, "reversed to {end}");
        assert!(f[0].x < 0.0);
    }
}
