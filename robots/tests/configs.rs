//! Config files (robots.md §3; §10 tests 52–54): shipped configs, round trips and broken files.

#![allow(clippy::unwrap_used)]

use back_robots::capability::Capability;
use back_robots::config::{
    load_configs, resolve_robot, robot_set, robot_sets, shipped_config, show, Backend, ConfigError, Kind, Pr2Part,
    RobotConfig, SHIPPED_CONFIGS,
};
use back_robots::kinematics::{isometry_from_pose, solve_from_seeds, Chain, IkParams};
use back_robots::{baxter, pr2, Side};

fn sources(files: &[(&str, &str)]) -> Vec<(String, String)> {
    files.iter().map(|(f, t)| (f.to_string(), t.to_string())).collect()
}

fn load(files: &[(&str, &str)]) -> Result<Vec<RobotConfig>, Vec<ConfigError>> {
    load_configs(&sources(files), None, None)
}

fn messages(errs: &[ConfigError]) -> String {
    errs.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("\n")
}

fn load_ok(files: &[(&str, &str)]) -> Vec<RobotConfig> {
    match load(files) {
        Ok(c) => c,
        Err(e) => panic!("{}", messages(&e)),
    }
}

fn shipped(name: &str) -> &'static str {
    shipped_config(name).unwrap()
}

/// The one error a broken file gives.
fn one_error(file: &str, text: &str) -> ConfigError {
    let errs = load(&[(file, text)]).err().unwrap_or_default();
    assert_eq!(errs.len(), 1, "{}", messages(&errs));
    errs.into_iter().next().unwrap()
}

/// The 1-based line of the first line of `text` that contains `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).map(|i| i + 1).unwrap()
}

/// A minimal Baxter file, one key a line.
const MINIMAL: &str = "name = \"x\"\nkind = \"baxter\"\nbackend = \"sim\"\nside = \"left\"\n";

#[test]
fn every_shipped_config_parses_validates_and_round_trips() {
    assert_eq!(SHIPPED_CONFIGS.len(), 10);
    for (name, text) in SHIPPED_CONFIGS {
        let file = format!("configs/{name}.toml");
        let loaded = load_ok(&[(&file, text)]);
        let cfg = &loaded[0];
        assert_eq!(cfg.name(), *name);
        assert_eq!(cfg.file, file);
        assert_eq!(cfg.backend, Backend::Sim);
        assert!(cfg.has(Capability::Sim), "{name}");
        // show → parse → resolve gives the same config.
        let shown = show(cfg);
        let again = load_ok(&[("shown.toml", &shown)]);
        assert_eq!(again[0].config, cfg.config, "{name}:\n{shown}");
        assert_eq!((again[0].kind, again[0].side, again[0].part), (cfg.kind, cfg.side, cfg.part));
        // And showing it again prints the same text.
        assert_eq!(show(&again[0]), shown, "{name}");
    }
}

#[test]
fn every_set_loads_together() {
    let sets = robot_sets();
    assert_eq!(sets.keys().map(String::as_str).collect::<Vec<_>>(), ["baxter", "pr2"]);
    for name in sets.keys() {
        let srcs = resolve_robot(name).unwrap();
        let configs = load_configs(&srcs, None, None).unwrap_or_else(|e| panic!("{}", messages(&e)));
        assert_eq!(configs.len(), robot_set(name).unwrap().len());
    }
    let pr2 = load_configs(&resolve_robot("pr2").unwrap(), None, None).unwrap();
    let parts: Vec<_> = pr2.iter().map(|c| c.part).collect();
    assert_eq!(parts, [Pr2Part::Base, Pr2Part::Head, Pr2Part::LeftArm, Pr2Part::RightArm, Pr2Part::Torso].map(Some));
    assert_eq!(pr2[2].side, Some(Side::Left));
    assert_eq!(pr2[3].side, Some(Side::Right));
    let single = resolve_robot("pr2_head").unwrap();
    assert_eq!(single.len(), 1);
    assert_eq!(single[0].0, "configs/pr2_head.toml");
    assert!(resolve_robot("r2d2").is_err());
}

