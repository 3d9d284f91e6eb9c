//! Serving a session's machines on the ROS 2 graph (robots.md §8.3, feature `ros2`): programs
//! from `/back/<name>/program` go to the machine's inbox, its console lines, state and pose go
//! out, `move_to` sets its target through the limiters, `/back/estop` is heard and sent, and
//! `sendProgram` / `waitUntilMachineIdle` reach machines of other processes.

use super::state::RobotRef;
use crate::kinematics::pose_from_isometry;
use crate::ros2::{EStopTopic, MachineState, MachineTopics, Pose as PoseMsg, RemoteMachines, RosNode, Time};
use back_lang::{Delivery, PostOffice, Value, Vm};
use std::io::Write;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// At most this often a machine's state and pose go out (§8.3: ≤ 10 Hz).
const STATE_PERIOD: Duration = Duration::from_millis(100);
/// The word list goes out when it changed, and at least this often.
const WORDS_PERIOD: Duration = Duration::from_secs(1);
/// A data-stack item's repr is cut to this many characters in the state message.
const REPR_LIMIT: usize = 4096;
/// The call stack is cut to its next this-many elements.
const CALL_LIMIT: usize = 64;

/// The machine's output, also kept as text until `Serve` publishes it line by line.
struct ConsoleTap {
    inner: Box<dyn Write>,
    pending: Arc<Mutex<String>>,
}

impl Write for ConsoleTap {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(b)?;
        if let Ok(mut p) = self.pending.lock() {
            p.push_str(&String::from_utf8_lossy(&b[..n]));
        }
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

/// Per machine: its topics and what was last sent.
struct Served {
    topics: MachineTopics,
    console: Arc<Mutex<String>>,
    received: u64,
    words_version: u32,
    /// The builtins' names (fixed for the session) and the variables last seen.
    builtins: Vec<String>,
    variables: Vec<&'static str>,
    words_sent: Option<Instant>,
}

/// The ROS 2 side of a session.
pub struct Serve {
    node: RosNode,
    machines: Vec<Served>,
    estop: EStopTopic,
    remote: Arc<RemoteMachines>,
    next_state: Instant,
}

impl Serve {
    /// Topics for every machine (their outputs are tapped from here on), the e-stop topic and
    /// `sendProgram`'s route to other processes.
    pub fn start(machines: &mut [Vm], robots: &[RobotRef], post: &PostOffice, node: RosNode) -> Result<Serve, String> {
        let mut served = vec![];
        for (vm, robot) in machines.iter_mut().zip(robots) {
            let end_effector = robot.borrow().handles.end_effector.is_some();
            let topics = MachineTopics::new(&node, vm.name(), end_effector)?;
            let console = Arc::new(Mutex::new(String::new()));
            let inner = vm.replace_output(Box::new(std::io::sink()));
            vm.set_output(Box::new(ConsoleTap { inner, pending: console.clone() }));
            let builtins = vm.builtins().all_names().into_iter().map(str::to_string).collect();
            served.push(Served {
                topics,
                console,
                received: 0,
                words_version: 0,
                builtins,
                variables: vec![],
                words_sent: None,
            });
        }
        let remote = Arc::new(RemoteMachines::new(node.clone()));
        let route = remote.clone();
        post.set_remote(Box::new(move |_, to, text| {
            route.send(to, text).map(|sent| if sent { Delivery::Sent } else { Delivery::NotYet })
        }));
        let estop = EStopTopic::new(&node)?;
        Ok(Serve { node, machines: served, estop, remote, next_state: Instant::now() })
    }

    /// The domain the machines are served on.
    pub fn domain(&self) -> u16 {
        self.node.domain()
    }

    /// The machines of other processes, for `waitUntilMachineIdle`.
    pub fn remote(&self) -> Arc<RemoteMachines> {
        self.remote.clone()
    }

    /// Before a round: received programs go to the inboxes, `move_to` targets to the limiters.
    /// Returns whether another process sent an e-stop.
    pub fn inbound(&mut self, machines: &mut [Vm], robots: &[RobotRef], post: &PostOffice) -> bool {
        for ((s, vm), robot) in self.machines.iter_mut().zip(machines.iter_mut()).zip(robots) {
            let (programs, bad) = s.topics.programs();
            for text in programs {
                if post.send("ros2", vm.name(), &text).is_ok() {
                    s.received += 1;
                }
            }
            let (targets, bad_targets) = s.topics.move_targets();
            for line in bad.iter().chain(&bad_targets) {
                vm.print_line(&format!("`{}`: {line}", vm.name()));
            }
            for p in targets {
                if let Err(e) = move_to(robot, &p) {
                    vm.print_line(&format!("`move_to`: {e}"));
                }
            }
        }
        self.estop.heard()
    }

