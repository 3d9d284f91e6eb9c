//! Acceptance tests of robots.md §9.6 and §10 tests 69 and 70 on the simulated drones
//! (`pidrone` and `ardrone` on `floor.toml`, stepped clock).
#![allow(clippy::unwrap_used)]

mod common;
use back_lang::Value;
use common::*;

fn flight_state(s: &mut back_robots::words::RobotSession) -> String {
    assert!(run(s, 0, "flightState", 0.0).is_empty());
    let st = stack(s, 0);
    let v = st.last().unwrap().as_str().unwrap().to_string();
    s.machines[0].clear_stacks();
    v
}

/// Runs `text`, expects exactly one error, and checks that the data stack is as before it and
/// the machine is paused; then clears the machine for the next check.
fn expect_error(s: &mut back_robots::words::RobotSession, text: &str, before: &[&str]) -> String {
    let errs = run(s, 0, text, 1.0);
    assert_eq!(errs.len(), 1, "`{text}`: {errs:?}");
    assert!(s.machines[0].is_paused(), "`{text}` leaves the machine paused");
    let reprs: Vec<String> = stack(s, 0).iter().map(Value::repr).collect();
    assert_eq!(reprs, before, "`{text}`: the data stack is restored");
    s.machines[0].clear_stacks();
    errs[0].clone()
}

#[test]
fn the_drone_square_visits_the_four_corners_in_order_and_lands_disarmed() {
    let mut s = session("pidrone", None);
    let program = "armMotors takeoff 0.5 setGridSize
        xUp waitUntilAtCurrentPosition yUp waitUntilAtCurrentPosition
        xDown waitUntilAtCurrentPosition yDown waitUntilAtCurrentPosition land disarmMotors";
    let errs = run(&mut s, 0, program, 120.0);
    assert!(errs.is_empty(), "{errs:?}");
    assert!(!s.busy(), "the program ran to its end");
    let trace = {
        let w = s.world.as_ref().unwrap().lock().unwrap();
        w.traces[0].clone()
    };
    let corners = [[0.5, 0.0, 0.3], [0.5, 0.5, 0.3], [0.0, 0.5, 0.3], [0.0, 0.0, 0.3]];
    let mut from = 0;
    for c in corners {
        let hit = trace[from..].iter().position(|t| {
            let p = t.pose.translation.vector;
            ((p.x - c[0]).powi(2) + (p.y - c[1]).powi(2) + (p.z - c[2]).powi(2)).sqrt() <= 0.03
        });
        let Some(k) = hit else { panic!("the trace does not pass {c:?} after sample {from}") };
        from += k + 1;
    }
    let last = trace.last().unwrap().pose.translation.vector;
    assert!(last.z.abs() < 1e-9, "ends on the floor: {last:?}");
    assert!(last.x.abs() < 0.03 && last.y.abs() < 0.03, "{last:?}");
    assert_eq!(flight_state(&mut s), "DISARMED");
}

#[test]
fn ee_range_while_flying_is_the_altitude() {
    let mut s = session("pidrone", None);
    let errs = run(&mut s, 0, "armMotors takeoff eeRange truePose", 20.0);
    assert!(errs.is_empty(), "{errs:?}");
    let st = stack(&s, 0);
    let (r, p) = (num(&st[0]), pose(&st[1]));
    assert!((p[2] - 0.3).abs() < 0.01, "{p:?}");
    assert!((r - p[2]).abs() <= 0.01, "range {r} at altitude {}", p[2]);
    s.machines[0].clear_stacks();
    // Still the altitude after a move up.
    let errs = run(&mut s, 0, "0.2 setGridSize zUp waitUntilAtCurrentPosition eeRange truePose", 20.0);
    assert!(errs.is_empty(), "{errs:?}");
    let st = stack(&s, 0);
    let (r, p) = (num(&st[0]), pose(&st[1]));
    assert!((p[2] - 0.5).abs() < 0.03, "{p:?}");
    assert!((r - p[2]).abs() <= 0.01, "range {r} at altitude {}", p[2]);
}

#[test]
fn drone_words_out_of_turn_are_errors() {
    let mut s = session("pidrone", None);
    // Moving before takeoff.
    let e = expect_error(&mut s, "xUp", &[]);
    assert!(e.contains("xUp") && e.contains("not flying"), "{e}");
    // Taking off before arming (pidrone requires it).
    let e = expect_error(&mut s, "takeoff", &[]);
    assert!(e.contains("takeoff") && e.contains("armMotors"), "{e}");
    assert_eq!(flight_state(&mut s), "DISARMED");
    assert!(run(&mut s, 0, "armMotors takeoff", 20.0).is_empty());
    assert_eq!(flight_state(&mut s), "FLYING");
    // Disarming in the air.
    let e = expect_error(&mut s, "disarmMotors", &[]);
    assert!(e.contains("disarmMotors") && e.contains("land first"), "{e}");
    assert_eq!(flight_state(&mut s), "FLYING");
    // A 2 m step leaves the fence (and the grid's range): the target is unchanged.
    assert!(run(&mut s, 0, "currentPose", 0.0).is_empty());
    let before = top_pose(&s, 0);
    s.machines[0].clear_stacks();
    let errs = run(&mut s, 0, "2.0 setGridSize xUp", 1.0);
    assert_eq!(errs.len(), 1, "{errs:?}");
    s.machines[0].clear_stacks();
    assert!(run(&mut s, 0, "currentPose", 0.0).is_empty());
    assert_eq!(top_pose(&s, 0), before, "the target is unchanged");
    s.machines[0].clear_stacks();
    // Lands and disarms cleanly afterwards.
    assert!(run(&mut s, 0, "land disarmMotors", 30.0).is_empty());
    assert_eq!(flight_state(&mut s), "DISARMED");
}

