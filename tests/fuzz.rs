//! Property-based tests of what users type: the scene parser, `--set` and the URDF loader never
//! panic, and every error is one line naming the file. Bounded, so that CI stays fast; what a
//! failure finds is kept below as a regression case.

mod common;

use std::path::Path;

use proptest::prelude::*;
use twmr_sim::robot::RobotModel;
use twmr_sim::scene::Scene;

const SCENE: &str = include_str!("../scenes/circle.toml");

/// Scene keys a user might set, with a value from anywhere in TOML's range.
fn override_strategy() -> impl Strategy<Value = String> {
    let keys = prop::sample::select(vec![
        "duration",
        "name",
        "ground.mu",
        "ground.mu_kinetic",
        "ground.half_size",
        "ground.patches",
        "initial.x",
        "initial.theta",
        "trajectory.radius",
        "trajectory.type",
        "controller.k1",
        "controller.rate",
        "controller.velocity_law",
        "limiter.mode",
        "physics.dt",
        "physics.substeps",
        "physics.warmstart",
        "record.rate",
        "robot.urdf",
        "robot.wheel_shape",
        "nonsense.deep.key",
    ]);
    let values = prop_oneof![
        any::<f64>().prop_map(|v| format!("{v:e}")),
        any::<i64>().prop_map(|v| v.to_string()),
        "[a-z\"\\[\\]{}=.,0-9 ]{0,16}",
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-0.0".to_string()),
        Just("[{min=[1,2],max=[0,0],mu=0.1}]".to_string()),
    ];
    (keys, values).prop_map(|(k, v)| format!("{k}={v}"))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn scene_overrides_never_panic_and_errors_are_one_line(
        overrides in prop::collection::vec(override_strategy(), 0..4)
    ) {
        match Scene::from_str_with_overrides(SCENE, Path::new("scenes/circle.toml"), &overrides) {
            Ok(scene) => {
                prop_assert!(scene.duration > 0.0 && scene.physics.dt > 0.0);
            }
            Err(e) => {
                let message = e.to_string();
                prop_assert!(message.starts_with("scenes/circle.toml"), "{message}");
                prop_assert_eq!(message.trim_end().lines().count(), 1, "{}", message);
            }
        }
    }

    #[test]
    fn scene_text_never_panics(text in "[a-z_=\\[\\]{}\"., 0-9\n#]{0,200}") {
        if let Err(e) = Scene::from_str_with_overrides(&text, Path::new("x.toml"), &[]) {
            prop_assert!(e.to_string().starts_with("x.toml"));
        }
    }

    #[test]
    fn urdf_numbers_never_panic_the_loader(
        number in prop_oneof![
            any::<f64>().prop_map(|v| format!("{v:e}")),
            Just("nan".to_string()),
            Just("-inf".to_string()),
            Just("1e309".to_string()),
            Just("0".to_string()),
        ],
        which in 0usize..40,
    ) {
        // Replace the `which`-th number of the URDF by `number`.
        let good = std::fs::read_to_string("robots/twmr.urdf").unwrap();
        let mut count = 0;
        let mut out = String::new();
        let mut rest = good.as_str();
        while let Some(i) = rest.find('"') {
            let (head, tail) = rest.split_at(i + 1);
            out.push_str(head);
            let j = tail.find('"').unwrap_or(0);
            let value = &tail[..j];
            let numeric = !value.is_empty() && value.split_whitespace().all(|v| v.parse::<f64>().is_ok());
            if numeric && count == which {
                out.push_str(&number);
            } else {
                out.push_str(value);
            }
            if numeric {
                count += 1;
            }
            out.push('"');
            rest = &tail[(j + 1).min(tail.len())..];
        }
        out.push_str(rest);
        let dir = common::temp_dir("fuzz");
        let urdf = dir.path().join("r.urdf");
        std::fs::write(&urdf, out).unwrap();
        let scene = common::scene("scenes/circle.toml", &[]);
        if let Err(e) = RobotModel::load(&scene.robot, &urdf) {
            prop_assert_eq!(e.to_string().lines().count(), 1);
        }
    }
}

#[test]
fn an_override_with_a_newline_is_one_line_error() {
    let e = Scene::from_str_with_overrides(
        SCENE,
        Path::new("scenes/circle.toml"),
        &["name=\"a\nb\"".to_string()],
    )
    .unwrap_err()
    .to_string();
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(e.contains("control characters"), "{e}");
}

