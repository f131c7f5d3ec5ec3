//! What runs leave behind in a long-lived process (a sweep of thousands of runs): no threads,
//! no memory that grows with the number of runs. Alone in its binary, so that no other test's
//! threads or allocations are counted.

mod common;

use std::sync::atomic::AtomicBool;

use twmr_sim::runner::{RunOptions, run_scene};

/// Threads of this process.
fn threads() -> usize {
    std::fs::read_dir("/proc/self/task").unwrap().count()
}

/// Resident memory of this process, in bytes.
fn resident_bytes() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap();
    let pages: u64 = statm.split_whitespace().nth(1).unwrap().parse().unwrap();
    pages * 4096
}

#[test]
fn recorded_runs_leave_no_threads_and_no_growing_memory_behind() {
    let (scene, model) = common::setup(&["duration=0.5"]);
    let dir = common::temp_dir("resources");
    let options = RunOptions {
        out_dir: dir.path().to_path_buf(),
        rrd: true,
        ..RunOptions::default()
    };
    let run = || {
        run_scene(&scene, &model, &options, &AtomicBool::new(false), |_| {}).expect("run");
    };
    // The first runs set up what a process keeps once (the recording layout, allocator pools).
    for _ in 0..5 {
        run();
    }
    let (threads_before, memory_before) = (threads(), resident_bytes());
    let runs = 40;
    for _ in 0..runs {
        run();
    }
    assert_eq!(
        threads(),
        threads_before,
        "threads left behind by {runs} runs"
    );
    let growth = resident_bytes().saturating_sub(memory_before);
    // Rerun's blueprint leak held ≈ 120 KB per recorded run (≈ 5 MB here).
    assert!(
        growth < 1_500_000,
        "resident memory grew by {growth} bytes over {runs} recorded runs"
    );
    println!("{runs} runs: memory growth {growth} bytes");
}
