//! `Torso`: one prismatic lift joint (§1.1, §6.5).

use super::RobotError;

pub trait Torso: Send + Sync {
    fn limits(&self) -> (f64, f64);
    fn set_target(&self, lift: f64) -> Result<(), RobotError>;
    /// (target, measured), metres.
    fn state(&self) -> Result<(f64, f64), RobotError>;
    /// Target := measured (e-stop).
    fn hold(&self) -> Result<(), RobotError>;
}
