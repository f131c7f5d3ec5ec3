//! The commands of one scene or table: `run` and `compare` (one run with its outputs),
//! `check` (load without running), `bench` (steps per second) and `plot` (a table's columns).

use std::path::{Path, PathBuf};

use super::progress::ProgressDisplay;
use super::{BadInput, Exit, SetArgs, input, parse_variations};
use twmr_sim::experiment::{ExperimentSpec, Sweep};
use twmr_sim::runner::{Progress, RunOptions, interrupt_on_ctrl_c, load_robot, run_scene};
use twmr_sim::sample::Status;
use twmr_sim::scene::Scene;

/// Options shared by `run` and `compare`.
#[derive(clap::Args)]
pub struct RunArgs {
    /// The scene file (TOML), e.g. scenes/circle.toml.
    pub scene: PathBuf,
    #[command(flatten)]
    pub out: super::OutArgs,
    #[command(flatten)]
    pub set: SetArgs,
    /// Write no .rrd recording.
    #[arg(long)]
    pub no_rrd: bool,
    /// Write no .csv table.
    #[arg(long)]
    pub no_csv: bool,
    /// Also write a ROS 2 bag (.mcap: /tf, /odom, /joint_states, /cmd_vel, contact wrenches,
    /// wheel slip; docs/ros.md).
    #[arg(long)]
    pub mcap: bool,
    /// Stream the recording to a running Rerun viewer (default URL rerun+http://127.0.0.1:9876/proxy),
    /// besides the .rrd file unless --no-rrd.
    #[arg(long, value_name = "URL", num_args = 0..=1, default_missing_value = "rerun+http://127.0.0.1:9876/proxy")]
    pub connect: Option<String>,
    /// Start a Rerun viewer (the `rerun` program on PATH) and stream to it.
    #[arg(long)]
    pub spawn: bool,
    /// Print the summary JSON to stdout at the end.
    #[arg(long)]
    pub print_summary: bool,
}

/// The arguments of `plot`.
#[derive(clap::Args)]
pub struct PlotArgs {
    /// The table (CSV with a `name [unit]` header).
    pub table: PathBuf,
    /// Column on the x axis (with or without its ` [unit]`).
    #[arg(long)]
    pub x: String,
    /// Column on the y axis.
    #[arg(long)]
    pub y: String,
    /// Column whose values make one line each.
    #[arg(long)]
    pub series: Option<String>,
    /// Logarithmic x axis.
    #[arg(long)]
    pub log_x: bool,
    /// Logarithmic y axis.
    #[arg(long)]
    pub log_y: bool,
    /// Plot |y|.
    #[arg(long)]
    pub abs_y: bool,
    /// Title.
    #[arg(long, default_value = "")]
    pub title: String,
    /// An extra labelled point, LABEL=X,Y (repeatable), e.g. another engine's figure.
    #[arg(long = "point", value_name = "LABEL=X,Y")]
    pub points: Vec<String>,
    /// The plot to write: SVG, or PNG if it ends in .png.
    #[arg(long)]
    pub out: PathBuf,
}

/// The scene of a command, with its robot (whose load warnings are printed); bad input if
/// either does not load.
fn scene_and_robot(
    file: &Path,
    overrides: &[String],
) -> anyhow::Result<(Scene, twmr_sim::robot::RobotModel)> {
    let scene = input(Scene::load(file, overrides))?;
    let model = input(load_robot(&scene))?;
    Ok((scene, model))
}

