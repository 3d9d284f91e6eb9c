//! The ROS 2 backend of a config (robots.md §8.4, §4.3, §5.3): the capabilities of a robot that
//! lives in another process (a real robot, or `back sim`). A `Ros2Part` answers the capability
//! traits from what the topics last said; its `Ros2Link` is pumped once per tick: it reads the
//! state topics, updates the movement tracker, watches the heartbeat for stale state, streams
//! the setpoint toward the target and publishes the commands the words queued.
//!
//! Built: end effector (Baxter and PR2 arms, the PR2 base, pidrone, ardrone), arm joints,
//! gripper, range, head, camera, the PR2 base's twists and torso, drone flight, and the Aibo's
//! joints, motors, gait, IR and accelerometer.

use super::msgs::{
    Bool, Empty, Float32, Float64, Header, Image, Imu, JointState as JointMsg, Odometry, Pose as PoseMsg, PoseStamped,
    Range as RangeMsg, StringMsg, Time, Twist as TwistMsg, UInt16, Vector3,
};
use super::participant::{RosNode, RosResult};
use crate::capability::{
    step_setpoint, AiboPose, AiboRange, Arm, Camera, CameraModel, ControlMode, Dof, EndEffector, Flight, FlightState,
    Frame, Gait, Gripper, GripperState, Head, HeadState, JointState, MobileBase, MovementState, MovementThresholds,
    MovementTracker, Pose, RangeReading, RangeSensor, RobotError, SpeedLimits, Stamped, Torso, Twist, AIBO_JOINTS,
};
use crate::config::{Kind, Pr2Part, RobotConfig};
use crate::kinematics::{solve_from_seeds, Chain, IkParams};
use ros2_client::{Publisher, Subscription};
use std::collections::HashMap;
use std::collections::VecDeque;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Instant;

mod parts;

