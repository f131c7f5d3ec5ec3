//! Wheel odometry in contact physics: it drifts by the integrated slip, and stays true without
//! slip, once its wheel radius is calibrated on a run without slip (as on a real robot).

mod common;

use twmr_sim::sim::Simulation;

/// One run with the sensors on: (the odometry's error along the heading at the end, the
/// integrated longitudinal slip ∫ (s_x,R + s_x,L)/2 dt, the distance driven), all in m.
fn drift(file: &str, overrides: &[&str]) -> (f64, f64, f64) {
    let mut all = vec!["sensors.enabled=true"];
    all.extend_from_slice(overrides);
    let scene = common::scene(file, &all);
    let model = common::robot(&scene);
    let mut sim = Simulation::new(&scene, &model);
    let (mut slip, mut distance, mut along) = (0.0, 0.0, 0.0);
    let dt = scene.physics.dt;
    while let Some(s) = sim.step() {
        let m = &s.measurement;
        let odometry = s.sensors.expect("sensors on").odometry;
        along = (odometry.x - m.x) * m.theta.cos() + (odometry.y - m.y) * m.theta.sin();
        if !s.last {
            slip += (m.wheels[0].slip_long + m.wheels[1].slip_long) / 2.0 * dt;
            distance += m.v * dt;
        }
    }
    (along, slip, distance)
}

#[test]
fn odometry_drifts_by_the_integrated_slip_and_stays_true_without_it() {
    // Calibration on the straight without the ice or the speed step: the soft contact rolls
    // the wheels on R − δ/2 (δ ≈ 0.3 mm), so odometry on the URDF's R overshoots by ≈ 0.24 %.
    let nominal = 0.0635;
    let straight = "scenes/slip_step.toml";
    let (over, _, distance) = drift(
        straight,
        &["ground.patches=[]", "trajectory.speed_after=0.5"],
    );
    let calibrated = nominal * distance / (distance + over);
    let radius = format!("sensors.wheel_radius={calibrated}");
    // Another run without slip: the same straight with its speed step at 1 m/s².
    let (true_run, no_slip, distance) = drift(
        straight,
        &["ground.patches=[]", "controller.a_max=1.0", &radius],
    );
    // Onto the ice: the wheels spin up at the speed step.
    let (on_ice, slip, _) = drift(straight, &[&radius]);
    println!(
        "calibrated R {calibrated:.6} m; without slip {true_run:.2e} m over {distance:.2} m; \
         on the ice {on_ice:.4} m of drift against {slip:.4} m of slip"
    );
    assert!(
        true_run.abs() < 1e-4 * distance && no_slip.abs() < 1e-3 && slip > 0.3,
        "without slip: {true_run:.2e} m over {distance:.2} m (slip {no_slip:.2e} m); \
         integrated slip on the ice {slip:.4} m"
    );
    assert!(
        (on_ice / slip - 1.0).abs() < 0.02,
        "odometry off by {on_ice:.4} m against {slip:.4} m of integrated slip"
    );
}
