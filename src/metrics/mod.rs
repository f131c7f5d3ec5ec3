//! Figures of merit of a run, accumulated over every physics step, and the comparison of
//! analytic and contact-physics slip. Both are observers fed the run's [`Sample`]s.

use serde::{Deserialize, Serialize};

mod comparison;
pub mod per_wheel;

pub use comparison::{Confusion, SlipComparison};

use crate::sample::Sample;

/// The start-up transient of the paper scenes (s): the robot starts up to 10 m off the path
/// and reaches it within ≈ 10–15 s at its command limits; [`Metrics::rmse_after_transient`]
/// counts from here on.
pub const TRANSIENT: f64 = 20.0;

/// The start-up transient (s) that `rmse_after_transient` of a run of `scene` leaves out: its
/// `transient` key, else [`TRANSIENT`].
pub fn transient_of(scene: &crate::scene::Scene) -> f64 {
    scene.transient.unwrap_or(TRANSIENT)
}

/// Running figures of merit. Serialised into the summary (non-finite figures as null) and read
/// back from there (null as NaN); the running sums are not written.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Metrics {
    #[serde(skip)]
    dt: f64,
    /// The start-up transient that [`Self::rmse_after_transient`] leaves out (s).
    #[serde(skip)]
    transient: f64,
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
    #[serde(deserialize_with = "nullable::number")]
    pub rmse_position: f64,
    /// The same after the start-up transient, over the steps from t = `transient` on (the
    /// scene key, [`TRANSIENT`] = 20 s unless it says) (m);
    /// NaN for a shorter run.
    #[serde(deserialize_with = "nullable::number")]
    pub rmse_after_transient: f64,
    /// √(mean of e_x²) (m).
    #[serde(deserialize_with = "nullable::number")]
    pub rmse_x: f64,
    /// √(mean of e_y²) (m).
    #[serde(deserialize_with = "nullable::number")]
    pub rmse_y: f64,
    /// max over steps of √(e_x² + e_y²) (m).
    #[serde(deserialize_with = "nullable::number")]
    pub max_position_error: f64,
    /// √(e_x² + e_y²) at the last step (m).
    #[serde(deserialize_with = "nullable::number")]
    pub final_position_error: f64,
    /// |θ_e| at the last step (rad).
    #[serde(deserialize_with = "nullable::number")]
    pub final_heading_error: f64,
    /// Time each wheel spent slipping `[right, left]` (s).
    #[serde(
        serialize_with = "per_wheel::serialize",
        deserialize_with = "nullable::pair"
    )]
    pub slip_time: [f64; 2],
    /// max |κ| `[right, left]` while in contact.
    #[serde(
        serialize_with = "per_wheel::serialize",
        deserialize_with = "nullable::pair"
    )]
    pub max_slip_ratio: [f64; 2],
    /// max |slip velocity| `[right, left]` (m/s).
    #[serde(
        serialize_with = "per_wheel::serialize",
        deserialize_with = "nullable::pair"
    )]
    pub max_slip_speed: [f64; 2],
    /// Positive mechanical work of the motors, ∫ Σ max(τ_i γ̇_i, 0) dt (J).
    #[serde(deserialize_with = "nullable::number")]
    pub energy: f64,
    /// max |applied torque| `[right, left]` (N·m).
    #[serde(
        serialize_with = "per_wheel::serialize",
        deserialize_with = "nullable::pair"
    )]
    pub max_torque: [f64; 2],
    /// Total variation of the applied torque, Σ_k |τ_k − τ_(k−1)| over the steps
    /// `[right, left]` (N·m): how much the control signal moves (its continuity, the paper's
    /// sec. 6 second objective); a constant torque gives 0, chattering a large value.
    #[serde(
        serialize_with = "per_wheel::serialize",
        deserialize_with = "nullable::pair"
    )]
    pub torque_variation: [f64; 2],
    /// Mean sideslip of Q per unit centripetal acceleration, w/(u·ω), over the steps that turn
    /// (|u·ω| ≥ 0.05 m/s²) with no wheel slipping (s); null if there are none. Rigid rolling
    /// contacts allow 0.
    #[serde(deserialize_with = "nullable::number")]
    pub sideslip_ratio: f64,
    /// max |w| over those steps (m/s).
    #[serde(deserialize_with = "nullable::number")]
    pub max_sideslip_speed: f64,
    /// Mean angle between each sliding wheel's friction force and −(its slip velocity)
    /// `[right, left]` (rad); null if the wheel never slides. Coulomb's law says 0.
    #[serde(
        serialize_with = "per_wheel::serialize",
        deserialize_with = "nullable::pair"
    )]
    pub friction_direction_error: [f64; 2],
    /// Largest such angle `[right, left]` (rad).
    #[serde(
        serialize_with = "per_wheel::serialize",
        deserialize_with = "nullable::pair"
    )]
    pub max_friction_direction_error: [f64; 2],
    /// Mean share of the total lateral friction force that the right wheel carries, over the
    /// steps with |ΣF_y| ≥ 1 N (null if none): the solver's pick of a statically
    /// indeterminate split.
    #[serde(deserialize_with = "nullable::number")]
    pub lateral_force_share_right: f64,
    /// Mean share of the wheels' normal load on the right wheel over the same steps: what
    /// lateral force ∝ N (a compliant tyre) would give.
    #[serde(deserialize_with = "nullable::number")]
    pub normal_share_right: f64,
    /// Simulated time covered (s).
    #[serde(deserialize_with = "nullable::number")]
    pub duration: f64,
}

