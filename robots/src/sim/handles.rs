//! The simulator's side of the capability traits: a `SimPart` is one part of the shared world,
//! and every capability of a sim config is a `SimPart` (the limiter wraps it, §5.1).

use super::parts::{ArmSim, BaseSim, EeSim, HeadSim, TorsoSim};
use super::world::{PartModel, SimWorld};
use super::{aibo::AiboSim, aibo::GaitCommand, drone::DroneSim};
use crate::capability::{
    AiboPose, AiboRange, Arm, Camera, CameraModel, ControlMode, Dof, EndEffector, Flight, FlightState, Frame, Gait,
    Gripper, GripperState, Head, HeadState, JointState, MobileBase, MovementState, MovementThresholds, Pose,
    RangeReading, RangeSensor, RobotError, Stamped, Torso, Twist,
};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::sync::{Arc, Mutex};

/// One part of a shared `SimWorld`.
#[derive(Clone)]
pub struct SimPart {
    pub(crate) world: Arc<Mutex<SimWorld>>,
    pub(crate) part: usize,
    pub(crate) config: String,
}

fn lost(config: &str) -> RobotError {
    RobotError::Connection(format!("the simulator of config `{config}` stopped"))
}

impl SimPart {
    pub(crate) fn new(world: Arc<Mutex<SimWorld>>, part: usize, config: &str) -> SimPart {
        SimPart { world, part, config: config.to_string() }
    }

    fn with<R>(&self, f: impl FnOnce(&mut SimWorld, usize) -> Result<R, RobotError>) -> Result<R, RobotError> {
        let mut w = self.world.lock().map_err(|_| lost(&self.config))?;
        f(&mut w, self.part)
    }

    fn model<R>(&self, f: impl FnOnce(&mut PartModel, f64) -> Option<R>) -> Result<R, RobotError> {
        self.with(|w, i| {
            let now = w.time();
            w.parts.get_mut(i).and_then(|p| f(&mut p.model, now)).ok_or_else(|| lost(&self.config))
        })
    }

    fn ee<R>(&self, f: impl FnOnce(&mut EeSim, f64) -> R) -> Result<R, RobotError> {
        self.with(|w, i| {
            let now = w.time();
            w.ee_mut(i).map(|e| f(e, now)).ok_or_else(|| lost(&self.config))
        })
    }

    fn arm<R>(&self, f: impl FnOnce(&mut ArmSim, f64) -> R) -> Result<R, RobotError> {
        self.model(|m, now| match m {
            PartModel::Arm(a) => Some(f(a, now)),
            _ => None,
        })
    }

    fn head<R>(&self, f: impl FnOnce(&mut HeadSim, f64) -> R) -> Result<R, RobotError> {
        self.model(|m, now| match m {
            PartModel::Head(h) => Some(f(h, now)),
            _ => None,
        })
    }

    fn base<R>(&self, f: impl FnOnce(&mut BaseSim, f64) -> R) -> Result<R, RobotError> {
        self.model(|m, now| match m {
            PartModel::Base(b) => Some(f(b, now)),
            _ => None,
        })
    }

    fn torso<R>(&self, f: impl FnOnce(&mut TorsoSim) -> R) -> Result<R, RobotError> {
        self.model(|m, _| match m {
            PartModel::Torso(t) => Some(f(t)),
            _ => None,
        })
    }

    fn drone<R>(&self, f: impl FnOnce(&mut DroneSim, f64) -> R) -> Result<R, RobotError> {
        self.model(|m, now| match m {
            PartModel::Drone(d) => Some(f(d, now)),
            _ => None,
        })
    }

    fn aibo<R>(&self, f: impl FnOnce(&mut AiboSim, f64) -> R) -> Result<R, RobotError> {
        self.model(|m, now| match m {
            PartModel::Aibo(a) => Some(f(a, now)),
            _ => None,
        })
    }

    /// The shared world (sim words and tests).
    pub fn world(&self) -> &Arc<Mutex<SimWorld>> {
        &self.world
    }

