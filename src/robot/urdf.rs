//! URDF → [`RobotModel`], in steps: check the named joints and link, find the root, merge the
//! links into rigid bodies, then identify the two wheels and the caster.
//!
//! Links joined by `fixed` joints are merged into one rigid body (their masses and inertias
//! combined), as Drake and MuJoCo do; each wheel joint starts a body of its own. Movable joints
//! other than the two wheel joints are frozen in their zero position, with a warning.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};

use super::model::parallel_axis;
use super::{
    BodyModel, CHASSIS, CasterModel, ColliderModel, RobotModel, RobotSpec, Shape, Side,
    VisualModel, WheelModel,
};

/// An error of [`RobotModel::load`]: the URDF file and what is wrong with it.
#[derive(Debug, thiserror::Error)]
#[error("{}: {problem}", path.display())]
pub struct RobotError {
    /// The URDF file.
    pub path: PathBuf,
    /// What is wrong.
    pub problem: UrdfProblem,
}

/// What can be wrong with a URDF for this simulator.
#[derive(Debug, thiserror::Error)]
pub enum UrdfProblem {
    /// The file cannot be read or parsed.
    #[error("cannot read URDF: {0}")]
    Read(String),
    /// A wheel joint named in the scene is not in the URDF.
    #[error("no joint named `{joint}` (scene key {key}); joints in this URDF: {available}")]
    NoSuchJoint {
        /// The name.
        joint: String,
        /// The scene key that names it.
        key: &'static str,
        /// The joints the URDF has, comma-separated.
        available: String,
    },
    /// A wheel joint that cannot spin.
    #[error("joint `{joint}` (scene key {key}) is {kind}, expected continuous or revolute")]
    NotRevolute {
        /// The joint.
        joint: String,
        /// The scene key that names it.
        key: &'static str,
        /// Its URDF type.
        kind: String,
    },
    /// Both wheel keys name the same joint.
    #[error(
        "robot.wheel_right_joint and robot.wheel_left_joint both name `{0}`: expected two joints"
    )]
    SameWheelJoint(String),
    /// The caster link named in the scene is not in the URDF.
    #[error("no link named `{0}` (scene key robot.caster_link)")]
    NoSuchCasterLink(String),
    /// Not exactly one link is no joint's child.
    #[error("expected one root link, found {}: {}", .0.len(), .0.join(", "))]
    Roots(Vec<String>),
    /// A joint names a link that does not exist.
    #[error("joint refers to unknown link `{0}`")]
    UnknownLink(String),
    /// A rigid body with no `<inertial>` mass.
    #[error("body `{body}` has no mass (links {}): give it an <inertial>", .links.join(", "))]
    Massless {
        /// The body (its first link).
        body: String,
        /// The links merged into it.
        links: Vec<String>,
    },
    /// A wheel joint not reached from the root.
    #[error("wheel joint `{joint}` is not connected to the root link `{root}`")]
    WheelNotConnected {
        /// The joint.
        joint: String,
        /// The root link.
        root: String,
    },
    /// A wheel joint with a zero axis.
    #[error("joint `{0}` has a zero axis")]
    ZeroAxis(String),
    /// A wheel without a cylinder or sphere.
    #[error("wheel link `{0}` has no cylinder or sphere to take its radius from")]
    NoWheelShape(String),
    /// Motor limits missing.
    #[error(
        "joint `{joint}`: <limit effort> and <limit velocity> must be > 0 (motor peak torque, N·m, and no-load speed, rad/s); got effort={effort}, velocity={velocity}"
    )]
    MotorLimits {
        /// The joint.
        joint: String,
        /// `<limit effort>` (N·m).
        effort: f64,
        /// `<limit velocity>` (rad/s).
        velocity: f64,
    },
    /// A wheel of radius ≤ 0.
    #[error("wheel of `{joint}` has radius {radius} m: expected > 0")]
    BadRadius {
        /// The joint.
        joint: String,
        /// Its radius (m).
        radius: f64,
    },
    /// The right wheel is not to the right of the left one.
    #[error(
        "`{right}` (robot.wheel_right_joint, y = {right_y:.3} m) is not to the right of `{left}` (robot.wheel_left_joint, y = {left_y:.3} m): expected the right wheel at y < 0, x forward"
    )]
    SidesSwapped {
        /// The right wheel's joint.
        right: String,
        /// Its y in the chassis frame (m).
        right_y: f64,
        /// The left wheel's joint.
        left: String,
        /// Its y (m).
        left_y: f64,
    },
    /// The wheel axles point up.
    #[error("the wheel axles are vertical: expected them along the chassis y axis")]
    VerticalAxles,
    /// The caster link is not reached from the root.
    #[error("caster link `{0}` is not connected to the root link")]
    CasterNotConnected(String),
    /// The caster link has nothing to touch the ground with.
    #[error("caster link `{0}` has no collision shape")]
    NoCasterShape(String),
}

