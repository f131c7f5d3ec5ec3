//! The ground's shape and the gravity over it: a square slab with its top face at z = 0, its
//! extent, its slope, and the queries the analytic side needs (the height and normal of the
//! ground under a point, by parry3d ray casts, and gravity split there into its part along the
//! ground and its part into it). The physics builds its ground collider from the same shape, so
//! that terrain shapes other than the plane can grow here.
//!
//! The scene's frame is the ground's: a slope turns gravity (see [`slope_gravity`]), not the
//! plane, so on a uniform incline the normal is z everywhere and the split below gives
//! g sin α along and g cos α into the ground.

use nalgebra::Vector3;
use parry3d::math::Vector;
use parry3d::query::{Ray, RayCast};
use parry3d::shape::{Cuboid, SharedShape};

use super::spec::{GroundSpec, SlopeSpec};

/// Height of the ground's top face (m).
const TOP: f64 = 0.0;

/// Half the thickness of the ground slab under its top face (m).
const HALF_THICKNESS: f64 = 0.5;

/// Where the rays that find the ground start, above the top face (m).
const RAY_START: f64 = 100.0;

/// The ground under a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundPoint {
    /// Height of the ground's surface (m).
    pub height: f64,
    /// Its outward unit normal.
    pub normal: Vector3<f64>,
}

/// The ground's shape, extent and slope, and the gravity over it.
#[derive(Debug, Clone)]
pub struct Terrain {
    /// The ground slab, centred [`HALF_THICKNESS`] below its top face.
    slab: Cuboid,
    /// Half the side of the square ground (m), centred on the origin.
    half_size: f64,
    /// The incline, if any.
    slope: Option<SlopeSpec>,
    /// Gravity in the scene's frame (m/s²).
    gravity: Vector3<f64>,
    /// [`Self::gravity_at`] where it is the same everywhere (one plane: today's only
    /// terrain), queried once; the analytic models ask at every step.
    uniform_split: Option<([f64; 2], f64)>,
}

/// Gravity of magnitude `g` in the ground's frame (z along the ground's normal): (0, 0, −g) on
/// level ground; on a slope α rising towards heading ψ, −g sin α (cos ψ, sin ψ) along the ground
/// and −g cos α into it.
pub fn slope_gravity(slope: Option<&SlopeSpec>, g: f64) -> [f64; 3] {
    match slope {
        None => [0.0, 0.0, -g],
        Some(s) => {
            let (alpha, psi) = (s.angle_deg.to_radians(), s.uphill_heading_deg.to_radians());
            [
                -g * alpha.sin() * psi.cos(),
                -g * alpha.sin() * psi.sin(),
                -g * alpha.cos(),
            ]
        }
    }
}

impl Terrain {
    /// The terrain of a scene's `[ground]` under gravity of magnitude `g` (m/s²).
    pub fn new(spec: &GroundSpec, g: f64) -> Self {
        let h = spec.half_size as f32;
        let mut terrain = Terrain {
            slab: Cuboid::new(Vector::new(h, h, HALF_THICKNESS as f32)),
            half_size: spec.half_size,
            slope: spec.slope,
            gravity: Vector3::from(slope_gravity(spec.slope.as_ref(), g)),
            uniform_split: None,
        };
        // The slab's top face is one plane, and off it the ground is taken to go on.
        terrain.uniform_split = Some(terrain.split_at(0.0, 0.0));
        terrain
    }

