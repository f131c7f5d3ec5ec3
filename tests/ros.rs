//! Where ROS users are: the TurtleBot3 example against both forms of its URDF, the URDF's link
//! tree in the recording, the ROS 2 bag, and xacro files.

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use common::turtlebot::{BURGER_LINKS, burger_urdf};
use twmr_sim::runner::RunOptions;
use twmr_sim::sample::Status;

/// The shipped TurtleBot3 scene (its `${namespace}` mapping as written) on a Burger URDF with
/// names prefixed by `prefix`, for `duration` s.
fn burger_scene(dir: &Path, prefix: &str, duration: f64) -> twmr_sim::scene::Scene {
    let urdf = dir.join(format!("burger{}.urdf", prefix.len()));
    std::fs::write(&urdf, burger_urdf(prefix)).expect("write the URDF");
    common::scene(
        "scenes/examples/turtlebot3_burger.toml",
        &[
            &format!("robot.urdf={:?}", urdf.display().to_string()),
            "robot.package_dirs=[]",
            &format!("duration={duration}"),
        ],
    )
}

#[test]
fn the_turtlebot3_example_runs_on_both_forms_of_its_urdf() {
    let dir = common::temp_dir("burger");
    for prefix in ["", "${namespace}"] {
        let scene = burger_scene(&dir, prefix, 5.0);
        let model = common::robot(&scene);
        assert_eq!(
            [
                model.wheels[0].joint.as_str(),
                model.wheels[1].joint.as_str()
            ],
            [
                format!("{prefix}wheel_right_joint").as_str(),
                format!("{prefix}wheel_left_joint").as_str()
            ],
        );
        let mut sim = twmr_sim::sim::Simulation::new(&scene, &model);
        let mut metrics = twmr_sim::metrics::Metrics::new(scene.physics.dt);
        while let Some(sample) = sim.step() {
            metrics.add(&sample);
        }
        assert_eq!(sim.status(), Some(&Status::Completed), "{prefix:?}");
        // Started on its 0.5 m circle at its speed: it stays on it.
        assert!(metrics.max_position_error < 0.02, "{prefix:?}: {metrics:?}");
    }
    // A scene naming the plain joints loads the placeholder form too.
    let scene = burger_scene(&dir, "${namespace}", 1.0);
    let plain = twmr_sim::scene::Scene::load(
        &scene.file,
        &[
            format!("robot.urdf={:?}", scene.robot.urdf.display().to_string()),
            "robot.package_dirs=[]".into(),
            "robot.wheel_left_joint=\"wheel_left_joint\"".into(),
            "robot.wheel_right_joint=\"wheel_right_joint\"".into(),
            "robot.caster_link=\"caster_back_link\"".into(),
        ],
    )
    .expect("scene");
    assert_eq!(
        common::robot(&plain).wheels[1].joint,
        "${namespace}wheel_left_joint"
    );
}

/// Entity paths of a recording, with their row counts.
fn entities(rrd: &Path) -> BTreeMap<String, usize> {
    let mut f = std::fs::File::open(rrd).expect("open");
    let stores =
        rerun::ChunkStore::from_rrd_reader(&rerun::ChunkStoreConfig::COMPACTION_DISABLED, &mut f)
            .expect("the recording decodes");
    let mut rows = BTreeMap::new();
    for (id, store) in &stores {
        if id.is_recording() {
            for chunk in store.iter_physical_chunks() {
                *rows.entry(chunk.entity_path().to_string()).or_insert(0) += chunk.num_rows();
            }
        }
    }
    rows
}

#[test]
fn the_recording_is_the_urdfs_link_tree() {
    let dir = common::temp_dir("links");
    let scene = burger_scene(&dir, "", 1.0);
    let model = common::robot(&scene);
    let (report, _out) = common::run_with_outputs(&scene, RunOptions::default());
    let rows = entities(report.rrd_path.as_ref().expect("rrd"));
    for link in BURGER_LINKS {
        assert!(
            rows.keys().any(|e| e.rsplit('/').next() == Some(link)),
            "no entity for link {link}: {:?}",
            rows.keys().collect::<Vec<_>>()
        );
    }
    // Nested as the joints nest; the wheels move (a transform at each of the 51 samples), the
    // scanner is fixed (one static transform).
    let base = "/world/robot/base_footprint/base_link";
    assert_eq!(rows.get(&format!("{base}/wheel_left_link")), Some(&51));
    assert_eq!(rows.get(&format!("{base}/base_scan")), Some(&1));
    assert!(rows.contains_key(&format!("{base}/imu_link")));
    assert_eq!(rows.get("/world/robot/base_footprint"), Some(&51));
    assert_eq!(model.frames.len(), BURGER_LINKS.len());
}

