//! Every kind's defaults (robots.md §3.3, §4.6, §7.3, §7.6, §8.4) and its hardware maxima.

use super::kinds::{capability_switch_mut, kind_capabilities, Kind, Pr2Part};
use super::schema::*;
use crate::kinematics::Chain;
use crate::side::Side;
use crate::{baxter, pr2};
use std::collections::BTreeMap;

/// Baxter's named poses of §3.3 (left arm; `home` and `crane1` of the right arm are its own).
const BAXTER_LEFT_HOME: PoseArray = [0.334217, 0.75386, 0.0362593, -0.00125253, 0.999999, -0.000146851, 0.000236656];
const BAXTER_LEFT_CRANE1: PoseArray = [-0.0155901, 0.981296, 0.71078, 0.709046, -0.631526, -0.226613, -0.216967];
const BAXTER_SHRUG: PoseArray = [0.0354772, 1.20633, 0.150562, -0.370521, 0.381345, 0.578528, 0.618544];
const BAXTER_HANDING: PoseArray = [1.0858369, 0.0495844, 0.2052459, 0.5398360, -0.5294786, 0.4481372, -0.4768674];
const BAXTER_CALIBRATION: PoseArray = [0.434176, 0.633423, 0.48341, 0.000177018, 1.0, -0.000352912, -0.000489087];
const BAXTER_BACK_SCANNING: PoseArray = [-0.304942, 0.703968, 0.186738, 0.0, 1.0, 0.0, 0.0];
const BAXTER_RIGHT_HOME: PoseArray = [0.525866, -0.710611, 0.0695764, -0.00122177, 0.999998, 0.00116169, -0.001101];
const BAXTER_RIGHT_CRANE1: PoseArray = [0.0448714, -1.04476, 0.698522, 0.631511, 0.68929, -0.25435, 0.247748];

/// The PR2 left arm's home: gripper pointing down (§3.3). The file's 0.7071068 is kept as written.
#[allow(clippy::approx_constant)]
const PR2_LEFT_HOME: PoseArray = [0.55, 0.2, 0.85, 0.0, 0.7071068, 0.0, 0.7071068];
/// The PR2 forearm camera relative to the tool frame (§7.6), numbers as the spec writes them.
#[allow(clippy::approx_constant)]
const PR2_FOREARM_CAMERA: PoseArray = [-0.135, 0.0, 0.045, 0.0, 0.7071068, 0.0, 0.7071068];
const IDENTITY_AT_ORIGIN: PoseArray = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];

/// A pose mirrored through the robot's centre plane (y → −y): the rotation M R M with
/// M = diag(1, −1, 1) is the quaternion (−x, y, −z, w).
fn mirror(p: PoseArray) -> PoseArray {
    [p[0], -p[1], p[2], -p[3], p[4], -p[5], p[6]]
}

/// The movement thresholds of §4.6.
fn movement() -> MovementConfig {
    MovementConfig {
        w1_go_thresh: Some(0.03),
        w1_angle_thresh: Some(0.02),
        armed_threshold: Some(0.05),
        moving_threshold: Some(0.02),
        hover_threshold: Some(0.003),
        moving_angle_threshold: Some(0.05),
        hover_angle_threshold: Some(0.01),
        stopped_window_s: Some(1.0),
    }
}

/// The timeouts of §4.6 that apply to a config with these capabilities: a Baxter has no
/// takeoff wait, a PR2 head no gripper wait.
fn timeouts(kind: Kind, part: Option<Pr2Part>) -> TimeoutsConfig {
    use crate::capability::Capability::*;
    let caps = kind_capabilities(kind, part);
    let when = |c, v: f64| caps.contains(&c).then_some(v);
    TimeoutsConfig {
        come_to_stop_s: when(EndEffector, 30.0),
        come_to_hover_s: when(EndEffector, 3.0),
        gripper_still_s: when(Gripper, 0.25),
        gripper_wait_s: when(Gripper, 5.0),
        head_wait_s: when(Head, 10.0),
        torso_wait_s: when(Torso, 60.0),
        takeoff_wait_s: when(Flight, 10.0),
        land_wait_s: when(Flight, 20.0),
        machine_idle_s: Some(300.0),
        fresh_state_s: Some(5.0),
    }
}