    /// Gravity in the scene's frame (m/s²).
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }

    /// The incline, if any.
    pub fn slope(&self) -> Option<&SlopeSpec> {
        self.slope.as_ref()
    }

    /// Half the side of the square ground (m).
    pub fn half_size(&self) -> f64 {
        self.half_size
    }

    /// Height of the ground's top face (m).
    pub fn top(&self) -> f64 {
        TOP
    }

    /// The ground's collision shape and the height of its centre (m), for the physics.
    pub fn ground_shape(&self) -> (SharedShape, f64) {
        (SharedShape::new(self.slab), TOP - HALF_THICKNESS)
    }

    /// Whether (x, y) is on the ground at all.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        x.abs() <= self.half_size && y.abs() <= self.half_size
    }

    /// Whether a point at (x, y, z) is still with the ground: over it, and not below the slab's
    /// bottom face (what fell through or off it is not).
    pub fn holds(&self, x: f64, y: f64, z: f64) -> bool {
        self.contains(x, y) && z >= TOP - HALF_THICKNESS
    }

    /// The ground under (x, y): a ray cast straight down; `None` off the ground.
    pub fn under(&self, x: f64, y: f64) -> Option<GroundPoint> {
        // In the slab's own frame (centred half its thickness below the top face).
        let origin = Vector::new(x as f32, y as f32, (RAY_START + HALF_THICKNESS) as f32);
        let ray = Ray::new(origin, Vector::new(0.0, 0.0, -1.0));
        let hit = self
            .slab
            .cast_local_ray_and_get_normal(&ray, f32::MAX, true)?;
        let n = hit.normal;
        Some(GroundPoint {
            height: TOP + RAY_START - hit.time_of_impact as f64,
            normal: Vector3::new(n.x as f64, n.y as f64, n.z as f64).normalize(),
        })
    }

    /// Gravity at (x, y) split by the ground's normal n there: the part along the ground,
    /// g − (g·n) n, as world (x, y) (m/s²), and the part into it, −g·n (m/s²). Off the ground:
    /// as if the ground went on.
    pub fn gravity_at(&self, x: f64, y: f64) -> ([f64; 2], f64) {
        self.uniform_split.unwrap_or_else(|| self.split_at(x, y))
    }

    /// [`Self::gravity_at`] by a query at (x, y).
    fn split_at(&self, x: f64, y: f64) -> ([f64; 2], f64) {
        let n = self.under(x, y).map_or(Vector3::z(), |p| p.normal);
        let into = -self.gravity.dot(&n);
        let along = self.gravity + n * into;
        ([along.x, along.y], into)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ground_is_found_under_a_point_and_gravity_splits_by_its_normal() {
        let level = Terrain::new(&GroundSpec::default(), 9.81);
        let p = level.under(3.0, -2.0).expect("on the ground");
        assert!(
            p.height.abs() < 1e-4 && (p.normal - Vector3::z()).norm() < 1e-6,
            "{p:?}"
        );
        assert!(level.under(60.0, 0.0).is_none(), "off the 50 m ground");
        assert_eq!(level.gravity_at(0.0, 0.0), ([0.0, 0.0], 9.81));
        let sloped = Terrain::new(
            &GroundSpec {
                slope: Some(SlopeSpec {
                    angle_deg: 30.0,
                    uphill_heading_deg: 90.0,
                }),
                ..GroundSpec::default()
            },
            10.0,
        );
        let ([ax, ay], into) = sloped.gravity_at(1.0, 1.0);
        // Downhill is −y; g sin 30° = 5 along, g cos 30° = 8.66 into the ground.
        assert!(ax.abs() < 1e-9 && (ay + 5.0).abs() < 1e-9, "{ax} {ay}");
        assert!(
            (into - 10.0 * 30f64.to_radians().cos()).abs() < 1e-9,
            "{into}"
        );
    }

    #[test]
    fn the_ground_holds_what_is_over_it_and_above_its_bottom_face() {
        let t = Terrain::new(&GroundSpec::default(), 9.81);
        assert!(t.holds(49.9, -49.9, 0.1) && t.holds(0.0, 0.0, -0.5));
        assert!(!t.holds(50.1, 0.0, 0.1), "off the edge");
        assert!(!t.holds(0.0, 0.0, -0.51), "through the slab");
        assert!(t.contains(-50.0, 50.0) && !t.contains(0.0, -50.01));
    }
}
