//! The limiter chain of §5.1, wrapped around every backend: the e-stop latch, finite numbers and
//! documented ranges, the fence, the allowed degrees of freedom, reachability through the IK,
//! joint limits, flight and gait state, and speed and twist maxima. A refused command returns
//! its error and nothing reaches the backend; backends are only reachable through these types.

use super::{
    AiboPose, Arm, ControlMode, Dof, EndEffector, Fence, Flight, FlightState, Gait, Gripper, Head, MobileBase,
    MovementState, MovementThresholds, Pose, RobotError, Stamped, Torso, Twist,
};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// The process-wide e-stop latch (§5.2): engaged until `estopReset`.
#[derive(Debug, Default)]
pub struct EStop(AtomicBool);

impl EStop {
    pub fn new() -> Arc<EStop> {
        Arc::new(EStop::default())
    }
    pub fn engage(&self) {
        self.0.store(true, Ordering::SeqCst);
    }
    pub fn reset(&self) {
        self.0.store(false, Ordering::SeqCst);
    }
    pub fn engaged(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }
    fn check(&self) -> Result<(), RobotError> {
        if self.engaged() {
            Err(RobotError::EStop)
        } else {
            Ok(())
        }
    }
}

/// `what` must be finite.
pub fn finite(what: &str, v: f64) -> Result<f64, RobotError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(RobotError::NotFinite { what: what.to_string(), value: v })
    }
}

/// `what` must lie in (lo, hi] (`open_low`) or [lo, hi].
pub fn in_range(what: &str, v: f64, lo: f64, hi: f64, open_low: bool) -> Result<f64, RobotError> {
    finite(what, v)?;
    let ok = if open_low { v > lo && v <= hi } else { v >= lo && v <= hi };
    if ok {
        Ok(v)
    } else {
        let range =
            if open_low { format!("({}, {}]", num(lo), num(hi)) } else { format!("[{}, {}]", num(lo), num(hi)) };
        Err(RobotError::OutOfRange { what: what.to_string(), value: v, range })
    }
}

/// A number as messages write it (`1`, `0.5`).
fn num(v: f64) -> String {
    format!("{v}")
}

/// The checks of a pose target every end effector shares.
pub struct EeLimits {
    pub config: String,
    pub fence: Fence,
    /// Drones: the lowest flying z.
    pub min_flight_height: Option<f64>,
}

/// An end effector behind the limiter.
pub struct LimitedEndEffector {
    inner: Arc<dyn EndEffector>,
    arm: Option<Arc<dyn Arm>>,
    flight: Option<Arc<dyn Flight>>,
    limits: EeLimits,
    estop: Arc<EStop>,
}

impl LimitedEndEffector {
    pub fn new(
        inner: Arc<dyn EndEffector>,
        arm: Option<Arc<dyn Arm>>,
        flight: Option<Arc<dyn Flight>>,
        limits: EeLimits,
        estop: Arc<EStop>,
    ) -> LimitedEndEffector {
        LimitedEndEffector { inner, arm, flight, limits, estop }
    }

