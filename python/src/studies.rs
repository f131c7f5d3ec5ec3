//! `twmr._twmr.run`, `sweep` and `tune`: the command line's studies, called from Python with
//! the same files, keys and outputs. Each runs in a worker thread while the calling thread
//! waits with the GIL released and watches for Ctrl-C, which stops the study as the CLI's
//! does (a sweep or tune run again resumes).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use pyo3::prelude::*;

use twmr_sim::experiment::{ExperimentSpec, Outcome, Shard, Sweep, Variation};
use twmr_sim::runner::{RunOptions, load_robot, run_scene_with};
use twmr_sim::tune::{Tune, TuneSpec};
use twmr_sim::{Action, ControlInput, Controller};

use crate::convert::{Written, action, written};
use crate::observation::{Instant, fill, width};
use crate::{error, load_scene};

/// Runs `work` on a worker thread, the GIL released; Ctrl-C (a pending `KeyboardInterrupt`)
/// sets the flag `work` is given and is raised once `work` has returned.
fn interruptible<T: Send>(
    py: Python<'_>,
    interrupt: Arc<AtomicBool>,
    work: impl FnOnce(&AtomicBool) -> T + Send,
) -> PyResult<T> {
    std::thread::scope(|scope| {
        let flag = interrupt.clone();
        let worker = scope.spawn(move || work(&flag));
        let mut signal = None;
        while !worker.is_finished() {
            py.detach(|| std::thread::sleep(Duration::from_millis(20)));
            if signal.is_none()
                && let Err(e) = py.check_signals()
            {
                interrupt.store(true, Ordering::Relaxed);
                signal = Some(e);
            }
        }
        let out = py.detach(|| worker.join()).map_err(|_| {
            pyo3::exceptions::PyRuntimeError::new_err("twmr: the run's thread panicked")
        })?;
        match signal {
            Some(e) => Err(e),
            None => Ok(out),
        }
    })
}

/// A law written in Python: `update(row)` gets the observation row of the control update
/// and returns `(kind, a, b)`. An exception stops the run and is raised by `run`.
struct PythonLaw {
    update: Py<PyAny>,
    failure: Arc<std::sync::Mutex<Option<PyErr>>>,
    interrupt: Arc<AtomicBool>,
}

impl Controller for PythonLaw {
    fn update(&mut self, input: &ControlInput) -> Action {
        Python::attach(|py| {
            let mut row = vec![0.0; width()];
            fill(
                &mut row,
                &Instant {
                    measurement: input.measurement,
                    reference: input.reference,
                    last: None,
                },
            );
            let answer = self
                .update
                .call1(py, (row, input.dt))
                .and_then(|a| a.extract::<(u8, f64, f64)>(py))
                .and_then(|(kind, a, b)| action(kind, a, b));
            answer.unwrap_or_else(|e| {
                self.failure.lock().expect("not poisoned").get_or_insert(e);
                self.interrupt.store(true, Ordering::Relaxed);
                Action::Torque([0.0, 0.0])
            })
        })
    }
}

/// One scene run as `twmr run` runs it (`law`: a Python law in place of the built-in
/// controller). Returns the summary (JSON) and the paths written.
#[pyfunction]
#[pyo3(signature = (scene, overrides, out, rrd, csv, law=None, mcap=false))]
#[allow(clippy::too_many_arguments)]
pub fn run(
    py: Python<'_>,
    scene: PathBuf,
    overrides: Vec<String>,
    out: PathBuf,
    rrd: bool,
    csv: bool,
    law: Option<Py<PyAny>>,
    mcap: bool,
) -> PyResult<Written> {
    let scene = load_scene(&scene, &overrides)?;
    let model = py.detach(|| load_robot(&scene)).map_err(error)?;
    let options = RunOptions {
        out_dir: out,
        rrd,
        csv,
        mcap,
        ..RunOptions::default()
    };
    let interrupt = Arc::new(AtomicBool::new(false));
    let failure = Arc::new(std::sync::Mutex::new(None));
    let controller: Option<Box<dyn Controller>> = law.map(|update| {
        Box::new(PythonLaw {
            update,
            failure: failure.clone(),
            interrupt: interrupt.clone(),
        }) as Box<dyn Controller>
    });
    let report = interruptible(py, interrupt, |stop| {
        run_scene_with(&scene, &model, controller, &options, stop, |_| {})
    })?;
    if let Some(e) = failure.lock().expect("not poisoned").take() {
        return Err(e);
    }
    Ok(written(report.map_err(error)?))
}

