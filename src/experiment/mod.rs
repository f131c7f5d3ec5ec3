//! Sweeps: scenes run over every combination of varied values (μ and any other scene key),
//! many runs in parallel, with one table of their figures of merit, plots drawn from it, and
//! a markdown table of chosen metrics.
//!
//! Each run is the same deterministic [`run_scene`] the CLI's `run` does, on its own thread:
//! a run's outputs are bit-identical to `twmr run` with the same overrides. A sweep resumes:
//! a run whose summary is on disk for the same resolved scene is not run again. A sweep
//! shards: `--shard I/N` runs every N-th run, and [`merge`] joins the shards' folders into
//! the table an unsharded sweep gives.

pub(crate) mod spec;
mod table;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use anyhow::Context;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::output::write_atomically;
use crate::runner::{OutputPaths, RunOptions, load_robot, run_scene};
use crate::scene::Scene;
pub use spec::{Axis, ExperimentSpec, PlotRequest, Variation, VariationError};
pub use table::{markdown_table, result_of, significant, write_table};

/// Most runs a sweep may plan.
pub const MAX_RUNS: usize = 100_000;

/// One run of a sweep: its overrides and its scene.
#[derive(Debug, Clone)]
pub struct SweepRun {
    /// `key=value` of each varied key, in column order (`scene` first when the sweep has
    /// several base scenes).
    pub assignments: Vec<(String, String)>,
    /// The scene with the fixed overrides and these assignments applied.
    pub scene: Scene,
}

/// What the sweep folder's `sweep.json` keeps of a plan: enough to write the table and plots
/// again from the runs' summaries ([`merge`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepPlan {
    /// The sweep's name.
    pub name: String,
    /// The table's key columns.
    pub keys: Vec<String>,
    /// Each run's name and values, in plan order.
    pub runs: Vec<PlannedRun>,
    /// Plots drawn from the table.
    pub plots: Vec<PlotRequest>,
    /// Metrics of `table.md`.
    pub table: Vec<String>,
}

/// A run as [`SweepPlan`] keeps it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannedRun {
    /// The run's name (its files are `<name>.*`).
    pub name: String,
    /// Its value of each key column.
    pub values: Vec<String>,
}

/// A planned sweep: every run, and its folder `<out>/<name>.sweep/`, which holds the runs'
/// files, `sweep.json` (the plan), `table.csv`, `table.md` and the plots.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The runs, in plan order.
    pub runs: Vec<SweepRun>,
    /// The folder of the sweep.
    pub dir: PathBuf,
    /// What is kept of the plan.
    pub plan: SweepPlan,
}

/// Which runs of a sweep this process does: `index`-th of every `count` (`--shard I/N`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 0-based.
    pub index: usize,
    /// How many shards.
    pub count: usize,
}

impl Shard {
    /// Parses `I/N` with 0 ≤ I < N.
    pub fn parse(s: &str) -> anyhow::Result<Shard> {
        let parsed = s.split_once('/').and_then(|(i, n)| {
            Some((
                i.trim().parse::<usize>().ok()?,
                n.trim().parse::<usize>().ok()?,
            ))
        });
        match parsed {
            Some((index, count)) if index < count => Ok(Shard { index, count }),
            _ => anyhow::bail!(
                "--shard {s}: expected I/N with 0 ≤ I < N (e.g. --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT)"
            ),
        }
    }

    /// Whether run `i` of the plan is this shard's.
    pub fn has(&self, i: usize) -> bool {
        i % self.count == self.index
    }
}

/// What the sweep keeps of a run's summary: its status and its metrics in table order (a few
/// hundred bytes, so that a sweep's memory stays flat in the number of runs).
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// `completed`, `interrupted`, ...
    pub status: String,
    /// [`crate::metrics::Metrics::columns`] values, in table order.
    pub metrics: Vec<f64>,
    /// Its analytic-versus-physics figures ([`table::comparison_of`]); empty without `--compare`.
    pub comparison: Vec<f64>,
}

/// How one run of a sweep came out.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Run now.
    Ran(RunResult),
    /// Its summary was on disk for the same scene, with its files: not run again.
    Kept(RunResult),
    /// Not started (the sweep was interrupted first).
    NotStarted,
    /// Another shard's.
    OtherShard,
}

impl Outcome {
    /// The run's result, if it has one.
    pub fn result(&self) -> Option<&RunResult> {
        match self {
            Outcome::Ran(r) | Outcome::Kept(r) => Some(r),
            _ => None,
        }
    }

    /// Whether the run is done (has a result that is not `interrupted`).
    pub fn done(&self) -> bool {
        self.result().is_some_and(|r| r.status != "interrupted")
    }
}