/// A command a word queued; the next pump publishes it.
#[derive(Clone, Debug, PartialEq)]
enum Command {
    Gripper(f64),
    GripperForce(f64),
    SpeedRatio(f64),
    /// Pan, the PR2's tilt, and the speed (fraction of the maximum).
    Head {
        pan: f64,
        tilt: Option<f64>,
        speed: f64,
    },
    Torso(f64),
    Twist(Twist),
    /// Aibo joints, in degrees (they go out in radians).
    AiboJoints(AiboPose),
    Motors(bool),
    Halo {
        red: Option<f64>,
        green: Option<f64>,
    },
    SonarLeds(u16),
    SonarEnabled(bool),
    Face(Arc<crate::baxter::FaceImage>),
    /// The torso fan: 0 off, the level when on, −1 automatic.
    Fan(f64),
    Nod,
    /// pidrone `set_mode`.
    Mode(&'static str),
    /// An Empty on the topic of this `[ros2.topics]` key (ardrone takeoff/land/reset, pidrone
    /// transforms).
    Pulse(&'static str),
}

/// Everything the capabilities read and the pump writes.
struct LinkState {
    config: String,
    heartbeat_topic: String,
    state_timeout: f64,
    command_period: f64,
    /// When the last heartbeat arrived (wall clock), and whether the link is stale now.
    last_beat: Option<Instant>,
    stale: bool,
    started: Instant,
    // End effector.
    dof: Dof,
    target: Pose,
    setpoint: Option<Pose>,
    truth: Option<Stamped<Pose>>,
    tracker: MovementTracker,
    speed: SpeedLimits,
    zero_g: bool,
    commands: bool,
    /// When the setpoint was last published (machine time).
    last_command: f64,
    last_pump: Option<f64>,
    /// Every joint `joint_states` reported, by name (PR2 parts share one topic).
    joint_map: HashMap<String, f64>,
    /// A PR2 arm: its side; its chain depends on the torso lift, and its true pose is FK.
    pr2_arm: Option<crate::Side>,
    /// The joints whose message is this config's heartbeat (PR2 head, torso, arms).
    own_joints: Vec<String>,
    // Base: a twist sent by a word runs until the time given; the pose controller rests then.
    twist: Option<(Twist, f64)>,
    twist_timeout: f64,
    max_twist: (f64, f64),
    // Torso.
    torso_limits: (f64, f64),
    torso_target: Option<f64>,
    // Arm.
    chain: Option<Chain>,
    neutral: Vec<f64>,
    joints: Option<Stamped<JointState>>,
    joint_target: Vec<f64>,
    mode: ControlMode,
    // Gripper: position %, velocity %/s, when; the last command.
    gripper: Option<(Instant, f64, f64, f64)>,
    gripper_last_command: Option<f64>,
    /// A gripper command the robot has not answered yet (native target, when sent): the fingers
    /// count as moving until a sample shows them moving or at the target, at most 2 s.
    gripper_pending: Option<(f64, Instant)>,
    // Range.
    range: Option<(Instant, f64, RangeReading)>,
    out_of_range_value: f64,
    // Head: Baxter pans; the PR2 pans and tilts.
    head_pan: Option<f64>,
    head_tilt: Option<f64>,
    head_target: f64,
    head_tilt_target: f64,
    head_limits: ((f64, f64), Option<(f64, f64)>),
    /// Percent of the gripper per unit of its topics (1, or 100 / max opening in metres).
    gripper_scale: f64,
    nod_until: Option<Instant>,
    // Flight: the last state heard, and the state a command left behind (an echo of that
    // state from before the robot obeyed is ignored for a moment, so `armMotors takeoff`
    // works in one line).
    flight: Option<(Instant, FlightState)>,
    flight_left: Vec<(FlightState, Instant)>,
    transform_on: bool,
    // Camera.
    camera: Option<CameraState>,
    aibo: Option<AiboState>,
    /// Baxter's lights, LEDs, face and fan as last commanded.
    display: crate::sim::DisplayState,
    outbox: Vec<Command>,
    /// Lines for the machine's console (stale state, rejected messages).
    notices: Vec<String>,
}

/// The Aibo as the backend knows it. Its topics carry no odometry, so the body pose is dead
/// reckoning of the commanded gait at the config's walk and turn speeds.
struct AiboState {
    sent: AiboPose,
    joints: Option<(f64, AiboPose)>,
    motors: bool,
    /// (turn?, direction, until, machine time).
    gait: Option<(bool, f64, f64)>,
    x: f64,
    y: f64,
    yaw: f64,
    walk_speed: f64,
    turn_speed: f64,
    ranges: [Option<(Instant, f64)>; 3],
    accel: Option<[f64; 3]>,
}

struct CameraState {
    name: String,
    model: CameraModel,
    hand_offset: Pose,
    subscribed: bool,
    pending: VecDeque<Arc<Frame>>,
    latest: Option<Arc<Frame>>,
}

/// How long a flight state from before a command counts as an echo (until the robot reports
/// another state, or this long: a refused command shows after it).
const FLIGHT_ECHO: std::time::Duration = std::time::Duration::from_secs(2);

/// Frames kept for a subscriber that has not taken them (about 10 s at 30 Hz).
const FRAME_QUEUE: usize = 300;

impl LinkState {
    fn fresh(&self, topic: &str, at: Option<Instant>) -> Result<(), RobotError> {
        let age = at.map_or(self.started.elapsed().as_secs_f64(), |t| t.elapsed().as_secs_f64());
        if self.stale || at.is_none() || age > self.state_timeout {
            return Err(RobotError::StaleState {
                config: self.config.clone(),
                topic: topic.to_string(),
                age,
                limit: self.state_timeout,
            });
        }
        Ok(())
    }

    fn heartbeat_fresh(&self) -> Result<(), RobotError> {
        self.fresh(&self.heartbeat_topic, self.last_beat)
    }

    fn truth(&self) -> Result<Stamped<Pose>, RobotError> {
        self.heartbeat_fresh()?;
        self.truth.clone().ok_or_else(|| self.no_state())
    }

    fn no_state(&self) -> RobotError {
        RobotError::StaleState {
            config: self.config.clone(),
            topic: self.heartbeat_topic.clone(),
            age: self.started.elapsed().as_secs_f64(),
            limit: self.state_timeout,
        }
    }

    /// A heartbeat, with the true pose when the topic carries one.
    fn beat(&mut self, pose: Option<Pose>, now: f64) {
        self.last_beat = Some(Instant::now());
        let Some(pose) = pose else { return };
        let first = self.truth.is_none();
        self.truth = Some(Stamped { stamp: now, value: pose });
        if first {
            // Until the robot has spoken, the target is where it is.
            self.target = pose;
            self.setpoint = Some(pose);
            self.tracker = MovementTracker::new(pose, now, self.tracker.thresholds);
        }
        if self.zero_g {
            self.target = pose;
            self.setpoint = Some(pose);
        }
        let target = self.target;
        self.tracker.update(&pose, &target, now);
    }

    /// `joint_states` named `names`: the arm's joints, the head's, the torso's; a PR2 arm's true
    /// pose is the FK of its joints at the torso's lift.
    fn joints_changed(&mut self, names: &[String], now: f64) {
        if let Some(a) = self.aibo.as_mut() {
            let q: Option<Vec<f64>> =
                AIBO_JOINTS.iter().map(|n| self.joint_map.get(*n).map(|r| r.to_degrees())).collect();
            if let Some(q) = q {
                let mut pose = [0.0; 18];
                pose.copy_from_slice(&q);
                if a.joints.is_none() {
                    a.sent = pose;
                }
                a.joints = Some((now, pose));
            }
        }
        let get = |n: &str| self.joint_map.get(n).copied();
        if let Some(i) = ["head_pan", PR2_HEAD_JOINTS[0]].iter().find_map(|n| get(n)) {
            self.head_pan = Some(i);
        }
        self.head_tilt = get(PR2_HEAD_JOINTS[1]);
        if let Some(side) = self.pr2_arm {
            let lift = get(PR2_TORSO_JOINT).unwrap_or(crate::pr2::START_LIFT);
            let mut chain = crate::pr2::arm_chain(side, lift);
            if let Some(old) = &self.chain {
                for (j, o) in chain.joints.iter_mut().zip(&old.joints) {
                    j.limits = o.limits;
                }
            }
            self.chain = Some(chain);
        }
        let Some(chain) = &self.chain else {
            if !self.own_joints.is_empty() && self.own_joints.iter().any(|o| names.contains(o)) {
                self.beat(None, now);
            }
            return;
        };
        let arm: Vec<String> = chain.joint_names().iter().map(|n| n.to_string()).collect();
        let positions: Option<Vec<f64>> = arm.iter().map(|n| get(n)).collect();
        let Some(positions) = positions else { return };
        if !arm.iter().any(|n| names.contains(n)) {
            return;
        }
        if self.joint_target.is_empty() {
            self.joint_target = positions.clone();
        }
        let fk = self.pr2_arm.and_then(|_| chain.forward(&positions).ok());
        self.joints = Some(Stamped { stamp: now, value: JointState { names: arm, positions } });
        if self.pr2_arm.is_some() {
            self.beat(fk, now);
        }
    }

    /// Target := true pose, setpoint with it (§5.2 hold, §5.3 stop).
    fn hold(&mut self) {
        if let Some(t) = &self.truth {
            self.target = t.value;
            self.setpoint = Some(t.value);
        }
        if let Some(j) = &self.joints {
            self.joint_target = j.value.positions.clone();
        }
    }
}

/// The capabilities of one ros2 config.
#[derive(Clone)]
pub struct Ros2Part {
    state: Arc<Mutex<LinkState>>,
    kind: Kind,
}

/// The topics of one ros2 config, pumped once per tick.
pub struct Ros2Link {
    state: Arc<Mutex<LinkState>>,
    kind: Kind,
    // State topics: the heartbeat is a pose, odometry, or the config's joints on joint_states.
    pose: Option<Subscription<PoseStamped>>,
    odom: Option<Subscription<Odometry>>,
    joint_states: Option<Subscription<JointMsg>>,
    gripper_state: Option<Subscription<JointMsg>>,
    range: Option<Subscription<RangeMsg>>,
    flight_state: Option<Subscription<StringMsg>>,
    camera: Option<Subscription<Image>>,
    // Command topics.
    target_pose: Option<Publisher<PoseStamped>>,
    target_plain: Option<Publisher<PoseMsg>>,
    joint_command: Option<Publisher<JointMsg>>,
    speed_ratio: Option<Publisher<Float64>>,
    gripper_command: Option<Publisher<Float64>>,
    gripper_force: Option<Publisher<Float64>>,
    head_command: Option<Publisher<JointMsg>>,
    head_nod: Option<Publisher<Bool>>,
    mode: Option<Publisher<StringMsg>>,
    pulses: Vec<(&'static str, Publisher<Empty>)>,
    cmd_vel: Option<Publisher<TwistMsg>>,
    torso_command: Option<Publisher<JointMsg>>,
    motors: Option<Publisher<Bool>>,
    halo: Option<(Publisher<Float32>, Publisher<Float32>)>,
    sonar_leds: Option<Publisher<UInt16>>,
    sonar_enable: Option<Publisher<UInt16>>,
    face: Option<Publisher<Image>>,
    torso_fan: Option<Publisher<Float64>>,
    aibo_ranges: Vec<(AiboRange, Subscription<RangeMsg>)>,
    imu: Option<Subscription<Imu>>,
}

fn lock(s: &Mutex<LinkState>) -> Result<MutexGuard<'_, LinkState>, RobotError> {
    s.lock().map_err(|_| RobotError::Connection("the ROS 2 link is poisoned".into()))
}

/// The `[ros2.topics]` keys of a kind's Empty commands (pidrone transforms, ardrone flight).
pub fn pulse_keys(kind: Kind) -> &'static [&'static str] {
    match kind {
        Kind::Pidrone => &["reset_transform", "toggle_transform"],
        Kind::Ardrone => &["takeoff", "land", "reset"],
        _ => &[],
    }
}

/// The Aibo's IR sensors and their `[ros2.topics]` keys.
pub const AIBO_RANGE_KEYS: [(AiboRange, &str); 3] =
    [(AiboRange::NearSnout, "near_snout"), (AiboRange::FarSnout, "far_snout"), (AiboRange::Chest, "chest")];

/// The PR2 head's joints.
pub const PR2_HEAD_JOINTS: [&str; 2] = ["head_pan_joint", "head_tilt_joint"];
/// The PR2 torso's joint.
pub const PR2_TORSO_JOINT: &str = "torso_lift_joint";

impl Ros2Link {
    /// The link of `cfg` on `node`: every topic of its kind in §8.4, by the config's names.
    pub fn new(node: &RosNode, cfg: &RobotConfig) -> RosResult<(Ros2Link, Ros2Part)> {
        let c = &cfg.config;
        let ros2 = c.ros2.clone().unwrap_or_default();
        let topics = ros2.topics.clone().unwrap_or_default();
        let topic = |key: &str| {
            topics.get(key).cloned().ok_or_else(|| format!("config `{}` has no [ros2.topics] {key}", cfg.name()))
        };
        let has = |cap| cfg.has(cap);
        use crate::capability::Capability as C;
        let baxter = cfg.kind == Kind::Baxter;
        let drone = matches!(cfg.kind, Kind::Pidrone | Kind::Ardrone);
        let part = if cfg.kind == Kind::Pr2 { cfg.part } else { None };
        let pr2_base = part == Some(Pr2Part::Base);
        let pr2_arm =
            matches!(part, Some(Pr2Part::LeftArm | Pr2Part::RightArm)).then(|| cfg.side.unwrap_or(crate::Side::Left));
        let aibo = cfg.kind == Kind::Aibo;
        let on_joint_states = baxter || aibo || (cfg.kind == Kind::Pr2 && !pr2_base);
        let heartbeat_key = match (cfg.kind, part) {
            (Kind::Baxter, _) => "endpoint_pose",
            (Kind::Pr2, Some(Pr2Part::Base)) => "odom",
            (Kind::Pr2, _) | (Kind::Aibo, _) => "joint_states",
            _ => "pose",
        };
        let heartbeat_topic = topic(heartbeat_key)?;
        // The topic of `key` when this config has it.
        let topic_if = |on: bool, key: &str| -> RosResult<Option<String>> {
            if on {
                topic(key).map(Some)
            } else {
                Ok(None)
            }
        };
        let home = crate::sim::home(c);
        let ee = c.end_effector.clone().unwrap_or_default();
        let (lin, ang) = match (cfg.kind, part) {
            (Kind::Baxter, _) => (0.5, 1.5),
            (Kind::Pr2, Some(Pr2Part::Base)) => (0.6, 1.0),
            (Kind::Pr2, _) => (0.4, 1.5),
            (Kind::Ardrone, _) => (1.0, 1.5),
            _ => (0.3, 1.0),
        };
        let speed = SpeedLimits {
            max_speed: ee.max_speed.unwrap_or(lin),
            max_angular_speed: ee.max_angular_speed.unwrap_or(ang),
            ratio: ee.speed_ratio.unwrap_or(0.5),
        };
        let thresholds: MovementThresholds = crate::sim::thresholds(c);
        let tighten = |chain: Chain| chain.with_limits(c.joints.as_ref());
        let (chain, neutral) = if baxter && has(C::Arm) {
            let side = cfg.side.unwrap_or(crate::Side::Left);
            let hand_to_ee = ee.hand_to_ee.unwrap_or(crate::baxter::DEFAULT_HAND_TO_EE);
            (Some(tighten(crate::baxter::ee_chain(side, hand_to_ee))), crate::baxter::NEUTRAL.to_vec())
        } else if let Some(side) = pr2_arm {
            (Some(tighten(crate::pr2::arm_chain(side, crate::pr2::START_LIFT))), crate::pr2::NEUTRAL.to_vec())
        } else {
            (None, vec![])
        };
        let own_joints: Vec<String> = match part {
            Some(Pr2Part::Head) => PR2_HEAD_JOINTS.iter().map(|s| s.to_string()).collect(),
            Some(Pr2Part::Torso) => vec![PR2_TORSO_JOINT.to_string()],
            _ if aibo => AIBO_JOINTS.iter().map(|s| s.to_string()).collect(),
            Some(Pr2Part::LeftArm | Pr2Part::RightArm) => {
                chain.as_ref().map(|c| c.joint_names().iter().map(|n| n.to_string()).collect()).unwrap_or_default()
            }
            _ => vec![],
        };
        let head_cfg = c.head.clone().unwrap_or_default();
        let head_limits = if part == Some(Pr2Part::Head) {
            (
                head_cfg.pan.map(|[a, b]| (a, b)).unwrap_or((-2.7, 2.7)),
                Some(head_cfg.tilt.map(|[a, b]| (a, b)).unwrap_or((-0.37, 1.29))),
            )
        } else {
            (head_cfg.pan.map(|[a, b]| (a, b)).unwrap_or(crate::baxter::HEAD_PAN_LIMITS), None)
        };
        let torso_limits =
            c.torso.as_ref().and_then(|t| t.range).map(|[a, b]| (a, b)).unwrap_or(crate::pr2::TORSO_LIFT_RANGE);
        let g = c.gripper.clone().unwrap_or_default();
        let gripper_scale =
            if g.native_unit.as_deref() == Some("metres") { 100.0 / g.max_opening_m.unwrap_or(0.086) } else { 1.0 };
        let camera = if has(C::Camera) {
            crate::sim::camera_model(c).map(|(model, hand_offset)| CameraState {
                name: format!("{}_camera", cfg.name()),
                model,
                hand_offset,
                subscribed: false,
                pending: VecDeque::new(),
                latest: None,
            })
        } else {
            None
        };
        let state = LinkState {
            config: cfg.name().to_string(),
            heartbeat_topic: heartbeat_topic.clone(),
            state_timeout: ros2.state_timeout_s.unwrap_or(0.5),
            command_period: 1.0 / ros2.command_rate_hz.unwrap_or(100.0),
            last_beat: None,
            stale: false,
            started: Instant::now(),
            dof: if drone {
                Dof::Flying
            } else if pr2_base {
                Dof::Planar
            } else {
                Dof::Full
            },
            target: home,
            setpoint: None,
            truth: None,
            tracker: MovementTracker::new(home, 0.0, thresholds),
            speed,
            zero_g: c.zero_g_at_start.unwrap_or(false),
            commands: true,
            last_command: f64::NEG_INFINITY,
            last_pump: None,
            joint_map: HashMap::new(),
            pr2_arm,
            own_joints,
            twist: None,
            twist_timeout: c.base.as_ref().and_then(|b| b.twist_timeout_s).unwrap_or(0.5),
            max_twist: (speed.max_speed, speed.max_angular_speed),
            torso_limits,
            torso_target: None,
            chain,
            neutral,
            joints: None,
            joint_target: vec![],
            mode: ControlMode::Pose,
            gripper: None,
            gripper_last_command: None,
            gripper_pending: None,
            range: None,
            out_of_range_value: c.range.as_ref().and_then(|r| r.out_of_range_value).unwrap_or(65.535),
            head_pan: None,
            head_tilt: None,
            head_target: 0.0,
            head_tilt_target: 0.0,
            head_limits,
            gripper_scale,
            nod_until: None,
            flight: None,
            flight_left: vec![],
            // The sim and the PiDrone start in position hold.
            transform_on: true,
            camera,
            aibo: (cfg.kind == Kind::Aibo).then(|| {
                let a = c.aibo.clone().unwrap_or_default();
                AiboState {
                    sent: crate::aibo::LAY,
                    joints: None,
                    motors: false,
                    gait: None,
                    x: 0.0,
                    y: 0.0,
                    yaw: 0.0,
                    walk_speed: 1.0 / a.walk_s_per_m.unwrap_or(12.0),
                    turn_speed: std::f64::consts::TAU / a.turn_s_per_rev.unwrap_or(10.0),
                    ranges: [None; 3],
                    accel: None,
                }
            }),
            display: crate::sim::DisplayState::default(),
            outbox: vec![],
            notices: vec![],
        };
        let state = Arc::new(Mutex::new(state));
        let link = Ros2Link {
            state: state.clone(),
            kind: cfg.kind,
            pose: opt(topic_if(baxter || drone, heartbeat_key)?, |t| node.subscription(&t, false))?,
            odom: opt(topic_if(pr2_base, "odom")?, |t| node.subscription(&t, false))?,
            joint_states: opt(topic_if(on_joint_states, "joint_states")?, |t| node.subscription(&t, false))?,
            gripper_state: opt(topic_if(has(C::Gripper), "gripper_state")?, |t| node.subscription(&t, false))?,
            range: opt(topic_if(has(C::Range), "range")?, |t| node.subscription(&t, false))?,
            flight_state: opt(topic_if(drone, "state")?, |t| node.subscription(&t, false))?,
            camera: opt(topic_if(has(C::Camera), "camera")?, |t| node.subscription(&t, false))?,
            target_pose: opt(
                topic_if(baxter || pr2_arm.is_some() || cfg.kind == Kind::Pidrone, "target_pose")?,
                |t| node.publisher(&t, 1),
            )?,
            target_plain: opt(topic_if(cfg.kind == Kind::Ardrone, "target_pose")?, |t| node.publisher(&t, 1))?,
            joint_command: opt(topic_if(has(C::Arm) || aibo, "joint_command")?, |t| node.publisher(&t, 1))?,
            speed_ratio: opt(topic_if(baxter, "speed_ratio")?, |t| node.publisher(&t, 1))?,
            gripper_command: opt(topic_if(has(C::Gripper), "gripper_command")?, |t| node.publisher(&t, 1))?,
            gripper_force: opt(topic_if(baxter && has(C::Gripper), "gripper_force")?, |t| node.publisher(&t, 1))?,
            head_command: opt(topic_if(has(C::Head), "head_command")?, |t| node.publisher(&t, 1))?,
            head_nod: opt(topic_if(baxter && has(C::Head), "head_nod")?, |t| node.publisher(&t, 1))?,
            cmd_vel: opt(topic_if(pr2_base || aibo, "cmd_vel")?, |t| node.publisher(&t, 1))?,
            motors: opt(topic_if(aibo, "motors")?, |t| node.publisher(&t, 1))?,
            halo: if baxter {
                Some((node.publisher(&topic("halo_red")?, 1)?, node.publisher(&topic("halo_green")?, 1)?))
            } else {
                None
            },
            sonar_leds: opt(topic_if(baxter, "sonar_leds")?, |t| node.publisher(&t, 1))?,
            sonar_enable: opt(topic_if(baxter, "sonar_enable")?, |t| node.publisher(&t, 1))?,
            face: opt(topic_if(baxter, "face")?, |t| node.publisher(&t, 1))?,
            torso_fan: opt(topic_if(baxter, "torso_fan")?, |t| node.publisher(&t, 1))?,
            aibo_ranges: if aibo {
                let mut v = vec![];
                for (sensor, key) in AIBO_RANGE_KEYS {
                    v.push((sensor, node.subscription(&topic(key)?, false)?));
                }
                v
            } else {
                vec![]
            },
            imu: opt(topic_if(aibo, "imu")?, |t| node.subscription(&t, false))?,
            torso_command: opt(topic_if(part == Some(Pr2Part::Torso), "torso_command")?, |t| node.publisher(&t, 1))?,
            mode: opt(topic_if(cfg.kind == Kind::Pidrone, "mode")?, |t| node.publisher(&t, 1))?,
            pulses: {
                let mut v = vec![];
                for &k in pulse_keys(cfg.kind) {
                    v.push((k, node.publisher(&topic(k)?, 1)?));
                }
                v
            },
        };
        Ok((link, Ros2Part { state, kind: cfg.kind }))
    }

