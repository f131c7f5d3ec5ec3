//! The Rapier world: the ground and its friction patches, the robot from its [`RobotModel`],
//! wheel actuation through ideal motors, stepping, and measurement.
//!
//! Rapier speaks glam f32; everything leaving this module is nalgebra/f64 or plain `f64`.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rapier3d::prelude::*;

use crate::robot::{CHASSIS, RobotModel, Shape};
use crate::scene::{Scene, WheelShape};
use crate::surface::SurfaceMap;

/// What the physics measures of one wheel at one step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WheelMeasurement {
    /// Spin rate γ̇ relative to the chassis, positive rolling forward (rad/s).
    pub spin_rate: f64,
    /// Ground speed of the wheel centre along the robot's heading, u ∓ a·ω (m/s).
    pub ground_speed: f64,
    /// Contact normal force on the wheel (N).
    pub normal_force: f64,
    /// Friction force on the wheel along the heading (N), positive pushing forward.
    pub friction_long: f64,
    /// Friction force on the wheel along its axle (+y of the robot) (N).
    pub friction_lat: f64,
    /// Longitudinal slip velocity s_x = R·γ̇ − u_i = −(v_c · heading) (m/s).
    pub slip_long: f64,
    /// Lateral slip velocity s_y = v_c · axle (m/s).
    pub slip_lat: f64,
    /// Slip ratio κ = s_x / max(|R·γ̇|, |u_i|, ε), in [−1, 1] (s_x = R·γ̇ − u_i for a rigid wheel).
    pub slip_ratio: f64,
    /// Whether the wheel touches the ground.
    pub in_contact: bool,
    /// The contact point (world, m): below the wheel centre by R.
    pub contact_point: Vector3<f64>,
    /// Total contact force on the wheel (world, N).
    pub contact_force: Vector3<f64>,
    /// μ of the surface under the wheel.
    pub surface_mu: f64,
}

impl WheelMeasurement {
    /// |s| = √(s_x² + s_y²) (m/s).
    pub fn slip_speed(&self) -> f64 {
        self.slip_long.hypot(self.slip_lat)
    }
}

/// What the physics measures of the robot at one step. Poses refer to Q.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Measurement {
    /// Simulated time (s).
    pub t: f64,
    /// Q, world (m).
    pub x: f64,
    /// Q, world (m).
    pub y: f64,
    /// Q height (m).
    pub z: f64,
    /// Heading θ (rad), wrapped to (−π, π].
    pub theta: f64,
    /// Angle between the chassis z axis and world up (rad).
    pub tilt: f64,
    /// Forward velocity of Q along the heading, u (m/s).
    pub v: f64,
    /// Lateral velocity of Q, w (m/s).
    pub lateral: f64,
    /// Yaw rate ω (rad/s).
    pub omega: f64,
    /// `[right, left]`.
    pub wheels: [WheelMeasurement; 2],
    /// Caster contact normal force (N).
    pub caster_normal_force: f64,
}

/// Height of the ground's top face (m).
const GROUND_TOP: f32 = 0.0;

/// Slip-ratio denominator floor ε (m/s), so a wheel at rest has κ = 0.
pub const SLIP_RATIO_EPSILON: f64 = 1e-3;

struct WheelHandles {
    body: RigidBodyHandle,
    collider: ColliderHandle,
    drive_axis_in_body: Vec3,
    radius: f64,
    motor: crate::robot::WheelModel,
}

/// Tangential contact speed below which a contact counts as sticking and gets μ_s; above,
/// μ_k (m/s). Drake's stiction tolerance.
pub const STICTION_SPEED: f64 = 1e-3;

/// The friction map as a contact hook: each ground contact manifold gets the μ of the map at
/// its contact point, times the robot collider's own factor (its `friction`): μ_s while the
/// contact sticks (tangential speed below [`STICTION_SPEED`] at the start of the step), μ_k
/// while it slides.
struct SurfaceFriction {
    ground: ColliderHandle,
    surface: SurfaceMap,
}

