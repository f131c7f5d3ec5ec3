//! Vectorised stepping: K runs of one scene on grounds from μ = 0.1 to 1.0, their robots in
//! one Rapier world, stepped together with one action each (here at the reference's (v, ω)
//! through the built-in velocity loop). Prints each run's tracking error and how many
//! robot-steps per second the batch took.
//!
//!     cargo run --release --example batch [K] [SCENE] [KEY=VALUE ...]

use std::time::Instant;

use twmr_sim::stepping::SimBatch;
use twmr_sim::{Action, Scene};

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let k: usize = match args.next() {
        Some(k) => k
            .parse()
            .map_err(|e| anyhow::anyhow!("K = {k:?}: expected a number of runs ({e})"))?,
        None => 8,
    };
    anyhow::ensure!(k >= 1, "K = 0: expected at least one run");
    let file = args.next().unwrap_or_else(|| "scenes/circle.toml".into());
    let overrides: Vec<String> = args.collect();
    let scenes = (0..k)
        .map(|i| {
            let mu = 0.1 + 0.9 * i as f64 / (k.max(2) - 1) as f64;
            let mut set = overrides.clone();
            set.push(format!("ground.mu={mu}"));
            Scene::load(file.as_ref(), &set).map_err(|e| anyhow::anyhow!("{file}: {e}"))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let mut batch = SimBatch::new(scenes)?;
    let start = Instant::now();
    let mut robot_steps = 0usize;
    while !batch.finished() {
        let actions: Vec<Action> = (batch.observations().iter())
            .map(|o| Action::Velocity {
                v: o.reference.v,
                omega: o.reference.omega,
            })
            .collect();
        robot_steps += (0..k).filter(|i| batch.status(*i).is_none()).count();
        batch.step(&actions);
    }
    let seconds = start.elapsed().as_secs_f64();
    for i in 0..k {
        let m = batch.metrics(i);
        println!(
            "run {i:>3}: {:<10} RMSE {:.4} m, slip time R/L {:.2}/{:.2} s",
            batch.status(i).map_or("-", |s| s.name()),
            m.rmse_position,
            m.slip_time[0],
            m.slip_time[1]
        );
    }
    println!(
        "{k} runs, {robot_steps} robot-steps in {seconds:.2} s: {:.0} robot-steps/s",
        robot_steps as f64 / seconds
    );
    Ok(())
}