    /// One tick at machine time `now`: read the topics, watch the heartbeat, stream the
    /// setpoint, publish what the words queued. Returns lines for the machine's console.
    pub fn pump(&self, now: f64) -> Vec<String> {
        let Ok(mut s) = self.state.lock() else { return vec![] };
        let s = &mut *s;
        let mut rejected = vec![];
        // The heartbeat: the true pose, or (PR2 head, torso) this config's joints.
        if let Some(sub) = &self.pose {
            let (poses, bad) = super::drain(sub, &s.heartbeat_topic);
            rejected.extend(bad);
            for p in poses {
                match p.pose.to_isometry() {
                    Ok(pose) => s.beat(Some(pose), now),
                    Err(e) => rejected.push(format!("rejected a pose on {}: {e}", s.heartbeat_topic)),
                }
            }
        }
        if let Some(sub) = &self.odom {
            let (msgs, bad) = super::drain(sub, &s.heartbeat_topic);
            rejected.extend(bad);
            for m in msgs {
                match m.pose.pose.to_isometry() {
                    Ok(pose) => s.beat(Some(pose), now),
                    Err(e) => rejected.push(format!("rejected odometry on {}: {e}", s.heartbeat_topic)),
                }
            }
        }
        if let Some(sub) = &self.joint_states {
            let (msgs, bad) = super::drain(sub, "joint_states");
            rejected.extend(bad);
            for m in msgs {
                if m.name.len() != m.position.len() || m.position.iter().any(|p| !p.is_finite()) {
                    rejected.push(format!(
                        "rejected a joint state with {} names and {} positions",
                        m.name.len(),
                        m.position.len()
                    ));
                    continue;
                }
                for (n, p) in m.name.iter().zip(&m.position) {
                    s.joint_map.insert(n.clone(), *p);
                }
                s.joints_changed(&m.name, now);
            }
        }
        if let Some(sub) = &self.gripper_state {
            let (msgs, bad) = super::drain(sub, "gripper_state");
            rejected.extend(bad);
            if let Some(m) = msgs.last() {
                let p = m.position.first().copied().unwrap_or(0.0);
                let v = m.velocity.first().copied().unwrap_or(0.0);
                s.gripper = Some((Instant::now(), now, p, v));
                if s.gripper_pending
                    .is_some_and(|(target, _)| v.abs() > 1e-9 || (p - target).abs() * s.gripper_scale < 0.5)
                {
                    s.gripper_pending = None;
                }
            }
        }
        if let Some(sub) = &self.range {
            let (msgs, bad) = super::drain(sub, "range");
            rejected.extend(bad);
            if let Some(m) = msgs.last() {
                let reading = RangeReading { range: m.in_range().then_some(m.range as f64) };
                s.range = Some((Instant::now(), now, reading));
            }
        }
        if let Some(sub) = &self.flight_state {
            let (msgs, bad) = super::drain(sub, "state");
            rejected.extend(bad);
            if let Some(m) = msgs.last() {
                match parse_flight_state(&m.data) {
                    Some(f) => {
                        s.flight_left.retain(|(_, at)| at.elapsed() < FLIGHT_ECHO);
                        let echo = s.flight_left.iter().any(|(left, _)| f == *left);
                        if !echo {
                            s.flight_left.clear();
                            s.flight = Some((Instant::now(), f));
                        } else if let Some((_, f)) = s.flight {
                            // Still fresh: the robot is talking.
                            s.flight = Some((Instant::now(), f));
                        }
                    }
                    None => rejected.push(format!("unknown flight state `{}`", m.data)),
                }
            }
        }
        if let Some(sub) = &self.camera {
            let (msgs, bad) = super::drain(sub, "camera");
            rejected.extend(bad);
            let ee = s.truth.as_ref().map(|t| t.value);
            if let (Some(cam), Some(ee)) = (s.camera.as_mut(), ee) {
                for m in msgs {
                    match frame_of(&m, cam, ee, now) {
                        Ok(f) => {
                            let f = Arc::new(f);
                            if cam.subscribed {
                                cam.pending.push_back(f.clone());
                                while cam.pending.len() > FRAME_QUEUE {
                                    cam.pending.pop_front();
                                }
                            }
                            cam.latest = Some(f);
                        }
                        Err(e) => rejected.push(e),
                    }
                }
            }
        }
        for (sensor, sub) in &self.aibo_ranges {
            let (msgs, bad) = super::drain(sub, "aibo range");
            rejected.extend(bad);
            if let (Some(m), Some(a)) = (msgs.last(), s.aibo.as_mut()) {
                let value = if m.in_range() { m.range as f64 } else { m.max_range as f64 };
                a.ranges[*sensor as usize] = Some((Instant::now(), value));
            }
        }
        if let Some(sub) = &self.imu {
            let (msgs, bad) = super::drain(sub, "imu");
            rejected.extend(bad);
            if let (Some(m), Some(a)) = (msgs.last(), s.aibo.as_mut()) {
                let l = m.linear_acceleration;
                a.accel = Some([l.x, l.y, l.z]);
            }
        }
        // The Aibo's dead reckoning, and the end of a timed walk or turn.
        let gait_dt = s.last_pump.map_or(0.0, |t| (now - t).clamp(0.0, 0.1));
        if let Some(a) = s.aibo.as_mut() {
            if let Some((turn, dir, until)) = a.gait {
                let span = (until - (now - gait_dt)).clamp(0.0, gait_dt);
                if turn {
                    a.yaw += dir * a.turn_speed * span;
                } else {
                    a.x += dir * a.walk_speed * span * a.yaw.cos();
                    a.y += dir * a.walk_speed * span * a.yaw.sin();
                }
                if now >= until {
                    a.gait = None;
                    s.outbox.push(Command::Twist(Twist::default()));
                }
            }
        }
        let mut notices: Vec<String> = std::mem::take(&mut s.notices);
        notices.extend(rejected.into_iter().map(|r| format!("`{}`: {r}", s.config)));
        // §5.3: no heartbeat for state_timeout_s commands a stop, once, and says so.
        let age = s.last_beat.map(|t| t.elapsed().as_secs_f64());
        if let Some(age) = age {
            if age > s.state_timeout && !s.stale {
                s.stale = true;
                s.hold();
                notices.push(format!(
                    "`{}`: no state on {} for {} s; robot commanded to stop",
                    s.config, s.heartbeat_topic, s.state_timeout
                ));
                self.publish_setpoint(s, now);
            } else if age <= s.state_timeout && s.stale {
                s.stale = false;
                s.hold();
                notices.push(format!("`{}`: state on {} again", s.config, s.heartbeat_topic));
            }
        }
        // A drone that is not flying (on the ground, taking off, landing) is flown by its own
        // controller: the target follows it, and no setpoint goes out.
        // A word's twist drives the base until it runs out; the target follows the base.
        if let Some((_, until)) = s.twist {
            if now >= until {
                s.twist = None;
            }
            s.hold();
        }
        let grounded = s.dof == Dof::Flying && s.flight.is_some_and(|(_, f)| f != FlightState::Flying);
        if grounded {
            s.hold();
        }
        // The setpoint moves toward the target (§4.3) and goes out at the command rate while
        // it moves, at 10 Hz otherwise.
        let dt = s.last_pump.map_or(crate::sim::DT, |t| (now - t).clamp(0.0, 0.1));
        s.last_pump = Some(now);
        if let Some(sp) = s.setpoint {
            if !s.stale && s.commands && !s.zero_g && !grounded {
                let next = step_setpoint(&sp, &s.target, &s.speed, dt);
                let moving = next != sp;
                s.setpoint = Some(next);
                let period = if moving { s.command_period } else { 0.1 };
                if now - s.last_command >= period - 1e-9 {
                    self.publish_setpoint(s, now);
                }
            }
        }
        for c in std::mem::take(&mut s.outbox) {
            if s.commands || matches!(c, Command::Mode(_) | Command::Pulse(_)) {
                self.publish(c);
            }
        }
        notices
    }

