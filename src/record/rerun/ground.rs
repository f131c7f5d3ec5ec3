//! The ground in a recording: flat ground as boxes of one friction each, a relief as a mesh on
//! its grid coloured by μ, cut to the region the run drives over.

use nalgebra::Vector3;
use rerun::{Color, RecordingStream};

use super::static_scene::{mu_color, p3};
use crate::ground::{Ground, slope_gravity};

/// How far the ground is drawn beyond the bounding box of the start and the reference path (m).
const GROUND_MARGIN: f64 = 2.0;

/// The most vertices along each side of the relief's mesh: a finer grid is drawn every k-th node.
const MESH_SIDE_MAX: usize = 250;

/// How far the relief's mesh is drawn under the contact surface (m), so that the wheels on it
/// are not hidden in it.
const MESH_BELOW: f64 = 0.002;

/// How far a patch's label is drawn over the relief (m).
const LABEL_ABOVE: f64 = 0.01;

/// The ground around the reference path (not the whole physical ground, so that the default
/// camera frames the run), coloured by μ: on a plane, cells labelled with μ; over a relief, a
/// mesh on the relief's grid with the patches' labels beside it.
pub(super) fn log_ground(
    stream: &RecordingStream,
    ground: &Ground,
    reference: &[[f64; 2]],
    start: [f64; 2],
) -> anyhow::Result<()> {
    let (lo, hi) = drawn_region(ground, reference, start);
    if ground.terrain().is_plane() {
        log_ground_cells(stream, ground, lo, hi)?;
    } else {
        log_ground_relief(stream, ground, lo, hi)?;
    }
    // The ground is drawn level (the slope is in gravity): an arrow at the start shows which
    // way is downhill.
    if let Some(slope) = ground.terrain().slope() {
        let [gx, gy, _] = slope_gravity(Some(slope), 1.0);
        let norm = gx.hypot(gy).max(1e-12);
        let z = if ground.terrain().is_plane() {
            0.02
        } else {
            (surface_height(ground, start[0], start[1]) + 0.02) as f32
        };
        stream.log_static(
            "world/downhill",
            &rerun::Arrows3D::from_vectors([[(gx / norm) as f32, (gy / norm) as f32, 0.0]])
                .with_origins([[start[0] as f32, start[1] as f32, z]])
                .with_radii([0.02])
                .with_colors([rerun::Color::from_rgb(200, 60, 200)])
                .with_labels([format!("downhill: {}° slope", slope.angle_deg)]),
        )?;
    }
    Ok(())
}

/// The region drawn: the bounding box of the start and the reference path, [`GROUND_MARGIN`]
/// wider on each side, cut to the ground; (lower, upper) corners (x, y) (m).
fn drawn_region(ground: &Ground, reference: &[[f64; 2]], start: [f64; 2]) -> ([f64; 2], [f64; 2]) {
    let mut lo = start;
    let mut hi = lo;
    for p in reference {
        for j in 0..2 {
            lo[j] = lo[j].min(p[j]);
            hi[j] = hi[j].max(p[j]);
        }
    }
    for j in 0..2 {
        let half_size = ground.terrain().half_size();
        lo[j] = (lo[j] - GROUND_MARGIN).max(-half_size);
        hi[j] = (hi[j] + GROUND_MARGIN).min(half_size);
    }
    (lo, hi)
}

/// A friction cell cut to the drawn region.
struct DrawnCell {
    min: [f64; 2],
    max: [f64; 2],
    mu_static: f64,
    /// "μ = …" for a patch or a gradient's band, empty for the base ground.
    label: String,
}

/// The ground's friction cells cut to the region from `lo` to `hi`, those left empty dropped.
fn drawn_cells(ground: &Ground, lo: [f64; 2], hi: [f64; 2]) -> Vec<DrawnCell> {
    let mut cells = Vec::new();
    for cell in ground.friction_cells() {
        let min = [cell.min[0].max(lo[0]), cell.min[1].max(lo[1])];
        let max = [cell.max[0].min(hi[0]), cell.max[1].min(hi[1])];
        if max[0] <= min[0] || max[1] <= min[1] {
            continue;
        }
        let mu_static = cell.friction.mu_static;
        // Label the patches only; the base ground's μ is named once, in the entity's name.
        let label = if mu_static == ground.friction().base.mu_static {
            String::new()
        } else {
            // A gradient's bands carry values like 0.6849999: two decimals say enough.
            format!("μ = {}", (mu_static * 100.0).round() / 100.0)
        };
        cells.push(DrawnCell {
            min,
            max,
            mu_static,
            label,
        });
    }
    cells
}

