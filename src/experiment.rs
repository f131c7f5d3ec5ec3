//! Sweeps: one scene run over every combination of varied values (μ and any other scene key),
//! many runs in parallel, with one table of their figures of merit.
//!
//! Each run is the same deterministic [`run_scene`] the CLI's `run` does, on its own thread:
//! a run's outputs are bit-identical to `twmr run` with the same overrides.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use anyhow::Context;
use rayon::prelude::*;

use crate::output::PartialFile;
use crate::runner::{RunOptions, RunReport, load_robot, run_scene};
use crate::scene::Scene;

/// A `--vary` that cannot be parsed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("--vary {spec}: {problem}")]
pub struct VariationError {
    /// The `--vary` argument as given.
    pub spec: String,
    /// What is wrong, and what was expected.
    pub problem: String,
}

/// Most runs a sweep may plan.
pub const MAX_RUNS: usize = 100_000;

/// One varied key and its values (each a TOML value, as for `--set`).
#[derive(Debug, Clone, PartialEq)]
pub struct Variation {
    /// Dotted scene key, e.g. `ground.mu`.
    pub key: String,
    /// The values, as written.
    pub values: Vec<String>,
}

impl Variation {
    /// Parses `KEY=V1,V2,...` or `KEY=START:STOP:STEP` (inclusive of STOP within half a step).
    /// Commas inside brackets, braces or quotes do not split.
    pub fn parse(spec: &str) -> Result<Variation, VariationError> {
        let error = |problem: String| VariationError {
            spec: spec.to_string(),
            problem,
        };
        let (key, rest) = spec
            .split_once('=')
            .ok_or_else(|| error("expected KEY=V1,V2,... or KEY=START:STOP:STEP".into()))?;
        let key = key.trim().to_string();
        if key.is_empty() {
            return Err(error("empty key".into()));
        }
        let rest = rest.trim();
        let parts: Vec<&str> = rest.split(':').collect();
        let values = if parts.len() == 3 && !rest.contains([',', '[', '{', '"']) {
            let num = |s: &str| {
                s.trim()
                    .parse::<f64>()
                    .map_err(|_| error(format!("`{s}` is not a number")))
            };
            let (start, stop, step) = (num(parts[0])?, num(parts[1])?, num(parts[2])?);
            if !(step > 0.0 && step.is_finite() && stop >= start) {
                return Err(error("expected START ≤ STOP and STEP > 0".into()));
            }
            let n = ((stop - start) / step + 0.5).floor() as usize + 1;
            if n > 10_000 {
                return Err(error(format!("{n} values, expected at most 10000")));
            }
            // Rounded to 12 significant digits so 0.1 + 0.2 prints as 0.3.
            (0..n)
                .map(|i| format!("{}", round12(start + step * i as f64)))
                .collect()
        } else {
            split_top_level(rest)
        };
        if values.iter().any(|v| v.is_empty()) {
            return Err(error("empty value".into()));
        }
        Ok(Variation { key, values })
    }
}

fn round12(v: f64) -> f64 {
    if v == 0.0 {
        return 0.0;
    }
    let digits = 12 - v.abs().log10().ceil() as i32;
    let scale = 10f64.powi(digits);
    (v * scale).round() / scale
}

fn split_top_level(s: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut depth = 0i32;
    let mut quoted = false;
    let mut current = String::new();
    for c in s.chars() {
        match c {
            '"' => quoted = !quoted,
            '[' | '{' if !quoted => depth += 1,
            ']' | '}' if !quoted => depth -= 1,
            ',' if !quoted && depth == 0 => {
                out.push(current.trim().to_string());
                current.clear();
                continue;
            }
            _ => {}
        }
        current.push(c);
    }
    out.push(current.trim().to_string());
    out
}

/// One run of a sweep: its overrides and its scene.
#[derive(Debug, Clone)]
pub struct SweepRun {
    /// `key=value` of each variation, in order.
    pub assignments: Vec<(String, String)>,
    /// The scene with the base overrides and these assignments applied.
    pub scene: Scene,
}

/// A planned sweep: every run, and where its outputs go (`<out>/<scene>.sweep.csv` and each
/// run's files under `<out>/<scene>.sweep/`, named `<scene>__<key>=<value>...`).
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The runs, in plan order.
    pub runs: Vec<SweepRun>,
    /// The table of the sweep.
    pub table: PathBuf,
    /// The folder of the runs' outputs.
    pub run_dir: PathBuf,
}

