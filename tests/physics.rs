//! Physical claims about the contact physics, each checked against a closed form.

mod common;

use common::{robot, world as new_world};
use rapier3d::prelude::*;
use twmr_sim::physics::World;
use twmr_sim::scene::Scene;

fn scene(overrides: &[&str]) -> Scene {
    common::scene("scenes/circle.toml", overrides)
}

/// NOTE: the block's rotations are locked. Free, Rapier's per-contact friction (solved with the
/// contact's full, anisotropic effective mass) tilts the four corner forces off the sliding
/// direction, the block yaws, and it decelerates at 0.936 μg (measured: −6.4 % at every μ).
/// Locked, the friction law itself is isolated.
#[test]
fn block_decelerates_at_mu_g() {
    for mu in [0.2, 0.5, 0.8] {
        let s = scene(&[&format!("ground.mu={mu}")]);
        let mut world = new_world(&s, &robot(&s));
        let dt = world.dt();
        // A 2 kg box far from the robot, resting on the ground.
        let half = 0.1f32;
        let rapier = world.rapier_mut();
        let block = rapier.insert_body(
            RigidBodyBuilder::dynamic()
                .translation(Vec3::new(20.0, 20.0, half))
                .lock_rotations()
                .can_sleep(false),
        );
        rapier.insert_collider(
            ColliderBuilder::cuboid(half, half, half)
                .density(2.0 / (8.0 * half * half * half))
                .friction(1.0)
                .friction_combine_rule(CoefficientCombineRule::Multiply),
            Some(block),
        );
        for _ in 0..200 {
            world.step([0.0, 0.0]);
        }
        world.rapier_mut().bodies[block].set_linvel(Vec3::new(3.0, 0.0, 0.0), true);
        world.step([0.0, 0.0]);
        let v0 = world.rapier().bodies[block].linvel().x as f64;
        let steps = 200;
        for _ in 0..steps {
            world.step([0.0, 0.0]);
        }
        let v1 = world.rapier().bodies[block].linvel().x as f64;
        assert!(v1 > 0.0, "still sliding at the end");
        let decel = (v0 - v1) / (steps as f64 * dt);
        let expected = mu * s.physics.gravity;
        let err = (decel - expected).abs() / expected;
        assert!(
            err < 5e-4, // measured 0.015 % at μ = 0.2, 0.005 % at 0.5, 0.004 % at 0.8 (2026-12)
            "μ = {mu}: deceleration {decel:.4} m/s², μg = {expected:.4} ({:.4} % off)",
            err * 100.0
        );
    }
}

fn settle(world: &mut World, seconds: f64) {
    let n = (seconds / world.dt()).round() as usize;
    for _ in 0..n {
        world.step([0.0, 0.0]);
    }
}

#[test]
fn robot_at_rest_carries_its_weight_as_statics_predicts() {
    let s = scene(&[]);
    let model = robot(&s);
    let mut world = new_world(&s, &model);
    settle(&mut world, 1.0);
    let n = 200;
    let mut sums = [0.0; 3];
    for _ in 0..n {
        world.step([0.0, 0.0]);
        let m = world.measure();
        sums[0] += m.wheels[0].normal_force;
        sums[1] += m.wheels[1].normal_force;
        sums[2] += m.caster_normal_force;
    }
    let measured = sums.map(|v| v / n as f64);
    let weight = model.mass() * s.physics.gravity;
    let total: f64 = measured.iter().sum();
    assert!(
        (total - weight).abs() / weight < 1e-7, // measured 3.1e-8 (2026-12)
        "normal forces sum to {total:.3} N, weight {weight:.3} N ({:e} off)",
        (total - weight).abs() / weight
    );
    let predicted = model.static_normal_loads(s.physics.gravity);
    for (i, name) in ["right wheel", "left wheel", "caster"].iter().enumerate() {
        let err = (measured[i] - predicted[i]).abs() / predicted[i];
        assert!(
            err < 2e-3, // measured 0.017 % (wheels), 0.069 % (caster) (2026-12)
            "{name}: {:.3} N measured, {:.3} N from statics ({:.4} % off)",
            measured[i],
            predicted[i],
            err * 100.0
        );
    }
}

