//! `back sim` in one process, a Back machine with `--backend ros2` in another, over real DDS on
//! loopback (robots.md §8.4, §8.5; §10 tests 26, 35, 63 and the issue's end-to-end and fault
//! tests). The same programs run in-process on the simulator for reference.
#![cfg(feature = "ros2")]

#[path = "common/ros2.rs"]
mod ros2_common;

use back_robots::ros2::{drain, test_domain, JointState, PoseStamped, StringMsg, CONTROL_TOPIC};
use ros2_common::{collect, wait_line, Back, Peer};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// `back ARGS… -e PROGRAM`, to its end: (status, stdout lines, stderr).
fn run(args: &[&str], program: &str) -> (bool, Vec<String>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_back"))
        .args(args)
        .args(["-e", program])
        .env("HOME", std::env::temp_dir())
        .stdin(Stdio::null())
        .output()
        .expect("back runs");
    let stdout = String::from_utf8_lossy(&out.stdout).lines().map(str::to_string).collect();
    (out.status.success(), stdout, String::from_utf8_lossy(&out.stderr).to_string())
}

fn numbers(line: &str) -> Vec<f64> {
    line.split_whitespace().filter_map(|w| w.parse().ok()).collect()
}

/// The simulator serving `robot` on `domain`, and a note of its start on stderr.
fn sim(robot: &str, domain: &str, hooks: bool) -> Back {
    let mut args = vec!["sim", "--robot", robot, "--domain", domain];
    if hooks {
        args.push("--test-hooks");
    }
    Back::start(&args)
}

const BAXTER_PROGRAM: &str = "0.001 setW1GoThresh 0.02 setGridSize xUp yUp waitUntilAtCurrentPosition truePose print \
     eeRange print closeGripper waitUntilGripperNotMoving gripperPosition print isGripperGripping print \
     openGripper waitUntilGripperNotMoving gripperPosition print movementState print";

#[test]
fn a_baxter_arm_moves_grips_and_ranges_over_dds_as_it_does_in_process() {
    let domain = test_domain().to_string();
    let _sim = sim("baxter_left", &domain, false);
    let (ok, remote, err) = run(&["--robot", "baxter_left", "--backend", "ros2", "--domain", &domain], BAXTER_PROGRAM);
    assert!(ok, "{remote:?}\n{err}");
    let (ok, local, err) = run(&["--robot", "baxter_left", "--fast"], BAXTER_PROGRAM);
    assert!(ok, "{local:?}\n{err}");
    assert_eq!(remote.len(), 6, "{remote:?}");
    // The true pose reached the moved target (within w1GoThresh = 1 mm) on both.
    let (r, l) = (numbers(&remote[0]), numbers(&local[0]));
    for i in 0..3 {
        assert!((r[i] - l[i]).abs() < 2e-3, "true pose over DDS {r:?}, in process {l:?}");
    }
    // The range reading travels as a float32.
    assert!((numbers(&remote[1])[0] - numbers(&local[1])[0]).abs() < 1e-4, "{} vs {}", remote[1], local[1]);
    // Closed on nothing: 0 % and not gripping; open again: 100 %.
    assert_eq!(&remote[2..5], &local[2..5]);
    assert_eq!(remote[2..5], ["0.0", "0", "100.0"]);
    assert_eq!(remote[5], "STOPPED");
}

#[test]
fn a_drone_takes_off_flies_a_square_and_lands_over_dds() {
    let domain = test_domain().to_string();
    let _sim = sim("pidrone", &domain, false);
    let program = "1 setSpeed armMotors takeoff flightState print eeRange print 0.5 setGridSize \
         xUp waitUntilAtCurrentPosition yUp waitUntilAtCurrentPosition truePose print \
         xDown waitUntilAtCurrentPosition yDown waitUntilAtCurrentPosition land disarmMotors \
         flightState print truePose print";
    let (ok, out, err) = run(&["--robot", "pidrone", "--backend", "ros2", "--domain", &domain], program);
    assert!(ok, "{out:?}\n{err}");
    assert_eq!(out.len(), 5, "{out:?}");
    assert_eq!(out[0], "FLYING");
    let altitude = numbers(&out[1])[0];
    let corner = numbers(&out[2]);
    assert!((corner[0] - 0.5).abs() < 0.035 && (corner[1] - 0.5).abs() < 0.035, "{corner:?}");
    assert!((altitude - corner[2]).abs() < 0.02, "range {altitude} while flying at {}", corner[2]);
    assert_eq!(out[3], "DISARMED");
    let landed = numbers(&out[4]);
    assert!(landed[0].abs() < 0.035 && landed[1].abs() < 0.035 && landed[2].abs() < 0.02, "{landed:?}");
}

