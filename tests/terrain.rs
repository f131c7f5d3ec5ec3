//! Driving on a relief (ramps, humps, a height map): the closed forms of a ramp section and a
//! crest, and the plane built as geometry against the plane of today (gravity turned).

mod common;

use common::simulate;
use twmr_sim::law::Action;
use twmr_sim::sample::{Sample, Status};
use twmr_sim::sim::Simulation;

const RAMP_CLIMB: &str = "scenes/terrain/ramp_climb.toml";
const RAMP_HOLD: &str = "scenes/terrain/ramp_hold.toml";
const HUMP: &str = "scenes/terrain/hump.toml";

/// Every sample of a run of `file` with `overrides`, and how it ended.
fn samples(file: &str, overrides: &[&str]) -> (Vec<Sample>, Status) {
    let scene = common::scene(file, overrides);
    let model = common::robot(&scene);
    let mut sim = Simulation::new(&scene, &model);
    let mut out = Vec::new();
    while let Some(s) = sim.step() {
        out.push(s);
    }
    (out, sim.status().cloned().expect("the run ended"))
}

/// The wheels' share s₀ of the weight and h/L, as tests/slopes.rs takes them.
fn statics(file: &str) -> (f64, f64) {
    let loads = common::robot(&common::scene(file, &[])).load_model(9.81);
    let [right, left, caster] = loads.static_loads;
    (
        (right + left) / (right + left + caster),
        loads.com_height / -loads.caster_x,
    )
}

/// A ramp section of grade `angle` (degrees) from x = 0 to 8 m, climbed from x = −0.3 m on
/// ground of friction `mu` (no patch).
fn ramp(angle: f64, mu: f64) -> [String; 6] {
    [
        "ground.patches=[]".into(),
        format!("ground.ramps=[{{ foot = 0.0, length = 8.0, grade_deg = {angle} }}]"),
        format!("ground.mu={mu}"),
        "initial.x=-0.3".into(),
        "trajectory.start=[-0.3, 0.0]".into(),
        "duration=8.0".into(),
    ]
}

fn refs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

/// Climbing a ramp section head-on, the wheels hold while μ (N_R + N_L) ≥ m g sin α, with
/// N_R + N_L = m g (s₀ cos α − (h/L) sin α) as on the uniform slope (tests/slopes.rs): the
/// climb limit tan α* = μ s₀ / (1 + μ h/L). Half a degree below it the robot keeps up, half a
/// degree above its wheels spin for good and it falls behind.
#[test]
fn the_climb_limit_of_a_ramp_section_is_the_closed_form_within_half_a_degree() {
    let (share, lever) = statics(RAMP_CLIMB);
    for mu in [0.3, 0.7] {
        let limit = (mu * share / (1.0 + mu * lever)).atan().to_degrees();
        let climb = |angle: f64| {
            let (status, m) = simulate(RAMP_CLIMB, &refs(&ramp(angle, mu)));
            assert_eq!(status, Status::Completed, "μ = {mu}, {angle:.2}°");
            m
        };
        let below = climb(limit - 0.5);
        let above = climb(limit + 0.5);
        assert!(
            below.slip_time[0] < 3.0 && below.final_position_error < 0.5,
            "μ = {mu}, {:.2}° (limit {limit:.2}°): slipped {:.2?} s, {:.3} m behind",
            limit - 0.5,
            below.slip_time,
            below.final_position_error
        );
        assert!(
            above.slip_time[0] > 5.0 && above.final_position_error > 1.0,
            "μ = {mu}, {:.2}° (limit {limit:.2}°): slipped {:.2?} s, {:.3} m behind",
            limit + 0.5,
            above.slip_time,
            above.final_position_error
        );
    }
}

/// (t, distance along the ramp's surface, speed along it) of a run.
fn along_the_ramp(samples: &[Sample], alpha: f64) -> Vec<(f64, f64, f64)> {
    (samples.iter())
        .map(|s| (s.t, s.measurement.x / alpha.cos(), s.measurement.v))
        .collect()
}

fn at(trace: &[(f64, f64, f64)], t: f64) -> (f64, f64) {
    let p = trace.iter().find(|p| p.0 >= t).expect("the run lasts");
    (p.1, p.2)
}

