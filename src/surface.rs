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
    /// μ varying linearly along a direction, in place of `mu` outside the patches.
    pub gradient: Option<GradientSpec>,
    /// A uniform incline: the whole ground tilted by an angle.
    pub slope: Option<SlopeSpec>,
}

/// A uniform incline (`[ground.slope]`): the ground plane tilted by `angle_deg`, rising
/// towards `uphill_heading_deg` (in the ground's own x-y frame, in which the scene's
/// trajectory, start and patches are given). Modelled by turning gravity instead of the
/// ground, which is exact for a plane: the robot feels g sin α down the slope and g cos α into
/// it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlopeSpec {
    /// Inclination α (degrees), in [0, 60].
    pub angle_deg: f64,
    /// The uphill direction, as a heading in the ground plane (degrees from x).
    #[serde(default)]
    pub uphill_heading_deg: f64,
}

impl SlopeSpec {
    fn validate(&self) -> Result<(), ParamError> {
        if !(self.angle_deg >= 0.0 && self.angle_deg <= 60.0) {
            return Err(ParamError::new(
                "angle_deg",
                format!(
                    "is {}, expected an inclination in [0, 60] degrees",
                    self.angle_deg
                ),
            ));
        }
        param::finite("uphill_heading_deg", self.uphill_heading_deg)
    }
}

impl Default for GroundSpec {
    fn default() -> Self {
        GroundSpec {
            mu: 0.7,
            mu_kinetic: None,
            half_size: 50.0,
            patches: Vec::new(),
            gradient: None,
            slope: None,
        }
    }
}

/// A friction gradient (`[ground.gradient]`): μ = `mu_from` up to the line through `from`
/// normal to `to − from`, `mu_to` beyond the one through `to`, linear in between (plain
/// Coulomb, μ_k = μ_s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GradientSpec {
    /// Where μ is `mu_from` (x, y) (m).
    pub from: [f64; 2],
    /// Where μ is `mu_to` (x, y) (m).
    pub to: [f64; 2],
    /// μ at `from`.
    pub mu_from: f64,
    /// μ at `to`.
    pub mu_to: f64,
}

impl GradientSpec {
    fn validate(&self) -> Result<(), ParamError> {
        friction_coefficient("mu_from", self.mu_from)?;
        friction_coefficient("mu_to", self.mu_to)?;
        for j in 0..2 {
            param::finite("from", self.from[j])?;
            param::finite("to", self.to[j])?;
        }
        if self.from == self.to {
            return Err(ParamError::new(
                "to",
                format!("is {:?} as `from`: expected two distinct points", self.to),
            ));
        }
        Ok(())
    }

    /// μ at (x, y): the projection on the gradient's direction, clamped to its ends.
    fn mu_at(&self, x: f64, y: f64) -> f64 {
        let d = [self.to[0] - self.from[0], self.to[1] - self.from[1]];
        let along =
            ((x - self.from[0]) * d[0] + (y - self.from[1]) * d[1]) / (d[0] * d[0] + d[1] * d[1]);
        if along <= 0.0 {
            self.mu_from
        } else if along >= 1.0 {
            self.mu_to
        } else {
            self.mu_from + (self.mu_to - self.mu_from) * along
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
        if let Some(g) = &self.gradient {
            g.validate().map_err(|e| e.within("gradient"))?;
        }
        if let Some(slope) = &self.slope {
            slope.validate().map_err(|e| e.within("slope"))?;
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
    /// Replaces `base` outside the patches.
    pub gradient: Option<GradientSpec>,
    /// The incline, if any.
    pub slope: Option<SlopeSpec>,
}

/// Bands a friction gradient is drawn in, per axis it varies along.
const GRADIENT_BANDS: usize = 20;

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
            gradient: ground.gradient,
            slope: ground.slope,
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

    /// Gravity of magnitude `g` in the ground's frame (z along the ground's normal): (0, 0, −g)
    /// on level ground, −g sin α towards downhill and −g cos α into a slope.
    pub fn gravity(&self, g: f64) -> [f64; 3] {
        match &self.slope {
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
            gradient: None,
            slope: None,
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

    #[test]
    fn a_gradient_is_linear_between_its_ends_and_constant_beyond() {
        let map = SurfaceMap::new(&GroundSpec {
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
        let cells = map.cells();
        let band = cells
            .iter()
            .find(|c| c.min[0] == 0.0 && c.max[0] == 0.5 && c.min[1] < -10.0)
            .expect("a band 0 ≤ x < 0.5");
        assert!((band.friction.mu_static - map.mu_at(0.25, 0.0)).abs() < 1e-12);
    }
}
