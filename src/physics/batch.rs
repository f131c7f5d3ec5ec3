//! Batched worlds: the robots of many runs in one Rapier world, stepped at once.
//!
//! Each robot stands on its own spot of one shared ground, a grid cell apart (its origin),
//! and touches nothing but the ground: its colliders are in collision groups that no other
//! robot's colliders accept. A robot keeps its own [`World`] (handles, friction map, tyre law,
//! sliding friction, measurement), which reads and writes only its own bodies; the robots take
//! turns holding the shared Rapier world ([`WorldBatch::lend`], a pointer swap) for what they
//! do before a step and for their measurement, and [`WorldBatch::step`] advances them all,
//! with one contact hook that gives each contact the μ of its own robot's map.
//!
//! Determinism: a batch of one is today's world bit for bit. In a larger batch a robot's run
//! depends on the batch it is in (Rapier packs the constraints of several robots into its
//! SIMD lanes, which changes the order of a robot's own constraints in the solver sweep, and
//! the robot's coordinates are offset in f32): the same on every rerun, within the bound
//! `docs/batch.md` states of the run alone.

use rapier3d::prelude::*;

use super::build::{collider_for, insert_ground};
use super::friction::SurfaceFriction;
use super::params::PhysicsParams;
use super::world::{World, new_physics, settle_steps};
use crate::robot::RobotModel;
use crate::setup::RunSetup;

/// Collision group of every robot collider in a batch; no robot collider accepts it.
const BATCH_ROBOT_GROUP: Group = Group::GROUP_30;

/// Space kept between two robots' reaches (m).
const CLEARANCE: f64 = 1.0;

/// Why runs cannot share one world.
#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    /// Their worlds step differently: Rapier's parameters and gravity are one per world.
    #[error(
        "run {index} cannot share a world with run 0: its {what} differs ({this} against {first}); batch runs of one dt, substeps, warmstart, friction_in_bias_pass and gravity (slope)"
    )]
    Incompatible {
        /// The run's index in the batch.
        index: usize,
        /// What differs.
        what: &'static str,
        /// Its value.
        this: String,
        /// Run 0's.
        first: String,
    },
    /// No runs.
    #[error("a batch needs at least one run")]
    Empty,
    /// A run on a relief: the robots of a batch share one flat ground.
    #[error(
        "run {index} stands on a relief (ground ramps, humps, steps or a height map): batched robots share one flat ground; run it alone"
    )]
    Relief {
        /// The run's index in the batch.
        index: usize,
    },
}

/// One robot to put into a batch.
pub struct BatchEntry<'a> {
    /// Its run's setup.
    pub setup: &'a RunSetup<'a>,
    /// Its scene's `[robot]` table.
    pub robot: &'a crate::robot::RobotSpec,
    /// Its scene's `[physics]` table.
    pub params: &'a PhysicsParams,
}

/// The shared Rapier world of a batch (while no robot holds it), and which robot owns which
/// collider.
pub struct WorldBatch {
    physics: Box<PhysicsWorld>,
    /// Robot slot of each collider, by the collider's arena index (`usize::MAX`: none).
    owner: Vec<usize>,
    ground_collider: ColliderHandle,
    /// The grid's pitch (m).
    spacing: f64,
}

