//! Helpers of the ROS 2 tests: `back` processes that die with the test, the test's own
//! loopback participant, and waiting for machine states.
#![allow(dead_code)]

use back_robots::ros2::{
    drain, machine_topic, MachineState, NetworkChoice, Publisher, RosNode, StringMsg, Subscription,
};
use std::io::{BufRead, BufReader, Read, Write};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{channel, Receiver};
use std::time::{Duration, Instant};

/// A `back` process, killed when the test ends however it ends.
pub struct Back {
    child: Child,
}

impl Back {
    /// `back ARGS…` with stdin held open (a REPL that waits for lines), output captured.
    pub fn start(args: &[&str]) -> Back {
        let child = Command::new(env!("CARGO_BIN_EXE_back"))
            .args(args)
            .env("HOME", std::env::temp_dir())
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("back starts");
        Back { child }
    }

    /// Kills the process and returns what it printed (stdout, stderr).
    pub fn finish(mut self) -> (String, String) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let mut out = String::new();
        let mut err = String::new();
        if let Some(o) = self.child.stdout.as_mut() {
            let _ = o.read_to_string(&mut out);
        }
        if let Some(e) = self.child.stderr.as_mut() {
            let _ = e.read_to_string(&mut err);
        }
        (out, err)
    }
}

impl Drop for Back {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The test's own participant.
pub struct Peer {
    pub node: RosNode,
}

impl Peer {
    pub fn new(domain: u16) -> Peer {
        Peer { node: RosNode::new(domain, &NetworkChoice::Loopback).expect("a loopback participant") }
    }

    pub fn states(&self, machine: &str) -> Subscription<MachineState> {
        self.node.subscription(&machine_topic(machine, "state"), false).expect("state subscription")
    }

    pub fn console(&self, machine: &str) -> Subscription<StringMsg> {
        self.node.subscription(&machine_topic(machine, "console"), true).expect("console subscription")
    }

    /// A program publisher, matched with the machine's subscriber.
    pub fn program(&self, machine: &str) -> Publisher<StringMsg> {
        let p = self.node.publisher(&machine_topic(machine, "program"), 32).expect("program publisher");
        assert!(
            self.node.wait_for_subscriber(&p, Duration::from_secs(10)),
            "{machine} never subscribed to its program topic"
        );
        p
    }
}

/// Waits up to `limit` for a state that satisfies `want`; panics with the last one seen.
pub fn wait_state(
    sub: &Subscription<MachineState>,
    limit: Duration,
    want: impl Fn(&MachineState) -> bool,
) -> MachineState {
    let end = Instant::now() + limit;
    let mut last = None;
    while Instant::now() < end {
        let (got, bad) = drain(sub, "state");
        assert!(bad.is_empty(), "{bad:?}");
        for s in got {
            if want(&s) {
                return s;
            }
            last = Some(s);
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    panic!("no matching state within {limit:?}; last: {last:#?}");
}

/// The target's x from a state's `state_string` (`target px py pz qx qy qz qw`).
pub fn target_x(s: &MachineState) -> f64 {
    let line = s.state_string.lines().find(|l| l.starts_with("target ")).expect("a target line");
    line.split_whitespace().nth(1).and_then(|x| x.parse().ok()).expect("a number")
}

impl Back {
    /// Sends a line to the process's stdin.
    pub fn line(&mut self, text: &str) {
        let stdin = self.child.stdin.as_mut().expect("stdin is piped");
        writeln!(stdin, "{text}").expect("the process reads its stdin");
        stdin.flush().expect("flush");
    }

    /// The process's stdout and stderr lines, as they come, on a channel.
    pub fn lines(&mut self) -> Receiver<String> {
        let (tx, rx) = channel();
        if let Some(out) = self.child.stdout.take() {
            let tx = tx.clone();
            std::thread::spawn(move || {
                for l in BufReader::new(out).lines().map_while(Result::ok) {
                    let _ = tx.send(l);
                }
            });
        }
        if let Some(err) = self.child.stderr.take() {
            std::thread::spawn(move || {
                for l in BufReader::new(err).lines().map_while(Result::ok) {
                    let _ = tx.send(l);
                }
            });
        }
        rx
    }

    /// Kills the process now (a robot that dies mid-motion).
    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Waits up to `limit` for a line containing `text`; every line seen is kept in `seen`.
pub fn wait_line(rx: &Receiver<String>, text: &str, limit: Duration, seen: &mut Vec<String>) -> Option<Instant> {
    let end = Instant::now() + limit;
    while let Some(left) = end.checked_duration_since(Instant::now()) {
        match rx.recv_timeout(left) {
            Ok(l) => {
                let hit = l.contains(text);
                seen.push(l);
                if hit {
                    return Some(Instant::now());
                }
            }
            Err(_) => break,
        }
    }
    None
}

/// What a subscription hears, collected on a thread until `finish`: a reader forgets a writer's
/// samples once its participant has gone, so a short-lived `back` process must be heard while
/// it runs.
pub struct Collector<M> {
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    thread: std::thread::JoinHandle<Vec<M>>,
}

pub fn collect<M: back_robots::ros2::RosMessage>(sub: Subscription<M>) -> Collector<M> {
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let stop2 = stop.clone();
    let thread = std::thread::spawn(move || {
        let mut all = vec![];
        while !stop2.load(std::sync::atomic::Ordering::Relaxed) {
            all.extend(drain(&sub, "collected").0);
            std::thread::sleep(Duration::from_millis(10));
        }
        all
    });
    Collector { stop, thread }
}

impl<M> Collector<M> {
    /// Everything heard so far, oldest first.
    pub fn finish(self) -> Vec<M> {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        self.thread.join().expect("the collector ends")
    }
}
