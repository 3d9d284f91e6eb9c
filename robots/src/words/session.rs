//! `RobotSession`: the machines of one process (one per config) and the simulated world,
//! scheduled round robin in config-load order with the world stepping once per round (§2.2);
//! the e-stop and the preludes of each robot kind.

use super::state::{MachineStatus, RobotMachine, RobotRef, Shared};
use crate::capability::EStop;
use crate::config::{Backend, Kind, RobotConfig};
use crate::sim::{Scene, SimClock, SimWorld};
use back_lang::{Builtins, CompileError, Error, PostOffice, Tick, Vm};
use std::cell::RefCell;
use std::rc::Rc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

impl back_lang::Clock for SimClock {
    fn now(&self) -> f64 {
        self.seconds()
    }
}

/// Why a session could not start.
#[derive(Debug)]
pub enum SessionError {
    /// A backend could not start (a ROS 2 participant or topic), or is not in this build.
    Backend(String),
    Machine(String, Error),
}

impl std::fmt::Display for SessionError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SessionError::Backend(m) => f.write_str(m),
            SessionError::Machine(name, e) => write!(f, "machine `{name}`: {}", e.render()),
        }
    }
}

/// The host's part in making a machine: install the standard library and the like.
pub type MachineSetup<'a> = &'a dyn Fn(&mut Vm) -> Result<(), Error>;

/// What happened to a machine in a round, for front ends that print.
#[derive(Debug)]
pub enum Event {
    MailError(String, CompileError),
    Error(String, back_lang::RuntimeError),
    Interrupted(String),
    EStop,
}

pub struct RobotSession {
    pub machines: Vec<Vm>,
    pub robots: Vec<RobotRef>,
    pub world: Option<Arc<Mutex<SimWorld>>>,
    pub shared: Arc<Shared>,
    pub clock: SimClock,
    /// Index of the machine the REPL and program files talk to.
    pub focus: usize,
    /// Results of the last round, per machine.
    last: Vec<Option<Tick>>,
    /// The host's interrupt flag (Ctrl-C, or any thread): the next round engages the e-stop.
    interrupt: Arc<AtomicBool>,
    /// Called after every world step (the `back` binary pumps the vision recorder here).
    step_hooks: Vec<Box<dyn FnMut()>>,
    /// The machine topics on the ROS 2 graph, once `serve` ran.
    #[cfg(feature = "ros2")]
    serve: Option<super::serve::Serve>,
    /// This process's ROS 2 node, when a ros2 config or `serve` made one.
    #[cfg(feature = "ros2")]
    ros_node: Option<crate::ros2::RosNode>,
    /// The ROS 2 backends of ros2 configs, by machine index, pumped every round.
    #[cfg(feature = "ros2")]
    links: Vec<(usize, crate::ros2::Ros2Link)>,
}

/// The ROS 2 side of a session's start: one node for the process and a link per ros2 config.
#[cfg(feature = "ros2")]
struct Ros2Backends {
    node: Option<crate::ros2::RosNode>,
    links: Vec<(usize, crate::ros2::Ros2Link)>,
    handles: std::vec::IntoIter<crate::capability::RobotHandles>,
}

#[cfg(feature = "ros2")]
impl Ros2Backends {
    fn start(configs: &[RobotConfig], estop: &Arc<EStop>) -> Result<Ros2Backends, SessionError> {
        let mut out = Ros2Backends { node: None, links: vec![], handles: vec![].into_iter() };
        let Some(first) = configs.iter().find(|c| c.backend == Backend::Ros2) else { return Ok(out) };
        let r = first.config.ros2.clone().unwrap_or_default();
        let domain = r.domain_id.unwrap_or(0) as u16;
        let network = crate::ros2::NetworkChoice::from_config(r.network.as_ref());
        let node = crate::ros2::RosNode::new(domain, &network)
            .map_err(|m| SessionError::Backend(format!("{}: {m}", first.file)))?;
        let mut handles = vec![];
        for (i, c) in configs.iter().enumerate().filter(|(_, c)| c.backend == Backend::Ros2) {
            let (link, h) = crate::ros2::build_backend(&node, c, estop)
                .map_err(|m| SessionError::Backend(format!("{}: {m}", c.file)))?;
            out.links.push((i, link));
            handles.push(h);
        }
        out.node = Some(node);
        out.handles = handles.into_iter();
        Ok(out)
    }
}

