//! Acceptance tests of robots.md §9.4 and §10 tests 32, 67 and 72 on the simulated PR2
//! (`--robot pr2` on `pr2_room.toml`, stepped clock): base, head, torso and both arms.
#![allow(clippy::unwrap_used)]

mod common;
use back_lang::Value;
use back_robots::words::RobotSession;
use common::*;

const BASE: usize = 0;
const HEAD: usize = 1;
const LEFT: usize = 2;
const RIGHT: usize = 3;
const TORSO: usize = 4;

const LEFT_HOME: [f64; 3] = [0.55, 0.2, 0.85];
const RIGHT_HOME: [f64; 3] = [0.55, -0.2, 0.85];

fn pr2() -> RobotSession {
    let s = session("pr2", None);
    let names: Vec<&str> = s.machines.iter().map(|m| m.name()).collect();
    assert_eq!(names, ["pr2_base", "pr2_head", "pr2_left_arm", "pr2_right_arm", "pr2_torso"]);
    s
}

/// Runs `text` on machine `i` to its end (no errors), returns what it pushed, and clears the
/// machine.
fn query(s: &mut RobotSession, i: usize, text: &str) -> Vec<Value> {
    let errs = run(s, i, text, 30.0);
    assert!(errs.is_empty(), "`{text}`: {errs:?}");
    let st = stack(s, i);
    s.machines[i].clear_stacks();
    st
}

/// Runs `text` on machine `i`, expects one error naming `word`, the data stack as before the
/// word (`before` items), and the machine paused; then clears it.
fn expect_error(s: &mut RobotSession, i: usize, text: &str, word: &str, before: usize) -> String {
    let errs = run(s, i, text, 1.0);
    assert_eq!(errs.len(), 1, "`{text}`: {errs:?}");
    assert!(errs[0].contains(word), "`{text}`: {errs:?}");
    assert!(s.machines[i].is_paused(), "`{text}` leaves the machine paused");
    assert_eq!(stack(s, i).len(), before, "`{text}`: the data stack is restored");
    s.machines[i].clear_stacks();
    errs[0].clone()
}

/// Steps the world alone (every machine idle) for `secs`.
fn settle(s: &mut RobotSession, secs: f64) {
    for _ in 0..(secs * 100.0).round() as usize {
        s.step_world();
    }
}

fn yaw(p: &[f64; 7]) -> f64 {
    2.0 * p[5].atan2(p[6])
}

#[test]
fn the_pr2_program_drives_looks_and_lowers_both_arms() {
    let mut s = pr2();
    let program = r#"1.0 0.0 0.0 moveBase waitUntilAtCurrentPosition
"1.0 0.0 0.75 lookAt waitUntilHeadAtTarget" "pr2_head" sendProgram
"assumeBeeHome waitUntilAtCurrentPosition 0.05 setGridSize zDown waitUntilAtCurrentPosition" "pr2_left_arm" sendProgram
"assumeBeeHome waitUntilAtCurrentPosition 0.05 setGridSize zDown waitUntilAtCurrentPosition" "pr2_right_arm" sendProgram
"pr2_head" waitUntilMachineIdle "pr2_left_arm" waitUntilMachineIdle "pr2_right_arm" waitUntilMachineIdle"#;
    let errs = run(&mut s, BASE, program, 60.0);
    assert!(errs.is_empty(), "{errs:?}");
    assert!(!s.busy(), "every machine ran to its end");
    // The waits end within their thresholds; the parts then converge onto their targets.
    settle(&mut s, 1.0);
    let b = pose(&query(&mut s, BASE, "odomPose")[0]);
    assert!((b[0] - 1.0).abs() <= 0.005 && b[1].abs() <= 0.005 && b[2].abs() < 1e-12, "{b:?}");
    assert!(yaw(&b).abs() <= 0.005, "{b:?}");
    // §7.7: the pan axis at (−0.06707, 0, 1.121125 + lift) in base_link.
    let h = back_robots::pr2::head_pan_axis(back_robots::pr2::START_LIFT);
    let (x, y, z) = (1.0, 0.0, 0.75);
    let pan = (y - h[1]).atan2(x - h[0]);
    let tilt = (h[2] - z).atan2(((x - h[0]) * (x - h[0]) + (y - h[1]) * (y - h[1])).sqrt());
    let st = query(&mut s, HEAD, "headPan headTilt");
    let (p, t) = (num(&st[0]), num(&st[1]));
    assert!((p - pan).abs() <= 0.01 && (t - tilt).abs() <= 0.01, "pan {p} tilt {t}, expected {pan} {tilt}");
    for (i, home) in [(LEFT, LEFT_HOME), (RIGHT, RIGHT_HOME)] {
        let t = pose(&query(&mut s, i, "truePose")[0]);
        let want = [home[0], home[1], home[2] - 0.05];
        for k in 0..3 {
            assert!((t[k] - want[k]).abs() < 1e-6, "arm {i}: {t:?}");
        }
        // The orientation is home's (gripper down), up to sign.
        let q = [0.0, std::f64::consts::FRAC_1_SQRT_2, 0.0, std::f64::consts::FRAC_1_SQRT_2];
        let dot: f64 = (0..4).map(|k| t[3 + k] * q[k]).sum();
        assert!((dot.abs() - 1.0).abs() < 1e-6, "arm {i}: {t:?}");
    }
}

