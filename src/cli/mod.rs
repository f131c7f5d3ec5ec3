//! The commands of `twmr`, each in its file, and what they share: the arguments written once
//! (`--set`, `--out`, `--jobs`), the exit codes, bad input, and the progress bar.

pub mod progress;
pub mod run;
pub mod sweep;
pub mod tune;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use twmr_sim::experiment::Variation;

/// `--set KEY=VALUE`, of every command that loads a scene.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct SetArgs {
    /// Override a scene value (of every run, or every case after the tune file's [set]), e.g.
    /// --set ground.mu=0.2 --set limiter.mode=traction. The value is TOML (0.2, true,
    /// "paper", [1, 2]); a bare word is taken as a string.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
}

/// `--out DIR`, of every command that writes a folder of results.
#[derive(clap::Args, Debug, Clone)]
pub struct OutArgs {
    /// Output directory (created if missing).
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
}

/// `--jobs N`, of every command that runs in parallel.
#[derive(clap::Args, Debug, Clone, Copy)]
pub struct JobsArgs {
    /// Runs at once (0: one per core). The results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub jobs: usize,
}

/// Most threads `--jobs` may ask for.
const MAX_JOBS: usize = 1024;

impl JobsArgs {
    /// The number of threads, at most [`MAX_JOBS`] (0: one per core); more is bad input.
    pub fn checked(self) -> anyhow::Result<usize> {
        if self.jobs > MAX_JOBS {
            return Err(bad_input(format!(
                "--jobs {}: expected at most {MAX_JOBS} (0: one per core)",
                self.jobs
            )));
        }
        Ok(self.jobs)
    }
}

/// Most runs `--batch` may put in one world.
const MAX_BATCH: usize = 4096;

/// `--batch K`: 1 ≤ K ≤ [`MAX_BATCH`]; else bad input.
pub fn checked_batch(batch: usize) -> anyhow::Result<usize> {
    if !(1..=MAX_BATCH).contains(&batch) {
        return Err(bad_input(format!(
            "--batch {batch}: expected 1 to {MAX_BATCH} runs per world (1: each run alone)"
        )));
    }
    Ok(batch)
}

/// How a command that ran ended: the exit code's policy, in one place. Bad input (a scene,
/// a URDF, an argument, an output path, a run another process is writing) is an error that
/// exits 2, as clap does for bad arguments ([`exit_code_of_error`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    /// Everything asked for was done: 0.
    Success,
    /// Ran, but a run failed or has no result: 1.
    Failure,
    /// Stopped by Ctrl-C (or SIGTERM, SIGHUP); running again resumes: 130.
    Interrupted,
}

impl From<Exit> for ExitCode {
    fn from(exit: Exit) -> Self {
        match exit {
            Exit::Success => ExitCode::SUCCESS,
            Exit::Failure => ExitCode::FAILURE,
            Exit::Interrupted => ExitCode::from(130),
        }
    }
}

/// The exit code of a command that failed with `e`: 2 for bad input (and a run refused
/// because another process writes it), 1 for a failure while running.
pub fn exit_code_of_error(e: &anyhow::Error) -> ExitCode {
    if e.downcast_ref::<BadInput>().is_some()
        || e.downcast_ref::<twmr_sim::output::RunBusy>().is_some()
    {
        ExitCode::from(2)
    } else {
        ExitCode::FAILURE
    }
}

/// An error in what the user gave (a scene, its URDF, an override, a variation): exit code 2.
#[derive(Debug)]
pub struct BadInput(pub anyhow::Error);

impl std::fmt::Display for BadInput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:#}", self.0)
    }
}

impl std::error::Error for BadInput {}

/// Marks an error as bad input.
pub fn input<T, E: Into<anyhow::Error>>(result: Result<T, E>) -> anyhow::Result<T> {
    result.map_err(|e| BadInput(e.into()).into())
}

/// Bad input with `message`.
pub fn bad_input(message: String) -> anyhow::Error {
    BadInput(anyhow::anyhow!(message)).into()
}

/// The `--vary` arguments of a command on `scene`; a bad one is bad input.
pub fn parse_variations(scene: &Path, specs: &[String]) -> anyhow::Result<Vec<Variation>> {
    input(
        specs
            .iter()
            .map(|v| Variation::parse(v))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| anyhow::anyhow!("{}: {e}", scene.display())),
    )
}
