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

    /// Where wheel `i` touches the ground: on flat ground (top face at z = 0) below the wheel
    /// centre; on a relief at R + d/2 from the centre against the contact's normal n
    /// ([`Self::ground_normal`]), d ≤ 0 the deepest point's signed distance.
    ///
    /// NOTE: contacts are soft, so a loaded wheel sinks δ ≈ 0.3 mm into the ground; the solver
    /// holds the midpoint of the two surfaces' points still, δ/2 below the surface. Measuring
    /// slip at the wheel's deepest point (or at the surface) instead reads a false κ ≈ ±0.2 % in
    /// pure rolling.
    pub(super) fn contact_point(&self, i: usize) -> Vec3 {
        let w = &self.wheels[i];
        let centre = self.physics.bodies[w.body].translation();
        if !self.on_relief {
            let bottom = centre.z - w.radius as f32;
            let top = self.friction_map.ground.terrain().top() as f32;
            let contact_z = if bottom < top {
                (bottom + top) / 2.0
            } else {
                bottom
            };
            return Vec3::new(centre.x, centre.y, contact_z);
        }
        let (n, depth) = self.ground_normal_and_depth(i);
        centre - n * (w.radius as f32 + depth.min(0.0) / 2.0)
    }

    /// The ground's unit normal at wheel `i`'s contact, out of the ground: z on flat ground;
    /// on a relief the manifolds' normals weighted by their normal impulses (a wheel on a
    /// grid edge touches two triangles), else the deepest's, else the terrain's under the
    /// wheel centre.
    pub(super) fn ground_normal(&self, i: usize) -> Vec3 {
        if self.on_relief {
            self.ground_normal_and_depth(i).0
        } else {
            Vec3::Z
        }
    }

    /// [`Self::ground_normal`] and the deepest contact point's signed distance (m, < 0 in
    /// penetration; 0 without contact).
    fn ground_normal_and_depth(&self, i: usize) -> (Vec3, f32) {
        let collider = self.wheels[i].collider;
        let (mut weighted, mut deepest, mut depth) = (Vec3::ZERO, None, f32::INFINITY);
        for pair in self.physics.narrow_phase.contact_pairs_with(collider) {
            let Some(rigid) = pair.rigid() else { continue };
            // The manifold normal points from collider 1 to collider 2.
            let up = if pair.collider1 == collider {
                -1.0
            } else {
                1.0
            };
            for manifold in &rigid.manifolds {
                let n = manifold.data.normal * up;
                for point in &manifold.points {
                    weighted += n * point.data.impulse.max(0.0);
                    if point.dist < depth {
                        (depth, deepest) = (point.dist, Some(n));
                    }
                }
            }
        }
        let normal = weighted.try_normalize().or(deepest).unwrap_or_else(|| {
            self.ground_normal_under(self.physics.bodies[self.wheels[i].body].translation())
        });
        (normal, if depth.is_finite() { depth } else { 0.0 })
    }

    /// The terrain's normal under the world point `p` (z off the ground and on flat ground).
    pub(super) fn ground_normal_under(&self, p: Vec3) -> Vec3 {
        let (x, y) = self.friction_map.local(p);
        let terrain = self.friction_map.ground.terrain();
        match terrain.under(x, y) {
            Some(g) if self.on_relief => super::convert::to_vec3(&g.normal),
            _ => Vec3::Z,
        }
    }

    /// The component of `v` along the ground's normal `n`: v·n on a relief, v_z on flat ground
    /// (n = z there, and the arithmetic of before the relief, bit for bit).
    pub(super) fn along_normal(&self, v: Vec3, n: Vec3) -> f32 {
        if self.on_relief { v.dot(n) } else { v.z }
    }

    /// `v` in the ground's tangent plane of normal `n`: v − (v·n) n on a relief, (v_x, v_y, 0)
    /// on flat ground.
    pub(super) fn in_tangent_plane(&self, v: Vec3, n: Vec3) -> Vec3 {
        if self.on_relief {
            v - n * v.dot(n)
        } else {
            Vec3::new(v.x, v.y, 0.0)
        }
    }

    /// The components of `force` along and across the ground of normal `n` in the frame of
    /// `heading` projected on it: (normal, along the heading, along n × heading), with that
    /// frame's heading and lateral axes. On flat ground, (f_z, f·h, f·(z × h)) exactly.
    pub(super) fn ground_frame(&self, n: Vec3, heading: Vec3) -> (Vec3, Vec3) {
        if !self.on_relief {
            return (heading, Vec3::Z.cross(heading));
        }
        let along = (heading - n * n.dot(heading)).normalize_or(heading);
        (along, n.cross(along))
    }

    /// The normal of the ground the robot stands on: of the plane through the ground under its
    /// two wheels' contacts and its caster (a step under Q alone is not the ground it stands
    /// on); the ground's under Q where the three are in a line.
    fn footprint_normal(&self) -> Vec3 {
        let terrain = self.friction_map.ground.terrain();
        let on_ground = |p: Vec3| {
            let (x, y) = self.friction_map.local(p);
            let h = terrain.under(x, y).map_or(0.0, |g| g.height);
            nalgebra::Vector3::new(x, y, h)
        };
        let caster = (self.caster_colliders.first())
            .map(|c| self.physics.colliders[*c].position().translation)
            .unwrap_or_else(|| self.physics.bodies[self.chassis].translation());
        let [right, left, caster] =
            [self.contact_point(0), self.contact_point(1), caster].map(on_ground);
        let n = (left - right).cross(&(caster - right));
        let n = if n.z < 0.0 { -n } else { n };
        match n.try_normalize(1e-9) {
            Some(n) => super::convert::to_vec3(&n),
            None => Vec3::Z,
        }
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
        let v_q = chassis.velocity_at_point(q);
        let chassis_angvel = chassis.angvel();

        let mut wheels = [WheelMeasurement::default(); 2];
        for (i, w) in self.wheels.iter().enumerate() {
            let body = &bodies[w.body];
            let axis = body.rotation() * w.drive_axis_in_body;
            let spin = (body.angvel() - chassis_angvel).dot(axis) as f64;
            let contact = self.contact_point(i);
            // Slip and forces in the ground's tangent plane at the contact.
            let n = self.ground_normal(i);
            let (heading, axle) = self.ground_frame(n, heading);
            let v_c = body.velocity_at_point(contact);
            let slip_long = -(v_c.dot(heading)) as f64;
            let slip_lat = v_c.dot(axle) as f64;
            let ground_speed = body.linvel().dot(heading) as f64;
            let (force, touching) = self.ground_contact_force(w.collider);
            // Sliding friction the simulator applied itself (`physics.coulomb_sliding`).
            let force = force + self.applied_friction[i];
            let normal_force = self.along_normal(force, n);
            wheels[i] = WheelMeasurement {
                spin_rate: spin,
                ground_speed,
                normal_force: normal_force as f64,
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
        // The chassis against the ground it stands on: its tilt from the ground's normal, its
        // heading's frame in the ground's tangent plane, and the grade along it.
        let ground_up = if self.on_relief {
            self.footprint_normal()
        } else {
            Vec3::Z
        };
        let (along, across) = self.ground_frame(ground_up, heading);
        let plumb = -self.physics.gravity.normalize_or(-Vec3::Z);
        let tilt_cos = self.along_normal(up, ground_up);
        let caster_normal = self.along_normal(caster_force, ground_up);
        Measurement {
            t: self.time(),
            x,
            y,
            z: q.z as f64,
            theta: (heading.y as f64).atan2(heading.x as f64),
            tilt: (tilt_cos.clamp(-1.0, 1.0) as f64).acos(),
            grade: (along.dot(plumb).clamp(-1.0, 1.0) as f64).asin(),
            v: v_q.dot(along) as f64,
            lateral: v_q.dot(across) as f64,
            omega: self.along_normal(chassis_angvel, ground_up) as f64,
            wheels,
            caster_normal_force: caster_normal as f64,
            caster_friction_long: caster_force.dot(along) as f64,
            caster_friction_lat: caster_force.dot(across) as f64,
            caster_swivel_angle: self.swivel_angle(),
        }
    }
}