/// `[capabilities]` with every capability of the kind switched on (and the others absent, so a
/// resolved config shows exactly the switches it may use).
fn capabilities(kind: Kind, part: Option<Pr2Part>) -> Capabilities {
    let mut caps = Capabilities::default();
    for c in kind_capabilities(kind, part) {
        if let Some(slot) = capability_switch_mut(&mut caps, *c) {
            *slot = Some(true);
        }
    }
    caps
}

/// `[ros2]`: §3.1's defaults and the kind's topics.
fn ros2(kind: Kind, side: Option<Side>, part: Option<Pr2Part>) -> Ros2Config {
    Ros2Config {
        domain_id: Some(0),
        network: Some(Network::Named("loopback".into())),
        state_timeout_s: Some(0.5),
        command_rate_hz: Some(100.0),
        topics: Some(default_topics(kind, side, part)),
    }
}

fn sim(scene: &str) -> SimConfig {
    // No `seed`: left out, the scene's own seed decides (§7.1), so it stays None when resolved.
    SimConfig { scene: Some(scene.into()), seed: None, render_quality: Some("fast".into()) }
}

/// The joint limits of an arm chain as `[joints]` shows them. Continuous joints (infinite
/// limits) are left out: TOML's `inf` would not pass the finite-number check on reading back.
fn joint_limits(chain: &Chain) -> BTreeMap<String, Range2> {
    chain
        .joints
        .iter()
        .filter(|j| j.limits.0.is_finite() && j.limits.1.is_finite())
        .map(|j| (j.name.clone(), [j.limits.0, j.limits.1]))
        .collect()
}

/// Every joint a `[joints]` table of this config may tighten, with its hardware limits
/// (continuous joints included, as ±∞).
pub(crate) fn hardware_joints(kind: Kind, side: Option<Side>, part: Option<Pr2Part>) -> Vec<(String, (f64, f64))> {
    let chain = match (kind, side, part) {
        (Kind::Baxter, Some(s), _) => baxter::arm_chain(s),
        (Kind::Pr2, _, Some(p)) => match p.side() {
            Some(s) => pr2::arm_chain(s, pr2::TORSO_LIFT_RANGE.0),
            None => return vec![],
        },
        _ => return vec![],
    };
    chain.joints.iter().map(|j| (j.name.clone(), j.limits)).collect()
}

fn common(name: &str, kind: Kind, side: Option<Side>, part: Option<Pr2Part>, scene: &str) -> Config {
    Config {
        name: name.into(),
        kind: kind.name().into(),
        backend: "sim".into(),
        side: None,
        part: part.map(|p| p.name().into()),
        other_arm: None,
        zero_g_at_start: Some(false),
        start: Some(String::new()),
        capabilities: Some(capabilities(kind, part)),
        timeouts: Some(timeouts(kind, part)),
        sim: Some(sim(scene)),
        ros2: Some(ros2(kind, side, part)),
        ..Config::default()
    }
}

fn baxter(side: Side) -> Config {
    let left = side == Side::Left;
    let other = if left { Side::Right } else { Side::Left };
    let pose = |l: PoseArray| if left { Some(l) } else { Some(mirror(l)) };
    Config {
        side: Some(side.name().into()),
        other_arm: Some(format!("baxter_{other}")),
        end_effector: Some(EndEffectorConfig {
            home: Some(if left { BAXTER_LEFT_HOME } else { BAXTER_RIGHT_HOME }),
            crane1: Some(if left { BAXTER_LEFT_CRANE1 } else { BAXTER_RIGHT_CRANE1 }),
            // §3.3 gives the right arm only its own home and crane1; the other named poses are
            // the left arm's mirrored through the centre plane (the left ones lie outside the
            // right fence), and the config test checks that the right arm reaches them.
            shrug: pose(BAXTER_SHRUG),
            handing: pose(BAXTER_HANDING),
            calibration: pose(BAXTER_CALIBRATION),
            back_scanning: pose(BAXTER_BACK_SCANNING),
            grid_size: Some(0.01),
            speed_ratio: Some(0.5),
            max_speed: Some(0.5),
            max_angular_speed: Some(1.5),
            hand_to_ee: Some(baxter::DEFAULT_HAND_TO_EE),
            wait_timeout_s: Some(60.0),
        }),
        fence: Some(FenceConfig {
            x: Some([-0.75, 1.20]),
            y: Some(if left { [-0.60, 1.30] } else { [-1.30, 0.60] }),
            z: Some([-0.112, 0.90]),
        }),
        joints: Some(joint_limits(&baxter::arm_chain(side))),
        table: Some(TableConfig {
            surface_z: Some(-0.172),
            min_height: Some(0.255),
            max_height: Some(0.655),
            heights: Some(4),
            pick_flush: Some(0.108),
        }),
        gripper: Some(GripperConfig {
            max_opening_m: Some(0.07),
            finger_length_m: Some(0.108),
            stroke_time_s: Some(1.0),
            native_unit: Some("percent".into()),
        }),
        range: Some(RangeConfig {
            offset: Some([0.03192, -0.02046, 0.0]),
            min_range: Some(0.004),
            max_range: Some(0.4),
            ..range_common()
        }),
        camera: Some(CameraConfig {
            width: Some(640),
            height: Some(400),
            mu: Some([0.0024, 0.00245]),
            kappa: Some([0.0, 0.0]),
            center: Some([640.0, 400.0]),
            crop: Some([320.0, 200.0]),
            r: Some([[0.0, 1.0], [-1.0, 0.0]]),
            hand_offset: Some([0.03815, 0.01144, 0.01589, 0.0, 0.0, 0.0, 1.0]),
            rate_hz: Some(30.0),
        }),
        head: Some(HeadConfig {
            pan: Some([baxter::HEAD_PAN_LIMITS.0, baxter::HEAD_PAN_LIMITS.1]),
            tilt: None,
            max_speed: Some(1.5),
            grid_size: Some(0.1),
            nod_time_s: Some(0.6),
        }),
        movement: Some(movement()),
        ..common(&format!("baxter_{side}"), Kind::Baxter, Some(side), None, "scenes/tabletop.toml")
    }
}

