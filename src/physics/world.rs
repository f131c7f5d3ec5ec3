//! The Rapier world of one run: the ground, the robot's bodies, colliders and wheel joints, the
//! motors, and stepping.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rapier3d::prelude::*;

use super::convert::{from_pose, to_pose, to_vec3};
use super::friction::SurfaceFriction;
use super::params::PhysicsParams;
use crate::initial::InitialState;
use crate::robot::{CHASSIS, RobotModel, RobotSpec, Shape, WheelModel, WheelShape};
use crate::sample::BodyPoses;
use crate::slip::SlipCriterion;
use crate::surface::SurfaceMap;

/// How long the robot settles on its contacts at rest before t = 0 (s).
const SETTLE_TIME: f64 = 0.2;

/// Height of the ground's top face (m).
pub(super) const GROUND_TOP: f32 = 0.0;

pub(super) struct WheelHandles {
    pub(super) body: RigidBodyHandle,
    pub(super) joint: ImpulseJointHandle,
    pub(super) collider: ColliderHandle,
    pub(super) drive_axis_in_body: Vec3,
    pub(super) radius: f64,
    pub(super) motor: WheelModel,
}

/// The simulated world.
pub struct World {
    pub(super) physics: PhysicsWorld,
    pub(super) friction_map: SurfaceFriction,
    pub(super) bodies: Vec<RigidBodyHandle>,
    pub(super) chassis: RigidBodyHandle,
    pub(super) wheels: [WheelHandles; 2],
    pub(super) caster_colliders: Vec<ColliderHandle>,
    pub(super) q_in_chassis: Vec3,
    pub(super) forward_in_chassis: Vec3,
    pub(super) slip: SlipCriterion,
    /// Apply sliding friction ourselves (`physics.coulomb_sliding`).
    coulomb_sliding: bool,
    /// Lateral wheel stiffness per unit load (1/m); 0 for rigid axles.
    lateral_stiffness_per_load: f64,
    /// The sliding friction applied to each wheel over the last step (world, N).
    pub(super) applied_friction: [Vec3; 2],
    dt: f64,
    steps: u64,
}

/// A Rapier collider for a URDF primitive at `pose` (body frame).
fn collider_for(shape: &Shape, pose: &Isometry3<f64>) -> ColliderBuilder {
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
    }
}

