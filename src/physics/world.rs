//! The Rapier world of one run: the ground, the robot's bodies, colliders and wheel joints, the
//! motors, and stepping.

use rapier3d::prelude::*;

use super::build::{insert_bodies, insert_colliders, insert_ground, insert_wheel_joints};
use super::caster::{CasterHandles, insert_swivel_caster};
use super::convert::{from_pose, to_vec3};
use super::friction::SurfaceFriction;
use super::params::PhysicsParams;
use crate::measurement::BodyPoses;
#[cfg(doc)]
use crate::robot::RobotModel;
use crate::robot::{CHASSIS, RobotSpec, WheelModel, WheelShape};
use crate::setup::RunSetup;
use crate::slip::SlipCriterion;
use crate::tyre::TyreLaw;

/// How long the robot settles on its contacts at rest before t = 0 (s).
const SETTLE_TIME: f64 = 0.2;

/// Physics steps of the settle at step `dt` (s).
pub(super) fn settle_steps(dt: f64) -> usize {
    (SETTLE_TIME / dt).round() as usize
}

/// A Rapier world stepped as `params` says, under `gravity` (m/s², the terrain's).
pub(super) fn new_physics(params: &PhysicsParams, gravity: nalgebra::Vector3<f64>) -> PhysicsWorld {
    let mut physics = PhysicsWorld::new();
    physics.gravity = Vec3::new(gravity.x as f32, gravity.y as f32, gravity.z as f32);
    let integration = &mut physics.integration_parameters;
    integration.dt = params.dt as f32;
    integration.num_solver_iterations = params.substeps;
    // One Coulomb cone per contact point, with real tangent impulses (the default
    // `Simplified` model solves one per manifold and reports none).
    integration.friction_model = FrictionModel::Coulomb;
    integration.warmstart_coefficient = params.warmstart as f32;
    integration.friction_in_bias_pass = params.friction_in_bias_pass;
    physics
}

/// What the settle holds while it lasts, and the velocities it gives back at its end.
pub(super) struct Settling {
    /// Under a tyre law in a turn: the tyre forces at the contacts (world, N) and the couple.
    preload: Option<([Vec3; 2], Vec3)>,
    /// Whether forces were held (and are to be reset at the end).
    held: bool,
    /// Whether the wheels are braked.
    brake: bool,
    /// Each body's initial (linear, angular) velocity.
    initial: Vec<(Vec3, Vec3)>,
}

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
    /// The Rapier world (in a batch, the robots take turns holding the shared one:
    /// [`super::batch`]).
    pub(super) physics: Box<PhysicsWorld>,
    pub(super) friction_map: SurfaceFriction,
    pub(super) bodies: Vec<RigidBodyHandle>,
    pub(super) chassis: RigidBodyHandle,
    pub(super) wheels: [WheelHandles; 2],
    pub(super) caster_colliders: Vec<ColliderHandle>,
    /// A swivel caster's bodies and joints (`None` for a welded caster).
    pub(super) caster: Option<CasterHandles>,
    pub(super) q_in_chassis: Vec3,
    pub(super) forward_in_chassis: Vec3,
    pub(super) slip: SlipCriterion,
    /// Apply sliding friction ourselves (`physics.coulomb_sliding`), for rigid tyres.
    pub(super) coulomb_sliding: bool,
    /// The tyre law of slip, whose forces the simulator applies; `None` for rigid tyres.
    pub(super) tyre: Option<TyreLaw>,
    /// Lateral wheel stiffness per unit load of rigid tyres (1/m); 0 for rigid axles and under
    /// a tyre law (whose cornering stiffness is the tyre's lateral compliance).
    pub(super) lateral_stiffness_per_load: f64,
    /// The friction applied to each wheel by the simulator over the last step (world, N).
    pub(super) applied_friction: [Vec3; 2],
    /// Every collider of the robot's bodies.
    pub(super) colliders: Vec<ColliderHandle>,
    /// Whether the ground has a relief (a height field): contacts are then measured in their
    /// own tangent planes, not the plane z = 0.
    pub(super) on_relief: bool,
    /// Whether the robot's ground contacts go through the contact hook.
    pub(super) hooked: bool,
    /// Whether the ground collider's own μ is not this robot's (in a batch: another robot's),
    /// so that every contact of the robot goes through the hook.
    pub(super) foreign_ground: bool,
    dt: f64,
    steps: u64,
}

impl World {
    /// Builds the world of `setup`: its ground under the terrain's gravity, and its robot (the
    /// wheels and caster as `robot` says) at its initial state, stepped as `params` says.
    pub fn new(setup: &RunSetup, robot: &RobotSpec, params: &PhysicsParams) -> World {
        let mut physics = Box::new(new_physics(params, setup.ground.terrain().gravity()));
        let ground_collider = insert_ground(&mut physics, &setup.ground, None);
        let mut world = World::build(physics, ground_collider, setup, robot, params, [0.0; 2]);
        let mut settling = world.begin_settle(setup);
        for _ in 0..settle_steps(params.dt) {
            world.settle_step(&settling);
            world.physics.step_with_events(&world.friction_map, &());
        }
        world.finish_settle(&mut settling, setup);
        world
    }