/// `[range]` keys every range sensor shares. `rate_hz` 100 is one reading per simulator step
/// (§7.1 reads the range every step).
fn range_common() -> RangeConfig {
    RangeConfig {
        offset: Some([0.0, 0.0, 0.0]),
        min_range: None,
        max_range: None,
        out_of_range_value: Some(65.535),
        noise_sigma: Some(0.0),
        rate_hz: Some(100.0),
    }
}

fn aibo() -> Config {
    Config {
        aibo: Some(AiboConfig {
            pose_grid_deg: Some(2.0),
            joint_speed_deg_s: Some(120.0),
            walk_s_per_m: Some(12.0),
            turn_s_per_rev: Some(10.0),
        }),
        ..common("aibo", Kind::Aibo, None, None, "scenes/room.toml")
    }
}

/// pidrone.toml of §3.3 and its ardrone variant, with §7.3's ardrone speeds and rates.
fn drone(kind: Kind) -> Config {
    let ar = kind == Kind::Ardrone;
    let (max_speed, max_angular_speed) = if ar { (1.0, 1.5) } else { (0.3, 1.0) };
    Config {
        end_effector: Some(EndEffectorConfig {
            home: Some(IDENTITY_AT_ORIGIN),
            grid_size: Some(0.1),
            speed_ratio: Some(0.5),
            max_speed: Some(max_speed),
            max_angular_speed: Some(max_angular_speed),
            wait_timeout_s: Some(60.0),
            ..EndEffectorConfig::default()
        }),
        fence: Some(if ar {
            FenceConfig { x: Some([-3.0, 3.0]), y: Some([-3.0, 3.0]), z: Some([0.0, 2.5]) }
        } else {
            FenceConfig { x: Some([-1.0, 1.0]), y: Some([-1.0, 1.0]), z: Some([0.0, 0.6]) }
        }),
        flight: Some(FlightConfig {
            takeoff_height: Some(if ar { 1.0 } else { 0.3 }),
            climb_rate: Some(if ar { 0.5 } else { 0.3 }),
            descent_rate: Some(if ar { 0.3 } else { 0.2 }),
            min_flight_height: Some(0.1),
            requires_arming: Some(!ar),
        }),
        range: Some(RangeConfig {
            min_range: Some(0.05),
            max_range: Some(if ar { 6.0 } else { 0.8 }),
            ..range_common()
        }),
        camera: Some(CameraConfig {
            width: Some(320),
            height: Some(240),
            mu: Some([0.0036, 0.0036]),
            kappa: Some([0.0, 0.0]),
            center: Some([160.0, 120.0]),
            crop: Some([0.0, 0.0]),
            r: Some([[1.0, 0.0], [0.0, 1.0]]),
            hand_offset: Some([0.0, 0.0, -0.02, 1.0, 0.0, 0.0, 0.0]),
            rate_hz: Some(30.0),
        }),
        movement: Some(movement()),
        ..common(kind.name(), kind, None, None, "scenes/floor.toml")
    }
}

