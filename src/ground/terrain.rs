//! The ground's shape and the gravity over it: a square slab with its top face at z = 0, or,
//! with a relief (ramps, humps, steps, a height map), a parry3d height field sampled from it
//! over the whole ground; its extent, its slope, and the queries the analytic side needs (the
//! height and normal of the ground under a point, by parry3d ray casts, its curvature along a
//! heading, and gravity split there into its part along the ground and its part into it). The
//! physics builds its ground collider from the same shape.
//!
//! The scene's frame is the ground's: a slope turns gravity (see [`slope_gravity`]), not the
//! plane, so on a uniform incline the normal is z everywhere and the split below gives
//! g sin α along and g cos α into the ground. A relief is geometry in that frame.

use std::sync::Arc;

use nalgebra::Vector3;
use parry3d::math::Vector;
use parry3d::query::{Ray, RayCast};
use parry3d::shape::{Cuboid, HeightField, HeightFieldFlags, SharedShape};
use parry3d::utils::Array2;

use super::relief::Relief;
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

/// The ground's collision shape as the physics places it: `shape` turned by `rotation_x`
/// (rad, about x) with its origin at height `centre_z` (m).
#[derive(Clone)]
pub struct GroundShape {
    /// The shape, in its own frame.
    pub shape: SharedShape,
    /// Height of its origin (m).
    pub centre_z: f64,
    /// Its rotation about x (rad): a height field's heights run along its y, the world's up z.
    pub rotation_x: f64,
}

/// A relief sampled on a grid: the height field the contacts touch, and the relief's own
/// closed forms.
#[derive(Debug)]
struct ReliefField {
    relief: Relief,
    /// In parry's frame: heights along y, columns along x, rows along z = −y of the ground.
    field: HeightField,
    /// The grid's spacing (m) and nodes per side.
    cell: f64,
    nodes: usize,
    /// The lowest and highest heights of the grid (m).
    lowest: f64,
    highest: f64,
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
    /// [`Self::gravity_at`] where it is the same everywhere (one plane), queried once; the
    /// analytic models ask at every step.
    uniform_split: Option<([f64; 2], f64)>,
    /// The relief over the plane, on its grid; `None`: the plane.
    relief: Option<Arc<ReliefField>>,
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
            relief: None,
        };
        let relief = spec.relief();
        if relief.is_empty() {
            // The slab's top face is one plane, and off it the ground is taken to go on.
            terrain.uniform_split = Some(terrain.split_at(0.0, 0.0, 0.0));
        } else {
            terrain.relief = Some(Arc::new(ReliefField::new(
                relief,
                spec.half_size,
                spec.cell_size(),
            )));
        }
        terrain
    }

    /// Whether the ground is one plane (no relief).
    pub fn is_plane(&self) -> bool {
        self.relief.is_none()
    }

    /// The relief over the plane and its grid: heights at the grid's nodes, row by row from
    /// the ground's (−h, +h) corner (x along a row, y down the rows), the spacing (m) and the
    /// nodes per side; `None` for the plane.
    pub fn relief_grid(&self) -> Option<(&Relief, f64, usize)> {
        self.relief.as_ref().map(|r| (&r.relief, r.cell, r.nodes))
    }

    /// The height of the grid at node (row i, column j) (m), 0 on the plane.
    pub fn node_height(&self, i: usize, j: usize) -> f64 {
        self.relief
            .as_ref()
            .map_or(TOP, |r| r.field.heights()[(i, j)] as f64)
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

    /// The ground's collision shape as the physics places it.
    pub fn ground_shape(&self) -> GroundShape {
        match &self.relief {
            None => GroundShape {
                shape: SharedShape::new(self.slab),
                centre_z: TOP - HALF_THICKNESS,
                rotation_x: 0.0,
            },
            Some(r) => GroundShape {
                shape: SharedShape::new(r.field.clone()),
                centre_z: 0.0,
                rotation_x: std::f64::consts::FRAC_PI_2,
            },
        }
    }

    /// Whether (x, y) is on the ground at all.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        x.abs() <= self.half_size && y.abs() <= self.half_size
    }

    /// Whether a point at (x, y, z) is still with the ground: over it, and not below the slab's
    /// bottom face (what fell through or off it is not).
    pub fn holds(&self, x: f64, y: f64, z: f64) -> bool {
        let bottom = self.relief.as_ref().map_or(TOP, |r| r.lowest);
        self.contains(x, y) && z >= bottom - HALF_THICKNESS
    }

    /// The ground under (x, y): a ray cast straight down; `None` off the ground.
    pub fn under(&self, x: f64, y: f64) -> Option<GroundPoint> {
        if let Some(r) = &self.relief {
            return r.under(x, y);
        }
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

    /// Gravity at (x, y) under a robot heading `theta` (rad) split by the ground's normal n
    /// there: the part into the ground, −g·n (m/s²), and the part along it, as the world
    /// (x, y) vector whose components in the robot's frame ([`crate::robot::in_body_frame`])
    /// are g·t_f and g·t_l, with t_f the heading projected on the ground's tangent plane
    /// (normalised) and t_l = n × t_f: on a ramp α climbed head-on, g sin α, not its horizontal
    /// part g sin α cos α. On one plane, g − (g·n) n whatever the heading. Off the ground: as
    /// if the ground went on.
    pub fn gravity_at(&self, x: f64, y: f64, theta: f64) -> ([f64; 2], f64) {
        self.uniform_split
            .unwrap_or_else(|| self.split_at(x, y, theta))
    }

    /// [`Self::gravity_at`] by a query at (x, y).
    fn split_at(&self, x: f64, y: f64, theta: f64) -> ([f64; 2], f64) {
        let n = self.under(x, y).map_or(Vector3::z(), |p| p.normal);
        let into = -self.gravity.dot(&n);
        if self.relief.is_none() {
            let along = self.gravity + n * into;
            return ([along.x, along.y], into);
        }
        let (s, c) = theta.sin_cos();
        let (forward, lateral) = tangent_frame(&n, &Vector3::new(c, s, 0.0));
        let (pull_f, pull_l) = (self.gravity.dot(&forward), self.gravity.dot(&lateral));
        ([c * pull_f - s * pull_l, s * pull_f + c * pull_l], into)
    }

    /// The ground's curvature along heading `theta` at (x, y) (1/m), positive over a crest:
    /// κ = −h''(s) / (1 + h'(s)²)^{3/2} of the relief's profile h(s) along the heading, by
    /// central differences over a cell; 0 on the plane. A wheel crossing it at speed v feels
    /// v² κ less of gravity's pull into the ground.
    pub fn curvature_along(&self, x: f64, y: f64, theta: f64) -> f64 {
        let Some(r) = &self.relief else {
            return 0.0;
        };
        let d = r.cell.max(0.01);
        let (s, c) = theta.sin_cos();
        let h = |k: f64| r.relief.height(x + k * d * c, y + k * d * s);
        let (behind, here, ahead) = (h(-1.0), h(0.0), h(1.0));
        let slope = (ahead - behind) / (2.0 * d);
        let second = (ahead - 2.0 * here + behind) / (d * d);
        -second / (1.0 + slope * slope).powf(1.5)
    }

    /// The lowest and highest heights of the ground (m).
    pub fn height_range(&self) -> (f64, f64) {
        self.relief
            .as_ref()
            .map_or((TOP, TOP), |r| (r.lowest, r.highest))
    }
}

