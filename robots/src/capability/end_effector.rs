//! `EndEffector`: one pose-controlled frame (arm tip, PR2 base, drone) with its target, true
//! pose, speed ratio, zero-G, command gate and movement state (§1.1, §4).

use super::{Dof, MovementState, MovementThresholds, Pose, RobotError, Stamped};

pub trait EndEffector: Send + Sync {
    /// The degrees of freedom targets may change.
    fn dof(&self) -> Dof;
    /// The target (`currentPose`).
    fn target(&self) -> Result<Pose, RobotError>;
    /// Sets the target and the movement state to MOVING. Callers go through the limiter.
    fn set_target(&self, pose: Pose) -> Result<(), RobotError>;
    /// The last measured pose.
    fn true_pose(&self) -> Result<Stamped<Pose>, RobotError>;
    fn movement_state(&self) -> Result<MovementState, RobotError>;
    /// `setMovementStateToMoving`.
    fn set_moving(&self) -> Result<(), RobotError>;
    /// `waitForTugThenOpenGripper`: ARMED until pulled off the target.
    fn arm_tug(&self) -> Result<(), RobotError>;
    fn thresholds(&self) -> Result<MovementThresholds, RobotError>;
    fn set_thresholds(&self, t: MovementThresholds) -> Result<(), RobotError>;
    fn speed_ratio(&self) -> Result<f64, RobotError>;
    fn set_speed_ratio(&self, ratio: f64) -> Result<(), RobotError>;
    fn zero_g(&self) -> Result<bool, RobotError>;
    fn set_zero_g(&self, on: bool) -> Result<(), RobotError>;
    fn commands_enabled(&self) -> Result<bool, RobotError>;
    fn set_commands_enabled(&self, on: bool) -> Result<(), RobotError>;
    /// Target := true pose (e-stop, `stay`).
    fn hold(&self) -> Result<(), RobotError>;
}
