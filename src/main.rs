//! `twmr`: the command line of twmr-sim. Parses arguments and calls the library; no physics
//! or control here. Each command lives in [`cli`]; the exit codes are [`cli::Exit`]'s and
//! [`cli::exit_code_of_error`]'s.

mod cli;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use cli::run::{PlotArgs, RunArgs};
use cli::sweep::{SweepAction, SweepArgs};
use cli::tune::TuneArgs;
use cli::{SetArgs, exit_code_of_error};

/// Simulate a three-wheeled mobile robot with wheel slip in contact physics (Rapier), driven by
/// the backstepping + sliding-mode controller of Dinh et al., recorded for the Rerun viewer.
#[derive(Parser)]
#[command(name = "twmr", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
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
        #[command(flatten)]
        args: SweepArgs,
    },
    /// Tune gains under slip: score candidates on the tune file's cases in contact physics
    /// with NSGA-II (a Pareto front) or CMA-ES (one weighted score), in parallel. Writes
    /// <out>/<name>.tune/: evaluations.csv, best.toml, pareto.csv, validation.md and plots.
    /// Resumes from its evaluations.csv when run again.
    Tune(TuneArgs),
    /// Measure steps per second: raw Rapier stepping, the closed loop, the closed loop with the
    /// analytic models, and with recording at the scene's record rate.
    Bench {
        /// The scene to measure.
        #[arg(default_value = "scenes/circle_on_path.toml")]
        scene: PathBuf,
        #[command(flatten)]
        set: SetArgs,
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
        /// Robot-steps/s of K robots in one world for each K given, e.g. --batch 1,4,16,64,256.
        #[arg(
            long,
            value_name = "K,...",
            value_delimiter = ',',
            conflicts_with = "csv"
        )]
        batch: Vec<usize>,
    },
    /// Check a scene and its URDF without running it (for scripts and editors): exit 0 and the
    /// resolved robot, or exit 2 and the error.
    Check {
        /// The scene file (TOML).
        scene: PathBuf,
        #[command(flatten)]
        set: SetArgs,
    },
    /// Plot one column of a result table (a sweep's or `bench --csv`'s) against another, one
    /// line per value of a third, as SVG.
    Plot(PlotArgs),
}

fn main() -> ExitCode {
    // A file-size limit (`ulimit -f`) must fail the write with EFBIG, as a full disk fails it
    // with ENOSPC, instead of killing the process: the run then ends with its documented
    // status (recording_failed) and its summary.
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to "ignore", before any thread starts.
    unsafe {
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
    match run(Cli::parse().command) {
        Ok(exit) => exit.into(),
        Err(e) => {
            eprintln!("error: {}", twmr_sim::input::error_line(&e));
            exit_code_of_error(&e)
        }
    }
}

/// Runs the command.
fn run(command: Command) -> anyhow::Result<cli::Exit> {
    match command {
        Command::Run(args) => cli::run::run(args, false),
        Command::Compare(args) => cli::run::run(args, true),
        Command::Sweep {
            action: Some(SweepAction::Merge { dirs, out }),
            ..
        } => cli::sweep::merge(&dirs, out.as_deref()),
        Command::Sweep { action: None, args } => cli::sweep::sweep(args),
        Command::Tune(args) => cli::tune::tune(args),
        Command::Bench {
            scene,
            set,
            repeat,
            variations,
            csv,
            batch,
        } => cli::run::bench(&scene, &set, repeat, &variations, csv.as_deref(), &batch),
        Command::Check { scene, set } => cli::run::check(&scene, &set),
        Command::Plot(args) => cli::run::plot(args),
    }
}