impl RobotError {
    /// The scene key to fix, where one is at fault.
    pub fn scene_key(&self) -> Option<&'static str> {
        match &self.problem {
            UrdfProblem::Read(_) => Some("robot.urdf"),
            _ => None,
        }
    }
}

impl RobotModel {
    /// Reads the URDF of `spec` (its path already resolved) and identifies the wheels and caster.
    pub fn load(spec: &RobotSpec, urdf_path: &Path) -> Result<Self, RobotError> {
        let robot = urdf_rs::read_file(urdf_path).map_err(|e| RobotError {
            path: urdf_path.to_path_buf(),
            problem: UrdfProblem::Read(e.to_string().lines().next().unwrap_or("").to_string()),
        })?;
        Self::from_urdf(&robot, spec, urdf_path)
    }

    /// Builds the model from a parsed URDF.
    pub fn from_urdf(
        robot: &urdf_rs::Robot,
        spec: &RobotSpec,
        urdf_path: &Path,
    ) -> Result<Self, RobotError> {
        let error = |problem| RobotError {
            path: urdf_path.to_path_buf(),
            problem,
        };
        let reader = UrdfReader::new(robot, spec);
        reader.check_names().map_err(error)?;
        let root = reader.root().map_err(error)?;
        let mut warnings = Vec::new();
        let (bodies, wheel_bodies) = reader.merge_bodies(root, &mut warnings).map_err(error)?;
        let right = reader
            .wheel(Side::Right, &bodies, &wheel_bodies, root)
            .map_err(error)?;
        let left = reader
            .wheel(Side::Left, &bodies, &wheel_bodies, root)
            .map_err(error)?;
        check_wheel_pair(&right, &left).map_err(error)?;
        let caster = reader.caster(&bodies).map_err(error)?;

        let q_in_chassis = (right.centre_in_chassis + left.centre_in_chassis) / 2.0;
        let forward = left.drive_axis_in_chassis.cross(&Vector3::z());
        if forward.norm() < 1e-6 {
            return Err(error(UrdfProblem::VerticalAxles));
        }
        Ok(RobotModel {
            name: robot.name.clone(),
            urdf_path: urdf_path.to_path_buf(),
            bodies,
            wheels: [right, left],
            caster,
            q_in_chassis,
            forward_in_chassis: Unit::new_normalize(forward),
            warnings,
        })
    }
}

/// The right wheel is a different joint, to the right of the left one, and both have a radius.
fn check_wheel_pair(right: &WheelModel, left: &WheelModel) -> Result<(), UrdfProblem> {
    if right.joint == left.joint {
        return Err(UrdfProblem::SameWheelJoint(right.joint.clone()));
    }
    if right.centre_in_chassis.y >= left.centre_in_chassis.y {
        return Err(UrdfProblem::SidesSwapped {
            right: right.joint.clone(),
            right_y: right.centre_in_chassis.y,
            left: left.joint.clone(),
            left_y: left.centre_in_chassis.y,
        });
    }
    for w in [right, left] {
        if !(w.radius > 0.0 && w.radius.is_finite()) {
            return Err(UrdfProblem::BadRadius {
                joint: w.joint.clone(),
                radius: w.radius,
            });
        }
    }
    Ok(())
}

