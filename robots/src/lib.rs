//! Robot word packs, the simulator and the ROS 2 backend (robots.md). Built so far: the
//! kinematics of the arms (chains, forward kinematics, damped-least-squares IK), the arm data
//! of Baxter and the PR2, the shared movement pieces (error type, fence, setpoint integrator,
//! movement state machine) and the scene files; the rest arrives with the robots issue.

pub mod aibo;
pub mod baxter;
pub mod capability;
pub mod config;
pub mod drone;
pub mod kinematics;
pub mod pr2;
#[cfg(feature = "ros2")]
pub mod ros2;
mod side;
pub mod sim;
pub mod words;

pub use side::Side;
