//! `twmr bench`: steps per second of raw Rapier stepping, of the closed loop, and of the
//! closed loop with the analytic models and with recording, on one scene (by default the circle
//! started on the path).

mod batch;
pub use batch::{BatchBenchReport, BatchRow, bench_batch};

use std::fmt;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use crate::experiment::SweepRun;
use crate::metrics::Metrics;
use crate::output::write_output_file;
use crate::physics::World;
use crate::robot::RobotModel;
use crate::runner::{RunOptions, run_scene};
use crate::scene::Scene;
use crate::sim::Simulation;

/// Throughput of one configuration.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Throughput {
    /// What was measured.
    pub name: &'static str,
    /// Physics steps taken.
    pub steps: usize,
    /// Wall-clock seconds (best of the repetitions).
    pub seconds: f64,
    /// steps / seconds.
    pub steps_per_second: f64,
}

/// The measurements of one `twmr bench`, in the order they are printed.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BenchReport {
    /// What was run: scene, duration, dt, steps, substeps, record rate.
    pub setup: String,
    /// Raw Rapier stepping of the same world, no torques.
    pub raw: Throughput,
    /// Physics + sensing + control.
    pub closed_loop: Throughput,
    /// The closed loop with the analytic twin and predictor.
    pub analytic: Throughput,
    /// The closed loop with the `.rrd` recording.
    pub recorded: Throughput,
    /// What `twmr run` does: `.rrd` and `.csv`.
    pub everything: Throughput,
    /// The run's figures of merit (deterministic, unlike the timings).
    pub metrics: Metrics,
    /// The physics step (s), to turn steps/s into simulated seconds per second.
    pub dt: f64,
}

impl BenchReport {
    /// Every measurement, raw first.
    pub fn all(&self) -> [&Throughput; 5] {
        [
            &self.raw,
            &self.closed_loop,
            &self.analytic,
            &self.recorded,
            &self.everything,
        ]
    }
}

impl fmt::Display for BenchReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "{}", self.setup)?;
        let raw = self.raw.steps_per_second;
        let closed = self.closed_loop.steps_per_second;
        for r in self.all() {
            writeln!(
                f,
                "{:<45} {:>10.0} steps/s  ({:.3} s; {:+.1} % time vs raw, {:.0} % of the closed loop's speed)",
                r.name,
                r.steps_per_second,
                r.seconds,
                (raw / r.steps_per_second - 1.0) * 100.0,
                r.steps_per_second / closed * 100.0,
            )?;
        }
        Ok(())
    }
}

/// Best-of-`repeat` wall time of `f`, which returns the number of steps it took.
fn measure(
    name: &'static str,
    repeat: usize,
    mut f: impl FnMut() -> anyhow::Result<usize>,
) -> anyhow::Result<Throughput> {
    let mut best = f64::INFINITY;
    let mut steps = 0;
    for _ in 0..repeat.max(1) {
        let start = Instant::now();
        steps = f()?;
        best = best.min(start.elapsed().as_secs_f64());
    }
    Ok(Throughput {
        name,
        steps,
        seconds: best,
        steps_per_second: steps as f64 / best,
    })
}

/// Steps a simulation to its end; returns the physics steps taken.
fn run_closed_loop(scene: &Scene, model: &RobotModel) -> usize {
    let mut sim = Simulation::new(scene, model);
    while sim.step().is_some() {}
    sim.steps_taken()
}