/// Standing on a 10° ramp section with every contact as grippy as the ground, the robot stays
/// iff μ ≥ tan α, and below slides down it like a block at g (sin α − μ cos α); with the
/// caster frictionless its wheels alone hold it iff μ ≥ tan α / (s₀ − (h/L) tan α).
#[test]
fn on_a_ramp_section_the_robot_holds_iff_mu_exceeds_tan_alpha_else_slides_like_a_block() {
    let alpha = 10f64.to_radians();
    let tan = alpha.tan();
    let (held, status) = samples(RAMP_HOLD, &[&format!("ground.mu={}", 1.08 * tan)]);
    assert_eq!(status, Status::Completed);
    let held = along_the_ramp(&held, alpha);
    let moved = at(&held, 4.0).0 - at(&held, 1.0).0;
    assert!(
        moved.abs() < 1e-3,
        "held at μ = 1.08 tan α: moved {moved:.6} m"
    );
    for mu in [0.8 * tan, 0.55 * tan] {
        let (slid, _) = samples(RAMP_HOLD, &[&format!("ground.mu={mu}")]);
        let slid = along_the_ramp(&slid, alpha);
        // Within the ramp: at 0.77 m/s² it reaches the foot, 2 m down, at 2.3 s.
        let accel = at(&slid, 1.5).1 - at(&slid, 0.5).1;
        let block = -9.81 * (alpha.sin() - mu * alpha.cos());
        assert!(
            ((accel - block) / block).abs() < 0.01,
            "μ = {mu:.3}: slides at {accel:.5} m/s², the block at {block:.5}"
        );
    }
    let (share, lever) = statics(RAMP_HOLD);
    let mu_star = tan / (share - lever * tan);
    let wheels_only = |mu: f64| {
        simulate(
            RAMP_HOLD,
            &["robot.caster_friction=0.0", &format!("ground.mu={mu}")],
        )
        .1
    };
    let grips = wheels_only(1.2 * mu_star);
    assert!(
        grips.slip_time == [0.0, 0.0] && grips.final_position_error < 5e-3,
        "μ = 1.2 μ*: slipped {:?} s, {:.4} m off",
        grips.slip_time,
        grips.final_position_error
    );
    let slides = wheels_only(0.8 * mu_star);
    assert!(
        slides.slip_time[0] > 3.0 && slides.final_position_error > 0.5,
        "μ = 0.8 μ*: slipped {:?} s, {:.3} m off",
        slides.slip_time,
        slides.final_position_error
    );
}

/// Over the crest of a smooth hump (radius of curvature ρ) at speed v, the robot's centre of
/// mass follows the crest's circle: each wheel carries its share of m (g − v²/ρ). A hump 2.4 m
/// long and 14.6 cm high (ρ = 2.0 m) at 1.5 m/s: 11.5 % off the static loads. The contact on
/// a grid of triangles jumps where a wheel crosses an edge (a step without load, one with
/// twice it), so the load is the mean over the wheels' passage within 5 cm of the crest.
#[test]
fn over_a_crest_each_wheel_carries_its_share_of_m_g_less_v_squared_over_rho() {
    let (length, height, speed) = (2.4, 0.146, 1.5);
    let rho = length * length / (2.0 * std::f64::consts::PI.powi(2) * height);
    let overrides = [
        format!("ground.humps=[{{ at = 1.5, length = {length}, height = {height} }}]"),
        format!("trajectory.speed={speed}"),
        format!("initial.v={speed}"),
    ];
    let (run, status) = samples(HUMP, &refs(&overrides));
    assert_eq!(status, Status::Completed);
    let scene = common::scene(HUMP, &[]);
    let statics = common::robot(&scene).load_model(9.81).static_loads;
    let crest: Vec<&Sample> = (run.iter())
        .filter(|s| (s.measurement.x - 1.5).abs() < 0.05)
        .collect();
    assert!(crest.len() > 50, "{} samples over the crest", crest.len());
    let v = crest.iter().map(|s| s.measurement.v).sum::<f64>() / crest.len() as f64;
    let relief = 1.0 - v * v / (9.81 * rho);
    for (i, static_load) in statics.iter().take(2).enumerate() {
        let mean = (crest.iter())
            .map(|s| s.measurement.wheels[i].normal_force)
            .sum::<f64>()
            / crest.len() as f64;
        let expected = static_load * relief;
        assert!(
            (mean / expected - 1.0).abs() < 0.03,
            "wheel {i}: {mean:.2} N over the crest, its share of m (g − v²/ρ) {expected:.2} N \
             (static {static_load:.2} N, v = {v:.3} m/s)"
        );
    }
}

