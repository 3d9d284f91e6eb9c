//! Builds the simulated robots of a set of configs: one part per config in one `SimWorld`
//! (shared heads and frames per robot), and each config's `RobotHandles`, every capability
//! wrapped in its limiter (§5.1).

use super::aibo::AiboSim;
use super::drone::DroneSim;
use super::handles::SimPart;
use super::parts::{ArmKind, ArmSim, BaseSim, CameraSim, EeSim, GripperSim, HeadSim, RangeSim, TorsoSim};
use super::world::{PartModel, RobotId, SimWorld};
use crate::capability::{
    CameraModel, Capability, ControlMode, Dof, EStop, MovementThresholds, RobotHandles, SpeedLimits,
};
use crate::config::{Config, Kind, Pr2Part, RobotConfig};
use crate::kinematics::{isometry_from_pose, solve_from_seeds, IkParams};
use crate::Side;
use nalgebra::Isometry3;
use std::sync::{Arc, Mutex};

/// The movement thresholds of a config (§4.6).
pub fn thresholds(c: &Config) -> MovementThresholds {
    let d = MovementThresholds::default();
    let m = c.movement.clone().unwrap_or_default();
    MovementThresholds {
        armed: m.armed_threshold.unwrap_or(d.armed),
        moving: m.moving_threshold.unwrap_or(d.moving),
        hover: m.hover_threshold.unwrap_or(d.hover),
        moving_angle: m.moving_angle_threshold.unwrap_or(d.moving_angle),
        hover_angle: m.hover_angle_threshold.unwrap_or(d.hover_angle),
        stopped_window: m.stopped_window_s.unwrap_or(d.stopped_window),
    }
}

fn speed(c: &Config, linear: f64, angular: f64) -> SpeedLimits {
    let ee = c.end_effector.clone().unwrap_or_default();
    SpeedLimits {
        max_speed: ee.max_speed.unwrap_or(linear),
        max_angular_speed: ee.max_angular_speed.unwrap_or(angular),
        ratio: ee.speed_ratio.unwrap_or(0.5),
    }
}

/// The config's `home` pose (identity at the origin when it has none).
pub fn home(c: &Config) -> Isometry3<f64> {
    c.end_effector
        .as_ref()
        .and_then(|e| e.home)
        .and_then(|p| isometry_from_pose(&p))
        .unwrap_or_else(Isometry3::identity)
}

/// The `[camera]` of a config: its model and hand offset (every backend's camera).
pub fn camera_model(c: &Config) -> Option<(CameraModel, Isometry3<f64>)> {
    let k = c.camera.clone()?;
    let model = CameraModel {
        width: k.width.unwrap_or(640),
        height: k.height.unwrap_or(400),
        mu: k.mu.unwrap_or([0.0024, 0.00245]),
        kappa: k.kappa.unwrap_or([0.0, 0.0]),
        center: k.center.unwrap_or([320.0, 200.0]),
        crop: k.crop.unwrap_or([0.0, 0.0]),
        r: k.r.unwrap_or([[1.0, 0.0], [0.0, 1.0]]),
    };
    Some((model, k.hand_offset.and_then(|p| isometry_from_pose(&p)).unwrap_or_else(Isometry3::identity)))
}

fn camera(c: &Config, name: &str) -> Option<CameraSim> {
    let (model, hand_offset) = camera_model(c)?;
    Some(CameraSim {
        name: name.to_string(),
        model,
        hand_offset,
        rate_hz: c.camera.as_ref().and_then(|k| k.rate_hz).unwrap_or(30.0),
        subscribed: false,
        next_due: 0.0,
        pending: vec![],
        latest: None,
    })
}

fn range(c: &Config) -> Option<RangeSim> {
    let r = c.range.clone()?;
    Some(RangeSim {
        offset: r.offset.unwrap_or([0.0; 3]),
        min_range: r.min_range.unwrap_or(0.0),
        max_range: r.max_range.unwrap_or(f64::INFINITY),
        noise_sigma: r.noise_sigma.unwrap_or(0.0),
        reading: None,
        stamp: 0.0,
    })
}

fn gripper(c: &Config, opening: f64) -> Option<GripperSim> {
    let g = c.gripper.clone()?;
    Some(GripperSim::new(
        g.max_opening_m.unwrap_or(opening),
        g.finger_length_m.unwrap_or(0.0),
        g.stroke_time_s.unwrap_or(1.0),
    ))
}

