//! A recording read back: the entities a user expects, with the expected numbers of rows.

mod common;

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::AtomicBool;

use twmr_sim::robot::RobotModel;
use twmr_sim::runner::{RunOptions, run_scene};
use twmr_sim::scene::Scene;

fn rows_per_entity(path: &Path) -> BTreeMap<String, usize> {
    let mut f = std::fs::File::open(path).unwrap();
    let stores =
        rerun::ChunkStore::from_rrd_reader(&rerun::ChunkStoreConfig::COMPACTION_DISABLED, &mut f)
            .expect("the recording decodes");
    let mut rows = BTreeMap::new();
    let mut recordings = 0;
    for (id, store) in &stores {
        if !id.is_recording() {
            continue;
        }
        recordings += 1;
        for chunk in store.iter_physical_chunks() {
            *rows.entry(chunk.entity_path().to_string()).or_insert(0) += chunk.num_rows();
        }
    }
    assert_eq!(recordings, 1);
    assert!(stores.len() >= 2, "no blueprint store in the file");
    rows
}

#[test]
fn recording_holds_scene_robot_and_time_series() {
    let overrides = vec![
        "duration=2".to_string(),
        "ground.patches=[{min=[3.0,-2.0],max=[6.0,2.0],mu=0.1}]".to_string(),
    ];
    let scene = Scene::load(Path::new("scenes/circle.toml"), &overrides).unwrap();
    let model = RobotModel::load(&scene.robot, &scene.robot.urdf).unwrap();
    let dir = common::temp_dir("rrd");
    let options = RunOptions {
        out_dir: dir.to_path_buf(),
        ..RunOptions::default()
    };
    let report = run_scene(&scene, &model, &options, &AtomicBool::new(false), |_| {}).unwrap();
    let rows = rows_per_entity(report.rrd_path.as_ref().unwrap());

    // 2 s at 50 Hz: samples at 0, 0.02, …, 2.00.
    let samples = 101;
    for entity in [
        "/world/robot/base_link",
        "/world/robot/base_link/wheel_left_link",
        "/world/robot/base_link/wheel_right_link",
        "/world/contact_force/right",
        "/world/contact_force/left",
        "/plots/tracking_error/e_dist",
        "/plots/linear_velocity/v_d",
        "/plots/linear_velocity/v",
        "/plots/angular_velocity/omega_d",
        "/plots/torque/torque_applied_right",
        "/plots/torque/torque_requested_left",
        "/plots/normal_force/normal_force_left",
        "/plots/normal_force/caster_normal_force",
        "/plots/slip_velocity/slip_long_right",
        "/plots/slip_velocity/slip_lat_left",
        "/plots/slip_ratio/slip_ratio_right",
    ] {
        let n = rows.get(entity).copied().unwrap_or(0);
        // One row per sample; plots and arrows also carry one static style row.
        let styled = entity.starts_with("/plots/") || entity.starts_with("/world/contact_force/");
        let expected = samples + usize::from(styled);
        assert_eq!(
            n,
            expected,
            "{entity}: {n} rows; entities: {:?}",
            rows.keys().collect::<Vec<_>>()
        );
    }
    for entity in [
        "/world/ground",
        "/world/reference",
        "/world/robot/base_link/visual_0",
        "/world/robot/base_link/wheel_left_link/visual_0",
        "/world/robot/base_link/wheel_left_link/spoke",
        "/world/robot/base_link/caster_link",
    ] {
        assert_eq!(
            rows.get(entity).copied(),
            Some(1),
            "{entity}: static, one row"
        );
    }
    assert!(rows.get("/world/path").copied().unwrap_or(0) >= 1);
    // Torque limits are not plotted with the limiter off (they are ±∞).
    assert!(!rows.contains_key("/plots/torque/torque_limit_high_right"));
}
