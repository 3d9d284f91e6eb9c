//! The flight words of the drones (§6.6): arming, takeoff and landing with their waits, the
//! flight state, and the pidrone and ardrone names.

use crate::capability::{Capability, Flight, RobotError};
use crate::config::Kind;
use crate::words::{fail, register_table, start_wait, w, Needs, RobotRef, RobotWord, Wait};
use back_lang::{Ctx, Registry, RegistryError, RuntimeError, WordPack};
use std::sync::Arc;

const FLIGHT: Needs = Needs::Cap(Capability::Flight);
const PIDRONE: Needs = Needs::KindCap(Kind::Pidrone, Capability::Flight);
const ARDRONE: Needs = Needs::KindCap(Kind::Ardrone, Capability::Flight);

fn flight(ctx: &Ctx, r: &RobotRef) -> Result<Arc<dyn Flight>, RuntimeError> {
    r.borrow()
        .handles
        .flight
        .clone()
        .ok_or_else(|| fail(ctx, RobotError::NoCapability { config: r.borrow().name(), capability: "flight".into() }))
}

fn arm(c: &mut Ctx, r: &RobotRef) -> Result<(), RuntimeError> {
    flight(c, r)?.arm().map_err(|e| fail(c, e))
}

fn disarm(c: &mut Ctx, r: &RobotRef) -> Result<(), RuntimeError> {
    flight(c, r)?.disarm().map_err(|e| fail(c, e))
}

fn takeoff(c: &mut Ctx, r: &RobotRef) -> Result<(), RuntimeError> {
    flight(c, r)?.takeoff().map_err(|e| fail(c, e))?;
    let t = r.borrow().timeout(|t| t.takeoff_wait_s, 10.0);
    start_wait(c, Wait::Takeoff, t)
}

fn land(c: &mut Ctx, r: &RobotRef) -> Result<(), RuntimeError> {
    flight(c, r)?.land().map_err(|e| fail(c, e))?;
    let t = r.borrow().timeout(|t| t.land_wait_s, 20.0);
    start_wait(c, Wait::Land, t)
}

pub const WORDS: &[RobotWord] = &[
    w("armMotors", "( -- )", FLIGHT, "DISARMED → ARMED", arm),
    w("disarmMotors", "( -- )", FLIGHT, "ARMED → DISARMED; refused while airborne (land first)", disarm),
    w("takeoff", "( -- )", FLIGHT, "climb to takeoff_height at climb_rate; parks until FLYING (10 s)", takeoff),
    w("land", "( -- )", FLIGHT, "descend at descent_rate; parks until on the floor (20 s); state ARMED", land),
    w(
        "flightState",
        "( -- \"FLYING\" )",
        FLIGHT,
        "DISARMED, ARMED, TAKING_OFF, FLYING, LANDING or EMERGENCY",
        |c, r| {
            let s = flight(c, r)?.flight_state().map_err(|e| fail(c, e))?;
            c.push(back_lang::Value::str(s.name()));
            Ok(())
        },
    ),
    w("piDroneArm", "( -- )", PIDRONE, "pidrone name of armMotors", arm),
    w("piDroneDisarm", "( -- )", PIDRONE, "pidrone name of disarmMotors", disarm),
    w("piDroneResetTransform", "( -- )", PIDRONE, "re-zero odom at the current x, y, yaw", |c, r| {
        flight(c, r)?.reset_transform().map_err(|e| fail(c, e))
    }),
    w("piDroneToggleTransform", "( -- )", PIDRONE, "position hold on/off; while off EE words are refused", |c, r| {
        flight(c, r)?.toggle_transform().map(|_| ()).map_err(|e| fail(c, e))
    }),
    w("arDroneTakeoff", "( -- )", ARDRONE, "ardrone name of takeoff (arms implicitly)", takeoff),
    w("arDroneLand", "( -- )", ARDRONE, "ardrone name of land", land),
    w(
        "arDroneReset",
        "( -- )",
        ARDRONE,
        "emergency: FLYING → EMERGENCY (motors cut, it drops); EMERGENCY → DISARMED",
        |c, r| flight(c, r)?.reset().map_err(|e| fail(c, e)),
    ),
];

/// `DronePack`: the flight words.
pub struct DronePack;

impl WordPack for DronePack {
    fn install(&self, registry: &mut Registry) -> Result<(), RegistryError> {
        register_table(registry, WORDS)
    }
}