fn reachable(chain: &Chain, neutral: &[f64], pose: &[f64; 7]) -> bool {
    let target = isometry_from_pose(pose).unwrap();
    solve_from_seeds(chain, &target, None, neutral, &IkParams::default()).unwrap().is_some()
}

#[test]
fn every_named_pose_is_inside_its_fence_and_reachable() {
    let mut checked = 0;
    for (name, text) in SHIPPED_CONFIGS {
        let cfg = load_ok(&[(name, text)]).remove(0);
        let Some(ee) = &cfg.config.end_effector else { continue };
        let poses = [ee.home, ee.crane1, ee.shrug, ee.handing, ee.calibration, ee.back_scanning];
        let chains: Vec<(Chain, &[f64])> = match (cfg.kind, cfg.side) {
            (Kind::Baxter, Some(s)) => {
                vec![(baxter::ee_chain(s, ee.hand_to_ee.unwrap()), &baxter::NEUTRAL[..])]
            }
            // A PR2 arm's poses are checked with the torso 5 cm up or more (at the lowest lift
            // the home pose is out of reach; see tests/kinematics.rs).
            (Kind::Pr2, Some(s)) => [0.05, 0.15, 0.305].map(|l| (pr2::arm_chain(s, l), &pr2::NEUTRAL[..])).into(),
            _ => vec![],
        };
        for pose in poses.into_iter().flatten() {
            assert_eq!(cfg.fence().check(cfg.name(), [pose[0], pose[1], pose[2]]), Ok(()), "{name} {pose:?}");
            if !chains.is_empty() {
                assert!(chains.iter().any(|(c, n)| reachable(c, n, &pose)), "{name} {pose:?} unreachable");
            }
            checked += 1;
        }
    }
    // 6 per Baxter arm, home on the two PR2 arms, the base and the two drones.
    assert_eq!(checked, 17);
}

#[test]
fn defaults_fill_every_key_of_the_kind() {
    let cfg = load_ok(&[("configs/x.toml", MINIMAL)]).remove(0);
    let full = load_ok(&[("configs/baxter_left.toml", shipped("baxter_left"))]).remove(0);
    // The shipped file shows the defaults: a minimal file resolves to the same, but its name.
    let mut c = cfg.config.clone();
    c.name = "baxter_left".into();
    assert_eq!(c, full.config);
    assert!(cfg.config.flight.is_none() && cfg.config.aibo.is_none() && cfg.config.torso.is_none());
    let ee = cfg.config.end_effector.as_ref().unwrap();
    assert_eq!(ee.max_speed, Some(0.5));
    assert_eq!(cfg.config.movement.as_ref().unwrap().hover_threshold, Some(0.003));
    assert_eq!(cfg.config.timeouts.as_ref().unwrap().come_to_stop_s, Some(30.0));
    assert_eq!(cfg.config.timeouts.as_ref().unwrap().takeoff_wait_s, None);
    let topics = cfg.config.ros2.as_ref().unwrap().topics.as_ref().unwrap();
    assert_eq!(topics.len(), 18);
    assert_eq!(topics["gripper_force"], "/robot/end_effector/left_gripper/moving_force");
    // Quaternions are normalised on load.
    let home = ee.home.unwrap();
    let n: f64 = home[3..].iter().map(|q| q * q).sum();
    assert!((n - 1.0).abs() < 1e-15);
    // The right arm mirrors the left.
    let right = load_ok(&[("r.toml", &MINIMAL.replace("left", "right"))]).remove(0);
    assert_eq!(right.config.other_arm.as_deref(), Some("baxter_left"));
    assert_eq!(right.fence().y, Some((-1.30, 0.60)));
    let topics = right.config.ros2.unwrap().topics.unwrap();
    assert_eq!(topics["camera"], "/cameras/right_hand_camera/image");
    // The PR2 forearm camera and the drones' camera.
    let arm = load_ok(&[("a.toml", shipped("pr2_left_arm"))]).remove(0);
    let cam = arm.config.camera.clone().unwrap();
    assert_eq!((cam.width, cam.height, cam.center), (Some(640), Some(480), Some([320.0, 240.0])));
    assert!(arm.has(Capability::Camera) && !arm.has(Capability::Range));
    let ar = load_ok(&[("d.toml", shipped("ardrone"))]).remove(0);
    assert_eq!(ar.config.flight.as_ref().unwrap().requires_arming, Some(false));
    assert_eq!(ar.config.ros2.clone().unwrap().topics.unwrap()["target_pose"], "/ardrone/current_position");
    assert_eq!(ar.config.camera.clone().unwrap().width, Some(320));
    assert_eq!(ar.fence().z, Some((0.0, 2.5)));
    let base = load_ok(&[("b.toml", shipped("pr2_base"))]).remove(0);
    assert_eq!(base.fence().z, None);
    assert!(base.has(Capability::Base) && base.has(Capability::EndEffector) && !base.has(Capability::Arm));
    let aibo = load_ok(&[("aibo.toml", shipped("aibo"))]).remove(0);
    assert!(aibo.has(Capability::Gait) && aibo.config.end_effector.is_none());
    assert_eq!(aibo.config.sim.unwrap().scene.as_deref(), Some("scenes/room.toml"));
}

