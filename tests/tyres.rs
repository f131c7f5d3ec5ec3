//! The tyre laws against their closed forms, in the contact physics and in the analytic twin:
//! the force–slip curve along the wheel, the lateral force across it in steady turns, and a
//! turn that starts in its steady state.

mod common;

use nalgebra::Vector2;
use twmr_sim::analytic::{AnalyticModels, AnalyticParams};
use twmr_sim::ground::Friction;
use twmr_sim::physics::World;
use twmr_sim::scene::Scene;
use twmr_sim::sim::Simulation;
use twmr_sim::tyre::TyreLaw;

const LAWS: [&str; 2] = ["brush", "burckhardt"];

/// One wheel at one instant: its normalised slip σ and the force per unit load it carries.
#[derive(Debug, Clone, Copy)]
struct Point {
    t: f64,
    sigma: Vector2<f64>,
    force_per_load: Vector2<f64>,
}

impl Point {
    /// κ = −σ_x, the driving slip ratio.
    fn kappa(&self) -> f64 {
        -self.sigma.x
    }
}

/// σ of a wheel with slip (s_x, s_y) = (R γ̇ − u_i, lateral) rolling at `rolling` = R γ̇ over
/// ground it passes at `ground` = u_i: the contact velocity (−s_x, s_y) over V.
fn sigma(law: &TyreLaw, slip: (f64, f64), rolling: f64, ground: f64) -> Vector2<f64> {
    Vector2::new(-slip.0, slip.1) / law.reference_speed(rolling, ground)
}

/// Where a series' κ first reaches `kappa`: the mean of its 21 steps about there.
///
/// NOTE: the contact's N rings by a few percent from step to step (the soft normal contact),
/// and the law's force of a step is sized by the last step's N: F/N of one step scatters by
/// ±3 % about the law (±7 % once the wheel spins at 60 rad/s), its mean over 21 ms does not.
fn at_kappa(points: &[Point], kappa: f64) -> Option<Point> {
    let k = points.iter().position(|p| p.kappa() >= kappa)?;
    let window = points.get(k.checked_sub(10)?..k + 11)?;
    let n = window.len() as f64;
    Some(Point {
        t: window.iter().map(|p| p.t).sum::<f64>() / n,
        sigma: window.iter().map(|p| p.sigma).sum::<Vector2<f64>>() / n,
        force_per_load: window
            .iter()
            .map(|p| p.force_per_load)
            .sum::<Vector2<f64>>()
            / n,
    })
}

fn straight(law: &str) -> Scene {
    common::scene(
        "scenes/slip_step.toml",
        &[
            &format!("tyre.model=\"{law}\""),
            "ground.patches=[]",
            "ground.mu=0.3",
            "initial.v=0.3",
            // Torques as the test gives them: no motor limit in the way of the spin-up.
            "robot.motor_peak_torque=100.0",
            "robot.motor_no_load_speed=10000.0",
        ],
    )
}

/// A straight run on μ = 0.3 from rolling at 0.3 m/s under equal wheel torques ramped at
/// 1.5 N·m/s for 3 s (to 6 times the traction limit μ N R ≈ 0.75 N·m): κ goes from 0 through
/// the curve's peak to spinning (κ = 0.93 at the end). (On μ = 0.7 the robot's acceleration takes the wheels off the
/// ground before they spin at κ = 0.9.) The right wheel's (σ, F/N) every step, for the physics and for
/// the twin fed the same torques.
fn ramp(scene: &Scene) -> (Vec<Point>, Vec<Point>) {
    let model = common::robot(scene);
    let setup = Simulation::setup(scene, &model);
    let law = setup.tyre.expect("a tyre law");
    let mut world = World::new(&setup, &scene.robot, &scene.physics);
    let params = AnalyticParams {
        enabled: true,
        ..AnalyticParams::default()
    };
    let mut analytic = AnalyticModels::new(&setup, &params, scene.limiter.paper_normal_force);
    let (radius, dt) = (model.wheel_radius(), world.dt());
    let (mut physics, mut twin) = (Vec::new(), Vec::new());
    for step in 0..3000 {
        let t = step as f64 * dt;
        let tau = 1.5 * t;
        let m = world.measure();
        let a = analytic.step(&m, [tau, tau], dt);
        let w = &m.wheels[0];
        if w.normal_force > 0.0 {
            physics.push(Point {
                t,
                sigma: sigma(
                    &law,
                    (w.slip_long, w.slip_lat),
                    radius * w.spin_rate,
                    w.ground_speed,
                ),
                force_per_load: Vector2::new(w.friction_long, w.friction_lat) / w.normal_force,
            });
        }
        let v = a.twin.velocity;
        let p = model.half_track();
        twin.push(Point {
            t,
            sigma: sigma(&law, a.twin_slip[0], radius * v[3], v[0] + v[2] * p),
            force_per_load: Vector2::new(a.twin_traction[0].0, a.twin_traction[0].1)
                / a.twin_normal[0],
        });
        world.step(world.motor_torque([tau, tau]));
    }
    (physics, twin)
}

