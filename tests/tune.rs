//! `twmr tune`: candidates scored in contact physics, an optimizer from its crate, and a log
//! that makes the result the same at any `--jobs` and after an interruption.

mod common;

use common::{CsvTable, temp_dir, twmr};

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};

use twmr_sim::tune::{Evaluation, Feasibility, Tune, TuneSpec};

/// A tune of the circle on its path, started 1 m outside it, for 6 s, with `set` (more
/// overrides of the case): `body` gives its parameters, objectives, constraints and optimizer.
fn tune_file(dir: &Path, name: &str, set: &str, body: &str) -> PathBuf {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/circle_on_path.toml");
    let text = format!(
        "name = \"{name}\"\n[set]\nduration = 6.0\ninitial.x = 11.0\n{set}\n{body}\n[[case]]\nscene = \"{}\"\n",
        scene.display()
    );
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// Runs a tune to its end through the library, as `twmr tune` does.
fn tune(path: &Path, out: &Path, jobs: usize) -> (Tune, Vec<Evaluation>, Option<Evaluation>) {
    let spec = TuneSpec::load(path, &[]).unwrap();
    let tune = Tune::plan(spec, out).unwrap();
    let never = AtomicBool::new(false);
    let report = tune.run(jobs, false, &never, |_, _| {}).unwrap();
    assert!(!report.interrupted);
    let results = tune.write_results(&report, jobs, &never).unwrap();
    (tune, report.evaluations, results.best)
}

/// `twmr tune PATH --out OUT ARGS...`, which must succeed.
fn tune_cli(path: &Path, out: &Path, args: &[&str]) {
    let mut all = vec![
        "tune",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    all.extend_from_slice(args);
    let run = twmr(&all);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
}

const ONE_GAIN: &str = r#"
[parameters]
controller.k2 = { min = 0.1, max = 10.0, log = true }
[[objective]]
metric = "rmse_position"
[optimizer]
method = "cmaes"
evaluations = 17
seed = 1
"#;

#[test]
fn a_one_gain_tune_improves_on_the_default_and_stays_within_bounds() {
    let dir = temp_dir("one-gain");
    let (tune, evaluations, best) = tune(&tune_file(&dir, "one", "", ONE_GAIN), &dir, 2);
    assert_eq!(evaluations.len(), 17, "the defaults and 4 generations of 4");
    let defaults = &evaluations[0];
    assert_eq!(
        defaults.values,
        vec![1.0],
        "evaluation 0 is the scene's gain"
    );
    let best = best.expect("a feasible best");
    assert!(
        best.objectives[0] < 0.9 * defaults.objectives[0],
        "tuned RMSE {} m against the default's {} m",
        best.objectives[0],
        defaults.objectives[0]
    );
    for e in &evaluations {
        assert!((0.1..=10.0).contains(&e.values[0]), "k2 = {}", e.values[0]);
    }
    // CMA-ES learns: its last generation tracks better on average than its first (a random
    // search about the defaults would find a better gain too, but would not close in).
    let mean_of = |g: usize| {
        let v: Vec<f64> = evaluations
            .iter()
            .filter(|e| e.generation == g)
            .map(|e| e.objectives[0])
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let last = evaluations.last().unwrap().generation;
    assert!(
        mean_of(last) < 0.9 * mean_of(1),
        "generation 1: {} m, generation {last}: {} m",
        mean_of(1),
        mean_of(last)
    );
    // The result is what the log says, and what a plain run with it gives.
    let snippet = std::fs::read_to_string(tune.dir.join("best.toml")).unwrap();
    assert!(
        snippet.contains(&format!("k2 = {:?}", best.values[0])),
        "{snippet}"
    );
    let validation = CsvTable::read(&tune.dir.join("validation.csv"));
    let tuned_row = validation
        .rows
        .iter()
        .find(|r| validation.cell(r, "gains") == "tuned")
        .expect("a row of the tuned gains");
    let rmse = validation.number(tuned_row, "rmse_position [m]");
    assert_eq!(rmse, best.objectives[0], "{tuned_row:?}");
    for f in ["evaluations.csv", "convergence.png", "convergence.svg"] {
        assert!(tune.dir.join(f).is_file(), "{f}");
    }
}

#[test]
fn infeasible_candidates_are_logged_as_such_and_never_chosen() {
    // On μ = 0.1 a faster robot tracks better but slips longer: above about 1.1 m/s it slips
    // more than the 0.5 s allowed, the default 1.5 m/s included.
    let body = r#"
[parameters]
controller.v_max = { min = 0.3, max = 1.5 }
[[objective]]
metric = "rmse_position"
[constraints]
max_slip_time = 0.5
[optimizer]
method = "cmaes"
evaluations = 20
seed = 3
"#;
    let dir = temp_dir("infeasible");
    let path = tune_file(&dir, "slip", "ground.mu = 0.1", body);
    let (tune, evaluations, best) = tune(&path, &dir, 2);
    let infeasible: Vec<&Evaluation> = evaluations.iter().filter(|e| !e.feasible()).collect();
    assert!(!evaluations[0].feasible(), "the default slips too long");
    let best = best.expect("a feasible candidate");
    assert!(best.feasible() && best.feasibility == Feasibility::Feasible);
    assert!(
        infeasible
            .iter()
            .any(|e| e.objectives[0] < best.objectives[0]),
        "some infeasible candidate tracks better than the result, so the constraint decided"
    );
    let log = CsvTable::read(&tune.dir.join("evaluations.csv"));
    for e in &infeasible {
        let row = log
            .rows
            .iter()
            .find(|r| log.cell(r, "evaluation") == e.index.to_string())
            .unwrap_or_else(|| panic!("evaluation {} not in the log", e.index));
        assert_eq!(log.cell(row, "feasible"), "false", "{row:?}");
        assert!(log.cell(row, "status").starts_with("slips "), "{row:?}");
    }
}

/// A two-gain NSGA-II tune with two objectives.
const TWO_OBJECTIVES: &str = r#"
[parameters]
controller.k1 = { min = 0.2, max = 5.0, log = true }
controller.k2 = { min = 0.2, max = 5.0, log = true }
[[objective]]
metric = "rmse_position"
[[objective]]
metric = "torque_variation"
[optimizer]
method = "nsga2"
evaluations = 17
population = 4
seed = 7
"#;

#[test]
fn the_same_seed_gives_the_same_tune_with_one_job_or_two() {
    let dir = temp_dir("jobs");
    let path = tune_file(&dir, "two", "", TWO_OBJECTIVES);
    let mut outputs = Vec::new();
    for jobs in ["1", "2"] {
        let out = dir.join(format!("jobs{jobs}"));
        tune_cli(&path, &out, &["--jobs", jobs]);
        let folder = out.join("two.tune");
        let read = |f: &str| std::fs::read_to_string(folder.join(f)).unwrap();
        outputs.push((
            read("evaluations.csv"),
            read("best.toml"),
            read("pareto.csv"),
        ));
        assert!(folder.join("pareto.png").is_file());
    }
    assert_eq!(outputs[0].0.lines().count(), 18, "header + 17 evaluations");
    assert_eq!(outputs[0], outputs[1]);
}

#[test]
fn an_interrupted_tune_resumed_ends_as_an_uninterrupted_one() {
    interrupted_and_resumed("resume-nsga2", TWO_OBJECTIVES);
}

#[test]
fn an_interrupted_cmaes_tune_resumed_ends_as_an_uninterrupted_one() {
    interrupted_and_resumed("resume-cmaes", &TWO_OBJECTIVES.replace("nsga2", "cmaes"));
}

/// Interrupts the tune of `body` after its 6th evaluation, resumes it, and compares with the
/// same tune uninterrupted.
fn interrupted_and_resumed(name: &str, body: &str) {
    let dir = temp_dir(name);
    let path = tune_file(&dir, "two", "", body);
    let whole = dir.join("whole");
    let (_, uninterrupted, best) = tune(&path, &whole, 2);

    let parts = dir.join("parts");
    let tune_in_parts = Tune::plan(TuneSpec::load(&path, &[]).unwrap(), &parts).unwrap();
    let interrupt = AtomicBool::new(false);
    let first = tune_in_parts
        .run(2, false, &interrupt, |n, _| {
            if n >= 6 {
                interrupt.store(true, Ordering::Relaxed);
            }
        })
        .unwrap();
    assert!(first.interrupted);
    assert!(
        (6..uninterrupted.len()).contains(&first.evaluations.len()),
        "{} evaluations before the interruption",
        first.evaluations.len()
    );
    let (_, resumed, resumed_best) = tune(&path, &parts, 2);
    assert_eq!(resumed, uninterrupted);
    assert_eq!(resumed_best, best);
    let read = |d: &Path, f: &str| std::fs::read_to_string(d.join("two.tune").join(f)).unwrap();
    assert_eq!(
        read(&parts, "evaluations.csv"),
        read(&whole, "evaluations.csv")
    );
    assert_eq!(read(&parts, "best.toml"), read(&whole, "best.toml"));

    // Run again: everything is kept, nothing is run.
    let again = Tune::plan(TuneSpec::load(&path, &[]).unwrap(), &parts).unwrap();
    let never = AtomicBool::new(false);
    let report = again.run(2, false, &never, |_, _| {}).unwrap();
    assert_eq!(report.kept, uninterrupted.len());
    assert_eq!(report.evaluations, uninterrupted);
}

/// The tuner's figures are `twmr run`'s: `score_scene` gives the summary `run_scene` writes,
/// and the torque variation is the sum of the applied torque's steps, Σ|τ_k − τ_(k−1)|, as
/// the CSV recorded at every physics step shows it.
#[test]
fn candidates_are_scored_as_twmr_run_scores_them() {
    use twmr_sim::runner::{RunOptions, load_robot, run_scene, score_scene};
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/circle_on_path.toml");
    let scene = twmr_sim::scene::Scene::load(
        &path,
        &[
            "duration=3".into(),
            "initial.x=11".into(),
            "ground.mu=0.1".into(),
            "record.rate=1000".into(),
        ],
    )
    .unwrap();
    let model = load_robot(&scene).unwrap();
    let never = AtomicBool::new(false);
    let dir = temp_dir("score");
    let options = RunOptions {
        out_dir: dir.to_path_buf(),
        rrd: false,
        ..RunOptions::default()
    };
    let run = run_scene(&scene, &model, &options, &never, |_| {}).unwrap();
    let scored = score_scene(&scene, &model, &never);
    assert_eq!(
        serde_json::to_string(&scored).unwrap(),
        serde_json::to_string(&run.summary).unwrap()
    );
    let csv = run.csv_path.unwrap();
    for (column, side) in [
        ("torque_applied_right [N*m]", 0),
        ("torque_applied_left [N*m]", 1),
    ] {
        let tau = common::csv_column(&csv, column);
        assert!(
            tau.len() >= 3000,
            "every physics step recorded: {} rows",
            tau.len()
        );
        let variation: f64 = tau.windows(2).map(|w| (w[1] - w[0]).abs()).sum();
        let metric = run.summary.metrics.torque_variation[side];
        assert!(variation > 1.0, "the torque moves: {variation} N·m");
        assert!(
            (metric - variation).abs() < 1e-9 * variation,
            "metric {metric} N·m, from the CSV {variation} N·m"
        );
    }
}

/// SIGTERM (what Slurm sends at the time limit) in the middle of a generation: the tune ends
/// promptly with exit code 130 and its log of whole generations, and the same command again
/// ends with the log and result of an uninterrupted tune.
#[test]
fn a_tune_stopped_by_sigterm_resumes_to_the_uninterrupted_result() {
    let dir = temp_dir("sigterm");
    let body = TWO_OBJECTIVES.replace("evaluations = 17", "evaluations = 41");
    let path = tune_file(&dir, "two", "", &body);
    let tune_into = |out: &Path| {
        let mut command = Command::new(env!("CARGO_BIN_EXE_twmr"));
        command
            .args(["tune", path.to_str().unwrap(), "--jobs", "2", "--out"])
            .arg(out)
            .stderr(std::process::Stdio::piped())
            .stdout(std::process::Stdio::null());
        command
    };
    let whole = dir.join("whole");
    assert!(tune_into(&whole).output().unwrap().status.success());

    let parts = dir.join("parts");
    let log = parts.join("two.tune/evaluations.csv");
    let child = tune_into(&parts).spawn().expect("twmr starts");
    // Wait for the defaults and the first population (6 lines with the header), then stop it
    // while the next generation runs.
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while std::fs::read_to_string(&log).map_or(0, |t| t.lines().count()) < 6 {
        assert!(std::time::Instant::now() < deadline, "no first generation");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    common::send_signal(child.id(), "TERM");
    // It must end within 30 s of SIGTERM.
    let out = common::output_within(child, std::time::Duration::from_secs(30));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{stderr}");
    assert!(
        stderr.contains("run the same command again to resume"),
        "{stderr}"
    );
    let logged = std::fs::read_to_string(&log).unwrap().lines().count() - 1;
    assert!((5..41).contains(&logged), "{logged} evaluations logged");
    assert!(!parts.join("two.tune/best.toml").exists());

    assert!(tune_into(&parts).output().unwrap().status.success());
    let read = |d: &Path, f: &str| std::fs::read_to_string(d.join("two.tune").join(f)).unwrap();
    assert_eq!(
        read(&parts, "evaluations.csv"),
        read(&whole, "evaluations.csv")
    );
    assert_eq!(read(&parts, "best.toml"), read(&whole, "best.toml"));
}

/// Every tune file shipped under scenes/tune/ reads, and its cases and parameters resolve.
#[test]
fn the_shipped_tune_files_load_and_plan() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/tune");
    let out = temp_dir("shipped");
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let spec = TuneSpec::load(&path, &[]).unwrap_or_else(|e| panic!("{e:#}"));
            let tune = Tune::plan(spec, &out).unwrap_or_else(|e| panic!("{e:#}"));
            assert_eq!(tune.defaults.len(), tune.spec.parameters.len());
            assert_eq!(
                tune.spec.planned_evaluations(),
                tune.spec.optimizer.evaluations,
                "{}: the budget is whole generations",
                path.display()
            );
            count += 1;
        }
    }
    assert!(count >= 2, "{count} tune files");
}

/// A case that sets a tuned key of its own would make "the defaults" two sets of gains: the
/// tune refuses it, naming the key.
#[test]
fn cases_that_disagree_on_a_tuned_default_are_refused() {
    let dir = temp_dir("disagree");
    let path = tune_file(&dir, "one", "", ONE_GAIN);
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/circle_on_path.toml");
    let mut text = std::fs::read_to_string(&path).unwrap();
    text.push_str(&format!(
        "[[case]]\nscene = \"{}\"\nset = {{ controller.k2 = 2.0 }}\n",
        scene.display()
    ));
    std::fs::write(&path, text).unwrap();
    let err = match Tune::plan(TuneSpec::load(&path, &[]).unwrap(), &dir) {
        Ok(_) => panic!("a tune whose cases disagree on k2's default was planned"),
        Err(e) => format!("{e:#}"),
    };
    assert!(
        err.contains("parameters.controller.k2: the cases disagree on its default"),
        "{err}"
    );
}

/// The same tune with its file's path spelled otherwise resumes with every evaluation kept;
/// an edited robot or a changed budget is refused, saying what changed (key, old → new).
#[test]
fn a_tune_resumes_whatever_the_spelling_and_a_refusal_says_what_changed() {
    let dir = temp_dir("spelling");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for sub in ["scenes", "robots"] {
        std::fs::create_dir_all(dir.join(sub)).unwrap();
    }
    std::fs::copy(
        root.join("scenes/circle_on_path.toml"),
        dir.join("scenes/c.toml"),
    )
    .unwrap();
    std::fs::copy(root.join("robots/twmr.urdf"), dir.join("robots/twmr.urdf")).unwrap();
    let path = dir.join("t.toml");
    let body = ONE_GAIN.replace("evaluations = 17", "evaluations = 9");
    std::fs::write(
        &path,
        format!(
            "name = \"t\"\n[set]\nduration = 1.0\n{body}\n[[case]]\nscene = \"scenes/c.toml\"\n"
        ),
    )
    .unwrap();
    let out = dir.join("out");
    let (_, first, _) = tune(&path, &out, 2);
    assert_eq!(first.len(), 9);
    let never = AtomicBool::new(false);
    let resume = |path: &Path, evaluations: Option<usize>| {
        let mut spec = TuneSpec::load(path, &[]).unwrap();
        if let Some(n) = evaluations {
            spec.set_evaluations(n).unwrap();
        }
        Tune::plan(spec, &out)
            .unwrap()
            .run(2, false, &never, |_, _| {})
    };
    let report = resume(&dir.join("scenes/../t.toml"), None).unwrap();
    assert_eq!(report.kept, 9, "a respelled path is the same tune");
    assert_eq!(report.evaluations, first);

    let refused = format!("{:#}", resume(&path, Some(13)).unwrap_err());
    assert!(
        refused.contains("spec.optimizer.evaluations: 9 → 13") && refused.contains("--force"),
        "{refused}"
    );
    let urdf = dir.join("robots/twmr.urdf");
    let text = std::fs::read_to_string(&urdf).unwrap();
    std::fs::write(
        &urdf,
        text.replacen("<mass value=\"8.0\"/>", "<mass value=\"12.0\"/>", 1),
    )
    .unwrap();
    let refused = format!("{:#}", resume(&path, None).unwrap_err());
    assert!(refused.contains("robots[0].mass: 10.2 → 14.2"), "{refused}");
}

/// A tune's name is its folder's: one that would leave `--out` or hide is refused at load,
/// and a tune file that is a device is refused without reading it.
#[test]
fn a_tune_name_outside_out_or_a_device_as_tune_file_is_refused() {
    let dir = temp_dir("name");
    let out = dir.join("out");
    for name in ["../escaped", "/tmp/escaped", "", ".hidden"] {
        let path = tune_file(&dir, "n", "", ONE_GAIN);
        let text = std::fs::read_to_string(&path).unwrap();
        std::fs::write(
            &path,
            text.replace("name = \"n\"", &format!("name = {name:?}")),
        )
        .unwrap();
        let o = twmr(&[
            "tune",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {stderr}");
        assert!(stderr.contains(&format!("name: got {name:?}")), "{stderr}");
        assert!(!out.exists() && !dir.join("escaped.tune").exists());
    }
    let child = Command::new(env!("CARGO_BIN_EXE_twmr"))
        .args(["tune", "/dev/zero", "--out", out.to_str().unwrap()])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let o = common::output_within(child, std::time::Duration::from_secs(30));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("expected a regular file"), "{stderr}");
}

/// A user's law is tuned as the built-in one is: a law restating the built-in position law,
/// made from each candidate's scene (reading its `controller.k2`), gives the built-in tune's
/// evaluations exactly, in its own folder.
#[test]
fn a_users_law_is_tuned_as_the_builtin_one() {
    use twmr_sim::control::backstepping::{TrackingError, kanayama};
    use twmr_sim::{Action, ControlInput, LawFactory};

    let dir = temp_dir("law-tune");
    let path = tune_file(&dir, "one", "", ONE_GAIN);
    let (_, builtin, _) = tune(&path, &dir.join("builtin"), 2);
    static UPDATES: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let law = LawFactory::new("restated", |scene, _| {
        let gains = scene.controller.gains;
        Box::new(move |input: &ControlInput| {
            UPDATES.fetch_add(1, Ordering::Relaxed);
            let m = input.measurement;
            let error = TrackingError::new(input.reference, m.x, m.y, m.theta);
            let (v, omega) = kanayama(&gains, input.reference, &error);
            Action::Velocity { v, omega }
        })
    });
    let spec = TuneSpec::load(&path, &[]).unwrap();
    let ours = Tune::plan(spec, &dir.join("ours")).unwrap().with_law(law);
    let never = AtomicBool::new(false);
    let report = ours.run(2, false, &never, |_, _| {}).unwrap();
    let scores = |e: &[Evaluation]| {
        e.iter()
            .map(|e| (e.values.clone(), e.score))
            .collect::<Vec<_>>()
    };
    assert!(UPDATES.load(Ordering::Relaxed) > 0, "the law ran");
    assert_eq!(scores(&report.evaluations), scores(&builtin));
}

/// A tune whose generations are batched (`--batch`) spends the same budget, and repeats bit
/// for bit at any `--jobs`; its log differs from the unbatched tune's only where the runs do
/// (docs/batch.md).
#[test]
fn a_batched_tune_repeats_exactly_at_any_jobs() {
    let dir = temp_dir("batched-tune");
    let path = tune_file(&dir, "two", "", TWO_OBJECTIVES);
    let mut logs = Vec::new();
    for (jobs, batch) in [("1", "4"), ("2", "4"), ("2", "1")] {
        let out = dir.join(format!("jobs{jobs}-batch{batch}"));
        tune_cli(&path, &out, &["--jobs", jobs, "--batch", batch]);
        logs.push(std::fs::read_to_string(out.join("two.tune/evaluations.csv")).unwrap());
    }
    assert_eq!(logs[0].lines().count(), 18, "header + 17 evaluations");
    assert_eq!(logs[0], logs[1], "--jobs 1 against 2");
    // Evaluation 0 (the defaults) is scored alone in both.
    let row = |log: &str, i: usize| log.lines().nth(i).unwrap().to_string();
    assert_eq!(row(&logs[0], 1), row(&logs[2], 1));
    assert_ne!(logs[0], logs[2], "the batched generations were not batched");
}
