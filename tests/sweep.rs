//! `twmr sweep`: every combination runs, in parallel, each exactly as `twmr run` would.

mod common;

use common::{CsvTable, csv_text_column, temp_dir, twmr};

use std::process::Command;

#[test]
fn sweep_runs_every_combination_and_matches_single_runs() {
    let dir = temp_dir("sweep");
    let out = dir.to_str().unwrap();
    let sweep = twmr(&[
        "sweep",
        "scenes/circle.toml",
        "--vary",
        "ground.mu=0.1:0.5:0.4",
        "--vary",
        "limiter.mode=off,traction",
        "--set",
        "duration=3",
        "--set",
        "controller.a_max=4",
        "--jobs",
        "2",
        "--out",
        out,
    ]);
    assert!(
        sweep.status.success(),
        "{}",
        String::from_utf8_lossy(&sweep.stderr)
    );
    let path = dir.join("circle.sweep").join("table.csv");
    let table = CsvTable::read(&path);
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(table.rows.len(), 4, "2 × 2 runs:\n{text}");
    // The varied keys lead, then the run's name and status (the layout readers rely on).
    assert_eq!(
        table.header.iter().take(4).collect::<Vec<_>>(),
        ["ground.mu", "limiter.mode", "name", "status"]
    );
    let slip_time = |row: &csv::StringRecord| -> f64 {
        table.number(row, "slip_time_right [s]") + table.number(row, "slip_time_left [s]")
    };
    let run = |mu: &str, mode: &str| {
        table
            .rows
            .iter()
            .find(|r| table.cell(r, "ground.mu") == mu && table.cell(r, "limiter.mode") == mode)
            .unwrap_or_else(|| panic!("no run at μ = {mu}, {mode}:\n{text}"))
    };
    // μ = 0.1 slips longer than μ = 0.5 under the same commands.
    assert!(
        slip_time(run("0.1", "off")) > slip_time(run("0.5", "off")),
        "{text}"
    );

    let single_dir = dir.join("single");
    let single = twmr(&[
        "run",
        "scenes/circle.toml",
        "--set",
        "duration=3",
        "--set",
        "controller.a_max=4",
        "--set",
        "ground.mu=0.1",
        "--set",
        "limiter.mode=traction",
        "--no-rrd",
        "--out",
        single_dir.to_str().unwrap(),
    ]);
    assert!(single.status.success());
    let from_sweep = std::fs::read(
        dir.join("circle.sweep")
            .join("circle__ground.mu=0.1__limiter.mode=traction.csv"),
    )
    .unwrap();
    let alone = std::fs::read(single_dir.join("circle.csv")).unwrap();
    assert!(
        from_sweep == alone,
        "a sweep run differs from the same run alone"
    );
}

