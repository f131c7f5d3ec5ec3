//! The columns of the sensors (`[sensors]` on): what the robot measures and its odometry,
//! beside the truth of the other columns.

use super::{Accessor, Spec};
use crate::sample::Sample;
use crate::sensors::SensorSample;

fn s(sample: &Sample) -> SensorSample {
    sample.sensors.unwrap_or_default()
}

/// Robot-wide sensor columns, in CSV order.
pub(super) const SENSORS: &[Spec] = {
    use Accessor::Robot as R;
    &[
        (
            "odom_x",
            "m",
            None,
            "wheel odometry: Q",
            R(|x| s(x).odometry.x),
        ),
        (
            "odom_y",
            "m",
            None,
            "wheel odometry: Q",
            R(|x| s(x).odometry.y),
        ),
        (
            "odom_theta",
            "rad",
            None,
            "wheel odometry: heading",
            R(|x| s(x).odometry.theta),
        ),
        (
            "odom_v",
            "m/s",
            Some("linear_velocity"),
            "wheel odometry: forward speed",
            R(|x| s(x).odometry.v),
        ),
        (
            "odom_omega",
            "rad/s",
            Some("angular_velocity"),
            "wheel odometry: yaw rate",
            R(|x| s(x).odometry.omega),
        ),
        (
            "gyro_z",
            "rad/s",
            Some("angular_velocity"),
            "gyro: yaw rate, with bias and noise",
            R(|x| s(x).gyro_z),
        ),
        (
            "accel_x",
            "m/s^2",
            None,
            "accelerometer: body x, with bias and noise",
            R(|x| s(x).accel[0]),
        ),
        (
            "accel_y",
            "m/s^2",
            None,
            "accelerometer: body y, with bias and noise",
            R(|x| s(x).accel[1]),
        ),
    ]
};

/// Per-wheel sensor columns, in CSV order (each once per side).
pub(super) const SENSOR_WHEEL: &[Spec] = {
    use Accessor::Wheel as W;
    &[
        (
            "encoder",
            "1",
            None,
            "encoder counts (rad with 0 counts per rev)",
            W(|x, i| s(x).encoder[i]),
        ),
        (
            "encoder_rate",
            "rad/s",
            None,
            "spin rate from the encoder counts",
            W(|x, i| s(x).encoder_rate[i]),
        ),
    ]
};
