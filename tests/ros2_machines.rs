//! Machines on the ROS 2 graph between processes (robots.md §8.3, §10 tests 55–58), over real
//! DDS on loopback: each test takes its own domain id, and every participant, ours and the
//! `back` processes', is limited to 127.0.0.1 (§8.1).
#![cfg(feature = "ros2")]

#[path = "common/ros2.rs"]
mod ros2_common;

use back_robots::config::{load_configs, resolve_robot};
use back_robots::ros2::{drain, test_domain, StringMsg};
use ros2_common::{target_x, wait_state, Back, Peer};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn a_served_machine_publishes_its_state_and_runs_programs_from_the_graph() {
    let domain = test_domain();
    let d = domain.to_string();
    let back = Back::start(&["--robot", "baxter_left", "--serve", "--domain", &d]);
    let peer = Peer::new(domain);
    let states = peer.states("baxter_left");
    let console = peer.console("baxter_left");
    let first = wait_state(&states, Duration::from_secs(20), |s| !s.words.is_empty());
    assert_eq!((first.machine.as_str(), first.robot_kind.as_str()), ("baxter_left", "baxter"));
    assert!(first.words.iter().any(|w| w == "xUp"), "the word list has xUp");
    assert!(!first.zero_g && !first.paused && !first.estop);
    let x0 = target_x(&first);

    let program = peer.program("baxter_left");
    program.publish(StringMsg { data: "1 \"a\" zeroGOn".into() }).expect("publish");
    let s = wait_state(&states, Duration::from_secs(10), |s| s.zero_g);
    assert_eq!(s.data_stack, ["1", "\"a\""]);
    assert!(s.received_programs >= 1);

    program
        .publish(StringMsg { data: "zeroGOff clearData 0.02 setGridSize xUp \"moved\" print".into() })
        .expect("publish");
    let s = wait_state(&states, Duration::from_secs(10), |s| !s.zero_g && s.data_stack.is_empty());
    assert!((target_x(&s) - (x0 + 0.02)).abs() < 1e-3, "target x {} after xUp from {x0}", target_x(&s));

    // Console lines arrive, errors among them.
    program.publish(StringMsg { data: "nosuchword".into() }).expect("publish");
    let end = Instant::now() + Duration::from_secs(10);
    let mut lines = vec![];
    while Instant::now() < end
        && !(lines.iter().any(|l: &String| l == "moved") && lines.iter().any(|l| l.contains("nosuchword")))
    {
        lines.extend(drain(&console, "console").0.into_iter().map(|m| m.data));
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(lines.iter().any(|l| l == "moved"), "console: {lines:?}");
    assert!(lines.iter().any(|l| l.contains("nosuchword")), "the compile error reaches the console: {lines:?}");

    // At most 10 states a second.
    let t0 = Instant::now();
    let mut n = 0;
    while t0.elapsed() < Duration::from_secs(2) {
        n += drain(&states, "state").0.len();
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!((5..=22).contains(&n), "{n} states in 2 s");
    let (_, err) = back.finish();
    assert!(err.contains(&format!("serving baxter_left on ROS 2 domain {domain}")), "{err}");
}

#[test]
fn send_program_reaches_a_machine_of_another_process_and_waits_until_it_is_idle() {
    let domain = test_domain();
    let d = domain.to_string();
    let right = Back::start(&["--robot", "baxter_right", "--serve", "--domain", &d]);
    let peer = Peer::new(domain);
    let states = peer.states("baxter_right");
    let before = wait_state(&states, Duration::from_secs(20), |_| true);
    let x0 = target_x(&before);
    let sent = Instant::now();
    let left = Command::new(env!("CARGO_BIN_EXE_back"))
        .args(["--robot", "baxter_left", "--serve", "--domain", &d, "-e"])
        .arg("\"0.5 waitForSeconds 0.03 setGridSize xUp\" \"baxter_right\" sendProgram \"baxter_right\" waitUntilMachineIdle \"idle\" print")
        .env("HOME", std::env::temp_dir())
        .stdin(Stdio::null())
        .output()
        .expect("back runs");
    let out = String::from_utf8_lossy(&left.stdout);
    assert!(left.status.success(), "{out}\n{}", String::from_utf8_lossy(&left.stderr));
    assert_eq!(out.trim(), "idle");
    // The sender waited for the program's 0.5 s wait on the other side.
    assert!(sent.elapsed() >= Duration::from_millis(500));
    // The program ran on the other side (its states queued here since `before` show it).
    wait_state(&states, Duration::from_secs(5), |s| (target_x(s) - (x0 + 0.03)).abs() < 1e-3);
    drop(right);
}

#[test]
fn send_program_to_nobody_is_a_clear_error_once_messaging_is_on() {
    let d = test_domain().to_string();
    let out = Command::new(env!("CARGO_BIN_EXE_back"))
        .args(["--robot", "baxter_left", "--serve", "--domain", &d, "-e", "1 \"xUp\" \"pr2_head\" sendProgram"])
        .env("HOME", std::env::temp_dir())
        .stdin(Stdio::null())
        .output()
        .expect("back runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("`sendProgram`: nobody subscribes to /back/pr2_head/program"), "{err}");
}

#[test]
fn back_remote_sends_lines_and_shows_the_console_and_the_stack() {
    let domain = test_domain();
    let d = domain.to_string();
    let _served = Back::start(&["--robot", "baxter_left", "--serve", "--domain", &d]);
    let mut remote = Command::new(env!("CARGO_BIN_EXE_back"))
        .args(["remote", "baxter_left", "--domain", &d])
        .env("HOME", std::env::temp_dir())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("back remote starts");
    {
        use std::io::Write;
        let mut stdin = remote.stdin.take().expect("stdin");
        stdin.write_all(b"0.02 setGridSize xUp\n\"from remote\" print\ncurrentPose\n").expect("lines");
    }
    let out = remote.wait_with_output().expect("back remote ends at end of input");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}\n{}", String::from_utf8_lossy(&out.stderr));
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines.contains(&"from remote"), "{text}");
    // The last stack line holds the moved target: home x + 0.02.
    let last = lines.iter().rev().find(|l| l.starts_with("stack:")).expect("a stack line");
    let parts: Vec<&str> = last.split_whitespace().collect();
    assert_eq!(parts.last(), Some(&"createEEPose"), "{last}");
    let x: f64 = parts[1].parse().expect("px");
    let configs = load_configs(&resolve_robot("baxter_left").expect("shipped"), None, None).expect("valid");
    let home = configs[0].config.end_effector.as_ref().and_then(|e| e.home).expect("a home pose");
    assert!((x - (home[0] + 0.02)).abs() < 1e-9, "{last} (home x {})", home[0]);
}

#[test]
fn an_estop_in_one_process_stops_the_machines_of_another() {
    let d = test_domain().to_string();
    let mut right = Back::start(&["--robot", "baxter_right", "--serve", "--domain", &d]);
    let rx = right.lines();
    let mut seen = vec![];
    let mut left = Back::start(&["--robot", "baxter_left", "--serve", "--domain", &d]);
    let lrx = left.lines();
    // Both are up and have heard each other once a program crosses over.
    left.line("\"\\\"heard\\\" print\" \"baxter_right\" sendProgram");
    assert!(ros2_common::wait_line(&rx, "heard", Duration::from_secs(15), &mut seen).is_some(), "{seen:?}");
    left.line("estop");
    assert!(ros2_common::wait_line(&rx, "E-STOP", Duration::from_secs(5), &mut seen).is_some(), "{seen:?}");
    right.line("xUp");
    let refused = ros2_common::wait_line(&rx, "e-stop is engaged", Duration::from_secs(5), &mut seen);
    assert!(refused.is_some(), "{seen:?}");
    drop(lrx);
}

#[test]
fn a_send_waiting_for_its_route_parks_only_its_own_machine() {
    let d = test_domain().to_string();
    let program = "\"0.5 waitForSeconds \\\"right ran\\\" print\" \"baxter_right\" sendProgram \"xUp\" \"nobody_here\" sendProgram";
    let out = Command::new(env!("CARGO_BIN_EXE_back"))
        .args(["--robot", "baxter", "--serve", "--domain", &d, "-e", program])
        .env("HOME", std::env::temp_dir())
        .stdin(Stdio::null())
        .output()
        .expect("back runs");
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    // baxter_left waits up to 2 s for a subscriber that never comes; baxter_right runs meanwhile.
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("`sendProgram`: nobody subscribes to /back/nobody_here/program"), "{stderr}");
    assert!(stdout.contains("right ran"), "the other machine was frozen: {stdout}");
}
