//! URDF → [`RobotModel`], in steps: check the named joints and link, find the root, merge the
//! links into rigid bodies, then identify the two wheels and the caster.
//!
//! Links joined by `fixed` joints are merged into one rigid body (their masses and inertias
//! combined), as Drake and MuJoCo do; each wheel joint starts a body of its own. Movable joints
//! other than the two wheel joints are frozen in their zero position, with a warning.

use std::collections::{HashMap, HashSet};
use std::path::Path;

use nalgebra::{Isometry3, Unit, Vector3};

use super::error::{RobotError, UrdfProblem};
use super::links::{BodyBuilder, pose, rgba, wheel_size};
use super::{BodyModel, CHASSIS, CasterModel, RobotModel, RobotSpec, Side, WheelModel};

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
