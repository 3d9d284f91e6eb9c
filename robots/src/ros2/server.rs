//! `back sim` (robots.md §8.5): the simulator as a ROS 2 node. For each config it serves the
//! topics of §8.4 from the robot's side: it publishes what a ros2 config subscribes (true pose,
//! joints, gripper, range, camera, flight state) and obeys what it publishes. `/back/estop`
//! holds every robot; with test hooks, `/back_sim/control` freezes state, blocks or displaces.

use super::client::{pulse_keys, AIBO_RANGE_KEYS, PR2_HEAD_JOINTS, PR2_TORSO_JOINT};
use super::machine_topics::ESTOP_TOPIC;
use super::msgs::{
    Bool, Empty, Float64, Header, Image, Imu, JointState as JointMsg, Odometry, Pose as PoseMsg, PoseStamped,
    PoseWithCovariance, Range as RangeMsg, StringMsg, Time, Twist as TwistMsg,
};
use super::participant::{RosNode, RosResult};
use crate::capability::{AiboPose, AiboRange, Capability, ControlMode, EStop, Gait, RobotHandles, Twist, AIBO_JOINTS};
use crate::config::{Kind, Pr2Part, RobotConfig};
use crate::sim::{Scene, SimClock, SimWorld};
use ros2_client::{Publisher, Subscription};
use std::collections::HashSet;
use std::sync::{Arc, Mutex};

/// The topic on which tests steer the simulator (`--test-hooks`).
pub const CONTROL_TOPIC: &str = "/back_sim/control";

/// One served robot.
struct Served {
    handles: RobotHandles,
    part: usize,
    frame: &'static str,
    pose: Option<Publisher<PoseStamped>>,
    odom: Option<Publisher<Odometry>>,
    cmd_vel: Option<Subscription<TwistMsg>>,
    torso_command: Option<Subscription<JointMsg>>,
    /// Percent of the gripper per unit on its topics (1, or 100 / max opening in metres).
    gripper_scale: f64,
    part_kind: Option<Pr2Part>,
    // Aibo.
    motors: Option<Subscription<Bool>>,
    aibo_ranges: Vec<(AiboRange, Publisher<RangeMsg>)>,
    imu: Option<Publisher<Imu>>,
    joint_states: Option<Publisher<JointMsg>>,
    gripper_state: Option<Publisher<JointMsg>>,
    range: Option<(Publisher<RangeMsg>, f32, f32)>,
    camera: Option<Publisher<Image>>,
    flight_state: Option<Publisher<StringMsg>>,
    target_pose: Option<Subscription<PoseStamped>>,
    target_plain: Option<Subscription<PoseMsg>>,
    joint_command: Option<Subscription<JointMsg>>,
    speed_ratio: Option<Subscription<Float64>>,
    gripper_command: Option<Subscription<Float64>>,
    gripper_force: Option<Subscription<Float64>>,
    head_command: Option<Subscription<JointMsg>>,
    head_nod: Option<Subscription<Bool>>,
    mode: Option<Subscription<StringMsg>>,
    pulses: Vec<(&'static str, Subscription<Empty>)>,
    last_gripper: Option<f64>,
}

/// The simulator serving its robots on the graph.
pub struct SimServer {
    world: Arc<Mutex<SimWorld>>,
    served: Vec<Served>,
    estop: Subscription<Empty>,
    control: Option<Subscription<StringMsg>>,
    frozen: HashSet<String>,
    node: RosNode,
}

impl SimServer {
    /// A world for `configs` on `scene`, and their topics on `node`.
    pub fn new(node: RosNode, configs: &[RobotConfig], scene: Scene, test_hooks: bool) -> RosResult<SimServer> {
        // `back sim` is the robot: it ignores `backend` and simulates every config.
        let sims: Vec<RobotConfig> = configs
            .iter()
            .cloned()
            .map(|mut c| {
                c.backend = crate::config::Backend::Sim;
                c
            })
            .collect();
        let (world, handles) = crate::sim::build(&sims, scene, SimClock::new(), EStop::new());
        let mut served = vec![];
        for (cfg, h) in sims.iter().zip(handles) {
            served.push(Served::new(&node, cfg, h)?);
        }
        if let Ok(mut w) = world.lock() {
            w.prime();
        }
        Ok(SimServer {
            world,
            served,
            estop: node.subscription(ESTOP_TOPIC, true)?,
            control: if test_hooks { Some(node.subscription(CONTROL_TOPIC, true)?) } else { None },
            frozen: HashSet::new(),
            node,
        })
    }