impl PhysicsHooks for SurfaceFriction {
    fn modify_solver_contacts(&self, context: &mut ContactModificationContext) {
        let (other, other_body) = if context.collider1 == self.ground {
            (context.collider2, context.rigid_body2)
        } else if context.collider2 == self.ground {
            (context.collider1, context.rigid_body1)
        } else {
            return;
        };
        let factor = context.colliders.get(other).map_or(1.0, |c| c.friction());
        let body_velocity = other_body.and_then(|h| context.bodies.get(h));
        let Some(manifold) = context.rigid_mut() else {
            return;
        };
        let n = manifold.solver_contacts.len();
        if n == 0 {
            return;
        }
        // Inside the hook the anchors are world-space points.
        let centre = manifold
            .solver_contacts
            .iter()
            .fold(Vec3::ZERO, |acc, c| acc + (c.anchor1 + c.anchor2) * 0.5)
            / n as f32;
        let (mu_s, mu_k) = self.surface.friction_at(centre.x as f64, centre.y as f64);
        let sliding = body_velocity.is_some_and(|b| {
            let v = b.velocity_at_point(centre);
            let normal = *manifold.normal;
            (v - normal * v.dot(normal)).length() as f64 > STICTION_SPEED
        });
        let mu = if sliding { mu_k } else { mu_s };
        *manifold.friction = mu as f32 * factor;
    }
}

/// The simulated world.
pub struct World {
    physics: PhysicsWorld,
    friction_map: SurfaceFriction,
    surface: SurfaceMap,
    bodies: Vec<RigidBodyHandle>,
    chassis: RigidBodyHandle,
    wheels: [WheelHandles; 2],
    caster_colliders: Vec<ColliderHandle>,
    q_in_chassis: Vec3,
    forward_in_chassis: Vec3,
    dt: f64,
    steps: u64,
}

fn v3(v: &Vector3<f64>) -> Vec3 {
    Vec3::new(v.x as f32, v.y as f32, v.z as f32)
}

fn n3(v: Vec3) -> Vector3<f64> {
    Vector3::new(v.x as f64, v.y as f64, v.z as f64)
}

fn pose_to_rapier(p: &Isometry3<f64>) -> Pose {
    let q = p.rotation.quaternion();
    Pose::from_parts(
        v3(&p.translation.vector),
        Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize(),
    )
}

fn pose_from_rapier(p: &Pose) -> Isometry3<f64> {
    let q = p.rotation;
    Isometry3::from_parts(
        Translation3::new(
            p.translation.x as f64,
            p.translation.y as f64,
            p.translation.z as f64,
        ),
        UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            q.w as f64, q.x as f64, q.y as f64, q.z as f64,
        )),
    )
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
        .position(pose_to_rapier(pose)),
        Shape::Sphere { radius } => {
            ColliderBuilder::ball(radius as f32).position(pose_to_rapier(pose))
        }
        Shape::Cylinder {
            radius,
            half_length,
        } => ColliderBuilder::cylinder(half_length as f32, radius as f32)
            .position(pose_to_rapier(&(pose * y_to_z))),
        Shape::Capsule {
            radius,
            half_length,
        } => ColliderBuilder::capsule_y(half_length as f32, radius as f32)
            .position(pose_to_rapier(&(pose * y_to_z))),
    }
}

