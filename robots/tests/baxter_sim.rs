//! Acceptance tests of robots.md §10 on a simulated Baxter (stepped clock, `baxter_left`,
//! `tabletop.toml` unless a test says otherwise).
#![allow(clippy::unwrap_used, clippy::needless_range_loop)]

mod common;
use back_robots::sim::PartModel;
use common::*;

const HOME: [f64; 7] = [0.334217, 0.75386, 0.0362593, -0.00125253, 0.999999, -0.000146851, 0.000236656];

#[test]
fn step_moves_change_one_axis_by_the_grid() {
    let mut s = session("baxter_left", None);
    assert!(run(&mut s, 0, "0.01 setGridSize xUp currentPose truePose", 0.0).is_empty());
    let st = stack(&s, 0);
    let (target, truth) = (pose(&st[0]), pose(&st[1]));
    assert!((target[0] - (HOME[0] + 0.01)).abs() < 1e-9, "{target:?}");
    for k in 1..3 {
        assert!((target[k] - HOME[k]).abs() < 1e-9);
    }
    assert!((truth[0] - HOME[0]).abs() < 1e-9, "the true pose has not moved yet");
}

#[test]
fn the_wait_of_a_ten_centimetre_move_ends_at_0_28_s() {
    let mut s = session("baxter_left", None);
    let t0 = s.time();
    let errs = run(&mut s, 0, "0.1 setGridSize xUp waitUntilAtCurrentPosition simTime", 5.0);
    assert!(errs.is_empty(), "{errs:?}");
    let t = num(stack(&s, 0).last().unwrap()) - t0;
    assert!((t - 0.28).abs() < 0.005, "{t}");
}

#[test]
fn unreachable_outside_the_fence_and_bad_numbers_are_refused_with_the_target_unchanged() {
    let mut s = session("baxter_left", None);
    let e = run(&mut s, 0, "1.0 setGridSize xUp", 1.0);
    assert_eq!(
        e,
        ["`xUp`: target (1.334, 0.754, 0.036) is outside the fence of config `baxter_left` (x ≤ 1.200); target unchanged"]
    );
    let mut s = session("baxter_left", None);
    let e = run(&mut s, 0, "1.15 1.25 0.85 0 1 0 0 moveToEEPose", 1.0);
    assert_eq!(
        e,
        ["`moveToEEPose`: target (1.150, 1.250, 0.850) is not reachable by `baxter_left` (no joint solution within limits); target unchanged"]
    );
    assert_eq!(stack(&s, 0).len(), 7, "the data stack is as before the word");
    let mut s = session("baxter_left", None);
    assert_eq!(run(&mut s, 0, "0 0 nan 0 1 0 0 moveToEEPose", 1.0), ["`moveToEEPose`: pz is not finite (nan)"]);
    let mut s = session("baxter_left", None);
    assert_eq!(run(&mut s, 0, "2 setSpeed", 1.0), ["`setSpeed`: speed ratio 2 is outside (0, 1]"]);
    let mut s = session("baxter_left", None);
    let e = run(&mut s, 0, "setControlModeAngles 2.0 0 0 0 0 0 0 moveJointsToAngles", 1.0);
    assert_eq!(e, ["`moveJointsToAngles`: joint left_s0 = 2.000 is outside [-1.702, 1.702]"]);
    // Joint targets inside their limits whose end effector would be under the table.
    let mut s = session("baxter_left", None);
    let e = run(&mut s, 0, "setControlModeAngles 0 0 0 0.7508 0 0.2069 0 moveJointsToAngles", 1.0);
    assert_eq!(
        e,
        ["`moveJointsToAngles`: target (0.664, 0.859, -0.143) is outside the fence of config `baxter_left` (z ≥ -0.112); target unchanged"]
    );
    let mut s = session("baxter_left", None);
    assert_eq!(run(&mut s, 0, "takeoff", 1.0), ["`takeoff`: config `baxter_left` has no flight capability"]);
    let mut s = session("baxter_left", None);
    assert_eq!(
        run(&mut s, 0, "dogWalkMeters", 1.0),
        ["`dogWalkMeters`: config `baxter_left` is a baxter, not an aibo"]
    );
    let mut s = session("baxter_left", None);
    assert_eq!(run(&mut s, 0, "\"a\" moveEeToPoseWord", 1.0), ["`moveEeToPoseWord` expected a pose, found \"a\""]);
}

#[test]
fn a_blocked_arm_times_out_after_sixty_seconds_naming_the_error() {
    let mut s = session("baxter_left", None);
    let t0 = s.time();
    let e = run(&mut s, 0, "1 simBlock 0.1 setGridSize xUp waitUntilAtCurrentPosition 7", 70.0);
    assert_eq!(
        e,
        ["`waitUntilAtCurrentPosition`: config `baxter_left` did not reach target within 60 s (position error 0.100 m, angle metric 0.000; movement state BLOCKED)"]
    );
    assert!((s.time() - t0 - 60.0).abs() < 0.02, "{}", s.time() - t0);
    assert!(stack(&s, 0).is_empty(), "the next word has not run");
    assert!(s.machines[0].is_paused());
}

