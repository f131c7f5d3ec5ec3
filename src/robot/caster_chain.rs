//! Finding a swivel caster in the URDF ([`super::caster`]), so that its fork and wheel become
//! bodies of their own instead of being frozen to the chassis.
//!
//! How the chain is found, whichever of its links `robot.caster_link` names (the caster wheel,
//! the fork, the swivel's child, or a mount fixed to the chassis above the swivel):
//!
//! 1. the movable joints on the way from the caster link up to the root, and below it the
//!    movable joints reached through fixed joints while there is exactly one at each level, make
//!    one chain, top down (the drive wheels' joints are never part of it);
//! 2. the swivel caster is the lowest pair of consecutive joints of that chain in which the
//!    upper one (the swivel) turns about an axis within [`SWIVEL_TILT_LIMIT_DEG`] of vertical,
//!    the lower one (the caster wheel) about an axle within [`AXLE_TILT_LIMIT_DEG`] of
//!    perpendicular to it, both continuous or revolute (a revolute's limits are not kept), the
//!    wheel's contact at least [`MIN_TRAIL`] from the swivel axis (the trail), and the wheel
//!    link has a collision sphere, or cylinder along its axle, to roll on.
//!
//! A chain that has movable joints but no such pair is not a swivel caster: its joints stay
//! frozen at their zero position (the robot then drags a welded wheel, frictionless unless
//! `robot.caster_friction` > 0), with a warning that says which check failed. A caster link
//! without movable joints (a ball, a skid) is the welded caster it always was.

use std::collections::{HashMap, HashSet};

use nalgebra::{Isometry3, Vector3};
use urdf_rs::{Joint, JointType, Robot};

use super::caster::{AXLE_TILT_LIMIT_DEG, MIN_TRAIL, SWIVEL_TILT_LIMIT_DEG, trail_vector};
use super::links::pose;
use super::{BodyModel, RobotSpec};

/// What the caster link's chain is.
pub(super) enum CasterChain<'a> {
    /// No movable joint: a ball or skid welded to its body.
    Welded,
    /// A swivel caster.
    Swivel { swivel: &'a Joint, wheel: &'a Joint },
    /// Movable joints that make no swivel caster, and why: they stay frozen.
    NotASwivel(String),
}

impl CasterChain<'_> {
    /// The joints that start bodies of their own: the swivel's and the wheel's.
    pub(super) fn joints(&self) -> Vec<&str> {
        match self {
            CasterChain::Swivel { swivel, wheel } => vec![&swivel.name, &wheel.name],
            _ => Vec::new(),
        }
    }
}

/// The URDF's joints by their child link, and the geometry of its zero position.
struct Tree<'a> {
    robot: &'a Robot,
    parent_joint: HashMap<&'a str, &'a Joint>,
    drive_joints: [&'a str; 2],
}

/// Finds the swivel caster of `spec.caster_link` (see the module's documentation); `root` is the
/// chassis' root link.
pub(super) fn find_chain<'a>(robot: &'a Robot, spec: &'a RobotSpec, root: &str) -> CasterChain<'a> {
    let tree = Tree {
        robot,
        parent_joint: robot
            .joints
            .iter()
            .map(|j| (j.child.link.as_str(), j))
            .collect(),
        drive_joints: [&spec.wheel_right_joint, &spec.wheel_left_joint],
    };
    let caster = spec.caster_link.as_str();
    if caster == root {
        return CasterChain::Welded;
    }
    let Some(chain) = tree.chain_through(caster) else {
        // On a drive wheel: the caster's own checks say what is wrong.
        return CasterChain::Welded;
    };
    if chain.is_empty() {
        return CasterChain::Welded;
    }
    if let [only] = chain.as_slice() {
        return CasterChain::NotASwivel(format!(
            "joint `{}` is the only movable joint of its chain, expected a swivel joint \
             (vertical axis) carrying a caster-wheel joint (horizontal axle)",
            only.name
        ));
    }
    let mut reasons = Vec::new();
    for pair in chain.windows(2).rev() {
        match tree.check_pair(pair[0], pair[1]) {
            Ok(()) => {
                return CasterChain::Swivel {
                    swivel: pair[0],
                    wheel: pair[1],
                };
            }
            Err(reason) => reasons.push(reason),
        }
    }
    // The lowest pair whose upper joint could be a swivel says most about what is wrong.
    let reason = reasons
        .iter()
        .find(|r| !r.starts_with(NOT_VERTICAL))
        .or(reasons.first())
        .cloned()
        .unwrap_or_default();
    CasterChain::NotASwivel(reason)
}

