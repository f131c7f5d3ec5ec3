//! One run's outputs while it goes: the recording and the CSV under their `.partial` names,
//! the figures of merit, and the commit of them all with the summary at the end.

use anyhow::Context;

use super::{OutputPaths, RunOptions, RunReport, recording_setup};
use crate::ground::Ground;
use crate::metrics::{Metrics, SlipComparison};
use crate::output::{PartialFile, RunLock, commit_run, remove_dead_partials};
use crate::record::{CsvRecorder, McapRecorder, RerunRecorder, RerunSinks, RrdTarget};
use crate::robot::RobotModel;
use crate::sample::{Sample, Status};
use crate::scene::Scene;
use crate::summary::Summary;

/// The per-sample outputs of a run while it goes: the recording and the CSV, each written
/// under its `.partial` name until [`Recorders::finish`].
pub(super) struct Recorders {
    rerun: Option<RerunRecorder>,
    csv: Option<CsvRecorder>,
    mcap: Option<McapRecorder>,
    rrd_file: Option<PartialFile>,
    csv_file: Option<PartialFile>,
    mcap_file: Option<PartialFile>,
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
        let mcap_file = options
            .mcap
            .then(|| PartialFile::new(&paths.mcap))
            .transpose()?;
        let mcap = match &mcap_file {
            Some(f) => Some(McapRecorder::create(f.partial(), f.path(), model)?),
            None => None,
        };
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
            mcap,
            rrd_file,
            csv_file,
            mcap_file,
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
            if let Some(m) = self.mcap.as_mut() {
                m.push(sample)?;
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
        let mcap_done = self.mcap.map(McapRecorder::finish).transpose();
        let (rrd, warnings, rrd_error) = match rerun_done {
            Ok(warning) => (self.rrd_file, warning.flatten().into_iter().collect(), None),
            Err(e) => (None, Vec::new(), Some(format!("{e:#}"))),
        };
        csv_done?;
        mcap_done?;
        Ok(Recorded {
            rrd,
            csv: self.csv_file,
            mcap: self.mcap_file,
            warnings,
            rrd_error,
        })
    }
}

/// What [`Recorders::finish`] leaves to commit.
struct Recorded {
    rrd: Option<PartialFile>,
    csv: Option<PartialFile>,
    mcap: Option<PartialFile>,
    warnings: Vec<String>,
    /// Why the recording could not be written.
    rrd_error: Option<String>,
}

/// Why a run stopped before its end.
pub(crate) enum Stop {
    /// The `.rrd` file could not be written (the message names it and the OS error).
    RecordingFailed(String),
    Failed(anyhow::Error),
}

impl From<anyhow::Error> for Stop {
    fn from(e: anyhow::Error) -> Self {
        Stop::Failed(e)
    }
}

/// One run's outputs while it goes: its files held and written, its figures of merit. It keeps
/// its own copies of the scene, robot and options (once per run), so that a stepped
/// [`crate::stepping::Sim`] can hold it.
pub(crate) struct SceneRun {
    scene: Scene,
    model: RobotModel,
    options: RunOptions,
    paths: OutputPaths,
    _name_held: RunLock,
    recorders: Recorders,
    metrics: Metrics,
    comparison: Option<SlipComparison>,
}

impl SceneRun {
    /// Takes the run's name in `options.out_dir` and opens its outputs.
    pub(crate) fn open(
        scene: &Scene,
        model: &RobotModel,
        ground: &Ground,
        options: &RunOptions,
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
            scene: scene.clone(),
            model: model.clone(),
            options: options.clone(),
            paths,
            _name_held: name_held,
            recorders,
            metrics: Metrics::of_scene(scene),
            comparison: scene.analytic.enabled.then(|| {
                SlipComparison::new(scene.physics.dt, &scene.physics.slip_criterion())
                    .on_ground(&scene.ground)
            }),
        })
    }

    /// Takes one sample into the figures and the files.
    pub(crate) fn add(&mut self, sample: &Sample) -> Result<(), Stop> {
        self.metrics.add(sample);
        if let Some(c) = self.comparison.as_mut() {
            c.add(sample);
        }
        self.recorders.push(sample)
    }

    /// Finishes the files and commits them with the summary of a run that ended as `result`
    /// after `steps` physics steps.
    pub(crate) fn finish(
        self,
        result: Result<Status, Stop>,
        steps: usize,
    ) -> anyhow::Result<RunReport> {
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
        let summary = Summary::new(&self.scene, &self.model, status, steps, self.metrics);
        commit_outputs(
            summary,
            recorded,
            self.comparison,
            &self.paths,
            &self.options,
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
            mcap_path: None,
            summary_path: None,
            comparison: None,
            warnings: recorded.warnings.into_iter().chain([kept]).collect(),
        });
    }
    let mut files: Vec<PartialFile> = recorded
        .rrd
        .into_iter()
        .chain(recorded.csv)
        .chain(recorded.mcap)
        .collect();
    let rrd_written = options.rrd && recorded.rrd_error.is_none();
    let csv_written = options.csv;
    let mcap_written = options.mcap;
    if let Some(c) = &comparison {
        let file = PartialFile::new(&paths.compare)?;
        write_file(&file, serde_json::to_string_pretty(c)?)?;
        files.push(file);
    }
    let summary_file = PartialFile::new(&paths.summary)?;
    write_file(&summary_file, serde_json::to_string_pretty(&summary)?)?;
    let stale = [
        paths.rrd.clone(),
        paths.csv.clone(),
        paths.mcap.clone(),
        paths.compare.clone(),
    ];
    let (_, summary_path) = commit_run(files, summary_file, &stale)?;
    Ok(RunReport {
        comparison: comparison.map(|c| (c, paths.compare.clone())),
        summary,
        rrd_path: rrd_written.then(|| paths.rrd.clone()),
        csv_path: csv_written.then(|| paths.csv.clone()),
        mcap_path: mcap_written.then(|| paths.mcap.clone()),
        summary_path: Some(summary_path),
        warnings: recorded.warnings,
    })
}

/// Writes `contents` to a pending output, naming the final file in the error.
fn write_file(file: &PartialFile, contents: String) -> anyhow::Result<()> {
    std::fs::write(file.partial(), contents)
        .with_context(|| format!("cannot write {}", file.path().display()))
}