impl WorldBatch {
    /// Builds the robots of `entries` into one world, each on its own grid cell, and settles
    /// them together. The robots come back in `entries`' order, to be stepped by [`Self::step`].
    pub fn new(entries: &[BatchEntry]) -> Result<(WorldBatch, Vec<World>), BatchError> {
        let first = entries.first().ok_or(BatchError::Empty)?;
        check_compatible(entries)?;
        let reach = entries
            .iter()
            .map(|e| reach(e.setup.model))
            .fold(0.0, f64::max);
        let pitch = spacing(reach);
        let origins = grid(entries.len(), pitch);
        let far = origins
            .iter()
            .map(|[x, y]| x.abs().max(y.abs()))
            .fold(0.0, f64::max);
        let ground_half_size = far
            + entries
                .iter()
                .map(|e| e.setup.ground.terrain().half_size())
                .fold(0.0, f64::max);

        let gravity = first.setup.ground.terrain().gravity();
        let mut physics = Box::new(new_physics(first.params, gravity));
        let ground_collider =
            insert_ground(&mut physics, &first.setup.ground, Some(ground_half_size));
        let mut batch = WorldBatch {
            physics: Box::new(PhysicsWorld::new()),
            owner: Vec::new(),
            ground_collider,
            spacing: pitch,
        };
        let mut robots = Vec::with_capacity(entries.len());
        for (slot, (e, origin)) in entries.iter().zip(origins).enumerate() {
            let world = World::build(physics, ground_collider, e.setup, e.robot, e.params, origin);
            physics = keep_apart(world, slot, &mut batch.owner, &mut robots);
        }
        batch.physics = physics;

        let mut settling: Vec<_> = (robots.iter_mut())
            .zip(entries)
            .map(|(r, e)| batch.lend(r, robot, |w| w.begin_settle(e.setup)))
            .collect();
        for _ in 0..settle_steps(first.params.dt) {
            for (r, s) in robots.iter_mut().zip(&settling) {
                batch.lend(r, robot, |w| w.settle_step(s));
            }
            batch.step_physics(robots.iter());
        }
        for ((r, s), e) in robots.iter_mut().zip(&mut settling).zip(entries) {
            batch.lend(r, robot, |w| w.finish_settle(s, e.setup));
        }
        Ok((batch, robots))
    }

    /// Runs `f` on `holder` while the robot `world_of(holder)` (one of this batch's) holds
    /// the shared world.
    pub fn lend<R, T>(
        &mut self,
        holder: &mut R,
        world_of: impl Fn(&mut R) -> &mut World,
        f: impl FnOnce(&mut R) -> T,
    ) -> T {
        std::mem::swap(&mut self.physics, &mut world_of(holder).physics);
        let out = f(holder);
        std::mem::swap(&mut self.physics, &mut world_of(holder).physics);
        out
    }

    /// One physics step of every robot in the batch (`robots`: all of them, in slot order):
    /// the forces each applied (through [`World::apply`], lent) act, each contact gets its
    /// robot's μ, and each robot counts the step.
    pub fn step(&mut self, robots: &mut [&mut World]) {
        self.step_physics(robots.iter().map(|r| &**r));
        for r in robots {
            r.count_step();
        }
    }

    /// The distance between neighbouring robots' origins (m).
    pub fn spacing(&self) -> f64 {
        self.spacing
    }

    /// Contact points with a force between colliders of two different robots (none, ever: a
    /// check for tests).
    #[doc(hidden)]
    pub fn robot_contacts(&self) -> usize {
        let owner = |c: ColliderHandle| self.owner.get(c.into_raw_parts().0 as usize).copied();
        (self.physics.narrow_phase.contact_pairs())
            .filter(|pair| {
                let (a, b) = (owner(pair.collider1), owner(pair.collider2));
                matches!((a, b), (Some(a), Some(b)) if a != usize::MAX && b != usize::MAX && a != b)
            })
            .filter(|pair| pair.has_any_active_contact())
            .count()
    }

    /// Takes `robot`'s bodies out of the shared world (its run has ended): it steps no more.
    pub fn remove(&mut self, robot: &mut World) {
        self.lend(
            robot,
            |w| w,
            |w| {
                for h in w.bodies.clone() {
                    w.physics.remove_body(h);
                }
            },
        );
    }

