//! What the integration tests share: the scene-and-robot setup, `twmr` run bounded, temporary
//! directories and CSV columns read by their names.
#![allow(dead_code)]

use std::path::Path;
use std::sync::atomic::AtomicBool;

use twmr_sim::metrics::Metrics;
use twmr_sim::physics::World;
use twmr_sim::robot::RobotModel;
use twmr_sim::runner::{RunOptions, RunReport, run_scene};
use twmr_sim::sample::Status;
use twmr_sim::scene::Scene;
use twmr_sim::sim::Simulation;

/// A scene file with `--set` overrides.
pub fn scene(file: &str, overrides: &[&str]) -> Scene {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scene::load(Path::new(file), &o).expect("scene loads")
}

/// The robot of a scene.
pub fn robot(scene: &Scene) -> RobotModel {
    RobotModel::load(&scene.robot, &scene.robot.urdf).expect("robot loads")
}

/// `scenes/circle.toml` with overrides, and its robot.
pub fn setup(overrides: &[&str]) -> (Scene, RobotModel) {
    let s = scene("scenes/circle.toml", overrides);
    let m = robot(&s);
    (s, m)
}

/// The Rapier world of a scene, with the robot at its initial state.
pub fn world(scene: &Scene, model: &RobotModel) -> World {
    World::new(
        &Simulation::setup(scene, model),
        &scene.robot,
        &scene.physics,
    )
}

/// Runs a scene to its end in memory; returns how it ended and its metrics.
pub fn simulate(file: &str, overrides: &[&str]) -> (Status, Metrics) {
    let s = scene(file, overrides);
    let m = robot(&s);
    let mut sim = Simulation::new(&s, &m);
    let mut metrics = Metrics::new(s.physics.dt);
    while let Some(sample) = sim.step() {
        metrics.add(&sample);
    }
    (sim.status().cloned().expect("the run ended"), metrics)
}

/// Runs a scene with its outputs in a fresh temporary directory (kept alive by the returned
/// guard).
pub fn run_with_outputs(scene: &Scene, options: RunOptions) -> (RunReport, TempDir) {
    let dir = temp_dir("run");
    let options = RunOptions {
        out_dir: dir.path().to_path_buf(),
        ..options
    };
    let model = robot(scene);
    let report =
        run_scene(scene, &model, &options, &AtomicBool::new(false), |_| {}).expect("run succeeds");
    (report, dir)
}

/// The output of `child` once it ends, which must be within `limit`: a hang is killed and
/// fails the test instead of stalling the suite.
pub fn output_within(
    child: std::process::Child,
    limit: std::time::Duration,
) -> std::process::Output {
    let pid = child.id();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(child.wait_with_output());
    });
    match rx.recv_timeout(limit) {
        Ok(output) => output.expect("the process's output"),
        Err(_) => {
            let _ = std::process::Command::new("kill")
                .args(["-9", &pid.to_string()])
                .status();
            panic!("process {pid} did not end within {limit:?}");
        }
    }
}

/// Sends `signal` (`TERM`, `INT`, ...) to the process `pid`, through kill(1).
pub fn send_signal(pid: u32, signal: &str) {
    let sent = std::process::Command::new("kill")
        .args([format!("-{signal}"), pid.to_string()])
        .status()
        .expect("kill runs");
    assert!(sent.success(), "kill -{signal} {pid}");
}

/// `command` run to its end within `limit`, stdin closed, stdout and stderr captured: a hang
/// fails the test instead of stalling the suite.
pub fn run_bounded(
    mut command: std::process::Command,
    limit: std::time::Duration,
) -> std::process::Output {
    use std::process::Stdio;
    let child = command
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starts");
    output_within(child, limit)
}

/// How long a `twmr` command of a test may take before it counts as hung: a bound on hangs,
/// far above any command's run time, not a timing check.
pub const TWMR_LIMIT: std::time::Duration = std::time::Duration::from_secs(300);

/// `twmr ARGS` run in the package's root, bounded at [`TWMR_LIMIT`].
pub fn twmr(args: &[&str]) -> std::process::Output {
    twmr_within(args, TWMR_LIMIT)
}

