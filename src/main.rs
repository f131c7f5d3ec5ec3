//! `twmr`: the command line of twmr-sim. Parses arguments and calls the library; no physics
//! or control here.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use twmr_sim::experiment::{ExperimentSpec, Outcome, Shard, Sweep, Variation};
use twmr_sim::runner::{Progress, RunOptions, interrupt_on_ctrl_c, load_robot, run_scene};
use twmr_sim::sample::Status;
use twmr_sim::scene::Scene;

/// Simulate a three-wheeled mobile robot with wheel slip in contact physics (Rapier), driven by
/// the backstepping + sliding-mode controller of Dinh et al., recorded for the Rerun viewer.
#[derive(Parser)]
#[command(name = "twmr", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Options shared by `run` and `compare`.
#[derive(clap::Args)]
struct RunArgs {
    /// The scene file (TOML), e.g. scenes/circle.toml.
    scene: PathBuf,
    /// Output directory (created if missing).
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Override a scene value, e.g. --set ground.mu=0.2 --set limiter.mode=traction.
    /// The value is TOML (0.2, true, "paper", [1, 2]); a bare word is taken as a string.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// Write no .rrd recording.
    #[arg(long)]
    no_rrd: bool,
    /// Write no .csv table.
    #[arg(long)]
    no_csv: bool,
    /// Stream the recording to a running Rerun viewer (default URL rerun+http://127.0.0.1:9876/proxy),
    /// besides the .rrd file unless --no-rrd.
    #[arg(long, value_name = "URL", num_args = 0..=1, default_missing_value = "rerun+http://127.0.0.1:9876/proxy")]
    connect: Option<String>,
    /// Start a Rerun viewer (the `rerun` program on PATH) and stream to it.
    #[arg(long)]
    spawn: bool,
    /// Print the summary JSON to stdout at the end.
    #[arg(long)]
    print_summary: bool,
}

