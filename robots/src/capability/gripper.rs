//! `Gripper`: one parallel gripper, commanded in percent open (§1.1, §7.4).

use super::{GripperState, RobotError, Stamped};

pub trait Gripper: Send + Sync {
    /// Drive toward `percent` open (0 closed, 100 open).
    fn command(&self, percent: f64) -> Result<(), RobotError>;
    fn set_moving_force(&self, percent: f64) -> Result<(), RobotError>;
    fn state(&self) -> Result<Stamped<GripperState>, RobotError>;
}
