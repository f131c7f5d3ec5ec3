//! Convex hulls of collision meshes with bounded work: the vertices checked (finite, scaled to a
//! robot's size) before any geometry call, repeats merged, a large point set thinned to
//! [`POINT_BUDGET`] points before the hull, and the hull itself kept to [`HULL_VERTEX_LIMIT`]
//! vertices (the cost of every contact grows with it). So any mesh under the size cap becomes
//! a hull in about a second, and never panics parry3d.

use std::collections::{HashMap, HashSet};

use nalgebra::Vector3;

/// Most points handed to the convex hull: a larger set (after merging repeated vertices) is
/// thinned to one point per cell of a grid over its bounding box — the one farthest from the
/// box's centre — the grid coarsened until at most this many cells are occupied.
pub const POINT_BUDGET: usize = 4096;

/// Most vertices a collision hull keeps: a hull with more is thinned the same way to this many
/// points, and their hull taken.
pub const HULL_VERTEX_LIMIT: usize = 256;

/// Smallest and largest `<mesh scale>` factor magnitude (a factor may be negative: a mirror).
const SCALE_RANGE: (f64, f64) = (1e-6, 1e6);

/// Largest coordinate of a scaled collision vertex (m): no robot part is 10 km away.
const MAX_COORDINATE: f64 = 1e4;

/// Smallest bounding-box diagonal of a scaled collision mesh (m).
const MIN_SIZE: f64 = 1e-6;

/// Whether a `<mesh scale>` can scale a mesh: why not otherwise.
pub(super) fn check_scale(scale: &Vector3<f64>) -> Result<(), String> {
    let (low, high) = SCALE_RANGE;
    if scale
        .iter()
        .all(|s| s.is_finite() && (low..=high).contains(&s.abs()))
    {
        return Ok(());
    }
    Err(format!(
        "has scale=\"{} {} {}\": expected three finite factors of magnitude {low:e} to {high:e}",
        scale.x, scale.y, scale.z
    ))
}

/// The points of a mesh ready for its hull: finite, distinct, at most [`POINT_BUDGET`].
#[derive(Debug)]
pub(super) struct HullInput {
    /// The points (unscaled).
    pub points: Vec<[f32; 3]>,
    /// How many vertices the file holds (repeats included).
    pub read: usize,
    /// How many of them are distinct.
    pub distinct: usize,
}

/// Checks, merges and thins the vertices of a mesh; what is wrong with them otherwise.
pub(super) fn prepare(vertices: &[[f32; 3]]) -> Result<HullInput, String> {
    if let Some((i, v)) = vertices
        .iter()
        .enumerate()
        .find(|(_, v)| !v.iter().all(|c| c.is_finite()))
    {
        return Err(format!(
            "has vertex {i} at ({}, {}, {}): expected finite coordinates",
            v[0], v[1], v[2]
        ));
    }
    // -0.0 and 0.0 are one coordinate.
    let key = |v: &[f32; 3]| v.map(|c| (c + 0.0).to_bits());
    let mut seen = HashSet::with_capacity(vertices.len().min(1 << 20));
    let distinct: Vec<[f32; 3]> = vertices
        .iter()
        .filter(|v| seen.insert(key(v)))
        .copied()
        .collect();
    Ok(HullInput {
        points: thin(&distinct, POINT_BUDGET),
        read: vertices.len(),
        distinct: distinct.len(),
    })
}

/// The hull of `points` scaled by `scale` (checked), at most [`HULL_VERTEX_LIMIT`] vertices:
/// `(vertices, how many the full hull had)`, or what is wrong.
pub(super) fn convex_hull(
    points: &[[f32; 3]],
    scale: &Vector3<f64>,
) -> Result<(Vec<Vector3<f64>>, usize), String> {
    let mut scaled = Vec::with_capacity(points.len());
    for p in points {
        let q = Vector3::new(
            p[0] as f64 * scale.x,
            p[1] as f64 * scale.y,
            p[2] as f64 * scale.z,
        );
        if q.amax() > MAX_COORDINATE {
            return Err(format!(
                "has a vertex at ({:.3e}, {:.3e}, {:.3e}) m once scaled: expected coordinates \
                 within ±{MAX_COORDINATE:e} m (is the scale right?)",
                q.x, q.y, q.z
            ));
        }
        scaled.push([q.x as f32, q.y as f32, q.z as f32]);
    }
    let flat = || "encloses no volume: expected a solid".to_string();
    let (low, high) = bounds(&scaled).ok_or_else(flat)?;
    let size = (0..3)
        .map(|a| (high[a] - low[a]).powi(2))
        .sum::<f64>()
        .sqrt();
    if scaled.len() < 4 || size < MIN_SIZE {
        return Err(flat());
    }
    let hull = hull_of(&scaled)?;
    let full = hull.len();
    let hull = if full > HULL_VERTEX_LIMIT {
        hull_of(&thin(&hull, HULL_VERTEX_LIMIT))?
    } else {
        hull
    };
    let as_parry: Vec<parry3d::math::Vector> = hull
        .iter()
        .map(|p| parry3d::math::Vector::new(p[0], p[1], p[2]))
        .collect();
    // Volume from unit density; a coplanar mesh has a hull of no volume.
    let volume = parry3d::shape::SharedShape::convex_hull(&as_parry)
        .map_or(0.0, |h| h.mass_properties(1.0).mass());
    if !(volume.is_finite() && volume > 1e-12) {
        return Err(flat());
    }
    Ok((
        hull.iter()
            .map(|p| Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64))
            .collect(),
        full,
    ))
}