// §10 test 53: each broken file gives one error naming file, line and key.

#[test]
fn an_unknown_key() {
    let text = shipped("baxter_left").replace("max_speed = 0.5", "max_sped = 0.5");
    let line = line_of(&text, "max_sped");
    let e = one_error("configs/baxter_left.toml", &text);
    assert_eq!(
        e.message,
        format!(
            "configs/baxter_left.toml:{line}: unknown key `max_sped` in [end_effector] (expected one of: home, \
             crane1, shrug, handing, calibration, back_scanning, grid_size, speed_ratio, max_speed, \
             max_angular_speed, hand_to_ee, wait_timeout_s)"
        )
    );
    assert_eq!((e.line, e.key.as_deref()), (Some(line), Some("end_effector.max_sped")));
    let e = one_error("configs/x.toml", &format!("{MINIMAL}colour = 3\n"));
    assert!(e.message.starts_with("configs/x.toml:5: unknown key `colour` (expected one of: name, kind, backend,"));
}

#[test]
fn a_missing_kind() {
    let e = one_error("configs/x.toml", "name = \"x\"\nbackend = \"sim\"\n");
    assert_eq!(e.message, "configs/x.toml: missing field `kind`");
    assert_eq!(e.key.as_deref(), Some("kind"));
}

#[test]
fn an_unknown_kind() {
    let e = one_error("configs/x.toml", &MINIMAL.replace("\"baxter\"", "\"baxtor\""));
    assert_eq!(
        e.message,
        "configs/x.toml:2: unknown robot kind `baxtor` (expected one of: baxter, aibo, pidrone, ardrone, pr2)"
    );
    let e = one_error("configs/x.toml", &MINIMAL.replace("\"sim\"", "\"gazebo\""));
    assert_eq!(e.message, "configs/x.toml:3: unknown backend `gazebo` (expected one of: sim, ros2)");
    let e = one_error("configs/x.toml", &MINIMAL.replace("\"left\"", "\"middle\""));
    assert_eq!(e.message, "configs/x.toml:4: unknown side `middle` (expected one of: left, right)");
    let e = one_error("configs/x.toml", "name = \"p\"\nkind = \"pr2\"\nbackend = \"sim\"\npart = \"tail\"\n");
    assert_eq!(
        e.message,
        "configs/x.toml:4: unknown PR2 part `tail` (expected one of: base, head, left_arm, right_arm, torso)"
    );
}

#[test]
fn a_speed_above_the_hardware_limit() {
    let text = shipped("baxter_left").replace("max_speed = 0.5", "max_speed = 5.0");
    let line = line_of(&text, "max_speed = 5.0");
    let e = one_error("configs/baxter_left.toml", &text);
    assert_eq!(
        e.message,
        format!(
            "configs/baxter_left.toml:{line}: `[end_effector] max_speed = 5.0` exceeds the baxter hardware limit 1.0 m/s"
        )
    );
    assert_eq!(e.key.as_deref(), Some("end_effector.max_speed"));
}

