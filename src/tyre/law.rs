//! The force laws of slip: the brush model and Burckhardt's curve, each a map from the
//! normalised contact slip σ to the tangential force per unit normal load.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::ground::Friction;

/// A tyre force law of slip, with the floor of its slip's reference speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TyreLaw {
    /// The law's shape.
    pub shape: Shape,
    /// The floor of the reference speed V (m/s).
    pub min_speed: f64,
}

/// The force laws.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// The brush model with slip stiffnesses per unit load: C_κ/N along the wheel, C_α/N
    /// across it.
    Brush {
        /// C_κ / N (per unit slip ratio).
        longitudinal: f64,
        /// C_α / N (1/rad).
        lateral: f64,
    },
    /// Burckhardt's curve, its peak scaled to the surface's μ_s.
    Burckhardt(Coefficients),
}

/// Burckhardt's coefficients: μ(s) = c1 (1 − e^(−c2 s)) − c3 s, with its peak (s*, μ(s*)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficients {
    c: [f64; 3],
    peak_slip: f64,
    peak: f64,
}

/// Burckhardt's published coefficient sets (Burckhardt, *Fahrwerktechnik: Radschlupf-
/// Regelsysteme*, 1993, as tabulated by Kiencke and Nielsen, *Automotive Control Systems*).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Curve {
    /// Dry asphalt: c = (1.2801, 23.99, 0.52), peak 1.17 at s = 0.17.
    #[default]
    DryAsphalt,
    /// Wet asphalt: (0.857, 33.822, 0.347), peak 0.80 at s = 0.13.
    WetAsphalt,
    /// Dry concrete: (1.1973, 25.168, 0.5373), peak 1.09 at s = 0.16.
    DryConcrete,
    /// Dry cobblestone: (1.3713, 6.4565, 0.6691), peak 1.00 at s = 0.40.
    DryCobblestone,
    /// Wet cobblestone: (0.4004, 33.708, 0.1204), peak 0.34 at s = 0.14.
    WetCobblestone,
    /// Snow: (0.1946, 94.129, 0.0646), peak 0.19 at s = 0.06.
    Snow,
    /// Ice: (0.05, 306.39, 0), rising to 0.05 within s = 0.02.
    Ice,
}

impl Curve {
    /// Every set, for the docs and tests.
    pub const ALL: [Curve; 7] = [
        Curve::DryAsphalt,
        Curve::WetAsphalt,
        Curve::DryConcrete,
        Curve::DryCobblestone,
        Curve::WetCobblestone,
        Curve::Snow,
        Curve::Ice,
    ];

    /// (c1, c2, c3).
    pub fn coefficients(self) -> [f64; 3] {
        match self {
            Curve::DryAsphalt => [1.2801, 23.99, 0.52],
            Curve::WetAsphalt => [0.857, 33.822, 0.347],
            Curve::DryConcrete => [1.1973, 25.168, 0.5373],
            Curve::DryCobblestone => [1.3713, 6.4565, 0.6691],
            Curve::WetCobblestone => [0.4004, 33.708, 0.1204],
            Curve::Snow => [0.1946, 94.129, 0.0646],
            Curve::Ice => [0.05, 306.39, 0.0],
        }
    }
}

impl Shape {
    /// The brush's stiffness-weighted slip w = (C_κ σ_x, C_α σ_y); σ itself for a curve.
    fn weighted(&self, sigma: Vector2<f64>) -> Vector2<f64> {
        match *self {
            Shape::Brush {
                longitudinal,
                lateral,
            } => Vector2::new(longitudinal * sigma.x, lateral * sigma.y),
            Shape::Burckhardt(_) => sigma,
        }
    }
}