/// Equal torques, heading drift and slip ratio over `seconds`; returns (drift °, max |κ| while
/// |ω| < 0.1 rad/s, distance m, yaw rates and distances sampled every 0.1 s).
fn drive(torque: f64, seconds: f64) -> (f64, f64, f64, Vec<(f64, f64)>) {
    let s = scene(&["ground.mu=0.7"]);
    let model = robot(&s);
    let mut world = new_world(&s, &model);
    settle(&mut world, 0.5);
    let start = world.measure();
    let steps = (seconds / world.dt()).round() as usize;
    let mut max_kappa: f64 = 0.0;
    let mut trace = Vec::new();
    for k in 0..steps {
        world.step([torque, torque]);
        let m = world.measure();
        // Slip while the perturbation is still small (the closed forms assume rolling); once
        // the robot spins round, its wheels may well slip.
        if m.omega.abs() < 0.1 {
            for w in &m.wheels {
                max_kappa = max_kappa.max(w.slip_ratio.abs());
            }
        }
        if k % 100 == 0 {
            trace.push(((m.x - start.x).hypot(m.y - start.y), m.omega));
        }
    }
    let end = world.measure();
    let drift = (end.theta - start.theta).abs().to_degrees();
    let travelled = (end.x - start.x).hypot(end.y - start.y);
    (drift, max_kappa, travelled, trace)
}

#[test]
fn equal_small_torques_drive_straight_without_slip() {
    // Backward: the caster leads and the COM (behind the axle) trails: directionally stable.
    let (drift, max_kappa, travelled, _) = drive(-0.1, 5.0);
    assert!(travelled > 2.0, "only {travelled:.3} m travelled");
    assert!(
        drift < 0.01,
        "heading drifted {drift:.3}° over {travelled:.2} m"
    );
    assert!(max_kappa < 1e-3, "max |slip ratio| {max_kappa:.5}"); // measured 2.8e-4 (2026-12)
}

#[test]
fn forward_drive_on_free_torques_is_unstable_at_the_rate_the_com_offset_predicts() {
    // Forward, a COM a distance d behind the axle makes the yaw mode unstable under equal
    // torques (a cart pushed from the front): with the wheels rolling and the caster
    // frictionless, (I_Q + 2 I_w a²/R²) ω̇ = m|d| v ω, so ω grows as exp(λ s) with the
    // distance s, λ = m|d| / (I_Q + 2 I_w a²/R²) per metre. The physics must show that rate.
    let s = scene(&[]);
    let model = robot(&s);
    let d = model.com_offset().x;
    assert!(d < 0.0);
    let a = model.half_track();
    let r = model.wheel_radius();
    let inertia =
        model.yaw_inertia_about_q() + 2.0 * model.wheels[0].spin_inertia * a * a / (r * r);
    let predicted = model.mass() * d.abs() / inertia;
    let (_, max_kappa, _, trace) = drive(0.1, 5.5);
    // Fit ln|ω| against distance where the perturbation is large enough to measure and still
    // small (|ω| from 1e-4 to 1e-1 rad/s).
    let pts: Vec<(f64, f64)> = trace
        .iter()
        .filter(|(_, w)| w.abs() > 1e-4 && w.abs() < 1e-1)
        .map(|(s, w)| (*s, w.abs().ln()))
        .collect();
    assert!(
        pts.len() >= 5,
        "too few points in the growth phase: {trace:?}"
    );
    let n = pts.len() as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (mx, my) = (sx / n, sy / n);
    let slope = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>()
        / pts.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>();
    assert!(
        (slope - predicted).abs() / predicted < 0.1,
        "yaw perturbation grows {slope:.3}/m, closed form {predicted:.3}/m"
    );
    assert!(max_kappa < 1e-3, "max |slip ratio| {max_kappa:.5}"); // measured 2.7e-4 (2026-12)
}