    pub fn index(&self) -> usize {
        self.part
    }
}

impl EndEffector for SimPart {
    fn dof(&self) -> Dof {
        self.ee(|e, _| e.dof).unwrap_or(Dof::Full)
    }
    fn target(&self) -> Result<Pose, RobotError> {
        self.ee(|e, _| e.target)
    }
    fn set_target(&self, pose: Pose) -> Result<(), RobotError> {
        self.with(|w, i| {
            let now = w.time();
            match w.parts.get_mut(i).map(|p| &mut p.model) {
                Some(PartModel::Arm(a)) => {
                    if a.mode == ControlMode::Joints {
                        // In Joints mode a Cartesian target becomes the joint target that solves it,
                        // reached in joint space.
                        if let Some(q) = a.solve_ik(&pose) {
                            a.joint_target = q;
                        }
                    }
                    a.ee.set_target(pose, now);
                }
                Some(PartModel::Base(b)) => {
                    b.twist = None;
                    b.ee.set_target(pose, now);
                }
                Some(PartModel::Drone(d)) => d.ee.set_target(pose, now),
                _ => return Err(lost(&self.config)),
            }
            Ok(())
        })
    }
    fn true_pose(&self) -> Result<Stamped<Pose>, RobotError> {
        self.ee(|e, _| Stamped { stamp: e.stamp, value: e.truth })
    }
    fn movement_state(&self) -> Result<MovementState, RobotError> {
        self.ee(|e, _| e.tracker.state())
    }
    fn set_moving(&self) -> Result<(), RobotError> {
        self.ee(|e, now| {
            let t = e.truth;
            e.tracker.set_moving(&t, now)
        })
    }
    fn arm_tug(&self) -> Result<(), RobotError> {
        self.ee(|e, now| {
            let t = e.truth;
            e.tracker.arm(&t, now)
        })
    }
    fn thresholds(&self) -> Result<MovementThresholds, RobotError> {
        self.ee(|e, _| e.tracker.thresholds)
    }
    fn set_thresholds(&self, t: MovementThresholds) -> Result<(), RobotError> {
        self.ee(|e, _| e.tracker.thresholds = t)
    }
    fn speed_ratio(&self) -> Result<f64, RobotError> {
        self.ee(|e, _| e.speed.ratio)
    }
    fn set_speed_ratio(&self, ratio: f64) -> Result<(), RobotError> {
        self.ee(|e, _| e.speed.ratio = ratio)
    }
    fn zero_g(&self) -> Result<bool, RobotError> {
        self.ee(|e, _| e.zero_g)
    }
    fn set_zero_g(&self, on: bool) -> Result<(), RobotError> {
        self.ee(|e, _| {
            e.zero_g = on;
            if on {
                e.target = e.truth;
            }
        })
    }
    fn commands_enabled(&self) -> Result<bool, RobotError> {
        self.ee(|e, _| e.commands)
    }
    fn set_commands_enabled(&self, on: bool) -> Result<(), RobotError> {
        self.ee(|e, _| e.commands = on)
    }
    fn hold(&self) -> Result<(), RobotError> {
        self.with(|w, i| {
            match w.parts.get_mut(i).map(|p| &mut p.model) {
                Some(PartModel::Arm(a)) => {
                    a.ee.target = a.ee.truth;
                    a.joint_target = a.joints.clone();
                }
                Some(PartModel::Base(b)) => {
                    b.twist = None;
                    b.ee.target = b.ee.truth;
                }
                Some(PartModel::Drone(d)) => d.ee.target = d.ee.truth,
                _ => return Err(lost(&self.config)),
            }
            Ok(())
        })
    }
}

