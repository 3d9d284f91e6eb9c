//! Robot word packs, the simulator and the ROS 2 backend (filled in by the robots issue).
