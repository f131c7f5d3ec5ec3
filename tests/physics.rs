//! Physical claims about the contact physics, each checked against a closed form.

use std::path::Path;

use rapier3d::prelude::*;
use twmr_sim::physics::World;
use twmr_sim::robot::RobotModel;
use twmr_sim::scene::Scene;

fn scene(overrides: &[&str]) -> Scene {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scene::load(Path::new("scenes/circle.toml"), &o).expect("scene loads")
}

fn robot(scene: &Scene) -> RobotModel {
    RobotModel::load(&scene.robot, &scene.robot.urdf).expect("robot loads")
}

#[test]
fn block_decelerates_at_mu_g() {
    for mu in [0.2, 0.5, 0.8] {
        let s = scene(&[&format!("ground.mu={mu}")]);
        let mut world = World::new(&robot(&s), &s);
        let dt = world.dt();
        // A 2 kg box far from the robot, resting on the ground.
        let half = 0.1f32;
        let rapier = world.rapier_mut();
        let block = rapier.insert_body(
            RigidBodyBuilder::dynamic()
                .translation(Vec3::new(20.0, 20.0, half))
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
            err < 0.03,
            "μ = {mu}: deceleration {decel:.4} m/s², μg = {expected:.4} ({:.2} % off)",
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
    let mut world = World::new(&model, &s);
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
        (total - weight).abs() / weight < 0.01,
        "normal forces sum to {total:.3} N, weight {weight:.3} N"
    );
    let predicted = model.static_normal_loads(s.physics.gravity);
    for (i, name) in ["right wheel", "left wheel", "caster"].iter().enumerate() {
        let err = (measured[i] - predicted[i]).abs() / predicted[i];
        assert!(
            err < 0.05,
            "{name}: {:.3} N measured, {:.3} N from statics ({:.2} % off)",
            measured[i],
            predicted[i],
            err * 100.0
        );
    }
}

#[test]
fn equal_small_torques_drive_straight_without_slip() {
    let s = scene(&["ground.mu=0.7"]);
    let model = robot(&s);
    let mut world = World::new(&model, &s);
    settle(&mut world, 0.5);
    let start = world.measure();
    let steps = (5.0 / world.dt()).round() as usize;
    let mut max_kappa: f64 = 0.0;
    for _ in 0..steps {
        world.step([0.1, 0.1]);
        let m = world.measure();
        for w in &m.wheels {
            max_kappa = max_kappa.max(w.slip_ratio.abs());
        }
    }
    let end = world.measure();
    let drift = (end.theta - start.theta).abs().to_degrees();
    let travelled = (end.x - start.x).hypot(end.y - start.y);
    assert!(travelled > 1.0, "only {travelled:.3} m travelled");
    assert!(
        drift < 0.5,
        "heading drifted {drift:.3}° over {travelled:.2} m"
    );
    assert!(max_kappa < 0.01, "max |slip ratio| {max_kappa:.5}");
}

#[test]
fn torque_above_traction_limit_spins_the_wheel_on_ice() {
    let s = scene(&["ground.mu=0.1"]);
    let model = robot(&s);
    let n = model.static_normal_loads(s.physics.gravity);
    let traction_torque = 0.1 * n[0] * model.wheel_radius();
    let torque = 8.0 * traction_torque;
    let mut world = World::new(&model, &s);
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
    let mut world = World::new(&model, &s);
    settle(&mut world, 0.5);
    for _ in 0..500 {
        world.step([torque, torque]);
    }
    let m = world.measure();
    for w in &m.wheels {
        assert!(w.slip_ratio.abs() < 0.01, "slip ratio {:.4}", w.slip_ratio);
    }
}
