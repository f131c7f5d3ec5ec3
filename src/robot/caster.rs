//! Swivel casters: a swivel joint about a (near) vertical axis carrying a caster-wheel joint
//! about a horizontal axle, the wheel's contact trailing the swivel axis, as on many stock ROS
//! robots. [`super::caster_chain`] finds one in the URDF from `robot.caster_link`; here is its
//! model (the fork and the caster wheel as bodies of their own, the trail, the losses), built
//! from the merged bodies, and the swivel angle at which it rolls without side slip.

use std::collections::HashMap;

use nalgebra::{Isometry3, Unit, Vector3};
use urdf_rs::Joint;

use super::error::UrdfProblem;
use super::links::wheel_size;
use super::{BodyModel, RobotModel, RobotSpec};

/// Largest angle of a swivel axis from vertical (deg).
pub const SWIVEL_TILT_LIMIT_DEG: f64 = 10.0;

/// Largest angle of a caster wheel's axle from the plane perpendicular to the swivel axis (deg).
pub const AXLE_TILT_LIMIT_DEG: f64 = 10.0;

/// Smallest trail (m): a wheel touching the ground on its swivel axis has no moment to align it.
pub const MIN_TRAIL: f64 = 1e-3;

/// Swivel damping where neither the scene nor the URDF's `<dynamics>` gives one (N·m·s/rad):
/// grease in a small caster's swivel bearing.
pub const DEFAULT_SWIVEL_DAMPING: f64 = 0.002;

/// Swivel friction where neither the scene nor the URDF's `<dynamics>` gives one (N·m): a
/// ball-bearing swivel ring, μ_b N r_b ≈ 0.005 × 20 N × 2 cm.
pub const DEFAULT_SWIVEL_FRICTION: f64 = 0.002;

/// Rolling-resistance coefficient of the caster wheel by default: a hard rubber or
/// polyurethane caster on a hard floor (0.005–0.02).
pub const DEFAULT_ROLLING_RESISTANCE: f64 = 0.01;

/// A swivel caster: the fork on its swivel joint, the caster wheel on its joint in the fork.
/// Positions and directions at the zero position of both joints.
#[derive(Debug, Clone)]
pub struct SwivelCasterModel {
    /// The swivel joint (URDF).
    pub swivel_joint: String,
    /// The caster wheel's joint (URDF).
    pub wheel_joint: String,
    /// The caster wheel's link.
    pub wheel_link: String,
    /// Index into [`RobotModel::bodies`] of the fork: the swivel joint's child and what is
    /// fixed to it.
    pub fork_body: usize,
    /// Index into [`RobotModel::bodies`] of the caster wheel.
    pub wheel_body: usize,
    /// The swivel axis in the chassis frame, signed up: the swivel angle ψ turns about it.
    pub swivel_axis_in_chassis: Unit<Vector3<f64>>,
    /// The same axis in the fork's frame.
    pub swivel_axis_in_fork: Unit<Vector3<f64>>,
    /// A point of the swivel axis (the swivel joint's origin), chassis frame (m).
    pub swivel_point_in_chassis: Vector3<f64>,
    /// The caster wheel's centre (its joint's origin) in the fork's frame (m).
    pub wheel_centre_in_fork: Vector3<f64>,
    /// The caster wheel's axle in the fork's frame, signed so that a positive spin rolls the
    /// wheel the way it trails (towards the swivel axis).
    pub wheel_axis_in_fork: Unit<Vector3<f64>>,
    /// The same axle in the wheel's own frame.
    pub wheel_axis_in_body: Unit<Vector3<f64>>,
    /// Caster wheel radius r (m), from its collision sphere or cylinder.
    pub wheel_radius: f64,
    /// Caster wheel width (m): its cylinder's length, 0 for a sphere.
    pub wheel_width: f64,
    /// From the swivel axis to the wheel's contact, perpendicular to the axis, chassis frame
    /// (m): its length is the trail d.
    pub trail_in_chassis: Vector3<f64>,
    /// Viscous damping of the swivel c_s (N·m·s/rad): torque −c_s ψ̇.
    pub swivel_damping: f64,
    /// Coulomb friction of the swivel (N·m).
    pub swivel_friction: f64,
    /// Viscous damping of the caster wheel's axle (N·m·s/rad), the URDF's `<dynamics damping>`.
    pub wheel_damping: f64,
    /// Coulomb friction of the caster wheel's axle (N·m), the URDF's `<dynamics friction>`.
    pub wheel_friction: f64,
    /// Rolling-resistance coefficient c_rr: a torque c_rr N r against the wheel's spin.
    pub rolling_resistance: f64,
}

