//! Building the Rapier world of a robot: the ground, the bodies at their initial state, their
//! colliders, and the wheel joints.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rapier3d::prelude::*;

use super::convert::{to_pose, to_vec3};
use crate::ground::Ground;
use crate::initial::{InitialSlip, InitialState};
use crate::robot::{CHASSIS, RobotModel, RobotSpec, Shape, WheelModel, WheelShape};

/// A Rapier collider for a URDF primitive at `pose` (body frame).
pub(super) fn collider_for(shape: &Shape, pose: &Isometry3<f64>) -> ColliderBuilder {
    // URDF cylinders and capsules run along z; Rapier's along y: turn y onto z.
    let y_to_z = Isometry3::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2);
    match *shape {
        Shape::Box { half_extents } => ColliderBuilder::cuboid(
            half_extents.x as f32,
            half_extents.y as f32,
            half_extents.z as f32,
        )
        .position(to_pose(pose)),
        Shape::Sphere { radius } => ColliderBuilder::ball(radius as f32).position(to_pose(pose)),
        Shape::Cylinder {
            radius,
            half_length,
        } => ColliderBuilder::cylinder(half_length as f32, radius as f32)
            .position(to_pose(&(pose * y_to_z))),
        Shape::Capsule {
            radius,
            half_length,
        } => ColliderBuilder::capsule_y(half_length as f32, radius as f32)
            .position(to_pose(&(pose * y_to_z))),
        Shape::ConvexHull { ref points } => {
            let points: Vec<Vec3> = points.iter().map(to_vec3).collect();
            // The robot model only keeps hulls parry could build (`robot::links`).
            ColliderBuilder::convex_hull(&points)
                .unwrap_or_else(|| ColliderBuilder::ball(1e-3))
                .position(to_pose(pose))
        }
    }
}

/// A wheel's contact shape: a ball of its radius, or its cylinder along the spin axis, centred
/// on the wheel centre (the body origin).
pub(super) fn wheel_collider(w: &WheelModel, shape: WheelShape) -> ColliderBuilder {
    match shape {
        WheelShape::Ball => ColliderBuilder::ball(w.radius as f32),
        WheelShape::Cylinder => {
            let axis = w.drive_axis_in_body.into_inner();
            let rot = UnitQuaternion::rotation_between(&Vector3::y(), &axis).unwrap_or_else(|| {
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
            });
            ColliderBuilder::cylinder((w.width / 2.0) as f32, w.radius as f32).position(to_pose(
                &Isometry3::from_parts(Translation3::identity(), rot),
            ))
        }
    }
}

/// The colliders of each kind that [`World::new`] inserted.
pub(super) struct RobotColliders {
    pub(super) wheels: [ColliderHandle; 2],
    pub(super) caster: Vec<ColliderHandle>,
}

/// The ground: one fixed cuboid with its top face at z = 0, or the relief's height field.
///
/// NOTE: friction patches are not separate colliders: a ball rolling over the seam between two
/// coplanar cuboids meets the neighbour's edge (measured: 600 N spikes on the caster and wheel
/// spin-up at the seams). Instead the contact hook gives each contact the μ of the map at its
/// point. Pair μ = surface μ × body factor (Multiply on both sides).
///
/// The hook is switched by the robot's colliders (a pair is hooked if either collider is), so
/// that each robot of a batch switches its own contacts (`World::update_contact_hook`); the
/// ground of one robot with a friction map is hooked too, so that other bodies on it get the
/// map's μ. A batch's robots share one ground, a slab of half side `batch_half_size` (m) under
/// all of them, whose own colliders give it no μ but its robots'.
pub(super) fn insert_ground(
    physics: &mut PhysicsWorld,
    ground: &Ground,
    batch_half_size: Option<f64>,
) -> ColliderHandle {
    let placed = ground.terrain().ground_shape();
    let mut shape = placed.shape;
    if let Some(h) = batch_half_size {
        let depth = shape.as_cuboid().map_or(0.5, |c| c.half_extents.z);
        shape = SharedShape::cuboid(h as f32, h as f32, depth);
    }
    let friction = ground.friction();
    let collider = ColliderBuilder::new(shape)
        .translation(Vec3::new(0.0, 0.0, placed.centre_z as f32))
        .rotation(Vec3::new(placed.rotation_x as f32, 0.0, 0.0))
        .friction(friction.base.mu_static as f32)
        .friction_combine_rule(CoefficientCombineRule::Multiply)
        .restitution(0.0);
    let collider = match batch_half_size {
        None if !friction.is_uniform_coulomb() => {
            collider.active_hooks(ActiveHooks::MODIFY_SOLVER_CONTACTS)
        }
        _ => collider,
    };
    physics.insert_collider(collider, None)
}

