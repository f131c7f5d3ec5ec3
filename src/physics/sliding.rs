//! Coulomb's sliding friction of the sliding wheels, applied by the simulator each step before
//! Rapier solves the contacts, and limited so that it cannot reverse the slip it opposes.

use rapier3d::prelude::*;

use super::world::World;

impl World {
    /// Coulomb's sliding friction on each wheel whose contact slides faster than
    /// [`super::SLIDE_SPEED`] at the start of the step, along −v̂ (v the contact's tangential
    /// velocity), at the contact point, of magnitude
    ///
    /// ```text
    /// F = min(μ_k N, s / (K_v̂ dt)),   s = v̂·(v + Δv_τ),   K_v̂ = v̂ᵀ K v̂,
    /// ```
    ///
    /// with N of the last step, Δv_τ what the wheel's motor torque alone does to the contact's
    /// velocity in the step, and K the robot's compliance at the contact
    /// ([`World::contact_compliance`]). That is μ_k N while the contact goes on sliding the same
    /// way, and the impulse that stops it in the step where it would stop: implicit Coulomb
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
            let tangential = Vec3::new(v.x, v.y, 0.0);
            let speed = tangential.length();
            let normal = if speed as f64 > super::SLIDE_SPEED {
                self.ground_contact_force(collider).0.z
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
                    let compliance =
                        self.contact_compliance(i, contact, robot, (axle, spin_inertia));
                    let compliance = direction.dot(compliance * direction);
                    let friction = self
                        .friction_map
                        .ground
                        .friction()
                        .friction_at(contact.x as f64, contact.y as f64);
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

    /// How the robot's velocity at wheel `i`'s contact point answers an impulse P there:
    /// Δv = K P, with
    ///
    /// ```text
    /// K = 1/M − [r]ₓ I⁻¹ [r]ₓ  +  (a × ρ)(a × ρ)ᵀ / I_a  (+ a aᵀ / m_w with lateral springs),
    /// ```
    ///
    /// the robot as one rigid body (mass M, inertia I about its centre of mass, r from there to
    /// the contact), the wheel's spin about its axle a (inertia I_a, ρ from the wheel's centre
    /// to the contact), and the wheel's slide along the axle when it rides on a spring. The
    /// other contacts only stiffen the robot, so K is an upper bound: the friction it stops a
    /// slip with never overshoots.
    ///
    /// `robot` is [`World::robot_mass_properties`], `(axle, spin_inertia)` the wheel's
    /// [`World::spin_axis_and_inertia`].
    fn contact_compliance(
        &self,
        i: usize,
        contact: Vec3,
        robot: &MassProperties,
        (axle, spin_inertia): (Vec3, f32),
    ) -> Mat3 {
        let r = cross_matrix(contact - robot.local_com);
        let rigid = Mat3::from_diagonal(Vec3::splat(robot.inv_mass))
            - r * robot.reconstruct_inverse_inertia_matrix() * r;
        let wheel = &self.physics.bodies[self.wheels[i].body];
        let arm = axle.cross(contact - wheel.center_of_mass());
        let spin = outer(arm, arm) * (1.0 / spin_inertia);
        let slide = if self.lateral_stiffness_per_load > 0.0 {
            outer(axle, axle) * wheel.mass_properties().local_mprops.inv_mass
        } else {
            Mat3::ZERO
        };
        rigid + spin + slide
    }

    /// The mass properties of all the robot's bodies together, in the world frame.
    fn robot_mass_properties(&self) -> MassProperties {
        let bodies = &self.physics.bodies;
        (self.bodies.iter())
            .map(|h| {
                let b = &bodies[*h];
                b.mass_properties().local_mprops.transform_by(b.position())
            })
            .sum()
    }

    /// Wheel `i`'s axle (world, unit) and its moment of inertia about it (kg·m²).
    fn spin_axis_and_inertia(&self, i: usize) -> (Vec3, f32) {
        let w = &self.wheels[i];
        let body = &self.physics.bodies[w.body];
        let local = w.drive_axis_in_body.normalize();
        let inertia = body
            .mass_properties()
            .local_mprops
            .reconstruct_inertia_matrix();
        (body.rotation() * local, local.dot(inertia * local))
    }
}

/// [v]ₓ, the matrix of v × ·.
fn cross_matrix(v: Vec3) -> Mat3 {
    Mat3::from_cols(
        Vec3::new(0.0, v.z, -v.y),
        Vec3::new(-v.z, 0.0, v.x),
        Vec3::new(v.y, -v.x, 0.0),
    )
}

/// a bᵀ.
fn outer(a: Vec3, b: Vec3) -> Mat3 {
    Mat3::from_cols(a * b.x, a * b.y, a * b.z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cross_matrix_crosses_and_the_outer_product_projects() {
        let (r, v) = (Vec3::new(0.3, -1.2, 2.0), Vec3::new(-0.7, 0.4, 1.1));
        assert!((cross_matrix(r) * v - r.cross(v)).length() < 1e-6);
        // −[r]ₓ[r]ₓ v = |r|² v − r (r·v): the rigid-body compliance about a point.
        let lhs = -(cross_matrix(r) * cross_matrix(r)) * v;
        assert!((lhs - (v * r.length_squared() - r * r.dot(v))).length() < 1e-5);
        assert!((outer(r, v) * v - r * v.length_squared()).length() < 1e-6);
    }
}
