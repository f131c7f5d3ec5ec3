//! The ground a run stands on: the scene's `[ground]` ([`GroundSpec`]), built once per run into
//! one [`Ground`] that the physics, the torque limiter, the analytic models, the loop's checks
//! and the recording share, read only:
//!
//! - [`FrictionMap`]: μ as a function of position, and nothing else;
//! - [`Terrain`]: the ground's shape, extent and slope, the height and normal under a point, and
//!   the gravity over it.
//!
//! - the relief over the plane ([`Relief`]: ramps, humps, steps, a height map), which the
//!   terrain samples onto a parry3d height field.

mod friction;
mod height_map;
mod relief;
mod spec;
mod terrain;

pub use friction::{Cell, Friction, FrictionMap};
pub use height_map::HeightGrid;
pub use relief::{HeightMapSpec, HumpSpec, RampSpec, Relief, StepSpec};
pub use spec::{GradientSpec, GroundSpec, PatchSpec, SlopeSpec};
pub use terrain::{GroundPoint, GroundShape, Terrain, slope_gravity, tangent_frame};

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
