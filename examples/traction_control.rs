//! A law of another kind than the paper's, written as a `Controller`: the same position law
//! (Kanayama's) gives the body velocity, but each wheel is driven by its own spin-rate PI loop
//! at the torque level with a traction-control cut: while a wheel's slip ratio exceeds
//! `KAPPA_MAX` its torque is halved and its integrator held (as a car's traction control
//! does). Run beside the built-in law on the scene (default `scenes/slip_step.toml`: onto ice,
//! then a speed step the ice cannot carry); prints both runs' figures and writes their outputs
//! to `out/traction_control/` and `out/builtin/`.
//!
//!     cargo run --release --example traction_control [SCENE] [KEY=VALUE ...]

use std::f64::consts::{PI, TAU};
use std::path::Path;
use std::sync::atomic::AtomicBool;

use twmr_sim::{Action, ControlInput, Controller, RunOptions, Scene, run_scene, run_scene_with};

/// Slip ratio above which a wheel's torque is cut.
const KAPPA_MAX: f64 = 0.1;

struct TractionControl {
    gains: [f64; 3],
    v_max: f64,
    omega_max: f64,
    wheel_radius: f64,
    half_track: f64,
    /// Spin-rate PI gains (N·m per rad/s, N·m per rad).
    kp: f64,
    ki: f64,
    integral: [f64; 2],
}

fn wrap(a: f64) -> f64 {
    let a = a % TAU;
    if a > PI {
        a - TAU
    } else if a <= -PI {
        a + TAU
    } else {
        a
    }
}

impl Controller for TractionControl {
    fn update(&mut self, input: &ControlInput) -> Action {
        let (m, r) = (input.measurement, input.reference);
        let [k1, k2, k3] = self.gains;
        let (s, c) = m.theta.sin_cos();
        let (dx, dy) = (r.x - m.x, r.y - m.y);
        let (x_e, y_e, theta_e) = (c * dx + s * dy, -s * dx + c * dy, wrap(r.theta - m.theta));
        let v = (r.v * theta_e.cos() + k1 * x_e).clamp(-self.v_max, self.v_max);
        let omega = (r.omega + r.v * (k2 * y_e + k3 * theta_e.sin()))
            .clamp(-self.omega_max, self.omega_max);
        // Wheel speeds of rolling without slip: right wheel at y = −a runs at v + a ω.
        let wheel_speed = [v + self.half_track * omega, v - self.half_track * omega];
        let mut torque = [0.0; 2];
        for i in 0..2 {
            let w = &m.wheels[i];
            let error = wheel_speed[i] / self.wheel_radius - w.spin_rate;
            let slipping = w.slip_ratio.abs() > KAPPA_MAX;
            if !slipping {
                self.integral[i] += error * input.dt;
            }
            let t = self.kp * error + self.ki * self.integral[i];
            torque[i] = if slipping { 0.5 * t } else { t };
        }
        Action::Torque(torque)
    }
}

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let file = args
        .next()
        .unwrap_or_else(|| "scenes/slip_step.toml".into());
    let overrides: Vec<String> = args.collect();
    let scene = Scene::load(Path::new(&file), &overrides)?;
    let model = twmr_sim::runner::load_robot(&scene)?;
    let (g, l) = (scene.controller.gains, scene.controller.limits);
    let law = TractionControl {
        gains: [g.k1, g.k2, g.k3],
        v_max: l.v_max,
        omega_max: l.omega_max,
        wheel_radius: model.wheel_radius(),
        half_track: model.half_track(),
        kp: 0.5,
        ki: 5.0,
        integral: [0.0; 2],
    };
    let stop = AtomicBool::new(false);
    let options = |dir: &str| RunOptions {
        out_dir: Path::new("out").join(dir),
        rrd: false,
        ..RunOptions::default()
    };
    let ours = run_scene_with(
        &scene,
        &model,
        Some(Box::new(law)),
        &options("traction_control"),
        &stop,
        |_| {},
    )?;
    let builtin = run_scene(&scene, &model, &options("builtin"), &stop, |_| {})?;
    for (name, report) in [("traction control", &ours), ("built-in", &builtin)] {
        let m = &report.summary.metrics;
        println!(
            "{name:>16}: {:?}, RMSE {:.4} m, final error {:.4} m, slip time R/L {:.3}/{:.3} s, \
             max slip ratio {:.2}/{:.2}, energy {:.1} J",
            report.summary.status,
            m.rmse_position,
            m.final_position_error,
            m.slip_time[0],
            m.slip_time[1],
            m.max_slip_ratio[0],
            m.max_slip_ratio[1],
            m.energy
        );
    }
    Ok(())
}