#[test]
fn torque_above_traction_limit_spins_the_wheel_on_ice() {
    let s = scene(&["ground.mu=0.1"]);
    let model = robot(&s);
    let n = model.static_normal_loads(s.physics.gravity);
    let traction_torque = 0.1 * n[0] * model.wheel_radius();
    let torque = 8.0 * traction_torque;
    let mut world = new_world(&s, &model);
    settle(&mut world, 0.5);
    for _ in 0..500 {
        let applied = world.motor_torque([torque, torque]);
        world.step(applied);
    }
    let m = world.measure();
    for (i, w) in m.wheels.iter().enumerate() {
        assert!(
            w.slip_ratio > 0.5,
            "wheel {i}: slip ratio {:.3} under {torque:.3} N·m (μNR = {traction_torque:.3} N·m)",
            w.slip_ratio
        );
    }
}

#[test]
fn slip_ratio_is_zero_for_torques_below_the_traction_limit() {
    // The other side of the claim above: the same wheel under a torque well within μNR rolls.
    let s = scene(&["ground.mu=0.1"]);
    let model = robot(&s);
    let n = model.static_normal_loads(s.physics.gravity);
    let torque = 0.2 * 0.1 * n[0] * model.wheel_radius();
    let mut world = new_world(&s, &model);
    settle(&mut world, 0.5);
    let mut max_kappa: f64 = 0.0;
    for _ in 0..500 {
        world.step([torque, torque]);
        for w in &world.measure().wheels {
            max_kappa = max_kappa.max(w.slip_ratio.abs());
        }
    }
    assert!(max_kappa < 1e-3, "max |slip ratio| {max_kappa:.5}"); // measured 2.6e-4 (2026-12)
}

#[test]
fn wheels_slip_on_an_ice_patch_and_grip_off_it() {
    // Driving backward (the stable direction) from μ = 0.7 onto a μ = 0.05 patch at x < −0.3 m,
    // under 0.5 N·m per wheel: below μNR off the patch (1.78 N·m), far above it on the patch
    // (0.13 N·m).
    let s = scene(&[
        "ground.mu=0.7",
        "ground.patches=[{min=[-40.0,-5.0],max=[-0.3,5.0],mu=0.05}]",
    ]);
    let model = robot(&s);
    let mut world = new_world(&s, &model);
    settle(&mut world, 0.5);
    let mut max_slip_off: f64 = 0.0;
    let mut min_kappa_on: f64 = 0.0;
    let mut on_patch_steps = 0;
    for _ in 0..3000 {
        let applied = world.motor_torque([-0.5, -0.5]);
        world.step(applied);
        let m = world.measure();
        let x = m.wheels[0].contact_point.x;
        if x > -0.25 {
            max_slip_off = max_slip_off.max(m.wheels[0].slip_speed());
            assert_eq!(m.wheels[0].surface_mu, 0.7);
        } else if x < -0.5 {
            on_patch_steps += 1;
            assert_eq!(m.wheels[0].surface_mu, 0.05);
            min_kappa_on = min_kappa_on.min(m.wheels[0].slip_ratio);
        }
    }
    assert!(
        on_patch_steps > 100,
        "reached the patch for {on_patch_steps} steps"
    );
    assert!(
        max_slip_off < 2e-6, // measured 6.0e-7 m/s (2026-12)
        "slip {max_slip_off:e} m/s before the patch"
    );
    assert!(
        min_kappa_on < -0.3,
        "slip ratio on ice only {min_kappa_on:.3}"
    );
}