    /// Puts the robot of `setup` into `physics` (whose ground is `ground_collider`), with Q's
    /// start moved by `origin` (m): at rest on its contacts' first touch, not yet settled.
    pub(super) fn build(
        mut physics: Box<PhysicsWorld>,
        ground_collider: ColliderHandle,
        setup: &RunSetup,
        robot: &RobotSpec,
        params: &PhysicsParams,
        origin: [f64; 2],
    ) -> World {
        let model = setup.model;
        let g = setup.ground.terrain().gravity();
        let mut initial = setup.initial.clone();
        if origin != [0.0; 2] {
            initial.x += origin[0];
            initial.y += origin[1];
        }
        let bodies = insert_bodies(
            &mut physics,
            model,
            &initial,
            &setup.initial_slip,
            &setup.ground,
            origin,
        );
        let colliders = insert_colliders(&mut physics, model, robot, &bodies);
        // NOTE: Rapier folds the additional mass properties into a body (its world COM) only
        // at the first step; until then the COM is the body origin and the first measurement
        // reads a false lateral velocity of ω·x_COM (−0.081 m/s in the tight turn).
        for h in &bodies {
            let physics = &mut *physics;
            physics.bodies[*h].recompute_mass_properties_from_colliders(&physics.colliders);
        }
        let lateral_stiffness_per_load = setup.lateral_stiffness_per_load;
        let joints = insert_wheel_joints(
            &mut physics,
            model,
            &bodies,
            lateral_stiffness_per_load,
            -g.z,
        );
        let caster = insert_swivel_caster(&mut physics, model, &bodies);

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
        let all_colliders = (bodies.iter())
            .flat_map(|b| physics.bodies[*b].colliders().to_vec())
            .collect();
        let mut world = World {
            colliders: all_colliders,
            on_relief: !setup.ground.terrain().is_plane(),
            hooked: false,
            foreign_ground: false,
            chassis: bodies[CHASSIS],
            wheels: [wheel_handles(0), wheel_handles(1)],
            physics,
            friction_map: SurfaceFriction {
                ground_collider,
                ground: setup.ground.clone(),
                wheels: colliders.wheels,
                sliding: [false; 2],
                origin,
            },
            // A cylinder touches along a segment, where one force at one point is not the
            // sliding friction of the patch: Rapier keeps those.
            coulomb_sliding: params.coulomb_sliding && robot.wheel_shape == WheelShape::Ball,
            tyre: setup.tyre,
            lateral_stiffness_per_load,
            applied_friction: [Vec3::ZERO; 2],
            bodies,
            caster_colliders: colliders.caster,
            caster,
            q_in_chassis: to_vec3(&model.q_in_chassis),
            forward_in_chassis: to_vec3(&model.forward_in_chassis),
            slip: setup.slip,
            dt: params.dt,
            steps: 0,
        };
        world.update_contact_hook();
        world
    }

    /// Sets each wheel's spin so that its contact point slips at `slip` = R γ̇ − u_i (m/s), at
    /// the contact the settle found: the soft contact has sunk δ ≈ 0.3 mm, so γ̇ = (u + s)/R
    /// from the nominal radius would read δ γ̇ / 2 ≈ 4 mm/s less slip there at 1.5 m/s, which a
    /// tyre law takes for creep. (Rigid tyres start from the nominal radius: their contact
    /// takes the difference up in the first step.)
    fn set_contact_slip(&mut self, slip: [f64; 2]) {
        let chassis = &self.physics.bodies[self.chassis];
        let forward = chassis.rotation() * self.forward_in_chassis;
        let heading = Vec3::new(forward.x, forward.y, 0.0).normalize_or(Vec3::X);
        for (i, slip) in slip.into_iter().enumerate() {
            let contact = self.contact_point(i);
            let (axle, _) = self.spin_axis_and_inertia(i);
            let body = &mut self.physics.bodies[self.wheels[i].body];
            let lever = contact - body.center_of_mass();
            // The spin's contribution to the contact's velocity: (γ̇ a) × ρ·h per unit γ̇.
            let per_spin = axle.cross(lever).dot(heading);
            if per_spin.abs() > 1e-6 {
                let missing = -(slip as f32) - body.velocity_at_point(contact).dot(heading);
                let angvel = body.angvel() + axle * (missing / per_spin);
                body.set_angvel(angvel, true);
            }
        }
    }