/// Messages per topic of an MCAP file, and its schemas' names per topic.
fn topics(mcap: &Path) -> BTreeMap<String, (usize, String)> {
    let bytes = std::fs::read(mcap).expect("read the bag");
    let mut topics = BTreeMap::new();
    for message in mcap::MessageStream::new(&bytes).expect("an MCAP file") {
        let message = message.expect("a message");
        let schema = message
            .channel
            .schema
            .as_ref()
            .map(|s| s.name.clone())
            .unwrap_or_default();
        assert_eq!(message.channel.message_encoding, "cdr");
        topics
            .entry(message.channel.topic.clone())
            .or_insert((0, schema))
            .0 += 1;
    }
    topics
}

#[test]
fn a_run_writes_a_ros2_bag_of_every_sample() {
    let scene = common::scene("scenes/circle.toml", &["duration=2"]);
    let options = RunOptions {
        mcap: true,
        rrd: false,
        ..RunOptions::default()
    };
    let (report, _out) = common::run_with_outputs(&scene, options);
    let bag = report.mcap_path.clone().expect("a bag");
    let samples = common::csv_column(report.csv_path.as_ref().expect("csv"), "t [s]").len();
    assert_eq!(samples, 101);
    let topics = topics(&bag);
    let expected: [(&str, usize, &str); 8] = [
        ("/tf_static", 1, "tf2_msgs/msg/TFMessage"),
        ("/tf", samples, "tf2_msgs/msg/TFMessage"),
        ("/odom", samples, "nav_msgs/msg/Odometry"),
        ("/joint_states", samples, "sensor_msgs/msg/JointState"),
        ("/cmd_vel", samples, "geometry_msgs/msg/Twist"),
        (
            "/wheel_right/contact_wrench",
            samples,
            "geometry_msgs/msg/WrenchStamped",
        ),
        (
            "/wheel_left/contact_wrench",
            samples,
            "geometry_msgs/msg/WrenchStamped",
        ),
        ("/wheel_slip", samples, "std_msgs/msg/Float64MultiArray"),
    ];
    for (topic, count, schema) in &expected {
        assert_eq!(
            topics.get(*topic),
            Some(&(*count, schema.to_string())),
            "{topic}: {topics:?}"
        );
    }
    assert_eq!(topics.len(), 8, "{topics:?}");
    // /tf_static is latched (transient local) for ros2 bag play, the others volatile.
    let bytes = std::fs::read(&bag).expect("read the bag");
    let durability = |topic: &str| {
        let message = mcap::MessageStream::new(&bytes)
            .expect("an MCAP file")
            .map(|m| m.expect("a message"))
            .find(|m| m.channel.topic == topic)
            .expect("the topic");
        let qos = message
            .channel
            .metadata
            .get("offered_qos_profiles")
            .cloned();
        qos.unwrap_or_default()
    };
    assert!(durability("/tf_static").contains("durability: 1"));
    assert!(durability("/odom").contains("durability: 2"));
    // A run without --mcap writes none, and one that does replaces it.
    let dir = bag.parent().expect("folder").to_path_buf();
    let again = run_in(&scene, &dir);
    assert!(again.mcap_path.is_none() && !bag.exists());
}

/// `sensor_msgs/JointState` as the bag encodes it (CDR), for reading it back.
#[derive(serde::Deserialize)]
#[allow(dead_code)]
struct JointState {
    stamp: (i32, u32),
    frame_id: String,
    name: Vec<String>,
    position: Vec<f64>,
    velocity: Vec<f64>,
    effort: Vec<f64>,
}

