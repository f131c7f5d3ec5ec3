//! The waypoints trajectory: a smoothed path through the user's points whose references
//! (v, ω and their derivatives) exist and agree with each other, and a closed loop that
//! follows a recorded path.

mod common;

use std::path::Path;

use twmr_sim::sample::Status;
use twmr_sim::scene::Scene;
use twmr_sim::trajectory::{Reference, Trajectory, TrajectorySpec, WaypointsSpec};

fn waypoints(points: &[&[f64]], speed: Option<f64>, accel: Option<f64>) -> WaypointsSpec {
    WaypointsSpec {
        points: points.iter().map(|p| p.to_vec()).collect(),
        file: None,
        speed,
        accel,
        smoothing: 0.4,
    }
}

fn trajectory(spec: &WaypointsSpec) -> Trajectory {
    let spec = TrajectorySpec::Waypoints(spec.clone());
    spec.validate().expect("valid");
    Trajectory::new(&spec)
}

/// Every reference at t is the time derivative of the one before it (central differences).
fn check_derivatives(traj: &Trajectory, times: impl Iterator<Item = f64>) {
    let h = 1e-5;
    for t in times {
        let r = traj.sample(t, None);
        let rp = traj.sample(t + h, Some(r.theta));
        let rm = traj.sample(t - h, Some(r.theta));
        let fd = |a: f64, b: f64| (a - b) / (2.0 * h);
        let close = |what: &str, fd: f64, analytic: f64, tol: f64| {
            assert!(
                (fd - analytic).abs() < tol,
                "t = {t}: d/dt {what}: finite difference {fd}, analytic {analytic}"
            );
        };
        close("x", fd(rp.x, rm.x), r.v * r.theta.cos(), 1e-7);
        close("y", fd(rp.y, rm.y), r.v * r.theta.sin(), 1e-7);
        close("v", fd(rp.v, rm.v), r.v_dot, 1e-6);
        if r.v > 1e-3 {
            close("theta", fd(rp.theta, rm.theta), r.omega, 1e-6);
            close("omega", fd(rp.omega, rm.omega), r.omega_dot, 1e-4);
        }
    }
}

#[test]
fn references_are_the_derivatives_of_each_other_through_corners_and_ramps() {
    // An L with a zigzag, untimed at 0.5 m/s with ramps from and to rest at 0.4 m/s².
    let corners: &[&[f64]] = &[
        &[0.0, 0.0],
        &[2.0, 0.0],
        &[2.0, 1.5],
        &[3.0, 0.5],
        &[4.0, 1.5],
    ];
    let ramps = trajectory(&waypoints(corners, Some(0.5), Some(0.4)));
    check_derivatives(&ramps, (0..300).map(|k| 0.0371 * k as f64));
    // The same points timed by hand, irregularly.
    let timed: &[&[f64]] = &[
        &[0.0, 0.0, 0.0],
        &[3.0, 2.0, 0.0],
        &[4.5, 2.0, 1.5],
        &[7.0, 3.0, 0.5],
        &[8.0, 4.0, 1.5],
    ];
    check_derivatives(
        &trajectory(&waypoints(timed, None, None)),
        (0..300).map(|k| 0.0313 * k as f64),
    );
}