    /// Steps 2–6 for a pose target; `Ok` means the backend may take it.
    pub fn check_target(&self, pose: &Pose) -> Result<(), RobotError> {
        self.estop.check()?;
        let t = pose.translation.vector;
        let q = pose.rotation.coords;
        for (name, v) in [("px", t.x), ("py", t.y), ("pz", t.z), ("qx", q.x), ("qy", q.y), ("qz", q.z), ("qw", q.w)] {
            finite(name, v)?;
        }
        let cfg = &self.limits.config;
        let p = [t.x, t.y, t.z];
        match self.inner.dof() {
            Dof::Full => {}
            Dof::Planar | Dof::Flying => {
                let current = self.inner.target()?;
                let (r, pch, _) = pose.rotation.euler_angles();
                let (r0, p0, _) = current.rotation.euler_angles();
                let planar = self.inner.dof() == Dof::Planar;
                if (r - r0).abs() > 1e-9
                    || (pch - p0).abs() > 1e-9
                    || (planar && (t.z - current.translation.z).abs() > 1e-9)
                {
                    return Err(RobotError::BadState {
                        config: cfg.clone(),
                        detail: format!("moves only in {}", self.inner.dof().describe()),
                    });
                }
            }
        }
        if let Some(f) = &self.flight {
            let state = f.flight_state()?;
            if state != FlightState::Flying {
                return Err(RobotError::BadState {
                    config: cfg.clone(),
                    detail: format!("is not flying (state {state}); run takeoff first"),
                });
            }
            if !f.position_hold()? {
                return Err(RobotError::BadState {
                    config: cfg.clone(),
                    detail: "has position hold off; run piDroneToggleTransform first".into(),
                });
            }
            if let Some(min) = self.limits.min_flight_height {
                if t.z < min {
                    return Err(RobotError::OutOfRange {
                        what: "target z".into(),
                        value: t.z,
                        range: format!("[{min}, …] (the lowest flying height)"),
                    });
                }
            }
        }
        self.limits.fence.check(cfg, p)?;
        if let Some(arm) = &self.arm {
            if arm.solve_ik(pose)?.is_none() {
                return Err(RobotError::Unreachable { config: cfg.clone(), target: p });
            }
        }
        Ok(())
    }
}

impl EndEffector for LimitedEndEffector {
    fn dof(&self) -> Dof {
        self.inner.dof()
    }
    fn target(&self) -> Result<Pose, RobotError> {
        self.inner.target()
    }
    fn set_target(&self, pose: Pose) -> Result<(), RobotError> {
        self.check_target(&pose)?;
        self.inner.set_target(pose)
    }
    fn true_pose(&self) -> Result<Stamped<Pose>, RobotError> {
        self.inner.true_pose()
    }
    fn movement_state(&self) -> Result<MovementState, RobotError> {
        self.inner.movement_state()
    }
    fn set_moving(&self) -> Result<(), RobotError> {
        self.inner.set_moving()
    }
    fn arm_tug(&self) -> Result<(), RobotError> {
        self.estop.check()?;
        self.inner.arm_tug()
    }
    fn thresholds(&self) -> Result<MovementThresholds, RobotError> {
        self.inner.thresholds()
    }
    fn set_thresholds(&self, t: MovementThresholds) -> Result<(), RobotError> {
        for (n, v) in [
            ("armed threshold", t.armed),
            ("moving threshold", t.moving),
            ("hover threshold", t.hover),
            ("moving angle threshold", t.moving_angle),
            ("hover angle threshold", t.hover_angle),
            ("stopped window", t.stopped_window),
        ] {
            in_range(n, v, 0.0, f64::MAX, true)?;
        }
        self.inner.set_thresholds(t)
    }
    fn speed_ratio(&self) -> Result<f64, RobotError> {
        self.inner.speed_ratio()
    }
    fn set_speed_ratio(&self, ratio: f64) -> Result<(), RobotError> {
        in_range("speed ratio", ratio, 0.0, 1.0, true)?;
        self.inner.set_speed_ratio(ratio)
    }
    fn zero_g(&self) -> Result<bool, RobotError> {
        self.inner.zero_g()
    }
    fn set_zero_g(&self, on: bool) -> Result<(), RobotError> {
        if on {
            if let Some(f) = &self.flight {
                let s = f.flight_state()?;
                if !matches!(s, FlightState::Disarmed | FlightState::Armed) {
                    return Err(RobotError::BadState {
                        config: self.limits.config.clone(),
                        detail: format!("is flying (state {s}); zero-G would drop it"),
                    });
                }
            }
        }
        self.inner.set_zero_g(on)
    }
    fn commands_enabled(&self) -> Result<bool, RobotError> {
        self.inner.commands_enabled()
    }
    fn set_commands_enabled(&self, on: bool) -> Result<(), RobotError> {
        self.inner.set_commands_enabled(on)
    }
    fn hold(&self) -> Result<(), RobotError> {
        self.inner.hold()
    }
}

