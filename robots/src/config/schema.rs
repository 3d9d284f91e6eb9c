//! The config file schema of robots.md §3.1 as serde structs. Every key but `name`, `kind` and
//! `backend` is optional in a file; `resolve` fills the rest from the robot module's defaults,
//! so a resolved config has every key of its kind set and prints (`back config show`) as TOML
//! that parses back to the same value.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A pose as configs write it: `[px, py, pz, qx, qy, qz, qw]`.
pub type PoseArray = [f64; 7];
/// `[lo, hi]`.
pub type Range2 = [f64; 2];

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    pub name: String,
    /// `baxter`, `aibo`, `pidrone`, `ardrone` or `pr2` (checked by validation, so the message can
    /// list the choices).
    pub kind: String,
    /// `sim` or `ros2`.
    pub backend: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub side: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub part: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub other_arm: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zero_g_at_start: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub capabilities: Option<Capabilities>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub end_effector: Option<EndEffectorConfig>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fence: Option<FenceConfig>,
    /// Tightened joint limits, `joint_name = [lo, hi]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub joints: Option<BTreeMap<String, Range2>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub table: Option<TableConfig>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gripper: Option<GripperConfig>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub range: Option<RangeConfig>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub camera: Option<CameraConfig>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub head: Option<HeadConfig>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub base: Option<BaseConfig>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub torso: Option<TorsoConfig>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub flight: Option<FlightConfig>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub aibo: Option<AiboConfig>,
    /// The thresholds of §4.6 that are config keys.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub movement: Option<MovementConfig>,
    /// The wait timeouts of §4.6 (seconds).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub timeouts: Option<TimeoutsConfig>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sim: Option<SimConfig>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ros2: Option<Ros2Config>,
}

/// `[capabilities]`: `false` switches a capability of the kind off.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Capabilities {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub end_effector: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub arm: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gripper: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub range: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub camera: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub head: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub base: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub torso: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gait: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub flight: Option<bool>,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EndEffectorConfig {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub home: Option<PoseArray>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub crane1: Option<PoseArray>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shrug: Option<PoseArray>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub handing: Option<PoseArray>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub calibration: Option<PoseArray>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub back_scanning: Option<PoseArray>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub grid_size: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speed_ratio: Option<f64>,
    /// m/s at speed ratio 1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_speed: Option<f64>,
    /// rad/s at speed ratio 1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_angular_speed: Option<f64>,
    /// The EE point relative to the hand frame (Baxter).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hand_to_ee: Option<[f64; 3]>,
    /// `waitUntilAtCurrentPosition` (60 s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wait_timeout_s: Option<f64>,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FenceConfig {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub x: Option<Range2>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub y: Option<Range2>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub z: Option<Range2>,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableConfig {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub surface_z: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_height: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_height: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub heights: Option<i64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pick_flush: Option<f64>,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GripperConfig {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_opening_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub finger_length_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stroke_time_s: Option<f64>,
    /// `percent` or `metres`: what the robot's own gripper topic speaks.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub native_unit: Option<String>,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RangeConfig {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub offset: Option<[f64; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_range: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_range: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub out_of_range_value: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise_sigma: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate_hz: Option<f64>,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraConfig {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub width: Option<u32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub height: Option<u32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mu: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kappa: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub center: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub crop: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub r: Option<[[f64; 2]; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hand_offset: Option<PoseArray>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate_hz: Option<f64>,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeadConfig {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pan: Option<Range2>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tilt: Option<Range2>,
    /// rad/s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_speed: Option<f64>,
    /// rad, the step of `panUp` … `tiltDown`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub grid_size: Option<f64>,
    /// Seconds a Baxter nod takes.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub nod_time_s: Option<f64>,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseConfig {
    /// Seconds a twist stays active unless re-sent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub twist_timeout_s: Option<f64>,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorsoConfig {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub range: Option<Range2>,
    /// m/s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_speed: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub grid_size: Option<f64>,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlightConfig {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub takeoff_height: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub climb_rate: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub descent_rate: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_flight_height: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub requires_arming: Option<bool>,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AiboConfig {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pose_grid_deg: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub joint_speed_deg_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub walk_s_per_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub turn_s_per_rev: Option<f64>,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MovementConfig {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub w1_go_thresh: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub w1_angle_thresh: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub armed_threshold: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub moving_threshold: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hover_threshold: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub moving_angle_threshold: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hover_angle_threshold: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stopped_window_s: Option<f64>,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeoutsConfig {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub come_to_stop_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub come_to_hover_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gripper_still_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gripper_wait_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub head_wait_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub torso_wait_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub takeoff_wait_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub land_wait_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub machine_idle_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fresh_state_s: Option<f64>,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimConfig {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scene: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// `fast`, `standard` or `high`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub render_quality: Option<String>,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ros2Config {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub domain_id: Option<u32>,
    /// `"loopback"`, `"all"` or a list of addresses.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub network: Option<Network>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub state_timeout_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub command_rate_hz: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub topics: Option<BTreeMap<String, String>>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Network {
    /// `loopback` or `all`.
    Named(String),
    Addresses(Vec<String>),
}