    /// Starts robot `slot` (`old`, whose run has ended: [`Self::remove`]d) again from the
    /// initial state of `entry`, on its cell, while the others go on: the robot settles alone
    /// in a world of its own (as a run alone does) and its settled bodies take its place.
    pub fn restart(&mut self, slot: usize, old: &World, entry: &BatchEntry) -> World {
        let origin = old.friction_map.origin;
        let alone = World::new(entry.setup, entry.robot, entry.params);
        let physics = std::mem::replace(&mut self.physics, Box::new(PhysicsWorld::new()));
        let mut fresh = World::build(
            physics,
            self.ground_collider,
            entry.setup,
            entry.robot,
            entry.params,
            origin,
        );
        let shift = Vec3::new(origin[0] as f32, origin[1] as f32, 0.0);
        for (h, a) in fresh.bodies.iter().zip(&alone.bodies) {
            let settled = &alone.physics.bodies[*a];
            let mut pose = *settled.position();
            pose.translation += shift;
            let body = &mut fresh.physics.bodies[*h];
            body.set_position(pose, true);
            body.set_linvel(settled.linvel(), true);
            body.set_angvel(settled.angvel(), true);
        }
        let mut robots = Vec::with_capacity(1);
        self.physics = keep_apart(fresh, slot, &mut self.owner, &mut robots);
        robots.pop().expect("keep_apart returns the robot")
    }

    fn step_physics<'a>(&mut self, robots: impl Iterator<Item = &'a World>) {
        let maps: Vec<&SurfaceFriction> = robots.map(|r| &r.friction_map).collect();
        let hook = BatchFriction {
            maps: &maps,
            owner: &self.owner,
            ground_collider: self.ground_collider,
        };
        self.physics.step_with_events(&hook, &());
    }
}

/// Checks that the runs of `entries` can share one Rapier world.
fn check_compatible(entries: &[BatchEntry]) -> Result<(), BatchError> {
    let first = &entries[0];
    if let Some(index) = (entries.iter()).position(|e| !e.setup.ground.terrain().is_plane()) {
        return Err(BatchError::Relief { index });
    }
    for (index, e) in entries.iter().enumerate().skip(1) {
        let (a, b) = (e.params, first.params);
        let differs: [(&'static str, String, String); 5] = [
            ("physics.dt", a.dt.to_string(), b.dt.to_string()),
            (
                "physics.substeps",
                a.substeps.to_string(),
                b.substeps.to_string(),
            ),
            (
                "physics.warmstart",
                a.warmstart.to_string(),
                b.warmstart.to_string(),
            ),
            (
                "physics.friction_in_bias_pass",
                a.friction_in_bias_pass.to_string(),
                b.friction_in_bias_pass.to_string(),
            ),
            (
                "gravity",
                format!("{:?}", e.setup.ground.terrain().gravity().as_slice()),
                format!("{:?}", first.setup.ground.terrain().gravity().as_slice()),
            ),
        ];
        if let Some((what, this, first)) = differs.into_iter().find(|(_, a, b)| a != b) {
            return Err(BatchError::Incompatible {
                index,
                what,
                this,
                first,
            });
        }
    }
    Ok(())
}

/// Puts `world`'s colliders into the batch's groups (they touch the ground and anything else
/// but no robot's), records them as `slot`'s, and pushes the robot onto `robots`; returns the
/// shared world it held.
fn keep_apart(
    mut world: World,
    slot: usize,
    owner: &mut Vec<usize>,
    robots: &mut Vec<World>,
) -> Box<PhysicsWorld> {
    // The ground collider's μ (Rapier's, for unhooked contacts) is run 0's: a robot on another
    // μ takes every contact's μ from its own map, through the hook.
    let own = world.friction_map.ground.friction().base.mu_static as f32;
    let ground = world.friction_map.ground_collider;
    world.foreign_ground = world.physics.colliders[ground].friction() != own;
    world.update_contact_hook();
    let physics = &mut *world.physics;
    for body in &world.bodies {
        let colliders: Vec<ColliderHandle> = physics.bodies[*body].colliders().to_vec();
        for c in colliders {
            let collider = &mut physics.colliders[c];
            let groups = collider.collision_groups();
            collider.set_collision_groups(InteractionGroups::new(
                BATCH_ROBOT_GROUP,
                groups.filter & !BATCH_ROBOT_GROUP,
                groups.test_mode,
            ));
            let index = c.into_raw_parts().0 as usize;
            if owner.len() <= index {
                owner.resize(index + 1, usize::MAX);
            }
            owner[index] = slot;
        }
    }
    let physics = std::mem::replace(&mut world.physics, Box::new(PhysicsWorld::new()));
    robots.push(world);
    physics
}

/// How far the robot reaches from Q in the ground plane (m): its colliders' bounding boxes.
fn reach(model: &RobotModel) -> f64 {
    let q = model.q_in_chassis;
    let mut reach: f64 = 0.0;
    for body in &model.bodies {
        for c in &body.colliders {
            let aabb = collider_for(&c.shape, &(body.pose_in_chassis * c.pose))
                .build()
                .compute_aabb();
            for x in [aabb.mins.x, aabb.maxs.x] {
                for y in [aabb.mins.y, aabb.maxs.y] {
                    reach = reach.max((x as f64 - q.x).hypot(y as f64 - q.y));
                }
            }
        }
    }
    for w in &model.wheels {
        let c = w.centre_in_chassis - q;
        reach = reach.max(c.x.hypot(c.y) + w.radius);
    }
    reach
}

/// Grid spacing for robots that reach `reach` from Q (m): two reaches and the clearance,
/// rounded up to whole metres (exact in f32, so that origins add no rounding of their own).
fn spacing(reach: f64) -> f64 {
    (2.0 * reach + CLEARANCE).ceil()
}

/// The origins of `n` robots on a square grid of pitch `spacing` (m), centred on (0, 0) (a
/// single robot at (0, 0)), in rows along x.
fn grid(n: usize, spacing: f64) -> Vec<[f64; 2]> {
    let columns = (n as f64).sqrt().ceil().max(1.0) as usize;
    let rows = n.div_ceil(columns);
    let (c0, r0) = ((columns - 1) / 2, (rows - 1) / 2);
    (0..n)
        .map(|k| {
            let (c, r) = (k % columns, k / columns);
            [
                (c as f64 - c0 as f64) * spacing,
                (r as f64 - r0 as f64) * spacing,
            ]
        })
        .collect()
}

/// The robot itself, as [`WorldBatch::lend`]'s holder.
fn robot(world: &mut World) -> &mut World {
    world
}

/// The contact hook of a batch: each ground contact gets the μ of its robot's own map.
struct BatchFriction<'a> {
    maps: &'a [&'a SurfaceFriction],
    owner: &'a [usize],
    ground_collider: ColliderHandle,
}