/// Numbers a plot may meet: the extremes of f64 and ordinary values, as a table writes them.
fn plot_number() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|v| v.to_string()),
        (-1e3f64..1e3).prop_map(|v| v.to_string()),
        prop::sample::select(vec![
            "nan",
            "inf",
            "-inf",
            "1.7976931348623157e308",
            "-1.7976931348623157e308",
            "1e308",
            "1e300",
            "-1e300",
            "1e-300",
            "5e-324",
            "-5e-324",
            "0",
            "-0",
            "1e-310",
            "",
        ])
        .prop_map(str::to_string),
    ]
}

/// A table `x,y,s` of such numbers, or bytes from anywhere.
fn plot_table_bytes() -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        3 => prop::collection::vec((plot_number(), plot_number(), 0u8..3), 0..12).prop_map(|rows| {
            let mut text = String::from("x [m],y [1],s\n");
            for (x, y, s) in rows {
                text.push_str(&format!("{x},{y},{s}\n"));
            }
            text.into_bytes()
        }),
        1 => prop::collection::vec(any::<u8>(), 0..300),
    ]
}

/// Plots `spec` from `table` to `out` on a thread, bounded: a spin in the tick loop fails the
/// case instead of hanging the suite.
fn plot_bounded(
    table: std::path::PathBuf,
    spec: twmr_sim::plot::PlotSpec,
    out: std::path::PathBuf,
) -> Result<(), String> {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ =
            tx.send(twmr_sim::plot::plot_table(&table, &spec, &out).map_err(|e| format!("{e:#}")));
    });
    rx.recv_timeout(std::time::Duration::from_secs(30))
        .expect("the plot ended within 30 s (a panic is shown above; no answer is a hang)")
}

proptest! {
    // A hang costs 30 s per case and leaves its thread spinning: shrinking is cut at 60 s, or
    // its hundreds of attempts would keep the suite (and the cores) busy for hours.
    #![proptest_config(ProptestConfig {
        cases: 96,
        max_shrink_time: 60_000,
        ..ProptestConfig::default()
    })]

    #[test]
    fn plots_of_any_table_and_points_end_in_a_plot_or_a_one_line_error(
        bytes in plot_table_bytes(),
        points in prop::collection::vec((plot_number(), plot_number()), 0..3),
        log_x in any::<bool>(),
        log_y in any::<bool>(),
        abs_y in any::<bool>(),
        series in any::<bool>(),
        png in prop::bool::weighted(0.15),
    ) {
        let dir = common::temp_dir("fuzz");
        let table = dir.path().join("t.csv");
        std::fs::write(&table, &bytes).unwrap();
        // As `twmr plot --point` reads them: numbers that parse, and only finite ones.
        let points: Vec<(String, f64, f64)> = points
            .iter()
            .enumerate()
            .filter_map(|(k, (x, y))| Some((format!("p{k}"), x.parse().ok()?, y.parse().ok()?)))
            .collect();
        let spec = twmr_sim::plot::PlotSpec {
            x: "x".into(),
            y: "y".into(),
            series: series.then(|| "s".to_string()),
            log_x,
            log_y,
            abs_y,
            title: String::new(),
            points,
            only: Vec::new(),
        };
        let out = dir.path().join(if png { "p.png" } else { "p.svg" });
        match plot_bounded(table, spec, out.clone()) {
            Ok(()) => prop_assert!(std::fs::metadata(&out).unwrap().len() > 100),
            Err(e) => {
                prop_assert_eq!(e.lines().count(), 1, "{}", e);
                prop_assert!(!out.exists());
            }
        }
    }
}

