//! What a real robot measures (`[sensors]`, off by default: the controller then reads the
//! ground truth, as the paper does): wheel encoders, a yaw gyro and a planar accelerometer,
//! and the wheel odometry built from them, which the controller reads in place of the truth
//! when the sensors are on. Noise is seeded and deterministic: the same seed gives the same
//! readings bit for bit.
//!
//! Models, at the physics rate dt:
//!
//! ```text
//! encoder:  φ_i += γ̇_i dt;  counts_i = ⌊φ_i · cpr / 2π⌋  (cpr = 0: the exact angle)
//!           rate_i = Δ(measured angle_i) / dt
//! gyro:     ω_m = ω + b + σ n,  σ = N_d / √dt,  b ← b + B_w √dt n'   (n, n' ~ N(0, 1))
//! accel:    a_m = (u̇ − ω w,  ẇ + ω u) + b_a + σ_a n  (body x, y; level ground)
//! odometry: v = R (rate_R + rate_L)/2,  ω = R (rate_R − rate_L)/(2a)  (or the gyro's),
//!           θ += ω dt,  (x, y) += v dt (cos, sin)(θ − ω dt/2)
//! ```
//!
//! with N_d the noise density (unit/√Hz), B_w the bias walk (unit/√s), R the odometry's wheel
//! radius and a the half track.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::measurement::Measurement;
use crate::param::{self, ParamError};

/// Where the odometry's yaw rate comes from (`sensors.odometry_yaw`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum YawSource {
    /// The difference of the wheel encoders.
    #[default]
    Encoders,
    /// The gyro.
    Gyro,
}

/// The sensors' parameters (`[sensors]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorParams {
    /// Simulate the sensors and feed the controller their odometry (false: ground truth).
    pub enabled: bool,
    /// Seed of the noise.
    pub seed: u64,
    /// Encoder counts per wheel revolution; 0 = the exact angle.
    pub encoder_counts_per_rev: u32,
    /// Gyro white noise density (rad/s/√Hz).
    pub gyro_noise_density: f64,
    /// Gyro bias at t = 0 (rad/s).
    pub gyro_bias: f64,
    /// Gyro bias random walk (rad/s/√s).
    pub gyro_bias_walk: f64,
    /// Accelerometer white noise density (m/s²/√Hz).
    pub accel_noise_density: f64,
    /// Accelerometer bias at t = 0, both axes (m/s²).
    pub accel_bias: f64,
    /// Accelerometer bias random walk (m/s²/√s).
    pub accel_bias_walk: f64,
    /// The odometry's yaw rate: `encoders` or `gyro`.
    pub odometry_yaw: YawSource,
    /// The wheel radius the odometry assumes (m); 0 = the URDF's.
    pub wheel_radius: f64,
}

impl Default for SensorParams {
    fn default() -> Self {
        SensorParams {
            enabled: false,
            seed: 0,
            encoder_counts_per_rev: 0,
            gyro_noise_density: 0.0,
            gyro_bias: 0.0,
            gyro_bias_walk: 0.0,
            accel_noise_density: 0.0,
            accel_bias: 0.0,
            accel_bias_walk: 0.0,
            odometry_yaw: YawSource::Encoders,
            wheel_radius: 0.0,
        }
    }
}

impl SensorParams {
    /// Checks the values; keys relative to `[sensors]`.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (key, value, unit) in [
            ("gyro_noise_density", self.gyro_noise_density, "(rad/s/√Hz)"),
            ("gyro_bias_walk", self.gyro_bias_walk, "(rad/s/√s)"),
            (
                "accel_noise_density",
                self.accel_noise_density,
                "(m/s²/√Hz)",
            ),
            ("accel_bias_walk", self.accel_bias_walk, "(m/s²/√s)"),
            ("wheel_radius", self.wheel_radius, "(m; 0 = the URDF's)"),
        ] {
            param::non_negative(key, value, unit)?;
        }
        param::finite("gyro_bias", self.gyro_bias)?;
        param::finite("accel_bias", self.accel_bias)
    }

    /// Whether these are the defaults (sensors off, nothing set), which a resolved scene
    /// leaves out.
    pub fn is_default(&self) -> bool {
        *self == SensorParams::default()
    }
}

/// The wheel odometry's estimate of Q's pose and the body's velocity.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Odometry {
    /// Q, world (m).
    pub x: f64,
    /// Q, world (m).
    pub y: f64,
    /// Heading (rad), continuous.
    pub theta: f64,
    /// Forward speed (m/s).
    pub v: f64,
    /// Yaw rate (rad/s).
    pub omega: f64,
}

/// What the sensors read at one step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SensorSample {
    /// Encoder counts `[right, left]` (or the exact angle in rad with 0 counts per rev).
    pub encoder: [f64; 2],
    /// Wheel spin rate from the encoders `[right, left]` (rad/s).
    pub encoder_rate: [f64; 2],
    /// Gyro yaw rate (rad/s).
    pub gyro_z: f64,
    /// Accelerometer, body x and y (m/s²).
    pub accel: [f64; 2],
    /// The odometry.
    pub odometry: Odometry,
}

