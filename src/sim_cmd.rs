//! `back sim --config FILE … [--robot NAME] [--scene FILE] [--domain N] [--test-hooks]`
//! (robots.md §8.5): the simulator of those configs as a ROS 2 node, paced to wall time, so a
//! Back machine in another process drives it over real DDS. Stops on SIGINT or SIGTERM.

use crate::vision_bridge::VisionRenderer;
use back_robots::config::{config_sources, load_configs};
use back_robots::ros2::{NetworkChoice, RosNode, SimServer};
use back_robots::words::scene_for;
use back_vision::Quality;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

#[derive(Default)]
struct SimOptions {
    robots: Vec<String>,
    configs: Vec<String>,
    scene: Option<String>,
    domain: Option<u16>,
    test_hooks: bool,
}

fn parse(args: &[String]) -> Result<SimOptions, String> {
    let mut o = SimOptions::default();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = |what: &str| it.next().cloned().ok_or(format!("{a} needs {what}"));
        match a.as_str() {
            "--config" => o.configs.push(value("a file")?),
            "--robot" => o.robots.push(value("a name")?),
            "--scene" => o.scene = Some(value("a file")?),
            "--domain" => {
                let d = value("a number")?;
                o.domain = Some(
                    d.parse()
                        .ok()
                        .filter(|&d: &u16| d <= 232)
                        .ok_or(format!("--domain: `{d}` is not a domain id (0 to 232)"))?,
                );
            }
            "--test-hooks" => o.test_hooks = true,
            s => return Err(format!("unknown argument `{s}`")),
        }
    }
    if o.robots.is_empty() && o.configs.is_empty() {
        return Err("usage: back sim --config FILE … [--robot NAME] [--scene FILE] [--domain N] [--test-hooks]".into());
    }
    Ok(o)
}

pub fn main(args: &[String]) -> i32 {
    let o = match parse(args) {
        Ok(o) => o,
        Err(m) => {
            eprintln!("back sim: {m}");
            return 2;
        }
    };
    let sources = match config_sources(&o.robots, &o.configs) {
        Ok(s) => s,
        Err(m) => {
            eprintln!("back sim: {m}");
            return 2;
        }
    };
    // `back sim` ignores `backend`: it is the robot of every config.
    let configs = match load_configs(&sources, Some(back_robots::config::Backend::Sim), o.scene.clone()) {
        Ok(c) => c,
        Err(errs) => {
            for e in errs {
                eprintln!("back sim: {e}");
            }
            return 2;
        }
    };
    let scene = match scene_for(&configs, o.scene.as_deref()) {
        Ok(s) => s,
        Err(m) => {
            eprintln!("back sim: {m}");
            return 2;
        }
    };
    let ros2 = configs[0].config.ros2.clone().unwrap_or_default();
    let domain = o.domain.unwrap_or(ros2.domain_id.unwrap_or(0) as u16);
    let network = NetworkChoice::from_config(ros2.network.as_ref());
    let node = match RosNode::new(domain, &network) {
        Ok(n) => n,
        Err(m) => {
            eprintln!("back sim: {m}");
            return 1;
        }
    };
    let mut server = match SimServer::new(node, &configs, scene, o.test_hooks) {
        Ok(s) => s,
        Err(m) => {
            eprintln!("back sim: {m}");
            return 2;
        }
    };
    if let Ok(mut w) = server.world().lock() {
        if let Err(m) = crate::vision_bridge::check_looks(&w.objects) {
            eprintln!("back sim: scene: {m}");
            return 2;
        }
        w.set_renderer(Arc::new(VisionRenderer::new(Quality::Fast)));
    }
    for c in &configs {
        eprintln!("serving {} on domain {domain}", c.name());
    }
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    // Paced: one world tick per 10 ms of wall time.
    let started = Instant::now();
    let mut ticks: u64 = 0;
    while !stop.load(Ordering::SeqCst) {
        for line in server.tick() {
            eprintln!("back sim: {line}");
        }
        ticks += 1;
        let due = started + Duration::from_secs_f64(ticks as f64 * back_robots::sim::DT);
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
    }
    eprintln!("back sim: stopped");
    0
}
