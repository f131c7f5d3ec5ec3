//! Swivel casters: the URDF reader finds a swivel chain and makes its fork and wheel bodies of
//! their own (and freezes what is not one, saying why); the physics keeps the caster trailing,
//! swings it round on reversing, and holds the swivel angle that rolls without side slip in a
//! steady turn. The measurements that docs/robots.md ("Swivel casters") quotes are printed
//! (`cargo test --release --test caster -- --nocapture`).

mod common;

use std::f64::consts::PI;
use std::path::Path;

use twmr_sim::measurement::Measurement;
use twmr_sim::physics::World;
use twmr_sim::robot::{RobotError, RobotModel};
use twmr_sim::scene::Scene;
use twmr_sim::sim::Simulation;

const SWIVEL_URDF: &str = "robots/twmr_swivel.urdf";
const SWIVEL_SCENE: &str = "scenes/examples/swivel_caster.toml";
/// `robots/twmr_swivel.urdf` as a scene under `scenes/` names it.
const SWIVEL_FROM_SCENES: &str = "robot.urdf=\"../robots/twmr_swivel.urdf\"";

const SWIVEL_JOINT: &str = r#"  <joint name="caster_swivel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="caster_link"/>
    <origin xyz="-0.195 0 -0.0035" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>"#;

const WHEEL_JOINT: &str = r#"  <joint name="caster_wheel_joint" type="continuous">
    <parent link="caster_link"/>
    <child link="caster_wheel_link"/>
    <origin xyz="-0.025 0 -0.035" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>"#;

/// `robots/twmr_swivel.urdf` with `from` replaced by `to` (which must be there).
fn swivel_urdf_with(edits: &[(&str, &str)]) -> String {
    let mut text = std::fs::read_to_string(SWIVEL_URDF).expect("the swivel URDF");
    for (from, to) in edits {
        assert!(text.contains(from), "{SWIVEL_URDF} has no `{from}`");
        text = text.replace(from, to);
    }
    text
}

/// The robot of the URDF `text` (written to a temporary file), as `scenes/circle.toml` with
/// `overrides` maps it.
fn load(text: &str, overrides: &[&str]) -> Result<RobotModel, RobotError> {
    let dir = common::temp_dir("caster");
    let path = dir.join("robot.urdf");
    std::fs::write(&path, text).unwrap();
    let mut all = vec![format!("robot.urdf={:?}", path.to_str().unwrap())];
    all.extend(overrides.iter().map(|o| o.to_string()));
    let scene = Scene::load(Path::new("scenes/circle.toml"), &all).expect("scene loads");
    RobotModel::load(&scene.robot, &scene.robot.urdf)
}

fn warnings_about(model: &RobotModel, joint: &str) -> Vec<String> {
    (model.warnings.iter())
        .filter(|w| w.contains(joint))
        .cloned()
        .collect()
}

#[test]
fn the_swivel_caster_is_two_bodies_more_with_the_balls_mass_and_contact() {
    let ball = common::robot(&common::scene("scenes/circle.toml", &[]));
    let swivel = common::robot(&common::scene(SWIVEL_SCENE, &[]));
    assert_eq!(ball.bodies.len(), 3, "chassis and two wheels");
    assert!(ball.caster.swivel.is_none());
    assert_eq!(
        swivel.bodies.len(),
        ball.bodies.len() + 2,
        "and a fork and a wheel"
    );
    assert!(swivel.warnings.is_empty(), "{:?}", swivel.warnings);

    let s = swivel.caster.swivel.as_ref().expect("a swivel caster");
    assert_eq!(s.swivel_joint, "caster_swivel_joint");
    assert_eq!(s.wheel_joint, "caster_wheel_joint");
    assert_eq!(swivel.bodies[s.fork_body].name, "caster_link");
    assert_eq!(swivel.bodies[s.wheel_body].name, "caster_wheel_link");
    assert_eq!(swivel.caster.link, "caster_wheel_link");
    assert!((s.trail() - 0.025).abs() < 1e-12, "trail {}", s.trail());
    assert!((s.wheel_radius - 0.025).abs() < 1e-12);
    assert!(s.swivel_axis_in_chassis.z > 1.0 - 1e-12, "signed up");
    // The defaults where neither the scene nor the URDF gives the losses.
    assert_eq!(s.swivel_damping, twmr_sim::robot::DEFAULT_SWIVEL_DAMPING);
    assert_eq!(s.swivel_friction, twmr_sim::robot::DEFAULT_SWIVEL_FRICTION);
    assert_eq!(
        s.rolling_resistance,
        twmr_sim::robot::DEFAULT_ROLLING_RESISTANCE
    );

    // The same robot to the statics: mass, centre of mass, contact point and loads.
    let near = |a: f64, b: f64| (a - b).abs() < 1e-9;
    assert!(near(swivel.mass(), ball.mass()), "{}", swivel.mass());
    assert!((swivel.com_in_chassis() - ball.com_in_chassis()).norm() < 1e-9);
    assert!(
        (swivel.caster.contact_in_chassis - ball.caster.contact_in_chassis).norm() < 1e-9,
        "contact {:?} vs the ball's {:?}",
        swivel.caster.contact_in_chassis,
        ball.caster.contact_in_chassis
    );
    let (a, b) = (
        swivel.static_normal_loads(9.81),
        ball.static_normal_loads(9.81),
    );
    assert!((0..3).all(|i| near(a[i], b[i])), "{a:?} vs {b:?}");
}

