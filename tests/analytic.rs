//! The analytic slip model beside the contact physics, fed the same torques.

mod common;

use common::setup;
use twmr_sim::analytic::AnalyticModels;
use twmr_sim::robot::RobotModel;
use twmr_sim::scene::Scene;
use twmr_sim::sim::Simulation;

/// The analytic models of a scene, the predictor fed the measured normal forces.
fn analytic_models(scene: &Scene, model: &RobotModel) -> AnalyticModels {
    AnalyticModels::new(
        &Simulation::setup(scene, model),
        &scene.analytic,
        scene.limiter.paper_normal_force,
    )
}

#[test]
fn twin_follows_the_physics_when_no_wheel_slips() {
    // μ = 0.7, torques well under μNR = 1.78 N·m, driving backward (the directionally stable
    // way for this robot) with a slowly varying turn.
    let (scene, model) = setup(&["ground.mu=0.7"]);
    let mut world = common::world(&scene, &model);
    for _ in 0..300 {
        world.step([0.0, 0.0]);
    }
    let mut beside = analytic_models(&scene, &model);
    let dt = world.dt();
    let start = world.measure();
    let mut max_slip: f64 = 0.0;
    let mut max_twin_slip: f64 = 0.0;
    let mut last = None;
    for k in 0..10_000 {
        let t = k as f64 * dt;
        let turn = 0.02 * (0.5 * t).sin();
        let command = [-0.08 + turn, -0.08 - turn];
        let torque = world.motor_torque(command);
        let m = world.measure();
        let a = beside.step(&m, command, dt);
        if k > 10 {
            for i in 0..2 {
                max_slip = max_slip.max(m.wheels[i].slip_speed());
                max_twin_slip = max_twin_slip.max(a.twin_slip[i].0.hypot(a.twin_slip[i].1));
            }
        }
        world.step(torque);
        last = Some((m, a));
    }
    let (m, a) = last.unwrap();
    let travelled = (m.x - start.x).hypot(m.y - start.y);
    let divergence = (a.twin.x - m.x).hypot(a.twin.y - m.y);
    assert!(travelled > 3.0, "travelled {travelled:.2} m");
    assert!(max_slip < 6e-6, "physics slip {max_slip:e} m/s"); // measured 1.9e-6 m/s (2026-12)
    // measured 4.4e-16 m/s (2026-12): the twin does not slip, up to rounding (the bound leaves
    // room for another machine's rounding, not for slip)
    assert!(max_twin_slip < 1e-9, "twin slip {max_twin_slip:e} m/s");
    assert!(
        divergence < 0.003 * travelled,
        "twin {divergence:.4} m from the physics after {travelled:.2} m"
    );
}

#[test]
fn both_detect_slip_under_a_torque_step_above_the_traction_limit() {
    // μ = 0.2: μNR ≈ 0.51 N·m per wheel; a step to 1.5 N·m at t = 0.5 s (driving backward).
    let (scene, model) = setup(&["ground.mu=0.2"]);
    let mut world = common::world(&scene, &model);
    for _ in 0..300 {
        world.step([0.0, 0.0]);
    }
    let slip = scene.physics.slip_criterion();
    let mut beside = analytic_models(&scene, &model);
    let dt = world.dt();
    let (mut onset_physics, mut onset_model) = (None, None);
    let mut steady = Vec::new();
    for k in 0..1500 {
        let t = k as f64 * dt;
        let tau = if t >= 0.5 { -1.5 } else { 0.0 };
        let torque = world.motor_torque([tau, tau]);
        let m = world.measure();
        let a = beside.step(&m, [tau, tau], dt);
        let w = &m.wheels[0];
        let physics_slips = slip.is_slipping(w.in_contact, (w.slip_long, w.slip_lat));
        let model_slips = a.twin_slipping[0];
        if physics_slips && onset_physics.is_none() {
            onset_physics = Some(t);
        }
        if model_slips && onset_model.is_none() {
            onset_model = Some(t);
        }
        if (1.0..1.2).contains(&t) {
            steady.push((m.wheels[0].slip_long, a.twin_slip[0].0));
        }
        world.step(torque);
    }
    let (p, m) = (
        onset_physics.expect("physics slips"),
        onset_model.expect("model slips"),
    );
    assert!(
        (p - m).abs() <= 0.002,
        "onset physics {p:.4} s, model {m:.4} s"
    );
    let n = steady.len() as f64;
    let physics = steady.iter().map(|s| s.0).sum::<f64>() / n;
    let model_slip = steady.iter().map(|s| s.1).sum::<f64>() / n;
    assert!(physics.abs() > 0.05, "physics steady slip {physics:.4} m/s");
    assert!(
        (physics - model_slip).abs() / physics.abs() < 0.05,
        "steady slip: physics {physics:.4} m/s, model {model_slip:.4} m/s"
    );
}

fn compare(scene_file: &str) -> twmr_sim::metrics::SlipComparison {
    use twmr_sim::runner::RunOptions;
    let scene = common::scene(scene_file, &["analytic.enabled=true"]);
    let options = RunOptions {
        rrd: false,
        ..RunOptions::default()
    };
    let (report, _dir) = common::run_with_outputs(&scene, options);
    let (comparison, path) = report.comparison.expect("analytic side ran");
    assert!(path.exists());
    let csv = std::fs::read_to_string(report.csv_path.unwrap()).unwrap();
    assert!(
        csv.lines()
            .next()
            .unwrap()
            .contains("predicted_slip_long_right [m/s]")
    );
    comparison
}

