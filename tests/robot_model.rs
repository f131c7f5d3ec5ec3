//! Another differential-drive URDF loads without code changes: an empty root link, wheel
//! joints with their own rpy and axis, a box-shaped caster, links without collision, and mesh
//! visuals that fall back to collision primitives.

use std::path::Path;

mod common;

use twmr_sim::robot::RobotModel;
use twmr_sim::scene::Scene;

const OTHER_ROBOT: &str = r#"<?xml version="1.0"?>
<robot name="other">
  <link name="base_footprint"/>
  <joint name="base_joint" type="fixed">
    <parent link="base_footprint"/><child link="base_link"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
  </joint>
  <link name="base_link">
    <inertial><origin xyz="-0.03 0 0.04"/><mass value="6.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.05"/></inertial>
    <visual><geometry><mesh filename="package://other/meshes/base.stl"/></geometry></visual>
    <collision><origin xyz="-0.03 0 0.04"/><geometry><box size="0.26 0.20 0.06"/></geometry></collision>
  </link>
  <link name="camera_link">
    <inertial><mass value="0.1"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
  </link>
  <joint name="camera_joint" type="fixed">
    <parent link="base_link"/><child link="camera_link"/><origin xyz="0.1 0 0.08"/>
  </joint>
  <link name="left_wheel">
    <inertial><mass value="0.5"/><inertia ixx="3e-4" ixy="0" ixz="0" iyy="3e-4" iyz="0" izz="6.25e-4"/></inertial>
    <visual><geometry><mesh filename="package://other/meshes/wheel.dae"/></geometry></visual>
    <collision><geometry><cylinder radius="0.05" length="0.02"/></geometry></collision>
  </link>
  <joint name="left_wheel_hinge" type="continuous">
    <parent link="base_link"/><child link="left_wheel"/>
    <origin xyz="0 0.12 0" rpy="-1.5707963 0 0"/><axis xyz="0 0 1"/>
    <limit effort="3" velocity="20"/>
  </joint>
  <link name="right_wheel">
    <inertial><mass value="0.5"/><inertia ixx="3e-4" ixy="0" ixz="0" iyy="3e-4" iyz="0" izz="6.25e-4"/></inertial>
    <collision><geometry><cylinder radius="0.05" length="0.02"/></geometry></collision>
  </link>
  <joint name="right_wheel_hinge" type="continuous">
    <parent link="base_link"/><child link="right_wheel"/>
    <origin xyz="0 -0.12 0" rpy="1.5707963 0 0"/><axis xyz="0 0 -1"/>
    <limit effort="3" velocity="20"/>
  </joint>
  <link name="skid">
    <inertial><mass value="0.05"/><inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial>
    <collision><geometry><box size="0.03 0.03 0.02"/></geometry></collision>
  </link>
  <joint name="skid_joint" type="fixed">
    <parent link="base_link"/><child link="skid"/><origin xyz="-0.18 0 -0.04"/>
  </joint>
</robot>
"#;

#[test]
fn another_urdf_loads_and_drives() {
    let dir = common::temp_dir("urdf");
    let urdf = dir.join("other.urdf");
    std::fs::write(&urdf, OTHER_ROBOT).unwrap();
    let overrides = [
        format!("robot.urdf={:?}", urdf.to_str().unwrap()),
        "robot.wheel_left_joint=\"left_wheel_hinge\"".to_string(),
        "robot.wheel_right_joint=\"right_wheel_hinge\"".to_string(),
        "robot.caster_link=\"skid\"".to_string(),
    ];
    let scene = Scene::load(Path::new("scenes/circle.toml"), &overrides).unwrap();
    let model = RobotModel::load(&scene.robot, &scene.robot.urdf).unwrap();

    assert!((model.half_track() - 0.12).abs() < 1e-9);
    assert!((model.wheel_radius() - 0.05).abs() < 1e-9);
    assert!((model.mass() - 7.15).abs() < 1e-9);
    assert!(
        (model.q_height() - 0.05).abs() < 1e-9,
        "Q height {}",
        model.q_height()
    );
    for w in &model.wheels {
        assert!(
            w.drive_axis_in_chassis.y > 0.999,
            "axis {:?} points left",
            w.drive_axis_in_chassis
        );
        assert!((w.spin_inertia - 6.25e-4).abs() < 1e-12);
    }
    assert!(
        (model.caster.contact_in_chassis.z - 0.0).abs() < 1e-9,
        "skid touches the ground"
    );
    assert!(
        model.warnings.iter().any(|w| w.contains("mesh")),
        "{:?}",
        model.warnings
    );
    // The mesh chassis visual is drawn as its collision box.
    assert!(!model.bodies[0].visuals.is_empty());

    // Equal positive torques roll it forward, and it stays upright.
    let mut world = common::world(&scene, &model);
    for _ in 0..300 {
        world.step([0.0, 0.0]);
    }
    let start = world.measure();
    let loads = model.static_normal_loads(scene.physics.gravity);
    let total: f64 =
        start.wheels.iter().map(|w| w.normal_force).sum::<f64>() + start.caster_normal_force;
    let weight = model.mass() * scene.physics.gravity;
    assert!(
        (total - weight).abs() / weight < 0.02,
        "{total} N vs {weight} N; statics {loads:?}"
    );
    for _ in 0..1000 {
        world.step([0.05, 0.05]);
    }
    let end = world.measure();
    assert!(end.x - start.x > 0.05, "moved {:.3} m", end.x - start.x);
    assert!(end.tilt.to_degrees() < 5.0);
    for w in &end.wheels {
        assert!(w.spin_rate > 0.0 && w.in_contact);
    }
}

