//! The capability traits of a `Ros2Part`: each answers from the link's state and queues its
//! commands for the next pump.

use super::*;

/// How long an unanswered gripper command keeps the fingers "moving" (robot latency).
const GRIPPER_ANSWER: std::time::Duration = std::time::Duration::from_secs(2);

impl Ros2Part {
    fn with<R>(&self, f: impl FnOnce(&mut LinkState) -> Result<R, RobotError>) -> Result<R, RobotError> {
        let mut s = lock(&self.state)?;
        f(&mut s)
    }

    fn no(&self, what: &str) -> RobotError {
        RobotError::Connection(format!("the ROS 2 backend has no {what} for this config"))
    }
}

impl EndEffector for Ros2Part {
    fn dof(&self) -> Dof {
        self.with(|s| Ok(s.dof)).unwrap_or(Dof::Full)
    }
    fn target(&self) -> Result<Pose, RobotError> {
        self.with(|s| Ok(s.target))
    }
    fn set_target(&self, pose: Pose) -> Result<(), RobotError> {
        self.with(|s| {
            let truth = s.truth()?;
            if s.mode == ControlMode::Joints {
                if let Some(chain) = &s.chain {
                    let seed = s.joints.as_ref().map(|j| j.value.positions.clone());
                    if let Ok(Some(sol)) =
                        solve_from_seeds(chain, &pose, seed.as_deref(), &s.neutral, &IkParams::default())
                    {
                        s.joint_target = sol.joints;
                    }
                }
            }
            s.target = pose;
            s.tracker.set_moving(&truth.value, truth.stamp);
            Ok(())
        })
    }
    fn true_pose(&self) -> Result<Stamped<Pose>, RobotError> {
        self.with(|s| s.truth())
    }
    fn movement_state(&self) -> Result<MovementState, RobotError> {
        self.with(|s| {
            s.heartbeat_fresh()?;
            Ok(s.tracker.state())
        })
    }
    fn set_moving(&self) -> Result<(), RobotError> {
        self.with(|s| {
            let t = s.truth()?;
            s.tracker.set_moving(&t.value, t.stamp);
            Ok(())
        })
    }
    fn arm_tug(&self) -> Result<(), RobotError> {
        self.with(|s| {
            let t = s.truth()?;
            s.tracker.arm(&t.value, t.stamp);
            Ok(())
        })
    }
    fn thresholds(&self) -> Result<MovementThresholds, RobotError> {
        self.with(|s| Ok(s.tracker.thresholds))
    }
    fn set_thresholds(&self, t: MovementThresholds) -> Result<(), RobotError> {
        self.with(|s| {
            s.tracker.thresholds = t;
            Ok(())
        })
    }
    fn speed_ratio(&self) -> Result<f64, RobotError> {
        self.with(|s| Ok(s.speed.ratio))
    }
    fn set_speed_ratio(&self, ratio: f64) -> Result<(), RobotError> {
        self.with(|s| {
            s.speed.ratio = ratio;
            s.outbox.push(Command::SpeedRatio(ratio));
            Ok(())
        })
    }
    fn zero_g(&self) -> Result<bool, RobotError> {
        self.with(|s| Ok(s.zero_g))
    }
    fn set_zero_g(&self, on: bool) -> Result<(), RobotError> {
        self.with(|s| {
            s.zero_g = on;
            if on {
                s.hold();
            }
            Ok(())
        })
    }
    fn commands_enabled(&self) -> Result<bool, RobotError> {
        self.with(|s| Ok(s.commands))
    }
    fn set_commands_enabled(&self, on: bool) -> Result<(), RobotError> {
        self.with(|s| {
            s.commands = on;
            // `publishCommandsOn` sends the current target (the setpoint streams to it) and the
            // speed ratio, which may have changed while commands were off.
            s.last_command = f64::NEG_INFINITY;
            if on {
                let ratio = s.speed.ratio;
                s.outbox.push(Command::SpeedRatio(ratio));
            }
            Ok(())
        })
    }
    fn hold(&self) -> Result<(), RobotError> {
        self.with(|s| {
            s.hold();
            Ok(())
        })
    }
}

