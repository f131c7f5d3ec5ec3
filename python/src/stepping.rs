//! `twmr._twmr.Sim` and `twmr._twmr.SimBatch`: the stepping API of the crate
//! (`twmr_sim::stepping`) with observations as numpy rows ([`crate::observation`]). The
//! Python package wraps them (`twmr.Sim`, `twmr.SimBatch`) with named actions and fields.

use std::sync::{Mutex, MutexGuard};

use numpy::{PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;

use twmr_sim::stepping::{Observation, Sim, SimBatch};
use twmr_sim::{Action, Sample};

use crate::convert::action;

use crate::observation::{Instant, fill, width};
use crate::{error, load_scene};

/// One observation's row as a list of floats (cheaper than an array for one row: a law in
/// Python reads its fields as Python floats).
fn row(o: &Observation, last: Option<&Sample>) -> Vec<f64> {
    let mut values = vec![0.0; width()];
    fill(
        &mut values,
        &Instant {
            measurement: &o.measurement,
            reference: &o.reference,
            last,
        },
    );
    values
}

fn rows<'py>(py: Python<'py>, batch: &SimBatch) -> Bound<'py, PyArray2<f64>> {
    let (n, observations) = (width(), batch.observations());
    let mut values = vec![0.0; n * observations.len()];
    for (k, (chunk, o)) in values.chunks_mut(n).zip(observations).enumerate() {
        fill(
            chunk,
            &Instant {
                measurement: &o.measurement,
                reference: &o.reference,
                last: batch.last_sample(k),
            },
        );
    }
    numpy::ndarray::Array2::from_shape_vec((observations.len(), n), values)
        .map(|a| PyArray2::from_owned_array(py, a))
        .expect("one row of the width per observation")
}

fn json(value: &impl serde::Serialize) -> String {
    serde_json::to_string(value).unwrap_or_default()
}

/// A scene stepped from Python.
#[pyclass(module = "twmr._twmr")]
pub struct RawSim {
    // A Mutex makes the class Sync, as PyO3 asks; Python holds one reference at a time.
    sim: Mutex<Sim>,
}

impl RawSim {
    fn lock(&self) -> MutexGuard<'_, Sim> {
        self.sim.lock().unwrap_or_else(|e| e.into_inner())
    }
}

#[pymethods]
impl RawSim {
    #[new]
    #[pyo3(signature = (scene, overrides))]
    fn new(py: Python<'_>, scene: std::path::PathBuf, overrides: Vec<String>) -> PyResult<Self> {
        let scene = load_scene(&scene, &overrides)?;
        let sim = py.detach(|| Sim::new(scene)).map_err(error)?;
        Ok(RawSim {
            sim: Mutex::new(sim),
        })
    }

    fn reset<'py>(&self, py: Python<'py>) -> Vec<f64> {
        let mut guard = self.lock();
        let sim: &mut Sim = &mut guard;
        let o = *py.detach(|| sim.reset());
        row(&o, None)
    }

    /// Steps `n` times with the action `(kind, a, b)` (n > 1: the same action held, between
    /// control updates say); the row after the last step.
    fn step<'py>(&self, py: Python<'py>, kind: u8, a: f64, b: f64, n: usize) -> PyResult<Vec<f64>> {
        let action = action(kind, a, b)?;
        let mut guard = self.lock();
        let sim: &mut Sim = &mut guard;
        let o = py.detach(|| {
            for _ in 0..n {
                if sim.status().is_some() {
                    break;
                }
                sim.step(action);
            }
            *sim.observation()
        });
        Ok(row(&o, sim.last_sample()))
    }

    fn observation(&self) -> Vec<f64> {
        let sim = self.lock();
        row(sim.observation(), sim.last_sample())
    }

    /// `None` while the run goes on, else `(name, reason)`.
    fn status(&self) -> Option<(String, String)> {
        self.lock().status().map(status)
    }

    fn summary(&self) -> String {
        json(&self.lock().summary())
    }

    fn scene(&self) -> String {
        json(self.lock().scene())
    }

    fn steps_per_control(&self) -> usize {
        self.lock().scene().steps_per_control()
    }

    /// Writes the run's files into `out` (`rrd`, `csv`), committed when the run ends.
    fn record(&self, out: std::path::PathBuf, rrd: bool, csv: bool) -> PyResult<()> {
        let options = twmr_sim::RunOptions {
            out_dir: out,
            rrd,
            csv,
            ..twmr_sim::RunOptions::default()
        };
        self.lock().record(&options).map_err(error)
    }

    /// Ends the recording (a run still going as interrupted): `(summary, csv, rrd,
    /// compare)` of what was written, or `None` without a recording.
    fn finish(&self, py: Python<'_>) -> PyResult<Option<crate::convert::Written>> {
        let mut guard = self.lock();
        let sim: &mut Sim = &mut guard;
        match py.detach(|| sim.finish()) {
            None => Ok(None),
            Some(report) => Ok(Some(crate::convert::written(report.map_err(error)?))),
        }
    }
}

