//! The Head, MobileBase and Torso words (§6.5).

use super::state::RobotRef;
use super::wait::{self, Wait};
use super::{fail, pose_value, w, Needs, RobotWord};
use crate::capability::{Capability, Head, MobileBase, RobotError, Torso, Twist};
use crate::config::Kind;
use back_lang::{Ctx, RuntimeError};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::sync::Arc;

const HEAD: Needs = Needs::Cap(Capability::Head);
const BAXTER_HEAD: Needs = Needs::KindCap(Kind::Baxter, Capability::Head);
const BASE: Needs = Needs::Cap(Capability::Base);
const TORSO: Needs = Needs::Cap(Capability::Torso);

fn missing(ctx: &Ctx, robot: &RobotRef, c: &str) -> RuntimeError {
    fail(ctx, RobotError::NoCapability { config: robot.borrow().name(), capability: c.into() })
}

fn head(ctx: &Ctx, r: &RobotRef) -> Result<Arc<dyn Head>, RuntimeError> {
    r.borrow().handles.head.clone().ok_or_else(|| missing(ctx, r, "head"))
}

fn base(ctx: &Ctx, r: &RobotRef) -> Result<Arc<dyn MobileBase>, RuntimeError> {
    r.borrow().handles.base.clone().ok_or_else(|| missing(ctx, r, "mobile base"))
}

fn torso(ctx: &Ctx, r: &RobotRef) -> Result<Arc<dyn Torso>, RuntimeError> {
    r.borrow().handles.torso.clone().ok_or_else(|| missing(ctx, r, "torso"))
}

/// Sets pan and/or tilt targets, keeping the other.
fn head_to(
    ctx: &mut Ctx,
    r: &RobotRef,
    pan: Option<f64>,
    tilt: Option<f64>,
    speed: Option<f64>,
) -> Result<(), RuntimeError> {
    let h = head(ctx, r)?;
    if tilt.is_some() && h.tilt_limits().is_none() {
        return Err(ctx.error(format!("config `{}` has a head without tilt", r.borrow().name())));
    }
    let s = h.state().map_err(|e| fail(ctx, e))?;
    h.set_target(pan.unwrap_or(s.target_pan), tilt.unwrap_or(s.target_tilt), speed.unwrap_or(1.0))
        .map_err(|e| fail(ctx, e))
}

fn pop_number(ctx: &mut Ctx) -> Result<f64, RuntimeError> {
    ctx.check(1, "a number", |a| a[0].as_f64())
}

fn head_step(ctx: &mut Ctx, r: &RobotRef, dpan: f64, dtilt: f64) -> Result<(), RuntimeError> {
    let g = r.borrow().head_grid;
    let s = head(ctx, r)?.state().map_err(|e| fail(ctx, e))?;
    let tilt = (dtilt != 0.0).then_some(s.target_tilt + dtilt * g);
    head_to(ctx, r, Some(s.target_pan + dpan * g), tilt, None)
}

fn twist(ctx: &mut Ctx, r: &RobotRef, t: Twist, n: usize) -> Result<(), RuntimeError> {
    base(ctx, r)?.send_twist(t).map_err(|e| fail(ctx, e))?;
    ctx.drop_args(n);
    Ok(())
}

fn one_velocity(ctx: &mut Ctx, r: &RobotRef, which: usize) -> Result<(), RuntimeError> {
    let v = pop_number(ctx)?;
    let mut t = Twist::default();
    match which {
        0 => t.vx = v,
        1 => t.vy = v,
        _ => t.wz = v,
    }
    twist(ctx, r, t, 1)
}

fn torso_step(ctx: &mut Ctx, r: &RobotRef, sign: f64) -> Result<(), RuntimeError> {
    let g = r.borrow().torso_grid;
    let t = torso(ctx, r)?;
    let (target, _) = t.state().map_err(|e| fail(ctx, e))?;
    t.set_target(target + sign * g).map_err(|e| fail(ctx, e))
}

