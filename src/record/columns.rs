//! The per-sample quantities, named once: the CSV's columns and the recording's time series
//! are both made from this table.

use crate::measurement::Side;
use crate::sample::{AnalyticSample, Sample};

/// How a column reads its value from a sample.
#[derive(Clone, Copy)]
pub enum Accessor {
    /// A robot-wide quantity.
    Robot(fn(&Sample) -> f64),
    /// A per-wheel quantity; the index is 0 = right, 1 = left.
    Wheel(fn(&Sample, usize) -> f64),
}

/// One per-sample quantity.
#[derive(Clone)]
pub struct Column {
    /// Name (snake_case), unique: e.g. `slip_long_right`.
    pub name: String,
    /// SI unit, `1` for dimensionless.
    pub unit: &'static str,
    /// The plot it belongs to in the recording (`plots/<plot>/<name>`), if any.
    pub plot: Option<&'static str>,
    /// What it means.
    pub description: &'static str,
    accessor: Accessor,
    wheel: usize,
}

impl Column {
    /// Its value in a sample.
    pub fn value(&self, s: &Sample) -> f64 {
        match self.accessor {
            Accessor::Robot(f) => f(s),
            Accessor::Wheel(f) => f(s, self.wheel),
        }
    }

    /// The CSV header: `name [unit]`.
    pub fn header(&self) -> String {
        format!("{} [{}]", self.name, self.unit)
    }
}

type Spec = (
    &'static str,
    &'static str,
    Option<&'static str>,
    &'static str,
    Accessor,
);

fn robot_specs() -> Vec<Spec> {
    use Accessor::Robot as R;
    vec![
        ("t", "s", None, "simulated time", R(|s| s.t)),
        ("x_ref", "m", None, "reference x", R(|s| s.reference.x)),
        ("y_ref", "m", None, "reference y", R(|s| s.reference.y)),
        (
            "theta_ref",
            "rad",
            None,
            "reference heading",
            R(|s| s.reference.theta),
        ),
        (
            "v_ref",
            "m/s",
            None,
            "reference speed",
            R(|s| s.reference.v),
        ),
        (
            "omega_ref",
            "rad/s",
            None,
            "reference yaw rate",
            R(|s| s.reference.omega),
        ),
        ("x", "m", None, "Q, measured", R(|s| s.measurement.x)),
        ("y", "m", None, "Q, measured", R(|s| s.measurement.y)),
        ("z", "m", None, "Q height", R(|s| s.measurement.z)),
        (
            "theta",
            "rad",
            None,
            "heading, measured",
            R(|s| s.measurement.theta),
        ),
        (
            "tilt",
            "rad",
            None,
            "chassis tilt from vertical",
            R(|s| s.measurement.tilt),
        ),
        (
            "e_x",
            "m",
            Some("tracking_error"),
            "x_ref − x (world)",
            R(|s| s.position_error().0),
        ),
        (
            "e_y",
            "m",
            Some("tracking_error"),
            "y_ref − y (world)",
            R(|s| s.position_error().1),
        ),
        (
            "e_dist",
            "m",
            Some("tracking_error"),
            "√(e_x² + e_y²)",
            R(|s| {
                let (x, y) = s.position_error();
                x.hypot(y)
            }),
        ),
        (
            "x_e",
            "m",
            None,
            "error along the heading, eq. (22)",
            R(|s| s.command.error.x_e),
        ),
        (
            "y_e",
            "m",
            None,
            "error across the heading, eq. (22)",
            R(|s| s.command.error.y_e),
        ),
        (
            "theta_e",
            "rad",
            Some("heading_error"),
            "θ_r − θ, eq. (22)",
            R(|s| s.command.error.theta_e),
        ),
        (
            "v_d",
            "m/s",
            Some("linear_velocity"),
            "desired forward speed (shaped eq. 27)",
            R(|s| s.command.velocity.v),
        ),
        (
            "v",
            "m/s",
            Some("linear_velocity"),
            "measured forward speed of Q",
            R(|s| s.measurement.v),
        ),
        (
            "lateral_v",
            "m/s",
            Some("linear_velocity"),
            "measured lateral speed of Q",
            R(|s| s.measurement.lateral),
        ),
        (
            "omega_d",
            "rad/s",
            Some("angular_velocity"),
            "desired yaw rate",
            R(|s| s.command.velocity.omega),
        ),
        (
            "omega",
            "rad/s",
            Some("angular_velocity"),
            "measured yaw rate",
            R(|s| s.measurement.omega),
        ),
        (
            "v_d_dot",
            "m/s^2",
            None,
            "desired acceleration",
            R(|s| s.command.velocity.v_dot),
        ),
        (
            "omega_d_dot",
            "rad/s^2",
            None,
            "desired yaw acceleration",
            R(|s| s.command.velocity.omega_dot),
        ),
        (
            "e_v",
            "m/s",
            None,
            "E_v = v_d − v, eq. (28a)",
            R(|s| s.command.effort.e_v),
        ),
        (
            "e_omega",
            "rad/s",
            None,
            "E_ω = ω_d − ω, eq. (28b)",
            R(|s| s.command.effort.e_omega),
        ),
        (
            "force_f1",
            "N",
            None,
            "velocity-loop traction force F₁",
            R(|s| s.command.effort.force),
        ),
        (
            "moment_tau2",
            "N*m",
            None,
            "velocity-loop yaw moment τ₂",
            R(|s| s.command.effort.moment),
        ),
        (
            "caster_normal_force",
            "N",
            Some("normal_force"),
            "caster contact normal force",
            R(|s| s.measurement.caster_normal_force),
        ),
        (
            "sideslip_ratio",
            "s",
            Some("artefacts"),
            "w/(u·ω) of Q while turning without slip (NaN otherwise)",
            R(|s| s.artefacts.sideslip_ratio),
        ),
        (
            "lateral_force_share_right",
            "1",
            Some("artefacts"),
            "right wheel's share of the lateral friction force",
            R(|s| s.artefacts.lateral_force_share_right),
        ),
        (
            "normal_share_right",
            "1",
            Some("artefacts"),
            "right wheel's share of the normal load",
            R(|s| s.artefacts.normal_share_right),
        ),
    ]
}

