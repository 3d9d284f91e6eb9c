//! Message latency over DDS on loopback (the ROS 2 issue's measurement), p50 and p99:
//!
//! 1. transport: a std_msgs/String ping from one participant, echoed by another: the DDS round
//!    trip alone;
//! 2. Back → sim → Back: a target pose 0.1 mm from the arm's pose goes to `back sim`'s
//!    simulator (here on a thread of this process, on its own participant), which moves the arm
//!    on its next 10 ms tick; the time until the endpoint pose shows it. The sim's tick is part
//!    of this figure (uniform over 0–10 ms, so about 5 ms of the median).
//!
//! `cargo run --release --example ros2_latency [-- SAMPLES]`. Every participant is limited to
//! 127.0.0.1, on a domain of its own; the run is bounded and stops by itself.

use back_robots::config::{load_configs, resolve_robot};
use back_robots::ros2::{drain, test_domain, Header, NetworkChoice, PoseStamped, RosNode, SimServer, StringMsg};
use back_robots::words::scene_for;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

fn percentiles(mut v: Vec<f64>) -> (f64, f64) {
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    (at(0.5), at(0.99))
}

fn main() -> Result<(), String> {
    let samples: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(300).clamp(10, 5000);
    let domain = test_domain() + 5;
    let net = NetworkChoice::Loopback;

    // 1. Transport round trip.
    let a = RosNode::new(domain, &net)?;
    let b = RosNode::new(domain, &net)?;
    let ping = a.publisher::<StringMsg>("/latency/ping", 8)?;
    let pong_in = a.subscription::<StringMsg>("/latency/pong", true)?;
    let ping_in = b.subscription::<StringMsg>("/latency/ping", true)?;
    let pong = b.publisher::<StringMsg>("/latency/pong", 8)?;
    if !a.wait_for_subscriber(&ping, Duration::from_secs(10)) || !b.wait_for_subscriber(&pong, Duration::from_secs(10))
    {
        return Err("the echo participant was not discovered".into());
    }
    let stop = Arc::new(AtomicBool::new(false));
    let stop2 = stop.clone();
    let echo = std::thread::spawn(move || {
        while !stop2.load(Ordering::Relaxed) {
            for m in drain(&ping_in, "ping").0 {
                let _ = pong.publish(m);
            }
            std::thread::sleep(Duration::from_micros(50));
        }
    });
    std::thread::sleep(Duration::from_millis(300));
    let mut transport = vec![];
    for i in 0..samples {
        let tag = format!("ping {i}");
        let t0 = Instant::now();
        ping.publish(StringMsg { data: tag.clone() }).map_err(|e| format!("{e:?}"))?;
        let end = t0 + Duration::from_secs(2);
        'wait: while Instant::now() < end {
            for m in drain(&pong_in, "pong").0 {
                if m.data == tag {
                    transport.push(t0.elapsed().as_secs_f64() * 1e3);
                    break 'wait;
                }
            }
            std::thread::sleep(Duration::from_micros(20));
        }
    }
    stop.store(true, Ordering::Relaxed);
    let _ = echo.join();

    // 2. Back → sim → Back.
    let configs = load_configs(&resolve_robot("baxter_left")?, None, None).map_err(|e| format!("{e:?}"))?;
    let scene = scene_for(&configs, None)?;
    let sim_node = RosNode::new(domain + 1, &net)?;
    let mut server = SimServer::new(sim_node, &configs, scene, false)?;
    let stop = Arc::new(AtomicBool::new(false));
    let stop2 = stop.clone();
    let sim = std::thread::spawn(move || {
        let started = Instant::now();
        let mut ticks = 0u64;
        while !stop2.load(Ordering::Relaxed) {
            let _ = server.tick();
            ticks += 1;
            let due = started + Duration::from_secs_f64(ticks as f64 * back_robots::sim::DT);
            if let Some(w) = due.checked_duration_since(Instant::now()) {
                std::thread::sleep(w);
            }
        }
    });
    let client = RosNode::new(domain + 1, &net)?;
    let target = client.publisher::<PoseStamped>("/robot/limb/left/target_pose", 1)?;
    let endpoint = client.subscription::<PoseStamped>("/robot/limb/left/endpoint_pose", false)?;
    if !client.wait_for_subscriber(&target, Duration::from_secs(10)) {
        return Err("the sim was not discovered".into());
    }
    let mut here = None;
    let end = Instant::now() + Duration::from_secs(5);
    while here.is_none() && Instant::now() < end {
        here = drain(&endpoint, "endpoint").0.pop();
        std::thread::sleep(Duration::from_millis(5));
    }
    let mut pose = here.ok_or("no endpoint pose from the sim")?.pose;
    let mut round_trip = vec![];
    for i in 0..samples {
        // Alternate 0.1 mm in y so the arm stays put on average.
        pose.position.y += if i % 2 == 0 { 1e-4 } else { -1e-4 };
        let want = pose.position.y;
        drain(&endpoint, "endpoint");
        let t0 = Instant::now();
        target.publish(PoseStamped { header: Header::default(), pose }).map_err(|e| format!("{e:?}"))?;
        let end = t0 + Duration::from_secs(2);
        'wait: while Instant::now() < end {
            for m in drain(&endpoint, "endpoint").0 {
                if (m.pose.position.y - want).abs() < 1e-9 {
                    round_trip.push(t0.elapsed().as_secs_f64() * 1e3);
                    break 'wait;
                }
            }
            std::thread::sleep(Duration::from_micros(20));
        }
    }
    stop.store(true, Ordering::Relaxed);
    let _ = sim.join();

    let (t50, t99) = percentiles(transport.clone());
    let (r50, r99) = percentiles(round_trip.clone());
    println!("DDS on loopback, {samples} samples each");
    println!(
        "transport round trip (String ping/echo): p50 {t50:.3} ms  p99 {t99:.3} ms  ({} answered)",
        transport.len()
    );
    println!("Back -> sim -> Back (target pose to endpoint pose, incl. the 10 ms sim tick): p50 {r50:.3} ms  p99 {r99:.3} ms  ({} answered)", round_trip.len());
    Ok(())
}
