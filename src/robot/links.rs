//! URDF links merged into rigid bodies: masses and inertias combined about the common COM,
//! collision and visual shapes carried over as primitives.

use std::collections::HashMap;
use std::path::PathBuf;

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use super::error::UrdfProblem;
use super::model::parallel_axis;
use super::{BodyModel, ColliderModel, MeshFile, Shape, VisualGeometry, VisualModel};

pub(super) fn rgba(c: &[f64; 4]) -> [f32; 4] {
    [c[0] as f32, c[1] as f32, c[2] as f32, c[3] as f32]
}

/// URDF pose (xyz + fixed-axis roll-pitch-yaw) as an isometry; `None` if a number is not
/// finite.
pub(super) fn pose(p: &urdf_rs::Pose) -> Option<Isometry3<f64>> {
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    [x, y, z, r, pi, ya].iter().all(|v| v.is_finite()).then(|| {
        Isometry3::from_parts(
            Translation3::new(x, y, z),
            UnitQuaternion::from_euler_angles(r, pi, ya),
        )
    })
}

fn shape_of(g: &urdf_rs::Geometry) -> Option<Shape> {
    match *g {
        urdf_rs::Geometry::Box { size } => Some(Shape::Box {
            half_extents: Vector3::from(size.0) / 2.0,
        }),
        urdf_rs::Geometry::Cylinder { radius, length } => Some(Shape::Cylinder {
            radius,
            half_length: length / 2.0,
        }),
        urdf_rs::Geometry::Capsule { radius, length } => Some(Shape::Capsule {
            radius,
            half_length: length / 2.0,
        }),
        urdf_rs::Geometry::Sphere { radius } => Some(Shape::Sphere { radius }),
        urdf_rs::Geometry::Mesh { .. } => None,
    }
}

/// Rolling radius and width of a wheel body: its first cylinder (axis along the spin axis) or
/// sphere, among colliders first, then visuals.
pub(super) fn wheel_size(body: &BodyModel, axis_in_body: &Vector3<f64>) -> Option<(f64, f64)> {
    let candidates =
        body.colliders
            .iter()
            .map(|c| (&c.shape, &c.pose))
            .chain(body.visuals.iter().filter_map(|v| match &v.geometry {
                VisualGeometry::Shape(shape) => Some((shape, &v.pose)),
                VisualGeometry::Mesh(_) => None,
            }));
    for (shape, pose) in candidates {
        match *shape {
            Shape::Cylinder {
                radius,
                half_length,
            } => {
                let cyl_axis = pose.rotation * Vector3::z();
                if cyl_axis.cross(axis_in_body).norm() < 1e-3 {
                    return Some((radius, 2.0 * half_length));
                }
            }
            Shape::Sphere { radius } => return Some((radius, 0.0)),
            _ => {}
        }
    }
    None
}

/// A rigid body being assembled from the links fixed to it.
pub(super) struct BodyBuilder {
    pub(super) model: BodyModel,
    /// (mass, com in body, inertia about com in body frame) of each link.
    parts: Vec<(f64, Vector3<f64>, Matrix3<f64>)>,
}

impl BodyBuilder {
    pub(super) fn new(link: &str, pose_in_chassis: Isometry3<f64>) -> Self {
        BodyBuilder {
            model: BodyModel {
                name: link.to_string(),
                links: Vec::new(),
                pose_in_chassis,
                mass: 0.0,
                com: Vector3::zeros(),
                inertia: Matrix3::zeros(),
                colliders: Vec::new(),
                visuals: Vec::new(),
            },
            parts: Vec::new(),
        }
    }