/// An arm part at its home pose, with joints solved for it.
fn arm(cfg: &RobotConfig, kind: ArmKind, side: Side, lift: f64) -> ArmSim {
    let c = &cfg.config;
    let hand_to_ee = c.end_effector.as_ref().and_then(|e| e.hand_to_ee).unwrap_or(crate::baxter::DEFAULT_HAND_TO_EE);
    let (mut chain, neutral, joint_speeds, lin, ang, opening) = match kind {
        ArmKind::Baxter => (
            crate::baxter::ee_chain(side, hand_to_ee),
            crate::baxter::NEUTRAL.to_vec(),
            vec![1.5, 1.5, 1.5, 1.5, 4.0, 4.0, 4.0],
            0.5,
            1.5,
            0.07,
        ),
        ArmKind::Pr2 => {
            (crate::pr2::arm_chain(side, lift), crate::pr2::NEUTRAL.to_vec(), vec![2.0; 7], 0.4, 1.5, 0.086)
        }
    };
    // `[joints]` tightens the hardware limits.
    chain = chain.with_limits(c.joints.as_ref());
    let pose = home(c);
    let joints = solve_from_seeds(&chain, &pose, None, &neutral, &IkParams::default())
        .ok()
        .flatten()
        .map(|s| s.joints)
        .unwrap_or_else(|| neutral.clone());
    let zero_g = c.zero_g_at_start.unwrap_or(false);
    let cam_name = format!("{}_camera", cfg.name());
    ArmSim {
        ee: EeSim::new(pose, speed(c, lin, ang), thresholds(c), Dof::Full, zero_g),
        kind,
        chain,
        neutral,
        joint_target: joints.clone(),
        joints,
        joint_speeds,
        mode: ControlMode::Pose,
        lift,
        side,
        hand_to_ee,
        gripper: cfg.has(Capability::Gripper).then(|| gripper(c, opening)).flatten(),
        range: cfg.has(Capability::Range).then(|| range(c)).flatten(),
        camera: cfg.has(Capability::Camera).then(|| camera(c, &cam_name)).flatten(),
        ik_failures: 0,
        target_solution: None,
        detour: None,
        failed_setpoint: None,
        fence: cfg.fence(),
    }
}

