//! The machine topics of robots.md §8.3 as plain transport: a machine's program, console,
//! state, pose and move_to topics, the process-wide e-stop, and the other processes' machines
//! that `sendProgram` and `waitUntilMachineIdle` reach. No VM here: `words::serve` fills and
//! drains these.

use super::msgs::{Empty, MachineState, Pose, RosMessage, StringMsg};
use super::participant::{RosNode, RosResult};
use ros2_client::{Publisher, Subscription};
use std::collections::HashMap;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// `/back/<name>/<leaf>`.
pub fn machine_topic(name: &str, leaf: &str) -> String {
    format!("/back/{name}/{leaf}")
}

/// The process-wide e-stop topic.
pub const ESTOP_TOPIC: &str = "/back/estop";

/// Everything a subscription has received since the last call, and one message per sample that
/// could not be read (a malformed sample or one of another type is rejected, never fatal).
pub fn drain<M: RosMessage>(sub: &Subscription<M>, topic: &str) -> (Vec<M>, Vec<String>) {
    let mut got = vec![];
    let mut bad = vec![];
    // Bounded, so a flood cannot starve the scheduler.
    for _ in 0..1000 {
        match sub.take() {
            Ok(Some((m, _))) => got.push(m),
            Ok(None) => break,
            Err(e) => bad.push(format!("rejected a malformed {} message on {topic}: {e:?}", M::ros_name())),
        }
    }
    (got, bad)
}

/// One machine's topics.
pub struct MachineTopics {
    pub name: String,
    program: Subscription<StringMsg>,
    console: Publisher<StringMsg>,
    state: Publisher<MachineState>,
    /// EndEffector configs only.
    pose: Option<Publisher<Pose>>,
    move_to: Option<Subscription<Pose>>,
}

impl MachineTopics {
    pub fn new(node: &RosNode, name: &str, end_effector: bool) -> RosResult<MachineTopics> {
        let t = |leaf| machine_topic(name, leaf);
        Ok(MachineTopics {
            name: name.to_string(),
            program: node.subscription(&t("program"), true)?,
            console: node.publisher(&t("console"), 100)?,
            state: node.publisher(&t("state"), 1)?,
            pose: if end_effector { Some(node.publisher(&t("pose"), 1)?) } else { None },
            move_to: if end_effector { Some(node.subscription(&t("move_to"), true)?) } else { None },
        })
    }

    /// Program texts received since the last call, and the rejected samples.
    pub fn programs(&self) -> (Vec<String>, Vec<String>) {
        let (got, bad) = drain(&self.program, &machine_topic(&self.name, "program"));
        (got.into_iter().map(|m| m.data).collect(), bad)
    }

    /// Targets received on `move_to` since the last call, and the rejected samples.
    pub fn move_targets(&self) -> (Vec<Pose>, Vec<String>) {
        match &self.move_to {
            Some(s) => drain(s, &machine_topic(&self.name, "move_to")),
            None => (vec![], vec![]),
        }
    }

    pub fn console(&self, line: &str) {
        // A full send window drops the line rather than stalling the machine.
        let _ = self.console.publish(StringMsg { data: line.to_string() });
    }

    pub fn state(&self, s: MachineState) {
        let _ = self.state.publish(s);
    }

    pub fn pose(&self, p: Pose) {
        if let Some(pub_) = &self.pose {
            let _ = pub_.publish(p);
        }
    }
}

/// `/back/estop`: publishing and hearing the process-wide e-stop (our own samples excluded).
pub struct EStopTopic {
    publisher: Publisher<Empty>,
    subscription: Subscription<Empty>,
}

impl EStopTopic {
    pub fn new(node: &RosNode) -> RosResult<EStopTopic> {
        Ok(EStopTopic {
            publisher: node.publisher(ESTOP_TOPIC, 1)?,
            subscription: node.subscription(ESTOP_TOPIC, true)?,
        })
    }

    pub fn publish(&self) {
        let _ = self.publisher.publish(Empty::default());
    }

    /// Whether another participant sent an e-stop since the last call.
    pub fn heard(&self) -> bool {
        let own = self.publisher.gid();
        let mut heard = false;
        while let Ok(Some((_, info))) = self.subscription.take() {
            heard |= info.publisher_gid() != own;
        }
        heard
    }
}

