//! The ROS 2 messages of the bag, as serde types whose CDR encoding (the `cdr` crate, little
//! endian with its encapsulation header) is the ROS 2 wire format, and their `ros2msg` schema
//! texts: the message's definition, then each type it uses after a line of 80 `=` and
//! `MSG: package/Type`, as `ros2 bag record` writes them into MCAP.

use serde::Serialize;
use serde::ser::SerializeTuple;

/// `builtin_interfaces/Time`.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Time {
    pub sec: i32,
    pub nanosec: u32,
}

impl Time {
    /// Simulated time t (s ≥ 0), to the nanosecond.
    pub fn of(t: f64) -> Self {
        let ns = nanoseconds(t);
        Time {
            sec: (ns / 1_000_000_000).min(i32::MAX as u64) as i32,
            nanosec: (ns % 1_000_000_000) as u32,
        }
    }
}

/// t (s) in whole nanoseconds, as MCAP stamps its messages.
pub fn nanoseconds(t: f64) -> u64 {
    (t.max(0.0) * 1e9).round() as u64
}

/// `std_msgs/Header`.
#[derive(Debug, Clone, Serialize)]
pub struct Header {
    pub stamp: Time,
    pub frame_id: String,
}

/// `geometry_msgs/Vector3` (also `Point`: the same fields).
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

impl From<&nalgebra::Vector3<f64>> for Vector3 {
    fn from(v: &nalgebra::Vector3<f64>) -> Self {
        Vector3 {
            x: v.x,
            y: v.y,
            z: v.z,
        }
    }
}

/// `geometry_msgs/Quaternion`.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

impl From<&nalgebra::UnitQuaternion<f64>> for Quaternion {
    fn from(q: &nalgebra::UnitQuaternion<f64>) -> Self {
        Quaternion {
            x: q.i,
            y: q.j,
            z: q.k,
            w: q.w,
        }
    }
}

/// `geometry_msgs/Transform`.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Transform {
    pub translation: Vector3,
    pub rotation: Quaternion,
}

impl From<&nalgebra::Isometry3<f64>> for Transform {
    fn from(pose: &nalgebra::Isometry3<f64>) -> Self {
        Transform {
            translation: (&pose.translation.vector).into(),
            rotation: (&pose.rotation).into(),
        }
    }
}

/// `geometry_msgs/TransformStamped`.
#[derive(Debug, Clone, Serialize)]
pub struct TransformStamped {
    pub header: Header,
    pub child_frame_id: String,
    pub transform: Transform,
}

/// `tf2_msgs/TFMessage`.
#[derive(Debug, Clone, Serialize)]
pub struct TfMessage {
    pub transforms: Vec<TransformStamped>,
}

/// A `float64[36]` covariance: a fixed array, written without a length.
#[derive(Debug, Clone, Copy)]
pub struct Covariance(pub [f64; 36]);

impl Serialize for Covariance {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut t = s.serialize_tuple(36)?;
        for v in &self.0 {
            t.serialize_element(v)?;
        }
        t.end()
    }
}

/// `geometry_msgs/Pose` (position as a `Point`).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Pose {
    pub position: Vector3,
    pub orientation: Quaternion,
}

/// `geometry_msgs/PoseWithCovariance`.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct PoseWithCovariance {
    pub pose: Pose,
    pub covariance: Covariance,
}

/// `geometry_msgs/Twist`.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Twist {
    pub linear: Vector3,
    pub angular: Vector3,
}

/// `geometry_msgs/TwistWithCovariance`.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct TwistWithCovariance {
    pub twist: Twist,
    pub covariance: Covariance,
}

/// `nav_msgs/Odometry`.
#[derive(Debug, Clone, Serialize)]
pub struct Odometry {
    pub header: Header,
    pub child_frame_id: String,
    pub pose: PoseWithCovariance,
    pub twist: TwistWithCovariance,
}

/// `sensor_msgs/JointState`.
#[derive(Debug, Clone, Serialize)]
pub struct JointState {
    pub header: Header,
    pub name: Vec<String>,
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
    pub effort: Vec<f64>,
}

/// `geometry_msgs/Wrench`.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Wrench {
    pub force: Vector3,
    pub torque: Vector3,
}

/// `geometry_msgs/WrenchStamped`.
#[derive(Debug, Clone, Serialize)]
pub struct WrenchStamped {
    pub header: Header,
    pub wrench: Wrench,
}

/// `std_msgs/MultiArrayDimension`.
#[derive(Debug, Clone, Serialize)]
pub struct MultiArrayDimension {
    pub label: String,
    pub size: u32,
    pub stride: u32,
}

/// `std_msgs/MultiArrayLayout`.
#[derive(Debug, Clone, Serialize)]
pub struct MultiArrayLayout {
    pub dim: Vec<MultiArrayDimension>,
    pub data_offset: u32,
}

/// `std_msgs/Float64MultiArray`.
#[derive(Debug, Clone, Serialize)]
pub struct Float64MultiArray {
    pub layout: MultiArrayLayout,
    pub data: Vec<f64>,
}

/// The CDR bytes of a message (little endian, with the encapsulation header).
pub fn encode<T: Serialize>(message: &T) -> Vec<u8> {
    // Writing plain structs of numbers, strings and sequences into memory cannot fail.
    cdr::serialize::<_, _, cdr::CdrLe>(message, cdr::Infinite).unwrap_or_default()
}