/// An arm's joint commands behind the limiter.
pub struct LimitedArm {
    inner: Arc<dyn Arm>,
    limits: Vec<(f64, f64)>,
    /// A joint target whose end effector would lie outside the fence is refused too.
    fence: Fence,
    estop: Arc<EStop>,
    config: String,
}

impl LimitedArm {
    /// `limits`: the hardware limits tightened by the config's `[joints]`.
    pub fn new(
        inner: Arc<dyn Arm>,
        limits: Vec<(f64, f64)>,
        fence: Fence,
        estop: Arc<EStop>,
        config: &str,
    ) -> LimitedArm {
        LimitedArm { inner, limits, fence, estop, config: config.to_string() }
    }
}

impl Arm for LimitedArm {
    fn joint_names(&self) -> Vec<String> {
        self.inner.joint_names()
    }
    fn joint_limits(&self) -> Vec<(f64, f64)> {
        self.limits.clone()
    }
    fn joint_target(&self) -> Result<Vec<f64>, RobotError> {
        self.inner.joint_target()
    }
    fn joint_state(&self) -> Result<Stamped<super::JointState>, RobotError> {
        self.inner.joint_state()
    }
    fn set_joint_target(&self, joints: &[f64]) -> Result<(), RobotError> {
        self.estop.check()?;
        if self.inner.control_mode()? != ControlMode::Joints {
            return Err(RobotError::BadState {
                config: self.config.clone(),
                detail: "is in pose mode; run setControlModeAngles first".into(),
            });
        }
        let names = self.inner.joint_names();
        if joints.len() != self.limits.len() {
            return Err(RobotError::Config(format!(
                "{} joint values given, {} needed",
                joints.len(),
                self.limits.len()
            )));
        }
        for ((q, (lo, hi)), name) in joints.iter().zip(&self.limits).zip(&names) {
            finite(name, *q)?;
            if *q < *lo || *q > *hi {
                return Err(RobotError::JointLimit { joint: name.clone(), value: *q, lo: *lo, hi: *hi });
            }
        }
        let t = self.inner.forward(joints)?.translation.vector;
        self.fence.check(&self.config, [t.x, t.y, t.z])?;
        self.inner.set_joint_target(joints)
    }
    fn control_mode(&self) -> Result<ControlMode, RobotError> {
        self.inner.control_mode()
    }
    fn set_control_mode(&self, mode: ControlMode) -> Result<(), RobotError> {
        self.inner.set_control_mode(mode)
    }
    fn forward(&self, joints: &[f64]) -> Result<Pose, RobotError> {
        self.inner.forward(joints)
    }
    fn solve_ik(&self, pose: &Pose) -> Result<Option<Vec<f64>>, RobotError> {
        let s = self.inner.solve_ik(pose)?;
        Ok(s.filter(|q| q.iter().zip(&self.limits).all(|(v, (lo, hi))| v >= lo && v <= hi)))
    }
}

/// A gripper behind the limiter.
pub struct LimitedGripper {
    pub inner: Arc<dyn Gripper>,
    pub estop: Arc<EStop>,
}

impl Gripper for LimitedGripper {
    fn command(&self, percent: f64) -> Result<(), RobotError> {
        self.estop.check()?;
        in_range("gripper opening", percent, 0.0, 100.0, false)?;
        self.inner.command(percent)
    }
    fn set_moving_force(&self, percent: f64) -> Result<(), RobotError> {
        in_range("moving force", percent, 0.0, 100.0, false)?;
        self.inner.set_moving_force(percent)
    }
    fn state(&self) -> Result<Stamped<super::GripperState>, RobotError> {
        self.inner.state()
    }
}

/// A head behind the limiter.
pub struct LimitedHead {
    pub inner: Arc<dyn Head>,
    pub estop: Arc<EStop>,
}