impl SwivelCasterModel {
    /// The trail d (m).
    pub fn trail(&self) -> f64 {
        self.trail_in_chassis.norm()
    }
}

impl RobotModel {
    /// The swivel angle ψ (rad, about the swivel axis, up; 0 at the URDF's zero position) at
    /// which the swivel caster rolls without side slip while the chassis moves at (u, w) (m/s,
    /// of Q: forward, left) and yaws at ω (rad/s); `None` without a swivel caster, at rest, or
    /// where no angle rolls (the instantaneous centre of rotation within the trail of the
    /// swivel axis, where the caster goes on turning).
    ///
    /// With S the swivel point relative to Q in the (forward, left) frame, its velocity is
    /// v_S = (u − ω S_y, w + ω S_x), of direction φ. A wheel trailing at heading β touches at
    /// C = S − d (cos β, sin β) and rolls without side slip where v_C = v_S + ω ẑ × (C − S) is
    /// along its heading: |v_S| sin(φ − β) = ω d, so
    ///
    /// ```text
    /// β = φ − asin(ω d / |v_S|)
    /// ```
    ///
    /// (the other root, β + π + 2 asin(…), leads the axis and is unstable); ψ = β − β₀, with β₀
    /// the heading of the trailing wheel at ψ = 0. Straight ahead (ω = 0) the wheel trails
    /// behind S (β = φ); for a swivel at x_s on the centre line, tan φ = ω x_s / u.
    pub fn swivel_steady_angle(&self, u: f64, w: f64, omega: f64) -> Option<f64> {
        let swivel = self.caster.swivel.as_ref()?;
        let forward = self.forward_in_chassis.into_inner();
        let left = Vector3::z().cross(&forward);
        let s = swivel.swivel_point_in_chassis - self.q_in_chassis;
        let (s_x, s_y) = (s.dot(&forward), s.dot(&left));
        let v_s = (u - omega * s_y, w + omega * s_x);
        let speed = v_s.0.hypot(v_s.1);
        let sine = omega * swivel.trail() / speed;
        if !(speed > 1e-9 && sine.abs() < 1.0) {
            return None;
        }
        let trailing = -swivel.trail_in_chassis;
        let beta_0 = trailing.dot(&left).atan2(trailing.dot(&forward));
        let beta = v_s.1.atan2(v_s.0) - sine.asin();
        Some(wrap_angle(beta - beta_0))
    }
}

/// `angle` wrapped to (−π, π] (rad).
pub fn wrap_angle(angle: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let wrapped = angle - two_pi * (angle / two_pi).round();
    if wrapped <= -std::f64::consts::PI {
        wrapped + two_pi
    } else {
        wrapped
    }
}

/// The lowest point of a wheel of `radius` centred at the origin of `wheel_frame` on `axle`
/// (chassis level: down is −z), and from the swivel axis (through `swivel_frame`'s origin,
/// along `up`) to it, perpendicular to the axis.
pub(super) fn trail_vector(
    swivel_frame: &Isometry3<f64>,
    up: &Vector3<f64>,
    wheel_frame: &Isometry3<f64>,
    axle: &Vector3<f64>,
    radius: f64,
) -> Vector3<f64> {
    let contact = contact_point(wheel_frame.translation.vector, axle, radius);
    let from_axis = contact - swivel_frame.translation.vector;
    from_axis - up * from_axis.dot(up)
}

/// The lowest point of a wheel of `radius` at `centre` turning about `axle`: the radial
/// direction nearest to down (−z).
fn contact_point(centre: Vector3<f64>, axle: &Vector3<f64>, radius: f64) -> Vector3<f64> {
    let down = -Vector3::z();
    let radial = down - axle * down.dot(axle);
    centre + radial.normalize() * radius
}

/// Where the scene's keys, the URDF's `<dynamics>` and the defaults meet: a value the scene
/// gives wins, else the joint's `<dynamics>` (a missing attribute is 0, as URDF has it), else
/// `default`. Checked finite and ≥ 0.
fn joint_loss(
    scene: Option<f64>,
    joint: &Joint,
    what: &'static str,
    of: fn(&urdf_rs::Dynamics) -> f64,
    default: f64,
) -> Result<f64, UrdfProblem> {
    if let Some(v) = scene {
        return Ok(v);
    }
    let Some(dynamics) = &joint.dynamics else {
        return Ok(default);
    };
    let v = of(dynamics);
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(UrdfProblem::Unphysical {
            element: format!("joint `{}`", joint.name),
            what,
            value: v.to_string(),
            expected: "a finite value ≥ 0",
        })
    }
}

