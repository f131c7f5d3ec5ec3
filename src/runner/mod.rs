//! One run of a scene with its outputs: the recording, the CSV table, the comparison and the
//! summary. The CLI, the sweeps and the tests call this same code. It draws nothing on the
//! terminal: progress goes to a callback.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Context;

use crate::ground::Ground;
use crate::law::Controller;
use crate::metrics::{Metrics, SlipComparison};
use crate::output::{PartialFile, RunLock, commit_run, remove_dead_partials};
use crate::record::{CsvRecorder, RecordingSetup, RerunRecorder, RerunSinks, RrdTarget};
use crate::robot::RobotModel;
use crate::sample::{Sample, Status};
use crate::scene::Scene;
use crate::sim::Simulation;
use crate::summary::Summary;
use crate::trajectory::Trajectory;

mod batch;
pub use batch::{BatchRun, batch_key, batches, run_batch, score_batch};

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

/// The per-sample outputs of a run while it goes: the recording and the CSV, each written
/// under its `.partial` name until [`Recorders::finish`].
struct Recorders {
    rerun: Option<RerunRecorder>,
    csv: Option<CsvRecorder>,
    rrd_file: Option<PartialFile>,
    csv_file: Option<PartialFile>,
    every: usize,
}

impl Recorders {
    /// Opens what `options` asks for.
    fn open(
        scene: &Scene,
        model: &RobotModel,
        ground: &Ground,
        options: &RunOptions,
        paths: &OutputPaths,
    ) -> anyhow::Result<Self> {
        let rrd_file = options
            .rrd
            .then(|| PartialFile::new(&paths.rrd))
            .transpose()?;
        let csv_file = options
            .csv
            .then(|| PartialFile::new(&paths.csv))
            .transpose()?;
        let sinks = RerunSinks {
            file: rrd_file.as_ref().map(|f| RrdTarget {
                write_to: f.partial().to_path_buf(),
                name: f.path().to_path_buf(),
            }),
            connect: options.connect.clone(),
            spawn: options.spawn,
        };
        let rerun = if sinks.any() {
            Some(RerunRecorder::new(
                &sinks,
                &recording_setup(scene),
                model,
                ground,
            )?)
        } else {
            None
        };
        let csv = match &csv_file {
            Some(f) => Some(CsvRecorder::create(
                f.partial(),
                f.path(),
                scene.analytic.enabled,
                scene.sensors.enabled,
            )?),
            None => None,
        };
        Ok(Recorders {
            rerun,
            csv,
            rrd_file,
            csv_file,
            every: scene.steps_per_record(),
        })
    }

    /// Records a sample if it falls on the record rate (or is the last).
    fn push(&mut self, sample: &Sample) -> Result<(), Stop> {
        if sample.step.is_multiple_of(self.every) || sample.last {
            if let Some(r) = self.rerun.as_mut() {
                r.push(sample)?;
                if let Some(e) = r.file_error() {
                    return Err(Stop::RecordingFailed(e));
                }
            }
            if let Some(c) = self.csv.as_mut() {
                c.push(sample)?;
            }
        }
        Ok(())
    }

    /// Finishes both files (the recording gets its footer whatever happened); their
    /// temporary files come back to be committed with the rest of the run. A recording that
    /// could not be written is left out (its error in [`Recorded::rrd_error`]), so that the
    /// CSV and the summary are still written.
    fn finish(self) -> anyhow::Result<Recorded> {
        let rerun_done = self.rerun.map(RerunRecorder::finish).transpose();
        let csv_done = self.csv.map(CsvRecorder::finish).transpose();
        let (rrd, warnings, rrd_error) = match rerun_done {
            Ok(warning) => (self.rrd_file, warning.flatten().into_iter().collect(), None),
            Err(e) => (None, Vec::new(), Some(format!("{e:#}"))),
        };
        csv_done?;
        Ok(Recorded {
            rrd,
            csv: self.csv_file,
            warnings,
            rrd_error,
        })
    }
}

/// What [`Recorders::finish`] leaves to commit.
struct Recorded {
    rrd: Option<PartialFile>,
    csv: Option<PartialFile>,
    warnings: Vec<String>,
    /// Why the recording could not be written.
    rrd_error: Option<String>,
}

/// Why a run stopped before its end.
enum Stop {
    /// The `.rrd` file could not be written (the message names it and the OS error).
    RecordingFailed(String),
    Failed(anyhow::Error),
}

