//! URDF → [`RobotModel`], in steps: check the named joints and link, find the root, merge the
//! links into rigid bodies, then identify the two wheels and the caster.
//!
//! Links joined by `fixed` joints are merged into one rigid body (their masses and inertias
//! combined), as Drake and MuJoCo do; each wheel joint starts a body of its own, and so do a
//! swivel caster's two joints ([`super::caster_chain`]). Other movable joints are frozen in
//! their zero position, with a warning.

use std::collections::{HashMap, HashSet};
use std::path::Path;

use nalgebra::{Isometry3, Unit, Vector3};

use super::caster;
use super::caster_chain::{self, CasterChain};
use super::error::{RobotError, UrdfProblem};
use super::links::{BodyBuilder, Meshes, pose, rgba, wheel_size};
use super::resolve::MeshResolver;
use super::{BodyModel, CHASSIS, CasterModel, LinkFrame, RobotModel, RobotSpec, WheelModel};
use super::{names, xacro};
use crate::measurement::Side;

impl RobotModel {
    /// Reads the URDF of `spec` (its path already resolved) and identifies the wheels and caster.
    pub fn load(spec: &RobotSpec, urdf_path: &Path) -> Result<Self, RobotError> {
        let read_error = |message: String| RobotError {
            path: urdf_path.to_path_buf(),
            problem: UrdfProblem::Read(message),
        };
        let mut text =
            crate::input::read_document(urdf_path).map_err(|e| read_error(e.to_string()))?;
        if xacro::is_xacro(urdf_path, &text) {
            text = xacro::expand(urdf_path, &spec.xacro_args).map_err(read_error)?;
        }
        let depth = crate::input::xml_depth(&text);
        if depth > crate::input::MAX_XML_DEPTH {
            return Err(read_error(format!(
                "elements nested {depth} deep, expected at most {}",
                crate::input::MAX_XML_DEPTH
            )));
        }
        let robot = urdf_rs::read_from_string(&text)
            .map_err(|e| read_error(e.to_string().lines().next().unwrap_or("").to_string()))?;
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
        let spec = &names::matched_to(spec, robot);
        let reader = UrdfReader::new(
            robot,
            spec,
            Meshes::new(MeshResolver::new(urdf_path, &spec.package_dirs)),
        );
        reader.check_tree().map_err(error)?;
        reader.check_names().map_err(error)?;
        let root = reader.root().map_err(error)?;
        let mut warnings = Vec::new();
        let chain = caster_chain::find_chain(robot, spec, root);
        if let CasterChain::NotASwivel(reason) = &chain {
            warnings.push(format!(
                "caster `{}` is not simulated as a swivel caster: {reason}; its joints are frozen",
                spec.caster_link
            ));
        }
        let (bodies, frames, wheel_bodies) = reader
            .merge_bodies(root, &chain.joints(), &mut warnings)
            .map_err(error)?;
        let right = reader
            .wheel(Side::Right, &bodies, &wheel_bodies, root)
            .map_err(error)?;
        let left = reader
            .wheel(Side::Left, &bodies, &wheel_bodies, root)
            .map_err(error)?;
        check_wheel_pair(&right, &left).map_err(error)?;
        let caster = reader
            .caster(&bodies, &chain, &wheel_bodies)
            .map_err(error)?;

        let q_in_chassis = (right.centre_in_chassis + left.centre_in_chassis) / 2.0;
        let forward = left.drive_axis_in_chassis.cross(&Vector3::z());
        if forward.norm() < 1e-6 {
            return Err(error(UrdfProblem::VerticalAxles));
        }
        Ok(RobotModel {
            name: robot.name.clone(),
            urdf_path: urdf_path.to_path_buf(),
            bodies,
            frames,
            wheels: [right, left],
            caster,
            q_in_chassis,
            forward_in_chassis: Unit::new_normalize(forward),
            warnings,
        })
    }
}

/// Smallest mass of a rigid body (kg): lighter, it is taken for massless.
const MIN_BODY_MASS: f64 = 1e-6;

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
    if (right.radius - left.radius).abs() > 1e-9 * right.radius {
        return Err(UrdfProblem::UnequalWheels {
            right: right.radius,
            right_joint: right.joint.clone(),
            left: left.radius,
            left_joint: left.joint.clone(),
        });
    }
    Ok(())
}