    /// A notice when the robot has not sent its state yet, else `None`.
    pub fn silent(&self) -> Option<String> {
        let s = self.state.lock().ok()?;
        s.last_beat.is_none().then(|| format!("`{}`: no state on {} yet", s.config, s.heartbeat_topic))
    }

    fn publish_setpoint(&self, s: &mut LinkState, now: f64) {
        s.last_command = now;
        if !s.commands {
            return;
        }
        let Some(sp) = s.setpoint else { return };
        if let Some(p) = &self.cmd_vel {
            // §8.4: the base follows the setpoint through a P controller (gain 2 /s), unless a
            // word's own twist is running.
            let twist = match (s.twist, &s.truth) {
                (Some((t, until)), _) if now < until => t,
                (_, Some(truth)) => base_twist(&truth.value, &sp, s.max_twist),
                _ => Twist::default(),
            };
            let _ = p.publish(twist_msg(twist));
            return;
        }
        let pose = PoseMsg::from_isometry(&sp);
        let header = Header { stamp: Time::from_seconds(now), frame_id: frame_of_config(self.kind).into() };
        if let Some(p) = &self.target_pose {
            let _ = p.publish(PoseStamped { header: header.clone(), pose });
        }
        if let Some(p) = &self.target_plain {
            let _ = p.publish(pose);
        }
        if s.mode == ControlMode::Joints {
            if let (Some(p), Some(chain)) = (&self.joint_command, &s.chain) {
                let _ = p.publish(JointMsg {
                    header,
                    name: chain.joint_names().iter().map(|n| n.to_string()).collect(),
                    position: s.joint_target.clone(),
                    velocity: vec![],
                    effort: vec![],
                });
            }
        }
    }