#[test]
fn the_force_follows_each_law_along_the_wheel_from_grip_to_spin_in_both_models() {
    let surface = Friction {
        mu_static: 0.3,
        mu_kinetic: 0.3,
    };
    for name in LAWS {
        let scene = straight(name);
        let law = scene.tyre.law().expect("a tyre law");
        let (physics, twin) = ramp(&scene);
        for kappa in [0.005, 0.01, 0.02, 0.04, 0.08, 0.15, 0.3, 0.5, 0.7, 0.9] {
            let most = |s: &[Point]| s.iter().map(Point::kappa).fold(f64::MIN, f64::max);
            let p = at_kappa(&physics, kappa).unwrap_or_else(|| {
                panic!(
                    "{name}: the physics never reached κ = {kappa} (at most {})",
                    most(&physics)
                )
            });
            let q = at_kappa(&twin, kappa).unwrap_or_else(|| {
                panic!(
                    "{name}: the twin never reached κ = {kappa} (at most {})",
                    most(&twin)
                )
            });
            // The law at the window's mean slip (its κ within 1e-3 of the target's).
            let closed = law.force_per_load(p.sigma, surface).x;
            let physics_error = (p.force_per_load.x - closed).abs() / closed;
            let twin_error = (q.force_per_load.x - p.force_per_load.x).abs() / p.force_per_load.x;
            assert!(
                physics_error < 0.02 && twin_error < 0.02,
                "{name}, κ = {kappa} ({:.4}): law F/N = {closed:.4}, physics {:.4} ({:.2} %) at \
                 {:.3} s, twin {:.4} ({:.2} % off the physics) at {:.3} s",
                p.kappa(),
                p.force_per_load.x,
                physics_error * 100.0,
                p.t,
                q.force_per_load.x,
                twin_error * 100.0,
                q.t
            );
        }
    }
}

/// A steady circle's means over 1–3 s: u (m/s), ω (rad/s), the wheels' mean lateral slip
/// (m/s), and per wheel its σ and F/N.
struct Steady {
    u: f64,
    omega: f64,
    lateral: f64,
    wheels: [(Vector2<f64>, Vector2<f64>); 2],
}

/// A closed-loop circle of radius 1 m at `speed` under the tyre law `law`.
fn steady_circle(law: &str, speed: f64) -> (Scene, Steady) {
    let scene = common::scene(
        "scenes/tight_turn.toml",
        &[
            &format!("tyre.model=\"{law}\""),
            "duration=3.0",
            &format!("trajectory.omega={speed}"),
            &format!("initial.v={speed}"),
            &format!("initial.omega={speed}"),
            "controller.omega_max=4.0",
        ],
    );
    let model = common::robot(&scene);
    let tyre = scene.tyre.law().expect("a tyre law");
    let radius = model.wheel_radius();
    let mut sim = Simulation::new(&scene, &model);
    let (mut n, mut u, mut omega, mut lateral) = (0.0, 0.0, 0.0, 0.0);
    let mut wheels = [(Vector2::zeros(), Vector2::zeros()); 2];
    while let Some(s) = sim.step() {
        if s.t < 1.0 {
            continue;
        }
        let m = &s.measurement;
        n += 1.0;
        u += m.v;
        omega += m.omega;
        for (i, w) in m.wheels.iter().enumerate() {
            lateral += w.slip_lat / 2.0;
            let sigma = sigma(
                &tyre,
                (w.slip_long, w.slip_lat),
                radius * w.spin_rate,
                w.ground_speed,
            );
            wheels[i].0 += sigma;
            wheels[i].1 += Vector2::new(w.friction_long, w.friction_lat) / w.normal_force;
        }
    }
    let steady = Steady {
        u: u / n,
        omega: omega / n,
        lateral: lateral / n,
        wheels: wheels.map(|(s, f)| (s / n, f / n)),
    };
    (scene, steady)
}

