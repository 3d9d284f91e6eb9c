//! The capability bundles of ros2 configs: each capability of a `Ros2Part`, behind the same
//! limiter chain as the simulator's (§5.1), so no command reaches a topic unchecked.

use super::client::Ros2Link;
use super::participant::{RosNode, RosResult};
use crate::capability::{
    Arm, Camera, Capability, EStop, EeLimits, EndEffector, Flight, Gait, Gripper, Head, LimitedArm, LimitedBase,
    LimitedEndEffector, LimitedFlight, LimitedGait, LimitedGripper, LimitedHead, LimitedTorso, MobileBase, RangeSensor,
    RobotHandles, Torso,
};
use crate::config::{Kind, RobotConfig};
use std::sync::Arc;

/// The link (to pump every tick) and the handles of one ros2 config.
pub fn build(node: &RosNode, cfg: &RobotConfig, estop: &Arc<EStop>) -> RosResult<(Ros2Link, RobotHandles)> {
    let (link, part) = Ros2Link::new(node, cfg)?;
    let name = cfg.name().to_string();
    let c = &cfg.config;
    let has = |k| cfg.has(k);
    let arm: Option<Arc<dyn Arm>> = has(Capability::Arm).then(|| {
        let limits = Arm::joint_limits(&part);
        Arc::new(LimitedArm::new(Arc::new(part.clone()), limits, cfg.fence(), estop.clone(), &name)) as Arc<dyn Arm>
    });
    let flight: Option<Arc<dyn Flight>> = has(Capability::Flight).then(|| {
        Arc::new(LimitedFlight {
            inner: Arc::new(part.clone()),
            estop: estop.clone(),
            config: name.clone(),
            requires_arming: c.flight.as_ref().and_then(|f| f.requires_arming).unwrap_or(cfg.kind == Kind::Pidrone),
        }) as Arc<dyn Flight>
    });
    let end_effector: Option<Arc<dyn EndEffector>> = has(Capability::EndEffector).then(|| {
        Arc::new(LimitedEndEffector::new(
            Arc::new(part.clone()) as Arc<dyn EndEffector>,
            arm.clone(),
            flight.clone(),
            EeLimits {
                config: name.clone(),
                fence: cfg.fence(),
                min_flight_height: c.flight.as_ref().and_then(|f| f.min_flight_height),
            },
            estop.clone(),
        )) as Arc<dyn EndEffector>
    });
    let handles = RobotHandles {
        config: Arc::new(cfg.clone()),
        end_effector,
        arm,
        gripper: has(Capability::Gripper).then(|| {
            Arc::new(LimitedGripper { inner: Arc::new(part.clone()), estop: estop.clone() }) as Arc<dyn Gripper>
        }),
        range: has(Capability::Range).then(|| Arc::new(part.clone()) as Arc<dyn RangeSensor>),
        camera: has(Capability::Camera).then(|| Arc::new(part.clone()) as Arc<dyn Camera>),
        head: has(Capability::Head)
            .then(|| Arc::new(LimitedHead { inner: Arc::new(part.clone()), estop: estop.clone() }) as Arc<dyn Head>),
        base: has(Capability::Base).then(|| {
            Arc::new(LimitedBase { inner: Arc::new(part.clone()), estop: estop.clone() }) as Arc<dyn MobileBase>
        }),
        torso: has(Capability::Torso)
            .then(|| Arc::new(LimitedTorso { inner: Arc::new(part.clone()), estop: estop.clone() }) as Arc<dyn Torso>),
        gait: has(Capability::Gait).then(|| {
            Arc::new(LimitedGait {
                inner: Arc::new(part.clone()),
                estop: estop.clone(),
                config: name.clone(),
                limits: crate::aibo::LIMITS,
                names: crate::aibo::AIBO_JOINTS,
                stand: crate::aibo::STAND,
            }) as Arc<dyn Gait>
        }),
        flight,
        display: (cfg.kind == Kind::Baxter).then(|| Arc::new(part.clone()) as Arc<dyn crate::baxter::Display>),
        sim: None,
        estop: estop.clone(),
    };
    Ok((link, handles))
}