#[test]
fn the_chain_is_found_from_the_wheel_the_fork_or_a_mount_above_the_swivel() {
    let trail_of = |model: &RobotModel| model.caster.swivel.as_ref().map(|s| s.trail());
    let text = swivel_urdf_with(&[]);
    for link in ["caster_link", "caster_wheel_link"] {
        let model = load(&text, &[&format!("robot.caster_link={link:?}")]).unwrap();
        assert_eq!(trail_of(&model).map(|t| (t * 1e6).round()), Some(25_000.0));
        assert_eq!(model.bodies.len(), 5, "caster_link = {link}");
    }
    // A mount fixed under the chassis carries the swivel: named, it finds the chain below.
    let mounted = swivel_urdf_with(&[(
        SWIVEL_JOINT,
        r#"  <link name="caster_mount"/>
  <joint name="caster_mount_joint" type="fixed">
    <parent link="base_link"/><child link="caster_mount"/>
    <origin xyz="-0.195 0 -0.0035" rpy="0 0 0"/>
  </joint>
  <joint name="caster_swivel_joint" type="continuous">
    <parent link="caster_mount"/><child link="caster_link"/>
    <axis xyz="0 0 -1"/>
  </joint>"#,
    )]);
    let model = load(&mounted, &["robot.caster_link=\"caster_mount\""]).unwrap();
    let s = model.caster.swivel.as_ref().expect("found below the mount");
    assert!(
        s.swivel_axis_in_chassis.z > 0.999,
        "an axis down is signed up"
    );
    assert_eq!(model.bodies.len(), 5, "the mount is part of the chassis");
    assert!(model.warnings.is_empty(), "{:?}", model.warnings);
    // A fork made of the swivel's child and a link fixed to it that carries the wheel.
    let split = swivel_urdf_with(&[(
        WHEEL_JOINT,
        r#"  <link name="caster_fork"/>
  <joint name="caster_fork_joint" type="fixed">
    <parent link="caster_link"/><child link="caster_fork"/>
  </joint>
  <joint name="caster_wheel_joint" type="continuous">
    <parent link="caster_fork"/><child link="caster_wheel_link"/>
    <origin xyz="-0.025 0 -0.035" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
  </joint>"#,
    )]);
    for link in ["caster_fork", "caster_link", "caster_wheel_link"] {
        let model = load(&split, &[&format!("robot.caster_link={link:?}")]).unwrap();
        let s = model.caster.swivel.as_ref().expect("a swivel caster");
        assert_eq!(
            model.bodies[s.fork_body].links,
            ["caster_link", "caster_fork"]
        );
        assert!((s.trail() - 0.025).abs() < 1e-12, "caster_link = {link}");
        // Signed to roll towards the swivel axis whichever way the URDF's axle points.
        assert!(s.wheel_axis_in_fork.y > 0.999, "{:?}", s.wheel_axis_in_fork);
    }
}

