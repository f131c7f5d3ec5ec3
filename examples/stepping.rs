//! The stepping API: a scene as an open loop. Steps `scenes/slip_step.toml` (onto ice, then a
//! speed step the ice cannot carry) with the built-in controller for its first 3 s, then
//! drives open loop at the reference's (v, ω) through the built-in velocity loop, and prints
//! when each wheel starts and stops slipping, read from the observations.
//!
//!     cargo run --release --example stepping [SCENE] [KEY=VALUE ...]

use twmr_sim::Action;
use twmr_sim::stepping::Sim;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let file = args
        .next()
        .unwrap_or_else(|| "scenes/slip_step.toml".into());
    let overrides: Vec<String> = args.collect();
    let overrides: Vec<&str> = overrides.iter().map(String::as_str).collect();
    let mut sim = Sim::from_file(&file, &overrides)?;
    let mut slipping = [false; 2];
    while sim.status().is_none() {
        let o = *sim.observation();
        let action = if o.t < 3.0 {
            Action::Builtin
        } else {
            Action::Velocity {
                v: o.reference.v,
                omega: o.reference.omega,
            }
        };
        sim.step(action);
        if let Some(sample) = sim.last_sample() {
            for (i, side) in ["right", "left"].iter().enumerate() {
                if sample.slipping[i] != slipping[i] {
                    slipping[i] = sample.slipping[i];
                    let w = &sample.measurement.wheels[i];
                    println!(
                        "t = {:.3} s: {side} wheel {} (slip {:+.3} m/s, κ {:+.2}, N {:.1} N, μ {:.2})",
                        sample.t,
                        if slipping[i] { "slips" } else { "grips" },
                        w.slip_long,
                        w.slip_ratio,
                        w.normal_force,
                        w.surface_mu
                    );
                }
            }
        }
    }
    let m = sim.metrics();
    println!(
        "{:?} at t = {:.3} s: RMSE {:.4} m, slip time R/L {:.3}/{:.3} s",
        sim.status().expect("ended"),
        sim.observation().t,
        m.rmse_position,
        m.slip_time[0],
        m.slip_time[1]
    );
    Ok(())
}