/// A parsed URDF with its lookups by name.
struct UrdfReader<'a> {
    robot: &'a urdf_rs::Robot,
    spec: &'a RobotSpec,
    links: HashMap<&'a str, &'a urdf_rs::Link>,
    materials: HashMap<&'a str, [f32; 4]>,
}

/// Wheel joint name → index of the body it starts.
type WheelBodies<'a> = HashMap<&'a str, usize>;

impl<'a> UrdfReader<'a> {
    fn new(robot: &'a urdf_rs::Robot, spec: &'a RobotSpec) -> Self {
        UrdfReader {
            robot,
            spec,
            links: robot.links.iter().map(|l| (l.name.as_str(), l)).collect(),
            materials: robot
                .materials
                .iter()
                .filter_map(|m| m.color.as_ref().map(|c| (m.name.as_str(), rgba(&c.rgba.0))))
                .collect(),
        }
    }

    fn joint(&self, name: &str) -> Option<&'a urdf_rs::Joint> {
        self.robot.joints.iter().find(|j| j.name == name)
    }

    fn wheel_joint_name(&self, side: Side) -> (&'a str, &'static str) {
        match side {
            Side::Right => (&self.spec.wheel_right_joint, "robot.wheel_right_joint"),
            Side::Left => (&self.spec.wheel_left_joint, "robot.wheel_left_joint"),
        }
    }

    /// The wheel joints exist and can spin; the caster link exists.
    fn check_names(&self) -> Result<(), UrdfProblem> {
        for side in Side::BOTH {
            let (name, key) = self.wheel_joint_name(side);
            let joint = self.joint(name).ok_or_else(|| UrdfProblem::NoSuchJoint {
                joint: name.to_string(),
                key,
                available: self
                    .robot
                    .joints
                    .iter()
                    .map(|j| j.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })?;
            if !matches!(
                joint.joint_type,
                urdf_rs::JointType::Continuous | urdf_rs::JointType::Revolute
            ) {
                return Err(UrdfProblem::NotRevolute {
                    joint: name.to_string(),
                    key,
                    kind: format!("{:?}", joint.joint_type),
                });
            }
        }
        if !self.links.contains_key(self.spec.caster_link.as_str()) {
            return Err(UrdfProblem::NoSuchCasterLink(self.spec.caster_link.clone()));
        }
        Ok(())
    }

    /// The one link that is no joint's child.
    fn root(&self) -> Result<&'a str, UrdfProblem> {
        let children: HashSet<&str> = self
            .robot
            .joints
            .iter()
            .map(|j| j.child.link.as_str())
            .collect();
        let roots: Vec<&str> = self
            .robot
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|n| !children.contains(n))
            .collect();
        match roots.as_slice() {
            [one] => Ok(one),
            _ => Err(UrdfProblem::Roots(
                roots.iter().map(|r| r.to_string()).collect(),
            )),
        }
    }

    /// Walks the tree from the root, merging links joined by non-wheel joints into one body.
    fn merge_bodies(
        &self,
        root: &'a str,
        warnings: &mut Vec<String>,
    ) -> Result<(Vec<BodyModel>, WheelBodies<'a>), UrdfProblem> {
        struct Pending<'a> {
            link: &'a str,
            body: usize,
            pose_in_body: Isometry3<f64>,
        }
        let spec = self.spec;
        let mut bodies: Vec<BodyBuilder> = vec![BodyBuilder::new(root, Isometry3::identity())];
        let mut stack = vec![Pending {
            link: root,
            body: CHASSIS,
            pose_in_body: Isometry3::identity(),
        }];
        let mut wheel_bodies = WheelBodies::new();
        while let Some(p) = stack.pop() {
            let link = self
                .links
                .get(p.link)
                .ok_or_else(|| UrdfProblem::UnknownLink(p.link.to_string()))?;
            bodies[p.body].add_link(link, &p.pose_in_body, &self.materials, warnings);
            for joint in self.robot.joints.iter().filter(|j| j.parent.link == p.link) {
                let origin = pose(&joint.origin);
                let is_wheel =
                    joint.name == spec.wheel_right_joint || joint.name == spec.wheel_left_joint;
                if is_wheel {
                    let pose_in_chassis =
                        bodies[p.body].model.pose_in_chassis * p.pose_in_body * origin;
                    bodies.push(BodyBuilder::new(&joint.child.link, pose_in_chassis));
                    let index = bodies.len() - 1;
                    wheel_bodies.insert(joint.name.as_str(), index);
                    stack.push(Pending {
                        link: &joint.child.link,
                        body: index,
                        pose_in_body: Isometry3::identity(),
                    });
                } else {
                    if joint.joint_type != urdf_rs::JointType::Fixed {
                        warnings.push(format!(
                            "joint `{}` ({:?}) is not a wheel joint: frozen at its zero position",
                            joint.name, joint.joint_type
                        ));
                    }
                    stack.push(Pending {
                        link: &joint.child.link,
                        body: p.body,
                        pose_in_body: p.pose_in_body * origin,
                    });
                }
            }
        }
        let bodies: Vec<BodyModel> = bodies.into_iter().map(BodyBuilder::finish).collect();
        if let Some(b) = bodies.iter().find(|b| b.mass <= 0.0) {
            return Err(UrdfProblem::Massless {
                body: b.name.clone(),
                links: b.links.clone(),
            });
        }
        Ok((bodies, wheel_bodies))
    }

    /// The wheel on `side`: its body, axis (signed to roll forward), radius, inertia, motor.
    fn wheel(
        &self,
        side: Side,
        bodies: &[BodyModel],
        wheel_bodies: &WheelBodies,
        root: &str,
    ) -> Result<WheelModel, UrdfProblem> {
        let (joint_name, _) = self.wheel_joint_name(side);
        let joint = self.joint(joint_name).expect("checked by check_names");
        let body_index =
            *wheel_bodies
                .get(joint_name)
                .ok_or_else(|| UrdfProblem::WheelNotConnected {
                    joint: joint_name.to_string(),
                    root: root.to_string(),
                })?;
        let body = &bodies[body_index];
        let axis_in_body = Vector3::from(joint.axis.xyz.0);
        if axis_in_body.norm() < 1e-9 {
            return Err(UrdfProblem::ZeroAxis(joint_name.to_string()));
        }
        let axis_in_body = axis_in_body.normalize();
        let axis_in_chassis = body.pose_in_chassis.rotation * axis_in_body;
        // Sign the axis so that it points left: positive spin then rolls forward.
        let sign = if axis_in_chassis.y >= 0.0 { 1.0 } else { -1.0 };
        let (radius, width) = wheel_size(body, &axis_in_body)
            .ok_or_else(|| UrdfProblem::NoWheelShape(joint.child.link.clone()))?;
        let spin_inertia = (body.inertia * axis_in_body).dot(&axis_in_body);
        let (peak_torque, max_speed) = (joint.limit.effort, joint.limit.velocity);
        if peak_torque <= 0.0 || max_speed <= 0.0 {
            return Err(UrdfProblem::MotorLimits {
                joint: joint_name.to_string(),
                effort: peak_torque,
                velocity: max_speed,
            });
        }
        Ok(WheelModel {
            joint: joint_name.to_string(),
            body: body_index,
            centre_in_chassis: body.pose_in_chassis.translation.vector,
            drive_axis_in_chassis: Unit::new_normalize(axis_in_chassis * sign),
            drive_axis_in_body: Unit::new_normalize(axis_in_body * sign),
            radius,
            width,
            mass: body.mass,
            spin_inertia,
            peak_torque,
            max_speed,
        })
    }

    /// The caster: the lowest point of its link's colliders.
    fn caster(&self, bodies: &[BodyModel]) -> Result<CasterModel, UrdfProblem> {
        let link = &self.spec.caster_link;
        let body = bodies
            .iter()
            .position(|b| b.links.iter().any(|l| l == link))
            .ok_or_else(|| UrdfProblem::CasterNotConnected(link.clone()))?;
        let mut lowest: Option<Vector3<f64>> = None;
        for c in bodies[body].colliders.iter().filter(|c| &c.link == link) {
            let pose_in_chassis = bodies[body].pose_in_chassis * c.pose;
            let z = c.shape.lowest_z(&pose_in_chassis);
            let xy = pose_in_chassis.translation.vector;
            if lowest.is_none_or(|p| z < p.z) {
                lowest = Some(Vector3::new(xy.x, xy.y, z));
            }
        }
        Ok(CasterModel {
            link: link.clone(),
            body,
            contact_in_chassis: lowest.ok_or_else(|| UrdfProblem::NoCasterShape(link.clone()))?,
        })
    }
}