    fn publish(&self, c: Command) {
        let f = |p: &Option<Publisher<Float64>>, v: f64| {
            if let Some(p) = p {
                let _ = p.publish(Float64 { data: v });
            }
        };
        match c {
            Command::Gripper(v) => f(&self.gripper_command, v),
            Command::GripperForce(v) => f(&self.gripper_force, v),
            Command::SpeedRatio(v) => f(&self.speed_ratio, v),
            Command::Head { pan, tilt, speed } => {
                if let Some(p) = &self.head_command {
                    let (name, position) = match tilt {
                        Some(t) => (PR2_HEAD_JOINTS.iter().map(|s| s.to_string()).collect(), vec![pan, t]),
                        None => (vec!["head_pan".into()], vec![pan]),
                    };
                    let velocity = vec![speed; position.len()];
                    let _ = p.publish(JointMsg { header: Header::default(), name, position, velocity, effort: vec![] });
                }
            }
            Command::Torso(m) => {
                if let Some(p) = &self.torso_command {
                    let _ = p.publish(JointMsg {
                        header: Header::default(),
                        name: vec![PR2_TORSO_JOINT.into()],
                        position: vec![m],
                        velocity: vec![],
                        effort: vec![],
                    });
                }
            }
            Command::Twist(t) => {
                if let Some(p) = &self.cmd_vel {
                    let _ = p.publish(twist_msg(t));
                }
            }
            Command::AiboJoints(q) => {
                if let Some(p) = &self.joint_command {
                    let _ = p.publish(JointMsg {
                        header: Header::default(),
                        name: AIBO_JOINTS.iter().map(|s| s.to_string()).collect(),
                        position: q.iter().map(|d| d.to_radians()).collect(),
                        velocity: vec![],
                        effort: vec![],
                    });
                }
            }
            Command::Halo { red, green } => {
                if let Some((r, g)) = &self.halo {
                    if let Some(v) = red {
                        let _ = r.publish(Float32 { data: v as f32 });
                    }
                    if let Some(v) = green {
                        let _ = g.publish(Float32 { data: v as f32 });
                    }
                }
            }
            Command::SonarLeds(bits) => {
                if let Some(p) = &self.sonar_leds {
                    let _ = p.publish(UInt16 { data: bits });
                }
            }
            Command::SonarEnabled(on) => {
                if let Some(p) = &self.sonar_enable {
                    let _ = p.publish(UInt16 { data: u16::from(on) });
                }
            }
            Command::Face(img) => {
                if let Some(p) = &self.face {
                    let _ = p.publish(Image {
                        header: Header::default(),
                        height: img.height,
                        width: img.width,
                        encoding: "bgr8".into(),
                        is_bigendian: 0,
                        step: 3 * img.width,
                        data: img.bgr.clone(),
                    });
                }
            }
            Command::Fan(v) => f(&self.torso_fan, v),
            Command::Motors(on) => {
                if let Some(p) = &self.motors {
                    let _ = p.publish(Bool { data: on });
                }
            }
            Command::Nod => {
                if let Some(p) = &self.head_nod {
                    let _ = p.publish(Bool { data: true });
                }
            }
            Command::Mode(m) => {
                if let Some(p) = &self.mode {
                    let _ = p.publish(StringMsg { data: m.into() });
                }
            }
            Command::Pulse(key) => {
                if let Some((_, p)) = self.pulses.iter().find(|(k, _)| *k == key) {
                    let _ = p.publish(Empty::default());
                }
            }
        }
    }
}

/// The P controller of §8.4: gain 2 /s on the setpoint's offset in the base frame, zero within
/// 5 mm and 0.01 rad, clamped to the twist limits.
fn base_twist(truth: &Pose, setpoint: &Pose, (max_v, max_w): (f64, f64)) -> Twist {
    let e = truth.inverse() * setpoint;
    let (dx, dy) = (e.translation.vector.x, e.translation.vector.y);
    let yaw = e.rotation.euler_angles().2;
    if dx.hypot(dy) < 0.005 && yaw.abs() < 0.01 {
        return Twist::default();
    }
    let (mut vx, mut vy) = (2.0 * dx, 2.0 * dy);
    let v = vx.hypot(vy);
    if v > max_v && v > 0.0 {
        vx *= max_v / v;
        vy *= max_v / v;
    }
    Twist { vx, vy, wz: (2.0 * yaw).clamp(-max_w, max_w) }
}

fn twist_msg(t: Twist) -> TwistMsg {
    TwistMsg { linear: Vector3 { x: t.vx, y: t.vy, z: 0.0 }, angular: Vector3 { x: 0.0, y: 0.0, z: t.wz } }
}

fn opt<T>(topic: Option<String>, make: impl FnOnce(String) -> RosResult<T>) -> RosResult<Option<T>> {
    topic.map(make).transpose()
}

/// The frame a config's poses are in (§3.1).
fn frame_of_config(kind: Kind) -> &'static str {
    match kind {
        Kind::Baxter => "base",
        Kind::Pr2 => "base_link",
        _ => "odom",
    }
}