impl Metrics {
    /// Empty metrics for a physics step `dt`.
    pub fn new(dt: f64) -> Self {
        Metrics {
            dt,
            transient: TRANSIENT,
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

    /// Empty metrics of a run of `scene`: its step, and its start-up transient
    /// ([`crate::scene::Scene::transient`], 20 s unless the scene says).
    pub fn of_scene(scene: &crate::scene::Scene) -> Self {
        Metrics {
            transient: transient_of(scene),
            ..Metrics::new(scene.physics.dt)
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
        if s.t >= self.transient {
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

/// One figure of merit as a table column: `name [unit]` and its value.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricColumn {
    /// The column name: the field's, with `_right` or `_left` for a per-wheel pair.
    pub name: String,
    /// Its unit, as the field's doc comment gives it (`m`, `N*m`, `1`).
    pub unit: &'static str,
    /// The figure (NaN where not defined).
    pub value: f64,
}

impl MetricColumn {
    /// The table header, `name [unit]`.
    pub fn header(&self) -> String {
        format!("{} [{}]", self.name, self.unit)
    }
}

/// Every figure of a run's [`Metrics`] as columns, in the order of the type's fields.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricColumns(Vec<MetricColumn>);

impl MetricColumns {
    /// The columns, in order.
    pub fn iter(&self) -> std::slice::Iter<'_, MetricColumn> {
        self.0.iter()
    }

    /// How many columns.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The values, in order.
    pub fn values(&self) -> Vec<f64> {
        self.0.iter().map(|c| c.value).collect()
    }

    /// The column named `name`.
    pub fn get(&self, name: &str) -> Option<&MetricColumn> {
        self.0.iter().find(|c| c.name == name)
    }

    /// The value of `metric`: the column of that name, or the sum of the pair
    /// `metric_right` + `metric_left` (`slip_time`, `torque_variation`).
    pub fn value_of(&self, metric: &str) -> Option<f64> {
        if let Some(c) = self.get(metric) {
            return Some(c.value);
        }
        let side = |s: &str| self.get(&format!("{metric}_{s}")).map(|c| c.value);
        Some(side("right")? + side("left")?)
    }

    /// The unit of `metric` (a column, or a pair's name); empty if it is neither.
    pub fn unit_of(&self, metric: &str) -> &'static str {
        self.0
            .iter()
            .find(|c| c.name == metric || c.name == format!("{metric}_right"))
            .map_or("", |c| c.unit)
    }

    /// The column names, comma-separated (for an error listing what was expected).
    pub fn names(&self) -> String {
        self.0
            .iter()
            .map(|c| c.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    }
}

impl<'a> IntoIterator for &'a MetricColumns {
    type Item = &'a MetricColumn;
    type IntoIter = std::slice::Iter<'a, MetricColumn>;

    fn into_iter(self) -> Self::IntoIter {
        self.0.iter()
    }
}

impl Metrics {
    /// Every figure as a column, in the order of the type's fields, per-wheel pairs split into
    /// `_right` and `_left`: the sweep table lists exactly these, so it cannot drift from the
    /// type.
    pub fn columns(&self) -> MetricColumns {
        let value = serde_json::to_value(self).expect("metrics serialize");
        let mut out = Vec::new();
        for (name, v) in value.as_object().into_iter().flatten() {
            let unit = unit_of(name);
            match v {
                serde_json::Value::Object(pair) => {
                    for side in crate::measurement::Side::BOTH {
                        out.push(MetricColumn {
                            name: format!("{name}_{}", side.name()),
                            unit,
                            value: pair.get(side.name()).map_or(f64::NAN, number),
                        });
                    }
                }
                v => out.push(MetricColumn {
                    name: name.clone(),
                    unit,
                    value: number(v),
                }),
            }
        }
        MetricColumns(out)
    }

    /// The columns every run has, without a run's values: the table's header.
    pub fn headers() -> MetricColumns {
        Metrics::new(1e-3).columns()
    }
}

/// A JSON number back as f64 (non-finite values serialize as null).
fn number(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

/// Figures that serialise a non-finite value as null, read back as NaN.
mod nullable {
    use serde::{Deserialize, Deserializer};

    /// A figure, null as NaN.
    pub fn number<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }

    /// A per-wheel pair ([`super::per_wheel`]), each null as NaN.
    pub fn pair<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
        let pair: [Option<f64>; 2] = super::per_wheel::deserialize(d)?;
        Ok(pair.map(|v| v.unwrap_or(f64::NAN)))
    }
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
        let columns = Metrics::headers();
        for c in &columns {
            assert!(!c.unit.is_empty(), "metric `{}` has no unit", c.name);
        }
        let names: Vec<&str> = columns.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names[0], "rmse_position");
        assert!(names.contains(&"slip_time_right") && names.contains(&"max_torque_left"));
        assert_eq!(*names.last().unwrap(), "duration");
    }

    #[test]
    fn metrics_read_back_from_their_json_with_null_as_nan() {
        let mut m = Metrics::new(0.001);
        m.rmse_position = 0.1 + 0.2;
        m.slip_time = [1.5, f64::NAN];
        let back: Metrics = serde_json::from_str(&serde_json::to_string(&m).unwrap()).unwrap();
        assert_eq!(back.rmse_position.to_bits(), m.rmse_position.to_bits());
        assert!(back.rmse_after_transient.is_nan() && back.slip_time[1].is_nan());
        assert_eq!(back.columns().len(), m.columns().len());
        assert_eq!(
            back.columns().value_of("slip_time").map(f64::is_nan),
            Some(true)
        );
        // Per-wheel figures are labelled; a summary of before, with `[right, left]` arrays,
        // reads the same (a sweep resuming over its runs).
        let json = serde_json::to_value(&m).unwrap();
        assert_eq!(json["slip_time"]["right"], 1.5);
        assert!(json["slip_time"]["left"].is_null());
        let mut old = json.clone();
        for (_, v) in old.as_object_mut().unwrap() {
            if let Some(pair) = v.as_object().filter(|o| o.contains_key("right")) {
                *v = serde_json::json!([pair["right"], pair["left"]]);
            }
        }
        let from_old: Metrics = serde_json::from_value(old).unwrap();
        assert_eq!(from_old.slip_time[0], 1.5);
        assert_eq!(
            serde_json::to_value(&from_old).unwrap(),
            serde_json::to_value(&back).unwrap()
        );
    }
}
