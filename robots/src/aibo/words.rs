//! `AiboPack`: the dog words (§6.9): intended joints in degrees, posture words, motors, the
//! gait with its waits, the body pose, the IR ranges and the accelerometer, and the aiboPose
//! compound of 18 numbers with its accessors.

use super::{AiboPose, AIBO_JOINTS, LAY, LIMITS, SIT, STAND};
use crate::capability::{AiboRange, Capability, Gait, RobotError};
use crate::config::Kind;
use crate::words::{fail, pose_value, register_table, start_wait, w, Needs, RobotRef, RobotWord, Wait};
use back_lang::{Ctx, Registry, RegistryError, RuntimeError, Value, WordPack};
use std::sync::Arc;

const DOG: Needs = Needs::KindCap(Kind::Aibo, Capability::Gait);

fn gait(ctx: &Ctx, r: &RobotRef) -> Result<Arc<dyn Gait>, RuntimeError> {
    r.borrow()
        .handles
        .gait
        .clone()
        .ok_or_else(|| fail(ctx, RobotError::NoCapability { config: r.borrow().name(), capability: "gait".into() }))
}

/// An intended joint value, checked against its limits.
fn set_joint(ctx: &mut Ctx, r: &RobotRef, j: usize, value: f64) -> Result<(), RuntimeError> {
    let (lo, hi) = LIMITS[j];
    crate::capability::finite(AIBO_JOINTS[j], value).map_err(|e| fail(ctx, e))?;
    if value < lo || value > hi {
        return Err(fail(ctx, RobotError::JointLimit { joint: AIBO_JOINTS[j].into(), value, lo, hi }));
    }
    r.borrow_mut().aibo_intended[j] = value;
    Ok(())
}

fn joint_to(ctx: &mut Ctx, r: &RobotRef, j: usize, relative: bool) -> Result<(), RuntimeError> {
    let v = ctx.check(1, "a number (degrees)", |a| a[0].as_f64())?;
    let base = if relative { r.borrow().aibo_intended[j] } else { 0.0 };
    set_joint(ctx, r, j, base + v)?;
    ctx.drop_args(1);
    Ok(())
}

fn joint_step(ctx: &mut Ctx, r: &RobotRef, j: usize, sign: f64) -> Result<(), RuntimeError> {
    let (cur, g) = (r.borrow().aibo_intended[j], r.borrow().aibo_grid);
    set_joint(ctx, r, j, cur + sign * g)
}

/// An aiboPose value: a compound of the 18 joint values.
fn pose_compound(p: &AiboPose) -> Value {
    Value::compound(p.iter().map(|v| Value::Double(*v)).collect())
}

fn as_aibo_pose(v: &Value) -> Option<AiboPose> {
    let l = v.as_list()?;
    if l.elems.len() != 18 {
        return None;
    }
    let mut p = [0.0; 18];
    for (o, e) in p.iter_mut().zip(&l.elems) {
        *o = e.as_f64()?;
    }
    Some(p)
}

const POSE_DESC: &str = "an aiboPose (a compound of 18 numbers)";

fn pose_get(ctx: &mut Ctx, j: usize) -> Result<(), RuntimeError> {
    let p = ctx.take(1, POSE_DESC, |a| as_aibo_pose(&a[0]))?;
    ctx.push_double(p[j]);
    Ok(())
}

fn pose_set(ctx: &mut Ctx, j: usize) -> Result<(), RuntimeError> {
    let (mut p, v) = ctx.take(2, "an aiboPose and a number", |a| Some((as_aibo_pose(&a[0])?, a[1].as_f64()?)))?;
    p[j] = v;
    ctx.push(pose_compound(&p));
    Ok(())
}

fn send(ctx: &mut Ctx, r: &RobotRef) -> Result<(), RuntimeError> {
    let p = r.borrow().aibo_intended;
    gait(ctx, r)?.send_joints(&p).map_err(|e| fail(ctx, e))
}

