"""Writes the golden CDR bytes of robots.md §8.2's messages with an independent serializer.

PyPI `rosbags` (ROS2_JAZZY type store) serialises the sample values below; robots/tests/
ros2_messages.rs builds the same values with our serde structs and compares byte for byte.
Run once, by hand, and commit the .cdr files:

    python3 -m venv /tmp/rb && /tmp/rb/bin/pip install rosbags
    /tmp/rb/bin/python robots/tests/golden/make_golden.py
"""

from pathlib import Path

import numpy as np
from rosbags.typesys import Stores, get_typestore, get_types_from_msg

HERE = Path(__file__).parent
ts = get_typestore(Stores.ROS2_JAZZY)
machine_state = (HERE.parent.parent / "msg" / "MachineState.msg").read_text()
ts.register(get_types_from_msg(machine_state, "back_msgs/msg/MachineState"))
T = ts.types

time = T["builtin_interfaces/msg/Time"](sec=1700000000, nanosec=123456789)
def header(frame):
    return T["std_msgs/msg/Header"](stamp=time, frame_id=frame)
point = T["geometry_msgs/msg/Point"](x=0.1, y=-0.2, z=0.3)
vector3 = T["geometry_msgs/msg/Vector3"](x=1.5, y=-2.5, z=3.25)
quaternion = T["geometry_msgs/msg/Quaternion"](x=0.0, y=1.0, z=0.0, w=0.0)
pose = T["geometry_msgs/msg/Pose"](
    position=T["geometry_msgs/msg/Point"](x=0.75, y=0.25, z=0.0), orientation=quaternion)
twist = T["geometry_msgs/msg/Twist"](
    linear=T["geometry_msgs/msg/Vector3"](x=0.3, y=0.0, z=0.0),
    angular=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.5))
f64s = lambda v: np.array(v, dtype=np.float64)

samples = {
    "Time": (time, "builtin_interfaces/msg/Time"),
    "Header": (header("base"), "std_msgs/msg/Header"),
    "String": (T["std_msgs/msg/String"](data="0.02 setGridSize xUp"), "std_msgs/msg/String"),
    "Float64": (T["std_msgs/msg/Float64"](data=0.5), "std_msgs/msg/Float64"),
    "Float32": (T["std_msgs/msg/Float32"](data=0.25), "std_msgs/msg/Float32"),
    "Bool": (T["std_msgs/msg/Bool"](data=True), "std_msgs/msg/Bool"),
    "UInt16": (T["std_msgs/msg/UInt16"](data=4097), "std_msgs/msg/UInt16"),
    "Empty": (T["std_msgs/msg/Empty"](), "std_msgs/msg/Empty"),
    "Point": (point, "geometry_msgs/msg/Point"),
    "Vector3": (vector3, "geometry_msgs/msg/Vector3"),
    "Quaternion": (quaternion, "geometry_msgs/msg/Quaternion"),
    "Pose": (pose, "geometry_msgs/msg/Pose"),
    "PoseStamped": (T["geometry_msgs/msg/PoseStamped"](header=header("base"), pose=pose),
                    "geometry_msgs/msg/PoseStamped"),
    "Twist": (twist, "geometry_msgs/msg/Twist"),
    "JointState": (T["sensor_msgs/msg/JointState"](
        header=header(""), name=["left_s0", "left_s1"], position=f64s([0.1, -0.2]),
        velocity=f64s([0.0, 0.5]), effort=f64s([])), "sensor_msgs/msg/JointState"),
    "Range": (T["sensor_msgs/msg/Range"](
        header=header("left_hand_range"), radiation_type=1, field_of_view=0.05, min_range=0.04,
        max_range=0.4, range=0.2082593, variance=0.0), "sensor_msgs/msg/Range"),
    "Image": (T["sensor_msgs/msg/Image"](
        header=header("left_hand_camera"), height=2, width=3, encoding="bgr8", is_bigendian=0,
        step=9, data=np.arange(18, dtype=np.uint8)), "sensor_msgs/msg/Image"),
    "Imu": (T["sensor_msgs/msg/Imu"](
        header=header("imu"), orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
        orientation_covariance=f64s([i * 0.1 for i in range(9)]),
        angular_velocity=T["geometry_msgs/msg/Vector3"](x=0.01, y=0.02, z=0.03),
        angular_velocity_covariance=f64s([-i * 0.1 for i in range(9)]),
        linear_acceleration=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=9.81),
        linear_acceleration_covariance=f64s([i * 0.5 for i in range(9)])), "sensor_msgs/msg/Imu"),
    "Odometry": (T["nav_msgs/msg/Odometry"](
        header=header("odom"), child_frame_id="base_footprint",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](
            pose=T["geometry_msgs/msg/Pose"](
                position=T["geometry_msgs/msg/Point"](x=1.0, y=0.0, z=0.0),
                orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)),
            covariance=f64s([i / 100 for i in range(36)])),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](
            twist=twist, covariance=f64s([-i / 100 for i in range(36)]))), "nav_msgs/msg/Odometry"),
    "MachineState": (T["back_msgs/msg/MachineState"](
        stamp=time, machine="baxter_left", robot_kind="baxter", paused=False, estop=False,
        zero_g=True, movement_state="STOPPED", call_stack=["while", "<repl>"],
        data_stack=["1", '"a"'], received_programs=3, words_version=7, words=["xUp", "zUp"],
        state_string="target 0.75 0.25 0\ntrue 0.75 0.25 0"), "back_msgs/msg/MachineState"),
}

for name, (msg, typename) in samples.items():
    (HERE / f"{name}.cdr").write_bytes(bytes(ts.serialize_cdr(msg, typename)))
    print(name, len(bytes(ts.serialize_cdr(msg, typename))))