#[test]
fn load_transfer_balances_the_accelerating_robot() {
    // Independent of the pitch and roll formulas of `LoadModel::at`: the three contact loads
    // balance gravity, the d'Alembert force −m·a at the COM (height h above the ground) and the
    // rate of change of the wheels' spin angular momentum L = 2 I_w (u/R) ŷ — about ŷ,
    // 2 I_w a_x/R as they spin up; about x̂, the gyroscopic ω × L = −2 I_w u ω/R with
    // a_y = u ω. Moments about axes on the ground, chassis frame: ΣN = m g,
    // Σ N_i x_i = m (g x_c − h a_x) − 2 I_w a_x/R, Σ N_i y_i = m (g y_c − h a_y) − 2 I_w a_y/R.
    let (scene, model) = common::setup(&[]);
    let g = scene.physics.gravity;
    let loads = model.load_model(g);
    let m = model.mass();
    let com = model.com_in_chassis();
    let ground_z = model.wheels[0].centre_in_chassis.z - model.wheels[0].radius;
    let h = com.z - ground_z;
    let spin = 2.0 * model.wheels[0].spin_inertia / model.wheels[0].radius;
    let p = [
        model.wheels[0].centre_in_chassis,
        model.wheels[1].centre_in_chassis,
        model.caster.contact_in_chassis,
    ];
    let a = nalgebra::Matrix3::new(
        1.0, 1.0, 1.0, p[0].x, p[1].x, p[2].x, p[0].y, p[1].y, p[2].y,
    );
    for (a_x, a_y) in [(0.0, 0.0), (1.0, 0.0), (-2.0, 0.0), (0.0, 2.0), (0.5, -1.5)] {
        let b = nalgebra::Vector3::new(
            m * g,
            m * (g * com.x - h * a_x) - spin * a_x,
            m * (g * com.y - h * a_y) - spin * a_y,
        );
        let expected = a.lu().solve(&b).unwrap();
        let got = loads.at(a_x, a_y);
        for i in 0..3 {
            assert!(
                (got[i] - expected[i]).abs() < 1e-9,
                "a = ({a_x}, {a_y}) m/s²: loads {got:?}, equilibrium {expected:?}"
            );
        }
    }
    // Turning left loads the outer (right) wheel; braking unloads the caster behind the axle.
    let turn = loads.at(0.0, 2.0);
    assert!(turn[0] > turn[1]);
    let brake = loads.at(-2.0, 0.0);
    assert!(brake[2] < loads.static_loads[2]);
}

/// Loads the URDF `text` with the default scene mapping, bounded by a 20 s deadline (a loader
/// that loops or allocates without end fails here, not by luck); returns its error message.
fn load_error(text: String) -> String {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let dir = common::temp_dir("robot");
        let urdf = dir.path().join("robot.urdf");
        std::fs::write(&urdf, text).unwrap();
        let scene = common::scene("scenes/circle.toml", &[]);
        let _ = tx.send(
            RobotModel::load(&scene.robot, &urdf)
                .map(|_| ())
                .map_err(|e| e.to_string()),
        );
    });
    match rx.recv_timeout(std::time::Duration::from_secs(20)) {
        Ok(Err(message)) => message,
        Ok(Ok(())) => panic!("a broken URDF loaded"),
        Err(_) => panic!("loading did not end within 20 s"),
    }
}

