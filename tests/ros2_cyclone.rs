//! Interop with a DDS implementation nobody on this project wrote (robots.md §8.6, §10 tests 61
//! and 62): Eclipse Cyclone DDS from PyPI (`cyclonedds`, its wheel ships the C library) talks to
//! a served `back` machine with ROS 2 type names on `rt/…` topics, on loopback only.
//!
//! The Python peer runs from `$BACK_CYCLONE_PYTHON`, else from a virtual environment under the
//! target folder, made here with pip on first use (`.ci/run` makes it ahead of the tests).
#![cfg(feature = "ros2")]

use back_robots::config::{load_configs, resolve_robot};
use back_robots::ros2::test_domain;
use std::path::PathBuf;
use std::process::{Command, Stdio};

/// §8.6: Cyclone on `lo` only, no multicast, the loopback peer and participant indices (without
/// them Cyclone's ephemeral ports are never reached by RustDDS's unicast discovery).
const CYCLONE_URI: &str = "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery></Domain></CycloneDDS>";

const CYCLONE_VERSION: &str = "cyclonedds==11.0.1";

/// A Python with cyclonedds.
fn cyclone_python() -> PathBuf {
    if let Some(p) = std::env::var_os("BACK_CYCLONE_PYTHON") {
        return p.into();
    }
    let venv = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cyclone-venv");
    let python = venv.join("bin/python");
    let has_it =
        |p: &PathBuf| Command::new(p).args(["-c", "import cyclonedds"]).output().is_ok_and(|o| o.status.success());
    if !has_it(&python) {
        let made = Command::new("python3").arg("-m").arg("venv").arg(&venv).status();
        assert!(made.is_ok_and(|s| s.success()), "cannot make a virtual environment at {}", venv.display());
        let pip = Command::new(venv.join("bin/pip")).args(["install", "--quiet", CYCLONE_VERSION]).status();
        assert!(pip.is_ok_and(|s| s.success()), "pip could not install {CYCLONE_VERSION}");
    }
    assert!(has_it(&python), "{} cannot import cyclonedds", python.display());
    python
}

fn home(name: &str) -> [f64; 7] {
    let configs = load_configs(&resolve_robot(name).expect("a shipped config"), None, None).expect("valid");
    configs[0].config.end_effector.as_ref().and_then(|e| e.home).expect("a home pose")
}

#[test]
fn cyclone_dds_drives_a_served_machine_with_ros2_strings_and_poses() {
    let python = cyclone_python();
    let domain = test_domain().to_string();
    let mut back = Command::new(env!("CARGO_BIN_EXE_back"))
        .args(["--robot", "baxter_left", "--serve", "--domain", &domain])
        .env("HOME", std::env::temp_dir())
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("back starts");
    let peer = Command::new(&python)
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/ros2/cyclone_peer.py"))
        .args([&domain, "baxter_left"])
        .env("CYCLONEDDS_URI", CYCLONE_URI)
        .output();
    let _ = back.kill();
    let _ = back.wait();
    let peer = peer.expect("the peer runs");
    let out = String::from_utf8_lossy(&peer.stdout).to_string();
    assert!(peer.status.success(), "peer failed:\n{out}\n{}", String::from_utf8_lossy(&peer.stderr));
    let lines: Vec<serde_json::Value> = out.lines().map(|l| serde_json::from_str(l).expect("a JSON line")).collect();
    let numbers = |key: &str| -> Vec<f64> {
        let v = lines.iter().find_map(|l| l.get(key)).unwrap_or_else(|| panic!("no {key} line in\n{out}"));
        v.as_array().expect("an array").iter().map(|x| x.as_f64().expect("a number")).collect()
    };
    // Test 62: the pose Cyclone heard is home.
    let pose = numbers("pose");
    let home = home("baxter_left");
    let sign = if pose[3..].iter().zip(&home[3..]).map(|(a, b)| a * b).sum::<f64>() < 0.0 { -1.0 } else { 1.0 };
    for i in 0..7 {
        let want = if i < 3 { home[i] } else { sign * home[i] };
        assert!((pose[i] - want).abs() < 1e-12, "pose[{i}] = {} but home is {want}", pose[i]);
    }
    // Test 61: the program ran and its console line reached Cyclone.
    assert!(lines.iter().any(|l| l.get("console").and_then(|c| c.as_str()) == Some("hello from cyclone")), "{out}");
    // Test 62: the Pose Cyclone published on move_to became the target, and the arm reached it.
    let moved = numbers("moved");
    assert!((moved[1] - (home[1] + 0.02)).abs() < 1e-4 && (moved[0] - home[0]).abs() < 1e-4, "{moved:?}");
}