impl Head for LimitedHead {
    fn pan_limits(&self) -> (f64, f64) {
        self.inner.pan_limits()
    }
    fn tilt_limits(&self) -> Option<(f64, f64)> {
        self.inner.tilt_limits()
    }
    fn pivot(&self) -> Result<[f64; 3], RobotError> {
        self.inner.pivot()
    }
    fn set_target(&self, pan: f64, tilt: f64, speed: f64) -> Result<(), RobotError> {
        self.estop.check()?;
        let (lo, hi) = self.inner.pan_limits();
        in_range("pan", pan, lo, hi, false)?;
        match self.inner.tilt_limits() {
            Some((lo, hi)) => {
                in_range("tilt", tilt, lo, hi, false)?;
            }
            None => {
                finite("tilt", tilt)?;
            }
        }
        in_range("head speed", speed, 0.0, 1.0, true)?;
        self.inner.set_target(pan, tilt, speed)
    }
    fn state(&self) -> Result<super::HeadState, RobotError> {
        self.inner.state()
    }
    fn nod(&self) -> Result<(), RobotError> {
        self.estop.check()?;
        self.inner.nod()
    }
    fn hold(&self) -> Result<(), RobotError> {
        self.inner.hold()
    }
}

/// A mobile base behind the limiter.
pub struct LimitedBase {
    pub inner: Arc<dyn MobileBase>,
    pub estop: Arc<EStop>,
}

impl MobileBase for LimitedBase {
    fn send_twist(&self, t: Twist) -> Result<(), RobotError> {
        self.estop.check()?;
        let (lin, ang) = self.inner.twist_limits();
        in_range("vx", t.vx, -lin, lin, false)?;
        in_range("vy", t.vy, -lin, lin, false)?;
        in_range("linear speed", t.vx.hypot(t.vy), 0.0, lin, false)?;
        in_range("wz", t.wz, -ang, ang, false)?;
        self.inner.send_twist(t)
    }
    fn stop(&self) -> Result<(), RobotError> {
        self.inner.stop()
    }
    fn twist_limits(&self) -> (f64, f64) {
        self.inner.twist_limits()
    }
}

/// A torso behind the limiter.
pub struct LimitedTorso {
    pub inner: Arc<dyn Torso>,
    pub estop: Arc<EStop>,
}

impl Torso for LimitedTorso {
    fn limits(&self) -> (f64, f64) {
        self.inner.limits()
    }
    fn set_target(&self, lift: f64) -> Result<(), RobotError> {
        self.estop.check()?;
        let (lo, hi) = self.inner.limits();
        in_range("torso position", lift, lo, hi, false)?;
        self.inner.set_target(lift)
    }
    fn state(&self) -> Result<(f64, f64), RobotError> {
        self.inner.state()
    }
    fn hold(&self) -> Result<(), RobotError> {
        self.inner.hold()
    }
}

/// A drone's flight commands behind the limiter: the transitions of §6.6.
pub struct LimitedFlight {
    pub inner: Arc<dyn Flight>,
    pub estop: Arc<EStop>,
    pub config: String,
    pub requires_arming: bool,
}

impl LimitedFlight {
    fn bad(&self, detail: String) -> RobotError {
        RobotError::BadState { config: self.config.clone(), detail }
    }
}

impl Flight for LimitedFlight {
    fn arm(&self) -> Result<(), RobotError> {
        self.estop.check()?;
        match self.inner.flight_state()? {
            FlightState::Disarmed | FlightState::Armed => self.inner.arm(),
            s => Err(self.bad(format!("is airborne (state {s}); land first"))),
        }
    }
    fn disarm(&self) -> Result<(), RobotError> {
        match self.inner.flight_state()? {
            FlightState::Disarmed | FlightState::Armed | FlightState::Emergency => self.inner.disarm(),
            s => Err(self.bad(format!("is airborne (state {s}); land first"))),
        }
    }
    fn takeoff(&self) -> Result<(), RobotError> {
        self.estop.check()?;
        match self.inner.flight_state()? {
            FlightState::Armed => self.inner.takeoff(),
            FlightState::Disarmed if !self.requires_arming => {
                self.inner.arm()?;
                self.inner.takeoff()
            }
            FlightState::Disarmed => Err(self.bad("is not armed (state DISARMED); run armMotors first".into())),
            s => Err(self.bad(format!("cannot take off (state {s})"))),
        }
    }
    fn land(&self) -> Result<(), RobotError> {
        match self.inner.flight_state()? {
            FlightState::Flying | FlightState::TakingOff | FlightState::Landing => self.inner.land(),
            s => Err(self.bad(format!("is not flying (state {s})"))),
        }
    }
    fn reset(&self) -> Result<(), RobotError> {
        self.inner.reset()
    }
    fn flight_state(&self) -> Result<FlightState, RobotError> {
        self.inner.flight_state()
    }
    fn reset_transform(&self) -> Result<(), RobotError> {
        self.inner.reset_transform()
    }
    fn toggle_transform(&self) -> Result<bool, RobotError> {
        self.inner.toggle_transform()
    }
    fn position_hold(&self) -> Result<bool, RobotError> {
        self.inner.position_hold()
    }
}

