//! The ground's relief (`[ground]`'s `ramps`, `humps`, `steps` and `height_map`): shapes over
//! the plane, each a height z = h(x, y) (m) in the ground's frame, summed. Each profile runs
//! along a heading ψ: its distance s = x cos ψ + y sin ψ (m) says where a point lies on it.

use std::path::PathBuf;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::height_map::HeightGrid;
use crate::param::{self, ParamError};

/// A ramp section (`[[ground.ramps]]`): level up to its foot, rising at `grade_deg` over
/// `length` (m, horizontal) towards `heading_deg`, level again at its top,
/// `length · tan(grade)` higher.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RampSpec {
    /// Where the foot is, as a distance along the heading from the origin (m).
    pub foot: f64,
    /// Horizontal length from foot to top (m).
    pub length: f64,
    /// Grade α (degrees), in (−60, 60]; negative: a ramp down.
    pub grade_deg: f64,
    /// The uphill direction (degrees from x).
    #[serde(default)]
    pub heading_deg: f64,
}

/// A hump or a dip (`[[ground.humps]]`): a cosine profile h(s) = H/2 (1 + cos(2π (s − s₀)/L))
/// for |s − s₀| < L/2, smooth at its ends, whose crest has radius of curvature
/// ρ = L² / (2π² |H|).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HumpSpec {
    /// Where the crest is, as a distance along the heading from the origin (m).
    pub at: f64,
    /// Length of its base L (m).
    pub length: f64,
    /// Its height H (m); negative: a dip.
    pub height: f64,
    /// The direction across the hump (degrees from x).
    #[serde(default)]
    pub heading_deg: f64,
}

/// A step or kerb (`[[ground.steps]]`): the ground `height` higher (negative: lower) beyond
/// distance `at` along the heading. On the terrain grid it rises over one cell.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepSpec {
    /// Where the step is, as a distance along the heading from the origin (m).
    pub at: f64,
    /// Its height (m); negative: a step down.
    pub height: f64,
    /// The direction the step rises towards (degrees from x).
    #[serde(default)]
    pub heading_deg: f64,
}

/// A height map (`[ground.height_map]`): a grayscale PNG (8 or 16 bit; white is
/// `height_scale`, black 0) or a CSV grid of numbers (each × `height_scale`), one sample per
/// `resolution` metres, its first row the map's +y edge (as an image is seen from above), its
/// centre at `centre`; 0 outside it.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeightMapSpec {
    /// The PNG or CSV file, relative to the scene file.
    pub file: PathBuf,
    /// Distance between neighbouring samples (m).
    pub resolution: f64,
    /// Height of white (PNG) or the factor on each number (CSV) (m).
    #[serde(default = "unit_scale")]
    pub height_scale: f64,
    /// Where the map's centre lies on the ground (x, y) (m).
    #[serde(default)]
    pub centre: [f64; 2],
    /// The samples, read from `file` when the scene is loaded.
    #[serde(skip)]
    pub grid: Option<Arc<HeightGrid>>,
}

fn unit_scale() -> f64 {
    1.0
}

impl PartialEq for HeightMapSpec {
    fn eq(&self, other: &Self) -> bool {
        self.file == other.file
            && self.resolution == other.resolution
            && self.height_scale == other.height_scale
            && self.centre == other.centre
    }
}

/// The profile coordinate s of (x, y) along `heading_deg`.
fn along(x: f64, y: f64, heading_deg: f64) -> f64 {
    let (s, c) = heading_deg.to_radians().sin_cos();
    x * c + y * s
}

impl RampSpec {
    /// Its height at (x, y) (m).
    pub fn height(&self, x: f64, y: f64) -> f64 {
        let s = along(x, y, self.heading_deg) - self.foot;
        s.clamp(0.0, self.length) * self.grade_deg.to_radians().tan()
    }

    pub(super) fn validate(&self) -> Result<(), ParamError> {
        param::finite("foot", self.foot)?;
        param::positive("length", self.length, "(m)")?;
        param::finite("heading_deg", self.heading_deg)?;
        if !(self.grade_deg > -60.0 && self.grade_deg <= 60.0) {
            return Err(ParamError::new(
                "grade_deg",
                format!(
                    "is {}, expected a grade in (-60, 60] degrees",
                    self.grade_deg
                ),
            ));
        }
        Ok(())
    }
}

impl HumpSpec {
    /// Its height at (x, y) (m).
    pub fn height(&self, x: f64, y: f64) -> f64 {
        let s = along(x, y, self.heading_deg) - self.at;
        if s.abs() >= self.length / 2.0 {
            0.0
        } else {
            self.height / 2.0 * (1.0 + (std::f64::consts::TAU * s / self.length).cos())
        }
    }

    /// The radius of curvature of its crest ρ = L² / (2π² |H|) (m).
    pub fn crest_radius(&self) -> f64 {
        self.length.powi(2) / (2.0 * std::f64::consts::PI.powi(2) * self.height.abs())
    }

    pub(super) fn validate(&self) -> Result<(), ParamError> {
        param::finite("at", self.at)?;
        param::positive("length", self.length, "(m)")?;
        param::finite("heading_deg", self.heading_deg)?;
        param::finite("height", self.height)?;
        if self.height.abs() > self.length {
            return Err(ParamError::new(
                "height",
                format!(
                    "is {} m, expected at most the hump's length {} m",
                    self.height, self.length
                ),
            ));
        }
        Ok(())
    }
}