/// The longest time (s) any wheel is off the ground in a run.
fn longest_flight(run: &[Sample], dt: f64) -> f64 {
    let mut longest: f64 = 0.0;
    let mut flight = [0.0; 2];
    for s in run {
        for (i, w) in s.measurement.wheels.iter().enumerate() {
            flight[i] = if w.in_contact { 0.0 } else { flight[i] + dt };
            longest = longest.max(flight[i]);
        }
    }
    longest
}

/// A wheel leaves a crest of radius ρ where its centre, on a circle of radius ρ + R, needs
/// more than g to follow it: v² > g (ρ + R). Over a short hump (0.3 m, 4.6 cm high, ρ = 0.10 m;
/// √(g (ρ + R)) = 1.27 m/s for R = 6.35 cm) at 1.8 m/s the wheels fly, at 0.6 m/s they stay
/// on it.
#[test]
fn the_wheels_leave_a_crest_only_above_the_speed_of_its_radius() {
    let run_at = |speed: f64| {
        let overrides = [
            "ground.humps=[{ at = 1.0, length = 0.3, height = 0.0456 }]".into(),
            format!("trajectory.speed={speed}"),
            format!("initial.v={speed}"),
            "physics.lift_off_time=1.0".into(),
            // A finer grid: at 2 cm the crest's edges turn by cell / ρ = 11° each, and a
            // wheel hops over them.
            "ground.cell_size=0.005".into(),
            "ground.half_size=4.0".into(),
            "duration=3.0".into(),
        ];
        let (run, _) = samples(HUMP, &refs(&overrides));
        longest_flight(&run, 1e-3)
    };
    let slow = run_at(0.6);
    let fast = run_at(1.8);
    println!("longest flights: {slow:.3} s at 0.6 m/s, {fast:.3} s at 1.8 m/s");
    assert!(slow < 0.005, "at 0.6 m/s a wheel was off for {slow:.3} s");
    assert!(fast > 0.02, "at 1.8 m/s the longest flight was {fast:.3} s");
}

/// The largest distance (m) between the paths of two runs, sample by sample.
fn largest_gap(a: &[(f64, f64)], b: &[(f64, f64)]) -> f64 {
    assert_eq!(a.len(), b.len(), "runs of the same length");
    (a.iter().zip(b))
        .map(|(p, q)| (p.0 - q.0).hypot(p.1 - q.1))
        .fold(0.0, f64::max)
}

/// A run of `file` with its wheels' motors off (no torque: they roll free).
fn rolling_free(file: &str, overrides: &[&str]) -> Vec<Sample> {
    let scene = common::scene(file, overrides);
    let model = common::robot(&scene);
    let mut sim = Simulation::new(&scene, &model);
    let mut out = Vec::new();
    sim.set_action(Action::Torque([0.0, 0.0]));
    while let Some(s) = sim.step() {
        out.push(s);
    }
    out
}

/// A ramp over the whole ground is the uniform slope as geometry, which today's slope is as
/// turned gravity: the same robot rolling down it with its motors off (2 s, 3 m) follows the
/// same path along the slope, measured on the ramp as its horizontal distance / cos α.
#[test]
fn a_ramp_over_the_whole_ground_is_the_uniform_slope_in_gravity() {
    let alpha = 10f64.to_radians();
    let free = "robot.caster_friction=0.0";
    let slope = rolling_free("scenes/slope_hold.toml", &[free, "duration=2.0"]);
    let ramp = rolling_free(
        RAMP_HOLD,
        &[
            free,
            "duration=2.0",
            "ground.ramps=[{ foot = -8.0, length = 16.0, grade_deg = 10.0 }]",
            "initial.x=0.0",
            "trajectory.start=[0.0, 0.0]",
        ],
    );
    let on_slope: Vec<(f64, f64)> = (slope.iter())
        .map(|s| (s.measurement.x, s.measurement.y))
        .collect();
    let on_ramp: Vec<(f64, f64)> = (ramp.iter())
        .map(|s| (s.measurement.x / alpha.cos(), s.measurement.y))
        .collect();
    let gap = largest_gap(&on_slope, &on_ramp);
    let slid = on_slope.last().unwrap().0 - on_slope[0].0;
    println!("ramp vs slope: {gap:.3e} m apart at most, slid {slid:.3} m");
    assert!(slid < -3.0, "rolled {slid:.3} m");
    // measured 1.9e-4 m (2026-12): the contacts of a ball on a height field's triangles (two
    // manifolds where it sits on an edge) are not a ball's on a box, and f32 rounds
    // differently in a turned frame; the same run twice is bit-identical.
    assert!(gap < 1e-3, "{gap:.3e} m apart");
}

