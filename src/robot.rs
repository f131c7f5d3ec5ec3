//! URDF → [`RobotModel`]: the robot's geometry, masses, inertias and drive joints, read once
//! and shared by every consumer (the Rapier world, the controller's feed-forward, the torque
//! limiter, the recording's geometry).
//!
//! Links joined by `fixed` joints are merged into one rigid body (their masses and inertias
//! combined), as Drake and MuJoCo do; each wheel joint starts a body of its own. Movable joints
//! other than the two wheel joints are frozen in their zero position, with a warning.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::scene::RobotSpec;

/// Errors of [`RobotModel::load`].
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// The URDF file cannot be read or parsed.
    #[error("{path}: cannot read URDF: {message}")]
    Read {
        /// The URDF file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// The URDF is readable but does not describe a usable differential-drive robot.
    #[error("{path}: {message}")]
    Invalid {
        /// The URDF file.
        path: PathBuf,
        /// What is missing or wrong, naming the joint or link.
        message: String,
    },
}

/// A collision or visual primitive, in the URDF's conventions (cylinder axis along local z).
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// A box with these half extents (m).
    Box {
        /// Half extents along x, y, z (m).
        half_extents: Vector3<f64>,
    },
    /// A cylinder along local z.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Half of the length along z (m).
        half_length: f64,
    },
    /// A capsule along local z.
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Half of the length of the cylindrical part along z (m).
        half_length: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
}

impl Shape {
    /// The lowest point of the shape placed at `pose`, along world −z (for contact estimates).
    fn lowest_z(&self, pose: &Isometry3<f64>) -> f64 {
        let centre = pose.translation.vector;
        let down = pose.rotation.inverse() * Vector3::new(0.0, 0.0, -1.0);
        match *self {
            Shape::Sphere { radius } => centre.z - radius,
            Shape::Box { half_extents } => {
                let support = Vector3::new(
                    half_extents.x * down.x.signum(),
                    half_extents.y * down.y.signum(),
                    half_extents.z * down.z.signum(),
                );
                (pose * nalgebra::Point3::from(support)).z
            }
            Shape::Cylinder {
                radius,
                half_length,
            }
            | Shape::Capsule {
                radius,
                half_length,
            } => {
                let radial = Vector3::new(down.x, down.y, 0.0);
                let radial = if radial.norm() > 1e-12 {
                    radial.normalize() * radius
                } else {
                    Vector3::zeros()
                };
                let mut support = radial + Vector3::new(0.0, 0.0, half_length * down.z.signum());
                if let Shape::Capsule { .. } = self {
                    support = Vector3::new(0.0, 0.0, half_length * down.z.signum()) + down * radius;
                }
                (pose * nalgebra::Point3::from(support)).z
            }
        }
    }
}

/// A collision shape of a body, placed in the body's frame.
#[derive(Debug, Clone)]
pub struct ColliderModel {
    /// The URDF link it came from.
    pub link: String,
    /// Pose in the body frame.
    pub pose: Isometry3<f64>,
    /// The shape.
    pub shape: Shape,
}

/// A visual shape of a body, placed in the body's frame.
#[derive(Debug, Clone)]
pub struct VisualModel {
    /// The URDF link it came from.
    pub link: String,
    /// Pose in the body frame.
    pub pose: Isometry3<f64>,
    /// The shape (a mesh in the URDF falls back to the link's collision primitive).
    pub shape: Shape,
    /// RGBA colour, 0..1.
    pub rgba: [f32; 4],
}

/// One rigid body of the robot: a link and everything fixed to it.
#[derive(Debug, Clone)]
pub struct BodyModel {
    /// The name of the body's first link (its frame is this link's frame).
    pub name: String,
    /// All URDF links merged into this body.
    pub links: Vec<String>,
    /// Pose of the body frame in the chassis frame, at the zero joint configuration.
    pub pose_in_chassis: Isometry3<f64>,
    /// kg.
    pub mass: f64,
    /// Centre of mass in the body frame (m).
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, in the body frame (kg·m²).
    pub inertia: Matrix3<f64>,
    /// Collision shapes.
    pub colliders: Vec<ColliderModel>,
    /// Visual shapes.
    pub visuals: Vec<VisualModel>,
}