#[test]
fn a_fence_with_lo_above_hi() {
    let text = format!("{MINIMAL}fence = {{ x = [1.2, -0.75] }}\n");
    let e = one_error("configs/x.toml", &text);
    assert_eq!(e.message, "configs/x.toml:5: `[fence] x = [1.2, -0.75]` must have lo < hi");
    assert_eq!((e.line, e.key.as_deref()), (Some(5), Some("fence.x")));
}

#[test]
fn a_home_outside_the_fence() {
    let text = format!("{MINIMAL}[end_effector]\nhome = [1.334217, 0.75386, 0.0362593, 0, 1, 0, 0]\n");
    let e = one_error("configs/x.toml", &text);
    assert_eq!(
        e.message,
        "configs/x.toml:6: `[end_effector] home` (1.334, 0.754, 0.036) is outside the fence (x ≤ 1.200)"
    );
    assert_eq!(e.key.as_deref(), Some("end_effector.home"));
    // A default pose outside a fence the file narrows is reported at the fence.
    let text = format!("{MINIMAL}fence = {{ x = [0.5, 1.0] }}\n");
    let errs = load(&[("configs/x.toml", &text)]).err().unwrap();
    assert!(errs.iter().all(|e| e.line == Some(5)), "{}", messages(&errs));
    assert!(errs[0].message.starts_with("configs/x.toml:5: `[end_effector] home` (0.334, 0.754, 0.036) is outside"));
}

#[test]
fn two_configs_with_the_same_name() {
    let text = shipped("baxter_left");
    let errs = load(&[("configs/a.toml", text), ("configs/b.toml", text)]).err().unwrap();
    assert_eq!(errs.len(), 1, "{}", messages(&errs));
    let line = line_of(text, "name =");
    assert_eq!(
        errs[0].message,
        format!(
            "configs/b.toml:{line}: `name = \"baxter_left\"` is already the name of the config in configs/a.toml \
             (machine names must be unique)"
        )
    );
    assert_eq!(errs[0].key.as_deref(), Some("name"));
}

// §10 test 54.
#[cfg(not(feature = "ros2"))]
#[test]
fn ros2_without_the_feature() {
    let e = one_error("configs/x.toml", &MINIMAL.replace("\"sim\"", "\"ros2\""));
    assert_eq!(e.message, "configs/x.toml needs `back` built with the `ros2` feature");
    // The command line's --backend ros2 too.
    let errs = load_configs(&sources(&[("configs/x.toml", MINIMAL)]), Some(Backend::Ros2), None).err().unwrap();
    assert_eq!(messages(&errs), "configs/x.toml needs `back` built with the `ros2` feature");
}

#[cfg(feature = "ros2")]
#[test]
fn ros2_with_the_feature() {
    let c = load_ok(&[("configs/x.toml", &MINIMAL.replace("\"sim\"", "\"ros2\""))]).remove(0);
    assert_eq!(c.backend, Backend::Ros2);
    assert!(!c.has(Capability::Sim));
}

#[test]
fn capabilities_switch_off_only_what_the_kind_has() {
    let text = format!("{MINIMAL}[capabilities]\nflight = false\n");
    let e = one_error("configs/x.toml", &text);
    assert_eq!(e.message, "configs/x.toml:6: `[capabilities] flight`: a baxter config has no flight capability");
    let c = load_ok(&[("configs/x.toml", &format!("{MINIMAL}capabilities = {{ camera = false }}\n"))]).remove(0);
    assert!(!c.has(Capability::Camera));
    assert!(c.has(Capability::Range) && c.has(Capability::Head) && c.has(Capability::Sim));
    assert!(!c.has(Capability::Flight) && !c.has(Capability::Torso));
    // Switched off, and shown so: it reads back the same.
    let again = load_ok(&[("shown.toml", &show(&c))]).remove(0);
    assert_eq!(again.config, c.config);
    assert!(!again.has(Capability::Camera));
}

