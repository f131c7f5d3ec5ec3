//! The robot as its URDF's link tree: one entity per link, named as the URDF names it and
//! nested as its joints nest (`world/robot/base_footprint/base_link/wheel_left_link`), so that
//! the Rerun tree reads like the robot's TF tree. A link fixed to its parent (on the same
//! rigid body) carries a static transform; a link across a moving joint (a wheel, a swivel
//! caster's fork and wheel) carries its pose against its parent at every sample, and the root
//! link its pose in the world. Visuals hang under the link they belong to.
//!
//! Rerun's own URDF loader (in its viewer and `log_file_from_path`) is not used: it reads the
//! meshes itself, past the checks and the package folders the robot was loaded with
//! ([`crate::robot`]), and would need the moving joints' transforms from us all the same.

use nalgebra::Isometry3;
use rerun::{EntityPath, EntityPathPart, RecordingStream};

use super::static_scene::{color, log_visual, p3, quat};
use crate::robot::RobotModel;

/// The entity of the chassis: its root link's, `world/robot/ROOT`.
pub(super) fn chassis_entity(model: &RobotModel) -> EntityPath {
    robot_entity().join(&part(&model.frames[0].link))
}

fn robot_entity() -> EntityPath {
    EntityPath::from(vec![
        EntityPathPart::new("world"),
        EntityPathPart::new("robot"),
    ])
}

/// A one-part path, `name` as it is (no parsing, no escapes needed).
fn part(name: &str) -> EntityPath {
    EntityPath::from(vec![EntityPathPart::new(name)])
}

/// The entity tree of a robot's links.
pub(super) struct LinkTree {
    /// The entity of each rigid body (its first link's).
    pub body_entities: Vec<EntityPath>,
    /// Per body: the body and the pose in it of the parent link it hangs from (`None` for the
    /// chassis, which hangs from the world).
    mounts: Vec<Option<(usize, Isometry3<f64>)>>,
}

impl LinkTree {
    /// Logs the link entities' static transforms and the visuals.
    pub(super) fn log(stream: &RecordingStream, model: &RobotModel) -> anyhow::Result<Self> {
        let parents = model.frame_parents();
        let mut entities: Vec<EntityPath> = Vec::with_capacity(model.frames.len());
        for (i, frame) in model.frames.iter().enumerate() {
            let parent = parents[i].map_or_else(robot_entity, |p| entities[p].clone());
            entities.push(parent.join(&part(&frame.link)));
        }
        let mut body_entities = vec![EntityPath::root(); model.bodies.len()];
        let mut mounts = vec![None; model.bodies.len()];
        for (i, frame) in model.frames.iter().enumerate() {
            let parent = parents[i].map(|p| &model.frames[p]);
            match parent {
                Some(p) if p.body == frame.body => {
                    // Fixed to its parent: where it sits on their body, once.
                    let pose = p.pose_in_body.inverse() * frame.pose_in_body;
                    stream.log_static(
                        entities[i].clone(),
                        &rerun::Transform3D::from_translation_rotation(
                            p3(&pose.translation.vector),
                            quat(&pose.rotation),
                        ),
                    )?;
                }
                _ => {
                    body_entities[frame.body] = entities[i].clone();
                    mounts[frame.body] = parent.map(|p| (p.body, p.pose_in_body));
                }
            }
        }
        for body in &model.bodies {
            for (k, visual) in body.visuals.iter().enumerate() {
                let Some(f) = model.frames.iter().position(|f| f.link == visual.link) else {
                    continue;
                };
                log_visual(
                    stream,
                    &entities[f].join(&part(&format!("visual_{k}"))),
                    &visual.geometry,
                    &(model.frames[f].pose_in_body.inverse() * visual.pose),
                    color(visual.rgba),
                )?;
            }
        }
        Ok(LinkTree {
            body_entities,
            mounts,
        })
    }

    /// The pose of body `b`'s entity against its parent entity, given the bodies' world poses.
    pub(super) fn body_pose(&self, b: usize, body_poses: &[Isometry3<f64>]) -> Isometry3<f64> {
        match self.mounts[b] {
            None => body_poses[b],
            Some((parent, mount)) => (body_poses[parent] * mount).inverse() * body_poses[b],
        }
    }
}
