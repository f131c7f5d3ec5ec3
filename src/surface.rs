//! The friction map of the ground: a base μ with rectangular patches of their own μ.
//!
//! One description serves the physics (one ground collider whose contacts get the μ of the
//! map at their point, through a contact hook), the torque limiter (which may assume the μ
//! under each wheel), the analytic models and the recording (which colours the ground by μ
//! with the cells of [`SurfaceMap::cells`]).

use crate::scene::GroundSpec;

/// An axis-aligned rectangle of the ground with one friction coefficient.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    /// Lower corner (x, y) (m).
    pub min: [f64; 2],
    /// Upper corner (x, y) (m).
    pub max: [f64; 2],
    /// Static friction coefficient μ_s.
    pub mu: f64,
    /// Kinetic friction coefficient μ_k (≤ μ_s).
    pub mu_kinetic: f64,
}

/// μ as a function of position on the ground.
#[derive(Debug, Clone)]
pub struct SurfaceMap {
    /// μ_s outside every patch.
    pub base_mu: f64,
    /// μ_k outside every patch.
    pub base_mu_kinetic: f64,
    /// Half the side of the square ground (m).
    pub half_size: f64,
    /// Patches in scene order; a later one wins where they overlap.
    pub patches: Vec<Cell>,
}

impl SurfaceMap {
    /// The map of a scene's ground.
    pub fn new(ground: &GroundSpec) -> Self {
        SurfaceMap {
            base_mu: ground.mu,
            base_mu_kinetic: ground.mu_kinetic.unwrap_or(ground.mu),
            half_size: ground.half_size,
            patches: ground
                .patches
                .iter()
                .map(|p| Cell {
                    min: p.min,
                    max: p.max,
                    mu: p.mu,
                    mu_kinetic: p.mu_kinetic.unwrap_or(p.mu),
                })
                .collect(),
        }
    }

    /// μ_s at (x, y).
    pub fn mu_at(&self, x: f64, y: f64) -> f64 {
        self.friction_at(x, y).0
    }

    /// (μ_s, μ_k) at (x, y).
    pub fn friction_at(&self, x: f64, y: f64) -> (f64, f64) {
        self.patches
            .iter()
            .rev()
            .find(|c| x >= c.min[0] && x < c.max[0] && y >= c.min[1] && y < c.max[1])
            .map_or((self.base_mu, self.base_mu_kinetic), |c| {
                (c.mu, c.mu_kinetic)
            })
    }

    /// Whether the friction varies over the ground or between static and kinetic.
    pub fn is_uniform_coulomb(&self) -> bool {
        self.patches.is_empty() && self.base_mu == self.base_mu_kinetic
    }

    /// Whether (x, y) is on the ground at all.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        x.abs() <= self.half_size && y.abs() <= self.half_size
    }

    /// Non-overlapping cells covering the whole ground, each with one μ: the grid made by all
    /// patch edges, with equal-μ neighbours along x merged.
    pub fn cells(&self) -> Vec<Cell> {
        let h = self.half_size;
        let clip = |v: f64| v.clamp(-h, h);
        let mut xs = vec![-h, h];
        let mut ys = vec![-h, h];
        for p in &self.patches {
            xs.extend([clip(p.min[0]), clip(p.max[0])]);
            ys.extend([clip(p.min[1]), clip(p.max[1])]);
        }
        for v in [&mut xs, &mut ys] {
            v.sort_by(f64::total_cmp);
            v.dedup();
        }
        let mut cells = Vec::new();
        for j in 0..ys.len() - 1 {
            let (y0, y1) = (ys[j], ys[j + 1]);
            let mut run: Option<Cell> = None;
            for i in 0..xs.len() - 1 {
                let (x0, x1) = (xs[i], xs[i + 1]);
                let (mu, mu_kinetic) = self.friction_at((x0 + x1) / 2.0, (y0 + y1) / 2.0);
                match &mut run {
                    Some(c) if c.mu == mu && c.mu_kinetic == mu_kinetic => c.max[0] = x1,
                    _ => {
                        if let Some(c) = run.take() {
                            cells.push(c);
                        }
                        run = Some(Cell {
                            min: [x0, y0],
                            max: [x1, y1],
                            mu,
                            mu_kinetic,
                        });
                    }
                }
            }
            cells.extend(run);
        }
        cells
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::PatchSpec;

    #[test]
    fn cells_tile_the_ground_and_carry_the_patch_mu() {
        let map = SurfaceMap::new(&GroundSpec {
            mu: 0.7,
            mu_kinetic: None,
            half_size: 10.0,
            patches: vec![
                PatchSpec {
                    min: [0.0, -1.0],
                    max: [4.0, 1.0],
                    mu: 0.1,
                    mu_kinetic: None,
                },
                PatchSpec {
                    min: [2.0, 0.0],
                    max: [20.0, 3.0],
                    mu: 0.3,
                    mu_kinetic: None,
                },
            ],
        });
        let cells = map.cells();
        let area: f64 = cells
            .iter()
            .map(|c| (c.max[0] - c.min[0]) * (c.max[1] - c.min[1]))
            .sum();
        assert!(
            (area - 400.0).abs() < 1e-9,
            "cells cover {area} m², not 400"
        );
        for c in &cells {
            let centre = [(c.min[0] + c.max[0]) / 2.0, (c.min[1] + c.max[1]) / 2.0];
            assert_eq!(c.mu, map.mu_at(centre[0], centre[1]));
        }
        assert_eq!(map.mu_at(1.0, 0.5), 0.1);
        assert_eq!(map.mu_at(3.0, 0.5), 0.3, "the later patch wins");
        assert_eq!(map.mu_at(-5.0, 5.0), 0.7);
    }
}
