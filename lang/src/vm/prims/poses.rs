//! Pose words (§6.10); the maths lives in `crate::pose`.

use super::p;
use crate::error::RuntimeError;
use crate::pack::{Ctx, Prim};
use crate::pose;
use crate::value::Value;
use std::rc::Rc;

macro_rules! get {
    ($get:literal, $i:expr) => {
        p($get, &[], "( p -- d )", concat!("one field of the pose (", $get, ")"), |c| {
            let p = c.pop_pose()?;
            c.push_double(p[$i]);
            Ok(())
        })
    };
}

macro_rules! set {
    ($set:literal, $i:expr) => {
        p($set, &[], "( p n -- p' )", concat!("a copy of the pose with that field set (", $set, ")"), |c| {
            let (mut p, n) = c.take(2, "a pose and a number", |a| Some((*a[0].as_pose()?, a[1].as_f64()?)))?;
            p[$i] = n;
            c.push(Value::EePose(Rc::new(p)));
            Ok(())
        })
    };
}

pub(crate) const PRIMS: &[Prim] = &[
    p(
        "createEEPose",
        &[],
        "( px py pz qx qy qz qw -- p )",
        "an end-effector pose from seven numbers, stored as given",
        |c| {
            let f = c.numbers::<7>("seven numbers")?;
            c.push(Value::EePose(Rc::new(f)));
            Ok(())
        },
    ),
    p("createArmPose", &[], "( j0 j1 j2 j3 j4 j5 j6 -- a )", "an arm pose from seven joint values", |c| {
        let f = c.numbers::<7>("seven numbers")?;
        c.push(Value::ArmPose(Rc::new(f)));
        Ok(())
    }),
    get!("eePosePX", 0),
    get!("eePosePY", 1),
    get!("eePosePZ", 2),
    get!("eePoseQX", 3),
    get!("eePoseQY", 4),
    get!("eePoseQZ", 5),
    get!("eePoseQW", 6),
    set!("setEEPosePX", 0),
    set!("setEEPosePY", 1),
    set!("setEEPosePZ", 2),
    set!("setEEPoseQX", 3),
    set!("setEEPoseQY", 4),
    set!("setEEPoseQZ", 5),
    set!("setEEPoseQW", 6),
    p("eePoseGetPoseRelativeTo", &[], "( a f -- r )", "the pose a expressed in the frame f", |c| {
        two_poses(c, pose::relative_to)
    }),
    p("eePoseApplyRelativePoseTo", &[], "( r b -- a )", "the relative pose r applied in the frame b", |c| {
        two_poses(c, pose::apply_relative)
    }),
    p(
        "eePoseRPYOnQ",
        &[],
        "( p roll pitch yaw -- p' )",
        "rotates the pose about its own axes (roll about z, pitch about y, yaw about x)",
        rpy,
    ),
];

fn zero_q(c: &Ctx) -> RuntimeError {
    c.error("pose has a zero quaternion")
}

fn two_poses(c: &mut Ctx, f: fn(&[f64; 7], &[f64; 7]) -> Option<[f64; 7]>) -> Result<(), RuntimeError> {
    let (a, b) = c.check(2, "two poses", |a| Some((*a[0].as_pose()?, *a[1].as_pose()?)))?;
    let r = f(&a, &b).ok_or_else(|| zero_q(c))?;
    c.drop_args(2);
    c.push(Value::EePose(Rc::new(r)));
    Ok(())
}

fn rpy(c: &mut Ctx) -> Result<(), RuntimeError> {
    let (p, r, pi, y) = c.check(4, "a pose and three numbers", |a| {
        Some((*a[0].as_pose()?, a[1].as_f64()?, a[2].as_f64()?, a[3].as_f64()?))
    })?;
    let out = pose::rpy_on_q(&p, r, pi, y).ok_or_else(|| zero_q(c))?;
    c.drop_args(4);
    c.push(Value::EePose(Rc::new(out)));
    Ok(())
}