#[test]
fn a_straight_run_is_reproduced_and_the_speed_profile_holds() {
    // Untimed, no ramps: the spline is the line itself at the cruise speed, from t = 0 up to
    // the smoothing span before the end.
    let line = trajectory(&waypoints(&[&[1.0, 2.0], &[4.0, 6.0]], Some(0.5), None));
    let heading = 4.0_f64.atan2(3.0);
    for k in 0..=20 {
        let t = 0.4 * k as f64; // the 5 m take 10 s; the stop is rounded over ≈ 3 × 0.4 s
        let r = line.sample(t, None);
        let along = 0.5 * t;
        assert!(
            (r.x - (1.0 + along * heading.cos())).abs() < 1e-12,
            "{t}: {r:?}"
        );
        assert!(
            (r.y - (2.0 + along * heading.sin())).abs() < 1e-12,
            "{t}: {r:?}"
        );
        assert!((r.v - 0.5).abs() < 1e-12 && (r.theta - heading).abs() < 1e-12);
        assert!(r.omega.abs() < 1e-12 && r.v_dot.abs() < 1e-12 && r.omega_dot.abs() < 1e-12);
    }
    // With ramps: never above the cruise speed, which it reaches; it ends at rest on the last
    // point, its heading held.
    let ramps = trajectory(&waypoints(
        &[&[1.0, 2.0], &[4.0, 6.0]],
        Some(0.5),
        Some(0.25),
    ));
    let samples: Vec<Reference> = {
        let mut theta = None;
        (0..=2000)
            .map(|k| {
                let r = ramps.sample(0.01 * k as f64, theta);
                theta = Some(r.theta);
                r
            })
            .collect()
    };
    let peak = samples.iter().map(|r| r.v).fold(0.0, f64::max);
    assert!((peak - 0.5).abs() < 1e-9, "peak speed {peak}");
    let end = samples.last().expect("samples");
    assert!(
        (end.x - 4.0).abs() < 1e-12 && (end.y - 6.0).abs() < 1e-12,
        "{end:?}"
    );
    assert!(
        end.v == 0.0 && (end.theta - heading).abs() < 1e-12,
        "{end:?}"
    );
    // A ramp from rest at 0.25 m/s²: the trapezoid's 5 m take 2 + 8 + 2 = 12 s; smoothed over
    // 0.4 s, the reference is at rest on the last point from 12 + 3 × 0.4 s on.
    let at = |t: f64| samples[(t / 0.01).round() as usize];
    assert!(
        at(13.3).v == 0.0 && at(11.0).v > 0.1,
        "{:?} {:?}",
        at(13.3),
        at(11.0)
    );
}

#[test]
fn timed_points_count_from_the_first_points_time() {
    // A path recorded from t = 30 s: at t = 0 the reference is on its first point, at speed.
    let late = trajectory(&waypoints(
        &[&[30.0, 1.0, 2.0], &[40.0, 6.0, 2.0]],
        None,
        None,
    ));
    let r = late.sample(0.0, None);
    assert!(
        (r.x - 1.0).abs() < 1e-12 && (r.y - 2.0).abs() < 1e-12,
        "{r:?}"
    );
    assert!((r.v - 0.5).abs() < 1e-12, "{r:?}");
    assert!((late.sample(4.0, None).x - 3.0).abs() < 1e-12);
}

fn scene_error(trajectory: &str) -> String {
    Scene::from_str_with_overrides(
        &format!("duration = 1.0\n[trajectory]\ntype = \"waypoints\"\n{trajectory}\n"),
        Path::new("s.toml"),
        &[],
    )
    .map(|_| String::new())
    .unwrap_or_else(|e| e.to_string())
}

#[test]
fn bad_waypoints_are_named_errors() {
    for (trajectory, must) in [
        (
            "points = [[0.0, 0.0]]\nspeed = 1.0",
            "trajectory.points: got 1 point(s)",
        ),
        (
            "points = [[0.0, 0.0], [1.0, 0.0]]",
            "trajectory.points.0: got 2 numbers, expected [t, x, y] (s, m); untimed",
        ),
        (
            "points = [[0.0, 0.0], [1.0, 0.0, 2.0]]\nspeed = 1.0",
            "trajectory.points.1: got 3 numbers",
        ),
        (
            "points = [[0.0, 0.0, 0.0], [2.0, 1.0, 0.0], [1.0, 2.0, 0.0]]",
            "trajectory.points.2: got t = 1 after t = 2, expected strictly increasing times",
        ),
        (
            "points = [[0.0, 0.0], [0.0, 0.0]]\nspeed = 1.0",
            "trajectory.points: got points that all coincide",
        ),
        (
            "points = [[0.0, 0.0], [1.0, 0.0]]\nspeed = -1.0",
            "trajectory.speed: got -1",
        ),
        (
            "points = [[0.0, 0.0, 0.0], [1.0, 1.0, 0.0]]\naccel = 1.0",
            "trajectory.accel: is for untimed points",
        ),
        (
            "points = [[0.0, 0.0], [1.0, 0.0]]\nspeed = 1.0\nfile = \"p.csv\"",
            "trajectory.file: got both `points` and `file`",
        ),
        (
            "file = \"no_such_file.csv\"\nspeed = 1.0",
            "trajectory.file: cannot read",
        ),
    ] {
        let e = scene_error(trajectory);
        assert!(e.contains(must), "{trajectory}:\n{e}");
    }
    assert_eq!(
        scene_error("points = [[0.0, 0.0], [1.0, 0.0]]\nspeed = 1.0"),
        ""
    );
}