#[test]
fn slip_scene_slips_in_both_and_the_traction_limiter_prevents_it() {
    let c = compare("scenes/slip_step.toml");
    for i in 0..2 {
        let p = c.onset_physics[i].expect("physics slips on the ice");
        let m = c.onset_predict[i].expect("the slip model predicts it");
        assert!(
            p > 2.9,
            "slip starts at the speed step, not before: {p:.3} s"
        );
        assert!(
            (p - m).abs() <= 0.002,
            "onset physics {p:.4} s, model {m:.4} s"
        );
    }
    assert!(
        c.confusion_predict.true_positive > 1000,
        "{:?}",
        c.confusion_predict
    );
    assert_eq!(
        c.confusion_predict.false_negative, 0,
        "{:?}",
        c.confusion_predict
    );
    for i in 0..2 {
        let d = c.onset_difference_predict[i].expect("both slip");
        assert!(d.abs() <= 0.002, "onset difference {d:.4} s");
    }
    let limited = compare("scenes/slip_step_limited.toml");
    assert_eq!(
        limited.onset_physics,
        [None, None],
        "slip despite the traction limiter"
    );
}

#[test]
fn traction_limit_is_where_the_slip_model_starts_to_slip() {
    // The `traction` limiter bounds τ to I_w γ̈ + μ N R. Two wheels each at that bound, with γ̈
    // the acceleration their traction gives the robot (a = 2 μ N / m), push exactly μ N each:
    // 2 % below the bound the slip model (an independent time-stepping solve of the planar
    // dynamics with Coulomb traction) must stick, 2 % above it must slip.
    use twmr_sim::analytic::slip::SlipModel;
    use twmr_sim::analytic::{Params, State};
    use twmr_sim::control::limiter::{LimiterMode, WheelLimitInput, bounds};
    use twmr_sim::ground::Friction;
    use twmr_sim::slip::WheelParams;
    let (_, model) = setup(&[]);
    let params = Params::new(&model);
    let slip_model = SlipModel::new(params);
    let (mu, n) = (0.3, 40.0);
    let friction = Friction {
        mu_static: mu,
        mu_kinetic: mu,
    };
    let accel = 2.0 * mu * n / params.mass;
    let wheel = WheelParams::from(&model.wheels[0]);
    let [_, limit] = bounds(
        LimiterMode::Traction,
        &wheel,
        &WheelLimitInput {
            mu,
            normal_force: n,
            spin_acceleration: accel / wheel.radius,
        },
    );
    for (factor, slips) in [(0.98, false), (1.02, true)] {
        let torque = factor * limit;
        let mut state = State::default();
        let mut slipped = false;
        for _ in 0..200 {
            let step = slip_model.step(&state, [torque, torque], [n, n], [friction; 2], 1e-3);
            slipped |= step.slipping[0] || step.slipping[1];
            state = step.state;
        }
        assert_eq!(
            slipped,
            slips,
            "τ = {factor} × {limit:.4} N·m (μNR = {:.4} N·m)",
            mu * n * wheel.radius
        );
    }
}

#[test]
fn predictors_raise_no_false_alarm_in_the_tight_turn() {
    // Nothing slips in the tight turn (the robot settles on its contacts before t = 0); the
    // predictors read the wheels' contact velocities, not Q's sideslip, and must agree.
    use twmr_sim::metrics::Metrics;
    use twmr_sim::sim::Simulation;
    let scene = common::scene("scenes/tight_turn.toml", &["analytic.enabled=true"]);
    let model = common::robot(&scene);
    let mut sim = Simulation::new(&scene, &model);
    let mut metrics = Metrics::new(scene.physics.dt);
    let mut alarms = Vec::new();
    while let Some(s) = sim.step() {
        let a = s.analytic.expect("analytic models run");
        metrics.add(&s);
        for i in 0..2 {
            assert!(!s.slipping[i], "physics slips at {} s", s.t);
            if a.predicted_slipping[i] || a.no_slip_predicts_slip[i] {
                alarms.push((s.t, i));
            }
        }
    }
    assert!(alarms.is_empty(), "false alarms at {alarms:?}");
    assert_eq!(metrics.slip_time, [0.0, 0.0]);
}

#[test]
fn roll_load_transfer_of_the_model_matches_the_physics_in_a_steady_turn() {
    roll_load_transfer_matches(&["physics.lateral_stiffness_per_load=0"], 0.01);
    // Compliant tyres (the default) add the sprung mass's outward shift over the contacts.
    roll_load_transfer_matches(&[], 0.01);
}

/// The tight turn's roll load transfer N_R − N_L, model (`LoadModel::at` at the measured
/// u·ω) against physics, within `tolerance` (relative), after 2 s.
fn roll_load_transfer_matches(overrides: &[&str], tolerance: f64) {
    use twmr_sim::sim::Simulation;
    let scene = common::scene("scenes/tight_turn.toml", overrides);
    let model = common::robot(&scene);
    let loads = model
        .load_model(scene.physics.gravity)
        .with_lateral_compliance(scene.physics.lateral_stiffness_per_load);
    let mut sim = Simulation::new(&scene, &model);
    let (mut measured, mut predicted, mut n) = (0.0, 0.0, 0.0);
    while let Some(s) = sim.step() {
        if s.t < 2.0 {
            continue;
        }
        let m = &s.measurement;
        measured += m.wheels[0].normal_force - m.wheels[1].normal_force;
        let l = loads.at(0.0, m.v * m.omega);
        predicted += l[0] - l[1];
        n += 1.0;
    }
    let (measured, predicted) = (measured / n, predicted / n);
    assert!(
        (measured - predicted).abs() / measured < tolerance,
        "{overrides:?}: N_R − N_L: physics {measured:.3} N, model {predicted:.3} N"
    );
}
