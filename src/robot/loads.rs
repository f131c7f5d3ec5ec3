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
}

impl LoadModel {
    /// Loads `[right, left, caster]` (N, each ≥ 0) under the body-frame COM acceleration
    /// (a_x forward, a_y to the left) (m/s²), with the inertial force −m·a at the COM height:
    ///
    /// - pitch, moments about the axle line: N_c = N_c0 + m a_x h / (−x_c), the load the caster
    ///   loses moving onto the axle (braking, a_x < 0, unloads a caster behind the axle);
    /// - roll, moments about the COM: a (N_R − N_L) = m a_y h (turning left, a_y > 0, loads the
    ///   outer, right wheel).
    ///
    /// NOTE: this is the load transfer of a rigid body; the wheels' spin angular momentum adds
    /// 2 I_w/R to m h in both (DESIGN.md, "Load transfer carries the wheels' spin").
    pub fn at(&self, a_x: f64, a_y: f64) -> [f64; 3] {
        let [right, left, caster] = self.static_loads;
        let (m, h) = (self.mass, self.com_height);
        let caster_now = (caster + m * a_x * h / (-self.caster_x)).max(0.0);
        let onto_axle = caster - caster_now;
        let roll = m * a_y * h / self.half_track;
        [
            (right + (onto_axle + roll) / 2.0).max(0.0),
            (left + (onto_axle - roll) / 2.0).max(0.0),
            caster_now,
        ]
    }
}