/// The plane's ground: one thin box per friction cell, just under z = 0, labelled with μ.
fn log_ground_cells(
    stream: &RecordingStream,
    ground: &Ground,
    lo: [f64; 2],
    hi: [f64; 2],
) -> anyhow::Result<()> {
    let mut centres = Vec::new();
    let mut halves = Vec::new();
    let mut colors = Vec::new();
    let mut labels = Vec::new();
    for DrawnCell {
        min,
        max,
        mu_static,
        label,
    } in drawn_cells(ground, lo, hi)
    {
        centres.push([
            ((min[0] + max[0]) / 2.0) as f32,
            ((min[1] + max[1]) / 2.0) as f32,
            -0.007,
        ]);
        halves.push([
            ((max[0] - min[0]) / 2.0) as f32,
            ((max[1] - min[1]) / 2.0) as f32,
            0.005,
        ]);
        colors.push(mu_color(mu_static));
        labels.push(label);
    }
    stream.log_static(
        "world/ground",
        &rerun::Boxes3D::from_centers_and_half_sizes(centres, halves)
            .with_colors(colors)
            .with_labels(labels)
            .with_fill_mode(rerun::FillMode::Solid),
    )?;
    Ok(())
}

/// A relief's ground: its mesh at `world/ground`, and the labels of the patches (and of a
/// gradient's bands) as points on it at `world/ground/mu_labels`.
fn log_ground_relief(
    stream: &RecordingStream,
    ground: &Ground,
    lo: [f64; 2],
    hi: [f64; 2],
) -> anyhow::Result<()> {
    if let Some(mesh) = relief_mesh(ground, lo, hi) {
        stream.log_static(
            "world/ground",
            &rerun::Mesh3D::new(mesh.positions)
                .with_vertex_normals(mesh.normals)
                .with_vertex_colors(mesh.colors)
                .with_triangle_indices(mesh.triangles),
        )?;
    }
    let (mut positions, mut colors, mut labels) = (Vec::new(), Vec::new(), Vec::new());
    for cell in drawn_cells(ground, lo, hi) {
        if cell.label.is_empty() {
            continue;
        }
        let (x, y) = (
            (cell.min[0] + cell.max[0]) / 2.0,
            (cell.min[1] + cell.max[1]) / 2.0,
        );
        let z = surface_height(ground, x, y) + LABEL_ABOVE;
        positions.push([x as f32, y as f32, z as f32]);
        colors.push(mu_color(cell.mu_static));
        labels.push(cell.label);
    }
    if !positions.is_empty() {
        stream.log_static(
            "world/ground/mu_labels",
            &rerun::Points3D::new(positions)
                .with_radii([0.01])
                .with_colors(colors)
                .with_labels(labels)
                .with_show_labels(true),
        )?;
    }
    Ok(())
}

/// The height of the contact surface under (x, y) (m), that of the top face off the ground.
fn surface_height(ground: &Ground, x: f64, y: f64) -> f64 {
    ground
        .terrain()
        .under(x, y)
        .map_or(ground.terrain().top(), |p| p.height)
}

/// The relief's mesh: vertices on the grid's nodes, at their exact heights less
/// [`MESH_BELOW`], coloured by μ at each.
#[derive(Debug)]
struct ReliefMesh {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    colors: Vec<Color>,
    triangles: Vec<[u32; 3]>,
}