/// Runs the five measurements, each the best of `repeat`.
pub fn bench(scene: &Scene, model: &RobotModel, repeat: usize) -> anyhow::Result<BenchReport> {
    let steps = scene.total_steps();
    let raw = measure("raw Rapier stepping", repeat, || {
        let mut world = World::new(
            &Simulation::setup(scene, model),
            &scene.robot,
            &scene.physics,
        );
        for _ in 0..steps {
            world.step_raw();
        }
        Ok(steps)
    })?;
    let closed_loop = measure("closed loop (physics + sensing + control)", repeat, || {
        Ok(run_closed_loop(scene, model))
    })?;
    let mut with_analytic = scene.clone();
    with_analytic.analytic.enabled = true;
    let analytic = measure("closed loop + analytic twin and predictor", repeat, || {
        Ok(run_closed_loop(&with_analytic, model))
    })?;
    let dir = tempfile::tempdir().map_err(|e| anyhow::anyhow!("cannot create a temp dir: {e}"))?;
    let rrd_only = RunOptions {
        out_dir: dir.path().to_path_buf(),
        csv: false,
        ..RunOptions::default()
    };
    let never = AtomicBool::new(false);
    let recorded = measure("closed loop + Rerun recording (.rrd)", repeat, || {
        run_scene(scene, model, &rrd_only, &never, |_| {})?;
        Ok(steps)
    })?;
    let all = RunOptions {
        csv: true,
        ..rrd_only.clone()
    };
    let mut metrics = None;
    let mut status = None;
    let everything = measure("closed loop + .rrd + .csv (`twmr run`)", repeat, || {
        let summary = run_scene(scene, model, &all, &never, |_| {})?.summary;
        metrics = Some(summary.metrics);
        status = Some(summary.status);
        Ok(steps)
    })?;
    // A run that ends early takes fewer steps: its speed would not be the scene's.
    if let Some(s) = status.filter(|s| *s != crate::sample::Status::Completed) {
        anyhow::bail!(
            "{}: the run ended early ({}), so its speed measures nothing; bench a scene that completes",
            scene.file.display(),
            s.name()
        );
    }
    Ok(BenchReport {
        setup: format!(
            "scene {} · {} s at dt = {} s ({} steps), {} substeps, record {} Hz",
            scene.name,
            scene.duration,
            scene.physics.dt,
            steps,
            scene.physics.substeps,
            scene.record.rate
        ),
        raw,
        closed_loop,
        analytic,
        recorded,
        everything,
        metrics: metrics.expect("measured at least once"),
        dt: scene.physics.dt,
    })
}

/// Benchmarks every run of a plan (one after the other: timings need an idle machine) and
/// writes one row per run to `path`: the varied values, each configuration's steps/s, the
/// closed loop's real-time factor (simulated s per wall-clock s), and the run's figures of
/// merit. `on_done` hears how many have finished. `path` is a file the user named: written as
/// [`write_output_file`] writes (atomically, through a link, into a device), once every run is
/// measured.
pub fn bench_table(
    runs: &[SweepRun],
    repeat: usize,
    path: &std::path::Path,
    mut on_done: impl FnMut(usize),
) -> anyhow::Result<std::path::PathBuf> {
    crate::output::output_target(path)?;
    let mut w = csv::Writer::from_writer(Vec::new());
    for (k, run) in runs.iter().enumerate() {
        let model = crate::runner::load_robot(&run.scene)?;
        let report = bench(&run.scene, &model, repeat)?;
        let columns = [
            ("raw", &report.raw),
            ("closed_loop", &report.closed_loop),
            ("closed_loop_analytic", &report.analytic),
            ("closed_loop_rrd", &report.recorded),
            ("twmr_run", &report.everything),
        ];
        if k == 0 {
            let mut header: Vec<String> = run.assignments.iter().map(|(k, _)| k.clone()).collect();
            header.push("name".into());
            header.extend(columns.iter().map(|(name, _)| format!("{name} [steps/s]")));
            header.push("closed_loop_rtf [1]".into());
            header.extend(report.metrics.columns().iter().map(|c| c.header()));
            w.write_record(&header)?;
        }
        let mut row: Vec<String> = run.assignments.iter().map(|(_, v)| v.clone()).collect();
        row.push(run.scene.name.clone());
        row.extend(
            columns
                .iter()
                .map(|(_, t)| format!("{:.0}", t.steps_per_second)),
        );
        row.push(format!(
            "{:.2}",
            report.closed_loop.steps_per_second * report.dt
        ));
        row.extend(report.metrics.columns().iter().map(|c| c.value.to_string()));
        w.write_record(&row)?;
        on_done(k + 1);
    }
    let table = w
        .into_inner()
        .map_err(|e| anyhow::anyhow!("{}: {}", path.display(), e.error()))?;
    write_output_file(path, table)
}
