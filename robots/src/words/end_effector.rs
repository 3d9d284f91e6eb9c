//! The EndEffector words (§6.3): targets and true poses, step moves, grid sizes, waits and
//! thresholds, speed presets, zero-G and the command gate, named poses, registers and heights.

use super::state::RobotRef;
use super::wait::{self, Wait};
use super::{fail, pose_value, to_pose, w, Needs, RobotWord};
use crate::capability::{Capability, EndEffector, Pose, RobotError};
use back_lang::{Ctx, RuntimeError};
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
use std::sync::Arc;

const EE: Needs = Needs::Cap(Capability::EndEffector);

fn ee(robot: &RobotRef) -> Option<Arc<dyn EndEffector>> {
    robot.borrow().handles.end_effector.clone()
}

/// The end effector (the table's `needs` has checked it is there).
fn the_ee(ctx: &Ctx, robot: &RobotRef) -> Result<Arc<dyn EndEffector>, RuntimeError> {
    ee(robot).ok_or_else(|| {
        fail(ctx, RobotError::NoCapability { config: robot.borrow().name(), capability: "end-effector".into() })
    })
}

/// Target := `pose` through the limiter.
pub fn set_target(ctx: &Ctx, robot: &RobotRef, pose: Pose) -> Result<(), RuntimeError> {
    the_ee(ctx, robot)?.set_target(pose).map_err(|e| fail(ctx, e))
}

fn target(ctx: &Ctx, robot: &RobotRef) -> Result<Pose, RuntimeError> {
    the_ee(ctx, robot)?.target().map_err(|e| fail(ctx, e))
}

/// Moves the target by `d` along the config frame.
fn shift(ctx: &mut Ctx, robot: &RobotRef, d: [f64; 3]) -> Result<(), RuntimeError> {
    let g = robot.borrow().grid;
    let t = target(ctx, robot)?;
    let moved = Translation3::new(d[0] * g, d[1] * g, d[2] * g) * t;
    set_target(ctx, robot, moved)
}

/// Moves the target by `d` along its own axes.
fn local(ctx: &mut Ctx, robot: &RobotRef, d: [f64; 3]) -> Result<(), RuntimeError> {
    let g = robot.borrow().grid;
    let t = target(ctx, robot)?;
    let v = t.rotation * Vector3::new(d[0] * g, d[1] * g, d[2] * g);
    set_target(ctx, robot, Translation3::from(v) * t)
}

/// Rotates the target by `angle` about its own `axis` (q := q ⊗ rot(axis, angle)).
fn rotate(ctx: &mut Ctx, robot: &RobotRef, axis: Vector3<f64>, angle: f64) -> Result<(), RuntimeError> {
    let mut t = target(ctx, robot)?;
    t.rotation *= UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle);
    set_target(ctx, robot, t)
}

fn o_rotate(ctx: &mut Ctx, robot: &RobotRef, axis: Vector3<f64>, sign: f64) -> Result<(), RuntimeError> {
    let g = robot.borrow().grid;
    rotate(ctx, robot, axis, sign * g)
}

fn set_grid(robot: &RobotRef, g: f64) -> Result<(), RuntimeError> {
    robot.borrow_mut().grid = g;
    Ok(())
}

/// `getSpeed`, `currentSpeed`.
fn get_speed(ctx: &mut Ctx, robot: &RobotRef) -> Result<(), RuntimeError> {
    let v = the_ee(ctx, robot)?.speed_ratio().map_err(|e| fail(ctx, e))?;
    ctx.push_double(v);
    Ok(())
}

/// `stay`, `setCurrentPoseToTruePose`.
fn stay(ctx: &mut Ctx, robot: &RobotRef) -> Result<(), RuntimeError> {
    the_ee(ctx, robot)?.hold().map_err(|e| fail(ctx, e))
}

fn pop_in_range(ctx: &mut Ctx, what: &str, lo: f64, hi: f64, open_low: bool) -> Result<f64, RuntimeError> {
    let v = ctx.check(1, "a number", |a| a[0].as_f64())?;
    crate::capability::in_range(what, v, lo, hi, open_low).map_err(|e| fail(ctx, e))?;
    ctx.drop_args(1);
    Ok(v)
}

