//! The open loop: the stepping API and a user's control law, against the built-in run and a
//! closed form.

mod common;

use twmr_sim::control::backstepping::{TrackingError, kanayama};
use twmr_sim::sim::Simulation;
use twmr_sim::stepping::Sim;
use twmr_sim::{Action, ControlInput};

/// Q's pose at every step of a run.
fn poses(sim: &mut Simulation) -> Vec<[f64; 3]> {
    let mut out = Vec::new();
    while let Some(s) = sim.step() {
        out.push([s.measurement.x, s.measurement.y, s.measurement.theta]);
    }
    out
}

/// A law of the user's that restates the built-in position law and hands its (v, ω) to the
/// built-in velocity loop runs the built-in run bit for bit, also at a control rate below the
/// physics rate (100 Hz).
#[test]
fn a_user_law_restating_the_builtin_one_reproduces_its_run_bit_for_bit() {
    for rate in ["controller.rate=0", "controller.rate=100"] {
        let scene = common::scene(
            "scenes/circle.toml",
            &["duration=20", "ground.mu=0.2", rate],
        );
        let model = common::robot(&scene);
        let gains = scene.controller.gains;
        let law = move |input: &ControlInput| {
            let m = input.measurement;
            let error = TrackingError::new(input.reference, m.x, m.y, m.theta);
            let (v, omega) = kanayama(&gains, input.reference, &error);
            Action::Velocity { v, omega }
        };
        let builtin = poses(&mut Simulation::new(&scene, &model));
        let ours = poses(&mut Simulation::new(&scene, &model).with_controller(Box::new(law)));
        assert_eq!(builtin.len(), 20_001);
        assert!(builtin == ours, "{rate}: the runs differ");
    }
}

/// `Sim` stepped with the built-in action is the run: every observation is the measurement
/// the next sample carries, the metrics are the run's, and `reset` starts it again bit for bit.
#[test]
fn the_stepping_api_with_the_builtin_action_is_the_run() {
    let scene = common::scene("scenes/circle.toml", &["duration=10"]);
    let model = common::robot(&scene);
    let reference = poses(&mut Simulation::new(&scene, &model));
    let mut sim = Sim::new(scene).expect("scene runs");
    for pass in 0..2 {
        let mut seen = Vec::new();
        let mut observation = *sim.observation();
        while sim.status().is_none() {
            let next = *sim.step(Action::Builtin);
            let sample = sim.last_sample().expect("a step was taken");
            assert_eq!(sample.measurement.x, observation.measurement.x);
            assert_eq!(sample.t, observation.t);
            seen.push([
                sample.measurement.x,
                sample.measurement.y,
                sample.measurement.theta,
            ]);
            observation = next;
        }
        assert!(seen == reference, "pass {pass}: the stepped run differs");
        sim.reset();
    }
}

/// Equal wheel torques τ from rest on grippy flat ground accelerate the robot at the closed
/// form of rolling without slip, a = 2τ / (R m_eff), m_eff = m + 2 I_w / R² (within 2 %).
#[test]
fn torque_actions_accelerate_the_robot_as_rolling_without_slip_says() {
    let scene = common::scene("scenes/circle.toml", &["duration=1.0", "ground.mu=0.7"]);
    let model = common::robot(&scene);
    let torque = 0.2;
    let expected = 2.0 * torque / (model.wheel_radius() * model.effective_mass());
    let mut sim = Sim::new(scene).expect("scene runs");
    let mut v_at_half = f64::NAN;
    while sim.status().is_none() {
        let o = *sim.step(Action::Torque([torque, torque]));
        if (o.t - 0.5).abs() < 1e-9 {
            v_at_half = o.measurement.v;
        }
    }
    let o = sim.observation();
    let measured = (o.measurement.v - v_at_half) / (o.t - 0.5);
    assert!(
        (measured / expected - 1.0).abs() < 0.02 && o.measurement.omega.abs() < 1e-3,
        "a = {measured:.4} m/s² against {expected:.4}, ω = {:.2e} rad/s",
        o.measurement.omega
    );
}
