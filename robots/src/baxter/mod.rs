//! Baxter: the data of the two arms (and, as the robots issue grows, named poses, topics, sim
//! parameters and the robot-specific words).

mod arm;

pub use arm::{arm_chain, ee_chain, DEFAULT_HAND_TO_EE, NEUTRAL};