/// `twmr ARGS` run in `cwd`, bounded at [`TWMR_LIMIT`].
pub fn twmr_in(cwd: &Path, args: &[&str]) -> std::process::Output {
    let mut command = std::process::Command::new(env!("CARGO_BIN_EXE_twmr"));
    command.args(args).current_dir(cwd);
    run_bounded(command, TWMR_LIMIT)
}

/// `twmr ARGS`, bounded at `limit`.
pub fn twmr_within(args: &[&str], limit: std::time::Duration) -> std::process::Output {
    let mut command = std::process::Command::new(env!("CARGO_BIN_EXE_twmr"));
    command.args(args);
    run_bounded(command, limit)
}

/// A fresh, empty temporary directory for the test `name` (`twmr-test-NAME-XXXXXX`), removed
/// when the guard drops; kept, and its path printed, when the test fails, for a look inside.
/// It reads as a `Path` (`dir.join(..)`, `&dir`).
pub struct TempDir(Option<tempfile::TempDir>);

/// See [`TempDir`].
pub fn temp_dir(name: &str) -> TempDir {
    let dir = tempfile::Builder::new()
        .prefix(&format!("twmr-test-{name}-"))
        .tempdir()
        .expect("a temporary directory");
    TempDir(Some(dir))
}

impl TempDir {
    pub fn path(&self) -> &Path {
        self.0.as_ref().expect("not dropped").path()
    }
}

impl std::ops::Deref for TempDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        self.path()
    }
}

impl AsRef<Path> for TempDir {
    fn as_ref(&self) -> &Path {
        self.path()
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if let Some(dir) = self.0.take()
            && std::thread::panicking()
        {
            eprintln!("kept for inspection: {}", dir.keep().display());
        }
    }
}

/// The names in `dir`, sorted.
pub fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// A process's stderr as text.
pub fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A CSV file read whole: its header and its rows, each cell found by its column's name.
pub struct CsvTable {
    pub path: std::path::PathBuf,
    pub header: csv::StringRecord,
    pub rows: Vec<csv::StringRecord>,
}

impl CsvTable {
    pub fn read(path: &Path) -> CsvTable {
        let mut reader =
            csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let header = reader
            .headers()
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
            .clone();
        let rows = reader
            .records()
            .map(|r| r.unwrap_or_else(|e| panic!("{}: {e}", path.display())))
            .collect();
        CsvTable {
            path: path.to_path_buf(),
            header,
            rows,
        }
    }

    /// The position of the column `name` (`"e_dist [m]"`, `"status"`): a missing column fails
    /// the test, naming the file and the columns it has.
    pub fn index(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| {
                panic!(
                    "{}: no column `{name}`; the columns are {:?}",
                    self.path.display(),
                    self.header.iter().collect::<Vec<_>>()
                )
            })
    }

    /// The cell of `row` in the column `name`.
    pub fn cell<'a>(&self, row: &'a csv::StringRecord, name: &str) -> &'a str {
        &row[self.index(name)]
    }

    /// The cell of `row` in the column `name`, as a number.
    pub fn number(&self, row: &csv::StringRecord, name: &str) -> f64 {
        let text = self.cell(row, name);
        text.parse().unwrap_or_else(|e| {
            panic!(
                "{}: `{name}` = {text:?} is not a number: {e}",
                self.path.display()
            )
        })
    }

    /// The column `name`, as text.
    pub fn texts(&self, name: &str) -> Vec<String> {
        let i = self.index(name);
        self.rows.iter().map(|r| r[i].to_string()).collect()
    }

    /// The column `name`, as numbers.
    pub fn numbers(&self, name: &str) -> Vec<f64> {
        self.rows.iter().map(|r| self.number(r, name)).collect()
    }
}

/// The column `name` (`"e_dist [m]"`, header and unit as the file spells them) of the CSV file
/// at `path`, as numbers.
pub fn csv_column(path: &Path, name: &str) -> Vec<f64> {
    CsvTable::read(path).numbers(name)
}

/// The column `name` of the CSV file at `path`, as text (a status, a run's name).
pub fn csv_text_column(path: &Path, name: &str) -> Vec<String> {
    CsvTable::read(path).texts(name)
}
pub mod turtlebot;