/// A client REPL driving `baxter_left` over ROS 2 on `domain`.
fn client(domain: &str) -> Back {
    Back::start(&["--robot", "baxter_left", "--backend", "ros2", "--domain", domain])
}

#[test]
fn a_killed_sim_is_reported_stale_and_the_machine_commands_nothing_further() {
    let domain = test_domain();
    let d = domain.to_string();
    let mut sim = sim("baxter_left", &d, false);
    let peer = Peer::new(domain);
    let targets = peer.node.subscription::<PoseStamped>("/robot/limb/left/target_pose", false).expect("subscription");
    let mut c = client(&d);
    let rx = c.lines();
    let mut seen = vec![];
    c.line("0.3 setGridSize yDown \"moving\" print");
    assert!(wait_line(&rx, "moving", Duration::from_secs(15), &mut seen).is_some(), "{seen:?}");
    std::thread::sleep(Duration::from_millis(300));
    let killed = Instant::now();
    sim.kill();
    let stale = wait_line(&rx, "robot commanded to stop", Duration::from_secs(5), &mut seen);
    let stale = stale.unwrap_or_else(|| panic!("no stale notice: {seen:?}"));
    // state_timeout_s is 0.5 s after the last state: the notice comes within it, a tick or two
    // and the REPL's own output path (a starved sim may have gone quiet before the kill).
    let after = stale.duration_since(killed);
    assert!(after < Duration::from_millis(1500), "stale after {after:?}");
    // The one stop command went out; from then on nothing.
    std::thread::sleep(Duration::from_millis(200));
    drain(&targets, "target_pose");
    std::thread::sleep(Duration::from_secs(1));
    assert!(drain(&targets, "target_pose").0.is_empty(), "commands after the robot went stale");
    // Words that need state fail with the stale error; the machine stays usable.
    c.line("truePose");
    let m = wait_line(&rx, "has no state on /robot/limb/left/endpoint_pose", Duration::from_secs(5), &mut seen);
    assert!(m.is_some(), "{seen:?}");
    c.line("20 22 + print");
    assert!(wait_line(&rx, "42", Duration::from_secs(5), &mut seen).is_some(), "{seen:?}");
}

#[test]
fn frozen_state_stops_the_arm_and_fresh_state_brings_it_back() {
    let domain = test_domain();
    let d = domain.to_string();
    let _sim = sim("baxter_left", &d, true);
    let peer = Peer::new(domain);
    let control = peer.node.publisher::<StringMsg>(CONTROL_TOPIC, 8).expect("publisher");
    assert!(peer.node.wait_for_subscriber(&control, Duration::from_secs(10)), "the sim has no control topic");
    let mut c = client(&d);
    let rx = c.lines();
    let mut seen = vec![];
    c.line("truePose \"fresh\" print");
    assert!(wait_line(&rx, "fresh", Duration::from_secs(15), &mut seen).is_some(), "{seen:?}");
    let frozen = Instant::now();
    control.publish(StringMsg { data: "freeze_state baxter_left 1".into() }).expect("publish");
    let stale = wait_line(&rx, "robot commanded to stop", Duration::from_secs(5), &mut seen).expect("stale notice");
    assert!(stale.duration_since(frozen) < Duration::from_millis(1500), "{:?}", stale.duration_since(frozen));
    for word in ["truePose", "xUp", "waitUntilAtCurrentPosition"] {
        c.line(word);
        let e = wait_line(
            &rx,
            &format!("`{word}`: config `baxter_left` has no state on"),
            Duration::from_secs(5),
            &mut seen,
        );
        assert!(e.is_some(), "{word}: {seen:?}");
    }
    control.publish(StringMsg { data: "freeze_state baxter_left 0".into() }).expect("publish");
    assert!(
        wait_line(&rx, "state on /robot/limb/left/endpoint_pose again", Duration::from_secs(5), &mut seen).is_some()
    );
    c.line("clearData truePose eePosePX \"back\" print");
    assert!(wait_line(&rx, "back", Duration::from_secs(5), &mut seen).is_some(), "{seen:?}");
}