/// The prelude of a robot kind (robots.md §1), run on each of its machines at start.
pub fn prelude(kind: Kind) -> Option<(&'static str, &'static str)> {
    match kind {
        Kind::Baxter => Some(("<prelude baxter>", include_str!("../../back/baxter.back"))),
        _ => None,
    }
}

impl RobotSession {
    /// Machines for validated `configs` on `scene`: sim configs on the simulator, ros2 configs on
    /// the ROS 2 backend (one node for the process).
    pub fn new(
        builtins: Arc<Builtins>,
        configs: &[RobotConfig],
        scene: Scene,
        setup: MachineSetup,
    ) -> Result<RobotSession, SessionError> {
        let clock = SimClock::new();
        let estop = EStop::new();
        let post = PostOffice::new();
        let shared = Shared::new(estop.clone(), post.clone());
        // The simulator takes the sim configs; ros2 configs get the ROS 2 backend (§8.4). The
        // world steps the machine clock either way.
        let sim_configs: Vec<RobotConfig> = configs.iter().filter(|c| c.backend == Backend::Sim).cloned().collect();
        let (world, sim_handles) = crate::sim::build(&sim_configs, scene, clock.clone(), estop.clone());
        let mut sim_handles = sim_handles.into_iter();
        #[cfg(feature = "ros2")]
        let mut ros = Ros2Backends::start(configs, &estop)?;
        let mut all_handles = vec![];
        for c in configs {
            let h = match c.backend {
                Backend::Sim => sim_handles.next(),
                #[cfg(feature = "ros2")]
                Backend::Ros2 => ros.handles.next(),
                #[cfg(not(feature = "ros2"))]
                Backend::Ros2 => None,
            };
            all_handles.push(h.ok_or_else(|| {
                SessionError::Backend(format!("{}: the {} backend is not part of this build", c.file, c.backend.name()))
            })?);
        }
        let handles = all_handles;
        let mut machines = vec![];
        let mut robots = vec![];
        for (cfg, h) in configs.iter().zip(handles) {
            let mut vm = Vm::with_post(builtins.clone(), cfg.name(), post.clone());
            vm.set_clock(Box::new(clock.clone()));
            let robot: RobotRef = Rc::new(RefCell::new(RobotMachine::new(h, shared.clone())));
            vm.extensions().insert(robot.clone());
            setup(&mut vm).map_err(|e| SessionError::Machine(cfg.name().into(), e))?;
            if let Ok(mut s) = shared.status.lock() {
                s.insert(cfg.name().to_string(), MachineStatus { idle: true });
            }
            machines.push(vm);
            robots.push(robot);
        }
        let n = machines.len();
        let mut session = RobotSession {
            machines,
            robots,
            world: Some(world),
            shared,
            clock,
            focus: 0,
            last: (0..n).map(|_| None).collect(),
            interrupt: Arc::new(AtomicBool::new(false)),
            step_hooks: vec![],
            #[cfg(feature = "ros2")]
            serve: None,
            #[cfg(feature = "ros2")]
            ros_node: ros.node,
            #[cfg(feature = "ros2")]
            links: ros.links,
        };
        // Preludes, then each config's `start` program; nothing else moves at start-up.
        for (i, cfg) in configs.iter().enumerate() {
            if let Some((name, text)) = prelude(cfg.kind) {
                session.machines[i]
                    .submit(name, text)
                    .map_err(|e| SessionError::Machine(cfg.name().into(), e.into()))?;
            }
            if let Some(start) = cfg.config.start.as_deref().filter(|s| !s.trim().is_empty()) {
                session.machines[i]
                    .submit(&format!("<start {}>", cfg.name()), start)
                    .map_err(|e| SessionError::Machine(cfg.name().into(), e.into()))?;
            }
        }
        Ok(session)
    }

    pub fn machine_index(&self, name: &str) -> Option<usize> {
        self.machines.iter().position(|m| m.name() == name)
    }

    pub fn focused(&mut self) -> &mut Vm {
        &mut self.machines[self.focus]
    }

