//! The tyre law's forces on the wheels, applied by the simulator each step before Rapier solves
//! the contacts; Rapier's contact then carries only the normal force (μ = 0 in the hook).

use nalgebra::{Matrix2, Vector2};
use rapier3d::prelude::*;

use super::world::World;
use crate::tyre::TyreLaw;
use crate::tyre::implicit::{TyreContact, tyre_forces};

impl World {
    /// Each wheel's tangential force from the tyre law at the slip the step ends with
    /// ([`crate::tyre::implicit`]), at its contact point: the contact velocity without tyre
    /// forces is today's plus what the motor torque (τ a dt / I_a about the axle) and gravity
    /// along the ground do in the step, in the wheel's frame at the end of the step: turned by
    /// ω dt, where the centre's velocity u_i reads u_i ω dt further out (which the force m u ω
    /// of a steady turn takes back) and the spin's R γ̇ turns with the wheel; N is the contact's normal force of the last
    /// step; K is the robot's in the plane ([`World::planar_compliance`]) plus each wheel's spin
    /// at its own contact.
    pub(super) fn apply_tyre_forces(&mut self, law: &TyreLaw, torque: [f64; 2]) {
        let dt = self.physics.integration_parameters.dt;
        let robot = self.robot_mass_properties();
        let chassis = &self.physics.bodies[self.chassis];
        let forward = chassis.rotation() * self.forward_in_chassis;
        let chassis_angvel = chassis.angvel();
        // The plane of the law: z = 0 on flat ground; on a relief the tangent plane of the
        // wheels' mean contact normal.
        let up = if self.on_relief {
            (self.ground_normal(0) + self.ground_normal(1)).normalize_or(Vec3::Z)
        } else {
            Vec3::Z
        };
        let onto = |v: Vec3| self.in_tangent_plane(v, up);
        let now = onto(forward).normalize_or(Vec3::X);
        let yaw_rate = self.along_normal(chassis_angvel, up);
        let (sin, cos) = (yaw_rate * dt).sin_cos();
        let heading = now * cos + up.cross(now) * sin;
        let lateral = up.cross(heading);
        let frame = |v: Vec3| Vector2::new(v.dot(heading) as f64, v.dot(lateral) as f64);
        let frame_now = |v: Vec3| Vector2::new(v.dot(now) as f64, v.dot(up.cross(now)) as f64);
        let along = onto(self.physics.gravity);

        let points = [self.contact_point(0), self.contact_point(1)];
        let wheel = |i: usize| {
            let (axle, spin_inertia) = self.spin_axis_and_inertia(i);
            let w = &self.wheels[i];
            let body = &self.physics.bodies[w.body];
            let lever = points[i] - body.center_of_mass();
            let spin_up = axle * (torque[i] as f32 * dt / spin_inertia);
            // The centre's velocity keeps its world direction over the step, the spin's
            // contribution turns with the wheel.
            let free = frame(body.linvel() + along * dt)
                + frame_now((body.angvel() + spin_up).cross(lever));
            let rolling = w.radius * (body.angvel() - chassis_angvel).dot(axle) as f64;
            let ground_speed = body.linvel().dot(heading) as f64;
            let (force, touching) = self.ground_contact_force(w.collider);
            let (x, y) = self.friction_map.local(points[i]);
            let friction = (self.friction_map.ground.friction()).friction_at(x, y);
            let contact = TyreContact {
                free_velocity: free,
                reference_speed: law.reference_speed(rolling, ground_speed),
                normal: if touching {
                    (self.along_normal(force, up) as f64).max(0.0)
                } else {
                    0.0
                },
                friction,
            };
            (
                contact,
                self.spin_compliance(i, points[i], (axle, spin_inertia)),
            )
        };
        let [(right, spin_right), (left, spin_left)] = [wheel(0), wheel(1)];
        let (contacts, spin) = ([right, left], [spin_right, spin_left]);
        let basis = [heading, lateral];
        let compliance = [0, 1].map(|i| {
            [0, 1].map(|j| {
                let mut k = self.planar_compliance(points[i], points[j], &robot);
                if i == j {
                    k += spin[i];
                }
                Matrix2::from_fn(|r, c| basis[r].dot(k * basis[c]) as f64)
            })
        });
        let forces = tyre_forces(law, &contacts, &compliance, dt as f64);
        for (i, f) in forces.iter().enumerate() {
            let force = heading * f.x as f32 + lateral * f.y as f32;
            let wheel = &mut self.physics.bodies[self.wheels[i].body];
            wheel.reset_forces(false);
            wheel.add_force_at_point(force, points[i], true);
            self.applied_friction[i] = force;
        }
        // The law carries the whole tangential force: Rapier's contact only the normal.
        self.friction_map.sliding = [true, true];
        self.update_contact_hook();
    }
}
