//! `twmr sweep` given hostile or changing inputs: names that would leave `--out`, values that
//! would share a file, robots edited between runs, paths spelled otherwise, runs that fail,
//! unknown metrics, ranges that overflow. Each run is a short scene (1 s).

mod common;

use common::{CsvTable, stderr, temp_dir, twmr, twmr_in};

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A copy of the circle scene and its robot in `dir` (`scenes/circle.toml`,
/// `robots/twmr.urdf`), to edit.
fn workspace(dir: &Path) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    std::fs::create_dir_all(dir.join("scenes")).unwrap();
    std::fs::create_dir_all(dir.join("robots")).unwrap();
    std::fs::copy(
        root.join("scenes/circle.toml"),
        dir.join("scenes/circle.toml"),
    )
    .unwrap();
    std::fs::copy(root.join("robots/twmr.urdf"), dir.join("robots/twmr.urdf")).unwrap();
    dir.join("scenes/circle.toml")
}

#[test]
fn names_that_would_leave_the_output_folder_are_refused_at_load() {
    let dir = temp_dir("names");
    let scene = std::fs::canonicalize("scenes/circle.toml").unwrap();
    let out = dir.join("out");
    for (head, plot, key) in [
        ("name = \"../escaped\"", "", "name: got \"../escaped\""),
        ("name = \"/tmp/escaped\"", "", "name: got \"/tmp/escaped\""),
        ("name = \"\"", "", "name: got \"\""),
        (
            "",
            "[[plot]]\nx = \"ground.mu\"\ny = \"rmse_position\"\nfile = \"../escaped\"",
            "plot[0].file: got \"../escaped\"",
        ),
        (
            "",
            "[[plot]]\nx = \"ground.mu\"\ny = \"rmse_position\"\nfile = \"/tmp/escaped\"",
            "plot[0].file: got \"/tmp/escaped\"",
        ),
    ] {
        let file = dir.join("e.toml");
        std::fs::write(
            &file,
            format!(
                "{head}\nscenes = [{scene:?}]\n[set]\nduration = 1.0\n[vary]\nground.mu = [0.1]\n{plot}\n"
            ),
        )
        .unwrap();
        let o = twmr(&[
            "sweep",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{head}{plot}: {}", stderr(&o));
        assert!(stderr(&o).contains(key), "{key}: {}", stderr(&o));
        assert!(!out.exists(), "{head}{plot}: output written");
        assert!(!dir.join("escaped.sweep").exists() && !dir.join("escaped.png").exists());
    }
}

#[test]
fn values_that_differ_only_in_unsafe_characters_keep_their_own_files() {
    let dir = temp_dir("collide");
    let scene = workspace(&dir);
    // `../robots/twmr.urdf` and `../robots_twmr.urdf` are both `.._robots_twmr.urdf` once
    // made file-name safe.
    std::fs::copy(dir.join("robots/twmr.urdf"), dir.join("robots_twmr.urdf")).unwrap();
    let out = dir.join("out");
    let o = twmr(&[
        "sweep",
        scene.to_str().unwrap(),
        "--vary",
        "robot.urdf=\"../robots/twmr.urdf\",\"../robots_twmr.urdf\"",
        "--vary",
        "ground.mu=0.1,0.5",
        "--set",
        "duration=1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let folder = out.join("circle.sweep");
    let table = CsvTable::read(&folder.join("table.csv"));
    let rows = &table.rows;
    assert_eq!(rows.len(), 4);
    let mut names: Vec<&str> = rows.iter().map(|r| table.cell(r, "name")).collect();
    for name in &names {
        assert!(
            folder.join(format!("{name}.summary.json")).is_file(),
            "{name}"
        );
    }
    names.sort();
    names.dedup();
    assert_eq!(
        names.len(),
        4,
        "two rows point at one run's files: {names:?}"
    );
    // Run again: all four are kept, none overwritten.
    let again = twmr(&[
        "sweep",
        scene.to_str().unwrap(),
        "--vary",
        "robot.urdf=\"../robots/twmr.urdf\",\"../robots_twmr.urdf\"",
        "--vary",
        "ground.mu=0.1,0.5",
        "--set",
        "duration=1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        stderr(&again).contains("(4 kept from before"),
        "{}",
        stderr(&again)
    );
}

/// Sweeps `scene` over two friction values for 1 s into `out`, from `cwd`.
fn short_sweep(cwd: &Path, scene: &str, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "sweep",
        scene,
        "--vary",
        "ground.mu=0.1,0.5",
        "--set",
        "duration=1",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(extra);
    twmr_in(cwd, &args)
}

#[test]
fn an_edited_robot_reruns_its_runs_and_a_respelled_path_keeps_them() {
    let dir = temp_dir("stale");
    let scene = workspace(&dir);
    let out = dir.join("out");
    let first = short_sweep(&dir, "scenes/circle.toml", &out, &[]);
    assert!(first.status.success(), "{}", stderr(&first));
    let summary = out.join("circle.sweep/circle__ground.mu=0.1.summary.json");
    let mass = |path: &Path| -> f64 {
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        s["robot"]["mass"].as_f64().unwrap()
    };
    let before = mass(&summary);

    // The same sweep, spelled otherwise: the scene by its absolute path, started from
    // another folder; and through `..`. Nothing changed, so everything is kept.
    let elsewhere = temp_dir("stale-cwd");
    for spelling in [
        scene.to_str().unwrap().to_string(),
        dir.join("robots/../scenes/circle.toml")
            .to_str()
            .unwrap()
            .to_string(),
    ] {
        let again = short_sweep(&elsewhere, &spelling, &out, &[]);
        assert!(
            stderr(&again).contains("(2 kept from before"),
            "{spelling}: {}",
            stderr(&again)
        );
    }

    // The chassis 8 → 12 kg: the scene is the same, the robot is not.
    let urdf = dir.join("robots/twmr.urdf");
    let text = std::fs::read_to_string(&urdf).unwrap();
    assert!(text.contains("<mass value=\"8.0\"/>"));
    std::fs::write(
        &urdf,
        text.replacen("<mass value=\"8.0\"/>", "<mass value=\"12.0\"/>", 1),
    )
    .unwrap();
    let edited = short_sweep(&dir, "scenes/circle.toml", &out, &[]);
    let says = stderr(&edited);
    assert!(edited.status.success(), "{says}");
    assert!(!says.contains("kept from before"), "{says}");
    assert!(says.contains("inputs of 2 runs changed"), "{says}");
    assert!((mass(&summary) - before - 4.0).abs() < 1e-9, "{says}");
}

#[test]
fn shards_run_with_different_overrides_are_not_merged() {
    let dir = temp_dir("merge-mix");
    let (a, b) = (dir.join("a"), dir.join("b"));
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for (out, shard, duration) in [(&a, "0/2", "duration=1"), (&b, "1/2", "duration=1.5")] {
        let o = twmr(&[
            "sweep",
            "scenes/circle.toml",
            "--vary",
            "ground.mu=0.1,0.5",
            "--set",
            duration,
            "--shard",
            shard,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let merged = dir.join("merged");
    let o = twmr_in(
        root,
        &[
            "sweep",
            "merge",
            a.join("circle.sweep").to_str().unwrap(),
            b.join("circle.sweep").to_str().unwrap(),
            "--out",
            merged.to_str().unwrap(),
        ],
    );
    let says = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{says}");
    assert!(
        says.contains("`duration` is 1.0 in one and 1.5 in the other"),
        "{says}"
    );
    assert!(!merged.join("table.csv").exists());
}

#[test]
fn a_run_that_fails_is_a_row_and_the_others_complete() {
    let dir = temp_dir("failed");
    let scene = workspace(&dir);
    let out = dir.join("out");
    let vary = "robot.urdf=\"../robots/twmr.urdf\",\"../robots/missing.urdf\"";
    let args = |extra: &'static str| {
        vec![
            "sweep".to_string(),
            scene.to_str().unwrap().to_string(),
            "--vary".into(),
            vary.into(),
            "--vary".into(),
            extra.into(),
            "--set".into(),
            "duration=1".into(),
            "--table".into(),
            "rmse_position".into(),
            "--out".into(),
            out.to_str().unwrap().to_string(),
        ]
    };
    let run = |a: Vec<String>| {
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        twmr(&a)
    };
    let folder = out.join("circle.sweep");
    let o = run(args("ground.mu=0.1,0.5"));
    let says = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{says}");
    assert!(says.contains("2 of 4 runs failed"), "{says}");
    let table = CsvTable::read(&folder.join("table.csv"));
    let rows = &table.rows;
    assert_eq!(rows.len(), 4);
    for row in rows {
        let (status, error) = (table.cell(row, "status"), table.cell(row, "error"));
        if table.cell(row, "robot.urdf").contains("missing") {
            assert_eq!(status, "failed");
            assert!(error.contains("missing.urdf"), "{error}");
        } else {
            assert_eq!(status, "completed");
            assert!(error.is_empty(), "{error}");
        }
    }
    let md = std::fs::read_to_string(folder.join("table.md")).unwrap();
    assert_eq!(md.matches("| failed |").count(), 2, "{md}");

    // A write that fails: a folder where a run's summary goes.
    let name = rows
        .iter()
        .map(|r| table.cell(r, "name").to_string())
        .find(|n| n.contains("robots_twmr.urdf~") && n.ends_with("ground.mu=0.1"))
        .unwrap();
    std::fs::remove_file(folder.join(format!("{name}.summary.json"))).unwrap();
    std::fs::create_dir(folder.join(format!("{name}.summary.json"))).unwrap();
    let o = run(args("ground.mu=0.1,0.5"));
    let says = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{says}");
    assert!(says.contains("3 of 4 runs failed"), "{says}");
    assert!(says.contains(&format!("run {name}: ")), "{says}");
    let table = CsvTable::read(&folder.join("table.csv"));
    let rows = &table.rows;
    let completed = rows
        .iter()
        .filter(|r| table.cell(r, "status") == "completed")
        .count();
    assert_eq!(completed, 1, "{rows:?}");
}

#[test]
fn an_unknown_table_metric_or_an_overflowing_range_is_refused_before_any_run() {
    let dir = temp_dir("refused");
    let out = dir.join("out");
    for (vary, table, must) in [
        (
            "ground.mu=0.1,0.5",
            "rmse_position,rmse_positon",
            "`rmse_positon` (--table, [table] columns) is not a metric; expected one of: ",
        ),
        (
            "ground.mu=-1e308:1e308:1",
            "",
            "--vary ground.mu=-1e308:1e308:1: the range gives more than 10^308 values",
        ),
    ] {
        let mut args = vec![
            "sweep",
            "scenes/circle.toml",
            "--vary",
            vary,
            "--set",
            "duration=1",
            "--out",
            out.to_str().unwrap(),
        ];
        if !table.is_empty() {
            args.extend(["--table", table]);
        }
        let o = twmr(&args);
        let says = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{vary}: {says}");
        assert!(says.contains(must), "{vary}: {says}");
        assert!(!says.contains("NaN"), "{says}");
        assert!(!out.exists(), "{vary}: a run was started");
    }
}

#[test]
fn files_that_are_not_regular_files_are_refused_without_blocking() {
    let dir = temp_dir("fifo");
    let folder = dir.join("x.sweep");
    std::fs::create_dir_all(&folder).unwrap();
    let fifo = folder.join("sweep.json");
    let made = Command::new("mkfifo").arg(&fifo).status();
    if !made.is_ok_and(|s| s.success()) {
        return;
    }
    for args in [
        vec!["sweep", "merge", folder.to_str().unwrap()],
        vec!["sweep", fifo.to_str().unwrap(), "--vary", "ground.mu=0.1"],
        vec!["sweep", "/dev/zero", "--vary", "ground.mu=0.1"],
    ] {
        let child = Command::new(env!("CARGO_BIN_EXE_twmr"))
            .args(&args)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let o = common::output_within(child, std::time::Duration::from_secs(30));
        let says = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {says}");
        assert!(says.contains("expected a regular file"), "{args:?}: {says}");
    }
}
