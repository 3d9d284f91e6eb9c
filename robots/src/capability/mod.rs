//! What every backend shares: the error type (§5.5), the fence (§3.1, §5.1), the setpoint
//! integrator (§4.3) and the movement state machine with the "at the target" test (§4.4,
//! §4.5). The capability traits join them with the robots issue.

mod error;
mod fence;
mod kinds;
mod movement;
mod setpoint;

pub use error::RobotError;
pub use fence::Fence;
pub use kinds::Capability;
pub use movement::{at_target, MovementState, MovementThresholds, MovementTracker};
pub use setpoint::{step_setpoint, SpeedLimits};
