//! The scene-and-robot setup every integration test shares.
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
pub fn run_with_outputs(scene: &Scene, options: RunOptions) -> (RunReport, tempfile::TempDir) {
    let dir = tempfile::tempdir().expect("temp dir");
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

/// `twmr ARGS`, bounded at `limit`.
pub fn twmr_within(args: &[&str], limit: std::time::Duration) -> std::process::Output {
    let mut command = std::process::Command::new(env!("CARGO_BIN_EXE_twmr"));
    command.args(args);
    run_bounded(command, limit)
}

/// A fresh, empty temporary directory for the test `name` of this process.
pub fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("twmr-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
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
