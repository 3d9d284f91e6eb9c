//! `Head`: pan and optionally tilt joints (§1.1, §6.5, §7.7).

use super::RobotError;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeadState {
    pub pan: f64,
    pub tilt: f64,
    pub target_pan: f64,
    pub target_tilt: f64,
    /// A Baxter nod is under way.
    pub nodding: bool,
}

pub trait Head: Send + Sync {
    fn pan_limits(&self) -> (f64, f64);
    fn tilt_limits(&self) -> Option<(f64, f64)>;
    /// The pan axis position in the config frame (for `lookAt`).
    fn pivot(&self) -> Result<[f64; 3], RobotError>;
    /// Joint targets; `speed` is the fraction of the head's max speed (0, 1].
    fn set_target(&self, pan: f64, tilt: f64, speed: f64) -> Result<(), RobotError>;
    fn state(&self) -> Result<HeadState, RobotError>;
    fn nod(&self) -> Result<(), RobotError>;
    /// Targets := measured (e-stop).
    fn hold(&self) -> Result<(), RobotError>;
}