impl Arm for SimPart {
    fn joint_names(&self) -> Vec<String> {
        self.arm(|a, _| a.chain.joint_names().iter().map(|s| s.to_string()).collect()).unwrap_or_default()
    }
    fn joint_limits(&self) -> Vec<(f64, f64)> {
        self.arm(|a, _| a.chain.limits()).unwrap_or_default()
    }
    fn joint_target(&self) -> Result<Vec<f64>, RobotError> {
        self.arm(|a, _| if a.mode == ControlMode::Joints { a.joint_target.clone() } else { a.joints.clone() })
    }
    fn joint_state(&self) -> Result<Stamped<JointState>, RobotError> {
        self.arm(|a, _| Stamped {
            stamp: a.ee.stamp,
            value: JointState {
                names: a.chain.joint_names().iter().map(|s| s.to_string()).collect(),
                positions: a.joints.clone(),
            },
        })
    }
    fn set_joint_target(&self, joints: &[f64]) -> Result<(), RobotError> {
        self.arm(|a, now| {
            a.joint_target = joints.to_vec();
            if let Ok(p) = a.chain.forward(joints) {
                a.ee.set_target(p, now);
            }
        })
    }
    fn control_mode(&self) -> Result<ControlMode, RobotError> {
        self.arm(|a, _| a.mode)
    }
    fn set_control_mode(&self, mode: ControlMode) -> Result<(), RobotError> {
        self.arm(|a, now| {
            a.mode = mode;
            a.joint_target = a.joints.clone();
            a.ee.set_target(a.ee.truth, now);
        })
    }
    fn forward(&self, joints: &[f64]) -> Result<Pose, RobotError> {
        let chain = self.arm(|a, _| a.chain.clone())?;
        chain.forward(joints).map_err(|e| RobotError::Config(e.to_string()))
    }
    fn solve_ik(&self, pose: &Pose) -> Result<Option<Vec<f64>>, RobotError> {
        // Solving can take a few milliseconds: do it on a copy, outside the world's lock.
        let (chain, joints, neutral) = self.arm(|a, _| (a.chain.clone(), a.joints.clone(), a.neutral.clone()))?;
        let solution = super::parts::seeded_ik(&chain, &joints, &neutral, pose);
        if let Some(q) = &solution {
            self.arm(|a, _| a.target_solution = Some((*pose, q.clone())))?;
        }
        Ok(solution)
    }
}

impl Gripper for SimPart {
    fn command(&self, percent: f64) -> Result<(), RobotError> {
        self.arm(|a, _| {
            if let Some(g) = a.gripper.as_mut() {
                g.command = percent;
            }
        })
    }
    fn set_moving_force(&self, percent: f64) -> Result<(), RobotError> {
        self.arm(|a, _| {
            if let Some(g) = a.gripper.as_mut() {
                g.force = percent;
            }
        })
    }
    fn state(&self) -> Result<Stamped<GripperState>, RobotError> {
        self.arm(|a, _| {
            a.gripper.as_ref().map(|g| Stamped {
                stamp: g.stamp,
                value: GripperState { position: g.position, moving: g.moving, gripping: g.gripping },
            })
        })?
        .ok_or_else(|| lost(&self.config))
    }
}

impl RangeSensor for SimPart {
    fn reading(&self) -> Result<Stamped<RangeReading>, RobotError> {
        self.model(|m, _| {
            let r = match m {
                PartModel::Arm(a) => a.range.as_ref()?,
                PartModel::Drone(d) => &d.range,
                _ => return None,
            };
            Some(Stamped { stamp: r.stamp, value: RangeReading { range: r.reading } })
        })
    }
    fn out_of_range_value(&self) -> f64 {
        65.535
    }
}

