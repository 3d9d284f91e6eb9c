//! `Gait` (Legs/Gait): the Aibo's 18 joints, motors, walking and its sensors (§1.1, §6.9).

use super::{Pose, RobotError};

/// The 18 Aibo joints in the order of §6.9.
pub const AIBO_JOINTS: [&str; 18] = [
    "LegLF1", "LegLF2", "LegLF3", "LegLH1", "LegLH2", "LegLH3", "LegRH1", "LegRH2", "LegRH3", "LegRF1", "LegRF2",
    "LegRF3", "Neck", "HeadPan", "HeadTilt", "TailPan", "TailTilt", "Mouth",
];

/// Joint values in degrees, in `AIBO_JOINTS` order.
pub type AiboPose = [f64; 18];

/// Which IR sensor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AiboRange {
    NearSnout,
    FarSnout,
    Chest,
}

pub trait Gait: Send + Sync {
    /// Commands the joints (motors must be on).
    fn send_joints(&self, pose: &AiboPose) -> Result<(), RobotError>;
    /// Measured joints and the time of the sample.
    fn joint_state(&self) -> Result<(f64, AiboPose), RobotError>;
    /// The pose last commanded, which the joints track.
    fn commanded(&self) -> Result<AiboPose, RobotError>;
    fn motors(&self) -> Result<bool, RobotError>;
    fn set_motors(&self, on: bool) -> Result<(), RobotError>;
    /// Walk at `direction` (+1 forward, −1 back) for `seconds`.
    fn walk(&self, direction: f64, seconds: f64) -> Result<(), RobotError>;
    /// Turn (+1 counter-clockwise) for `seconds`.
    fn turn(&self, direction: f64, seconds: f64) -> Result<(), RobotError>;
    fn stop(&self) -> Result<(), RobotError>;
    fn gait_active(&self) -> Result<bool, RobotError>;
    fn body_pose(&self) -> Result<Pose, RobotError>;
    /// The reading in metres (the sensor's max when nothing is hit).
    fn distance(&self, sensor: AiboRange) -> Result<f64, RobotError>;
    fn accelerometer(&self) -> Result<[f64; 3], RobotError>;
}
