//! The friction map as a Rapier contact hook: per-contact μ from the [`FrictionMap`], static or
//! kinetic by the contact's slip.

use std::sync::Arc;

use rapier3d::prelude::*;

#[cfg(doc)]
use crate::ground::FrictionMap;
use crate::ground::Ground;

/// Tangential contact speed below which a contact counts as sticking and gets μ_s; above,
/// μ_k (m/s). Drake's stiction tolerance.
pub const STICTION_SPEED: f64 = 1e-3;

/// Slip speed of a wheel contact above which, with `physics.coulomb_sliding`, its sliding
/// friction is applied by the simulator rather than solved by Rapier (m/s).
///
/// NOTE: measured on this robot (docs/design.md#sliding-friction-fix): an unclipped μ_k N
/// reversed a slip ending below 5 mm/s, and one ending at 2 cm/s above μ_k N ≈ 25 N. The force
/// is now clipped to the impulse that stops the slip (`sliding.rs`), and this speed only says
/// who holds a slow slip: Rapier's contact, whose direction is off by up to 5° there.
pub const SLIDE_SPEED: f64 = 0.02;

/// Each ground contact manifold gets the μ of the map at its contact point, times the robot
/// collider's own factor (its `friction`): μ_s while the contact sticks (tangential speed below
/// [`STICTION_SPEED`] at the start of the step), μ_k while it slides.
pub(super) struct SurfaceFriction {
    pub(super) ground_collider: ColliderHandle,
    pub(super) ground: Arc<Ground>,
    /// The wheels' colliders, `[right, left]`.
    pub(super) wheels: [ColliderHandle; 2],
    /// Wheels whose sliding friction the simulator applies this step: Rapier gives them μ = 0.
    pub(super) sliding: [bool; 2],
    /// Where the scene's origin lies in the Rapier world (m): (0, 0) but in a batch, whose
    /// robots stand apart ([`super::batch`]).
    pub(super) origin: [f64; 2],
}

impl SurfaceFriction {
    /// A point of the Rapier world in the scene's frame: its (x, y) on the ground's map (m).
    pub(super) fn local(&self, p: Vec3) -> (f64, f64) {
        (p.x as f64 - self.origin[0], p.y as f64 - self.origin[1])
    }
}

impl PhysicsHooks for SurfaceFriction {
    fn modify_solver_contacts(&self, context: &mut ContactModificationContext) {
        let (other, other_body) = if context.collider1 == self.ground_collider {
            (context.collider2, context.rigid_body2)
        } else if context.collider2 == self.ground_collider {
            (context.collider1, context.rigid_body1)
        } else {
            return;
        };
        let factor = context.colliders.get(other).map_or(1.0, |c| c.friction());
        let body_velocity = other_body.and_then(|h| context.bodies.get(h));
        let applied_by_us = (0..2).any(|i| self.sliding[i] && self.wheels[i] == other);
        let Some(manifold) = context.rigid_mut() else {
            return;
        };
        if applied_by_us {
            *manifold.friction = 0.0;
            return;
        }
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
        let (x, y) = self.local(centre);
        let friction = self.ground.friction().friction_at(x, y);
        let sliding = body_velocity.is_some_and(|b| {
            let v = b.velocity_at_point(centre);
            let normal = *manifold.normal;
            (v - normal * v.dot(normal)).length() as f64 > STICTION_SPEED
        });
        let mu = if sliding {
            friction.mu_kinetic
        } else {
            friction.mu_static
        };
        *manifold.friction = mu as f32 * factor;
    }
}