/// Bytes a mesh file might hold: anything, or an STL or OBJ of arbitrary numbers (NaN, ±∞,
/// huge, tiny, subnormal) in a valid layout.
fn mesh_bytes_strategy() -> impl Strategy<Value = (&'static str, Vec<u8>)> {
    // Mostly ordinary numbers, so that a mesh often gets as far as its hull.
    let number = prop_oneof![
        1 => any::<f32>(),
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(f32::NEG_INFINITY),
        1 => Just(3e38f32),
        1 => Just(1e-38f32),
        1 => Just(0.0f32),
        12 => -1.0f32..1.0,
    ];
    let vertices = prop::collection::vec([number.clone(), number.clone(), number], 0..24);
    prop_oneof![
        prop::collection::vec(any::<u8>(), 0..300).prop_map(|b| ("stl", b)),
        prop::collection::vec(any::<u8>(), 0..300).prop_map(|b| ("obj", b)),
        vertices.clone().prop_map(|v| {
            let triangles = v.len() / 3;
            let mut bytes = vec![0u8; 80];
            bytes.extend((triangles as u32).to_le_bytes());
            for t in v.chunks_exact(3) {
                bytes.extend([0u8; 12]);
                bytes.extend(t.iter().flatten().flat_map(|c| c.to_le_bytes()));
                bytes.extend([0u8; 2]);
            }
            ("stl", bytes)
        }),
        vertices.clone().prop_map(|v| {
            let mut text = String::from("solid fuzz\n");
            for t in v.chunks_exact(3) {
                text.push_str("facet normal 0 0 0\nouter loop\n");
                for p in t {
                    text.push_str(&format!("vertex {:e} {:e} {:e}\n", p[0], p[1], p[2]));
                }
                text.push_str("endloop\nendfacet\n");
            }
            ("stl", (text + "endsolid fuzz\n").into_bytes())
        }),
        (
            vertices,
            prop::collection::vec([0usize..30, 0usize..30, 0usize..30], 0..12)
        )
            .prop_map(|(v, faces)| {
                let mut text = String::from("mtllib /dev/zero\n");
                for p in &v {
                    text.push_str(&format!("v {:e} {:e} {:e}\n", p[0], p[1], p[2]));
                }
                for f in faces {
                    text.push_str(&format!("f {} {} {}\n", f[0], f[1], f[2]));
                }
                ("obj", text.into_bytes())
            }),
    ]
}

/// A `<mesh scale>` factor from anywhere: NaN, ±∞, 0, tiny, huge, or ordinary.
fn scale_strategy() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => Just("1".to_string()),
        1 => any::<f64>().prop_map(|v| format!("{v:e}")),
        1 => prop::sample::select(vec!["nan", "inf", "-inf", "0", "1e-30", "1e30", "-0.001"])
            .prop_map(str::to_string),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn mesh_files_never_panic_the_loader(
        (extension, bytes) in mesh_bytes_strategy(),
        scale in [scale_strategy(), scale_strategy(), scale_strategy()],
    ) {
        let dir = common::temp_dir("fuzz");
        let meshes = dir.path().join("bot").join("meshes");
        std::fs::create_dir_all(&meshes).unwrap();
        std::fs::write(meshes.join(format!("m.{extension}")), &bytes).unwrap();
        let filename = format!("package://bot/meshes/m.{extension}");
        let scale = scale.join(" ");
        let mesh = format!(r#"<geometry><mesh filename="{filename}" scale="{scale}"/></geometry>"#);
        // Next to the chassis' own visual and collision (the first of each in the file).
        let urdf_text = std::fs::read_to_string("robots/twmr.urdf")
            .unwrap()
            .replacen("<visual>", &format!("<visual>{mesh}</visual><visual>"), 1)
            .replacen("<collision>", &format!("<collision>{mesh}</collision><collision>"), 1);
        let urdf = dir.path().join("r.urdf");
        std::fs::write(&urdf, urdf_text).unwrap();
        let mut scene = common::scene("scenes/circle.toml", &[]);
        scene.robot.package_dirs = vec![dir.path().to_path_buf()];
        match RobotModel::load(&scene.robot, &urdf) {
            Ok(model) => {
                // A hull was made: finite, bounded.
                for c in &model.bodies[0].colliders {
                    if let twmr_sim::robot::Shape::ConvexHull { points } = &c.shape {
                        prop_assert!(points.len() <= twmr_sim::robot::HULL_VERTEX_LIMIT);
                        prop_assert!(points.iter().all(|p| p.iter().all(|v| v.is_finite())));
                    }
                }
            }
            Err(e) => {
                let message = e.to_string();
                prop_assert_eq!(message.lines().count(), 1, "{}", message);
                prop_assert!(message.contains("r.urdf") && message.contains(&filename), "{}", message);
            }
        }
    }
}
