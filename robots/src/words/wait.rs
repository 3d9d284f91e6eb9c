//! The robot waits (§4.4): a wait word sets up, then hands over to one polling word that the
//! machine re-runs once per tick (the language's pending-native mechanism), so other machines
//! and the REPL keep running. Its arguments carry the state: start time, deadline, two slots and
//! the wait's code. It always parks at least one tick, and a deadline becomes the word's error.

use super::robot_of;
use super::state::RobotRef;
use crate::capability::{angle_metric, at_target, FlightState, MovementState, RobotError};
use crate::sim::DT;
use back_lang::{Ctx, RuntimeError, Value};

pub const POLL_WORD: &str = "robotWaitPoll";
pub const POLL_DOC: &str = "the polling half of the robot wait words (waitUntilAtCurrentPosition, comeToStop, …): \
     they push their state and run it; it re-checks once per tick";

/// What a wait waits for; the code travels on the stack.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wait {
    AtTarget = 0,
    Stop = 1,
    Hover = 2,
    Tug = 3,
    EndpointFresh = 4,
    GripperStill = 5,
    ImageFresh = 6,
    HeadAtTarget = 7,
    TorsoAtTarget = 8,
    Takeoff = 9,
    Land = 10,
    MachineIdle = 11,
    GaitDone = 12,
    DogStill = 13,
    DogFresh = 14,
    SetTable = 15,
    Nod = 16,
}

impl Wait {
    fn from_code(c: i64) -> Option<Wait> {
        use Wait::*;
        [
            AtTarget,
            Stop,
            Hover,
            Tug,
            EndpointFresh,
            GripperStill,
            ImageFresh,
            HeadAtTarget,
            TorsoAtTarget,
            Takeoff,
            Land,
            MachineIdle,
            GaitDone,
            DogStill,
            DogFresh,
            SetTable,
            Nod,
        ]
        .get(usize::try_from(c).ok()?)
        .copied()
    }

    /// The word whose wait it is, for messages.
    fn word(self) -> &'static str {
        match self {
            Wait::AtTarget => "waitUntilAtCurrentPosition",
            Wait::Stop => "comeToStop",
            Wait::Hover => "comeToHover",
            Wait::Tug => "waitForTugThenOpenGripper",
            Wait::EndpointFresh => "waitUntilEndpointCallbackReceived",
            Wait::GripperStill => "waitUntilGripperNotMoving",
            Wait::ImageFresh => "waitUntilImageCallbackReceived",
            Wait::HeadAtTarget => "waitUntilHeadAtTarget",
            Wait::TorsoAtTarget => "waitUntilTorsoAtCurrentPosition",
            Wait::Takeoff => "takeoff",
            Wait::Land => "land",
            Wait::MachineIdle => "waitUntilMachineIdle",
            Wait::GaitDone => "dogWaitUntilGaitDone",
            Wait::DogStill => "dogComeToStop",
            Wait::DogFresh => "dogGetSensoryMotorStates",
            Wait::SetTable => "setTable",
            Wait::Nod => "nod",
        }
    }
}

/// Starts a wait: `timeout` seconds from now (infinite for none), slots `a` and `b`. A name
/// (for `waitUntilMachineIdle`) goes below the five numbers.
pub fn start(ctx: &mut Ctx, wait: Wait, timeout: f64, a: f64, b: f64) -> Result<(), RuntimeError> {
    let now = ctx.now();
    let Some(word) = ctx.builtins().lookup(POLL_WORD) else {
        return Err(RuntimeError::internal("robotWaitPoll missing"));
    };
    for v in [now, now + timeout, a, b] {
        ctx.push_double(v);
    }
    ctx.push_int(wait as i64);
    ctx.exec(Value::Word(word));
    Ok(())
}