#[test]
fn a_tilted_swivel_a_swivel_without_trail_or_a_lone_wheel_joint_is_frozen_with_a_warning() {
    let cases = [
        (
            "tilted",
            ("<axis xyz=\"0 0 1\"/>", "<axis xyz=\"0.5 0 1\"/>"),
            "26.6° from vertical",
        ),
        (
            "no trail",
            (
                "<origin xyz=\"-0.025 0 -0.035\" rpy=\"0 0 0\"/>",
                "<origin xyz=\"0 0 -0.035\" rpy=\"0 0 0\"/>",
            ),
            "0.0 mm from the axis",
        ),
        (
            "no swivel",
            (
                "<joint name=\"caster_swivel_joint\" type=\"continuous\">",
                "<joint name=\"caster_swivel_joint\" type=\"fixed\">",
            ),
            "only movable joint",
        ),
    ];
    for (case, edit, why) in cases {
        let model = load(&swivel_urdf_with(&[edit]), &[]).unwrap();
        assert!(model.caster.swivel.is_none(), "{case}");
        assert_eq!(model.bodies.len(), 3, "{case}: frozen into the chassis");
        let said = model.warnings.join("\n");
        assert!(
            said.contains("not simulated as a swivel caster") && said.contains(why),
            "{case}: {said}"
        );
        assert_eq!(
            warnings_about(&model, "`caster_wheel_joint` (Continuous)").len(),
            1,
            "{case}: {said}"
        );
    }
}

#[test]
fn the_losses_come_from_the_urdf_dynamics_unless_the_scene_sets_them() {
    let with_dynamics = swivel_urdf_with(&[
        (
            "<axis xyz=\"0 0 1\"/>",
            "<axis xyz=\"0 0 1\"/>\n    <dynamics damping=\"0.05\" friction=\"0.01\"/>",
        ),
        (
            "<axis xyz=\"0 1 0\"/>\n  </joint>\n</robot>",
            "<axis xyz=\"0 1 0\"/>\n    <dynamics damping=\"0.001\" friction=\"0.003\"/>\n  \
             </joint>\n</robot>",
        ),
    ]);
    let swivel = |model: RobotModel| model.caster.swivel.expect("a swivel caster");
    let s = swivel(load(&with_dynamics, &[]).unwrap());
    assert_eq!((s.swivel_damping, s.swivel_friction), (0.05, 0.01));
    assert_eq!((s.wheel_damping, s.wheel_friction), (0.001, 0.003));
    let s = swivel(
        load(
            &with_dynamics,
            &[
                "robot.caster_swivel_damping=0.003",
                "robot.caster_rolling_resistance=0.02",
            ],
        )
        .unwrap(),
    );
    assert_eq!((s.swivel_damping, s.swivel_friction), (0.003, 0.01));
    assert_eq!(s.rolling_resistance, 0.02);

    let negative = with_dynamics.replace("damping=\"0.05\"", "damping=\"-0.05\"");
    let e = load(&negative, &[]).unwrap_err().to_string();
    assert!(
        e.contains("joint `caster_swivel_joint`") && e.contains("<dynamics damping>"),
        "{e}"
    );
    for (key, value) in [
        ("caster_swivel_damping", "-1.0"),
        ("caster_swivel_friction", "nan"),
        ("caster_rolling_resistance", "1.5"),
    ] {
        let e = Scene::load(Path::new(SWIVEL_SCENE), &[format!("robot.{key}={value}")])
            .unwrap_err()
            .to_string();
        assert!(e.contains(&format!("robot.{key}")), "{key}: {e}");
    }
}

#[test]
fn the_default_robot_keeps_its_welded_ball() {
    let s = common::scene("scenes/circle.toml", &[]);
    let model = common::robot(&s);
    assert_eq!(model.bodies.len(), 3);
    assert!(model.caster.swivel.is_none() && model.warnings.is_empty());
    assert_eq!(model.caster.link, "caster_link");
    let mut world = common::world(&s, &model);
    world.step([0.0, 0.0]);
    let m = world.measure();
    assert!(m.caster_swivel_angle.is_nan(), "no swivel to measure");
    assert!(m.caster_normal_force > 19.0, "the ball carries its load");
    assert_eq!((m.caster_friction_long, m.caster_friction_lat), (0.0, 0.0));
}