/// The Aibo's joints and gait behind the limiter: joint limits, motors on, the stand posture.
pub struct LimitedGait {
    pub inner: Arc<dyn Gait>,
    pub estop: Arc<EStop>,
    pub config: String,
    pub limits: [(f64, f64); 18],
    pub names: [&'static str; 18],
    /// The stand posture gait words need (within 5°).
    pub stand: AiboPose,
}

impl LimitedGait {
    fn motors_on(&self) -> Result<(), RobotError> {
        if self.inner.motors()? {
            Ok(())
        } else {
            Err(RobotError::BadState {
                config: self.config.clone(),
                detail: "has its motors off; run dogMotorsOn first".into(),
            })
        }
    }
    fn ready_to_walk(&self, seconds: f64) -> Result<(), RobotError> {
        self.estop.check()?;
        in_range("seconds", seconds, 0.0, 3600.0, false)?;
        self.motors_on()?;
        // §6.9: the posture asked for counts (`dogStandUp dogWalkMeters` need not wait for the
        // legs), which is the pose last sent: posture words send the intended pose at once.
        let joints = self.inner.commanded()?;
        let off = joints.iter().zip(self.stand.iter()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        if off > 5.0 {
            return Err(RobotError::BadState {
                config: self.config.clone(),
                detail: format!("is not standing (a joint is {off:.1}° from the stand posture); run dogStandUp first"),
            });
        }
        Ok(())
    }
}

impl Gait for LimitedGait {
    fn send_joints(&self, pose: &AiboPose) -> Result<(), RobotError> {
        self.estop.check()?;
        self.motors_on()?;
        for ((v, (lo, hi)), name) in pose.iter().zip(&self.limits).zip(&self.names) {
            finite(name, *v)?;
            if v < lo || v > hi {
                return Err(RobotError::JointLimit { joint: name.to_string(), value: *v, lo: *lo, hi: *hi });
            }
        }
        self.inner.send_joints(pose)
    }
    fn joint_state(&self) -> Result<(f64, AiboPose), RobotError> {
        self.inner.joint_state()
    }
    fn commanded(&self) -> Result<AiboPose, RobotError> {
        self.inner.commanded()
    }
    fn motors(&self) -> Result<bool, RobotError> {
        self.inner.motors()
    }
    fn set_motors(&self, on: bool) -> Result<(), RobotError> {
        self.inner.set_motors(on)
    }
    fn walk(&self, direction: f64, seconds: f64) -> Result<(), RobotError> {
        self.ready_to_walk(seconds)?;
        self.inner.walk(direction, seconds)
    }
    fn turn(&self, direction: f64, seconds: f64) -> Result<(), RobotError> {
        self.ready_to_walk(seconds)?;
        self.inner.turn(direction, seconds)
    }
    fn stop(&self) -> Result<(), RobotError> {
        self.inner.stop()
    }
    fn gait_active(&self) -> Result<bool, RobotError> {
        self.inner.gait_active()
    }
    fn body_pose(&self) -> Result<Pose, RobotError> {
        self.inner.body_pose()
    }
    fn distance(&self, sensor: super::AiboRange) -> Result<f64, RobotError> {
        self.inner.distance(sensor)
    }
    fn accelerometer(&self) -> Result<[f64; 3], RobotError> {
        self.inner.accelerometer()
    }
}