impl Coefficients {
    /// The curve (c1, c2, c3), checked: c1, c2 > 0, c3 ≥ 0, and μ(s) ≥ 0 up to s = 1 (a
    /// curve that went negative would push a sliding wheel along its slip).
    pub fn new(c: [f64; 3]) -> Result<Self, String> {
        let [c1, c2, c3] = c;
        let finite = c1.is_finite() && c2.is_finite() && c3.is_finite();
        if !finite || c1 <= 0.0 || c2 <= 0.0 || c3 < 0.0 {
            return Err(format!(
                "got {c:?}, expected [c1, c2, c3] with c1 > 0, c2 > 0, c3 ≥ 0"
            ));
        }
        let mu = |s: f64| c1 * (1.0 - (-c2 * s).exp()) - c3 * s;
        if mu(1.0) < 0.0 {
            return Err(format!(
                "got {c:?}: μ(1) = {:.3} < 0, expected a curve that stays ≥ 0 up to slip 1",
                mu(1.0)
            ));
        }
        // μ'(s) = c1 c2 e^(−c2 s) − c3 = 0.
        let peak_slip = if c3 > 0.0 && c1 * c2 > c3 {
            ((c1 * c2 / c3).ln() / c2).min(1.0)
        } else if c3 > 0.0 {
            0.0
        } else {
            1.0
        };
        let peak = mu(peak_slip);
        if peak.is_nan() || peak <= 0.0 {
            return Err(format!("got {c:?}, whose peak μ is not > 0"));
        }
        Ok(Coefficients { c, peak_slip, peak })
    }

    /// The curve's μ at slip `s` ∈ [0, 1], unscaled.
    pub fn mu(&self, s: f64) -> f64 {
        let [c1, c2, c3] = self.c;
        c1 * (1.0 - (-c2 * s).exp()) - c3 * s
    }

    /// The slip of the peak s* and its μ.
    pub fn peak(&self) -> (f64, f64) {
        (self.peak_slip, self.peak)
    }

    /// μ(s)/s, the curve's secant, continuous at s = 0 (c1 c2 − c3 there).
    fn secant(&self, s: f64) -> f64 {
        let [c1, c2, c3] = self.c;
        let x = c2 * s;
        // (1 − e^(−x))/x, by its series where the quotient loses digits.
        let ratio = if x < 1e-4 {
            1.0 - x / 2.0 + x * x / 6.0
        } else {
            -(-x).exp_m1() / x
        };
        c1 * c2 * ratio - c3
    }
}

impl TyreLaw {
    /// The tangential force on the wheel per unit normal load, in the wheel frame (forward,
    /// lateral), at normalised contact slip `sigma` = v_c / V on a surface of `friction`:
    ///
    /// - brush: with w = (C_κ σ_x, C_α σ_y) and ψ = |w| / (3 μ_s),
    ///   F/N = −μ_s (3ψ − 3ψ² + ψ³) ŵ while ψ < 1 (the patch partly adheres; F/N ≈ −w at
    ///   small slip), and −μ_k ŵ once it slides whole (ψ ≥ 1): the rigid law is its limit of
    ///   infinite stiffness;
    /// - Burckhardt: F/N = −μ_s B(s) / B(s*) σ̂, s = min(|σ|, 1), the curve B scaled so that
    ///   its peak is the surface's μ_s.
    ///
    /// Either way the force opposes the slip: F·σ ≤ 0.
    pub fn force_per_load(&self, sigma: Vector2<f64>, friction: Friction) -> Vector2<f64> {
        match self.shape {
            Shape::Brush { .. } => {
                let w = self.shape.weighted(sigma);
                let size = w.norm();
                let mu = friction.mu_static;
                if size == 0.0 || mu <= 0.0 {
                    return Vector2::zeros();
                }
                let psi = size / (3.0 * mu);
                if psi < 1.0 {
                    // μ(3ψ − 3ψ² + ψ³)/|w| = (1 − ψ + ψ²/3), times w.
                    -w * (1.0 - psi + psi * psi / 3.0)
                } else {
                    -w * (friction.mu_kinetic / size)
                }
            }
            Shape::Burckhardt(curve) => {
                let s = sigma.norm();
                let scale = friction.mu_static / curve.peak;
                if s <= 1.0 {
                    -sigma * (scale * curve.secant(s))
                } else {
                    -sigma * (scale * curve.mu(1.0) / s)
                }
            }
        }
    }

    /// Whether the contact slides whole at slip `sigma`: the brush past ψ = 1, the curve past
    /// its peak.
    pub fn is_sliding(&self, sigma: Vector2<f64>, friction: Friction) -> bool {
        match self.shape {
            Shape::Brush { .. } => self.shape.weighted(sigma).norm() >= 3.0 * friction.mu_static,
            Shape::Burckhardt(curve) => sigma.norm() >= curve.peak_slip,
        }
    }

