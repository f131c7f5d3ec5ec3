//! A ROS 2 bag of the run: an MCAP file (profile `ros2`, CDR messages with their `ros2msg`
//! schemas) that Foxglove opens and `ros2 bag play` plays, stamped with simulated time.
//!
//! Topics (docs/ros.md):
//! - `/tf_static`: the URDF's fixed joints, parent link → child link, once;
//! - `/tf`: `odom` → the root link (REP-105: `base_footprint` or `base_link`) and every moving
//!   joint (the wheels, a swivel caster), at each sample;
//! - `/odom` (`nav_msgs/Odometry`): the root link's pose and twist in `odom`, the simulation's
//!   world frame (ground truth);
//! - `/joint_states`: the wheel joints (angle, rate and motor torque, signed by the URDF axis);
//! - `/cmd_vel` (`geometry_msgs/Twist`): the position loop's command (v_d, ω_d);
//! - `/wheel_right/contact_wrench`, `/wheel_left/contact_wrench` (`WrenchStamped`): the ground's
//!   contact force on the wheel and its moment, in the root link's frame about its origin;
//! - `/wheel_slip` (`std_msgs/Float64MultiArray`, 2 × 4): per wheel (right, left) the
//!   longitudinal and lateral slip velocities (m/s), the slip ratio and whether it slips (0/1).
//!
//! The base's heading is the measured heading θ of the CSV (its roll and pitch the chassis's):
//! the two agree to the last bit, not to the f32 rounding of the physics' quaternion.

mod messages;

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use anyhow::Context;
use nalgebra::{Isometry3, UnitQuaternion, Vector3};

use crate::robot::RobotModel;
use crate::sample::Sample;
use messages::{
    Covariance, Float64MultiArray, Header, JointState, MessageType, MultiArrayDimension,
    MultiArrayLayout, Odometry, Pose, PoseWithCovariance, TfMessage, Time, TransformStamped, Twist,
    TwistWithCovariance, Wrench, WrenchStamped, encode, nanoseconds,
};

/// The world frame of the bag.
pub const ODOM_FRAME: &str = "odom";

/// The topics, each a channel of the file.
struct Channels {
    tf_static: u16,
    tf: u16,
    odom: u16,
    joint_states: u16,
    cmd_vel: u16,
    wrench: [u16; 2],
    slip: u16,
}

/// rosbag2's YAML of one offered QoS profile: reliable, keep-all history, the given
/// durability (1 transient local, 2 volatile), no deadline, lifespan or lease.
fn qos_profile(durability: u8) -> String {
    let never = "\n    sec: 2147483647\n    nsec: 4294967295";
    format!(
        "- history: 3\n  depth: 0\n  reliability: 1\n  durability: {durability}\n  \
         deadline:{never}\n  lifespan:{never}\n  liveliness: 1\n  \
         liveliness_lease_duration:{never}\n  avoid_ros_namespace_conventions: false"
    )
}

/// A wheel joint as `/joint_states` reports it, what does not change made once.
#[derive(Debug, Clone, Copy)]
struct WheelJoint {
    /// Its child link's index in the model's frames.
    frame: usize,
    /// The child link's rotation against its parent at the zero joint angle.
    rest: UnitQuaternion<f64>,
    /// The drive axis in the child link's frame (positive rolls forward).
    axis: Vector3<f64>,
    /// +1 where the URDF's joint axis is the drive axis, −1 where it points the other way.
    sign: f64,
    angle: WheelAngle,
}

impl WheelJoint {
    /// Wheel `i` of `model`, `parents` its frames' parents.
    fn of(model: &RobotModel, parents: &[Option<usize>], i: usize) -> Self {
        let wheel = &model.wheels[i];
        let frame = (model.frames.iter())
            .position(|f| f.body == wheel.body)
            .unwrap_or(0);
        let link = &model.frames[frame];
        let body = |b: usize| model.bodies[b].pose_in_chassis;
        let rest = parents[frame].map_or(Isometry3::identity(), |p| {
            let parent = &model.frames[p];
            (body(parent.body) * parent.pose_in_body).inverse()
                * body(link.body)
                * link.pose_in_body
        });
        WheelJoint {
            frame,
            rest: rest.rotation,
            axis: wheel.drive_axis_in_body.into_inner(),
            sign: link.axis.dot(&wheel.drive_axis_in_body).signum(),
            angle: WheelAngle::default(),
        }
    }
}

