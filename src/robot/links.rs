//! URDF links merged into rigid bodies: masses and inertias combined about the common COM,
//! collision and visual shapes carried over as primitives.

use std::cell::{Cell, RefCell};
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use super::error::UrdfProblem;
use super::hull::{self, HullInput, check_scale};
use super::mesh::{self, MeshFormat, read_mesh};
use super::model::parallel_axis;
use super::resolve::MeshResolver;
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
        meshes: &Meshes,
        warnings: &mut Vec<String>,
    ) -> Result<(), UrdfProblem> {
        self.model.links.push(link.name.clone());
        self.add_inertial(link, pose_in_body)?;
        let collision_shapes = self.add_collisions(link, pose_in_body, meshes, warnings)?;
        self.add_visuals(
            link,
            pose_in_body,
            materials,
            meshes,
            &collision_shapes,
            warnings,
        )
    }

    /// The link's mass and inertia, checked, as a part of the body's (in the body's frame).
    fn add_inertial(
        &mut self,
        link: &urdf_rs::Link,
        pose_in_body: &Isometry3<f64>,
    ) -> Result<(), UrdfProblem> {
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
        let i = &inertial.inertia;
        let tensor = [i.ixx, i.iyy, i.izz, i.ixy, i.ixz, i.iyz];
        if mass == 0.0 && tensor.iter().any(|v| *v != 0.0) {
            // An <inertial> stating a tensor but no mass: the tensor would be dropped silently
            // (a chassis of 0 kg, its 8 kg's inertia lost).
            return Err(UrdfProblem::Unphysical {
                element,
                what: "<mass>",
                value: mass.to_string(),
                expected: "a mass > 0 kg for a link with an <inertia> (a link without mass \
                           has no inertia)",
            });
        }
        if mass > 0.0 {
            let frame = pose_in_body * origin(&inertial.origin)?;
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
        Ok(())
    }

    /// The link's collision shapes (a mesh as its convex hull), with their poses in the body.
    fn add_collisions(
        &mut self,
        link: &urdf_rs::Link,
        pose_in_body: &Isometry3<f64>,
        meshes: &Meshes,
        warnings: &mut Vec<String>,
    ) -> Result<Vec<(Shape, Isometry3<f64>)>, UrdfProblem> {
        let element = format!("link `{}`", link.name);
        let origin =
            |p: &urdf_rs::Pose| pose(p).ok_or_else(|| UrdfProblem::unphysical_origin(&element));
        let mut collision_shapes = Vec::new();
        for c in &link.collision {
            let shape = match shape_of(&c.geometry) {
                Some(shape) => shape,
                None => match &c.geometry {
                    urdf_rs::Geometry::Mesh { filename, scale } => {
                        let scale = scale.map_or(Vector3::repeat(1.0), |s| Vector3::from(s.0));
                        let mut warn = |w: String| {
                            warnings.push(format!(
                                "link `{}`: collision mesh `{filename}`: {w}",
                                link.name
                            ))
                        };
                        meshes
                            .hull(filename, &scale, &mut warn)
                            .map_err(|problem| UrdfProblem::CollisionMesh {
                                link: link.name.clone(),
                                filename: filename.clone(),
                                problem,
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
        Ok(collision_shapes)
    }

    /// The link's visuals; a visual mesh that cannot be shown is replaced by the link's
    /// collision shapes, with a warning.
    fn add_visuals(
        &mut self,
        link: &urdf_rs::Link,
        pose_in_body: &Isometry3<f64>,
        materials: &HashMap<&str, [f32; 4]>,
        meshes: &Meshes,
        collision_shapes: &[(Shape, Isometry3<f64>)],
        warnings: &mut Vec<String>,
    ) -> Result<(), UrdfProblem> {
        let element = format!("link `{}`", link.name);
        let origin =
            |p: &urdf_rs::Pose| pose(p).ok_or_else(|| UrdfProblem::unphysical_origin(&element));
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
            let scale = scale.map_or(Vector3::repeat(1.0), |s| Vector3::from(s.0));
            match meshes.visual(filename, &scale) {
                Ok(mesh) => self.model.visuals.push(VisualModel {
                    link: link.name.clone(),
                    pose,
                    geometry: VisualGeometry::Mesh(mesh),
                    rgba: color,
                }),
                Err(problem) => {
                    warnings.push(format!(
                        "link `{}`: visual mesh `{filename}` {problem}: showing its collision \
                         shapes instead",
                        link.name
                    ));
                    for (shape, pose) in collision_shapes {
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

/// Most bytes of visual meshes a robot embeds in a recording (each visual counted once): past
/// it, visuals are drawn as their link's collision shapes, with a warning.
pub const VISUAL_MESH_BUDGET: u64 = 512 << 20;

/// A visual mesh's format and bytes, read once and shared.
type VisualBytes = (MeshFormat, Arc<Vec<u8>>);

/// The meshes of one URDF: paths resolved inside the allowed folders ([`MeshResolver`]), each
/// file read once, its bytes checked ([`super::mesh`]); collision points prepared once per file.
pub(super) struct Meshes {
    resolver: MeshResolver,
    hull_inputs: RefCell<HashMap<PathBuf, Arc<HullInput>>>,
    visuals: RefCell<HashMap<PathBuf, VisualBytes>>,
    visual_bytes: Cell<u64>,
}

impl Meshes {
    pub(super) fn new(resolver: MeshResolver) -> Self {
        Meshes {
            resolver,
            hull_inputs: RefCell::default(),
            visuals: RefCell::default(),
            visual_bytes: Cell::new(0),
        }
    }

    /// The convex hull of a mesh collision shape (STL or OBJ, scaled), bounded in work; what
    /// is wrong with it otherwise. A thinned mesh adds a warning with the counts.
    fn hull(
        &self,
        filename: &str,
        scale: &Vector3<f64>,
        warn: &mut dyn FnMut(String),
    ) -> Result<Shape, String> {
        check_scale(scale)?;
        let path = self.resolver.resolve(filename)?;
        match MeshFormat::from_name(&path) {
            Some(MeshFormat::Stl | MeshFormat::Obj) => {}
            _ => {
                return Err(format!(
                    "({}) is not an .stl or .obj file: convex hulls are made from STL and OBJ \
                     meshes (convert it, or give the link a primitive collision shape)",
                    path.display()
                ));
            }
        }
        let cached = self.hull_inputs.borrow().get(&path).cloned();
        let input = match cached {
            Some(input) => input,
            None => {
                let (format, bytes) = read_mesh(&path)?;
                let at = |e: String| format!("({}) {e}", path.display());
                let points = mesh::vertices(format, &bytes).map_err(at)?;
                drop(bytes);
                let input = Arc::new(hull::prepare(&points).map_err(at)?);
                self.hull_inputs
                    .borrow_mut()
                    .insert(path.clone(), input.clone());
                input
            }
        };
        let (points, full) = hull::convex_hull(&input.points, scale)
            .map_err(|e| format!("({}) {e}", path.display()))?;
        if input.points.len() < input.distinct || full > points.len() {
            warn(format!(
                "{} vertices ({} distinct) thinned to {} for the convex hull, which keeps {} of \
                 its {full} vertices (budgets: {} points, {} hull vertices)",
                input.read,
                input.distinct,
                input.points.len(),
                points.len(),
                hull::POINT_BUDGET,
                hull::HULL_VERTEX_LIMIT
            ));
        }
        Ok(Shape::ConvexHull { points })
    }

    /// A visual mesh Rerun can draw, its bytes read and checked: the file recorded is the one
    /// checked. Why not otherwise.
    fn visual(&self, filename: &str, scale: &Vector3<f64>) -> Result<MeshFile, String> {
        check_scale(scale)?;
        let path = self.resolver.resolve(filename)?;
        let cached = self.visuals.borrow().get(&path).cloned();
        let (format, contents) = match cached {
            Some(read) => read,
            None => {
                let (format, bytes) = read_mesh(&path)?;
                let read = (format, Arc::new(bytes));
                self.visuals.borrow_mut().insert(path.clone(), read.clone());
                read
            }
        };
        let total = self.visual_bytes.get() + contents.len() as u64;
        if total > VISUAL_MESH_BUDGET {
            return Err(format!(
                "({}) would bring the visual meshes to {total} bytes: expected at most \
                 {VISUAL_MESH_BUDGET} in a recording",
                path.display()
            ));
        }
        self.visual_bytes.set(total);
        Ok(MeshFile {
            path,
            scale: *scale,
            format,
            contents,
        })
    }
}
