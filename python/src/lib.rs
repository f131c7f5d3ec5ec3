//! `twmr._twmr`: the native half of the Python package `twmr` (python/twmr/ is the other).
//! Thin: each function or class here calls the crate's own (`twmr_sim`), so that Python and
//! the command line run the same code on the same files; errors become `twmr.TwmrError`
//! with the message the command line prints.

mod convert;
mod observation;
mod stepping;
mod studies;

use std::path::Path;

use pyo3::prelude::*;

pyo3::create_exception!(
    _twmr,
    TwmrError,
    pyo3::exceptions::PyException,
    "An error of twmr: a scene, a URDF, an override, an output path; the message names the file, the key and what was expected."
);

/// `e` as a `TwmrError` with its whole chain on one line, as the command line prints it.
pub(crate) fn error(e: impl Into<anyhow::Error>) -> PyErr {
    TwmrError::new_err(twmr_sim::input::error_line(&e.into()))
}

/// The scene in `path` with `overrides` (`KEY=VALUE`, as `--set` takes them).
pub(crate) fn load_scene(path: &Path, overrides: &[String]) -> PyResult<twmr_sim::Scene> {
    twmr_sim::Scene::load(path, overrides).map_err(error)
}

/// The observation's fields: `(name, values, unit, meaning)`, in row order.
#[pyfunction]
fn observation_fields() -> Vec<(&'static str, usize, &'static str, &'static str)> {
    observation::fields()
}

/// The files the package carries (path relative to a data folder, text): the environment's
/// scene and the robot it drives, as they are in the repository.
#[pyfunction]
fn bundled_files() -> Vec<(&'static str, &'static str)> {
    vec![
        (
            "scenes/gym/slip_tracking.toml",
            include_str!("../../scenes/gym/slip_tracking.toml"),
        ),
        ("robots/twmr.urdf", include_str!("../../robots/twmr.urdf")),
    ]
}

/// The version of the crate the package was built from.
#[pyfunction]
fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

#[pymodule]
fn _twmr(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("TwmrError", m.py().get_type::<TwmrError>())?;
    m.add_function(wrap_pyfunction!(observation_fields, m)?)?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    m.add_function(wrap_pyfunction!(bundled_files, m)?)?;
    m.add_function(wrap_pyfunction!(studies::run, m)?)?;
    m.add_function(wrap_pyfunction!(studies::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(studies::tune, m)?)?;
    m.add_class::<stepping::RawSim>()?;
    m.add_class::<stepping::RawSimBatch>()?;
    Ok(())
}