impl Sweep {
    /// Every combination of the spec's axes for each of its scenes, each a validated scene
    /// named after its values, with outputs under `out`.
    pub fn plan(spec: &ExperimentSpec, out: &Path) -> anyhow::Result<Sweep> {
        // Count before building: three keys of 1001 values would not fit in memory.
        let count = spec
            .axes
            .iter()
            .try_fold(spec.scenes.len(), |n, a| n.checked_mul(a.points.len()));
        if count.is_none_or(|n| n > MAX_RUNS) {
            anyhow::bail!(
                "{} runs in this sweep ({} scene(s), {}), expected at most {MAX_RUNS}",
                count.map_or_else(|| "more than 2^64".to_string(), |n| n.to_string()),
                spec.scenes.len(),
                spec.axes
                    .iter()
                    .map(|a| format!("{} × {}", a.points.len(), a.keys.join("+")))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
        let mut keys: Vec<String> = Vec::new();
        for a in &spec.axes {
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
        let mut combos: Vec<Vec<(String, String)>> = vec![Vec::new()];
        for a in &spec.axes {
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
        let bases = spec
            .scenes
            .iter()
            .map(|file| Ok((file, Scene::load(file, &spec.overrides)?)))
            .collect::<anyhow::Result<Vec<_>>>()?;
        let several = bases.len() > 1;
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
        let name = spec.name.clone().unwrap_or_else(|| bases[0].1.name.clone());
        let mut runs = Vec::with_capacity(count.unwrap_or(0));
        for (file, base) in &bases {
            for assignments in &combos {
                let mut overrides = spec.overrides.clone();
                overrides.extend(assignments.iter().map(|(k, v)| format!("{k}={v}")));
                let suffix: String = assignments
                    .iter()
                    .map(|(k, v)| format!("__{}={}", k, file_safe(unquoted(v))))
                    .collect();
                overrides.push(format!("name=\"{}{}\"", base.name, suffix));
                let scene = Scene::load(file, &overrides)?;
                let mut assignments = assignments.clone();
                if several {
                    assignments.insert(0, ("scene".to_string(), base.name.clone()));
                }
                runs.push(SweepRun { assignments, scene });
            }
        }
        if several {
            keys.insert(0, "scene".to_string());
        }
        let plan = SweepPlan {
            name: name.clone(),
            keys,
            runs: runs
                .iter()
                .map(|r| PlannedRun {
                    name: r.scene.name.clone(),
                    values: r
                        .assignments
                        .iter()
                        .map(|(_, v)| unquoted(v).to_string())
                        .collect(),
                })
                .collect(),
            plots: spec.plots.clone(),
            table: spec.table.clone(),
        };
        Ok(Sweep {
            runs,
            dir: out.join(format!("{name}.sweep")),
            plan,
        })
    }

    /// Runs this shard's runs (all without one) on `jobs` threads (0: one per core), each as
    /// `twmr run` would with `options` (its `out_dir` replaced by the sweep's folder). A run
    /// whose summary is on disk for the same resolved scene, with the files `options` asks
    /// for, is kept unless `force`. `on_done` hears how many have finished. Outcomes come back
    /// in plan order; runs not started when `interrupt` was set are [`Outcome::NotStarted`].
    pub fn run(
        &self,
        options: &RunOptions,
        jobs: usize,
        shard: Option<Shard>,
        force: bool,
        interrupt: &AtomicBool,
        on_done: impl Fn(usize) + Sync,
    ) -> anyhow::Result<Vec<Outcome>> {
        std::fs::create_dir_all(&self.dir)
            .with_context(|| format!("cannot create {}", self.dir.display()))?;
        write_atomically(
            &self.dir.join("sweep.json"),
            serde_json::to_string_pretty(&self.plan)?,
        )?;
        let options = RunOptions {
            out_dir: self.dir.clone(),
            ..options.clone()
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(jobs)
            .build()
            .context("cannot start the worker threads")?;
        let done = AtomicUsize::new(0);
        pool.install(|| {
            self.runs
                .par_iter()
                .enumerate()
                .map(|(i, run)| {
                    if shard.is_some_and(|s| !s.has(i)) {
                        return Ok(Outcome::OtherShard);
                    }
                    if !force && let Some(kept) = kept_result(run, &options) {
                        on_done(done.fetch_add(1, Ordering::Relaxed) + 1);
                        return Ok(Outcome::Kept(kept));
                    }
                    if interrupt.load(Ordering::Relaxed) {
                        return Ok(Outcome::NotStarted);
                    }
                    let model = load_robot(&run.scene)?;
                    let report = run_scene(&run.scene, &model, &options, interrupt, |_| {})?;
                    on_done(done.fetch_add(1, Ordering::Relaxed) + 1);
                    let comparison = match &report.comparison {
                        Some((c, _)) => table::comparison_of(&serde_json::to_value(c)?),
                        None => Vec::new(),
                    };
                    Ok(Outcome::Ran(RunResult {
                        comparison,
                        status: report.summary.status.name().to_string(),
                        metrics: report
                            .summary
                            .metrics
                            .columns()
                            .into_iter()
                            .map(|c| c.2)
                            .collect(),
                    }))
                })
                .collect()
        })
    }

    /// Writes the sweep's outputs from `outcomes`: without a shard, `table.csv`, `table.md`
    /// (if the plan names metrics) and the plots (PNG and SVG; one that cannot be drawn is a
    /// warning); with one, `table.shard-I-of-N.csv` of its runs only. Returns the files
    /// written and the warnings.
    pub fn write_outputs(
        &self,
        outcomes: &[Outcome],
        shard: Option<Shard>,
    ) -> anyhow::Result<(Vec<PathBuf>, Vec<String>)> {
        write_outputs(&self.plan, &self.dir, outcomes, shard)
    }
}

/// See [`Sweep::write_outputs`].
fn write_outputs(
    plan: &SweepPlan,
    dir: &Path,
    outcomes: &[Outcome],
    shard: Option<Shard>,
) -> anyhow::Result<(Vec<PathBuf>, Vec<String>)> {
    let table_path = match shard {
        Some(s) => dir.join(format!("table.shard-{}-of-{}.csv", s.index, s.count)),
        None => dir.join("table.csv"),
    };
    let mut written = vec![write_table(plan, outcomes, &table_path)?];
    let mut warnings = Vec::new();
    if shard.is_some() {
        return Ok((written, warnings));
    }
    if !plan.table.is_empty() {
        let md = markdown_table(plan, outcomes, &plan.table)?;
        written.push(write_atomically(&dir.join("table.md"), md)?);
    }
    for p in &plan.plots {
        for ext in ["png", "svg"] {
            let out = dir.join(format!("{}.{ext}", p.file_stem()));
            match crate::plot::plot_table(&table_path, &p.spec(), &out) {
                Ok(()) => written.push(out),
                Err(e) => warnings.push(format!("plot {}: {e:#}", out.display())),
            }
        }
    }
    Ok((written, warnings))
}

/// The result of `run` on disk, if its summary is of the same resolved scene, not
/// interrupted, and the files `options` asks for are beside it.
fn kept_result(run: &SweepRun, options: &RunOptions) -> Option<RunResult> {
    let paths = OutputPaths::new(&options.out_dir, &run.scene);
    let summary = read_json(&paths.summary)?;
    let finished = !matches!(
        summary["status"].as_str(),
        Some("interrupted" | "recording_failed") | None
    );
    let same_scene = summary["scene"] == serde_json::to_value(&run.scene).ok()?;
    let files = (!options.csv || paths.csv.is_file())
        && (!options.rrd || paths.rrd.is_file())
        && (!run.scene.analytic.enabled || paths.compare.is_file());
    (finished && same_scene && files).then(|| with_comparison(&summary, &paths.compare))
}

/// What the table needs of a run's `summary`, with its comparison if `compare_path` has one.
fn with_comparison(summary: &serde_json::Value, compare_path: &Path) -> RunResult {
    result_of(summary, read_json(compare_path).as_ref())
}

/// Joins the folders of a sharded sweep (or of one sweep run in parts): the plan is read from
/// the first folder's `sweep.json`, each run's summary from whichever folder has it (a done
/// one before an interrupted one), and the table, markdown table and plots are written to
/// `out` (default: the first folder) as the unsharded sweep would write them. Returns the
/// outcomes, the files written and the warnings.
pub fn merge(
    dirs: &[PathBuf],
    out: Option<&Path>,
) -> anyhow::Result<(Vec<Outcome>, Vec<PathBuf>, Vec<String>)> {
    let first = dirs.first().context("expected at least one sweep folder")?;
    let plan_path = first.join("sweep.json");
    let plan: SweepPlan =
        serde_json::from_str(&std::fs::read_to_string(&plan_path).with_context(|| {
            format!(
                "cannot read {} (is it a sweep folder?)",
                plan_path.display()
            )
        })?)
        .with_context(|| format!("{}: not a sweep plan", plan_path.display()))?;
    for dir in &dirs[1..] {
        let other: Option<SweepPlan> = std::fs::read_to_string(dir.join("sweep.json"))
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok());
        if other.as_ref().is_some_and(|o| *o != plan) {
            anyhow::bail!(
                "{} is of another sweep than {} (their sweep.json differ)",
                dir.display(),
                first.display()
            );
        }
    }
    let outcomes: Vec<Outcome> = plan
        .runs
        .iter()
        .map(|run| {
            let found: Vec<RunResult> = dirs
                .iter()
                .filter_map(|d| {
                    let summary = read_json(&d.join(format!("{}.summary.json", run.name)))?;
                    let compare = d.join(format!("{}.compare.json", run.name));
                    Some(with_comparison(&summary, &compare))
                })
                .collect();
            let best = found
                .iter()
                .find(|r| r.status != "interrupted")
                .or(found.first());
            best.map_or(Outcome::NotStarted, |s| Outcome::Kept(s.clone()))
        })
        .collect();
    let out = out.unwrap_or(first);
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let (written, warnings) = write_outputs(&plan, out, &outcomes, None)?;
    Ok((outcomes, written, warnings))
}

/// A JSON file, if it is there and parses.
fn read_json(path: &Path) -> Option<serde_json::Value> {
    serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()
}

/// A TOML string value without its quotes (`"paper"` → `paper`), for names and tables.
fn unquoted(v: &str) -> &str {
    v.strip_prefix('"')
        .and_then(|v| v.strip_suffix('"'))
        .unwrap_or(v)
}

fn file_safe(v: &str) -> String {
    v.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_') {
                c
            } else {
                '_'
            }
        })
        .collect()
}
