//! A swivel caster in the Rapier world ([`crate::robot::SwivelCasterModel`]): the fork on a
//! revolute joint about the swivel axis, the caster wheel on a revolute joint in the fork, the
//! losses (swivel damping and friction, the wheel's axle losses and rolling resistance) as joint
//! motors, and the caster's bodies kept from touching the rest of the robot. A welded caster (a
//! ball, a skid) needs none of this: it is one of the chassis' colliders.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rapier3d::prelude::*;

use super::convert::{to_pose, to_vec3};
use super::world::World;
use crate::initial::InitialState;
use crate::robot::{CHASSIS, RobotModel, WheelShape};

/// The motor gain that turns a joint's Coulomb friction into a velocity constraint
/// (N·m·s/rad): its compliance 1/(D dt) is far below the inverse inertia about a caster's
/// joints (≈ 1e4 /kg·m² for a 5 cm wheel), so the motor holds the joint still up to its
/// friction torque and then slips at it, implicitly: it stops a turning joint but never
/// reverses it.
const STICTION_GAIN: f32 = 1.0e4;

/// The collision group of the caster's bodies, and of the rest of the robot: neither touches
/// the other (the wheels' joints disable the contacts of the pairs they join; the caster wheel
/// and the chassis are not joined).
const CASTER_GROUP: Group = Group::GROUP_31;
const ROBOT_GROUP: Group = Group::GROUP_32;

/// What the world keeps of a swivel caster.
pub(super) struct CasterHandles {
    /// The fork's body.
    fork: RigidBodyHandle,
    /// The wheel's collider (its load sets the rolling resistance).
    collider: ColliderHandle,
    /// The motor-only joint that carries the wheel's axle friction and rolling resistance.
    wheel_losses: Option<ImpulseJointHandle>,
    /// c_rr, r (m) and the axle's Coulomb friction (N·m).
    rolling_resistance: f64,
    radius: f64,
    axle_friction: f64,
    /// The swivel axis and the trail at the zero position, and the fork's rotation there, all
    /// in the chassis frame: what the swivel angle is measured from.
    axis: Vec3,
    trail: Vec3,
    fork_at_zero: Rotation,
}

/// The pose of body `index` in the chassis frame at the start: a swivel caster's fork and wheel
/// turned to the swivel angle at which they roll without side slip under the initial (v, ω)
/// ([`RobotModel::swivel_steady_angle`]), every other body at its URDF pose.
pub(super) fn initial_pose_in_chassis(
    model: &RobotModel,
    index: usize,
    init: &InitialState,
) -> Isometry3<f64> {
    let pose = model.bodies[index].pose_in_chassis;
    let Some(swivel) = model.caster.swivel.as_ref() else {
        return pose;
    };
    if index != swivel.fork_body && index != swivel.wheel_body {
        return pose;
    }
    let angle = model
        .swivel_steady_angle(init.v, 0.0, init.omega)
        .unwrap_or(0.0);
    let about_axis = Translation3::from(swivel.swivel_point_in_chassis)
        * UnitQuaternion::from_axis_angle(&swivel.swivel_axis_in_chassis, angle)
        * Translation3::from(-swivel.swivel_point_in_chassis);
    about_axis * pose
}

/// The spin (world, rad/s) that starts body `index` rolling without slip if it is the caster
/// wheel, placed at `pose` (world) with its centre moving at `centre_velocity`: γ̇ = u_c / r
/// about its axle a, u_c the centre's speed along its heading a × ẑ. Zero for other bodies.
pub(super) fn initial_spin(
    model: &RobotModel,
    index: usize,
    pose: &Isometry3<f64>,
    centre_velocity: &Vector3<f64>,
) -> Vector3<f64> {
    match model.caster.swivel.as_ref() {
        Some(swivel) if swivel.wheel_body == index => {
            let axle = pose.rotation * swivel.wheel_axis_in_body.into_inner();
            let heading = axle.cross(&Vector3::z());
            axle * (centre_velocity.dot(&heading) / swivel.wheel_radius)
        }
        _ => Vector3::zeros(),
    }
}