#[test]
fn the_steady_swivel_angle_has_its_limits() {
    let model = common::robot(&common::scene(SWIVEL_SCENE, &[]));
    let angle = |u, omega| model.swivel_steady_angle(u, 0.0, omega);
    let (x_s, d): (f64, f64) = (-0.195, 0.025);
    assert_eq!(angle(0.5, 0.0), Some(0.0), "straight ahead: trailing");
    assert!(
        (angle(-0.5, 0.0).unwrap().abs() - PI).abs() < 1e-12,
        "reversing: round"
    );
    assert_eq!(angle(0.0, 0.0), None, "at rest");
    // Turning on the spot (ICR at Q): the wheel square to the line from Q, tilted by the trail.
    let on_the_spot = angle(0.0, 1.0).unwrap();
    assert!((on_the_spot - (-PI / 2.0 - (d / -x_s).asin())).abs() < 1e-12);
    // The tight turn: atan(ω x_s / u) − asin(ω d / |v_S|).
    let (u, omega): (f64, f64) = (1.5, 1.5);
    let expected = (omega * x_s / u).atan() - (omega * d / u.hypot(omega * x_s)).asin();
    assert!((angle(u, omega).unwrap() - expected).abs() < 1e-12);
    assert!(
        (expected.to_degrees() + 12.44).abs() < 0.01,
        "{}",
        expected.to_degrees()
    );
    // The ICR (−w/ω, u/ω) within the trail of the swivel axis: no angle rolls.
    assert_eq!(model.swivel_steady_angle(0.0, -x_s + 0.01, 1.0), None);
    assert!(model.swivel_steady_angle(0.0, -x_s + 0.03, 1.0).is_some());
    let ball = common::robot(&common::scene("scenes/circle.toml", &[]));
    assert_eq!(ball.swivel_steady_angle(1.0, 0.0, 0.1), None, "no swivel");
}

/// Steps `world` for `seconds` with each wheel's speed held at the (v, ω) of `command(t)` by
/// a proportional motor controller, τ = K (γ̇_target − γ̇), as a robot's motor drivers do;
/// every step's measurement.
fn drive(
    world: &mut World,
    model: &RobotModel,
    command: impl Fn(f64) -> (f64, f64),
    seconds: f64,
) -> Vec<Measurement> {
    const GAIN: f64 = 2.0; // N·m·s/rad: a 20 ms time constant on the robot's inertia
    let (r, a) = (model.wheel_radius(), model.half_track());
    let mut m = world.measure();
    let steps = (seconds / world.dt()).round() as usize;
    (0..steps)
        .map(|k| {
            let (v, omega) = command(k as f64 * world.dt());
            // u_R = v + a ω (the right wheel at y = −a), u_L = v − a ω.
            let target = [(v + a * omega) / r, (v - a * omega) / r];
            let torque =
                world.motor_torque([0, 1].map(|i| GAIN * (target[i] - m.wheels[i].spin_rate)));
            world.step(torque);
            m = world.measure();
            m
        })
        .collect()
}

/// What a reversal did to the caster.
#[derive(Debug)]
struct Reversal {
    /// ψ before, the steady angle of the arc it was on, and ψ after (rad).
    before: f64,
    steady_before: f64,
    after: f64,
    /// From |ψ| = 10° to 170° (s); NaN if it did not swing.
    swing: f64,
    /// Peak |lateral friction| on the caster from the reversal on (N).
    peak_lateral: f64,
    /// Peak friction utilisation |F_t| / N of the caster's contact from the reversal on.
    peak_utilisation: f64,
    /// The caster's load before and after (N).
    load_before: f64,
    load_after: f64,
    /// Heading (rad) and Q (m) at the end.
    theta: f64,
    q: [f64; 2],
}