/// A world for `configs` (already validated) on `scene`, and one bundle of handles per config,
/// in the same order.
pub fn build(
    configs: &[RobotConfig],
    scene: super::Scene,
    clock: super::SimClock,
    estop: Arc<EStop>,
) -> (Arc<Mutex<SimWorld>>, Vec<RobotHandles>) {
    let mut world = SimWorld::new(scene, clock);
    let mut parts = vec![];
    let mut baxter_head: Option<usize> = None;
    // Arms and torso alike start at this lift, so arms are built for the lift they will see.
    let lift = crate::pr2::START_LIFT;
    for cfg in configs {
        let c = &cfg.config;
        let n = world.parts.len();
        let (robot, model) = match (cfg.kind, cfg.part) {
            (Kind::Baxter, _) => (
                RobotId::Baxter,
                PartModel::Arm(Box::new(arm(cfg, ArmKind::Baxter, cfg.side.unwrap_or(Side::Left), 0.0))),
            ),
            (Kind::Pr2, Some(Pr2Part::LeftArm | Pr2Part::RightArm)) => {
                (RobotId::Pr2, PartModel::Arm(Box::new(arm(cfg, ArmKind::Pr2, cfg.side.unwrap_or(Side::Left), lift))))
            }
            (Kind::Pr2, Some(Pr2Part::Base)) => {
                let s = speed(c, 0.6, 1.0);
                (
                    RobotId::Pr2,
                    PartModel::Base(Box::new(BaseSim {
                        ee: EeSim::new(home(c), s, thresholds(c), Dof::Planar, false),
                        twist: None,
                        twist_timeout_s: c.base.as_ref().and_then(|b| b.twist_timeout_s).unwrap_or(0.5),
                        max_twist: (s.max_speed, s.max_angular_speed),
                    })),
                )
            }
            (Kind::Pr2, Some(Pr2Part::Head)) => {
                (RobotId::Pr2, PartModel::Head(head(c, (-2.7, 2.7), Some((-0.37, 1.29)), 2.0)))
            }
            (Kind::Pr2, Some(Pr2Part::Torso)) => {
                let t = c.torso.clone().unwrap_or_default();
                let [lo, hi] = t.range.unwrap_or([crate::pr2::TORSO_LIFT_RANGE.0, crate::pr2::TORSO_LIFT_RANGE.1]);
                (
                    RobotId::Pr2,
                    PartModel::Torso(TorsoSim {
                        position: lift,
                        target: lift,
                        limits: (lo, hi),
                        max_speed: t.max_speed.unwrap_or(0.013),
                    }),
                )
            }
            (Kind::Pr2, None) => continue,
            (Kind::Aibo, _) => {
                let a = c.aibo.clone().unwrap_or_default();
                (
                    RobotId::Own(n),
                    PartModel::Aibo(Box::new(AiboSim {
                        joints: crate::aibo::LAY,
                        sent: crate::aibo::LAY,
                        motors: false,
                        gait: None,
                        x: 0.0,
                        y: 0.0,
                        yaw: 0.0,
                        joint_speed_deg_s: a.joint_speed_deg_s.unwrap_or(120.0),
                        walk_speed: 1.0 / a.walk_s_per_m.unwrap_or(12.0),
                        turn_speed: std::f64::consts::TAU / a.turn_s_per_rev.unwrap_or(10.0),
                        ranges: [0.5, 1.5, 0.9],
                        stamp: 0.0,
                        floor_z: world.scene.floor.as_ref().map_or(0.0, |f| f.z),
                    })),
                )
            }
            (Kind::Pidrone | Kind::Ardrone, _) => {
                let f = c.flight.clone().unwrap_or_default();
                let ardrone = cfg.kind == Kind::Ardrone;
                let (lin, ang) = if ardrone { (1.0, 1.5) } else { (0.3, 1.0) };
                (
                    RobotId::Own(n),
                    PartModel::Drone(Box::new(DroneSim {
                        ee: EeSim::new(home(c), speed(c, lin, ang), thresholds(c), Dof::Flying, false),
                        state: crate::capability::FlightState::Disarmed,
                        takeoff_height: f.takeoff_height.unwrap_or(0.3),
                        climb_rate: f.climb_rate.unwrap_or(if ardrone { 0.5 } else { 0.3 }),
                        descent_rate: f.descent_rate.unwrap_or(if ardrone { 0.3 } else { 0.2 }),
                        min_flight_height: f.min_flight_height.unwrap_or(0.1),
                        requires_arming: f.requires_arming.unwrap_or(!ardrone),
                        range: range(c).unwrap_or(RangeSim {
                            offset: [0.0; 3],
                            min_range: 0.0,
                            max_range: 1.0,
                            noise_sigma: 0.0,
                            reading: None,
                            stamp: 0.0,
                        }),
                        camera: cfg
                            .has(Capability::Camera)
                            .then(|| camera(c, &format!("{}_camera", cfg.name())))
                            .flatten(),
                        position_hold: true,
                        odom: Isometry3::identity(),
                        fall_speed: 1.0,
                    })),
                )
            }
        };
        let idx = world.add_part(cfg.name(), robot, model);
        let head_idx = if cfg.kind == Kind::Baxter && cfg.has(Capability::Head) {
            Some(*baxter_head.get_or_insert_with(|| {
                world.add_part(
                    "baxter_head",
                    RobotId::Baxter,
                    PartModel::Head(head(c, crate::baxter::HEAD_PAN_LIMITS, None, 1.5)),
                )
            }))
        } else if cfg.part == Some(Pr2Part::Head) {
            Some(idx)
        } else {
            None
        };
        parts.push((idx, head_idx));
    }
    world.prime();
    let world = Arc::new(Mutex::new(world));
    let handles =
        configs.iter().zip(parts).map(|(cfg, (idx, head_idx))| handles(cfg, &world, idx, head_idx, &estop)).collect();
    (world, handles)
}

fn head(c: &Config, pan: (f64, f64), tilt: Option<(f64, f64)>, speed: f64) -> HeadSim {
    let h = c.head.clone().unwrap_or_default();
    HeadSim {
        pan: 0.0,
        tilt: 0.0,
        target_pan: 0.0,
        target_tilt: 0.0,
        pan_limits: h.pan.map(|[a, b]| (a, b)).unwrap_or(pan),
        tilt_limits: tilt.map(|t| h.tilt.map(|[a, b]| (a, b)).unwrap_or(t)),
        max_speed: h.max_speed.unwrap_or(speed),
        speed_fraction: 1.0,
        nod_time_s: h.nod_time_s.unwrap_or(0.6),
        nod_until: 0.0,
    }
}

fn handles(
    cfg: &RobotConfig,
    world: &Arc<Mutex<SimWorld>>,
    idx: usize,
    head_idx: Option<usize>,
    estop: &Arc<EStop>,
) -> RobotHandles {
    let part = SimPart::new(world.clone(), idx, cfg.name());
    let head =
        head_idx.map(|h| Arc::new(SimPart::new(world.clone(), h, cfg.name())) as Arc<dyn crate::capability::Head>);
    let mut handles = crate::capability::behind_limiters(cfg, part.clone(), head, estop);
    handles.sim = Some(part);
    handles
}