/// Across the wheel: the lateral force of each wheel in steady circles at ten speeds (lateral
/// accelerations 0.09 g to 0.51 g) lies on the law at the wheel's measured slip, and the
/// analytic steady state of the same motion has the lateral slip the physics settles at.
#[test]
fn the_lateral_force_follows_each_law_across_the_wheel_and_the_steady_state_is_the_analytic_one() {
    let dry = Friction {
        mu_static: 0.7,
        mu_kinetic: 0.7,
    };
    for name in LAWS {
        for k in 0..10 {
            let speed = 0.95 + 0.135 * k as f64;
            let (scene, steady) = steady_circle(name, speed);
            let tyre = scene.tyre.law().expect("a tyre law");
            for (i, (sigma, force)) in steady.wheels.iter().enumerate() {
                let closed = tyre.force_per_load(*sigma, dry).y;
                let error = (force.y - closed).abs() / closed.abs();
                assert!(
                    error < 0.02,
                    "{name} at {speed:.3} m/s, wheel {i}: σ = {sigma:.4}, F_y/N {:.4} against \
                     the law's {closed:.4} ({:.2} %)",
                    force.y,
                    error * 100.0
                );
            }
            // The analytic steady state of the motion measured.
            let at = common::scene(
                "scenes/tight_turn.toml",
                &[
                    &format!("tyre.model=\"{name}\""),
                    &format!("initial.v={}", steady.u),
                    &format!("initial.omega={}", steady.omega),
                ],
            );
            let model = common::robot(&at);
            let analytic = Simulation::setup(&at, &model).initial_slip.lateral;
            let error = (steady.lateral - analytic).abs() / analytic.abs();
            assert!(
                error < 0.02,
                "{name} at {speed:.3} m/s (u = {:.4} m/s, ω = {:.4} rad/s): lateral slip \
                 {:.5} m/s, analytic steady state {analytic:.5} ({:.2} %)",
                steady.u,
                steady.omega,
                steady.lateral,
                error * 100.0
            );
        }
    }
}

/// The tight turn (1.5 m/s on a 1 m circle, 0.23 g) starts in its steady state: the tyres carry
/// the turn's lateral force from the first step, at the lateral slip w the analytic steady state
/// gives (the law's own sideslip, 3.6 cm/s for the brush), and Q's lateral velocity stays
/// within 1e-3·u·ω of it through the first second: no start-up transient (with the undeflected
/// springs of rigid tyres it swung out by 3.8 cm/s).
#[test]
fn a_turn_under_each_law_starts_in_its_steady_state() {
    for name in LAWS {
        let scene = common::scene(
            "scenes/tight_turn.toml",
            &[&format!("tyre.model=\"{name}\""), "duration=1.0"],
        );
        let model = common::robot(&scene);
        let steady = Simulation::setup(&scene, &model).initial_slip.lateral;
        let bound = 1e-3 * scene.initial.v * scene.initial.omega;
        let mut sim = Simulation::new(&scene, &model);
        let mut worst: f64 = 0.0;
        while let Some(s) = sim.step() {
            worst = worst.max((s.measurement.lateral - steady).abs());
        }
        assert!(
            steady < -0.01 && worst < bound,
            "{name}: steady lateral slip {steady:.5} m/s, Q's lateral velocity off it by up to \
             {worst:.2e} m/s (bound {bound:.2e})"
        );
    }
}

/// The open-loop twin follows the converged physics in the tight turn: fed the physics' torques
/// from t = 0 it stays within 3 cm of it at 1 s under each law, once the contact solve has
/// converged (32 substeps). The robot's yaw mode is unstable (COM behind the axle), so any
/// difference grows; at the default 4 substeps the physics' own discretisation error seeds
/// 8.2 cm, and the distance shrinks with the substep (8.2, 5.1, 3.2, 1.7 cm at 4, 8, 16, 32):
/// the twin's figure is the physics' limit, not a tuned agreement.
#[test]
fn the_open_loop_twin_follows_the_converged_physics_through_the_tight_turn() {
    for name in LAWS {
        let distance_at_1s = |substeps: u32| {
            let scene = common::scene(
                "scenes/tight_turn.toml",
                &[
                    &format!("tyre.model=\"{name}\""),
                    &format!("physics.substeps={substeps}"),
                    "analytic.enabled=true",
                    "duration=1.0",
                ],
            );
            let model = common::robot(&scene);
            let mut sim = Simulation::new(&scene, &model);
            let mut distance = f64::NAN;
            while let Some(s) = sim.step() {
                let twin = s.analytic.expect("analytic models on").twin;
                distance = (twin.x - s.measurement.x).hypot(twin.y - s.measurement.y);
            }
            distance
        };
        let (coarse, converged) = (distance_at_1s(8), distance_at_1s(32));
        assert!(
            converged < 0.03 && converged < coarse,
            "{name}: twin {:.2} cm from the physics at 1 s at 32 substeps ({:.2} cm at 8)",
            converged * 100.0,
            coarse * 100.0
        );
    }
}