/// The relief's grid over the region from `lo` to `hi` (widened to the nodes around it), every
/// k-th node so that at most [`MESH_SIDE_MAX`] are drawn along a side, the region's last nodes
/// always kept; each grid cell is split along the same diagonal as the contacts' height field,
/// so that at k = 1 the mesh is the contact surface. `None` on the plane, or if the region is
/// empty.
fn relief_mesh(ground: &Ground, lo: [f64; 2], hi: [f64; 2]) -> Option<ReliefMesh> {
    let terrain = ground.terrain();
    let (_, cell, nodes) = terrain.relief_grid()?;
    if hi[0] <= lo[0] || hi[1] <= lo[1] || nodes < 2 {
        return None;
    }
    let h = terrain.half_size();
    // Node (i, j) lies at x = −h + j·cell, y = h − i·cell.
    let cols = node_span((lo[0] + h) / cell, (hi[0] + h) / cell, nodes - 1);
    let rows = node_span((h - hi[1]) / cell, (h - lo[1]) / cell, nodes - 1);
    let stride = (cols.1 - cols.0)
        .max(rows.1 - rows.0)
        .div_ceil(MESH_SIDE_MAX - 1)
        .max(1);
    let cols = every(cols, stride);
    let rows = every(rows, stride);
    let xs: Vec<f64> = cols.iter().map(|&j| -h + j as f64 * cell).collect();
    let ys: Vec<f64> = rows.iter().map(|&i| h - i as f64 * cell).collect();
    let heights: Vec<Vec<f64>> = rows
        .iter()
        .map(|&i| cols.iter().map(|&j| terrain.node_height(i, j)).collect())
        .collect();
    let (nr, nc) = (rows.len(), cols.len());
    let mut mesh = ReliefMesh {
        positions: Vec::with_capacity(nr * nc),
        normals: Vec::with_capacity(nr * nc),
        colors: Vec::with_capacity(nr * nc),
        triangles: Vec::with_capacity(2 * (nr - 1) * (nc - 1)),
    };
    for r in 0..nr {
        let (r0, r1) = (r.saturating_sub(1), (r + 1).min(nr - 1));
        for c in 0..nc {
            let (c0, c1) = (c.saturating_sub(1), (c + 1).min(nc - 1));
            let (x, y, z) = (xs[c], ys[r], heights[r][c]);
            mesh.positions
                .push([x as f32, y as f32, (z - MESH_BELOW) as f32]);
            // The normal from the slopes between the drawn neighbours (one-sided at the edges).
            let dz_dx = (heights[r][c1] - heights[r][c0]) / (xs[c1] - xs[c0]);
            let dz_dy = (heights[r1][c] - heights[r0][c]) / (ys[r1] - ys[r0]);
            let n = Vector3::new(-dz_dx, -dz_dy, 1.0).normalize();
            mesh.normals.push(p3(&n));
            mesh.colors.push(mu_color(ground.friction().mu_at(x, y)));
        }
    }
    let index = |r: usize, c: usize| (r * nc + c) as u32;
    for r in 0..nr - 1 {
        for c in 0..nc - 1 {
            // Row r is the cell's upper (+y) edge. The contacts' height field splits a cell
            // along the diagonal from its (−x, −y) corner to its (+x, +y) one; counter-clockwise
            // seen from above.
            let (upper_left, upper_right) = (index(r, c), index(r, c + 1));
            let (lower_left, lower_right) = (index(r + 1, c), index(r + 1, c + 1));
            mesh.triangles.push([lower_left, lower_right, upper_right]);
            mesh.triangles.push([lower_left, upper_right, upper_left]);
        }
    }
    Some(mesh)
}

/// The nodes from the one at or before `from` to the one at or after `to` (in cells from the
/// grid's first node), within 0..=`last`, at least two.
fn node_span(from: f64, to: f64, last: usize) -> (usize, usize) {
    // A hair of slack: a bound that falls on a node in exact arithmetic stays on it.
    let first = ((from + 1e-9).floor().max(0.0) as usize).min(last - 1);
    let end = ((to - 1e-9).ceil().max(0.0) as usize).clamp(first + 1, last);
    (first, end)
}

