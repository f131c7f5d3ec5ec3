//! Figures of the contact solver's artefacts at one step, computed once from the measurement
//! (by the loop, into each [`crate::sample::Sample`]) and aggregated by the metrics. Coulomb
//! contact physics says each is zero (or, for the split, undetermined); Rapier's solver does
//! not quite agree, and a slip study must say by how much (`docs/design.md#contact-artefacts`).

use crate::measurement::Measurement;

/// Centripetal acceleration u·ω (m/s²) below which the sideslip ratio is not formed.
pub const MIN_TURN_ACCELERATION: f64 = 0.05;

/// Total lateral friction force (N) below which the lateral split is not formed.
pub const MIN_LATERAL_FORCE: f64 = 1.0;

/// The artefact figures of one step; NaN where a figure does not apply.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Artefacts {
    /// Sideslip of Q in a turn while no wheel slips: w / (u·ω), the lateral velocity of Q per
    /// unit centripetal acceleration (s). Rigid rolling contacts allow none.
    pub sideslip_ratio: f64,
    /// Per wheel while it slides: the angle (rad) between the friction force in the ground
    /// plane and −(the contact's slip velocity). Coulomb's law (maximum dissipation) says 0.
    pub friction_direction_error: [f64; 2],
    /// The right wheel's share of the total lateral friction force, F_y,R / (F_y,R + F_y,L),
    /// when there is one: with two rigid contacts on one axle the split is statically
    /// indeterminate, so the solver picks it.
    pub lateral_force_share_right: f64,
    /// The right wheel's share of the normal load, N_R / (N_R + N_L): the lateral share a
    /// compliant tyre (lateral force ∝ N) would give.
    pub normal_share_right: f64,
}

impl Default for Artefacts {
    fn default() -> Self {
        Artefacts {
            sideslip_ratio: f64::NAN,
            friction_direction_error: [f64::NAN; 2],
            lateral_force_share_right: f64::NAN,
            normal_share_right: f64::NAN,
        }
    }
}

impl Artefacts {
    /// The figures of a measurement, with `slipping` the loop's verdict per wheel.
    pub fn of(m: &Measurement, slipping: [bool; 2]) -> Self {
        let turn = m.v * m.omega;
        let sideslip_ratio = if turn.abs() >= MIN_TURN_ACCELERATION && !slipping.iter().any(|s| *s)
        {
            m.lateral / turn
        } else {
            f64::NAN
        };
        let friction_direction_error = [0, 1].map(|i| {
            let w = &m.wheels[i];
            if !slipping[i] {
                return f64::NAN;
            }
            // The contact point slides at (−s_x, s_y) in (heading, axle) coordinates; Coulomb
            // friction points along −that = (s_x, −s_y).
            let (fx, fy) = (w.friction_long, w.friction_lat);
            let (cx, cy) = (w.slip_long, -w.slip_lat);
            let norms = fx.hypot(fy) * cx.hypot(cy);
            if norms > 0.0 {
                (fx * cy - fy * cx).atan2(fx * cx + fy * cy).abs()
            } else {
                f64::NAN
            }
        });
        let [right, left] = m.wheels;
        let lateral = right.friction_lat + left.friction_lat;
        let normal = right.normal_force + left.normal_force;
        Artefacts {
            sideslip_ratio,
            friction_direction_error,
            lateral_force_share_right: if lateral.abs() >= MIN_LATERAL_FORCE {
                right.friction_lat / lateral
            } else {
                f64::NAN
            },
            normal_share_right: if normal > 0.0 {
                right.normal_force / normal
            } else {
                f64::NAN
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn friction_opposing_the_slip_has_no_direction_error() {
        let mut m = Measurement::default();
        m.wheels[0].slip_long = 0.3; // spinning: contact slides backward
        m.wheels[0].slip_lat = 0.1; // and to the left
        m.wheels[0].friction_long = 3.0; // friction forward
        m.wheels[0].friction_lat = -1.0; // and to the right
        let a = Artefacts::of(&m, [true, false]);
        assert!(a.friction_direction_error[0].abs() < 1e-12);
        assert!(a.friction_direction_error[1].is_nan());
        m.wheels[0].friction_lat = 0.0;
        let tilted = Artefacts::of(&m, [true, false]).friction_direction_error[0];
        assert!((tilted - (1.0f64 / 3.0).atan()).abs() < 1e-12, "{tilted}");
    }
}