fn set_speed(ctx: &mut Ctx, robot: &RobotRef, r: f64) -> Result<(), RuntimeError> {
    the_ee(ctx, robot)?.set_speed_ratio(r).map_err(|e| fail(ctx, e))
}

/// Target := a named pose of the config, then wait.
fn assume_named(ctx: &mut Ctx, robot: &RobotRef, key: &str) -> Result<(), RuntimeError> {
    let p = {
        let r = robot.borrow();
        let e = r.handles.config.config.end_effector.clone().unwrap_or_default();
        match key {
            "crane1" => e.crane1,
            "shrug" => e.shrug,
            "handing" => e.handing,
            "calibration" => e.calibration,
            _ => e.back_scanning,
        }
    };
    let Some(p) = p else {
        let name = robot.borrow().name();
        return Err(ctx.error(format!("config `{name}` has no `{key}` pose")));
    };
    let pose = to_pose(ctx, &p)?;
    set_target(ctx, robot, pose)?;
    wait_at_target(ctx, robot)
}

/// `waitUntilAtCurrentPosition`: MOVING, then parks until at the target.
pub fn wait_at_target(ctx: &mut Ctx, robot: &RobotRef) -> Result<(), RuntimeError> {
    the_ee(ctx, robot)?.set_moving().map_err(|e| fail(ctx, e))?;
    let t = robot.borrow().wait_timeout();
    wait::start(ctx, Wait::AtTarget, t, 0.0, 0.0)
}

fn register(ctx: &mut Ctx, robot: &RobotRef, n: usize, save: bool) -> Result<(), RuntimeError> {
    if save {
        let t = target(ctx, robot)?;
        robot.borrow_mut().registers[n] = t;
        Ok(())
    } else {
        let p = robot.borrow().registers[n];
        set_target(ctx, robot, p)
    }
}

fn threshold(ctx: &mut Ctx, robot: &RobotRef, which: &str) -> Result<(), RuntimeError> {
    let v = ctx.check(1, "a number", |a| a[0].as_f64())?;
    crate::capability::in_range(which, v, 0.0, f64::MAX, true).map_err(|e| fail(ctx, e))?;
    let ee = the_ee(ctx, robot)?;
    let mut t = ee.thresholds().map_err(|e| fail(ctx, e))?;
    match which {
        "armed threshold" => t.armed = v,
        "moving threshold" => t.moving = v,
        _ => t.hover = v,
    }
    ee.set_thresholds(t).map_err(|e| fail(ctx, e))?;
    ctx.drop_args(1);
    Ok(())
}

fn change_to_height(ctx: &mut Ctx, robot: &RobotRef, i: i64) -> Result<(), RuntimeError> {
    let (lo, hi, n, tz) = {
        let r = robot.borrow();
        (r.min_height, r.max_height, r.heights, r.table_z)
    };
    if i < 0 || i >= n {
        return Err(fail(
            ctx,
            RobotError::OutOfRange { what: "height index".into(), value: i as f64, range: format!("0..{}", n - 1) },
        ));
    }
    let z = (lo - tz) + i as f64 * (hi - lo) / (n - 1).max(1) as f64;
    let mut t = target(ctx, robot)?;
    t.translation.z = z;
    set_target(ctx, robot, t)
}

