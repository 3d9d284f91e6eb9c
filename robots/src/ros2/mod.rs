//! The ROS 2 side of robots.md §8 (feature `ros2`): the participant, the messages, the machine
//! topics, the backend of ros2 configs. Nothing here knows the VM; `words::serve` binds it to the
//! machines.

mod backend;
mod client;
mod machine_topics;
mod msgs;
mod participant;
mod server;

pub use backend::build as build_backend;
pub use client::{parse_flight_state, Ros2Link, Ros2Part};
pub use machine_topics::{drain, machine_topic, EStopTopic, MachineTopics, RemoteMachines, ESTOP_TOPIC, MATCH_WAIT};
pub use msgs::*;
pub use participant::{participant_builder, ros_name, test_domain, NetworkChoice, RosNode, RosResult};
pub use ros2_client::{MessageInfo, Publisher, Subscription};
pub use server::{SimServer, CONTROL_TOPIC};