    /// The world (for a renderer or a test).
    pub fn world(&self) -> &Arc<Mutex<SimWorld>> {
        &self.world
    }

    /// One tick: obey the commands that arrived, step the world, publish every robot's state.
    /// Returns lines to log (rejected commands and messages).
    pub fn tick(&mut self) -> Vec<String> {
        let mut log = vec![];
        if super::drain(&self.estop, ESTOP_TOPIC).0.into_iter().next().is_some() {
            for s in &self.served {
                s.handles.hold_all();
            }
            log.push("e-stop: every robot holds".into());
        }
        if let Some(c) = &self.control {
            let (msgs, bad) = super::drain(c, CONTROL_TOPIC);
            log.extend(bad);
            for m in msgs {
                if let Err(e) = self.hook(&m.data) {
                    log.push(format!("{CONTROL_TOPIC}: {e}"));
                }
            }
        }
        for s in &mut self.served {
            log.extend(s.obey());
        }
        if let Ok(mut w) = self.world.lock() {
            w.step();
        }
        let now = self.world.lock().map(|w| w.time()).unwrap_or(0.0);
        for s in &mut self.served {
            if !self.frozen.contains(s.handles.name()) {
                s.publish(now, &self.node);
            }
        }
        log
    }

    /// `/back_sim/control`: `freeze_state NAME 0|1`, `block NAME 0|1`, `displace NAME dx dy dz`.
    fn hook(&mut self, line: &str) -> Result<(), String> {
        let words: Vec<&str> = line.split_whitespace().collect();
        let part = |name: &str| {
            self.served.iter().find(|s| s.handles.name() == name).map(|s| s.part).ok_or(format!("no robot `{name}`"))
        };
        let flag = |v: &str| match v {
            "0" => Ok(false),
            "1" => Ok(true),
            _ => Err(format!("`{v}` is not 0 or 1")),
        };
        match words.as_slice() {
            ["freeze_state", name, on] => {
                part(name)?;
                if flag(on)? {
                    self.frozen.insert(name.to_string());
                } else {
                    self.frozen.remove(*name);
                }
            }
            ["block", name, on] => {
                let i = part(name)?;
                let on = flag(on)?;
                self.world.lock().map_err(|_| "the world is poisoned")?.block(i, on);
            }
            ["displace", name, dx, dy, dz] => {
                let i = part(name)?;
                let mut d = [0.0; 3];
                for (o, v) in d.iter_mut().zip([dx, dy, dz]) {
                    *o = v.parse().map_err(|_| format!("`{v}` is not a number"))?;
                }
                self.world.lock().map_err(|_| "the world is poisoned")?.displace(i, d);
            }
            _ => return Err(format!("unknown control `{line}`")),
        }
        Ok(())
    }
}

/// Logs a refused command.
fn note(log: &mut Vec<String>, name: &str, r: Result<(), crate::capability::RobotError>, what: &str) {
    if let Err(e) = r {
        log.push(format!("`{name}` {what}: {e}"));
    }
}

/// The 18 Aibo joints of a `joint_command` (radians on the wire) in degrees, or `None` when one
/// is missing.
fn aibo_pose_of(m: &JointMsg) -> Option<AiboPose> {
    let mut pose = [0.0; 18];
    for (q, n) in pose.iter_mut().zip(AIBO_JOINTS) {
        let i = m.name.iter().position(|x| x == n)?;
        *q = m.position.get(i)?.to_degrees();
    }
    Some(pose)
}

/// One tick of the Aibo's commands, in the order that keeps each of them: motors first
/// (switching them on holds the joints where they are), then the gait (a stop holds the pose
/// the joints are in), then the pose. A client stops a timed walk with a zero twist and may
/// send a pose at once after (`dogWaitUntilGaitDone 45 dogHeadPanTo dogSendMotorState`); when
/// both arrive in one tick the pose must land after the stop, or the stop throws it away and
/// `dogComeToStop` waits for a head that never turns.
fn obey_gait(
    g: &dyn Gait,
    motors: Option<bool>,
    twist: Option<&TwistMsg>,
    pose: Option<AiboPose>,
    name: &str,
    log: &mut Vec<String>,
) {
    if let Some(on) = motors {
        note(log, name, g.set_motors(on), "motors");
    }
    if let Some(m) = twist {
        // The Aibo walks or turns at its own speed until told to stop.
        let r = if m.linear.x != 0.0 {
            g.walk(m.linear.x.signum(), 3600.0)
        } else if m.angular.z != 0.0 {
            g.turn(m.angular.z.signum(), 3600.0)
        } else if g.gait_active().unwrap_or(false) {
            g.stop()
        } else {
            Ok(())
        };
        note(log, name, r, "cmd_vel");
    }
    if let Some(q) = pose {
        note(log, name, g.send_joints(&q), "joint_command");
    }
}

impl Served {
    fn new(node: &RosNode, cfg: &RobotConfig, handles: RobotHandles) -> RosResult<Served> {
        let topics = cfg.config.ros2.clone().unwrap_or_default().topics.unwrap_or_default();
        let topic = |key: &str| {
            topics.get(key).cloned().ok_or_else(|| format!("config `{}` has no [ros2.topics] {key}", cfg.name()))
        };
        let baxter = cfg.kind == Kind::Baxter;
        let drone = matches!(cfg.kind, Kind::Pidrone | Kind::Ardrone);
        let part_kind = if cfg.kind == Kind::Pr2 { cfg.part } else { None };
        let pr2_base = part_kind == Some(Pr2Part::Base);
        let aibo = cfg.kind == Kind::Aibo;
        let pr2_arm = matches!(part_kind, Some(Pr2Part::LeftArm | Pr2Part::RightArm));
        let has = |c| cfg.has(c);
        let g = cfg.config.gripper.clone().unwrap_or_default();
        let gripper_scale =
            if g.native_unit.as_deref() == Some("metres") { 100.0 / g.max_opening_m.unwrap_or(0.086) } else { 1.0 };
        // The topic of `key` when this config has it.
        let topic_if = |on: bool, key: &str| -> RosResult<Option<String>> {
            if on {
                topic(key).map(Some)
            } else {
                Ok(None)
            }
        };
        let part = handles.sim.as_ref().map(|s| s.index()).ok_or("a simulated config has no sim part")?;
        let range = match (&handles.range, has(Capability::Range)) {
            (Some(_), true) => {
                let r = cfg.config.range.clone().unwrap_or_default();
                let (lo, hi) = (r.min_range.unwrap_or(0.0) as f32, r.max_range.unwrap_or(f64::INFINITY) as f32);
                Some((node.publisher(&topic("range")?, 1)?, lo, hi))
            }
            _ => None,
        };
        Ok(Served {
            part,
            frame: if baxter { "base" } else { "odom" },
            pose: topic_if(baxter || drone, if baxter { "endpoint_pose" } else { "pose" })?
                .map(|t| node.publisher(&t, 1))
                .transpose()?,
            odom: topic_if(pr2_base, "odom")?.map(|t| node.publisher(&t, 1)).transpose()?,
            cmd_vel: topic_if(pr2_base || aibo, "cmd_vel")?.map(|t| node.subscription(&t, true)).transpose()?,
            torso_command: topic_if(part_kind == Some(Pr2Part::Torso), "torso_command")?
                .map(|t| node.subscription(&t, true))
                .transpose()?,
            gripper_scale,
            part_kind,
            motors: topic_if(aibo, "motors")?.map(|t| node.subscription(&t, true)).transpose()?,
            aibo_ranges: if aibo {
                let mut v = vec![];
                for (sensor, key) in AIBO_RANGE_KEYS {
                    v.push((sensor, node.publisher(&topic(key)?, 1)?));
                }
                v
            } else {
                vec![]
            },
            imu: topic_if(aibo, "imu")?.map(|t| node.publisher(&t, 1)).transpose()?,
            joint_states: topic_if(baxter || aibo || (cfg.kind == Kind::Pr2 && !pr2_base), "joint_states")?
                .map(|t| node.publisher(&t, 8))
                .transpose()?,
            gripper_state: topic_if(has(Capability::Gripper), "gripper_state")?
                .map(|t| node.publisher(&t, 1))
                .transpose()?,
            range,
            camera: topic_if(has(Capability::Camera), "camera")?.map(|t| node.publisher(&t, 2)).transpose()?,
            flight_state: topic_if(drone, "state")?.map(|t| node.publisher(&t, 1)).transpose()?,
            target_pose: topic_if(baxter || pr2_arm || cfg.kind == Kind::Pidrone, "target_pose")?
                .map(|t| node.subscription(&t, true))
                .transpose()?,
            target_plain: topic_if(cfg.kind == Kind::Ardrone, "target_pose")?
                .map(|t| node.subscription(&t, true))
                .transpose()?,
            joint_command: topic_if(has(Capability::Arm) || aibo, "joint_command")?
                .map(|t| node.subscription(&t, true))
                .transpose()?,
            speed_ratio: topic_if(baxter, "speed_ratio")?.map(|t| node.subscription(&t, true)).transpose()?,
            gripper_command: topic_if(has(Capability::Gripper), "gripper_command")?
                .map(|t| node.subscription(&t, true))
                .transpose()?,
            gripper_force: topic_if(baxter && has(Capability::Gripper), "gripper_force")?
                .map(|t| node.subscription(&t, true))
                .transpose()?,
            head_command: topic_if(has(Capability::Head), "head_command")?
                .map(|t| node.subscription(&t, true))
                .transpose()?,
            head_nod: topic_if(baxter && has(Capability::Head), "head_nod")?
                .map(|t| node.subscription(&t, true))
                .transpose()?,
            mode: topic_if(cfg.kind == Kind::Pidrone, "mode")?.map(|t| node.subscription(&t, true)).transpose()?,
            pulses: {
                let mut v = vec![];
                for &k in pulse_keys(cfg.kind) {
                    v.push((k, node.subscription(&topic(k)?, true)?));
                }
                v
            },
            handles,
            last_gripper: None,
        })
    }

