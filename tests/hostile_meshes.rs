//! Robot descriptions and meshes as untrusted input: a mesh path never reads a file outside the
//! folders the user gave, nor embeds one that is not a mesh in a recording; `mtllib` is never
//! followed; bad vertices, scales and masses are one-line errors, never panics; a huge
//! collision mesh loads in seconds.

mod common;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use twmr_sim::robot::{RobotError, RobotModel, Shape, VisualGeometry};

/// Found in the secret files planted outside the package: never in a recording.
const MARKER: &str = "SECRET-7f3a9c1e-outside-the-package";

/// An ASCII STL box of half extent `h` (m), `name` in its first line.
fn box_stl(name: &str, h: f64) -> String {
    let corner = |i: usize| [0, 1, 2].map(|a| if i >> a & 1 == 0 { -h } else { h });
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
    let mut s = format!("solid {name}\n");
    for f in faces {
        s.push_str("facet normal 0 0 0\nouter loop\n");
        for i in f {
            let [x, y, z] = corner(i);
            s.push_str(&format!("vertex {x} {y} {z}\n"));
        }
        s.push_str("endloop\nendfacet\n");
    }
    s + &format!("endsolid {name}\n")
}

/// An OBJ box of half extent `h`, with `head` lines first (e.g. `mtllib`).
fn box_obj(head: &str, h: f64) -> String {
    let mut s = format!("{head}\n");
    for i in 0..8 {
        let [x, y, z] = [0, 1, 2].map(|a| if i >> a & 1 == 0 { -h } else { h });
        s.push_str(&format!("v {x} {y} {z}\n"));
    }
    s + "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n"
}

