//! Fractional calculus for the FOPID velocity law: the Grünwald–Letnikov operator
//!
//!   D^α x(t) ≈ h^(−α) Σ_{j=0}^{L} w_j x(t − j h),   w_0 = 1,  w_j = w_{j−1} (1 − (α + 1)/j),
//!
//! a fractional derivative for α > 0 and a fractional integral I^(−α) for α < 0, over a memory
//! of L samples ("short memory principle": older samples are forgotten, which bounds the cost
//! per step and is exact for signals that started less than L·h ago).

use std::collections::VecDeque;

/// D^α of a sampled signal, over a memory of a fixed number of samples.
#[derive(Debug, Clone)]
pub struct GrunwaldLetnikov {
    /// h^(−α) w_j, j = 0..=L.
    weights: Vec<f64>,
    /// The newest sample first.
    history: VecDeque<f64>,
}

impl GrunwaldLetnikov {
    /// The operator D^`order` with sample period `h` (s) and a memory of `memory` seconds
    /// (at least one sample).
    pub fn new(order: f64, h: f64, memory: f64) -> Self {
        let samples = ((memory / h).round() as usize).max(1);
        let scale = h.powf(-order);
        let mut weights = Vec::with_capacity(samples + 1);
        let mut w = 1.0;
        weights.push(scale * w);
        for j in 1..=samples {
            w *= 1.0 - (order + 1.0) / j as f64;
            weights.push(scale * w);
        }
        GrunwaldLetnikov {
            history: VecDeque::with_capacity(weights.len()),
            weights,
        }
    }

    /// Takes the newest sample x(t) and returns D^α x at t (samples before the first are 0).
    pub fn push(&mut self, x: f64) -> f64 {
        if self.history.len() == self.weights.len() {
            self.history.pop_back();
        }
        self.history.push_front(x);
        self.weights
            .iter()
            .zip(&self.history)
            .map(|(w, x)| w * x)
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Applies D^`order` to samples of `f` from t = 0 to `t_end`, returning the value at t_end.
    fn apply(order: f64, f: impl Fn(f64) -> f64, t_end: f64) -> f64 {
        let h = 1e-3;
        let mut op = GrunwaldLetnikov::new(order, h, t_end + h);
        let n = (t_end / h).round() as usize;
        let mut last = 0.0;
        for k in 0..=n {
            last = op.push(f(k as f64 * h));
        }
        last
    }

    #[test]
    fn half_derivative_of_t_is_two_sqrt_t_over_pi() {
        for t in [0.5, 1.0, 2.0] {
            let got = apply(0.5, |t| t, t);
            let exact = 2.0 * (t / std::f64::consts::PI).sqrt();
            assert!(
                ((got - exact) / exact).abs() < 0.01,
                "D^½ t at {t}: {got} against {exact}"
            );
        }
    }

    #[test]
    fn integer_orders_are_the_ordinary_derivative_and_integral() {
        // D¹ t² = 2t (backward difference), D⁰ x = x, I¹ 1 = t, I^½ 1 = 2 √(t/π).
        let t = 1.5;
        assert!((apply(1.0, |t| t * t, t) - 2.0 * t).abs() < 2e-3);
        assert!((apply(0.0, |t| t.sin(), t) - t.sin()).abs() < 1e-12);
        assert!((apply(-1.0, |_| 1.0, t) - t).abs() < 2e-3);
        let half = 2.0 * (t / std::f64::consts::PI).sqrt();
        assert!(((apply(-0.5, |_| 1.0, t) - half) / half).abs() < 0.01);
    }

    #[test]
    fn a_short_memory_forgets_old_samples() {
        // D¹ with one sample of memory is the backward difference whatever came before.
        let mut op = GrunwaldLetnikov::new(1.0, 0.1, 0.1);
        for x in [5.0, -3.0, 7.0] {
            op.push(x);
        }
        assert!((op.push(8.0) - 10.0).abs() < 1e-12);
    }
}
