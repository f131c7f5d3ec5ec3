//! Gain tuning under slip (the paper's sec. 6 future work): candidates of controller (or any
//! numeric scene) parameters are scored on a set of cases in contact physics, by a
//! multi-objective evolutionary algorithm (NSGA-II, `moors`) for a Pareto front or by CMA-ES
//! (`cmaes`) for one weighted score.
//!
//! Each evaluation runs the cases as `twmr run` would ([`score_scene`], the same deterministic
//! simulation), in parallel. Every evaluation is logged in `evaluations.csv` when its
//! generation is complete; a tune run again replays its optimizer from the seed and takes the
//! logged evaluations instead of running them, so an interrupted tune resumes where it
//! stopped and ends as an uninterrupted one would, at any `--jobs`.

pub mod optimize;
pub mod outputs;
pub mod spec;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use anyhow::Context;
use rayon::prelude::*;

use crate::experiment::fingerprint::{
    describe_differences, robot_fingerprint, scene_without_paths,
};
use crate::robot::RobotModel;
use crate::runner::{load_robot, score_scene};
use crate::scene::Scene;
use crate::summary::Summary;
pub use spec::{Aggregate, Case, Method, Objective, Parameter, TuneSpec, metric_of};

/// How a case's run came out, in the units the objectives need.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseResult {
    /// `completed`, `tipped_over`, ...
    pub status: String,
    /// Each objective's metric in this case.
    pub metrics: Vec<f64>,
    /// The longer of the two wheels' slip times (s).
    pub slip_time: f64,
}

/// One evaluated candidate.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// Its place in the log (0: the default parameters).
    pub index: usize,
    /// The optimizer's generation (0: the defaults; 1: the first population).
    pub generation: usize,
    /// The parameters' values, in the spec's order.
    pub values: Vec<f64>,
    /// Each objective over the cases (NaN if a run did not complete).
    pub objectives: Vec<f64>,
    /// Σ weight · objective / scale (the file's, or the objective with the defaults): what CMA-ES minimises and what
    /// picks the result from a Pareto front.
    pub score: f64,
    /// How far from feasible: 1 per case that did not complete, plus the seconds of slip
    /// beyond the limit; 0 means feasible.
    pub violation: f64,
    /// `ok`, or why not.
    pub status: String,
}

impl Evaluation {
    /// No run failed and no constraint is broken.
    pub fn feasible(&self) -> bool {
        self.violation == 0.0
    }
}

/// A case ready to run: its scene file's text and its robot, read once.
struct PreparedCase {
    case: Case,
    text: String,
    model: RobotModel,
}

/// A planned tune: the spec, its cases read, the defaults, and its folder
/// `<out>/<name>.tune/`.
pub struct Tune {
    /// What it optimises.
    pub spec: TuneSpec,
    /// The folder of its outputs.
    pub dir: PathBuf,
    /// The parameters' values in the cases' scenes (of the first case).
    pub defaults: Vec<f64>,
    cases: Vec<PreparedCase>,
    holdout: Vec<PreparedCase>,
    /// What `tune.json` holds: the spec and every case's resolved scene.
    setup: serde_json::Value,
}

/// How a tune ended.
#[derive(Debug)]
pub struct TuneReport {
    /// Every evaluation, in log order.
    pub evaluations: Vec<Evaluation>,
    /// Of them, the ones kept from an earlier, interrupted run.
    pub kept: usize,
    /// Whether it was interrupted (the log holds what was done; run it again to resume).
    pub interrupted: bool,
}

