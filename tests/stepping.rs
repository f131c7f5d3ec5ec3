//! The open loop: the stepping API and a user's control law, against the built-in run and a
//! closed form.

mod common;

use twmr_sim::control::backstepping::{TrackingError, kanayama};
use twmr_sim::sim::Simulation;
use twmr_sim::stepping::Sim;
use twmr_sim::{Action, ControlInput, RunOptions, Status, run_scene};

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

/// A stepped run recorded (`Sim::record`) with the built-in action writes the files of
/// `twmr run` byte for byte; a recording asked for after the first step is refused, and one
/// ended early is written as interrupted.
#[test]
fn a_recorded_sim_writes_the_files_of_the_run() {
    let scene = common::scene("scenes/slip_step.toml", &["duration=1.5"]);
    let model = common::robot(&scene);
    let dir = tempfile::tempdir().expect("temp dir");
    let options = |name: &str| RunOptions {
        out_dir: dir.path().join(name),
        ..RunOptions::default()
    };
    let stop = std::sync::atomic::AtomicBool::new(false);
    run_scene(&scene, &model, &options("run"), &stop, |_| {}).expect("the run writes");
    let mut sim = Sim::new(scene.clone()).expect("scene runs");
    sim.record(&options("sim")).expect("outputs open");
    while sim.status().is_none() {
        sim.step(Action::Builtin);
    }
    let report = sim.finish().expect("recorded").expect("written");
    assert_eq!(report.summary.status, Status::Completed);
    for file in ["slip_step.csv", "slip_step.summary.json", "slip_step.rrd"] {
        let read = |name: &str| std::fs::read(dir.path().join(name).join(file)).expect(file);
        if file.ends_with(".rrd") {
            assert!(read("sim").len() > 10_000, "a recording was written");
        } else {
            assert!(read("sim") == read("run"), "{file} differs from the run's");
        }
    }
    let mut late = Sim::new(scene).expect("scene runs");
    late.step(Action::Builtin);
    let refused = late
        .record(&options("late"))
        .expect_err("refused after a step");
    assert!(
        refused.to_string().contains("before the first step"),
        "{refused}"
    );
    late.reset();
    late.record(&options("early")).expect("outputs open");
    late.step(Action::Builtin);
    let early = late.finish().expect("recorded").expect("written");
    assert_eq!(early.summary.status, Status::Interrupted);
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

/// A sweep runs a user's law in every run (`RunOptions::law`), keeps its results on a second
/// run, and runs again for another law: the law's name is part of each run's inputs.
#[test]
fn a_sweep_runs_a_users_law_and_resumes_only_for_the_same_law() {
    use std::path::Path;
    use std::sync::atomic::AtomicBool;
    use twmr_sim::experiment::{ExperimentSpec, Outcome, Sweep, Variation};
    use twmr_sim::{LawFactory, RunOptions};

    let dir = common::temp_dir("law-sweep");
    let spec = ExperimentSpec::quick(
        Path::new("scenes/circle.toml"),
        &["duration=5".into()],
        vec![Variation {
            key: "ground.mu".into(),
            values: vec!["0.2".into(), "0.7".into()],
        }],
    );
    let sweep = Sweep::plan(&spec, dir.path()).expect("plans");
    let slow = LawFactory::new("half_speed", |_, _| {
        Box::new(|input: &ControlInput| Action::Velocity {
            v: input.reference.v * 0.5,
            omega: input.reference.omega,
        })
    });
    let run = |law: Option<LawFactory>| {
        let options = RunOptions {
            rrd: false,
            csv: false,
            law,
            ..RunOptions::default()
        };
        let never = AtomicBool::new(false);
        sweep
            .run(&options, 1, None, false, &never, |_| {})
            .expect("runs")
    };
    let column = (twmr_sim::metrics::Metrics::headers().iter())
        .position(|c| c.name == "final_position_error")
        .expect("a metric");
    let distance = |o: &Outcome| o.result().expect("a result").metrics[column];
    let first = run(Some(slow.clone()));
    assert!(first.iter().all(|o| matches!(o, Outcome::Ran(_))));
    let again = run(Some(slow));
    assert!(
        again.iter().all(|o| matches!(o, Outcome::Kept(_))),
        "{again:?}"
    );
    let builtin = run(None);
    assert!(
        builtin.iter().all(|o| matches!(o, Outcome::Ran(_))),
        "{builtin:?}"
    );
    // Half the reference's speed falls behind the built-in law's tracking.
    for (ours, theirs) in first.iter().zip(&builtin) {
        assert!(
            distance(ours) > distance(theirs) + 0.5,
            "{} {}",
            distance(ours),
            distance(theirs)
        );
    }
}

/// Torques through the limiter: on ice with the `traction` limiter, a 2 N·m request is cut to
/// the μNR the contact carries and the wheels keep their grip; the same request unlimited
/// spins them.
#[test]
fn limited_torque_actions_stay_within_the_traction_the_ground_carries() {
    let overrides = [
        "duration=1.0",
        "ground.mu=0.1",
        "ground.patches=[]",
        "limiter.mode=\"traction\"",
    ];
    let run = |action: Action| {
        let scene = common::scene("scenes/slip_step.toml", &overrides);
        let model = common::robot(&scene);
        let r = model.wheel_radius();
        let mut sim = Sim::new(scene).expect("scene runs");
        let mut worst_excess: f64 = f64::NEG_INFINITY;
        while sim.status().is_none() {
            sim.step(action);
            let s = sim.last_sample().expect("a step");
            for i in 0..2 {
                let w = &s.measurement.wheels[i];
                let limit = w.surface_mu * w.normal_force * r;
                worst_excess = worst_excess.max(s.command.torque[i].abs() - limit);
            }
        }
        let slip = sim.metrics().slip_time;
        (worst_excess, slip[0] + slip[1])
    };
    let (excess, limited_slip) = run(Action::LimitedTorque([2.0, 2.0]));
    let (_, raw_slip) = run(Action::Torque([2.0, 2.0]));
    println!(
        "limited: {excess:.4} N·m over μNR, {limited_slip:.3} s of slip; unlimited {raw_slip:.3} s"
    );
    assert!(
        excess < 0.02 && limited_slip < 0.05 && raw_slip > 1.5,
        "limited: {excess:.3} N·m over μNR, {limited_slip:.3} s of slip; unlimited: {raw_slip:.3} s"
    );
}