impl Camera for SimPart {
    fn model(&self) -> CameraModel {
        self.model(|m, _| match m {
            PartModel::Arm(a) => a.camera.as_ref().map(|c| c.model.clone()),
            PartModel::Drone(d) => d.camera.as_ref().map(|c| c.model.clone()),
            _ => None,
        })
        .unwrap_or_else(|_| CameraModel::none())
    }
    fn hand_offset(&self) -> Result<Pose, RobotError> {
        self.camera(|c| c.hand_offset)
    }
    fn set_hand_offset(&self, offset: Pose) -> Result<(), RobotError> {
        self.camera(|c| c.hand_offset = offset)
    }
    fn set_subscribed(&self, on: bool) -> Result<(), RobotError> {
        self.camera(|c| {
            c.subscribed = on;
            if !on {
                c.pending.clear();
            }
        })
    }
    fn take_frames(&self) -> Result<Vec<Arc<Frame>>, RobotError> {
        self.camera(|c| std::mem::take(&mut c.pending))
    }
    fn latest(&self) -> Result<Option<Stamped<Arc<Frame>>>, RobotError> {
        self.camera(|c| c.latest.clone().map(|f| Stamped { stamp: f.stamp, value: f }))
    }
}

impl SimPart {
    fn camera<R>(&self, f: impl FnOnce(&mut super::parts::CameraSim) -> R) -> Result<R, RobotError> {
        self.model(|m, _| match m {
            PartModel::Arm(a) => a.camera.as_mut().map(f),
            PartModel::Drone(d) => d.camera.as_mut().map(f),
            _ => None,
        })
    }
}

impl Head for SimPart {
    fn pan_limits(&self) -> (f64, f64) {
        self.head(|h, _| h.pan_limits).unwrap_or((0.0, 0.0))
    }
    fn tilt_limits(&self) -> Option<(f64, f64)> {
        self.head(|h, _| h.tilt_limits).ok().flatten()
    }
    fn pivot(&self) -> Result<[f64; 3], RobotError> {
        let pr2 = self.with(|w, i| Ok(w.parts.get(i).is_some_and(|p| p.robot == super::world::RobotId::Pr2)))?;
        if pr2 {
            let lift = self.with(|w, _| Ok(w.pr2_lift()))?;
            Ok(crate::pr2::head_pan_axis(lift))
        } else {
            Ok(crate::baxter::HEAD_PAN_AXIS)
        }
    }
    fn set_target(&self, pan: f64, tilt: f64, speed: f64) -> Result<(), RobotError> {
        self.head(|h, _| {
            h.target_pan = pan;
            h.target_tilt = tilt;
            h.speed_fraction = speed;
        })
    }
    fn state(&self) -> Result<HeadState, RobotError> {
        self.head(|h, now| HeadState {
            pan: h.pan,
            tilt: h.tilt,
            target_pan: h.target_pan,
            target_tilt: h.target_tilt,
            nodding: h.nod_until > now,
        })
    }
    fn nod(&self) -> Result<(), RobotError> {
        self.head(|h, now| h.nod_until = now + h.nod_time_s)
    }
    fn hold(&self) -> Result<(), RobotError> {
        self.head(|h, _| {
            h.target_pan = h.pan;
            h.target_tilt = h.tilt;
        })
    }
}

impl MobileBase for SimPart {
    fn send_twist(&self, twist: Twist) -> Result<(), RobotError> {
        self.base(|b, now| b.twist = Some((twist, now + b.twist_timeout_s)))
    }
    fn stop(&self) -> Result<(), RobotError> {
        self.base(|b, _| {
            b.twist = None;
            b.ee.target = b.ee.truth;
        })
    }
    fn twist_limits(&self) -> (f64, f64) {
        self.base(|b, _| b.max_twist).unwrap_or((0.0, 0.0))
    }
}

impl Torso for SimPart {
    fn limits(&self) -> (f64, f64) {
        self.torso(|t| t.limits).unwrap_or((0.0, 0.0))
    }
    fn set_target(&self, lift: f64) -> Result<(), RobotError> {
        self.torso(|t| t.target = lift)
    }
    fn state(&self) -> Result<(f64, f64), RobotError> {
        self.torso(|t| (t.target, t.position))
    }
    fn hold(&self) -> Result<(), RobotError> {
        self.torso(|t| t.target = t.position)
    }
}

