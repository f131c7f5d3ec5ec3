//! The per-wheel columns of the physics: torques, spin, contact forces, slip.

use super::{Accessor, Spec};

/// The per-wheel columns of the physics, in CSV order (each once per side).
pub(super) const WHEEL: &[Spec] = {
    use Accessor::Wheel as W;
    &[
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
};