fn wheel_specs() -> Vec<Spec> {
    use Accessor::Wheel as W;
    vec![
        (
            "torque_requested",
            "N*m",
            Some("torque"),
            "velocity loop output, eq. (30) corrected",
            W(|s, i| s.command.effort.torque[i]),
        ),
        (
            "torque_limit_low",
            "N*m",
            Some("torque"),
            "limiter lower bound",
            W(|s, i| s.command.bounds[i][0]),
        ),
        (
            "torque_limit_high",
            "N*m",
            Some("torque"),
            "limiter upper bound",
            W(|s, i| s.command.bounds[i][1]),
        ),
        (
            "torque_command",
            "N*m",
            None,
            "after the limiter",
            W(|s, i| s.command.torque[i]),
        ),
        (
            "torque_applied",
            "N*m",
            Some("torque"),
            "after the motor's torque-speed limit",
            W(|s, i| s.applied_torque[i]),
        ),
        (
            "spin_rate",
            "rad/s",
            None,
            "wheel spin relative to the chassis",
            W(|s, i| s.measurement.wheels[i].spin_rate),
        ),
        (
            "ground_speed",
            "m/s",
            None,
            "wheel centre speed along the heading",
            W(|s, i| s.measurement.wheels[i].ground_speed),
        ),
        (
            "normal_force",
            "N",
            Some("normal_force"),
            "contact normal force",
            W(|s, i| s.measurement.wheels[i].normal_force),
        ),
        (
            "friction_long",
            "N",
            Some("friction_force"),
            "friction force along the heading",
            W(|s, i| s.measurement.wheels[i].friction_long),
        ),
        (
            "friction_lat",
            "N",
            Some("friction_force"),
            "friction force along the axle",
            W(|s, i| s.measurement.wheels[i].friction_lat),
        ),
        (
            "slip_long",
            "m/s",
            Some("slip_velocity"),
            "s_x = R γ̇ − u_i",
            W(|s, i| s.measurement.wheels[i].slip_long),
        ),
        (
            "slip_lat",
            "m/s",
            Some("slip_velocity"),
            "s_y = v_c · axle",
            W(|s, i| s.measurement.wheels[i].slip_lat),
        ),
        (
            "slip_ratio",
            "1",
            Some("slip_ratio"),
            "κ = s_x / max(|Rγ̇|, |u_i|, ε)",
            W(|s, i| s.measurement.wheels[i].slip_ratio),
        ),
        (
            "slipping",
            "1",
            None,
            "1 if in contact and |s| > threshold",
            W(|s, i| f64::from(u8::from(s.slipping[i]))),
        ),
        (
            "friction_saturated",
            "1",
            None,
            "1 if in contact and |F_t| ≥ 0.99 μ N",
            W(|s, i| f64::from(u8::from(s.friction_saturated[i]))),
        ),
        (
            "surface_mu",
            "1",
            None,
            "μ under the wheel",
            W(|s, i| s.measurement.wheels[i].surface_mu),
        ),
        (
            "friction_direction_error",
            "rad",
            Some("artefacts"),
            "angle of the friction force from −(slip velocity) while sliding (NaN otherwise)",
            W(|s, i| s.artefacts.friction_direction_error[i]),
        ),
    ]
}

fn analytic_specs() -> Vec<Spec> {
    use Accessor::Wheel as W;
    fn a(s: &Sample) -> AnalyticSample {
        s.analytic.unwrap_or_default()
    }
    vec![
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
}

/// All columns, in CSV order: robot-wide first, then each wheel quantity for right and left;
/// with `analytic`, the analytic models' columns too.
pub fn columns_with(analytic: bool) -> Vec<Column> {
    let mut out = columns();
    if analytic {
        out.extend(expand(analytic_specs()));
        out.push(Column {
            name: "twin_x".into(),
            unit: "m",
            plot: None,
            description: "open-loop twin: Q",
            accessor: Accessor::Robot(|s| s.analytic.map_or(f64::NAN, |a| a.twin.x)),
            wheel: 0,
        });
        out.push(Column {
            name: "twin_y".into(),
            unit: "m",
            plot: None,
            description: "open-loop twin: Q",
            accessor: Accessor::Robot(|s| s.analytic.map_or(f64::NAN, |a| a.twin.y)),
            wheel: 0,
        });
    }
    out
}

fn expand(specs: Vec<Spec>) -> Vec<Column> {
    let mut out = Vec::new();
    for (name, unit, plot, description, accessor) in specs {
        for (wheel, side) in Side::BOTH.iter().enumerate() {
            out.push(Column {
                name: format!("{name}_{}", side.name()),
                unit,
                plot,
                description,
                accessor,
                wheel,
            });
        }
    }
    out
}

/// All columns, in CSV order: robot-wide first, then each wheel quantity for right and left.
pub fn columns() -> Vec<Column> {
    let mut out: Vec<Column> = robot_specs()
        .into_iter()
        .map(|(name, unit, plot, description, accessor)| Column {
            name: name.to_string(),
            unit,
            plot,
            description,
            accessor,
            wheel: 0,
        })
        .collect();
    out.extend(expand(wheel_specs()));
    out
}