#[test]
fn grasping_a_block_lifts_it_and_opening_sets_it_back_down() {
    let mut s = session("baxter_left", Some("infinite_scan"));
    let e = run(
        &mut s,
        0,
        "-0.35 0.56875 0.2163 0 1 0 0 createEEPose assumePose comeToStop \
         openGripper touchDown closeGripper waitUntilGripperNotMoving isGripperGripping gripperPosition",
        30.0,
    );
    assert!(e.is_empty(), "{e:?}");
    let st = stack(&s, 0);
    assert_eq!(num(&st[0]), 1.0, "gripping");
    assert!((num(&st[1]) - 71.4).abs() < 0.5, "{}", num(&st[1]));
    let z0 = s.world.as_ref().unwrap().lock().unwrap().object("block1").unwrap().position[2];
    let e = run(&mut s, 0, "0.01 setGridSize ( zUp ) 10 replicateWord waitUntilAtCurrentPosition", 30.0);
    assert!(e.is_empty(), "{e:?}");
    let z1 = s.world.as_ref().unwrap().lock().unwrap().object("block1").unwrap().position[2];
    assert!((z1 - z0 - 0.1).abs() < 0.031, "the block rose with the hand: {}", z1 - z0);
    let e = run(&mut s, 0, "openGripper waitUntilGripperNotMoving", 30.0);
    assert!(e.is_empty(), "{e:?}");
    let z2 = s.world.as_ref().unwrap().lock().unwrap().object("block1").unwrap().position[2];
    assert!((z2 - z0).abs() < 1e-9, "set back on the table");
}

#[test]
fn closing_on_nothing_ends_closed_without_gripping_and_the_stroke_takes_a_second() {
    let mut s = session("baxter_left", None);
    let e = run(&mut s, 0, "closeGripper waitUntilGripperNotMoving isGripperGripping gripperPosition", 10.0);
    assert!(e.is_empty(), "{e:?}");
    let st = stack(&s, 0);
    assert_eq!((num(&st[0]), num(&st[1])), (0.0, 0.0));
    let t0 = s.time();
    let e = run(&mut s, 0, "openGripper waitUntilGripperNotMoving simTime gripperPosition", 10.0);
    assert!(e.is_empty(), "{e:?}");
    let st = stack(&s, 0);
    assert!((num(&st[2]) - t0 - 1.25).abs() < 0.015, "{}", num(&st[2]) - t0);
    assert_eq!(num(&st[3]), 100.0);
    assert_eq!(
        run(&mut s, 0, "150 openGripperInt", 1.0),
        ["`openGripperInt`: gripper opening 150 is outside [0, 100]"]
    );
}

#[test]
fn range_reads_the_height_above_the_table_and_the_sentinel_out_of_range() {
    let mut s = session("baxter_left", None);
    let e = run(&mut s, 0, "eeRange 3 changeToHeight waitUntilAtCurrentPosition eeRange eeRangeMaxValue", 30.0);
    assert!(e.is_empty(), "{e:?}");
    let st = stack(&s, 0);
    // The spec's 0.2082593 is the EE height; home is 0.0025 rad off straight down, which moves
    // the IR (3.2 cm off the EE axis) by about 1e-5 m.
    assert!((num(&st[0]) - 0.2082593).abs() < 1e-4, "{}", num(&st[0]));
    assert_eq!(num(&st[1]), 65.535);
    assert_eq!(num(&st[2]), 65.535);
    let mut s = session("baxter_left", None);
    let e = run(&mut s, 0, "0 setCurrentTableZ setTable currentTableZ", 5.0);
    assert!(e.is_empty(), "{e:?}");
    assert!((num(stack(&s, 0).last().unwrap()) - 0.172).abs() < 1e-4);
}

#[test]
fn estop_holds_both_arms_pauses_both_machines_until_reset() {
    let (mut s, outs) = session_captured("baxter", None);
    s.submit(1, "<t>", "0.1 setGridSize xDown").unwrap();
    s.submit(0, "<t>", "0.1 setGridSize xUp 0.05 waitForSeconds estop").unwrap();
    s.run_stepped(2.0);
    for i in 0..2 {
        assert!(s.machines[i].is_paused(), "machine {i} paused");
        assert!(outs[i].text().contains("E-STOP"), "{}", outs[i].text());
        let r = s.robot(i);
        let ee = r.borrow().handles.end_effector.clone().unwrap();
        let (t, c) = (ee.true_pose().unwrap().value, ee.target().unwrap());
        assert!((t.translation.vector - c.translation.vector).norm() < 1e-9, "holds");
    }
    let e = run(&mut s, 0, "xUp", 1.0);
    assert_eq!(e, ["`xUp`: e-stop is engaged; run `estopReset` first"]);
    s.machines[0].clear_stacks();
    assert!(run(&mut s, 0, "estopReset xUp", 1.0).is_empty());
}

