//! The `twmr` command line as a user meets it: outputs, determinism, and bad input.

mod common;

use common::{CsvTable, listing, run_bounded, temp_dir, twmr};

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

#[test]
fn same_scene_twice_gives_bit_identical_csv() {
    let mut csvs = Vec::new();
    for k in 0..2 {
        let dir = temp_dir(&format!("det{k}"));
        let out = twmr(&[
            "run",
            "scenes/circle.toml",
            "--set",
            "duration=8",
            "--no-rrd",
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        csvs.push(std::fs::read(dir.join("circle.csv")).unwrap());
    }
    assert!(csvs[0].len() > 10_000, "csv of {} bytes", csvs[0].len());
    assert!(csvs[0] == csvs[1], "the two CSVs differ");
}

#[test]
fn run_writes_csv_with_units_and_a_summary() {
    let dir = temp_dir("outputs");
    let out = twmr(&[
        "run",
        "scenes/infinity.toml",
        "--set",
        "duration=3",
        "--set",
        "record.rate=100",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = CsvTable::read(&dir.join("infinity.csv"));
    // Each column is there (`index` fails naming the file's columns if not).
    for col in [
        "t [s]",
        "x [m]",
        "e_dist [m]",
        "normal_force_right [N]",
        "slip_ratio_left [1]",
    ] {
        csv.index(col);
    }
    // 3 s at 100 Hz: samples at 0, 0.01, …, 3.00.
    assert_eq!(csv.rows.len(), 301);
    let t_last = *csv.numbers("t [s]").last().unwrap();
    assert!((t_last - 3.0).abs() < 1e-9, "last sample at {t_last} s");

    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("infinity.summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["status"], "completed");
    // The summary's RMSE (every physics step) agrees with the one the CSV's samples give
    // (every 10th step): √mean(e_dist²).
    let e_dist = csv.numbers("e_dist [m]");
    let from_csv = (e_dist.iter().map(|e| e.powi(2)).sum::<f64>() / e_dist.len() as f64).sqrt();
    let rmse = summary["metrics"]["rmse_position"].as_f64().unwrap();
    assert!(
        (rmse - from_csv).abs() / from_csv < 0.01,
        "summary RMSE {rmse} m, from the CSV {from_csv} m"
    );
    assert_eq!(summary["scene"]["ground"]["mu"], 0.7);
    assert_eq!(
        summary["scene"]["physics"]["dt"], 0.001,
        "defaults filled in"
    );
    assert!(dir.join("infinity.rrd").metadata().unwrap().len() > 1000);
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A bad scene: a one-line error naming the file and the key, a non-zero exit, no panic, no
/// output left behind.
fn rejects(scene: &Path, overrides: &[&str], must_mention: &[&str]) {
    let out_dir = scene.parent().unwrap().join("out");
    let mut args = vec![
        "run",
        scene.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ];
    for o in overrides {
        args.extend(["--set", o]);
    }
    let out = twmr(&args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "accepted: {args:?}");
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(
        stderr.trim_end().lines().count(),
        1,
        "not one line: {stderr}"
    );
    for m in must_mention {
        assert!(stderr.contains(m), "error does not mention `{m}`: {stderr}");
    }
    let left: Vec<_> = std::fs::read_dir(&out_dir)
        .map(|d| d.filter_map(|e| e.ok()).map(|e| e.file_name()).collect())
        .unwrap_or_default();
    assert!(left.is_empty(), "output left behind: {left:?}");
}

const GOOD: &str = r#"
duration = 1.0
[robot]
urdf = "URDF"
[trajectory]
type = "circle"
center = [0.0, 0.0]
radius = 10.0
omega = 0.1
"#;

fn good(dir: &Path) -> String {
    let urdf = std::fs::canonicalize("robots/twmr.urdf").unwrap();
    let _ = dir;
    GOOD.replace("URDF", urdf.to_str().unwrap())
}

#[test]
fn bad_scenes_are_rejected_with_file_and_key() {
    let dir = temp_dir("bad");
    let ok = write(&dir, "ok.toml", &good(&dir));
    // Sanity: the base scene is accepted.
    let out = twmr(&[
        "run",
        ok.to_str().unwrap(),
        "--no-rrd",
        "--no-csv",
        "--out",
        dir.join("ok_out").to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    let unknown = write(
        &dir,
        "unknown.toml",
        &(good(&dir) + "\n[ground]\nmuu = 0.3\n"),
    );
    rejects(&unknown, &[], &["unknown.toml", "ground", "muu"]);
    let wrong_type = write(
        &dir,
        "wrong_type.toml",
        &(good(&dir) + "\n[ground]\nmu = \"high\"\n"),
    );
    rejects(&wrong_type, &[], &["wrong_type.toml", "ground.mu"]);
    rejects(&ok, &["ground.mu=-0.1"], &["ok.toml", "ground.mu", "-0.1"]);
    rejects(&ok, &["ground.mu=nan"], &["ok.toml", "ground.mu", "NaN"]);
    rejects(&ok, &["physics.dt=0"], &["ok.toml", "physics.dt"]);
    rejects(&ok, &["physics.dt=-0.001"], &["ok.toml", "physics.dt"]);
    rejects(&ok, &["robot.urdf=\"missing.urdf\""], &["missing.urdf"]);
    rejects(
        &ok,
        &["robot.wheel_left_joint=\"left_wheel_hinge\""],
        &["twmr.urdf", "left_wheel_hinge", "robot.wheel_left_joint"],
    );
    rejects(
        &ok,
        &["robot.wheel_left_joint=\"wheel_right_joint\""],
        &["ok.toml", "both name", "wheel_right_joint"],
    );
    rejects(
        &ok,
        &[
            "robot.wheel_left_joint=\"wheel_right_joint\"",
            "robot.wheel_right_joint=\"wheel_left_joint\"",
        ],
        &["ok.toml", "not to the right"],
    );
    rejects(&ok, &["nonsense"], &["ok.toml", "key=value"]);
    rejects(&ok, &["name=\"..\""], &["ok.toml", "name"]);
    rejects(
        &ok,
        &[&format!("name=\"{}\"", "n".repeat(300))],
        &["ok.toml", "name"],
    );
    rejects(
        &ok,
        &["ground.mu=1e38"],
        &["ok.toml", "ground.mu", "at most 100"],
    );
    rejects(
        &ok,
        &["physics.tip_angle_deg=200"],
        &["ok.toml", "tip_angle_deg"],
    );
    rejects(&ok, &["initial.x=80"], &["ok.toml", "initial", "ground"]);
    // `check` agrees with `run` and runs nothing.
    let checked = twmr(&["check", ok.to_str().unwrap()]);
    assert!(
        checked.status.success(),
        "{}",
        String::from_utf8_lossy(&checked.stderr)
    );
    assert!(String::from_utf8_lossy(&checked.stdout).contains("ok"));
    let refused = twmr(&["check", ok.to_str().unwrap(), "--set", "ground.mu=-1"]);
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("ground.mu"));
    // A bad value in a flattened group of [controller] still names its key.
    rejects(
        &ok,
        &["controller.k2=\"high\""],
        &["ok.toml", "controller.k2"],
    );
    rejects(
        &ok,
        &["controller.smc_boundary=0"],
        &["ok.toml", "controller.smc_boundary"],
    );
    rejects(
        &ok,
        &["controller.bogus=1"],
        &["ok.toml", "controller", "bogus"],
    );
    let broken = write(&dir, "broken.toml", "duration = [1.0\n");
    rejects(&broken, &[], &["broken.toml"]);
    rejects(&dir.join("absent.toml"), &[], &["absent.toml"]);
}

#[test]
fn help_describes_every_option() {
    let out = twmr(&["run", "--help"]);
    let help = String::from_utf8_lossy(&out.stdout);
    for opt in [
        "--out",
        "--set",
        "--no-rrd",
        "--no-csv",
        "--connect",
        "--spawn",
        "--print-summary",
    ] {
        assert!(help.contains(opt), "run --help lacks {opt}");
    }
    let out = twmr(&["--help"]);
    let help = String::from_utf8_lossy(&out.stdout);
    assert!(help.contains("run") && help.contains("compare") && help.contains("bench"));
}

#[test]
fn plot_draws_one_line_per_series_value() {
    let dir = temp_dir("plot");
    let table = write(
        &dir,
        "t.csv",
        "physics.dt,physics.substeps,rmse_position [m]\n0.001,1,0.3\n0.001,4,0.1\n0.0005,1,0.2\n0.0005,4,0.05\n0.0005,8,0.04\n",
    );
    let svg = dir.join("t.svg");
    let out = twmr(&[
        "plot",
        table.to_str().unwrap(),
        "--x",
        "physics.substeps",
        "--y",
        "rmse_position",
        "--series",
        "physics.dt",
        "--point",
        "peer=2,0.25",
        "--out",
        svg.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&svg).unwrap();
    for label in [
        "physics.dt = 0.001",
        "physics.dt = 0.0005",
        "peer",
        "rmse_position [m]",
    ] {
        assert!(text.contains(label), "no `{label}` in the plot");
    }
    // Two lines of 2 and 3 points (and the two legend strokes).
    let polylines: Vec<usize> = text
        .split("<polyline")
        .skip(1)
        .map(|p| {
            p.split("points=\"")
                .nth(1)
                .unwrap()
                .split('"')
                .next()
                .unwrap()
                .split_whitespace()
                .count()
        })
        .collect();
    assert!(
        polylines.contains(&2) && polylines.contains(&3),
        "{polylines:?}"
    );
    let bad = twmr(&[
        "plot",
        table.to_str().unwrap(),
        "--x",
        "nope",
        "--y",
        "rmse_position",
        "--out",
        svg.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&bad.stderr);
    // A column the table does not have is bad input, as documented: exit 2.
    assert_eq!(bad.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("no column `nope`") && stderr.contains("t.csv"),
        "{stderr}"
    );
}

/// Starts `twmr run` on the paper circle (126 s of robot time, ≈ 1.5 s of wall clock) into `dir`,
/// lets it run for `after`, then sends it `signal` (via kill(1)); returns its exit status.
fn signal_run(dir: &Path, signal: &str, after: std::time::Duration) -> std::process::ExitStatus {
    let mut child = Command::new(env!("CARGO_BIN_EXE_twmr"))
        .args(["run", "scenes/circle.toml", "--out", dir.to_str().unwrap()])
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("twmr starts");
    std::thread::sleep(after);
    common::send_signal(child.id(), signal);
    // Bounded by the harness, not by luck: a hang fails here.
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(30);
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if std::time::Instant::now() > deadline {
            let _ = child.kill();
            panic!("twmr did not end within 30 s of SIG{signal}");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

#[test]
fn sigterm_and_sighup_end_a_run_like_ctrl_c() {
    for signal in ["TERM", "HUP", "INT"] {
        let dir = temp_dir(&format!("signal-{signal}"));
        let status = signal_run(&dir, signal, std::time::Duration::from_millis(400));
        assert_eq!(status.code(), Some(130), "SIG{signal}: {status:?}");
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.join("circle.summary.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(summary["status"], "interrupted", "SIG{signal}");
        let csv = std::fs::read_to_string(dir.join("circle.csv")).unwrap();
        let widths: Vec<usize> = csv.lines().map(|l| l.split(',').count()).collect();
        assert!(
            widths.len() > 2 && widths.iter().all(|w| *w == widths[0]),
            "SIG{signal}: a cut CSV"
        );
        assert!(dir.join("circle.rrd").exists(), "SIG{signal}: no recording");
        let left: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".partial"))
            .collect();
        assert!(left.is_empty(), "SIG{signal}: {left:?}");
    }
}

#[test]
fn a_killed_rerun_keeps_the_earlier_results() {
    let dir = temp_dir("rerun-kept");
    let first = twmr(&[
        "run",
        "scenes/circle.toml",
        "--set",
        "duration=2",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(first.status.success());
    let files = ["circle.csv", "circle.summary.json", "circle.rrd"];
    let before: Vec<Vec<u8>> = files
        .iter()
        .map(|f| std::fs::read(dir.join(f)).unwrap())
        .collect();
    // The full run, killed outright midway: the two-second run's files must stand unchanged.
    let status = signal_run(&dir, "KILL", std::time::Duration::from_millis(400));
    assert!(!status.success());
    for (f, old) in files.iter().zip(&before) {
        assert!(std::fs::read(dir.join(f)).unwrap() == *old, "{f} changed");
    }
}

/// `twmr ARGS` under a file-size limit of `kib` KiB, with SIGXFSZ ignored so that a write past
/// the limit fails with EFBIG ("File too large") as a write to a full disk fails with ENOSPC.
fn twmr_with_file_limit(kib: u32, args: &[&str]) -> Output {
    let mut command = Command::new("bash");
    command.args([
        "-c",
        &format!("trap '' XFSZ; ulimit -f {kib}; exec \"$0\" \"$@\""),
        env!("CARGO_BIN_EXE_twmr"),
    ]);
    command.args(args);
    run_bounded(command, std::time::Duration::from_secs(60))
}

#[test]
fn a_recording_that_cannot_be_written_ends_the_run_promptly_and_keeps_the_summary() {
    let dir = temp_dir("rrd-unwritable");
    let out = dir.to_str().unwrap();
    // The circle's recording is ≈ 6 MB: it hits a 512 KiB limit after a few seconds of the
    // 126 s run. Rerun's own file sink hung here for ever.
    let output = twmr_with_file_limit(
        512,
        &["run", "scenes/circle.toml", "--no-csv", "--out", out],
    );
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    let rrd = dir.join("circle.rrd");
    assert!(
        stderr.contains(&format!("cannot write {}", rrd.display()))
            && stderr.contains("File too large"),
        "{stderr}"
    );
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("circle.summary.json")).expect("summary written"),
    )
    .unwrap();
    assert_eq!(summary["status"], "recording_failed", "{summary}");
    assert!(summary["reason"].as_str().unwrap().contains("circle.rrd"));
    let steps = summary["steps"].as_u64().unwrap();
    assert!(
        steps < 126_000,
        "ran on for {steps} steps after the failure"
    );
    assert_eq!(listing(&dir), ["circle.summary.json"], "files left");

    // With the CSV too, whichever fails first ends the run, and nothing half-written stays.
    let dir = temp_dir("all-unwritable");
    let output = twmr_with_file_limit(
        512,
        &["run", "scenes/circle.toml", "--out", dir.to_str().unwrap()],
    );
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("cannot write ") && stderr.contains("File too large"),
        "{stderr}"
    );
    let left = listing(&dir);
    assert!(
        left.iter().all(|n| !n.ends_with(".partial")),
        "partial files left: {left:?}"
    );
}

#[test]
fn spawn_without_a_viewer_that_starts_fails_promptly() {
    // A `rerun` that cannot open a window, as on a machine without a display.
    let bin = temp_dir("fake-rerun");
    let fake = bin.join("rerun");
    std::fs::write(&fake, "#!/bin/sh\necho 'no display' >&2\nexit 1\n").unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    let dir = temp_dir("spawn-no-display");
    let mut command = Command::new(env!("CARGO_BIN_EXE_twmr"));
    command
        .args([
            "run",
            "scenes/circle.toml",
            "--spawn",
            "--set",
            "duration=1",
        ])
        .args(["--out", dir.to_str().unwrap()])
        .env("PATH", bin.path())
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY");
    let output = run_bounded(command, std::time::Duration::from_secs(60));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("--spawn: the Rerun viewer did not start"),
        "{stderr}"
    );
    assert!(listing(&dir).is_empty(), "{:?}", listing(&dir));
}

#[test]
fn a_rerun_whose_recording_fails_keeps_the_earlier_complete_run() {
    let dir = temp_dir("rrd-fails-keeps-earlier");
    let out = dir.to_str().unwrap();
    let earlier = twmr(&[
        "run",
        "scenes/circle.toml",
        "--set",
        "duration=2",
        "--out",
        out,
    ]);
    assert!(earlier.status.success());
    let names = ["circle.csv", "circle.rrd", "circle.summary.json"];
    assert_eq!(listing(&dir), names);
    let read = |n: &str| std::fs::read(dir.join(n)).unwrap();
    let before: Vec<Vec<u8>> = names.iter().map(|n| read(n)).collect();
    // Without its CSV, and its recording past a 512 KiB limit: the run fails.
    let output = twmr_with_file_limit(
        512,
        &["run", "scenes/circle.toml", "--no-csv", "--out", out],
    );
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("earlier run's outputs"), "{stderr}");
    assert_eq!(listing(&dir), names);
    for (name, bytes) in names.iter().zip(&before) {
        assert!(read(name) == *bytes, "{name} changed");
    }
}

/// Rows of the robot's chassis transform in the `.rrd` at `path` (one per recorded sample).
fn chassis_rows(path: &Path) -> usize {
    let mut f = std::fs::File::open(path).unwrap();
    let stores =
        rerun::ChunkStore::from_rrd_reader(&rerun::ChunkStoreConfig::COMPACTION_DISABLED, &mut f)
            .expect("the recording decodes");
    stores
        .iter()
        .filter(|(id, _)| id.is_recording())
        .flat_map(|(_, store)| store.iter_physical_chunks())
        .filter(|c| c.entity_path().to_string() == "/world/robot/base_link")
        .map(|c| c.num_rows())
        .sum()
}

#[test]
fn a_viewer_that_stops_reading_never_costs_the_rrd_file_its_samples() {
    // A "viewer" that accepts the connection and never reads a byte of it.
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port();
    std::thread::spawn(move || {
        let mut held = Vec::new();
        for stream in listener.incoming() {
            held.push(stream);
        }
    });
    let dir = temp_dir("silent-viewer");
    let mut command = Command::new(env!("CARGO_BIN_EXE_twmr"));
    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    command.args([
        "run",
        "scenes/circle.toml",
        "--no-csv",
        "--set",
        "duration=60",
        "--connect",
        &url,
        "--out",
        dir.to_str().unwrap(),
    ]);
    let output = run_bounded(command, std::time::Duration::from_secs(120));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(0), "{stderr}");
    assert!(
        stderr.contains("viewer did not keep up") && stderr.contains(".rrd file is complete"),
        "{stderr}"
    );
    // 60 s at 50 Hz: samples at 0, 0.02, …, 60.00, every one in the file.
    assert_eq!(chassis_rows(&dir.join("circle.rrd")), 3001);
}
