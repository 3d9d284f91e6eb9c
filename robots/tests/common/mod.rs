//! Shared helpers of the robot tests: a stepped session from shipped configs, running text on
//! a machine, and reading its stack.
#![allow(dead_code, clippy::unwrap_used)]

use back_lang::{CaptureOutput, Value};
use back_robots::words::{robot_builtins, session_for_robot, Event, RobotSession};

pub fn session(robot: &str, scene: Option<&str>) -> RobotSession {
    let b = robot_builtins().expect("builtins");
    let mut s = session_for_robot(b, robot, scene, &|_| Ok(())).expect("session");
    trace(&s);
    s.run_stepped(1.0);
    s
}

/// Turns on the world's true-pose traces and range log.
fn trace(s: &RobotSession) {
    if let Some(w) = &s.world {
        w.lock().unwrap().tracing = true;
    }
}

/// Like `session`, with each machine's output captured.
pub fn session_captured(robot: &str, scene: Option<&str>) -> (RobotSession, Vec<CaptureOutput>) {
    let b = robot_builtins().expect("builtins");
    let mut s = session_for_robot(b, robot, scene, &|_| Ok(())).expect("session");
    let mut outs = vec![];
    for vm in &mut s.machines {
        let c = CaptureOutput::default();
        vm.set_output(Box::new(c.clone()));
        outs.push(c);
    }
    trace(&s);
    s.run_stepped(1.0);
    (s, outs)
}

/// Submits `text` to machine `i` and runs stepped until idle (or `max` s of sim time); returns
/// the runtime errors.
pub fn run(s: &mut RobotSession, i: usize, text: &str, max: f64) -> Vec<String> {
    s.submit(i, "<test>", text).expect("compiles");
    s.run_stepped(max)
        .into_iter()
        .filter_map(|e| match e {
            Event::Error(_, e) => Some(e.message.clone()),
            _ => None,
        })
        .collect()
}

pub fn stack(s: &RobotSession, i: usize) -> Vec<Value> {
    s.machines[i].data_stack().to_vec()
}

pub fn num(v: &Value) -> f64 {
    v.as_f64().expect("a number")
}

pub fn pose(v: &Value) -> [f64; 7] {
    *v.as_pose().expect("a pose")
}

pub fn top_pose(s: &RobotSession, i: usize) -> [f64; 7] {
    pose(stack(s, i).last().expect("something on the stack"))
}

/// A stepped session from config texts (file name, TOML) written to a scratch folder and read
/// back from disk, as `--config FILE` does.
pub fn session_from_configs(files: &[(&str, &str)], scene: Option<&str>) -> RobotSession {
    let dir = std::env::temp_dir().join(format!("back-robots-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut sources = vec![];
    for (name, text) in files {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        sources.push((path.display().to_string(), std::fs::read_to_string(&path).unwrap()));
    }
    let configs = back_robots::config::load_configs(&sources, None, scene.map(str::to_string))
        .unwrap_or_else(|e| panic!("{}", e.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("\n")));
    let scene = back_robots::words::scene_for(&configs, scene).unwrap();
    let mut s = RobotSession::new(robot_builtins().unwrap(), &configs, scene, &|_| Ok(())).unwrap();
    trace(&s);
    s.run_stepped(1.0);
    s
}
