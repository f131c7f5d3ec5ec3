//! What `twmr` writes, and where, when its output paths or its process are hostile: devices,
//! links, FIFOs and directories as outputs, infinite and extreme numbers in plots, two runs in
//! one folder, killed runs' leftovers, a file-size limit, and values too long to echo.

mod common;

use common::{stderr, temp_dir, twmr};

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A small sweep-like table.
fn table(dir: &Path) -> PathBuf {
    let path = dir.join("t.csv");
    std::fs::write(&path, "mu,rmse [m]\n0.1,0.3\n0.2,0.1\n0.4,0.05\n").unwrap();
    path
}

fn plot(table: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "plot",
        s(table),
        "--x",
        "mu",
        "--y",
        "rmse",
        "--out",
        s(out),
    ];
    args.extend(extra);
    twmr(&args)
}

#[cfg(unix)]
fn is_char_device(path: &Path) -> bool {
    use std::os::unix::fs::FileTypeExt;
    std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_char_device())
}

#[cfg(unix)]
#[test]
fn plot_and_bench_write_through_links_into_devices_and_refuse_what_cannot_take_a_file() {
    let dir = temp_dir("targets");
    let table = table(&dir);
    // A link given as the output is written through: the link stays, its target is the plot.
    let real = dir.join("real.svg");
    std::fs::write(&real, "old").unwrap();
    let link = dir.join("link.svg");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    let out = plot(&table, &link, &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert!(std::fs::read_to_string(&real).unwrap().starts_with("<svg"));

    // A device node (the twin of /dev/null, made here so that a regression replaces this one
    // and not the machine's): written into, never replaced.
    let null = dir.join("null");
    let made = Command::new("mknod")
        .args([s(&null), "c", "1", "3"])
        .status();
    if made.is_ok_and(|s| s.success()) {
        let out = plot(&table, &null, &[]);
        assert!(out.status.success(), "{}", stderr(&out));
        assert!(is_char_device(&null), "the device was replaced");
        let out = twmr(&bench_args(&null));
        assert!(out.status.success(), "{}", stderr(&out));
        assert!(is_char_device(&null), "bench replaced the device");
    } else {
        eprintln!("mknod refused (not root): the device twin is not checked");
    }

    // A FIFO nobody reads would block an open for ever; a directory cannot take a file.
    let fifo = dir.join("fifo.svg");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let folder = dir.join("folder.svg");
    std::fs::create_dir(&folder).unwrap();
    for (target, expected) in [
        (&fifo, "a FIFO that nobody reads"),
        (&folder, "it is a directory, expected a file"),
    ] {
        // Refused at once (a directory before any work, the FIFO at its open).
        for out in [plot(&table, target, &[]), twmr(&bench_args(target))] {
            assert!(!out.status.success(), "{}", stderr(&out));
            assert!(stderr(&out).contains(expected), "{}", stderr(&out));
        }
    }
    assert!(folder.is_dir() && std::fs::read_dir(&folder).unwrap().count() == 0);

    // A bench table through a link, as a plot.
    let table_link = dir.join("bench.csv");
    std::os::unix::fs::symlink("bench-real.csv", &table_link).unwrap();
    let out = twmr(&bench_args(&table_link));
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        std::fs::symlink_metadata(&table_link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    let written = std::fs::read_to_string(dir.join("bench-real.csv")).unwrap();
    assert!(written.starts_with("name,raw [steps/s]"), "{written}");
}

/// `twmr bench` of a short scene into the table `csv`.
fn bench_args(csv: &Path) -> Vec<&str> {
    vec![
        "bench",
        "scenes/circle_on_path.toml",
        "--set",
        "duration=0.05",
        "--repeat",
        "1",
        "--csv",
        s(csv),
    ]
}

/// The machine's own /dev/null and /dev/stdout (not broken on purpose in a check of this test:
/// as root the bug replaces them; the device twin above is that check).
#[cfg(unix)]
#[test]
fn plot_writes_into_the_real_dev_null_and_dev_stdout() {
    let dir = temp_dir("dev");
    let table = table(&dir);
    let out = plot(&table, Path::new("/dev/null"), &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(is_char_device(Path::new("/dev/null")));
    // Here stdout is a pipe the test reads.
    let out = plot(&table, Path::new("/dev/stdout"), &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("<svg"));
    assert!(std::fs::symlink_metadata("/dev/stdout").is_ok());
}

#[test]
fn plot_refuses_other_extensions_infinite_points_and_unreadable_tables() {
    let dir = temp_dir("plot-refusals");
    let table = table(&dir);
    let jpg = dir.join("x.jpg");
    let out = plot(&table, &jpg, &[]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("expected a file ending in .svg or .png"));
    assert!(!jpg.exists());

    let svg = dir.join("x.svg");
    for point in ["a=inf,1", "a=1,nan", "a=-inf,-inf"] {
        let out = plot(&table, &svg, &["--point", point]);
        assert_eq!(out.status.code(), Some(2), "{point}: {}", stderr(&out));
        assert!(
            stderr(&out).contains(&format!("--point {point}")),
            "{}",
            stderr(&out)
        );
    }
    // Finite but beyond what an axis can hold: refused, naming the point.
    let out = plot(&table, &svg, &["--point", "far=1.7e308,1"]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("point `far`"), "{}", stderr(&out));
    // A device of endless zeros is no table (it filled the memory).
    let out = plot(Path::new("/dev/zero"), &svg, &[]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("it is a device, expected a regular file"));
    assert!(!svg.exists());
}

#[test]
fn plot_of_extreme_values_and_log_axes_ends_with_a_plot_or_an_error() {
    let dir = temp_dir("plot-extremes");
    let table = dir.join("e.csv");
    // Values whose padding overflowed to infinity (and a tick loop that spun for ever).
    std::fs::write(
        &table,
        "x,y\n-1.7976931348623157e308,1.7976931348623157e308\n1e300,-1e300\n1e-300,0\n0,-5\n5e-324,1e-310\n",
    )
    .unwrap();
    for (k, flags) in [
        &[][..],
        &["--log-x"],
        &["--log-y"],
        &["--log-x", "--log-y", "--abs-y"],
        &["--point", "p=1e300,-1e300"],
        &["--point", "p=-1e300,1e300"],
    ]
    .iter()
    .enumerate()
    {
        for ext in ["svg", "png"] {
            let out = dir.join(format!("e{k}.{ext}"));
            let mut args = vec!["plot", s(&table), "--x", "x", "--y", "y", "--out", s(&out)];
            args.extend(flags.iter());
            let result = twmr(&args);
            let err = stderr(&result);
            assert!(!err.contains("panicked"), "{flags:?}: {err}");
            if result.status.success() {
                assert!(std::fs::metadata(&out).unwrap().len() > 100, "{flags:?}");
            } else {
                assert_eq!(err.trim_end().lines().count(), 1, "{flags:?}: {err}");
            }
        }
    }
    // Only zeros and negatives on a log axis: nothing to draw, said in one line.
    std::fs::write(&table, "x,y\n0,1\n-1,2\n").unwrap();
    let out = dir.join("none.svg");
    let result = twmr(&[
        "plot",
        s(&table),
        "--x",
        "x",
        "--y",
        "y",
        "--log-x",
        "--out",
        s(&out),
    ]);
    assert_eq!(result.status.code(), Some(1), "{}", stderr(&result));
    assert!(
        stderr(&result).contains("nothing to plot"),
        "{}",
        stderr(&result)
    );
}

/// The CSV's reference heading is wrapped as the measured one is, so the two plot without 2π
/// jumps between them: over 8 s of a 1.5 rad/s turn (12 rad) both stay in (−π, π] and within
/// a tenth of a radian of each other, modulo 2π.
#[test]
fn theta_ref_is_wrapped_as_theta_is() {
    let scene = common::scene("scenes/tight_turn.toml", &[]);
    let (report, _dir) = common::run_with_outputs(&scene, Default::default());
    let table = common::CsvTable::read(report.csv_path.as_deref().expect("a CSV"));
    let mut largest: f64 = 0.0;
    for row in &table.rows {
        let (reference, measured) = (
            table.number(row, "theta_ref [rad]"),
            table.number(row, "theta [rad]"),
        );
        // Without the wrap it reached 13.6 rad.
        assert!(
            reference.abs() <= std::f64::consts::PI,
            "theta_ref {reference}"
        );
        let apart = twmr_sim::trajectory::wrap_angle(reference - measured).abs();
        largest = largest.max(apart);
    }
    assert!(largest < 0.1, "{largest}");
}

/// `rmse_after_transient` leaves out the scene's `transient` (20 s unless it says): from 0 it
/// is the whole run's RMSE, from 2 s of a 4 s run another figure, and a transient longer than
/// the run leaves nothing (NaN).
#[test]
fn the_transient_of_rmse_after_transient_is_a_scene_key() {
    let summary = |transient: &str| {
        let scene = common::scene("scenes/slip_step.toml", &["duration=4.0", transient]);
        let (report, _dir) = common::run_with_outputs(&scene, Default::default());
        report.summary
    };
    let run = |transient: &str| summary(transient).metrics;
    let whole = run("transient=0.0");
    assert_eq!(whole.rmse_after_transient, whole.rmse_position);
    let later = run("transient=2.0");
    assert!(later.rmse_after_transient.is_finite());
    assert!((later.rmse_after_transient - later.rmse_position).abs() > 1e-6);
    assert!(
        run("duration=4.0").rmse_after_transient.is_nan(),
        "20 s of a 4 s run"
    );
    // The summary's definition of the figure says which transient it left out.
    let definitions = serde_json::to_value(&summary("transient=2.0").definitions).unwrap();
    let said = definitions["rmse_after_transient"]
        .as_str()
        .unwrap_or_default();
    assert!(said.contains("from t = 2 s on"), "{said}");
}