macro_rules! step {
    ($name:literal, $doc:literal, $d:expr) => {
        w($name, "( -- )", EE, $doc, |c, r| shift(c, r, $d))
    };
}
macro_rules! local {
    ($name:literal, $doc:literal, $d:expr) => {
        w($name, "( -- )", EE, $doc, |c, r| local(c, r, $d))
    };
}
macro_rules! orot {
    ($name:literal, $doc:literal, $axis:expr, $s:expr) => {
        w($name, "( -- )", EE, $doc, |c, r| o_rotate(c, r, $axis, $s))
    };
}
macro_rules! grid {
    ($name:literal, $g:literal) => {
        w($name, "( -- )", EE, concat!("gridSize := ", stringify!($g)), |_, r| set_grid(r, $g))
    };
}
macro_rules! speed {
    ($name:literal, $v:literal) => {
        w($name, "( -- )", EE, concat!("speed ratio := ", stringify!($v)), |c, r| set_speed(c, r, $v))
    };
}
macro_rules! named {
    ($name:literal, $key:literal) => {
        w(
            $name,
            "( -- )",
            EE,
            concat!("target := the config's `", $key, "` pose, then waitUntilAtCurrentPosition"),
            |c, r| assume_named(c, r, $key),
        )
    };
}
macro_rules! reg {
    ($save:literal, $move:literal, $n:literal) => {
        [
            w($save, "( -- )", EE, concat!("register ", stringify!($n), " := the target"), |c, r| {
                register(c, r, $n - 1, true)
            }),
            w($move, "( -- )", EE, concat!("target := register ", stringify!($n)), |c, r| {
                register(c, r, $n - 1, false)
            }),
        ]
    };
}
macro_rules! height {
    ($name:literal, $i:literal) => {
        w($name, "( -- )", EE, concat!("changeToHeight with i = ", stringify!($i)), |c, r| change_to_height(c, r, $i))
    };
}

const R1: [RobotWord; 2] = reg!("saveRegister1", "moveToRegister1", 1);
const R2: [RobotWord; 2] = reg!("saveRegister2", "moveToRegister2", 2);
const R3: [RobotWord; 2] = reg!("saveRegister3", "moveToRegister3", 3);
const R4: [RobotWord; 2] = reg!("saveRegister4", "moveToRegister4", 4);
const R5: [RobotWord; 2] = reg!("saveRegister5", "moveToRegister5", 5);
const R6: [RobotWord; 2] = reg!("saveRegister6", "moveToRegister6", 6);

