//! The observation as a flat row of f64: one layout, each field named here once with how its
//! value is read, which the Python side turns into its `Observation` and a numpy structured
//! dtype (`twmr.OBSERVATION_DTYPE`). Per-wheel fields take two consecutive values,
//! `[right, left]`.

use twmr_sim::Sample;
use twmr_sim::measurement::{Measurement, WheelMeasurement};
use twmr_sim::trajectory::Reference;

/// What a row is read from: the measurement and reference of an instant, and the sample of
/// the step before it (none before the first step, nor at a control update of a law).
pub struct Instant<'a> {
    pub measurement: &'a Measurement,
    pub reference: &'a Reference,
    pub last: Option<&'a Sample>,
}

/// How a field's value is read.
enum Value {
    One(fn(&Instant) -> f64),
    PerWheel(fn(&WheelMeasurement) -> f64),
    /// Per wheel from the last step's sample; 0 without one.
    LastStep(fn(&Sample) -> [f64; 2]),
}

/// One field of the row.
struct Field {
    name: &'static str,
    unit: &'static str,
    meaning: &'static str,
    value: Value,
}

const fn one(
    name: &'static str,
    unit: &'static str,
    meaning: &'static str,
    f: fn(&Instant) -> f64,
) -> Field {
    Field {
        name,
        unit,
        meaning,
        value: Value::One(f),
    }
}

