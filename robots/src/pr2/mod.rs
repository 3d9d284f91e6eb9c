//! PR2: the data of the arms (and, as the robots issue grows, base, head, torso, topics, sim
//! parameters and the robot-specific words).

mod arm;

pub use arm::{arm_chain, NEUTRAL, TORSO_LIFT_RANGE};
