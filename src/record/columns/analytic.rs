//! The per-wheel columns of the analytic models: the twin, the predictors, the paper criterion.

use super::{Accessor, Spec};
use crate::sample::{AnalyticSample, Sample};

/// The per-wheel columns of the analytic models, in CSV order (each once per side).
pub(super) const ANALYTIC: &[Spec] = {
    use Accessor::Wheel as W;
    fn a(s: &Sample) -> AnalyticSample {
        s.analytic.unwrap_or_default()
    }
    &[
        (
            "twin_slip_long",
            "m/s",
            Some("slip_velocity"),
            "open-loop twin: s_x",
            W(|s, i| a(s).twin_slip[i].0),
        ),
        (
            "twin_slip_lat",
            "m/s",
            Some("slip_velocity"),
            "open-loop twin: s_y",
            W(|s, i| a(s).twin_slip[i].1),
        ),
        (
            "predicted_slip_long",
            "m/s",
            Some("slip_velocity"),
            "slip model from the last measured state: s_x",
            W(|s, i| a(s).predicted_slip[i].0),
        ),
        (
            "predicted_slip_lat",
            "m/s",
            Some("slip_velocity"),
            "slip model from the last measured state: s_y",
            W(|s, i| a(s).predicted_slip[i].1),
        ),
        (
            "twin_traction_long",
            "N",
            Some("friction_force"),
            "twin traction along the heading",
            W(|s, i| a(s).twin_traction[i].0),
        ),
        (
            "predicted_traction_long",
            "N",
            Some("friction_force"),
            "predicted traction along the heading",
            W(|s, i| a(s).predicted_traction[i].0),
        ),
        (
            "twin_normal_force",
            "N",
            Some("normal_force"),
            "twin normal load (statics + load transfer)",
            W(|s, i| a(s).twin_normal[i]),
        ),
        (
            "predicted_slipping",
            "1",
            None,
            "1 if the slip model predicts slip",
            W(|s, i| f64::from(u8::from(a(s).predicted_slipping[i]))),
        ),
        (
            "required_traction",
            "N",
            None,
            "|λ|: traction the no-slip model needs",
            W(|s, i| a(s).required_traction[i]),
        ),
        (
            "no_slip_margin",
            "N",
            None,
            "μ_s N − |λ|; < 0 predicts slip",
            W(|s, i| a(s).no_slip_margin[i]),
        ),
        (
            "paper_limit",
            "N*m",
            None,
            "eq. (33)–(35) torque limit",
            W(|s, i| a(s).paper_limit[i]),
        ),
        (
            "paper_predicts_slip",
            "1",
            None,
            "1 if |τ| > eq. (33)–(35) limit",
            W(|s, i| f64::from(u8::from(a(s).paper_predicts_slip[i]))),
        ),
        (
            "twin_slip_ratio",
            "1",
            Some("slip_ratio"),
            "open-loop twin: κ",
            W(|s, i| a(s).twin_slip_ratio[i]),
        ),
        (
            "predicted_slip_ratio",
            "1",
            Some("slip_ratio"),
            "slip model from the last measured state: κ",
            W(|s, i| a(s).predicted_slip_ratio[i]),
        ),
        (
            "twin_traction_lat",
            "N",
            Some("friction_force"),
            "twin traction along the axle",
            W(|s, i| a(s).twin_traction[i].1),
        ),
        (
            "predicted_traction_lat",
            "N",
            Some("friction_force"),
            "predicted traction along the axle",
            W(|s, i| a(s).predicted_traction[i].1),
        ),
        (
            "no_slip_predicts_slip",
            "1",
            None,
            "1 if the no-slip model needs more than μ_s N",
            W(|s, i| f64::from(u8::from(a(s).no_slip_predicts_slip[i]))),
        ),
    ]
};