/// Which side of the robot a wheel is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// y = −a.
    Right,
    /// y = +a.
    Left,
}

impl Side {
    /// Both sides, in the order used for arrays everywhere: `[Right, Left]`.
    pub const BOTH: [Side; 2] = [Side::Right, Side::Left];

    /// Lower-case name, for column and entity names.
    pub fn name(self) -> &'static str {
        match self {
            Side::Right => "right",
            Side::Left => "left",
        }
    }
}

/// A driven wheel.
#[derive(Debug, Clone)]
pub struct WheelModel {
    /// The URDF joint that drives it.
    pub joint: String,
    /// Index into [`RobotModel::bodies`].
    pub body: usize,
    /// Wheel centre in the chassis frame (m).
    pub centre_in_chassis: Vector3<f64>,
    /// The spin axis in the chassis frame, signed so that a positive spin rate about it rolls
    /// the robot forward (it points to the robot's left).
    pub drive_axis_in_chassis: Unit<Vector3<f64>>,
    /// The same axis in the wheel body's own frame.
    pub drive_axis_in_body: Unit<Vector3<f64>>,
    /// Rolling radius R (m), from the wheel's collision (else visual) cylinder or sphere.
    pub radius: f64,
    /// Width (m): the cylinder's length, or 0 for a sphere.
    pub width: f64,
    /// Mass of the wheel body m_w (kg).
    pub mass: f64,
    /// Moment of inertia about the spin axis I_wy (kg·m²).
    pub spin_inertia: f64,
    /// Motor peak torque (N·m), the joint's `<limit effort>`.
    pub peak_torque: f64,
    /// Motor no-load speed (rad/s), the joint's `<limit velocity>`.
    pub max_speed: f64,
}

impl WheelModel {
    /// The torque its motor delivers for a `requested` torque at spin rate `spin` (rad/s):
    /// clamped to the peak torque, and when driving in the direction of spin, reduced along
    /// the DC motor's linear torque–speed line τ ≤ τ_peak (1 − |γ̇|/γ̇_max). Braking torque is
    /// available up to the peak.
    pub fn motor_torque(&self, requested: f64, spin: f64) -> f64 {
        let tau = requested.clamp(-self.peak_torque, self.peak_torque);
        if tau * spin > 0.0 {
            let available = self.peak_torque * (1.0 - spin.abs() / self.max_speed).max(0.0);
            tau.clamp(-available, available)
        } else {
            tau
        }
    }
}

/// The passive caster.
#[derive(Debug, Clone)]
pub struct CasterModel {
    /// The URDF link.
    pub link: String,
    /// Index into [`RobotModel::bodies`].
    pub body: usize,
    /// Lowest point of its collision shapes, in the chassis frame (m).
    pub contact_in_chassis: Vector3<f64>,
}

/// Everything the simulator knows about the robot, in SI units, f64.
///
/// Frames: the chassis frame is the URDF root link's frame (x forward, y left, z up). The
/// reference point Q (the paper's point) is the midpoint of the two wheel centres.
#[derive(Debug, Clone)]
pub struct RobotModel {
    /// The URDF robot name.
    pub name: String,
    /// The URDF file it was read from.
    pub urdf_path: PathBuf,
    /// Rigid bodies; index 0 is the chassis.
    pub bodies: Vec<BodyModel>,
    /// `[right, left]`.
    pub wheels: [WheelModel; 2],
    /// The caster.
    pub caster: CasterModel,
    /// Q in the chassis frame (m).
    pub q_in_chassis: Vector3<f64>,
    /// Unit forward direction in the chassis frame.
    pub forward_in_chassis: Unit<Vector3<f64>>,
    /// Warnings raised while loading (fallbacks taken), for the user.
    pub warnings: Vec<String>,
}

/// Named indices of [`RobotModel::bodies`].
pub const CHASSIS: usize = 0;

impl RobotModel {
    /// Reads the URDF of `spec` (its path already resolved) and identifies the wheels and caster.
    pub fn load(spec: &RobotSpec, urdf_path: &Path) -> Result<Self, RobotError> {
        let robot = urdf_rs::read_file(urdf_path).map_err(|e| RobotError::Read {
            path: urdf_path.to_path_buf(),
            message: e.to_string().lines().next().unwrap_or("").to_string(),
        })?;
        Self::from_urdf(&robot, spec, urdf_path)
    }