/// How far the left wheel's `/joint_states` angle moves over a run of `scene` with a bag
/// (the start may place a wheel at any angle), and the integral of its spin rate (CSV,
/// trapezoids).
fn joint_angle_and_spin_integral(scene: &twmr_sim::scene::Scene) -> (f64, f64) {
    let options = RunOptions {
        mcap: true,
        rrd: false,
        ..RunOptions::default()
    };
    let (report, _out) = common::run_with_outputs(scene, options);
    let bytes = std::fs::read(report.mcap_path.expect("a bag")).expect("read");
    let angles: Vec<f64> = mcap::MessageStream::new(&bytes)
        .expect("an MCAP file")
        .map(|m| m.expect("a message"))
        .filter(|m| m.channel.topic == "/joint_states")
        .map(|m| {
            cdr::deserialize::<JointState>(&m.data)
                .expect("a JointState")
                .position[1]
        })
        .collect();
    let csv = report.csv_path.expect("csv");
    let (t, spin) = (
        common::csv_column(&csv, "t [s]"),
        common::csv_column(&csv, "spin_rate_left [rad/s]"),
    );
    let integral: f64 = (1..t.len())
        .map(|k| 0.5 * (spin[k] + spin[k - 1]) * (t[k] - t[k - 1]))
        .sum();
    (angles[angles.len() - 1] - angles[0], integral)
}

#[test]
fn joint_angles_follow_a_wheel_that_turns_more_than_half_a_turn_between_samples() {
    // At 2 Hz the wheels (15.7 rad/s on the circle) turn 7.9 rad from sample to sample.
    let scene = common::scene(
        "scenes/circle_on_path.toml",
        &["duration=10", "record.rate=2.0"],
    );
    let (angle, integral) = joint_angle_and_spin_integral(&scene);
    assert!(integral > 150.0, "{integral}");
    assert!(
        (angle - integral).abs() < 0.01 * integral,
        "joint angle {angle} against the spin rate's integral {integral}"
    );
    // A Burger's wheel joints are turned against base_link (rpy -1.57 0 0): the angle is
    // about the joint's own axis from its rest, not the link's frame.
    let dir = common::temp_dir("burger-joints");
    let mut burger = burger_scene(&dir, "", 10.0);
    burger.record.rate = 10.0;
    let (angle, integral) = joint_angle_and_spin_integral(&burger);
    assert!(integral > 30.0, "{integral}");
    assert!(
        (angle - integral).abs() < 0.01 * integral,
        "Burger: joint angle {angle} against the spin rate's integral {integral}"
    );
}