impl Arm for Ros2Part {
    fn joint_names(&self) -> Vec<String> {
        self.with(|s| {
            Ok(s.chain.as_ref().map(|c| c.joint_names().iter().map(|n| n.to_string()).collect()).unwrap_or_default())
        })
        .unwrap_or_default()
    }
    fn joint_limits(&self) -> Vec<(f64, f64)> {
        self.with(|s| Ok(s.chain.as_ref().map(Chain::limits).unwrap_or_default())).unwrap_or_default()
    }
    fn joint_target(&self) -> Result<Vec<f64>, RobotError> {
        self.with(|s| Ok(s.joint_target.clone()))
    }
    fn joint_state(&self) -> Result<Stamped<JointState>, RobotError> {
        self.with(|s| {
            s.heartbeat_fresh()?;
            s.joints.clone().ok_or_else(|| s.no_state())
        })
    }
    fn set_joint_target(&self, joints: &[f64]) -> Result<(), RobotError> {
        self.with(|s| {
            let truth = s.truth()?;
            s.joint_target = joints.to_vec();
            if let Some(chain) = &s.chain {
                // In Joints mode the Cartesian target follows FK of the joint target (§4.1).
                if let Ok(p) = chain.forward(joints) {
                    s.target = p;
                }
            }
            s.tracker.set_moving(&truth.value, truth.stamp);
            Ok(())
        })
    }
    fn control_mode(&self) -> Result<ControlMode, RobotError> {
        self.with(|s| Ok(s.mode))
    }
    fn set_control_mode(&self, mode: ControlMode) -> Result<(), RobotError> {
        self.with(|s| {
            s.mode = mode;
            if mode == ControlMode::Pose {
                s.hold();
            }
            Ok(())
        })
    }
    fn solve_ik(&self, pose: &Pose) -> Result<Option<Vec<f64>>, RobotError> {
        self.with(|s| {
            let Some(chain) = &s.chain else { return Ok(None) };
            let seed = s.joints.as_ref().map(|j| j.value.positions.clone());
            Ok(solve_from_seeds(chain, pose, seed.as_deref(), &s.neutral, &IkParams::default())
                .ok()
                .flatten()
                .map(|sol| sol.joints))
        })
    }
    fn forward(&self, joints: &[f64]) -> Result<Pose, RobotError> {
        self.with(|s| {
            let chain = s.chain.as_ref().ok_or_else(|| self.no("joint model"))?;
            chain.forward(joints).map_err(|e| RobotError::Config(format!("{e:?}")))
        })
    }
}

impl Gripper for Ros2Part {
    fn command(&self, percent: f64) -> Result<(), RobotError> {
        self.with(|s| {
            s.gripper_last_command = Some(percent);
            let native = percent / s.gripper_scale;
            s.gripper_pending = Some((native, Instant::now()));
            s.outbox.push(Command::Gripper(native));
            Ok(())
        })
    }
    fn set_moving_force(&self, percent: f64) -> Result<(), RobotError> {
        self.with(|s| {
            s.outbox.push(Command::GripperForce(percent));
            Ok(())
        })
    }
    /// §8.4: gripping is derived: the last command closed, not moving, above 2 % open.
    fn state(&self) -> Result<Stamped<GripperState>, RobotError> {
        self.with(|s| {
            let at = s.gripper.map(|g| g.0);
            s.fresh("gripper_state", at)?;
            let (_, stamp, native, velocity) = s.gripper.ok_or_else(|| s.no_state())?;
            let position = native * s.gripper_scale;
            let answered = s.gripper_pending.is_none_or(|(_, at)| at.elapsed() >= GRIPPER_ANSWER);
            let moving = velocity.abs() > 1e-9 || !answered;
            let closed = s.gripper_last_command.is_some_and(|c| c < 50.0);
            Ok(Stamped {
                stamp,
                value: GripperState { position, moving, gripping: closed && !moving && position > 2.0 },
            })
        })
    }
}