/// A wheel's contact shape: a ball of its radius, or its cylinder along the spin axis, centred
/// on the wheel centre (the body origin).
fn wheel_collider(w: &WheelModel, shape: WheelShape) -> ColliderBuilder {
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
struct RobotColliders {
    wheels: [ColliderHandle; 2],
    caster: Vec<ColliderHandle>,
}

impl World {
    /// Builds the world: the ground with the friction of `surface`, and the robot `model` (its
    /// wheels and caster as `robot` says) at its `initial` state, stepped as `params` says.
    pub fn new(
        model: &RobotModel,
        surface: &SurfaceMap,
        robot: &RobotSpec,
        params: &PhysicsParams,
        initial: &InitialState,
    ) -> World {
        let mut physics = PhysicsWorld::new();
        physics.gravity = Vec3::new(0.0, 0.0, -params.gravity as f32);
        let integration = &mut physics.integration_parameters;
        integration.dt = params.dt as f32;
        integration.num_solver_iterations = params.substeps;
        // One Coulomb cone per contact point, with real tangent impulses (the default
        // `Simplified` model solves one per manifold and reports none).
        integration.friction_model = FrictionModel::Coulomb;
        integration.warmstart_coefficient = params.warmstart as f32;
        integration.friction_in_bias_pass = params.friction_in_bias_pass;

        let ground = insert_ground(&mut physics, surface);
        let bodies = insert_bodies(&mut physics, model, initial);
        let colliders = insert_colliders(&mut physics, model, robot, &bodies);
        // NOTE: Rapier folds the additional mass properties into a body (its world COM) only
        // at the first step; until then the COM is the body origin and the first measurement
        // reads a false lateral velocity of ω·x_COM (−0.081 m/s in the tight turn).
        for h in &bodies {
            let physics = &mut physics;
            physics.bodies[*h].recompute_mass_properties_from_colliders(&physics.colliders);
        }
        let joints = insert_wheel_joints(&mut physics, model, &bodies, params);

        let wheel_handles = |side: usize| {
            let w = &model.wheels[side];
            WheelHandles {
                body: bodies[w.body],
                joint: joints[side],
                collider: colliders.wheels[side],
                drive_axis_in_body: to_vec3(&w.drive_axis_in_body),
                radius: w.radius,
                motor: w.clone(),
            }
        };
        let mut world = World {
            chassis: bodies[CHASSIS],
            wheels: [wheel_handles(0), wheel_handles(1)],
            physics,
            friction_map: SurfaceFriction {
                ground,
                surface: surface.clone(),
                wheels: colliders.wheels,
                sliding: [false; 2],
            },
            // A cylinder touches along a segment, where one force at one point is not the
            // sliding friction of the patch: Rapier keeps those.
            coulomb_sliding: params.coulomb_sliding && robot.wheel_shape == WheelShape::Ball,
            lateral_stiffness_per_load: params.lateral_stiffness_per_load,
            applied_friction: [Vec3::ZERO; 2],
            bodies,
            caster_colliders: colliders.caster,
            q_in_chassis: to_vec3(&model.q_in_chassis),
            forward_in_chassis: to_vec3(&model.forward_in_chassis),
            slip: params.slip_criterion(),
            dt: params.dt,
            steps: 0,
        };
        world.settle(SETTLE_TIME);
        world
    }

    /// Lets the robot settle on its contacts at rest for `seconds` before t = 0, then gives its
    /// bodies back their initial velocities.
    ///
    /// NOTE: spawned exactly touching the ground, the soft contacts carry no load in the first
    /// step and the wheels slip for a step or two while they sink δ ≈ 0.3 mm (measured in the
    /// tight turn: 1 cm/s of slip at t = 1 ms, and a false slip prediction at 2 ms). Settled,
    /// the first step starts from the static loads.
    fn settle(&mut self, seconds: f64) {
        let bodies = &mut self.physics.bodies;
        let initial: Vec<(Vec3, Vec3)> = self
            .bodies
            .iter()
            .map(|h| (bodies[*h].linvel(), bodies[*h].angvel()))
            .collect();
        for h in &self.bodies {
            bodies[*h].set_linvel(Vec3::ZERO, true);
            bodies[*h].set_angvel(Vec3::ZERO, true);
        }
        for _ in 0..(seconds / self.dt).round() as usize {
            self.physics.step_with_events(&self.friction_map, &());
        }
        let bodies = &mut self.physics.bodies;
        for (h, (linvel, angvel)) in self.bodies.iter().zip(initial) {
            bodies[*h].set_linvel(linvel, true);
            bodies[*h].set_angvel(angvel, true);
        }
    }

    /// Simulated time (s): steps × dt, in f64 (Rapier's own dt is f32).
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.dt
    }

    /// Physics step (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The torque each motor delivers for `requested` at its wheel's current spin rate
    /// ([`WheelModel::motor_torque`]).
    pub fn motor_torque(&self, requested: [f64; 2]) -> [f64; 2] {
        let chassis_angvel = self.physics.bodies[self.chassis].angvel();
        let mut out = [0.0; 2];
        for (i, w) in self.wheels.iter().enumerate() {
            let body = &self.physics.bodies[w.body];
            let axis = body.rotation() * w.drive_axis_in_body;
            let spin = (body.angvel() - chassis_angvel).dot(axis) as f64;
            out[i] = w.motor.motor_torque(requested[i], spin);
        }
        out
    }

    /// Applies the wheel torques `[right, left]` (N·m) as an ideal motor would (+τ on the wheel,
    /// −τ on the chassis, about the axle) and advances one step. Torques are taken as given:
    /// pass them through [`World::motor_torque`] first for the motor's limits.
    pub fn step(&mut self, torque: [f64; 2]) {
        let bodies = &mut self.physics.bodies;
        bodies[self.chassis].reset_torques(false);
        for (i, w) in self.wheels.iter().enumerate() {
            let wheel = &mut bodies[w.body];
            wheel.reset_torques(false);
            let axis = wheel.rotation() * w.drive_axis_in_body;
            let t = axis * torque[i] as f32;
            wheel.add_torque(t, true);
            bodies[self.chassis].add_torque(-t, true);
        }
        if self.coulomb_sliding {
            self.apply_sliding_friction();
        }
        if self.lateral_stiffness_per_load > 0.0 {
            self.update_lateral_springs();
        }
        self.step_raw();
    }

    /// Each wheel's lateral spring to the load it carries now: k = (stiffness per load) × N,
    /// critically damped on the wheel's mass.
    fn update_lateral_springs(&mut self) {
        for i in 0..2 {
            let normal = (self.ground_contact_force(self.wheels[i].collider).0.z as f64).max(0.0);
            let (k, c) = lateral_spring(
                self.lateral_stiffness_per_load,
                normal,
                self.wheels[i].motor.mass,
            );
            if let Some(joint) = self
                .physics
                .impulse_joints
                .get_mut(self.wheels[i].joint, false)
            {
                joint
                    .data
                    .set_motor_position(JointAxis::LinX, 0.0, k as f32, c as f32);
            }
        }
    }

    /// Coulomb's sliding friction on each wheel whose contact slides faster than
    /// [`super::SLIDE_SPEED`] at the start of the step: μ_k N (N of the last step) along
    /// −(the contact's tangential velocity), at the contact point; the contact hook gives
    /// Rapier's contact μ = 0 for that step.
    fn apply_sliding_friction(&mut self) {
        for i in 0..2 {
            let (collider, body) = (self.wheels[i].collider, self.wheels[i].body);
            let contact = self.contact_point(i);
            let v = self.physics.bodies[body].velocity_at_point(contact);
            let tangential = Vec3::new(v.x, v.y, 0.0);
            let speed = tangential.length();
            let normal = if speed as f64 > super::SLIDE_SPEED {
                self.ground_contact_force(collider).0.z
            } else {
                0.0
            };
            let sliding = normal > 0.0;
            let force = if sliding {
                let friction = self
                    .friction_map
                    .surface
                    .friction_at(contact.x as f64, contact.y as f64);
                tangential * (-(friction.mu_kinetic as f32) * normal / speed)
            } else {
                Vec3::ZERO
            };
            let wheel = &mut self.physics.bodies[body];
            wheel.reset_forces(false);
            if sliding {
                wheel.add_force_at_point(force, contact, true);
            }
            self.friction_map.sliding[i] = sliding;
            self.applied_friction[i] = force;
        }
        // The contact hook runs only while it has work: a friction map, or a sliding wheel
        // (Rapier's narrow phase never recycles the contacts of a hooked pair).
        let hooked = !self.friction_map.surface.is_uniform_coulomb()
            || self.friction_map.sliding.iter().any(|s| *s);
        let hooks = if hooked {
            ActiveHooks::MODIFY_SOLVER_CONTACTS
        } else {
            ActiveHooks::empty()
        };
        let ground = &mut self.physics.colliders[self.friction_map.ground];
        if ground.active_hooks() != hooks {
            ground.set_active_hooks(hooks);
        }
    }

    /// Advances one step with no change to the applied torques (for benchmarks).
    pub fn step_raw(&mut self) {
        self.physics.step_with_events(&self.friction_map, &());
        self.steps += 1;
    }

    /// World poses of the robot's bodies, in [`RobotModel::bodies`] order.
    pub fn body_poses(&self) -> BodyPoses {
        self.bodies
            .iter()
            .map(|h| from_pose(self.physics.bodies[*h].position()))
            .collect()
    }

    /// Mutable access to the underlying Rapier world, for tests and experiments that add bodies.
    pub fn rapier_mut(&mut self) -> &mut PhysicsWorld {
        &mut self.physics
    }

    /// The underlying Rapier world.
    pub fn rapier(&self) -> &PhysicsWorld {
        &self.physics
    }
}