fn posture(ctx: &mut Ctx, r: &RobotRef, p: AiboPose) -> Result<(), RuntimeError> {
    let g = gait(ctx, r)?;
    g.send_joints(&p).map_err(|e| fail(ctx, e))?;
    r.borrow_mut().aibo_intended = p;
    Ok(())
}

fn walk(ctx: &mut Ctx, r: &RobotRef, turn: bool, per_unit: Option<f64>) -> Result<(), RuntimeError> {
    let v = ctx.check(1, "a number", |a| a[0].as_f64())?;
    crate::capability::finite("argument", v).map_err(|e| fail(ctx, e))?;
    let seconds = match per_unit {
        Some(k) => v.abs() * k,
        None => v.abs(),
    };
    let g = gait(ctx, r)?;
    let dir = if v < 0.0 { -1.0 } else { 1.0 };
    if turn { g.turn(dir, seconds) } else { g.walk(dir, seconds) }.map_err(|e| fail(ctx, e))?;
    ctx.drop_args(1);
    Ok(())
}

fn seconds_per(r: &RobotRef, key: &str) -> f64 {
    let a = r.borrow().handles.config.config.aibo.clone().unwrap_or_default();
    match key {
        "walk" => a.walk_s_per_m.unwrap_or(12.0),
        _ => a.turn_s_per_rev.unwrap_or(10.0) / std::f64::consts::TAU,
    }
}

fn range(ctx: &mut Ctx, r: &RobotRef, s: AiboRange) -> Result<(), RuntimeError> {
    let v = gait(ctx, r)?.distance(s).map_err(|e| fail(ctx, e))?;
    ctx.push_double(v);
    Ok(())
}

fn accel(ctx: &mut Ctx, r: &RobotRef, k: usize) -> Result<(), RuntimeError> {
    let a = gait(ctx, r)?.accelerometer().map_err(|e| fail(ctx, e))?;
    ctx.push_double(a[k]);
    Ok(())
}

macro_rules! joint_words {
    ($j:literal, $name:literal) => {
        [
            w(
                concat!("dog", $name, "To"),
                "( deg -- )",
                DOG,
                concat!("intended ", $name, " := deg (limits checked)"),
                |c, r| joint_to(c, r, $j, false),
            ),
            w(concat!("dog", $name, "By"), "( deg -- )", DOG, concat!("intended ", $name, " += deg"), |c, r| {
                joint_to(c, r, $j, true)
            }),
            w(
                concat!("dog", $name, "Up"),
                "( -- )",
                DOG,
                concat!("intended ", $name, " += pose grid (2°)"),
                |c, r| joint_step(c, r, $j, 1.0),
            ),
            w(concat!("dog", $name, "Down"), "( -- )", DOG, concat!("intended ", $name, " -= pose grid"), |c, r| {
                joint_step(c, r, $j, -1.0)
            }),
        ]
    };
}

/// The four words of each joint.
static J: [[RobotWord; 4]; 18] = [
    joint_words!(0, "LegLF1"),
    joint_words!(1, "LegLF2"),
    joint_words!(2, "LegLF3"),
    joint_words!(3, "LegLH1"),
    joint_words!(4, "LegLH2"),
    joint_words!(5, "LegLH3"),
    joint_words!(6, "LegRH1"),
    joint_words!(7, "LegRH2"),
    joint_words!(8, "LegRH3"),
    joint_words!(9, "LegRF1"),
    joint_words!(10, "LegRF2"),
    joint_words!(11, "LegRF3"),
    joint_words!(12, "Neck"),
    joint_words!(13, "HeadPan"),
    joint_words!(14, "HeadTilt"),
    joint_words!(15, "TailPan"),
    joint_words!(16, "TailTilt"),
    joint_words!(17, "Mouth"),
];

