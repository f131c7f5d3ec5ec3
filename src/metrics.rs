//! Figures of merit of a run, accumulated over every physics step.

use serde::Serialize;

use crate::sim::Sample;

/// Running figures of merit.
#[derive(Debug, Clone, Serialize)]
pub struct Metrics {
    #[serde(skip)]
    dt: f64,
    #[serde(skip)]
    samples: usize,
    #[serde(skip)]
    sum_sq: f64,
    #[serde(skip)]
    sum_sq_x: f64,
    #[serde(skip)]
    sum_sq_y: f64,
    /// √(mean over steps of e_x² + e_y²), world-frame position error of Q (m).
    pub rmse_position: f64,
    /// √(mean of e_x²) (m).
    pub rmse_x: f64,
    /// √(mean of e_y²) (m).
    pub rmse_y: f64,
    /// max over steps of √(e_x² + e_y²) (m).
    pub max_position_error: f64,
    /// √(e_x² + e_y²) at the last step (m).
    pub final_position_error: f64,
    /// |θ_e| at the last step (rad).
    pub final_heading_error: f64,
    /// Time each wheel spent slipping `[right, left]` (s).
    pub slip_time: [f64; 2],
    /// max |κ| `[right, left]` while in contact.
    pub max_slip_ratio: [f64; 2],
    /// max |slip velocity| `[right, left]` (m/s).
    pub max_slip_speed: [f64; 2],
    /// Positive mechanical work of the motors, ∫ Σ max(τ_i γ̇_i, 0) dt (J).
    pub energy: f64,
    /// max |applied torque| `[right, left]` (N·m).
    pub max_torque: [f64; 2],
    /// Simulated time covered (s).
    pub duration: f64,
}

impl Metrics {
    /// Empty metrics for a physics step `dt`.
    pub fn new(dt: f64) -> Self {
        Metrics {
            dt,
            samples: 0,
            sum_sq: 0.0,
            sum_sq_x: 0.0,
            sum_sq_y: 0.0,
            rmse_position: 0.0,
            rmse_x: 0.0,
            rmse_y: 0.0,
            max_position_error: 0.0,
            final_position_error: 0.0,
            final_heading_error: 0.0,
            slip_time: [0.0; 2],
            max_slip_ratio: [0.0; 2],
            max_slip_speed: [0.0; 2],
            energy: 0.0,
            max_torque: [0.0; 2],
            duration: 0.0,
        }
    }

    /// Adds one physics step.
    pub fn add(&mut self, s: &Sample) {
        let (ex, ey) = s.position_error();
        let e2 = ex * ex + ey * ey;
        self.samples += 1;
        self.sum_sq += e2;
        self.sum_sq_x += ex * ex;
        self.sum_sq_y += ey * ey;
        let n = self.samples as f64;
        self.rmse_position = (self.sum_sq / n).sqrt();
        self.rmse_x = (self.sum_sq_x / n).sqrt();
        self.rmse_y = (self.sum_sq_y / n).sqrt();
        let e = e2.sqrt();
        self.max_position_error = self.max_position_error.max(e);
        self.final_position_error = e;
        self.final_heading_error =
            crate::trajectory::wrap_angle(s.reference.theta - s.measurement.theta).abs();
        for i in 0..2 {
            let w = &s.measurement.wheels[i];
            if s.slipping[i] {
                self.slip_time[i] += self.dt;
            }
            if w.in_contact {
                self.max_slip_ratio[i] = self.max_slip_ratio[i].max(w.slip_ratio.abs());
                self.max_slip_speed[i] = self.max_slip_speed[i].max(w.slip_speed());
            }
            self.energy += (s.applied_torque[i] * w.spin_rate).max(0.0) * self.dt;
            self.max_torque[i] = self.max_torque[i].max(s.applied_torque[i].abs());
        }
        self.duration = s.t;
    }
}
