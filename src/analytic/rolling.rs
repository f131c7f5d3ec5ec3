//! The rolling (no-slip) model: paper eq. (17) corrected (docs/design.md, items 1–3), with the
//! wheels' inertia and the COM offset:
//!
//!   (m + 2I_w/R²) u̇ = (τ_R + τ_L)/R + m d r²
//!   (I_c + m d² + 2I_w a²/R²) ṙ = a(τ_R − τ_L)/R − m d u r
//!
//! with w = 0 and γ̇_i = (u ∓ a r)/R (− for the left wheel at y = +a).

use nalgebra::Vector5;

use super::{Params, State};

/// Wheel spin rates that roll without slip at (u, r): `[right, left]`.
pub fn rolling_spin(p: &Params, u: f64, r: f64) -> [f64; 2] {
    [
        (u + p.half_track * r) / p.wheel_radius,
        (u - p.half_track * r) / p.wheel_radius,
    ]
}

/// (u̇, ṙ) of the rolling model.
pub fn acceleration(p: &Params, u: f64, r: f64, torque: [f64; 2]) -> (f64, f64) {
    let (m, d, rr, a, iw) = (
        p.mass,
        p.com_offset,
        p.wheel_radius,
        p.half_track,
        p.wheel_inertia,
    );
    let m_eff = m + 2.0 * iw / (rr * rr);
    let i_eff = p.yaw_inertia_com + m * d * d + 2.0 * iw * a * a / (rr * rr);
    (
        ((torque[0] + torque[1]) / rr + m * d * r * r) / m_eff,
        (a * (torque[0] - torque[1]) / rr - m * d * u * r) / i_eff,
    )
}

/// One step of the rolling model (semi-implicit Euler: velocities first, then the pose with
/// the new velocities — the same scheme as [`super::slip`]).
pub fn step(p: &Params, state: &State, torque: [f64; 2], dt: f64) -> State {
    let (du, dr) = acceleration(p, state.u(), state.r(), torque);
    let u = state.u() + du * dt;
    let r = state.r() + dr * dt;
    let spin = rolling_spin(p, u, r);
    let mut next = State {
        velocity: Vector5::new(u, 0.0, r, spin[0], spin[1]),
        ..*state
    };
    next.advance_pose(dt);
    next
}