/// What `sweep` does besides running one.
#[derive(Subcommand)]
enum SweepAction {
    /// Join the folders of a sharded sweep (or of one run in parts) into the table, table.md
    /// and plots the unsharded sweep writes.
    Merge {
        /// The sweep folders (<out>/<name>.sweep of each shard); the first gets the outputs.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Write the outputs here instead.
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

#[derive(Subcommand)]
enum Command {
    /// Run one scene; write <out>/<scene>.rrd, .csv and .summary.json.
    Run(RunArgs),
    /// Run one scene with the analytic slip models beside the physics (twin and predictor):
    /// as `run`, plus analytic columns in the CSV and plots, and <out>/<scene>.compare.json.
    Compare(RunArgs),
    /// Run a sweep: a scene over every combination of varied values (--vary), or an experiment
    /// file (scenes/sweeps/*.toml), in parallel. Writes <out>/<name>.sweep/: table.csv, each
    /// run's files, sweep.json, and the file's plots and table.md. Resumes: runs whose results
    /// are there for the same inputs (scene, URDF and mesh content) are kept. A run that fails
    /// is a row with its error, and the sweep exits 1 once the table is written.
    /// `twmr sweep merge DIR...` joins shards.
    #[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
    Sweep {
        #[command(subcommand)]
        action: Option<SweepAction>,
        /// The scene file (with --vary) or the experiment file (TOML).
        #[arg(required = true)]
        file: Option<PathBuf>,
        /// A varied key: KEY=V1,V2,... or KEY=START:STOP:STEP, e.g. --vary ground.mu=0.1:0.7:0.1.
        /// Repeat for more keys (all combinations run).
        #[arg(long = "vary", value_name = "KEY=VALUES")]
        variations: Vec<String>,
        /// Override a scene value for every run (as for `run`).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
        /// Output directory (created if missing).
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Runs at once (0: one per core).
        #[arg(long, default_value_t = 0)]
        jobs: usize,
        /// Also write each run's .rrd recording.
        #[arg(long)]
        rrd: bool,
        /// Run the analytic slip models beside each run (as `compare`).
        #[arg(long)]
        compare: bool,
        /// Run every run again, even those whose results are there.
        #[arg(long)]
        force: bool,
        /// Run only every N-th run, starting at I (0 ≤ I < N), e.g. for a Slurm job array:
        /// --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT. Join with `sweep merge`.
        #[arg(long, value_name = "I/N")]
        shard: Option<String>,
        /// Metrics of a markdown table (table.md), comma-separated, e.g. rmse_position,slip_time_right.
        #[arg(long, value_name = "METRICS", value_delimiter = ',')]
        table: Vec<String>,
    },
    /// Tune gains under slip: score candidates on the tune file's cases in contact physics
    /// with NSGA-II (a Pareto front) or CMA-ES (one weighted score), in parallel. Writes
    /// <out>/<name>.tune/: evaluations.csv, best.toml, pareto.csv, validation.md and plots.
    /// Resumes from its evaluations.csv when run again.
    Tune {
        /// The tune file (TOML), e.g. scenes/tune/paper.toml.
        file: PathBuf,
        /// Override a scene value in every case (after the file's [set]).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
        /// Output directory (created if missing).
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Runs at once (0: one per core). The result does not depend on it.
        #[arg(long, default_value_t = 0)]
        jobs: usize,
        /// Start again, discarding the evaluations logged before.
        #[arg(long)]
        force: bool,
        /// Spend this many evaluations instead of the file's optimizer.evaluations (a quick
        /// look; a changed budget is another tune, so it needs --force over an earlier one).
        #[arg(long, value_name = "N")]
        evaluations: Option<usize>,
        /// Use this optimizer instead of the file's optimizer.method: nsga2 or cmaes.
        #[arg(long, value_name = "METHOD")]
        method: Option<String>,
    },
    /// Measure steps per second: raw Rapier stepping, the closed loop, the closed loop with the
    /// analytic models, and with recording at the scene's record rate.
    Bench {
        /// The scene to measure.
        #[arg(default_value = "scenes/circle_on_path.toml")]
        scene: PathBuf,
        /// Override a scene value (as for `run`), e.g. --set duration=60.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
        /// Repetitions of each measurement; the best is reported.
        #[arg(long, default_value_t = 3)]
        repeat: usize,
        /// Measure every combination of varied values (as for `sweep`), one after the other,
        /// into the table of --csv.
        #[arg(long = "vary", value_name = "KEY=VALUES", requires = "csv")]
        variations: Vec<String>,
        /// With --vary: the table to write (steps/s, real-time factor and figures of merit).
        #[arg(long, value_name = "FILE")]
        csv: Option<PathBuf>,
    },
    /// Check a scene and its URDF without running it (for scripts and editors): exit 0 and the
    /// resolved robot, or exit 2 and the error.
    Check {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Override a scene value (as for `run`).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
    },
    /// Plot one column of a result table (a sweep's or `bench --csv`'s) against another, one
    /// line per value of a third, as SVG.
    Plot {
        /// The table (CSV with a `name [unit]` header).
        table: PathBuf,
        /// Column on the x axis (with or without its ` [unit]`).
        #[arg(long)]
        x: String,
        /// Column on the y axis.
        #[arg(long)]
        y: String,
        /// Column whose values make one line each.
        #[arg(long)]
        series: Option<String>,
        /// Logarithmic x axis.
        #[arg(long)]
        log_x: bool,
        /// Logarithmic y axis.
        #[arg(long)]
        log_y: bool,
        /// Plot |y|.
        #[arg(long)]
        abs_y: bool,
        /// Title.
        #[arg(long, default_value = "")]
        title: String,
        /// An extra labelled point, LABEL=X,Y (repeatable), e.g. another engine's figure.
        #[arg(long = "point", value_name = "LABEL=X,Y")]
        points: Vec<String>,
        /// The plot to write: SVG, or PNG if it ends in .png.
        #[arg(long)]
        out: PathBuf,
    },
}

/// The longest error printed, in characters: a value echoed whole somewhere (a 100 KB
/// `--set`) is cut here at the latest.
const ERROR_LINE_LIMIT: usize = 2000;

fn main() -> ExitCode {
    // A file-size limit (`ulimit -f`) must fail the write with EFBIG, as a full disk fails it
    // with ENOSPC, instead of killing the process: the run then ends with its documented
    // status (recording_failed) and its summary.
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to "ignore", before any thread starts.
    unsafe {
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            let message = format!("{e:#}");
            eprintln!(
                "error: {}",
                twmr_sim::input::shorten(&message, ERROR_LINE_LIMIT)
            );
            // Bad input (scene, URDF, --set, --vary, an output path) exits 2, as clap does
            // for bad arguments, and so does a run refused because another process writes
            // the same run in the same folder; a failure while running exits 1.
            if e.downcast_ref::<BadInput>().is_some()
                || e.downcast_ref::<twmr_sim::output::RunBusy>().is_some()
            {
                ExitCode::from(2)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}

/// An error in what the user gave (a scene, its URDF, an override, a variation): exit code 2.
#[derive(Debug)]
struct BadInput(anyhow::Error);

impl std::fmt::Display for BadInput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:#}", self.0)
    }
}

impl std::error::Error for BadInput {}

/// Marks an error as bad input.
fn input<T, E: Into<anyhow::Error>>(result: Result<T, E>) -> anyhow::Result<T> {
    result.map_err(|e| BadInput(e.into()).into())
}

fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Run(args) => run_scene_command(args, false),
        Command::Compare(args) => run_scene_command(args, true),
        Command::Sweep {
            action: Some(SweepAction::Merge { dirs, out }),
            ..
        } => {
            let (outcomes, written, warnings) =
                input(twmr_sim::experiment::merge(&dirs, out.as_deref()))?;
            for w in &warnings {
                eprintln!("warning: {w}");
            }
            let done = outcomes.iter().filter(|o| o.done()).count();
            for f in &written {
                eprintln!("wrote {}", f.display());
            }
            eprintln!("{done} of {} runs have results", outcomes.len());
            Ok(if done < outcomes.len() {
                ExitCode::FAILURE
            } else {
                ExitCode::SUCCESS
            })
        }
        Command::Sweep {
            action: None,
            file,
            variations,
            mut overrides,
            out,
            jobs,
            rrd,
            compare,
            force,
            shard,
            table,
        } => {
            let file = file.expect("clap requires it without a subcommand");
            let variations = parse_variations(&file, &variations)?;
            if compare {
                overrides.push("analytic.enabled=true".into());
            }
            let mut spec = if ExperimentSpec::is_experiment_file(&file) {
                input(ExperimentSpec::load(&file))?
            } else if variations.is_empty() {
                return Err(BadInput(anyhow::anyhow!(
                    "{}: a scene needs --vary KEY=VALUES to sweep (or give an experiment file)",
                    file.display()
                ))
                .into());
            } else {
                ExperimentSpec::quick(&file, &[], Vec::new())
            };
            spec.overrides.extend(overrides);
            spec.axes.extend(variations.into_iter().map(Into::into));
            if !table.is_empty() {
                spec.table = table;
            }
            let shard = shard.map(|s| input(Shard::parse(&s))).transpose()?;
            let sweep = input(Sweep::plan(&spec, &out))?;
            if jobs > 1024 {
                return Err(BadInput(anyhow::anyhow!(
                    "--jobs {jobs}: expected at most 1024 (0: one per core)"
                ))
                .into());
            }
            let mine = (0..sweep.runs.len())
                .filter(|&i| shard.is_none_or(|s| s.has(i)))
                .count();
            if !force {
                for note in sweep.changes_since_last_run() {
                    eprintln!("note: {note}");
                }
            }
            let interrupt = interrupt_on_ctrl_c()?;
            let bar = progress_bar(mine, "{prefix} [{bar:30}] {pos}/{len} runs");
            bar.set_prefix(sweep.plan.name.clone());
            eprintln!(
                "{mine} runs of {}{}",
                file.display(),
                shard.map_or(String::new(), |s| format!(
                    " (shard {}/{} of {} runs)",
                    s.index,
                    s.count,
                    sweep.runs.len()
                ))
            );
            let options = RunOptions {
                rrd,
                ..RunOptions::default()
            };
            let outcomes = sweep.run(&options, jobs, shard, force, &interrupt, |n| {
                bar.set_position(n as u64)
            })?;
            bar.finish_and_clear();
            let (written, warnings) = sweep.write_outputs(&outcomes, shard)?;
            for w in &warnings {
                eprintln!("warning: {w}");
            }
            let kept = outcomes
                .iter()
                .filter(|o| matches!(o, Outcome::Kept(_)))
                .count();
            let finished = outcomes.iter().filter(|o| o.done()).count();
            let failed: Vec<(&str, &str)> = outcomes
                .iter()
                .zip(&sweep.plan.runs)
                .filter_map(|(o, r)| match o {
                    Outcome::Failed(e) => Some((r.name.as_str(), e.as_str())),
                    _ => None,
                })
                .collect();
            for f in &written {
                eprintln!("wrote {}", f.display());
            }
            eprintln!(
                "{finished} of {mine} runs done in {}{}",
                sweep.dir.display(),
                if kept > 0 {
                    format!(" ({kept} kept from before; --force runs them again)")
                } else {
                    String::new()
                }
            );
            if finished + failed.len() < mine {
                eprintln!(
                    "interrupted: {finished} of {mine} runs completed; the others are marked interrupted or not_started in the table, and running the sweep again resumes them"
                );
                return Ok(ExitCode::from(130));
            }
            if !failed.is_empty() {
                for (name, error) in failed.iter().take(10) {
                    eprintln!("error: run {name}: {error}");
                }
                eprintln!(
                    "error: {} of {mine} runs failed (status failed, and their error, in the table); the others completed",
                    failed.len()
                );
                return Ok(ExitCode::FAILURE);
            }
            let unrecorded = outcomes
                .iter()
                .filter(|o| {
                    o.result()
                        .is_some_and(|r| matches!(r.status, Status::RecordingFailed(_)))
                })
                .count();
            if unrecorded > 0 {
                eprintln!(
                    "error: {unrecorded} runs could not write their recording (status recording_failed in the table)"
                );
                return Ok(ExitCode::FAILURE);
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Bench {
            scene,
            overrides,
            repeat,
            variations,
            csv,
        } => {
            if let Some(csv) = csv {
                // Before minutes of measuring: a path that cannot take the table fails now.
                input(twmr_sim::output::output_target(&csv))?;
                let variations = parse_variations(&scene, &variations)?;
                let out = csv.parent().unwrap_or(std::path::Path::new("."));
                let spec = ExperimentSpec::quick(&scene, &overrides, variations);
                let plan = input(Sweep::plan(&spec, out))?;
                let bar = progress_bar(plan.runs.len(), "bench [{bar:30}] {pos}/{len} runs");
                let table = twmr_sim::bench::bench_table(&plan.runs, repeat, &csv, |n| {
                    bar.set_position(n as u64)
                })?;
                bar.finish_and_clear();
                eprintln!("wrote {}", table.display());
                return Ok(ExitCode::SUCCESS);
            }
            let scene = input(Scene::load(&scene, &overrides))?;
            let model = input(load_robot(&scene))?;
            print!("{}", twmr_sim::bench::bench(&scene, &model, repeat)?);
            Ok(ExitCode::SUCCESS)
        }
        Command::Tune {
            file,
            overrides,
            out,
            jobs,
            force,
            evaluations,
            method,
        } => tune_command(
            &file,
            &overrides,
            &out,
            jobs,
            force,
            (evaluations, method.as_deref()),
        ),
        Command::Check { scene, overrides } => {
            let scene = input(Scene::load(&scene, &overrides))?;
            let model = input(load_robot(&scene))?;
            for w in &model.warnings {
                eprintln!("warning: {}: {w}", model.urdf_path.display());
            }
            println!(
                "{}: ok · robot `{}`: {} bodies, {:.3} kg, R = {} m, a = {} m; {} s at dt = {} s ({} steps)",
                scene.file.display(),
                model.name,
                model.bodies.len(),
                model.mass(),
                model.wheel_radius(),
                model.half_track(),
                scene.duration,
                scene.physics.dt,
                scene.total_steps()
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Plot {
            table,
            x,
            y,
            series,
            log_x,
            log_y,
            abs_y,
            title,
            points,
            out,
        } => {
            let points = input(
                points
                    .iter()
                    .map(|p| parse_point(p))
                    .collect::<anyhow::Result<Vec<_>>>(),
            )?;
            input(twmr_sim::plot::PlotFormat::of(&out))?;
            input(twmr_sim::output::output_target(&out))?;
            let spec = twmr_sim::plot::PlotSpec {
                x,
                y,
                series,
                log_x,
                log_y,
                abs_y,
                title,
                points,
                only: Vec::new(),
            };
            // A table that cannot be read as one (a device, too large, not text) is bad input.
            twmr_sim::plot::plot_table_to_output_file(&table, &spec, &out).map_err(|e| {
                if e.downcast_ref::<twmr_sim::input::InputError>().is_some() {
                    BadInput(e).into()
                } else {
                    e
                }
            })?;
            eprintln!("wrote {}", out.display());
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// The `--vary` arguments of a command on `scene`; a bad one is bad input.
fn parse_variations(scene: &std::path::Path, specs: &[String]) -> anyhow::Result<Vec<Variation>> {
    input(
        specs
            .iter()
            .map(|v| Variation::parse(v))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| anyhow::anyhow!("{}: {e}", scene.display())),
    )
}

/// `LABEL=X,Y` of `plot --point`, X and Y finite numbers.
fn parse_point(spec: &str) -> anyhow::Result<(String, f64, f64)> {
    let shown = twmr_sim::input::shorten(spec, 80);
    let bad = || anyhow::anyhow!("--point {shown}: expected LABEL=X,Y with finite numbers X and Y");
    let (label, xy) = spec.rsplit_once('=').ok_or_else(bad)?;
    let (x, y) = xy.split_once(',').ok_or_else(bad)?;
    let number = |text: &str| {
        text.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(bad)
    };
    Ok((label.to_string(), number(x)?, number(y)?))
}

/// A progress bar on stderr, drawn only on a terminal.
fn progress_bar(len: usize, template: &str) -> indicatif::ProgressBar {
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(len as u64);
    if let Ok(style) = indicatif::ProgressStyle::with_template(template) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// `tune`: runs the tune (resuming), then writes its results.
fn tune_command(
    file: &std::path::Path,
    overrides: &[String],
    out: &std::path::Path,
    jobs: usize,
    force: bool,
    (evaluations, method): (Option<usize>, Option<&str>),
) -> anyhow::Result<ExitCode> {
    use twmr_sim::tune::{Tune, TuneSpec};
    if jobs > 1024 {
        return Err(BadInput(anyhow::anyhow!(
            "--jobs {jobs}: expected at most 1024 (0: one per core)"
        ))
        .into());
    }
    let mut spec = input(TuneSpec::load(file, overrides))?;
    if let Some(m) = method {
        input(spec.set_method(m))?;
    }
    if let Some(n) = evaluations {
        input(spec.set_evaluations(n))?;
    }
    let tune = input(Tune::plan(spec, out))?;
    let budget = tune.spec.planned_evaluations();
    eprintln!(
        "tune {}: {} parameters, {} objectives, {} cases (+{} held out), up to {budget} evaluations by {}",
        tune.spec.name,
        tune.spec.parameters.len(),
        tune.spec.objectives.len(),
        tune.spec.cases.len(),
        tune.spec.holdout.len(),
        tune.spec.optimizer.method
    );
    let interrupt = interrupt_on_ctrl_c()?;
    let bar = progress_bar(
        budget,
        "{prefix} [{bar:30}] {pos}/{len} evaluations  {msg}  {elapsed}",
    );
    bar.set_prefix(tune.spec.name.clone());
    let report = tune.run(jobs, force, &interrupt, |n, best| {
        bar.set_position(n as u64);
        if best.is_finite() {
            bar.set_message(format!("best score {best:.4}"));
        }
    })?;
    bar.finish_and_clear();
    let log = tune.dir.join("evaluations.csv");
    if report.interrupted {
        eprintln!(
            "interrupted after {} evaluations (logged in {}); run the same command again to resume",
            report.evaluations.len(),
            log.display()
        );
        return Ok(ExitCode::from(130));
    }
    eprintln!(
        "{} evaluations ({} kept from before) in {}",
        report.evaluations.len(),
        report.kept,
        log.display()
    );
    let results = tune.write_results(&report, jobs, &interrupt)?;
    for w in &results.warnings {
        eprintln!("warning: {w}");
    }
    for f in &results.written {
        eprintln!("wrote {}", f.display());
    }
    if interrupt.load(std::sync::atomic::Ordering::Relaxed) {
        eprintln!(
            "interrupted during the validation runs (their rows say interrupted); the tune's log is complete, and running it again redoes only the validation"
        );
        return Ok(ExitCode::from(130));
    }
    match &results.best {
        Some(best) => {
            let defaults = &report.evaluations[0];
            println!(
                "best: evaluation {} with score {:.4} (defaults {:.4}):",
                best.index, best.score, defaults.score
            );
            for ((p, v), d) in tune
                .spec
                .parameters
                .iter()
                .zip(&best.values)
                .zip(&tune.defaults)
            {
                println!("  {} = {} (default {})", p.key, p.format(*v), p.format(*d));
            }
            Ok(ExitCode::SUCCESS)
        }
        None => {
            eprintln!(
                "error: no candidate was feasible (see the status column of {})",
                log.display()
            );
            Ok(ExitCode::FAILURE)
        }
    }
}

/// `run` and `compare`: one scene with its outputs; `compare` turns the analytic models on.
fn run_scene_command(args: RunArgs, compare: bool) -> anyhow::Result<ExitCode> {
    let mut overrides = args.overrides;
    if compare {
        overrides.push("analytic.enabled=true".into());
    }
    let scene = input(Scene::load(&args.scene, &overrides))?;
    let model = input(load_robot(&scene))?;
    for w in &model.warnings {
        eprintln!("warning: {}: {w}", model.urdf_path.display());
    }
    let interrupt = interrupt_on_ctrl_c()?;
    let options = RunOptions {
        out_dir: args.out,
        rrd: !args.no_rrd,
        connect: args.connect,
        spawn: args.spawn,
        csv: !args.no_csv,
    };
    let bar = progress_bar(
        scene.total_steps(),
        "{prefix} [{bar:30}] {percent:>3}% t = {msg} ({eta} left)",
    );
    bar.set_prefix(scene.name.clone());
    let report = run_scene(&scene, &model, &options, &interrupt, |p: Progress| {
        bar.set_position(p.step as u64);
        bar.set_message(format!("{:.1} s", p.t));
    })?;
    bar.finish_and_clear();
    for w in &report.warnings {
        eprintln!("warning: {w}");
    }
    let s = &report.summary;
    let m = &s.metrics;
    eprintln!(
        "{}: {} after {:.2} s simulated; RMSE {:.4} m, max error {:.3} m, final error {:.4} m; slip time R/L {:.2}/{:.2} s",
        s.scene_name,
        s.status.name(),
        m.duration,
        m.rmse_position,
        m.max_position_error,
        m.final_position_error,
        m.slip_time[0],
        m.slip_time[1],
    );
    if let Some((c, _)) = &report.comparison {
        eprintln!(
            "analytic vs physics: slip onset physics {:?} s, slip model {:?} s, paper criterion {:?} s; twin divergence (t, m) {:?}",
            c.onset_physics, c.onset_predict, c.onset_paper, c.twin_divergence
        );
    }
    for p in [&report.rrd_path, &report.csv_path].into_iter().flatten() {
        eprintln!("wrote {}", p.display());
    }
    if let Some((_, path)) = &report.comparison {
        eprintln!("wrote {}", path.display());
    }
    if let Some(path) = &report.summary_path {
        eprintln!("wrote {}", path.display());
    }
    if args.print_summary {
        println!("{}", serde_json::to_string_pretty(s)?);
    }
    Ok(match &s.status {
        Status::Interrupted => ExitCode::from(130),
        Status::RecordingFailed(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
        _ => ExitCode::SUCCESS,
    })
}