impl RangeSensor for Ros2Part {
    fn reading(&self) -> Result<Stamped<RangeReading>, RobotError> {
        self.with(|s| {
            s.fresh("range", s.range.map(|r| r.0))?;
            let (_, stamp, value) = s.range.ok_or_else(|| s.no_state())?;
            Ok(Stamped { stamp, value })
        })
    }
    fn out_of_range_value(&self) -> f64 {
        self.with(|s| Ok(s.out_of_range_value)).unwrap_or(65.535)
    }
}

impl Head for Ros2Part {
    fn pan_limits(&self) -> (f64, f64) {
        self.with(|s| Ok(s.head_limits.0)).unwrap_or((0.0, 0.0))
    }
    fn tilt_limits(&self) -> Option<(f64, f64)> {
        self.with(|s| Ok(s.head_limits.1)).ok().flatten()
    }
    fn pivot(&self) -> Result<[f64; 3], RobotError> {
        self.with(|s| {
            Ok(match s.head_limits.1 {
                Some(_) => crate::pr2::head_pan_axis(
                    s.joint_map.get(PR2_TORSO_JOINT).copied().unwrap_or(crate::pr2::START_LIFT),
                ),
                None => crate::baxter::HEAD_PAN_AXIS,
            })
        })
    }
    fn set_target(&self, pan: f64, tilt: f64, speed: f64) -> Result<(), RobotError> {
        self.with(|s| {
            s.heartbeat_fresh()?;
            s.head_target = pan;
            s.head_tilt_target = tilt;
            let tilt = s.head_limits.1.map(|_| tilt);
            s.outbox.push(Command::Head { pan, tilt, speed });
            Ok(())
        })
    }
    fn state(&self) -> Result<HeadState, RobotError> {
        self.with(|s| {
            s.heartbeat_fresh()?;
            let pan = s.head_pan.ok_or_else(|| s.no_state())?;
            let nodding = s.nod_until.is_some_and(|t| Instant::now() < t);
            Ok(HeadState {
                pan,
                tilt: s.head_tilt.unwrap_or(0.0),
                target_pan: s.head_target,
                target_tilt: s.head_tilt_target,
                nodding,
            })
        })
    }
    fn nod(&self) -> Result<(), RobotError> {
        self.with(|s| {
            s.nod_until = Some(Instant::now() + std::time::Duration::from_secs(1));
            s.outbox.push(Command::Nod);
            Ok(())
        })
    }
    fn hold(&self) -> Result<(), RobotError> {
        self.with(|s| {
            if let Some(p) = s.head_pan {
                s.head_target = p;
                s.head_tilt_target = s.head_tilt.unwrap_or(0.0);
                let tilt = s.head_limits.1.map(|_| s.head_tilt_target);
                s.outbox.push(Command::Head { pan: p, tilt, speed: 1.0 });
            }
            Ok(())
        })
    }
}

impl MobileBase for Ros2Part {
    fn send_twist(&self, twist: Twist) -> Result<(), RobotError> {
        self.with(|s| {
            s.heartbeat_fresh()?;
            let now = s.last_pump.unwrap_or(0.0);
            s.twist = Some((twist, now + s.twist_timeout));
            s.outbox.push(Command::Twist(twist));
            Ok(())
        })
    }
    fn stop(&self) -> Result<(), RobotError> {
        self.with(|s| {
            s.twist = None;
            s.hold();
            s.outbox.push(Command::Twist(Twist::default()));
            Ok(())
        })
    }
    fn twist_limits(&self) -> (f64, f64) {
        self.with(|s| Ok(s.max_twist)).unwrap_or((0.0, 0.0))
    }
}