impl Sweep {
    /// Every combination of `variations` of the scene in `scene_file` (with `base_overrides`),
    /// each a validated scene named after its values, with outputs under `out`.
    pub fn plan(
        scene_file: &Path,
        base_overrides: &[String],
        variations: &[Variation],
        out: &Path,
    ) -> anyhow::Result<Sweep> {
        // Count before building: three keys of 1001 values would not fit in memory.
        let count = variations
            .iter()
            .try_fold(1usize, |n, v| n.checked_mul(v.values.len()));
        if count.is_none_or(|n| n > MAX_RUNS) {
            anyhow::bail!(
                "{} runs in this sweep ({}), expected at most {MAX_RUNS}",
                count.map_or_else(|| "more than 2^64".to_string(), |n| n.to_string()),
                variations
                    .iter()
                    .map(|v| format!("{} × {}", v.values.len(), v.key))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
        for (i, v) in variations.iter().enumerate() {
            if variations[..i].iter().any(|w| w.key == v.key) {
                anyhow::bail!("--vary {}: the key is varied twice", v.key);
            }
            let mut seen = std::collections::HashSet::new();
            if let Some(dup) = v.values.iter().find(|x| !seen.insert(x.as_str())) {
                anyhow::bail!("--vary {}: the value {dup} is given twice", v.key);
            }
        }
        let mut combos: Vec<Vec<(String, String)>> = vec![Vec::new()];
        for v in variations {
            combos = combos
                .into_iter()
                .flat_map(|c| {
                    v.values.iter().map(move |value| {
                        let mut c = c.clone();
                        c.push((v.key.clone(), value.clone()));
                        c
                    })
                })
                .collect();
        }
        let base = Scene::load(scene_file, base_overrides)?;
        let runs = combos
            .into_iter()
            .map(|assignments| {
                let mut overrides = base_overrides.to_vec();
                overrides.extend(assignments.iter().map(|(k, v)| format!("{k}={v}")));
                let suffix: String = assignments
                    .iter()
                    .map(|(k, v)| format!("__{}={}", k, file_safe(v)))
                    .collect();
                overrides.push(format!("name=\"{}{}\"", base.name, suffix));
                let scene = Scene::load(scene_file, &overrides)?;
                Ok(SweepRun { assignments, scene })
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        Ok(Sweep {
            runs,
            table: out.join(format!("{}.sweep.csv", base.name)),
            run_dir: out.join(format!("{}.sweep", base.name)),
        })
    }

    /// Runs every run on `jobs` threads (0: one per core), each as `twmr run` would with
    /// `options` (its `out_dir` replaced by the sweep's run folder); `on_done` hears how many
    /// have finished. Results come back in plan order; a run that had not started when
    /// `interrupt` was set is `None` (it is not run at all).
    pub fn run(
        &self,
        options: &RunOptions,
        jobs: usize,
        interrupt: &AtomicBool,
        on_done: impl Fn(usize) + Sync,
    ) -> anyhow::Result<Vec<Option<RunReport>>> {
        let options = RunOptions {
            out_dir: self.run_dir.clone(),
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
                .map(|run| {
                    if interrupt.load(Ordering::Relaxed) {
                        return Ok(None);
                    }
                    let model = load_robot(&run.scene)?;
                    let report = run_scene(&run.scene, &model, &options, interrupt, |_| {})?;
                    on_done(done.fetch_add(1, Ordering::Relaxed) + 1);
                    Ok(Some(report))
                })
                .collect()
        })
    }

    /// Writes the sweep table: one row per run, its varied values, status and every figure of
    /// [`crate::metrics::Metrics`] (headed `name [unit]`).
    /// A run that never started is a row with status `not_started` and no figures.
    pub fn write_table(&self, reports: &[Option<RunReport>]) -> anyhow::Result<PathBuf> {
        let file = PartialFile::new(&self.table)?;
        let mut w = csv::Writer::from_path(file.partial())
            .with_context(|| format!("cannot create {}", file.partial().display()))?;
        let keys: Vec<&str> = self
            .runs
            .first()
            .map(|r| r.assignments.iter().map(|(k, _)| k.as_str()).collect())
            .unwrap_or_default();
        let mut header: Vec<String> = keys.iter().map(|k| k.to_string()).collect();
        header.extend(["name".to_string(), "status".to_string()]);
        header.extend(
            crate::metrics::Metrics::new(1e-3)
                .columns()
                .into_iter()
                .map(|(name, unit, _)| format!("{name} [{unit}]")),
        );
        w.write_record(&header)?;
        for (run, report) in self.runs.iter().zip(reports) {
            let mut row: Vec<String> = run.assignments.iter().map(|(_, v)| v.clone()).collect();
            row.push(run.scene.name.clone());
            match report {
                Some(report) => {
                    row.push(report.summary.status.name().to_string());
                    row.extend(
                        report
                            .summary
                            .metrics
                            .columns()
                            .into_iter()
                            .map(|(_, _, v)| v.to_string()),
                    );
                }
                None => {
                    row.push("not_started".to_string());
                    row.resize(header.len(), String::new());
                }
            }
            w.write_record(&row)?;
        }
        w.flush()?;
        drop(w);
        file.commit()
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn variations_parse_lists_and_ranges() {
        let v = Variation::parse("ground.mu=0.1:0.7:0.2").unwrap();
        assert_eq!(v.values, ["0.1", "0.3", "0.5", "0.7"]);
        let v = Variation::parse("limiter.mode=off,\"paper\",traction").unwrap();
        assert_eq!(v.values, ["off", "\"paper\"", "traction"]);
        let v = Variation::parse("ground.patches=[{min=[1,2],max=[3,4],mu=0.1}],[]").unwrap();
        assert_eq!(v.values.len(), 2);
        assert!(Variation::parse("ground.mu").is_err());
        assert!(Variation::parse("ground.mu=0.7:0.1:0.1").is_err());
    }
}