#[test]
fn machines_have_their_own_stacks_and_send_programs_to_each_other() {
    let mut s = session("baxter", None);
    let e = run(&mut s, 0, "1 \"x\" store \"0.02 setGridSize xUp\" \"baxter_right\" sendProgram", 1.0);
    assert!(e.is_empty(), "{e:?}");
    assert!(s.machines[1].variable("x").is_none());
    let r = s.robot(1);
    let px = r.borrow().handles.end_effector.clone().unwrap().target().unwrap().translation.x;
    assert!((px - (0.525866 + 0.02)).abs() < 1e-9, "{px}");
    let e = run(&mut s, 0, "\"xUp\" commandOtherArm", 1.0);
    assert!(e.is_empty(), "{e:?}");
    let px2 = r.borrow().handles.end_effector.clone().unwrap().target().unwrap().translation.x;
    assert!((px2 - px - 0.02).abs() < 1e-9, "by the right's own grid");
    assert_eq!(
        run(&mut s, 0, "\"xUp\" \"pr2_head\" sendProgram", 1.0),
        ["`sendProgram`: no machine named `pr2_head` in this process"]
    );
}

#[test]
fn two_busy_machines_both_make_progress() {
    let mut s = session("baxter", None);
    let prog = "0 \"n\" store ( 1 ) ( n 1 + \"n\" store ) while";
    s.submit(0, "<t>", prog).unwrap();
    s.submit(1, "<t>", prog).unwrap();
    s.run_stepped(1.0);
    let a = num(s.machines[0].variable("n").unwrap());
    let b = num(s.machines[1].variable("n").unwrap());
    assert!(a > 0.0 && b > 0.0 && a.max(b) <= 2.0 * a.min(b), "{a} {b}");
}

/// A trace cut into its passes in x: the x where each run of one direction of motion in x ends.
fn x_turns(trace: &[back_robots::sim::TraceSample]) -> Vec<f64> {
    let mut turns: Vec<f64> = vec![];
    let mut direction = 0.0;
    for w in trace.windows(2) {
        let dx = w[1].pose.translation.x - w[0].pose.translation.x;
        if dx.abs() < 1e-9 {
            continue;
        }
        if dx.signum() != direction {
            direction = dx.signum();
            turns.push(w[0].pose.translation.x);
        }
        *turns.last_mut().unwrap() = w[1].pose.translation.x;
    }
    turns
}

#[test]
fn eins_raster_runs_on_both_arms_and_the_right_arm_stops_at_its_unreachable_last_step() {
    let mut s = session("baxter", None);
    let init = include_str!("fixtures/fake_ir_scan.back");
    for i in 0..2 {
        s.submit(i, "<fixture>", init).unwrap();
    }
    s.run_stepped(1.0);
    for i in 0..2 {
        s.submit(i, "<t>", "fakeIrScan_init").unwrap();
    }
    s.run_stepped(1.0);
    // The init sets targets without waiting: let the arms get there.
    for _ in 0..2000 {
        s.step_world();
    }
    // Where each trace stands when the raster begins.
    let begin: Vec<usize> =
        s.world.as_ref().unwrap().lock().unwrap().traces.iter().map(|t| t.len().saturating_sub(1)).collect();
    for i in 0..2 {
        s.submit(i, "<t>", "fakeIrScan").unwrap();
    }
    let errs: Vec<_> = s
        .run_stepped(600.0)
        .into_iter()
        .filter_map(|e| match e {
            back_robots::words::Event::Error(m, e) => Some((m, e.message.clone())),
            _ => None,
        })
        .collect();
    assert!(!s.busy());
    // The last wait ends 5 cm short: let the arms finish their last step.
    for _ in 0..500 {
        s.step_world();
    }
    // The right arm's raster ends at x = 0.206, y = -0.471: one centimetre past where its elbow
    // (e1 <= 2.618) can fold with the gripper pointing down, so the chain of §7.2 has no
    // solution for the spec's last step and the limiter refuses it (§5.1).
    assert_eq!(
        errs,
        [(
            "baxter_right".to_string(),
            "`yUp`: target (0.206, -0.471, 0.070) is not reachable by `baxter_right` (no joint solution within limits); target unchanged".to_string()
        )]
    );
    // Three passes of +0.4 m and -0.4 m in x, each followed by a +0.04 m step in y. The waits
    // end 5 cm short (`0.05 setW1GoThresh`), so the next row starts before the arm stops and
    // the corners are cut by up to 5 cm.
    let w = s.world.as_ref().unwrap().lock().unwrap();
    for (name, y_steps) in [("baxter_left", 6.0), ("baxter_right", 5.0)] {
        let k = w.part_index(name).unwrap();
        let trace = &w.traces[k][begin[k]..];
        let (first, last) = (trace[0].pose.translation, trace.last().unwrap().pose.translation);
        let turns = x_turns(trace);
        assert_eq!(turns.len(), 6, "{name}: {turns:?}");
        for (k, x) in turns.iter().enumerate() {
            let row_end = if k % 2 == 0 { first.x + 0.4 } else { first.x };
            assert!((x - row_end).abs() <= 0.05 + 1e-9, "{name}: pass {k} turns at {x}, row end {row_end}");
        }
        assert!(trace.windows(2).all(|p| p[1].pose.translation.y >= p[0].pose.translation.y - 1e-12), "{name}");
        assert!((last.y - first.y - 0.04 * y_steps).abs() < 1e-6, "{name}: {first:?} {last:?}");
        assert!((last.x - first.x).abs() < 1e-6, "{name}: ends at {last:?}, began at {first:?}");
    }
}