impl Flight for SimPart {
    fn arm(&self) -> Result<(), RobotError> {
        self.drone(|d, _| {
            if d.state == FlightState::Disarmed {
                d.state = FlightState::Armed;
            }
        })
    }
    fn disarm(&self) -> Result<(), RobotError> {
        self.drone(|d, _| {
            if matches!(d.state, FlightState::Armed | FlightState::Emergency) {
                d.state = FlightState::Disarmed;
            }
        })
    }
    fn takeoff(&self) -> Result<(), RobotError> {
        self.drone(|d, _| d.state = FlightState::TakingOff)
    }
    fn land(&self) -> Result<(), RobotError> {
        self.drone(|d, _| d.state = FlightState::Landing)
    }
    fn reset(&self) -> Result<(), RobotError> {
        self.drone(|d, _| {
            d.state = match d.state {
                FlightState::Emergency => FlightState::Disarmed,
                FlightState::Disarmed | FlightState::Armed => d.state,
                _ => {
                    d.fall_speed = d.ee.truth.translation.vector.z.max(0.0) / 0.3;
                    FlightState::Emergency
                }
            }
        })
    }
    fn flight_state(&self) -> Result<FlightState, RobotError> {
        self.drone(|d, _| d.state)
    }
    fn reset_transform(&self) -> Result<(), RobotError> {
        self.drone(|d, _| d.reset_transform())
    }
    fn toggle_transform(&self) -> Result<bool, RobotError> {
        self.drone(|d, _| {
            d.position_hold = !d.position_hold;
            d.ee.target = d.ee.truth;
            d.position_hold
        })
    }
    fn position_hold(&self) -> Result<bool, RobotError> {
        self.drone(|d, _| d.position_hold)
    }
}

impl Gait for SimPart {
    fn send_joints(&self, pose: &AiboPose) -> Result<(), RobotError> {
        self.aibo(|a, _| a.sent = *pose)
    }
    fn joint_state(&self) -> Result<(f64, AiboPose), RobotError> {
        self.aibo(|a, _| (a.stamp, a.joints))
    }
    fn commanded(&self) -> Result<AiboPose, RobotError> {
        self.aibo(|a, _| a.sent)
    }
    fn motors(&self) -> Result<bool, RobotError> {
        self.aibo(|a, _| a.motors)
    }
    fn set_motors(&self, on: bool) -> Result<(), RobotError> {
        self.aibo(|a, _| {
            a.motors = on;
            if !on {
                a.gait = None;
            }
            // Motors on hold the pose the joints are in.
            a.sent = a.joints;
        })
    }
    fn walk(&self, direction: f64, seconds: f64) -> Result<(), RobotError> {
        self.aibo(|a, now| a.gait = Some(GaitCommand { turn: false, direction, until: now + seconds }))
    }
    fn turn(&self, direction: f64, seconds: f64) -> Result<(), RobotError> {
        self.aibo(|a, now| a.gait = Some(GaitCommand { turn: true, direction, until: now + seconds }))
    }
    fn stop(&self) -> Result<(), RobotError> {
        self.aibo(|a, _| {
            a.gait = None;
            a.sent = a.joints;
        })
    }
    fn gait_active(&self) -> Result<bool, RobotError> {
        self.aibo(|a, _| a.gait.is_some())
    }
    fn body_pose(&self) -> Result<Pose, RobotError> {
        self.aibo(|a, _| {
            Isometry3::from_parts(
                Translation3::new(a.x, a.y, a.floor_z + a.height()),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a.yaw),
            )
        })
    }
    fn distance(&self, sensor: AiboRange) -> Result<f64, RobotError> {
        self.aibo(|a, _| match sensor {
            AiboRange::NearSnout => a.ranges[0],
            AiboRange::FarSnout => a.ranges[1],
            AiboRange::Chest => a.ranges[2],
        })
    }
    fn accelerometer(&self) -> Result<[f64; 3], RobotError> {
        // The simulated body stays level: gravity along body z.
        self.aibo(|_, _| [0.0, 0.0, 9.81])
    }
}
