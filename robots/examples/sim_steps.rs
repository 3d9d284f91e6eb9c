//! Simulator speed: world ticks per second of wall time in lockstep (`--fast`), for every PR2
//! config loaded at once (base, head, both arms, torso) with everything moving, next to the same
//! world standing still and a two-arm Baxter, measured in the same run.
//!
//! `cargo run --release -p back-robots --example sim_steps [-- SECONDS_OF_SIM_TIME]`

use back_robots::words::{robot_builtins, session_for_robot, RobotSession};
use std::time::Instant;

/// Runs `programs` (machine name, text) and then steps the world for `sim_seconds`; returns
/// ticks per wall second.
fn measure(robot: &str, programs: &[(&str, &str)], sim_seconds: f64) -> f64 {
    let b = robot_builtins().expect("the robot packs install");
    let mut s: RobotSession = session_for_robot(b, robot, None, &|_| Ok(())).expect("a session");
    s.run_stepped(5.0);
    for (name, text) in programs {
        let i = s.machine_index(name).expect("a machine of the robot");
        s.submit(i, "<bench>", text).expect("compiles");
    }
    let ticks = (sim_seconds / back_robots::sim::DT).round() as u64;
    let start = Instant::now();
    let t0 = s.time();
    while s.time() - t0 < sim_seconds - 1e-9 {
        if let Some(e) = s.lockstep_round().first() {
            panic!("the benchmark program failed: {e:?}");
        }
        if !s.busy() {
            s.step_world();
        }
    }
    assert_eq!(s.busy(), !programs.is_empty(), "the programs are still running");
    ticks as f64 / start.elapsed().as_secs_f64()
}

fn main() {
    let sim_seconds: f64 = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(60.0);
    // Back and forth for the whole run, so every part moves every tick.
    let moving = [
        ("pr2_base", "0.3 setGridSize ( xUp waitUntilAtCurrentPosition xDown waitUntilAtCurrentPosition 1 ) ( ) while"),
        ("pr2_head", "( 1.0 0.5 0.75 lookAt waitUntilHeadAtTarget 1.0 -0.5 0.75 lookAt waitUntilHeadAtTarget 1 ) ( ) while"),
        ("pr2_left_arm", "0.05 setGridSize ( zDown waitUntilAtCurrentPosition zUp waitUntilAtCurrentPosition 1 ) ( ) while"),
        ("pr2_right_arm", "0.05 setGridSize ( yUp waitUntilAtCurrentPosition yDown waitUntilAtCurrentPosition 1 ) ( ) while"),
        ("pr2_torso", "( 0.2 torsoSetTarget waitUntilTorsoAtCurrentPosition 0.1 torsoSetTarget waitUntilTorsoAtCurrentPosition 1 ) ( ) while"),
    ];
    let baxter = [
        (
            "baxter_left",
            "0.1 setGridSize ( xUp waitUntilAtCurrentPosition xDown waitUntilAtCurrentPosition 1 ) ( ) while",
        ),
        (
            "baxter_right",
            "0.1 setGridSize ( xUp waitUntilAtCurrentPosition xDown waitUntilAtCurrentPosition 1 ) ( ) while",
        ),
    ];
    println!("{sim_seconds} s of sim time per row, lockstep, 100 ticks per sim second");
    println!("{:<40} {:>14} {:>10}", "world", "ticks/s", "x real time");
    for (name, robot, programs) in [
        ("pr2, 5 configs, standing still", "pr2", &[][..]),
        ("pr2, 5 configs, all moving", "pr2", &moving[..]),
        ("baxter, 2 arms, both moving", "baxter", &baxter[..]),
    ] {
        let rate = measure(robot, programs, sim_seconds);
        println!("{name:<40} {rate:>14.0} {:>10.0}", rate / 100.0);
    }
}
