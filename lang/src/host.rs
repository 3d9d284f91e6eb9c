//! Several named machines in one process: the post office that carries `sendProgram` texts, and a
//! [`Host`] that ticks its machines round robin and delivers their mail between ticks.

use crate::dictionary::Builtins;
use crate::error::CompileError;
use crate::vm::{Tick, Vm};
use std::collections::{HashMap, VecDeque};
use std::sync::{Arc, Mutex};

/// A program text in a machine's mailbox.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Mail {
    pub from: String,
    pub text: String,
}

/// What became of a text sent to a machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Delivery {
    /// In the machine's mailbox, or sent on its way to another process.
    Sent,
    /// Not yet: the route to another process is still being set up. Ask again later with the
    /// same text; the route gives up with an error when it has waited long enough.
    NotYet,
}

/// Routes texts to machines that are not in this process (robots.md: ROS 2). Returns the error
/// message when it cannot deliver either, and must not block: `NotYet` keeps the sender waiting.
pub type RemoteRoute = Box<dyn Fn(&str, &str, &str) -> Result<Delivery, String> + Send + Sync>;

/// Mailboxes of every machine of a host, shared by those machines.
#[derive(Default)]
pub struct PostOffice {
    boxes: Mutex<HashMap<String, VecDeque<Mail>>>,
    remote: Mutex<Option<RemoteRoute>>,
}

impl PostOffice {
    pub fn new() -> Arc<PostOffice> {
        Arc::new(PostOffice::default())
    }

    /// Adds a mailbox for the machine `name`.
    pub fn register(&self, name: &str) {
        if let Ok(mut b) = self.boxes.lock() {
            b.entry(name.to_string()).or_default();
        }
    }

    /// Sends to another process when no local machine has the name.
    pub fn set_remote(&self, route: RemoteRoute) {
        if let Ok(mut r) = self.remote.lock() {
            *r = Some(route);
        }
    }

    pub fn has(&self, name: &str) -> bool {
        self.boxes.lock().map(|b| b.contains_key(name)).unwrap_or(false)
    }

    /// Queues `text` for machine `to`; the error is the message of §5.2.
    pub fn send(&self, from: &str, to: &str, text: &str) -> Result<Delivery, String> {
        if let Ok(mut b) = self.boxes.lock() {
            if let Some(q) = b.get_mut(to) {
                q.push_back(Mail { from: from.to_string(), text: text.to_string() });
                return Ok(Delivery::Sent);
            }
        }
        if let Ok(r) = self.remote.lock() {
            if let Some(route) = r.as_ref() {
                return route(from, to, text);
            }
        }
        Err(format!("`sendProgram`: no machine named `{to}` in this process"))
    }

    /// Takes every text waiting for `name`, in arrival order.
    pub fn take(&self, name: &str) -> Vec<Mail> {
        match self.boxes.lock() {
            Ok(mut b) => b.get_mut(name).map(|q| q.drain(..).collect()).unwrap_or_default(),
            Err(_) => vec![],
        }
    }

    pub fn pending(&self, name: &str) -> bool {
        self.boxes.lock().map(|b| b.get(name).is_some_and(|q| !q.is_empty())).unwrap_or(false)
    }
}

/// Several machines sharing one builtin table and one post office, ticked in turn.
pub struct Host {
    pub builtins: Arc<Builtins>,
    pub post: Arc<PostOffice>,
    machines: Vec<Vm>,
}

impl Host {
    pub fn new(builtins: Arc<Builtins>) -> Host {
        Host { builtins, post: PostOffice::new(), machines: vec![] }
    }

    /// Adds a machine named `name`; returns its index.
    pub fn add_machine(&mut self, name: &str) -> usize {
        let vm = Vm::with_post(self.builtins.clone(), name, self.post.clone());
        self.machines.push(vm);
        self.machines.len() - 1
    }

    pub fn machines(&self) -> &[Vm] {
        &self.machines
    }

    pub fn machine(&mut self, name: &str) -> Option<&mut Vm> {
        self.machines.iter_mut().find(|m| m.name() == name)
    }

    pub fn machine_at(&mut self, i: usize) -> Option<&mut Vm> {
        self.machines.get_mut(i)
    }

    /// One round: each machine gets its mail submitted, then one tick. Compile errors of mail
    /// are returned with the machine's name (the sender is not told).
    pub fn round(&mut self) -> Vec<(String, HostEvent)> {
        let mut events = vec![];
        for vm in &mut self.machines {
            for e in vm.deliver_mail() {
                events.push((vm.name().to_string(), HostEvent::MailError(e)));
            }
            let t = vm.tick();
            events.push((vm.name().to_string(), HostEvent::Tick(t)));
        }
        events
    }

    /// Rounds until every machine is idle (or paused) and no mail waits, at most `max_rounds`.
    pub fn run_until_idle(&mut self, max_rounds: usize) -> Vec<(String, HostEvent)> {
        let mut all = vec![];
        for _ in 0..max_rounds {
            let events = self.round();
            let busy = events
                .iter()
                .any(|(_, e)| matches!(e, HostEvent::Tick(Tick::Yielded | Tick::Budget | Tick::Waiting(_))))
                || self.machines.iter().any(|m| self.post.pending(m.name()));
            let waiting = events.iter().filter_map(|(_, e)| match e {
                HostEvent::Tick(Tick::Waiting(t)) => Some(*t),
                _ => None,
            });
            let soonest = waiting.fold(f64::INFINITY, f64::min);
            let runnable = events.iter().any(|(_, e)| matches!(e, HostEvent::Tick(Tick::Yielded | Tick::Budget)));
            all.extend(events);
            if !busy {
                break;
            }
            if !runnable && soonest.is_finite() {
                let now = self.machines.first().map(|m| m.now()).unwrap_or(0.0);
                let dt = (soonest - now).clamp(0.0, 0.05);
                std::thread::sleep(std::time::Duration::from_secs_f64(dt));
            }
        }
        all
    }
}

/// What happened on one machine during a host round.
#[derive(Debug)]
pub enum HostEvent {
    MailError(CompileError),
    Tick(Tick),
}