pub const WORDS: &[RobotWord] = &[
    w("dogSetPoseGridSize", "( deg -- )", DOG, "the pose grid of dog<J>Up/Down, 0 < g ≤ 45", |c, r| {
        let v = c.check(1, "a number", |a| a[0].as_f64())?;
        crate::capability::in_range("pose grid", v, 0.0, 45.0, true).map_err(|e| fail(c, e))?;
        r.borrow_mut().aibo_grid = v;
        c.drop_args(1);
        Ok(())
    }),
    w("dogSendMotorState", "( -- )", DOG, "command the intended pose (motors must be on)", send),
    w("dogIntendedPose", "( -- aiboPose )", DOG, "the intended pose: a compound of 18 degrees", |c, r| {
        let p = r.borrow().aibo_intended;
        c.push(pose_compound(&p));
        Ok(())
    }),
    w("dogTruePose", "( -- aiboPose )", DOG, "the measured joints", |c, r| {
        let (_, p) = gait(c, r)?.joint_state().map_err(|e| fail(c, e))?;
        c.push(pose_compound(&p));
        Ok(())
    }),
    w("dogCreatePose", "( v1 … v18 -- aiboPose )", DOG, "collects 18 numbers into an aiboPose", |c, _| {
        let p = c.take(18, "18 numbers", |a| {
            let mut p = [0.0; 18];
            for (o, v) in p.iter_mut().zip(a) {
                *o = v.as_f64()?;
            }
            Some(p)
        })?;
        c.push(pose_compound(&p));
        Ok(())
    }),
    w("dogSetIntendedPose", "( aiboPose -- )", DOG, "intended := the pose (limits checked)", |c, r| {
        let p = c.check(1, POSE_DESC, |a| as_aibo_pose(&a[0]))?;
        let old = r.borrow().aibo_intended;
        for (j, v) in p.iter().enumerate() {
            if let Err(e) = set_joint(c, r, j, *v) {
                r.borrow_mut().aibo_intended = old;
                return Err(e);
            }
        }
        c.drop_args(1);
        Ok(())
    }),
    w("dogStay", "( -- )", DOG, "intended := true", |c, r| {
        let (_, p) = gait(c, r)?.joint_state().map_err(|e| fail(c, e))?;
        r.borrow_mut().aibo_intended = p;
        Ok(())
    }),
    w("dogWriteIntendedFromTrue", "( -- )", DOG, "intended := true", |c, r| {
        let (_, p) = gait(c, r)?.joint_state().map_err(|e| fail(c, e))?;
        r.borrow_mut().aibo_intended = p;
        Ok(())
    }),
    w("dogGetSensoryMotorStates", "( -- )", DOG, "wait for a state sample newer than the call (1 s)", |c, _| {
        start_wait(c, Wait::DogFresh, 1.0)
    }),
    w("dogMotorsOn", "( -- )", DOG, "motors on (holding the pose the joints are in)", |c, r| {
        let g = gait(c, r)?;
        g.set_motors(true).map_err(|e| fail(c, e))?;
        let (_, p) = g.joint_state().map_err(|e| fail(c, e))?;
        r.borrow_mut().aibo_intended = p;
        Ok(())
    }),
    w("dogMotorsOff", "( -- )", DOG, "motors off (the gait stops)", |c, r| {
        gait(c, r)?.set_motors(false).map_err(|e| fail(c, e))
    }),
    w("dogStop", "( -- )", DOG, "stop walking and hold (intended := true)", |c, r| {
        let g = gait(c, r)?;
        g.stop().map_err(|e| fail(c, e))?;
        // Holding means the joints stay where they are: the intended pose follows, so that
        // `dogComeToStop` and the next `dogSendMotorState` do not pull them back.
        let (_, p) = g.joint_state().map_err(|e| fail(c, e))?;
        r.borrow_mut().aibo_intended = p;
        Ok(())
    }),
    w("dogStandUp", "( -- )", DOG, "intended := the stand posture, then send", |c, r| posture(c, r, STAND)),
    w("dogSitDown", "( -- )", DOG, "intended := the sit posture, then send", |c, r| posture(c, r, SIT)),
    w("dogLayDown", "( -- )", DOG, "intended := the lying posture, then send", |c, r| posture(c, r, LAY)),
    w("dogWalkSeconds", "( s -- )", DOG, "walk for |s| seconds (negative = back), no wait", |c, r| {
        walk(c, r, false, None)
    }),
    w("dogTurnSeconds", "( s -- )", DOG, "turn for |s| seconds (positive = counter-clockwise), no wait", |c, r| {
        walk(c, r, true, None)
    }),
    w("dogWalkMeters", "( m -- )", DOG, "walk m metres (m·12 s), no wait", |c, r| {
        let k = seconds_per(r, "walk");
        walk(c, r, false, Some(k))
    }),
    w(
        "dogTurnRadians",
        "( r -- )",
        DOG,
        "turn r radians (r/(2π)·10 s, positive = counter-clockwise), no wait",
        |c, r| {
            let k = seconds_per(r, "turn");
            walk(c, r, true, Some(k))
        },
    ),
    w("dogStopWalkTurn", "( -- )", DOG, "stop the gait", |c, r| gait(c, r)?.stop().map_err(|e| fail(c, e))),
    w("dogWaitUntilGaitDone", "( -- )", DOG, "park until the gait ends (300 s)", |c, _| {
        start_wait(c, Wait::GaitDone, 300.0)
    }),
    w(
        "dogComeToStop",
        "( -- )",
        DOG,
        "park until the gait is done and every joint is within 1° of intended (10 s)",
        |c, _| start_wait(c, Wait::DogStill, 10.0),
    ),
    w("dogBodyPose", "( -- pose )", DOG, "body pose in odom, dead-reckoned from the gait", |c, r| {
        let p = gait(c, r)?.body_pose().map_err(|e| fail(c, e))?;
        c.push(pose_value(&p));
        Ok(())
    }),
    w("dogDistanceNearSnout", "( -- m )", DOG, "near snout IR (0.05–0.5 m)", |c, r| {
        range(c, r, AiboRange::NearSnout)
    }),
    w("dogDistanceFarSnout", "( -- m )", DOG, "far snout IR (0.2–1.5 m)", |c, r| range(c, r, AiboRange::FarSnout)),
    w("dogDistanceChest", "( -- m )", DOG, "chest IR (0.1–0.9 m)", |c, r| range(c, r, AiboRange::Chest)),
    w("dogAccelerometerX", "( -- m/s² )", DOG, "accelerometer x (body frame, forward)", |c, r| accel(c, r, 0)),
    w("dogAccelerometerY", "( -- m/s² )", DOG, "accelerometer y (body frame, left)", |c, r| accel(c, r, 1)),
    w("dogAccelerometerZ", "( -- m/s² )", DOG, "accelerometer z (body frame, up)", |c, r| accel(c, r, 2)),
];

/// `AiboPack`: the dog words and the aiboPose accessors.
pub struct AiboPack;

impl WordPack for AiboPack {
    fn install(&self, registry: &mut Registry) -> Result<(), RegistryError> {
        for t in &J {
            register_table(registry, t)?;
        }
        register_table(registry, WORDS)?;
        for (j, name) in AIBO_JOINTS.iter().enumerate() {
            registry
                .word(&format!("aiboPose{name}"), "( aiboPose -- deg )")
                .doc(&format!("the {name} value of an aiboPose"))
                .native(move |c| pose_get(c, j))?;
            registry
                .word(&format!("setAiboPose{name}"), "( aiboPose deg -- aiboPose )")
                .doc(&format!("the aiboPose with {name} := deg"))
                .native(move |c| pose_set(c, j))?;
        }
        Ok(())
    }
}
