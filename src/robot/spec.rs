//! The scene's `[robot]` table: which URDF, which of its joints and links play which role, and
//! how its wheels and caster touch the ground.

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::param::{self, ParamError};

/// Which URDF, and which of its joints and links play which role.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotSpec {
    /// URDF path, relative to the scene file (resolved to absolute on load).
    pub urdf: PathBuf,
    /// The joint driving the right wheel (y = −a).
    pub wheel_right_joint: String,
    /// The joint driving the left wheel (y = +a).
    pub wheel_left_joint: String,
    /// The passive caster's link: a welded caster's (a ball, a skid), or any link of a swivel
    /// caster's chain (its wheel, its fork, a mount above its swivel: `super::caster_chain`).
    pub caster_link: String,
    /// Directories where `package://NAME/...` mesh paths are looked for (each either a package
    /// named NAME or a directory holding packages), relative to the scene file; then the
    /// `ROS_PACKAGE_PATH` environment variable.
    pub package_dirs: Vec<PathBuf>,
    /// Collision shape of the wheels in the physics.
    pub wheel_shape: WheelShape,
    /// Motor peak torque of both wheels (N·m); absent: the wheel joints' `<limit effort>`. Stock
    /// ROS URDFs often declare continuous wheel joints without a `<limit>`.
    pub motor_peak_torque: Option<f64>,
    /// Motor no-load speed of both wheels (rad/s); absent: the joints' `<limit velocity>`.
    pub motor_no_load_speed: Option<f64>,
    /// Caster friction of a welded caster: the caster–ground pair's μ is this factor times the
    /// surface μ. 0 by default, an ideal caster that resists no motion; a factor > 0 drags the
    /// welded ball over the ground (≈ 13.9 N at μ = 0.7), which then damps the yaw mode. A
    /// swivel caster simulated as one rolls on the surface's μ instead.
    pub caster_friction: f64,
    /// Viscous damping of a swivel caster's swivel c_s (N·m·s/rad): torque −c_s ψ̇. Absent: the
    /// swivel joint's URDF `<dynamics damping>`, else
    /// `super::caster::DEFAULT_SWIVEL_DAMPING`. Only for a swivel caster (`super::caster`).
    pub caster_swivel_damping: Option<f64>,
    /// Coulomb friction of a swivel caster's swivel (N·m). Absent: the swivel joint's URDF
    /// `<dynamics friction>`, else [`super::caster::DEFAULT_SWIVEL_FRICTION`].
    pub caster_swivel_friction: Option<f64>,
    /// Rolling-resistance coefficient c_rr of a swivel caster's wheel: a torque c_rr N r against
    /// its spin (N its load, r its radius), i.e. a drag c_rr N at the contact.
    pub caster_rolling_resistance: f64,
    /// Arguments of a xacro `urdf` (`NAME:=VALUE` on xacro's command line), e.g.
    /// `{ namespace = "" }`; left out of the serialised scene when empty.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub xacro_args: BTreeMap<String, String>,
}

impl Default for RobotSpec {
    fn default() -> Self {
        RobotSpec {
            urdf: PathBuf::from("../robots/twmr.urdf"),
            wheel_right_joint: "wheel_right_joint".into(),
            wheel_left_joint: "wheel_left_joint".into(),
            caster_link: "caster_link".into(),
            package_dirs: Vec::new(),
            wheel_shape: WheelShape::Ball,
            motor_peak_torque: None,
            motor_no_load_speed: None,
            caster_friction: 0.0,
            caster_swivel_damping: None,
            caster_swivel_friction: None,
            caster_rolling_resistance: super::caster::DEFAULT_ROLLING_RESISTANCE,
            xacro_args: BTreeMap::new(),
        }
    }
}

impl RobotSpec {
    /// Checks the values; keys relative to `[robot]`.
    pub fn validate(&self) -> Result<(), ParamError> {
        if let Some(t) = self.motor_peak_torque {
            param::positive("motor_peak_torque", t, "(N·m)")?;
        }
        if let Some(w) = self.motor_no_load_speed {
            param::positive("motor_no_load_speed", w, "(rad/s)")?;
        }
        param::non_negative("caster_friction", self.caster_friction, "(factor)")?;
        if let Some(name) = self
            .xacro_args
            .keys()
            .find(|k| !super::xacro::is_argument_name(k))
        {
            return Err(ParamError::new(
                "xacro_args",
                format!(
                    "got an argument named {name:?}, expected a name of letters, digits and '_' \
                     (not starting with a digit)"
                ),
            ));
        }
        if let Some(c) = self.caster_swivel_damping {
            param::non_negative("caster_swivel_damping", c, "(N·m·s/rad)")?;
        }
        if let Some(t) = self.caster_swivel_friction {
            param::non_negative("caster_swivel_friction", t, "(N·m)")?;
        }
        param::non_negative(
            "caster_rolling_resistance",
            self.caster_rolling_resistance,
            "(coefficient)",
        )?;
        if self.caster_rolling_resistance > 1.0 {
            return Err(ParamError::new(
                "caster_rolling_resistance",
                format!(
                    "got {}, expected a coefficient of at most 1 (0.005–0.02 for a hard caster \
                     wheel on a hard floor)",
                    param::shown(self.caster_rolling_resistance)
                ),
            ));
        }
        Ok(())
    }
}

/// Collision shape used for the wheels in Rapier.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WheelShape {
    /// A ball of the wheel radius: one contact point directly under the axle, rolls cleanly
    /// (Rapier's own vehicle example does this). The default.
    Ball,
    /// The URDF cylinder: touches flat ground along a segment (two contact points), which adds
    /// scrub torque when turning (measured: the robot creeps at zero torque, 0.23 m/s after 5 s).
    Cylinder,
}