pub const WORDS: &[RobotWord] = &[
    w("currentPose", "( -- pose )", EE, "the target: the pose the controller drives to", |c, r| {
        let t = target(c, r)?;
        c.push(pose_value(&t));
        Ok(())
    }),
    w("truePose", "( -- pose )", EE, "the last measured pose", |c, r| {
        let t = the_ee(c, r)?.true_pose().map_err(|e| fail(c, e))?;
        c.push(pose_value(&t.value));
        Ok(())
    }),
    w("moveEeToPoseWord", "( pose -- )", EE, "target := pose, no wait", |c, r| {
        let p = c.check(1, "a pose", |a| a[0].as_pose().copied())?;
        let pose = to_pose(c, &p)?;
        set_target(c, r, pose)?;
        c.drop_args(1);
        Ok(())
    }),
    w("assumePose", "( pose -- )", EE, "target := pose, then waitUntilAtCurrentPosition", |c, r| {
        let p = c.check(1, "a pose", |a| a[0].as_pose().copied())?;
        let pose = to_pose(c, &p)?;
        set_target(c, r, pose)?;
        c.drop_args(1);
        wait_at_target(c, r)
    }),
    w("moveToEEPose", "( px py pz qx qy qz qw -- )", EE, "target := that pose, no wait", |c, r| {
        let p = c.check(7, "seven numbers", |a| {
            let mut p = [0.0; 7];
            for (o, v) in p.iter_mut().zip(a) {
                *o = v.as_f64()?;
            }
            Some(p)
        })?;
        let pose = to_pose(c, &p)?;
        set_target(c, r, pose)?;
        c.drop_args(7);
        Ok(())
    }),
    w("stay", "( -- )", EE, "target := true pose", stay),
    w("setCurrentPoseToTruePose", "( -- )", EE, "target := true pose", stay),
    step!("xUp", "target x += gridSize (config frame)", [1.0, 0.0, 0.0]),
    step!("xDown", "target x -= gridSize (config frame)", [-1.0, 0.0, 0.0]),
    step!("yUp", "target y += gridSize (config frame)", [0.0, 1.0, 0.0]),
    step!("yDown", "target y -= gridSize (config frame)", [0.0, -1.0, 0.0]),
    step!("zUp", "target z += gridSize (config frame)", [0.0, 0.0, 1.0]),
    step!("zDown", "target z -= gridSize (config frame)", [0.0, 0.0, -1.0]),
    local!("localXUp", "+gridSize along the target's own x", [1.0, 0.0, 0.0]),
    local!("localXDown", "-gridSize along the target's own x", [-1.0, 0.0, 0.0]),
    local!("localYUp", "+gridSize along the target's own y", [0.0, 1.0, 0.0]),
    local!("localYDown", "-gridSize along the target's own y", [0.0, -1.0, 0.0]),
    local!("localZUp", "+gridSize along the target's own z (down, for Baxter's crane orientation)", [0.0, 0.0, 1.0]),
    local!("localZDown", "-gridSize along the target's own z", [0.0, 0.0, -1.0]),
    orot!("oXUp", "rotate the target +gridSize rad about its own x", Vector3::x(), 1.0),
    orot!("oXDown", "rotate the target -gridSize rad about its own x", Vector3::x(), -1.0),
    orot!("oYUp", "rotate the target +gridSize rad about its own y", Vector3::y(), 1.0),
    orot!("oYDown", "rotate the target -gridSize rad about its own y", Vector3::y(), -1.0),
    orot!("oZUp", "rotate the target +gridSize rad about its own z", Vector3::z(), 1.0),
    orot!("oZDown", "rotate the target -gridSize rad about its own z", Vector3::z(), -1.0),
    w("aboutFace", "( -- )", EE, "rotate the target π about its own z", |c, r| rotate(c, r, Vector3::z(), PI)),
    w("quarterTurn", "( -- )", EE, "rotate the target π/2 about its own z", |c, r| {
        rotate(c, r, Vector3::z(), FRAC_PI_2)
    }),
    w("eighthTurn", "( -- )", EE, "rotate the target π/4 about its own z", |c, r| {
        rotate(c, r, Vector3::z(), FRAC_PI_4)
    }),
    w("gridSize", "( -- g )", EE, "the step of the step moves (m, or rad for the o-rotations)", |c, r| {
        let g = r.borrow().grid;
        c.push_double(g);
        Ok(())
    }),
    w("setGridSize", "( g -- )", EE, "gridSize := g, 0 < g ≤ 1", |c, r| {
        let g = pop_in_range(c, "grid size", 0.0, 1.0, true)?;
        set_grid(r, g)
    }),
    grid!("setGridSizeNowThatsCoarse", 0.08),
    grid!("setGridSizeEvenCoarser", 0.04),
    grid!("setGridSizeCoarser", 0.02),
    grid!("setGridSizeCoarse", 0.01),
    grid!("setGridSizeMedium", 0.005),
    grid!("setGridSizeFine", 0.0025),
    grid!("setGridSizeVeryFine", 0.00125),
    w(
        "waitUntilAtCurrentPosition",
        "( -- )",
        EE,
        "set MOVING, then park until at the target (timeout 60 s is an error)",
        wait_at_target,
    ),
    w(
        "isAtCurrentPosition",
        "( -- 0|1 )",
        EE,
        "1 when the true pose is within w1GoThresh / w1AngleThresh of the target",
        |c, r| {
            let ee = the_ee(c, r)?;
            let t = ee.true_pose().map_err(|e| fail(c, e))?.value;
            let target = ee.target().map_err(|e| fail(c, e))?;
            let (go, ang) = (r.borrow().w1_go, r.borrow().w1_angle);
            c.push_bool(crate::capability::at_target(&t, &target, go, ang));
            Ok(())
        },
    ),
    w("setW1GoThresh", "( m -- )", EE, "the position tolerance of the at-target test (finite, > 0)", |c, r| {
        let v = pop_in_range(c, "w1GoThresh", 0.0, f64::MAX, true)?;
        r.borrow_mut().w1_go = v;
        Ok(())
    }),
    w("setW1AngleThresh", "( v -- )", EE, "the angle tolerance of the at-target test (finite, > 0)", |c, r| {
        let v = pop_in_range(c, "w1AngleThresh", 0.0, f64::MAX, true)?;
        r.borrow_mut().w1_angle = v;
        Ok(())
    }),
    w(
        "resetW1ThreshToDefault",
        "( -- )",
        EE,
        "w1GoThresh and w1AngleThresh back to the config's (0.03, 0.02)",
        |_, r| {
            let mut m = r.borrow_mut();
            let mv = m.handles.config.config.movement.clone().unwrap_or_default();
            m.w1_go = mv.w1_go_thresh.unwrap_or(0.03);
            m.w1_angle = mv.w1_angle_thresh.unwrap_or(0.02);
            Ok(())
        },
    ),
    w("comeToStop", "( -- )", EE, "park until the movement state is STOPPED or BLOCKED (30 s is an error)", |c, r| {
        let t = r.borrow().timeout(|t| t.come_to_stop_s, 30.0);
        wait::start(c, Wait::Stop, t, 0.0, 0.0)
    }),
    w("comeToHover", "( -- )", EE, "park until the movement state is HOVERING (3 s is an error)", |c, r| {
        let t = r.borrow().timeout(|t| t.come_to_hover_s, 3.0);
        wait::start(c, Wait::Hover, t, 0.0, 0.0)
    }),
    w("movementState", "( -- \"STOPPED\" )", EE, "ARMED, MOVING, HOVERING, STOPPED or BLOCKED", |c, r| {
        let s = the_ee(c, r)?.movement_state().map_err(|e| fail(c, e))?;
        c.push(back_lang::Value::str(s.name()));
        Ok(())
    }),
    w("setMovementStateToMoving", "( -- )", EE, "movement state := MOVING (anchored at the true pose)", |c, r| {
        the_ee(c, r)?.set_moving().map_err(|e| fail(c, e))
    }),
    w("setArmedThreshold", "( m -- )", EE, "how far a tug must pull the arm off its target (finite, > 0)", |c, r| {
        threshold(c, r, "armed threshold")
    }),
    w("setMovingThreshold", "( m -- )", EE, "the travel that counts as moving (finite, > 0)", |c, r| {
        threshold(c, r, "moving threshold")
    }),
    w("setHoverThreshold", "( m -- )", EE, "the travel and error that count as hovering (finite, > 0)", |c, r| {
        threshold(c, r, "hover threshold")
    }),
    w(
        "waitUntilEndpointCallbackReceived",
        "( -- )",
        EE,
        "wait for a true-pose sample newer than the call (5 s)",
        |c, r| {
            let t = r.borrow().timeout(|t| t.fresh_state_s, 5.0);
            wait::start(c, Wait::EndpointFresh, t, 0.0, 0.0)
        },
    ),
    w("setSpeed", "( r -- )", EE, "speed ratio := r, 0 < r ≤ 1 (default 0.5); applies at once", |c, r| {
        let v = pop_in_range(c, "speed ratio", 0.0, 1.0, true)?;
        set_speed(c, r, v)
    }),
    w("getSpeed", "( -- r )", EE, "the speed ratio (alias currentSpeed)", get_speed),
    w("currentSpeed", "( -- r )", EE, "the speed ratio (alias of getSpeed)", get_speed),
    speed!("hundredthImpulse", 0.01),
    speed!("tenthImpulse", 0.1),
    speed!("quarterImpulse", 0.25),
    speed!("halfImpulse", 0.5),
    speed!("fullImpulse", 1.0),
    speed!("cruisingSpeed", 1.0),
    speed!("approachSpeed", 0.05),
    speed!("departureSpeed", 0.05),
    speed!("rasterScanningSpeed", 0.1),
    speed!("fasterRasterScanningSpeed", 0.1),
    speed!("streamImageSpeed", 0.05),
    speed!("iRCalibrationSpeed", 0.04),
    w("zeroGOn", "( -- )", EE, "zero-G: the target follows the true pose and nothing is commanded", |c, r| {
        the_ee(c, r)?.set_zero_g(true).map_err(|e| fail(c, e))
    }),
    w("zeroGOff", "( -- )", EE, "zero-G off: the target holds again", |c, r| {
        the_ee(c, r)?.set_zero_g(false).map_err(|e| fail(c, e))
    }),
    w("zeroGToggle", "( -- )", EE, "zero-G on ↔ off", |c, r| {
        let ee = the_ee(c, r)?;
        let on = ee.zero_g().map_err(|e| fail(c, e))?;
        ee.set_zero_g(!on).map_err(|e| fail(c, e))
    }),
    w("zeroG", "( -- 0|1 )", EE, "1 when zero-G is on", |c, r| {
        let on = the_ee(c, r)?.zero_g().map_err(|e| fail(c, e))?;
        c.push_bool(on);
        Ok(())
    }),
    w("publishCommandsOn", "( -- )", EE, "commands reach the robot again (it drives to the current target)", |c, r| {
        the_ee(c, r)?.set_commands_enabled(true).map_err(|e| fail(c, e))
    }),
    w("publishCommandsOff", "( -- )", EE, "targets may change but nothing is commanded", |c, r| {
        the_ee(c, r)?.set_commands_enabled(false).map_err(|e| fail(c, e))
    }),
    w("beeHome", "( -- pose )", EE, "the config's home pose", |c, r| {
        let h = r.borrow().home;
        c.push(pose_value(&h));
        Ok(())
    }),
    w("setBeeHome", "( pose -- )", EE, "home := pose", |c, r| {
        let p = c.check(1, "a pose", |a| a[0].as_pose().copied())?;
        let pose = to_pose(c, &p)?;
        r.borrow_mut().home = pose;
        c.drop_args(1);
        Ok(())
    }),
    w("assumeBeeHome", "( -- )", EE, "target := home, no wait", |c, r| {
        let h = r.borrow().home;
        set_target(c, r, h)
    }),
    named!("assumeCrane1", "crane1"),
    named!("assumeShrugPose", "shrug"),
    named!("assumeHandingPose", "handing"),
    named!("assumeCalibrationPose", "calibration"),
    named!("assumeBackScanningPose", "back_scanning"),
    R1[0],
    R1[1],
    R2[0],
    R2[1],
    R3[0],
    R3[1],
    R4[0],
    R4[1],
    R5[0],
    R5[1],
    R6[0],
    R6[1],
    w("moveToRegister", "( n -- )", EE, "target := register n, n in 1..6", |c, r| {
        let n = c.check(1, "an integer", |a| a[0].as_int())?;
        if !(1..=6).contains(&n) {
            return Err(fail(
                c,
                RobotError::OutOfRange { what: "register".into(), value: n as f64, range: "1..6".into() },
            ));
        }
        register(c, r, (n - 1) as usize, false)?;
        c.drop_args(1);
        Ok(())
    }),
    w("currentTableZ", "( -- z )", EE, "depth of the table below the frame origin (−surface_z)", |c, r| {
        let z = r.borrow().table_z;
        c.push_double(z);
        Ok(())
    }),
    w("setCurrentTableZ", "( z -- )", EE, "currentTableZ := z (finite)", |c, r| {
        let z = pop_in_range(c, "table z", f64::MIN, f64::MAX, false)?;
        r.borrow_mut().table_z = z;
        Ok(())
    }),
    w("pickFlushFactor", "( -- m )", EE, "EE height above the table at touchDown", |c, r| {
        let v = r.borrow().pick_flush;
        c.push_double(v);
        Ok(())
    }),
    w("setPickFlushFactor", "( m -- )", EE, "pickFlushFactor := m (finite)", |c, r| {
        let v = pop_in_range(c, "pick flush factor", f64::MIN, f64::MAX, false)?;
        r.borrow_mut().pick_flush = v;
        Ok(())
    }),
    w(
        "changeToHeight",
        "( i -- )",
        EE,
        "target z := (min_height − tableZ) + i·(max_height − min_height)/(heights − 1), 0 ≤ i < heights",
        |c, r| {
            let i = c.check(1, "an integer", |a| a[0].as_int())?;
            change_to_height(c, r, i)?;
            c.drop_args(1);
            Ok(())
        },
    ),
    height!("changeToHeight0", 0),
    height!("changeToHeight1", 1),
    height!("changeToHeight2", 2),
    height!("changeToHeight3", 3),
    w("touchDown", "( -- )", EE, "target z := pickFlushFactor − tableZ, then waitUntilAtCurrentPosition", |c, r| {
        let (pf, tz) = (r.borrow().pick_flush, r.borrow().table_z);
        let mut t = target(c, r)?;
        t.translation.z = pf - tz;
        set_target(c, r, t)?;
        wait_at_target(c, r)
    }),
];