/// The vertices of the convex hull of `points` (finite, checked), through parry3d's
/// non-panicking hull.
fn hull_of(points: &[[f32; 3]]) -> Result<Vec<[f32; 3]>, String> {
    let as_parry: Vec<parry3d::math::Vector> = points
        .iter()
        .map(|p| parry3d::math::Vector::new(p[0], p[1], p[2]))
        .collect();
    let (vertices, faces) = parry3d::transformation::try_convex_hull(&as_parry)
        .map_err(|e| format!("has no convex hull ({e}): expected a solid"))?;
    if faces.is_empty() {
        return Err("encloses no volume: expected a solid".into());
    }
    Ok(vertices.iter().map(|v| [v.x, v.y, v.z]).collect())
}

/// The bounding box of `points` (f64), `None` for no point.
fn bounds(points: &[[f32; 3]]) -> Option<([f64; 3], [f64; 3])> {
    let first = points.first()?.map(f64::from);
    Some(
        points
            .iter()
            .fold((first, first), |(mut low, mut high), p| {
                for a in 0..3 {
                    low[a] = low[a].min(p[a] as f64);
                    high[a] = high[a].max(p[a] as f64);
                }
                (low, high)
            }),
    )
}

/// At most `budget` of `points` (≥ 8): one per occupied cell of a grid over their bounding box,
/// the one farthest from the box's centre (in box-relative units), the grid coarsened until
/// few enough cells are occupied. Points in their original order.
fn thin(points: &[[f32; 3]], budget: usize) -> Vec<[f32; 3]> {
    let Some((low, high)) = bounds(points) else {
        return Vec::new();
    };
    if points.len() <= budget {
        return points.to_vec();
    }
    let extent: [f64; 3] = std::array::from_fn(|a| high[a] - low[a]);
    let centre: [f64; 3] = std::array::from_fn(|a| (high[a] + low[a]) / 2.0);
    let mut cells = (budget as f64).sqrt().ceil() as usize;
    loop {
        let mut best: HashMap<[usize; 3], (usize, f64)> = HashMap::with_capacity(2 * budget);
        for (i, p) in points.iter().enumerate() {
            let mut cell = [0usize; 3];
            let mut distance = 0.0;
            for a in 0..3 {
                if extent[a] > 0.0 {
                    let t = (p[a] as f64 - low[a]) / extent[a];
                    cell[a] = ((t * cells as f64) as usize).min(cells - 1);
                    distance += ((p[a] as f64 - centre[a]) / extent[a]).powi(2);
                }
            }
            let entry = best.entry(cell).or_insert((i, distance));
            if distance > entry.1 {
                *entry = (i, distance);
            }
        }
        if best.len() <= budget || cells <= 2 {
            let mut kept: Vec<usize> = best.into_values().map(|(i, _)| i).collect();
            kept.sort_unstable();
            return kept.into_iter().map(|i| points[i]).collect();
        }
        cells = (cells * 4 / 5).max(2);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points on a sphere of radius 1, `n` of them (a Fibonacci lattice).
    fn sphere(n: usize) -> Vec<[f32; 3]> {
        let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
        (0..n)
            .map(|i| {
                let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
                let r = (1.0 - z * z).sqrt();
                let phi = golden * i as f64;
                [(r * phi.cos()) as f32, (r * phi.sin()) as f32, z as f32]
            })
            .collect()
    }

    #[test]
    fn large_point_sets_are_thinned_and_hulls_bounded() {
        let points = sphere(200_000);
        let mut repeated = points.clone();
        repeated.extend_from_slice(&points);
        let input = prepare(&repeated).unwrap();
        assert_eq!((input.read, input.distinct), (400_000, 200_000));
        assert!(input.points.len() <= POINT_BUDGET, "{}", input.points.len());
        assert!(
            input.points.len() > POINT_BUDGET / 4,
            "{}",
            input.points.len()
        );
        let (hull, full) = convex_hull(&input.points, &Vector3::repeat(0.1)).unwrap();
        assert!(hull.len() <= HULL_VERTEX_LIMIT && full > HULL_VERTEX_LIMIT);
        // Still a ball of radius 0.1: every hull vertex on it, and its extent kept.
        assert!(hull.iter().all(|p| (p.norm() - 0.1).abs() < 1e-4));
        let top = hull.iter().map(|p| p.z).fold(f64::MIN, f64::max);
        assert!(top > 0.097, "{top}");
        // A small mesh is kept as it is.
        let few = prepare(&sphere(50)).unwrap();
        assert_eq!(few.points, sphere(50));
    }

    #[test]
    fn bad_vertices_and_scales_are_errors_not_panics() {
        let mut points = sphere(20);
        points[7] = [f32::NAN, 0.0, 0.0];
        assert!(prepare(&points).unwrap_err().contains("vertex 7"));
        points[7] = [0.0, f32::INFINITY, 0.0];
        assert!(prepare(&points).is_err());
        for s in [f64::NAN, f64::INFINITY, 0.0, 1e-30, -1e300] {
            assert!(check_scale(&Vector3::new(1.0, s, 1.0)).is_err(), "{s}");
        }
        assert!(check_scale(&Vector3::new(-1.0, 0.001, 1000.0)).is_ok());
        let ball = sphere(20);
        assert!(convex_hull(&ball, &Vector3::repeat(1e-7)).is_err());
        assert!(convex_hull(&ball, &Vector3::repeat(1e5)).is_err());
        let big = [
            [3e38f32, 0.0, 0.0],
            [0.0, 3e38, 0.0],
            [0.0, 0.0, 3e38],
            [0.0; 3],
        ];
        assert!(convex_hull(&big, &Vector3::repeat(1.0)).is_err());
    }
}