#[test]
fn publish_commands_off_sends_nothing_on_the_command_topics() {
    let domain = test_domain();
    let d = domain.to_string();
    let _sim = sim("baxter_left", &d, false);
    let peer = Peer::new(domain);
    let targets = peer.node.subscription::<PoseStamped>("/robot/limb/left/target_pose", false).expect("subscription");
    let joints = peer.node.subscription::<JointState>("/robot/limb/left/joint_command", false).expect("subscription");
    let speeds = peer
        .node
        .subscription::<back_robots::ros2::Float64>("/robot/limb/left/set_speed_ratio", false)
        .expect("subscription");
    let mut c = client(&d);
    let rx = c.lines();
    let mut seen = vec![];
    c.line("publishCommandsOff \"off\" print");
    assert!(wait_line(&rx, "off", Duration::from_secs(15), &mut seen).is_some(), "{seen:?}");
    std::thread::sleep(Duration::from_millis(300));
    drain(&targets, "t");
    drain(&joints, "j");
    drain(&speeds, "s");
    // 100 ticks of moves.
    c.line("0.01 setGridSize 0.3 setSpeed ( xUp yUp 0.01 waitForSeconds ) 100 replicateWord \"moved\" print");
    assert!(wait_line(&rx, "moved", Duration::from_secs(15), &mut seen).is_some(), "{seen:?}");
    std::thread::sleep(Duration::from_millis(300));
    let counts = (drain(&targets, "t").0.len(), drain(&joints, "j").0.len(), drain(&speeds, "s").0.len());
    assert_eq!(counts, (0, 0, 0), "target_pose, joint_command, speed_ratio messages while commands were off");
    c.line("publishCommandsOn");
    let end = Instant::now() + Duration::from_secs(5);
    let mut resumed = 0;
    while resumed == 0 && Instant::now() < end {
        resumed += drain(&targets, "t").0.len();
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(resumed > 0, "publishCommandsOn resumed nothing");
}

/// robots.md §9.2: 121 range readings on a 10 cm grid, left on the data stack.
const RASTER: &str = "0.55 0.45 0.083 0 1 0 0 createEEPose \"rasterStart\" store \
    ( 0.001 setW1GoThresh 0.01 setGridSize quarterImpulse rasterStart assumePose comeToStop \
      ( ( eeRange xUp waitUntilAtCurrentPosition ) 10 replicateWord eeRange \
        ( xDown ) 10 replicateWord yUp waitUntilAtCurrentPosition ) 11 replicateWord ) \"rasterScan\" store \
    rasterScan";

#[test]
fn the_dissertation_raster_over_dds_reads_what_the_in_process_sim_reads() {
    let domain = test_domain().to_string();
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/scenes/raster.toml");
    let _sim = Back::start(&["sim", "--robot", "baxter_left", "--scene", scene, "--domain", &domain]);
    let remote_args = ["--robot", "baxter_left", "--scene", scene, "--backend", "ros2", "--domain", &domain, "--stack"];
    let (ok, remote, err) = run(&remote_args, RASTER);
    assert!(ok, "{err}");
    let (ok, local, err) = run(&["--robot", "baxter_left", "--scene", scene, "--fast", "--stack"], RASTER);
    assert!(ok, "{err}");
    let read = |v: &[String]| -> Vec<f64> { v.iter().map(|l| l.parse().expect("a reading")).collect() };
    let (remote, local) = (read(&remote), read(&local));
    assert_eq!((remote.len(), local.len()), (121, 121));
    for (i, (r, l)) in remote.iter().zip(&local).enumerate() {
        assert!((r - l).abs() <= 2e-3, "reading {i}: {r} over DDS, {l} in process");
    }
    // The block is seen over DDS too: 16 readings on its top.
    assert_eq!(remote.iter().filter(|r| (**r - 0.205).abs() < 2e-3).count(), 16);
}

#[test]
fn a_message_of_the_wrong_type_on_a_robot_topic_is_rejected_with_a_logged_error() {
    let domain = test_domain();
    let d = domain.to_string();
    let peer = Peer::new(domain);
    // Someone publishes strings, and then a pose with a NaN, on the arm's heartbeat topic.
    let strings = peer.node.publisher::<StringMsg>("/robot/limb/left/endpoint_pose", 8).expect("publisher");
    let poses = peer.node.publisher::<PoseStamped>("/robot/limb/left/endpoint_pose", 8).expect("publisher");
    let mut c = client(&d);
    let rx = c.lines();
    let mut seen = vec![];
    let end = Instant::now() + Duration::from_secs(15);
    let mut rejected = false;
    while !rejected && Instant::now() < end {
        let _ = strings.publish(StringMsg { data: "not a pose".into() });
        let mut bad = PoseStamped::default();
        bad.pose.position.x = f64::NAN;
        let _ = poses.publish(bad);
        rejected = wait_line(&rx, "rejected", Duration::from_millis(200), &mut seen).is_some();
    }
    assert!(rejected, "{seen:?}");
    // Nothing it rejected counts as state: the arm has none, and the machine still works.
    c.line("truePose");
    assert!(
        wait_line(&rx, "has no state on /robot/limb/left/endpoint_pose", Duration::from_secs(5), &mut seen).is_some()
    );
    c.line("20 22 + print");
    assert!(wait_line(&rx, "42", Duration::from_secs(5), &mut seen).is_some(), "{seen:?}");
}

/// robots.md §9.4 on `pr2_base`, then the torso (§10 test 72), each machine printing what it
/// measured with a label.
const PR2: &str = r#"1.0 0.0 0.0 moveBase waitUntilAtCurrentPosition
"1.0 0.0 0.75 lookAt waitUntilHeadAtTarget" "pr2_head" sendProgram
"assumeBeeHome waitUntilAtCurrentPosition 0.05 setGridSize zDown waitUntilAtCurrentPosition" "pr2_left_arm" sendProgram
"assumeBeeHome waitUntilAtCurrentPosition 0.05 setGridSize zDown waitUntilAtCurrentPosition" "pr2_right_arm" sendProgram
"pr2_head" waitUntilMachineIdle "pr2_left_arm" waitUntilMachineIdle "pr2_right_arm" waitUntilMachineIdle
"0.1 torsoSetTarget waitUntilTorsoAtCurrentPosition" "pr2_torso" sendProgram "pr2_torso" waitUntilMachineIdle
1.5 waitForSeconds
"base " truePose eePosePX 4 toFixed + " " + truePose eePosePY 4 toFixed + print
"\"head \" headPan 4 toFixed + \" \" + headTilt 4 toFixed + print" "pr2_head" sendProgram "pr2_head" waitUntilMachineIdle
"\"torso \" trueTorsoPosition 4 toFixed + print" "pr2_torso" sendProgram "pr2_torso" waitUntilMachineIdle
"\"left \" truePose eePosePZ 4 toFixed + print" "pr2_left_arm" sendProgram "pr2_left_arm" waitUntilMachineIdle
"\"right \" truePose eePosePZ 4 toFixed + print" "pr2_right_arm" sendProgram "pr2_right_arm" waitUntilMachineIdle
"#;

/// The labelled figures a PR2 run printed.
fn labelled(lines: &[String]) -> std::collections::BTreeMap<String, Vec<f64>> {
    lines
        .iter()
        .filter_map(|l| {
            let (label, rest) = l.split_once(' ')?;
            Some((label.to_string(), numbers(rest)))
        })
        .collect()
}

#[test]
fn the_pr2_drives_its_base_head_arms_and_torso_over_dds_as_in_process() {
    let domain = test_domain().to_string();
    let _sim = sim("pr2", &domain, false);
    let (ok, remote, err) = run(&["--robot", "pr2", "--backend", "ros2", "--domain", &domain], PR2);
    assert!(ok, "{remote:?}\n{err}");
    let (ok, local, err) = run(&["--robot", "pr2", "--fast"], PR2);
    assert!(ok, "{local:?}\n{err}");
    let (r, l) = (labelled(&remote), labelled(&local));
    eprintln!("over DDS {r:?}\nin process {l:?}");
    for key in ["base", "head", "torso", "left", "right"] {
        assert!(r.contains_key(key) && l.contains_key(key), "{key}: {remote:?} / {local:?}");
    }
    // The base stops within the P controller's 5 mm of (1, 0).
    assert!((r["base"][0] - 1.0).abs() <= 5e-3 && r["base"][1].abs() <= 5e-3, "{:?}", r["base"]);
    for (key, tol) in [("head", 0.01), ("torso", 0.005), ("left", 2e-3), ("right", 2e-3)] {
        for (a, b) in r[key].iter().zip(&l[key]) {
            assert!((a - b).abs() <= tol, "{key}: {:?} over DDS, {:?} in process", r[key], l[key]);
        }
    }
}

#[test]
fn the_aibo_walks_turns_and_sends_its_joints_over_dds() {
    let domain = test_domain();
    let d = domain.to_string();
    let _sim = sim("aibo", &d, false);
    let peer = Peer::new(domain);
    let joints = peer.node.subscription::<JointState>("/aibo/joint_command", true).expect("subscription");
    let program = "dogMotorsOn dogStandUp dogComeToStop 0.25 dogWalkMeters dogWaitUntilGaitDone \
         1.5707963267949 dogTurnRadians dogWaitUntilGaitDone 45 dogHeadPanTo dogSendMotorState dogComeToStop \
         dogBodyPose print dogDistanceFarSnout print";
    let joints = collect(joints);
    let (ok, remote, err) = run(&["--robot", "aibo", "--backend", "ros2", "--domain", &d], program);
    let sent = joints.finish();
    assert!(ok, "{remote:?}\n{err}");
    let (ok, local, err) = run(&["--robot", "aibo", "--fast"], program);
    assert!(ok, "{local:?}\n{err}");
    let (r, l) = (numbers(&remote[0]), numbers(&local[0]));
    for i in 0..7 {
        assert!((r[i] - l[i]).abs() < 0.01, "body pose over DDS {r:?}, in process {l:?}");
    }
    // The robot walked on until the stop arrived: its IR sees the wall within a few millimetres.
    assert!((numbers(&remote[1])[0] - numbers(&local[1])[0]).abs() < 0.01, "{remote:?} / {local:?}");
    // §10 test 71: the head pan went out in radians.
    let pan = sent.iter().rev().find_map(|m| m.name.iter().position(|n| n == "HeadPan").map(|i| m.position[i]));
    assert!(pan.is_some_and(|p| (p - std::f64::consts::FRAC_PI_4).abs() < 1e-6), "{pan:?}");
}

#[test]
fn baxters_lights_and_face_go_out_on_their_topics() {
    let domain = test_domain();
    let d = domain.to_string();
    let _sim = sim("baxter_left", &d, false);
    let peer = Peer::new(domain);
    let red =
        peer.node.subscription::<back_robots::ros2::Float32>("/robot/sonar/head_sonar/lights/set_red_level", true);
    let face = peer.node.subscription::<back_robots::ros2::Image>("/robot/xdisplay", true);
    let (red, face) = (red.expect("subscription"), face.expect("subscription"));
    let (red, face) = (collect(red), collect(face));
    let program = "0.5 waitForSeconds 50 setRedHalo happyFace 0.5 waitForSeconds \"shown\" print";
    let (ok, out, err) = run(&["--robot", "baxter_left", "--backend", "ros2", "--domain", &d], program);
    let reds: Vec<f32> = red.finish().into_iter().map(|m| m.data).collect();
    let faces: Vec<_> = face.finish().into_iter().map(|m| (m.width, m.height, m.encoding, m.data.len())).collect();
    assert!(ok && out == ["shown"], "{out:?}\n{err}");
    assert_eq!(reds, [50.0]);
    assert_eq!(faces, [(1024, 600, "bgr8".to_string(), 1024 * 600 * 3)]);
}

#[test]
fn wrist_camera_frames_over_dds_fill_the_vision_stream_with_their_poses() {
    let domain = test_domain().to_string();
    let _sim = sim("baxter_left", &domain, false);
    let program =
        "\"baxter_left_camera\" lf.setCamera activateSensorStreaming 2 waitForSeconds deactivateSensorStreaming \
         streamImageBufferSize print 0 streamSetImageBufferCurrentIdx streamPoseForCurrentImage print truePose print";
    let (ok, out, err) = run(&["--robot", "baxter_left", "--backend", "ros2", "--domain", &domain], program);
    assert!(ok, "{out:?}\n{err}");
    // The sim renders at 30 Hz while someone listens (slower in a debug build); the frames
    // come over as bgr8 Images and keep the arm's pose.
    let frames: usize = out[0].parse().expect("a count");
    assert!((5..=61).contains(&frames), "{frames} frames in 2 s");
    assert_eq!(out[1], out[2], "the frame's pose is the arm's true pose");
}

#[test]
fn an_ardrone_takes_off_moves_and_lands_over_dds() {
    let domain = test_domain().to_string();
    let _sim = sim("ardrone", &domain, false);
    let program = "arDroneTakeoff flightState print 1.0 setGridSize xUp waitUntilAtCurrentPosition arDroneLand \
         flightState print truePose print";
    let (ok, out, err) = run(&["--robot", "ardrone", "--backend", "ros2", "--domain", &domain], program);
    assert!(ok, "{out:?}\n{err}");
    assert_eq!(out[0], "FLYING", "{out:?}");
    let landed = numbers(&out[2]);
    assert!((landed[0] - 1.0).abs() < 0.03 && landed[1].abs() < 0.03 && landed[2].abs() < 0.03, "{out:?}");
}