/// The tangent plane's frame of normal `n` along `heading`: t_f = the heading projected on
/// the plane (normalised), t_l = n × t_f.
pub fn tangent_frame(n: &Vector3<f64>, heading: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let forward = (heading - n * n.dot(heading))
        .try_normalize(1e-12)
        .unwrap_or_else(Vector3::x);
    (forward, n.cross(&forward))
}

impl ReliefField {
    /// `relief` sampled every `cell` (m, at most: the grid spans the ground exactly) over the
    /// square ground of half side `half_size` (m).
    fn new(relief: Relief, half_size: f64, cell: f64) -> Self {
        let nodes = ((2.0 * half_size / cell).ceil() as usize + 1).max(2);
        let cell = 2.0 * half_size / (nodes - 1) as f64;
        let mut heights = Array2::zeros(nodes, nodes);
        let (mut lowest, mut highest) = (f64::INFINITY, f64::NEG_INFINITY);
        for j in 0..nodes {
            let x = -half_size + j as f64 * cell;
            for i in 0..nodes {
                let y = half_size - i as f64 * cell;
                let h = relief.height(x, y);
                lowest = lowest.min(h);
                highest = highest.max(h);
                heights[(i, j)] = h as f32;
            }
        }
        let side = (2.0 * half_size) as f32;
        let field = HeightField::with_flags(
            heights,
            Vector::new(side, 1.0, side),
            HeightFieldFlags::FIX_INTERNAL_EDGES,
        );
        ReliefField {
            relief,
            field,
            cell,
            nodes,
            lowest,
            highest,
        }
    }

    /// The grid's surface under (x, y): the triangle of the field's cell there that holds
    /// (x, y) seen from above, its plane's height and normal. (parry's ray cast on a height
    /// field misses a ray down a grid line.)
    fn under(&self, x: f64, y: f64) -> Option<GroundPoint> {
        // The field's (x, y, z) is the ground's (x, z, −y).
        let (px, pz) = (x as f32, -y as f32);
        let (i, j) = self.field.cell_at_point(Vector::new(px, 0.0, pz))?;
        let (left, right) = self.field.triangles_at(i, j);
        let mut best: Option<(f32, parry3d::shape::Triangle)> = None;
        for t in [left, right].into_iter().flatten() {
            // The smallest barycentric coordinate of (x, z) in the triangle seen from above:
            // ≥ 0 inside; the triangle with the largest holds the point (edges included).
            let (a, b, c) = (t.a, t.b, t.c);
            let det = (b.z - c.z) * (a.x - c.x) + (c.x - b.x) * (a.z - c.z);
            if det.abs() < f32::EPSILON {
                continue;
            }
            let l1 = ((b.z - c.z) * (px - c.x) + (c.x - b.x) * (pz - c.z)) / det;
            let l2 = ((c.z - a.z) * (px - c.x) + (a.x - c.x) * (pz - c.z)) / det;
            let inside = l1.min(l2).min(1.0 - l1 - l2);
            if best.is_none_or(|(score, _)| inside > score) {
                best = Some((inside, t));
            }
        }
        let (_, t) = best?;
        let mut n = (t.b - t.a).cross(t.c - t.a);
        if n.y < 0.0 {
            n = -n;
        }
        let n = Vector3::new(n.x as f64, -n.z as f64, n.y as f64).try_normalize(1e-12)?;
        // The plane through a with normal n, at (x, y).
        let a = Vector3::new(t.a.x as f64, -t.a.z as f64, t.a.y as f64);
        let height = a.z - (n.x * (x - a.x) + n.y * (y - a.y)) / n.z;
        Some(GroundPoint { height, normal: n })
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
        assert_eq!(level.gravity_at(0.0, 0.0, 0.0), ([0.0, 0.0], 9.81));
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
        let ([ax, ay], into) = sloped.gravity_at(1.0, 1.0, 0.3);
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
