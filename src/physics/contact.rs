//! What the simulator adds to Rapier's contacts of the wheels, each step before Rapier solves
//! them: Coulomb's sliding friction for sliding wheels, and the compliant tyres' lateral springs.

use rapier3d::prelude::*;

use super::build::lateral_spring;
use super::world::World;

impl World {
    /// Each wheel's lateral spring to the load it carries now: k = (stiffness per load) × N,
    /// critically damped on the wheel's mass.
    pub(super) fn update_lateral_springs(&mut self) {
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
    pub(super) fn apply_sliding_friction(&mut self) {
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
                    .ground
                    .friction()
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
        let hooked = !self.friction_map.ground.friction().is_uniform_coulomb()
            || self.friction_map.sliding.iter().any(|s| *s);
        let hooks = if hooked {
            ActiveHooks::MODIFY_SOLVER_CONTACTS
        } else {
            ActiveHooks::empty()
        };
        let ground = &mut self.physics.colliders[self.friction_map.ground_collider];
        if ground.active_hooks() != hooks {
            ground.set_active_hooks(hooks);
        }
    }
}
