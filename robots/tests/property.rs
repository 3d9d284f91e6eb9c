//! The limiter's promise as a property (issue 4): random sequences of robot words with random,
//! also absurd, arguments never panic and never take the simulated robot outside its limits
//! (joint limits, the fence, the gripper's range, the speed limit).
#![allow(clippy::unwrap_used)]

mod common;
use back_robots::sim::PartModel;
use back_robots::words::RobotSession;
use common::*;
use proptest::prelude::*;

/// An argument: ordinary, edge or absurd.
fn arg() -> impl Strategy<Value = String> {
    prop_oneof![
        (-2.0f64..2.0).prop_map(|v| format!("{v}")),
        (0.0f64..0.3).prop_map(|v| format!("{v}")),
        (-5i64..120).prop_map(|v| v.to_string()),
        prop::sample::select(vec!["nan", "inf", "-inf", "1e300", "-1e300", "0", "-0.0", "\"a\"", "( )", "1e-300"])
            .prop_map(str::to_string),
    ]
}

/// One of `words` with as many arguments as it takes (sometimes one too few).
fn word_of(words: Vec<(&'static str, usize)>) -> impl Strategy<Value = String> {
    (prop::sample::select(words), prop::collection::vec(arg(), 7), any::<bool>()).prop_map(|((w, n), args, short)| {
        let n = if short && n > 0 { n - 1 } else { n };
        format!("{} {w}", args[..n].join(" "))
    })
}

/// A Baxter arm word.
fn word() -> impl Strategy<Value = String> {
    word_of(vec![
        ("xUp", 0),
        ("xDown", 0),
        ("yUp", 0),
        ("yDown", 0),
        ("zUp", 0),
        ("zDown", 0),
        ("localZUp", 0),
        ("oZUp", 0),
        ("oXDown", 0),
        ("aboutFace", 0),
        ("setGridSize", 1),
        ("setSpeed", 1),
        ("setW1GoThresh", 1),
        ("moveToEEPose", 7),
        ("changeToHeight", 1),
        ("touchDown", 0),
        ("assumeBeeHome", 0),
        ("assumeCrane1", 0),
        ("moveToRegister", 1),
        ("saveRegister2", 0),
        ("openGripper", 0),
        ("closeGripper", 0),
        ("openGripperInt", 1),
        ("setControlModeAngles", 0),
        ("setControlModeEePosition", 0),
        ("moveJointsByAngles", 7),
        ("moveJointsToAngles", 7),
        ("zeroGOn", 0),
        ("zeroGOff", 0),
        ("publishCommandsOff", 0),
        ("publishCommandsOn", 0),
        ("eeRange", 0),
        ("waitUntilAtCurrentPosition", 0),
        ("comeToStop", 0),
        ("waitUntilGripperNotMoving", 0),
        ("estop", 0),
        ("estopReset", 0),
        ("simBlock", 1),
        ("setCurrentTableZ", 1),
    ])
}

/// A drone word.
fn drone_word() -> impl Strategy<Value = String> {
    word_of(vec![
        ("armMotors", 0),
        ("disarmMotors", 0),
        ("takeoff", 0),
        ("land", 0),
        ("xUp", 0),
        ("yDown", 0),
        ("zUp", 0),
        ("zDown", 0),
        ("quarterTurn", 0),
        ("setGridSize", 1),
        ("setSpeed", 1),
        ("moveToEEPose", 7),
        ("waitUntilAtCurrentPosition", 0),
        ("piDroneToggleTransform", 0),
        ("piDroneResetTransform", 0),
        ("eeRange", 0),
        ("estop", 0),
        ("estopReset", 0),
    ])
}

/// Runs each text on machine 0, checking `limits` after every tick; a text that does not
/// compile is skipped, and the machine is cleared after each.
fn drive(
    s: &mut RobotSession,
    words: &[String],
    limits: &mut dyn FnMut(&RobotSession) -> Result<(), TestCaseError>,
) -> Result<(), TestCaseError> {
    limits(s)?;
    for text in words {
        // Whatever the word does with its arguments, it must not panic or break a limit.
        if s.submit(0, "<prop>", text).is_err() {
            continue;
        }
        let end = s.time() + 2.0;
        while s.busy() && s.time() < end {
            s.lockstep_round();
            limits(s)?;
        }
        s.machines[0].clear_stacks();
        for _ in 0..10 {
            s.step_world();
            limits(s)?;
        }
    }
    Ok(())
}

/// Every invariant of the simulated `baxter_left` that the limiters promise.
/// The true EE position and joints after the previous tick.
type Last = Option<(nalgebra::Vector3<f64>, Vec<f64>)>;

fn check_limits(s: &RobotSession, last: &mut Last) -> Result<(), TestCaseError> {
    let w = s.world.as_ref().unwrap().lock().unwrap();
    let PartModel::Arm(a) = &w.parts[0].model else { panic!("an arm") };
    prop_assert!(a.chain.within_limits(&a.joints), "joints {:?}", a.joints);
    let p = a.ee.truth.translation.vector;
    prop_assert!(p.iter().all(|v| v.is_finite()), "{p:?}");
    prop_assert!(
        (-0.75..=1.20).contains(&p.x) && (-0.60..=1.30).contains(&p.y) && (-0.112..=0.90).contains(&p.z),
        "outside the fence: {p:?}"
    );
    let t = a.ee.target.translation.vector;
    prop_assert!(
        (-0.75..=1.20).contains(&t.x) && (-0.60..=1.30).contains(&t.y) && (-0.112..=0.90).contains(&t.z),
        "target outside the fence: {t:?}"
    );
    let g = a.gripper.as_ref().unwrap();
    prop_assert!(
        (0.0..=100.0).contains(&g.position) && (0.0..=100.0).contains(&g.command),
        "gripper {} {}",
        g.position,
        g.command
    );
    if let Some((before, joints)) = last {
        let cartesian = a.mode == back_robots::capability::ControlMode::Pose && a.detour.is_none();
        if cartesian {
            // One tick at most: max_speed (0.5 m/s) at ratio 1.
            prop_assert!((p - *before).norm() <= 0.5 * 0.01 + 1e-9, "too fast: {before:?} -> {p:?}");
        }
        // Every joint within its velocity limit (a Cartesian step's IK may change branch).
        if !cartesian {
            for ((q, q0), v) in a.joints.iter().zip(joints.iter()).zip(&a.joint_speeds) {
                prop_assert!((q - q0).abs() <= v * 0.01 + 1e-9, "joint too fast: {q0} -> {q}");
            }
        }
    }
    *last = Some((p, a.joints.clone()));
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_robot_words_never_leave_the_limits(words in prop::collection::vec(word(), 1..16)) {
        let mut s = session("baxter_left", None);
        let mut last = None;
        drive(&mut s, &words, &mut |s| check_limits(s, &mut last))?;
    }

    #[test]
    fn random_drone_words_keep_it_in_its_fence_and_above_the_floor(words in prop::collection::vec(drone_word(), 1..16)) {
        let mut s = session("pidrone", None);
        let fence = s.robot(0).borrow().handles.config.fence();
        drive(&mut s, &words, &mut |s| {
            let w = s.world.as_ref().unwrap().lock().unwrap();
            let PartModel::Drone(d) = &w.parts[0].model else { panic!("a drone") };
            let p = d.ee.truth.translation.vector;
            prop_assert!(p.iter().all(|v| v.is_finite()) && fence.contains(p.into()), "outside the fence: {p:?}");
            prop_assert!(p.z >= -1e-9, "below the floor: {p:?}");
            Ok(())
        })?;
    }
}