/// The stock robot with `visuals` and `collisions` (elements) in its chassis link, next to its
/// own (urdf-rs wants the elements of one kind together).
fn urdf_with(visuals: &str, collisions: &str) -> String {
    let stock = std::fs::read_to_string("robots/twmr.urdf").unwrap();
    let at = stock.find(r#"<link name="base_link">"#).unwrap();
    let (head, tail) = stock.split_at(at);
    let tail = tail
        .replacen("<visual>", &format!("{visuals}<visual>"), 1)
        .replacen("<collision>", &format!("{collisions}<collision>"), 1);
    head.to_string() + &tail
}

fn visual(filename: &str) -> String {
    format!(r#"<visual><geometry><mesh filename="{filename}"/></geometry></visual>"#)
}

fn collision(filename: &str, scale: &str) -> String {
    format!(
        r#"<collision><origin xyz="-0.05 0 0.03"/><geometry><mesh filename="{filename}" scale="{scale}"/></geometry></collision>"#
    )
}

/// The scene of `urdf` with `package_dirs`, and its robot loaded.
fn load(
    urdf: &Path,
    package_dirs: &Path,
) -> (twmr_sim::scene::Scene, Result<RobotModel, RobotError>) {
    let scene = common::scene(
        "scenes/circle.toml",
        &[
            &format!("robot.urdf={:?}", urdf.to_str().unwrap()),
            &format!("robot.package_dirs=[{:?}]", package_dirs.to_str().unwrap()),
            "duration=0.2",
        ],
    );
    let model = RobotModel::load(&scene.robot, &scene.robot.urdf);
    (scene, model)
}

/// Every byte of every component the recording `rrd` holds, decoded (the file is compressed).
fn recorded_bytes(rrd: &Path) -> Vec<u8> {
    use rerun::external::arrow::array::{Array, ArrayData};
    fn collect(data: &ArrayData, out: &mut Vec<u8>) {
        for buffer in data.buffers() {
            out.extend_from_slice(buffer.as_slice());
        }
        for child in data.child_data() {
            collect(child, out);
        }
    }
    let mut file = std::fs::File::open(rrd).unwrap();
    let stores = rerun::ChunkStore::from_rrd_reader(
        &rerun::ChunkStoreConfig::COMPACTION_DISABLED,
        &mut file,
    )
    .expect("the recording decodes");
    let mut out = Vec::new();
    for store in stores.values() {
        for chunk in store.iter_physical_chunks() {
            for component in chunk.components_identifiers() {
                if let Some(array) = chunk.raw_component_array(component) {
                    collect(&array.to_data(), &mut out);
                }
            }
        }
    }
    out
}

fn contains(haystack: &[u8], needle: &str) -> bool {
    haystack
        .windows(needle.len())
        .any(|w| w == needle.as_bytes())
}

#[test]
fn meshes_outside_their_package_are_never_read_nor_recorded() {
    let root = common::temp_dir("meshes");
    let root = root.path().canonicalize().unwrap();
    let outside = root.join("outside");
    let packages = root.join("packages");
    let meshes = packages.join("bot").join("meshes");
    std::fs::create_dir_all(&outside).unwrap();
    std::fs::create_dir_all(&meshes).unwrap();
    // The secrets are valid meshes: only where they are keeps them out.
    let secret = outside.join("secret.stl");
    std::fs::write(&secret, box_stl(MARKER, 0.05)).unwrap();
    std::fs::write(outside.join("secret.mtl"), format!("newmtl {MARKER}\n")).unwrap();
    std::fs::write(
        meshes.join("good.stl"),
        box_stl("GOOD-MESH-IN-PACKAGE", 0.05),
    )
    .unwrap();
    // Named as a mesh, holding something else.
    std::fs::write(
        meshes.join("fake.stl"),
        format!("root:x:0:0:{MARKER}:/root:/bin/bash\n"),
    )
    .unwrap();
    // Materials named outside the package, a FIFO (a plain open blocks for ever) and a device.
    let mut mtllibs = format!(
        "mtllib ../../../outside/secret.mtl\nmtllib {}\nmtllib /dev/zero",
        outside.join("secret.mtl").display()
    );
    #[cfg(unix)]
    {
        let fifo = meshes.join("fifo.mtl");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if made.is_ok_and(|s| s.success()) {
            mtllibs.push_str("\nmtllib fifo.mtl");
        }
        std::os::unix::fs::symlink(&secret, meshes.join("link.stl")).unwrap();
    }
    std::fs::write(meshes.join("evil.obj"), box_obj(&mtllibs, 0.05)).unwrap();

    let refused = [
        "package://../outside/secret.stl".to_string(),
        "package://bot/../../outside/secret.stl".to_string(),
        format!("file://{}", secret.display()),
        secret.display().to_string(),
        "package://bot/meshes/link.stl".to_string(),
        "package://bot/meshes/fake.stl".to_string(),
    ];
    let mut extra =
        visual("package://bot/meshes/good.stl") + &visual("package://bot/meshes/evil.obj");
    for filename in &refused {
        extra += &visual(filename);
    }
    let collisions = collision("package://bot/meshes/evil.obj", "1 1 1");
    let urdf = packages.join("bot").join("bot.urdf");
    std::fs::write(&urdf, urdf_with(&extra, &collisions)).unwrap();

    // Loaded in a thread: a followed FIFO would block it for ever.
    let (tx, rx) = std::sync::mpsc::channel();
    let (urdf_in, packages_in) = (urdf.clone(), packages.clone());
    std::thread::spawn(move || {
        let _ = tx.send(load(&urdf_in, &packages_in));
    });
    let (scene, model) = rx
        .recv_timeout(Duration::from_secs(60))
        .expect("the robot loads within 60 s (an mtllib FIFO was opened?)");
    let model = model.unwrap();

    // The meshes used: the two inside the package, nothing else.
    let used: Vec<PathBuf> = model
        .bodies
        .iter()
        .flat_map(|b| &b.visuals)
        .filter_map(|v| match &v.geometry {
            VisualGeometry::Mesh(m) => Some(m.path.clone()),
            VisualGeometry::Shape(_) => None,
        })
        .collect();
    assert_eq!(
        used,
        [meshes.join("good.stl"), meshes.join("evil.obj")],
        "{:?}",
        model.warnings
    );
    for filename in &refused {
        assert!(
            model
                .warnings
                .iter()
                .any(|w| w.contains(&format!("`{filename}`")) && w.contains("collision shapes")),
            "no fallback warning for {filename}: {:?}",
            model.warnings
        );
    }
    let fake = model
        .warnings
        .iter()
        .find(|w| w.contains("fake.stl"))
        .unwrap();
    assert!(fake.contains("is not a STL mesh"), "{fake}");

    let (report, _out) = common::run_with_outputs(&scene, twmr_sim::runner::RunOptions::default());
    let rrd = report.rrd_path.unwrap();
    let recorded = recorded_bytes(&rrd);
    assert!(
        contains(&recorded, "GOOD-MESH-IN-PACKAGE"),
        "the check sees embedded meshes"
    );
    assert!(!contains(&recorded, MARKER), "a secret was recorded");
    assert!(!contains(&std::fs::read(&rrd).unwrap(), MARKER));
}

/// The stock robot with a collision mesh `file` of `contents` and `scale` in its chassis; the
/// load's error, if any.
fn collision_error(name: &str, contents: &[u8], scale: &str) -> Option<String> {
    let dir = common::temp_dir("meshes");
    let meshes = dir.path().join("bot").join("meshes");
    std::fs::create_dir_all(&meshes).unwrap();
    std::fs::write(meshes.join(name), contents).unwrap();
    let urdf = dir.path().join("bot.urdf");
    let filename = format!("package://bot/meshes/{name}");
    std::fs::write(&urdf, urdf_with("", &collision(&filename, scale))).unwrap();
    let (_, model) = load(&urdf, dir.path());
    let error = model.err()?.to_string();
    assert_eq!(error.lines().count(), 1, "{error}");
    assert!(
        error.contains("link `base_link`") && error.contains(&filename),
        "{error}"
    );
    Some(error)
}

/// A binary STL of `triangles`.
fn binary_stl(triangles: &[[[f32; 3]; 3]]) -> Vec<u8> {
    let mut bytes = vec![0u8; 80];
    bytes.extend((triangles.len() as u32).to_le_bytes());
    for t in triangles {
        bytes.extend([0u8; 12]);
        for v in t {
            for c in v {
                bytes.extend(c.to_le_bytes());
            }
        }
        bytes.extend([0u8; 2]);
    }
    bytes
}

#[test]
fn bad_vertices_and_scales_are_one_line_errors_not_panics() {
    let tetrahedron = |bad: f32| {
        let p = [
            [0.0, 0.0, 0.0],
            [0.1, 0.0, 0.0],
            [0.0, 0.1, 0.0],
            [0.0, 0.0, bad],
        ];
        binary_stl(&[
            [p[0], p[1], p[2]],
            [p[0], p[1], p[3]],
            [p[0], p[2], p[3]],
            [p[1], p[2], p[3]],
        ])
    };
    for (name, contents, scale, expected) in [
        (
            "nan.stl",
            tetrahedron(f32::NAN),
            "1 1 1",
            "expected finite coordinates",
        ),
        (
            "inf.stl",
            tetrahedron(f32::INFINITY),
            "1 1 1",
            "expected finite coordinates",
        ),
        (
            "huge.stl",
            tetrahedron(3e38),
            "1 1 1",
            "expected coordinates within",
        ),
        (
            "inf.obj",
            box_obj("", 0.05)
                .replace("v -0.05 -0.05 -0.05", "v inf 0 0")
                .into_bytes(),
            "1 1 1",
            "expected finite coordinates",
        ),
        (
            "nan.obj",
            box_obj("", 0.05)
                .replace("v -0.05 -0.05 -0.05", "v nan 0 0")
                .into_bytes(),
            "1 1 1",
            "expected finite coordinates",
        ),
        (
            "s.stl",
            tetrahedron(0.1),
            "nan 1 1",
            "expected three finite factors",
        ),
        (
            "s.stl",
            tetrahedron(0.1),
            "1 inf 1",
            "expected three finite factors",
        ),
        (
            "s.stl",
            tetrahedron(0.1),
            "1 1 0",
            "expected three finite factors",
        ),
        (
            "s.stl",
            tetrahedron(0.1),
            "1e-30 1e-30 1e-30",
            "expected three finite factors",
        ),
        (
            "s.stl",
            tetrahedron(0.1),
            "1e6 1e6 1e6",
            "expected coordinates within",
        ),
        ("flat.stl", tetrahedron(0.0), "1 1 1", "no volume"),
    ] {
        let error = collision_error(name, &contents, scale)
            .unwrap_or_else(|| panic!("{name} at scale {scale} loads"));
        assert!(error.contains(expected), "{name} {scale}: {error}");
    }
    // A good one at a mirrored millimetre scale loads.
    assert_eq!(
        collision_error("s.stl", &tetrahedron(100.0), "-0.001 0.001 0.001"),
        None
    );
}

/// A sphere of radius `r` as a binary STL of about `triangles` triangles, every vertex on it.
fn sphere_stl(r: f32, triangles: usize) -> Vec<u8> {
    let rings = ((triangles / 2) as f64).sqrt() as usize;
    let point = |i: usize, j: usize| {
        let theta = std::f32::consts::PI * i as f32 / rings as f32;
        let phi = 2.0 * std::f32::consts::PI * j as f32 / rings as f32;
        [
            r * theta.sin() * phi.cos(),
            r * theta.sin() * phi.sin(),
            r * theta.cos(),
        ]
    };
    let mut faces = Vec::with_capacity(2 * rings * rings);
    for i in 0..rings {
        for j in 0..rings {
            let (a, b) = (point(i, j), point(i + 1, j));
            let (c, d) = (point(i + 1, j + 1), point(i, j + 1));
            faces.push([a, b, c]);
            faces.push([a, c, d]);
        }
    }
    binary_stl(&faces)
}

#[test]
fn a_large_collision_mesh_loads_in_seconds_with_a_bounded_hull() {
    let dir = common::temp_dir("meshes");
    let meshes = dir.path().join("bot").join("meshes");
    std::fs::create_dir_all(&meshes).unwrap();
    std::fs::write(meshes.join("ball.stl"), sphere_stl(0.04, 100_000)).unwrap();
    let urdf = dir.path().join("bot.urdf");
    let filename = "package://bot/meshes/ball.stl";
    std::fs::write(&urdf, urdf_with("", &collision(filename, "1 1 1"))).unwrap();
    let start = Instant::now();
    let (_, model) = load(&urdf, dir.path());
    let seconds = start.elapsed().as_secs_f64();
    let model = model.unwrap();
    assert!(seconds < 10.0, "{seconds} s to load");
    let hull = model.bodies[0]
        .colliders
        .iter()
        .find_map(|c| match &c.shape {
            Shape::ConvexHull { points } => Some(points),
            _ => None,
        })
        .expect("the hull");
    assert!(
        hull.len() <= twmr_sim::robot::HULL_VERTEX_LIMIT,
        "{} hull vertices",
        hull.len()
    );
    // Still the ball: its top 4 cm above its centre.
    let top = hull.iter().map(|p| p.z).fold(f64::MIN, f64::max);
    assert!((top - 0.04).abs() < 1e-3, "top {top}");
    let warning = model
        .warnings
        .iter()
        .find(|w| w.contains(filename))
        .expect("a warning with the counts");
    assert!(warning.contains("thinned to"), "{warning}");
}

#[test]
fn a_chassis_stating_an_inertia_without_mass_is_refused() {
    let stock = std::fs::read_to_string("robots/twmr.urdf").unwrap();
    let dir = common::temp_dir("meshes");
    let urdf = dir.path().join("r.urdf");
    for (from, to, expected) in [
        (
            r#"<mass value="8.0"/>"#,
            r#"<mass value="0"/>"#,
            "link `base_link`: <mass> is 0",
        ),
        (
            r#"<mass value="8.0"/>"#,
            r#"<mass value="0.0"/>"#,
            "link `base_link`: <mass> is 0",
        ),
        (
            r#"<mass value="1.0"/>"#,
            r#"<mass value="1e-300"/>"#,
            "has no mass",
        ),
    ] {
        assert!(stock.contains(from));
        std::fs::write(&urdf, stock.replace(from, to)).unwrap();
        let (_, model) = load(&urdf, dir.path());
        let error = model.expect_err(to).to_string();
        assert!(error.contains(expected), "{to}: {error}");
    }
}
