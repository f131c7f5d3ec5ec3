//! Driving up slopes: where traction runs out, against the closed form of the robot's statics.

mod common;

use common::simulate;
use twmr_sim::sample::Status;

/// The robot's statics on level ground that the slope's closed forms take: the wheels' share of
/// the weight s₀ = (L − d)/L and h/L (COM height over the caster contact's distance behind the
/// axle).
fn statics(file: &str) -> (f64, f64) {
    let loads = common::robot(&common::scene(file, &[])).load_model(9.81);
    let [right, left, caster] = loads.static_loads;
    let share = (right + left) / (right + left + caster);
    (share, loads.com_height / -loads.caster_x)
}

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
/// Half a degree below, the robot keeps up (measured: 0.2 mm, 10 cm and 25 cm behind, the
/// last two the SMC's switching gain short of m g sin α) and its wheels slip now and then at
/// the most (0.8, 0 and 1.8 s of 8); half a degree above, they spin for good and the robot
/// falls behind.
#[test]
fn the_climb_limit_is_the_closed_form_within_half_a_degree() {
    let (share, lever) = statics("scenes/slope_climb.toml");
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
            below.slip_time[0] < 4.0
                && below.slip_time[1] < 4.0
                && below.final_position_error < 0.5,
            "μ = {mu}, {:.2}° (limit {limit:.2}°): slipped {:.2?} s, {:.3} m behind",
            limit - 0.5,
            below.slip_time,
            below.final_position_error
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

/// The loads the analytic twin assumes on a slope are the measured ones: the slope's pull at the
/// COM height moves m h g sin α / L onto the caster (measured at 10° and 22°: wheels 35.92 N and
/// 29.42 N; the level-ground statics of g cos α, used before, gave 39.53 N and 37.21 N, +10 %
/// and +26 %).
#[test]
fn the_twin_carries_the_measured_loads_up_a_slope() {
    for angle in [10.0, 22.0] {
        let scene = common::scene(
            "scenes/slope_climb.toml",
            &[
                "analytic.enabled=true",
                &format!("ground.slope.angle_deg={angle}"),
            ],
        );
        let model = common::robot(&scene);
        let mut sim = twmr_sim::sim::Simulation::new(&scene, &model);
        let mut worst = 0.0f64;
        while let Some(s) = sim.step() {
            if s.t < 1.0 {
                continue;
            }
            let twin = s.analytic.expect("the twin runs").twin_normal;
            for (i, w) in s.measurement.wheels.iter().enumerate() {
                worst = worst.max((twin[i] / w.normal_force - 1.0).abs());
            }
        }
        // measured 0.34 % (10°), 0.37 % (22°) at the worst step after 1 s
        assert!(
            worst < 0.01,
            "{angle}°: the twin's loads {:.2} % off",
            100.0 * worst
        );
    }
}

/// While the robot settles on its contacts before t = 0, its wheels are braked on a slope, so it
/// starts where the scene (and the analytic twin) says: measured 1.1 µm from the start on 10°,
/// 0.11 mm on 22° (μ = 0.7, near where locked wheels still hold: the soft contacts creep); rolling
/// free, it was 3.1 cm downhill by then on 10°.
#[test]
fn nothing_rolls_down_a_slope_before_the_start() {
    for angle in [10.0, 22.0] {
        let scene = common::scene(
            "scenes/slope_climb.toml",
            &[&format!("ground.slope.angle_deg={angle}")],
        );
        let model = common::robot(&scene);
        let mut sim = twmr_sim::sim::Simulation::new(&scene, &model);
        let first = sim.step().expect("a first sample");
        let moved =
            (first.measurement.x - scene.initial.x).hypot(first.measurement.y - scene.initial.y);
        assert!(
            moved < 3e-4,
            "{angle}°: {moved:.6} m from the start at t = 0"
        );
    }
}

/// Standing on a 10° slope with a frictionless caster, the robot is held by its wheels' static
/// grip alone: the caster takes m h g sin α / L of their load, so they hold iff
/// μ ≥ μ* = tan α / (s₀ − (h/L) tan α) (0.242 on robots/twmr.urdf). At 1.2 μ* the wheels do not
/// slip at all (measured 0 s of 5, 0.4 mm off); at 0.8 μ* they spin and the robot slides down
/// (4.96 s, 3.5 m). (With the caster as grippy as the wheels, `slope_hold.toml` as shipped, the
/// robot holds just above tan α while its wheels spin.)
#[test]
fn a_robot_on_a_slope_holds_by_its_wheels_static_grip_iff_mu_exceeds_the_closed_form() {
    let (share, lever) = statics("scenes/slope_hold.toml");
    let tan = 10f64.to_radians().tan();
    let mu_star = tan / (share - lever * tan);
    let hold = |mu: f64| {
        let (status, m) = simulate(
            "scenes/slope_hold.toml",
            &["robot.caster_friction=0.0", &format!("ground.mu={mu}")],
        );
        assert_eq!(status, Status::Completed, "μ = {mu:.3}");
        m
    };
    let grips = hold(1.2 * mu_star);
    assert!(
        grips.slip_time == [0.0, 0.0] && grips.final_position_error < 5e-3,
        "μ = 1.2 μ* = {:.3}: slipped {:?} s, {:.4} m off",
        1.2 * mu_star,
        grips.slip_time,
        grips.final_position_error
    );
    let slides = hold(0.8 * mu_star);
    assert!(
        slides.slip_time[0] > 4.0 && slides.final_position_error > 1.0,
        "μ = 0.8 μ* = {:.3}: slipped {:?} s, {:.3} m off",
        0.8 * mu_star,
        slides.slip_time,
        slides.final_position_error
    );
}
