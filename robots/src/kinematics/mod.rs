//! Serial chains, forward kinematics and damped-least-squares IK (robots.md §7.2): pure maths,
//! used by the simulator, the limiter's reachability check and the ROS 2 backend.

mod chain;
mod head;
mod ik;
mod pose;

pub use chain::{Chain, Joint, JointKind, KinematicsError};
pub use head::look_at;
pub use ik::{solve, solve_from_seeds, IkParams, IkSolution};
pub use pose::{isometry_from_pose, origin, pose_from_isometry};