/// Out of a gentle turn into reverse: forward at `speed` along an arc of curvature 0.1 /m
/// (R = 10 m, the paper's circle) for 2 s, braking along it at 1 m/s², then straight back at
/// `speed` for 3 s. The caster enters the reversal trailing at the arc's steady angle (−1.26°),
/// as a real caster enters it a little off straight; reversed straight from exactly 0, its
/// swivel friction holds it leading until something disturbs it.
fn reverse(urdf_override: &str, overrides: &[&str], speed: f64) -> Reversal {
    let mut all = vec![urdf_override];
    all.extend_from_slice(overrides);
    let s = common::scene("scenes/circle.toml", &all);
    let model = common::robot(&s);
    let mut world = common::world(&s, &model);
    let (curvature, turn_until) = (0.1, 2.0);
    let brake_until = turn_until + 2.0 * speed;
    let command = |t: f64| {
        let v = if t < turn_until {
            speed
        } else if t < brake_until {
            speed - (t - turn_until)
        } else {
            -speed
        };
        (v, if v > 0.0 { curvature * v } else { 0.0 })
    };
    let run = drive(&mut world, &model, command, brake_until + 3.0);
    let at = |t: f64| run[((t / world.dt()).round() as usize).min(run.len() - 1)];
    let psi = |m: &Measurement| m.caster_swivel_angle.abs();
    let started = run
        .iter()
        .find(|m| m.t > turn_until && psi(m) > 10f64.to_radians());
    let ended = run
        .iter()
        .find(|m| m.t > turn_until && psi(m) > 170f64.to_radians());
    let last = *run.last().unwrap();
    Reversal {
        before: at(turn_until).caster_swivel_angle,
        steady_before: model
            .swivel_steady_angle(speed, 0.0, curvature * speed)
            .unwrap_or(f64::NAN),
        after: last.caster_swivel_angle,
        swing: match (started, ended) {
            (Some(a), Some(b)) => b.t - a.t,
            _ => f64::NAN,
        },
        peak_lateral: (run.iter())
            .filter(|m| m.t > turn_until)
            .map(|m| m.caster_friction_lat.abs())
            .fold(0.0, f64::max),
        peak_utilisation: (run.iter())
            .filter(|m| m.t > turn_until && m.caster_normal_force > 1.0)
            .map(|m| m.caster_friction_long.hypot(m.caster_friction_lat) / m.caster_normal_force)
            .fold(0.0, f64::max),
        load_before: at(turn_until).caster_normal_force,
        load_after: last.caster_normal_force,
        theta: last.theta,
        q: [last.x, last.y],
    }
}

#[test]
fn reversing_swings_the_caster_round_and_pushes_the_chassis_sideways() {
    for speed in [0.25, 0.5, 1.0] {
        let ball = reverse("robot.urdf=\"../robots/twmr.urdf\"", &[], speed);
        assert!(
            ball.peak_lateral < 1e-9,
            "the ball is frictionless: {ball:?}"
        );
        let r = reverse(SWIVEL_FROM_SCENES, &[], speed);
        let off = (r.q[0] - ball.q[0]).hypot(r.q[1] - ball.q[1]);
        eprintln!(
            "reversing at {speed} m/s: swing {:.3} s, peak lateral force {:.2} N, caster load \
             {:.2} → {:.2} N; ends {:.2}° and {:.1} mm off the ball robot; {r:?}",
            r.swing,
            r.peak_lateral,
            r.load_before,
            r.load_after,
            (r.theta - ball.theta).to_degrees(),
            off * 1e3
        );
        // Trailing at the arc's steady angle, then trailing backward: turned round by π.
        assert!(
            (r.before - r.steady_before).abs() < 0.1f64.to_radians(),
            "{r:?}"
        );
        assert!((r.after.abs() - PI).abs() < 0.5f64.to_radians(), "{r:?}");
        assert!(r.swing > 0.0 && r.swing < 1.0, "{r:?}");
        // Swung round, the wheel touches 2d nearer the axle and the caster's 0.2 kg (centred
        // over the contact) moves 2d forward: moments about the axle,
        // N_c' (x_c − 2d) = N_c x_c − m_c g 2d.
        let (x_c, two_d, caster_weight) = (0.22, 0.05, 0.2 * 9.81);
        let expected = (r.load_before * x_c - caster_weight * two_d) / (x_c - two_d);
        assert!(
            (r.load_after - expected).abs() / expected < 0.01,
            "{r:?}: {expected:.2} N expected"
        );
        assert!(
            r.peak_lateral > 0.3 && r.peak_lateral < 0.2 * 0.7 * r.load_after,
            "{r:?}"
        );
    }
}

