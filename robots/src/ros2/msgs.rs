//! The ROS 2 messages of robots.md §8.2 as hand-written serde structs: fields in IDL order,
//! because CDR is positional and carries no names.

use serde::de::{self, SeqAccess, Visitor};
use serde::ser::SerializeTuple;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;

/// A message type with its ROS 2 name (`pkg/msg/Name`; DDS `pkg::msg::dds_::Name_`).
pub trait RosMessage: Serialize + for<'de> Deserialize<'de> + Send + 'static {
    const PACKAGE: &'static str;
    const NAME: &'static str;

    /// `pkg/msg/Name`, as the rosbags store and `ros2 topic` spell it.
    fn ros_name() -> String {
        format!("{}/msg/{}", Self::PACKAGE, Self::NAME)
    }
}

macro_rules! ros_message {
    ($t:ty, $pkg:literal, $name:literal) => {
        impl RosMessage for $t {
            const PACKAGE: &'static str = $pkg;
            const NAME: &'static str = $name;
        }
    };
}

/// builtin_interfaces/Time.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Time {
    pub sec: i32,
    pub nanosec: u32,
}

impl Time {
    /// Seconds as a stamp (negative times clamp to 0; fractions round down to the nanosecond).
    pub fn from_seconds(t: f64) -> Time {
        let t = if t.is_finite() { t.max(0.0) } else { 0.0 };
        let sec = t.floor().min(i32::MAX as f64);
        Time { sec: sec as i32, nanosec: (((t - sec) * 1e9) as u32).min(999_999_999) }
    }

    pub fn seconds(&self) -> f64 {
        self.sec as f64 + self.nanosec as f64 * 1e-9
    }
}
ros_message!(Time, "builtin_interfaces", "Time");

/// std_msgs/Header.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub stamp: Time,
    pub frame_id: String,
}
ros_message!(Header, "std_msgs", "Header");

macro_rules! data_message {
    ($t:ident, $ty:ty, $name:literal) => {
        #[doc = concat!("std_msgs/", $name, ".")]
        #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
        pub struct $t {
            pub data: $ty,
        }
        ros_message!($t, "std_msgs", $name);
    };
}
data_message!(StringMsg, String, "String");
data_message!(Float64, f64, "Float64");
data_message!(Float32, f32, "Float32");
data_message!(Bool, bool, "Bool");
data_message!(UInt16, u16, "UInt16");

/// std_msgs/Empty: ROS 2 sends one byte.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Empty {
    pub structure_needs_at_least_one_member: u8,
}
ros_message!(Empty, "std_msgs", "Empty");

/// geometry_msgs/Point.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Point {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}
ros_message!(Point, "geometry_msgs", "Point");

/// geometry_msgs/Vector3.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}
ros_message!(Vector3, "geometry_msgs", "Vector3");

/// geometry_msgs/Quaternion.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}
ros_message!(Quaternion, "geometry_msgs", "Quaternion");

impl Default for Quaternion {
    fn default() -> Self {
        Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 }
    }
}

/// geometry_msgs/Pose.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    pub position: Point,
    pub orientation: Quaternion,
}
ros_message!(Pose, "geometry_msgs", "Pose");

impl Pose {
    /// A pose value as its message.
    pub fn from_isometry(p: &nalgebra::Isometry3<f64>) -> Pose {
        let (t, q) = (p.translation.vector, p.rotation.coords);
        Pose { position: Point { x: t.x, y: t.y, z: t.z }, orientation: Quaternion { x: q.x, y: q.y, z: q.z, w: q.w } }
    }

    /// The pose a message carries, refused when a number is not finite or the quaternion is
    /// shorter than 0.5 (§5.1; others are normalised).
    pub fn to_isometry(&self) -> Result<nalgebra::Isometry3<f64>, String> {
        let (p, q) = (self.position, self.orientation);
        let v = [p.x, p.y, p.z, q.x, q.y, q.z, q.w];
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            return Err(format!("pose component {x} is not finite"));
        }
        let len = v[3..].iter().map(|x| x * x).sum::<f64>().sqrt();
        if len < 0.5 {
            return Err(format!("quaternion length {len:.3} is below 0.5"));
        }
        let rotation = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z));
        Ok(nalgebra::Isometry3::from_parts(nalgebra::Translation3::new(p.x, p.y, p.z), rotation))
    }
}

/// geometry_msgs/PoseStamped.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseStamped {
    pub header: Header,
    pub pose: Pose,
}
ros_message!(PoseStamped, "geometry_msgs", "PoseStamped");

/// geometry_msgs/Twist.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Twist {
    pub linear: Vector3,
    pub angular: Vector3,
}
ros_message!(Twist, "geometry_msgs", "Twist");

/// sensor_msgs/JointState.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct JointState {
    pub header: Header,
    pub name: Vec<String>,
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
    pub effort: Vec<f64>,
}
ros_message!(JointState, "sensor_msgs", "JointState");