fn rgba(c: &[f64; 4]) -> [f32; 4] {
    [c[0] as f32, c[1] as f32, c[2] as f32, c[3] as f32]
}

/// URDF pose (xyz + fixed-axis roll-pitch-yaw) as an isometry.
fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, pi, ya),
    )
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
fn wheel_size(body: &BodyModel, axis_in_body: &Vector3<f64>) -> Option<(f64, f64)> {
    let candidates = body
        .colliders
        .iter()
        .map(|c| (&c.shape, &c.pose))
        .chain(body.visuals.iter().map(|v| (&v.shape, &v.pose)));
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

struct BodyBuilder {
    model: BodyModel,
    /// (mass, com in body, inertia about com in body frame) of each link.
    parts: Vec<(f64, Vector3<f64>, Matrix3<f64>)>,
}

impl BodyBuilder {
    fn new(link: &str, pose_in_chassis: Isometry3<f64>) -> Self {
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

    fn add_link(
        &mut self,
        link: &urdf_rs::Link,
        pose_in_body: &Isometry3<f64>,
        materials: &HashMap<&str, [f32; 4]>,
        warnings: &mut Vec<String>,
    ) {
        self.model.links.push(link.name.clone());
        let inertial = &link.inertial;
        if inertial.mass.value > 0.0 {
            let frame = pose_in_body * pose(&inertial.origin);
            let i = &inertial.inertia;
            let local = Matrix3::new(
                i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
            );
            let r = frame.rotation.to_rotation_matrix();
            self.parts.push((
                inertial.mass.value,
                frame.translation.vector,
                r * local * r.transpose(),
            ));
        }
        let mut collision_shapes = Vec::new();
        for c in &link.collision {
            match shape_of(&c.geometry) {
                Some(shape) => {
                    let pose = pose_in_body * pose(&c.origin);
                    collision_shapes.push((shape.clone(), pose));
                    self.model.colliders.push(ColliderModel {
                        link: link.name.clone(),
                        pose,
                        shape,
                    });
                }
                None => warnings.push(format!(
                    "link `{}`: mesh collision shapes are not supported, ignored",
                    link.name
                )),
            }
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
            match shape_of(&v.geometry) {
                Some(shape) => self.model.visuals.push(VisualModel {
                    link: link.name.clone(),
                    pose: pose_in_body * pose(&v.origin),
                    shape,
                    rgba: color,
                }),
                None => {
                    warnings.push(format!(
                        "link `{}`: mesh visuals are not drawn, showing its collision shapes instead",
                        link.name
                    ));
                    for (shape, pose) in &collision_shapes {
                        self.model.visuals.push(VisualModel {
                            link: link.name.clone(),
                            pose: *pose,
                            shape: shape.clone(),
                            rgba: color,
                        });
                    }
                }
            }
        }
    }

    fn finish(mut self) -> BodyModel {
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
