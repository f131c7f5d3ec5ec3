//! The compliant tyres' lateral springs, set each step before Rapier solves the contacts.

use rapier3d::prelude::*;

use super::build::lateral_spring;
use super::world::World;

impl World {
    /// Each wheel's lateral spring to the load it carries now: k = (stiffness per load) × N,
    /// critically damped on the wheel's mass.
    pub(super) fn update_lateral_springs(&mut self) {
        for i in 0..2 {
            let force = self.ground_contact_force(self.wheels[i].collider).0;
            let normal = self.along_normal(force, self.ground_normal(i));
            let normal = (normal as f64).max(0.0);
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
}
