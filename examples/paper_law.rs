//! The paper's backstepping position law (Kanayama's, eq. 21 and 27 of Dinh et al.) written
//! outside the crate as a `Controller`, handing its (v, ω) to the built-in velocity loop and
//! limiter, and run by the same loop as the built-in law: it reproduces the built-in run bit
//! for bit, and writes the same outputs (`out/paper_law/`).
//!
//!     cargo run --release --example paper_law [SCENE] [KEY=VALUE ...]

use std::f64::consts::{PI, TAU};
use std::path::Path;
use std::sync::atomic::AtomicBool;

use twmr_sim::{Action, ControlInput, Controller, RunOptions, Scene, run_scene, run_scene_with};

/// Kanayama's law with gains k1, k2, k3.
struct Backstepping {
    k1: f64,
    k2: f64,
    k3: f64,
}

/// An angle wrapped to (−π, π].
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

impl Controller for Backstepping {
    fn update(&mut self, input: &ControlInput) -> Action {
        let (m, r) = (input.measurement, input.reference);
        // Eq. (21): the position error in the robot frame.
        let (s, c) = m.theta.sin_cos();
        let (dx, dy) = (r.x - m.x, r.y - m.y);
        let x_e = c * dx + s * dy;
        let y_e = -s * dx + c * dy;
        let theta_e = wrap(r.theta - m.theta);
        // Eq. (27).
        let v = r.v * theta_e.cos() + self.k1 * x_e;
        let omega = r.omega + r.v * (self.k2 * y_e + self.k3 * theta_e.sin());
        Action::Velocity { v, omega }
    }
}

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let file = args.next().unwrap_or_else(|| "scenes/circle.toml".into());
    let overrides: Vec<String> = args.collect();
    let scene = Scene::load(Path::new(&file), &overrides)?;
    let model = twmr_sim::runner::load_robot(&scene)?;
    let gains = scene.controller.gains;
    let law = Backstepping {
        k1: gains.k1,
        k2: gains.k2,
        k3: gains.k3,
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
        &options("paper_law"),
        &stop,
        |_| {},
    )?;
    let builtin = run_scene(&scene, &model, &options("builtin"), &stop, |_| {})?;
    let (a, b) = (&ours.summary.metrics, &builtin.summary.metrics);
    println!(
        "{}: RMSE {:.9} m with the law written here, {:.9} m built in (difference {:.1e} m)",
        scene.name,
        a.rmse_position,
        b.rmse_position,
        (a.rmse_position - b.rmse_position).abs()
    );
    let same = std::fs::read(ours.csv_path.as_ref().unwrap())?
        == std::fs::read(builtin.csv_path.as_ref().unwrap())?;
    println!("CSV tables {}", if same { "identical" } else { "differ" });
    if !same {
        std::process::exit(1);
    }
    Ok(())
}