    /// Starts the settle: the robot rests on its contacts for [`SETTLE_TIME`] before t = 0
    /// ([`Self::settle_step`] before each physics step, then [`Self::finish_settle`], which
    /// gives its bodies back their initial velocities).
    ///
    /// NOTE: spawned exactly touching the ground, the soft contacts carry no load in the first
    /// step and the wheels slip for a step or two while they sink δ ≈ 0.3 mm (measured in the
    /// tight turn: 1 cm/s of slip at t = 1 ms, and a false slip prediction at 2 ms). Settled,
    /// the first step starts from the static loads.
    ///
    /// On ground that pulls the robot along itself (a slope) the wheels' spin is locked while
    /// it settles, as a parked robot's brakes would: free, it rolled 2.4–3.1 cm downhill before
    /// t = 0, while the analytic twin starts at the scene's pose. Level ground needs no brake.
    ///
    /// Under a tyre law whose initial motion needs tyre forces `preload` (robot frame at heading
    /// `theta`, N: a turn's), the settle holds them at the contacts and their sum, opposite, at
    /// the robot's centre of mass, as the motion's inertial force: the robot stays at rest with
    /// its loads moved as the turn moves them (braked, as the forces' longitudinal parts would
    /// spin the wheels), so that the tyres start with the loads they will have. Rigid tyres in a
    /// turn settle, braked, under each body's d'Alembert force and the couple, so the static
    /// contacts take the turn's forces and the tyre springs their deflection before t = 0.
    pub(super) fn begin_settle(&mut self, setup: &RunSetup) -> Settling {
        let (theta, preload) = (setup.initial.theta, setup.initial_slip.forces);
        let q = self.physics.bodies[self.chassis].translation();
        let (x, y) = self.friction_map.local(q);
        let pull = self
            .friction_map
            .ground
            .terrain()
            .gravity_at(x, y, setup.initial.theta)
            .0;
        let preload = (self.tyre.is_some() && preload != [[0.0; 2]; 2]).then(|| {
            let (s, c) = theta.sin_cos();
            preload.map(|[x, y]| Vec3::new((c * x - s * y) as f32, (s * x + c * y) as f32, 0.0))
        });
        // Rigid tyres in an initial motion: each body's d'Alembert force −m_b Ω × v_b, held at
        // its centre of mass, and the couple, so the static contacts take the turn's forces
        // (and the tyre springs their deflection) before t = 0.
        let inertia = (self.tyre.is_none() && self.initial_yaw_rate() != 0.0)
            .then(|| (self.inertial_forces(), self.inertial_couple()));
        let brake = pull != [0.0, 0.0] || preload.is_some() || inertia.is_some();
        if brake {
            self.lock_wheel_spin(true);
        }
        let couple = preload.map(|_| self.inertial_couple());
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
        if let Some((forces, couple)) = &inertia {
            for (h, force) in self.bodies.iter().zip(forces) {
                self.physics.bodies[*h].add_force(*force, true);
            }
            self.physics.bodies[self.chassis].add_torque(*couple, true);
        }
        Settling {
            preload: preload.zip(couple),
            held: preload.is_some() || inertia.is_some(),
            brake,
            initial,
        }
    }

    /// What the robot does before each physics step of the settle.
    pub(super) fn settle_step(&mut self, settling: &Settling) {
        // A force at a contact point puts a torque on its wheel, which Rapier keeps until
        // reset: reset every step, as `step` does.
        for w in &self.wheels {
            self.physics.bodies[w.body].reset_torques(false);
        }
        if let Some(law) = self.tyre {
            self.apply_tyre_forces(&law, [0.0, 0.0]);
        }
        if let Some((forces, couple)) = settling.preload {
            self.hold_preload(forces, couple);
        }
    }

    /// Ends the settle: the held forces and the brakes off, the bodies' initial velocities
    /// back, and under a tyre law each wheel's spin set to the initial slip at its contact.
    pub(super) fn finish_settle(&mut self, settling: &mut Settling, setup: &RunSetup) {
        if settling.held {
            for h in &self.bodies {
                let body = &mut self.physics.bodies[*h];
                body.reset_forces(true);
                body.reset_torques(true);
            }
        }
        if settling.brake {
            self.lock_wheel_spin(false);
        }
        let bodies = &mut self.physics.bodies;
        for (h, (linvel, angvel)) in self.bodies.iter().zip(settling.initial.drain(..)) {
            bodies[*h].set_linvel(linvel, true);
            bodies[*h].set_angvel(angvel, true);
        }
        if self.tyre.is_some() {
            self.set_contact_slip(setup.initial_slip.wheel);
        }
    }

