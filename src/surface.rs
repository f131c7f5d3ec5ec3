//! The ground and its friction map: the scene's `[ground]` parameters, and μ as a function of
//! position (a base μ with rectangular patches of their own).
//!
//! One map, built once per run next to the [`crate::robot::RobotModel`], serves the physics (one
//! ground collider whose contacts get the μ of the map at their point, through a contact hook),
//! the torque limiter (which may assume the μ under each wheel), the analytic models and the
//! recording (which colours the ground by μ with the cells of [`SurfaceMap::cells`]).

use serde::{Deserialize, Serialize};

use crate::param::{self, ParamError};

/// The ground: a plane of friction μ with rectangular patches of their own μ (`[ground]`).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GroundSpec {
    /// Static friction coefficient μ_s of the ground (plain Coulomb: also μ_k).
    #[serde(alias = "mu_static")]
    pub mu: f64,
    /// Kinetic friction coefficient μ_k (≤ μ_s); absent: equal to `mu`.
    pub mu_kinetic: Option<f64>,
    /// Half the side of the square ground (m), centred on the origin.
    pub half_size: f64,
    /// Rectangles with their own μ; a later patch wins where patches overlap.
    pub patches: Vec<PatchSpec>,
}

impl Default for GroundSpec {
    fn default() -> Self {
        GroundSpec {
            mu: 0.7,
            mu_kinetic: None,
            half_size: 50.0,
            patches: Vec::new(),
        }
    }
}

/// A rectangle of the ground with its own friction.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PatchSpec {
    /// Lower corner (x, y) (m).
    pub min: [f64; 2],
    /// Upper corner (x, y) (m).
    pub max: [f64; 2],
    /// Static friction coefficient μ_s.
    #[serde(alias = "mu_static")]
    pub mu: f64,
    /// Kinetic friction coefficient μ_k (≤ μ_s); absent: equal to `mu`.
    #[serde(default)]
    pub mu_kinetic: Option<f64>,
}

impl GroundSpec {
    /// Checks every value against its physical range; keys relative to `[ground]`.
    pub fn validate(&self) -> Result<(), ParamError> {
        friction_coefficient("mu", self.mu)?;
        kinetic_at_most_static("mu_kinetic", self.mu, self.mu_kinetic)?;
        param::positive("half_size", self.half_size, "(m)")?;
        if self.half_size > 1e4 {
            return Err(ParamError::new(
                "half_size",
                format!("got {}, expected at most 1e4 m", self.half_size),
            ));
        }
        for (i, p) in self.patches.iter().enumerate() {
            p.validate()
                .map_err(|e| e.within(&format!("patches[{i}]")))?;
        }
        Ok(())
    }
}

impl PatchSpec {
    fn validate(&self) -> Result<(), ParamError> {
        friction_coefficient("mu", self.mu)?;
        kinetic_at_most_static("mu_kinetic", self.mu, self.mu_kinetic)?;
        for j in 0..2 {
            param::finite("min", self.min[j])?;
            param::finite("max", self.max[j])?;
            if self.max[j] <= self.min[j] {
                return Err(ParamError::new(
                    "max",
                    format!(
                        "got max {:?} min {:?}, expected max > min on both axes",
                        self.max, self.min
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// A friction coefficient: finite, in [0, 100] (real surfaces are below ≈ 2; the contact
/// solver works in f32).
fn friction_coefficient(key: &str, mu: f64) -> Result<(), ParamError> {
    param::non_negative(key, mu, "(friction coefficient)")?;
    if mu > 100.0 {
        return Err(ParamError::new(
            key,
            format!("got {mu}, expected a friction coefficient of at most 100"),
        ));
    }
    Ok(())
}

fn kinetic_at_most_static(
    key: &str,
    mu_static: f64,
    mu_kinetic: Option<f64>,
) -> Result<(), ParamError> {
    match mu_kinetic {
        Some(k) if !(k.is_finite() && k >= 0.0 && k <= mu_static) => Err(ParamError::new(
            key,
            format!("got {k}, expected a kinetic friction coefficient in [0, μ_s = {mu_static}]"),
        )),
        _ => Ok(()),
    }
}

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

/// μ as a function of position on the ground.
#[derive(Debug, Clone)]
pub struct SurfaceMap {
    /// Friction outside every patch.
    pub base: Friction,
    /// Half the side of the square ground (m).
    pub half_size: f64,
    /// Patches in scene order; a later one wins where they overlap.
    pub patches: Vec<Cell>,
}

impl SurfaceMap {
    /// The map of a scene's ground.
    pub fn new(ground: &GroundSpec) -> Self {
        let friction = |mu: f64, kinetic: Option<f64>| Friction {
            mu_static: mu,
            mu_kinetic: kinetic.unwrap_or(mu),
        };
        SurfaceMap {
            base: friction(ground.mu, ground.mu_kinetic),
            half_size: ground.half_size,
            patches: ground
                .patches
                .iter()
                .map(|p| Cell {
                    min: p.min,
                    max: p.max,
                    friction: friction(p.mu, p.mu_kinetic),
                })
                .collect(),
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
            .map_or(self.base, |c| c.friction)
    }

    /// Whether the friction is the same everywhere and static equals kinetic.
    pub fn is_uniform_coulomb(&self) -> bool {
        self.patches.is_empty() && self.base.mu_static == self.base.mu_kinetic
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
            assert_eq!(c.friction, map.friction_at(centre[0], centre[1]));
        }
        assert_eq!(map.mu_at(1.0, 0.5), 0.1);
        assert_eq!(map.mu_at(3.0, 0.5), 0.3, "the later patch wins");
        assert_eq!(map.mu_at(-5.0, 5.0), 0.7);
    }
}