fn pr2_part(part: Pr2Part) -> Config {
    let base = common(&format!("pr2_{part}"), Kind::Pr2, part.side(), Some(part), "scenes/pr2_room.toml");
    match part {
        Pr2Part::Base => Config {
            end_effector: Some(EndEffectorConfig {
                home: Some(IDENTITY_AT_ORIGIN),
                grid_size: Some(0.1),
                speed_ratio: Some(0.5),
                max_speed: Some(0.6),
                max_angular_speed: Some(1.0),
                wait_timeout_s: Some(60.0),
                ..EndEffectorConfig::default()
            }),
            // The base moves in x, y and yaw only: its fence has no z.
            fence: Some(FenceConfig { x: Some([-5.0, 5.0]), y: Some([-5.0, 5.0]), z: None }),
            base: Some(BaseConfig { twist_timeout_s: Some(0.5) }),
            movement: Some(movement()),
            ..base
        },
        Pr2Part::Head => Config {
            head: Some(HeadConfig {
                pan: Some([-2.7, 2.7]),
                tilt: Some([-0.37, 1.29]),
                max_speed: Some(2.0),
                grid_size: Some(0.1),
                nod_time_s: None,
            }),
            ..base
        },
        Pr2Part::Torso => Config {
            torso: Some(TorsoConfig {
                range: Some([pr2::TORSO_LIFT_RANGE.0, pr2::TORSO_LIFT_RANGE.1]),
                max_speed: Some(0.013),
                grid_size: Some(0.01),
            }),
            ..base
        },
        Pr2Part::LeftArm | Pr2Part::RightArm => {
            let left = part == Pr2Part::LeftArm;
            let side = if left { Side::Left } else { Side::Right };
            Config {
                end_effector: Some(EndEffectorConfig {
                    home: Some(if left { PR2_LEFT_HOME } else { mirror(PR2_LEFT_HOME) }),
                    grid_size: Some(0.01),
                    speed_ratio: Some(0.5),
                    max_speed: Some(0.4),
                    max_angular_speed: Some(1.5),
                    wait_timeout_s: Some(60.0),
                    ..EndEffectorConfig::default()
                }),
                fence: Some(FenceConfig {
                    x: Some([-0.2, 1.0]),
                    y: Some(if left { [-0.4, 1.0] } else { [-1.0, 0.4] }),
                    z: Some([0.3, 1.6]),
                }),
                joints: Some(joint_limits(&pr2::arm_chain(side, pr2::TORSO_LIFT_RANGE.0))),
                table: Some(TableConfig {
                    surface_z: Some(0.72),
                    min_height: Some(0.255),
                    max_height: Some(0.655),
                    heights: Some(4),
                    pick_flush: Some(0.02),
                }),
                gripper: Some(GripperConfig {
                    max_opening_m: Some(0.086),
                    finger_length_m: Some(0.0),
                    stroke_time_s: Some(1.0),
                    native_unit: Some("metres".into()),
                }),
                // The forearm camera of §7.6.
                camera: Some(CameraConfig {
                    width: Some(640),
                    height: Some(480),
                    mu: Some([0.0016, 0.0016]),
                    kappa: Some([0.0, 0.0]),
                    center: Some([320.0, 240.0]),
                    crop: Some([0.0, 0.0]),
                    r: Some([[1.0, 0.0], [0.0, 1.0]]),
                    hand_offset: Some(PR2_FOREARM_CAMERA),
                    rate_hz: Some(30.0),
                }),
                movement: Some(movement()),
                ..base
            }
        }
    }
}

/// The defaults of a kind: every key it uses is `Some`, the sections it does not use are `None`.
/// `None` when the kind needs a side (Baxter) or a part (PR2) that is not given.
pub fn defaults(kind: Kind, side: Option<Side>, part: Option<Pr2Part>) -> Option<Config> {
    Some(match kind {
        Kind::Baxter => baxter(side?),
        Kind::Aibo => aibo(),
        Kind::Pidrone | Kind::Ardrone => drone(kind),
        Kind::Pr2 => pr2_part(part?),
    })
}