impl Torso for Ros2Part {
    fn limits(&self) -> (f64, f64) {
        self.with(|s| Ok(s.torso_limits)).unwrap_or((0.0, 0.0))
    }
    fn set_target(&self, lift: f64) -> Result<(), RobotError> {
        self.with(|s| {
            s.heartbeat_fresh()?;
            s.torso_target = Some(lift);
            s.outbox.push(Command::Torso(lift));
            Ok(())
        })
    }
    /// (target, position).
    fn state(&self) -> Result<(f64, f64), RobotError> {
        self.with(|s| {
            s.heartbeat_fresh()?;
            let at = s.joint_map.get(PR2_TORSO_JOINT).copied().ok_or_else(|| s.no_state())?;
            Ok((s.torso_target.unwrap_or(at), at))
        })
    }
    fn hold(&self) -> Result<(), RobotError> {
        self.with(|s| {
            if let Some(at) = s.joint_map.get(PR2_TORSO_JOINT).copied() {
                s.torso_target = Some(at);
                s.outbox.push(Command::Torso(at));
            }
            Ok(())
        })
    }
}

impl Flight for Ros2Part {
    fn arm(&self) -> Result<(), RobotError> {
        self.flight_command(Command::Mode("ARMED"), None, FlightState::Armed)
    }
    fn disarm(&self) -> Result<(), RobotError> {
        self.flight_command(Command::Mode("DISARMED"), None, FlightState::Disarmed)
    }
    fn takeoff(&self) -> Result<(), RobotError> {
        self.flight_command(Command::Mode("TAKEOFF"), Some("takeoff"), FlightState::TakingOff)
    }
    fn land(&self) -> Result<(), RobotError> {
        self.flight_command(Command::Mode("LAND"), Some("land"), FlightState::Landing)
    }
    fn reset(&self) -> Result<(), RobotError> {
        self.flight_command(Command::Mode("DISARMED"), Some("reset"), FlightState::Disarmed)
    }
    fn flight_state(&self) -> Result<FlightState, RobotError> {
        self.with(|s| {
            s.fresh("state", s.flight.map(|f| f.0))?;
            s.flight.map(|f| f.1).ok_or_else(|| s.no_state())
        })
    }
    fn reset_transform(&self) -> Result<(), RobotError> {
        self.with(|s| {
            s.outbox.push(Command::Pulse("reset_transform"));
            Ok(())
        })
    }
    fn toggle_transform(&self) -> Result<bool, RobotError> {
        self.with(|s| {
            s.transform_on = !s.transform_on;
            s.outbox.push(Command::Pulse("toggle_transform"));
            Ok(s.transform_on)
        })
    }
    fn position_hold(&self) -> Result<bool, RobotError> {
        self.with(|s| Ok(s.transform_on))
    }
}

impl Ros2Part {
    /// pidrone sends a mode string, ardrone an Empty on its own topic. The state is `next`
    /// until the robot says otherwise.
    fn flight_command(
        &self,
        mode: Command,
        ardrone: Option<&'static str>,
        next: FlightState,
    ) -> Result<(), RobotError> {
        let kind = self.kind;
        self.with(|s| {
            s.heartbeat_fresh()?;
            match (kind, ardrone) {
                (Kind::Ardrone, Some(key)) => s.outbox.push(Command::Pulse(key)),
                (Kind::Ardrone, None) => return Ok(()),
                _ => s.outbox.push(mode),
            }
            if let Some((at, before)) = s.flight {
                if before != next {
                    // Every state left behind in the last moment is an echo (`armMotors takeoff`
                    // leaves DISARMED and ARMED behind at once).
                    s.flight_left.push((before, Instant::now()));
                    s.flight = Some((at, next));
                }
            }
            Ok(())
        })
    }
}

impl Ros2Part {
    fn aibo<R>(
        &self,
        f: impl FnOnce(&mut AiboState, &mut Vec<Command>) -> Result<R, RobotError>,
    ) -> Result<R, RobotError> {
        self.with(|s| {
            let mut outbox = std::mem::take(&mut s.outbox);
            let r = match s.aibo.as_mut() {
                Some(a) => f(a, &mut outbox),
                None => Err(self.no("Aibo")),
            };
            s.outbox = outbox;
            r
        })
    }
}