/// `(name, reason)` of a status: `("completed", "")`, `("diverged", "…")`.
pub fn status(s: &twmr_sim::Status) -> (String, String) {
    let text = s.to_string();
    let name = s.name().to_string();
    let reason = text
        .strip_prefix(&name)
        .map(|r| r.trim_start_matches([':', ' ']).to_string())
        .unwrap_or(text);
    (name, reason)
}

/// Many scenes stepped at once in one world, from Python.
#[pyclass(module = "twmr._twmr")]
pub struct RawSimBatch {
    inner: Mutex<Batch>,
}

/// The batch and the actions of its next step.
struct Batch {
    batch: SimBatch,
    actions: Vec<Action>,
}

#[pymethods]
impl RawSimBatch {
    #[new]
    fn new(py: Python<'_>, scenes: Vec<(std::path::PathBuf, Vec<String>)>) -> PyResult<Self> {
        let scenes = (scenes.iter())
            .map(|(path, overrides)| load_scene(path, overrides))
            .collect::<PyResult<Vec<_>>>()?;
        let n = scenes.len();
        let batch = py.detach(|| SimBatch::new(scenes)).map_err(error)?;
        Ok(RawSimBatch {
            inner: Mutex::new(Batch {
                batch,
                actions: vec![Action::Builtin; n],
            }),
        })
    }

    fn __len__(&self) -> usize {
        self.lock().batch.len()
    }

    fn reset<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let mut guard = self.lock();
        let batch = &mut guard.batch;
        py.detach(|| {
            batch.reset();
        });
        rows(py, &guard.batch)
    }

    /// Restarts run `k` (with the scene `scene` and `overrides`, if given); its new row.
    #[pyo3(signature = (k, scene=None, overrides=Vec::new()))]
    fn reset_run<'py>(
        &self,
        py: Python<'py>,
        k: usize,
        scene: Option<std::path::PathBuf>,
        overrides: Vec<String>,
    ) -> PyResult<Vec<f64>> {
        let mut guard = self.checked(k)?;
        let batch = &mut guard.batch;
        let o = match scene {
            None => *py.detach(|| batch.reset_run(k)),
            Some(path) => {
                let scene = load_scene(&path, &overrides)?;
                *py.detach(|| batch.reset_run_with(k, scene))
                    .map_err(error)?
            }
        };
        Ok(row(&o, None))
    }

    /// `n` physics steps of every run: `kind` the action kind of all runs, `values` one
    /// `(a, b)` row per run. Returns the rows after them.
    fn step<'py>(
        &self,
        py: Python<'py>,
        kind: u8,
        values: PyReadonlyArray2<'py, f64>,
        n: usize,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let values = values.as_array();
        let mut guard = self.lock();
        let Batch { batch, actions } = &mut *guard;
        if values.shape() != [batch.len(), 2] {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "actions of shape {:?}: expected ({}, 2), one (a, b) row per run",
                values.shape(),
                batch.len()
            )));
        }
        for (slot, ab) in actions.iter_mut().zip(values.rows()) {
            *slot = action(kind, ab[0], ab[1])?;
        }
        py.detach(|| {
            for _ in 0..n {
                batch.step(actions);
            }
        });
        Ok(rows(py, batch))
    }

    fn observations<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.lock().batch)
    }

    fn status(&self, k: usize) -> PyResult<Option<(String, String)>> {
        Ok(self.checked(k)?.batch.status(k).map(status))
    }

    fn summary(&self, k: usize) -> PyResult<String> {
        Ok(json(&self.checked(k)?.batch.summary(k)))
    }

    fn finished(&self) -> bool {
        self.lock().batch.finished()
    }
}

impl RawSimBatch {
    fn lock(&self) -> MutexGuard<'_, Batch> {
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The batch, if it has a run `k`.
    fn checked(&self, k: usize) -> PyResult<MutexGuard<'_, Batch>> {
        let guard = self.lock();
        if k >= guard.batch.len() {
            return Err(pyo3::exceptions::PyIndexError::new_err(format!(
                "run {k}: the batch has {} runs",
                guard.batch.len()
            )));
        }
        Ok(guard)
    }
}