/// The `[ros2.topics]` of §8.4 with their default names.
pub fn default_topics(kind: Kind, side: Option<Side>, part: Option<Pr2Part>) -> BTreeMap<String, String> {
    let pairs: Vec<(&str, String)> = match kind {
        Kind::Baxter => {
            let s = side.unwrap_or(Side::Left).name();
            let sonar = "/robot/sonar/head_sonar";
            vec![
                ("target_pose", format!("/robot/limb/{s}/target_pose")),
                ("joint_command", format!("/robot/limb/{s}/joint_command")),
                ("speed_ratio", format!("/robot/limb/{s}/set_speed_ratio")),
                ("gripper_command", format!("/robot/end_effector/{s}_gripper/command")),
                ("gripper_force", format!("/robot/end_effector/{s}_gripper/moving_force")),
                ("head_command", "/robot/head/command_head_pan".into()),
                ("head_nod", "/robot/head/command_head_nod".into()),
                ("halo_red", format!("{sonar}/lights/set_red_level")),
                ("halo_green", format!("{sonar}/lights/set_green_level")),
                ("sonar_leds", format!("{sonar}/lights/set_lights")),
                ("sonar_enable", format!("{sonar}/set_sonars_enabled")),
                ("face", "/robot/xdisplay".into()),
                ("torso_fan", "/robot/analog_io/torso_fan/command".into()),
                ("endpoint_pose", format!("/robot/limb/{s}/endpoint_pose")),
                ("joint_states", "/robot/joint_states".into()),
                ("gripper_state", format!("/robot/end_effector/{s}_gripper/state")),
                ("range", format!("/robot/range/{s}_hand_range/state")),
                ("camera", format!("/cameras/{s}_hand_camera/image")),
            ]
        }
        Kind::Pr2 => match part {
            Some(Pr2Part::Base) => {
                vec![("cmd_vel", "/base_controller/command".into()), ("odom", "/base_odometry/odom".into())]
            }
            Some(Pr2Part::Head) => {
                vec![("head_command", "/head_traj_controller/command".into()), ("joint_states", "/joint_states".into())]
            }
            Some(Pr2Part::Torso) => {
                vec![("torso_command", "/torso_controller/command".into()), ("joint_states", "/joint_states".into())]
            }
            Some(p @ (Pr2Part::LeftArm | Pr2Part::RightArm)) => {
                let a = if p == Pr2Part::LeftArm { "l" } else { "r" };
                vec![
                    ("target_pose", format!("/{a}_arm_controller/target_pose")),
                    ("joint_command", format!("/{a}_arm_controller/command")),
                    ("gripper_command", format!("/{a}_gripper_controller/command")),
                    ("joint_states", "/joint_states".into()),
                    ("gripper_state", format!("/{a}_gripper_controller/state")),
                    ("camera", format!("/{a}_forearm_cam/image_color")),
                ]
            }
            None => vec![],
        },
        Kind::Aibo => vec![
            ("joint_command", "/aibo/joint_command".into()),
            ("cmd_vel", "/aibo/cmd_vel".into()),
            ("motors", "/aibo/motors".into()),
            ("joint_states", "/aibo/joint_states".into()),
            ("near_snout", "/aibo/range/near_snout".into()),
            ("far_snout", "/aibo/range/far_snout".into()),
            ("chest", "/aibo/range/chest".into()),
            ("imu", "/aibo/imu".into()),
        ],
        Kind::Pidrone => vec![
            ("mode", "/pidrone/set_mode".into()),
            ("target_pose", "/pidrone/desired/pose".into()),
            ("reset_transform", "/pidrone/reset_transform".into()),
            ("toggle_transform", "/pidrone/toggle_transform".into()),
            ("pose", "/pidrone/pose".into()),
            ("state", "/pidrone/state".into()),
            ("range", "/pidrone/infrared".into()),
            ("camera", "/pidrone/picamera/image_raw".into()),
        ],
        Kind::Ardrone => vec![
            ("takeoff", "/ardrone/takeoff".into()),
            ("land", "/ardrone/land".into()),
            ("reset", "/ardrone/reset".into()),
            ("target_pose", "/ardrone/current_position".into()),
            ("pose", "/ardrone/true_position".into()),
            ("state", "/ardrone/state".into()),
            ("range", "/ardrone/sonar_height".into()),
            ("camera", "/ardrone/bottom/image_raw".into()),
        ],
    };
    pairs.into_iter().map(|(k, v)| (k.to_string(), v)).collect()
}

/// A hardware maximum of §7.3: the key it bounds, the limit and its unit.
pub(crate) struct HardwareMax {
    pub section: &'static str,
    pub key: &'static str,
    pub limit: f64,
    pub unit: &'static str,
}

