# The state of one Back machine, published on /back/<name>/state at most 10 times a second
# (robots.md §8.3). DDS type back_msgs::msg::dds_::MachineState_.
builtin_interfaces/Time stamp
string machine
string robot_kind
bool paused
bool estop
bool zero_g
string movement_state
# top first
string[] call_stack
# bottom first, the repr of each item
string[] data_stack
uint64 received_programs
uint32 words_version
# every word and variable name; empty unless words_version changed or a second has passed
string[] words
# target and true pose, errors: one line each
string state_string