/// A flight state as the `state` topic spells it.
pub fn parse_flight_state(s: &str) -> Option<FlightState> {
    use FlightState::*;
    [Disarmed, Armed, TakingOff, Flying, Landing, Emergency].into_iter().find(|f| f.name() == s.trim())
}

/// An image message as a pose-annotated frame: the camera pose is the true EE pose when it
/// arrived composed with the hand offset.
fn frame_of(m: &Image, cam: &CameraState, ee: Pose, now: f64) -> Result<Frame, String> {
    if m.encoding != "bgr8" {
        return Err(format!("image encoding `{}` is not bgr8", m.encoding));
    }
    let need = m.height as usize * m.step as usize;
    if m.step < 3 * m.width || m.data.len() < need {
        return Err(format!("a {}x{} image with step {} has {} bytes", m.width, m.height, m.step, m.data.len()));
    }
    let mut bgr = Vec::with_capacity(3 * (m.width * m.height) as usize);
    for row in 0..m.height as usize {
        let start = row * m.step as usize;
        bgr.extend_from_slice(&m.data[start..start + 3 * m.width as usize]);
    }
    Ok(Frame {
        stamp: now,
        camera: cam.name.clone(),
        width: m.width,
        height: m.height,
        bgr,
        camera_pose: ee * cam.hand_offset,
        ee_pose: ee,
        model: cam.model.clone(),
    })
}
