//! More acceptance tests of robots.md §10 on a simulated Baxter: pushing the arm, the speed
//! bound, zero-G at start, the host interrupt, the wrist camera, mail to busy and paused
//! machines, determinism and paths. (Tests 2-8, 10-12, 14-15, 17-20, 24-25, 27 and 51 are Back
//! files in `tests/back/baxter_left`, run through `back test --robot baxter_left`.)
#![allow(clippy::unwrap_used)]

mod common;
use back_robots::sim::PartModel;
use common::*;
use std::sync::atomic::Ordering;

fn arm<R>(s: &back_robots::words::RobotSession, name: &str, f: impl FnOnce(&back_robots::sim::ArmSim) -> R) -> R {
    let w = s.world.as_ref().unwrap().lock().unwrap();
    let PartModel::Arm(a) = &w.parts[w.part_index(name).unwrap()].model else { panic!("{name} is an arm") };
    f(a)
}

fn busy_for(s: &mut back_robots::words::RobotSession, seconds: f64) {
    let e = s.run_stepped(seconds);
    assert!(e.is_empty(), "{e:?}");
}

#[test]
fn a_pushed_arm_moves_back_and_a_tug_opens_the_gripper() {
    // §10 test 16.
    let mut s = session("baxter_left", None);
    assert!(run(&mut s, 0, "0.1 0 0 simDisplace 0.05 waitForSeconds movementState", 1.0).is_empty());
    assert_eq!(stack(&s, 0).last().unwrap().as_str(), Some("MOVING"));
    assert!(run(&mut s, 0, "0.001 setW1GoThresh waitUntilAtCurrentPosition", 5.0).is_empty());
    arm(&s, "baxter_left", |a| {
        assert!((a.ee.truth.translation.vector - a.ee.target.translation.vector).norm() <= 0.001)
    });

    let mut s = session("baxter_left", None);
    assert!(run(&mut s, 0, "closeGripper waitUntilGripperNotMoving", 5.0).is_empty());
    s.submit(0, "<t>", "waitForTugThenOpenGripper 1").unwrap();
    busy_for(&mut s, 1.0);
    let k = 0;
    s.world.as_ref().unwrap().lock().unwrap().displace(k, [0.0, 0.04, 0.0]);
    busy_for(&mut s, 1.0);
    assert!(s.busy(), "a 4 cm push is within the armed threshold (5 cm)");
    assert_eq!(arm(&s, "baxter_left", |a| a.gripper.as_ref().unwrap().command), 0.0);
    s.world.as_ref().unwrap().lock().unwrap().displace(k, [0.0, 0.06, 0.0]);
    busy_for(&mut s, 1.0);
    assert!(!s.busy(), "a 6 cm tug ends the wait");
    assert_eq!(arm(&s, "baxter_left", |a| a.gripper.as_ref().unwrap().command), 100.0);
    assert_eq!(num(stack(&s, 0).last().unwrap()), 1.0);
}

#[test]
fn a_move_is_never_faster_than_max_speed_times_the_ratio() {
    // §10 test 22: 0.2 m at ratio 0.5 of 0.5 m/s.
    let mut s = session("baxter_left", None);
    let begin = s.world.as_ref().unwrap().lock().unwrap().traces[0].len();
    let e =
        run(&mut s, 0, "0.2 setGridSize xUp 0.3 waitForSeconds truePose currentPose waitUntilAtCurrentPosition", 5.0);
    assert!(e.is_empty(), "{e:?}");
    let st = stack(&s, 0);
    let (truth, target) = (pose(&st[0]), pose(&st[1]));
    assert!((target[0] - truth[0]) > 0.1, "mid-move the true pose lags the target: {truth:?} {target:?}");
    let w = s.world.as_ref().unwrap().lock().unwrap();
    let trace = &w.traces[0][begin..];
    let fastest = trace
        .windows(2)
        .map(|p| (p[1].pose.translation.vector - p[0].pose.translation.vector).norm() / (p[1].time - p[0].time))
        .fold(0.0, f64::max);
    assert!(fastest <= 0.25 + 1e-9 && fastest > 0.249, "{fastest}");
}

#[test]
fn zero_g_at_start_comes_from_the_config() {
    // §10 test 24 (the rest of it is in waits_and_poses.back).
    let text = "name = \"floppy\"\nkind = \"baxter\"\nbackend = \"sim\"\nside = \"left\"\nzero_g_at_start = true\n";
    let mut s = session_from_configs(&[("floppy.toml", text)], None);
    assert!(run(&mut s, 0, "zeroG", 1.0).is_empty());
    assert_eq!(num(stack(&s, 0).last().unwrap()), 1.0);
}

