//! Runs of many scenes in one world ([`crate::batch`]), each with the outputs
//! [`super::run_scene`] writes for it alone: its recording, CSV, comparison and summary.

use std::ops::ControlFlow;
use std::sync::atomic::AtomicBool;

use super::{LawFactory, RunOptions, RunReport, SceneRun, Stop};
use crate::batch::BatchSimulation;
use crate::ground::slope_gravity;
use crate::metrics::Metrics;
use crate::robot::RobotModel;
use crate::scene::Scene;
use crate::summary::Summary;

/// One run of a batch: its scene and its robot.
pub type BatchRun<'a> = (&'a Scene, &'a RobotModel);

/// What runs must share to step in one world (Rapier's parameters and gravity are one per
/// world, and its ground one flat slab): runs with equal keys can be batched. A run on a
/// relief goes alone (its name is its key).
pub fn batch_key(scene: &Scene) -> String {
    let p = &scene.physics;
    if !scene.ground.relief().is_empty() {
        return format!("relief of {}", scene.name);
    }
    format!(
        "dt={} substeps={} warmstart={} friction_in_bias_pass={} gravity={:?}",
        p.dt,
        p.substeps,
        p.warmstart,
        p.friction_in_bias_pass,
        slope_gravity(scene.ground.slope.as_ref(), p.gravity)
    )
}

/// Runs `runs` together in one world (or until `interrupt` is set), each writing into
/// `options.out_dir` what [`super::run_scene`] writes, under `options.law` if set. Reports come
/// back in `runs`' order; a run whose outputs cannot be opened fails alone.
pub fn run_batch(
    runs: &[BatchRun],
    options: &RunOptions,
    interrupt: &AtomicBool,
) -> anyhow::Result<Vec<anyhow::Result<RunReport>>> {
    let mut batch = BatchSimulation::new(runs)?;
    if let Some(law) = &options.law {
        for (k, (scene, model)) in runs.iter().enumerate() {
            batch.set_controller(k, law.make(scene, model));
        }
    }
    let mut outputs: Vec<Result<SceneRun, anyhow::Error>> = (runs.iter().enumerate())
        .map(|(k, (scene, model))| SceneRun::open(scene, model, batch.sim(k).ground(), options))
        .collect();
    let mut stops: Vec<Option<Stop>> = runs.iter().map(|_| None).collect();
    for (k, output) in outputs.iter().enumerate() {
        if output.is_err() {
            batch.end(k);
        }
    }
    let statuses = batch.run(interrupt, |k, sample| {
        let Ok(output) = outputs[k].as_mut() else {
            return ControlFlow::Break(());
        };
        match output.add(&sample) {
            Ok(()) => ControlFlow::Continue(()),
            Err(stop) => {
                stops[k] = Some(stop);
                ControlFlow::Break(())
            }
        }
    });
    Ok((outputs.into_iter().zip(statuses).zip(stops).enumerate())
        .map(|(k, ((output, status), stop))| {
            let result = match stop {
                Some(stop) => Err(stop),
                None => Ok(status),
            };
            output?.finish(result, batch.sim(k).steps_taken())
        })
        .collect())
}

/// Runs `runs` together for their figures only, as [`super::score_scene_with`] does each
/// alone: no recording, no files.
pub fn score_batch(
    runs: &[BatchRun],
    law: Option<&LawFactory>,
    interrupt: &AtomicBool,
) -> anyhow::Result<Vec<Summary>> {
    let mut batch = BatchSimulation::new(runs)?;
    if let Some(law) = law {
        for (k, (scene, model)) in runs.iter().enumerate() {
            batch.set_controller(k, law.make(scene, model));
        }
    }
    let mut metrics: Vec<Metrics> = (runs.iter())
        .map(|(scene, _)| Metrics::of_scene(scene))
        .collect();
    let statuses = batch.run(interrupt, |k, sample| {
        metrics[k].add(&sample);
        ControlFlow::Continue(())
    });
    Ok((runs.iter().zip(metrics).zip(statuses).enumerate())
        .map(|(k, (((scene, model), metrics), status))| {
            Summary::new(scene, model, status, batch.sim(k).steps_taken(), metrics)
        })
        .collect())
}

/// `runs` split into batches of at most `size` runs that can share a world, keeping their
/// order: consecutive runs with one [`batch_key`] go together. Each batch is the indices of
/// its runs.
pub fn batches(scenes: &[&Scene], size: usize) -> Vec<Vec<usize>> {
    let mut out: Vec<Vec<usize>> = Vec::new();
    let mut key = None;
    for (i, scene) in scenes.iter().enumerate() {
        let k = batch_key(scene);
        match out.last_mut() {
            Some(last) if last.len() < size.max(1) && key.as_ref() == Some(&k) => last.push(i),
            _ => out.push(vec![i]),
        }
        key = Some(k);
    }
    out
}