/// The sensors of one run.
#[derive(Debug, Clone)]
pub struct Sensors {
    params: SensorParams,
    rng: ChaCha8Rng,
    dt: f64,
    wheel_radius: f64,
    half_track: f64,
    angle: [f64; 2],
    measured_angle: Option<[f64; 2]>,
    gyro_bias: f64,
    accel_bias: [f64; 2],
    last_velocity: Option<(f64, f64)>,
    odometry: Option<Odometry>,
}

impl Sensors {
    /// The sensors of a robot with wheels of `wheel_radius` (m) at ±`half_track` (m), read
    /// every `dt` seconds.
    pub fn new(params: &SensorParams, wheel_radius: f64, half_track: f64, dt: f64) -> Self {
        Sensors {
            rng: ChaCha8Rng::seed_from_u64(params.seed),
            dt,
            wheel_radius: if params.wheel_radius > 0.0 {
                params.wheel_radius
            } else {
                wheel_radius
            },
            half_track,
            angle: [0.0; 2],
            measured_angle: None,
            gyro_bias: params.gyro_bias,
            accel_bias: [params.accel_bias; 2],
            last_velocity: None,
            odometry: None,
            params: *params,
        }
    }

    fn normal(&mut self) -> f64 {
        StandardNormal.sample(&mut self.rng)
    }

    /// The readings at the instant of `m` (the truth), one step after the last call.
    pub fn update(&mut self, m: &Measurement) -> SensorSample {
        let (dt, p) = (self.dt, self.params);
        let first = self.measured_angle.is_none();
        if !first {
            for i in 0..2 {
                self.angle[i] += m.wheels[i].spin_rate * dt;
            }
        }
        let cpr = p.encoder_counts_per_rev as f64;
        let encoder = self.angle.map(|a| {
            if cpr > 0.0 {
                (a * cpr / std::f64::consts::TAU).floor()
            } else {
                a
            }
        });
        let measured = encoder.map(|e| {
            if cpr > 0.0 {
                e * std::f64::consts::TAU / cpr
            } else {
                e
            }
        });
        // The first reading has no difference: it takes the wheels' rate at the start.
        let encoder_rate = match self.measured_angle {
            Some(last) => [0, 1].map(|i| (measured[i] - last[i]) / dt),
            None => [m.wheels[0].spin_rate, m.wheels[1].spin_rate],
        };
        self.measured_angle = Some(measured);

        // Gyro and accelerometer: white noise of σ = N_d/√dt, bias walking by B_w √dt.
        let root_dt = dt.sqrt();
        self.gyro_bias += p.gyro_bias_walk * root_dt * self.normal();
        let gyro_z = m.omega + self.gyro_bias + p.gyro_noise_density / root_dt * self.normal();
        let (u_dot, w_dot) = match self.last_velocity {
            Some((u, w)) => ((m.v - u) / dt, (m.lateral - w) / dt),
            None => (0.0, 0.0),
        };
        self.last_velocity = Some((m.v, m.lateral));
        let specific = [u_dot - m.omega * m.lateral, w_dot + m.omega * m.v];
        let mut accel = [0.0; 2];
        for (k, a) in accel.iter_mut().enumerate() {
            self.accel_bias[k] += p.accel_bias_walk * root_dt * self.normal();
            *a = specific[k] + self.accel_bias[k] + p.accel_noise_density / root_dt * self.normal();
        }

        // Odometry: v and ω from the encoders (ω from the gyro if asked), integrated at the
        // midpoint heading. It starts at the true pose.
        let (r, a) = (self.wheel_radius, self.half_track);
        let v = r * (encoder_rate[0] + encoder_rate[1]) / 2.0;
        let omega = match p.odometry_yaw {
            YawSource::Encoders => r * (encoder_rate[0] - encoder_rate[1]) / (2.0 * a),
            YawSource::Gyro => gyro_z,
        };
        let odometry = match self.odometry {
            None => Odometry {
                x: m.x,
                y: m.y,
                theta: m.theta,
                v,
                omega,
            },
            Some(o) => {
                let theta = o.theta + omega * dt;
                let mid = theta - omega * dt / 2.0;
                Odometry {
                    x: o.x + v * dt * mid.cos(),
                    y: o.y + v * dt * mid.sin(),
                    theta,
                    v,
                    omega,
                }
            }
        };
        self.odometry = Some(odometry);
        SensorSample {
            encoder,
            encoder_rate,
            gyro_z,
            accel,
            odometry,
        }
    }