#[test]
fn the_host_interrupt_flag_set_from_another_thread_is_the_estop() {
    // §10 test 34.
    let (mut s, outs) = session_captured("baxter", None);
    s.submit(0, "<t>", "0.2 setGridSize xUp waitUntilAtCurrentPosition").unwrap();
    s.submit(1, "<t>", "0.2 setGridSize xUp waitUntilAtCurrentPosition").unwrap();
    busy_for(&mut s, 0.2);
    let flag = s.interrupt_handle();
    std::thread::spawn(move || flag.store(true, Ordering::SeqCst)).join().unwrap();
    let events = s.run_stepped(0.05);
    assert!(events.iter().any(|e| matches!(e, back_robots::words::Event::EStop)), "{events:?}");
    assert!(s.machines.iter().all(|m| m.is_paused()));
    for out in &outs {
        assert!(out.text().contains("E-STOP"), "{}", out.text());
    }
    let held: Vec<_> = ["baxter_left", "baxter_right"].iter().map(|n| arm(&s, n, |a| a.ee.truth)).collect();
    for _ in 0..50 {
        s.step_world();
    }
    for (n, before) in ["baxter_left", "baxter_right"].iter().zip(&held) {
        assert_eq!(arm(&s, n, |a| a.ee.truth), *before, "{n} holds");
    }
    s.machines[0].clear_stacks();
    assert_eq!(run(&mut s, 0, "xUp", 1.0), ["`xUp`: e-stop is engaged; run `estopReset` first"]);
    s.machines[0].clear_stacks();
    assert!(run(&mut s, 0, "estopReset xUp", 1.0).is_empty());
}

/// Subscribes the wrist camera of machine `i` (as a frame consumer such as the vision words do).
fn subscribe(s: &back_robots::words::RobotSession, i: usize, on: bool) {
    let r = s.robot(i);
    r.borrow().handles.camera.clone().unwrap().set_subscribed(on).unwrap();
}

fn take_frames(s: &back_robots::words::RobotSession, i: usize) -> Vec<std::sync::Arc<back_robots::capability::Frame>> {
    let r = s.robot(i);
    let frames = r.borrow().handles.camera.clone().unwrap().take_frames().unwrap();
    frames
}

#[test]
fn a_subscribed_camera_gives_thirty_pose_annotated_frames_a_second_and_none_without() {
    // §10 test 41.
    let mut s = session("baxter_left", None);
    for _ in 0..100 {
        s.step_world();
    }
    assert!(take_frames(&s, 0).is_empty(), "nothing is rendered without a subscriber");
    subscribe(&s, 0, true);
    let t0 = s.time();
    for _ in 0..100 {
        s.step_world();
    }
    let frames = take_frames(&s, 0);
    assert_eq!(frames.len(), 30);
    let offset = s.robot(0).borrow().handles.camera.clone().unwrap().hand_offset().unwrap();
    let w = s.world.as_ref().unwrap().lock().unwrap();
    for f in &frames {
        assert_eq!((f.width, f.height, f.bgr.len()), (640, 400, 640 * 400 * 3));
        assert!(f.stamp >= t0 - 1e-9 && f.stamp < t0 + 1.0, "{}", f.stamp);
        assert!(((f.stamp / 0.01).round() * 0.01 - f.stamp).abs() < 1e-9, "stamped with a tick's sim time");
        let truth = w.traces[0].iter().find(|t| (t.time - f.stamp).abs() < 1e-9).unwrap().pose;
        assert_eq!(f.ee_pose, truth);
        assert!((f.camera_pose.to_homogeneous() - (truth * offset).to_homogeneous()).norm() < 1e-12);
    }
    drop(w);
    subscribe(&s, 0, false);
    for _ in 0..100 {
        s.step_world();
    }
    assert!(take_frames(&s, 0).is_empty());
}

/// The next frame machine 0's camera renders.
fn next_frame(s: &mut back_robots::words::RobotSession) -> std::sync::Arc<back_robots::capability::Frame> {
    for _ in 0..10 {
        s.step_world();
        if let Some(f) = take_frames(s, 0).pop() {
            return f;
        }
    }
    panic!("no frame within 10 ticks");
}

/// The centroid (u, v) of the pixels of one BGR colour.
fn centroid(f: &back_robots::capability::Frame, rgb: [u8; 3]) -> [f64; 2] {
    let (mut su, mut sv, mut n) = (0.0, 0.0, 0.0);
    for (k, px) in f.bgr.chunks(3).enumerate() {
        if px == [rgb[2], rgb[1], rgb[0]] {
            su += (k % f.width as usize) as f64;
            sv += (k / f.width as usize) as f64;
            n += 1.0;
        }
    }
    assert!(n > 100.0, "the block is in view ({n} pixels)");
    [su / n, sv / n]
}