    /// The couple (world, N·m) that stands in, at rest, for the rate of change of the robot's
    /// angular momentum in its initial motion: in a steady turn at yaw rate Ω every body's
    /// angular momentum L_b = I_b ω_b turns with the robot, dL/dt = Σ Ω × L_b, which the
    /// contacts must supply. For the wheels this is the gyroscopic moment of their spin,
    /// Ω I_s (γ̇_R + γ̇_L) ≈ 0.14 N·m in the tight turn: a roll moment that loads the outer
    /// wheel by ≈ 0.7 N, as the load model's 2 I_w u ω / R term does. Applied as −dL/dt.
    fn inertial_couple(&self) -> Vec3 {
        let bodies = &self.physics.bodies;
        let yaw_rate = bodies[self.chassis].angvel();
        let rate_of_momentum: Vec3 = (self.bodies.iter())
            .map(|h| {
                let b = &bodies[*h];
                let inertia = (b.mass_properties().local_mprops)
                    .transform_by(b.position())
                    .reconstruct_inertia_matrix();
                yaw_rate.cross(inertia * b.angvel())
            })
            .sum();
        -rate_of_momentum
    }

    /// The chassis' yaw rate (rad/s) in the initial motion.
    fn initial_yaw_rate(&self) -> f32 {
        self.physics.bodies[self.chassis].angvel().z
    }

    /// Each body's d'Alembert force (world, N) in a steady turn at the chassis' yaw rate Ω:
    /// −m_b Ω × v_b, v_b the velocity of its centre of mass.
    fn inertial_forces(&self) -> Vec<Vec3> {
        let bodies = &self.physics.bodies;
        let yaw_rate = bodies[self.chassis].angvel();
        (self.bodies.iter())
            .map(|h| -bodies[*h].mass() * yaw_rate.cross(bodies[*h].linvel()))
            .collect()
    }

    /// Adds `forces` (world, N) at the wheels' contact points and their sum, opposite, at the
    /// robot's centre of mass (on the chassis), with `couple` (world, N·m) on the chassis: no
    /// net force or moment about the vertical when the forces are a steady turn's, but the
    /// roll and pitch moments that move its loads.
    fn hold_preload(&mut self, forces: [Vec3; 2], couple: Vec3) {
        let com = self.robot_mass_properties().local_com;
        for (i, force) in forces.iter().enumerate() {
            let contact = self.contact_point(i);
            let wheel = &mut self.physics.bodies[self.wheels[i].body];
            wheel.add_force_at_point(*force, contact, true);
        }
        // A force off the body's centre adds a torque too: both are reset every step.
        let chassis = &mut self.physics.bodies[self.chassis];
        chassis.reset_forces(false);
        chassis.reset_torques(false);
        chassis.add_force_at_point(-(forces[0] + forces[1]), com, true);
        chassis.add_torque(couple, true);
    }

    /// Locks (or frees) each wheel's spin about its axle, the joints' ANG_X.
    fn lock_wheel_spin(&mut self, locked: bool) {
        for w in &self.wheels {
            if let Some(joint) = self.physics.impulse_joints.get_mut(w.joint, true) {
                joint.data.locked_axes.set(JointAxesMask::ANG_X, locked);
            }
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
        self.apply(torque);
        self.step_raw();
    }

    /// What [`Self::step`] does before the physics step: the motors' torques, the forces the
    /// simulator applies itself (tyre law, sliding friction, tyre springs, caster losses).
    pub fn apply(&mut self, torque: [f64; 2]) {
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
        if let Some(law) = self.tyre {
            self.apply_tyre_forces(&law, torque);
        } else if self.coulomb_sliding {
            self.apply_sliding_friction(torque);
        }
        if self.lateral_stiffness_per_load > 0.0 {
            self.update_lateral_springs();
        }
        self.update_caster_losses();
    }

    /// Advances one step with no change to the applied torques (for benchmarks).
    pub fn step_raw(&mut self) {
        self.physics.step_with_events(&self.friction_map, &());
        self.count_step();
    }

    /// Counts a physics step taken (the clock of [`Self::time`]).
    pub(super) fn count_step(&mut self) {
        self.steps += 1;
    }

    /// World poses of the robot's bodies, in [`RobotModel::bodies`] order.
    pub fn body_poses(&self) -> BodyPoses {
        self.bodies
            .iter()
            .map(|h| {
                let mut pose = from_pose(self.physics.bodies[*h].position());
                let [x, y] = self.friction_map.origin;
                pose.translation.x -= x;
                pose.translation.y -= y;
                pose
            })
            .collect()
    }

    /// Mutable access to the underlying Rapier world, for tests that add bodies. Not part of
    /// the library's interface: nothing else leaves this module as a Rapier type.
    #[doc(hidden)]
    pub fn rapier_mut(&mut self) -> &mut PhysicsWorld {
        &mut self.physics
    }

    /// The underlying Rapier world, for tests. Not part of the library's interface.
    #[doc(hidden)]
    pub fn rapier(&self) -> &PhysicsWorld {
        &self.physics
    }
}