/// The Aibo over ROS 2: joints and motors on their topics, walking and turning as twists on
/// `cmd_vel` (±1/12 m/s, ±2π/10 rad/s) that the backend zeroes when the time is up.
impl Gait for Ros2Part {
    fn send_joints(&self, pose: &AiboPose) -> Result<(), RobotError> {
        self.with(|s| s.heartbeat_fresh())?;
        self.aibo(|a, out| {
            a.sent = *pose;
            out.push(Command::AiboJoints(*pose));
            Ok(())
        })
    }
    fn joint_state(&self) -> Result<(f64, AiboPose), RobotError> {
        self.with(|s| s.heartbeat_fresh())?;
        self.aibo(|a, _| a.joints.ok_or_else(|| RobotError::Connection("no Aibo joint state yet".into())))
    }
    fn commanded(&self) -> Result<AiboPose, RobotError> {
        self.aibo(|a, _| Ok(a.sent))
    }
    fn motors(&self) -> Result<bool, RobotError> {
        self.aibo(|a, _| Ok(a.motors))
    }
    fn set_motors(&self, on: bool) -> Result<(), RobotError> {
        self.aibo(|a, out| {
            a.motors = on;
            if !on && a.gait.take().is_some() {
                out.push(Command::Twist(Twist::default()));
            }
            // Motors on hold the pose the joints are in.
            if let Some((_, q)) = a.joints {
                a.sent = q;
            }
            out.push(Command::Motors(on));
            Ok(())
        })
    }
    fn walk(&self, direction: f64, seconds: f64) -> Result<(), RobotError> {
        self.with(|s| s.heartbeat_fresh())?;
        let now = self.with(|s| Ok(s.last_pump.unwrap_or(0.0)))?;
        self.aibo(|a, out| {
            a.gait = Some((false, direction, now + seconds));
            out.push(Command::Twist(Twist { vx: direction * a.walk_speed, vy: 0.0, wz: 0.0 }));
            Ok(())
        })
    }
    fn turn(&self, direction: f64, seconds: f64) -> Result<(), RobotError> {
        self.with(|s| s.heartbeat_fresh())?;
        let now = self.with(|s| Ok(s.last_pump.unwrap_or(0.0)))?;
        self.aibo(|a, out| {
            a.gait = Some((true, direction, now + seconds));
            out.push(Command::Twist(Twist { vx: 0.0, vy: 0.0, wz: direction * a.turn_speed }));
            Ok(())
        })
    }
    fn stop(&self) -> Result<(), RobotError> {
        self.aibo(|a, out| {
            a.gait = None;
            out.push(Command::Twist(Twist::default()));
            if let Some((_, q)) = a.joints {
                a.sent = q;
                out.push(Command::AiboJoints(q));
            }
            Ok(())
        })
    }
    fn gait_active(&self) -> Result<bool, RobotError> {
        self.aibo(|a, _| Ok(a.gait.is_some()))
    }
    fn body_pose(&self) -> Result<Pose, RobotError> {
        self.aibo(|a, _| {
            let h = a.joints.map_or(0.0, |(_, q)| crate::aibo::posture_height(&q));
            Ok(Pose::from_parts(
                nalgebra::Translation3::new(a.x, a.y, h),
                nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), a.yaw),
            ))
        })
    }
    fn distance(&self, sensor: AiboRange) -> Result<f64, RobotError> {
        let (config, limit) = self.with(|s| Ok((s.config.clone(), s.state_timeout)))?;
        let topic = match sensor {
            AiboRange::NearSnout => "near_snout",
            AiboRange::FarSnout => "far_snout",
            AiboRange::Chest => "chest",
        };
        self.aibo(|a, _| match a.ranges[sensor as usize] {
            Some((at, v)) if at.elapsed().as_secs_f64() <= limit => Ok(v),
            other => Err(RobotError::StaleState {
                config,
                topic: topic.into(),
                age: other.map_or(0.0, |(at, _)| at.elapsed().as_secs_f64()),
                limit,
            }),
        })
    }
    fn accelerometer(&self) -> Result<[f64; 3], RobotError> {
        self.aibo(|a, _| a.accel.ok_or_else(|| RobotError::Connection("no Aibo IMU sample yet".into())))
    }
}

