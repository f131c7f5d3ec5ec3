//! The robot as the simulator knows it: rigid bodies with their masses, inertias and shapes,
//! the two driven wheels and the caster, and the parameters derived from them (R, a, m, I, I_w,
//! the COM offset, static loads). Built from URDF by [`super::urdf`].

use std::path::PathBuf;

use nalgebra::{Isometry3, Matrix3, Unit, Vector3};

use super::{LoadModel, MeshFormat, SwivelCasterModel};
use crate::measurement::Side;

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
    /// The convex hull of a mesh's vertices (scaled, in the shape's frame) (m).
    ConvexHull {
        /// The hull's vertices.
        points: Vec<Vector3<f64>>,
    },
}

impl Shape {
    /// The lowest point of the shape placed at `pose`, along world −z (for contact estimates).
    pub(crate) fn lowest_z(&self, pose: &Isometry3<f64>) -> f64 {
        let centre = pose.translation.vector;
        let down = pose.rotation.inverse() * Vector3::new(0.0, 0.0, -1.0);
        match self {
            Shape::ConvexHull { points } => points
                .iter()
                .map(|p| (pose * nalgebra::Point3::from(*p)).z)
                .fold(f64::INFINITY, f64::min),
            &Shape::Sphere { radius } => centre.z - radius,
            &Shape::Box { half_extents } => {
                let support = Vector3::new(
                    half_extents.x * down.x.signum(),
                    half_extents.y * down.y.signum(),
                    half_extents.z * down.z.signum(),
                );
                (pose * nalgebra::Point3::from(support)).z
            }
            &Shape::Cylinder {
                radius,
                half_length,
            }
            | &Shape::Capsule {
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
    /// What to draw.
    pub geometry: VisualGeometry,
    /// RGBA colour, 0..1.
    pub rgba: [f32; 4],
}

/// The geometry of a visual.
#[derive(Debug, Clone)]
pub enum VisualGeometry {
    /// A primitive (a mesh whose file does not resolve falls back to the link's collision
    /// primitives).
    Shape(Shape),
    /// A mesh file (STL, OBJ, glTF or GLB) found on disk.
    Mesh(MeshFile),
}

/// A mesh file of a visual, read and checked when the robot is loaded.
#[derive(Clone)]
pub struct MeshFile {
    /// The file, resolved (`package://` through the scene's package directories) and
    /// canonical: inside its package, the URDF's folder or a package directory.
    pub path: PathBuf,
    /// The URDF `scale` per axis.
    pub scale: Vector3<f64>,
    /// Its format, as its bytes show it.
    pub format: MeshFormat,
    /// Its bytes as read and checked: what a recording embeds.
    pub contents: std::sync::Arc<Vec<u8>>,
}

impl std::fmt::Debug for MeshFile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MeshFile")
            .field("path", &self.path)
            .field("scale", &self.scale)
            .field("format", &self.format)
            .field("bytes", &self.contents.len())
            .finish()
    }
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

/// One URDF link as a frame of the robot (a node of its TF tree).
#[derive(Debug, Clone)]
pub struct LinkFrame {
    /// The link's name.
    pub link: String,
    /// Its parent link and the joint between them; `None` for the root.
    pub parent: Option<(String, String)>,
    /// Index into [`RobotModel::bodies`] of the rigid body it is part of.
    pub body: usize,
    /// The link's frame in that body's frame.
    pub pose_in_body: Isometry3<f64>,
    /// The axis of the joint to its parent as the URDF gives it (in this link's frame), for a
    /// joint that moves; zero for a fixed or frozen joint and the root.
    pub axis: Vector3<f64>,
}

impl RobotModel {
    /// The world pose of each of [`RobotModel::frames`], given the bodies' world poses.
    pub fn frame_poses(&self, body_poses: &[Isometry3<f64>]) -> Vec<Isometry3<f64>> {
        self.frames
            .iter()
            .map(|f| body_poses[f.body] * f.pose_in_body)
            .collect()
    }

    /// Index in [`RobotModel::frames`] of each frame's parent (`None` for the root).
    pub fn frame_parents(&self) -> Vec<Option<usize>> {
        let index: std::collections::HashMap<&str, usize> = (self.frames.iter().enumerate())
            .map(|(i, f)| (f.link.as_str(), i))
            .collect();
        self.frames
            .iter()
            .map(|f| {
                f.parent
                    .as_ref()
                    .and_then(|(p, _)| index.get(p.as_str()).copied())
            })
            .collect()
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
    /// The URDF link that touches the ground: `robot.caster_link`, or a swivel caster's wheel.
    pub link: String,
    /// Index into [`RobotModel::bodies`].
    pub body: usize,
    /// Lowest point of its collision shapes, in the chassis frame (m); a swivel caster's at the
    /// zero position of its joints.
    pub contact_in_chassis: Vector3<f64>,
    /// The swivel and the caster wheel, when the URDF has them (`super::caster`); `None` for
    /// a caster welded to its body (a ball, a skid).
    pub swivel: Option<SwivelCasterModel>,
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
    /// Every URDF link, root first and each after its parent: the robot's frame tree.
    pub frames: Vec<LinkFrame>,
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

    /// Normal loads under acceleration (statics plus load transfer) under gravity g (m/s²), on
    /// rigid tyres ([`LoadModel::with_lateral_compliance`] for compliant ones).
    pub fn load_model(&self, gravity: f64) -> LoadModel {
        let forward = self.forward_in_chassis.into_inner();
        let d = self.com_offset();
        LoadModel {
            static_loads: self.static_normal_loads(gravity),
            mass: self.mass(),
            com_height: self.q_height() + d.z,
            half_track: self.half_track(),
            caster_x: (self.caster.contact_in_chassis - self.q_in_chassis).dot(&forward),
            wheel_spin_inertia: (self.wheels[0].spin_inertia + self.wheels[1].spin_inertia) / 2.0,
            wheel_radius: self.wheel_radius(),
            sprung_mass: self.mass() - self.wheels.iter().map(|w| w.mass).sum::<f64>(),
            lateral_stiffness_per_load: 0.0,
        }
    }
}

/// Inertia of a point mass m at offset d: m(|d|²E − d dᵀ).
pub(crate) fn parallel_axis(mass: f64, d: &Vector3<f64>) -> Matrix3<f64> {
    mass * (Matrix3::identity() * d.norm_squared() - d * d.transpose())
}