const fn wheel(
    name: &'static str,
    unit: &'static str,
    meaning: &'static str,
    f: fn(&WheelMeasurement) -> f64,
) -> Field {
    Field {
        name,
        unit,
        meaning,
        value: Value::PerWheel(f),
    }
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

/// Eq. (21): the reference's position relative to Q, in the robot frame (along, across).
fn robot_frame_error(i: &Instant) -> (f64, f64) {
    let (m, r) = (i.measurement, i.reference);
    let (s, c) = m.theta.sin_cos();
    let (dx, dy) = (r.x - m.x, r.y - m.y);
    (c * dx + s * dy, -s * dx + c * dy)
}

/// The fields of an observation, in row order. Frames are REP-103 (world x east, y north,
/// z up; robot x forward, y left); the pose is that of Q, the axle midpoint.
const FIELDS: &[Field] = &[
    one("t", "s", "simulated time", |i| i.measurement.t),
    one("x", "m", "Q, world x", |i| i.measurement.x),
    one("y", "m", "Q, world y", |i| i.measurement.y),
    one("z", "m", "Q, world z", |i| i.measurement.z),
    one("theta", "rad", "heading, wrapped to (-pi, pi]", |i| {
        wrap(i.measurement.theta)
    }),
    one(
        "tilt",
        "rad",
        "tilt of the chassis from the ground's normal",
        |i| i.measurement.tilt,
    ),
    one(
        "grade",
        "rad",
        "grade of the ground under the robot along its heading (uphill > 0)",
        |i| i.measurement.grade,
    ),
    one("v", "m/s", "forward speed of Q", |i| i.measurement.v),
    one(
        "lateral",
        "m/s",
        "sideways speed of Q (+y of the robot)",
        |i| i.measurement.lateral,
    ),
    one("omega", "rad/s", "yaw rate", |i| i.measurement.omega),
    one("x_ref", "m", "reference x", |i| i.reference.x),
    one("y_ref", "m", "reference y", |i| i.reference.y),
    one(
        "theta_ref",
        "rad",
        "reference heading (continuous, not wrapped)",
        |i| i.reference.theta,
    ),
    one("v_ref", "m/s", "reference forward speed", |i| i.reference.v),
    one("omega_ref", "rad/s", "reference yaw rate", |i| {
        i.reference.omega
    }),
    one(
        "v_dot_ref",
        "m/s^2",
        "reference forward acceleration",
        |i| i.reference.v_dot,
    ),
    one(
        "omega_dot_ref",
        "rad/s^2",
        "reference yaw acceleration",
        |i| i.reference.omega_dot,
    ),
    one(
        "e_x",
        "m",
        "position error along the robot's heading (eq. 21)",
        |i| robot_frame_error(i).0,
    ),
    one(
        "e_y",
        "m",
        "position error across the heading, +left (eq. 21)",
        |i| robot_frame_error(i).1,
    ),
    one(
        "e_theta",
        "rad",
        "heading error theta_ref - theta, wrapped",
        |i| wrap(i.reference.theta - i.measurement.theta),
    ),
    wheel(
        "spin_rate",
        "rad/s",
        "wheel spin relative to the chassis, + rolling forward",
        |w| w.spin_rate,
    ),
    wheel(
        "ground_speed",
        "m/s",
        "wheel centre's speed along the heading",
        |w| w.ground_speed,
    ),
    wheel("normal_force", "N", "contact normal force", |w| {
        w.normal_force
    }),
    wheel(
        "friction_long",
        "N",
        "friction along the heading, + pushing forward",
        |w| w.friction_long,
    ),
    wheel(
        "friction_lat",
        "N",
        "friction along the axle (+y of the robot)",
        |w| w.friction_lat,
    ),
    wheel(
        "slip_long",
        "m/s",
        "longitudinal slip velocity R*spin - u",
        |w| w.slip_long,
    ),
    wheel("slip_lat", "m/s", "lateral slip velocity", |w| w.slip_lat),
    wheel("slip_ratio", "1", "slip ratio kappa", |w| w.slip_ratio),
    wheel(
        "in_contact",
        "1",
        "1 where the wheel touches the ground",
        |w| f64::from(u8::from(w.in_contact)),
    ),
    wheel(
        "surface_mu",
        "1",
        "mu_s of the surface under the wheel",
        |w| w.surface_mu,
    ),
    one(
        "caster_normal_force",
        "N",
        "caster's contact normal force",
        |i| i.measurement.caster_normal_force,
    ),
    one(
        "caster_friction_long",
        "N",
        "caster's friction along the heading",
        |i| i.measurement.caster_friction_long,
    ),
    one(
        "caster_friction_lat",
        "N",
        "caster's friction across the heading",
        |i| i.measurement.caster_friction_lat,
    ),
    Field {
        name: "torque",
        unit: "N*m",
        meaning: "torque the motors applied over the last step (0 before the first)",
        value: Value::LastStep(|s| s.applied_torque),
    },
    Field {
        name: "slipping",
        unit: "1",
        meaning: "1 where the wheel slipped at the last step (slip criterion)",
        value: Value::LastStep(|s| s.slipping.map(|b| f64::from(u8::from(b)))),
    },
];

impl Field {
    fn values(&self) -> usize {
        match self.value {
            Value::One(_) => 1,
            Value::PerWheel(_) | Value::LastStep(_) => 2,
        }
    }
}

/// The fields, for Python: `(name, values, unit, meaning)` in row order.
pub fn fields() -> Vec<(&'static str, usize, &'static str, &'static str)> {
    (FIELDS.iter())
        .map(|f| (f.name, f.values(), f.unit, f.meaning))
        .collect()
}

/// Values in a row.
pub fn width() -> usize {
    FIELDS.iter().map(Field::values).sum()
}

/// Writes the row of `instant` into `row` (of [`width`] values), in [`FIELDS`] order.
pub fn fill(row: &mut [f64], instant: &Instant) {
    let mut at = 0;
    for f in FIELDS {
        match f.value {
            Value::One(get) => row[at] = get(instant),
            Value::PerWheel(get) => {
                row[at] = get(&instant.measurement.wheels[0]);
                row[at + 1] = get(&instant.measurement.wheels[1]);
            }
            Value::LastStep(get) => {
                let v = instant.last.map_or([0.0; 2], get);
                row[at..at + 2].copy_from_slice(&v);
            }
        }
        at += f.values();
    }
}
