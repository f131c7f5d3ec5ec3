//! `twmr bench --batch`: robot-steps per second of K robots in one world
//! ([`crate::batch`]), closed loop and raw, for several K, against K = 1 on the same machine.

use std::fmt;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use crate::batch::BatchSimulation;
use crate::physics::{BatchEntry, World, WorldBatch};
use crate::robot::RobotModel;
use crate::scene::Scene;
use crate::sim::Simulation;

/// Robot-steps each measurement aims at, so that large batches run shorter (at least
/// [`MIN_STEPS`] steps, at most the scene's).
const ROBOT_STEPS: usize = 300_000;

/// Fewest physics steps of one measurement.
const MIN_STEPS: usize = 1_000;

/// One batch size's throughput.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BatchRow {
    /// Robots in the world (K).
    pub batch: usize,
    /// Physics steps of each robot.
    pub steps: usize,
    /// Closed loop (physics + sensing + control of every robot): robot-steps per second.
    pub closed_loop: f64,
    /// Raw stepping of the same world, no control: robot-steps per second.
    pub raw: f64,
}

/// The measurements of one `twmr bench --batch`.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BatchBenchReport {
    /// What was run.
    pub setup: String,
    /// One row per batch size, in the order asked.
    pub rows: Vec<BatchRow>,
}

impl BatchBenchReport {
    /// The row with the fastest closed loop.
    pub fn best(&self) -> Option<&BatchRow> {
        self.rows
            .iter()
            .max_by(|a, b| a.closed_loop.total_cmp(&b.closed_loop))
    }
}

impl fmt::Display for BatchBenchReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "{}", self.setup)?;
        writeln!(
            f,
            "{:>6} {:>8} {:>24} {:>8} {:>18} {:>8}",
            "K", "steps", "closed loop robot-st/s", "× K=1", "raw robot-st/s", "× K=1"
        )?;
        let base = self
            .rows
            .iter()
            .find(|r| r.batch == 1)
            .or(self.rows.first());
        for r in &self.rows {
            let (c1, r1) = base.map_or((r.closed_loop, r.raw), |b| (b.closed_loop, b.raw));
            writeln!(
                f,
                "{:>6} {:>8} {:>24.0} {:>8.2} {:>18.0} {:>8.2}",
                r.batch,
                r.steps,
                r.closed_loop,
                r.closed_loop / c1,
                r.raw,
                r.raw / r1
            )?;
        }
        if let Some(b) = self.best() {
            writeln!(
                f,
                "best K = {} ({:.0} robot-steps/s closed loop)",
                b.batch, b.closed_loop
            )?;
        }
        Ok(())
    }
}

/// Measures the closed loop and raw stepping of `sizes` robots per world (each the best of
/// `repeat`), every robot running `scene`.
pub fn bench_batch(
    scene: &Scene,
    model: &RobotModel,
    sizes: &[usize],
    repeat: usize,
) -> anyhow::Result<BatchBenchReport> {
    let mut rows = Vec::new();
    for &k in sizes {
        let steps = (ROBOT_STEPS / k.max(1))
            .max(MIN_STEPS)
            .min(scene.total_steps());
        let mut short = scene.clone();
        short.duration = steps as f64 * scene.physics.dt;
        let runs: Vec<(&Scene, &RobotModel)> = (0..k).map(|_| (&short, model)).collect();
        let closed = best_of(repeat, || {
            let mut batch = BatchSimulation::new(&runs)?;
            let never = AtomicBool::new(false);
            let start = Instant::now();
            batch.run(&never, |_, _| std::ops::ControlFlow::Continue(()));
            let seconds = start.elapsed().as_secs_f64();
            let robot_steps: usize = (0..k).map(|i| batch.sim(i).steps_taken()).sum();
            Ok(robot_steps as f64 / seconds)
        })?;
        let raw = best_of(repeat, || {
            let setups: Vec<_> = (0..k).map(|_| Simulation::setup(&short, model)).collect();
            let entries: Vec<BatchEntry> = (setups.iter())
                .map(|setup| BatchEntry {
                    setup,
                    robot: &short.robot,
                    params: &short.physics,
                })
                .collect();
            let (mut world, mut robots) = WorldBatch::new(&entries)?;
            let mut refs: Vec<&mut World> = robots.iter_mut().collect();
            let start = Instant::now();
            for _ in 0..steps {
                world.step(&mut refs);
            }
            Ok((k * steps) as f64 / start.elapsed().as_secs_f64())
        })?;
        rows.push(BatchRow {
            batch: k,
            steps,
            closed_loop: closed,
            raw,
        });
    }
    Ok(BatchBenchReport {
        setup: format!(
            "scene {} · dt = {} s, {} substeps; K robots in one world, each running the scene (at most {} robot-steps per measurement); best of {}",
            scene.name,
            scene.physics.dt,
            scene.physics.substeps,
            ROBOT_STEPS,
            repeat.max(1)
        ),
        rows,
    })
}

/// The highest of `repeat` measurements.
fn best_of(repeat: usize, mut f: impl FnMut() -> anyhow::Result<f64>) -> anyhow::Result<f64> {
    let mut best: f64 = 0.0;
    for _ in 0..repeat.max(1) {
        best = best.max(f()?);
    }
    Ok(best)
}