/// The ground: one fixed cuboid with its top face at z = 0.
///
/// NOTE: friction patches are not separate colliders: a ball rolling over the seam between two
/// coplanar cuboids meets the neighbour's edge (measured: 600 N spikes on the caster and wheel
/// spin-up at the seams). Instead the contact hook gives each contact the μ of the map at its
/// point. Pair μ = surface μ × body factor (Multiply on both sides).
fn insert_ground(physics: &mut PhysicsWorld, surface: &SurfaceMap) -> ColliderHandle {
    const GROUND_HALF_THICKNESS: f32 = 0.5;
    let h = surface.half_size as f32;
    let mut ground = ColliderBuilder::cuboid(h, h, GROUND_HALF_THICKNESS)
        .translation(Vec3::new(0.0, 0.0, GROUND_TOP - GROUND_HALF_THICKNESS))
        .friction(surface.base.mu_static as f32)
        .friction_combine_rule(CoefficientCombineRule::Multiply)
        .restitution(0.0);
    if !surface.is_uniform_coulomb() {
        ground = ground.active_hooks(ActiveHooks::MODIFY_SOLVER_CONTACTS);
    }
    physics.insert_collider(ground, None)
}

/// The robot's rigid bodies at the initial state: Q at (x, y, q_height) with yaw θ, moving at
/// (v, ω), the wheels rolling without slip. Mass properties come from the URDF inertials.
fn insert_bodies(
    physics: &mut PhysicsWorld,
    model: &RobotModel,
    init: &InitialState,
) -> Vec<RigidBodyHandle> {
    let yaw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), init.theta);
    let q_world = Vector3::new(init.x, init.y, model.q_height());
    let chassis_pose =
        Isometry3::from_parts(Translation3::from(q_world - yaw * model.q_in_chassis), yaw);
    let forward_world = yaw * model.forward_in_chassis.into_inner();
    let omega_world = Vector3::new(0.0, 0.0, init.omega);
    let point_velocity =
        |p: Vector3<f64>| forward_world * init.v + omega_world.cross(&(p - q_world));

    let mut handles = Vec::new();
    for (index, body) in model.bodies.iter().enumerate() {
        let pose = chassis_pose * body.pose_in_chassis;
        let com_world = pose * Point3::from(body.com);
        let mut angvel = omega_world;
        if let Some(w) = model.wheels.iter().find(|w| w.body == index) {
            // Start rolling without slip: γ̇ = u_i / R.
            let centre = pose.translation.vector;
            let u = point_velocity(centre).dot(&forward_world);
            angvel +=
                (chassis_pose.rotation * w.drive_axis_in_chassis.into_inner()) * (u / w.radius);
        }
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
                    .can_sleep(false),
            ),
        );
    }
    handles
}