impl Tune {
    /// Reads the cases of `spec` and the default parameters, with outputs under `out`.
    pub fn plan(spec: TuneSpec, out: &Path) -> anyhow::Result<Tune> {
        let prepare = |cases: &[Case]| -> anyhow::Result<Vec<PreparedCase>> {
            cases
                .iter()
                .map(|case| {
                    let text = crate::input::read_document(&case.scene)?;
                    let scene =
                        Scene::from_str_with_overrides(&text, &case.scene, &case.overrides)?;
                    let model = load_robot(&scene)?;
                    Ok(PreparedCase {
                        case: case.clone(),
                        text,
                        model,
                    })
                })
                .collect()
        };
        let cases = prepare(&spec.cases)?;
        let holdout = prepare(&spec.holdout)?;
        // The defaults are the scenes' values, which every case must share: the "default"
        // of evaluation 0 and of the validation is one set of gains.
        let mut defaults: Vec<f64> = Vec::new();
        for (n, c) in cases.iter().chain(&holdout).enumerate() {
            let scene = Scene::from_str_with_overrides(&c.text, &c.case.scene, &c.case.overrides)?;
            let scene = serde_json::to_value(&scene)?;
            for (i, p) in spec.parameters.iter().enumerate() {
                let value = p
                    .key
                    .split('.')
                    .try_fold(&scene, |v, k| v.get(k))
                    .and_then(|v| v.as_f64())
                    .with_context(|| {
                        format!(
                            "parameters.{}: not a numeric key of the scene {}",
                            p.key,
                            c.case.scene.display()
                        )
                    })?;
                if n == 0 {
                    defaults.push(value);
                } else if value.to_bits() != defaults[i].to_bits() {
                    anyhow::bail!(
                        "parameters.{}: the cases disagree on its default ({} in `{}`, {value} in `{}`): a tuned key needs one default, so set it in [set], not in a case",
                        p.key,
                        defaults[i],
                        cases[0].case.label,
                        c.case.label
                    );
                }
            }
        }
        let tune = Tune {
            dir: out.join(format!("{}.tune", spec.name)),
            defaults,
            cases,
            holdout,
            setup: serde_json::Value::Null,
            spec,
        };
        // Every case must take every parameter (a bad key is an error now, not at the first
        // candidate), at its bounds too.
        let mut scenes = Vec::new();
        for values in [
            tune.defaults.clone(),
            tune.bound_values(0.0),
            tune.bound_values(1.0),
        ] {
            for c in tune.cases.iter().chain(&tune.holdout) {
                let scene = tune.scene_of(c, &values)?;
                if values == tune.defaults {
                    // How the robot's paths are spelled changes nothing: its content is in
                    // `robots` below.
                    scenes.push(scene_without_paths(&serde_json::to_value(&scene)?));
                }
            }
        }
        // The robots as loaded too: an edited URDF or mesh (a mass, a shape) is another
        // setup.
        let robots = tune
            .cases
            .iter()
            .chain(&tune.holdout)
            .map(|c| {
                let scene = tune.scene_of(c, &tune.defaults)?;
                let mut figures = serde_json::to_value(crate::summary::RobotFigures::new(
                    &c.model,
                    scene.physics.gravity,
                ))?;
                figures["fingerprint"] = robot_fingerprint(&c.model).into();
                Ok(figures)
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        // The cases' scene files by their canonical paths: the same tune started from another
        // folder, or with the tune file's path spelled otherwise, is the same setup.
        let mut spec = serde_json::to_value(&tune.spec)?;
        for section in ["cases", "holdout"] {
            for case in spec[section].as_array_mut().into_iter().flatten() {
                if let Some(path) = case["scene"].as_str()
                    && let Ok(canonical) = std::fs::canonicalize(path)
                {
                    case["scene"] = canonical.to_string_lossy().into_owned().into();
                }
            }
        }
        let setup = serde_json::json!({
            "twmr_sim": env!("CARGO_PKG_VERSION"),
            "spec": spec,
            "scenes": scenes,
            "robots": robots,
        });
        Ok(Tune { setup, ..tune })
    }

    fn bound_values(&self, u: f64) -> Vec<f64> {
        self.spec.parameters.iter().map(|p| p.value_at(u)).collect()
    }

    /// The scene of `case` with the parameters at `values`.
    fn scene_of(&self, case: &PreparedCase, values: &[f64]) -> anyhow::Result<Scene> {
        let mut overrides = case.case.overrides.clone();
        for (p, v) in self.spec.parameters.iter().zip(values) {
            overrides.push(format!("{}={}", p.key, p.format(*v)));
        }
        Ok(Scene::from_str_with_overrides(
            &case.text,
            &case.case.scene,
            &overrides,
        )?)
    }

    /// Runs `case` with `values`.
    fn run_case(
        &self,
        case: &PreparedCase,
        values: &[f64],
        interrupt: &AtomicBool,
    ) -> anyhow::Result<Summary> {
        let scene = self.scene_of(case, values)?;
        Ok(score_scene(&scene, &case.model, interrupt))
    }

    /// What the objectives need of a case's summary.
    fn case_result(&self, summary: &Summary) -> CaseResult {
        let columns = summary.metrics.columns();
        CaseResult {
            status: summary.status.name().to_string(),
            metrics: self
                .spec
                .objectives
                .iter()
                .map(|o| metric_of(&columns, &o.metric).unwrap_or(f64::NAN))
                .collect(),
            slip_time: summary.metrics.slip_time[0].max(summary.metrics.slip_time[1]),
        }
    }

    /// Scores `values` on every case (in parallel); `None` if interrupted.
    fn evaluate_values(&self, values: &[f64], interrupt: &AtomicBool) -> Option<Evaluated> {
        if interrupt.load(Ordering::Relaxed) {
            return None;
        }
        let results: Vec<anyhow::Result<CaseResult>> = self
            .cases
            .par_iter()
            .map(|c| Ok(self.case_result(&self.run_case(c, values, interrupt)?)))
            .collect();
        let mut cases = Vec::with_capacity(results.len());
        for r in results {
            match r {
                Ok(r) if r.status == "interrupted" => return None,
                Ok(r) => cases.push(r),
                Err(e) => cases.push(CaseResult {
                    status: format!("error: {e:#}").replace(['\n', ','], " "),
                    metrics: vec![f64::NAN; self.spec.objectives.len()],
                    slip_time: f64::NAN,
                }),
            }
        }
        Some(self.combine(&cases))
    }

    /// The objectives, violation and status of a candidate from its cases.
    fn combine(&self, cases: &[CaseResult]) -> Evaluated {
        // A run that ended early has figures of a shorter run (less slip, less torque
        // variation): not comparable, so its objectives are not defined.
        let comparable = |c: &CaseResult, i: usize| {
            if c.status == "completed" {
                c.metrics[i]
            } else {
                f64::NAN
            }
        };
        let objectives: Vec<f64> = self
            .spec
            .objectives
            .iter()
            .enumerate()
            .map(|(i, o)| {
                let values = cases.iter().map(|c| comparable(c, i));
                match o.over {
                    Aggregate::Max => values.fold(f64::NEG_INFINITY, |a, v| {
                        if v.is_nan() || a.is_nan() {
                            f64::NAN
                        } else {
                            a.max(v)
                        }
                    }),
                    Aggregate::Mean => values.sum::<f64>() / cases.len() as f64,
                }
            })
            .collect();
        let mut violation = 0.0;
        let mut reasons = Vec::new();
        for (c, prepared) in cases.iter().zip(&self.cases) {
            if c.status != "completed" {
                violation += 1.0;
                reasons.push(format!("{} in {}", c.status, prepared.case.label));
            } else if let Some(limit) = self.spec.constraints.max_slip_time
                && c.slip_time > limit
            {
                violation += c.slip_time - limit;
                reasons.push(format!(
                    "slips {:.2} s > {limit} s in {}",
                    c.slip_time, prepared.case.label
                ));
            }
            for (o, v) in self.spec.objectives.iter().zip(&c.metrics) {
                if c.status == "completed" && !v.is_finite() {
                    violation += 1.0;
                    reasons.push(format!(
                        "{} is not defined in {} (is the run long enough?)",
                        o.metric, prepared.case.label
                    ));
                }
            }
        }
        Evaluated {
            objectives,
            violation,
            status: if reasons.is_empty() {
                "ok".into()
            } else {
                reasons.join("; ")
            },
        }
    }

    /// Each objective's scale in the score: the file's, or its value with the default
    /// parameters (1 if that is 0 or not finite).
    fn scales(&self, defaults: &Evaluated) -> Vec<f64> {
        defaults
            .objectives
            .iter()
            .zip(&self.spec.objectives)
            .map(|(v, o)| {
                if let Some(s) = o.scale {
                    s
                } else if v.is_finite() && v.abs() > 1e-9 {
                    v.abs()
                } else {
                    1.0
                }
            })
            .collect()
    }

    /// Runs the tune on `jobs` threads (0: one per core), resuming from the folder's log
    /// unless `force`. `on_evaluated` hears each evaluation (counted, with the best score so
    /// far).
    pub fn run(
        &self,
        jobs: usize,
        force: bool,
        interrupt: &AtomicBool,
        on_evaluated: impl Fn(usize, f64) + Sync,
    ) -> anyhow::Result<TuneReport> {
        std::fs::create_dir_all(&self.dir)
            .with_context(|| format!("cannot create {}", self.dir.display()))?;
        let setup_path = self.dir.join("tune.json");
        let log_path = self.dir.join("evaluations.csv");
        let mut kept = Vec::new();
        if !force && log_path.is_file() {
            let before: Option<serde_json::Value> = crate::input::read_document(&setup_path)
                .ok()
                .and_then(|t| serde_json::from_str(&t).ok());
            if before.as_ref() != Some(&self.setup) {
                let changed = match &before {
                    Some(before) => describe_differences(before, &self.setup),
                    None => format!("{} is missing or unreadable", setup_path.display()),
                };
                anyhow::bail!(
                    "{} holds the evaluations of another setup ({changed}); to keep them, tune under another name or --out; --force starts again and discards them",
                    log_path.display(),
                );
            }
            kept = outputs::read_log(&self.spec, &log_path)?;
        }
        crate::output::write_atomically(&setup_path, serde_json::to_string_pretty(&self.setup)?)?;
        let log = outputs::Log::create(&self.spec, &log_path, &kept)?;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(jobs)
            .build()
            .context("cannot start the worker threads")?;
        let evaluator = Evaluator {
            tune: self,
            interrupt,
            known: Mutex::new(
                kept.iter()
                    .map(|e| (bits(&e.values), e.clone()))
                    .collect::<HashMap<_, _>>(),
            ),
            committed: Mutex::new(Committed {
                log,
                evaluations: Vec::new(),
                indices: Default::default(),
                best: f64::INFINITY,
            }),
            done: AtomicUsize::new(0),
            failed: AtomicBool::new(false),
            scales: Mutex::new(None),
            on_evaluated: &on_evaluated,
        };
        let kept_count = kept.len();
        let finished = pool.install(|| -> anyhow::Result<bool> {
            // Evaluation 0: the defaults, the scale of the score.
            let Some(defaults) = evaluator.evaluate(&self.defaults) else {
                return Ok(false);
            };
            *evaluator.scales.lock().unwrap() = Some(self.scales(&defaults.evaluated()));
            evaluator.rescore(&self.defaults);
            evaluator.commit(std::slice::from_ref(&self.defaults), 0)?;
            optimize::run(self, &evaluator)
        })?;
        let committed = evaluator.committed.into_inner().unwrap();
        committed.log.finish()?;
        Ok(TuneReport {
            evaluations: committed.evaluations,
            kept: kept_count,
            interrupted: !finished || interrupt.load(Ordering::Relaxed),
        })
    }

    /// Writes the results of a finished tune: `best.toml`, `pareto.csv` (with two or more
    /// objectives), the validation against the defaults on every case and held-out case
    /// (`validation.csv`, `validation.md`) and the plots. Returns the result (none if no
    /// candidate was feasible), the files written and the warnings.
    pub fn write_results(
        &self,
        report: &TuneReport,
        jobs: usize,
        interrupt: &AtomicBool,
    ) -> anyhow::Result<TuneResults> {
        let evaluations = &report.evaluations;
        let mut written = Vec::new();
        let best = outputs::best(evaluations).cloned();
        let defaults = evaluations.first().context("the tune has no evaluations")?;
        if self.spec.objectives.len() >= 2 {
            written.push(outputs::write_front(&self.spec, evaluations, &self.dir)?);
        }
        let mut validation = Vec::new();
        if let Some(best) = &best {
            written.push(outputs::write_best(&self.spec, best, defaults, &self.dir)?);
            validation = self.validate(&best.values, jobs, interrupt)?;
            written.extend(outputs::write_validation(
                &self.spec,
                &validation,
                &self.dir,
            )?);
        }
        let (plots, warnings) =
            outputs::write_plots(&self.spec, evaluations, &validation, &self.dir);
        written.extend(plots);
        Ok(TuneResults {
            best,
            validation,
            written,
            warnings,
        })
    }

    /// The cases and the held-out cases, each run with the defaults and with `values`: rows
    /// of (case label, held out, defaults' results, tuned results).
    pub fn validate(
        &self,
        values: &[f64],
        jobs: usize,
        interrupt: &AtomicBool,
    ) -> anyhow::Result<Vec<outputs::ValidationRow>> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(jobs)
            .build()
            .context("cannot start the worker threads")?;
        let all: Vec<(&PreparedCase, bool)> = self
            .cases
            .iter()
            .map(|c| (c, false))
            .chain(self.holdout.iter().map(|c| (c, true)))
            .collect();
        let jobs: Vec<(usize, bool)> = (0..all.len())
            .flat_map(|i| [(i, false), (i, true)])
            .collect();
        let results = pool.install(|| {
            jobs.par_iter()
                .map(|&(i, tuned)| {
                    let v = if tuned { values } else { &self.defaults };
                    self.run_case(all[i].0, v, interrupt)
                })
                .collect::<anyhow::Result<Vec<Summary>>>()
        })?;
        // The results come in pairs, default then tuned, in the order of `all`.
        let mut results = results.into_iter();
        Ok(all
            .iter()
            .map(|(c, held_out)| outputs::ValidationRow {
                case: c.case.label.clone(),
                held_out: *held_out,
                default: results.next().expect("a default run per case"),
                tuned: results.next().expect("a tuned run per case"),
            })
            .collect())
    }
}

/// What [`Tune::write_results`] gives back.
#[derive(Debug)]
pub struct TuneResults {
    /// The feasible evaluation of lowest score; none if no candidate was feasible.
    pub best: Option<Evaluation>,
    /// The validation rows.
    pub validation: Vec<outputs::ValidationRow>,
    /// The files written.
    pub written: Vec<PathBuf>,
    /// Plots that could not be drawn.
    pub warnings: Vec<String>,
}

/// A candidate's figures before it has a place in the log.
#[derive(Debug, Clone)]
struct Evaluated {
    objectives: Vec<f64>,
    violation: f64,
    status: String,
}

/// The f64 bits of parameter values: the key of the evaluations known.
fn bits(values: &[f64]) -> Vec<u64> {
    values.iter().map(|v| v.to_bits()).collect()
}

/// What the optimizers call: scores candidates, once each, and logs them a generation at a
/// time in the order the optimizer gives.
pub struct Evaluator<'a> {
    tune: &'a Tune,
    interrupt: &'a AtomicBool,
    /// Every evaluation known (logged, or of the generation in progress), by its values.
    known: Mutex<HashMap<Vec<u64>, Evaluation>>,
    committed: Mutex<Committed>,
    done: AtomicUsize,
    /// Set when the log could not be written.
    failed: AtomicBool,
    scales: Mutex<Option<Vec<f64>>>,
    on_evaluated: &'a (dyn Fn(usize, f64) + Sync),
}

