//! Coulomb's sliding friction of the sliding wheels, applied by the simulator each step before
//! Rapier solves the contacts, and limited so that it cannot reverse the slip it opposes.

use rapier3d::prelude::*;

use super::world::World;

impl World {
    /// Coulomb's sliding friction on each wheel whose contact slides faster than
    /// [`super::SLIDE_SPEED`] at the start of the step, along −v̂ (v the contact's velocity in
    /// the ground's tangent plane there), at the contact point, of magnitude
    ///
    /// ```text
    /// F = min(μ_k N, s / (K_v̂ dt)),   s = v̂·(v + Δv_τ),   K_v̂ = v̂ᵀ K v̂,
    /// ```
    ///
    /// with N of the last step, Δv_τ what the wheel's motor torque alone does to the contact's
    /// velocity in the step, and K the robot's compliance at the contact (its rigid body's, the
    /// wheel's spin, and its slide along the axle on a lateral spring: `compliance.rs`). That is μ_k N while the contact goes on sliding the
    /// same way, and the impulse that stops it in the step where it would stop: implicit Coulomb
    /// friction. (An explicit μ_k N changes the slip by μ_k N K dt in a step, 0.07 m/s at
    /// μ_k N = 32 N and dt = 1 ms, and reverses a slip that is about to end.) Where the torque
    /// alone stops or reverses the slip (s ≤ 0) the contact is Rapier's this step, to stick.
    /// The contact hook gives Rapier's contact μ = 0 while the simulator applies the friction.
    pub(super) fn apply_sliding_friction(&mut self, torque: [f64; 2]) {
        let dt = self.physics.integration_parameters.dt;
        // The robot's mass properties, summed once a step and only if a wheel slides.
        let mut robot: Option<MassProperties> = None;
        for (i, torque) in torque.into_iter().enumerate() {
            let (collider, body) = (self.wheels[i].collider, self.wheels[i].body);
            let contact = self.contact_point(i);
            let v = self.physics.bodies[body].velocity_at_point(contact);
            // In the ground's tangent plane at the contact (z = 0 on flat ground).
            let n = self.ground_normal(i);
            let tangential = self.in_tangent_plane(v, n);
            let speed = tangential.length();
            let normal = if speed as f64 > super::SLIDE_SPEED {
                self.along_normal(self.ground_contact_force(collider).0, n)
            } else {
                0.0
            };
            let mut force = Vec3::ZERO;
            if normal > 0.0 {
                let direction = tangential / speed;
                let (axle, spin_inertia) = self.spin_axis_and_inertia(i);
                let lever = contact - self.physics.bodies[body].center_of_mass();
                let spin_up = axle * (torque as f32 * dt / spin_inertia);
                let to_stop = direction.dot(tangential + spin_up.cross(lever));
                if to_stop > 0.0 {
                    let robot = robot.get_or_insert_with(|| self.robot_mass_properties());
                    let compliance = self.rigid_compliance(contact, contact, robot)
                        + self.spin_compliance(i, contact, (axle, spin_inertia))
                        + self.slide_compliance(i, axle);
                    let compliance = direction.dot(compliance * direction);
                    let (x, y) = self.friction_map.local(contact);
                    let friction = self.friction_map.ground.friction().friction_at(x, y);
                    let sliding = friction.mu_kinetic as f32 * normal;
                    force = direction * -sliding.min(to_stop / (compliance * dt));
                }
            }
            let sliding = force != Vec3::ZERO;
            let wheel = &mut self.physics.bodies[body];
            wheel.reset_forces(false);
            if sliding {
                wheel.add_force_at_point(force, contact, true);
            }
            self.friction_map.sliding[i] = sliding;
            self.applied_friction[i] = force;
        }
        self.update_contact_hook();
    }
}
