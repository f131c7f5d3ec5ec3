//! Planning a sweep: every combination of the axes for each base scene, each run a validated
//! scene named after its values with its robot loaded once per distinct `[robot]` table, and
//! what `sweep.json` keeps of the plan.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::fingerprint::{self, run_fingerprint, scene_without_paths};
use super::names::{check_distinct_names, name_part, unquoted};
use super::{
    Axis, ExperimentSpec, MAX_RUNS, PlannedRun, SharedRobot, Sweep, SweepPlan, SweepRun,
    check_metrics, spec,
};
use crate::runner::load_robot;
use crate::scene::Scene;

impl Sweep {
    /// Every combination of the spec's axes for each of its scenes, each a validated scene
    /// named after its values, with outputs under `out`. Refused before any run: too many
    /// runs, a key varied twice, a value given twice, two runs that would have one file name,
    /// an unknown `table` metric, and robots none of which loads.
    pub fn plan(spec: &ExperimentSpec, out: &Path) -> anyhow::Result<Sweep> {
        let count = run_count(spec)?;
        check_metrics(&spec.table)?;
        spec::check_plots(&spec.plots).map_err(|e| anyhow::anyhow!("{}: {}", e.key, e.message))?;
        let mut keys = varied_keys(&spec.axes)?;
        let bases = base_scenes(spec)?;
        let several = bases.len() > 1;
        let name = spec.name.clone().unwrap_or_else(|| bases[0].1.name.clone());
        let mut robots: HashMap<String, SharedRobot> = HashMap::new();
        let mut runs = Vec::with_capacity(count);
        let combinations = combinations(&spec.axes);
        for (file, base) in &bases {
            for assignments in &combinations {
                let mut run = plan_run(file, base, &spec.overrides, assignments, &mut robots)?;
                if several {
                    run.assignments
                        .insert(0, ("scene".to_string(), base.name.clone()));
                }
                runs.push(run);
            }
        }
        check_distinct_names(&runs)?;
        // A robot that does not load is a failed run among others; if none does, nothing
        // can run.
        if let Some(Err(e)) = runs.first().map(|r| r.robot.as_ref())
            && runs.iter().all(|r| r.robot.is_err())
        {
            anyhow::bail!("{e}");
        }
        if several {
            keys.insert(0, "scene".to_string());
        }
        let plan = SweepPlan {
            name: name.clone(),
            keys,
            runs: runs.iter().map(PlannedRun::of).collect(),
            plots: spec.plots.clone(),
            table: spec.table.clone(),
            scenes: bases
                .iter()
                .map(|(_, b)| Ok(scene_without_paths(&serde_json::to_value(b)?)))
                .collect::<anyhow::Result<_>>()?,
        };
        Ok(Sweep {
            runs,
            dir: out.join(format!("{name}.sweep")),
            plan,
        })
    }
}

/// The number of runs of `spec`, at most [`MAX_RUNS`]; counted before any is built (three
/// keys of 1001 values would not fit in memory).
fn run_count(spec: &ExperimentSpec) -> anyhow::Result<usize> {
    let count = spec
        .axes
        .iter()
        .try_fold(spec.scenes.len(), |n, a| n.checked_mul(a.points.len()));
    match count {
        Some(n) if n <= MAX_RUNS => Ok(n),
        _ => anyhow::bail!(
            "{} runs in this sweep ({} scene(s), {}), expected at most {MAX_RUNS}",
            count.map_or_else(|| "more than 2^64".to_string(), |n| n.to_string()),
            spec.scenes.len(),
            spec.axes
                .iter()
                .map(|a| format!("{} × {}", a.points.len(), a.keys.join("+")))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// The varied keys in column order; a key varied twice, or a value given twice, is refused.
fn varied_keys(axes: &[Axis]) -> anyhow::Result<Vec<String>> {
    let mut keys: Vec<String> = Vec::new();
    for a in axes {
        for k in &a.keys {
            if keys.contains(k) {
                anyhow::bail!("--vary {k}: the key is varied twice");
            }
            keys.push(k.clone());
        }
        let mut seen = std::collections::HashSet::new();
        if let Some(dup) = a.points.iter().find(|p| !seen.insert(p.join(","))) {
            anyhow::bail!(
                "--vary {}: the value {} is given twice",
                a.keys.join("+"),
                dup.join(", ")
            );
        }
    }
    Ok(keys)
}

/// Every combination of the axes' points, as `(key, value)` assignments in column order.
fn combinations(axes: &[Axis]) -> Vec<Vec<(String, String)>> {
    let mut combos: Vec<Vec<(String, String)>> = vec![Vec::new()];
    for a in axes {
        combos = combos
            .into_iter()
            .flat_map(|c| {
                a.points.iter().map(move |point| {
                    let mut c = c.clone();
                    c.extend(a.keys.iter().cloned().zip(point.iter().cloned()));
                    c
                })
            })
            .collect();
    }
    combos
}

/// The base scenes with the fixed overrides, each with its file; two of one name are refused.
fn base_scenes(spec: &ExperimentSpec) -> anyhow::Result<Vec<(&PathBuf, Scene)>> {
    let bases = spec
        .scenes
        .iter()
        .map(|file| Ok((file, Scene::load(file, &spec.overrides)?)))
        .collect::<anyhow::Result<Vec<_>>>()?;
    for (i, (file, base)) in bases.iter().enumerate() {
        if let Some((other, _)) = bases[..i].iter().find(|(_, b)| b.name == base.name) {
            anyhow::bail!(
                "scenes {} and {} are both named `{}`: expected distinct names",
                other.display(),
                file.display(),
                base.name
            );
        }
    }
    Ok(bases)
}

/// The run of `base` (read from `file`) with the fixed `overrides` and `assignments`, named
/// after its values; its robot is loaded once per distinct `[robot]` table (`robots`).
fn plan_run(
    file: &Path,
    base: &Scene,
    overrides: &[String],
    assignments: &[(String, String)],
    robots: &mut HashMap<String, SharedRobot>,
) -> anyhow::Result<SweepRun> {
    let mut overrides = overrides.to_vec();
    overrides.extend(assignments.iter().map(|(k, v)| format!("{k}={v}")));
    let suffix: String = assignments
        .iter()
        .map(|(k, v)| format!("__{}={}", k, name_part(v)))
        .collect();
    overrides.push(format!("name=\"{}{}\"", base.name, suffix));
    let scene = Scene::load(file, &overrides)?;
    let robot = robots
        .entry(serde_json::to_string(&scene.robot)?)
        .or_insert_with(|| {
            Arc::new(load_robot(&scene).map_or_else(
                |e| Err(format!("{e:#}")),
                |model| {
                    let fingerprint = fingerprint::robot_fingerprint(&model);
                    Ok((model, fingerprint))
                },
            ))
        })
        .clone();
    Ok(SweepRun {
        assignments: assignments.to_vec(),
        scene,
        robot,
    })
}

impl PlannedRun {
    /// What the plan keeps of `run`: its name, its values and its inputs' fingerprint.
    fn of(run: &SweepRun) -> Self {
        PlannedRun {
            name: run.scene.name.clone(),
            values: run
                .assignments
                .iter()
                .map(|(_, v)| unquoted(v).to_string())
                .collect(),
            fingerprint: run_fingerprint(
                &run.scene,
                &run.robot
                    .as_ref()
                    .as_ref()
                    .map(|(_, f)| f.clone())
                    .map_err(Clone::clone),
            ),
        }
    }
}