    /// True when some machine still has work: a non-empty call stack that is not paused, or mail.
    pub fn busy(&self) -> bool {
        self.machines.iter().any(|m| (!m.is_idle() && !m.is_paused()) || m.has_mail())
    }

    /// The host's interrupt flag: setting it, from any thread, has the effect of `estop` at the
    /// start of the next round (§5.2, §10 test 34).
    pub fn interrupt_handle(&self) -> Arc<AtomicBool> {
        self.interrupt.clone()
    }

    /// One scheduler round: each machine gets its mail and one tick, in config-load order.
    pub fn round(&mut self) -> Vec<Event> {
        let mut events = vec![];
        if self.interrupt.swap(false, Ordering::SeqCst) {
            self.estop();
            events.push(Event::EStop);
        }
        #[cfg(feature = "ros2")]
        for (i, link) in &self.links {
            for line in link.pump(self.clock.seconds()) {
                self.machines[*i].print_line(&line);
            }
        }
        #[cfg(feature = "ros2")]
        if let Some(serve) = &mut self.serve {
            if serve.inbound(&mut self.machines, &self.robots, &self.shared.post) && !self.shared.estop.engaged() {
                // Another process's e-stop: the same effect here, without echoing it back.
                self.shared.estop.engage();
                self.apply_estop();
                events.push(Event::EStop);
            }
        }
        for i in 0..self.machines.len() {
            let vm = &mut self.machines[i];
            for e in vm.deliver_mail() {
                events.push(Event::MailError(vm.name().to_string(), e));
            }
            let t = vm.tick();
            let name = vm.name().to_string();
            match &t {
                Tick::Error(e) => events.push(Event::Error(name.clone(), e.clone())),
                Tick::Interrupted => events.push(Event::Interrupted(name.clone())),
                _ => {}
            }
            let idle = vm.is_idle();
            if let Ok(mut s) = self.shared.status.lock() {
                s.insert(name, MachineStatus { idle });
            }
            self.last[i] = Some(t);
            if self.shared.estop_requested.swap(false, Ordering::SeqCst) {
                self.apply_estop();
                self.announce_estop();
                events.push(Event::EStop);
            }
        }
        #[cfg(feature = "ros2")]
        if let Some(serve) = &mut self.serve {
            let errors: Vec<(String, String)> = events
                .iter()
                .filter_map(|e| match e {
                    Event::MailError(n, e) => Some((n.clone(), e.render())),
                    Event::Error(n, e) => Some((n.clone(), e.render())),
                    _ => None,
                })
                .collect();
            serve.outbound(&self.machines, &self.robots, &errors);
        }
        events
    }

    /// Tells other processes of an e-stop engaged here (`/back/estop`, §5.2).
    fn announce_estop(&self) {
        #[cfg(feature = "ros2")]
        if let Some(serve) = &self.serve {
            serve.send_estop();
        }
    }

    /// Serves every machine's topics on the ROS 2 graph (§8.3) and routes `sendProgram` to
    /// machines of other processes. Front ends call it after setting the machines' outputs,
    /// which it taps for the console topics.
    #[cfg(feature = "ros2")]
    pub fn serve(&mut self, domain: u16, network: &crate::ros2::NetworkChoice) -> Result<(), String> {
        if self.serve.is_some() {
            return Ok(());
        }
        let node = match &self.ros_node {
            Some(n) if n.domain() == domain => n.clone(),
            Some(n) => return Err(format!("the ros2 configs use domain {}, not {domain}", n.domain())),
            None => crate::ros2::RosNode::new(domain, network)?,
        };
        self.ros_node = Some(node.clone());
        let serve = super::serve::Serve::start(&mut self.machines, &self.robots, &self.shared.post, node)?;
        if let Ok(mut r) = self.shared.remote.lock() {
            *r = Some(Arc::new(super::serve::RemoteIdle(serve.remote())));
        }
        self.serve = Some(serve);
        Ok(())
    }

