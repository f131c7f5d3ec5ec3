//! `twmr bench`: steps per second of raw Rapier stepping, of the closed loop, and of the
//! closed loop with recording, on one scene (by default the circle started on the path).

use std::sync::atomic::AtomicBool;
use std::time::Instant;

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

/// Runs the three measurements.
pub fn bench(scene: &Scene, model: &RobotModel, repeat: usize) -> anyhow::Result<Vec<Throughput>> {
    let steps = scene.total_steps();
    let raw = measure("raw Rapier stepping", repeat, || {
        let mut world = World::new(model, scene);
        for _ in 0..steps {
            world.step_raw();
        }
        Ok(steps)
    })?;
    let closed = measure("closed loop (physics + sensing + control)", repeat, || {
        let mut sim = Simulation::new(scene, model);
        let mut n = 0;
        while sim.step().is_some() {
            n += 1;
        }
        Ok(n - 1)
    })?;
    let mut with_analytic = scene.clone();
    with_analytic.analytic.enabled = true;
    let analytic = measure("closed loop + analytic twin and predictor", repeat, || {
        let mut sim = Simulation::new(&with_analytic, model);
        let mut n = 0;
        while sim.step().is_some() {
            n += 1;
        }
        Ok(n - 1)
    })?;
    let dir = tempfile_dir()?;
    let rrd_only = RunOptions {
        out_dir: dir.clone(),
        progress: false,
        csv: false,
        ..RunOptions::default()
    };
    let never = AtomicBool::new(false);
    let recorded = measure("closed loop + Rerun recording (.rrd)", repeat, || {
        run_scene(scene, model, &rrd_only, &never)?;
        Ok(steps)
    })?;
    let all = RunOptions {
        csv: true,
        ..rrd_only.clone()
    };
    let everything = measure("closed loop + .rrd + .csv (`twmr run`)", repeat, || {
        run_scene(scene, model, &all, &never)?;
        Ok(steps)
    })?;
    let _ = std::fs::remove_dir_all(&dir);
    Ok(vec![raw, closed, analytic, recorded, everything])
}

fn tempfile_dir() -> anyhow::Result<std::path::PathBuf> {
    let dir = std::env::temp_dir().join(format!("twmr-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    Ok(dir)
}