#[test]
fn hostile_and_unphysical_urdfs_are_refused_naming_the_element() {
    let good = std::fs::read_to_string("robots/twmr.urdf").unwrap();
    let cases: Vec<(&str, String, &[&str])> = vec![
        (
            "a loop: caster → extra → caster",
            good.replace(
                "</robot>",
                r#"<link name="extra"/><joint name="loop" type="fixed"><parent link="caster_link"/><child link="extra"/></joint>
                   <joint name="back" type="fixed"><parent link="extra"/><child link="caster_link"/></joint></robot>"#,
            ),
            &["caster_link", "caster_joint", "back", "tree"],
        ),
        (
            "a joint that is its own parent",
            good.replace(
                "</robot>",
                r#"<link name="extra"/><joint name="self" type="fixed"><parent link="extra"/><child link="extra"/></joint></robot>"#,
            ),
            &["extra", "self"],
        ),
        (
            "a duplicate link",
            good.replace("</robot>", r#"<link name="caster_link"/></robot>"#),
            &["caster_link", "two links"],
        ),
        (
            "a negative mass",
            good.replacen(r#"<mass value="0.2"/>"#, r#"<mass value="-0.2"/>"#, 1),
            &["caster_link", "mass", "-0.2"],
        ),
        (
            "an inertia that is not positive definite",
            good.replacen(r#"izz="0.000072""#, r#"izz="-0.000072""#, 1),
            &["caster_link", "inertia", "positive-definite"],
        ),
        (
            "a NaN in an origin",
            good.replacen(r#"<origin xyz="0 0.1 0""#, r#"<origin xyz="0 NaN 0""#, 1),
            &["wheel_left_joint", "origin"],
        ),
        (
            "wheels of different radii",
            good.replacen(r#"radius="0.0635""#, r#"radius="0.07""#, 2),
            &["0.07", "0.0635", "one radius"],
        ),
        (
            "elements nested 100 000 deep",
            good.replace(
                "</robot>",
                &format!("{}{}</robot>", "<a>".repeat(100_000), "</a>".repeat(100_000)),
            ),
            &["nested", "100001"],
        ),
    ];
    for (what, text, must_mention) in cases {
        let message = load_error(text);
        assert_eq!(message.lines().count(), 1, "{what}: {message}");
        for m in must_mention {
            assert!(message.contains(m), "{what}: `{m}` not in: {message}");
        }
    }
    // caster_link naming a wheel or the chassis.
    for (key, link) in [
        ("robot.caster_link", "wheel_left_link"),
        ("robot.caster_link", "base_link"),
    ] {
        let scene = common::scene("scenes/circle.toml", &[&format!("{key}=\"{link}\"")]);
        let e = RobotModel::load(&scene.robot, &scene.robot.urdf)
            .unwrap_err()
            .to_string();
        assert!(e.contains(link) && e.contains("caster"), "{e}");
    }
}

#[test]
fn wheel_joints_without_limits_run_when_the_scene_states_the_motors() {
    let good = std::fs::read_to_string("robots/twmr.urdf").unwrap();
    let re = |s: &str| {
        let mut out = s.to_string();
        while let Some(i) = out.find("<limit") {
            let j = out[i..].find("/>").unwrap() + i + 2;
            out.replace_range(i..j, "");
        }
        out
    };
    let bare = re(&good);
    let message = load_error(bare.clone());
    assert!(message.contains("robot.motor_peak_torque"), "{message}");
    let dir = common::temp_dir("robot");
    let urdf = dir.path().join("bare.urdf");
    std::fs::write(&urdf, bare).unwrap();
    let scene = common::scene(
        "scenes/circle.toml",
        &[
            &format!("robot.urdf={:?}", urdf.to_str().unwrap()),
            "robot.motor_peak_torque=4.0",
            "robot.motor_no_load_speed=25.0",
        ],
    );
    let model =
        RobotModel::load(&scene.robot, &scene.robot.urdf).expect("loads with the scene's motors");
    for w in &model.wheels {
        assert_eq!((w.peak_torque, w.max_speed), (4.0, 25.0));
    }
}

/// An ASCII STL of a box of half extents (hx, hy, hz), 12 triangles.
fn box_stl(hx: f64, hy: f64, hz: f64) -> String {
    let v = |i: usize| {
        [
            if i & 1 == 0 { -hx } else { hx },
            if i & 2 == 0 { -hy } else { hy },
            if i & 4 == 0 { -hz } else { hz },
        ]
    };
    let faces = [
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6],
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7],
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5],
    ];
    let mut s = String::from("solid box\n");
    for f in faces {
        s.push_str("facet normal 0 0 0\nouter loop\n");
        for i in f {
            let p = v(i);
            s.push_str(&format!("vertex {} {} {}\n", p[0], p[1], p[2]));
        }
        s.push_str("endloop\nendfacet\n");
    }
    s + "endsolid box\n"
}

#[test]
fn mesh_visuals_resolve_through_package_dirs_and_are_recorded() {
    use twmr_sim::robot::VisualGeometry;
    let dir = common::temp_dir("robot");
    let meshes = dir.path().join("other").join("meshes");
    std::fs::create_dir_all(&meshes).unwrap();
    std::fs::write(meshes.join("base.stl"), box_stl(0.13, 0.1, 0.03)).unwrap();
    let urdf = dir.path().join("other.urdf");
    // The base's mesh resolves; the wheel's (a .dae) does not and falls back with a warning; a
    // path that climbs out of its package is never opened.
    let text = OTHER_ROBOT.replace(
        r#"<link name="camera_link">"#,
        r#"<link name="camera_link"><visual><geometry><mesh filename="package://other/../../../etc/passwd"/></geometry></visual>"#,
    );
    // The skid's collision box becomes the convex hull of a scaled STL (0.026 × 0.03 × 0.02 m).
    let text = text.replace(
        r#"<collision><geometry><box size="0.03 0.03 0.02"/></geometry></collision>"#,
        r#"<collision><geometry><mesh filename="package://other/meshes/base.stl" scale="0.1 0.15 0.3333"/></geometry></collision>"#,
    );
    assert!(text.contains("scale=\"0.1 0.15"));
    std::fs::write(&urdf, text).unwrap();
    let scene = common::scene(
        "scenes/circle.toml",
        &[
            &format!("robot.urdf={:?}", urdf.to_str().unwrap()),
            &format!("robot.package_dirs=[{:?}]", dir.path().to_str().unwrap()),
            "robot.wheel_left_joint=\"left_wheel_hinge\"",
            "robot.wheel_right_joint=\"right_wheel_hinge\"",
            "robot.caster_link=\"skid\"",
            "duration=0.5",
        ],
    );
    let model = RobotModel::load(&scene.robot, &scene.robot.urdf).unwrap();
    let meshes_drawn: Vec<_> = model
        .bodies
        .iter()
        .flat_map(|b| &b.visuals)
        .filter_map(|v| match &v.geometry {
            VisualGeometry::Mesh(m) => Some(m.path.clone()),
            VisualGeometry::Shape(_) => None,
        })
        .collect();
    assert_eq!(meshes_drawn.len(), 1, "{meshes_drawn:?}");
    assert!(meshes_drawn[0].ends_with("other/meshes/base.stl"));
    assert!(
        model.warnings.iter().any(|w| w.contains("wheel.dae")),
        "{:?}",
        model.warnings
    );
    assert!(
        model.warnings.iter().any(|w| w.contains("passwd")),
        "{:?}",
        model.warnings
    );
    // The skid touches the ground with its hull: its lowest point is 0.01 m below its origin.
    let hull = model.bodies[0]
        .colliders
        .iter()
        .find(|c| c.link == "skid")
        .expect("the skid has a collider");
    assert!(matches!(
        hull.shape,
        twmr_sim::robot::Shape::ConvexHull { .. }
    ));
    let skid_z = -0.04 + 0.05; // skid origin in the chassis frame (base_link at z = 0.05 above the footprint)
    assert!(
        (model.caster.contact_in_chassis.z - (skid_z - 0.01)).abs() < 1e-5,
        "caster contact {:?}",
        model.caster.contact_in_chassis
    );
    // The recording holds the mesh as an Asset3D.
    let (report, _out) = common::run_with_outputs(&scene, twmr_sim::runner::RunOptions::default());
    assert_eq!(report.summary.status, twmr_sim::sample::Status::Completed);
    let mut f = std::fs::File::open(report.rrd_path.unwrap()).unwrap();
    let stores =
        rerun::ChunkStore::from_rrd_reader(&rerun::ChunkStoreConfig::COMPACTION_DISABLED, &mut f)
            .expect("the recording decodes");
    let has_asset = stores.values().any(|store| {
        store.iter_physical_chunks().any(|c| {
            let entity = c.entity_path().to_string();
            entity.starts_with(&format!("/world/robot/{}/", model.bodies[0].name))
                && entity.contains("/visual_")
                && c.component_descriptors()
                    .any(|d| d.to_string().contains("Asset3D"))
        })
    });
    assert!(has_asset, "no Asset3D under the chassis");
}

/// OTHER_ROBOT with the skid's collision box replaced by the mesh `filename`, loaded with
/// `dir` as its package directory.
fn load_with_skid_mesh(
    dir: &std::path::Path,
    filename: &str,
) -> Result<RobotModel, twmr_sim::robot::RobotError> {
    let text = OTHER_ROBOT.replace(
        r#"<collision><geometry><box size="0.03 0.03 0.02"/></geometry></collision>"#,
        &format!(r#"<collision><geometry><mesh filename="{filename}"/></geometry></collision>"#),
    );
    assert!(text.contains(filename));
    let urdf = dir.join("other.urdf");
    std::fs::write(&urdf, text).unwrap();
    let scene = common::scene(
        "scenes/circle.toml",
        &[
            &format!("robot.urdf={:?}", urdf.to_str().unwrap()),
            &format!("robot.package_dirs=[{:?}]", dir.to_str().unwrap()),
            "robot.wheel_left_joint=\"left_wheel_hinge\"",
            "robot.wheel_right_joint=\"right_wheel_hinge\"",
            "robot.caster_link=\"skid\"",
        ],
    );
    RobotModel::load(&scene.robot, &scene.robot.urdf)
}

#[test]
fn obj_collision_meshes_become_hulls_and_unusable_ones_are_named_errors() {
    let dir = common::temp_dir("robot");
    let meshes = dir.path().join("other").join("meshes");
    std::fs::create_dir_all(&meshes).unwrap();
    // A box 0.03 × 0.03 × 0.02 m as OBJ: its eight corners and six quads.
    let mut obj = String::new();
    for i in 0..8 {
        let (x, y, z) = (
            if i & 1 == 0 { -0.015 } else { 0.015 },
            if i & 2 == 0 { -0.015 } else { 0.015 },
            if i & 4 == 0 { -0.01 } else { 0.01 },
        );
        obj.push_str(&format!("v {x} {y} {z}\n"));
    }
    obj.push_str("f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n");
    std::fs::write(meshes.join("skid.obj"), obj).unwrap();
    let model = load_with_skid_mesh(dir.path(), "package://other/meshes/skid.obj").unwrap();
    let skid = model.bodies[0]
        .colliders
        .iter()
        .find(|c| c.link == "skid")
        .expect("the skid has a collider");
    let twmr_sim::robot::Shape::ConvexHull { points } = &skid.shape else {
        panic!("not a hull: {:?}", skid.shape);
    };
    assert_eq!(points.len(), 8, "{points:?}");
    let lowest = points.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
    assert!((lowest + 0.01).abs() < 1e-6, "lowest point {lowest}");
    // The caster touches the ground with the hull's bottom, as with the box it replaces.
    let skid_z = -0.04 + 0.05;
    assert!((model.caster.contact_in_chassis.z - (skid_z - 0.01)).abs() < 1e-5);

    // Unusable: missing, a format hulls are not made from, no volume. Each names the link,
    // the file and what is expected.
    std::fs::write(meshes.join("skid.dae"), "<COLLADA/>").unwrap();
    std::fs::write(
        meshes.join("flat.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 4 3\n",
    )
    .unwrap();
    for (file, expected) in [
        (
            "package://other/meshes/missing.stl",
            "is not found (package://",
        ),
        (
            "package://other/meshes/skid.dae",
            "convex hulls are made from STL and OBJ",
        ),
        ("package://other/meshes/flat.obj", "encloses no volume"),
    ] {
        let error = load_with_skid_mesh(dir.path(), file)
            .expect_err(file)
            .to_string();
        assert!(
            error.contains("link `skid`") && error.contains(file) && error.contains(expected),
            "{error}"
        );
    }
}