    /// Waits up to `limit` (wall time) until every ros2 config has heard its robot's state
    /// once, pumping the links; returns a notice per config that has not.
    pub fn wait_for_robots(&mut self, limit: std::time::Duration) -> Vec<String> {
        #[cfg(feature = "ros2")]
        {
            let end = std::time::Instant::now() + limit;
            loop {
                let silent: Vec<String> = self.links.iter().filter_map(|(_, l)| l.silent()).collect();
                if silent.is_empty() || std::time::Instant::now() >= end {
                    return silent;
                }
                for (_, link) in &self.links {
                    let _ = link.pump(self.clock.seconds());
                }
                std::thread::sleep(std::time::Duration::from_millis(5));
            }
        }
        #[cfg(not(feature = "ros2"))]
        {
            let _ = limit;
            vec![]
        }
    }

    /// Whether the machines are on the ROS 2 graph.
    pub fn serving(&self) -> bool {
        self.serving_domain().is_some()
    }

    /// The ROS 2 domain the machines are served on, if they are.
    pub fn serving_domain(&self) -> Option<u16> {
        #[cfg(feature = "ros2")]
        return self.serve.as_ref().map(|s| s.domain());
        #[cfg(not(feature = "ros2"))]
        None
    }

    /// §5.2: every robot holds, every machine pauses and prints `E-STOP`.
    pub fn apply_estop(&mut self) {
        self.shared.estop.engage();
        for r in &self.robots {
            r.borrow().handles.hold_all();
        }
        for vm in &mut self.machines {
            vm.pause();
            vm.print_line("E-STOP");
        }
    }

    /// Engages the e-stop from outside any machine (Ctrl-C, the host's interrupt handle).
    pub fn estop(&mut self) {
        self.shared.request_estop();
        self.apply_estop();
        self.announce_estop();
        self.shared.estop_requested.store(false, Ordering::SeqCst);
    }

    /// One world tick, then the step hooks.
    pub fn step_world(&mut self) {
        if let Some(w) = &self.world {
            if let Ok(mut w) = w.lock() {
                w.step();
            }
        }
        for hook in &mut self.step_hooks {
            hook();
        }
    }

    /// Runs `hook` after every world step.
    pub fn on_step(&mut self, hook: Box<dyn FnMut()>) {
        self.step_hooks.push(hook);
    }

    /// Paced mode (§2.2): steps the world once if sim time is a tick or more behind `due` (the
    /// sim time wall time says it should be); otherwise the seconds until the next tick is due.
    pub fn pace(&mut self, due: f64) -> Option<f64> {
        let next = self.time() + crate::sim::DT;
        if next <= due {
            self.step_world();
            None
        } else {
            Some(next - due)
        }
    }

    /// Sim time (s).
    pub fn time(&self) -> f64 {
        self.clock.seconds()
    }

    /// Stepped mode (§2.2): rounds with one world step after each, until every machine is idle
    /// or paused and no mail waits, or `max_time` of sim time has passed. Returns the events.
    pub fn run_stepped(&mut self, max_time: f64) -> Vec<Event> {
        let mut all = vec![];
        let end = self.time() + max_time;
        loop {
            all.extend(self.round());
            if !self.busy() || self.time() >= end {
                break;
            }
            if self.parked() {
                self.step_world();
            }
        }
        all
    }

    /// True unless some machine only used up its word budget last round: such a round runs
    /// again without time passing.
    fn parked(&self) -> bool {
        self.last.iter().all(|t| !matches!(t, Some(Tick::Budget)))
    }

    /// One round of stepped mode: every machine ticks, then, while some machine is busy, the
    /// world steps unless a machine only used up its word budget.
    pub fn lockstep_round(&mut self) -> Vec<Event> {
        let events = self.round();
        if self.busy() && self.parked() {
            self.step_world();
        }
        events
    }

    /// What machine `i` did in the last round.
    pub fn last_tick(&self, i: usize) -> Option<&Tick> {
        self.last.get(i).and_then(Option::as_ref)
    }

    /// Submits text to machine `i` (a compile error changes nothing).
    pub fn submit(&mut self, i: usize, name: &str, text: &str) -> Result<(), CompileError> {
        self.machines[i].submit(name, text)
    }

    /// The state of machine `i`'s robot.
    pub fn robot(&self, i: usize) -> RobotRef {
        self.robots[i].clone()
    }
}
