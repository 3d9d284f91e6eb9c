//! What a robot machine keeps between words: its capability handles, the grid sizes, thresholds,
//! registers, table heights and the Aibo's intended pose; and what all machines of a process
//! share (the e-stop latch, who is idle, the post office).

use crate::capability::{AiboPose, Pose, RobotHandles};
use crate::config::{RobotConfig, TimeoutsConfig};
use back_lang::PostOffice;
use std::cell::RefCell;
use std::collections::HashMap;
use std::rc::Rc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// What the scheduler last saw of a machine.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MachineStatus {
    /// Empty call stack (or paused with nothing left).
    pub idle: bool,
}

/// Shared by every machine of a process.
pub struct Shared {
    pub estop: Arc<crate::capability::EStop>,
    /// Set by `estop` (and Ctrl-C): the scheduler holds every robot and pauses every machine.
    pub estop_requested: AtomicBool,
    pub status: Mutex<HashMap<String, MachineStatus>>,
    pub post: Arc<PostOffice>,
    /// Machines of other processes (ROS 2 messaging, §2.3), when it is on.
    pub remote: Mutex<Option<Arc<dyn RemoteStatus>>>,
}

/// What a process can tell of machines in other processes.
pub trait RemoteStatus: Send + Sync {
    /// §2.3: idle, and has received every program this process sent it.
    fn is_idle(&self, name: &str) -> bool;
}

impl Shared {
    pub fn new(estop: Arc<crate::capability::EStop>, post: Arc<PostOffice>) -> Arc<Shared> {
        Arc::new(Shared {
            estop,
            estop_requested: AtomicBool::new(false),
            status: Mutex::new(HashMap::new()),
            post,
            remote: Mutex::new(None),
        })
    }

    pub fn request_estop(&self) {
        self.estop.engage();
        self.estop_requested.store(true, Ordering::SeqCst);
    }

    /// A machine is idle: nothing on its call stack and nothing in its inbox.
    /// A machine of another process counts when ROS 2 messaging is on (`None`: no such
    /// machine here and messaging is off).
    pub fn is_idle(&self, name: &str) -> Option<bool> {
        let local = self.status.lock().ok()?.get(name).copied();
        match local {
            Some(s) => Some(s.idle && !self.post.pending(name)),
            None => self.remote.lock().ok()?.as_ref().map(|r| r.is_idle(name)),
        }
    }

    /// Whether machines of other processes are reachable.
    pub fn messaging_on(&self) -> bool {
        self.remote.lock().map(|r| r.is_some()).unwrap_or(false)
    }
}

/// The per-machine state of a robot machine (kept in the VM's extensions).
pub struct RobotMachine {
    pub handles: RobotHandles,
    pub shared: Arc<Shared>,
    pub grid: f64,
    pub home: Pose,
    pub registers: [Pose; 6],
    pub w1_go: f64,
    pub w1_angle: f64,
    pub table_z: f64,
    pub pick_flush: f64,
    pub min_height: f64,
    pub max_height: f64,
    pub heights: i64,
    pub head_grid: f64,
    pub torso_grid: f64,
    pub aibo_grid: f64,
    pub aibo_intended: AiboPose,
}

/// The handle natives clone out of the extensions (so the state can be borrowed next to `Ctx`).
pub type RobotRef = Rc<RefCell<RobotMachine>>;

impl RobotMachine {
    pub fn new(handles: RobotHandles, shared: Arc<Shared>) -> RobotMachine {
        let cfg: &RobotConfig = &handles.config;
        let c = &cfg.config;
        let home = crate::sim::home(c);
        let ee = c.end_effector.clone().unwrap_or_default();
        let mv = c.movement.clone().unwrap_or_default();
        let t = c.table.clone().unwrap_or_default();
        let aibo_grid = c.aibo.as_ref().and_then(|a| a.pose_grid_deg).unwrap_or(2.0);
        RobotMachine {
            shared,
            grid: ee.grid_size.unwrap_or(0.01),
            home,
            registers: [home; 6],
            w1_go: mv.w1_go_thresh.unwrap_or(0.03),
            w1_angle: mv.w1_angle_thresh.unwrap_or(0.02),
            table_z: -t.surface_z.unwrap_or(0.0),
            pick_flush: t.pick_flush.unwrap_or(0.108),
            min_height: t.min_height.unwrap_or(0.255),
            max_height: t.max_height.unwrap_or(0.655),
            heights: t.heights.unwrap_or(4),
            head_grid: c.head.as_ref().and_then(|h| h.grid_size).unwrap_or(0.1),
            torso_grid: c.torso.as_ref().and_then(|h| h.grid_size).unwrap_or(0.01),
            aibo_grid,
            aibo_intended: crate::aibo::LAY,
            handles,
        }
    }

    pub fn name(&self) -> String {
        self.handles.name().to_string()
    }

    /// A wait timeout of `[timeouts]` (the resolved config has every key its capabilities use;
    /// `default` is §4.6's figure for a key the kind has no reason to set).
    pub fn timeout(&self, pick: fn(&TimeoutsConfig) -> Option<f64>, default: f64) -> f64 {
        self.handles.config.config.timeouts.as_ref().and_then(pick).unwrap_or(default)
    }

    /// `waitUntilAtCurrentPosition`'s timeout (`end_effector.wait_timeout_s`, 60 s).
    pub fn wait_timeout(&self) -> f64 {
        self.handles.config.config.end_effector.as_ref().and_then(|e| e.wait_timeout_s).unwrap_or(60.0)
    }
}