struct Committed {
    log: outputs::Log,
    evaluations: Vec<Evaluation>,
    /// The indices in `evaluations`.
    indices: std::collections::HashSet<usize>,
    best: f64,
}

impl Evaluation {
    fn evaluated(&self) -> Evaluated {
        Evaluated {
            objectives: self.objectives.clone(),
            violation: self.violation,
            status: self.status.clone(),
        }
    }
}

impl Evaluator<'_> {
    /// The evaluation of `values` (from the log, or run now); `None` once interrupted.
    pub fn evaluate(&self, values: &[f64]) -> Option<Evaluation> {
        // Once stopped, nothing more is scored, not even from the log: an optimizer that
        // goes on after an interruption (moors does) must not commit anything.
        if self.stopped() {
            return None;
        }
        let key = bits(values);
        if let Some(e) = self.known.lock().unwrap().get(&key) {
            return Some(e.clone());
        }
        let evaluated = self.tune.evaluate_values(values, self.interrupt)?;
        let score = self.score(&evaluated.objectives);
        let e = Evaluation {
            index: usize::MAX,
            generation: 0,
            values: values.to_vec(),
            objectives: evaluated.objectives,
            score,
            violation: evaluated.violation,
            status: evaluated.status,
        };
        self.known.lock().unwrap().insert(key, e.clone());
        Some(e)
    }

    /// Scores `values` again (the defaults, once the scales are known).
    fn rescore(&self, values: &[f64]) {
        let mut known = self.known.lock().unwrap();
        if let Some(e) = known.get_mut(&bits(values))
            && e.index == usize::MAX
        {
            e.score = self.score(&e.objectives);
        }
    }

    /// Σ weight · objective / scale (infinite while a run failed).
    fn score(&self, objectives: &[f64]) -> f64 {
        let scales = self.scales.lock().unwrap();
        let Some(scales) = scales.as_ref() else {
            return 1.0;
        };
        let s: f64 = self
            .tune
            .spec
            .objectives
            .iter()
            .zip(objectives)
            .zip(scales)
            .map(|((o, v), s)| o.weight * v / s)
            .sum();
        if s.is_finite() { s } else { f64::INFINITY }
    }

    /// Whether the tune was interrupted.
    pub fn interrupted(&self) -> bool {
        self.interrupt.load(Ordering::Relaxed)
    }

    /// Interrupted, or the log could not be written: no more evaluations or commits.
    pub fn stopped(&self) -> bool {
        self.interrupted() || self.failed.load(Ordering::Relaxed)
    }

    /// The parameters' count.
    pub fn dimensions(&self) -> usize {
        self.tune.spec.parameters.len()
    }

    /// The values at positions `u` of the search box.
    pub fn values_at(&self, u: &[f64]) -> Vec<f64> {
        self.tune
            .spec
            .parameters
            .iter()
            .zip(u)
            .map(|(p, u)| p.value_at(*u))
            .collect()
    }

    /// Logs the evaluations of `batch` not logged yet, in its order, as of `generation`;
    /// then each is counted as done.
    pub fn commit(&self, batch: &[Vec<f64>], generation: usize) -> anyhow::Result<()> {
        if self.stopped() {
            return Ok(());
        }
        let result = self.commit_unstopped(batch, generation);
        if result.is_err() {
            self.failed.store(true, Ordering::Relaxed);
        }
        result
    }

    fn commit_unstopped(&self, batch: &[Vec<f64>], generation: usize) -> anyhow::Result<()> {
        let mut committed = self.committed.lock().unwrap();
        let mut known = self.known.lock().unwrap();
        for values in batch {
            // The budget is a hard limit: CMA-ES's last generation may go past it.
            if committed.evaluations.len() >= self.tune.spec.optimizer.evaluations {
                break;
            }
            let Some(e) = known.get_mut(&bits(values)) else {
                continue;
            };
            if e.index == usize::MAX {
                e.index = committed.log.next_index();
                e.generation = generation;
                committed.log.append(e)?;
            } else if committed.indices.contains(&e.index) {
                continue;
            }
            committed.indices.insert(e.index);
            if e.feasible() {
                committed.best = committed.best.min(e.score);
            }
            committed.evaluations.push(e.clone());
            let n = self.done.fetch_add(1, Ordering::Relaxed) + 1;
            (self.on_evaluated)(n, committed.best);
        }
        committed.evaluations.sort_by_key(|e| e.index);
        committed.log.flush()?;
        Ok(())
    }

    /// Evaluations logged so far.
    pub fn count(&self) -> usize {
        self.committed.lock().unwrap().evaluations.len()
    }
}
