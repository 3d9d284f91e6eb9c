//! §10 test 60: every message of §8.2 serialises to the bytes PyPI `rosbags` wrote
//! (`golden/make_golden.py`), and those bytes deserialise to the same value.
#![cfg(feature = "ros2")]

use back_robots::ros2::*;
use serde::{de::DeserializeOwned, Serialize};
use std::fmt::Debug;

fn golden(name: &str) -> Vec<u8> {
    let path = format!("{}/tests/golden/{name}.cdr", env!("CARGO_MANIFEST_DIR"));
    std::fs::read(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn check<M: Serialize + DeserializeOwned + PartialEq + Debug>(name: &str, m: M) {
    let want = golden(name);
    let ours = to_cdr(&m).expect("serialises");
    assert_eq!(ours, want, "{name}: our CDR differs from rosbags'");
    let back: M = from_cdr(&want).expect("deserialises");
    assert_eq!(back, m, "{name}: rosbags' bytes read back differently");
}

fn time() -> Time {
    Time { sec: 1_700_000_000, nanosec: 123_456_789 }
}

fn header(frame: &str) -> Header {
    Header { stamp: time(), frame_id: frame.into() }
}

fn pose() -> Pose {
    Pose { position: Point { x: 0.75, y: 0.25, z: 0.0 }, orientation: Quaternion { x: 0.0, y: 1.0, z: 0.0, w: 0.0 } }
}

fn twist() -> Twist {
    Twist { linear: Vector3 { x: 0.3, y: 0.0, z: 0.0 }, angular: Vector3 { x: 0.0, y: 0.0, z: 0.5 } }
}

fn array<const N: usize>(f: impl Fn(usize) -> f64) -> [f64; N] {
    std::array::from_fn(f)
}

#[test]
fn scalar_and_std_messages_match_rosbags() {
    check("Time", time());
    check("Header", header("base"));
    check("String", StringMsg { data: "0.02 setGridSize xUp".into() });
    check("Float64", Float64 { data: 0.5 });
    check("Float32", Float32 { data: 0.25 });
    check("Bool", Bool { data: true });
    check("UInt16", UInt16 { data: 4097 });
    check("Empty", Empty::default());
}

#[test]
fn geometry_messages_match_rosbags() {
    check("Point", Point { x: 0.1, y: -0.2, z: 0.3 });
    check("Vector3", Vector3 { x: 1.5, y: -2.5, z: 3.25 });
    check("Quaternion", Quaternion { x: 0.0, y: 1.0, z: 0.0, w: 0.0 });
    check("Pose", pose());
    check("PoseStamped", PoseStamped { header: header("base"), pose: pose() });
    check("Twist", twist());
}

#[test]
fn sensor_and_nav_messages_match_rosbags() {
    check(
        "JointState",
        JointState {
            header: header(""),
            name: vec!["left_s0".into(), "left_s1".into()],
            position: vec![0.1, -0.2],
            velocity: vec![0.0, 0.5],
            effort: vec![],
        },
    );
    check(
        "Range",
        Range {
            header: header("left_hand_range"),
            radiation_type: Range::INFRARED,
            field_of_view: 0.05,
            min_range: 0.04,
            max_range: 0.4,
            range: 0.2082593,
            variance: 0.0,
        },
    );
    check(
        "Image",
        Image {
            header: header("left_hand_camera"),
            height: 2,
            width: 3,
            encoding: "bgr8".into(),
            is_bigendian: 0,
            step: 9,
            data: (0..18).collect(),
        },
    );
    check(
        "Imu",
        Imu {
            header: header("imu"),
            orientation: Quaternion::default(),
            orientation_covariance: array(|i| i as f64 * 0.1),
            angular_velocity: Vector3 { x: 0.01, y: 0.02, z: 0.03 },
            angular_velocity_covariance: array(|i| 0.0 - i as f64 * 0.1),
            linear_acceleration: Vector3 { x: 0.0, y: 0.0, z: 9.81 },
            linear_acceleration_covariance: array(|i| i as f64 * 0.5),
        },
    );
    check(
        "Odometry",
        Odometry {
            header: header("odom"),
            child_frame_id: "base_footprint".into(),
            pose: PoseWithCovariance {
                pose: Pose { position: Point { x: 1.0, y: 0.0, z: 0.0 }, orientation: Quaternion::default() },
                covariance: Covariance36(array(|i| i as f64 / 100.0)),
            },
            twist: TwistWithCovariance { twist: twist(), covariance: Covariance36(array(|i| 0.0 - i as f64 / 100.0)) },
        },
    );
}

#[test]
fn machine_state_matches_rosbags() {
    check(
        "MachineState",
        MachineState {
            stamp: time(),
            machine: "baxter_left".into(),
            robot_kind: "baxter".into(),
            paused: false,
            estop: false,
            zero_g: true,
            movement_state: "STOPPED".into(),
            call_stack: vec!["while".into(), "<repl>".into()],
            data_stack: vec!["1".into(), "\"a\"".into()],
            received_programs: 3,
            words_version: 7,
            words: vec!["xUp".into(), "zUp".into()],
            state_string: "target 0.75 0.25 0\ntrue 0.75 0.25 0".into(),
        },
    );
}

#[test]
fn a_truncated_or_foreign_message_is_an_error_not_a_panic() {
    let bytes = golden("PoseStamped");
    for cut in 0..bytes.len() {
        let _ = from_cdr::<PoseStamped>(&bytes[..cut]);
    }
    assert!(from_cdr::<PoseStamped>(&bytes[..10]).is_err());
    assert!(from_cdr::<Pose>(&[0x00, 0x07, 0, 0]).is_err());
}