/// A wheel joint's angle, unwrapped across samples.
#[derive(Debug, Clone, Copy, Default)]
struct WheelAngle {
    /// The angle so far (rad), about the drive axis.
    total: f64,
    /// The time (s) and spin rate (rad/s) of the last sample.
    t: f64,
    spin: f64,
}

impl WheelAngle {
    /// Takes the pose's reading `wrapped` (the angle mod 2π) at time t with spin rate `spin`:
    /// the turn since the last sample is predicted from the spin rates (trapezoid rule) and
    /// the reading settles its remainder, so that a wheel turning more than π between
    /// samples (a low `record.rate`) is followed.
    fn update(&mut self, wrapped: f64, t: f64, spin: f64) -> f64 {
        let predicted = self.total + 0.5 * (self.spin + spin) * (t - self.t);
        self.total = predicted + crate::trajectory::wrap_angle(wrapped - predicted);
        self.t = t;
        self.spin = spin;
        self.total
    }
}

/// Writes a run's samples as a ROS 2 bag.
pub struct McapRecorder {
    writer: mcap::Writer<BufWriter<File>>,
    /// The file the bag is for, named in errors.
    name: PathBuf,
    channels: Channels,
    model: RobotModel,
    /// Per frame: its parent frame's index.
    parents: Vec<Option<usize>>,
    /// Frames whose joint moves (their transforms go to `/tf` at each sample).
    moving: Vec<usize>,
    /// The wheel joints, `[right, left]`.
    wheels: [WheelJoint; 2],
    sequence: u32,
    static_written: bool,
}