/// The robot's rigid bodies at the initial state: Q at (x, y, q_height) with yaw θ, moving at
/// (v, ω) and sideways at the slip's lateral velocity, the wheels spinning at (u_i + s_x,i)/R
/// (rolling without slip for rigid tyres). Mass properties come from the URDF inertials.
pub(super) fn insert_bodies(
    physics: &mut PhysicsWorld,
    model: &RobotModel,
    init: &InitialState,
    slip: &InitialSlip,
    ground: &Ground,
    origin: [f64; 2],
) -> Vec<RigidBodyHandle> {
    let yaw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), init.theta);
    let (q_world, yaw, up) = match on_relief(model, init, ground, origin, yaw) {
        Some(placed) => placed,
        None => (
            Vector3::new(init.x, init.y, model.q_height()),
            yaw,
            Vector3::z(),
        ),
    };
    let chassis_pose =
        Isometry3::from_parts(Translation3::from(q_world - yaw * model.q_in_chassis), yaw);
    let forward_world = yaw * model.forward_in_chassis.into_inner();
    let omega_world = up * init.omega;
    let lateral_world = up.cross(&forward_world);
    let point_velocity = |p: Vector3<f64>| {
        forward_world * init.v + lateral_world * slip.lateral + omega_world.cross(&(p - q_world))
    };

    let mut handles = Vec::new();
    for (index, body) in model.bodies.iter().enumerate() {
        let pose = chassis_pose * super::caster::initial_pose_in_chassis(model, index, init);
        let com_world = pose * Point3::from(body.com);
        let mut angvel = omega_world;
        let is_wheel = model.wheels.iter().any(|w| w.body == index);
        if let Some(side) = model.wheels.iter().position(|w| w.body == index) {
            // γ̇ = (u_i + s_x,i) / R.
            let w = &model.wheels[side];
            let centre = pose.translation.vector;
            let u = point_velocity(centre).dot(&forward_world) + slip.wheel[side];
            angvel +=
                (chassis_pose.rotation * w.drive_axis_in_chassis.into_inner()) * (u / w.radius);
        }
        let centre_velocity = point_velocity(pose.translation.vector);
        angvel += super::caster::initial_spin(model, index, &pose, &centre_velocity);
        let i = &body.inertia;
        let inertia = Mat3::from_cols_array(&[
            i[(0, 0)] as f32,
            i[(1, 0)] as f32,
            i[(2, 0)] as f32,
            i[(0, 1)] as f32,
            i[(1, 1)] as f32,
            i[(2, 1)] as f32,
            i[(0, 2)] as f32,
            i[(1, 2)] as f32,
            i[(2, 2)] as f32,
        ]);
        let mass_props =
            MassProperties::with_inertia_matrix(to_vec3(&body.com), body.mass as f32, inertia);
        handles.push(
            physics.insert_body(
                RigidBodyBuilder::dynamic()
                    .pose(to_pose(&pose))
                    .additional_mass_properties(mass_props)
                    .linvel(to_vec3(&point_velocity(com_world.coords)))
                    .angvel(to_vec3(&angvel))
                    // Rapier caps a body's rotation at π/4 per step (785 rad/s at 1 ms) unless
                    // told otherwise: a spinning wheel is round, and may spin faster.
                    .allow_fast_rotation(is_wheel)
                    .can_sleep(false),
            ),
        );
    }
    handles
}

/// The start on a relief: Q, the chassis' orientation (the yaw `yaw` turned so that its up
/// is the normal of the plane through the ground under the two wheels' contacts and the
/// caster's, each contact touching) and that normal; `None` on the plane. `origin` (m) is
/// where the scene's origin lies in the world.
fn on_relief(
    model: &RobotModel,
    init: &InitialState,
    ground: &Ground,
    origin: [f64; 2],
    yaw: UnitQuaternion<f64>,
) -> Option<(Vector3<f64>, UnitQuaternion<f64>, Vector3<f64>)> {
    let terrain = ground.terrain();
    if terrain.is_plane() {
        return None;
    }
    let q_scene = Vector3::new(init.x - origin[0], init.y - origin[1], 0.0);
    let ground_at = |p: Vector3<f64>| {
        let at = q_scene + yaw * (p - model.q_in_chassis);
        let h = terrain.under(at.x, at.y).map_or(0.0, |g| g.height);
        Vector3::new(at.x, at.y, h)
    };
    let contact =
        |i: usize| model.wheels[i].centre_in_chassis - Vector3::z() * model.wheels[i].radius;
    let [right, left, caster] =
        [contact(0), contact(1), model.caster.contact_in_chassis].map(ground_at);
    let mut up = (left - right).cross(&(caster - right));
    if up.z < 0.0 {
        up = -up;
    }
    let up = up.try_normalize(1e-12).unwrap_or_else(Vector3::z);
    let tilt = UnitQuaternion::rotation_between(&Vector3::z(), &up).unwrap_or_default();
    // Q stands q_height over the plane along its normal, at the start's (x, y): over the
    // plane's point p with p_xy = (x, y) − q_height n_xy.
    let (px, py) = (
        q_scene.x - up.x * model.q_height(),
        q_scene.y - up.y * model.q_height(),
    );
    let on_plane = right.z + (up.x * (right.x - px) + up.y * (right.y - py)) / up.z;
    let q = Vector3::new(init.x, init.y, on_plane + up.z * model.q_height());
    Some((q, tilt * yaw, up))
}

