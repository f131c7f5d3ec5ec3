//! The tyre: how a wheel's tangential force follows from its slip, one law for the contact
//! physics and the analytic models alike (`[tyre]`, `docs/tyres.md`).
//!
//! - `rigid`: a point contact with Coulomb friction. No force law of slip: the contact sticks
//!   while it can (Rapier's contact constraint in the physics, the stick solve in the analytic
//!   model) and slides at μ_k N.
//! - `brush`: the brush model of a tyre's contact patch, linear in slip at small slip (force
//!   per unit load = slip stiffness × slip) and saturating on the friction circle μ N.
//! - `burckhardt`: Burckhardt's adhesion–slip curve μ(s), rising to a peak at a slip of
//!   5–20 % and falling towards the locked-wheel value, with published coefficient sets.
//!
//! The force laws are functions of the contact's normalised slip σ = v_c / V (v_c the contact
//! point's velocity in the wheel frame — forward, lateral — and V the larger of the wheel's
//! rolling and ground speeds): the longitudinal slip ratio κ = −σ_x, the slip angle
//! tan α ≈ σ_y. [`implicit`] finds the force of a step from them, for both sides.

pub mod implicit;
mod law;

pub use law::{Coefficients, Curve, Shape, TyreLaw};

use serde::{Deserialize, Serialize};

use crate::param::{self, ParamError};

/// Which tyre law (`tyre.model`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum TyreModel {
    /// Point contact, Coulomb friction: no slip below μ_s N.
    #[default]
    Rigid,
    /// Brush model: linear creep, saturating on μ N.
    Brush,
    /// Burckhardt's μ(s) curve.
    Burckhardt,
}

/// The scene's `[tyre]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TyreParams {
    /// The law.
    pub model: TyreModel,
    /// Brush: longitudinal slip stiffness per unit load, C_κ / N (per unit slip ratio).
    pub longitudinal_stiffness: f64,
    /// Brush: cornering stiffness per unit load, C_α / N (1/rad).
    pub cornering_stiffness: f64,
    /// Burckhardt: the published coefficient set whose curve shape is used.
    pub surface: Curve,
    /// Burckhardt: the curve's coefficients (c1, c2, c3) instead of a named set.
    pub coefficients: Option<[f64; 3]>,
    /// The floor of the slip's reference speed V (m/s): below it a slip velocity is a creep
    /// velocity, F = N g(v_c / V_min), as a tyre at rest answers a force by creeping.
    pub min_speed: f64,
}

impl Default for TyreParams {
    fn default() -> Self {
        TyreParams {
            model: TyreModel::Rigid,
            longitudinal_stiffness: 15.0,
            cornering_stiffness: 15.0,
            surface: Curve::DryAsphalt,
            coefficients: None,
            min_speed: 0.05,
        }
    }
}

impl TyreParams {
    /// Checks the values; keys relative to `[tyre]`.
    pub fn validate(&self) -> Result<(), ParamError> {
        param::positive("longitudinal_stiffness", self.longitudinal_stiffness, "(1)")?;
        param::positive("cornering_stiffness", self.cornering_stiffness, "(1/rad)")?;
        param::positive("min_speed", self.min_speed, "(m/s)")?;
        if self.min_speed > 1.0 {
            return Err(ParamError::new(
                "min_speed",
                format!(
                    "got {}, expected at most 1 m/s (it is a floor for slow wheels)",
                    param::shown(self.min_speed)
                ),
            ));
        }
        if let Some(c) = self.coefficients {
            Coefficients::new(c).map_err(|m| ParamError::new("coefficients", m))?;
        }
        Ok(())
    }

    /// The law these parameters describe, or `None` for `rigid` (no law of slip).
    pub fn law(&self) -> Option<TyreLaw> {
        let shape = match self.model {
            TyreModel::Rigid => return None,
            TyreModel::Brush => Shape::Brush {
                longitudinal: self.longitudinal_stiffness,
                lateral: self.cornering_stiffness,
            },
            TyreModel::Burckhardt => {
                let named = self.surface.coefficients();
                // `validate` refused coefficients that fail; the named sets all pass.
                let curve = Coefficients::new(self.coefficients.unwrap_or(named))
                    .or_else(|_| Coefficients::new(named))
                    .ok()?;
                Shape::Burckhardt(curve)
            }
        };
        Some(TyreLaw {
            shape,
            min_speed: self.min_speed,
        })
    }
}
