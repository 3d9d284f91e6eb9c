//! `Arm`: the joint model behind an arm's end effector (§1.1, §4.1).

use super::{ControlMode, JointState, Pose, RobotError, Stamped};

pub trait Arm: Send + Sync {
    fn joint_names(&self) -> Vec<String>;
    fn joint_limits(&self) -> Vec<(f64, f64)>;
    /// The joint target.
    fn joint_target(&self) -> Result<Vec<f64>, RobotError>;
    fn joint_state(&self) -> Result<Stamped<JointState>, RobotError>;
    /// Joints mode only (the limiter checks the limits first).
    fn set_joint_target(&self, joints: &[f64]) -> Result<(), RobotError>;
    fn control_mode(&self) -> Result<ControlMode, RobotError>;
    fn set_control_mode(&self, mode: ControlMode) -> Result<(), RobotError>;
    /// A joint solution within the limits for `pose` (seeded as §5.1 says), or `None`.
    fn solve_ik(&self, pose: &Pose) -> Result<Option<Vec<f64>>, RobotError>;
    /// The end-effector pose (config frame) at `joints`: forward kinematics.
    fn forward(&self, joints: &[f64]) -> Result<Pose, RobotError>;
}