/// `run` and `compare`: one scene with its outputs; `compare` turns the analytic models on.
/// Exit 130 if interrupted, 1 if the recording could not be written.
pub fn run(args: RunArgs, compare: bool) -> anyhow::Result<Exit> {
    let mut overrides = args.set.overrides;
    if compare {
        overrides.push("analytic.enabled=true".into());
    }
    let (scene, model) = scene_and_robot(&args.scene, &overrides)?;
    for w in &model.warnings {
        eprintln!("warning: {}: {w}", model.urdf_path.display());
    }
    let interrupt = interrupt_on_ctrl_c()?;
    let options = RunOptions {
        out_dir: args.out.out,
        rrd: !args.no_rrd,
        connect: args.connect,
        spawn: args.spawn,
        csv: !args.no_csv,
        mcap: args.mcap,
        law: None,
    };
    let bar = ProgressDisplay::new(
        scene.total_steps(),
        "{prefix} [{bar:30}] {percent:>3}% t = {msg} ({elapsed} elapsed, {eta} left)",
        "steps",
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
    print_report(&report);
    let s = &report.summary;
    if args.print_summary {
        println!("{}", serde_json::to_string_pretty(s)?);
    }
    Ok(match &s.status {
        Status::Interrupted => Exit::Interrupted,
        Status::RecordingFailed(e) => {
            eprintln!("error: {e}");
            Exit::Failure
        }
        _ => Exit::Success,
    })
}

/// The run's figures and the files it wrote, on stderr.
fn print_report(report: &twmr_sim::runner::RunReport) {
    let s = &report.summary;
    let m = &s.metrics;
    let length = twmr_sim::summary::length;
    eprintln!(
        "{}: {} after {:.2} s simulated; RMSE {}, max error {}, final error {}; slip time R/L {:.2}/{:.2} s",
        s.scene_name,
        s.status.name(),
        m.duration,
        length(m.rmse_position),
        length(m.max_position_error),
        length(m.final_position_error),
        m.slip_time[0],
        m.slip_time[1],
    );
    if let Some((c, _)) = &report.comparison {
        let onsets = |o: &[Option<f64>; 2]| {
            let one = |t: Option<f64>| t.map_or("none".to_string(), |t| format!("{t:.3} s"));
            format!("R {}, L {}", one(o[0]), one(o[1]))
        };
        let divergence: Vec<String> = (c.twin_divergence.iter())
            .map(|(t, d)| format!("{} at {t:.1} s", twmr_sim::summary::length(*d)))
            .collect();
        eprintln!(
            "analytic vs physics: slip onset physics {}, slip model {}, paper criterion {}; twin apart {}",
            onsets(&c.onset_physics),
            onsets(&c.onset_predict),
            onsets(&c.onset_paper),
            divergence.join(", ")
        );
        for note in &c.assumptions_broken {
            eprintln!("note: {note}");
        }
    }
    for p in [&report.rrd_path, &report.csv_path, &report.mcap_path]
        .into_iter()
        .flatten()
    {
        eprintln!("wrote {}", p.display());
    }
    if let Some((_, path)) = &report.comparison {
        eprintln!("wrote {}", path.display());
    }
    if let Some(path) = &report.summary_path {
        eprintln!("wrote {}", path.display());
    }
}

/// `check`: loads the scene and its robot and describes them; exit 2 if either is bad.
pub fn check(file: &Path, set: &SetArgs) -> anyhow::Result<Exit> {
    let (scene, model) = scene_and_robot(file, &set.overrides)?;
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
    Ok(Exit::Success)
}

/// `bench`: one scene's steps per second, or with `csv` every combination of `variations`
/// into that table.
pub fn bench(
    scene: &Path,
    set: &SetArgs,
    repeat: usize,
    variations: &[String],
    csv: Option<&Path>,
    batch: &[usize],
) -> anyhow::Result<Exit> {
    if !batch.is_empty() {
        for k in batch {
            super::checked_batch(*k)?;
        }
        let scene = input(Scene::load(scene, &set.overrides))?;
        let model = input(load_robot(&scene))?;
        print!(
            "{}",
            twmr_sim::bench::bench_batch(&scene, &model, batch, repeat)?
        );
        return Ok(Exit::Success);
    }
    if let Some(csv) = csv {
        // Before minutes of measuring: a path that cannot take the table fails now.
        input(twmr_sim::output::output_target(csv))?;
        let variations = parse_variations(scene, variations)?;
        let out = csv.parent().unwrap_or(Path::new("."));
        let spec = ExperimentSpec::quick(scene, &set.overrides, variations);
        let plan = input(Sweep::plan(&spec, out))?;
        let bar = ProgressDisplay::new(
            plan.runs.len(),
            "bench [{bar:30}] {pos}/{len} runs ({elapsed} elapsed, {eta} left)",
            "runs",
        );
        bar.set_prefix("bench".into());
        let table =
            twmr_sim::bench::bench_table(&plan.runs, repeat, csv, |n| bar.set_position(n as u64))?;
        bar.finish_and_clear();
        eprintln!("wrote {}", table.display());
        return Ok(Exit::Success);
    }
    let scene = input(Scene::load(scene, &set.overrides))?;
    let model = input(load_robot(&scene))?;
    print!("{}", twmr_sim::bench::bench(&scene, &model, repeat)?);
    Ok(Exit::Success)
}

/// `plot`: one column of a table against another, as SVG or PNG.
pub fn plot(args: PlotArgs) -> anyhow::Result<Exit> {
    let points = input(
        args.points
            .iter()
            .map(|p| parse_point(p))
            .collect::<anyhow::Result<Vec<_>>>(),
    )?;
    input(twmr_sim::plot::PlotFormat::of(&args.out))?;
    input(twmr_sim::output::output_target(&args.out))?;
    let spec = twmr_sim::plot::PlotSpec {
        x: args.x,
        y: args.y,
        series: args.series,
        log_x: args.log_x,
        log_y: args.log_y,
        abs_y: args.abs_y,
        title: args.title,
        points,
        only: Vec::new(),
    };
    // A table that cannot be read as one (a device, too large, not text) is bad input.
    twmr_sim::plot::plot_table_to_output_file(&args.table, &spec, &args.out).map_err(|e| {
        if e.downcast_ref::<twmr_sim::input::InputError>().is_some()
            || e.downcast_ref::<twmr_sim::plot::NoColumn>().is_some()
        {
            BadInput(e).into()
        } else {
            e
        }
    })?;
    eprintln!("wrote {}", args.out.display());
    Ok(Exit::Success)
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
