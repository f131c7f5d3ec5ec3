//! One run of a scene with its outputs: the recording, the CSV table, the comparison and the
//! summary. The CLI, the sweeps and the tests call this same code. It draws nothing on the
//! terminal: progress goes to a callback.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Context;

use crate::law::Controller;
use crate::metrics::{Metrics, SlipComparison};
use crate::record::RecordingSetup;
use crate::robot::RobotModel;
use crate::scene::Scene;
use crate::sim::Simulation;
use crate::summary::Summary;
use crate::trajectory::Trajectory;

mod batch;
mod outputs;
pub use batch::{BatchRun, batch_key, batches, run_batch, score_batch};
pub(crate) use outputs::{SceneRun, Stop};

/// A user's control law for the runs of a study: its name (part of each run's inputs, so that a
/// sweep keeps only results of the same law) and how to make it for a scene and its robot.
#[derive(Clone)]
pub struct LawFactory {
    /// The law's name, e.g. `traction_control`.
    pub name: String,
    make: Arc<MakeLaw>,
}

/// How a [`LawFactory`] makes its law for one run.
type MakeLaw = dyn Fn(&Scene, &RobotModel) -> Box<dyn Controller> + Send + Sync;

impl LawFactory {
    /// The law `name`, made for each run by `make`.
    pub fn new(
        name: impl Into<String>,
        make: impl Fn(&Scene, &RobotModel) -> Box<dyn Controller> + Send + Sync + 'static,
    ) -> Self {
        LawFactory {
            name: name.into(),
            make: Arc::new(make),
        }
    }

    /// The law for one run.
    pub fn make(&self, scene: &Scene, model: &RobotModel) -> Box<dyn Controller> {
        (self.make)(scene, model)
    }
}

impl std::fmt::Debug for LawFactory {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "LawFactory({})", self.name)
    }
}

/// What to write, and where.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Output directory (created if missing).
    pub out_dir: PathBuf,
    /// Write `<scene>.rrd`.
    pub rrd: bool,
    /// Also stream to a running viewer at this URL.
    pub connect: Option<String>,
    /// Start a viewer and stream to it.
    pub spawn: bool,
    /// Write `<scene>.csv`.
    pub csv: bool,
    /// Write `<scene>.mcap`, a ROS 2 bag (docs/ros.md).
    pub mcap: bool,
    /// A control law of the user's in place of the built-in controller (`None`: built in).
    pub law: Option<LawFactory>,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            out_dir: PathBuf::from("out"),
            rrd: true,
            connect: None,
            spawn: false,
            csv: true,
            mcap: false,
            law: None,
        }
    }
}

/// How far a run has got, reported every [`PROGRESS_EVERY`] steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Physics steps taken.
    pub step: usize,
    /// Physics steps of the whole run.
    pub total_steps: usize,
    /// Simulated time (s).
    pub t: f64,
}

/// Steps between progress reports.
pub const PROGRESS_EVERY: usize = 1000;

/// The files a run wrote.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// The summary (also written to `summary_path`).
    pub summary: Summary,
    /// `<out>/<scene>.rrd`, if written.
    pub rrd_path: Option<PathBuf>,
    /// `<out>/<scene>.csv`, if written.
    pub csv_path: Option<PathBuf>,
    /// `<out>/<scene>.mcap`, if written.
    pub mcap_path: Option<PathBuf>,
    /// `<out>/<scene>.summary.json`; `None` when this run wrote nothing (its recording failed
    /// and an earlier run's outputs were kept).
    pub summary_path: Option<PathBuf>,
    /// Analytic vs physics slip, when the analytic models ran (also written to
    /// `<out>/<scene>.compare.json`).
    pub comparison: Option<(SlipComparison, PathBuf)>,
    /// Warnings for the user (a recording that did not flush in time).
    pub warnings: Vec<String>,
}

/// The output files of a scene in a directory.
#[derive(Debug, Clone)]
pub struct OutputPaths {
    /// `<scene>.rrd`.
    pub rrd: PathBuf,
    /// `<scene>.csv`.
    pub csv: PathBuf,
    /// `<scene>.mcap`.
    pub mcap: PathBuf,
    /// `<scene>.summary.json`.
    pub summary: PathBuf,
    /// `<scene>.compare.json`.
    pub compare: PathBuf,
}