/// Colliders: the wheels' contact shapes (friction factor 1), and the URDF collision shapes of
/// the other bodies (the caster's with `caster_friction`). Mass comes from the URDF inertials,
/// so colliders carry no density.
fn insert_colliders(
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
fn lateral_spring(per_load: f64, normal: f64, mass: f64) -> (f64, f64) {
    let k = per_load * normal.max(1.0);
    (k, 2.0 * (k * mass).sqrt())
}

/// Wheel joints, no contacts between wheel and chassis: revolute about the spin axis; with a
/// lateral stiffness, the wheel may also slide along its axle on a spring (a compliant tyre).
fn insert_wheel_joints(
    physics: &mut PhysicsWorld,
    model: &RobotModel,
    bodies: &[RigidBodyHandle],
    params: &PhysicsParams,
) -> [ImpulseJointHandle; 2] {
    let statics = model.static_normal_loads(params.gravity);
    let mut handles = Vec::new();
    for (side, w) in model.wheels.iter().enumerate() {
        let parent_pose = model.bodies[CHASSIS].pose_in_chassis;
        let anchor_in_chassis = parent_pose.inverse() * Point3::from(w.centre_in_chassis);
        let joint: GenericJoint = if params.lateral_stiffness_per_load > 0.0 {
            // The joint frame's x is the spin axis: spin (ANG_X) and sliding along the axle
            // (LIN_X, held by the spring motor) are free.
            let (k, c) = lateral_spring(params.lateral_stiffness_per_load, statics[side], w.mass);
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
