//! What every backend shares: the setpoint integrator (§4.3) and the movement state machine
//! with the "at the target" test (§4.4, §4.5). The capability traits join them with the robots
//! issue.

mod movement;
mod setpoint;

pub use movement::{at_target, MovementState, MovementThresholds, MovementTracker};
pub use setpoint::{step_setpoint, SpeedLimits};