/// A parsed URDF with its lookups by name.
struct UrdfReader<'a> {
    robot: &'a urdf_rs::Robot,
    spec: &'a RobotSpec,
    links: HashMap<&'a str, &'a urdf_rs::Link>,
    materials: HashMap<&'a str, [f32; 4]>,
    meshes: Meshes,
}

/// Wheel (or swivel caster) joint name → index of the body it starts.
type WheelBodies<'a> = HashMap<&'a str, usize>;

impl<'a> UrdfReader<'a> {
    fn new(robot: &'a urdf_rs::Robot, spec: &'a RobotSpec, meshes: Meshes) -> Self {
        UrdfReader {
            robot,
            spec,
            meshes,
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

    /// Unique link and joint names, every joint between known links, one parent per link.
    fn check_tree(&self) -> Result<(), UrdfProblem> {
        let mut seen = HashSet::new();
        for l in &self.robot.links {
            if !seen.insert(l.name.as_str()) {
                return Err(UrdfProblem::DuplicateName {
                    kind: "link",
                    name: l.name.clone(),
                });
            }
        }
        let mut seen = HashSet::new();
        let mut parents: HashMap<&str, Vec<String>> = HashMap::new();
        for j in &self.robot.joints {
            if !seen.insert(j.name.as_str()) {
                return Err(UrdfProblem::DuplicateName {
                    kind: "joint",
                    name: j.name.clone(),
                });
            }
            for link in [&j.parent.link, &j.child.link] {
                if !self.links.contains_key(link.as_str()) {
                    return Err(UrdfProblem::UnknownLink(link.clone()));
                }
            }
            parents
                .entry(j.child.link.as_str())
                .or_default()
                .push(j.name.clone());
            if j.parent.link == j.child.link {
                return Err(UrdfProblem::NotATree {
                    link: j.child.link.clone(),
                    joints: vec![j.name.clone()],
                });
            }
        }
        if let Some((link, joints)) = parents.into_iter().find(|(_, j)| j.len() > 1) {
            return Err(UrdfProblem::NotATree {
                link: link.to_string(),
                joints,
            });
        }
        Ok(())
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

    /// Walks the tree from the root, merging links joined by non-wheel joints into one body;
    /// `caster_joints` (a swivel caster's) start bodies of their own too.
    fn merge_bodies(
        &self,
        root: &'a str,
        caster_joints: &[&str],
        warnings: &mut Vec<String>,
    ) -> Result<(Vec<BodyModel>, Vec<LinkFrame>, WheelBodies<'a>), UrdfProblem> {
        struct Pending<'a> {
            link: &'a str,
            /// The parent link, the joint to it and that joint's axis.
            parent: Option<(&'a str, &'a str, Vector3<f64>)>,
            body: usize,
            pose_in_body: Isometry3<f64>,
        }
        let spec = self.spec;
        let mut bodies: Vec<BodyBuilder> = vec![BodyBuilder::new(root, Isometry3::identity())];
        let mut stack = vec![Pending {
            link: root,
            parent: None,
            body: CHASSIS,
            pose_in_body: Isometry3::identity(),
        }];
        let mut wheel_bodies = WheelBodies::new();
        let mut frames = Vec::new();
        let mut visited = HashSet::new();
        while let Some(p) = stack.pop() {
            // A tree (checked) has no loop; this guards the walk all the same.
            if !visited.insert(p.link) {
                return Err(UrdfProblem::NotATree {
                    link: p.link.to_string(),
                    joints: Vec::new(),
                });
            }
            let link = self
                .links
                .get(p.link)
                .ok_or_else(|| UrdfProblem::UnknownLink(p.link.to_string()))?;
            frames.push(LinkFrame {
                link: p.link.to_string(),
                parent: p.parent.map(|(l, j, _)| (l.to_string(), j.to_string())),
                axis: p.parent.map_or_else(Vector3::zeros, |(_, _, axis)| axis),
                body: p.body,
                pose_in_body: p.pose_in_body,
            });
            bodies[p.body].add_link(
                link,
                &p.pose_in_body,
                &self.materials,
                &self.meshes,
                warnings,
            )?;
            for joint in self.robot.joints.iter().filter(|j| j.parent.link == p.link) {
                let origin = pose(&joint.origin).ok_or_else(|| {
                    UrdfProblem::unphysical_origin(&format!("joint `{}`", joint.name))
                })?;
                let is_wheel = joint.name == spec.wheel_right_joint
                    || joint.name == spec.wheel_left_joint
                    || caster_joints.contains(&joint.name.as_str());
                if is_wheel {
                    let pose_in_chassis =
                        bodies[p.body].model.pose_in_chassis * p.pose_in_body * origin;
                    bodies.push(BodyBuilder::new(&joint.child.link, pose_in_chassis));
                    let index = bodies.len() - 1;
                    wheel_bodies.insert(joint.name.as_str(), index);
                    stack.push(Pending {
                        link: &joint.child.link,
                        parent: Some((p.link, &joint.name, Vector3::from(joint.axis.xyz.0))),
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
                        parent: Some((p.link, &joint.name, Vector3::zeros())),
                        body: p.body,
                        pose_in_body: p.pose_in_body * origin,
                    });
                }
            }
        }
        let bodies: Vec<BodyModel> = bodies.into_iter().map(BodyBuilder::finish).collect();
        // Rapier computes in f32: a mass it would round to 0 is no mass.
        if let Some(b) = bodies
            .iter()
            .find(|b| b.mass.is_nan() || b.mass < MIN_BODY_MASS)
        {
            return Err(UrdfProblem::Massless {
                body: b.name.clone(),
                links: b.links.clone(),
            });
        }
        Ok((bodies, frames, wheel_bodies))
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
        let peak_torque = self.spec.motor_peak_torque.unwrap_or(joint.limit.effort);
        let max_speed = self
            .spec
            .motor_no_load_speed
            .unwrap_or(joint.limit.velocity);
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

    /// The caster: a swivel caster's wheel, or the lowest point of its link's colliders (or of
    /// the links fixed or frozen below it, where it has none).
    fn caster(
        &self,
        bodies: &[BodyModel],
        chain: &CasterChain,
        joint_bodies: &WheelBodies,
    ) -> Result<CasterModel, UrdfProblem> {
        if let CasterChain::Swivel { swivel, wheel } = chain {
            let (swivel, contact) =
                caster::swivel_model(swivel, wheel, bodies, joint_bodies, self.spec)?;
            return Ok(CasterModel {
                link: swivel.wheel_link.clone(),
                body: swivel.wheel_body,
                contact_in_chassis: contact,
                swivel: Some(swivel),
            });
        }
        let link = &self.spec.caster_link;
        let is_wheel_link = self.robot.joints.iter().any(|j| {
            (j.name == self.spec.wheel_right_joint || j.name == self.spec.wheel_left_joint)
                && &j.child.link == link
        });
        let body = bodies
            .iter()
            .position(|b| b.links.iter().any(|l| l == link))
            .ok_or_else(|| UrdfProblem::CasterNotConnected(link.clone()))?;
        let on_a_wheel = self
            .robot
            .joints
            .iter()
            .filter(|j| {
                j.name == self.spec.wheel_right_joint || j.name == self.spec.wheel_left_joint
            })
            .any(|j| bodies[body].links.contains(&j.child.link));
        if is_wheel_link || on_a_wheel || bodies[CHASSIS].name == *link {
            return Err(UrdfProblem::CasterIsNotACaster(link.clone()));
        }
        let links = caster_chain::welded_contact_links(self.robot, link, &bodies[body]);
        let mut lowest: Option<(Vector3<f64>, &str)> = None;
        for c in (bodies[body].colliders.iter()).filter(|c| links.contains(&c.link.as_str())) {
            let pose_in_chassis = bodies[body].pose_in_chassis * c.pose;
            let z = c.shape.lowest_z(&pose_in_chassis);
            let xy = pose_in_chassis.translation.vector;
            if lowest.is_none_or(|(p, _)| z < p.z) {
                lowest = Some((Vector3::new(xy.x, xy.y, z), &c.link));
            }
        }
        let (contact, touching) = lowest.ok_or_else(|| UrdfProblem::NoCasterShape(link.clone()))?;
        Ok(CasterModel {
            link: touching.to_string(),
            body,
            contact_in_chassis: contact,
            swivel: None,
        })
    }
}