    /// The slip's reference speed V = max(|R γ̇|, |u|, V_min) of a wheel rolling at
    /// `rolling_speed` = R γ̇ over ground it passes at `ground_speed` = u (m/s).
    pub fn reference_speed(&self, rolling_speed: f64, ground_speed: f64) -> f64 {
        rolling_speed
            .abs()
            .max(ground_speed.abs())
            .max(self.min_speed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DRY: Friction = Friction {
        mu_static: 0.7,
        mu_kinetic: 0.7,
    };

    fn brush() -> TyreLaw {
        TyreLaw {
            shape: Shape::Brush {
                longitudinal: 15.0,
                lateral: 10.0,
            },
            min_speed: 0.05,
        }
    }

    #[test]
    fn the_brush_is_linear_at_small_slip_and_saturates_on_mu_n() {
        let f = brush().force_per_load(Vector2::new(-1e-4, 0.0), DRY);
        assert!((f.x - 15.0 * 1e-4).abs() < 1e-3 * 15.0 * 1e-4, "{f}");
        let f = brush().force_per_load(Vector2::new(0.0, 2e-4), DRY);
        assert!((f.y + 10.0 * 2e-4).abs() < 1e-3 * 10.0 * 2e-4, "{f}");
        // ψ = 1 at |w| = 3 μ: 15 σ = 2.1, σ = 0.14; the force reaches μ there, continuously.
        let at = |s: f64| brush().force_per_load(Vector2::new(-s, 0.0), DRY).x;
        assert!((at(0.14 - 1e-9) - 0.7).abs() < 1e-6);
        assert!((at(0.5) - 0.7).abs() < 1e-12);
        // Rising on the way, flat beyond.
        let mut last = 0.0;
        for k in 1..=100 {
            let s = k as f64 * 0.002;
            let f = at(s);
            assert!(
                if s < 0.14 {
                    f > last
                } else {
                    (f - 0.7).abs() < 1e-12
                },
                "{s}: {f}"
            );
            last = f;
        }
    }

    #[test]
    fn burckhardt_peaks_at_mu_s_where_its_derivative_vanishes() {
        for curve in Curve::ALL {
            let c = Coefficients::new(curve.coefficients()).unwrap();
            let (s, peak) = c.peak();
            let law = TyreLaw {
                shape: Shape::Burckhardt(c),
                min_speed: 0.05,
            };
            let at = |s: f64| -law.force_per_load(Vector2::new(s, 0.0), DRY).x;
            assert!((at(s) - 0.7).abs() < 1e-9, "{curve:?}: {}", at(s));
            if s < 1.0 {
                assert!(at(s + 1e-3) < at(s) && at(s - 1e-3) < at(s), "{curve:?}");
            }
            assert!(peak > 0.0 && at(1.0) >= 0.0);
            // Continuous at zero slip, where the secant's series takes over (c2 s < 1e-4).
            let (series, exact) = (at(1e-7) / 1e-7, at(2e-5) / 2e-5);
            assert!(
                (series - exact).abs() / exact < 0.01,
                "{curve:?}: {series} {exact}"
            );
        }
        let (s, peak) = Coefficients::new(Curve::DryAsphalt.coefficients())
            .unwrap()
            .peak();
        assert!(
            (s - 0.170).abs() < 0.005 && (peak - 1.17).abs() < 0.01,
            "{s} {peak}"
        );
    }

    #[test]
    fn the_force_opposes_the_slip_in_every_direction() {
        let curve = TyreLaw {
            shape: Shape::Burckhardt(Coefficients::new(Curve::Snow.coefficients()).unwrap()),
            min_speed: 0.05,
        };
        for law in [brush(), curve] {
            for k in 0..36 {
                let a = k as f64 * 10f64.to_radians();
                for s in [1e-3, 0.05, 0.3, 2.0] {
                    let sigma = Vector2::new(a.cos(), a.sin()) * s;
                    assert!(law.force_per_load(sigma, DRY).dot(&sigma) < 0.0);
                }
            }
        }
    }

    #[test]
    fn a_curve_that_would_push_is_refused() {
        assert!(Coefficients::new([0.1, 10.0, 0.5]).is_err());
        assert!(Coefficients::new([-1.0, 10.0, 0.0]).is_err());
        assert!(Coefficients::new([1.0, f64::NAN, 0.0]).is_err());
    }
}