#[test]
fn base_twists_are_limited_and_expire_after_half_a_second() {
    let mut s = pr2();
    let e = expect_error(&mut s, BASE, "1.0 baseSendXVel", "baseSendXVel", 1);
    assert!(e.contains("0.6"), "{e}");
    let e = expect_error(&mut s, BASE, "zUp", "zUp", 0);
    assert!(e.contains("moves only in x, y and yaw"), "{e}");
    let e = expect_error(&mut s, BASE, "0.1 setGridSize oXUp", "oXUp", 0);
    assert!(e.contains("pr2_base"), "{e}");
    let t0 = s.time();
    assert!(query(&mut s, BASE, "0.3 baseSendXVel").is_empty());
    settle(&mut s, 0.5);
    let p = pose(&query(&mut s, BASE, "odomPose")[0]);
    assert!((s.time() - t0 - 0.5).abs() < 1e-9);
    assert!((p[0] - 0.15).abs() <= 0.001 && p[1].abs() < 1e-12, "{p:?}");
    // Then it stops, and the target stays where the base is.
    settle(&mut s, 1.0);
    let st = query(&mut s, BASE, "odomPose currentPose");
    let (q, c) = (pose(&st[0]), pose(&st[1]));
    assert!((q[0] - p[0]).abs() < 1e-12, "{q:?}");
    assert!((c[0] - q[0]).abs() < 1e-12, "{c:?}");
}

#[test]
fn a_turning_twist_rotates_the_base_counter_clockwise() {
    let mut s = pr2();
    assert!(query(&mut s, BASE, "0.2 0 0.5 baseSendTwist").is_empty());
    settle(&mut s, 1.0);
    let p = pose(&query(&mut s, BASE, "odomPose")[0]);
    assert!((yaw(&p) - 0.25).abs() < 1e-9, "{p:?}");
    // The path bends to +y (base-frame x rotated by the yaw).
    assert!(p[1] > 0.0 && (p[0].hypot(p[1]) - 0.1).abs() < 0.001, "{p:?}");
    // A re-sent twist replaces the old one; baseStopTwist ends it at once.
    assert!(query(&mut s, BASE, "0.3 baseSendYVel baseStopTwist").is_empty());
    settle(&mut s, 0.5);
    let q = pose(&query(&mut s, BASE, "odomPose")[0]);
    assert!((q[0] - p[0]).abs() < 1e-12 && (q[1] - p[1]).abs() < 1e-12, "{q:?}");
}

#[test]
fn the_torso_rises_while_the_arms_hold_their_grippers_on_target() {
    let mut s = pr2();
    let t0 = s.time();
    let errs = run(&mut s, TORSO, "0.1 torsoSetTarget waitUntilTorsoAtCurrentPosition trueTorsoPosition", 20.0);
    assert!(errs.is_empty(), "{errs:?}");
    let lift = num(stack(&s, TORSO).last().unwrap());
    s.machines[TORSO].clear_stacks();
    assert!((lift - 0.1).abs() <= 0.005, "{lift}");
    // 5 cm at 0.013 m/s, less the 5 mm tolerance.
    let t = s.time() - t0;
    assert!((t - 0.045 / 0.013).abs() <= 0.02, "{t}");
    let w = s.world.as_ref().unwrap().lock().unwrap();
    for (i, home) in [(LEFT, LEFT_HOME), (RIGHT, RIGHT_HOME)] {
        let k = w.part_index(if i == LEFT { "pr2_left_arm" } else { "pr2_right_arm" }).unwrap();
        let trace = &w.traces[k];
        assert!(trace.len() > 300, "{}", trace.len());
        for sample in trace {
            let p = sample.pose.translation.vector;
            let d = ((p.x - home[0]).powi(2) + (p.y - home[1]).powi(2) + (p.z - home[2]).powi(2)).sqrt();
            assert!(d <= 0.001, "arm {i} {d} m off its target at {}", sample.time);
        }
    }
}

