//! What the physics measures: pose and velocity of Q, wheel spin, contact forces and slip,
//! read from the Rapier state after a step.

use rapier3d::prelude::*;

use super::convert::from_vec3;
use super::world::World;
use crate::measurement::{Measurement, WheelMeasurement};

impl World {
    /// Sum of contact forces on a collider from every collider it touches (for the wheels and
    /// the caster: the ground; contacts within the robot are off), world frame, and whether
    /// any contact is active.
    pub(super) fn ground_contact_force(&self, collider: ColliderHandle) -> (Vec3, bool) {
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

    /// Where wheel `i` touches flat ground (top face at z = 0): below the wheel centre.
    ///
    /// NOTE: contacts are soft, so a loaded wheel sinks δ ≈ 0.3 mm into the ground; the solver
    /// holds the midpoint of the two surfaces' points still, δ/2 below the surface. Measuring
    /// slip at the wheel's deepest point (or at the surface) instead reads a false κ ≈ ±0.2 % in
    /// pure rolling.
    pub(super) fn contact_point(&self, i: usize) -> Vec3 {
        let w = &self.wheels[i];
        let centre = self.physics.bodies[w.body].translation();
        let bottom = centre.z - w.radius as f32;
        let top = self.friction_map.ground.terrain().top() as f32;
        let contact_z = if bottom < top {
            (bottom + top) / 2.0
        } else {
            bottom
        };
        Vec3::new(centre.x, centre.y, contact_z)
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
            let axis = body.rotation() * w.drive_axis_in_body;
            let spin = (body.angvel() - chassis_angvel).dot(axis) as f64;
            let contact = self.contact_point(i);
            let v_c = body.velocity_at_point(contact);
            let slip_long = -(v_c.dot(heading)) as f64;
            let slip_lat = v_c.dot(axle) as f64;
            let ground_speed = body.linvel().dot(heading) as f64;
            let (force, touching) = self.ground_contact_force(w.collider);
            // Sliding friction the simulator applied itself (`physics.coulomb_sliding`).
            let force = force + self.applied_friction[i];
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
                slip_ratio: self
                    .slip
                    .slip_ratio(slip_long, w.radius * spin, ground_speed),
                in_contact: touching,
                contact_point: {
                    let (x, y) = self.friction_map.local(contact);
                    nalgebra::Vector3::new(x, y, contact.z as f64)
                },
                contact_force: from_vec3(force),
                surface_mu: {
                    let (x, y) = self.friction_map.local(contact);
                    self.friction_map.ground.friction().mu_at(x, y)
                },
            };
        }
        let caster_force = self
            .caster_colliders
            .iter()
            .fold(Vec3::ZERO, |sum, c| sum + self.ground_contact_force(*c).0);
        let (x, y) = self.friction_map.local(q);
        Measurement {
            t: self.time(),
            x,
            y,
            z: q.z as f64,
            theta: (heading.y as f64).atan2(heading.x as f64),
            tilt: (up.z.clamp(-1.0, 1.0) as f64).acos(),
            v: v_q.dot(heading) as f64,
            lateral: v_q.dot(axle) as f64,
            omega: chassis_angvel.z as f64,
            wheels,
            caster_normal_force: caster_force.z as f64,
            caster_friction_long: caster_force.dot(heading) as f64,
            caster_friction_lat: caster_force.dot(axle) as f64,
            caster_swivel_angle: self.swivel_angle(),
        }
    }
}