#[test]
fn block_sticks_below_mu_static_and_slides_at_mu_kinetic() {
    // μ_s = 0.6, μ_k = 0.4: a push of 0.55 m g holds; 0.65 m g breaks it loose, and then it
    // accelerates at (0.65 − μ_k) g; released, it decelerates at μ_k g.
    let s = scene(&["ground.mu=0.6", "ground.mu_kinetic=0.4"]);
    let g = s.physics.gravity;
    let mut world = new_world(&s, &robot(&s));
    let dt = world.dt();
    let (mass, half) = (2.0f32, 0.1f32);
    let rapier = world.rapier_mut();
    let block = rapier.insert_body(
        RigidBodyBuilder::dynamic()
            .translation(Vec3::new(20.0, -20.0, half))
            .lock_rotations()
            .can_sleep(false),
    );
    rapier.insert_collider(
        ColliderBuilder::cuboid(half, half, half)
            .density(mass / (8.0 * half * half * half))
            .friction(1.0)
            .friction_combine_rule(CoefficientCombineRule::Multiply),
        Some(block),
    );
    let push = |world: &mut World, fraction: f64, steps: usize| -> Vec<f64> {
        let mut v = Vec::new();
        for _ in 0..steps {
            let b = &mut world.rapier_mut().bodies[block];
            b.reset_forces(true);
            b.add_force(
                Vec3::new((fraction * mass as f64 * g) as f32, 0.0, 0.0),
                true,
            );
            world.step([0.0, 0.0]);
            v.push(world.rapier().bodies[block].linvel().x as f64);
        }
        v
    };
    push(&mut world, 0.0, 200);
    let held = push(&mut world, 0.55, 1000);
    let vmax = held.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    // measured 0 (2026-12): static friction holds the block still, up to rounding
    assert!(
        vmax < 1e-6,
        "moved at {vmax:.5} m/s under 0.55 m g < μ_s m g"
    );
    let sliding = push(&mut world, 0.65, 500);
    let accel = (sliding[499] - sliding[99]) / (400.0 * dt);
    let expected = (0.65 - 0.4) * g;
    assert!(
        (accel - expected).abs() / expected < 0.03,
        "accelerates at {accel:.4} m/s², (0.65 − μ_k) g = {expected:.4}"
    );
    let coasting = push(&mut world, 0.0, 300);
    let decel = (coasting[49] - coasting[249]) / (200.0 * dt);
    assert!(coasting[249] > 0.0);
    assert!(
        (decel - 0.4 * g).abs() / (0.4 * g) < 0.03,
        "decelerates at {decel:.4} m/s², μ_k g = {:.4}",
        0.4 * g
    );
}

/// The torque on each wheel, driving backward from rest on flat ground, at which the wheels'
/// traction reaches μ_s N: with γ̈ = a/R and a = 2τ/(R m_eff), each wheel transmits
/// F = τ/R − I_w a/R², while the backward acceleration moves (m h + 2 I_w/R) a / |x_c| of
/// the caster's load onto the axle. Solving F = μ (N₀ + that / 2) for τ.
fn traction_threshold(model: &twmr_sim::robot::RobotModel, g: f64, mu: f64) -> f64 {
    let loads = model.load_model(g);
    let (r, i_w) = (model.wheel_radius(), model.wheels[0].spin_inertia);
    let m_eff = model.effective_mass();
    let k = model.mass() * loads.com_height + 2.0 * i_w / r;
    let n0 = loads.static_loads[0];
    mu * n0
        / ((1.0 - 2.0 * i_w / (r * r * m_eff)) / r - mu * k / (r * m_eff * loads.caster_x.abs()))
}

/// Drives backward from rest under equal torques τ for `seconds`; returns whether a wheel
/// slipped (|slip velocity| above the threshold while in contact).
fn slips_under(s: &Scene, model: &twmr_sim::robot::RobotModel, torque: f64, seconds: f64) -> bool {
    let mut world = new_world(s, model);
    settle(&mut world, 0.5);
    let slip = s.physics.slip_criterion();
    let steps = (seconds / world.dt()).round() as usize;
    let mut slipped = false;
    for _ in 0..steps {
        let applied = world.motor_torque([-torque, -torque]);
        world.step(applied);
        let m = world.measure();
        slipped |= m
            .wheels
            .iter()
            .any(|w| slip.is_slipping(w.in_contact, (w.slip_long, w.slip_lat)));
    }
    slipped
}

#[test]
fn traction_threshold_is_located_within_3_percent() {
    // Driving backward on μ = 0.1 (measured by the review: τ_crit = 0.293 N·m = 1.15 μNR,
    // spin-up and load transfer included).
    let s = scene(&["ground.mu=0.1"]);
    let model = robot(&s);
    let tau = traction_threshold(&model, s.physics.gravity, 0.1);
    let mu_n_r = 0.1 * model.static_normal_loads(s.physics.gravity)[0] * model.wheel_radius();
    assert!(
        (tau / mu_n_r - 1.15).abs() < 0.01,
        "τ_crit = {tau:.4} N·m = {:.3} μNR",
        tau / mu_n_r
    );
    assert!(
        !slips_under(&s, &model, 0.97 * tau, 1.0),
        "slips at 0.97 τ_crit"
    );
    assert!(
        slips_under(&s, &model, 1.03 * tau, 1.0),
        "no slip at 1.03 τ_crit"
    );
}

