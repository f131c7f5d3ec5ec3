//! Gain tuning under slip (the paper's sec. 6 future work): candidates of controller (or any
//! numeric scene) parameters are scored on a set of cases in contact physics, by a
//! multi-objective evolutionary algorithm (NSGA-II, `moors`) for a Pareto front or by CMA-ES
//! (`cmaes`) for one weighted score.
//!
//! Each evaluation runs the cases as `twmr run` would ([`score_scene`](crate::runner::score_scene), the same deterministic
//! simulation), in parallel. Every evaluation is logged in `evaluations.csv` when its
//! generation is complete; a tune run again replays its optimizer from the seed and takes the
//! logged evaluations instead of running them, so an interrupted tune resumes where it
//! stopped and ends as an uninterrupted one would, at any `--jobs`.

mod batched;
mod evaluation;
mod file;
pub mod optimize;
pub mod outputs;
mod plots;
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
use crate::runner::{LawFactory, load_robot, score_scene_with};
use crate::scene::{Overrides, Scene};
use crate::summary::Summary;
pub use evaluation::{CaseResult, CaseRun, Evaluation, Evaluator, Feasibility};
use evaluation::{Committed, bits};
pub use spec::{Aggregate, Case, Method, Objective, Parameter, TuneSpec};

/// A case ready to run: its scene (with the case's overrides) and its robot, read once; a
/// candidate is this scene with the parameters' values applied ([`Scene::apply`]).
struct PreparedCase {
    case: Case,
    scene: Scene,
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
    /// What `tune.json` holds: the spec and every case's resolved scene (and a user's law).
    setup: serde_json::Value,
    /// A user's law in place of the built-in controller.
    law: Option<LawFactory>,
    /// Runs per world when a generation is scored ([`Self::with_batch`]).
    batch: usize,
}

/// The parameters' values in the cases' scenes, which every case must share: the "default"
/// of evaluation 0 and of the validation is one set of gains.
fn defaults_of(
    spec: &TuneSpec,
    cases: &[PreparedCase],
    holdout: &[PreparedCase],
) -> anyhow::Result<Vec<f64>> {
    let mut defaults: Vec<f64> = Vec::new();
    for (n, c) in cases.iter().chain(holdout).enumerate() {
        for (i, p) in spec.parameters.iter().enumerate() {
            let value = c.scene.number_at(&p.key).with_context(|| {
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
    Ok(defaults)
}

impl Tune {
    /// What `tune.json` holds, to tell a resumed tune from another setup: the spec (its
    /// cases' scene files by their canonical paths), every case's resolved scene and every
    /// robot as loaded. Every case must take every parameter, at its bounds too (a bad key
    /// is an error now, not at the first candidate).
    fn setup(&self) -> anyhow::Result<serde_json::Value> {
        let tune = self;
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
        Ok(serde_json::json!({
            "twmr_sim": env!("CARGO_PKG_VERSION"),
            "spec": spec,
            "scenes": scenes,
            "robots": robots,
        }))
    }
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
                    let scene = Scene::load(&case.scene, &case.overrides)?;
                    let model = load_robot(&scene)?;
                    Ok(PreparedCase {
                        case: case.clone(),
                        scene,
                        model,
                    })
                })
                .collect()
        };
        let cases = prepare(&spec.cases)?;
        let holdout = prepare(&spec.holdout)?;
        let defaults = defaults_of(&spec, &cases, &holdout)?;
        let tune = Tune {
            dir: out.join(format!("{}.tune", spec.name)),
            defaults,
            cases,
            holdout,
            setup: serde_json::Value::Null,
            law: None,
            batch: 1,
            spec,
        };
        let setup = tune.setup()?;
        Ok(Tune { setup, ..tune })
    }

    /// The same tune with a user's law deciding in every case in place of the built-in
    /// controller; the parameters are scene keys it reads from the scene it is made for (e.g.
    /// `controller.k1`). The law's name is part of the tune's setup: a tune resumed with
    /// another law is refused (`--force` starts it again).
    pub fn with_law(mut self, law: LawFactory) -> Self {
        if let Some(setup) = self.setup.as_object_mut() {
            setup.insert("law".into(), law.name.clone().into());
        }
        self.law = Some(law);
        self
    }

    fn bound_values(&self, u: f64) -> Vec<f64> {
        self.spec.parameters.iter().map(|p| p.value_at(u)).collect()
    }

    /// The scene of `case` with the parameters at `values`.
    fn scene_of(&self, case: &PreparedCase, values: &[f64]) -> anyhow::Result<Scene> {
        let mut overrides = Overrides::default();
        for (p, v) in self.spec.parameters.iter().zip(values) {
            overrides.push(p.key.clone(), p.toml_value(*v));
        }
        Ok(case.scene.apply(&overrides)?)
    }

    /// Runs `case` with `values`.
    fn run_case(
        &self,
        case: &PreparedCase,
        values: &[f64],
        interrupt: &AtomicBool,
    ) -> anyhow::Result<Summary> {
        let scene = self.scene_of(case, values)?;
        Ok(score_scene_with(
            &scene,
            &case.model,
            self.law.as_ref(),
            interrupt,
        ))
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
        let (plots, warnings) = plots::write_plots(&self.spec, evaluations, &validation, &self.dir);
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
