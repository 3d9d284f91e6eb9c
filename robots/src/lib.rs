//! Robot word packs, the simulator and the ROS 2 backend (robots.md): capability traits behind
//! one limiter chain, configs, kinematics, the simulated world, the Baxter, Aibo, drone and PR2
//! packs, and (feature `ros2`) the DDS participant, messages, machine topics, the ROS 2 backend
//! of every capability and `back sim`'s server.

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