/// A height map of zeros is flat ground: `scenes/circle.toml` on it (the rough-ground map at
/// height_scale 0) runs as on the plane.
#[test]
fn a_flat_height_map_is_the_plane() {
    let path = |s: &[Sample]| -> Vec<(f64, f64)> {
        s.iter()
            .map(|s| (s.measurement.x, s.measurement.y))
            .collect()
    };
    let (plane, _) = samples("scenes/circle.toml", &["duration=5.0"]);
    let (map, _) = samples(
        "scenes/circle.toml",
        &[
            "duration=5.0",
            "ground.half_size=10.0",
            "ground.height_map={ file = \"terrain/rough_ground.png\", resolution = 0.05, height_scale = 0.0 }",
        ],
    );
    let gap = largest_gap(&path(&plane), &path(&map));
    println!("flat map vs plane: {gap:.3e} m apart at most");
    // measured 1.3e-4 m over the 7.5 m driven (2026-12), the height field's contacts against
    // the box's (see the ramp over the whole ground above).
    assert!(gap < 5e-4, "{gap:.3e} m apart");
}

/// The analytic twin on the terrain: its wheels' loads from the normal and curvature of the
/// ground under each contact, against the contacts' on a 10° ramp (in 10 cm bins while on the
/// ramp, clear of its foot and top) and over a crest (the mean within 5 cm of it), and how far
/// along the ramp its path strays from the physics' (it is fed the same torques, open loop).
#[test]
fn the_twin_follows_the_ramp_and_the_crest() {
    let mut on_ramp = ramp(10.0, 0.7).to_vec();
    on_ramp.push("analytic.enabled=true".into());
    on_ramp.push("duration=6.0".into());
    let (run, _) = samples(RAMP_CLIMB, &refs(&on_ramp));
    // Bins of 10 cm: the contacts' force is not smooth step by step on a grid (a step at 0 N
    // where a wheel crosses a triangle edge).
    let mut worst: f64 = 0.0;
    for bin in 0..15 {
        let lo = 0.5 + 0.1 * bin as f64;
        let here: Vec<&Sample> = (run.iter())
            .filter(|s| (lo..lo + 0.1).contains(&s.measurement.x))
            .collect();
        // The two wheels' sum: the open-loop twin weaves (below), which moves load between
        // them.
        let sum = |f: &dyn Fn(&Sample) -> f64| here.iter().map(|s| f(s)).sum::<f64>();
        let twin = sum(&|s| {
            let n = s.analytic.as_ref().expect("the twin runs").twin_normal;
            n[0] + n[1]
        });
        let measured = sum(&|s| s.measurement.wheels.iter().map(|w| w.normal_force).sum());
        worst = worst.max((twin / measured - 1.0).abs());
    }
    let last = run.iter().find(|s| s.t >= 4.0).unwrap();
    let twin = last.analytic.as_ref().unwrap();
    // Along the ramp; sideways the open-loop twin weaves (it is not steered, and climbing with
    // its centre of mass behind the axle its yaw is unstable: 0.15 m after 6 s, from the
    // physics' torques of a robot steered on a grid), so after 4 s, 2 m up the ramp.
    let strayed = (twin.twin.x - last.measurement.x).abs();
    println!(
        "ramp: twin loads {:.2} % off at worst, {strayed:.4} m apart",
        100.0 * worst
    );
    assert!(
        worst < 0.03,
        "the twin's loads {:.2} % off on the ramp",
        100.0 * worst
    );
    assert!(
        strayed < 0.05,
        "the twin {strayed:.4} m from the robot after 6 s"
    );

    let (length, height, speed) = (2.4, 0.146, 1.5);
    let overrides = [
        format!("ground.humps=[{{ at = 1.5, length = {length}, height = {height} }}]"),
        format!("trajectory.speed={speed}"),
        format!("initial.v={speed}"),
    ];
    let (run, _) = samples(HUMP, &refs(&overrides));
    // Each over the crest where it is: the twin a little behind the robot.
    let over_crest = |x: fn(&Sample) -> f64, f: &dyn Fn(&Sample) -> f64| {
        let crest: Vec<f64> = (run.iter())
            .filter(|s| (x(s) - 1.5).abs() < 0.05)
            .map(f)
            .collect();
        crest.iter().sum::<f64>() / crest.len() as f64
    };
    let twin = over_crest(|s| s.analytic.as_ref().unwrap().twin.x, &|s| {
        let n = s.analytic.as_ref().unwrap().twin_normal;
        n[0] + n[1]
    });
    let measured = over_crest(|s| s.measurement.x, &|s| {
        s.measurement.wheels.iter().map(|w| w.normal_force).sum()
    });
    println!("crest: wheels' sum twin {twin:.2} N, contacts {measured:.2} N");
    assert!(
        // measured 0.2 % (2026-12); with the crest's curvature under Q for the caster too,
        // 7 % under.
        (twin / measured - 1.0).abs() < 0.03,
        "the twin's wheels carry {twin:.2} N over the crest, the contacts' {measured:.2} N"
    );
}

