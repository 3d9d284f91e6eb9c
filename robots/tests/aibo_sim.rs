//! Acceptance tests of robots.md §9.5 and §10 tests 68 and 71 (its non-ROS parts) on the
//! simulated Aibo (`aibo` on `room.toml`, stepped clock), and the dog words' error cases.
#![allow(clippy::unwrap_used)]

mod common;
use back_lang::Value;
use back_robots::words::RobotSession;
use common::*;

/// The numbers of an aiboPose compound.
fn aibo_pose(v: &Value) -> Vec<f64> {
    v.as_list().expect("an aiboPose").elems.iter().map(num).collect()
}

/// Runs `text`, expects exactly one error naming `word`, and checks the restore rule (the data
/// stack as before the word, given as reprs) and that the machine paused; then clears it.
fn expect_error(s: &mut RobotSession, text: &str, word: &str, before: &[&str]) -> String {
    let errs = run(s, 0, text, 1.0);
    assert_eq!(errs.len(), 1, "`{text}`: {errs:?}");
    assert!(errs[0].contains(word), "`{text}`: {errs:?}");
    assert!(s.machines[0].is_paused(), "`{text}` leaves the machine paused");
    let reprs: Vec<String> = stack(s, 0).iter().map(Value::repr).collect();
    assert_eq!(reprs, before, "`{text}`: the data stack is restored");
    s.machines[0].clear_stacks();
    errs[0].clone()
}

/// The true joints (degrees).
fn true_joints(s: &mut RobotSession) -> Vec<f64> {
    assert!(run(s, 0, "dogTruePose", 0.0).is_empty());
    let p = aibo_pose(stack(s, 0).last().unwrap());
    s.machines[0].clear_stacks();
    p
}

const HEAD_PAN: usize = 13;

#[test]
fn the_aibo_walk_goes_out_turns_and_comes_back() {
    let mut s = session("aibo", None);
    let program = "dogMotorsOn dogStandUp dogComeToStop
        1 dogWalkMeters dogWaitUntilGaitDone dogBodyPose dogDistanceFarSnout
        3.14159265358979 dogTurnRadians dogWaitUntilGaitDone 1 dogWalkMeters dogWaitUntilGaitDone
        45 dogHeadPanTo dogSendMotorState dogComeToStop";
    let errs = run(&mut s, 0, program, 60.0);
    assert!(errs.is_empty(), "{errs:?}");
    assert!(!s.busy(), "the program ran to its end");
    let st = stack(&s, 0);
    assert_eq!(st.len(), 2, "{st:?}");
    let after_first = pose(&st[0]);
    assert!((after_first[0] - 1.0).abs() < 1e-6, "{after_first:?}");
    assert!(after_first[1].abs() < 1e-6, "{after_first:?}");
    assert!((after_first[2] - 0.20).abs() < 1e-9, "standing height: {after_first:?}");
    // The wall at x = 1.5; the IR starts 0.05 ahead of the pivot at body x + 0.10.
    let far = num(&st[1]);
    assert!((far - 0.35).abs() < 1e-6, "{far}");
    s.machines[0].clear_stacks();
    assert!(run(&mut s, 0, "dogBodyPose", 0.0).is_empty());
    let end = top_pose(&s, 0);
    s.machines[0].clear_stacks();
    assert!(end[0].abs() < 1e-6 && end[1].abs() < 1e-6, "back at the start: {end:?}");
    // Facing −x: the yaw quaternion is (0, 0, ±1, 0).
    assert!(end[3].abs() < 1e-6 && end[4].abs() < 1e-6, "{end:?}");
    assert!((end[5].abs() - 1.0).abs() < 1e-6 && end[6].abs() < 1e-6, "{end:?}");
    let j = true_joints(&mut s);
    assert!((j[HEAD_PAN] - 45.0).abs() <= 1.0, "{j:?}");
}

