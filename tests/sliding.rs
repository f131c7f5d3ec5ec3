//! Sliding friction never pushes: the friction the simulator applies to a sliding wheel stops
//! its slip at the most, in every step and at every load, and never reverses it.

mod common;

use twmr_sim::sample::Sample;
use twmr_sim::sim::Simulation;

/// Power of wheel `i`'s friction on its contact point, F·v_slip (W), the slip measured at the
/// end of the step the friction acted in: ≤ 0 for friction that opposes the slip.
fn friction_power(s: &Sample, i: usize) -> f64 {
    let w = &s.measurement.wheels[i];
    // The contact point moves at (−s_x, s_y) in (heading, axle) coordinates.
    w.friction_long * -w.slip_long + w.friction_lat * w.slip_lat
}

/// What the wheels' friction did while they slid in a run of `file` with `overrides`.
struct Sliding {
    /// Steps with a wheel sliding.
    steps: usize,
    /// Steps in which a sliding wheel's friction did positive work.
    pushing: usize,
    /// The largest μN of a sliding wheel (N).
    largest_mu_n: f64,
    /// The friction direction errors of the sliding wheels, sorted (deg).
    direction_errors: Vec<f64>,
}

fn slide(file: &str, overrides: &[&str]) -> Sliding {
    let scene = common::scene(file, overrides);
    let model = common::robot(&scene);
    let mut sim = Simulation::new(&scene, &model);
    let mut out = Sliding {
        steps: 0,
        pushing: 0,
        largest_mu_n: 0.0,
        direction_errors: Vec::new(),
    };
    while let Some(s) = sim.step() {
        for i in (0..2).filter(|i| s.slipping[*i]) {
            let w = &s.measurement.wheels[i];
            out.steps += 1;
            // A milliwatt of slack for rounding; a pushing step does watts.
            if friction_power(&s, i) > 1e-3 {
                out.pushing += 1;
            }
            out.largest_mu_n = out.largest_mu_n.max(w.surface_mu * w.normal_force);
            let e = s.artefacts.friction_direction_error[i];
            if e.is_finite() {
                out.direction_errors.push(e.to_degrees());
            }
        }
    }
    out.direction_errors.sort_by(f64::total_cmp);
    out
}

impl Sliding {
    fn direction_error_p95(&self) -> f64 {
        let e = &self.direction_errors;
        e[(0.95 * (e.len() - 1) as f64) as usize]
    }
}

/// The robot spins its wheels on an ice patch (μ = 0.1) and rolls off it onto μ = 1.0 with
/// them still spinning: friction at μN = 38–100 N (gravity 9.81–25 m/s²) stops the spin in a
/// few steps. Applied as μ_k N for a whole step it would change the slip by μ_k N K dt, 0.07
/// m/s at 32 N (K ≈ 2.2 /kg, mostly the wheel's spin), more than the 2 cm/s left at the
/// hand-over to Rapier, and reverse it. Measured before the friction was limited: pushing in
/// 7 of these 12 runs, up to 7 steps a run, with the friction 180° off (at g = 15 m/s² and
/// the patch to 1.8 m: 4 reversals and 15 mJ of positive work per wheel).
#[test]
fn a_spinning_wheel_that_grips_again_is_never_pushed() {
    for gravity in [9.81, 15.0, 20.0, 25.0] {
        for patch_end in [1.6, 1.7, 1.8] {
            let patch = format!("ground.patches=[{{min=[1.0,-5.0],max=[{patch_end},5.0],mu=0.1}}]");
            let run = slide(
                "scenes/slip_step.toml",
                &[
                    "duration=4.5",
                    "ground.mu=1.0",
                    &patch,
                    &format!("physics.gravity={gravity}"),
                ],
            );
            let case = format!("g = {gravity}, patch to {patch_end} m");
            assert!(run.steps > 100, "{case}: {} sliding steps", run.steps);
            assert!(
                run.largest_mu_n > 3.5 * gravity,
                "{case}: slid at μN ≤ {:.1} N only",
                run.largest_mu_n
            );
            assert_eq!(
                run.pushing, 0,
                "{case}: friction pushed in {} steps",
                run.pushing
            );
            assert!(
                run.direction_error_p95() <= 2.0,
                "{case}: direction error p95 {:.2}°",
                run.direction_error_p95()
            );
        }
    }
}

/// The 1 m circle at 2.5 m/s on μ = 0.7 asks for 6.25 m/s² against μg = 6.9 m/s²: the outer
/// wheel (N ≈ 73 N) slides sideways. Measured before the friction was limited: at the hand-over
/// from Rapier's contact to the simulator's sliding friction the slip oscillated for 8 ms with
/// the friction up to 55° off −(slip), 7 steps above 10°. Limited: one step (15°), then it
/// follows the slip.
#[test]
fn sliding_friction_follows_the_slip_in_a_sliding_turn() {
    let run = slide(
        "scenes/tight_turn.toml",
        &[
            "duration=3.0",
            "trajectory.omega=2.5",
            "initial.v=2.5",
            "initial.omega=2.5",
            "controller.omega_max=3.0",
            "controller.v_max=3.0",
        ],
    );
    assert!(run.steps > 500, "{} sliding steps", run.steps);
    assert!(run.largest_mu_n > 45.0, "μN ≤ {:.1} N", run.largest_mu_n);
    assert_eq!(run.pushing, 0, "friction pushed in {} steps", run.pushing);
    assert!(
        run.direction_error_p95() <= 2.0,
        "direction error p95 {:.2}°",
        run.direction_error_p95()
    );
    let off = run.direction_errors.iter().filter(|e| **e > 10.0).count();
    assert!(
        off <= 2,
        "{off} steps with the friction more than 10° off −(slip)"
    );
}