/// The caster wheel rolls on the surface's μ, from Rapier's pair friction on uniform ground and
/// from the contact hook's map on patches: its friction reaches the cone μ N_c and no further
/// when the swing needs more than μ = 0.05 gives, and the two grounds agree.
#[test]
fn the_caster_wheel_has_the_friction_of_the_surface_under_it() {
    let mu = 0.05;
    let uniform = format!("ground.mu={mu}");
    let patch = format!("ground.patches=[{{min = [-5.0, -5.0], max = [5.0, 5.0], mu = {mu}}}]");
    let runs = [uniform, patch].map(|ground| {
        let r = reverse(SWIVEL_FROM_SCENES, &[&ground], 0.5);
        eprintln!("on μ = {mu} ({ground}): {r:?}");
        assert!(
            r.peak_utilisation > 0.9 * mu && r.peak_utilisation < 1.02 * mu,
            "{ground}: |F_t|/N peaks at {}, μ = {mu}",
            r.peak_utilisation
        );
        assert!(
            (r.after.abs() - PI).abs() < 1f64.to_radians(),
            "{ground}: {r:?}"
        );
        r
    });
    let [a, b] = &runs;
    assert!(
        (a.peak_lateral - b.peak_lateral).abs() < 0.05 * a.peak_lateral,
        "uniform {a:?} vs patch {b:?}"
    );
}

#[test]
fn on_a_straight_line_the_caster_keeps_trailing() {
    let s = common::scene(SWIVEL_SCENE, &["initial.v=0.0", "initial.omega=0.0"]);
    let model = common::robot(&s);
    let mut world = common::world(&s, &model);
    let run = drive(&mut world, &model, |_| (0.5, 0.0), 3.0);
    let worst = (run.iter())
        .map(|m| m.caster_swivel_angle.abs())
        .fold(0.0, f64::max);
    eprintln!("straight: max |ψ| {:.4}°", worst.to_degrees());
    assert!(
        worst < 0.05f64.to_radians(),
        "max |ψ| {:.4}°",
        worst.to_degrees()
    );
    // The caster carries what the statics say (the contact is the ball's).
    let statics = model.static_normal_loads(s.physics.gravity)[2];
    let load = run.last().unwrap().caster_normal_force;
    assert!(
        (load - statics).abs() / statics < 0.01,
        "{load} N vs {statics} N"
    );
}

/// ψ − ψ_ss over a run from `from` s on: its mean, max |·|, half its peak-to-peak, and its
/// strongest spectral line (amplitude, rad; frequency, Hz) between 0.05 and 50 Hz.
struct SwivelError {
    mean: f64,
    worst: f64,
    flutter: f64,
    line: (f64, f64),
}

fn swivel_error(samples: &[(f64, f64, f64)], from: f64) -> SwivelError {
    let late: Vec<&(f64, f64, f64)> = samples.iter().filter(|s| s.0 >= from).collect();
    let e: Vec<f64> = late.iter().map(|s| s.1 - s.2).collect();
    let n = e.len() as f64;
    let mean = e.iter().sum::<f64>() / n;
    let worst = e.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let (lo, hi) = (e.iter()).fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(*v), hi.max(*v)));
    // The discrete Fourier transform of ψ − ψ_ss at 0.05 Hz steps: amplitude 2|X(f)|/n.
    let dt = late[1].0 - late[0].0;
    let line = (1..=1000)
        .map(|k| {
            let f = 0.05 * k as f64;
            let (re, im) = e.iter().enumerate().fold((0.0, 0.0), |(re, im), (i, v)| {
                let phase = std::f64::consts::TAU * f * i as f64 * dt;
                (re + (v - mean) * phase.cos(), im - (v - mean) * phase.sin())
            });
            (2.0 * re.hypot(im) / n, f)
        })
        .fold(
            (0.0, 0.0),
            |best, line| if line.0 > best.0 { line } else { best },
        );
    SwivelError {
        mean,
        worst,
        flutter: (hi - lo) / 2.0,
        line,
    }
}