impl From<anyhow::Error> for Stop {
    fn from(e: anyhow::Error) -> Self {
        Stop::Failed(e)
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

/// One run's outputs while it goes: its files held and written, its figures of merit.
struct SceneRun<'a> {
    scene: &'a Scene,
    model: &'a RobotModel,
    options: &'a RunOptions,
    paths: OutputPaths,
    _name_held: RunLock,
    recorders: Recorders,
    metrics: Metrics,
    comparison: Option<SlipComparison>,
}

impl<'a> SceneRun<'a> {
    /// Takes the run's name in `options.out_dir` and opens its outputs.
    fn open(
        scene: &'a Scene,
        model: &'a RobotModel,
        ground: &Ground,
        options: &'a RunOptions,
    ) -> anyhow::Result<Self> {
        std::fs::create_dir_all(&options.out_dir).with_context(|| {
            format!(
                "cannot create output directory {}",
                options.out_dir.display()
            )
        })?;
        // One writer of this run's files at a time, from the first output to the commit; what
        // killed writers left is cleared first.
        let name_held = RunLock::acquire(&options.out_dir, &scene.name)?;
        remove_dead_partials(&options.out_dir);
        let paths = OutputPaths::new(&options.out_dir, scene);
        // Every output is written to a temporary file and committed with the others at the
        // end (`output::commit_run`): an earlier run's results stay until this run's are
        // complete, and a run that fails leaves them as they were.
        let recorders = Recorders::open(scene, model, ground, options, &paths)?;
        Ok(SceneRun {
            scene,
            model,
            options,
            paths,
            _name_held: name_held,
            recorders,
            metrics: Metrics::new(scene.physics.dt),
            comparison: scene
                .analytic
                .enabled
                .then(|| SlipComparison::new(scene.physics.dt, &scene.physics.slip_criterion())),
        })
    }

    /// Takes one sample into the figures and the files.
    fn add(&mut self, sample: &Sample) -> Result<(), Stop> {
        self.metrics.add(sample);
        if let Some(c) = self.comparison.as_mut() {
            c.add(sample);
        }
        self.recorders.push(sample)
    }

    /// Finishes the files and commits them with the summary of a run that ended as `result`
    /// after `steps` physics steps.
    fn finish(self, result: Result<Status, Stop>, steps: usize) -> anyhow::Result<RunReport> {
        let finished = self.recorders.finish();
        let status: Status = match result {
            Ok(status) => status,
            // Ends the run promptly; the CSV and the summary are still written.
            Err(Stop::RecordingFailed(e)) => Status::RecordingFailed(e),
            Err(Stop::Failed(e)) => return Err(e),
        };
        let recorded = finished?;
        let status = match (&recorded.rrd_error, status) {
            (Some(e), Status::Completed | Status::Interrupted) => {
                Status::RecordingFailed(e.clone())
            }
            (_, status) => status,
        };
        let summary = Summary::new(self.scene, self.model, status, steps, self.metrics);
        commit_outputs(
            summary,
            recorded,
            self.comparison,
            &self.paths,
            self.options,
        )
    }
}

/// Writes a finished run's summary (and comparison) beside what its recorders wrote, and
/// commits them all at once; a run whose recording failed never replaces an earlier run's
/// outputs.
fn commit_outputs(
    summary: Summary,
    recorded: Recorded,
    comparison: Option<SlipComparison>,
    paths: &OutputPaths,
    options: &RunOptions,
) -> anyhow::Result<RunReport> {
    // A run whose recording failed is not a complete run: it never replaces an earlier run's
    // outputs (the summary on disk vouches for them), and writes its CSV and summary only
    // where there were none.
    if matches!(summary.status, Status::RecordingFailed(_)) && paths.summary.exists() {
        let kept = format!(
            "the earlier run's outputs in {} are kept; this run's are not written",
            options.out_dir.display()
        );
        return Ok(RunReport {
            summary,
            rrd_path: None,
            csv_path: None,
            summary_path: None,
            comparison: None,
            warnings: recorded.warnings.into_iter().chain([kept]).collect(),
        });
    }
    let mut files: Vec<PartialFile> = recorded.rrd.into_iter().chain(recorded.csv).collect();
    let rrd_written = options.rrd && recorded.rrd_error.is_none();
    let csv_written = options.csv;
    if let Some(c) = &comparison {
        let file = PartialFile::new(&paths.compare)?;
        write_file(&file, serde_json::to_string_pretty(c)?)?;
        files.push(file);
    }
    let summary_file = PartialFile::new(&paths.summary)?;
    write_file(&summary_file, serde_json::to_string_pretty(&summary)?)?;
    let stale = [paths.rrd.clone(), paths.csv.clone(), paths.compare.clone()];
    let (_, summary_path) = commit_run(files, summary_file, &stale)?;
    Ok(RunReport {
        comparison: comparison.map(|c| (c, paths.compare.clone())),
        summary,
        rrd_path: rrd_written.then(|| paths.rrd.clone()),
        csv_path: csv_written.then(|| paths.csv.clone()),
        summary_path: Some(summary_path),
        warnings: recorded.warnings,
    })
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
    let mut metrics = Metrics::new(scene.physics.dt);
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

/// Writes `contents` to a pending output, naming the final file in the error.
fn write_file(file: &PartialFile, contents: String) -> anyhow::Result<()> {
    std::fs::write(file.partial(), contents)
        .with_context(|| format!("cannot write {}", file.path().display()))
}
