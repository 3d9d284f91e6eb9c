//! The sim-only words (§6.7, capability `sim`): time, object poses, spawning, placing and removing objects,
//! pushing and blocking this part, for tests written in Back.

use super::state::RobotRef;
use super::{fail, pose_value, w, Needs, RobotWord};
use crate::capability::{Capability, RobotError};
use crate::sim::SimPart;
use back_lang::{Ctx, RuntimeError};

const SIM: Needs = Needs::Cap(Capability::Sim);

fn sim(ctx: &Ctx, r: &RobotRef) -> Result<SimPart, RuntimeError> {
    r.borrow()
        .handles
        .sim
        .clone()
        .ok_or_else(|| fail(ctx, RobotError::NoCapability { config: r.borrow().name(), capability: "sim".into() }))
}

fn stopped(ctx: &Ctx) -> RuntimeError {
    ctx.error("the simulator stopped")
}

pub const WORDS: &[RobotWord] = &[
    w("simTime", "( -- s )", SIM, "simulated time in seconds", |c, r| {
        let t = sim(c, r)?.world().lock().map_err(|_| stopped(c))?.time();
        c.push_double(t);
        Ok(())
    }),
    w("simObjectPose", "( \"name\" -- pose )", SIM, "an object's pose (bottom centre, yaw) in the world", |c, r| {
        let name = c.check(1, "an object name", |a| a[0].as_str().map(str::to_string))?;
        let p = {
            let s = sim(c, r)?;
            let w = s.world().lock().map_err(|_| stopped(c))?;
            w.object(&name).map(|o| o.pose())
        };
        let Some(p) = p else { return Err(c.error(format!("no object named `{name}` in the scene"))) };
        c.drop_args(1);
        c.push(pose_value(&p));
        Ok(())
    }),
    w(
        "simSpawnBox",
        "( sx sy sz x y yaw \"name\" -- )",
        SIM,
        "a box resting on the highest surface under (x, y)",
        |c, r| {
            let (v, name) = c.check(7, "six numbers and a name", |a| {
                let mut v = [0.0; 6];
                for (o, x) in v.iter_mut().zip(a) {
                    *o = x.as_f64()?;
                }
                Some((v, a[6].as_str()?.to_string()))
            })?;
            for (n, x) in ["sx", "sy", "sz", "x", "y", "yaw"].iter().zip(v) {
                crate::capability::finite(n, x).map_err(|e| fail(c, e))?;
            }
            if v[..3].iter().any(|s| *s <= 0.0 || *s > 10.0) {
                return Err(c.error("box sizes must lie in (0, 10] m"));
            }
            let s = sim(c, r)?;
            let res = s.world().lock().map_err(|_| stopped(c))?.spawn_box(&name, [v[0], v[1], v[2]], v[3], v[4], v[5]);
            res.map_err(|m| c.error(m))?;
            c.drop_args(7);
            Ok(())
        },
    ),
    w(
        "simPlaceObject",
        "( x y yaw \"name\" -- )",
        SIM,
        "move an object (not one in a gripper) to rest at (x, y) with yaw, on the highest surface under it",
        |c, r| {
            let (v, name) = c.check(4, "three numbers and a name", |a| {
                Some(([a[0].as_f64()?, a[1].as_f64()?, a[2].as_f64()?], a[3].as_str()?.to_string()))
            })?;
            for (n, x) in ["x", "y", "yaw"].iter().zip(v) {
                crate::capability::finite(n, x).map_err(|e| fail(c, e))?;
            }
            let s = sim(c, r)?;
            let res = s.world().lock().map_err(|_| stopped(c))?.place_object(&name, v[0], v[1], v[2]);
            res.map_err(|m| c.error(m))?;
            c.drop_args(4);
            Ok(())
        },
    ),
    w("simRemoveObject", "( \"name\" -- )", SIM, "removes an object from the scene", |c, r| {
        let name = c.check(1, "an object name", |a| a[0].as_str().map(str::to_string))?;
        let s = sim(c, r)?;
        let res = s.world().lock().map_err(|_| stopped(c))?.remove_object(&name);
        res.map_err(|m| c.error(m))?;
        c.drop_args(1);
        Ok(())
    }),
    w(
        "simDisplace",
        "( dx dy dz -- )",
        SIM,
        "push this part's true pose, like a hand on the arm (each |d| ≤ 1 m)",
        |c, r| {
            let d = c.check(3, "three numbers", |a| Some([a[0].as_f64()?, a[1].as_f64()?, a[2].as_f64()?]))?;
            for (n, x) in ["dx", "dy", "dz"].iter().zip(d) {
                crate::capability::in_range(n, x, -1.0, 1.0, false).map_err(|e| fail(c, e))?;
            }
            let s = sim(c, r)?;
            s.world().lock().map_err(|_| stopped(c))?.displace(s.index(), d);
            c.drop_args(3);
            Ok(())
        },
    ),
    w("simBlock", "( 0|1 -- )", SIM, "freeze (1) or release (0) this part's motion", |c, r| {
        let on = c.check(1, "0 or 1", |a| a[0].as_int().filter(|v| *v == 0 || *v == 1))?;
        let s = sim(c, r)?;
        s.world().lock().map_err(|_| stopped(c))?.block(s.index(), on == 1);
        c.drop_args(1);
        Ok(())
    }),
];