/// The swivel caster's model from the merged bodies, and its wheel's contact point in the
/// chassis frame at the zero position; `joint_bodies` maps the joints that start bodies to
/// their bodies.
pub(super) fn swivel_model(
    swivel: &Joint,
    wheel: &Joint,
    bodies: &[BodyModel],
    joint_bodies: &HashMap<&str, usize>,
    spec: &RobotSpec,
) -> Result<(SwivelCasterModel, Vector3<f64>), UrdfProblem> {
    let body_of = |j: &Joint| {
        joint_bodies
            .get(j.name.as_str())
            .copied()
            .ok_or_else(|| UrdfProblem::CasterNotConnected(j.child.link.clone()))
    };
    let (fork_body, wheel_body) = (body_of(swivel)?, body_of(wheel)?);
    let fork = &bodies[fork_body];
    let wheel_model = &bodies[wheel_body];
    // Checked finite and non-zero by `find_chain`.
    let swivel_axis = fork.pose_in_chassis.rotation * Vector3::from(swivel.axis.xyz.0).normalize();
    let sign = swivel_axis.z.signum();
    let swivel_axis_in_fork = Vector3::from(swivel.axis.xyz.0).normalize() * sign;
    let swivel_axis_in_chassis = swivel_axis * sign;
    let axle_in_body = Vector3::from(wheel.axis.xyz.0).normalize();
    let axle_in_chassis = wheel_model.pose_in_chassis.rotation * axle_in_body;
    let (radius, width) = wheel_size(wheel_model, &axle_in_body)
        .ok_or_else(|| UrdfProblem::NoWheelShape(wheel.child.link.clone()))?;
    let trail_in_chassis = trail_vector(
        &fork.pose_in_chassis,
        &swivel_axis_in_chassis,
        &wheel_model.pose_in_chassis,
        &axle_in_chassis,
        radius,
    );
    // Positive spin rolls the wheel along its trailing heading −t: (a × up)·(−t) > 0.
    let roll_sign = if axle_in_chassis
        .cross(&swivel_axis_in_chassis)
        .dot(&trail_in_chassis)
        <= 0.0
    {
        1.0
    } else {
        -1.0
    };
    let fork_inverse = fork.pose_in_chassis.inverse();
    let contact = contact_point(
        wheel_model.pose_in_chassis.translation.vector,
        &axle_in_chassis,
        radius,
    );
    let model = SwivelCasterModel {
        swivel_joint: swivel.name.clone(),
        wheel_joint: wheel.name.clone(),
        wheel_link: wheel.child.link.clone(),
        fork_body,
        wheel_body,
        swivel_axis_in_chassis: Unit::new_normalize(swivel_axis_in_chassis),
        swivel_axis_in_fork: Unit::new_normalize(swivel_axis_in_fork),
        swivel_point_in_chassis: fork.pose_in_chassis.translation.vector,
        wheel_centre_in_fork: (fork_inverse * wheel_model.pose_in_chassis)
            .translation
            .vector,
        wheel_axis_in_fork: Unit::new_normalize(
            fork_inverse.rotation * axle_in_chassis * roll_sign,
        ),
        wheel_axis_in_body: Unit::new_normalize(axle_in_body * roll_sign),
        wheel_radius: radius,
        wheel_width: width,
        trail_in_chassis,
        swivel_damping: joint_loss(
            spec.caster_swivel_damping,
            swivel,
            "<dynamics damping>",
            |d| d.damping,
            DEFAULT_SWIVEL_DAMPING,
        )?,
        swivel_friction: joint_loss(
            spec.caster_swivel_friction,
            swivel,
            "<dynamics friction>",
            |d| d.friction,
            DEFAULT_SWIVEL_FRICTION,
        )?,
        wheel_damping: joint_loss(None, wheel, "<dynamics damping>", |d| d.damping, 0.0)?,
        wheel_friction: joint_loss(None, wheel, "<dynamics friction>", |d| d.friction, 0.0)?,
        rolling_resistance: spec.caster_rolling_resistance,
    };
    Ok((model, contact))
}