/// `( start deadline a b code -- )`, once per tick.
pub fn poll(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let [start, deadline, a, b, code] = ctx.check(5, "the state of a robot wait", |v| {
        let mut out = [0.0; 5];
        for (o, x) in out.iter_mut().zip(v) {
            *o = x.as_f64()?;
        }
        Some(out)
    })?;
    let Some(wait) = Wait::from_code(code as i64) else {
        return Err(ctx.type_error("the state of a robot wait", 5));
    };
    let name_arg = wait == Wait::MachineIdle;
    let name = if name_arg {
        match ctx.peek(5).and_then(Value::as_str) {
            Some(s) => Some(s.to_string()),
            None => return Err(ctx.type_error("a machine name and the state of a robot wait", 6)),
        }
    } else {
        None
    };
    let robot = robot_of(ctx)?;
    let now = ctx.now();
    let mut slots = (a, b);
    let outcome =
        if now <= start + 1e-12 { Ok(false) } else { check(&robot, wait, now, start, &mut slots, name.as_deref()) };
    let n = if name_arg { 6 } else { 5 };
    let err = |ctx: &mut Ctx, e: RobotError| {
        ctx.drop_args(n);
        RuntimeError::new(format!("`{}`: {e}", wait.word()))
    };
    match outcome {
        Ok(true) => {
            ctx.drop_args(n);
            finish(ctx, &robot, wait, slots)
        }
        Err(e) => Err(err(ctx, e)),
        Ok(false) if now >= deadline => {
            let e = timeout_error(&robot, wait, deadline - start, name.as_deref());
            Err(err(ctx, e))
        }
        Ok(false) => {
            ctx.drop_args(5);
            for v in [start, deadline, slots.0, slots.1] {
                ctx.push_double(v);
            }
            ctx.push_int(code as i64);
            ctx.wait(n, Some(now + DT));
            Ok(())
        }
    }
}

fn secs(t: f64) -> String {
    let r = t.round();
    if (t - r).abs() < 1e-6 {
        format!("{r}")
    } else {
        format!("{t:.2}")
    }
}

fn timeout_error(robot: &RobotRef, wait: Wait, after: f64, name: Option<&str>) -> RobotError {
    let r = robot.borrow();
    let config = r.name();
    let detail = match wait {
        Wait::AtTarget => {
            let (e, m, s) = r
                .handles
                .end_effector
                .as_ref()
                .and_then(|ee| {
                    let t = ee.true_pose().ok()?.value;
                    let c = ee.target().ok()?;
                    let e = (t.translation.vector - c.translation.vector).norm();
                    Some((e, angle_metric(&t, &c), ee.movement_state().ok()?))
                })
                .unwrap_or((f64::NAN, f64::NAN, MovementState::Blocked));
            format!(
                "did not reach target within {} s (position error {e:.3} m, angle metric {m:.3}; movement state {s})",
                secs(after)
            )
        }
        Wait::Stop => format!("still moving after {} s", secs(after)),
        Wait::Hover => format!("did not hover within {} s", secs(after)),
        Wait::MachineIdle => format!("machine `{}` did not become idle within {} s", name.unwrap_or("?"), secs(after)),
        Wait::Takeoff => format!("did not reach the takeoff height within {} s", secs(after)),
        Wait::Land => format!("did not land within {} s", secs(after)),
        other => format!("`{}` timed out after {} s", other.word(), secs(after)),
    };
    RobotError::Timeout { config, detail }
}

