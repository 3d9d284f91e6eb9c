//! `MobileBase`: a planar base driven by twists (its pose target is an `EndEffector` in `odom`).

use super::RobotError;

/// A base-frame velocity: vx, vy (m/s) and wz (rad/s).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Twist {
    pub vx: f64,
    pub vy: f64,
    pub wz: f64,
}

pub trait MobileBase: Send + Sync {
    /// Held for the twist timeout (0.5 s) unless re-sent.
    fn send_twist(&self, twist: Twist) -> Result<(), RobotError>;
    fn stop(&self) -> Result<(), RobotError>;
    /// The config maxima a twist is checked against: linear m/s, angular rad/s.
    fn twist_limits(&self) -> (f64, f64);
}