/// Colliders: the wheels' contact shapes (friction factor 1, a swivel caster's wheel too), and
/// the URDF collision shapes of the other bodies (a welded caster's with `caster_friction`).
/// Mass comes from the URDF inertials, so colliders carry no density.
pub(super) fn insert_colliders(
    physics: &mut PhysicsWorld,
    model: &RobotModel,
    robot: &RobotSpec,
    bodies: &[RigidBodyHandle],
) -> RobotColliders {
    let mut wheels = [None, None];
    let mut caster = Vec::new();
    for (index, body) in model.bodies.iter().enumerate() {
        if let Some(side) = model.wheels.iter().position(|w| w.body == index) {
            let handle = physics.insert_collider(
                wheel_collider(&model.wheels[side], robot.wheel_shape)
                    .density(0.0)
                    .friction(1.0)
                    .friction_combine_rule(CoefficientCombineRule::Multiply)
                    .restitution(0.0),
                Some(bodies[index]),
            );
            wheels[side] = Some(handle);
            continue;
        }
        if let Some(collider) = super::caster::wheel_collider(model, index, robot.wheel_shape) {
            caster.push(physics.insert_collider(collider, Some(bodies[index])));
            continue;
        }
        for c in &body.colliders {
            let is_caster = c.link == model.caster.link;
            let friction = if is_caster {
                robot.caster_friction as f32
            } else {
                1.0
            };
            let handle = physics.insert_collider(
                collider_for(&c.shape, &c.pose)
                    .density(0.0)
                    .friction(friction)
                    .friction_combine_rule(CoefficientCombineRule::Multiply)
                    .restitution(0.0),
                Some(bodies[index]),
            );
            if is_caster {
                caster.push(handle);
            }
        }
    }
    RobotColliders {
        wheels: wheels.map(|w| w.expect("every wheel body gets a collider")),
        caster,
    }
}

/// Spring and damper (N/m, N·s/m) of a wheel's lateral compliance under normal load `normal`:
/// k = stiffness per load × N, critically damped on the wheel mass `mass`. A floor of 1 N keeps
/// an unloaded wheel on its axle.
pub(super) fn lateral_spring(per_load: f64, normal: f64, mass: f64) -> (f64, f64) {
    let k = per_load * normal.max(1.0);
    (k, 2.0 * (k * mass).sqrt())
}

/// Wheel joints, no contacts between wheel and chassis: revolute about the spin axis; with a
/// lateral stiffness, the wheel may also slide along its axle on a spring (a compliant tyre).
pub(super) fn insert_wheel_joints(
    physics: &mut PhysicsWorld,
    model: &RobotModel,
    bodies: &[RigidBodyHandle],
    lateral_stiffness_per_load: f64,
    normal_gravity: f64,
) -> [ImpulseJointHandle; 2] {
    // The tyre springs are sized by the loads into the ground (g cos α on a slope).
    let statics = model.static_normal_loads(normal_gravity);
    let mut handles = Vec::new();
    for (side, w) in model.wheels.iter().enumerate() {
        let parent_pose = model.bodies[CHASSIS].pose_in_chassis;
        let anchor_in_chassis = parent_pose.inverse() * Point3::from(w.centre_in_chassis);
        let joint: GenericJoint = if lateral_stiffness_per_load > 0.0 {
            // The joint frame's x is the spin axis: spin (ANG_X) and sliding along the axle
            // (LIN_X, held by the spring motor) are free.
            let (k, c) = lateral_spring(lateral_stiffness_per_load, statics[side], w.mass);
            GenericJointBuilder::new(
                JointAxesMask::LIN_Y
                    | JointAxesMask::LIN_Z
                    | JointAxesMask::ANG_Y
                    | JointAxesMask::ANG_Z,
            )
            .local_axis1(to_vec3(&w.drive_axis_in_chassis))
            .local_axis2(to_vec3(&w.drive_axis_in_body))
            .local_anchor1(to_vec3(&anchor_in_chassis.coords))
            .local_anchor2(Vec3::ZERO)
            .motor_model(JointAxis::LinX, MotorModel::ForceBased)
            .motor_position(JointAxis::LinX, 0.0, k as f32, c as f32)
            .contacts_enabled(false)
            .build()
        } else {
            let mut joint = RevoluteJointBuilder::new(to_vec3(&w.drive_axis_in_chassis))
                .local_anchor1(to_vec3(&anchor_in_chassis.coords))
                .local_anchor2(Vec3::ZERO)
                .contacts_enabled(false)
                .build();
            joint.data.set_local_axis2(to_vec3(&w.drive_axis_in_body));
            joint.into()
        };
        handles.push(physics.insert_impulse_joint(bodies[CHASSIS], bodies[w.body], joint));
    }
    [handles[0], handles[1]]
}