impl PhysicsHooks for BatchFriction<'_> {
    fn modify_solver_contacts(&self, context: &mut ContactModificationContext) {
        let other = if context.collider1 == self.ground_collider {
            context.collider2
        } else {
            context.collider1
        };
        let slot = self.owner.get(other.into_raw_parts().0 as usize);
        if let Some(map) = slot.and_then(|s| self.maps.get(*s)) {
            map.modify_solver_contacts(context);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_is_centred_and_a_single_robot_stands_at_the_origin() {
        assert_eq!(grid(1, 3.0), vec![[0.0, 0.0]]);
        let g = grid(4, 3.0);
        assert_eq!(g, vec![[0.0, 0.0], [3.0, 0.0], [0.0, 3.0], [3.0, 3.0]]);
        let g = grid(9, 2.0);
        assert_eq!(g[0], [-2.0, -2.0]);
        assert_eq!(g[4], [0.0, 0.0]);
        assert_eq!(g[8], [2.0, 2.0]);
        // Every cell distinct.
        let g = grid(256, 2.0);
        for (i, a) in g.iter().enumerate() {
            assert!(g[i + 1..].iter().all(|b| b != a), "cell {i} twice");
        }
    }

    #[test]
    fn spacing_keeps_the_clearance_between_two_reaches() {
        assert_eq!(spacing(0.3), 2.0);
        assert!(spacing(0.74) >= 2.0 * 0.74 + CLEARANCE);
    }
}