const TIME: &str = "int32 sec\nuint32 nanosec\n";
const HEADER: &str = "builtin_interfaces/Time stamp\nstring frame_id\n";
const VECTOR3: &str = "float64 x\nfloat64 y\nfloat64 z\n";
const QUATERNION: &str = "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n";
const TRANSFORM: &str = "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n";
const TRANSFORM_STAMPED: &str =
    "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n";
const POSE: &str = "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n";
const POSE_WITH_COVARIANCE: &str = "geometry_msgs/Pose pose\nfloat64[36] covariance\n";
const TWIST: &str = "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n";
const TWIST_WITH_COVARIANCE: &str = "geometry_msgs/Twist twist\nfloat64[36] covariance\n";
const WRENCH: &str = "geometry_msgs/Vector3 force\ngeometry_msgs/Vector3 torque\n";
const DIMENSION: &str = "string label\nuint32 size\nuint32 stride\n";
const LAYOUT: &str = "std_msgs/MultiArrayDimension[] dim\nuint32 data_offset\n";

/// A message type of the bag: its name and its `ros2msg` schema.
pub struct MessageType {
    pub name: &'static str,
    definition: &'static str,
    uses: &'static [(&'static str, &'static str)],
}

impl MessageType {
    /// The schema text: the definition, then each type it uses.
    pub fn schema(&self) -> String {
        let mut text = self.definition.to_string();
        for (name, definition) in self.uses {
            text.push_str(&"=".repeat(80));
            text.push_str(&format!("\nMSG: {name}\n{definition}"));
        }
        text
    }
}

pub const TF_MESSAGE: MessageType = MessageType {
    name: "tf2_msgs/msg/TFMessage",
    definition: "geometry_msgs/TransformStamped[] transforms\n",
    uses: &[
        ("geometry_msgs/TransformStamped", TRANSFORM_STAMPED),
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
        ("geometry_msgs/Transform", TRANSFORM),
        ("geometry_msgs/Vector3", VECTOR3),
        ("geometry_msgs/Quaternion", QUATERNION),
    ],
};

pub const ODOMETRY: MessageType = MessageType {
    name: "nav_msgs/msg/Odometry",
    definition: "std_msgs/Header header\nstring child_frame_id\n\
                 geometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n",
    uses: &[
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
        ("geometry_msgs/PoseWithCovariance", POSE_WITH_COVARIANCE),
        ("geometry_msgs/Pose", POSE),
        ("geometry_msgs/Point", VECTOR3),
        ("geometry_msgs/Quaternion", QUATERNION),
        ("geometry_msgs/TwistWithCovariance", TWIST_WITH_COVARIANCE),
        ("geometry_msgs/Twist", TWIST),
        ("geometry_msgs/Vector3", VECTOR3),
    ],
};

pub const JOINT_STATE: MessageType = MessageType {
    name: "sensor_msgs/msg/JointState",
    definition: "std_msgs/Header header\nstring[] name\nfloat64[] position\n\
                 float64[] velocity\nfloat64[] effort\n",
    uses: &[
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
    ],
};

pub const TWIST_MESSAGE: MessageType = MessageType {
    name: "geometry_msgs/msg/Twist",
    definition: TWIST,
    uses: &[("geometry_msgs/Vector3", VECTOR3)],
};

pub const WRENCH_STAMPED: MessageType = MessageType {
    name: "geometry_msgs/msg/WrenchStamped",
    definition: "std_msgs/Header header\ngeometry_msgs/Wrench wrench\n",
    uses: &[
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
        ("geometry_msgs/Wrench", WRENCH),
        ("geometry_msgs/Vector3", VECTOR3),
    ],
};

pub const FLOAT64_MULTI_ARRAY: MessageType = MessageType {
    name: "std_msgs/msg/Float64MultiArray",
    definition: "std_msgs/MultiArrayLayout layout\nfloat64[] data\n",
    uses: &[
        ("std_msgs/MultiArrayLayout", LAYOUT),
        ("std_msgs/MultiArrayDimension", DIMENSION),
    ],
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cdr_is_the_ros2_wire_format() {
        let bytes = encode(&Header {
            stamp: Time::of(1.5),
            frame_id: "odom".into(),
        });
        // Encapsulation (CDR little endian), sec, nanosec, then the string's length with its
        // terminating NUL, its bytes and the NUL.
        assert_eq!(
            bytes,
            [
                0, 1, 0, 0, 1, 0, 0, 0, 0x00, 0x65, 0xcd, 0x1d, 5, 0, 0, 0, b'o', b'd', b'o', b'm',
                0
            ]
        );
        // A float64[36] is 36 doubles, no length.
        let covariance = encode(&Covariance([0.0; 36]));
        assert_eq!(covariance.len(), 4 + 36 * 8);
    }

    #[test]
    fn schemas_list_each_type_they_use_once() {
        let schema = ODOMETRY.schema();
        assert!(schema.starts_with("std_msgs/Header header\n"));
        assert_eq!(schema.matches("MSG: geometry_msgs/Vector3\n").count(), 1);
        assert_eq!(schema.matches(&"=".repeat(80)).count(), 9);
    }
}