#[test]
fn a_bad_variation_is_rejected_before_any_run() {
    let root = temp_dir("sweep-bad");
    let dir = root.join("out");
    let out = twmr(&[
        "sweep",
        "scenes/circle.toml",
        "--vary",
        "ground.mu=0.7,-0.2",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("ground.mu") && stderr.contains("-0.2"),
        "{stderr}"
    );
    assert!(!dir.exists(), "output written for a rejected sweep");
}

#[test]
fn an_interrupted_sweep_says_so_and_marks_the_runs_it_never_started() {
    let dir = temp_dir("sweep-int");
    // Two of the six runs done beforehand (a sweep of them alone), so that the resumed sweep
    // below has runs to keep whatever the timing of the interruption.
    let first = twmr(&[
        "sweep",
        "scenes/circle.toml",
        "--vary",
        "ground.mu=0.3,0.4",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(first.status.success());
    let child = Command::new(env!("CARGO_BIN_EXE_twmr"))
        .args([
            "sweep",
            "scenes/circle.toml",
            "--vary",
            "ground.mu=0.3,0.4,0.5,0.6,0.7,0.8",
            "--jobs",
            "1",
            "--out",
            dir.to_str().unwrap(),
        ])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("twmr starts");
    std::thread::sleep(std::time::Duration::from_millis(600));
    common::send_signal(child.id(), "TERM");
    // It must end within 30 s of SIGTERM.
    let out = common::output_within(child, std::time::Duration::from_secs(30));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("of 6 runs completed"), "{stderr}");
    let statuses = csv_text_column(&dir.join("circle.sweep").join("table.csv"), "status");
    assert_eq!(statuses.len(), 6, "{statuses:?}");
    assert!(statuses.iter().any(|s| s == "interrupted"), "{statuses:?}");
    assert!(statuses.iter().any(|s| s == "not_started"), "{statuses:?}");

    // Resumed, it runs only what was not done, and ends with the table of a sweep never
    // interrupted, byte for byte.
    let done = statuses.iter().filter(|s| **s == "completed").count();
    assert!(done >= 2, "{statuses:?}");
    let sweep = |out: &std::path::Path| {
        twmr(&[
            "sweep",
            "scenes/circle.toml",
            "--vary",
            "ground.mu=0.3,0.4,0.5,0.6,0.7,0.8",
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let resumed = sweep(&dir);
    let stderr = String::from_utf8_lossy(&resumed.stderr);
    assert!(resumed.status.success(), "{stderr}");
    assert!(
        stderr.contains(&format!("({done} kept from before")),
        "{stderr}"
    );
    let whole = dir.join("uninterrupted");
    assert!(sweep(&whole).status.success());
    assert_eq!(
        std::fs::read_to_string(dir.join("circle.sweep").join("table.csv")).unwrap(),
        std::fs::read_to_string(whole.join("circle.sweep").join("table.csv")).unwrap()
    );
}

#[test]
fn a_run_that_tips_over_is_a_row_and_the_sweep_goes_on() {
    // Braking from 1.5 m/s behind a creeping reference: at 60 m/s² the robot pitches over.
    let dir = temp_dir("sweep-tip");
    let o = twmr(&[
        "sweep",
        "scenes/circle.toml",
        "--set",
        "trajectory={type=\"line\",start=[0.0,0.0],heading=0.0,speed=0.05}",
        "--set",
        "duration=3",
        "--set",
        "initial.v=1.5",
        "--vary",
        "controller.a_max=3,60,2",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let statuses = csv_text_column(&dir.join("circle.sweep").join("table.csv"), "status");
    assert_eq!(statuses, ["completed", "tipped_over", "completed"]);
}

#[test]
fn a_sweep_too_large_or_with_duplicates_is_refused_before_any_run() {
    let root = temp_dir("sweep-dup");
    let dir = root.join("out");
    for (vary, must) in [
        (&["ground.mu=0.1,0.1"][..], "given twice"),
        (&["ground.mu=0.1,0.2", "ground.mu=0.3"][..], "varied twice"),
        (
            &[
                "ground.mu=0:1:0.001",
                "physics.dt=0:1:0.001",
                "duration=0:1:0.001",
            ][..],
            "expected at most",
        ),
    ] {
        let mut args = vec![
            "sweep",
            "scenes/circle.toml",
            "--out",
            dir.to_str().unwrap(),
        ];
        for v in vary {
            args.extend(["--vary", v]);
        }
        let out = twmr(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{vary:?}: {stderr}");
        assert!(stderr.contains(must), "{vary:?}: {stderr}");
        assert!(!dir.exists(), "output written for a refused sweep");
    }
}

/// A small experiment file beside `dir`: the paper circle for 2 s, μ × limiter mode (4 runs),
/// with a plot and a markdown table.
fn experiment_file(dir: &std::path::Path) -> std::path::PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let scene = std::fs::canonicalize("scenes/circle.toml").unwrap();
    let file = dir.join("small.toml");
    std::fs::write(
        &file,
        format!(
            r#"
scenes = [{scene:?}]
[set]
duration = 2.0
controller.a_max = 4.0
[vary]
ground.mu = [0.1, 0.5]
limiter.mode = ["off", "traction"]
[[plot]]
x = "ground.mu"
y = "slip_time_right"
series = "limiter.mode"
[table]
columns = ["rmse_position", "slip_time_right"]
"#
        ),
    )
    .unwrap();
    file
}

/// The rows of a table, without its header.
fn rows(table: &std::path::Path) -> Vec<String> {
    std::fs::read_to_string(table)
        .unwrap_or_else(|e| panic!("{}: {e}", table.display()))
        .lines()
        .skip(1)
        .map(String::from)
        .collect()
}

#[test]
fn an_experiment_file_writes_its_table_plots_and_markdown_and_resumes() {
    let dir = temp_dir("experiment");
    let file = experiment_file(&dir);
    let out = dir.join("out");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "sweep",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend(extra);
        let o = twmr(&args);
        let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(o.status.success(), "{stderr}");
        stderr
    };
    run(&[]);
    let folder = out.join("small.sweep");
    let table = rows(&folder.join("table.csv"));
    assert_eq!(table.len(), 4, "{table:?}");
    let first = CsvTable::read(&folder.join("table.csv"));
    let cells: Vec<&str> = ["ground.mu", "limiter.mode", "name", "status"]
        .iter()
        .map(|c| first.cell(&first.rows[0], c))
        .collect();
    assert_eq!(
        cells,
        [
            "0.1",
            "off",
            "circle__ground.mu=0.1__limiter.mode=off",
            "completed"
        ]
    );
    for plot in [
        "slip_time_right_vs_ground_mu.png",
        "slip_time_right_vs_ground_mu.svg",
    ] {
        let bytes = std::fs::read(folder.join(plot)).unwrap();
        assert!(bytes.len() > 1000, "{plot}: {} bytes", bytes.len());
    }
    let png = std::fs::read(folder.join("slip_time_right_vs_ground_mu.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let md = std::fs::read_to_string(folder.join("table.md")).unwrap();
    assert!(
        md.starts_with(
            "| ground.mu | limiter.mode | status | rmse_position [m] | slip_time_right [s] |"
        ),
        "{md}"
    );
    assert_eq!(md.lines().count(), 2 + 4, "{md}");

    // Again: every run's results are kept, the table is the same.
    let summary = folder.join("circle__ground.mu=0.5__limiter.mode=off.summary.json");
    let before = std::fs::metadata(&summary).unwrap().modified().unwrap();
    let again = run(&[]);
    assert!(again.contains("(4 kept from before"), "{again}");
    assert_eq!(
        std::fs::metadata(&summary).unwrap().modified().unwrap(),
        before
    );
    assert_eq!(rows(&folder.join("table.csv")), table);
    // A run interrupted midway (its summary says so) and a changed scene are run again.
    let text = std::fs::read_to_string(&summary).unwrap();
    std::fs::write(&summary, text.replace("\"completed\"", "\"interrupted\"")).unwrap();
    let again = run(&[]);
    assert!(again.contains("(3 kept from before"), "{again}");
    let changed = run(&["--set", "controller.k_a=2.5"]);
    assert!(!changed.contains("kept from before"), "{changed}");
    assert_ne!(rows(&folder.join("table.csv")), table);
}

#[test]
fn shards_merged_give_the_unsharded_table() {
    let dir = temp_dir("shards");
    let file = experiment_file(&dir);
    let sweep = |out: &std::path::Path, extra: &[&str]| {
        let mut args = vec![
            "sweep",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend(extra);
        let o = twmr(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out.join("small.sweep")
    };
    let whole = sweep(&dir.join("whole"), &[]);
    let shards: Vec<_> = (0..3)
        .map(|i| {
            sweep(
                &dir.join(format!("shard{i}")),
                &["--shard", &format!("{i}/3")],
            )
        })
        .collect();
    // Each shard ran its runs only: 4 runs over 3 shards are 2, 1 and 1.
    let counts: Vec<usize> = shards
        .iter()
        .enumerate()
        .map(|(i, s)| rows(&s.join(format!("table.shard-{i}-of-3.csv"))).len())
        .collect();
    assert_eq!(counts, [2, 1, 1]);
    let merged = dir.join("merged");
    let mut args = vec!["sweep", "merge"];
    let names: Vec<String> = shards
        .iter()
        .map(|s| s.to_str().unwrap().to_string())
        .collect();
    args.extend(names.iter().map(String::as_str));
    args.extend(["--out", merged.to_str().unwrap()]);
    let o = twmr(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["table.csv", "table.md"] {
        assert_eq!(
            std::fs::read_to_string(merged.join(f)).unwrap(),
            std::fs::read_to_string(whole.join(f)).unwrap(),
            "{f}"
        );
    }
    assert!(merged.join("slip_time_right_vs_ground_mu.png").is_file());
    // A missing shard: the merge says so, fails and writes nothing.
    let partial = dir.join("partial");
    let o = twmr(&[
        "sweep",
        "merge",
        &names[0],
        "--out",
        partial.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("2 of 4 runs have results"), "{stderr}");
    assert!(stderr.contains("a shard missing?"), "{stderr}");
    assert!(
        !partial.join("table.csv").exists(),
        "a table of half the sweep"
    );
}

#[test]
fn a_compared_sweep_tables_the_analytic_against_physics_differences() {
    let dir = temp_dir("sweep-compare");
    let o = twmr(&[
        "sweep",
        "scenes/slip_step.toml",
        "--vary",
        "ground.mu=0.1,0.7",
        "--set",
        "ground.patches=[]",
        "--set",
        "duration=4",
        "--compare",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = dir.join("slip_step.sweep").join("table.csv");
    let predict = common::csv_column(&table, "rms_slip_difference_predict_right [m/s]");
    assert_eq!(predict.len(), 2);
    for d in predict {
        // The predictor, fed the measured state each step, follows the physics' slip closely.
        assert!(
            d.is_finite() && d < 0.01,
            "predictor RMS difference {d} m/s"
        );
    }
    let slip_time = common::csv_column(&table, "slip_time_right [s]");
    assert!(slip_time[0] > slip_time[1]);
}

/// Where stderr is not a terminal (a Slurm log) a sweep prints progress lines with the runs
/// done, the rate and the ETA (every 30 s; every update at TWMR_PROGRESS_INTERVAL=0); with
/// `--no-csv` it writes no run's CSV, and its table and summaries as always.
#[test]
fn a_sweep_logs_its_progress_where_nobody_watches_and_can_skip_the_runs_csvs() {
    let dir = temp_dir("sweep-progress");
    let mut command = std::process::Command::new(env!("CARGO_BIN_EXE_twmr"));
    command
        .args([
            "sweep",
            "scenes/slip_step.toml",
            "--vary",
            "ground.mu=0.3,0.5,0.7",
            "--set",
            "duration=0.2",
            "--jobs",
            "1",
            "--no-csv",
            "--out",
            dir.path().to_str().unwrap(),
        ])
        .env("TWMR_PROGRESS_INTERVAL", "0");
    let out = common::run_bounded(command, common::TWMR_LIMIT);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let lines: Vec<&str> = stderr.lines().filter(|l| l.contains("runs/s")).collect();
    assert_eq!(lines.len(), 3, "{stderr}");
    assert!(
        lines[2].starts_with("slip_step: 3/3 runs done (100 %), ") && lines[2].contains("ETA 0 s"),
        "{stderr}"
    );
    assert!(
        lines[0].contains("1/3 runs done") && lines[0].contains("runs/s"),
        "{stderr}"
    );
    let files = common::listing(&dir.path().join("slip_step.sweep"));
    let csvs: Vec<&String> = files.iter().filter(|f| f.ends_with(".csv")).collect();
    assert_eq!(csvs, ["table.csv"], "{files:?}");
    let summaries = files
        .iter()
        .filter(|f| f.ends_with(".summary.json"))
        .count();
    assert_eq!(summaries, 3, "{files:?}");
}