#[test]
fn a_block_under_the_camera_appears_where_the_model_projects_it_and_moves_with_the_arm() {
    // §10 test 42.
    let mut s = session("baxter_left", None);
    subscribe(&s, 0, true);
    let f = next_frame(&mut s);
    // Put a 4 cm × 4 cm × 5 cm block where the image centre's ray meets the table.
    let surface = s.world.as_ref().unwrap().lock().unwrap().scene.table.as_ref().unwrap().surface_z;
    let r = f.model.ray(320.0, 200.0);
    let d = f.camera_pose.rotation * nalgebra::Vector3::new(r[0], r[1], r[2]);
    let o = f.camera_pose.translation.vector;
    let t = (surface - o.z) / d.z;
    let (x, y) = (o.x + d.x * t, o.y + d.y * t);
    s.world.as_ref().unwrap().lock().unwrap().spawn_box("probe", [0.04, 0.04, 0.05], x, y, 0.0).unwrap();
    let top = nalgebra::Point3::new(x, y, surface + 0.05);
    take_frames(&s, 0);
    let before = next_frame(&mut s);
    let c0 = centroid(&before, [200, 40, 40]);
    let p = before.camera_pose.inverse() * top;
    let expected = before.model.pixel([p.x, p.y, p.z]).unwrap();
    assert!((c0[0] - expected[0]).hypot(c0[1] - expected[1]) <= 2.0, "{c0:?} {expected:?}");
    // 1 cm in +x moves the block image by 0.01 / (μy t) rows, t = camera height above the top.
    let height = before.camera_pose.translation.z - top.z;
    assert!(run(&mut s, 0, "0.001 setW1GoThresh 0.01 setGridSize xUp waitUntilAtCurrentPosition comeToStop", 5.0)
        .is_empty());
    take_frames(&s, 0);
    let after = next_frame(&mut s);
    let c1 = centroid(&after, [200, 40, 40]);
    let rows = 0.01 / (after.model.mu[1] * height);
    assert!((c1[1] - c0[1] - rows).abs() <= 1.0, "moved {} rows, expected {rows}", c1[1] - c0[1]);
    assert!((c1[0] - c0[0]).abs() <= 1.0, "{c0:?} {c1:?}");
}

#[test]
fn a_config_without_a_camera_has_no_camera_words() {
    // §10 test 43.
    let text =
        "name = \"blind\"\nkind = \"baxter\"\nbackend = \"sim\"\nside = \"left\"\n[capabilities]\ncamera = false\n";
    let mut s = session_from_configs(&[("blind.toml", text)], None);
    assert_eq!(run(&mut s, 0, "trueCameraPose", 1.0), ["`trueCameraPose`: config `blind` has no camera capability"]);
}

#[test]
fn mail_runs_inside_a_busy_loop_and_resumes_a_paused_machine() {
    // §10 test 49.
    let mut s = session("baxter", None);
    s.submit(1, "<t>", "0 \"n\" store ( n 200 < ) ( n 1 + \"n\" store ) while").unwrap();
    busy_for(&mut s, 0.2);
    let at_send = num(s.machines[1].variable("n").unwrap());
    assert!(at_send > 0.0 && at_send < 200.0, "{at_send}");
    s.submit(0, "<t>", "\"n \\\"seen\\\" store\" \"baxter_right\" sendProgram").unwrap();
    busy_for(&mut s, 60.0);
    let seen = num(s.machines[1].variable("seen").unwrap());
    assert!(seen >= at_send && seen < 200.0, "the program ran inside the loop: {seen}");
    assert_eq!(num(s.machines[1].variable("n").unwrap()), 200.0, "and the loop went on");

    s.submit(1, "<t>", "1 pause 2").unwrap();
    busy_for(&mut s, 1.0);
    assert!(s.machines[1].is_paused());
    s.submit(0, "<t>", "\"3\" \"baxter_right\" sendProgram").unwrap();
    busy_for(&mut s, 1.0);
    assert!(!s.machines[1].is_paused());
    let st: Vec<f64> = stack(&s, 1).iter().map(num).collect();
    assert_eq!(st, [1.0, 3.0, 2.0], "the mail ran, then the rest of the paused program");
}

/// §9.2's raster on a fresh session: the readings and every true-pose sample.
fn raster_run() -> (Vec<f64>, Vec<(f64, [f64; 7])>) {
    let mut s = session("baxter_left", Some("raster"));
    let e = run(&mut s, 0, include_str!("fixtures/raster_scan.back"), 600.0);
    assert!(e.is_empty(), "{e:?}");
    let readings = stack(&s, 0).iter().map(num).collect();
    let w = s.world.as_ref().unwrap().lock().unwrap();
    let trace = w.traces[0].iter().map(|t| (t.time, back_robots::kinematics::pose_from_isometry(&t.pose))).collect();
    (readings, trace)
}