impl McapRecorder {
    /// Creates the file at `path` (its errors name `name`, the file it is for) and its topics.
    pub fn create(path: &Path, name: &Path, model: &RobotModel) -> anyhow::Result<Self> {
        let context = || format!("cannot write {}", name.display());
        let file = File::create(path).with_context(context)?;
        let options = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("twmr-sim ", env!("CARGO_PKG_VERSION")));
        let mut writer = options.create(BufWriter::new(file)).with_context(context)?;
        let mut channel = |topic: &str, kind: &MessageType| -> anyhow::Result<u16> {
            let schema = writer.add_schema(kind.name, "ros2msg", kind.schema().as_bytes())?;
            // The QoS `ros2 bag play` offers the topic with: /tf_static is latched (transient
            // local), as its subscribers (RViz, tf2 listeners) ask; the rest volatile.
            let durability = if topic == "/tf_static" { 1 } else { 2 };
            let metadata =
                BTreeMap::from([("offered_qos_profiles".to_string(), qos_profile(durability))]);
            Ok(writer.add_channel(schema, topic, "cdr", &metadata)?)
        };
        let channels = Channels {
            tf_static: channel("/tf_static", &messages::TF_MESSAGE)?,
            tf: channel("/tf", &messages::TF_MESSAGE)?,
            odom: channel("/odom", &messages::ODOMETRY)?,
            joint_states: channel("/joint_states", &messages::JOINT_STATE)?,
            cmd_vel: channel("/cmd_vel", &messages::TWIST_MESSAGE)?,
            wrench: [
                channel("/wheel_right/contact_wrench", &messages::WRENCH_STAMPED)?,
                channel("/wheel_left/contact_wrench", &messages::WRENCH_STAMPED)?,
            ],
            slip: channel("/wheel_slip", &messages::FLOAT64_MULTI_ARRAY)?,
        };
        let parents = model.frame_parents();
        let moving = (0..model.frames.len())
            .filter(|&i| parents[i].is_some_and(|p| model.frames[p].body != model.frames[i].body))
            .collect();
        let wheels = [0, 1].map(|i| WheelJoint::of(model, &parents, i));
        Ok(McapRecorder {
            writer,
            name: name.to_path_buf(),
            channels,
            wheels,
            model: model.clone(),
            parents,
            moving,
            sequence: 0,
            static_written: false,
        })
    }

    /// Writes one sample's messages.
    pub fn push(&mut self, sample: &Sample) -> anyhow::Result<()> {
        self.write_sample(sample)
            .with_context(|| format!("cannot write {}", self.name.display()))
    }

    /// Finishes the file (its summary and index).
    pub fn finish(mut self) -> anyhow::Result<()> {
        let context = || format!("cannot write {}", self.name.display());
        self.writer.finish().with_context(context)?;
        Ok(())
    }

    fn write(&mut self, channel: u16, t: f64, bytes: &[u8]) -> anyhow::Result<()> {
        let stamp = nanoseconds(t);
        self.writer.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: channel,
                sequence: self.sequence,
                log_time: stamp,
                publish_time: stamp,
            },
            bytes,
        )?;
        Ok(())
    }

    fn header(&self, t: f64, frame: &str) -> Header {
        Header {
            stamp: Time::of(t),
            frame_id: frame.to_string(),
        }
    }

    fn transform(
        &self,
        t: f64,
        parent: &str,
        child: &str,
        pose: &Isometry3<f64>,
    ) -> TransformStamped {
        TransformStamped {
            header: self.header(t, parent),
            child_frame_id: child.to_string(),
            transform: pose.into(),
        }
    }

    fn write_sample(&mut self, sample: &Sample) -> anyhow::Result<()> {
        let t = sample.t;
        let frames = self.model.frame_poses(&sample.body_poses);
        let root = self.model.frames[0].link.clone();
        if !self.static_written {
            let transforms = (1..frames.len())
                .filter(|i| !self.moving.contains(i))
                .filter_map(|i| {
                    let p = self.parents[i]?;
                    let pose = frames[p].inverse() * frames[i];
                    let (parent, child) = (&self.model.frames[p].link, &self.model.frames[i].link);
                    Some(self.transform(t, parent, child, &pose))
                })
                .collect();
            let bytes = encode(&TfMessage { transforms });
            self.write(self.channels.tf_static, t, &bytes)?;
            self.static_written = true;
        }
        let base = self.base_pose(sample, &frames[0]);
        let mut transforms = vec![self.transform(t, ODOM_FRAME, &root, &base)];
        for &i in &self.moving {
            let Some(p) = self.parents[i] else { continue };
            let pose = frames[p].inverse() * frames[i];
            let (parent, child) = (&self.model.frames[p].link, &self.model.frames[i].link);
            transforms.push(self.transform(t, parent, child, &pose));
        }
        let bytes = encode(&TfMessage { transforms });
        self.write(self.channels.tf, t, &bytes)?;

        let bytes = encode(&self.odometry(sample, &root, &base));
        self.write(self.channels.odom, t, &bytes)?;

        let bytes = encode(&self.joint_state(sample, &frames));
        self.write(self.channels.joint_states, t, &bytes)?;

        let command = &sample.command.velocity;
        let bytes = encode(&Twist {
            linear: messages::Vector3 {
                x: command.v,
                ..Default::default()
            },
            angular: messages::Vector3 {
                z: command.omega,
                ..Default::default()
            },
        });
        self.write(self.channels.cmd_vel, t, &bytes)?;

        for (i, wheel) in sample.measurement.wheels.iter().enumerate() {
            // The contact force and its moment about the root link's origin, in its frame.
            let inverse = frames[0].inverse();
            let force = inverse.rotation * wheel.contact_force;
            let arm = inverse * nalgebra::Point3::from(wheel.contact_point);
            let bytes = encode(&WrenchStamped {
                header: self.header(t, &root),
                wrench: Wrench {
                    force: (&force).into(),
                    torque: (&arm.coords.cross(&force)).into(),
                },
            });
            self.write(self.channels.wrench[i], t, &bytes)?;
        }

        let w = &sample.measurement.wheels;
        let slip = Float64MultiArray {
            layout: MultiArrayLayout {
                dim: vec![
                    MultiArrayDimension {
                        label: "wheel (right, left)".into(),
                        size: 2,
                        stride: 8,
                    },
                    MultiArrayDimension {
                        label: "slip_long [m/s], slip_lat [m/s], slip_ratio, slipping".into(),
                        size: 4,
                        stride: 4,
                    },
                ],
                data_offset: 0,
            },
            data: (0..2)
                .flat_map(|i| {
                    [
                        w[i].slip_long,
                        w[i].slip_lat,
                        w[i].slip_ratio,
                        f64::from(u8::from(sample.slipping[i])),
                    ]
                })
                .collect(),
        };
        let bytes = encode(&slip);
        self.write(self.channels.slip, t, &bytes)?;
        self.sequence = self.sequence.wrapping_add(1);
        Ok(())
    }

    /// The root link's pose in `odom`, its heading made the measured θ exactly: the yaw about
    /// z that turns the chassis's forward axis onto θ (a correction of the f32 rounding).
    fn base_pose(&self, sample: &Sample, root: &Isometry3<f64>) -> Isometry3<f64> {
        let forward = root.rotation * self.model.forward_in_chassis.into_inner();
        let yaw = forward.y.atan2(forward.x);
        let correction = crate::trajectory::wrap_angle(sample.measurement.theta - yaw);
        let rotation = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), correction);
        Isometry3::from_parts(root.translation, rotation * root.rotation)
    }

    fn odometry(&self, sample: &Sample, root: &str, base: &Isometry3<f64>) -> Odometry {
        let m = &sample.measurement;
        // The twist of the root link, in the heading frame on the ground: Q's (v, lateral)
        // carried to the root link's origin by the yaw rate, v_root = v_Q + ω ẑ × (r_root − r_Q).
        // Zero lever for a root link over the axle (robots/twmr.urdf, TurtleBot3).
        let (s, c) = m.theta.sin_cos();
        let (dx, dy) = (base.translation.x - m.x, base.translation.y - m.y);
        let (ahead, left) = (c * dx + s * dy, -s * dx + c * dy);
        let (forward, lateral) = (m.v - m.omega * left, m.lateral + m.omega * ahead);
        let unknown = Covariance([0.0; 36]);
        Odometry {
            header: self.header(sample.t, ODOM_FRAME),
            child_frame_id: root.to_string(),
            pose: PoseWithCovariance {
                pose: Pose {
                    position: (&base.translation.vector).into(),
                    orientation: (&base.rotation).into(),
                },
                covariance: unknown,
            },
            twist: TwistWithCovariance {
                twist: Twist {
                    linear: messages::Vector3 {
                        x: forward,
                        y: lateral,
                        z: 0.0,
                    },
                    angular: messages::Vector3 {
                        z: m.omega,
                        ..Default::default()
                    },
                },
                covariance: unknown,
            },
        }
    }

    /// The wheel joints as ROS reports them: angle (unwrapped from the poses), rate and
    /// torque, each about the URDF's joint axis.
    fn joint_state(&mut self, sample: &Sample, frames: &[Isometry3<f64>]) -> JointState {
        let mut position = [0.0; 2];
        let mut velocity = [0.0; 2];
        let mut effort = [0.0; 2];
        for (i, wheel) in self.wheels.iter_mut().enumerate() {
            let f = wheel.frame;
            let now = self.parents[f].map_or(frames[f], |p| frames[p].inverse() * frames[f]);
            let turn = *(wheel.rest.inverse() * now.rotation).quaternion();
            let wrapped = 2.0 * turn.imag().dot(&wheel.axis).atan2(turn.w);
            let spin = sample.measurement.wheels[i].spin_rate;
            position[i] = wheel.sign * wheel.angle.update(wrapped, sample.t, spin);
            velocity[i] = wheel.sign * spin;
            effort[i] = wheel.sign * sample.applied_torque[i];
        }
        JointState {
            header: self.header(sample.t, ""),
            name: self.model.wheels.iter().map(|w| w.joint.clone()).collect(),
            position: position.to_vec(),
            velocity: velocity.to_vec(),
            effort: effort.to_vec(),
        }
    }
}
