//! The controller in closed loop with the contact physics.

mod common;

use common::simulate as run;
use twmr_sim::sample::Status;

#[test]
fn tracks_the_circle_within_a_quarter_millimetre_rms_when_started_on_it() {
    let (status, m) = run("scenes/circle_on_path.toml", &["ground.mu=0.7"]);
    assert_eq!(status, Status::Completed);
    assert!(m.duration > 62.0, "one lap: {:.2} s", m.duration);
    assert!(
        m.rmse_position < 0.25e-3, // measured 0.080 mm (2026-12)
        "RMS position error {:.6} m over one lap (max {:.6} m)",
        m.rmse_position,
        m.max_position_error
    );
}

/// The paper scene converges to within 0.5 mm (measured: 0.04–0.16 mm; 0.8–1.5 mm with the
/// former contact settings; without the COM-offset terms 2.2–2.8 cm).
fn converges(scene_file: &str) {
    let (status, m) = run(scene_file, &[]);
    assert_eq!(
        status,
        Status::Completed,
        "{scene_file}: {status:?} at {:.2} s",
        m.duration
    );
    assert!(
        // measured 0.037 mm (circle), 0.054 mm (figure eight), 0.155 mm (spiral) (2026-12)
        m.final_position_error < 0.5e-3,
        "{scene_file}: final position error {:.6} m (RMSE {:.3} m)",
        m.final_position_error,
        m.rmse_position
    );
}

/// Without the COM-offset terms the velocity loop meets an unmodelled constant moment
/// (m d v ω): the paper law holds a steady offset (measured 29.1 mm), FOPID's fractional
/// integral I^½ over its 1 s memory shrinks it but cannot remove it (18.6 mm: I^½ of a
/// constant is bounded by the memory), SMC's full integral removes it (0.10 mm).
#[test]
fn a_constant_bias_is_shrunk_by_fopid_and_removed_by_smc() {
    let offset = |law: &str| {
        let (status, m) = run(
            "scenes/circle.toml",
            &[
                &format!("controller.velocity_law=\"{law}\""),
                "controller.com_compensation=false",
            ],
        );
        assert_eq!(status, Status::Completed, "{law}");
        m.final_position_error
    };
    let (paper, fopid, smc) = (offset("paper"), offset("fopid"), offset("smc"));
    assert!(
        // smc measured 0.104 mm (2026-12)
        paper > 0.02 && fopid < 0.8 * paper && fopid > 0.005 && smc < 0.3e-3,
        "final offsets: paper {paper:.4} m, fopid {fopid:.4} m, smc {smc:.6} m"
    );
}

#[test]
fn paper_circle_converges_without_tipping() {
    converges("scenes/circle.toml");
}

#[test]
fn paper_spiral_converges_without_tipping() {
    converges("scenes/spiral.toml");
}

#[test]
fn paper_figure_eight_converges_without_tipping() {
    converges("scenes/infinity.toml");
}

#[test]
fn braking_beyond_the_tip_limit_tips_the_robot_forward_and_ends_the_run() {
    // Rolling at 1.5 m/s behind a reference creeping at 5 cm/s, the controller brakes. The COM
    // sits 4.35 cm behind the axle at 9.2 cm height, so braking harder than about
    // g·0.0435/0.092 ≈ 4.6 m/s² lifts the rear caster and pitches the robot over its wheels.
    let line = "trajectory={type=\"line\",start=[0.0,0.0],heading=0.0,speed=0.05}";
    let gentle = run(
        "scenes/circle.toml",
        &[line, "duration=6", "initial.v=1.5", "controller.a_max=3"],
    );
    assert_eq!(gentle.0, Status::Completed);
    let hard = run(
        "scenes/circle.toml",
        &[line, "duration=6", "initial.v=1.5", "controller.a_max=60"],
    );
    match &hard.0 {
        Status::TippedOver(reason) => assert!(reason.contains("tilted"), "{reason}"),
        other => panic!("expected a tip-over, got {other:?}"),
    }
    assert!(hard.1.duration < 1.0, "ended at {:.3} s", hard.1.duration);
}

#[test]
fn sliding_mode_and_fopid_laws_and_a_100_hz_controller_also_track_the_circle() {
    for overrides in [
        &["controller.velocity_law=\"smc\""][..],
        &["controller.velocity_law=\"fopid\""][..],
        &["controller.velocity_law=\"fopid\"", "controller.rate=100"][..],
        &["controller.rate=100"][..],
    ] {
        let (status, m) = run("scenes/circle_on_path.toml", overrides);
        assert_eq!(status, Status::Completed, "{overrides:?}");
        assert!(
            // measured 0.114 mm (smc), 0.083 mm (fopid), 0.080 mm (fopid at 100 Hz), 0.067 mm
            // (100 Hz) (2026-12)
            m.rmse_position < 0.35e-3,
            "{overrides:?}: RMS position error {:.6} m",
            m.rmse_position
        );
    }
}

#[test]
fn com_compensation_removes_the_steady_offset_on_the_circle() {
    // Started on the 10 m circle: without the COM-offset terms the paper's law holds a steady
    // offset (measured 28 mm RMS); with them, 0.08 mm (1.4 mm before the sideslip fix).
    let (_, off) = run(
        "scenes/circle_on_path.toml",
        &["controller.com_compensation=false"],
    );
    let (_, on) = run("scenes/circle_on_path.toml", &[]);
    assert!(
        off.rmse_position > 0.02,
        "without: {:.4} m",
        off.rmse_position
    );
    // measured 0.080 mm (2026-12)
    assert!(
        on.rmse_position < 0.25e-3,
        "with: {:.6} m",
        on.rmse_position
    );
}

