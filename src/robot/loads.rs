//! Normal loads on the three contacts (right wheel, left wheel, caster): the robot's statics,
//! and their transfer under acceleration. One rule for every consumer that does not measure N
//! (the limiter's `static`/`model` sources, the analytic models).

/// Statics plus load transfer of a robot on flat ground, from its [`super::RobotModel`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadModel {
    /// Loads at rest `[right, left, caster]` (N): ΣN = m g and the contact moments about the
    /// COM vanish ([`super::RobotModel::static_normal_loads`]).
    pub static_loads: [f64; 3],
    /// Robot mass m (kg).
    pub mass: f64,
    /// COM height above the ground h (m).
    pub com_height: f64,
    /// Half track a (m).
    pub half_track: f64,
    /// Caster contact x relative to Q along the heading (m, negative behind the axle).
    pub caster_x: f64,
    /// Spin inertia of one wheel I_w (kg·m²), the mean of the two.
    pub wheel_spin_inertia: f64,
    /// Wheel radius R (m).
    pub wheel_radius: f64,
    /// Mass carried on the wheels' lateral springs: all but the two wheels (kg).
    pub sprung_mass: f64,
    /// Lateral tyre stiffness per unit load c (1/m), 0 for rigid tyres
    /// (`physics.lateral_stiffness_per_load`).
    pub lateral_stiffness_per_load: f64,
}

impl LoadModel {
    /// The same robot on tyres of lateral stiffness `per_load` × N (1/m; 0: rigid).
    pub fn with_lateral_compliance(self, per_load: f64) -> Self {
        LoadModel {
            lateral_stiffness_per_load: per_load,
            ..self
        }
    }

    /// Loads `[right, left, caster]` (N, each ≥ 0) under the body-frame COM acceleration
    /// (a_x forward, a_y to the left) (m/s²): the inertial force −m·a at the COM height h, and
    /// the rate of change of the wheels' spin angular momentum 2 I_w γ̇ (γ̇ = u/R):
    ///
    /// - pitch, moments about the axle line: N_c |x_c| = N_c0 |x_c| + (m h + 2 I_w/R) a_x, the
    ///   wheels spinning up add 2 I_w a_x/R (braking, a_x < 0, unloads a caster behind the axle);
    /// - roll: a (N_R − N_L) = (m h + 2 I_w/R) a_y + (m_s g − N_c) δ, the gyroscopic moment of
    ///   the spinning wheels turning at ω adding 2 I_w u ω/R with a_y = u ω (turning left loads
    ///   the outer, right wheel), and compliant tyres letting the sprung mass m_s (with the
    ///   caster, whose reaction N_c shifts too) move outward by δ = m_s a_y / (c (N_R + N_L))
    ///   over the wheels' contacts.
    pub fn at(&self, a_x: f64, a_y: f64) -> [f64; 3] {
        let [right, left, caster] = self.static_loads;
        let moment_per_acceleration =
            self.mass * self.com_height + 2.0 * self.wheel_spin_inertia / self.wheel_radius;
        let caster_now = (caster + moment_per_acceleration * a_x / (-self.caster_x)).max(0.0);
        let onto_axle = caster - caster_now;
        let deflection = if self.lateral_stiffness_per_load > 0.0 {
            self.sprung_mass * a_y / (self.lateral_stiffness_per_load * (right + left))
        } else {
            0.0
        };
        // The shifted chassis carries the caster with it: its weight moves outward, and so does
        // the caster's reaction, which takes its share of the moment off the wheels.
        let gravity = (right + left + caster) / self.mass;
        let shifted_load = self.sprung_mass * gravity - caster_now;
        let roll = (moment_per_acceleration * a_y + shifted_load * deflection) / self.half_track;
        [
            (right + (onto_axle + roll) / 2.0).max(0.0),
            (left + (onto_axle - roll) / 2.0).max(0.0),
            caster_now,
        ]
    }
}
