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
    /// The same robot with each static load `[right, left, caster]` scaled by its factor (the
    /// gravity into the ground under each contact against the one the statics were taken
    /// under; the transfer rules unchanged).
    pub fn scaled_each(self, factors: [f64; 3]) -> Self {
        let [r, l, c] = self.static_loads;
        LoadModel {
            static_loads: [r * factors[0], l * factors[1], c * factors[2]],
            ..self
        }
    }

    /// The gravity into the ground its statics were taken under (m/s²): ΣN / m.
    pub fn gravity_into_ground(&self) -> f64 {
        self.static_loads.iter().sum::<f64>() / self.mass
    }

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
        self.at_on_slope(a_x, a_y, [0.0, 0.0])
    }

    /// [`LoadModel::at`] on ground that pulls the robot along itself with `gravity_along`
    /// (m/s², body frame: forward, left; g sin α on an incline α): the pull acts at the COM as
    /// an inertial force −m·a does, so the moments take m h (a − g_along), and the sprung mass
    /// deflects by m_s (a_y − g_y) / (c (N_R + N_L)). Facing uphill (g_x = −g sin α) the
    /// caster behind the axle takes m h g sin α / |x_c| off the wheels; the wheels' spin term
    /// 2 I_w a_x / R stays with the robot's own acceleration.
    pub fn at_on_slope(&self, a_x: f64, a_y: f64, gravity_along: [f64; 2]) -> [f64; 3] {
        let [right, left, caster] = self.static_loads;
        let body = self.mass * self.com_height;
        let moment_per_acceleration = body + 2.0 * self.wheel_spin_inertia / self.wheel_radius;
        // Written so that level ground (g_along = 0) rounds as without the pull.
        let pitch = moment_per_acceleration * a_x - body * gravity_along[0];
        let caster_now = (caster + pitch / (-self.caster_x)).max(0.0);
        let f_y = a_y - gravity_along[1];
        let onto_axle = caster - caster_now;
        let deflection = if self.lateral_stiffness_per_load > 0.0 {
            self.sprung_mass * f_y / (self.lateral_stiffness_per_load * (right + left))
        } else {
            0.0
        };
        // The shifted chassis carries the caster with it: its weight moves outward, and so does
        // the caster's reaction, which takes its share of the moment off the wheels.
        let gravity = (right + left + caster) / self.mass;
        let shifted_load = self.sprung_mass * gravity - caster_now;
        let roll = (moment_per_acceleration * a_y - body * gravity_along[1]
            + shifted_load * deflection)
            / self.half_track;
        [
            (right + (onto_axle + roll) / 2.0).max(0.0),
            (left + (onto_axle - roll) / 2.0).max(0.0),
            caster_now,
        ]
    }
}

/// `v` (world x, y) in the frame of a robot heading `theta`: (forward, left).
pub fn in_body_frame(v: [f64; 2], theta: f64) -> [f64; 2] {
    let (s, c) = theta.sin_cos();
    [c * v[0] + s * v[1], -s * v[0] + c * v[1]]
}
