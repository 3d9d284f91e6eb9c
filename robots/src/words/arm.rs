//! The Arm, Gripper, Range and Camera words (§6.4).

use super::state::RobotRef;
use super::wait::{self, Wait};
use super::{fail, pose_value, to_pose, w, Needs, RobotWord};
use crate::capability::{Arm, Camera, Capability, ControlMode, Gripper, RangeSensor, RobotError};
use back_lang::{Ctx, RuntimeError};
use std::sync::Arc;

const ARM: Needs = Needs::Cap(Capability::Arm);
const GRIPPER: Needs = Needs::Cap(Capability::Gripper);
const RANGE: Needs = Needs::Cap(Capability::Range);
const CAMERA: Needs = Needs::Cap(Capability::Camera);

fn missing(ctx: &Ctx, robot: &RobotRef, c: &str) -> RuntimeError {
    fail(ctx, RobotError::NoCapability { config: robot.borrow().name(), capability: c.into() })
}

fn arm(ctx: &Ctx, robot: &RobotRef) -> Result<Arc<dyn Arm>, RuntimeError> {
    robot.borrow().handles.arm.clone().ok_or_else(|| missing(ctx, robot, "arm"))
}

fn gripper(ctx: &Ctx, robot: &RobotRef) -> Result<Arc<dyn Gripper>, RuntimeError> {
    robot.borrow().handles.gripper.clone().ok_or_else(|| missing(ctx, robot, "gripper"))
}

fn range(ctx: &Ctx, robot: &RobotRef) -> Result<Arc<dyn RangeSensor>, RuntimeError> {
    robot.borrow().handles.range.clone().ok_or_else(|| missing(ctx, robot, "range"))
}

fn camera(ctx: &Ctx, robot: &RobotRef) -> Result<Arc<dyn Camera>, RuntimeError> {
    robot.borrow().handles.camera.clone().ok_or_else(|| missing(ctx, robot, "camera"))
}

/// Pops the arm's joint count of numbers (a0 pushed first).
fn joint_args(ctx: &mut Ctx, n: usize) -> Result<Vec<f64>, RuntimeError> {
    let desc = format!("{n} numbers");
    ctx.check(n, &desc, |a| a.iter().map(|v| v.as_f64()).collect::<Option<Vec<f64>>>())
}

fn move_joints(ctx: &mut Ctx, robot: &RobotRef, relative: bool) -> Result<(), RuntimeError> {
    let a = arm(ctx, robot)?;
    let n = a.joint_names().len();
    let mut q = joint_args(ctx, n)?;
    if relative {
        let t = a.joint_target().map_err(|e| fail(ctx, e))?;
        for (v, t) in q.iter_mut().zip(t) {
            *v += t;
        }
    }
    a.set_joint_target(&q).map_err(|e| fail(ctx, e))?;
    ctx.drop_args(n);
    Ok(())
}

fn joint_index(ctx: &mut Ctx, robot: &RobotRef) -> Result<(Arc<dyn Arm>, usize), RuntimeError> {
    let a = arm(ctx, robot)?;
    let n = a.joint_names().len();
    let i = ctx.check(1, "an integer", |v| v[0].as_int())?;
    if i < 0 || i as usize >= n {
        return Err(fail(
            ctx,
            RobotError::OutOfRange { what: "joint index".into(), value: i as f64, range: format!("0..{}", n - 1) },
        ));
    }
    ctx.drop_args(1);
    Ok((a, i as usize))
}

fn command_gripper(ctx: &mut Ctx, robot: &RobotRef, percent: f64) -> Result<(), RuntimeError> {
    gripper(ctx, robot)?.command(percent).map_err(|e| fail(ctx, e))
}