/// The hardware maxima of §7.3 that apply to a config.
pub(crate) fn hardware_maxima(kind: Kind, part: Option<Pr2Part>) -> Vec<HardwareMax> {
    let m = |section, key, limit, unit| HardwareMax { section, key, limit, unit };
    let ee = |lin: f64, ang: f64| {
        vec![m("end_effector", "max_speed", lin, "m/s"), m("end_effector", "max_angular_speed", ang, "rad/s")]
    };
    match (kind, part) {
        (Kind::Baxter, _) => {
            let mut v = ee(1.0, 3.0);
            v.push(m("head", "max_speed", 3.0, "rad/s"));
            v
        }
        (Kind::Pidrone, _) => ee(0.5, 2.0),
        (Kind::Ardrone, _) => ee(2.0, 3.0),
        (Kind::Aibo, _) => vec![m("aibo", "joint_speed_deg_s", 200.0, "°/s")],
        (Kind::Pr2, Some(Pr2Part::LeftArm | Pr2Part::RightArm)) => ee(0.8, 3.0),
        (Kind::Pr2, Some(Pr2Part::Base)) => ee(1.0, 1.5),
        (Kind::Pr2, Some(Pr2Part::Head)) => vec![m("head", "max_speed", 3.0, "rad/s")],
        (Kind::Pr2, Some(Pr2Part::Torso)) => vec![m("torso", "max_speed", 0.013, "m/s")],
        (Kind::Pr2, None) => vec![],
    }
}

/// The travel a `[head]` or `[torso]` range may tighten but never widen: `(section, key, lo, hi)`.
pub(crate) fn hardware_ranges(kind: Kind, part: Option<Pr2Part>) -> Vec<(&'static str, &'static str, f64, f64)> {
    match (kind, part) {
        (Kind::Baxter, _) => vec![("head", "pan", baxter::HEAD_PAN_LIMITS.0, baxter::HEAD_PAN_LIMITS.1)],
        // The PR2 head's travel is that of pr2_head.toml (§3.3).
        (Kind::Pr2, Some(Pr2Part::Head)) => vec![("head", "pan", -2.7, 2.7), ("head", "tilt", -0.37, 1.29)],
        (Kind::Pr2, Some(Pr2Part::Torso)) => vec![("torso", "range", pr2::TORSO_LIFT_RANGE.0, pr2::TORSO_LIFT_RANGE.1)],
        _ => vec![],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_has_defaults_and_topics() {
        for (kind, side, part) in [
            (Kind::Baxter, Some(Side::Left), None),
            (Kind::Baxter, Some(Side::Right), None),
            (Kind::Aibo, None, None),
            (Kind::Pidrone, None, None),
            (Kind::Ardrone, None, None),
            (Kind::Pr2, None, Some(Pr2Part::Base)),
            (Kind::Pr2, None, Some(Pr2Part::Head)),
            (Kind::Pr2, None, Some(Pr2Part::LeftArm)),
            (Kind::Pr2, None, Some(Pr2Part::RightArm)),
            (Kind::Pr2, None, Some(Pr2Part::Torso)),
        ] {
            let d = defaults(kind, side.or(part.and_then(|p| p.side())), part);
            let Some(d) = d else { panic!("{kind:?} {part:?} has no defaults") };
            assert!(!default_topics(kind, side, part).is_empty());
            assert_eq!(d.flight.is_some(), matches!(kind, Kind::Pidrone | Kind::Ardrone), "{}", d.name);
        }
        assert_eq!(defaults(Kind::Baxter, None, None), None);
        assert_eq!(defaults(Kind::Pr2, None, None), None);
    }

    #[test]
    fn the_right_baxter_mirrors_the_left() {
        let Some(r) = defaults(Kind::Baxter, Some(Side::Right), None) else { panic!("no defaults") };
        let topics = r.ros2.and_then(|r| r.topics).unwrap_or_default();
        assert_eq!(topics.get("endpoint_pose").map(String::as_str), Some("/robot/limb/right/endpoint_pose"));
        assert_eq!(r.other_arm.as_deref(), Some("baxter_left"));
        assert_eq!(r.fence.and_then(|f| f.y), Some([-1.30, 0.60]));
        assert_eq!(mirror(mirror(BAXTER_SHRUG)), BAXTER_SHRUG);
    }
}
