//! Batched worlds: many runs' robots in one Rapier world. A batch of one is the run alone bit
//! for bit; a larger batch is the same on every rerun and at any `--jobs`, and each run stays
//! within the bound `docs/batch.md` states of the run alone; robots never touch; an
//! interrupted batched sweep resumes to the table an uninterrupted one writes.

mod common;

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use twmr_sim::batch::BatchSimulation;
use twmr_sim::experiment::{ExperimentSpec, Outcome, Sweep, Variation};
use twmr_sim::metrics::Metrics;
use twmr_sim::runner::{RunOptions, run_batch, run_scene};
use twmr_sim::sample::Status;
use twmr_sim::scene::Scene;
use twmr_sim::stepping::{Sim, SimBatch};
use twmr_sim::{Action, RobotModel};

/// Bound on a batched run's position RMSE against the run alone (docs/batch.md): relative,
/// and an absolute floor for runs that track to tens of µm.
const RMSE_BOUND: f64 = 0.02;
const RMSE_FLOOR: f64 = 2e-5;

/// Bound on a batched run's slip time against the run alone, for runs that grip (s).
const SLIP_TIME_BOUND: f64 = 0.02;

fn rmse_of(metrics: &Metrics) -> f64 {
    metrics.rmse_position
}

/// Runs `scenes` in one batch; each run's status and metrics.
fn batched(scenes: &[Scene], models: &[RobotModel]) -> Vec<(Status, Metrics)> {
    let runs: Vec<(&Scene, &RobotModel)> = scenes.iter().zip(models).collect();
    let mut batch = BatchSimulation::new(&runs).expect("one batch");
    let mut metrics: Vec<Metrics> = scenes.iter().map(|s| Metrics::new(s.physics.dt)).collect();
    let never = AtomicBool::new(false);
    let statuses = batch.run(&never, |k, sample| {
        metrics[k].add(&sample);
        std::ops::ControlFlow::Continue(())
    });
    statuses.into_iter().zip(metrics).collect()
}

fn circles(mus: &[f64], duration: f64) -> (Vec<Scene>, Vec<RobotModel>) {
    let scenes: Vec<Scene> = (mus.iter())
        .map(|mu| {
            common::scene(
                "scenes/circle.toml",
                &[&format!("ground.mu={mu}"), &format!("duration={duration}")],
            )
        })
        .collect();
    let models = scenes.iter().map(common::robot).collect();
    (scenes, models)
}

#[test]
fn a_batch_of_one_writes_the_csv_of_the_run_alone_bit_for_bit() {
    for (file, set) in [
        ("scenes/tight_turn.toml", "duration=3"),
        ("scenes/split_mu.toml", "duration=4"),
        ("scenes/slope_hold.toml", "duration=2"),
    ] {
        let scene = common::scene(file, &[set, "analytic.enabled=true"]);
        let model = common::robot(&scene);
        let alone_dir = common::temp_dir("alone");
        let batch_dir = common::temp_dir("batch");
        let options = |dir: &Path| RunOptions {
            out_dir: dir.to_path_buf(),
            rrd: false,
            ..RunOptions::default()
        };
        let never = AtomicBool::new(false);
        let alone = run_scene(&scene, &model, &options(alone_dir.path()), &never, |_| {})
            .expect("runs alone");
        let reports =
            run_batch(&[(&scene, &model)], &options(batch_dir.path()), &never).expect("batch");
        let batched = reports.into_iter().next().unwrap().expect("runs batched");
        let read = |p: &Option<std::path::PathBuf>| std::fs::read(p.as_ref().unwrap()).unwrap();
        assert!(
            read(&alone.csv_path) == read(&batched.csv_path),
            "{file}: the batch of one wrote another CSV"
        );
        assert_eq!(
            std::fs::read(alone.comparison.unwrap().1).unwrap(),
            std::fs::read(batched.comparison.unwrap().1).unwrap(),
            "{file}: the comparison differs"
        );
    }
}