#[test]
fn tight_turn_has_no_sideslip_at_the_default_solver_settings() {
    // Q creeps sideways over wheels whose contacts stand still when friction is solved only in
    // Rapier's relax pass (measured w = −0.0064 s · u·ω, 14 mm/s here, and 14 mm RMS of
    // tracking error); the defaults solve it in the biased pass too. The tyre springs start
    // deflected for the turn (the settle holds its inertial forces), so Q does not swing out at
    // the start either: |w| ≤ 1e-3·u·ω from t = 0 (it reached 3.8 cm/s, 0.017 u·ω, when the
    // springs started undeflected).
    let (status, default) = run("scenes/tight_turn.toml", &[]);
    assert_eq!(status, Status::Completed);
    assert!(
        default.sideslip_ratio.abs() <= 3e-4, // measured 1.84e-4 s (2026-12)
        "sideslip {:.2e} s at the defaults",
        default.sideslip_ratio
    );
    let u_omega = 1.5 * 1.5;
    assert!(
        default.max_sideslip_speed <= 1e-3 * u_omega, // measured 0.51 mm/s (2026-12)
        "Q's lateral velocity reaches {:.2e} m/s at the defaults",
        default.max_sideslip_speed
    );
    let (_, relax_only) = run(
        "scenes/tight_turn.toml",
        &["physics.friction_in_bias_pass=false"],
    );
    assert!(
        relax_only.sideslip_ratio < -0.005,
        "sideslip {:.5} s with friction in the relax pass only",
        relax_only.sideslip_ratio
    );
    assert!(default.rmse_position < relax_only.rmse_position / 5.0);
}

#[test]
fn compliant_tyres_share_the_lateral_force_in_proportion_to_the_load() {
    // Two rigid contacts on one axle leave the lateral split to the solver (measured: equal,
    // 0.50, at the old settings; 1.47 — a squeeze — with friction in the biased pass); tyres
    // of lateral stiffness ∝ N share it ∝ N, as the analytic model assumes.
    let (_, m) = run("scenes/tight_turn.toml", &[]);
    assert!(
        (m.lateral_force_share_right - m.normal_share_right).abs() < 0.05,
        "right wheel carries {:.3} of the lateral force and {:.3} of the load",
        m.lateral_force_share_right,
        m.normal_share_right
    );
    let (_, rigid) = run(
        "scenes/tight_turn.toml",
        &["physics.lateral_stiffness_per_load=0"],
    );
    assert!(
        (rigid.lateral_force_share_right - rigid.normal_share_right).abs() > 0.2,
        "rigid axle: {:.3} vs {:.3}",
        rigid.lateral_force_share_right,
        rigid.normal_share_right
    );
}

#[test]
fn sliding_friction_opposes_the_slip_in_combined_slip() {
    // Both wheels slide sideways and spin at once on μ = 0.15. Coulomb (maximum dissipation):
    // friction along −(slip velocity). Rapier's own sliding friction is tilted by the wheel's
    // anisotropic effective mass (measured 3.4° and 12.2° mean); applied by the simulator,
    // 0.16° and 0.21°.
    let (_, coulomb) = run("scenes/combined_slip.toml", &[]);
    let (_, rapier) = run(
        "scenes/combined_slip.toml",
        &["physics.coulomb_sliding=false"],
    );
    for i in 0..2 {
        assert!(
            coulomb.slip_time[i] > 7.0,
            "wheel {i} slid {:.2} s",
            coulomb.slip_time[i]
        );
        let ours = coulomb.friction_direction_error[i].to_degrees();
        assert!(ours < 1.0, "wheel {i}: {ours:.3}° off −(slip)");
    }
    let theirs = rapier.friction_direction_error[1].to_degrees();
    assert!(
        theirs > 5.0,
        "Rapier's sliding friction {theirs:.2}° off −(slip)"
    );
}

/// A 2 m circle at 1.5 m/s on μ = 0.15 asks for 1.125 m/s² of centripetal acceleration, more
/// than 80 % of what the wheels' friction circle gives (≈ 1.17 m/s²). The `traction` bounds
/// limit only the longitudinal force and change nothing (measured: 19.5 of 20 s slipping, as
/// with the limiter off); `ellipse` shapes the command inside the circle: the wheels slip only
/// in the first 0.4 s (the robot starts at the reference's 1.5 m/s), 1.9 % of the run, and the
/// robot stays within 0.83 m of the reference, which it trails at ≈ 1.26 m/s.
#[test]
fn the_friction_circle_limiter_keeps_a_too_fast_turn_from_slipping() {
    let run_with = |mode: &str| {
        let (status, m) = run(
            "scenes/traction_circle.toml",
            &[&format!("limiter.mode=\"{mode}\"")],
        );
        assert_eq!(status, Status::Completed, "{mode}");
        m
    };
    let (ellipse, traction) = (run_with("ellipse"), run_with("traction"));
    let share = |m: &twmr_sim::metrics::Metrics| m.slip_time[0].max(m.slip_time[1]) / m.duration;
    assert!(
        share(&ellipse) < 0.05 && share(&traction) > 0.5,
        "slipping: ellipse {:.1} %, traction {:.1} % of the run",
        100.0 * share(&ellipse),
        100.0 * share(&traction)
    );
    assert!(
        ellipse.max_position_error < 1.0
            && ellipse.max_position_error < traction.max_position_error,
        "max error: ellipse {:.3} m, traction {:.3} m",
        ellipse.max_position_error,
        traction.max_position_error
    );
}