#[test]
fn points_are_read_from_a_csv_with_or_without_times() {
    let dir = common::temp_dir("waypoints");
    let write = |name: &str, text: &str| {
        let path = dir.path().join(name);
        std::fs::write(&path, text).expect("write");
        path
    };
    let scene = |csv: &Path, extra: &str| {
        Scene::from_str_with_overrides(
            &format!(
                "duration = 1.0\n[trajectory]\ntype = \"waypoints\"\nfile = {:?}\n{extra}\n",
                csv.file_name().expect("name")
            ),
            &dir.path().join("s.toml"),
            &[],
        )
    };
    // A twmr CSV's own header: a recorded run is a path.
    let recorded = write(
        "recorded.csv",
        "t [s],x [m],y [m],theta [rad]\n0,0,0,0\n1,1,0,0\n2,2,1,0\n",
    );
    let s = scene(&recorded, "").expect("timed points load");
    let TrajectorySpec::Waypoints(w) = &s.trajectory else {
        panic!("waypoints")
    };
    assert_eq!(
        w.points,
        vec![
            vec![0.0, 0.0, 0.0],
            vec![1.0, 1.0, 0.0],
            vec![2.0, 2.0, 1.0]
        ]
    );
    let untimed = write("untimed.csv", "y,x\n0,0\n0,1\n1,2\n");
    let s = scene(&untimed, "speed = 0.5").expect("untimed points load");
    let TrajectorySpec::Waypoints(w) = &s.trajectory else {
        panic!("waypoints")
    };
    assert_eq!(
        w.points,
        vec![vec![0.0, 0.0], vec![1.0, 0.0], vec![2.0, 1.0]]
    );
    let e = scene(&untimed, "").unwrap_err().to_string();
    assert!(e.contains("untimed [x, y] points need a `speed`"), "{e}");
    let bad = write("bad.csv", "x,y\n0,0\n1,oops\n");
    let e = scene(&bad, "speed = 0.5").unwrap_err().to_string();
    assert!(
        e.contains("line 3: column `y`: got \"oops\", expected a number"),
        "{e}"
    );
    let no_y = write("no_y.csv", "x,z\n0,0\n");
    let e = scene(&no_y, "speed = 0.5").unwrap_err().to_string();
    assert!(
        e.contains("got columns x, z, expected a header with `x` and `y`"),
        "{e}"
    );
}

#[test]
fn the_closed_loop_follows_a_recorded_path() {
    // scenes/examples/recorded_path.toml follows the path a run of the figure-eight scene
    // travelled (its CSV, 2 points a second), re-timed at 0.6 m/s with ramps.
    let (status, m) = common::simulate("scenes/examples/recorded_path.toml", &[]);
    assert_eq!(status, Status::Completed, "{:.2} s", m.duration);
    assert!(
        m.rmse_position < 5e-3 && m.final_position_error < 2e-3,
        "RMSE {:.6} m, final {:.6} m, max {:.6} m",
        m.rmse_position,
        m.final_position_error,
        m.max_position_error
    );
}
