//! The scene's `[ground]`: its friction (a base μ, rectangular patches, a gradient), its extent
//! and its slope, each part checked against its physical range.

use serde::{Deserialize, Serialize};

use super::relief::{HeightMapSpec, HumpSpec, RampSpec, Relief, StepSpec};
use crate::param::{self, ParamError};

/// The terrain grid's default spacing (m): fine enough for a 5 cm wheel over a 1 m hump.
pub const DEFAULT_CELL_SIZE: f64 = 0.05;

/// The most nodes of the terrain grid (4 M: 16 MB of heights).
pub const MOST_TERRAIN_NODES: f64 = 4.2e6;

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
    /// Ramp sections over the plane.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub ramps: Vec<RampSpec>,
    /// Humps and dips.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub humps: Vec<HumpSpec>,
    /// Steps and kerbs.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub steps: Vec<StepSpec>,
    /// A height map from a PNG or CSV file.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub height_map: Option<HeightMapSpec>,
    /// Spacing of the grid the relief is sampled on for the contacts (m); absent: 0.05 m, or
    /// the height map's resolution if finer.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cell_size: Option<f64>,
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
            ramps: Vec::new(),
            humps: Vec::new(),
            steps: Vec::new(),
            height_map: None,
            cell_size: None,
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
    pub(super) fn mu_at(&self, x: f64, y: f64) -> f64 {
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
        for (i, r) in self.ramps.iter().enumerate() {
            r.validate().map_err(|e| e.within(&format!("ramps[{i}]")))?;
        }
        for (i, h) in self.humps.iter().enumerate() {
            h.validate().map_err(|e| e.within(&format!("humps[{i}]")))?;
        }
        for (i, s) in self.steps.iter().enumerate() {
            s.validate().map_err(|e| e.within(&format!("steps[{i}]")))?;
        }
        if let Some(map) = &self.height_map {
            map.validate().map_err(|e| e.within("height_map"))?;
        }
        if let Some(cell) = self.cell_size {
            param::positive("cell_size", cell, "(m)")?;
        }
        let nodes = (2.0 * self.half_size / self.cell_size()).ceil() + 1.0;
        if !self.relief().is_empty() && nodes * nodes > MOST_TERRAIN_NODES {
            return Err(ParamError::new(
                "cell_size",
                format!(
                    "is {} m over a ground of half_size {} m: {nodes} × {nodes} nodes, expected at \
                     most {MOST_TERRAIN_NODES} (a larger cell_size or a smaller half_size)",
                    param::shown(self.cell_size()),
                    param::shown(self.half_size)
                ),
            ));
        }
        Ok(())
    }

    /// Everything over the plane.
    pub fn relief(&self) -> Relief {
        Relief {
            ramps: self.ramps.clone(),
            humps: self.humps.clone(),
            steps: self.steps.clone(),
            height_map: self.height_map.clone(),
        }
    }

    /// Spacing of the terrain grid (m).
    pub fn cell_size(&self) -> f64 {
        self.cell_size.unwrap_or_else(|| {
            let map = self
                .height_map
                .as_ref()
                .map_or(f64::INFINITY, |m| m.resolution);
            DEFAULT_CELL_SIZE.min(map)
        })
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