#[test]
fn batched_runs_stay_within_the_bound_of_each_run_alone_and_repeat_exactly() {
    // Run 0 slides on ice the whole time (its μ is the shared ground collider's own); the
    // others track the circle from on the path, on their own μ.
    let mus = [0.05, 0.3, 0.5, 0.7, 1.0];
    let scenes: Vec<Scene> = (mus.iter())
        .map(|mu| {
            common::scene(
                "scenes/circle_on_path.toml",
                &[&format!("ground.mu={mu}"), "duration=8", "limiter.mode=off"],
            )
        })
        .collect();
    let models: Vec<RobotModel> = scenes.iter().map(common::robot).collect();
    let first = batched(&scenes, &models);
    let again = batched(&scenes, &models);
    for (k, ((s1, m1), (s2, m2))) in first.iter().zip(&again).enumerate() {
        assert_eq!(s1, s2, "run {k}: another status on a rerun");
        assert_eq!(
            rmse_of(m1).to_bits(),
            rmse_of(m2).to_bits(),
            "run {k}: another RMSE on a rerun"
        );
    }
    for (k, (scene, model)) in scenes.iter().zip(&models).enumerate().skip(1) {
        let mut alone = twmr_sim::sim::Simulation::new(scene, model);
        let mut metrics = Metrics::new(scene.physics.dt);
        while let Some(sample) = alone.step() {
            metrics.add(&sample);
        }
        let (status, batched) = &first[k];
        assert_eq!(Some(status), alone.status(), "μ = {}", mus[k]);
        let (a, b) = (rmse_of(&metrics), rmse_of(batched));
        assert!(
            (a - b).abs() <= RMSE_BOUND * a + RMSE_FLOOR,
            "μ = {}: RMSE {b} batched against {a} alone (bound {RMSE_BOUND} a + {RMSE_FLOOR} m)",
            mus[k]
        );
        for side in 0..2 {
            let (a, b) = (metrics.slip_time[side], batched.slip_time[side]);
            assert!(
                (a - b).abs() <= SLIP_TIME_BOUND,
                "μ = {}: wheel {side} slipped {b} s batched against {a} s alone",
                mus[k]
            );
        }
    }
}

#[test]
fn robots_on_each_others_ground_never_touch() {
    // Every robot starts where the grid puts another: all on one spot of the shared ground.
    let (mut scenes, models) = circles(&[0.7, 0.7, 0.7, 0.7], 3.0);
    let spacing = BatchSimulation::new(&[(&scenes[0], &models[0]), (&scenes[1], &models[1])])
        .expect("a batch")
        .spacing();
    let cells = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]];
    for (scene, [cx, cy]) in scenes.iter_mut().zip(cells) {
        scene.initial.x -= cx * spacing;
        scene.initial.y -= cy * spacing;
    }
    let runs: Vec<(&Scene, &RobotModel)> = scenes.iter().zip(&models).collect();
    let mut batch = BatchSimulation::new(&runs).expect("one batch");
    let never = AtomicBool::new(false);
    let mut touching = 0;
    let mut steps = 0;
    while batch.step(&never, |_, _| std::ops::ControlFlow::Continue(())) {
        touching += batch.robot_contacts();
        steps += 1;
    }
    assert!(steps > 2900, "the runs went on ({steps} steps)");
    assert_eq!(touching, 0, "robot-robot contacts over {steps} steps");
    for k in 0..4 {
        assert_eq!(batch.sim(k).status(), Some(&Status::Completed), "run {k}");
    }
}

#[test]
fn a_batch_refuses_runs_that_cannot_share_a_world_and_names_the_key() {
    let a = common::scene("scenes/circle.toml", &[]);
    let b = common::scene("scenes/circle.toml", &["physics.substeps=8"]);
    let (ma, mb) = (common::robot(&a), common::robot(&b));
    let err = BatchSimulation::new(&[(&a, &ma), (&b, &mb)])
        .err()
        .expect("refused")
        .to_string();
    assert!(
        err.contains("physics.substeps") && err.contains('8'),
        "{err}"
    );
}

#[test]
fn the_batched_stepping_api_steps_each_run_as_sim_does_alone() {
    let (scenes, _) = circles(&[0.3], 2.0);
    let mut alone = Sim::new(scenes[0].clone()).expect("a sim");
    let mut batch = SimBatch::new(scenes.clone()).expect("a batch");
    let act = |o: &twmr_sim::stepping::Observation| Action::Velocity {
        v: o.reference.v * 0.9,
        omega: o.reference.omega,
    };
    while alone.status().is_none() {
        let a = act(alone.observation());
        let b = act(&batch.observations()[0]);
        alone.step(a);
        batch.step(&[b]);
        assert_eq!(
            alone.observation().measurement.x.to_bits(),
            batch.observations()[0].measurement.x.to_bits(),
            "t = {}",
            alone.observation().t
        );
    }
    assert!(batch.finished());
    assert_eq!(batch.status(0), alone.status());
    assert_eq!(
        batch.metrics(0).rmse_position.to_bits(),
        alone.metrics().rmse_position.to_bits()
    );
}

fn sweep_of(dir: &Path) -> Sweep {
    let spec = ExperimentSpec::quick(
        Path::new("scenes/circle.toml"),
        &["duration=3".into()],
        vec![Variation {
            key: "ground.mu".into(),
            values: ["0.1", "0.2", "0.3", "0.4", "0.5", "0.6", "0.7"]
                .map(String::from)
                .to_vec(),
        }],
    );
    Sweep::plan(&spec, dir).expect("plans")
}

fn table_of(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("circle.sweep/table.csv")).expect("a table")
}

