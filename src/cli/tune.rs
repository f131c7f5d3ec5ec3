//! `twmr tune`: plan the tune, run it (resuming from its log), write its results and print
//! the best gains.

use std::path::PathBuf;
use std::sync::atomic::Ordering;

use super::progress::ProgressDisplay;
use super::{Exit, JobsArgs, OutArgs, SetArgs, input};
use twmr_sim::runner::interrupt_on_ctrl_c;
use twmr_sim::tune::{Tune, TuneReport, TuneSpec};

/// The arguments of `tune`.
#[derive(clap::Args)]
pub struct TuneArgs {
    /// The tune file (TOML), e.g. scenes/tune/paper.toml.
    pub file: PathBuf,
    #[command(flatten)]
    pub set: SetArgs,
    #[command(flatten)]
    pub out: OutArgs,
    #[command(flatten)]
    pub jobs: JobsArgs,
    /// Start again, discarding the evaluations logged before.
    #[arg(long)]
    pub force: bool,
    /// Spend this many evaluations instead of the file's optimizer.evaluations (a quick
    /// look; a changed budget is another tune, so it needs --force over an earlier one).
    #[arg(long, value_name = "N")]
    pub evaluations: Option<usize>,
    /// Use this optimizer instead of the file's optimizer.method: nsga2 or cmaes.
    #[arg(long, value_name = "METHOD")]
    pub method: Option<String>,
    /// Step K runs of a generation at once in one world (NSGA-II; docs/batch.md). 1: each
    /// run alone.
    #[arg(long, value_name = "K", default_value_t = 1)]
    pub batch: usize,
}

/// The tune the arguments describe: the file's, with `--set`, `--method`, `--evaluations`.
fn plan(args: &TuneArgs) -> anyhow::Result<Tune> {
    let mut spec = input(TuneSpec::load(&args.file, &args.set.overrides))?;
    if let Some(m) = &args.method {
        input(spec.set_method(m))?;
    }
    if let Some(n) = args.evaluations {
        input(spec.set_evaluations(n))?;
    }
    let batch = super::checked_batch(args.batch)?;
    Ok(input(Tune::plan(spec, &args.out.out))?.with_batch(batch))
}

/// `tune`: runs the tune (resuming), then writes its results. Exit 130 if interrupted, 1 if
/// no candidate was feasible.
pub fn tune(args: TuneArgs) -> anyhow::Result<Exit> {
    let jobs = args.jobs.checked()?;
    let tune = plan(&args)?;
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
    let bar = ProgressDisplay::new(
        budget,
        "{prefix} [{bar:30}] {pos}/{len} evaluations  {msg}  ({elapsed} elapsed, {eta} left)",
        "evaluations",
    );
    bar.set_prefix(tune.spec.name.clone());
    let report = tune.run(jobs, args.force, &interrupt, |n, best| {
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
        return Ok(Exit::Interrupted);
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
    if interrupt.load(Ordering::Relaxed) {
        eprintln!(
            "interrupted during the validation runs (their rows say interrupted); the tune's log is complete, and running it again redoes only the validation"
        );
        return Ok(Exit::Interrupted);
    }
    if results.best.is_none() {
        eprintln!(
            "error: no candidate was feasible (see the status column of {})",
            log.display()
        );
        return Ok(Exit::Failure);
    }
    print_best(&tune, &report, results.best.as_ref());
    Ok(Exit::Success)
}

/// Prints the best evaluation's score and gains beside the defaults'.
fn print_best(tune: &Tune, report: &TuneReport, best: Option<&twmr_sim::tune::Evaluation>) {
    let Some(best) = best else { return };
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
}