#[test]
fn more_broken_files() {
    let f = "configs/x.toml";
    // Rule 1: syntax, with the column.
    let e = one_error(f, "name = \"x\"\nkind = \n");
    assert!(e.message.starts_with("configs/x.toml:2:8: "), "{}", e.message);
    // Rule 3: a wrong type.
    let e = one_error(f, &format!("{MINIMAL}[end_effector]\nmax_speed = \"fast\"\n"));
    assert_eq!(e.message, "configs/x.toml:6: `[end_effector] max_speed` must be a number, found a string");
    let e = one_error(f, &format!("{MINIMAL}[end_effector]\nhome = [1, 2]\n"));
    assert_eq!(e.message, "configs/x.toml:6: `[end_effector] home` must be an array of 7 items, found 2");
    let e = one_error(f, &format!("{MINIMAL}camera = {{ width = -3 }}\n"));
    assert_eq!(e.message, "configs/x.toml:5: `[camera] width` must be a non-negative integer, found -3");
    // Rule 4: side or part where the kind has none; a section the kind does not use.
    let e = one_error(f, &shipped("pidrone").replace("backend = \"sim\"", "backend = \"sim\"\nside = \"left\""));
    assert!(e.message.ends_with("`side` does not apply to a pidrone config"), "{}", e.message);
    let e = one_error(f, &format!("{MINIMAL}flight = {{ takeoff_height = 0.3 }}\n"));
    assert_eq!(e.message, "configs/x.toml:5: `[flight]` does not apply to a baxter config");
    let e = one_error(f, &format!("{MINIMAL}head = {{ tilt = [0.0, 1.0] }}\n"));
    assert_eq!(e.message, "configs/x.toml:5: `[head] tilt` does not apply to a baxter config");
    let e = one_error(f, &format!("{MINIMAL}[ros2.topics]\nfoo = \"/foo\"\n"));
    assert!(e.message.starts_with("configs/x.toml:6: unknown key `foo` in [ros2.topics] (expected one of:"));
    let e = one_error(f, "name = \"b\"\nkind = \"baxter\"\nbackend = \"sim\"\n");
    assert_eq!(e.message, "configs/x.toml: missing field `side` (a baxter config names its arm: left or right)");
    // Rule 5: finite numbers, ranges, joint tightenings, quaternions.
    let e = one_error(f, &format!("{MINIMAL}[end_effector]\ngrid_size = nan\n"));
    assert_eq!(e.message, "configs/x.toml:6: `[end_effector] grid_size` must be finite, found nan");
    let e = one_error(f, &format!("{MINIMAL}[end_effector]\nspeed_ratio = 1.5\n"));
    assert_eq!(e.message, "configs/x.toml:6: `[end_effector] speed_ratio = 1.5` must be in (0, 1]");
    let e = one_error(f, &format!("{MINIMAL}[joints]\nleft_s0 = [-2.0, 1.0]\n"));
    assert_eq!(
        e.message,
        "configs/x.toml:6: `[joints] left_s0 = [-2.0, 1.0]` is outside the hardware limits [-1.70168, 1.70168] \
         (joint limits may only be tightened)"
    );
    let e = one_error(f, &format!("{MINIMAL}[joints]\nleft_elbow = [-2.0, 1.0]\n"));
    assert!(e
        .message
        .starts_with("configs/x.toml:6: unknown joint `left_elbow` in [joints] (expected one of: left_s0,"));
    let e = one_error(f, &format!("{MINIMAL}[end_effector]\ncrane1 = [0.3, 0.7, 0.1, 0, 0, 0, 0]\n"));
    assert_eq!(e.message, "configs/x.toml:6: `[end_effector] crane1` has a quaternion of zero length");
    let e = one_error(f, &format!("{MINIMAL}[head]\nmax_speed = 4.0\n"));
    assert_eq!(e.message, "configs/x.toml:6: `[head] max_speed = 4.0` exceeds the baxter hardware limit 3.0 rad/s");
    let e = one_error(f, &shipped("pr2_torso").replace("max_speed = 0.013", "max_speed = 0.02"));
    assert!(
        e.message.ends_with("`[torso] max_speed = 0.02` exceeds the pr2 torso hardware limit 0.013 m/s"),
        "{}",
        e.message
    );
    // Rule 6: a pose inside the fence that the arm cannot reach.
    let e = one_error(f, &format!("{MINIMAL}[end_effector]\nhome = [1.15, 1.25, 0.85, 0, 1, 0, 0]\n"));
    assert_eq!(
        e.message,
        "configs/x.toml:6: `[end_effector] home` (1.150, 1.250, 0.850) is not reachable by `x` (no joint solution \
         within the joint limits)"
    );
    // Rule 7: topic names.
    let e = one_error(f, &format!("{MINIMAL}[ros2.topics]\nrange = \"/robot/ir range\"\n"));
    assert!(e
        .message
        .starts_with("configs/x.toml:6: `[ros2.topics] range = \"/robot/ir range\"` is not a valid ROS 2 topic name"));
}