#[test]
fn static_friction_holds_a_rolling_wheel_between_mu_kinetic_and_mu_static() {
    // μ_s = 0.6, μ_k = 0.3: a traction of 0.45 N per unit N is more than sliding friction
    // could give but within the static cone, so the rolling wheels stick.
    let s = scene(&["ground.mu=0.6", "ground.mu_kinetic=0.3"]);
    let model = robot(&s);
    let tau = traction_threshold(&model, s.physics.gravity, 0.45);
    assert!(!slips_under(&s, &model, tau, 1.0), "slipped at F = 0.45 N");
    // Above μ_s they slip.
    let tau = traction_threshold(&model, s.physics.gravity, 0.63);
    assert!(slips_under(&s, &model, tau, 1.0), "held at F = 0.63 N");
}

#[test]
fn slip_ratio_is_plus_one_spinning_in_place_and_minus_one_locked() {
    // Spinning in place on a frictionless floor: s_x = Rγ̇, u = 0 → κ = +1 (measured 0.998: the
    // soft contact sinks δ ≈ 0.3 mm, and slip is measured at the midpoint, R − δ/2 from the
    // centre).
    let s = scene(&["ground.mu=0.0"]);
    let model = robot(&s);
    let mut world = new_world(&s, &model);
    settle(&mut world, 0.2);
    for _ in 0..200 {
        let applied = world.motor_torque([0.2, 0.2]);
        world.step(applied);
    }
    for w in &world.measure().wheels {
        assert!(
            w.slip_ratio > 0.995,
            "spinning in place: κ = {}",
            w.slip_ratio
        );
    }
    // Locked (a stiff brake holding γ̇ = 0) while the robot slides forward on ice:
    // s_x = −u_i → κ = −1.
    let s = scene(&["ground.mu=0.01", "initial.v=0.5"]);
    let mut world = new_world(&s, &model);
    for _ in 0..300 {
        let m = world.measure();
        // −I_w γ̇ / dt × 0.8: stops the spin within a few steps without overshoot.
        let brake = m
            .wheels
            .map(|w| -0.8 * model.wheels[0].spin_inertia / s.physics.dt * w.spin_rate);
        world.step(brake);
    }
    let m = world.measure();
    assert!(m.v > 0.1, "still sliding: u = {:.3} m/s", m.v);
    for w in &m.wheels {
        assert!(w.slip_ratio < -0.99, "locked wheel: κ = {}", w.slip_ratio);
    }
}

#[test]
fn load_transfer_of_the_model_matches_the_physics_under_acceleration() {
    // Constant backward acceleration under equal torques (no slip at μ = 0.7): the caster,
    // behind the axle, loses (m h + 2 I_w/R) a / |x_c| of its load to the wheels.
    let s = scene(&["ground.mu=0.7"]);
    let model = robot(&s);
    let loads = model.load_model(s.physics.gravity);
    let mut world = new_world(&s, &model);
    settle(&mut world, 0.5);
    let (mut caster, mut n, mut v0, mut v1) = (0.0, 0.0, 0.0, 0.0);
    for k in 0..600 {
        let applied = world.motor_torque([-1.0, -1.0]);
        world.step(applied);
        let m = world.measure();
        if k == 200 {
            v0 = m.v;
        }
        if k > 200 {
            caster += m.caster_normal_force;
            n += 1.0;
            v1 = m.v;
        }
    }
    let a_x = (v1 - v0) / ((n - 1.0) * world.dt());
    let measured = caster / n;
    let model_load = loads.at(a_x, 0.0)[2];
    assert!(a_x < -2.0, "accelerated at {a_x:.3} m/s²");
    assert!(
        (measured - model_load).abs() / measured < 0.01,
        "caster load at {a_x:.3} m/s²: physics {measured:.3} N, model {model_load:.3} N (static {:.3} N)",
        loads.static_loads[2]
    );
}

