//! The ground a run stands on: the scene's `[ground]` ([`GroundSpec`]), built once per run into
//! one [`Ground`] that the physics, the torque limiter, the analytic models, the loop's checks
//! and the recording share, read only:
//!
//! - [`FrictionMap`]: μ as a function of position, and nothing else;
//! - [`Terrain`]: the ground's shape, extent and slope, the height and normal under a point, and
//!   the gravity over it.
//!
//! Terrain shapes other than the plane (ramps, height fields) and a tyre law belong here.

mod friction;
mod spec;
mod terrain;

pub use friction::{Cell, Friction, FrictionMap};
pub use spec::{GradientSpec, GroundSpec, PatchSpec, SlopeSpec};
pub use terrain::{GroundPoint, Terrain, slope_gravity};

/// The ground of one run: its friction and its shape, built once from the scene's
/// `[ground]` and gravity.
#[derive(Debug, Clone)]
pub struct Ground {
    friction: FrictionMap,
    terrain: Terrain,
}

impl Ground {
    /// The ground of a scene's `[ground]` under gravity of magnitude `g` (m/s²).
    pub fn new(spec: &GroundSpec, g: f64) -> Self {
        Ground {
            friction: FrictionMap::new(spec),
            terrain: Terrain::new(spec, g),
        }
    }

    /// μ as a function of position.
    pub fn friction(&self) -> &FrictionMap {
        &self.friction
    }

    /// The ground's shape, extent, slope and gravity.
    pub fn terrain(&self) -> &Terrain {
        &self.terrain
    }

    /// Non-overlapping cells of one friction each, covering the whole ground (for drawing).
    pub fn friction_cells(&self) -> Vec<Cell> {
        self.friction.cells(self.terrain.half_size())
    }
}
