//! Driving up slopes: where traction runs out, against the closed form of the robot's statics.

mod common;

use common::simulate;
use twmr_sim::sample::Status;

/// Driving straight up an incline α at constant speed, the wheels must push m g sin α; the
/// frictionless caster gives none, and the slope's pull at the COM height h moves load off the
/// wheels onto the caster (moments about its contact, L behind the axle, the COM d behind):
///
/// ```text
/// N_R + N_L = m g (s₀ cos α − (h/L) sin α),   s₀ = (L − d)/L,
/// ```
///
/// so the wheels hold while μ (N_R + N_L) ≥ m g sin α: tan α* = μ s₀ / (1 + μ h/L), 12.08°,
/// 18.37° and 23.50° for μ = 0.3, 0.5, 0.7 on robots/twmr.urdf (s₀ = 0.802, h/L = 0.416).
/// Half a degree below, the wheels slip only while the start's transient lasts (measured 0.8,
/// 0.1 and 0.01 s of 8); half a degree above, they spin for good and the robot falls behind.
#[test]
fn the_climb_limit_is_the_closed_form_within_half_a_degree() {
    let scene = common::scene("scenes/slope_climb.toml", &[]);
    let loads = common::robot(&scene).load_model(9.81);
    let [right, left, caster] = loads.static_loads;
    let share = (right + left) / (right + left + caster);
    let lever = loads.com_height / -loads.caster_x;
    for mu in [0.3, 0.5, 0.7] {
        let limit = (mu * share / (1.0 + mu * lever)).atan().to_degrees();
        let climb = |angle: f64| {
            let (status, m) = simulate(
                "scenes/slope_climb.toml",
                &[
                    &format!("ground.mu={mu}"),
                    &format!("ground.slope.angle_deg={angle}"),
                ],
            );
            assert_eq!(status, Status::Completed, "μ = {mu}, {angle:.2}°");
            m
        };
        let below = climb(limit - 0.5);
        let above = climb(limit + 0.5);
        assert!(
            below.slip_time[0] < 2.0 && below.slip_time[1] < 2.0,
            "μ = {mu}, {:.2}° (limit {limit:.2}°): slipped {:.2?} s",
            limit - 0.5,
            below.slip_time
        );
        assert!(
            above.slip_time[0] > 6.0 && above.final_position_error > 1.0,
            "μ = {mu}, {:.2}° (limit {limit:.2}°): slipped {:.2?} s, {:.3} m behind",
            limit + 0.5,
            above.slip_time,
            above.final_position_error
        );
    }
}
