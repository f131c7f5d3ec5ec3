//! What can be wrong with a robot's URDF, each problem naming the element at fault.

use std::path::PathBuf;

/// An error of [`super::RobotModel::load`]: the URDF file and what is wrong with it.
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
    /// Two links, or two joints, of one name.
    #[error("two {kind}s are named `{name}`: expected unique names")]
    DuplicateName {
        /// `link` or `joint`.
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// A link that is the child of more than one joint (a closed chain), or of itself.
    #[error("link `{link}` is the child of joints {}: expected a tree (one parent per link)", .joints.join(", "))]
    NotATree {
        /// The link.
        link: String,
        /// The joints naming it as their child.
        joints: Vec<String>,
    },
    /// A value of the URDF that no physical robot has.
    #[error("{element}: {what} is {value}, expected {expected}")]
    Unphysical {
        /// The link or joint, e.g. `link \`wheel_left\``.
        element: String,
        /// The quantity, e.g. `mass`.
        what: &'static str,
        /// Its value as written.
        value: String,
        /// What it must be.
        expected: &'static str,
    },
    /// The two wheels have different radii.
    #[error(
        "the wheels have radii {right} m (`{right_joint}`) and {left} m (`{left_joint}`): expected one radius (the controller and the analytic models use one R)"
    )]
    UnequalWheels {
        /// Right wheel radius (m).
        right: f64,
        /// Its joint.
        right_joint: String,
        /// Left wheel radius (m).
        left: f64,
        /// Its joint.
        left_joint: String,
    },
    /// The caster link is a wheel or the chassis.
    #[error(
        "robot.caster_link `{0}` is part of a wheel or of the chassis' root link: expected the caster's own link"
    )]
    CasterIsNotACaster(String),
    /// A rigid body with no `<inertial>` mass.
    #[error("body `{body}` has no mass (links {}): give it an <inertial> of at least 1e-6 kg", .links.join(", "))]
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
        "joint `{joint}`: <limit effort> and <limit velocity> must be > 0 (motor peak torque, N·m, and no-load speed, rad/s); got effort={effort}, velocity={velocity}; set robot.motor_peak_torque and robot.motor_no_load_speed in the scene to state the motors"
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
    /// A mesh collision shape that cannot become a convex hull.
    #[error("link `{link}`: collision mesh `{filename}` {problem}")]
    CollisionMesh {
        /// The link.
        link: String,
        /// The mesh as the URDF names it.
        filename: String,
        /// What is wrong, and what is expected.
        problem: String,
    },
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

impl UrdfProblem {
    /// A pose of `element` with a non-finite number.
    pub(super) fn unphysical_origin(element: &str) -> Self {
        UrdfProblem::Unphysical {
            element: element.to_string(),
            what: "<origin>",
            value: "not finite".into(),
            expected: "finite xyz and rpy",
        }
    }
}