#[test]
fn a_batched_sweep_is_the_same_at_any_jobs_and_resumes_after_an_interruption() {
    let options = RunOptions {
        rrd: false,
        ..RunOptions::default()
    };
    let never = AtomicBool::new(false);
    let run = |dir: &Path, jobs: usize, interrupt: &AtomicBool, stop_after: usize| {
        let sweep = sweep_of(dir);
        let outcomes = sweep
            .run_batched(&options, jobs, 3, None, false, interrupt, |n| {
                if n >= stop_after {
                    interrupt.store(true, Ordering::Relaxed);
                }
            })
            .expect("runs");
        sweep.write_outputs(&outcomes, None).expect("writes");
        outcomes
    };
    let one = common::temp_dir("batched-1");
    let two = common::temp_dir("batched-2");
    run(one.path(), 1, &never, usize::MAX);
    run(two.path(), 2, &never, usize::MAX);
    assert_eq!(
        table_of(one.path()),
        table_of(two.path()),
        "--jobs 1 against 2"
    );

    // Against the unbatched sweep: within the bound of docs/batch.md.
    let alone = common::temp_dir("unbatched");
    let sweep = sweep_of(alone.path());
    let outcomes = (sweep.run(&options, 2, None, false, &never, |_| {})).expect("runs");
    sweep.write_outputs(&outcomes, None).expect("writes");
    let rows = |dir: &Path| -> Vec<Vec<String>> {
        (table_of(dir).lines())
            .map(|l| l.split(',').map(String::from).collect())
            .collect()
    };
    let (batched, unbatched) = (rows(one.path()), rows(alone.path()));
    let column = |name: &str| {
        (batched[0].iter())
            .position(|h| h.starts_with(name))
            .expect("a column")
    };
    let (rmse, slip, status) = (
        column("rmse_position "),
        column("slip_time_right "),
        column("status"),
    );
    for (b, a) in batched.iter().zip(&unbatched).skip(1) {
        assert_eq!(b[status], a[status], "{}", a[0]);
        let value = |row: &Vec<String>, c: usize| row[c].parse::<f64>().expect("a number");
        let (x, y) = (value(a, rmse), value(b, rmse));
        assert!(
            (x - y).abs() <= RMSE_BOUND * x + RMSE_FLOOR,
            "μ = {}: RMSE {y} batched against {x} alone",
            a[0]
        );
        let (x, y) = (value(a, slip), value(b, slip));
        assert!(
            (x - y).abs() <= SLIP_TIME_BOUND,
            "μ = {}: slip time {y} batched against {x} alone",
            a[0]
        );
    }

    // Interrupted after the first batch (3 runs), then resumed.
    let cut = common::temp_dir("batched-cut");
    let interrupt = AtomicBool::new(false);
    let first = run(cut.path(), 1, &interrupt, 3);
    let not_started = first.iter().filter(|o| **o == Outcome::NotStarted).count();
    assert!(not_started >= 3, "{first:?}");
    let resumed = run(cut.path(), 1, &never, usize::MAX);
    let kept = resumed
        .iter()
        .filter(|o| matches!(o, Outcome::Kept(_)))
        .count();
    assert!(kept >= 3, "the first batch kept: {resumed:?}");
    assert_eq!(table_of(one.path()), table_of(cut.path()), "resumed table");
    let csv = |dir: &Path, name: &str| std::fs::read(dir.join("circle.sweep").join(name)).unwrap();
    for planned in &sweep_of(one.path()).plan.runs {
        let name = format!("{}.csv", planned.name);
        assert!(
            csv(one.path(), &name) == csv(cut.path(), &name),
            "{name} differs after the resume"
        );
    }
}

#[test]
fn a_run_restarted_while_the_others_go_on_starts_as_the_run_alone() {
    // Run 1 ends first; restarted mid-batch, its second episode is the run alone again.
    let long = common::scene("scenes/circle_on_path.toml", &["duration=3"]);
    let short = common::scene(
        "scenes/circle_on_path.toml",
        &["duration=1", "ground.mu=0.3"],
    );
    let mut batch = SimBatch::new(vec![long, short.clone()]).expect("a batch");
    let builtin = [Action::Builtin, Action::Builtin];
    while batch.status(1).is_none() {
        batch.step(&builtin);
    }
    assert!(batch.status(0).is_none(), "run 0 goes on");
    let t0 = batch.observations()[0].t;
    let first = batch.reset_run(1).measurement;
    assert_eq!(first.t, 0.0);
    let mut alone = Sim::new(short).expect("a sim");
    let start = alone.observation().measurement;
    assert!(
        (first.x - start.x).abs() < 1e-5 && (first.y - start.y).abs() < 1e-5,
        "restarted at ({}, {}), alone at ({}, {})",
        first.x,
        first.y,
        start.x,
        start.y
    );
    while batch.status(1).is_none() {
        batch.step(&builtin);
        alone.step(Action::Builtin);
    }
    assert!(batch.observations()[0].t > t0, "run 0 went on");
    assert_eq!(batch.status(1), alone.status());
    let (a, b) = (
        alone.metrics().rmse_position,
        batch.metrics(1).rmse_position,
    );
    assert!(
        (a - b).abs() <= RMSE_BOUND * a + RMSE_FLOOR,
        "RMSE {b} restarted against {a} alone"
    );
    assert_eq!(
        batch.metrics(1).slip_time,
        alone.metrics().slip_time,
        "slip time"
    );
}
