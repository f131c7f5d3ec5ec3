//! Analytic against contact-physics slip over a run: onsets, confusion counts, slip-velocity
//! differences and the twin's divergence (`twmr compare`'s `compare.json`).

use serde::Serialize;

use crate::sample::Sample;
use crate::slip::SlipCriterion;

/// Counts of predicted vs measured slip, over steps and both wheels.
#[derive(Debug, Clone, Copy, Default, Serialize, PartialEq, Eq)]
pub struct Confusion {
    /// Predicted slip, measured slip.
    pub true_positive: u64,
    /// Predicted slip, no measured slip.
    pub false_positive: u64,
    /// No predicted slip, measured slip.
    pub false_negative: u64,
    /// Neither.
    pub true_negative: u64,
}

impl Confusion {
    fn add(&mut self, predicted: bool, measured: bool) {
        match (predicted, measured) {
            (true, true) => self.true_positive += 1,
            (true, false) => self.false_positive += 1,
            (false, true) => self.false_negative += 1,
            (false, false) => self.true_negative += 1,
        }
    }
}

/// Analytic vs contact-physics slip over a run (see `twmr compare`).
#[derive(Debug, Clone, Serialize)]
pub struct SlipComparison {
    #[serde(skip)]
    dt: f64,
    #[serde(skip)]
    steps: usize,
    #[serde(skip)]
    sum_sq_predict: [f64; 2],
    #[serde(skip)]
    sum_sq_twin: [f64; 2],
    #[serde(skip)]
    last_xy: Option<(f64, f64)>,
    /// Definition of measured slip.
    pub measured_slip: String,
    /// √mean |s_predicted − s_physics|² per wheel (m/s), slip velocity as (s_x, s_y).
    #[serde(serialize_with = "super::per_wheel::serialize")]
    pub rms_slip_difference_predict: [f64; 2],
    /// √mean |s_twin − s_physics|² per wheel (m/s).
    #[serde(serialize_with = "super::per_wheel::serialize")]
    pub rms_slip_difference_twin: [f64; 2],
    /// First time each wheel slips in the physics (s).
    #[serde(serialize_with = "super::per_wheel::serialize")]
    pub onset_physics: [Option<f64>; 2],
    /// First time each wheel's friction saturates in the physics, |F_t| ≥ 0.99 μ N (s): the loss
    /// of grip, which the speed threshold only sees once the slip has built up.
    #[serde(serialize_with = "super::per_wheel::serialize")]
    pub onset_saturation: [Option<f64>; 2],
    /// First time the slip model (re-synchronised) predicts slip (s).
    #[serde(serialize_with = "super::per_wheel::serialize")]
    pub onset_predict: [Option<f64>; 2],
    /// First time the no-slip predictor (required traction > μ_s N) predicts slip (s).
    #[serde(serialize_with = "super::per_wheel::serialize")]
    pub onset_no_slip_margin: [Option<f64>; 2],
    /// First time the paper's criterion (|τ| > eq. 33–35) predicts slip (s).
    #[serde(serialize_with = "super::per_wheel::serialize")]
    pub onset_paper: [Option<f64>; 2],
    /// Slip-model onset minus physics onset per wheel (s), when both slip.
    #[serde(serialize_with = "super::per_wheel::serialize")]
    pub onset_difference_predict: [Option<f64>; 2],
    /// Paper-criterion onset minus physics onset per wheel (s), when both fire.
    #[serde(serialize_with = "super::per_wheel::serialize")]
    pub onset_difference_paper: [Option<f64>; 2],
    /// Slip model (re-synchronised) vs physics.
    pub confusion_predict: Confusion,
    /// No-slip predictor vs physics.
    pub confusion_no_slip_margin: Confusion,
    /// The paper's criterion vs physics.
    pub confusion_paper: Confusion,
    /// The open-loop twin's own slip vs physics.
    pub confusion_twin: Confusion,
    /// |twin − physics| position of Q at 1, 5, 10 s and at the end (m), with the time.
    pub twin_divergence: Vec<(f64, f64)>,
    /// Distance the physics robot travelled (m).
    pub distance_travelled: f64,
    /// Where the analytic models' assumptions do not hold in this run (a step of the ground),
    /// in words.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub assumptions_broken: Vec<String>,
}