/// A sweep as `twmr sweep` runs it. Returns the sweep's folder, and the counts of runs done,
/// failed and of this shard.
#[pyfunction]
#[pyo3(signature = (file, out, vary, overrides, jobs, batch, force, rrd, compare, shard, table))]
#[allow(clippy::too_many_arguments)]
pub fn sweep(
    py: Python<'_>,
    file: PathBuf,
    out: PathBuf,
    vary: Vec<String>,
    overrides: Vec<String>,
    jobs: usize,
    batch: usize,
    force: bool,
    rrd: bool,
    compare: bool,
    shard: Option<String>,
    table: Vec<String>,
) -> PyResult<(PathBuf, usize, usize, usize)> {
    let spec = sweep_spec(&file, &vary, overrides, compare, table).map_err(error)?;
    let shard = shard
        .as_deref()
        .map(Shard::parse)
        .transpose()
        .map_err(error)?;
    let sweep = Sweep::plan(&spec, &out).map_err(error)?;
    let options = RunOptions {
        rrd,
        ..RunOptions::default()
    };
    let interrupt = Arc::new(AtomicBool::new(false));
    let outcomes = interruptible(py, interrupt, |stop| {
        let outcomes =
            sweep.run_batched(&options, jobs, batch.max(1), shard, force, stop, |_| {})?;
        sweep.write_outputs(&outcomes, shard)?;
        anyhow::Ok(outcomes)
    })?
    .map_err(error)?;
    let mine = (0..sweep.runs.len())
        .filter(|&i| shard.is_none_or(|s| s.has(i)))
        .count();
    let done = outcomes.iter().filter(|o| o.done()).count();
    let failed = (outcomes.iter())
        .filter(|o| matches!(o, Outcome::Failed(_)))
        .count();
    Ok((sweep.dir.clone(), done, failed, mine))
}

/// The sweep of `file` as the command line builds it: an experiment file, or a scene with
/// `vary`, with `overrides`, `compare` and `table` on top.
fn sweep_spec(
    file: &Path,
    vary: &[String],
    overrides: Vec<String>,
    compare: bool,
    table: Vec<String>,
) -> anyhow::Result<ExperimentSpec> {
    let variations = (vary.iter())
        .map(|v| Variation::parse(v))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?;
    let mut spec = if ExperimentSpec::is_experiment_file(file) {
        ExperimentSpec::load(file)?
    } else if variations.is_empty() {
        anyhow::bail!(
            "{}: a scene needs vary={{KEY: VALUES}} to sweep (or give an experiment file)",
            file.display()
        );
    } else {
        ExperimentSpec::quick(file, &[], Vec::new())
    };
    spec.overrides.extend(overrides);
    if compare {
        spec.overrides.push("analytic.enabled=true".into());
    }
    spec.axes.extend(variations.into_iter().map(Into::into));
    if !table.is_empty() {
        spec.table = table;
    }
    Ok(spec)
}

/// A tune as `twmr tune` runs it. Returns its folder and the best feasible evaluation:
/// `(index, score, [(key, value)])`, or `None` if no candidate was feasible.
#[pyfunction]
#[pyo3(signature = (file, overrides, out, jobs, batch, force, evaluations, method))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
pub fn tune(
    py: Python<'_>,
    file: PathBuf,
    overrides: Vec<String>,
    out: PathBuf,
    jobs: usize,
    batch: usize,
    force: bool,
    evaluations: Option<usize>,
    method: Option<String>,
) -> PyResult<(PathBuf, bool, Option<(usize, f64, Vec<(String, f64)>)>)> {
    let mut spec = TuneSpec::load(&file, &overrides).map_err(error)?;
    if let Some(m) = &method {
        spec.set_method(m).map_err(error)?;
    }
    if let Some(n) = evaluations {
        spec.set_evaluations(n).map_err(error)?;
    }
    let tune = Tune::plan(spec, &out)
        .map_err(error)?
        .with_batch(batch.max(1));
    let interrupt = Arc::new(AtomicBool::new(false));
    let (interrupted, best) = interruptible(py, interrupt, |stop| {
        let report = tune.run(jobs, force, stop, |_, _| {})?;
        if report.interrupted {
            return anyhow::Ok((true, None));
        }
        let results = tune.write_results(&report, jobs, stop)?;
        anyhow::Ok((stop.load(Ordering::Relaxed), results.best))
    })?
    .map_err(error)?;
    let best = best.map(|b| {
        let keys = tune.spec.parameters.iter().map(|p| p.key.clone());
        (b.index, b.score, keys.zip(b.values.clone()).collect())
    });
    Ok((tune.dir.clone(), interrupted, best))
}