#[test]
fn twmr_run_mcap_writes_the_bag_beside_the_csv() {
    let dir = common::temp_dir("cli-mcap");
    let out = common::twmr(&[
        "run",
        "scenes/circle.toml",
        "--set",
        "duration=1",
        "--no-rrd",
        "--mcap",
        "--out",
        &dir.display().to_string(),
    ]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let bag = dir.join("circle.mcap");
    assert!(
        common::stderr(&out).contains(&format!("wrote {}", bag.display())),
        "{}",
        common::stderr(&out)
    );
    let topics = topics(&bag);
    assert_eq!(topics.get("/odom").map(|t| t.0), Some(51), "{topics:?}");
}

/// A run of `scene` into `dir` without a bag.
fn run_in(scene: &twmr_sim::scene::Scene, dir: &Path) -> twmr_sim::runner::RunReport {
    let options = RunOptions {
        out_dir: dir.to_path_buf(),
        rrd: false,
        ..RunOptions::default()
    };
    twmr_sim::runner::run_scene(
        scene,
        &common::robot(scene),
        &options,
        &std::sync::atomic::AtomicBool::new(false),
        |_| {},
    )
    .expect("runs")
}

/// `twmr check` of a scene whose URDF is `xacro_file`, with `program` as the xacro program.
fn check_xacro(dir: &Path, xacro_file: &Path, program: &Path, args: &str) -> (bool, String) {
    let scene = dir.join("scene.toml");
    std::fs::write(
        &scene,
        format!(
            "duration = 1.0\n[robot]\nurdf = {:?}\nwheel_left_joint = \"${{namespace}}wheel_left_joint\"\n\
             wheel_right_joint = \"${{namespace}}wheel_right_joint\"\ncaster_link = \"${{namespace}}caster_back_link\"\n\
             motor_peak_torque = 1.5\nmotor_no_load_speed = 6.4\n{args}\n\
             [trajectory]\ntype = \"circle\"\ncenter = [0.0, 0.0]\nradius = 0.5\nomega = 0.3\n",
            xacro_file.display().to_string()
        ),
    )
    .expect("write the scene");
    let mut command = std::process::Command::new(env!("CARGO_BIN_EXE_twmr"));
    command
        .args(["check", &scene.display().to_string()])
        .env(twmr_sim::robot::XACRO_PROGRAM_VAR, program);
    let out = common::run_bounded(command, common::TWMR_LIMIT);
    let text = String::from_utf8_lossy(&out.stdout).to_string() + &common::stderr(&out);
    (out.status.success(), text)
}

#[test]
fn xacro_files_are_expanded_by_xacro_or_refused_with_a_hint() {
    let dir = common::temp_dir("xacro");
    let xacro_file = dir.join("burger.urdf.xacro");
    std::fs::write(&xacro_file, burger_urdf("${namespace}")).expect("write");
    // No xacro program: one line that says what it is and what to do.
    let (ok, text) = check_xacro(&dir, &xacro_file, Path::new("/nonexistent/xacro"), "");
    assert!(!ok);
    let line = text
        .lines()
        .find(|l| l.contains("xacro"))
        .unwrap_or_default();
    assert!(
        line.contains("it is a xacro file") && line.contains("pip install xacro"),
        "{text}"
    );
    // A stand-in for xacro that substitutes its arguments: they reach it as NAME:=VALUE.
    let program = dir.join("fake_xacro");
    std::fs::write(
        &program,
        "#!/bin/sh\nfile=\"$1\"; shift; ns=; name=turtlebot3_burger\n\
         for a in \"$@\"; do case \"$a\" in namespace:=*) ns=\"${a#namespace:=}\";; \
         robot:=*) name=\"${a#robot:=}\";; esac; done\n\
         sed -e \"s/\\${namespace}/$ns/g\" -e \"s/turtlebot3_burger/$name/\" \"$file\"\n",
    )
    .expect("write");
    make_executable(&program);
    let (ok, text) = check_xacro(
        &dir,
        &xacro_file,
        &program,
        "xacro_args = { namespace = \"\", robot = \"expanded_burger\" }",
    );
    assert!(ok, "{text}");
    assert!(text.contains("robot `expanded_burger`: 3 bodies"), "{text}");
    // A xacro that warns a lot (200 kB on stderr, past what is kept) still expands.
    let noisy = dir.join("noisy_xacro");
    std::fs::write(
        &noisy,
        format!(
            "#!/bin/sh\nyes 'warning: deprecated' | head -c 200000 >&2 || exit 3\nexec {} \"$@\"\n",
            program.display()
        ),
    )
    .expect("write");
    make_executable(&noisy);
    let (ok, text) = check_xacro(
        &dir,
        &xacro_file,
        &noisy,
        "xacro_args = { namespace = \"\" }",
    );
    assert!(ok, "{}", &text[..text.len().min(400)]);
    // xacro failing: its first line of error.
    let failing = dir.join("failing_xacro");
    std::fs::write(
        &failing,
        "#!/bin/sh\necho 'error: No such file: common.xacro' >&2\nexit 2\n",
    )
    .expect("write");
    make_executable(&failing);
    let (ok, text) = check_xacro(&dir, &xacro_file, &failing, "");
    assert!(!ok);
    assert!(
        text.contains("xacro failed to expand it") && text.contains("No such file: common.xacro"),
        "{text}"
    );
    // An argument that could pass for an option is refused before xacro runs.
    let (ok, text) = check_xacro(
        &dir,
        &xacro_file,
        &program,
        "xacro_args = { \"-o\" = \"x\" }",
    );
    assert!(!ok && text.contains("robot.xacro_args"), "{text}");
}

fn make_executable(path: &Path) {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755)).expect("chmod");
}