#[test]
fn walking_and_turning_take_the_documented_times() {
    let mut s = session("aibo", None);
    assert!(run(&mut s, 0, "dogMotorsOn dogStandUp dogComeToStop", 20.0).is_empty());
    let t0 = s.time();
    assert!(run(&mut s, 0, "0.5 dogWalkMeters dogWaitUntilGaitDone", 20.0).is_empty());
    let t = s.time() - t0;
    assert!((t - 6.0).abs() <= 0.02, "0.5 m takes 6 s: {t}");
    let t0 = s.time();
    assert!(run(&mut s, 0, "1.5707963267948966 dogTurnRadians dogWaitUntilGaitDone dogBodyPose", 20.0).is_empty());
    let t = s.time() - t0;
    assert!((t - 2.5).abs() <= 0.02, "a quarter turn takes 2.5 s: {t}");
    let p = top_pose(&s, 0);
    s.machines[0].clear_stacks();
    // Counter-clockwise: yaw +π/2, quaternion z = sin(π/4).
    assert!((p[5] - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-6, "{p:?}");
    // Walking backwards after the turn goes along −y.
    assert!(run(&mut s, 0, "-2 dogWalkSeconds dogWaitUntilGaitDone dogBodyPose", 20.0).is_empty());
    let q = top_pose(&s, 0);
    s.machines[0].clear_stacks();
    assert!((q[0] - 0.5).abs() < 1e-6 && (q[1] + 2.0 / 12.0).abs() < 1e-6, "{q:?}");
}

#[test]
fn dog_postures_accelerometer_and_ranges() {
    let mut s = session("aibo", None);
    assert!(run(&mut s, 0, "dogMotorsOn dogStandUp dogComeToStop dogBodyPose", 20.0).is_empty());
    assert!((top_pose(&s, 0)[2] - 0.20).abs() < 1e-9);
    s.machines[0].clear_stacks();
    assert!(run(&mut s, 0, "dogSitDown dogComeToStop dogBodyPose", 20.0).is_empty());
    assert!((top_pose(&s, 0)[2] - 0.14).abs() < 1e-9);
    s.machines[0].clear_stacks();
    assert!(run(&mut s, 0, "dogLayDown dogComeToStop dogBodyPose", 20.0).is_empty());
    assert!((top_pose(&s, 0)[2] - 0.08).abs() < 1e-9);
    s.machines[0].clear_stacks();
    assert!(run(&mut s, 0, "dogAccelerometerX dogAccelerometerY dogAccelerometerZ", 0.0).is_empty());
    let a: Vec<f64> = stack(&s, 0).iter().map(num).collect();
    assert_eq!(a, vec![0.0, 0.0, 9.81]);
    s.machines[0].clear_stacks();
    // At the start the wall at x = 1.5 is 1.35 m ahead of the snout IRs: beyond the near one's
    // reach (it reads its maximum), inside the far one's.
    assert!(run(&mut s, 0, "dogStandUp dogComeToStop dogDistanceNearSnout dogDistanceFarSnout", 20.0).is_empty());
    let r: Vec<f64> = stack(&s, 0).iter().map(num).collect();
    assert_eq!(r, vec![0.5, 1.35]);
    s.machines[0].clear_stacks();
}

#[test]
fn aibo_pose_compounds_and_accessors() {
    let mut s = session("aibo", None);
    let text = "1 2 3 4 5 6 7 8 9 10 11 12 -13 14 15 16 17 -18 dogCreatePose dup aiboPoseHeadPan \
                swap 20 setAiboPoseHeadPan aiboPoseHeadPan";
    assert!(run(&mut s, 0, text, 0.0).is_empty());
    let st: Vec<f64> = stack(&s, 0).iter().map(num).collect();
    assert_eq!(st, vec![14.0, 20.0]);
    s.machines[0].clear_stacks();
    // The intended pose takes an 18-number compound inside the limits, nothing else.
    expect_error(&mut s, "( 1 2 3 ) dogSetIntendedPose", "dogSetIntendedPose", &["( 1 2 3 )"]);
    expect_error(&mut s, "\"a\" dogSetIntendedPose", "dogSetIntendedPose", &["\"a\""]);
    assert!(run(
        &mut s,
        0,
        "dogIntendedPose 17 setAiboPoseHeadPan dogSetIntendedPose dogIntendedPose aiboPoseHeadPan",
        0.0
    )
    .is_empty());
    assert_eq!(num(stack(&s, 0).last().unwrap()), 17.0);
    s.machines[0].clear_stacks();
}

#[test]
fn dog_errors_leave_everything_as_it_was() {
    let mut s = session("aibo", None);
    // §10 test 71: out of HeadPan's −93..93.
    let e = expect_error(&mut s, "200 dogHeadPanTo", "dogHeadPanTo", &["200"]);
    assert!(e.contains("HeadPan"), "{e}");
    // The intended pose did not change.
    assert!(run(&mut s, 0, "dogIntendedPose aiboPoseHeadPan", 0.0).is_empty());
    assert_eq!(num(stack(&s, 0).last().unwrap()), 0.0);
    s.machines[0].clear_stacks();
    // §10 test 71: sending with the motors off.
    let e = expect_error(&mut s, "dogMotorsOff dogSendMotorState", "dogSendMotorState", &[]);
    assert!(e.contains("motors"), "{e}");
    // Gait words need the motors on and the stand posture.
    expect_error(&mut s, "1 dogWalkMeters", "dogWalkMeters", &["1"]);
    assert!(run(&mut s, 0, "dogMotorsOn", 0.0).is_empty());
    let e = expect_error(&mut s, "1 dogWalkMeters", "dogWalkMeters", &["1"]);
    assert!(e.contains("stand"), "{e}");
    // Non-finite and non-number arguments.
    expect_error(&mut s, "nan dogHeadPanTo", "dogHeadPanTo", &["nan"]);
    expect_error(&mut s, "\"a\" dogHeadPanTo", "dogHeadPanTo", &["\"a\""]);
    expect_error(&mut s, "nan dogWalkMeters", "dogWalkMeters", &["nan"]);
    expect_error(&mut s, "0 dogSetPoseGridSize", "dogSetPoseGridSize", &["0"]);
    // A relative move past a limit and a grid step past it.
    expect_error(&mut s, "90 dogHeadPanBy 10 dogHeadPanBy", "dogHeadPanBy", &["10"]);
    assert!(run(&mut s, 0, "dogIntendedPose aiboPoseHeadPan", 0.0).is_empty());
    assert_eq!(num(stack(&s, 0).last().unwrap()), 90.0);
    s.machines[0].clear_stacks();
    expect_error(&mut s, "dogHeadPanUp dogHeadPanUp", "dogHeadPanUp", &[]);
    // The gait words on another robot are the WrongKind error.
    let mut d = session("pidrone", None);
    let errs = run(&mut d, 0, "1 dogWalkMeters", 1.0);
    assert_eq!(errs.len(), 1, "{errs:?}");
}

#[test]
fn a_new_gait_command_replaces_the_running_one_and_stop_ends_it() {
    let mut s = session("aibo", None);
    assert!(run(&mut s, 0, "dogMotorsOn dogStandUp dogComeToStop", 20.0).is_empty());
    // Walk 10 s, but after 1 s turn instead; then stop the turn after 1 s.
    assert!(run(
        &mut s,
        0,
        "10 dogWalkSeconds 1 waitForSeconds 2 dogTurnSeconds 1 waitForSeconds dogStopWalkTurn dogBodyPose",
        20.0
    )
    .is_empty());
    let p = top_pose(&s, 0);
    s.machines[0].clear_stacks();
    assert!((p[0] - 1.0 / 12.0).abs() < 0.01, "{p:?}");
    let yaw = 2.0 * p[5].atan2(p[6]);
    assert!((yaw - std::f64::consts::TAU / 10.0).abs() < 0.02, "{yaw}");
    assert!(run(&mut s, 0, "dogWaitUntilGaitDone", 1.0).is_empty());
}

#[test]
fn dog_stop_holds_the_joints_where_they_are() {
    let mut s = session("aibo", None);
    // Half-way up from lying, stop: the joints hold, and dogComeToStop agrees at once.
    assert!(run(&mut s, 0, "dogMotorsOn dogStandUp 0.3 waitForSeconds dogStop", 5.0).is_empty());
    let held = true_joints(&mut s);
    let errs = run(&mut s, 0, "dogComeToStop 1 waitForSeconds", 5.0);
    assert!(errs.is_empty(), "{errs:?}");
    let later = true_joints(&mut s);
    assert_eq!(held, later, "nothing moved after dogStop");
    assert!(run(&mut s, 0, "dogIntendedPose", 0.0).is_empty());
    assert_eq!(aibo_pose(stack(&s, 0).last().unwrap()), held);
}

#[test]
fn the_stand_posture_asked_for_is_what_gait_words_check() {
    // §6.9: "intended within 5° of the stand table", not where the legs are yet.
    let mut s = session("aibo", None);
    assert!(run(&mut s, 0, "dogMotorsOn dogSitDown dogComeToStop", 20.0).is_empty());
    let e = run(&mut s, 0, "dogStandUp 0.5 dogWalkMeters", 0.0);
    assert!(e.is_empty(), "walking may start the tick the stand is asked for: {e:?}");
    assert!(run(&mut s, 0, "dogStopWalkTurn dogStandUp dogComeToStop", 20.0).is_empty());
    // Asked to sit, the legs still stand: a walk is refused.
    let e = expect_error(&mut s, "dogSitDown 0.5 dogWalkMeters", "dogWalkMeters", &["0.5"]);
    assert!(e.contains("stand"), "{e}");
}