#[test]
fn torso_words_and_limits() {
    let mut s = pr2();
    let st = query(&mut s, TORSO, "targetTorsoPosition trueTorsoPosition");
    assert_eq!((num(&st[0]), num(&st[1])), (0.05, 0.05));
    let st = query(
        &mut s,
        TORSO,
        "torsoUp targetTorsoPosition 0.02 setTorsoGridSize torsoDown torsoDown targetTorsoPosition",
    );
    assert!((num(&st[0]) - 0.06).abs() < 1e-12 && (num(&st[1]) - 0.02).abs() < 1e-12, "{st:?}");
    expect_error(&mut s, TORSO, "0.4 torsoSetTarget", "torsoSetTarget", 1);
    expect_error(&mut s, TORSO, "nan torsoSetTarget", "torsoSetTarget", 1);
    expect_error(&mut s, TORSO, "0 setTorsoGridSize", "setTorsoGridSize", 1);
    let st = query(&mut s, TORSO, "targetTorsoPosition");
    assert!((num(&st[0]) - 0.02).abs() < 1e-12);
    // The torso words are the torso's: the head has none.
    expect_error(&mut s, HEAD, "torsoUp", "torsoUp", 0);
}

#[test]
fn head_limits_and_look_at() {
    let mut s = pr2();
    expect_error(&mut s, HEAD, "3.0 headPanTo", "headPanTo", 1);
    expect_error(&mut s, HEAD, "2.0 headTiltTo", "headTiltTo", 1);
    // Straight above the pan axis: no pan points at it.
    let h = back_robots::pr2::head_pan_axis(back_robots::pr2::START_LIFT);
    expect_error(&mut s, HEAD, &format!("{} {} 2.0 lookAt", h[0], h[1]), "lookAt", 3);
    // Close to the base and low: the tilt would pass its 1.29 rad limit.
    expect_error(&mut s, HEAD, "0.1 0 0 lookAt", "lookAt", 3);
    let st = query(&mut s, HEAD, "headPan headTilt");
    assert_eq!((num(&st[0]), num(&st[1])), (0.0, 0.0), "refused targets move nothing");
    // A point to the left: pan π/4 at 2.0 rad/s reaches it in 0.4 s.
    let t0 = s.time();
    let text = format!("{} {} {} lookAt waitUntilHeadAtTarget headPan headTilt", h[0] + 1.0, h[1] + 1.0, h[2]);
    let errs = run(&mut s, HEAD, &text, 5.0);
    assert!(errs.is_empty(), "{errs:?}");
    let st = stack(&s, HEAD);
    assert!((num(&st[0]) - std::f64::consts::FRAC_PI_4).abs() <= 0.01 && num(&st[1]).abs() <= 0.01, "{st:?}");
    assert!((s.time() - t0 - 0.39).abs() <= 0.015, "{}", s.time() - t0);
    s.machines[HEAD].clear_stacks();
    let st = query(&mut s, HEAD, "0.1 setHeadGridSize panUp tiltUp tiltUp");
    assert!(st.is_empty());
    settle(&mut s, 1.0);
    let st = query(&mut s, HEAD, "headPan headTilt");
    assert!(
        (num(&st[0]) - (std::f64::consts::FRAC_PI_4 + 0.1)).abs() < 1e-9 && (num(&st[1]) - 0.2).abs() < 1e-9,
        "{st:?}"
    );
}

#[test]
fn move_base_is_refused_outside_the_fence_and_without_finite_numbers() {
    let mut s = pr2();
    expect_error(&mut s, BASE, "6.0 0 0 moveBase", "moveBase", 3);
    expect_error(&mut s, BASE, "nan 0 0 moveBase", "moveBase", 3);
    let st = query(&mut s, BASE, "0 0 1.5707963267948966 moveBase waitUntilAtCurrentPosition odomPose");
    let p = pose(&st[0]);
    assert!(p[0].abs() < 1e-9 && p[1].abs() < 1e-9, "{p:?}");
}

#[test]
fn waiting_for_another_machine_to_be_idle_returns_when_its_program_ends() {
    // §10 test 50.
    let mut s = pr2();
    let t0 = s.time();
    let st = query(
        &mut s,
        BASE,
        "\"2.0 waitForSeconds\" \"pr2_head\" sendProgram \"pr2_head\" waitUntilMachineIdle simTime",
    );
    let t = num(st.last().unwrap()) - t0;
    assert!((t - 2.0).abs() <= 0.02, "{t}");
}