/// The caster wheel's collider if body `index` is it: a ball of its radius, or its cylinder
/// along the axle (as `robot.wheel_shape` has the drive wheels), centred on the wheel's centre,
/// with the surface's μ (friction factor 1: it rolls, unlike the welded caster whose factor is
/// `robot.caster_friction`).
pub(super) fn wheel_collider(
    model: &RobotModel,
    index: usize,
    shape: WheelShape,
) -> Option<ColliderBuilder> {
    let swivel = model.caster.swivel.as_ref()?;
    if swivel.wheel_body != index {
        return None;
    }
    let collider = match shape {
        WheelShape::Ball => ColliderBuilder::ball(swivel.wheel_radius as f32),
        WheelShape::Cylinder => {
            let rot = UnitQuaternion::rotation_between(&Vector3::y(), &swivel.wheel_axis_in_body)
                .unwrap_or_else(|| {
                    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
                });
            ColliderBuilder::cylinder(
                (swivel.wheel_width / 2.0) as f32,
                swivel.wheel_radius as f32,
            )
            .position(to_pose(&Isometry3::from_parts(
                Translation3::identity(),
                rot,
            )))
        }
    };
    Some(
        collider
            .density(0.0)
            .friction(1.0)
            .friction_combine_rule(CoefficientCombineRule::Multiply)
            .restitution(0.0),
    )
}

/// A revolute joint about `axis1` (in body 1's frame, through `anchor1`) and `axis2` (body 2's,
/// through its origin), with viscous `damping` (N·m·s/rad) as a motor towards zero speed.
fn revolute(
    anchor1: &Vector3<f64>,
    axis1: &Vector3<f64>,
    axis2: &Vector3<f64>,
    damping: f64,
) -> GenericJoint {
    let mut builder = RevoluteJointBuilder::new(to_vec3(axis1))
        .local_anchor1(to_vec3(anchor1))
        .local_anchor2(Vec3::ZERO)
        .contacts_enabled(false);
    // A motor of zero gain would be a rigid velocity constraint: only a damping gets one.
    if damping > 0.0 {
        builder = builder
            .motor_model(MotorModel::ForceBased)
            .motor_velocity(0.0, damping as f32);
    }
    let mut joint = builder.build();
    joint.data.set_local_axis2(to_vec3(axis2));
    joint.into()
}

/// A joint that only brakes the rotation about the same axes as [`revolute`]'s: Coulomb
/// friction up to `friction` (N·m), which the revolute joint beside it keeps aligned.
fn friction_joint(
    anchor1: &Vector3<f64>,
    axis1: &Vector3<f64>,
    axis2: &Vector3<f64>,
    friction: f64,
) -> GenericJoint {
    GenericJointBuilder::new(JointAxesMask::empty())
        .local_axis1(to_vec3(axis1))
        .local_axis2(to_vec3(axis2))
        .local_anchor1(to_vec3(anchor1))
        .local_anchor2(Vec3::ZERO)
        .motor_model(JointAxis::AngX, MotorModel::ForceBased)
        .motor_velocity(JointAxis::AngX, 0.0, STICTION_GAIN)
        .motor_max_force(JointAxis::AngX, friction as f32)
        .contacts_enabled(false)
        .build()
}