impl SlipComparison {
    /// Empty comparison; measured slip is what `slip` says.
    pub fn new(dt: f64, slip: &SlipCriterion) -> Self {
        SlipComparison {
            dt,
            steps: 0,
            sum_sq_predict: [0.0; 2],
            sum_sq_twin: [0.0; 2],
            last_xy: None,
            measured_slip: format!(
                "physics wheel in contact with |slip velocity| > {} m/s",
                slip.threshold
            ),
            rms_slip_difference_predict: [0.0; 2],
            rms_slip_difference_twin: [0.0; 2],
            onset_physics: [None; 2],
            onset_saturation: [None; 2],
            onset_predict: [None; 2],
            onset_no_slip_margin: [None; 2],
            onset_paper: [None; 2],
            onset_difference_predict: [None; 2],
            onset_difference_paper: [None; 2],
            confusion_predict: Confusion::default(),
            confusion_no_slip_margin: Confusion::default(),
            confusion_paper: Confusion::default(),
            confusion_twin: Confusion::default(),
            twin_divergence: Vec::new(),
            distance_travelled: 0.0,
            assumptions_broken: Vec::new(),
        }
    }

    /// The same comparison, saying where the analytic models' smooth-ground assumption breaks
    /// on `ground`: at each of its steps.
    pub fn on_ground(mut self, ground: &crate::ground::GroundSpec) -> Self {
        for (i, step) in ground.steps.iter().enumerate() {
            self.assumptions_broken.push(format!(
                "ground.steps[{i}]: a {} m step {} m along {}°: the analytic models assume \
                 smooth ground and do not hold while a contact crosses it",
                step.height, step.at, step.heading_deg
            ));
        }
        self
    }

    /// Adds one physics step (samples without analytic data are ignored).
    pub fn add(&mut self, s: &Sample) {
        let Some(a) = s.analytic else { return };
        self.steps += 1;
        let n = self.steps as f64;
        let m = &s.measurement;
        if let Some((x, y)) = self.last_xy {
            self.distance_travelled += (m.x - x).hypot(m.y - y);
        }
        self.last_xy = Some((m.x, m.y));
        let first = |slot: &mut Option<f64>, now: bool| {
            if now && slot.is_none() {
                *slot = Some(s.t);
            }
        };
        for i in 0..2 {
            let w = &m.wheels[i];
            let measured = s.slipping[i];
            let d = |p: (f64, f64)| (p.0 - w.slip_long).powi(2) + (p.1 - w.slip_lat).powi(2);
            self.sum_sq_predict[i] += d(a.predicted_slip[i]);
            self.sum_sq_twin[i] += d(a.twin_slip[i]);
            self.rms_slip_difference_predict[i] = (self.sum_sq_predict[i] / n).sqrt();
            self.rms_slip_difference_twin[i] = (self.sum_sq_twin[i] / n).sqrt();
            let no_slip = a.no_slip_predicts_slip[i];
            let paper = a.paper_predicts_slip[i];
            let twin = a.twin_slipping[i];
            first(&mut self.onset_physics[i], measured);
            first(&mut self.onset_saturation[i], s.friction_saturated[i]);
            first(&mut self.onset_predict[i], a.predicted_slipping[i]);
            first(&mut self.onset_no_slip_margin[i], no_slip);
            first(&mut self.onset_paper[i], paper);
            let diff = |a: Option<f64>, b: Option<f64>| a.zip(b).map(|(a, b)| a - b);
            self.onset_difference_predict[i] = diff(self.onset_predict[i], self.onset_physics[i]);
            self.onset_difference_paper[i] = diff(self.onset_paper[i], self.onset_physics[i]);
            self.confusion_predict
                .add(a.predicted_slipping[i], measured);
            self.confusion_no_slip_margin.add(no_slip, measured);
            self.confusion_paper.add(paper, measured);
            self.confusion_twin.add(twin, measured);
        }
        let divergence = (a.twin.x - m.x).hypot(a.twin.y - m.y);
        let half = self.dt / 2.0;
        let is_mark = |t: f64| [1.0, 5.0, 10.0].iter().any(|m| (m - t).abs() < half);
        // Keep the marks; the last entry, if not a mark, is the running end.
        if self
            .twin_divergence
            .last()
            .is_some_and(|(t, _)| !is_mark(*t))
        {
            self.twin_divergence.pop();
        }
        self.twin_divergence.push((s.t, divergence));
    }
}