impl OutputPaths {
    /// The outputs of `scene` in `dir`.
    pub fn new(dir: &Path, scene: &Scene) -> Self {
        let file = |ext: &str| dir.join(format!("{}.{ext}", scene.name));
        OutputPaths {
            rrd: file("rrd"),
            csv: file("csv"),
            mcap: file("mcap"),
            summary: file("summary.json"),
            compare: file("compare.json"),
        }
    }
}

/// Loads the scene's robot; errors name the scene file, the key and the URDF.
pub fn load_robot(scene: &Scene) -> anyhow::Result<RobotModel> {
    RobotModel::load(&scene.robot, &scene.robot.urdf).map_err(|e| {
        let key = e.scene_key().map(|k| format!("{k}: ")).unwrap_or_default();
        anyhow::anyhow!("{}: {key}{e}", scene.file.display())
    })
}

/// A flag that Ctrl-C sets, for [`run_scene`] and the sweeps to stop at.
pub fn interrupt_on_ctrl_c() -> anyhow::Result<Arc<AtomicBool>> {
    let interrupt = Arc::new(AtomicBool::new(false));
    let flag = interrupt.clone();
    ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed))
        .context("cannot install the Ctrl-C handler")?;
    Ok(interrupt)
}

/// What the recording of `scene` shows.
pub fn recording_setup(scene: &Scene) -> RecordingSetup {
    RecordingSetup {
        name: scene.name.clone(),
        trajectory: Trajectory::new(&scene.trajectory),
        duration: scene.duration,
        start: [scene.initial.x, scene.initial.y],
        analytic: scene.analytic.enabled,
        sensors: scene.sensors.enabled,
        torque_limits: scene.limiter.mode != crate::control::limiter::LimiterMode::Off,
        params: scene.record.clone(),
    }
}

/// Runs a scene to the end (or until `interrupt` is set) and writes its outputs;
/// `on_progress` hears every [`PROGRESS_EVERY`] steps. The summary is written last, so a
/// summary on disk means the other files are complete.
pub fn run_scene(
    scene: &Scene,
    model: &RobotModel,
    options: &RunOptions,
    interrupt: &AtomicBool,
    on_progress: impl FnMut(Progress),
) -> anyhow::Result<RunReport> {
    let law = options.law.as_ref().map(|f| f.make(scene, model));
    run_scene_with(scene, model, law, options, interrupt, on_progress)
}

/// [`run_scene`] with a control law of one's own deciding in place of the built-in controller
/// (`None`: the built-in one; `options.law` is not consulted): the same recording, CSV,
/// comparison and summary.
pub fn run_scene_with(
    scene: &Scene,
    model: &RobotModel,
    controller: Option<Box<dyn Controller>>,
    options: &RunOptions,
    interrupt: &AtomicBool,
    mut on_progress: impl FnMut(Progress),
) -> anyhow::Result<RunReport> {
    let mut sim = Simulation::new(scene, model);
    if let Some(controller) = controller {
        sim = sim.with_controller(controller);
    }
    let mut run = SceneRun::open(scene, model, sim.ground(), options)?;
    let total_steps = sim.total_steps();
    let result = sim.run(interrupt, |sample| -> Result<(), Stop> {
        run.add(sample)?;
        if sample.step.is_multiple_of(PROGRESS_EVERY) {
            on_progress(Progress {
                step: sample.step,
                total_steps,
                t: sample.t,
            });
        }
        Ok(())
    });
    run.finish(result, sim.steps_taken())
}

/// Runs a scene to the end (or until `interrupt` is set) for its figures only: no recording,
/// no files. The same simulation and metrics as [`run_scene`], so its summary is the one
/// `twmr run --no-rrd --no-csv` writes; a tune scores its candidates with it.
pub fn score_scene(scene: &Scene, model: &RobotModel, interrupt: &AtomicBool) -> Summary {
    score_scene_with(scene, model, None, interrupt)
}

/// [`score_scene`] with a user's law (`None`: the built-in controller).
pub fn score_scene_with(
    scene: &Scene,
    model: &RobotModel,
    law: Option<&LawFactory>,
    interrupt: &AtomicBool,
) -> Summary {
    let mut sim = Simulation::new(scene, model);
    if let Some(law) = law {
        sim = sim.with_controller(law.make(scene, model));
    }
    let mut metrics = Metrics::of_scene(scene);
    let status = sim.run(
        interrupt,
        |sample| -> Result<(), std::convert::Infallible> {
            metrics.add(sample);
            Ok(())
        },
    );
    let status = match status {
        Ok(status) => status,
        Err(never) => match never {},
    };
    Summary::new(scene, model, status, sim.steps_taken(), metrics)
}