/// Runs `file` closed loop with `overrides`: (t, ψ, ψ_ss of the measured motion) per step, and
/// the whole run's position RMSE and the RMSE from `from` s on (m).
fn circle_run(file: &str, overrides: &[&str], from: f64) -> (Vec<(f64, f64, f64)>, f64, f64) {
    let s = common::scene(file, overrides);
    let model = common::robot(&s);
    let mut sim = Simulation::new(&s, &model);
    let mut samples = Vec::new();
    let (mut all, mut late, mut n_late) = (0.0, 0.0, 0usize);
    while let Some(sample) = sim.step() {
        let m = sample.measurement;
        let ss = model
            .swivel_steady_angle(m.v, m.lateral, m.omega)
            .unwrap_or(f64::NAN);
        samples.push((m.t, m.caster_swivel_angle, ss));
        let (ex, ey) = sample.position_error();
        all += ex * ex + ey * ey;
        if m.t >= from {
            late += ex * ex + ey * ey;
            n_late += 1;
        }
    }
    let n = samples.len() as f64;
    (samples, (all / n).sqrt(), (late / n_late as f64).sqrt())
}

#[test]
fn in_a_steady_turn_the_swivel_holds_the_angle_that_rolls_without_side_slip() {
    // The tight turn, started on the path at the steady angle: it stays there.
    let (samples, rmse, _) = circle_run(SWIVEL_SCENE, &[], 1.0);
    let e = swivel_error(&samples, 1.0);
    let psi = samples.last().unwrap().1;
    let (_, ball_rmse, _) = circle_run("scenes/tight_turn.toml", &[], 1.0);
    eprintln!(
        "tight turn: ψ {:.3}°, ψ − ψ_ss mean {:.4}° max {:.4}°, flutter ±{:.4}° (line {:.5}° at \
         {:.2} Hz); RMSE {:.2} mm (ball {:.2} mm)",
        psi.to_degrees(),
        e.mean.to_degrees(),
        e.worst.to_degrees(),
        e.flutter.to_degrees(),
        e.line.0.to_degrees(),
        e.line.1,
        rmse * 1e3,
        ball_rmse * 1e3
    );
    assert!(
        (psi.to_degrees() + 12.44).abs() < 0.2,
        "ψ {}°",
        psi.to_degrees()
    );
    assert!(
        e.worst < 0.05f64.to_radians(),
        "max |ψ − ψ_ss| {}°",
        e.worst.to_degrees()
    );

    // The paper's circle from rest at its centre: the caster settles to the steady angle of
    // the 10 m circle (−1.26°) once the robot is on it, and does not flutter.
    let (samples, rmse, after) = circle_run("scenes/circle.toml", &[SWIVEL_FROM_SCENES], 40.0);
    let e = swivel_error(&samples, 40.0);
    let (_, ball_rmse, ball_after) = circle_run("scenes/circle.toml", &[], 40.0);
    eprintln!(
        "circle: ψ {:.3}°, ψ − ψ_ss mean {:.4}° max {:.4}°, flutter ±{:.4}° (line {:.5}° at \
         {:.2} Hz); RMSE {rmse:.4} m, from 40 s {:.2} mm (ball {ball_rmse:.4} m, {:.2} mm)",
        samples.last().unwrap().1.to_degrees(),
        e.mean.to_degrees(),
        e.worst.to_degrees(),
        e.flutter.to_degrees(),
        e.line.0.to_degrees(),
        e.line.1,
        after * 1e3,
        ball_after * 1e3
    );
    assert!(
        e.mean.abs() < 0.01f64.to_radians(),
        "mean ψ − ψ_ss {}°",
        e.mean.to_degrees()
    );
    assert!(
        e.worst < 0.1f64.to_radians(),
        "max |ψ − ψ_ss| {}°",
        e.worst.to_degrees()
    );
    // No flutter: no spectral line of ψ stands out above a hundredth of a degree.
    assert!(
        e.line.0 < 0.01f64.to_radians(),
        "a line of {}° at {} Hz",
        e.line.0.to_degrees(),
        e.line.1
    );
}