    pub(super) fn add_link(
        &mut self,
        link: &urdf_rs::Link,
        pose_in_body: &Isometry3<f64>,
        materials: &HashMap<&str, [f32; 4]>,
        meshes: &MeshResolver,
        warnings: &mut Vec<String>,
    ) -> Result<(), UrdfProblem> {
        self.model.links.push(link.name.clone());
        let element = format!("link `{}`", link.name);
        let origin =
            |p: &urdf_rs::Pose| pose(p).ok_or_else(|| UrdfProblem::unphysical_origin(&element));
        let inertial = &link.inertial;
        let mass = inertial.mass.value;
        if !(mass.is_finite() && mass >= 0.0) {
            return Err(UrdfProblem::Unphysical {
                element: element.clone(),
                what: "<mass>",
                value: mass.to_string(),
                expected: "a finite mass ≥ 0 kg",
            });
        }
        if mass > 0.0 {
            let frame = pose_in_body * origin(&inertial.origin)?;
            let i = &inertial.inertia;
            let local = Matrix3::new(
                i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
            );
            // A rigid body's inertia tensor is symmetric positive definite.
            if !(local.iter().all(|v| v.is_finite()) && local.cholesky().is_some()) {
                return Err(UrdfProblem::Unphysical {
                    element,
                    what: "<inertia>",
                    value: format!(
                        "ixx={} iyy={} izz={} ixy={} ixz={} iyz={}",
                        i.ixx, i.iyy, i.izz, i.ixy, i.ixz, i.iyz
                    ),
                    expected: "a positive-definite tensor (kg·m²)",
                });
            }
            let r = frame.rotation.to_rotation_matrix();
            self.parts.push((
                inertial.mass.value,
                frame.translation.vector,
                r * local * r.transpose(),
            ));
        }
        let mut collision_shapes = Vec::new();
        for c in &link.collision {
            let shape = match shape_of(&c.geometry) {
                Some(shape) => shape,
                None => match &c.geometry {
                    urdf_rs::Geometry::Mesh { filename, scale } => {
                        let scale = scale.map_or(Vector3::repeat(1.0), |s| Vector3::from(s.0));
                        mesh_hull(filename, &scale, meshes).map_err(|problem| {
                            UrdfProblem::CollisionMesh {
                                link: link.name.clone(),
                                filename: filename.clone(),
                                problem,
                            }
                        })?
                    }
                    _ => continue,
                },
            };
            let pose = pose_in_body * origin(&c.origin)?;
            collision_shapes.push((shape.clone(), pose));
            self.model.colliders.push(ColliderModel {
                link: link.name.clone(),
                pose,
                shape,
            });
        }
        for v in &link.visual {
            let color = v
                .material
                .as_ref()
                .and_then(|m| {
                    m.color
                        .as_ref()
                        .map(|c| rgba(&c.rgba.0))
                        .or_else(|| materials.get(m.name.as_str()).copied())
                })
                .unwrap_or([0.6, 0.6, 0.6, 1.0]);
            let pose = pose_in_body * origin(&v.origin)?;
            if let Some(shape) = shape_of(&v.geometry) {
                self.model.visuals.push(VisualModel {
                    link: link.name.clone(),
                    pose,
                    geometry: VisualGeometry::Shape(shape),
                    rgba: color,
                });
                continue;
            }
            let urdf_rs::Geometry::Mesh { filename, scale } = &v.geometry else {
                continue;
            };
            match meshes.resolve_drawable(filename) {
                Some(path) => self.model.visuals.push(VisualModel {
                    link: link.name.clone(),
                    pose,
                    geometry: VisualGeometry::Mesh(MeshFile {
                        path,
                        scale: scale.map_or(Vector3::repeat(1.0), |s| Vector3::from(s.0)),
                    }),
                    rgba: color,
                }),
                None => {
                    warnings.push(format!(
                        "link `{}`: mesh `{filename}` not found (robot.package_dirs, ROS_PACKAGE_PATH) or not STL/OBJ/glTF: showing its collision shapes instead",
                        link.name
                    ));
                    for (shape, pose) in &collision_shapes {
                        self.model.visuals.push(VisualModel {
                            link: link.name.clone(),
                            pose: *pose,
                            geometry: VisualGeometry::Shape(shape.clone()),
                            rgba: color,
                        });
                    }
                }
            }
        }
        Ok(())
    }

    pub(super) fn finish(mut self) -> BodyModel {
        let mass: f64 = self.parts.iter().map(|p| p.0).sum();
        if mass > 0.0 {
            let com = self.parts.iter().map(|p| p.1 * p.0).sum::<Vector3<f64>>() / mass;
            let inertia = self
                .parts
                .iter()
                .map(|(m, c, i)| i + parallel_axis(*m, &(c - com)))
                .sum();
            self.model.mass = mass;
            self.model.com = com;
            self.model.inertia = inertia;
        }
        self.model
    }
}