/// The start of the reason a swivel candidate's axis is not vertical.
const NOT_VERTICAL: &str = "swivel candidate";

impl<'a> Tree<'a> {
    /// The movable joints through `link`, top down: those above it up to the root, then those
    /// below it while exactly one is reached through fixed joints at each level. `None` if the
    /// way up meets a drive wheel's joint.
    fn chain_through(&self, link: &'a str) -> Option<Vec<&'a Joint>> {
        let mut above = Vec::new();
        let mut at = link;
        let mut seen = HashSet::new();
        while let Some(joint) = self.parent_joint.get(at) {
            if self.drive_joints.contains(&joint.name.as_str()) || !seen.insert(at) {
                return None;
            }
            if joint.joint_type != JointType::Fixed {
                above.push(*joint);
            }
            at = &joint.parent.link;
        }
        let mut chain: Vec<&Joint> = above.into_iter().rev().collect();
        let mut from = link;
        // A caster has a handful of joints; the bound guards against a deep chain below.
        while chain.len() < 8 {
            match self.movable_below(from).as_slice() {
                [one] => {
                    chain.push(one);
                    from = &one.child.link;
                }
                _ => break,
            }
        }
        Some(chain)
    }

    /// The movable joints (not the drive wheels') hanging from `link` or from the links fixed
    /// below it.
    fn movable_below(&self, link: &'a str) -> Vec<&'a Joint> {
        let mut found = Vec::new();
        let mut stack = vec![link];
        let mut seen = HashSet::new();
        while let Some(at) = stack.pop() {
            if !seen.insert(at) {
                continue;
            }
            for joint in self.robot.joints.iter().filter(|j| j.parent.link == at) {
                if self.drive_joints.contains(&joint.name.as_str()) {
                    continue;
                }
                if joint.joint_type == JointType::Fixed {
                    stack.push(&joint.child.link);
                } else {
                    found.push(joint);
                }
            }
        }
        found
    }

    /// The pose of `link`'s frame in the root's at the zero position (`None` for a non-finite
    /// origin, which the body merge reports).
    fn link_in_root(&self, link: &str) -> Option<Isometry3<f64>> {
        let mut pose_in_root = Isometry3::identity();
        let mut at = link;
        let mut steps = 0;
        while let Some(joint) = self.parent_joint.get(at) {
            pose_in_root = pose(&joint.origin)? * pose_in_root;
            at = &joint.parent.link;
            steps += 1;
            if steps > self.robot.joints.len() {
                return None;
            }
        }
        Some(pose_in_root)
    }

    /// The frame of `joint` (its child's frame) in the root's, and its axis there (unit).
    fn joint_in_root(&self, joint: &Joint) -> Result<(Isometry3<f64>, Vector3<f64>), String> {
        let frame = self
            .link_in_root(&joint.parent.link)
            .zip(pose(&joint.origin))
            .map(|(parent, origin)| parent * origin)
            .ok_or_else(|| format!("joint `{}` has a non-finite origin", joint.name))?;
        let axis = Vector3::from(joint.axis.xyz.0);
        if !(axis.norm() > 1e-9 && axis.iter().all(|v| v.is_finite())) {
            return Err(format!("joint `{}` has a zero axis", joint.name));
        }
        Ok((frame, frame.rotation * axis.normalize()))
    }

    /// Whether `swivel` carrying `wheel` is a swivel caster; what fails otherwise.
    fn check_pair(&self, swivel: &Joint, wheel: &Joint) -> Result<(), String> {
        for j in [swivel, wheel] {
            if !matches!(j.joint_type, JointType::Continuous | JointType::Revolute) {
                return Err(format!(
                    "joint `{}` is {:?}, expected continuous or revolute",
                    j.name, j.joint_type
                ));
            }
        }
        let (swivel_frame, up) = self.joint_in_root(swivel)?;
        let tilt = up.z.abs().clamp(0.0, 1.0).acos().to_degrees();
        if tilt > SWIVEL_TILT_LIMIT_DEG {
            return Err(format!(
                "{NOT_VERTICAL} `{}` turns about an axis {tilt:.1}° from vertical, expected at \
                 most {SWIVEL_TILT_LIMIT_DEG}°",
                swivel.name
            ));
        }
        let up = up * up.z.signum();
        let (wheel_frame, axle) = self.joint_in_root(wheel)?;
        let axle_tilt = axle.dot(&up).abs().clamp(0.0, 1.0).asin().to_degrees();
        if axle_tilt > AXLE_TILT_LIMIT_DEG {
            return Err(format!(
                "caster-wheel candidate `{}` turns about an axle {axle_tilt:.1}° out of the \
                 plane perpendicular to the swivel `{}`, expected at most \
                 {AXLE_TILT_LIMIT_DEG}°",
                wheel.name, swivel.name
            ));
        }
        let radius = round_collision_radius(self.robot, wheel).ok_or_else(|| {
            format!(
                "caster wheel `{}` has no collision sphere, or cylinder along its axle, to roll on",
                wheel.child.link
            )
        })?;
        let trail = trail_vector(&swivel_frame, &up, &wheel_frame, &axle, radius).norm();
        if trail.is_nan() || trail < MIN_TRAIL {
            return Err(format!(
                "the caster wheel of `{}` touches the ground {:.1} mm from the axis of the \
                 swivel `{}`, expected a trail of at least {:.0} mm (without it nothing turns \
                 the caster into line)",
                wheel.name,
                trail * 1e3,
                swivel.name,
                MIN_TRAIL * 1e3
            ));
        }
        Ok(())
    }
}

/// The radius of the first collision sphere, or cylinder along the joint's axle, of `wheel`'s
/// child link.
fn round_collision_radius(robot: &Robot, wheel: &Joint) -> Option<f64> {
    let link = robot.links.iter().find(|l| l.name == wheel.child.link)?;
    let axle = Vector3::from(wheel.axis.xyz.0).normalize();
    link.collision.iter().find_map(|c| match c.geometry {
        urdf_rs::Geometry::Sphere { radius } => Some(radius),
        urdf_rs::Geometry::Cylinder { radius, .. } => {
            let along = pose(&c.origin)?.rotation * Vector3::z();
            (along.cross(&axle).norm() < 1e-3).then_some(radius)
        }
        _ => None,
    })
}

/// The links whose collision shapes make a welded caster's contact: `link`'s own, or where it
/// has none (a frozen swivel caster named by its fork, a mount above one), those of the links
/// below it that are merged into its `body`.
pub(super) fn welded_contact_links<'a>(
    robot: &'a Robot,
    link: &'a str,
    body: &BodyModel,
) -> Vec<&'a str> {
    let has_shape = |l: &str| body.colliders.iter().any(|c| c.link == l);
    if has_shape(link) {
        return vec![link];
    }
    let mut below = Vec::new();
    let mut stack = vec![link];
    while let Some(at) = stack.pop() {
        if below.contains(&at) || !body.links.iter().any(|l| l == at) {
            continue;
        }
        below.push(at);
        stack.extend(
            (robot.joints.iter())
                .filter(|j| j.parent.link == at)
                .map(|j| j.child.link.as_str()),
        );
    }
    below
}