    /// Builds the model from a parsed URDF.
    pub fn from_urdf(
        robot: &urdf_rs::Robot,
        spec: &RobotSpec,
        urdf_path: &Path,
    ) -> Result<Self, RobotError> {
        let invalid = |message: String| RobotError::Invalid {
            path: urdf_path.to_path_buf(),
            message,
        };
        let mut warnings = Vec::new();
        let links: HashMap<&str, &urdf_rs::Link> =
            robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
        let materials: HashMap<&str, [f32; 4]> = robot
            .materials
            .iter()
            .filter_map(|m| m.color.as_ref().map(|c| (m.name.as_str(), rgba(&c.rgba.0))))
            .collect();

        for (key, joint_name) in [
            ("robot.wheel_right_joint", &spec.wheel_right_joint),
            ("robot.wheel_left_joint", &spec.wheel_left_joint),
        ] {
            let joint = robot
                .joints
                .iter()
                .find(|j| &j.name == joint_name)
                .ok_or_else(|| {
                    invalid(format!(
                        "no joint named `{joint_name}` (scene key {key}); joints in this URDF: {}",
                        robot
                            .joints
                            .iter()
                            .map(|j| j.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ))
                })?;
            if !matches!(
                joint.joint_type,
                urdf_rs::JointType::Continuous | urdf_rs::JointType::Revolute
            ) {
                return Err(invalid(format!(
                    "joint `{joint_name}` (scene key {key}) is {:?}, expected continuous or revolute",
                    joint.joint_type
                )));
            }
        }
        if !links.contains_key(spec.caster_link.as_str()) {
            return Err(invalid(format!(
                "no link named `{}` (scene key robot.caster_link)",
                spec.caster_link
            )));
        }

        // The root: the one link that is no joint's child.
        let children: std::collections::HashSet<&str> =
            robot.joints.iter().map(|j| j.child.link.as_str()).collect();
        let roots: Vec<&str> = robot
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|n| !children.contains(n))
            .collect();
        let root = match roots.as_slice() {
            [one] => *one,
            _ => {
                return Err(invalid(format!(
                    "expected one root link, found {}: {}",
                    roots.len(),
                    roots.join(", ")
                )));
            }
        };

        // Walk the tree, merging links into bodies.
        struct Pending<'a> {
            link: &'a str,
            body: usize,
            pose_in_body: Isometry3<f64>,
        }
        let mut bodies: Vec<BodyBuilder> = vec![BodyBuilder::new(root, Isometry3::identity())];
        let mut stack = vec![Pending {
            link: root,
            body: CHASSIS,
            pose_in_body: Isometry3::identity(),
        }];
        let mut wheel_bodies: HashMap<&str, usize> = HashMap::new();
        while let Some(p) = stack.pop() {
            let link = links
                .get(p.link)
                .ok_or_else(|| invalid(format!("joint refers to unknown link `{}`", p.link)))?;
            bodies[p.body].add_link(link, &p.pose_in_body, &materials, &mut warnings);
            for joint in robot.joints.iter().filter(|j| j.parent.link == p.link) {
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
        for b in &bodies {
            if b.mass <= 0.0 {
                return Err(invalid(format!(
                    "body `{}` has no mass (links {}): give it an <inertial>",
                    b.name,
                    b.links.join(", ")
                )));
            }
        }

        let wheel = |side: Side| -> Result<WheelModel, RobotError> {
            let joint_name = match side {
                Side::Right => &spec.wheel_right_joint,
                Side::Left => &spec.wheel_left_joint,
            };
            let joint = robot
                .joints
                .iter()
                .find(|j| &j.name == joint_name)
                .expect("checked above");
            let body_index = *wheel_bodies.get(joint_name.as_str()).ok_or_else(|| {
                invalid(format!(
                    "wheel joint `{joint_name}` is not connected to the root link `{root}`"
                ))
            })?;
            let body = &bodies[body_index];
            let axis_in_body = Vector3::from(joint.axis.xyz.0);
            if axis_in_body.norm() < 1e-9 {
                return Err(invalid(format!("joint `{joint_name}` has a zero axis")));
            }
            let axis_in_body = axis_in_body.normalize();
            let axis_in_chassis = body.pose_in_chassis.rotation * axis_in_body;
            // Sign the axis so that it points left: positive spin then rolls forward.
            let sign = if axis_in_chassis.y >= 0.0 { 1.0 } else { -1.0 };
            let (radius, width) = wheel_size(body, &axis_in_body).ok_or_else(|| {
                invalid(format!(
                    "wheel link `{}` has no cylinder or sphere to take its radius from",
                    joint.child.link
                ))
            })?;
            let spin_inertia = (body.inertia * axis_in_body).dot(&axis_in_body);
            let peak_torque = joint.limit.effort;
            let max_speed = joint.limit.velocity;
            if peak_torque <= 0.0 || max_speed <= 0.0 {
                return Err(invalid(format!(
                    "joint `{joint_name}`: <limit effort> and <limit velocity> must be > 0 \
                     (motor peak torque, N·m, and no-load speed, rad/s); got effort={peak_torque}, velocity={max_speed}"
                )));
            }
            Ok(WheelModel {
                joint: joint_name.clone(),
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
        };
        let right = wheel(Side::Right)?;
        let left = wheel(Side::Left)?;
        if right.joint == left.joint {
            return Err(invalid(format!(
                "robot.wheel_right_joint and robot.wheel_left_joint both name `{}`: expected two joints",
                right.joint
            )));
        }
        if right.centre_in_chassis.y >= left.centre_in_chassis.y {
            return Err(invalid(format!(
                "`{}` (robot.wheel_right_joint, y = {:.3} m) is not to the right of `{}` \
                 (robot.wheel_left_joint, y = {:.3} m): expected the right wheel at y < 0, x forward",
                right.joint, right.centre_in_chassis.y, left.joint, left.centre_in_chassis.y
            )));
        }
        for w in [&right, &left] {
            if !(w.radius > 0.0 && w.radius.is_finite()) {
                return Err(invalid(format!(
                    "wheel of `{}` has radius {} m: expected > 0",
                    w.joint, w.radius
                )));
            }
        }

        // The caster: the lowest point of the colliders of its link.
        let caster_body = bodies
            .iter()
            .position(|b| b.links.iter().any(|l| l == &spec.caster_link))
            .ok_or_else(|| {
                invalid(format!(
                    "caster link `{}` is not connected to the root link",
                    spec.caster_link
                ))
            })?;
        let mut lowest: Option<Vector3<f64>> = None;
        for c in bodies[caster_body]
            .colliders
            .iter()
            .filter(|c| c.link == spec.caster_link)
        {
            let pose_in_chassis = bodies[caster_body].pose_in_chassis * c.pose;
            let z = c.shape.lowest_z(&pose_in_chassis);
            let xy = pose_in_chassis.translation.vector;
            if lowest.is_none_or(|p| z < p.z) {
                lowest = Some(Vector3::new(xy.x, xy.y, z));
            }
        }
        let caster_contact = lowest.ok_or_else(|| {
            invalid(format!(
                "caster link `{}` has no collision shape",
                spec.caster_link
            ))
        })?;

        let q_in_chassis = (right.centre_in_chassis + left.centre_in_chassis) / 2.0;
        let up = Vector3::z();
        let forward = left.drive_axis_in_chassis.cross(&up);
        if forward.norm() < 1e-6 {
            return Err(invalid(
                "the wheel axles are vertical: expected them along the chassis y axis".into(),
            ));
        }
        Ok(RobotModel {
            name: robot.name.clone(),
            urdf_path: urdf_path.to_path_buf(),
            bodies,
            wheels: [right, left],
            caster: CasterModel {
                link: spec.caster_link.clone(),
                body: caster_body,
                contact_in_chassis: caster_contact,
            },
            q_in_chassis,
            forward_in_chassis: Unit::new_normalize(forward),
            warnings,
        })
    }

    /// The wheel on `side`.
    pub fn wheel(&self, side: Side) -> &WheelModel {
        match side {
            Side::Right => &self.wheels[0],
            Side::Left => &self.wheels[1],
        }
    }

    /// Total mass m (kg).
    pub fn mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.mass).sum()
    }

    /// Centre of mass of the whole robot in the chassis frame (m).
    pub fn com_in_chassis(&self) -> Vector3<f64> {
        self.bodies
            .iter()
            .map(|b| b.pose_in_chassis * nalgebra::Point3::from(b.com))
            .zip(self.bodies.iter().map(|b| b.mass))
            .map(|(p, m)| p.coords * m)
            .sum::<Vector3<f64>>()
            / self.mass()
    }

    /// Inertia tensor of the whole robot about its centre of mass, chassis frame (kg·m²).
    pub fn inertia_in_chassis(&self) -> Matrix3<f64> {
        let com = self.com_in_chassis();
        self.bodies
            .iter()
            .map(|b| {
                let r = b.pose_in_chassis.rotation.to_rotation_matrix();
                let c = (b.pose_in_chassis * nalgebra::Point3::from(b.com)).coords;
                r * b.inertia * r.transpose() + parallel_axis(b.mass, &(c - com))
            })
            .sum()
    }

    /// Half track a (m): half the distance between the wheel centres.
    pub fn half_track(&self) -> f64 {
        (self.wheels[1].centre_in_chassis - self.wheels[0].centre_in_chassis).norm() / 2.0
    }

    /// Mean wheel radius R (m).
    pub fn wheel_radius(&self) -> f64 {
        (self.wheels[0].radius + self.wheels[1].radius) / 2.0
    }

    /// Yaw inertia about the vertical through Q (kg·m²), wheels' own inertia included.
    pub fn yaw_inertia_about_q(&self) -> f64 {
        let d = self.com_offset();
        self.inertia_in_chassis()[(2, 2)] + self.mass() * (d.x * d.x + d.y * d.y)
    }

    /// COM relative to Q in the chassis frame (m): x > 0 ahead of the axle.
    pub fn com_offset(&self) -> Vector3<f64> {
        self.com_in_chassis() - self.q_in_chassis
    }

    /// Height of Q above the ground when the robot stands on its wheels (= R on flat ground).
    pub fn q_height(&self) -> f64 {
        // Wheels of radius R touch at their centres' height − R.
        let wheel_bottom = self
            .wheels
            .iter()
            .map(|w| w.centre_in_chassis.z - w.radius)
            .fold(f64::INFINITY, f64::min);
        self.q_in_chassis.z - wheel_bottom
    }

    /// Effective translational inertia of eq. (17) corrected: m + 2·I_w/R² (kg).
    pub fn effective_mass(&self) -> f64 {
        let r = self.wheel_radius();
        self.mass() + self.wheels.iter().map(|w| w.spin_inertia).sum::<f64>() / (r * r)
    }

    /// Effective yaw inertia about Q: I_Q + 2·I_w·a²/R² (kg·m²).
    pub fn effective_yaw_inertia(&self) -> f64 {
        let r = self.wheel_radius();
        let a = self.half_track();
        self.yaw_inertia_about_q()
            + self.wheels.iter().map(|w| w.spin_inertia).sum::<f64>() * a * a / (r * r)
    }

    /// Static normal loads `[right, left, caster]` (N) on flat ground at rest, from statics:
    /// ΣN = m·g and the moments of the three contact points about the COM vanish.
    pub fn static_normal_loads(&self, gravity: f64) -> [f64; 3] {
        let w = self.mass() * gravity;
        let com = self.com_in_chassis();
        let p = [
            self.wheels[0].centre_in_chassis,
            self.wheels[1].centre_in_chassis,
            self.caster.contact_in_chassis,
        ];
        let a = Matrix3::new(
            1.0, 1.0, 1.0, p[0].x, p[1].x, p[2].x, p[0].y, p[1].y, p[2].y,
        );
        let b = Vector3::new(w, w * com.x, w * com.y);
        match a.lu().solve(&b) {
            Some(n) => [n.x, n.y, n.z],
            None => [w / 3.0; 3],
        }
    }
}

/// Inertia of a point mass m at offset d: m(|d|²E − d dᵀ).
fn parallel_axis(mass: f64, d: &Vector3<f64>) -> Matrix3<f64> {
    mass * (Matrix3::identity() * d.norm_squared() - d * d.transpose())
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