/// Whether the wait is over (`Ok(true)`), still on (`Ok(false)`), or failed.
fn check(
    robot: &RobotRef,
    wait: Wait,
    now: f64,
    start: f64,
    slots: &mut (f64, f64),
    name: Option<&str>,
) -> Result<bool, RobotError> {
    let r = robot.borrow();
    let h = &r.handles;
    let cfg = h.name().to_string();
    let none = |c: &str| RobotError::NoCapability { config: cfg.clone(), capability: c.into() };
    match wait {
        Wait::AtTarget => {
            let ee = h.end_effector.as_ref().ok_or_else(|| none("end-effector"))?;
            let t = ee.true_pose()?.value;
            Ok(at_target(&t, &ee.target()?, r.w1_go, r.w1_angle))
        }
        Wait::Stop => {
            let ee = h.end_effector.as_ref().ok_or_else(|| none("end-effector"))?;
            Ok(matches!(ee.movement_state()?, MovementState::Stopped | MovementState::Blocked))
        }
        Wait::Hover => {
            let ee = h.end_effector.as_ref().ok_or_else(|| none("end-effector"))?;
            Ok(ee.movement_state()? == MovementState::Hovering)
        }
        Wait::Tug => {
            let ee = h.end_effector.as_ref().ok_or_else(|| none("end-effector"))?;
            Ok(ee.movement_state()? != MovementState::Armed)
        }
        Wait::EndpointFresh => {
            let ee = h.end_effector.as_ref().ok_or_else(|| none("end-effector"))?;
            Ok(ee.true_pose()?.stamp > start)
        }
        Wait::GripperStill => {
            // Slot a: when the gripper was last seen moving (or the start).
            let g = h.gripper.as_ref().ok_or_else(|| none("gripper"))?;
            let s = g.state()?;
            if s.stamp <= start {
                return Ok(false);
            }
            if s.value.moving || slots.0 < start {
                slots.0 = now;
            }
            Ok(!s.value.moving && now - slots.0 >= r.timeout(|t| t.gripper_still_s, 0.25) - 1e-9)
        }
        Wait::ImageFresh => {
            let c = h.camera.as_ref().ok_or_else(|| none("camera"))?;
            c.set_subscribed(true)?;
            Ok(c.latest()?.is_some_and(|f| f.stamp > start))
        }
        Wait::HeadAtTarget => {
            let hd = h.head.as_ref().ok_or_else(|| none("head"))?;
            let s = hd.state()?;
            Ok((s.pan - s.target_pan).abs() <= 0.01 && (s.tilt - s.target_tilt).abs() <= 0.01)
        }
        Wait::Nod => {
            let hd = h.head.as_ref().ok_or_else(|| none("head"))?;
            Ok(!hd.state()?.nodding)
        }
        Wait::TorsoAtTarget => {
            let t = h.torso.as_ref().ok_or_else(|| none("torso"))?;
            let (target, pos) = t.state()?;
            Ok((target - pos).abs() <= 0.005)
        }
        Wait::Takeoff => {
            let f = h.flight.as_ref().ok_or_else(|| none("flight"))?;
            match f.flight_state()? {
                FlightState::Flying => Ok(true),
                FlightState::TakingOff => Ok(false),
                s => Err(RobotError::BadState { config: cfg, detail: format!("stopped taking off (state {s})") }),
            }
        }
        Wait::Land => {
            let f = h.flight.as_ref().ok_or_else(|| none("flight"))?;
            Ok(matches!(f.flight_state()?, FlightState::Armed | FlightState::Disarmed))
        }
        Wait::MachineIdle => {
            let name = name.unwrap_or("");
            match r.shared.is_idle(name) {
                Some(idle) => Ok(idle),
                None => Err(RobotError::NoMachine { name: name.into(), ros2_off: true }),
            }
        }
        Wait::GaitDone => {
            let g = h.gait.as_ref().ok_or_else(|| none("gait"))?;
            Ok(!g.gait_active()?)
        }
        Wait::DogStill => {
            let g = h.gait.as_ref().ok_or_else(|| none("gait"))?;
            let (_, joints) = g.joint_state()?;
            let still = joints.iter().zip(r.aibo_intended.iter()).all(|(a, b)| (a - b).abs() <= 1.0);
            Ok(!g.gait_active()? && still)
        }
        Wait::DogFresh => {
            let g = h.gait.as_ref().ok_or_else(|| none("gait"))?;
            Ok(g.joint_state()?.0 > start)
        }
        Wait::SetTable => {
            // Slots: the sum of readings and their count, over 0.5 s.
            let rs = h.range.as_ref().ok_or_else(|| none("range"))?;
            let reading = rs.reading()?;
            let Some(v) = reading.value.range else {
                return Err(RobotError::BadState { config: cfg, detail: "sees nothing in range below it".into() });
            };
            slots.0 += v;
            slots.1 += 1.0;
            Ok(now - start >= 0.5 - 1e-9)
        }
    }
}

/// What a wait does once it is over.
fn finish(ctx: &mut Ctx, robot: &RobotRef, wait: Wait, slots: (f64, f64)) -> Result<(), RuntimeError> {
    match wait {
        Wait::Tug => {
            let g = robot.borrow().handles.gripper.clone();
            match g {
                Some(g) => g.command(100.0).map_err(|e| fail_as(wait, e)),
                None => Ok(()),
            }
        }
        Wait::SetTable => {
            let mut r = robot.borrow_mut();
            let mean = slots.0 / slots.1.max(1.0);
            let pz = r.handles.end_effector.as_ref().and_then(|e| e.true_pose().ok()).map(|p| p.value.translation.z);
            match pz {
                Some(pz) => {
                    r.table_z = mean - pz;
                    Ok(())
                }
                None => Err(ctx.error("no true pose")),
            }
        }
        _ => Ok(()),
    }
}

fn fail_as(wait: Wait, e: RobotError) -> RuntimeError {
    RuntimeError::new(format!("`{}`: {e}", wait.word()))
}