#[test]
fn every_error_of_every_file_comes_back() {
    let bad = format!("{MINIMAL}[end_effector]\ngrid_size = 0.0\nspeed_ratio = 0.0\n");
    let errs = load(&[("configs/a.toml", &bad), ("configs/b.toml", "name = \"b\"\n")]).err().unwrap();
    let text = messages(&errs);
    assert_eq!(errs.len(), 4, "{text}");
    assert!(text.contains("configs/a.toml:6: `[end_effector] grid_size = 0.0` must be in (0, 1]"));
    assert!(text.contains("configs/a.toml:7: `[end_effector] speed_ratio = 0.0` must be in (0, 1]"));
    assert!(text.contains("configs/b.toml: missing field `kind`"));
    assert!(text.contains("configs/b.toml: missing field `backend`"));
}

#[test]
fn one_scene_for_every_sim_config() {
    let errs = load(&[("configs/baxter_left.toml", shipped("baxter_left")), ("configs/aibo.toml", shipped("aibo"))])
        .err()
        .unwrap();
    assert_eq!(errs.len(), 1, "{}", messages(&errs));
    let line = line_of(shipped("aibo"), "sim =");
    assert_eq!(
        errs[0].message,
        format!(
            "configs/aibo.toml:{line}: `[sim] scene = \"scenes/room.toml\"` differs from scene \
             \"scenes/tabletop.toml\" of configs/baxter_left.toml (all sim configs share one scene)"
        )
    );
    // --scene puts every config in one scene.
    let srcs = sources(&[("configs/baxter_left.toml", shipped("baxter_left")), ("configs/aibo.toml", shipped("aibo"))]);
    let both = load_configs(&srcs, None, Some("scenes/floor.toml".into())).unwrap();
    assert!(both.iter().all(|c| c.config.sim.as_ref().unwrap().scene.as_deref() == Some("scenes/floor.toml")));
}

#[test]
fn no_input_panics() {
    // Every shipped file with one line left out, and cut short at many points: each either
    // loads or gives errors, and every error names its file. The Baxter files are cut at fewer
    // points and keep all their lines: most of those are topics, and every variant that is
    // still valid costs six IK checks (slow in a debug build).
    for (name, text) in SHIPPED_CONFIGS {
        let lines: Vec<&str> = text.lines().collect();
        let skips = if name.starts_with("baxter") { 0 } else { lines.len() };
        for skip in 0..skips {
            let t: String =
                lines.iter().enumerate().filter(|(i, _)| *i != skip).map(|(_, l)| format!("{l}\n")).collect();
            if let Err(errs) = load(&[("f.toml", &t)]) {
                assert!(!errs.is_empty() && errs.iter().all(|e| e.message.starts_with("f.toml")), "{name}");
            }
        }
        let step = if name.starts_with("baxter") { 61 } else { 7 };
        for cut in (0..text.len()).step_by(step).filter(|c| text.is_char_boundary(*c)) {
            if let Err(errs) = load(&[("f.toml", &text[..cut])]) {
                assert!(!errs.is_empty() && errs.iter().all(|e| e.message.starts_with("f.toml")), "{name}");
            }
        }
    }
    for junk in ["", "=", "[[end_effector]]\n", "name = 1\nkind = []\nbackend = {}\n", "\u{0}", "a.b.c.d = 1"] {
        assert!(load(&[("f.toml", junk)]).is_err(), "{junk:?}");
    }
}