/// The convex hull of a mesh collision shape (STL or OBJ, scaled), through parry3d; what is
/// wrong with it otherwise.
fn mesh_hull(filename: &str, scale: &Vector3<f64>, meshes: &MeshResolver) -> Result<Shape, String> {
    let path = meshes.resolve(filename, |_| true).ok_or_else(|| {
        "is not found: expected an STL or OBJ file (package:// through robot.package_dirs or \
         ROS_PACKAGE_PATH, or a path relative to the URDF)"
            .to_string()
    })?;
    let extension = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let unreadable =
        |e: &dyn std::fmt::Display| format!("({}) cannot be read: {e}", path.display());
    let vertices: Vec<[f64; 3]> = match extension.as_str() {
        "stl" => {
            let mut file = std::fs::File::open(&path).map_err(|e| unreadable(&e))?;
            let mesh = stl_io::read_stl(&mut file).map_err(|e| unreadable(&e))?;
            mesh.vertices
                .iter()
                .map(|v| [v[0] as f64, v[1] as f64, v[2] as f64])
                .collect()
        }
        "obj" => {
            let (models, _materials) =
                tobj::load_obj(&path, &tobj::LoadOptions::default()).map_err(|e| unreadable(&e))?;
            models
                .iter()
                .flat_map(|m| m.mesh.positions.chunks_exact(3))
                .map(|p| [p[0] as f64, p[1] as f64, p[2] as f64])
                .collect()
        }
        other => {
            return Err(format!(
                "is a .{other} file: convex hulls are made from STL and OBJ meshes (convert it, \
                 or give the link a primitive collision shape)"
            ));
        }
    };
    let points: Vec<parry3d::math::Vector> = vertices
        .iter()
        .map(|v| {
            parry3d::math::Vector::new(
                (v[0] * scale.x) as f32,
                (v[1] * scale.y) as f32,
                (v[2] * scale.z) as f32,
            )
        })
        .collect();
    let flat = || format!("({}) encloses no volume: expected a solid", path.display());
    if points.len() < 4 {
        return Err(flat());
    }
    let (hull, faces) = parry3d::transformation::convex_hull(&points);
    // Volume from unit density; a coplanar mesh has a hull of no volume.
    let volume = parry3d::shape::SharedShape::convex_hull(&hull)
        .map_or(0.0, |h| h.mass_properties(1.0).mass());
    if faces.is_empty() || volume.is_nan() || volume <= 1e-12 {
        return Err(flat());
    }
    Ok(Shape::ConvexHull {
        points: hull
            .iter()
            .map(|p| Vector3::new(p.x as f64, p.y as f64, p.z as f64))
            .collect(),
    })
}

/// Finds the files of URDF mesh paths: `package://NAME/REST` in the scene's package
/// directories, then `ROS_PACKAGE_PATH`'s (each a package named NAME, or a directory holding
/// one); `file://PATH`; a plain path relative to the URDF. Only STL, OBJ, glTF and GLB (what
/// Rerun's `Asset3D` draws), and never a path that leaves its package.
#[derive(Debug, Clone)]
pub(super) struct MeshResolver {
    urdf_dir: PathBuf,
    package_dirs: Vec<PathBuf>,
}

impl MeshResolver {
    pub(super) fn new(urdf: &std::path::Path, package_dirs: &[PathBuf]) -> Self {
        let mut dirs = package_dirs.to_vec();
        if let Ok(ros) = std::env::var("ROS_PACKAGE_PATH") {
            dirs.extend(ros.split(':').filter(|d| !d.is_empty()).map(PathBuf::from));
        }
        MeshResolver {
            urdf_dir: urdf
                .parent()
                .unwrap_or(std::path::Path::new("."))
                .to_path_buf(),
            package_dirs: dirs,
        }
    }

    /// A mesh Rerun can draw.
    pub(super) fn resolve_drawable(&self, filename: &str) -> Option<PathBuf> {
        self.resolve(filename, |p| {
            p.extension().and_then(|e| e.to_str()).is_some_and(|e| {
                matches!(
                    e.to_ascii_lowercase().as_str(),
                    "stl" | "obj" | "gltf" | "glb"
                )
            })
        })
    }

    /// The first file `filename` names that `accept`s.
    pub(super) fn resolve(
        &self,
        filename: &str,
        accept: impl Fn(&std::path::Path) -> bool,
    ) -> Option<PathBuf> {
        // Inside `root`, after following `..` and links.
        let within = |root: &std::path::Path, rest: &str| -> Option<PathBuf> {
            let root = root.canonicalize().ok()?;
            let path = root.join(rest).canonicalize().ok()?;
            (path.starts_with(&root) && path.is_file() && accept(&path)).then_some(path)
        };
        if let Some(rest) = filename.strip_prefix("package://") {
            let (name, rest) = rest.split_once('/')?;
            return self.package_dirs.iter().find_map(|dir| {
                let named = dir.file_name().is_some_and(|n| n == name);
                (if named { within(dir, rest) } else { None })
                    .or_else(|| within(&dir.join(name), rest))
            });
        }
        if let Some(path) = filename.strip_prefix("file://") {
            let path = PathBuf::from(path);
            return (path.is_file() && accept(&path)).then_some(path);
        }
        within(&self.urdf_dir, filename)
    }
}
