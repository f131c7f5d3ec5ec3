//! Figures of merit of a run, accumulated over every physics step, and the comparison of
//! analytic and contact-physics slip. Both are observers fed the run's [`Sample`]s.

use serde::Serialize;

mod comparison;

pub use comparison::{Confusion, SlipComparison};

use crate::sample::Sample;

/// The start-up transient of the paper scenes (s): the robot starts up to 10 m off the path
/// and reaches it within ≈ 10–15 s at its command limits; [`Metrics::rmse_after_transient`]
/// counts from here on.
pub const TRANSIENT: f64 = 20.0;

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
    #[serde(skip)]
    artefact_sums: ArtefactSums,
    #[serde(skip)]
    samples_after_transient: usize,
    #[serde(skip)]
    sum_sq_after_transient: f64,
    #[serde(skip)]
    last_torque: Option<[f64; 2]>,
    /// √(mean over steps of e_x² + e_y²), world-frame position error of Q (m).
    pub rmse_position: f64,
    /// The same after the start-up transient, over the steps from t = [`TRANSIENT`] on (m);
    /// NaN for a shorter run.
    pub rmse_after_transient: f64,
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
    /// Total variation of the applied torque, Σ_k |τ_k − τ_(k−1)| over the steps
    /// `[right, left]` (N·m): how much the control signal moves (its continuity, the paper's
    /// sec. 6 second objective); a constant torque gives 0, chattering a large value.
    pub torque_variation: [f64; 2],
    /// Mean sideslip of Q per unit centripetal acceleration, w/(u·ω), over the steps that turn
    /// (|u·ω| ≥ 0.05 m/s²) with no wheel slipping (s); null if there are none. Rigid rolling
    /// contacts allow 0.
    pub sideslip_ratio: f64,
    /// max |w| over those steps (m/s).
    pub max_sideslip_speed: f64,
    /// Mean angle between each sliding wheel's friction force and −(its slip velocity)
    /// `[right, left]` (rad); null if the wheel never slides. Coulomb's law says 0.
    pub friction_direction_error: [f64; 2],
    /// Largest such angle `[right, left]` (rad).
    pub max_friction_direction_error: [f64; 2],
    /// Mean share of the total lateral friction force that the right wheel carries, over the
    /// steps with |ΣF_y| ≥ 1 N (null if none): the solver's pick of a statically
    /// indeterminate split.
    pub lateral_force_share_right: f64,
    /// Mean share of the wheels' normal load on the right wheel over the same steps: what
    /// lateral force ∝ N (a compliant tyre) would give.
    pub normal_share_right: f64,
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
            samples_after_transient: 0,
            sum_sq_after_transient: 0.0,
            rmse_after_transient: f64::NAN,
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
            torque_variation: [0.0; 2],
            last_torque: None,
            sideslip_ratio: f64::NAN,
            max_sideslip_speed: 0.0,
            friction_direction_error: [f64::NAN; 2],
            max_friction_direction_error: [0.0; 2],
            lateral_force_share_right: f64::NAN,
            normal_share_right: f64::NAN,
            artefact_sums: ArtefactSums::default(),
            duration: 0.0,
        }
    }

    /// Adds one physics step. A sample whose state is not finite (the run diverged) is no
    /// figure of merit and is left out.
    pub fn add(&mut self, s: &Sample) {
        if !s.measurement.is_finite() {
            return;
        }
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
        if s.t >= TRANSIENT {
            self.samples_after_transient += 1;
            self.sum_sq_after_transient += e2;
            self.rmse_after_transient =
                (self.sum_sq_after_transient / self.samples_after_transient as f64).sqrt();
        }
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
            if let Some(last) = self.last_torque {
                self.torque_variation[i] += (s.applied_torque[i] - last[i]).abs();
            }
        }
        self.last_torque = Some(s.applied_torque);
        self.add_artefacts(s);
        self.duration = s.t;
    }

    fn add_artefacts(&mut self, s: &Sample) {
        let a = &s.artefacts;
        let sums = &mut self.artefact_sums;
        if a.sideslip_ratio.is_finite() {
            sums.sideslip.add(a.sideslip_ratio);
            self.sideslip_ratio = sums.sideslip.mean();
            self.max_sideslip_speed = self.max_sideslip_speed.max(s.measurement.lateral.abs());
        }
        for i in 0..2 {
            let e = a.friction_direction_error[i];
            if e.is_finite() {
                sums.direction[i].add(e);
                self.friction_direction_error[i] = sums.direction[i].mean();
                self.max_friction_direction_error[i] = self.max_friction_direction_error[i].max(e);
            }
        }
        if a.lateral_force_share_right.is_finite() && a.normal_share_right.is_finite() {
            sums.lateral_share.add(a.lateral_force_share_right);
            sums.normal_share.add(a.normal_share_right);
            self.lateral_force_share_right = sums.lateral_share.mean();
            self.normal_share_right = sums.normal_share.mean();
        }
    }
}