#[test]
fn the_raster_scan_is_bit_identical_run_to_run() {
    // §10 test 74.
    let (r1, t1) = raster_run();
    let (r2, t2) = raster_run();
    assert_eq!(r1.len(), 121);
    assert!(t1.len() > 1000);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&r1), bits(&r2));
    assert_eq!(t1.len(), t2.len());
    for (a, b) in t1.iter().zip(&t2) {
        assert_eq!(a.0.to_bits(), b.0.to_bits());
        assert_eq!(bits(&a.1), bits(&b.1));
    }
}

#[test]
fn paths_are_followed_in_order_interpolated_and_need_their_marker() {
    // §10 test 75.
    let mut s = session("baxter_left", None);
    let poses = "0.45 0.70 0.05 0 1 0 0 createEEPose \"A\" store
        0.50 0.70 0.05 0 1 0 0 createEEPose \"B\" store
        0.50 0.75 0.05 0 1 0 0 createEEPose \"C\" store";
    assert!(run(&mut s, 0, poses, 1.0).is_empty());
    let e = run(&mut s, 0, "0.001 setW1GoThresh endArgs endArgs A B C reversePath followPath", 30.0);
    assert!(e.is_empty(), "{e:?}");
    assert!(stack(&s, 0).is_empty());
    // The true pose passes A, then B, then C.
    let w = s.world.as_ref().unwrap().lock().unwrap();
    let visits: Vec<usize> = w.traces[0]
        .iter()
        .filter_map(|t| {
            let p = t.pose.translation.vector;
            [[0.45, 0.70], [0.50, 0.70], [0.50, 0.75]]
                .iter()
                .position(|q| (p.x - q[0]).hypot(p.y - q[1]) < 0.0011 && (p.z - 0.05).abs() < 0.0011)
        })
        .collect();
    drop(w);
    let mut order = visits.clone();
    order.dedup();
    assert_eq!(order, [0, 1, 2], "{visits:?}");

    assert!(run(&mut s, 0, "1 0.01 endArgs A B interpolatePath", 1.0).is_empty());
    let st = stack(&s, 0);
    assert_eq!(st.len(), 6);
    for (k, v) in st.iter().enumerate() {
        let p = pose(v);
        assert!((p[0] - (0.45 + 0.01 * k as f64)).abs() < 1e-9 && (p[1] - 0.70).abs() < 1e-12, "{k}: {p:?}");
    }
    s.machines[0].clear_stacks();
    let e = run(&mut s, 0, "A B followPath", 1.0);
    assert_eq!(e.len(), 1);
    assert!(e[0].starts_with("`followPath`"), "{e:?}");
    assert_eq!(stack(&s, 0).len(), 2, "the poses are back on the stack");
}

#[test]
fn sim_place_object_moves_a_resting_object_and_refuses_a_held_one() {
    let mut s = session("baxter_left", Some("raster.toml"));
    let e = run(&mut s, 0, "0.6 0.4 0.5 \"block\" simPlaceObject \"block\" simObjectPose", 1.0);
    assert!(e.is_empty(), "{e:?}");
    let p = top_pose(&s, 0);
    s.machines[0].clear_stacks();
    assert!((p[0] - 0.6).abs() < 1e-12 && (p[1] - 0.4).abs() < 1e-12 && (p[2] + 0.172).abs() < 1e-12, "{p:?}");
    let yaw = 2.0 * p[5].atan2(p[6]);
    assert!((yaw - 0.5).abs() < 1e-9, "{p:?}");
    for (text, want) in [
        ("0.6 0.4 0 \"nothing\" simPlaceObject", "no object named `nothing`"),
        ("0.6 nan 0 \"block\" simPlaceObject", "y"),
        ("0.6 0.4 \"x\" \"block\" simPlaceObject", "expected three numbers and a name"),
    ] {
        let e = run(&mut s, 0, text, 1.0);
        assert!(e.len() == 1 && e[0].contains("simPlaceObject") && e[0].contains(want), "{text}: {e:?}");
        assert!(!stack(&s, 0).is_empty(), "the arguments stay: {text}");
        s.machines[0].clear_stacks();
    }
    // Grasped (the gripper closes on it where it now rests), it cannot be placed.
    let e = run(
        &mut s,
        0,
        "0.6 0.4 0.2163 0 1 0 0 createEEPose assumePose waitUntilAtCurrentPosition openGripper \
         waitUntilGripperNotMoving touchDown closeGripper waitUntilGripperNotMoving isGripperGripping",
        20.0,
    );
    assert!(e.is_empty(), "{e:?}");
    assert_eq!(num(stack(&s, 0).last().unwrap()), 1.0, "holding the block");
    s.machines[0].clear_stacks();
    let e = run(&mut s, 0, "0.5 0.5 0 \"block\" simPlaceObject", 1.0);
    assert!(e.len() == 1 && e[0].contains("`block` is in a gripper"), "{e:?}");
}
