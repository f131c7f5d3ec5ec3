//! A run's output folder as other processes leave it: a second run of the same name, the
//! leftovers of killed runs, a file-size limit, values too long to echo in an error.

mod common;

use common::{listing as names, stderr, temp_dir, twmr};

fn bounded(command: Command) -> Output {
    common::run_bounded(command, Duration::from_secs(90))
}

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::Duration;

#[test]
fn a_run_whose_name_another_process_holds_in_the_folder_is_refused_and_writes_nothing() {
    let dir = temp_dir("held");
    let held = twmr_sim::output::RunLock::acquire(&dir, "circle").unwrap();
    let before = names(&dir);
    let out = twmr(&[
        "run",
        "scenes/circle.toml",
        "--set",
        "duration=1",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("run `circle` is being written by another process")
            && err.contains(&format!("(pid {})", std::process::id())),
        "{err}"
    );
    assert_eq!(names(&dir), before, "the refused run wrote something");
    // Another scene name in the same folder is free meanwhile (a sweep's runs are).
    let out = twmr(&[
        "run",
        "scenes/circle.toml",
        "--set",
        "name=other",
        "--set",
        "duration=1",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    drop(held);
    let out = twmr(&[
        "run",
        "scenes/circle.toml",
        "--set",
        "duration=1",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        names(&dir).iter().all(|n| !n.starts_with('.')),
        "{:?}",
        names(&dir)
    );
}

/// The last `t` of a run's CSV and the duration its summary vouches for.
fn csv_and_summary_durations(dir: &Path) -> (f64, f64) {
    let t = *common::csv_column(&dir.join("circle.csv"), "t [s]")
        .last()
        .expect("a sample");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("circle.summary.json")).unwrap())
            .unwrap();
    (t, summary["metrics"]["duration"].as_f64().unwrap())
}

#[test]
fn two_runs_started_together_in_one_folder_never_mix_their_files() {
    let dir = temp_dir("pairs");
    let out = dir.to_str().unwrap();
    for pair in 0..4 {
        let start = |duration: &str| {
            Command::new(env!("CARGO_BIN_EXE_twmr"))
                .args(["run", "scenes/circle.toml", "--no-rrd", "--out", out])
                .args(["--set", &format!("duration={duration}")])
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        };
        let (a, b) = (start("2"), start("3"));
        for child in [a, b] {
            let result = common::output_within(child, Duration::from_secs(90));
            let err = stderr(&result);
            assert!(
                result.status.success()
                    || (result.status.code() == Some(2) && err.contains("is being written by")),
                "pair {pair}: {err}"
            );
        }
        let (t, duration) = csv_and_summary_durations(&dir);
        assert!(
            (t - duration).abs() < 1e-9,
            "pair {pair}: the CSV ends at {t} s, the summary says {duration} s"
        );
    }
    // Runs started together rarely commit at the same moment; one started while the other
    // writes always meets it, and must be refused.
    let mut long = Command::new(env!("CARGO_BIN_EXE_twmr"))
        .args(["run", "scenes/circle.toml", "--no-rrd", "--out", out])
        .args(["--set", "duration=60"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = std::time::Instant::now() + Duration::from_secs(30);
    while !names(&dir).iter().any(|n| n.ends_with(".partial")) {
        assert!(std::time::Instant::now() < deadline, "{:?}", names(&dir));
        std::thread::sleep(Duration::from_millis(5));
    }
    let second = twmr(&[
        "run",
        "scenes/circle.toml",
        "--no-rrd",
        "--out",
        out,
        "--set",
        "duration=1",
    ]);
    let err = stderr(&second);
    let still_writing = long.try_wait().unwrap().is_none();
    let _ = long.kill();
    let _ = long.wait();
    if still_writing {
        assert_eq!(second.status.code(), Some(2), "{err}");
        assert!(err.contains("is being written by another process"), "{err}");
    }
}

#[test]
fn a_run_clears_the_temporary_files_of_killed_runs_but_not_of_live_writers() {
    let dir = temp_dir("stale");
    let out = dir.to_str().unwrap();
    let partials = || -> Vec<String> {
        names(&dir)
            .into_iter()
            .filter(|n| n.ends_with(".partial"))
            .collect()
    };
    // A run killed outright leaves its temporary files behind.
    let mut killed = Command::new(env!("CARGO_BIN_EXE_twmr"))
        .args(["run", "scenes/circle.toml", "--out", out])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = std::time::Instant::now() + Duration::from_secs(30);
    while partials().len() < 2 && std::time::Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(20));
    }
    common::send_signal(killed.id(), "KILL");
    killed.wait().unwrap();
    let left = partials();
    assert!(left.len() >= 2, "{left:?}");
    // A live writer's file (here a process that sleeps) must stay.
    let mut live = Command::new("sleep").arg("60").spawn().unwrap();
    let live_file = dir.join(format!(".circle.rrd.{}.Ab12Cd.partial", live.id()));
    std::fs::write(&live_file, "writing").unwrap();
    let result = twmr(&[
        "run",
        "scenes/circle.toml",
        "--set",
        "duration=1",
        "--out",
        out,
    ]);
    let _ = live.kill();
    let _ = live.wait();
    assert!(result.status.success(), "{}", stderr(&result));
    assert_eq!(
        partials(),
        [live_file.file_name().unwrap().to_string_lossy()],
        "left: {left:?}"
    );
}

#[test]
fn a_file_size_limit_ends_the_run_with_its_status_instead_of_killing_it() {
    let dir = temp_dir("ulimit");
    // No `trap '' XFSZ` here: the program itself must not die of SIGXFSZ (exit 153).
    let mut command = Command::new("bash");
    command
        .args([
            "-c",
            "ulimit -f 100; exec \"$0\" \"$@\"",
            env!("CARGO_BIN_EXE_twmr"),
        ])
        .args([
            "run",
            "scenes/circle.toml",
            "--no-csv",
            "--out",
            dir.to_str().unwrap(),
        ]);
    let out = bounded(command);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{:?}: {err}", out.status);
    assert!(err.contains("File too large"), "{err}");
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("circle.summary.json")).expect("summary written"),
    )
    .unwrap();
    assert_eq!(summary["status"], "recording_failed", "{summary}");
}

