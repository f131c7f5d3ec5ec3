//! The observation as a flat row of f64: one layout, named here once, which the Python side
//! turns into a numpy structured dtype (`twmr.OBSERVATION_DTYPE`). Per-wheel fields take two
//! consecutive values, `[right, left]`.

use twmr_sim::Sample;
use twmr_sim::measurement::Measurement;
use twmr_sim::trajectory::Reference;

/// One field of the row: name, number of values (1, or 2 per wheel), unit, meaning.
pub type Field = (&'static str, usize, &'static str, &'static str);

/// The fields of an observation, in row order. Frames are REP-103 (world x east, y north,
/// z up; robot x forward, y left); the pose is that of Q, the axle midpoint.
pub const FIELDS: &[Field] = &[
    ("t", 1, "s", "simulated time"),
    ("x", 1, "m", "Q, world x"),
    ("y", 1, "m", "Q, world y"),
    ("z", 1, "m", "Q, world z"),
    ("theta", 1, "rad", "heading, wrapped to (-pi, pi]"),
    ("tilt", 1, "rad", "tilt of the chassis from upright"),
    ("v", 1, "m/s", "forward speed of Q"),
    ("lateral", 1, "m/s", "sideways speed of Q (+y of the robot)"),
    ("omega", 1, "rad/s", "yaw rate"),
    ("x_ref", 1, "m", "reference x"),
    ("y_ref", 1, "m", "reference y"),
    (
        "theta_ref",
        1,
        "rad",
        "reference heading (continuous, not wrapped)",
    ),
    ("v_ref", 1, "m/s", "reference forward speed"),
    ("omega_ref", 1, "rad/s", "reference yaw rate"),
    ("v_dot_ref", 1, "m/s^2", "reference forward acceleration"),
    ("omega_dot_ref", 1, "rad/s^2", "reference yaw acceleration"),
    (
        "e_x",
        1,
        "m",
        "position error along the robot's heading (eq. 21)",
    ),
    (
        "e_y",
        1,
        "m",
        "position error across the heading, +left (eq. 21)",
    ),
    (
        "e_theta",
        1,
        "rad",
        "heading error theta_ref - theta, wrapped",
    ),
    (
        "spin_rate",
        2,
        "rad/s",
        "wheel spin relative to the chassis, + rolling forward",
    ),
    (
        "ground_speed",
        2,
        "m/s",
        "wheel centre's speed along the heading",
    ),
    ("normal_force", 2, "N", "contact normal force"),
    (
        "friction_long",
        2,
        "N",
        "friction along the heading, + pushing forward",
    ),
    (
        "friction_lat",
        2,
        "N",
        "friction along the axle (+y of the robot)",
    ),
    (
        "slip_long",
        2,
        "m/s",
        "longitudinal slip velocity R*spin - u",
    ),
    ("slip_lat", 2, "m/s", "lateral slip velocity"),
    ("slip_ratio", 2, "1", "slip ratio kappa"),
    ("in_contact", 2, "1", "1 where the wheel touches the ground"),
    ("surface_mu", 2, "1", "mu_s of the surface under the wheel"),
    (
        "caster_normal_force",
        1,
        "N",
        "caster's contact normal force",
    ),
    (
        "caster_friction_long",
        1,
        "N",
        "caster's friction along the heading",
    ),
    (
        "caster_friction_lat",
        1,
        "N",
        "caster's friction across the heading",
    ),
    (
        "torque",
        2,
        "N*m",
        "torque the motors applied over the last step (0 before the first)",
    ),
    (
        "slipping",
        2,
        "1",
        "1 where the wheel slipped at the last step (slip criterion)",
    ),
];

/// Values in a row.
pub fn width() -> usize {
    FIELDS.iter().map(|f| f.1).sum()
}

/// An angle wrapped to (−π, π].
fn wrap(a: f64) -> f64 {
    let a = a.rem_euclid(std::f64::consts::TAU);
    if a > std::f64::consts::PI {
        a - std::f64::consts::TAU
    } else {
        a
    }
}

/// Writes the row of `(m, r)` into `row` (of [`width`] values), in [`FIELDS`] order, with the
/// torques and slip flags of the `last` step's sample (zeros without one).
pub fn fill(row: &mut [f64], m: &Measurement, r: &Reference, last: Option<&Sample>) {
    // Eq. (21): the position error in the robot frame.
    let (s, c) = m.theta.sin_cos();
    let (dx, dy) = (r.x - m.x, r.y - m.y);
    let w = &m.wheels;
    let per_wheel = |f: fn(&twmr_sim::measurement::WheelMeasurement) -> f64| [f(&w[0]), f(&w[1])];
    let scalars = [
        m.t,
        m.x,
        m.y,
        m.z,
        wrap(m.theta),
        m.tilt,
        m.v,
        m.lateral,
        m.omega,
        r.x,
        r.y,
        r.theta,
        r.v,
        r.omega,
        r.v_dot,
        r.omega_dot,
        c * dx + s * dy,
        -s * dx + c * dy,
        wrap(r.theta - m.theta),
    ];
    let wheels = [
        per_wheel(|w| w.spin_rate),
        per_wheel(|w| w.ground_speed),
        per_wheel(|w| w.normal_force),
        per_wheel(|w| w.friction_long),
        per_wheel(|w| w.friction_lat),
        per_wheel(|w| w.slip_long),
        per_wheel(|w| w.slip_lat),
        per_wheel(|w| w.slip_ratio),
        per_wheel(|w| f64::from(u8::from(w.in_contact))),
        per_wheel(|w| w.surface_mu),
    ];
    let caster = [
        m.caster_normal_force,
        m.caster_friction_long,
        m.caster_friction_lat,
    ];
    let (torque, slipping) =
        last.map_or(([0.0; 2], [false; 2]), |s| (s.applied_torque, s.slipping));
    let values = scalars
        .iter()
        .copied()
        .chain(wheels.iter().flatten().copied())
        .chain(caster)
        .chain(torque)
        .chain(slipping.map(|s| f64::from(u8::from(s))));
    for (slot, value) in row.iter_mut().zip(values) {
        *slot = value;
    }
}
