//! What the physics measures at one step: the port from [`crate::physics`] to the controller,
//! the analytic models, the metrics and the recording. Poses refer to Q, the axle midpoint.

use nalgebra::{Isometry3, Vector3};

/// Which side of the robot a wheel is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// y = −a.
    Right,
    /// y = +a.
    Left,
}

impl Side {
    /// Both sides, in the order used for arrays everywhere: `[Right, Left]`.
    pub const BOTH: [Side; 2] = [Side::Right, Side::Left];

    /// The side of wheel `index` in `[right, left]` arrays.
    pub fn of(index: usize) -> Side {
        Side::BOTH[index]
    }

    /// The sign of its wheel's y in the robot frame: −1 on the right (y = −a), +1 on the left.
    pub fn y_sign(self) -> f64 {
        match self {
            Side::Right => -1.0,
            Side::Left => 1.0,
        }
    }

    /// Lower-case name, for column and entity names.
    pub fn name(self) -> &'static str {
        match self {
            Side::Right => "right",
            Side::Left => "left",
        }
    }
}

/// World poses of the robot's rigid bodies, in [`crate::robot::RobotModel::bodies`] order
/// (each body's frame, not its COM).
pub type BodyPoses = Vec<Isometry3<f64>>;

/// What the physics measures of one wheel at one step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WheelMeasurement {
    /// Spin rate γ̇ relative to the chassis, positive rolling forward (rad/s).
    pub spin_rate: f64,
    /// Ground speed of the wheel centre along the robot's heading, u ∓ a·ω (m/s).
    pub ground_speed: f64,
    /// Contact normal force on the wheel (N).
    pub normal_force: f64,
    /// Friction force on the wheel along the heading (N), positive pushing forward.
    pub friction_long: f64,
    /// Friction force on the wheel along its axle (+y of the robot) (N).
    pub friction_lat: f64,
    /// Longitudinal slip velocity s_x = R·γ̇ − u_i = −(v_c · heading) (m/s).
    pub slip_long: f64,
    /// Lateral slip velocity s_y = v_c · axle (m/s).
    pub slip_lat: f64,
    /// Slip ratio κ ([`crate::slip::SlipCriterion::slip_ratio`]).
    pub slip_ratio: f64,
    /// Whether the wheel touches the ground.
    pub in_contact: bool,
    /// The contact point (world, m): below the wheel centre by R.
    pub contact_point: Vector3<f64>,
    /// Total contact force on the wheel (world, N).
    pub contact_force: Vector3<f64>,
    /// μ_s of the surface under the wheel.
    pub surface_mu: f64,
}

impl WheelMeasurement {
    /// |s| = √(s_x² + s_y²) (m/s).
    pub fn slip_speed(&self) -> f64 {
        self.slip_long.hypot(self.slip_lat)
    }
}

/// What the physics measures of the robot at one step. Poses refer to Q.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Measurement {
    /// Simulated time (s).
    pub t: f64,
    /// Q, world (m).
    pub x: f64,
    /// Q, world (m).
    pub y: f64,
    /// Q height (m).
    pub z: f64,
    /// Heading θ (rad), wrapped to (−π, π].
    pub theta: f64,
    /// Angle between the chassis z axis and the normal of the ground it stands on (the plane
    /// through the ground under its three contacts) (rad).
    pub tilt: f64,
    /// The grade along the heading of the ground the robot stands on (rad, positive uphill),
    /// the angle between
    /// the heading projected on the ground's tangent plane and the horizontal (normal to
    /// gravity); a uniform slope's is in gravity.
    pub grade: f64,
    /// Forward velocity of Q along the heading, u (m/s).
    pub v: f64,
    /// Lateral velocity of Q, w (m/s).
    pub lateral: f64,
    /// Yaw rate ω (rad/s).
    pub omega: f64,
    /// `[right, left]`.
    pub wheels: [WheelMeasurement; 2],
    /// Caster contact normal force (N).
    pub caster_normal_force: f64,
    /// Friction force of the ground on the caster along the heading (N): a swivel caster
    /// wheel's rolling resistance, a welded caster's drag (0 while frictionless).
    pub caster_friction_long: f64,
    /// Friction force of the ground on the caster along the axle (+y of the robot) (N): what a
    /// swivel caster pushes the chassis sideways with (less its fork's and wheel's own m·a).
    pub caster_friction_lat: f64,
    /// A swivel caster's swivel angle ψ (rad, in (−π, π], about the swivel axis, up; 0 at the
    /// URDF's zero position); NaN for a welded caster.
    pub caster_swivel_angle: f64,
}

impl Measurement {
    /// Whether the state is finite (pose, velocities and wheel spins): a non-finite state means
    /// the simulation diverged.
    pub fn is_finite(&self) -> bool {
        [self.x, self.y, self.z, self.theta, self.v, self.omega]
            .iter()
            .chain(self.wheels.iter().map(|w| &w.spin_rate))
            .all(|v| v.is_finite())
    }

    /// Whether any wheel's contact has been solved yet: before the first physics step there is
    /// no contact force to measure.
    pub fn contact_known(&self) -> bool {
        self.wheels.iter().any(|w| w.in_contact)
    }
}
