//! The steady state of the initial motion under a tyre law: the slip at which the tyres carry
//! the forces the initial (u, ω) needs, so that a run starting in a turn starts with its tyres
//! deflected and has no start-up transient (the physics and the twin start from it alike).

use nalgebra::{Matrix3, Vector2, Vector3, Vector5};

use super::Params;
use crate::initial::InitialSlip;
use crate::robot::in_body_frame;
use crate::setup::RunSetup;
use crate::tyre::TyreLaw;

/// Newton iterations of the steady-state solve, at most.
const ITERATIONS: usize = 50;

/// The slip of the steady state at the start of `setup`: none for rigid tyres (they roll
/// without slip below μ_s N), and none where no steady state exists (the initial motion needs
/// more than the friction gives).
///
/// Unknowns (w, s_R, s_L): the lateral slip and each wheel's s_x = R γ̇_i − u_i at the given
/// (u, ω). The tyre forces F_i = N_i g(σ_i), σ_i = (−s_i, w)/V_i, must balance the
/// velocity-product forces of the planar body (its accelerations u̇ = ẇ = ṙ = 0):
///
/// ```text
/// f_u + F_xR + F_xL = 0,   f_w + F_yR + F_yL = 0,   f_r + a (F_xR − F_xL) = 0,
/// ```
///
/// the loads N_i those of the steady acceleration (a_x, a_y) = (−ω (w + d ω), ω u); the wheel
/// torques are whatever holds the spin (τ_i = R F_xi).
pub fn initial_slip(setup: &RunSetup) -> InitialSlip {
    let Some(law) = setup.tyre else {
        return InitialSlip::default();
    };
    let initial = &setup.initial;
    let (pull, _) = setup
        .ground
        .terrain()
        .gravity_at(initial.x, initial.y, initial.theta);
    let params = Params {
        plane_gravity: pull,
        ..Params::new(setup.model)
    };
    let friction = [0, 1].map(|i| {
        let y = params.wheel_y(i);
        let (s, c) = initial.theta.sin_cos();
        (setup.ground.friction()).friction_at(initial.x - s * y, initial.y + c * y)
    });
    let gravity_along = in_body_frame(pull, initial.theta);
    let (u, r, d) = (initial.v, initial.omega, params.com_offset);
    // The tyre forces at (w, s_R, s_L).
    let tyres = |x: &Vector3<f64>| {
        let loads = (setup.loads).at_on_slope(-r * (x[0] + d * r), r * u, gravity_along);
        [0, 1].map(|i| {
            let ground = u - r * params.wheel_y(i);
            let rolling = ground + x[1 + i];
            let sigma = Vector2::new(-x[1 + i], x[0]) / law.reference_speed(rolling, ground);
            law.force_per_load(sigma, friction[i]) * loads[i]
        })
    };
    let residual = |x: &Vector3<f64>| {
        let mut force = Vector3::zeros();
        for (i, f) in tyres(x).iter().enumerate() {
            force += Vector3::new(f.x, f.y, -params.wheel_y(i) * f.x);
        }
        let spin = [0, 1].map(|i| (u - r * params.wheel_y(i) + x[1 + i]) / params.wheel_radius);
        let v = Vector5::new(u, x[0], r, spin[0], spin[1]);
        let free = params.free_forces(initial.theta, &v, [0.0, 0.0]);
        Vector3::new(free[0], free[1], free[2]) + force
    };
    match solve(residual, setup.loads.mass * 9.81, &law) {
        Some(x) => InitialSlip {
            lateral: x[0],
            wheel: [x[1], x[2]],
            forces: tyres(&x).map(|f| [f.x, f.y]),
        },
        None => InitialSlip::default(),
    }
}

/// The root of `residual` from 0 by Newton's method with backtracking, to 1e-9 of `scale`
/// (N), or `None`.
fn solve(
    residual: impl Fn(&Vector3<f64>) -> Vector3<f64>,
    scale: f64,
    law: &TyreLaw,
) -> Option<Vector3<f64>> {
    let mut x = Vector3::zeros();
    let mut r = residual(&x);
    let tolerance = 1e-9 * scale;
    let step = 1e-7 * law.min_speed;
    for _ in 0..ITERATIONS {
        if r.norm() <= tolerance {
            return Some(x);
        }
        let mut jacobian = Matrix3::zeros();
        for k in 0..3 {
            let mut e = Vector3::zeros();
            e[k] = step;
            jacobian.set_column(
                k,
                &((residual(&(x + e)) - residual(&(x - e))) / (2.0 * step)),
            );
        }
        let delta = -(jacobian.try_inverse()? * r);
        let mut t = 1.0;
        loop {
            let trial = x + delta * t;
            let r_trial = residual(&trial);
            if r_trial.norm() < r.norm() {
                (x, r) = (trial, r_trial);
                break;
            }
            t *= 0.5;
            if t < 1e-6 {
                return None;
            }
        }
    }
    (r.norm() <= tolerance).then_some(x)
}
