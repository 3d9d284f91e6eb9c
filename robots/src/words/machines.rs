//! The machine and messaging words of every config (§6.2): names, kinds, `commandOtherArm`,
//! `waitUntilMachineIdle` and the e-stop.

use super::wait::{self, Wait};
use super::{fail, w, Needs, RobotRef, RobotWord};
use crate::capability::RobotError;
use back_lang::{Ctx, Delivery, RuntimeError, Value};

const ANY: Needs = Needs::Robot;

pub const WORDS: &[RobotWord] = &[
    w("machineName", "( -- \"name\" )", ANY, "this machine's config name", |c, r| {
        let n = r.borrow().name();
        c.push(Value::str(n));
        Ok(())
    }),
    w("robotType", "( -- \"kind\" )", ANY, "baxter, aibo, pidrone, ardrone or pr2", |c, r| {
        let k = r.borrow().handles.config.kind.name();
        c.push(Value::str(k));
        Ok(())
    }),
    w(
        "leftOrRightArm",
        "( -- \"left\"|\"right\" )",
        ANY,
        "Baxter's side or a PR2 arm's; an error on other configs",
        |c, r| {
            let side = r.borrow().handles.config.side;
            match side {
                Some(s) => {
                    c.push(Value::str(s.name()));
                    Ok(())
                }
                None => Err(c.error(format!("config `{}` is not an arm", r.borrow().name()))),
            }
        },
    ),
    w("commandOtherArm", "( \"program\" -- )", ANY, "\"program\" other_arm sendProgram", |c, r| {
        let text = c.check(1, "a program string", |a| a[0].as_str().map(str::to_string))?;
        let other = r.borrow().handles.config.config.other_arm.clone();
        let Some(other) = other else {
            return Err(c.error(format!("config `{}` has no other_arm", r.borrow().name())));
        };
        match send(c, r, &text, &other)? {
            Delivery::Sent => c.drop_args(1),
            // The other arm is in another process and its route is being set up.
            Delivery::NotYet => {
                let t = c.now() + 0.01;
                c.wait(1, Some(t));
            }
        }
        Ok(())
    }),
    w(
        "waitUntilMachineIdle",
        "( \"name\" -- )",
        ANY,
        "park until machine name has an empty call stack and inbox (300 s)",
        |c, r| {
            let name = c.check(1, "a machine name", |a| a[0].as_str().map(str::to_string))?;
            if r.borrow().shared.is_idle(&name).is_none() {
                return Err(fail(c, RobotError::NoMachine { name, ros2_off: true }));
            }
            // The name stays below the wait's state for the polling word.
            let t = r.borrow().timeout(|t| t.machine_idle_s, 300.0);
            wait::start(c, Wait::MachineIdle, t, 0.0, 0.0)
        },
    ),
    w("estop", "( -- )", ANY, "e-stop: every robot holds, every machine pauses, until estopReset", |c, r| {
        r.borrow().shared.request_estop();
        r.borrow().handles.hold_all();
        c.request_pause();
        Ok(())
    }),
    w("estopReset", "( -- )", ANY, "release the e-stop latch (machines resume as usual)", |_, r| {
        r.borrow().shared.estop.reset();
        Ok(())
    }),
];

/// Queues a program for another machine, with the §2.3 error.
fn send(ctx: &mut Ctx, robot: &RobotRef, text: &str, to: &str) -> Result<Delivery, RuntimeError> {
    let messaging = robot.borrow().shared.messaging_on();
    ctx.send_program(text, to).map_err(|m| {
        if messaging {
            ctx.error(m.trim_start_matches("`sendProgram`: ").to_string())
        } else {
            fail(ctx, RobotError::NoMachine { name: to.into(), ros2_off: true })
        }
    })
}
