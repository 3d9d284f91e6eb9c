//! PR2: the data of the arms (and, as the robots issue grows, base, head, torso, topics, sim
//! parameters and the robot-specific words).

mod arm;

pub use arm::{arm_chain, NEUTRAL, TORSO_LIFT_RANGE};

/// The torso lift a simulated PR2 starts at: at the lowest lift (0.0115 m) home is out of reach
/// of the rounded chain (a kinematics test pins it), from 0.05 m it is reachable.
pub const START_LIFT: f64 = 0.05;

/// The head's pan axis in `base_link` with the torso lifted by `lift` (§7.7):
/// `torso_lift_link` (−0.05, 0, 0.739675 + lift) plus (−0.01707, 0, 0.38145).
pub fn head_pan_axis(lift: f64) -> [f64; 3] {
    [-0.06707, 0.0, 1.121125 + lift]
}