pub const WORDS: &[RobotWord] = &[
    w(
        "setControlModeAngles",
        "( -- )",
        ARM,
        "Joints mode: joint targets are commanded, the pose target is their FK",
        |c, r| arm(c, r)?.set_control_mode(ControlMode::Joints).map_err(|e| fail(c, e)),
    ),
    w("setControlModeEePosition", "( -- )", ARM, "Pose mode (the default), target := true pose", |c, r| {
        arm(c, r)?.set_control_mode(ControlMode::Pose).map_err(|e| fail(c, e))
    }),
    w(
        "moveJointsToAngles",
        "( a0 … a6 -- )",
        ARM,
        "joint targets := the angles (rad, a0 pushed first); Joints mode only",
        |c, r| move_joints(c, r, false),
    ),
    w("moveJointsByAngles", "( a0 … a6 -- )", ARM, "joint targets += the angles (rad); Joints mode only", |c, r| {
        move_joints(c, r, true)
    }),
    w("pushCurrentJointAngle", "( i -- a )", ARM, "the joint target of joint i (0-based)", |c, r| {
        let (a, i) = joint_index(c, r)?;
        let t = a.joint_target().map_err(|e| fail(c, e))?;
        c.push_double(t[i]);
        Ok(())
    }),
    w("trueJointAngle", "( i -- a )", ARM, "the measured angle of joint i", |c, r| {
        let (a, i) = joint_index(c, r)?;
        let s = a.joint_state().map_err(|e| fail(c, e))?;
        c.push_double(s.value.positions[i]);
        Ok(())
    }),
    w("pushCurrentJointAngles", "( -- a0 … a6 )", ARM, "every joint target", |c, r| {
        let t = arm(c, r)?.joint_target().map_err(|e| fail(c, e))?;
        for v in t {
            c.push_double(v);
        }
        Ok(())
    }),
    w("jointName", "( i -- \"left_s0\" )", ARM, "the name of joint i", |c, r| {
        let (a, i) = joint_index(c, r)?;
        let n = a.joint_names()[i].clone();
        c.push(back_lang::Value::str(n));
        Ok(())
    }),
    w("openGripper", "( -- )", GRIPPER, "command 100 % open", |c, r| command_gripper(c, r, 100.0)),
    w("closeGripper", "( -- )", GRIPPER, "command 0 % (closing stops early on an object)", |c, r| {
        command_gripper(c, r, 0.0)
    }),
    w("openGripperInt", "( percent -- )", GRIPPER, "command percent open, 0 ≤ percent ≤ 100", |c, r| {
        let v = c.check(1, "a number", |a| a[0].as_f64())?;
        command_gripper(c, r, v)?;
        c.drop_args(1);
        Ok(())
    }),
    w("gripperPosition", "( -- percent )", GRIPPER, "the measured opening", |c, r| {
        let s = gripper(c, r)?.state().map_err(|e| fail(c, e))?;
        c.push_double(s.value.position);
        Ok(())
    }),
    w("isGripperMoving", "( -- 0|1 )", GRIPPER, "1 while the fingers move", |c, r| {
        let s = gripper(c, r)?.state().map_err(|e| fail(c, e))?;
        c.push_bool(s.value.moving);
        Ok(())
    }),
    w("isGripperGripping", "( -- 0|1 )", GRIPPER, "1 when closing stopped on an object", |c, r| {
        let s = gripper(c, r)?.state().map_err(|e| fail(c, e))?;
        c.push_bool(s.value.gripping);
        Ok(())
    }),
    w(
        "waitUntilGripperNotMoving",
        "( -- )",
        GRIPPER,
        "wait for a fresh gripper sample, then until still for 0.25 s (5 s)",
        |c, r| {
            let t = r.borrow().timeout(|t| t.gripper_wait_s, 5.0);
            wait::start(c, Wait::GripperStill, t, -1.0, 0.0)
        },
    ),
    w("setGripperMovingForce", "( percent -- )", GRIPPER, "the moving force, 0..100", |c, r| {
        let v = c.check(1, "a number", |a| a[0].as_f64())?;
        gripper(c, r)?.set_moving_force(v).map_err(|e| fail(c, e))?;
        c.drop_args(1);
        Ok(())
    }),
    w(
        "waitForTugThenOpenGripper",
        "( -- )",
        GRIPPER,
        "ARMED, park until someone pulls the arm off its target, then open",
        |c, r| {
            let ee = r.borrow().handles.end_effector.clone();
            let Some(ee) = ee else { return Err(missing(c, r, "end-effector")) };
            ee.arm_tug().map_err(|e| fail(c, e))?;
            wait::start(c, Wait::Tug, f64::INFINITY, 0.0, 0.0)
        },
    ),
    w(
        "eeRange",
        "( -- m )",
        RANGE,
        "the last range reading; eeRangeMaxValue (65.535) when nothing is in range",
        |c, r| {
            let rs = range(c, r)?;
            let v = rs.reading().map_err(|e| fail(c, e))?;
            let out = v.value.range.unwrap_or(rs.out_of_range_value());
            if let Some(sim) = r.borrow().handles.sim.clone() {
                if let Ok(mut w) = sim.world().lock() {
                    if w.tracing {
                        let t = w.time();
                        w.range_log.push((t, sim_name(r), out));
                    }
                }
            }
            c.push_double(out);
            Ok(())
        },
    ),
    w("eeRangeMaxValue", "( -- m )", RANGE, "the out-of-range value (65.535)", |c, r| {
        let v = range(c, r)?.out_of_range_value();
        c.push_double(v);
        Ok(())
    }),
    w(
        "setTable",
        "( -- )",
        RANGE,
        "measure the table: straight down, average the range over 0.5 s, currentTableZ := mean − true pz",
        |c, r| {
            range(c, r)?;
            let ee = r.borrow().handles.end_effector.clone();
            let Some(ee) = ee else { return Err(missing(c, r, "end-effector")) };
            let t = ee.true_pose().map_err(|e| fail(c, e))?.value;
            let down = t.rotation * nalgebra::Vector3::z();
            let tilt = down.angle(&-nalgebra::Vector3::z());
            if tilt > 0.1 {
                return Err(
                    c.error(format!("the end effector is tilted {tilt:.3} rad from straight down (at most 0.1)"))
                );
            }
            wait::start(c, Wait::SetTable, 5.0, 0.0, 0.0)
        },
    ),
    w("trueCameraPose", "( -- pose )", CAMERA, "true EE pose ∘ hand camera offset", |c, r| {
        let cam = camera(c, r)?;
        let ee = r.borrow().handles.end_effector.clone();
        let Some(ee) = ee else { return Err(missing(c, r, "end-effector")) };
        let t = ee.true_pose().map_err(|e| fail(c, e))?.value;
        let off = cam.hand_offset().map_err(|e| fail(c, e))?;
        c.push(pose_value(&(t * off)));
        Ok(())
    }),
    w("handCameraOffset", "( -- pose )", CAMERA, "the camera's pose relative to the EE", |c, r| {
        let off = camera(c, r)?.hand_offset().map_err(|e| fail(c, e))?;
        c.push(pose_value(&off));
        Ok(())
    }),
    w("setHandCameraOffset", "( pose -- )", CAMERA, "the camera's pose relative to the EE := pose", |c, r| {
        let p = c.check(1, "a pose", |a| a[0].as_pose().copied())?;
        let pose = to_pose(c, &p)?;
        camera(c, r)?.set_hand_offset(pose).map_err(|e| fail(c, e))?;
        c.drop_args(1);
        Ok(())
    }),
    w(
        "waitUntilImageCallbackReceived",
        "( -- )",
        CAMERA,
        "wait for a camera frame newer than the call (5 s)",
        |c, r| {
            camera(c, r)?.set_subscribed(true).map_err(|e| fail(c, e))?;
            let t = r.borrow().timeout(|t| t.fresh_state_s, 5.0);
            wait::start(c, Wait::ImageFresh, t, 0.0, 0.0)
        },
    ),
];

fn sim_name(r: &RobotRef) -> String {
    r.borrow().name()
}