/// sensor_msgs/Range (Jazzy, with `variance`). ±inf or a value outside [min, max] is "out of
/// range".
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Range {
    pub header: Header,
    pub radiation_type: u8,
    pub field_of_view: f32,
    pub min_range: f32,
    pub max_range: f32,
    pub range: f32,
    pub variance: f32,
}
ros_message!(Range, "sensor_msgs", "Range");

impl Range {
    pub const ULTRASOUND: u8 = 0;
    pub const INFRARED: u8 = 1;

    /// Whether the reading lies inside the sensor's limits.
    pub fn in_range(&self) -> bool {
        self.range.is_finite() && self.range >= self.min_range && self.range <= self.max_range
    }
}

/// sensor_msgs/Image.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Image {
    pub header: Header,
    pub height: u32,
    pub width: u32,
    pub encoding: String,
    pub is_bigendian: u8,
    pub step: u32,
    pub data: Vec<u8>,
}
ros_message!(Image, "sensor_msgs", "Image");

/// sensor_msgs/Imu.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Imu {
    pub header: Header,
    pub orientation: Quaternion,
    pub orientation_covariance: [f64; 9],
    pub angular_velocity: Vector3,
    pub angular_velocity_covariance: [f64; 9],
    pub linear_acceleration: Vector3,
    pub linear_acceleration_covariance: [f64; 9],
}
ros_message!(Imu, "sensor_msgs", "Imu");

/// A 6 × 6 covariance, row major: a fixed array, so CDR writes it without a length. serde
/// derives arrays only up to 32 elements, hence the hand-written impls.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Covariance36(pub [f64; 36]);

impl Default for Covariance36 {
    fn default() -> Self {
        Covariance36([0.0; 36])
    }
}

impl Serialize for Covariance36 {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut t = s.serialize_tuple(36)?;
        for v in &self.0 {
            t.serialize_element(v)?;
        }
        t.end()
    }
}

impl<'de> Deserialize<'de> for Covariance36 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Elements;
        impl<'de> Visitor<'de> for Elements {
            type Value = Covariance36;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("36 float64 values")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Covariance36, A::Error> {
                let mut out = [0.0; 36];
                for (i, slot) in out.iter_mut().enumerate() {
                    *slot = seq.next_element()?.ok_or_else(|| de::Error::invalid_length(i, &self))?;
                }
                Ok(Covariance36(out))
            }
        }
        d.deserialize_tuple(36, Elements)
    }
}

/// geometry_msgs/PoseWithCovariance.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    pub pose: Pose,
    pub covariance: Covariance36,
}
ros_message!(PoseWithCovariance, "geometry_msgs", "PoseWithCovariance");

/// geometry_msgs/TwistWithCovariance.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TwistWithCovariance {
    pub twist: Twist,
    pub covariance: Covariance36,
}
ros_message!(TwistWithCovariance, "geometry_msgs", "TwistWithCovariance");

/// nav_msgs/Odometry.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Odometry {
    pub header: Header,
    pub child_frame_id: String,
    pub pose: PoseWithCovariance,
    pub twist: TwistWithCovariance,
}
ros_message!(Odometry, "nav_msgs", "Odometry");

/// back_msgs/MachineState (`robots/msg/MachineState.msg`, §8.3).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MachineState {
    pub stamp: Time,
    pub machine: String,
    pub robot_kind: String,
    pub paused: bool,
    pub estop: bool,
    pub zero_g: bool,
    pub movement_state: String,
    /// Top first.
    pub call_stack: Vec<String>,
    /// Bottom first, the `repr` of each item.
    pub data_stack: Vec<String>,
    pub received_programs: u64,
    pub words_version: u32,
    /// Every word and variable name; empty unless `words_version` changed or a second passed.
    pub words: Vec<String>,
    pub state_string: String,
}
ros_message!(MachineState, "back_msgs", "MachineState");

/// The CDR bytes of a message as they travel: the 4-byte encapsulation header (CDR, little
/// endian) and the body.
pub fn to_cdr<M: Serialize>(m: &M) -> Result<Vec<u8>, String> {
    let body = rustdds::cdr_encoding::to_vec::<M, byteorder::LittleEndian>(m).map_err(|e| e.to_string())?;
    let mut out = vec![0x00, 0x01, 0x00, 0x00];
    out.extend(body);
    Ok(out)
}

/// A message from its CDR bytes (either byte order), the inverse of [`to_cdr`].
pub fn from_cdr<M: for<'de> Deserialize<'de>>(bytes: &[u8]) -> Result<M, String> {
    let (head, body) = bytes.split_at_checked(4).ok_or("a CDR message needs its 4-byte header")?;
    let r = match head[..2] {
        [0x00, 0x01] => rustdds::cdr_encoding::from_bytes::<M, byteorder::LittleEndian>(body),
        [0x00, 0x00] => rustdds::cdr_encoding::from_bytes::<M, byteorder::BigEndian>(body),
        _ => return Err(format!("unknown CDR representation {:02x}{:02x}", head[0], head[1])),
    };
    r.map(|(m, _)| m).map_err(|e| e.to_string())
}