/// The swivel caster's joints (swivel: chassis–fork; wheel: fork–wheel) with their losses, and
/// its bodies kept off the rest of the robot; `None` without a swivel caster.
pub(super) fn insert_swivel_caster(
    physics: &mut PhysicsWorld,
    model: &RobotModel,
    bodies: &[RigidBodyHandle],
) -> Option<CasterHandles> {
    let swivel = model.caster.swivel.as_ref()?;
    let (chassis, fork, wheel) = (
        bodies[CHASSIS],
        bodies[swivel.fork_body],
        bodies[swivel.wheel_body],
    );
    let in_chassis = model.bodies[CHASSIS].pose_in_chassis.inverse();
    let swivel_anchor = (in_chassis * Point3::from(swivel.swivel_point_in_chassis)).coords;
    let swivel_axis = in_chassis.rotation * swivel.swivel_axis_in_chassis.into_inner();
    let fork_axis = swivel.swivel_axis_in_fork.into_inner();
    physics.insert_impulse_joint(
        chassis,
        fork,
        revolute(
            &swivel_anchor,
            &swivel_axis,
            &fork_axis,
            swivel.swivel_damping,
        ),
    );
    if swivel.swivel_friction > 0.0 {
        physics.insert_impulse_joint(
            chassis,
            fork,
            friction_joint(
                &swivel_anchor,
                &swivel_axis,
                &fork_axis,
                swivel.swivel_friction,
            ),
        );
    }
    let (axle_in_fork, axle_in_wheel) = (
        swivel.wheel_axis_in_fork.into_inner(),
        swivel.wheel_axis_in_body.into_inner(),
    );
    physics.insert_impulse_joint(
        fork,
        wheel,
        revolute(
            &swivel.wheel_centre_in_fork,
            &axle_in_fork,
            &axle_in_wheel,
            swivel.wheel_damping,
        ),
    );
    let has_losses = swivel.rolling_resistance > 0.0 || swivel.wheel_friction > 0.0;
    let wheel_losses = has_losses.then(|| {
        physics.insert_impulse_joint(
            fork,
            wheel,
            friction_joint(
                &swivel.wheel_centre_in_fork,
                &axle_in_fork,
                &axle_in_wheel,
                swivel.wheel_friction,
            ),
        )
    });
    keep_off_the_robot(physics, bodies, &[fork, wheel]);
    let collider = *physics.bodies[wheel].colliders().first()?;
    Some(CasterHandles {
        fork,
        collider,
        wheel_losses,
        rolling_resistance: swivel.rolling_resistance,
        radius: swivel.wheel_radius,
        axle_friction: swivel.wheel_friction,
        axis: to_vec3(&swivel.swivel_axis_in_chassis),
        trail: to_vec3(&swivel.trail_in_chassis),
        fork_at_zero: to_pose(&model.bodies[swivel.fork_body].pose_in_chassis).rotation,
    })
}

/// The caster's colliders touch the ground (and anything else) but not the robot's other
/// bodies, nor they the caster.
fn keep_off_the_robot(
    physics: &mut PhysicsWorld,
    bodies: &[RigidBodyHandle],
    caster: &[RigidBodyHandle],
) {
    for body in bodies {
        let groups = if caster.contains(body) {
            InteractionGroups::new(
                CASTER_GROUP,
                Group::ALL ^ ROBOT_GROUP,
                InteractionTestMode::And,
            )
        } else {
            InteractionGroups::new(
                ROBOT_GROUP,
                Group::ALL ^ CASTER_GROUP,
                InteractionTestMode::And,
            )
        };
        let colliders: Vec<ColliderHandle> = physics.bodies[*body].colliders().to_vec();
        for c in colliders {
            physics.colliders[c].set_collision_groups(groups);
        }
    }
}

impl World {
    /// The swivel caster wheel's losses for this step: its axle friction plus the rolling
    /// resistance c_rr N r (N the wheel's load of the last step, r its radius), a torque
    /// against the wheel's spin that the ground balances with a drag c_rr N at the contact.
    pub(super) fn update_caster_losses(&mut self) {
        let Some(caster) = &self.caster else { return };
        let Some(joint) = caster.wheel_losses else {
            return;
        };
        let force = self.ground_contact_force(caster.collider).0;
        // On a relief, along the ground's normal under the caster wheel (z on flat ground).
        let centre = self.physics.colliders[caster.collider].translation();
        let normal = self.along_normal(force, self.ground_normal_under(centre));
        let normal = (normal as f64).max(0.0);
        let torque = caster.axle_friction + caster.rolling_resistance * normal * caster.radius;
        if let Some(joint) = self.physics.impulse_joints.get_mut(joint, false) {
            joint
                .data
                .set_motor_max_force(JointAxis::AngX, torque as f32);
        }
    }

    /// The swivel angle ψ (rad, in (−π, π]): the fork's turn about the swivel axis (up) from
    /// its zero position, relative to the chassis. NaN without a swivel caster.
    pub(super) fn swivel_angle(&self) -> f64 {
        let Some(caster) = &self.caster else {
            return f64::NAN;
        };
        let bodies = &self.physics.bodies;
        let in_chassis = bodies[self.chassis].rotation().inverse() * bodies[caster.fork].rotation();
        // The trail turned with the fork, against the trail at zero: ψ about the axis.
        let turned = in_chassis * caster.fork_at_zero.inverse() * caster.trail;
        let sin = caster.axis.dot(caster.trail.cross(turned));
        let cos = caster.trail.dot(turned);
        (sin as f64).atan2(cos as f64)
    }
}