/// Baxter's lights, LEDs, face screen and fan over ROS 2 (§8.4): each a command on its topic;
/// a shipped face is drawn for the screen.
impl crate::baxter::Display for Ros2Part {
    fn set_halo(&self, red: Option<f64>, green: Option<f64>) -> Result<(), RobotError> {
        self.with(|s| {
            if let Some(r) = red {
                s.display.red_halo = r;
            }
            if let Some(g) = green {
                s.display.green_halo = g;
            }
            s.outbox.push(Command::Halo { red, green });
            Ok(())
        })
    }
    fn set_sonar_leds(&self, bits: u16) -> Result<(), RobotError> {
        self.with(|s| {
            s.display.sonar_leds = bits;
            s.outbox.push(Command::SonarLeds(bits));
            Ok(())
        })
    }
    fn set_sonar_enabled(&self, on: bool) -> Result<(), RobotError> {
        self.with(|s| {
            s.display.sonar_enabled = on;
            s.outbox.push(Command::SonarEnabled(on));
            Ok(())
        })
    }
    fn show_face(&self, what: &str, image: Option<&crate::baxter::FaceImage>) -> Result<(), RobotError> {
        let img = image.cloned().unwrap_or_else(|| crate::baxter::shipped_face(what));
        self.with(|s| {
            s.display.face = what.to_string();
            s.outbox.push(Command::Face(Arc::new(img)));
            Ok(())
        })
    }
    fn set_fan(&self, mode: &str, level: Option<f64>) -> Result<(), RobotError> {
        self.with(|s| {
            s.display.fan = mode.to_string();
            if let Some(l) = level {
                s.display.fan_level = l;
            }
            let v = match mode {
                "off" => 0.0,
                "auto" => -1.0,
                _ => s.display.fan_level,
            };
            s.outbox.push(Command::Fan(v));
            Ok(())
        })
    }
    fn state(&self) -> Result<crate::sim::DisplayState, RobotError> {
        self.with(|s| Ok(s.display.clone()))
    }
}

impl Camera for Ros2Part {
    fn model(&self) -> CameraModel {
        self.with(|s| s.camera.as_ref().map(|c| c.model.clone()).ok_or_else(|| self.no("camera")))
            .unwrap_or_else(|_| CameraModel::none())
    }
    fn hand_offset(&self) -> Result<Pose, RobotError> {
        self.with(|s| s.camera.as_ref().map(|c| c.hand_offset).ok_or_else(|| self.no("camera")))
    }
    fn set_hand_offset(&self, offset: Pose) -> Result<(), RobotError> {
        self.with(|s| {
            let c = s.camera.as_mut().ok_or_else(|| self.no("camera"))?;
            c.hand_offset = offset;
            Ok(())
        })
    }
    fn set_subscribed(&self, on: bool) -> Result<(), RobotError> {
        self.with(|s| {
            let c = s.camera.as_mut().ok_or_else(|| self.no("camera"))?;
            c.subscribed = on;
            if !on {
                c.pending.clear();
            }
            Ok(())
        })
    }
    fn take_frames(&self) -> Result<Vec<Arc<Frame>>, RobotError> {
        self.with(|s| {
            let c = s.camera.as_mut().ok_or_else(|| self.no("camera"))?;
            Ok(c.pending.drain(..).collect())
        })
    }
    fn latest(&self) -> Result<Option<Stamped<Arc<Frame>>>, RobotError> {
        self.with(|s| {
            let c = s.camera.as_ref().ok_or_else(|| self.no("camera"))?;
            Ok(c.latest.clone().map(|f| Stamped { stamp: f.stamp, value: f }))
        })
    }
}
