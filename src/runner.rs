//! One run of a scene with its outputs: the recording, the CSV table, the summary and a
//! progress bar. The CLI and the tests call this same code.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use anyhow::Context;

use crate::metrics::SlipComparison;
use crate::record::{CsvRecorder, RerunRecorder, RerunSinks, Summary};
use crate::robot::RobotModel;
use crate::scene::Scene;
use crate::sim::{Simulation, Status};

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
    /// Show a progress bar (only ever drawn on a terminal).
    pub progress: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            out_dir: PathBuf::from("out"),
            rrd: true,
            connect: None,
            spawn: false,
            csv: true,
            progress: true,
        }
    }
}

/// The files a run wrote.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// The summary (also written to `summary_path`).
    pub summary: Summary,
    /// `<out>/<scene>.rrd`, if written.
    pub rrd_path: Option<PathBuf>,
    /// `<out>/<scene>.csv`, if written.
    pub csv_path: Option<PathBuf>,
    /// `<out>/<scene>.summary.json`.
    pub summary_path: PathBuf,
    /// Analytic vs physics slip, when the analytic models ran (also written to
    /// `<out>/<scene>.compare.json`).
    pub comparison: Option<(SlipComparison, PathBuf)>,
}

/// Output paths of a scene in a directory.
pub fn output_paths(dir: &Path, scene: &Scene) -> (PathBuf, PathBuf, PathBuf) {
    (
        dir.join(format!("{}.rrd", scene.name)),
        dir.join(format!("{}.csv", scene.name)),
        dir.join(format!("{}.summary.json", scene.name)),
    )
}

/// Loads the scene's robot; errors name the scene file, the key and the URDF.
pub fn load_robot(scene: &Scene) -> anyhow::Result<RobotModel> {
    RobotModel::load(&scene.robot, &scene.robot.urdf).map_err(|e| {
        let key = match e {
            crate::robot::RobotError::Read { .. } => "robot.urdf: ",
            crate::robot::RobotError::Invalid { .. } => "",
        };
        anyhow::anyhow!("{}: {key}{e}", scene.file.display())
    })
}

/// Runs a scene to the end (or until `interrupt` is set) and writes its outputs. The summary
/// is written last, so a summary on disk means the other files are complete.
pub fn run_scene(
    scene: &Scene,
    model: &RobotModel,
    options: &RunOptions,
    interrupt: &AtomicBool,
) -> anyhow::Result<RunReport> {
    std::fs::create_dir_all(&options.out_dir).with_context(|| {
        format!(
            "cannot create output directory {}",
            options.out_dir.display()
        )
    })?;
    let (rrd_path, csv_path, summary_path) = output_paths(&options.out_dir, scene);
    // Stale outputs of this scene must not stand beside (or be vouched for by) this run's
    // summary. The CSV and the recording are written under `.partial` names and renamed only
    // once complete, so a failed run leaves nothing that looks complete.
    let compare_path = options.out_dir.join(format!("{}.compare.json", scene.name));
    for stale in [&summary_path, &compare_path, &rrd_path, &csv_path] {
        match std::fs::remove_file(stale) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(anyhow::anyhow!("cannot replace {}: {e}", stale.display()));
            }
            _ => {}
        }
    }
    let partial = |p: &Path| {
        let mut name = p.as_os_str().to_owned();
        name.push(".partial");
        PathBuf::from(name)
    };
    let (rrd_partial, csv_partial) = (partial(&rrd_path), partial(&csv_path));

    let mut sim = Simulation::new(scene, model);
    let sinks = RerunSinks {
        file: options.rrd.then(|| rrd_partial.clone()),
        connect: options.connect.clone(),
        spawn: options.spawn,
    };
    let mut rerun = if sinks.file.is_some() || sinks.connect.is_some() || sinks.spawn {
        Some(RerunRecorder::new(
            &sinks,
            scene,
            model,
            sim.world().surface(),
        )?)
    } else {
        None
    };
    let mut csv = if options.csv {
        Some(CsvRecorder::create(&csv_partial, scene.analytic.enabled)?)
    } else {
        None
    };
    let progress = if options.progress && std::io::stderr().is_terminal() {
        let bar = indicatif::ProgressBar::new(sim.total_steps() as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{prefix} [{bar:30}] {percent:>3}% t = {msg} ({eta} left)",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        bar.set_prefix(scene.name.clone());
        bar
    } else {
        indicatif::ProgressBar::hidden()
    };

    let every = scene.steps_per_record();
    let threshold = scene.physics.slip_threshold;
    let mut comparison = scene
        .analytic
        .enabled
        .then(|| SlipComparison::new(scene.physics.dt, threshold));
    let result = sim.run(interrupt, |sample, world, last| -> anyhow::Result<()> {
        if let Some(c) = comparison.as_mut() {
            c.add(sample, threshold);
        }
        if sample.step.is_multiple_of(every) || last {
            if let Some(r) = rerun.as_mut() {
                r.push(sample, &world.body_poses())?;
            }
            if let Some(c) = csv.as_mut() {
                c.push(sample)?;
            }
        }
        if sample.step.is_multiple_of(1000) {
            progress.set_position(sample.step as u64);
            progress.set_message(format!("{:.1} s", sample.t));
        }
        Ok(())
    });
    progress.finish_and_clear();
    // Finish the files whatever happened, so the recording gets its footer.
    let rerun_done = rerun.map(RerunRecorder::finish).transpose();
    let csv_done = csv.map(CsvRecorder::finish).transpose();
    let status: Status = result?;
    rerun_done?;
    csv_done?;
    let finalize = |from: &Path, to: &Path| {
        std::fs::rename(from, to).with_context(|| format!("cannot write {}", to.display()))
    };
    if options.rrd {
        finalize(&rrd_partial, &rrd_path)?;
    }
    if options.csv {
        finalize(&csv_partial, &csv_path)?;
    }

    let summary = Summary::new(
        scene,
        model,
        status,
        sim.steps_taken(),
        sim.metrics().clone(),
    );
    let comparison = match comparison {
        Some(c) => {
            let path = compare_path.clone();
            std::fs::write(&path, serde_json::to_string_pretty(&c)?)
                .with_context(|| format!("cannot write {}", path.display()))?;
            Some((c, path))
        }
        None => None,
    };
    summary.write(&summary_path)?;
    Ok(RunReport {
        comparison,
        summary,
        rrd_path: options.rrd.then_some(rrd_path),
        csv_path: options.csv.then_some(csv_path),
        summary_path,
    })
}
