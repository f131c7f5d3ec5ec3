//! μ as a function of position: a base μ with rectangular patches of their own, or a gradient.
//! The physics gives each ground contact the μ of the map at its point; the torque limiter, the
//! analytic models and the recording read the same map.

use super::spec::{GradientSpec, GroundSpec};

/// The friction coefficients of a contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Friction {
    /// Static μ_s: the most traction a sticking contact can transmit, per unit normal force.
    pub mu_static: f64,
    /// Kinetic μ_k (≤ μ_s): the traction of a sliding contact, per unit normal force.
    pub mu_kinetic: f64,
}

/// An axis-aligned rectangle of the ground with one friction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    /// Lower corner (x, y) (m).
    pub min: [f64; 2],
    /// Upper corner (x, y) (m).
    pub max: [f64; 2],
    /// Its friction.
    pub friction: Friction,
}

impl Cell {
    fn contains(&self, x: f64, y: f64) -> bool {
        x >= self.min[0] && x < self.max[0] && y >= self.min[1] && y < self.max[1]
    }
}

/// μ as a function of position on the ground (and nothing else: the ground's shape, extent
/// and slope are the [`super::Terrain`]'s).
#[derive(Debug, Clone)]
pub struct FrictionMap {
    /// Friction outside every patch.
    pub base: Friction,
    /// Patches in scene order; a later one wins where they overlap.
    pub patches: Vec<Cell>,
    /// Replaces `base` outside the patches.
    pub gradient: Option<GradientSpec>,
}

/// Bands a friction gradient is drawn in, per axis it varies along.
const GRADIENT_BANDS: usize = 20;

impl FrictionMap {
    /// The friction of a scene's ground.
    pub fn new(ground: &GroundSpec) -> Self {
        let friction = |mu: f64, kinetic: Option<f64>| Friction {
            mu_static: mu,
            mu_kinetic: kinetic.unwrap_or(mu),
        };
        FrictionMap {
            base: friction(ground.mu, ground.mu_kinetic),
            patches: ground
                .patches
                .iter()
                .map(|p| Cell {
                    min: p.min,
                    max: p.max,
                    friction: friction(p.mu, p.mu_kinetic),
                })
                .collect(),
            gradient: ground.gradient,
        }
    }

    /// μ_s at (x, y).
    pub fn mu_at(&self, x: f64, y: f64) -> f64 {
        self.friction_at(x, y).mu_static
    }

    /// The friction at (x, y).
    pub fn friction_at(&self, x: f64, y: f64) -> Friction {
        self.patches
            .iter()
            .rev()
            .find(|c| c.contains(x, y))
            .map_or_else(
                || match &self.gradient {
                    Some(g) => {
                        let mu = g.mu_at(x, y);
                        Friction {
                            mu_static: mu,
                            mu_kinetic: mu,
                        }
                    }
                    None => self.base,
                },
                |c| c.friction,
            )
    }

    /// Whether the friction is the same everywhere and static equals kinetic.
    pub fn is_uniform_coulomb(&self) -> bool {
        self.patches.is_empty()
            && self.gradient.is_none()
            && self.base.mu_static == self.base.mu_kinetic
    }

    /// Non-overlapping cells covering the square ground of half side `h` (m), each with one
    /// μ: the grid made by all patch edges, with equal-μ neighbours along x merged.
    pub fn cells(&self, h: f64) -> Vec<Cell> {
        let clip = |v: f64| v.clamp(-h, h);
        let mut xs = vec![-h, h];
        let mut ys = vec![-h, h];
        for p in &self.patches {
            xs.extend([clip(p.min[0]), clip(p.max[0])]);
            ys.extend([clip(p.min[1]), clip(p.max[1])]);
        }
        // A gradient in bands along each axis it varies on (drawn at each band's mid μ).
        if let Some(g) = &self.gradient {
            for (axis, edges) in [&mut xs, &mut ys].into_iter().enumerate() {
                let (a, b) = (g.from[axis], g.to[axis]);
                if a != b {
                    edges.extend(
                        (0..=GRADIENT_BANDS)
                            .map(|k| clip(a + (b - a) * k as f64 / GRADIENT_BANDS as f64)),
                    );
                }
            }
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
                let friction = self.friction_at((x0 + x1) / 2.0, (y0 + y1) / 2.0);
                match &mut run {
                    Some(c) if c.friction == friction => c.max[0] = x1,
                    _ => {
                        if let Some(c) = run.take() {
                            cells.push(c);
                        }
                        run = Some(Cell {
                            min: [x0, y0],
                            max: [x1, y1],
                            friction,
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
    use crate::ground::PatchSpec;

    #[test]
    fn cells_tile_the_ground_and_carry_the_patch_mu() {
        let map = FrictionMap::new(&GroundSpec {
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
            ..GroundSpec::default()
        });
        let cells = map.cells(10.0);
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
            assert_eq!(c.friction, map.friction_at(centre[0], centre[1]));
        }
        assert_eq!(map.mu_at(1.0, 0.5), 0.1);
        assert_eq!(map.mu_at(3.0, 0.5), 0.3, "the later patch wins");
        assert_eq!(map.mu_at(-5.0, 5.0), 0.7);
    }

    #[test]
    fn a_gradient_is_linear_between_its_ends_and_constant_beyond() {
        let map = FrictionMap::new(&GroundSpec {
            gradient: Some(GradientSpec {
                from: [0.0, 0.0],
                to: [10.0, 0.0],
                mu_from: 0.7,
                mu_to: 0.1,
            }),
            patches: vec![PatchSpec {
                min: [4.0, 4.0],
                max: [6.0, 6.0],
                mu: 0.9,
                mu_kinetic: None,
            }],
            ..GroundSpec::default()
        });
        assert!((map.mu_at(5.0, -3.0) - 0.4).abs() < 1e-12, "midway");
        assert!((map.mu_at(2.5, 7.0) - 0.55).abs() < 1e-12, "a quarter");
        assert_eq!(map.mu_at(-3.0, 0.0), 0.7);
        assert_eq!(map.mu_at(30.0, 0.0), 0.1);
        assert_eq!(map.mu_at(5.0, 5.0), 0.9, "a patch wins over the gradient");
        assert!(!map.is_uniform_coulomb());
        // The drawn bands follow the gradient: 20 between x = 0 and 10, each at its mid μ.
        let cells = map.cells(GroundSpec::default().half_size);
        let band = cells
            .iter()
            .find(|c| c.min[0] == 0.0 && c.max[0] == 0.5 && c.min[1] < -10.0)
            .expect("a band 0 ≤ x < 0.5");
        assert!((band.friction.mu_static - map.mu_at(0.25, 0.0)).abs() < 1e-12);
    }
}