    /// Applies the commands that arrived since the last tick (through the sim's limiters).
    fn obey(&mut self) -> Vec<String> {
        let mut log = vec![];
        let name = self.handles.name().to_string();
        let h = &self.handles;
        let mut targets: Vec<Result<crate::capability::Pose, String>> = vec![];
        if let Some(sub) = &self.target_pose {
            let (m, bad) = super::drain(sub, "target_pose");
            log.extend(bad);
            targets.extend(m.into_iter().map(|p| p.pose.to_isometry()));
        }
        if let Some(sub) = &self.target_plain {
            let (m, bad) = super::drain(sub, "target_pose");
            log.extend(bad);
            targets.extend(m.into_iter().map(|p| p.to_isometry()));
        }
        let mut joints = self.joint_command.as_ref().map(|s| super::drain(s, "joint_command"));
        if let Some(g) = &h.gait {
            let motors = self.motors.as_ref().and_then(|sub| super::drain(sub, "motors").0.last().map(|m| m.data));
            let pose = joints.take().and_then(|(msgs, bad)| {
                log.extend(bad);
                let pose = aibo_pose_of(msgs.last()?);
                if pose.is_none() {
                    log.push(format!("`{name}` joint_command: the 18 Aibo joints are needed"));
                }
                pose
            });
            let twist = self.cmd_vel.as_ref().and_then(|sub| super::drain(sub, "cmd_vel").0.pop());
            obey_gait(g.as_ref(), motors, twist.as_ref(), pose, &name, &mut log);
        }
        if let (Some(ee), Some(Ok(t))) = (&h.end_effector, targets.into_iter().last()) {
            let in_joints = h.arm.as_ref().and_then(|a| a.control_mode().ok()) == Some(ControlMode::Joints);
            if !in_joints {
                note(&mut log, &name, ee.set_target(t), "target_pose");
            }
        }
        if let (Some(arm), Some((msgs, bad))) = (&h.arm, joints) {
            log.extend(bad);
            if let Some(m) = msgs.last() {
                let names = arm.joint_names();
                let q: Option<Vec<f64>> = names
                    .iter()
                    .map(|n| m.name.iter().position(|x| x == n).and_then(|i| m.position.get(i).copied()))
                    .collect();
                match q {
                    Some(q) => {
                        if arm.control_mode().ok() != Some(ControlMode::Joints) {
                            note(&mut log, &name, arm.set_control_mode(ControlMode::Joints), "joint_command");
                        }
                        note(&mut log, &name, arm.set_joint_target(&q), "joint_command");
                    }
                    None => log.push(format!("`{name}` joint_command: joints missing (need {})", names.join(", "))),
                }
            }
        }
        if let (Some(ee), Some(sub)) = (&h.end_effector, &self.speed_ratio) {
            if let Some(m) = super::drain(sub, "speed_ratio").0.last() {
                note(&mut log, &name, ee.set_speed_ratio(m.data), "speed_ratio");
            }
        }
        if let (Some(g), Some(sub)) = (&h.gripper, &self.gripper_command) {
            if let Some(m) = super::drain(sub, "gripper_command").0.last() {
                note(&mut log, &name, g.command(m.data * self.gripper_scale), "gripper_command");
            }
        }
        if let (Some(g), Some(sub)) = (&h.gripper, &self.gripper_force) {
            if let Some(m) = super::drain(sub, "gripper_force").0.last() {
                note(&mut log, &name, g.set_moving_force(m.data), "gripper_force");
            }
        }
        if let (Some(head), Some(sub)) = (&h.head, &self.head_command) {
            if let Some(m) = super::drain(sub, "head_command").0.last() {
                let joint = |n: &str| m.name.iter().position(|x| x == n).and_then(|i| m.position.get(i).copied());
                let pan = joint("head_pan").or_else(|| joint(PR2_HEAD_JOINTS[0]));
                let tilt = joint(PR2_HEAD_JOINTS[1]).unwrap_or(0.0);
                let speed = m.velocity.first().copied().filter(|v| *v > 0.0).unwrap_or(1.0);
                if let Some(pan) = pan {
                    note(&mut log, &name, head.set_target(pan, tilt, speed), "head_command");
                }
            }
        }
        if let (Some(head), Some(sub)) = (&h.head, &self.head_nod) {
            if super::drain(sub, "head_nod").0.iter().any(|b| b.data) {
                note(&mut log, &name, head.nod(), "head_nod");
            }
        }
        if let (Some(b), Some(sub)) = (&h.base, &self.cmd_vel) {
            if let Some(m) = super::drain(sub, "cmd_vel").0.last() {
                let t = Twist { vx: m.linear.x, vy: m.linear.y, wz: m.angular.z };
                let r = if t == Twist::default() { b.stop() } else { b.send_twist(t) };
                note(&mut log, &name, r, "cmd_vel");
            }
        }
        if let (Some(t), Some(sub)) = (&h.torso, &self.torso_command) {
            if let Some(m) = super::drain(sub, "torso_command").0.last() {
                match m.name.iter().position(|n| n == PR2_TORSO_JOINT).and_then(|i| m.position.get(i)) {
                    Some(lift) => note(&mut log, &name, t.set_target(*lift), "torso_command"),
                    None => log.push(format!("`{name}` torso_command: no {PR2_TORSO_JOINT}")),
                }
            }
        }
        if let (Some(f), Some(sub)) = (&h.flight, &self.mode) {
            for m in super::drain(sub, "mode").0 {
                let r = match m.data.as_str() {
                    "ARMED" => f.arm(),
                    "DISARMED" => f.disarm(),
                    "TAKEOFF" => f.takeoff(),
                    "LAND" => f.land(),
                    other => {
                        log.push(format!("`{name}` mode: unknown mode `{other}`"));
                        Ok(())
                    }
                };
                note(&mut log, &name, r, "mode");
            }
        }
        if let Some(f) = &h.flight {
            for (key, sub) in &self.pulses {
                if super::drain(sub, key).0.is_empty() {
                    continue;
                }
                let r = match *key {
                    "takeoff" => f.takeoff(),
                    "land" => f.land(),
                    "reset" => f.reset(),
                    "reset_transform" => f.reset_transform(),
                    _ => f.toggle_transform().map(|_| ()),
                };
                note(&mut log, &name, r, key);
            }
        }
        log
    }