#[test]
fn errors_echo_a_long_value_cut_to_a_readable_line() {
    let dir = temp_dir("long");
    let long = "x".repeat(100_000);
    let spaced = "a ".repeat(50_000);
    let out_dir = dir.to_str().unwrap();
    let cases: Vec<Vec<String>> = vec![
        vec!["--set".into(), format!("name={long}")],
        vec!["--set".into(), format!("duration={long}")],
        vec!["--set".into(), format!("duration=\"{spaced}\"")],
        vec!["--set".into(), format!("{long}=1")],
        vec!["--set".into(), format!("duration.{long}=1")],
        vec!["--set".into(), long.clone()],
        vec!["--set".into(), "record.rate=1e300".into()],
    ];
    for case in &cases {
        let mut args = vec!["run", "scenes/circle.toml", "--out", out_dir];
        args.extend(case.iter().map(String::as_str));
        let out = twmr(&args);
        let err = stderr(&out);
        let head = |text: &str| text.chars().take(300).collect::<String>();
        assert_eq!(out.status.code(), Some(2), "{}", head(&err));
        for line in err.lines() {
            assert!(
                line.len() < 480, // the cut value twice and the list of the 13 scene tables
                "a line of {} bytes: {}…",
                line.len(),
                head(line)
            );
        }
    }
    let table = dir.join("t.csv");
    std::fs::write(&table, "a,b\n1,2\n").unwrap();
    let point = format!("{long}=1,x");
    let svg = dir.join("p.svg");
    let out = twmr(&[
        "plot",
        table.to_str().unwrap(),
        "--x",
        "a",
        "--y",
        "b",
        "--point",
        &point,
        "--out",
        svg.to_str().unwrap(),
    ]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2));
    assert!(err.lines().all(|l| l.len() < 500), "{} bytes", err.len());
}