/// Every `stride`-th index from `span.0`, and `span.1`.
fn every(span: (usize, usize), stride: usize) -> Vec<usize> {
    let mut picked: Vec<usize> = (span.0..=span.1).step_by(stride).collect();
    if picked.last() != Some(&span.1) {
        picked.push(span.1);
    }
    picked
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use crate::ground::{GroundSpec, PatchSpec, RampSpec};

    /// A 10° ramp from x = 0 to 3 m with a μ = 0.2 patch across its foot (the recording tests').
    pub(in crate::record::rerun) fn ramp_ground(half_size: f64, cell_size: f64) -> Ground {
        let spec = GroundSpec {
            half_size,
            cell_size: Some(cell_size),
            patches: vec![PatchSpec {
                min: [0.0, -2.0],
                max: [0.6, 2.0],
                mu: 0.2,
                mu_kinetic: None,
            }],
            ramps: vec![RampSpec {
                foot: 0.0,
                length: 3.0,
                grade_deg: 10.0,
                heading_deg: 0.0,
            }],
            ..GroundSpec::default()
        };
        Ground::new(&spec, 9.81)
    }

    #[test]
    fn the_relief_mesh_lies_on_the_grid_coloured_by_mu() {
        let ground = ramp_ground(8.0, 0.05);
        let mesh = relief_mesh(&ground, [-3.0, -2.0], [6.0, 2.0]).expect("a relief");
        // 9 m × 4 m at 5 cm: 181 × 81 nodes, all of them.
        assert_eq!(mesh.positions.len(), 181 * 81);
        assert_eq!(mesh.triangles.len(), 2 * 180 * 80);
        let tan = 10f64.to_radians().tan();
        for (k, p) in mesh.positions.iter().enumerate() {
            let x = p[0] as f64;
            let expected = x.clamp(0.0, 3.0) * tan - MESH_BELOW;
            assert!((p[2] as f64 - expected).abs() < 1e-5, "vertex {k} {p:?}");
            let n = mesh.normals[k];
            assert!((n[0] * n[0] + n[1] * n[1] + n[2] * n[2] - 1.0).abs() < 1e-5);
            assert!(n[1].abs() < 1e-6 && n[2] > 0.9, "{n:?}");
            // (The vertex's x in f32 may fall on the other side of a patch's edge.)
            let on_edge = [0.0, 0.6].iter().any(|e| (x - e).abs() < 1e-4);
            if !on_edge {
                let mu = ground.friction().mu_at(x, p[1] as f64);
                assert_eq!(mesh.colors[k], mu_color(mu), "vertex {k} {p:?}");
            }
        }
        let mid_ramp = mesh
            .positions
            .iter()
            .position(|p| (p[0] - 1.5).abs() < 1e-4 && p[1].abs() < 1e-4)
            .expect("a node at (1.5, 0)");
        let n = mesh.normals[mid_ramp];
        assert!(
            (n[0] as f64 + 10f64.to_radians().sin()).abs() < 1e-5,
            "{n:?}"
        );
        assert_eq!(mesh.colors[mid_ramp], mu_color(0.7));
        let on_patch = mesh
            .positions
            .iter()
            .position(|p| (p[0] - 0.3).abs() < 1e-4 && p[1].abs() < 1e-4)
            .expect("a node at (0.3, 0)");
        assert_eq!(mesh.colors[on_patch], mu_color(0.2));
        // Counter-clockwise seen from above.
        for t in &mesh.triangles {
            let [a, b, c] = t.map(|v| mesh.positions[v as usize]);
            let cross = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
            assert!(cross > 0.0, "{t:?}");
        }
    }

    #[test]
    fn a_fine_relief_grid_is_drawn_every_kth_node_to_the_region_s_edges() {
        // 2001 × 2001 nodes; the region spans 1600 cells along x.
        let ground = ramp_ground(10.0, 0.01);
        let mesh = relief_mesh(&ground, [-8.0, -2.0], [8.0, 2.0]).expect("a relief");
        let (xs, ys): (Vec<f32>, Vec<f32>) = mesh.positions.iter().map(|p| (p[0], p[1])).unzip();
        let side = |v: &[f32]| {
            let mut v = v.to_vec();
            v.sort_by(f32::total_cmp);
            v.dedup();
            v
        };
        let (xs, ys) = (side(&xs), side(&ys));
        assert!(xs.len() <= MESH_SIDE_MAX && ys.len() <= MESH_SIDE_MAX);
        assert!(xs.len() > 200, "{}", xs.len());
        assert_eq!((xs[0], *xs.last().unwrap()), (-8.0, 8.0));
        assert!((ys[0] + 2.0).abs() < 1e-5 && (ys.last().unwrap() - 2.0).abs() < 1e-5);
        assert_eq!(mesh.positions.len(), xs.len() * ys.len());
        let tan = 10f64.to_radians().tan();
        for p in &mesh.positions {
            let expected = (p[0] as f64).clamp(0.0, 3.0) * tan - MESH_BELOW;
            assert!((p[2] as f64 - expected).abs() < 1e-5, "{p:?}");
        }
    }

    #[test]
    fn the_plane_has_no_relief_mesh() {
        let ground = Ground::new(&GroundSpec::default(), 9.81);
        assert!(relief_mesh(&ground, [-3.0, -3.0], [3.0, 3.0]).is_none());
    }
}