impl StepSpec {
    /// Its height at (x, y) (m).
    pub fn height(&self, x: f64, y: f64) -> f64 {
        if along(x, y, self.heading_deg) >= self.at {
            self.height
        } else {
            0.0
        }
    }

    pub(super) fn validate(&self) -> Result<(), ParamError> {
        param::finite("at", self.at)?;
        param::finite("heading_deg", self.heading_deg)?;
        param::finite("height", self.height)?;
        if self.height.abs() > 1.0 {
            return Err(ParamError::new(
                "height",
                format!("is {} m, expected a step of at most 1 m", self.height),
            ));
        }
        Ok(())
    }
}

impl HeightMapSpec {
    /// Its height at (x, y) (m): bilinear between its samples, 0 off the map (and before the
    /// file is read).
    pub fn height(&self, x: f64, y: f64) -> f64 {
        let Some(grid) = &self.grid else {
            return 0.0;
        };
        let (cols, rows) = (grid.cols as f64 - 1.0, grid.rows as f64 - 1.0);
        // Column j runs along +x, row i along −y, both from the map's corner.
        let u = (x - self.centre[0]) / self.resolution + cols / 2.0;
        let v = rows / 2.0 - (y - self.centre[1]) / self.resolution;
        if !(u >= 0.0 && u <= cols && v >= 0.0 && v <= rows) {
            return 0.0;
        }
        let (j, i) = (
            (u.floor() as usize).min(grid.cols - 2),
            (v.floor() as usize).min(grid.rows - 2),
        );
        let (fu, fv) = (u - j as f64, v - i as f64);
        let h = |i: usize, j: usize| grid.at(i, j);
        let top = h(i, j) * (1.0 - fu) + h(i, j + 1) * fu;
        let bottom = h(i + 1, j) * (1.0 - fu) + h(i + 1, j + 1) * fu;
        (top * (1.0 - fv) + bottom * fv) * self.height_scale
    }

    pub(super) fn validate(&self) -> Result<(), ParamError> {
        param::positive("resolution", self.resolution, "(m)")?;
        param::finite("height_scale", self.height_scale)?;
        if self.height_scale.abs() > 100.0 {
            return Err(ParamError::new(
                "height_scale",
                format!("is {} m, expected at most 100 m", self.height_scale),
            ));
        }
        for j in 0..2 {
            param::finite("centre", self.centre[j])?;
        }
        if self.grid.is_none() {
            return Err(ParamError::new(
                "file",
                format!(
                    "{}: not read (load the scene from its file)",
                    self.file.display()
                ),
            ));
        }
        Ok(())
    }
}

/// Everything over the plane: `[ground]`'s ramps, humps, steps and height map.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Relief {
    /// Ramp sections.
    pub ramps: Vec<RampSpec>,
    /// Humps and dips.
    pub humps: Vec<HumpSpec>,
    /// Steps and kerbs.
    pub steps: Vec<StepSpec>,
    /// A height map.
    pub height_map: Option<HeightMapSpec>,
}

impl Relief {
    /// Whether there is nothing over the plane.
    pub fn is_empty(&self) -> bool {
        self.ramps.is_empty()
            && self.humps.is_empty()
            && self.steps.is_empty()
            && self.height_map.is_none()
    }

    /// The height of the ground at (x, y) (m): the sum of every shape's.
    pub fn height(&self, x: f64, y: f64) -> f64 {
        let ramps: f64 = self.ramps.iter().map(|r| r.height(x, y)).sum();
        let humps: f64 = self.humps.iter().map(|h| h.height(x, y)).sum();
        let steps: f64 = self.steps.iter().map(|s| s.height(x, y)).sum();
        let map = self.height_map.as_ref().map_or(0.0, |m| m.height(x, y));
        ramps + humps + steps + map
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profiles_have_their_closed_form_heights() {
        let ramp = RampSpec {
            foot: 1.0,
            length: 2.0,
            grade_deg: 45.0,
            heading_deg: 90.0,
        };
        assert_eq!(ramp.height(5.0, 0.5), 0.0);
        assert!((ramp.height(-3.0, 2.0) - 1.0).abs() < 1e-12);
        assert!(
            (ramp.height(0.0, 7.0) - 2.0).abs() < 1e-12,
            "level at its top"
        );
        let hump = HumpSpec {
            at: 0.0,
            length: 2.0,
            height: 0.1,
            heading_deg: 0.0,
        };
        assert!((hump.height(0.0, 3.0) - 0.1).abs() < 1e-15);
        assert!(hump.height(1.0, 0.0).abs() < 1e-15 && hump.height(-1.5, 0.0) == 0.0);
        // ρ = L² / (2π² H): the profile's second derivative at the crest is −1/ρ.
        let d = 1e-4;
        let second =
            (hump.height(d, 0.0) - 2.0 * hump.height(0.0, 0.0) + hump.height(-d, 0.0)) / (d * d);
        assert!(
            (second * hump.crest_radius() + 1.0).abs() < 1e-5,
            "{second}"
        );
    }
}