/// Where the analytic models' smooth-ground assumption breaks (a kerb), the comparison says
/// so; on a hump it does not.
#[test]
fn the_comparison_names_the_steps_the_analytic_models_do_not_hold_over() {
    let kerb = common::scene("scenes/terrain/kerb.toml", &["duration=0.1"]);
    let (report, _dir) = common::run_with_outputs(&kerb, Default::default());
    let (comparison, _) = report.comparison.expect("the analytic models run");
    assert_eq!(comparison.assumptions_broken.len(), 1);
    assert!(comparison.assumptions_broken[0].starts_with("ground.steps[0]: a 0.02 m step"));
    let hump = common::scene(HUMP, &["duration=0.1"]);
    let (report, _dir) = common::run_with_outputs(&hump, Default::default());
    assert!(report.comparison.unwrap().0.assumptions_broken.is_empty());
}

/// A height map counts in a run's fingerprint by what it holds: the same samples from another
/// folder give the same fingerprint (a sweep resumes), other samples another (it reruns).
#[test]
fn a_height_map_counts_in_the_fingerprint_by_its_samples() {
    let dir = common::temp_dir("height_map");
    let urdf = std::fs::canonicalize("robots/twmr.urdf").unwrap();
    let scene_in = |folder: &str, samples: &str| {
        let folder = dir.path().join(folder);
        std::fs::create_dir_all(&folder).unwrap();
        std::fs::write(folder.join("map.csv"), samples).unwrap();
        let file = folder.join("scene.toml");
        std::fs::write(
            &file,
            format!(
                "duration = 1.0\n[trajectory]\ntype = \"circle\"\ncenter = [0.0, 0.0]\nradius = 1.0\nomega = 0.1\n\
                 [robot]\nurdf = {:?}\n[ground]\nhalf_size = 2.0\n\
                 height_map = {{ file = \"map.csv\", resolution = 0.5 }}\n",
                urdf.display().to_string()
            ),
        )
        .unwrap();
        twmr_sim::scene::Scene::load(&file, &[]).expect("scene loads")
    };
    let fingerprint = |scene: &twmr_sim::scene::Scene| {
        twmr_sim::experiment::fingerprint::run_fingerprint(scene, &Ok("robot".into()))
    };
    let a = fingerprint(&scene_in("a", "0, 0.01\n0.02, 0\n"));
    let same = fingerprint(&scene_in("b", "0, 0.01\n0.02, 0\n"));
    let other = fingerprint(&scene_in("c", "0, 0.01\n0.03, 0\n"));
    assert_eq!(a, same, "the same samples in another folder");
    assert_ne!(a, other, "other samples");
}