/// A running mean.
#[derive(Debug, Clone, Copy, Default)]
struct Mean {
    sum: f64,
    n: usize,
}

impl Mean {
    fn add(&mut self, v: f64) {
        self.sum += v;
        self.n += 1;
    }

    fn mean(&self) -> f64 {
        self.sum / self.n as f64
    }
}

/// The running sums behind the artefact figures.
#[derive(Debug, Clone, Copy, Default)]
struct ArtefactSums {
    sideslip: Mean,
    direction: [Mean; 2],
    lateral_share: Mean,
    normal_share: Mean,
}

impl Metrics {
    /// Every figure as (column name, unit, value), in the order of the type's fields, per-wheel
    /// pairs split into `_right` and `_left`: the sweep table lists exactly these, so it cannot
    /// drift from the type.
    pub fn columns(&self) -> Vec<(String, &'static str, f64)> {
        columns_of(&serde_json::to_value(self).expect("metrics serialize"))
    }
}

/// The columns of [`Metrics::columns`] from metrics as their JSON (a summary's `metrics`):
/// a pair per wheel becomes `NAME_right` and `NAME_left`; null (non-finite) becomes NaN.
pub fn columns_of(value: &serde_json::Value) -> Vec<(String, &'static str, f64)> {
    let mut out = Vec::new();
    let Some(value) = value.as_object() else {
        return out;
    };
    for (name, v) in value {
        let unit = unit_of(name);
        match v {
            serde_json::Value::Array(pair) => {
                for (side, v) in crate::measurement::Side::BOTH.iter().zip(pair) {
                    out.push((format!("{name}_{}", side.name()), unit, number(v)));
                }
            }
            v => out.push((name.clone(), unit, number(v))),
        }
    }
    out
}

/// A JSON number back as f64 (non-finite values serialize as null).
fn number(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

/// The unit of a [`Metrics`] field, as its doc comment gives it.
fn unit_of(field: &str) -> &'static str {
    match field {
        "rmse_position"
        | "rmse_after_transient"
        | "rmse_x"
        | "rmse_y"
        | "max_position_error"
        | "final_position_error" => "m",
        "final_heading_error" => "rad",
        "slip_time" | "duration" => "s",
        "max_slip_ratio" => "1",
        "max_slip_speed" => "m/s",
        "energy" => "J",
        "max_torque" | "torque_variation" => "N*m",
        "sideslip_ratio" => "s",
        "max_sideslip_speed" => "m/s",
        "friction_direction_error" | "max_friction_direction_error" => "rad",
        "lateral_force_share_right" | "normal_share_right" => "1",
        _ => "",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_metric_has_a_column_with_a_unit() {
        let columns = Metrics::new(0.001).columns();
        for (name, unit, _) in &columns {
            assert!(!unit.is_empty(), "metric `{name}` has no unit");
        }
        let names: Vec<&str> = columns.iter().map(|c| c.0.as_str()).collect();
        assert_eq!(names[0], "rmse_position");
        assert!(names.contains(&"slip_time_right") && names.contains(&"max_torque_left"));
        assert_eq!(*names.last().unwrap(), "duration");
    }
}