#[test]
fn braking_tips_the_robot_near_the_corrected_threshold() {
    // The caster behind the axle unloads at a_tip = N_c0 |x_c| / (m h + 2 I_w/R) of braking
    // (≈ 4.37 m/s² for robots/twmr.urdf). Rolling forward at 1 m/s, equal braking torques
    // giving 0.9 a_tip keep the caster down; 1.1 a_tip lift it.
    let s = scene(&["ground.mu=0.9", "initial.v=1.0"]);
    let model = robot(&s);
    let loads = model.load_model(s.physics.gravity);
    let k =
        model.mass() * loads.com_height + 2.0 * model.wheels[0].spin_inertia / model.wheel_radius();
    let a_tip = loads.static_loads[2] * loads.caster_x.abs() / k;
    assert!((a_tip - 4.37).abs() < 0.05, "a_tip = {a_tip:.3} m/s²");
    assert!(loads.at(-a_tip, 0.0)[2].abs() < 1e-9);
    let torque = |a: f64| -a * model.wheel_radius() * model.effective_mass() / 2.0;
    let max_tilt = |a: f64| {
        let mut world = new_world(&s, &model);
        let mut tilt: f64 = 0.0;
        for _ in 0..150 {
            let applied = world.motor_torque([torque(a); 2]);
            world.step(applied);
            tilt = tilt.max(world.measure().tilt);
        }
        tilt.to_degrees()
    };
    let below = max_tilt(0.9 * a_tip);
    let above = max_tilt(1.1 * a_tip);
    assert!(below < 1.0, "tilted {below:.2}° braking at 0.9 a_tip");
    assert!(above > 3.0, "tilted only {above:.2}° braking at 1.1 a_tip");
}

/// On a friction gradient (μ from 0.7 at x = 0 to 0.1 at x = 10 m) the contacts get the μ of
/// the map at their point, and the same speed step (0.5 → 1.5 m/s at 3 m/s²) slips the longer
/// the further along it comes: measured 0 s at x ≈ 2 m (μ ≈ 0.58), 0.29 s at 4 m (0.46),
/// 0.58 s at 8 m (0.22).
#[test]
fn contacts_follow_a_friction_gradient_and_slip_where_it_gets_slick() {
    let scene = common::scene("scenes/friction_gradient.toml", &[]);
    let model = common::robot(&scene);
    let mut sim = twmr_sim::sim::Simulation::new(&scene, &model);
    let mut checked = 0;
    while let Some(sample) = sim.step() {
        for w in sample.measurement.wheels.iter().filter(|w| w.in_contact) {
            let expected = 0.7 - 0.06 * w.contact_point.x.clamp(0.0, 10.0);
            assert!(
                (w.surface_mu - expected).abs() < 1e-4,
                "μ {} at x = {:.3}, expected {expected}",
                w.surface_mu,
                w.contact_point.x
            );
            checked += 1;
        }
    }
    assert!(checked > 10_000);
    let slip_time = |step_time: f64| {
        let (status, m) = common::simulate(
            "scenes/friction_gradient.toml",
            &[
                &format!("trajectory.step_time={step_time}"),
                &format!("duration={}", step_time + 8.0),
            ],
        );
        assert_eq!(status, twmr_sim::sample::Status::Completed);
        m.slip_time[0] + m.slip_time[1]
    };
    let (at_2, at_4, at_8) = (slip_time(4.0), slip_time(8.0), slip_time(16.0));
    assert!(
        at_2 == 0.0 && at_4 > 0.1 && at_8 > 1.5 * at_4,
        "slip time of the step at x ≈ 2, 4, 8 m: {at_2}, {at_4}, {at_8} s"
    );
}

/// The position of Q along x at time `t` of a run's samples.
fn x_at(samples: &[(f64, f64, f64)], t: f64) -> (f64, f64) {
    let s = samples
        .iter()
        .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
        .unwrap();
    (s.1, s.2)
}

