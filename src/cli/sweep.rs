//! `twmr sweep` and `twmr sweep merge`: plan a sweep from an experiment file or a scene with
//! `--vary`, run this shard's runs, write the table and plots, and say what came of them.

use std::path::PathBuf;

use clap::Subcommand;

use super::progress::ProgressDisplay;
use super::{Exit, JobsArgs, OutArgs, SetArgs, bad_input, input, parse_variations};
use twmr_sim::experiment::{ExperimentSpec, Outcome, Shard, Sweep};
use twmr_sim::runner::{RunOptions, interrupt_on_ctrl_c};
use twmr_sim::sample::Status;

/// What `sweep` does besides running one.
#[derive(Subcommand)]
pub enum SweepAction {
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

/// The arguments of `sweep` (without a subcommand).
#[derive(clap::Args)]
pub struct SweepArgs {
    /// The scene file (with --vary) or the experiment file (TOML).
    #[arg(required = true)]
    pub file: Option<PathBuf>,
    /// A varied key: KEY=V1,V2,... or KEY=START:STOP:STEP, e.g. --vary ground.mu=0.1:0.7:0.1.
    /// Repeat for more keys (all combinations run).
    #[arg(long = "vary", value_name = "KEY=VALUES")]
    pub variations: Vec<String>,
    #[command(flatten)]
    pub set: SetArgs,
    #[command(flatten)]
    pub out: OutArgs,
    #[command(flatten)]
    pub jobs: JobsArgs,
    /// Also write each run's .rrd recording.
    #[arg(long)]
    pub rrd: bool,
    /// Write no run's CSV (its summary, the table and the plots are written as always): the
    /// README's experiments wrote 600 MB of them.
    #[arg(long)]
    pub no_csv: bool,
    /// Also write each run's ROS 2 bag (.mcap; docs/ros.md).
    #[arg(long)]
    pub mcap: bool,
    /// Run the analytic slip models beside each run (as `compare`).
    #[arg(long)]
    pub compare: bool,
    /// Run every run again, even those whose results are there.
    #[arg(long)]
    pub force: bool,
    /// Step K runs at once in one world (many robots per core; `docs/batch.md`). 1: each
    /// run alone, bit-identical to `twmr run`.
    #[arg(long, value_name = "K", default_value_t = 1)]
    pub batch: usize,
    /// Run only every N-th run, starting at I (0 ≤ I < N), e.g. for a Slurm job array:
    /// --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT. Join with `sweep merge`.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Metrics of a markdown table (table.md), comma-separated, e.g. rmse_position,slip_time_right.
    #[arg(long, value_name = "METRICS", value_delimiter = ',')]
    pub table: Vec<String>,
}

/// `sweep merge`: joins shards' folders; exit 1 unless every run has a result.
pub fn merge(dirs: &[PathBuf], out: Option<&std::path::Path>) -> anyhow::Result<Exit> {
    let (outcomes, written, warnings) = input(twmr_sim::experiment::merge(dirs, out))?;
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    let done = outcomes.iter().filter(|o| o.done()).count();
    for f in &written {
        eprintln!("wrote {}", f.display());
    }
    eprintln!("{done} of {} runs have results", outcomes.len());
    Ok(if done < outcomes.len() {
        Exit::Failure
    } else {
        Exit::Success
    })
}

/// The sweep the arguments describe: the experiment file's, or the scene's with `--vary`,
/// with `--set`, `--compare` and `--table` on top.
fn spec_of(args: &SweepArgs, file: &std::path::Path) -> anyhow::Result<ExperimentSpec> {
    let variations = parse_variations(file, &args.variations)?;
    let mut spec = if ExperimentSpec::is_experiment_file(file) {
        input(ExperimentSpec::load(file))?
    } else if variations.is_empty() {
        return Err(bad_input(format!(
            "{}: a scene needs --vary KEY=VALUES to sweep (or give an experiment file)",
            file.display()
        )));
    } else {
        ExperimentSpec::quick(file, &[], Vec::new())
    };
    spec.overrides.extend(args.set.overrides.iter().cloned());
    if args.compare {
        spec.overrides.push("analytic.enabled=true".into());
    }
    spec.axes.extend(variations.into_iter().map(Into::into));
    if !args.table.is_empty() {
        spec.table.clone_from(&args.table);
    }
    Ok(spec)
}

/// `sweep`: plans, runs this shard's runs (keeping those done), writes the outputs. Exit 130
/// if interrupted, 1 if a run failed or could not write its recording.
pub fn sweep(args: SweepArgs) -> anyhow::Result<Exit> {
    let file = args
        .file
        .clone()
        .expect("clap requires it without a subcommand");
    let spec = spec_of(&args, &file)?;
    let shard = args
        .shard
        .as_deref()
        .map(|s| input(Shard::parse(s)))
        .transpose()?;
    let sweep = input(Sweep::plan(&spec, &args.out.out))?;
    let jobs = args.jobs.checked()?;
    let batch = super::checked_batch(args.batch)?;
    let mine = (0..sweep.runs.len())
        .filter(|&i| shard.is_none_or(|s| s.has(i)))
        .count();
    if !args.force {
        for note in sweep.changes_since_last_run() {
            eprintln!("note: {note}");
        }
    }
    let interrupt = interrupt_on_ctrl_c()?;
    let bar = ProgressDisplay::new(
        mine,
        "{prefix} [{bar:30}] {pos}/{len} runs ({elapsed} elapsed, {eta} left)",
        "runs",
    );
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
        rrd: args.rrd,
        csv: !args.no_csv,
        mcap: args.mcap,
        ..RunOptions::default()
    };
    let outcomes =
        sweep.run_batched(&options, jobs, batch, shard, args.force, &interrupt, |n| {
            bar.set_position(n as u64)
        })?;
    bar.finish_and_clear();
    let (written, warnings) = sweep.write_outputs(&outcomes, shard)?;
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    for f in &written {
        eprintln!("wrote {}", f.display());
    }
    Ok(report(&sweep, &outcomes, mine))
}

/// Says what came of this shard's `mine` runs; the exit.
fn report(sweep: &Sweep, outcomes: &[Outcome], mine: usize) -> Exit {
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
        return Exit::Interrupted;
    }
    if !failed.is_empty() {
        for (name, error) in failed.iter().take(10) {
            eprintln!("error: run {name}: {error}");
        }
        eprintln!(
            "error: {} of {mine} runs failed (status failed, and their error, in the table); the others completed",
            failed.len()
        );
        return Exit::Failure;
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
        return Exit::Failure;
    }
    Exit::Success
}
