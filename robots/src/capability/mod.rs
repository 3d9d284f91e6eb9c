//! What every backend shares: one small trait per capability, the values they exchange, the
//! error type (§5.5), the fence, the setpoint integrator (§4.3), the movement state machine
//! (§4.4, §4.5) and the limiter chain (§5.1).

mod arm;
mod camera;
mod end_effector;
mod error;
mod fence;
mod flight;
mod gait;
mod gripper;
mod handles;
mod head;
mod kinds;
mod limits;
mod mobile_base;
mod movement;
mod range;
mod setpoint;
mod torso;
mod types;

pub use arm::Arm;
pub use camera::{Camera, CameraModel, Frame, FrameRenderer, RenderObject, RenderScene, WaterSurface};
pub use end_effector::EndEffector;
pub use error::RobotError;
pub use fence::Fence;
pub use flight::{Flight, FlightState};
pub use gait::{AiboPose, AiboRange, Gait, AIBO_JOINTS};
pub use gripper::Gripper;
pub use handles::{behind_limiters, Part, RobotHandles};
pub use head::{Head, HeadState};
pub use kinds::Capability;
pub use limits::{
    finite, in_range, EStop, EeLimits, LimitedArm, LimitedBase, LimitedEndEffector, LimitedFlight, LimitedGait,
    LimitedGripper, LimitedHead, LimitedTorso,
};
pub use mobile_base::{MobileBase, Twist};
pub use movement::{angle_metric, at_target, MovementState, MovementThresholds, MovementTracker};
pub use range::RangeSensor;
pub use setpoint::{step_setpoint, SpeedLimits};
pub use torso::Torso;
pub use types::{ControlMode, Dof, GripperState, JointState, Pose, RangeReading, Stamped};