/// What this process knows of a machine in another process.
struct Watch {
    state: Subscription<MachineState>,
    latest: Option<MachineState>,
    /// `received_programs` seen when this process last sent it a program.
    sent_at: Option<u64>,
}

impl Watch {
    fn poll(&mut self) {
        while let Ok(Some((s, _))) = self.state.take() {
            self.latest = Some(s);
        }
    }
}

/// The machines of other processes: program publishers and state subscriptions, made on first
/// use and kept.
pub struct RemoteMachines {
    node: RosNode,
    senders: Mutex<HashMap<String, Publisher<StringMsg>>>,
    watches: Mutex<HashMap<String, Watch>>,
    /// Since when a send to each machine has waited for its route.
    waiting: Mutex<HashMap<String, Instant>>,
}

/// How long a sender waits for a subscriber on a program topic (§2.3).
pub const MATCH_WAIT: Duration = Duration::from_secs(2);

impl RemoteMachines {
    pub fn new(node: RosNode) -> RemoteMachines {
        RemoteMachines {
            node,
            senders: Mutex::new(HashMap::new()),
            watches: Mutex::new(HashMap::new()),
            waiting: Mutex::new(HashMap::new()),
        }
    }

    fn watch<T>(&self, name: &str, f: impl FnOnce(&mut Watch) -> T) -> Result<T, String> {
        let mut w = self.watches.lock().map_err(|_| "the remote-machine table is poisoned".to_string())?;
        if !w.contains_key(name) {
            let state = self.node.subscription(&machine_topic(name, "state"), false)?;
            w.insert(name.to_string(), Watch { state, latest: None, sent_at: None });
        }
        let watch = w.get_mut(name).ok_or("the remote-machine table lost an entry")?;
        watch.poll();
        Ok(f(watch))
    }

    /// Publishes `text` on `/back/<to>/program` once a subscriber matches, without blocking:
    /// `Ok(false)` (not yet) until then, and until the receiver's first state, whose count the
    /// send must exceed, or 2 s; `Ok(true)` once sent; after 2 s without a subscriber, the error
    /// of §2.3.
    pub fn send(&self, to: &str, text: &str) -> Result<bool, String> {
        let topic = machine_topic(to, "program");
        let mut senders = self.senders.lock().map_err(|_| "the sender table is poisoned".to_string())?;
        if !senders.contains_key(to) {
            let p = self.node.publisher::<StringMsg>(&topic, 32).map_err(|e| format!("`sendProgram`: {e}"))?;
            senders.insert(to.to_string(), p);
        }
        let publisher = senders.get(to).ok_or("the sender table lost an entry")?;
        // Watch the receiver's state from before the send, so its idle test can tell that the
        // program arrived.
        let seen_state = self.watch(to, |w| w.latest.is_some())?;
        let mut waiting = self.waiting.lock().map_err(|_| "the sender table is poisoned".to_string())?;
        let since = *waiting.entry(to.to_string()).or_insert_with(Instant::now);
        let matched = self.node.subscribers(publisher) > 0;
        if !matched {
            if since.elapsed() >= MATCH_WAIT {
                waiting.remove(to);
                return Err(format!("`sendProgram`: nobody subscribes to {topic}"));
            }
            return Ok(false);
        }
        if !seen_state && since.elapsed() < MATCH_WAIT {
            return Ok(false);
        }
        waiting.remove(to);
        self.watch(to, |w| w.sent_at = Some(w.latest.as_ref().map_or(0, |s| s.received_programs)))?;
        publisher
            .publish(StringMsg { data: text.to_string() })
            .map(|_| true)
            .map_err(|e| format!("`sendProgram`: cannot publish on {topic}: {e:?}"))
    }

    /// §2.3 over ROS 2: the last state shows an empty call stack and, when this process sent
    /// the machine programs, a `received_programs` above the count seen at the last send.
    pub fn is_idle(&self, name: &str) -> bool {
        self.watch(name, |w| match &w.latest {
            Some(s) => s.call_stack.is_empty() && w.sent_at.is_none_or(|c| s.received_programs > c),
            None => false,
        })
        .unwrap_or(false)
    }

    /// The last state heard from `name`, if any.
    pub fn latest(&self, name: &str) -> Option<MachineState> {
        self.watch(name, |w| w.latest.clone()).ok().flatten()
    }
}