/// (t, x, v) of every step of a scene.
fn trace(file: &str, overrides: &[&str]) -> Vec<(f64, f64, f64)> {
    let scene = common::scene(file, overrides);
    let model = common::robot(&scene);
    let mut sim = twmr_sim::sim::Simulation::new(&scene, &model);
    let mut out = Vec::new();
    while let Some(s) = sim.step() {
        out.push((s.t, s.measurement.x, s.measurement.v));
    }
    out
}

/// On a 10° slope with every contact as grippy as the ground (the caster too), the robot held
/// by its controller stays iff μ ≥ tan α = 0.176 (measured: 0.21 mm in 3 s at μ = 0.19), and
/// below slides down like a block, at g (sin α − μ cos α) (measured −0.351 m/s² at μ = 0.14
/// against −0.351, −0.737 at 0.10 against −0.737: 0.011 % and 0.008 % off). Just above tan α
/// the caster's grip and the spinning wheels' kinetic friction hold it, not the wheels' static
/// grip (that is `a_robot_on_a_slope_holds_by_its_wheels_static_grip_iff_mu_exceeds_the_closed_form`).
#[test]
fn a_robot_on_a_grippy_caster_holds_on_a_slope_iff_mu_exceeds_tan_alpha_else_slides_like_a_block() {
    let alpha = 10f64.to_radians();
    let tan = alpha.tan();
    let held = trace(
        "scenes/slope_hold.toml",
        &[&format!("ground.mu={}", 1.08 * tan)],
    );
    let (x1, _) = x_at(&held, 1.0);
    let (x4, _) = x_at(&held, 4.0);
    assert!(
        (x4 - x1).abs() < 0.6e-3, // measured 0.21 mm (2026-12)
        "held at μ = 1.08 tan α: moved {:.6} m",
        x4 - x1
    );
    for mu in [0.8 * tan, 0.55 * tan] {
        let slid = trace("scenes/slope_hold.toml", &[&format!("ground.mu={mu}")]);
        let ((_, v1), (_, v4)) = (x_at(&slid, 1.0), x_at(&slid, 4.0));
        let accel = (v4 - v1) / 3.0;
        let block = -9.81 * (alpha.sin() - mu * alpha.cos());
        assert!(
            ((accel - block) / block).abs() < 4e-4, // measured 1.1e-4, 0.8e-4 (2026-12)
            "μ = {mu:.3}: slides at {accel:.5} m/s², the block at {block:.5}"
        );
    }
}

/// Driving up a 10° slope at 0.5 m/s: the wheels (the caster gives no traction) push
/// m g sin α ≈ 17.4 N on N_R + N_L ≈ 72 N, a traction limit at μ ≈ 0.24. Well below it
/// (μ = 0.7) the wheels do not slip (measured 0.4 µm/s; Gazebo's wheel-slip test bar is
/// 5 mm/s);
/// above it (μ = 0.2) they spin and the robot slides back.
#[test]
fn driving_uphill_slips_only_above_the_traction_limit() {
    let run_on = |mu: f64| {
        let scene = common::scene("scenes/slope_climb.toml", &[&format!("ground.mu={mu}")]);
        let model = common::robot(&scene);
        let mut sim = twmr_sim::sim::Simulation::new(&scene, &model);
        let (mut max_slip, mut x_end) = (0.0f64, 0.0);
        while let Some(s) = sim.step() {
            if s.t > 1.0 {
                for w in &s.measurement.wheels {
                    max_slip = max_slip.max(w.slip_speed());
                }
            }
            x_end = s.measurement.x;
        }
        (max_slip, x_end)
    };
    let (grip_slip, grip_x) = run_on(0.7);
    // measured 4.2e-7 m/s (2026-12)
    assert!(grip_slip < 1.5e-6, "μ = 0.7: slip {grip_slip:e} m/s");
    assert!(grip_x > 3.5, "μ = 0.7: got to x = {grip_x:.2} m of 4");
    let (spin_slip, spin_x) = run_on(0.2);
    assert!(
        spin_slip > 0.5 && spin_x < 0.0,
        "μ = 0.2: slip {spin_slip:.3} m/s, x {spin_x:.2} m"
    );
}