    /// Publishes the robot's state at sim time `now`.
    fn publish(&mut self, now: f64, node: &RosNode) {
        let h = &self.handles;
        let header = |frame: &str| Header { stamp: Time::from_seconds(now), frame_id: frame.to_string() };
        if let (Some(ee), Some(publisher)) = (&h.end_effector, &self.pose) {
            if let Ok(p) = ee.true_pose() {
                let pose = PoseMsg::from_isometry(&p.value);
                let _ = publisher.publish(PoseStamped { header: header(self.frame), pose });
            }
        }
        if let (Some(ee), Some(publisher)) = (&h.end_effector, &self.odom) {
            if let Ok(p) = ee.true_pose() {
                let _ = publisher.publish(Odometry {
                    header: header("odom"),
                    child_frame_id: "base_footprint".into(),
                    pose: PoseWithCovariance { pose: PoseMsg::from_isometry(&p.value), ..Default::default() },
                    twist: Default::default(),
                });
            }
        }
        if let Some(p) = &self.joint_states {
            let mut name = vec![];
            let mut position = vec![];
            if let Some(Ok(j)) = h.arm.as_ref().map(|a| a.joint_state()) {
                name.extend(j.value.names.clone());
                position.extend(j.value.positions.clone());
            }
            if let Some(Ok(head)) = h.head.as_ref().map(|h| h.state()) {
                if self.part_kind == Some(Pr2Part::Head) {
                    name.extend(PR2_HEAD_JOINTS.iter().map(|s| s.to_string()));
                    position.extend([head.pan, head.tilt]);
                } else {
                    name.push("head_pan".into());
                    position.push(head.pan);
                }
            }
            if let Some(Ok((_, at))) = h.torso.as_ref().map(|t| t.state()) {
                name.push(PR2_TORSO_JOINT.into());
                position.push(at);
            }
            if let Some(Ok((_, q))) = h.gait.as_ref().map(|g| g.joint_state()) {
                name.extend(AIBO_JOINTS.iter().map(|s| s.to_string()));
                position.extend(q.iter().map(|d| d.to_radians()));
            }
            if !name.is_empty() {
                let _ = p.publish(JointMsg { header: header(""), name, position, velocity: vec![], effort: vec![] });
            }
        }
        if let (Some(p), Some(g)) = (&self.gripper_state, &h.gripper) {
            if let Ok(s) = g.state() {
                let pos = s.value.position / self.gripper_scale;
                // Percent per second while the fingers move (never exactly 0 then: the client
                // reads "moving" from it).
                let velocity = if s.value.moving {
                    let v = self.last_gripper.map_or(0.0, |last| (pos - last) / crate::sim::DT);
                    if v == 0.0 {
                        1e-6
                    } else {
                        v
                    }
                } else {
                    0.0
                };
                self.last_gripper = Some(pos);
                let _ = p.publish(JointMsg {
                    header: header(""),
                    name: vec!["gripper".into()],
                    position: vec![pos],
                    velocity: vec![velocity],
                    effort: vec![],
                });
            }
        }
        if let (Some((p, lo, hi)), Some(r)) = (&self.range, &h.range) {
            if let Ok(s) = r.reading() {
                let range = s.value.range.map_or(f32::INFINITY, |v| v as f32);
                let _ = p.publish(RangeMsg {
                    header: header(""),
                    radiation_type: RangeMsg::INFRARED,
                    field_of_view: 0.01,
                    min_range: *lo,
                    max_range: *hi,
                    range,
                    variance: 0.0,
                });
            }
        }
        if let Some(g) = &h.gait {
            for (sensor, p) in &self.aibo_ranges {
                if let Ok(d) = g.distance(*sensor) {
                    let (lo, hi) = crate::sim::IR_LIMITS[*sensor as usize];
                    let _ = p.publish(RangeMsg {
                        header: header(""),
                        radiation_type: RangeMsg::INFRARED,
                        field_of_view: 0.05,
                        min_range: lo as f32,
                        max_range: hi as f32,
                        range: d as f32,
                        variance: 0.0,
                    });
                }
            }
            if let (Some(p), Ok(a)) = (&self.imu, g.accelerometer()) {
                let mut imu = Imu { header: header("aibo"), ..Default::default() };
                imu.linear_acceleration.x = a[0];
                imu.linear_acceleration.y = a[1];
                imu.linear_acceleration.z = a[2];
                let _ = p.publish(imu);
            }
        }
        if let (Some(p), Some(f)) = (&self.flight_state, &h.flight) {
            if let Ok(s) = f.flight_state() {
                let _ = p.publish(StringMsg { data: s.name().into() });
            }
        }
        if let (Some(p), Some(cam)) = (&self.camera, &h.camera) {
            // Frames are rendered only while someone listens (§7.6).
            let listening = node.subscribers(p) > 0;
            let _ = cam.set_subscribed(listening);
            if listening {
                for f in cam.take_frames().unwrap_or_default() {
                    let _ = p.publish(Image {
                        header: header(&f.camera),
                        height: f.height,
                        width: f.width,
                        encoding: "bgr8".into(),
                        is_bigendian: 0,
                        step: 3 * f.width,
                        data: f.bgr.clone(),
                    });
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{load_configs, resolve_robot, Backend};
    use crate::words::scene_for;

    /// The simulated Aibo's gait, as `back sim` builds it, with its motors on.
    fn sim_gait() -> (Arc<Mutex<SimWorld>>, Arc<dyn Gait>) {
        let sources = resolve_robot("aibo").expect("the shipped aibo config");
        let configs = load_configs(&sources, Some(Backend::Sim), None).expect("a valid config");
        let scene = scene_for(&configs, None).expect("the aibo's scene");
        let (world, handles) = crate::sim::build(&configs, scene, SimClock::new(), EStop::new());
        let gait = handles[0].gait.clone().expect("the aibo has a gait");
        gait.set_motors(true).expect("motors on");
        (world, gait)
    }

    #[test]
    fn a_pose_that_arrives_in_the_tick_of_a_stop_lands_after_the_stop() {
        let (world, g) = sim_gait();
        let step = |n: usize| (0..n).for_each(|_| world.lock().expect("the world").step());
        g.send_joints(&crate::aibo::STAND).expect("stand up");
        step(400);
        g.walk(1.0, 3600.0).expect("walk");
        step(20);
        let mut pose = g.joint_state().expect("joints").1;
        let head_pan = AIBO_JOINTS.iter().position(|n| *n == "HeadPan").expect("a head pan joint");
        pose[head_pan] = 45.0;
        let mut log = vec![];
        obey_gait(g.as_ref(), None, Some(&TwistMsg::default()), Some(pose), "aibo", &mut log);
        assert!(log.is_empty(), "{log:?}");
        assert!(!g.gait_active().expect("gait state"), "the zero twist stopped the walk");
        assert_eq!(g.commanded().expect("commanded")[head_pan], 45.0, "the pose is not thrown away by the stop");
    }
}