pub const WORDS: &[RobotWord] = &[
    w("headPanTo", "( rad -- )", HEAD, "head pan target := rad", |c, r| {
        let v = pop_number(c)?;
        head_to(c, r, Some(v), None, None)?;
        c.drop_args(1);
        Ok(())
    }),
    w("headTiltTo", "( rad -- )", HEAD, "head tilt target := rad (> 0 looks down; Baxter has no tilt)", |c, r| {
        let v = pop_number(c)?;
        head_to(c, r, None, Some(v), None)?;
        c.drop_args(1);
        Ok(())
    }),
    w("headPan", "( -- rad )", HEAD, "the measured head pan", |c, r| {
        let s = head(c, r)?.state().map_err(|e| fail(c, e))?;
        c.push_double(s.pan);
        Ok(())
    }),
    w("headTilt", "( -- rad )", HEAD, "the measured head tilt", |c, r| {
        let s = head(c, r)?.state().map_err(|e| fail(c, e))?;
        c.push_double(s.tilt);
        Ok(())
    }),
    w("panUp", "( -- )", HEAD, "pan target += head grid (0.1 rad)", |c, r| head_step(c, r, 1.0, 0.0)),
    w("panDown", "( -- )", HEAD, "pan target -= head grid", |c, r| head_step(c, r, -1.0, 0.0)),
    w("tiltUp", "( -- )", HEAD, "tilt target += head grid", |c, r| head_step(c, r, 0.0, 1.0)),
    w("tiltDown", "( -- )", HEAD, "tilt target -= head grid", |c, r| head_step(c, r, 0.0, -1.0)),
    w("setHeadGridSize", "( rad -- )", HEAD, "the head grid, 0 < g ≤ 1", |c, r| {
        let v = pop_number(c)?;
        crate::capability::in_range("head grid size", v, 0.0, 1.0, true).map_err(|e| fail(c, e))?;
        r.borrow_mut().head_grid = v;
        c.drop_args(1);
        Ok(())
    }),
    w("lookAt", "( x y z -- )", HEAD, "point the head at a point of the config frame", |c, r| {
        let [x, y, z] = c.check(3, "three numbers", |a| Some([a[0].as_f64()?, a[1].as_f64()?, a[2].as_f64()?]))?;
        for (n, v) in [("x", x), ("y", y), ("z", z)] {
            crate::capability::finite(n, v).map_err(|e| fail(c, e))?;
        }
        let h = head(c, r)?;
        let p = h.pivot().map_err(|e| fail(c, e))?;
        let horizontal = ((x - p[0]).powi(2) + (y - p[1]).powi(2)).sqrt();
        if horizontal < 1e-6 {
            return Err(c.error(format!("({x}, {y}, {z}) is straight above or below the head: no pan points at it")));
        }
        let (pan, tilt) = crate::kinematics::look_at(&Vector3::new(p[0], p[1], p[2]), &Vector3::new(x, y, z));
        let tilt = h.tilt_limits().map(|_| tilt);
        head_to(c, r, Some(pan), tilt, None)?;
        c.drop_args(3);
        Ok(())
    }),
    w(
        "waitUntilHeadAtTarget",
        "( -- )",
        HEAD,
        "park until pan and tilt are within 0.01 rad of their targets (10 s)",
        |c, r| {
            let t = r.borrow().timeout(|t| t.head_wait_s, 10.0);
            wait::start(c, Wait::HeadAtTarget, t, 0.0, 0.0)
        },
    ),
    w(
        "setHeadPanTargetSpeed",
        "( pan speed -- )",
        BAXTER_HEAD,
        "pan target and speed 0 < s ≤ 1 of the head's max speed",
        |c, r| {
            let [pan, speed] = c.check(2, "two numbers", |a| Some([a[0].as_f64()?, a[1].as_f64()?]))?;
            head_to(c, r, Some(pan), None, Some(speed))?;
            c.drop_args(2);
            Ok(())
        },
    ),
    w("nod", "( -- )", BAXTER_HEAD, "nod (0.6 s); parks until done", |c, r| {
        head(c, r)?.nod().map_err(|e| fail(c, e))?;
        wait::start(c, Wait::Nod, 5.0, 0.0, 0.0)
    }),
    w("shakeHeadPositive", "( -- )", BAXTER_HEAD, "pan target := +π/2", |c, r| {
        head_to(c, r, Some(std::f64::consts::FRAC_PI_2), None, None)
    }),
    w("shakeHeadNegative", "( -- )", BAXTER_HEAD, "pan target := −π/2", |c, r| {
        head_to(c, r, Some(-std::f64::consts::FRAC_PI_2), None, None)
    }),
    w("centerHead", "( -- )", BAXTER_HEAD, "pan target := 0", |c, r| head_to(c, r, Some(0.0), None, None)),
    w("baseSendTwist", "( vx vy wz -- )", BASE, "base-frame velocity held for 0.5 s unless re-sent", |c, r| {
        let [vx, vy, wz] = c.check(3, "three numbers", |a| Some([a[0].as_f64()?, a[1].as_f64()?, a[2].as_f64()?]))?;
        twist(c, r, Twist { vx, vy, wz }, 3)
    }),
    w("baseSendXVel", "( v -- )", BASE, "twist (v, 0, 0)", |c, r| one_velocity(c, r, 0)),
    w("baseSendYVel", "( v -- )", BASE, "twist (0, v, 0)", |c, r| one_velocity(c, r, 1)),
    w("baseSendOZVel", "( v -- )", BASE, "twist (0, 0, v)", |c, r| one_velocity(c, r, 2)),
    w("baseStopTwist", "( -- )", BASE, "zero twist", |c, r| base(c, r)?.stop().map_err(|e| fail(c, e))),
    w("moveBase", "( x y theta -- )", BASE, "target := (x, y, yaw θ) in odom, no wait", |c, r| {
        let [x, y, th] = c.check(3, "three numbers", |a| Some([a[0].as_f64()?, a[1].as_f64()?, a[2].as_f64()?]))?;
        for (n, v) in [("x", x), ("y", y), ("theta", th)] {
            crate::capability::finite(n, v).map_err(|e| fail(c, e))?;
        }
        let ee = r.borrow().handles.end_effector.clone();
        let Some(ee) = ee else { return Err(missing(c, r, "end-effector")) };
        let z = ee.target().map_err(|e| fail(c, e))?.translation.z;
        let p =
            Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::from_axis_angle(&Vector3::z_axis(), th));
        ee.set_target(p).map_err(|e| fail(c, e))?;
        c.drop_args(3);
        Ok(())
    }),
    w("odomPose", "( -- pose )", BASE, "the base's true pose in odom", |c, r| {
        let ee = r.borrow().handles.end_effector.clone();
        let Some(ee) = ee else { return Err(missing(c, r, "end-effector")) };
        let t = ee.true_pose().map_err(|e| fail(c, e))?;
        c.push(pose_value(&t.value));
        Ok(())
    }),
    w("torsoUp", "( -- )", TORSO, "torso target += torso grid (0.01 m)", |c, r| torso_step(c, r, 1.0)),
    w("torsoDown", "( -- )", TORSO, "torso target -= torso grid", |c, r| torso_step(c, r, -1.0)),
    w("setTorsoGridSize", "( m -- )", TORSO, "the torso grid, 0 < g ≤ 0.3", |c, r| {
        let v = pop_number(c)?;
        crate::capability::in_range("torso grid size", v, 0.0, 0.3, true).map_err(|e| fail(c, e))?;
        r.borrow_mut().torso_grid = v;
        c.drop_args(1);
        Ok(())
    }),
    w("torsoSetTarget", "( m -- )", TORSO, "torso target := m, inside the lift range", |c, r| {
        let v = pop_number(c)?;
        torso(c, r)?.set_target(v).map_err(|e| fail(c, e))?;
        c.drop_args(1);
        Ok(())
    }),
    w("targetTorsoPosition", "( -- m )", TORSO, "the torso target", |c, r| {
        let (t, _) = torso(c, r)?.state().map_err(|e| fail(c, e))?;
        c.push_double(t);
        Ok(())
    }),
    w("trueTorsoPosition", "( -- m )", TORSO, "the measured torso lift", |c, r| {
        let (_, p) = torso(c, r)?.state().map_err(|e| fail(c, e))?;
        c.push_double(p);
        Ok(())
    }),
    w("waitUntilTorsoAtCurrentPosition", "( -- )", TORSO, "park until within 0.005 m of the target (60 s)", |c, r| {
        let t = r.borrow().timeout(|t| t.torso_wait_s, 60.0);
        wait::start(c, Wait::TorsoAtTarget, t, 0.0, 0.0)
    }),
];