impl World {
    /// Builds the world of a scene: ground cells with their μ, the robot at its initial state.
    pub fn new(model: &RobotModel, scene: &Scene) -> World {
        let mut physics = PhysicsWorld::new();
        physics.gravity = Vec3::new(0.0, 0.0, -scene.physics.gravity as f32);
        let params = &mut physics.integration_parameters;
        params.dt = scene.physics.dt as f32;
        params.num_solver_iterations = scene.physics.substeps;
        // One Coulomb cone per contact point, with real tangent impulses (the default
        // `Simplified` model solves one per manifold and reports none).
        params.friction_model = FrictionModel::Coulomb;
        params.warmstart_coefficient = scene.physics.warmstart as f32;

        let surface = SurfaceMap::new(&scene.ground);
        // The ground: one fixed cuboid with its top face at z = 0. Friction patches are not
        // separate colliders: a ball rolling over the seam between two coplanar cuboids meets
        // the neighbour's edge (measured: 600 N spikes on the caster and wheel spin-up at the
        // seams). Instead the hook below gives each contact the μ of the map at its point.
        // Pair μ = surface μ × body factor (Multiply on both sides).
        const GROUND_HALF_THICKNESS: f32 = 0.5;
        let h = surface.half_size as f32;
        let mut ground = ColliderBuilder::cuboid(h, h, GROUND_HALF_THICKNESS)
            .translation(Vec3::new(0.0, 0.0, GROUND_TOP - GROUND_HALF_THICKNESS))
            .friction(surface.base_mu as f32)
            .friction_combine_rule(CoefficientCombineRule::Multiply)
            .restitution(0.0);
        if !surface.is_uniform_coulomb() {
            ground = ground.active_hooks(ActiveHooks::MODIFY_SOLVER_CONTACTS);
        }
        let ground = physics.insert_collider(ground, None);
        let friction_map = SurfaceFriction {
            ground,
            surface: surface.clone(),
        };

        // The robot's initial pose: Q at (x, y, q_height) with yaw θ.
        let init = &scene.initial;
        let yaw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), init.theta);
        let q_world = Vector3::new(init.x, init.y, model.q_height());
        let chassis_pose =
            Isometry3::from_parts(Translation3::from(q_world - yaw * model.q_in_chassis), yaw);
        let forward_world = yaw * model.forward_in_chassis.into_inner();
        let omega_world = Vector3::new(0.0, 0.0, init.omega);
        let point_velocity =
            |p: Vector3<f64>| forward_world * init.v + omega_world.cross(&(p - q_world));

        let mut bodies = Vec::new();
        for (index, body) in model.bodies.iter().enumerate() {
            let pose = chassis_pose * body.pose_in_chassis;
            let com_world = pose * nalgebra::Point3::from(body.com);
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
                MassProperties::with_inertia_matrix(v3(&body.com), body.mass as f32, inertia);
            let handle = physics.insert_body(
                RigidBodyBuilder::dynamic()
                    .pose(pose_to_rapier(&pose))
                    .additional_mass_properties(mass_props)
                    .linvel(v3(&point_velocity(com_world.coords)))
                    .angvel(v3(&angvel))
                    .can_sleep(false),
            );
            bodies.push(handle);
        }

        // Colliders: mass comes from the URDF inertials above, so colliders carry no density.
        let mut wheel_colliders = [None, None];
        let mut caster_colliders = Vec::new();
        for (index, body) in model.bodies.iter().enumerate() {
            let wheel_side = model.wheels.iter().position(|w| w.body == index);
            if let Some(side) = wheel_side {
                let w = &model.wheels[side];
                let builder = match scene.robot.wheel_shape {
                    WheelShape::Ball => ColliderBuilder::ball(w.radius as f32),
                    WheelShape::Cylinder => {
                        // Along the spin axis, centred on the wheel centre (the body origin).
                        let axis = w.drive_axis_in_body.into_inner();
                        let rot = UnitQuaternion::rotation_between(&Vector3::y(), &axis)
                            .unwrap_or_else(|| {
                                UnitQuaternion::from_axis_angle(
                                    &Vector3::x_axis(),
                                    std::f64::consts::PI,
                                )
                            });
                        ColliderBuilder::cylinder((w.width / 2.0) as f32, w.radius as f32).position(
                            pose_to_rapier(&Isometry3::from_parts(Translation3::identity(), rot)),
                        )
                    }
                };
                let handle = physics.insert_collider(
                    builder
                        .density(0.0)
                        .friction(1.0)
                        .friction_combine_rule(CoefficientCombineRule::Multiply)
                        .restitution(0.0),
                    Some(bodies[index]),
                );
                wheel_colliders[side] = Some(handle);
                continue;
            }
            for c in &body.colliders {
                let is_caster = c.link == model.caster.link;
                let friction = if is_caster {
                    scene.robot.caster_friction as f32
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
                    caster_colliders.push(handle);
                }
            }
        }

        // Wheel joints: revolute about the spin axis, no contacts between wheel and chassis.
        for w in &model.wheels {
            let parent_pose = model.bodies[CHASSIS].pose_in_chassis;
            let anchor_in_chassis =
                parent_pose.inverse() * nalgebra::Point3::from(w.centre_in_chassis);
            let mut joint = RevoluteJointBuilder::new(v3(&w.drive_axis_in_chassis))
                .local_anchor1(v3(&anchor_in_chassis.coords))
                .local_anchor2(Vec3::ZERO)
                .contacts_enabled(false)
                .build();
            joint.data.set_local_axis2(v3(&w.drive_axis_in_body));
            physics.insert_impulse_joint(bodies[CHASSIS], bodies[w.body], joint);
        }

        let wheel_handles = |side: usize| {
            let w = &model.wheels[side];
            WheelHandles {
                body: bodies[w.body],
                collider: wheel_colliders[side].expect("every wheel body gets a collider"),
                drive_axis_in_body: v3(&w.drive_axis_in_body),
                radius: w.radius,
                motor: w.clone(),
            }
        };
        let wheels = [wheel_handles(0), wheel_handles(1)];
        World {
            chassis: bodies[CHASSIS],
            physics,
            friction_map,
            surface,
            bodies,
            wheels,
            caster_colliders,
            q_in_chassis: v3(&model.q_in_chassis),
            forward_in_chassis: v3(&model.forward_in_chassis),
            dt: scene.physics.dt,
            steps: 0,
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
    /// ([`crate::robot::WheelModel::motor_torque`]).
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
        self.physics.step_with_events(&self.friction_map, &());
        self.steps += 1;
    }

    /// Advances one step with no change to the applied torques (for benchmarks).
    pub fn step_raw(&mut self) {
        self.physics.step_with_events(&self.friction_map, &());
        self.steps += 1;
    }

    /// The surface map of the ground.
    pub fn surface(&self) -> &SurfaceMap {
        &self.surface
    }

    /// World poses of the robot's bodies, in [`RobotModel::bodies`] order.
    pub fn body_poses(&self) -> Vec<Isometry3<f64>> {
        self.bodies
            .iter()
            .map(|h| pose_from_rapier(self.physics.bodies[*h].position()))
            .collect()
    }

    /// Sum of contact forces on a collider from every collider it touches (for the wheels and
    /// the caster: the ground; contacts within the robot are off), world frame, and whether
    /// any contact is active.
    pub fn ground_contact_force(&self, collider: ColliderHandle) -> (Vec3, bool) {
        let inv_dt = 1.0 / self.physics.integration_parameters.dt;
        let mut force = Vec3::ZERO;
        let mut touching = false;
        for pair in self.physics.narrow_phase.contact_pairs_with(collider) {
            let Some(rigid) = pair.rigid() else { continue };
            // The contact force on collider 1 is −n·λ_n + friction; flip it for collider 2.
            let sign = if pair.collider1 == collider {
                1.0
            } else {
                -1.0
            };
            for manifold in rigid.solver_manifolds() {
                let n = manifold.data.normal;
                for point in &manifold.points {
                    let d = &point.data;
                    if d.impulse > 0.0 {
                        touching = true;
                    }
                    // NOTE: `tangent_impulse` is the step's total (all substeps) in a tangent
                    // basis the API does not expose; `warmstart_tangent_world` is the last
                    // substep's friction impulse in world frame. Scale the latter to the
                    // former's magnitude: exact while the friction direction holds within a
                    // step.
                    let last = d.warmstart_tangent_impulse.norm();
                    let friction = if last > 0.0 {
                        d.warmstart_tangent_world * (d.tangent_impulse.norm() / last)
                    } else {
                        Vec3::ZERO
                    };
                    force += (n * (-d.impulse) + friction) * (sign * inv_dt);
                }
            }
        }
        (force, touching)
    }

    /// Measures the robot: pose and velocity of Q, wheel spin, contact forces and slip.
    pub fn measure(&self) -> Measurement {
        let bodies = &self.physics.bodies;
        let chassis = &bodies[self.chassis];
        let rot = *chassis.rotation();
        let q = chassis.position().transform_point(self.q_in_chassis);
        let forward = rot * self.forward_in_chassis;
        let up = rot * Vec3::Z;
        // Heading: the forward axis projected on the ground plane.
        let heading = Vec3::new(forward.x, forward.y, 0.0).normalize_or(Vec3::X);
        let axle = Vec3::Z.cross(heading);
        let v_q = chassis.velocity_at_point(q);
        let chassis_angvel = chassis.angvel();

        let mut wheels = [WheelMeasurement::default(); 2];
        for (i, w) in self.wheels.iter().enumerate() {
            let body = &bodies[w.body];
            let centre = body.translation();
            let axis = body.rotation() * w.drive_axis_in_body;
            let spin = (body.angvel() - chassis_angvel).dot(axis) as f64;
            // Flat ground (top face at z = 0): the contact point lies below the wheel centre.
            // NOTE: contacts are soft, so a loaded wheel sinks δ ≈ 0.3 mm into the ground; the
            // solver holds the midpoint of the two surfaces' points still, δ/2 below the
            // surface. Measuring slip at the wheel's deepest point (or at the surface) instead
            // reads a false κ ≈ ±0.2 % in pure rolling.
            let bottom = centre.z - w.radius as f32;
            let contact_z = if bottom < GROUND_TOP {
                (bottom + GROUND_TOP) / 2.0
            } else {
                bottom
            };
            let contact = Vec3::new(centre.x, centre.y, contact_z);
            let v_c = body.velocity_at_point(contact);
            let slip_long = -(v_c.dot(heading)) as f64;
            let slip_lat = v_c.dot(axle) as f64;
            let ground_speed = body.linvel().dot(heading) as f64;
            let rolling = w.radius * spin;
            let denom = rolling
                .abs()
                .max(ground_speed.abs())
                .max(SLIP_RATIO_EPSILON);
            let (force, touching) = self.ground_contact_force(w.collider);
            wheels[i] = WheelMeasurement {
                spin_rate: spin,
                ground_speed,
                normal_force: force.z as f64,
                friction_long: force.dot(heading) as f64,
                friction_lat: force.dot(axle) as f64,
                slip_long,
                slip_lat,
                // κ from the contact-point slip s_x, which equals R·γ̇ − u_i for a rigid wheel
                // and stays consistent with s_x when the soft contact shortens the radius.
                slip_ratio: (slip_long / denom).clamp(-1.0, 1.0),
                in_contact: touching,
                contact_point: n3(contact),
                contact_force: n3(force),
                surface_mu: self.surface.mu_at(contact.x as f64, contact.y as f64),
            };
        }
        let caster_normal_force = self
            .caster_colliders
            .iter()
            .map(|c| self.ground_contact_force(*c).0.z as f64)
            .sum();
        Measurement {
            t: self.time(),
            x: q.x as f64,
            y: q.y as f64,
            z: q.z as f64,
            theta: (heading.y as f64).atan2(heading.x as f64),
            tilt: (up.z.clamp(-1.0, 1.0) as f64).acos(),
            v: v_q.dot(heading) as f64,
            lateral: v_q.dot(axle) as f64,
            omega: chassis_angvel.z as f64,
            wheels,
            caster_normal_force,
        }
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