#[test]
fn a_two_metre_step_while_flying_is_refused_even_inside_a_larger_grid() {
    let mut s = session("pidrone", None);
    assert!(run(&mut s, 0, "armMotors takeoff", 20.0).is_empty());
    // The grid itself accepts 1 m; the 1 m step then leaves pidrone's fence at x = 1.
    let errs = run(&mut s, 0, "1.0 setGridSize xUp xUp", 1.0);
    assert_eq!(errs.len(), 1, "{errs:?}");
    assert!(errs[0].contains("xUp"), "{errs:?}");
}

#[test]
fn ardrone_takes_off_without_arming_flies_a_metre_and_lands() {
    let mut s = session("ardrone", None);
    let errs = run(&mut s, 0, "arDroneTakeoff 1.0 setGridSize xUp waitUntilAtCurrentPosition arDroneLand", 60.0);
    assert!(errs.is_empty(), "{errs:?}");
    assert!(run(&mut s, 0, "truePose", 0.0).is_empty());
    let p = top_pose(&s, 0);
    s.machines[0].clear_stacks();
    assert!((p[0] - 1.0).abs() <= 0.03 && p[1].abs() <= 0.03 && p[2].abs() <= 0.03, "{p:?}");
    assert_eq!(flight_state(&mut s), "ARMED");
}

#[test]
fn ardrone_reset_drops_the_drone_and_then_disarms() {
    let mut s = session("ardrone", None);
    assert!(run(&mut s, 0, "arDroneTakeoff", 20.0).is_empty());
    let t0 = s.time();
    assert!(run(&mut s, 0, "arDroneReset", 0.0).is_empty());
    assert_eq!(flight_state(&mut s), "EMERGENCY");
    // Nothing is parked: step the world itself for 0.3 s.
    for _ in 0..30 {
        s.step_world();
    }
    assert!(s.time() - t0 <= 0.31 + 1e-9);
    assert!(run(&mut s, 0, "truePose", 0.0).is_empty());
    let p = top_pose(&s, 0);
    s.machines[0].clear_stacks();
    assert!(p[2].abs() < 1e-9, "on the floor within 0.3 s: {p:?}");
    assert!(run(&mut s, 0, "arDroneReset", 0.0).is_empty());
    assert_eq!(flight_state(&mut s), "DISARMED");
}

#[test]
fn pidrone_reset_transform_rezeroes_odom_and_the_sensors_stay_in_the_world() {
    let mut s = session("pidrone", None);
    let errs = run(&mut s, 0, "armMotors takeoff 0.5 setGridSize xUp waitUntilAtCurrentPosition comeToStop", 30.0);
    assert!(errs.is_empty(), "{errs:?}");
    // A 10 cm box right under the drone, at world (0.5, 0).
    let errs = run(
        &mut s,
        0,
        "0.2 0.2 0.1 0.5 0 0 \"box\" simSpawnBox piDroneResetTransform truePose currentPose eeRange",
        1.0,
    );
    assert!(errs.is_empty(), "{errs:?}");
    let st = stack(&s, 0);
    let (t, c, r) = (pose(&st[0]), pose(&st[1]), num(&st[2]));
    s.machines[0].clear_stacks();
    assert!(t[0].abs() < 1e-9 && t[1].abs() < 1e-9 && (t[2] - 0.3).abs() < 1e-9, "{t:?}");
    assert!(c[0].abs() < 1e-9 && c[1].abs() < 1e-9, "the target moves with odom: {c:?}");
    // The ray still starts where the drone is in the world: over the box.
    s.step_world();
    assert!(run(&mut s, 0, "eeRange", 0.0).is_empty());
    let r2 = num(stack(&s, 0).last().unwrap());
    s.machines[0].clear_stacks();
    assert!((r2 - 0.2).abs() < 1e-5, "{r} then {r2}");
    // Position hold off: EE words are refused; on again: they work.
    let e = run(&mut s, 0, "piDroneToggleTransform xUp", 1.0);
    assert_eq!(e.len(), 1, "{e:?}");
    assert!(e[0].contains("position hold"), "{e:?}");
    s.machines[0].clear_stacks();
    assert!(run(&mut s, 0, "piDroneToggleTransform 0.1 setGridSize yUp waitUntilAtCurrentPosition", 10.0).is_empty());
}

#[test]
fn a_named_pose_the_config_lacks_is_an_error() {
    // §10 test 17 (the drone part).
    let mut s = session("pidrone", None);
    assert_eq!(run(&mut s, 0, "assumeCrane1", 1.0), ["`assumeCrane1`: config `pidrone` has no `crane1` pose"]);
}
