//! `RobotHandles`: the capability bundle of one config (no Robot trait): one optional handle per
//! capability, every one behind the limiter, plus the sim hooks of a sim-backed config.

use super::{
    Arm, Camera, Capability, EStop, EeLimits, EndEffector, Flight, Gait, Gripper, Head, LimitedArm, LimitedBase,
    LimitedEndEffector, LimitedFlight, LimitedGait, LimitedGripper, LimitedHead, LimitedTorso, MobileBase, RangeSensor,
    Torso,
};
use crate::config::{Kind, RobotConfig};
use crate::sim::SimPart;
use std::sync::Arc;

#[derive(Clone)]
pub struct RobotHandles {
    pub config: Arc<RobotConfig>,
    pub end_effector: Option<Arc<dyn EndEffector>>,
    pub arm: Option<Arc<dyn Arm>>,
    pub gripper: Option<Arc<dyn Gripper>>,
    pub range: Option<Arc<dyn RangeSensor>>,
    pub camera: Option<Arc<dyn Camera>>,
    pub head: Option<Arc<dyn Head>>,
    pub base: Option<Arc<dyn MobileBase>>,
    pub torso: Option<Arc<dyn Torso>>,
    pub gait: Option<Arc<dyn Gait>>,
    pub flight: Option<Arc<dyn Flight>>,
    /// Baxter's lights, sonar LEDs, face screen and torso fan (§6.8).
    pub display: Option<Arc<dyn crate::baxter::Display>>,
    /// Test hooks of the simulator (`sim` capability).
    pub sim: Option<SimPart>,
    pub estop: Arc<EStop>,
}

impl RobotHandles {
    pub fn name(&self) -> &str {
        self.config.name()
    }

    pub fn has(&self, c: Capability) -> bool {
        match c {
            Capability::EndEffector => self.end_effector.is_some(),
            Capability::Arm => self.arm.is_some(),
            Capability::Gripper => self.gripper.is_some(),
            Capability::Range => self.range.is_some(),
            Capability::Camera => self.camera.is_some(),
            Capability::Head => self.head.is_some(),
            Capability::Base => self.base.is_some(),
            Capability::Torso => self.torso.is_some(),
            Capability::Gait => self.gait.is_some(),
            Capability::Flight => self.flight.is_some(),
            Capability::Sim => self.sim.is_some(),
        }
    }

    /// Every robot of the bundle holds still (e-stop, §5.2): arms and heads hold, the base
    /// gets a zero twist, the drone hovers where it is, the Aibo stops and holds its joints.
    pub fn hold_all(&self) {
        if let Some(ee) = &self.end_effector {
            let _ = ee.hold();
        }
        if let Some(b) = &self.base {
            let _ = b.stop();
        }
        if let Some(h) = &self.head {
            let _ = h.hold();
        }
        if let Some(g) = &self.gait {
            let _ = g.stop();
        }
        if let Some(t) = &self.torso {
            let _ = t.hold();
        }
    }
}

/// A backend's part: it implements every capability trait, and a config uses the ones its kind
/// has (the simulator's `SimPart`, the ROS 2 backend's `Ros2Part`).
pub trait Part:
    EndEffector
    + Arm
    + Gripper
    + RangeSensor
    + Camera
    + Head
    + MobileBase
    + Torso
    + Gait
    + Flight
    + crate::baxter::Display
    + Clone
    + 'static
{
}

impl<P> Part for P where
    P: EndEffector
        + Arm
        + Gripper
        + RangeSensor
        + Camera
        + Head
        + MobileBase
        + Torso
        + Gait
        + Flight
        + crate::baxter::Display
        + Clone
        + 'static
{
}

/// The bundle of `cfg` on `part`, every command capability behind its limiter (§5.1): the one
/// way a backend becomes handles. `head` is the part that moves the head (Baxter's arms share
/// one); `sim` is left empty.
pub fn behind_limiters<P: Part>(
    cfg: &RobotConfig,
    part: P,
    head: Option<Arc<dyn Head>>,
    estop: &Arc<EStop>,
) -> RobotHandles {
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
            Arc::new(part.clone()),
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
    RobotHandles {
        config: Arc::new(cfg.clone()),
        end_effector,
        arm,
        gripper: has(Capability::Gripper).then(|| {
            Arc::new(LimitedGripper { inner: Arc::new(part.clone()), estop: estop.clone() }) as Arc<dyn Gripper>
        }),
        range: has(Capability::Range).then(|| Arc::new(part.clone()) as Arc<dyn RangeSensor>),
        camera: has(Capability::Camera).then(|| Arc::new(part.clone()) as Arc<dyn Camera>),
        head: head.map(|h| Arc::new(LimitedHead { inner: h, estop: estop.clone() }) as Arc<dyn Head>),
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
    }
}