    /// After a round: console lines (and `errors`, rendered) go out, and, at most 10 times a
    /// second, each machine's state and pose.
    pub fn outbound(&mut self, machines: &[Vm], robots: &[RobotRef], errors: &[(String, String)]) {
        for (s, vm) in self.machines.iter_mut().zip(machines) {
            let text = s.console.lock().map(|mut p| take_lines(&mut p)).unwrap_or_default();
            for line in text {
                s.topics.console(&line);
            }
            for (_, e) in errors.iter().filter(|(n, _)| n == vm.name()) {
                for line in e.lines() {
                    s.topics.console(line);
                }
            }
        }
        let now = Instant::now();
        if now < self.next_state {
            return;
        }
        self.next_state = now + STATE_PERIOD;
        for ((s, vm), robot) in self.machines.iter_mut().zip(machines).zip(robots) {
            let state = state_of(s, vm, robot, now);
            s.topics.state(state);
            if let Some(ee) = &robot.borrow().handles.end_effector {
                if let Ok(p) = ee.true_pose() {
                    s.topics.pose(PoseMsg::from_isometry(&p.value));
                }
            }
        }
    }

    /// Tells every other process of the e-stop.
    pub fn send_estop(&self) {
        self.estop.publish();
    }
}

/// Complete lines of `pending`, leaving a partial last line in place.
fn take_lines(pending: &mut String) -> Vec<String> {
    let Some(end) = pending.rfind('\n') else { return vec![] };
    let rest = pending.split_off(end + 1);
    let done = std::mem::replace(pending, rest);
    done.lines().map(str::to_string).collect()
}

/// The §8.3 state of one machine.
fn state_of(s: &mut Served, vm: &Vm, robot: &RobotRef, now: Instant) -> MachineState {
    let r = robot.borrow();
    let h = &r.handles;
    let ee = h.end_effector.as_ref();
    // Only the variables change during a session; the full list is built when it goes out.
    let variables = vm.variable_names();
    let changed = s.words_sent.is_none() || variables != s.variables;
    if changed {
        s.words_version = s.words_version.wrapping_add(1);
        s.variables = variables;
    }
    let due = changed || s.words_sent.is_none_or(|t| now.duration_since(t) >= WORDS_PERIOD);
    if due {
        s.words_sent = Some(now);
    }
    let mut state_string = String::new();
    if let Some(ee) = ee {
        if let Ok(t) = ee.target() {
            state_string.push_str(&format!("target {}\n", pose_text(&t)));
        }
        match ee.true_pose() {
            Ok(p) => state_string.push_str(&format!("true {}\n", pose_text(&p.value))),
            Err(e) => state_string.push_str(&format!("error {e}\n")),
        }
    }
    MachineState {
        stamp: Time::from_seconds(vm.now()),
        machine: vm.name().to_string(),
        robot_kind: h.config.kind.name().to_string(),
        paused: vm.is_paused(),
        estop: h.estop.engaged(),
        zero_g: ee.and_then(|e| e.zero_g().ok()).unwrap_or(false),
        movement_state: ee.and_then(|e| e.movement_state().ok()).map_or(String::new(), |m| m.name().to_string()),
        call_stack: vm.call_stack_display().iter().take(CALL_LIMIT).map(Value::short_repr).collect(),
        data_stack: vm
            .data_stack()
            .iter()
            .map(|v| v.repr_within(REPR_LIMIT).unwrap_or_else(|| v.short_repr()))
            .collect(),
        received_programs: s.received,
        words_version: s.words_version,
        words: if due { word_list(s) } else { vec![] },
        state_string: state_string.trim_end().to_string(),
    }
}

/// Every word and variable name, sorted, once each.
fn word_list(s: &Served) -> Vec<String> {
    let mut words = s.builtins.clone();
    words.extend(s.variables.iter().map(|v| v.to_string()));
    words.sort_unstable();
    words.dedup();
    words
}

fn pose_text(p: &crate::capability::Pose) -> String {
    let v = pose_from_isometry(p);
    v.iter().map(|x| format!("{x:.4}")).collect::<Vec<_>>().join(" ")
}

/// `move_to`: target := the pose, through the limiters.
fn move_to(robot: &RobotRef, m: &PoseMsg) -> Result<(), String> {
    let pose = m.to_isometry()?;
    let r = robot.borrow();
    let ee = r.handles.end_effector.as_ref().ok_or_else(|| format!("config `{}` has no end effector", r.name()))?;
    ee.set_target(pose).map_err(|e| e.to_string())
}

/// `waitUntilMachineIdle`'s view of the machines of other processes.
pub struct RemoteIdle(pub Arc<RemoteMachines>);

impl super::state::RemoteStatus for RemoteIdle {
    fn is_idle(&self, name: &str) -> bool {
        self.0.is_idle(name)
    }
}