    /// The measurement as the controller sees it through the sensors: the odometry's pose and
    /// velocity, the encoders' wheel rates; the rest (contact quantities) as measured.
    pub fn estimate(m: &Measurement, s: &SensorSample) -> Measurement {
        let mut out = *m;
        let o = s.odometry;
        (out.x, out.y, out.theta, out.v, out.omega, out.lateral) =
            (o.x, o.y, o.theta, o.v, o.omega, 0.0);
        for i in 0..2 {
            out.wheels[i].spin_rate = s.encoder_rate[i];
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 1e-3;

    /// A robot at rest turning at `omega`, wheels spinning at `spin` (rad/s).
    fn moving(spin: [f64; 2], omega: f64) -> Measurement {
        let mut m = Measurement {
            omega,
            ..Measurement::default()
        };
        for (wheel, rate) in m.wheels.iter_mut().zip(spin) {
            wheel.spin_rate = rate;
        }
        m
    }

    fn sensors(params: SensorParams) -> Sensors {
        Sensors::new(&params, 0.0635, 0.1, DT)
    }

    #[test]
    fn encoders_count_whole_steps_of_the_angle() {
        let cpr = 1024;
        let mut s = sensors(SensorParams {
            encoder_counts_per_rev: cpr,
            ..SensorParams::default()
        });
        let spin = [3.0, -1.7];
        let step = std::f64::consts::TAU / cpr as f64;
        for k in 0..5000 {
            let r = s.update(&moving(spin, 0.0));
            for (i, rate) in spin.iter().enumerate() {
                let angle = rate * DT * k as f64;
                let counts = r.encoder[i];
                assert_eq!(counts, counts.round(), "whole counts");
                // The angle lies in its count's step: counts·δ ≤ φ < (counts + 1)·δ.
                assert!(
                    counts * step <= angle + 1e-9 && angle < (counts + 1.0) * step + 1e-9,
                    "step {k}, wheel {i}: {counts} counts at {angle} rad"
                );
            }
        }
    }

    #[test]
    fn the_gyro_noise_has_the_density_and_bias_it_was_given() {
        let (density, bias) = (0.001, 0.01);
        let mut s = sensors(SensorParams {
            gyro_noise_density: density,
            gyro_bias: bias,
            ..SensorParams::default()
        });
        let n = 100_000;
        let readings: Vec<f64> = (0..n)
            .map(|_| s.update(&moving([0.0; 2], 0.5)).gyro_z)
            .collect();
        let mean = readings.iter().sum::<f64>() / n as f64;
        let variance = readings.iter().map(|g| (g - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let sigma2 = density * density / DT;
        assert!(
            ((mean - 0.5) / bias - 1.0).abs() < 0.05 && (variance / sigma2 - 1.0).abs() < 0.05,
            "mean {mean} (0.5 + {bias}), variance {variance} ({sigma2})"
        );
    }

    #[test]
    fn the_bias_walks_as_a_wiener_process() {
        // Var b(t) = B_w² t: over 1000 runs of 1 s the bias spreads by B_w √t.
        let walk = 0.002;
        let runs = 1000;
        let spread: f64 = (0..runs)
            .map(|seed| {
                let mut s = sensors(SensorParams {
                    seed,
                    accel_bias_walk: walk,
                    ..SensorParams::default()
                });
                (0..999).for_each(|_| {
                    s.update(&moving([0.0; 2], 0.0));
                });
                s.update(&moving([0.0; 2], 0.0)).accel[0].powi(2)
            })
            .sum::<f64>()
            / runs as f64;
        assert!((spread / (walk * walk) - 1.0).abs() < 0.15, "{spread}");
    }

    #[test]
    fn the_same_seed_reads_the_same_and_another_seed_not() {
        let params = |seed| SensorParams {
            seed,
            gyro_noise_density: 0.001,
            accel_noise_density: 0.01,
            gyro_bias_walk: 1e-4,
            ..SensorParams::default()
        };
        let read = |seed| {
            let mut s = sensors(params(seed));
            (0..1000)
                .map(|_| s.update(&moving([1.0, 2.0], 0.3)))
                .collect::<Vec<_>>()
        };
        assert!(read(7) == read(7));
        assert!(read(7) != read(8));
    }

    #[test]
    fn odometry_integrates_the_encoders_on_a_circle() {
        // Wheels at (v ± a ω)/R: a circle of radius v/ω; half of it, to its far side.
        let (v, omega, r, a) = (0.5, 0.5, 0.0635, 0.1);
        let spin = [(v + a * omega) / r, (v - a * omega) / r];
        let mut s = sensors(SensorParams::default());
        let steps = (std::f64::consts::PI / omega / DT).round() as usize;
        let mut last = Odometry::default();
        for _ in 0..=steps {
            last = s.update(&moving(spin, omega)).odometry;
        }
        // On the circle x = ρ sin θ, y = ρ (1 − cos θ), ρ = v/ω, at the heading reached.
        let rho = v / omega;
        let (x, y) = (rho * last.theta.sin(), rho * (1.0 - last.theta.cos()));
        assert!(
            (last.x - x).hypot(last.y - y) < 1e-6 && (last.v - v).abs() < 1e-12,
            "{last:?} against ({x}, {y})"
        );
    }
}