#[test]
fn the_dissertation_raster_reads_the_block_on_sixteen_points() {
    let mut s = session("baxter_left", Some("raster"));
    let prog = include_str!("fixtures/raster_scan.back");
    let e = run(&mut s, 0, prog, 600.0);
    assert!(e.is_empty(), "{e:?}");
    let st = stack(&s, 0);
    assert_eq!(st.len(), 121);
    let block = st.iter().filter(|v| (num(v) - 0.205).abs() < 1e-9).count();
    let table = st.iter().filter(|v| (num(v) - 0.255).abs() < 1e-9).count();
    assert_eq!((block, table), (16, 105));
}

#[test]
fn the_infinite_scan_moves_three_blocks_to_the_output_pile() {
    let (mut s, _out) = session_captured("baxter_left", Some("infinite_scan"));
    let prog = include_str!("../back/infinite_scan_sim.back");
    s.submit(0, "<infinite_scan>", prog).unwrap();
    let mut placed = 0.0;
    let mut errors = vec![];
    while placed < 3.0 && s.time() < 600.0 {
        errors.extend(s.run_stepped(1.0).into_iter().filter(|e| matches!(e, back_robots::words::Event::Error(..))));
        placed = s.machines[0].variable("placed").map(num).unwrap_or(0.0);
    }
    assert!(errors.is_empty(), "{errors:?}");
    assert_eq!(placed, 3.0, "at {} s", s.time());
    // The last block has been let go; stop the endless loop over the empty input pile.
    s.estop();
    let w = s.world.as_ref().unwrap().lock().unwrap();
    let at = |p: &[f64; 3], x: f64, y: f64| (p[0] - x).hypot(p[1] - y) <= 0.01;
    for (slot, name) in ["block1", "block2", "block3"].iter().enumerate() {
        let o = w.object(name).unwrap();
        assert!(at(&o.position, 0.475 + 0.1 * slot as f64, 0.36875), "{name} at {:?}", o.position);
        assert!((0..3).all(|k| !at(&o.position, -0.35 + 0.1 * k as f64, 0.56875)), "{name}");
        let released_in_play = w
            .events
            .iter()
            .filter(|e| match e {
                back_robots::sim::SimEvent::Released { object, pose, .. } => {
                    object == name && (pose.translation.x - 0.28125).hypot(pose.translation.y - 0.80125) <= 0.01
                }
                _ => false,
            })
            .count();
        assert_eq!(released_in_play, 1, "{name}");
    }
}

#[test]
fn a_move_whose_straight_line_leaves_the_workspace_ends_on_target_through_joint_space() {
    let mut s = session("baxter_left", None);
    let program = "0.001 setW1GoThresh 0.475 0.36875 0.2163 0 1 0 0 moveToEEPose waitUntilAtCurrentPosition
        -0.35 0.56875 0.2163 0 1 0 0 moveToEEPose waitUntilAtCurrentPosition truePose";
    let e = run(&mut s, 0, program, 120.0);
    assert!(e.is_empty(), "{e:?}");
    let p = top_pose(&s, 0);
    assert!((p[0] + 0.35).hypot(p[1] - 0.56875) < 0.002 && (p[2] - 0.2163).abs() < 0.002, "{p:?}");
    let w = s.world.as_ref().unwrap().lock().unwrap();
    let PartModel::Arm(arm) = &w.parts[0].model else { panic!("an arm") };
    assert!(arm.detour.is_none() && arm.ik_failures == 0);
}
