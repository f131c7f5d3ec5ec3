//! How the robot's velocity at a wheel's contact answers an impulse at a contact: the
//! compliance the simulator's own friction (Coulomb sliding, the tyre laws) is implicit with.

use rapier3d::prelude::*;

use super::world::World;

impl World {
    /// K of the robot as one rigid body, from an impulse P at `from` to the velocity at `at`:
    /// Δv = K P with
    ///
    /// ```text
    /// K = 1/M − [r_at]ₓ I⁻¹ [r_from]ₓ,
    /// ```
    ///
    /// M the robot's mass, I its inertia about its centre of mass, r from there to each point.
    /// The contacts and joints are left out: they only stiffen it, so a friction sized by this K
    /// never overshoots. `robot` is [`World::robot_mass_properties`].
    pub(super) fn rigid_compliance(&self, at: Vec3, from: Vec3, robot: &MassProperties) -> Mat3 {
        let r_at = cross_matrix(at - robot.local_com);
        let r_from = cross_matrix(from - robot.local_com);
        Mat3::from_diagonal(Vec3::splat(robot.inv_mass))
            - r_at * robot.reconstruct_inverse_inertia_matrix() * r_from
    }

    /// K of the robot moving in the ground plane, between horizontal impulses: Δv = K P with
    ///
    /// ```text
    /// K = 1/M + (ẑ × r_at)(ẑ × r_from)ᵀ / I_z,
    /// ```
    ///
    /// r the horizontal offsets from the centre of mass, I_z the robot's yaw inertia about it.
    /// The ground's normal contacts hold roll and pitch (a force below the centre of mass
    /// shifts the loads, not the velocity), so the planar K is the one the robot answers with,
    /// and the one the analytic model has (J M⁻¹ Jᵀ): the tyre law sees the slip the step ends
    /// with, not an upper bound of it. (With [`World::rigid_compliance`] the tight turn's
    /// lateral slip was 6.3 mm/s above the law's, every step.)
    pub(super) fn planar_compliance(&self, at: Vec3, from: Vec3, robot: &MassProperties) -> Mat3 {
        let horizontal = |p: Vec3| {
            let r = p - robot.local_com;
            Vec3::new(-r.y, r.x, 0.0)
        };
        let inertia = robot.reconstruct_inertia_matrix();
        let yaw = Vec3::Z.dot(inertia * Vec3::Z);
        let mass = Mat3::from_diagonal(Vec3::new(robot.inv_mass, robot.inv_mass, 0.0));
        mass + outer(horizontal(at), horizontal(from)) * (1.0 / yaw)
    }

    /// What wheel `i`'s spin about its axle a adds to the compliance at its own contact
    /// `contact`: (a × ρ)(a × ρ)ᵀ / I_a, ρ from the wheel's centre to the contact, I_a its spin
    /// inertia. `(axle, spin_inertia)` is [`World::spin_axis_and_inertia`].
    pub(super) fn spin_compliance(
        &self,
        i: usize,
        contact: Vec3,
        (axle, spin_inertia): (Vec3, f32),
    ) -> Mat3 {
        let wheel = &self.physics.bodies[self.wheels[i].body];
        let arm = axle.cross(contact - wheel.center_of_mass());
        outer(arm, arm) * (1.0 / spin_inertia)
    }

    /// What wheel `i`'s slide along its axle `axle` adds where it rides on a lateral spring
    /// (rigid tyres with `physics.lateral_stiffness_per_load` > 0): a aᵀ / m_w.
    pub(super) fn slide_compliance(&self, i: usize, axle: Vec3) -> Mat3 {
        if self.lateral_stiffness_per_load > 0.0 {
            let wheel = &self.physics.bodies[self.wheels[i].body];
            outer(axle, axle) * wheel.mass_properties().local_mprops.inv_mass
        } else {
            Mat3::ZERO
        }
    }

    /// The mass properties of all the robot's bodies together, in the world frame.
    pub(super) fn robot_mass_properties(&self) -> MassProperties {
        let bodies = &self.physics.bodies;
        (self.bodies.iter())
            .map(|h| {
                let b = &bodies[*h];
                b.mass_properties().local_mprops.transform_by(b.position())
            })
            .sum()
    }

    /// Wheel `i`'s axle (world, unit) and its moment of inertia about it (kg·m²).
    pub(super) fn spin_axis_and_inertia(&self, i: usize) -> (Vec3, f32) {
        let w = &self.wheels[i];
        let body = &self.physics.bodies[w.body];
        let local = w.drive_axis_in_body.normalize();
        let inertia = body
            .mass_properties()
            .local_mprops
            .reconstruct_inertia_matrix();
        (body.rotation() * local, local.dot(inertia * local))
    }

    /// Switches the contact hook of the robot's ground contacts on while it has work: a
    /// friction map, or a wheel whose friction the simulator applies (Rapier's narrow phase
    /// never recycles the contacts of a hooked pair, so it is off otherwise), or always where
    /// the ground collider's own μ is another robot's (a batch). The switch is on
    /// the robot's own colliders, so that in a batch each robot switches only its contacts.
    pub(super) fn update_contact_hook(&mut self) {
        let hooked = self.foreign_ground
            || !self.friction_map.ground.friction().is_uniform_coulomb()
            || self.friction_map.sliding.iter().any(|s| *s);
        if hooked == self.hooked {
            return;
        }
        let hooks = if hooked {
            ActiveHooks::MODIFY_SOLVER_CONTACTS
        } else {
            ActiveHooks::empty()
        };
        for c in &self.colliders {
            self.physics.colliders[*c].set_active_hooks(hooks);
        }
        self.hooked = hooked;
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
