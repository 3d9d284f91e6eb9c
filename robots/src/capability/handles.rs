//! `RobotHandles`: the capability bundle of one config (no Robot trait): one optional handle per
//! capability, every one behind the limiter, plus the sim hooks of a sim-backed config.

use super::{Arm, Camera, Capability, EStop, EndEffector, Flight, Gait, Gripper, Head, MobileBase, RangeSensor, Torso};
use crate::config::RobotConfig;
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
